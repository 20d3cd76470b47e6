"""``tetherdyn figures``: every figure of the note, and those a designer wants next.

Computes each figure's data with the analysis layer, draws it with :mod:`tetherdyn.plots`,
writes each file atomically and an ``index.html`` that captions every figure with the
parameters behind it, so the folder can be handed on as it is.
"""

from __future__ import annotations

import contextlib
import math
import os
import pickle
import signal
import subprocess
import sys
import time
from collections.abc import Callable
from dataclasses import dataclass
from pathlib import Path
from typing import Any

import numpy as np

from tetherdyn import __version__
from tetherdyn.core import checks as _checks
from tetherdyn.core import limits
from tetherdyn.files import atomic as io

FORMATS = ("png", "pdf", "svg")
DEFAULT_RATIOS = (2.0, 5.0, 10.0, 20.0)
#: Resolution of the PNG previews that ``index.html`` shows of PDF figures, dots per inch
#: (a browser shows no PDF in an <img>; a column-wide figure at 110 dpi is ~400 px wide).
PREVIEW_DPI = 110
#: The index's title of each figure.
TITLES = {
    "fig1_model": "The planar dumbbell model (note Fig. 1)",
    "fig2_bifurcation": "Equilibria against the reel rate (note Fig. 2)",
    "fig3_discriminant": "Discriminant of the equilibria (note Fig. 3)",
    "fig4_phase_portrait": "Phase portrait during the reel-in (note Fig. 4)",
    "fig5_reel_in": "Reel-in from near the lower equilibrium (note Fig. 5)",
    "fig6_map": "Retrieval map: which starts end oscillating (note Fig. 6)",
    "fig7_amplitude_map": "Final libration amplitude over the map",
    "fig8_map_ratios": "The map for several length ratios",
    "fig9_eigenvalues": "Eigenvalues of both equilibrium branches",
    "fig10_tension": "Tension during the reel-in runs of Fig. 5",
    "fig11_fidelity": "The dumbbell against the inertial two-mass model",
    "fig12_out_of_plane": "Out-of-plane amplification by the reel-in",
    "fig13_theta0_phi0_map": "The 3-D map over the in-plane and out-of-plane start angles",
}
#: fig13 spans theta0 within this (rad) of the recommended start, and phi0 up to this over
#: R (rad): the error grows about R-fold, and an end angle of ~2 rad out of plane spins.
PHI_MAP_HALF_WIDTH, PHI_MAP_END_ANGLE = 0.6, 2.0
#: fig12's grid: reel rates c~ and length ratios R.
FIG12_C, FIG12_RATIOS = (0.1, 0.3, 0.5, 0.7), (2.0, 5.0, 10.0, 20.0)
#: What a second process runs while fig1-fig12 are made (:class:`Ahead`).
AHEAD = "from tetherdyn.reports.figures import ahead; ahead()"
#: The longest fig13 waits for that process (s) before it makes its map itself.
AHEAD_WAIT = 300.0


@dataclass
class Written:
    name: str
    file: str
    caption: str
    params: dict[str, Any]
    title: str = ""
    """The human title (:data:`TITLES`; the name if none)."""
    preview: str = ""
    """The image the index shows: ``file`` itself (PNG, SVG) or a PNG preview of a PDF."""


def check_out_dir(out: str | os.PathLike[str], *, force: bool = False,
                  flag: str = "--out", names: tuple[str, ...] = ("index.html",)) -> Path:
    """The output folder can be made beside its parent, is no symbolic link, and is empty
    or ``force`` is set; none of the ``names`` tetherdyn writes there is a folder or a link.

    Writes nothing (a probe file is made and removed): the figures are written into a
    temporary sibling folder and moved into place at the end (:func:`io.staging_dir`).
    """
    p = Path(out)
    if p.is_symlink():
        raise ValueError(f"{flag} {str(p)!r} is a symbolic link; tetherdyn never writes "
                         "through a link nor replaces one: give the real path")
    for name in names if p.is_dir() else ():
        q = p / name
        if q.is_symlink() or q.is_dir():
            raise ValueError(f"{flag} {str(p)!r} holds a {'link' if q.is_symlink() else 'folder'}"
                             f" named {name!r}, where tetherdyn writes a file; remove or "
                             "rename it yourself")
    if p.exists() and not p.is_dir():
        raise ValueError(f"{flag} {str(p)!r} exists and is not a folder")
    if p.is_dir() and any(p.iterdir()) and not force:
        raise ValueError(f"{flag} {str(p)!r} is not empty; pass --force to replace the files "
                         "tetherdyn writes there")
    parent = p.parent if str(p.parent) else Path(".")
    while not parent.exists():
        parent = parent.parent
    if not parent.is_dir():
        raise ValueError(f"{flag} {str(p)!r} cannot be made: {str(parent)!r} is a file")
    if not os.access(parent, os.W_OK) or (p.is_dir() and not os.access(p, os.W_OK)):
        raise ValueError(f"{flag} {str(p)!r} is not writable (no write permission on "
                         f"{str(parent)!r})")
    try:
        io.probe_writable(parent)
    except ValueError:
        raise ValueError(f"{flag} {str(p)!r} is not writable (cannot write in "
                         f"{str(parent)!r})") from None
    return p


def fig13_map(c: float, ratio: float, grid: int) -> Any:
    """fig13's (theta0, phi0) map of a job at reel rate ``c``, ratio ``ratio`` and map
    resolution ``grid``: theta0 within :data:`PHI_MAP_HALF_WIDTH` of the lower equilibrium
    (all of [-pi/2, pi/2] when none exists) on ``grid // 2 + 1`` points, phi0 from 0 to
    :data:`PHI_MAP_END_ANGLE` / R on ``grid // 4 + 1``."""
    from tetherdyn.core.equilibria import equilibria
    from tetherdyn.maps.spatial import phi_map

    eqs = equilibria(c)
    x1 = eqs[0].theta if eqs else None
    lo, hi = ((-math.pi / 2, math.pi / 2) if x1 is None else
              (max(-math.pi / 2, x1 - PHI_MAP_HALF_WIDTH), min(math.pi / 2,
                                                              x1 + PHI_MAP_HALF_WIDTH)))
    top = min(math.pi / 2, PHI_MAP_END_ANGLE / ratio)
    return phi_map(np.linspace(lo, hi, grid // 2 + 1), np.linspace(0.0, top, grid // 4 + 1),
                   c, ratio)


def ahead() -> None:
    """The second process of :class:`Ahead`: ``sys.argv[1:]`` are c~, R, the grid and a
    file; fig13's map (:func:`fig13_map`) is pickled into that file, whole or not at all."""
    c, ratio, grid, path = (float(sys.argv[1]), float(sys.argv[2]), int(sys.argv[3]),
                            Path(sys.argv[4]))
    data = pickle.dumps(fig13_map(c, ratio, grid))
    with io.atomic_path(path) as tmp:
        tmp.write_bytes(data)


class _SecondProcess:
    """A Python process started with ``code`` and its arguments (when ``enabled``), and a
    folder of its own; on the way out (a context manager) the process is killed if still
    running, its pipes closed and the folder removed. ``proc`` is ``None`` when not
    ``enabled`` or when it could not start (the work is then done in this process)."""

    def __init__(self, enabled: bool, prefix: str) -> None:
        import tempfile

        self.proc: subprocess.Popen[Any] | None = None
        self.dir = Path(tempfile.mkdtemp(prefix=prefix)) if enabled else None

    def _start(self, code: str, *args: str, **popen: Any) -> None:
        """Start the process (if enabled): ``python -c code *args``."""
        if self.dir is not None and self.dir.is_dir():
            try:
                self.proc = subprocess.Popen([sys.executable, "-c", code, *args], **popen)
            except OSError:
                self._remove_dir()

    def _remove_dir(self) -> None:
        import shutil

        if self.dir is not None:
            shutil.rmtree(self.dir, ignore_errors=True)

    def __enter__(self) -> Any:
        return self

    def __exit__(self, *exc: Any) -> None:
        try:
            if self.proc is not None:
                if self.proc.poll() is None:
                    self.proc.kill()
                self.proc.wait()
                for stream in (self.proc.stdin, self.proc.stdout):
                    if stream is not None:
                        with contextlib.suppress(OSError):  # a pipe to a dead process
                            stream.close()
        finally:
            self._remove_dir()


class Ahead(_SecondProcess):
    """fig13's map (:func:`fig13_map`) made by a second process while fig1-fig12 are made,
    once :meth:`start` is called (when ``enabled``). From a cold kernel cache the 3-D
    kernels it needs are ~2/3 of what ``figures`` compiles (~14 s of CPU here): compiled
    there, on the other core, they leave the critical path. From a warm cache the process
    would cost more CPU (its imports, ~2 s) than it takes off this one (loading the kernels
    and computing, ~0.6 s), while the two cores are busy with the maps and the drawing: so
    :func:`make_figures` starts it only when numba starts compiling (:func:`_on_compile`).
    :meth:`result` waits for the map (at most :data:`AHEAD_WAIT`) and returns it, or
    ``None`` when the process was not started, could not start or failed: fig13 then makes
    it itself (the same map: the same function on the same inputs).

    Used as a context manager: on the way out the process is killed if still running and
    its folder removed.
    """

    def __init__(self, enabled: bool, c: float, ratio: float, grid: int) -> None:
        super().__init__(enabled, "tetherdyn-ahead-")
        self.file = None if self.dir is None else self.dir / "fig13.pickle"
        self.args = (repr(c), repr(ratio), str(grid), str(self.file))

    def start(self) -> None:
        """Start the process (once, and only when enabled)."""
        if self.proc is None:
            self._start(AHEAD, *self.args, stdin=subprocess.DEVNULL,
                        stdout=subprocess.DEVNULL, stderr=subprocess.DEVNULL)

    def result(self) -> Any:
        """The map, once the process has made it; ``None`` if it did not."""
        if self.proc is None:
            return None
        try:
            code = self.proc.wait(AHEAD_WAIT)
        except subprocess.TimeoutExpired:
            self.proc.kill()
            return None
        if code != 0 or not self.file.is_file():
            return None
        return pickle.loads(self.file.read_bytes())  # our own file, from our own process


def _on_compile(action: Callable[[], None], run: Callable[[], Any]) -> None:
    """``run()``, calling ``action()`` once as soon as numba starts compiling a kernel (its
    ``numba:compile`` event, which a kernel loaded from the cache does not raise)."""
    from numba.core import event

    class FirstCompile(event.Listener):
        fired = False

        def on_start(self, ev: Any) -> None:
            if not self.fired:
                self.fired = True
                action()

        def on_end(self, ev: Any) -> None:
            pass

    with event.install_listener("numba:compile", FirstCompile()):
        run()


def _save(fig: Any, path: Path, dpi: int, rc: dict[str, Any] | None = None) -> None:
    """Save ``fig`` to ``path`` atomically, under matplotlib settings ``rc`` (default this
    process's)."""
    from tetherdyn.plots import save

    with io.atomic_path(path) as tmp:
        save(fig, tmp, rc=rc, format=path.suffix[1:], dpi=dpi,
             metadata={"Creator": f"tetherdyn {__version__}"} if path.suffix != ".svg"
             else None)


#: What the drawing process runs (:class:`Drawer`).
DRAW_JOBS = "from tetherdyn.reports.figures import draw_jobs; draw_jobs()"
#: The answer of the drawing process for a job this process drew (:meth:`Drawer.wait`).
TAKEN = "taken"


def _claim(job: Path, by: str) -> Path | None:
    """Claim a job file for drawing (renamed to ``job.by``): the claimed path, or ``None``
    when the other process claimed it first (a rename is atomic)."""
    claimed = job.with_suffix(f".{by}")
    try:
        job.rename(claimed)
    except FileNotFoundError:
        return None
    return claimed


def _failure(e: Exception) -> str:
    """A drawing's error on one line, as :meth:`Drawer.wait` raises it."""
    return " ".join(f"{type(e).__name__}: {e}".split())


def draw_job(job: Path) -> None:
    """Draw one claimed job file, a pickled (figure, ((path, dpi), ...), rcParams): save the
    figure to each path under the parent's matplotlib settings when it was queued, and
    delete the file. Either process draws the unpickled copy under the same settings, so a
    figure is the same file whoever draws it."""
    fig, saves, rc = pickle.loads(job.read_bytes())  # our own job, from the parent
    job.unlink()
    for path, dpi in saves:
        _save(fig, Path(path), dpi, rc)


def draw_jobs() -> None:
    """The drawing process: read job files from stdin, one path a line; claim each
    (:func:`_claim`) and draw it (:func:`draw_job`), and answer one line, ``ok``,
    :data:`TAKEN` when the parent drew it itself, or the error. Ctrl-C is left to the
    parent, which stops it."""
    signal.signal(signal.SIGINT, signal.SIG_IGN)
    for line in sys.stdin:
        job = _claim(Path(line.rstrip("\n")), "drawing")
        if job is None:
            answer = TAKEN
        else:
            try:
                draw_job(job)
                answer = "ok"
            except Exception as e:  # the parent raises it
                answer = _failure(e)
        sys.stdout.write(answer + "\n")
        sys.stdout.flush()


class Drawer(_SecondProcess):
    """Saves figures, in a second process when ``enabled``: matplotlib draws on one core,
    so rasterising a figure (about half of a warm ``tetherdyn figures``) can overlap the
    computing and building of the next one. Each figure is pickled into a job file and
    drawn there (:func:`draw_jobs`), in order. :meth:`wait`, called once everything is
    computed, draws here the newest jobs the process has not reached (the two processes
    meet in the middle of the queue, each job claimed by one of them) and returns when
    every file is written; it raises the first error. Without ``enabled``, or when the
    process cannot start, it saves in this process; when the process dies, :meth:`wait`
    draws the jobs it had not claimed.

    Used as a context manager: on the way out the process is stopped and the job files
    removed (after :meth:`wait`, nothing is left writing into the staging folder).
    """

    def __init__(self, enabled: bool) -> None:
        super().__init__(enabled, "tetherdyn-draw-")
        self.queued: list[Path] = []
        self.here = 0
        """How many of the queued figures :meth:`wait` drew in this process."""
        self._start(DRAW_JOBS, stdin=subprocess.PIPE, stdout=subprocess.PIPE,
                    stderr=subprocess.DEVNULL, text=True)

    def save(self, fig: Any, saves: tuple[tuple[Path, int], ...]) -> None:
        """Save ``fig`` to each (path, dpi) of ``saves``, here or in the drawing process."""
        if self.proc is None:
            for path, dpi in saves:
                _save(fig, path, dpi)
            return
        from tetherdyn.plots import settings

        rc = settings()
        job = self.dir / f"{len(self.queued)}.pickle"
        job.write_bytes(pickle.dumps((fig, tuple((str(p), d) for p, d in saves), rc)))
        self.queued.append(job)
        assert self.proc.stdin is not None
        with contextlib.suppress(OSError):  # the process died: wait() draws its jobs here
            self.proc.stdin.write(f"{job}\n")
            self.proc.stdin.flush()

    def wait(self) -> None:
        """Draw here, newest first, the jobs the drawing process has not claimed (all of
        them if it died before claiming any); wait until every figure is saved; raise the
        first error of the drawing, or that the process stopped with a figure unsaved."""
        if self.proc is None:
            return
        assert self.proc.stdin is not None and self.proc.stdout is not None
        for job in reversed(self.queued):
            claimed = _claim(job, "here")
            if claimed is None:  # the process works in order: it has claimed the rest
                break
            self.here += 1
            try:
                draw_job(claimed)
            except Exception as e:  # as the drawing process reports it
                raise RuntimeError(f"drawing a figure failed: {_failure(e)}") from e
        with contextlib.suppress(OSError):  # a pipe to a dead process
            self.proc.stdin.close()
        answers = [line.strip() for line in self.proc.stdout]
        self.proc.wait()
        errors = [a for a in answers if a not in ("ok", TAKEN)]
        drawn = answers.count("ok") + self.here
        if errors or drawn < len(self.queued):
            raise RuntimeError("drawing a figure failed: " + (
                errors[0] if errors else f"the drawing process stopped (exit "
                f"{self.proc.returncode}) with {len(self.queued) - drawn} of "
                f"{len(self.queued)} figures unsaved"))


def make_figures(out: str | os.PathLike[str], *, fmt: str = "png", ratio: float = 10.0,  # noqa: PLR0913 (documented entry point; options keyword-only)
                 c: float = 0.3, dpi: int = 300, grid: int = 600,
                 ratios: tuple[float, ...] = DEFAULT_RATIOS, workers: int | None = None,
                 progress: Callable[[str, int, int], None] | None = None,
                 force: bool = False,
                 max_steps: float | None = limits.SIMULATE_MAX_STEPS,
                 ahead: bool = False) -> list[Written]:
    """Write fig1 ... fig13 and ``index.html`` into ``out``; return what was written.

    ``ratio`` is R for the map figures and Fig. 5, ``c`` the c~ of the phase portrait and of
    Fig. 5 (which needs c~ > 0 with R > 1), ``grid`` the map resolution (grid x grid). A
    non-empty ``out`` needs ``force``. ``max_steps`` caps the integrator steps of each
    trajectory. Every input is checked, and the work of every figure estimated and refused
    beyond the caps of :mod:`tetherdyn.core.limits`, before anything is written; the files are
    made in a temporary folder beside ``out`` and moved there at the end, so a failure
    leaves ``out`` as it was. ``ahead`` (the CLI's default) uses the second core: from a
    cold kernel cache a second process makes fig13's map meanwhile (:class:`Ahead`), and
    another draws each figure while the next is computed (:class:`Drawer`); the files are
    the same.
    """
    from tetherdyn.maps.inputs import make_spec, square_grid

    fmt = _checks.choice("--format", fmt, FORMATS)
    ratio = _checks.finite("--ratio", ratio)
    if ratio <= 1.0:
        raise ValueError(f"--ratio must be > 1 (a retrieval, R = L_i/L_f), got {ratio!r}")
    c = _checks.finite("--c", c)
    if c <= 0.0:
        raise ValueError(f"--c must be > 0 (a retrieval reel rate c~), got {c!r}")
    if isinstance(dpi, bool) or not isinstance(dpi, int) or not 50 <= dpi <= 1200:
        raise ValueError(f"--dpi must be an integer from 50 to 1200, got {dpi!r}")
    grid = _checks.points("map grid", grid)
    max_steps = limits.check_cap("max_steps", max_steps)
    _check_work(ratio, c, grid, ratios, max_steps)
    th, cs = square_grid(grid)
    for r in sorted({ratio, *ratios}):
        make_spec(th, cs, r)  # every map's inputs, before anything is written
    names = [f"{n}.{fmt}" for n in TITLES] + ["index.html"]
    if fmt == "pdf":
        names += [f"{n}.preview.png" for n in TITLES]
    check_out_dir(out, force=force, names=tuple(names))
    with (io.staging_dir(out) as out_dir, Ahead(ahead, c, ratio, grid) as helper,
          Drawer(ahead) as drawer):
        job = _Job(fmt, ratio, c, dpi, th, cs, ratios, workers, max_steps)
        written = _make_figures(out_dir, job, progress=progress, helper=helper,
                                drawer=drawer)
        drawer.wait()
        return written


def _make_figures(out_dir: Path, job: _Job, *,
                  progress: Callable[[str, int, int], None] | None = None,
                  helper: Ahead | None = None,
                  drawer: Drawer | None = None) -> list[Written]:
    """Make every figure of ``job`` in turn (the steps below, in the order of
    :data:`TITLES`) and the index into ``out_dir``; what was written."""
    from tetherdyn.maps.block import load_kernels
    from tetherdyn.maps.inputs import make_spec

    em = _Emitter(out_dir, job.fmt, job.dpi, progress, drawer)
    em.step("kernels (compiled on a first run)")
    if helper is not None and helper.dir is not None:
        # the planar map's kernels, needed by the maps anyway: if numba compiles them, the
        # cache is cold and fig13's map is made meanwhile by the other process (without
        # one, the maps load them: a job that fails before them never does)
        spec = make_spec(job.th[:2], job.cs[-1:], job.ratio)
        _on_compile(helper.start, lambda: load_kernels(spec))
    br = _fig1_to_4(em, job)
    runs, eqs = _fig5_reel_in(em, job)
    _fig6_to_8_maps(em, job)
    _fig9_10(em, job, br, runs)
    _fig11_fidelity(em, job, runs)
    _fig12_out_of_plane(em)
    _fig13_phi_map(em, job, eqs, helper)
    em.step("index")
    write_index(out_dir, em.written, {"format": job.fmt, "dpi": job.dpi, "R": job.ratio,
                                      "c̃": job.c})
    return em.written


@dataclass(frozen=True)
class _Job:
    """The inputs of a figures job as :func:`make_figures` checked them: the format, R and
    c~, the dpi, the map's grid (theta0 and c~ axes), the ratios of fig8, the map workers
    and the cap on each trajectory's steps."""

    fmt: str
    ratio: float
    c: float
    dpi: int
    th: np.ndarray
    cs: np.ndarray
    ratios: tuple[float, ...]
    workers: int | None
    max_steps: float | None


class _Emitter:
    """Counts the job's steps for ``progress`` and saves each figure (by ``drawer``, else
    here) as ``name.fmt`` (and its PNG preview for a PDF), collecting what was written."""

    #: The steps a job reports: the kernels, fig1 ... fig13, the maps and the index.
    STEPS = 16

    def __init__(self, out_dir: Path, fmt: str, dpi: int,
                 progress: Callable[[str, int, int], None] | None,
                 drawer: Drawer | None) -> None:
        self.out_dir, self.fmt, self.dpi = out_dir, fmt, dpi
        self.progress, self.drawer = progress, drawer
        self.written: list[Written] = []
        self.k = 0

    def step(self, label: str) -> None:
        """The next step starts: tell ``progress``."""
        self.k += 1
        if self.progress:
            self.progress(label, self.k, self.STEPS)

    def emit(self, name: str, fig: Any, caption: str, params: dict[str, Any]) -> None:
        """Save figure ``name`` and note it, its caption and parameters for the index."""
        path = self.out_dir / f"{name}.{self.fmt}"
        saves = [(path, self.dpi)]
        preview = path
        if self.fmt == "pdf":  # a browser shows no PDF in an <img>: a PNG preview beside it
            preview = self.out_dir / f"{name}.preview.png"
            saves.append((preview, min(self.dpi, PREVIEW_DPI)))
        (self.drawer or Drawer(False)).save(fig, tuple(saves))
        self.written.append(Written(name, path.name, caption, params,
                                    TITLES.get(name, name), preview.name))


def _fig1_to_4(em: _Emitter, job: _Job) -> Any:
    """Figures 1 to 4: the model, the branches, their discriminant, the phase portrait;
    the branches (drawn again by fig9)."""
    from tetherdyn import plots
    from tetherdyn.core.equilibria import branches
    from tetherdyn.dynamics.portrait import phase_portrait

    c = job.c
    em.step("fig1 model")
    em.emit("fig1_model", plots.plot_model(),
            "The planar dumbbell (note Fig. 1): two point masses mₐ, m_b on a massless rigid "
            "tether of length L; θ is measured from the local vertical, positive toward "
            "the orbital motion; the centre of mass is on a circular orbit of rate Ω.",
            {"θ drawn": "0.5 rad"})

    em.step("fig2 bifurcation")
    br = branches(np.linspace(-0.75, 0.75, 1501))
    em.emit("fig2_bifurcation", plots.plot_bifurcation(br),
            "Equilibrium angle x₁* = ½ asin(4c̃/3) (lower) and π/2 − x₁* (upper) against "
            "c̃ (note Fig. 2). Line style shows the true type from trace and determinant: the "
            "lower branch is an unstable focus for retrieval (c̃ > 0), a stable focus for "
            "deployment, a node for |c̃| > 0.7376; the upper branch (the note's 'nodal') is a "
            "saddle for every c̃. The branches merge in a saddle-node at |c̃| = 3/4 and do not "
            "exist beyond.", {"c̃ samples": "1501 on [−0.75, 0.75]"})

    em.step("fig3 discriminant")
    em.emit("fig3_discriminant", plots.plot_discriminant(br),
            "Discriminant c̃² − 3 cos 2x₁* of both branches (note Fig. 3): negative (complex "
            "eigenvalues, focus) on the lower branch except for |c̃| > 0.7376, the root of "
            "c̃⁴ + 16c̃² − 9 = 0; positive (real eigenvalues) on the upper branch.",
            {"c̃ samples": "1501 on [−0.75, 0.75]"})

    em.step("fig4 phase portrait")
    pp = phase_portrait(c)
    no_eq = "" if pp.equilibria else (
        f" There are no equilibria at c̃ = {c:g} (|c̃| > 3/4): every trajectory spins.")
    em.emit("fig4_phase_portrait", plots.plot_phase_portrait(pp),
            f"Phase portrait of the reel-in equations at c̃ = {c:g} (note Fig. 4): "
            "streamlines of the vector field, the nullclines x₂ = 0 and "
            "x₂ = (3/(4c̃)) sin 2x₁ − 1, equilibria by type, and sample trajectories of "
            f"duration τ = {pp.duration:g} from rest." + no_eq,
            {"c̃": c, "trajectory duration τ": pp.duration, "integrator": "DOP853 rtol 1e-10"})
    return br


def _fig5_reel_in(em: _Emitter, job: _Job) -> tuple[Any, Any]:
    """Figure 5, the reel-in runs from near the lower equilibrium; the runs (fig10, fig11)
    and the equilibria at the job's reel rate (fig13)."""
    from tetherdyn import plots
    from tetherdyn.core.equilibria import equilibria
    from tetherdyn.dynamics.portrait import reel_in_runs

    c, ratio, max_steps = job.c, job.ratio, job.max_steps
    em.step("fig5 reel-in")
    runs = reel_in_runs(c, ratio, max_steps=max_steps)
    amps = ", ".join("spins" if r.amplitude is None else f"{r.amplitude:.4f} rad"
                     for r in runs)
    eqs = equilibria(c)
    start = (f"near the lower equilibrium x₁* = {eqs[0].theta:.4f} rad" if eqs else
             "near π/4 (no equilibria exist at this c̃)")
    em.emit("fig5_reel_in", plots.plot_reel_in(runs),
            f"Trajectories that start at rest {start}, reel in at c̃ = {c:g} to R = {ratio:g} "
            f"(τᵣ = {runs[0].tau_reel:.3f}), then hold the length: phase plane (reel-in "
            "solid, hold dashed) and θ(τ) with the end of the reel-in marked. After the "
            f"reel-in they librate about the local vertical; final amplitudes: {amps}. (The "
            "note's caption for its Fig. 5 repeats that of Fig. 3 by mistake.)",
            {"c̃": c, "R": ratio, "hold τ": runs[0].hold, "integrator": "DOP853 rtol 1e-10"})
    return runs, eqs


def _fig6_to_8_maps(em: _Emitter, job: _Job) -> None:
    """The maps of every ratio, then figures 6 to 8: the map, its amplitudes, the map of
    each ratio."""
    from tetherdyn import plots
    from tetherdyn.maps.api import retrieval_map

    ratio, ratios, th, cs, workers = job.ratio, job.ratios, job.th, job.cs, job.workers
    grid = th.size
    em.step("maps")
    maps = {}
    for r in sorted({ratio, *ratios}):
        maps[r] = retrieval_map(th, cs, r, workers=workers)
    ds = maps[ratio]
    map_params = {"R": ratio, "grid (c̃ × θ₀)": f"{grid} × {grid}",
                  "c̃": f"({0.75 / grid:.5g} .. 0.75]", "θ₀": "[−π/2, π/2] rad",
                  "θ′₀": 0.0, "criterion": "energy (E < 3/2 oscillates)",
                  "fast step": ds.attrs["step"], "reference": "DOP853 rtol 1e-12",
                  "rechecked": ds.attrs["rechecked"], "changed": ds.attrs["changed"]}

    em.step("fig6 map")
    frac = float(np.mean(ds["state"].values == 0))
    em.emit("fig6_map", plots.plot_map(ds),
            f"(θ₀, c̃) pairs that end oscillating (black) or spinning (white) after a reel-in "
            f"to R = {ratio:g} from rest (note Fig. 6); {100 * frac:.1f} % of the square "
            "oscillate. White line: lower equilibrium; dashed grey: upper equilibrium "
            "(saddle). The note does not state its R; the map changes strongly with it "
            "(see fig8).", map_params)

    em.step("fig7 amplitude")
    em.emit("fig7_amplitude_map", plots.plot_amplitude_map(ds),
            f"Libration amplitude after the reel-in (rad) over the same map (R = {ratio:g}); "
            "spinning cells are grey. Starting on the lower equilibrium gives amplitude x₁*.",
            map_params)

    em.step("fig8 ratios")
    panel = [maps[r] for r in ratios]
    fracs = ", ".join(f"R = {r:g}: {100 * float(np.mean(maps[r]['state'].values == 0)):.1f} %"
                      for r in ratios)
    em.emit("fig8_map_ratios", plots.plot_map_panels(panel),
            f"The map for several length ratios side by side; oscillating share: {fracs}.",
            {**map_params, "R": ", ".join(f"{r:g}" for r in ratios)})


def _fig9_10(em: _Emitter, job: _Job, br: Any, runs: Any) -> None:
    """Figures 9 and 10: the eigenvalues of the branches, the tension of the fig5 runs."""
    from tetherdyn import plots

    c, ratio = job.c, job.ratio
    em.step("fig9 eigenvalues")
    em.emit("fig9_eigenvalues", plots.plot_eigenvalues(br),
            "Real and imaginary parts of both eigenvalues c̃ ± √(c̃² − 3 cos 2x₁*) of both "
            "branches against c̃: the lower branch has real part c̃ (unstable for retrieval) "
            "and a complex pair until |c̃| = 0.7376; the upper branch has one positive and one "
            "negative real eigenvalue (a saddle).", {"c̃ samples": "1501 on [−0.75, 0.75]"})

    em.step("fig10 tension")
    slack = [r for r in runs if r.slack]
    em.emit("fig10_tension", plots.plot_tension(runs),
            f"Nondimensional tension T/(m̄ Ω² Lᵢ) against τ for the fig5 runs; "
            f"minimum {min(r.tension_min for r in runs):.4f}; "
            + (f"{len(slack)} run(s) go slack (shaded)." if slack else "no run goes slack."),
            {"c̃": c, "R": ratio})


def _fig11_fidelity(em: _Emitter, job: _Job, runs: Any) -> None:
    """Figure 11: the dumbbell against the inertial two-mass model on the fig5 manoeuvre."""
    c, ratio, max_steps = job.c, job.ratio, job.max_steps
    em.step("fig11 fidelity")
    from tetherdyn.fidelity import Manoeuvre
    from tetherdyn.fidelity.compare import compare
    from tetherdyn.plots.fidelity import plot_fidelity_panels

    th0 = runs[2].theta0
    cases, diffs = [], []
    for length in (20e3, 100e3):
        man = Manoeuvre(altitude=300e3, mass_a=1e5, mass_b=500.0, length_initial=length,
                        ratio=ratio, c=c, theta0=th0)
        # the inertial model takes ~1.6 x the dumbbell's steps (100 per orbit, 10 per tau)
        summary, red, hi = compare(man, max_steps=None if max_steps is None else
                                   2 * max_steps)
        diffs.append(f"{length / 1e3:g} km: {summary['max_theta_difference']:.2e} rad")
        cases.append((rf"$L_i$ = {length / 1e3:g} km ($L_i/r_0$ = "
                      f"{summary['length_over_radius']:.4f})",
                      red, hi))
    em.emit("fig11_fidelity", plot_fidelity_panels(cases),
            "θ(τ) of the planar dumbbell and of the inertial two-mass model (exact "
            "inverse-square gravity, free centre of mass) on the fig5 manoeuvre with "
            f"θ₀ = {th0:.4f} rad, for 20 km and 100 km tethers at 300 km altitude "
            "(masses 1e5 kg and 500 kg). Largest θ difference during the reel-in: "
            + "; ".join(diffs) + ". The dumbbell's error grows in proportion to L/r₀.",
            {"c̃": c, "R": ratio, "orbit": "300 km circular", "integrator": "DOP853 rtol 1e-12"})


def _fig12_out_of_plane(em: _Emitter) -> None:
    """Figure 12: the out-of-plane amplification by the reel-in."""
    from tetherdyn.dynamics.amplification import amplification
    from tetherdyn.plots.spatial import plot_amplification

    em.step("fig12 out of plane")
    amp = amplification(list(FIG12_C), list(FIG12_RATIOS))
    em.emit("fig12_out_of_plane", plot_amplification(amp),
            "Out-of-plane amplitude (max |φ| over a hold of τ = π after the reel-in) over the "
            f"start φ₀ = {amp.phi0:.4g} rad, for starts at rest on the lower "
            "equilibrium, against R for several c̃ (3-D dumbbell, unit-vector integrator). "
            "Dashed: the linearisation φ″ − 2c̃ φ′ + (1 + 3 cos² x₁*) φ = 0, whose "
            "envelope grows by exp(c̃ τᵣ) = R whatever c̃ is. Largest factor measured: "
            f"{float(np.nanmax(amp.factor)):.1f}.",
            {"φ₀": f"{amp.phi0:.4g} rad", "hold τ": "π",
             "integrator": "DOP853 rtol 1e-10"})


def _fig13_phi_map(em: _Emitter, job: _Job, eqs: Any, helper: Ahead | None) -> None:
    """Figure 13: the 3-D map over the in-plane and out-of-plane starts (made meanwhile by
    ``helper`` when it was started, else here)."""
    from tetherdyn.plots.spatial import plot_phi_map

    c, ratio = job.c, job.ratio
    em.step("fig13 theta0-phi0 map")
    pm = None if helper is None else helper.result()
    if pm is None:
        pm = fig13_map(c, ratio, job.th.size)
    x1 = eqs[0].theta if eqs else None
    em.emit("fig13_theta0_phi0_map", plot_phi_map(pm, x1),
            f"Starts (θ₀, φ₀) at rest that end oscillating (black), spinning (white) or "
            f"undetermined (grey: E₃ ≥ 3/2 with no passage of θ through ±π/2 within the "
            f"hold of τ = {pm.attrs['hold'] / math.pi:g}π) after a reel-in at c̃ = {c:g} to "
            f"R = {ratio:g} (3-D dumbbell; the φ₀ = 0 row is the planar map's). Star: the "
            "recommended start, the lower equilibrium at rest in the plane. The out-of-plane "
            "error grows about R-fold too, so the tolerable φ₀ shrinks like 1/R; "
            f"{100 * pm.attrs['undetermined_fraction']:.2f} % of the cells are undetermined.",
            {"c̃": c, "R": ratio, "grid (φ₀ × θ₀)": f"{pm.sizes['phi0']} × "
                                                    f"{pm.sizes['theta0']}",
             "hold τ": f"{pm.attrs['hold'] / math.pi:g}π", "integrator": "SRKN splitting on "
             "the sphere, step 0.2, accuracy pass to DOP853 rtol 1e-12"})


def _check_work(ratio: float, c: float, grid: int, ratios: tuple[float, ...],
                max_steps: float | None) -> None:
    """Refuse, before anything is written, figures whose work is beyond the caps."""
    from tetherdyn.dynamics.portrait import FIG5_HOLD
    from tetherdyn.dynamics.segments import estimate_steps
    from tetherdyn.maps.inputs import make_sweep, square_grid, work_steps

    _checks.reel_in(c, ratio)
    limits.refuse(f"fig5 (c~ = {c:g}, R = {ratio:g}, tau_r = {math.log(ratio) / c:.4g})",
                  estimate_steps(c, ratio, 0.0, FIG5_HOLD), max_steps)
    th, cs = square_grid(grid)
    est = work_steps(make_sweep(th, cs, sorted({ratio, *ratios}), max_steps=None))
    if est > limits.MAP_MAX_STEPS:
        raise limits.WorkLimitError(
            f"the maps at --grid {grid} need about {est:.3g} fast-pass cell-steps, more than "
            f"the cap of {limits.MAP_MAX_STEPS:.3g}; lower --grid")


def _shown(value: Any) -> str:
    """A parameter as the index shows it: numbers rounded (4 significant figures)."""
    from tetherdyn.mission.units import format_quantity

    if isinstance(value, (int, float)) and not isinstance(value, bool):
        return format_quantity(value, "")
    return str(value)


def write_index(out_dir: Path, written: list[Written], common: dict[str, Any]) -> Path:
    """An HTML page of every figure: a table of contents, then each figure (or its PNG
    preview) with its title, caption and parameters (numbers rounded), from the Jinja2
    template ``reports/templates/figures_index.html.j2``."""
    from .rendering import environment

    figures = [{"name": w.name, "title": w.title or TITLES.get(w.name, w.name),
                "file": w.file, "preview": w.preview or w.file, "caption": w.caption,
                "params": [(str(k), _shown(v)) for k, v in w.params.items()]}
               for w in written]
    page = environment().get_template("figures_index.html.j2").render(
        version=__version__, created=time.strftime("%Y-%m-%d %H:%M UTC", time.gmtime()),
        common=[(str(k), _shown(v)) for k, v in common.items()], figures=figures)
    path = out_dir / "index.html"
    with io.atomic_path(path) as tmp:
        tmp.write_text(page, encoding="utf-8")
    return path
