"""``figures`` (the note's figures into a folder) and ``explore`` (the browser app)."""

from __future__ import annotations

import click

from tetherdyn import explore as explore_pkg
from tetherdyn.cli.options import NUMBER, max_steps_option
from tetherdyn.core import limits


@click.command()
@click.option("--out", type=click.Path(file_okay=False), default="figures", show_default=True,
              help="Folder for the figures and index.html.")
@click.option("--format", "fmt", type=str, default="png", show_default=True,
              help="Figure file format: png, pdf or svg.")
@click.option("--ratio", type=NUMBER, default=10.0, show_default=True,
              help="Length ratio R = L_i / L_f (nondimensional) of the maps and Fig. 5.")
@click.option("--c", "c", type=NUMBER, default=0.3, show_default=True,
              help="Nondimensional reel rate c~ = c / Omega of the phase portrait and "
                   "Fig. 5.")
@click.option("--dpi", type=int, default=300,
              help="Resolution of raster (png) figures in dots per inch, 50 to 1200; pdf "
                   "and svg are vector (the dpi only sizes their embedded images).")
@click.option("--grid", type=int, default=600, show_default=True,
              help="Map resolution: grid x grid cells (theta0 x c~).")
@click.option("--quiet", is_flag=True, help="No progress display.")
@click.option("--force", is_flag=True, help="Replace the figures in a non-empty --out folder.")
@max_steps_option(limits.SIMULATE_MAX_STEPS, "integrator steps of each trajectory")
def figures(out: str, fmt: str, ratio: float, c: float, dpi: int, grid: int,
            quiet: bool, force: bool, max_steps: float) -> None:
    """Reproduce every figure of the note (and more) into a folder with an index.html."""
    import time

    from tetherdyn.reports.figures import make_figures

    t0 = time.perf_counter()

    def progress(label: str, k: int, n: int) -> None:
        if not quiet:
            click.echo(f"[{k:2d}/{n}] {label}", err=True)

    written = make_figures(out, fmt=fmt, ratio=ratio, c=c, dpi=dpi, grid=grid,
                           progress=progress, force=force, max_steps=max_steps, ahead=True)
    if not quiet:
        click.echo(f"{len(written)} figures and index.html written to {out} in "
                   f"{time.perf_counter() - t0:.1f} s", err=True)



@click.command()
@click.option("--map", "map_path", type=click.Path(), default=None,
              help="Show a stored map or sweep (FILE.zarr or FILE.nc) [default: compute live].")
@click.option("--port", type=int, default=explore_pkg.DEFAULT_PORT,
              help="Port to serve on (0: a free one).")
@click.option("--host", default=explore_pkg.DEFAULT_HOST,
              help="Address to bind; anything but loopback serves anyone who can reach it.")
@click.option("--no-browser", is_flag=True, help="Do not open the default browser.")
@click.option("--warm-controllers/--no-warm-controllers", default=True, show_default=True,
              help="Compile the closed-loop controllers in the background at start (a cold "
                   "compile takes ~25 s of one core); off: at the first controlled map.")
def explore(map_path: str | None, port: int, host: str, no_browser: bool,
            warm_controllers: bool) -> None:
    """Interactive explorer in the browser: click a cell of the map, see its retrieval.

    Needs the optional extra: pip install 'tetherdyn[explore]'.
    """
    try:
        from tetherdyn.explore import app as _app  # noqa: F401  (the web libraries, checked here)
        from tetherdyn.explore import serve
    except ImportError as exc:
        raise ValueError(f"the explorer needs its extra: pip install 'tetherdyn[explore]' "
                         f"({exc})") from None
    serve(map_path, port=port, host=host, open_browser=not no_browser,
          echo=lambda text: click.echo(text, err=True), warm_controllers=warm_controllers)

