"""Figures: every file in every format, what they contain, and bad input."""

import math

import numpy as np
import pytest
from conftest import assert_one_error_line

import tetherdyn as td
from tetherdyn import plots
from tetherdyn.core.equilibria import branches
from tetherdyn.reports.figures import _save, make_figures

NAMES = ["fig1_model", "fig2_bifurcation", "fig3_discriminant", "fig4_phase_portrait",
         "fig5_reel_in", "fig6_map", "fig7_amplitude_map", "fig8_map_ratios",
         "fig9_eigenvalues", "fig10_tension", "fig11_fidelity", "fig12_out_of_plane",
         "fig13_theta0_phi0_map"]
MAGIC = {"png": b"\x89PNG\r\n\x1a\n", "pdf": b"%PDF-", "svg": b"<?xml"}


@pytest.mark.parametrize("fmt", ["png", pytest.param("pdf", marks=pytest.mark.slow),
                                 pytest.param("svg", marks=pytest.mark.slow)])
def test_every_figure_in_every_format(tmp_path, fmt):
    """The whole job (~3 s a format): png by default, pdf and svg in the slow run; the fast
    check of those two writers is test_pdf_and_svg_writers."""
    written = make_figures(tmp_path, fmt=fmt, grid=16, dpi=60)  # 16: half the time of 48
    assert [w.name for w in written] == NAMES
    for name in NAMES:
        data = (tmp_path / f"{name}.{fmt}").read_bytes()
        assert data.startswith(MAGIC[fmt]) and len(data) > 5000, name
    index = (tmp_path / "index.html").read_text()
    for name in NAMES:
        assert f'id="{name}"' in index
    assert '<tr><td>R</td><td class="num">10</td></tr>' in index and td.__version__ in index
    shown = "preview.png" if fmt == "pdf" else fmt  # a browser shows no PDF in an <img>
    for name in NAMES:
        assert f'src="{name}.{shown}"' in index, name
        assert (tmp_path / f"{name}.{shown}").is_file()
    assert not [p for p in tmp_path.iterdir() if p.name.startswith(".")]


@pytest.mark.parametrize("fmt", ["pdf", "svg"])
def test_pdf_and_svg_writers(tmp_path, fmt):
    """The figure writer in the two vector formats (one figure; all eleven in the slow run)."""
    path = tmp_path / f"fig1_model.{fmt}"
    _save(plots.plot_model(), path, dpi=60)
    data = path.read_bytes()
    assert data.startswith(MAGIC[fmt]) and len(data) > 1000
    if fmt == "svg":
        assert b"<svg" in data[:2000]
    assert [p.name for p in tmp_path.iterdir()] == [path.name]  # no temporary left


def test_bifurcation_lines_match_closed_form():
    br = branches(np.linspace(-0.75, 0.75, 301))
    fig = plots.plot_bifurcation(br)
    ax = fig.axes[0]
    checked = 0
    for line in ax.get_lines():
        label = line.get_label()
        x, y = (np.asarray(v, float) for v in line.get_data())
        if label.startswith("lower") and x.size > 2:
            assert np.allclose(y, 0.5 * np.arcsin(4 * x / 3), atol=1e-12)
            checked += 1
        elif label.startswith("upper") and x.size > 2:
            assert np.allclose(y, np.sign(x) * math.pi / 2 - 0.5 * np.arcsin(4 * x / 3),
                               atol=1e-12)
            checked += 1
    assert checked >= 3
    assert "reel rate" in ax.get_xlabel() and "rad" in ax.get_ylabel()
    assert ax.get_legend() is not None


def test_map_black_fraction_matches_data():
    th = np.linspace(-math.pi / 2, math.pi / 2, 50)
    ds = td.retrieval_map(th, np.linspace(0.015, 0.75, 50), 10.0)
    fig = plots.plot_map(ds)
    ax = fig.axes[0]
    (im,) = ax.get_images()
    drawn = np.asarray(im.get_array())
    assert drawn.mean() == pytest.approx(float((ds["state"] == 0).mean()), abs=1e-15)
    assert "R = L_i/L_f = 10" in ax.get_title().replace("$", "")
    assert ax.get_xlabel() and ax.get_ylabel() and ax.get_legend() is not None


def test_phase_portrait_without_equilibria_says_so():
    from tetherdyn.dynamics.portrait import phase_portrait

    fig = plots.plot_phase_portrait(phase_portrait(0.9))
    texts = [t.get_text() for t in fig.axes[0].texts]
    assert any("no equilibria" in t for t in texts)


@pytest.mark.slow
def test_figures_job_without_equilibria_says_so(tmp_path):
    written = make_figures(tmp_path, c=0.9, grid=24, dpi=50)
    assert "no equilibria" in written[3].caption


def test_figures_unwritable_out(tmp_path, run_cli):
    blocker = tmp_path / "afile"
    blocker.write_text("x")
    p = run_cli("figures", "--out", blocker / "sub", "--quiet")
    assert_one_error_line(p, "")
    p = run_cli("figures", "--out", "/proc/tetherdyn-figures", "--quiet")
    assert_one_error_line(p, "not writable")


def test_plot_map_of_a_sweep_slice_takes_R_and_omega0_from_its_coordinates():
    import numpy as np

    import tetherdyn as td
    from tetherdyn.plots.maps import plot_map

    ds = td.sweep(np.linspace(-1.5, 1.5, 8), np.linspace(0.1, 0.7, 4), [5.0, 10.0], [0.0, 0.1])
    title = plot_map(ds.isel(ratio=1, omega0=1)).axes[0].get_title()
    assert "R = L_i/L_f = 10" in title and "= 0.1" in title


# ------------------------------------------------- the 3-D figures' data made ahead
def test_the_process_ahead_is_killed_on_the_way_out():
    """The second process never outlives the figures (here: left while still importing),
    and its folder goes with it."""
    import signal

    from tetherdyn.reports.figures import Ahead

    with Ahead(False, 0.3, 10.0, 16) as none:
        assert none.proc is None and none.result() is None
    with Ahead(True, 0.3, 10.0, 16) as helper:
        assert helper.proc is None  # not started yet
        helper.start()
        assert helper.proc is not None and helper.proc.poll() is None
        folder = helper.dir
    assert helper.proc.returncode == -signal.SIGKILL
    assert not folder.exists()


@pytest.mark.slow
def test_the_map_made_ahead_is_the_map_made_here():
    """What the second process hands over (pickled through a file) is fig13's map as this
    process computes it, to the bit; a process not started or failed hands over nothing,
    and fig13 then makes its map itself."""
    import xarray as xr

    from tetherdyn.reports.figures import Ahead, fig13_map

    with Ahead(True, 0.3, 10.0, 16) as helper:
        assert helper.result() is None  # not started: nothing
        helper.start()
        there = helper.result()
    here = fig13_map(0.3, 10.0, 16)
    made = ("created", "history", "seconds")  # when and how long: the process's own
    xr.testing.assert_identical(there.drop_attrs(), here.drop_attrs())
    assert ({k: v for k, v in there.attrs.items() if k not in made}
            == {k: v for k, v in here.attrs.items() if k not in made})
    assert there.sizes == {"phi0": 5, "theta0": 9}
    with Ahead(True, 0.3, float("nan"), 16) as failed:  # R = NaN: refused there
        failed.start()
        assert failed.result() is None


def test_the_process_ahead_starts_only_when_numba_compiles():
    """From a warm cache the second process would cost more CPU than it saves: it is
    started at numba's first compile (a kernel loaded from the cache raises no event),
    once however many kernels compile."""
    import numba

    from tetherdyn.reports.figures import _on_compile

    @numba.njit
    def twice(x):
        return 2 * x

    @numba.njit
    def thrice(x):
        return 3 * twice(x)

    calls = []
    _on_compile(lambda: calls.append(1), lambda: thrice(2.0))  # compiles both
    assert calls == [1]
    _on_compile(lambda: calls.append(2), lambda: thrice(3.0))  # compiled: no event
    assert calls == [1]


def test_a_claimed_job_cannot_be_claimed_again(tmp_path):
    from tetherdyn.reports.figures import _claim

    job = tmp_path / "0.pickle"
    job.write_bytes(b"x")
    first = _claim(job, "here")
    assert first == tmp_path / "0.here" and first.read_bytes() == b"x"
    assert _claim(job, "drawing") is None and not job.exists()


@pytest.mark.slow  # ~2 s, most of it waiting for the second process to start
def test_jobs_the_drawing_process_has_not_reached_are_drawn_here(tmp_path):
    """:meth:`Drawer.wait` draws, newest first, the jobs the second process has not claimed:
    queued while it is still starting (it imports for ~0.3-1 s), the newest is drawn here
    (the process may reach the older one meanwhile), and either way the files are those
    of a plain save."""
    from tetherdyn.reports.figures import Drawer

    figs = [plots.plot_model(), plots.plot_bifurcation(branches(np.linspace(-0.7, 0.7, 41)))]
    with Drawer(True) as drawer:
        for k, fig in enumerate(figs):
            drawer.save(fig, ((tmp_path / f"{k}.png", 50),))
        drawer.wait()
        jobs = drawer.dir
        assert drawer.proc.returncode == 0 and 1 <= drawer.here <= len(figs)
    for k, fig in enumerate(figs):
        _save(fig, tmp_path / f"ref{k}.png", 50)
        assert (tmp_path / f"{k}.png").read_bytes() == (tmp_path / f"ref{k}.png").read_bytes()
    assert not jobs.exists()


@pytest.mark.slow  # ~2.8 s of a second process; the figures job draws there in every run
def test_the_drawing_process_writes_the_same_bytes_as_this_one(tmp_path):
    """A figure drawn by the second process (``figures`` overlaps drawing with computing)
    is the same file as one saved here: the figure travels pickled (its angle ticks
    included) and the style's crop is applied wherever it is saved. The reference is a
    plain in-process save; PNG has no timestamp, so the bytes must be equal."""
    from tetherdyn.reports.figures import Drawer

    br = branches(np.linspace(-0.75, 0.75, 101))
    fig = plots.plot_bifurcation(br)  # angle axis: the AngleLocator must pickle
    here = tmp_path / "here.png"
    there = (tmp_path / "there.png", 60), (tmp_path / "there_hi.png", 90)
    with Drawer(True) as drawer:
        assert drawer.proc is not None
        drawer.save(fig, there)  # pickled now, undrawn, as in the job
        _save(fig, here, 60)
        drawer.wait()
        jobs = drawer.dir
    assert (tmp_path / "there.png").read_bytes() == here.read_bytes()
    assert (tmp_path / "there_hi.png").read_bytes() != here.read_bytes()  # 90 dpi: bigger
    assert not jobs.exists()  # the job files are gone


def test_a_drawing_process_that_died_leaves_its_jobs_to_this_one(tmp_path):
    """A drawing process killed before any job (out of memory, a crash at start): saving
    does not fail on its closed pipe, :meth:`Drawer.wait` draws every job here, and its
    folder goes on the way out."""
    import signal

    from tetherdyn.reports.figures import Drawer

    with Drawer(True) as drawer:
        drawer.proc.send_signal(signal.SIGKILL)
        drawer.proc.wait()
        for k in range(2):
            drawer.save(plots.plot_model(), ((tmp_path / f"{k}.png", 50),))
        drawer.wait()
        assert drawer.here == 2
        folder = drawer.dir
    assert (tmp_path / "0.png").is_file() and (tmp_path / "1.png").is_file()
    assert not folder.exists()


@pytest.mark.slow  # ~2 s: waits for the second process to start and draw
def test_the_drawing_process_draws_under_the_settings_of_this_one(tmp_path):
    """A caller's matplotlib settings reach the figures the second process draws: each job
    carries them (a yellow face colour here, white by default)."""
    import time

    import matplotlib
    from PIL import Image

    from tetherdyn.reports.figures import Drawer

    with matplotlib.rc_context({"savefig.facecolor": "yellow"}), Drawer(True) as drawer:
        drawer.save(plots.plot_model(), ((tmp_path / "there.png", 50),))
        job = drawer.queued[0]
        deadline = time.monotonic() + 60
        while job.exists() and time.monotonic() < deadline:  # claimed by the process
            time.sleep(0.02)
        drawer.wait()
        assert drawer.here == 0
    assert Image.open(tmp_path / "there.png").convert("RGB").getpixel((0, 0)) == (255, 255, 0)


def test_a_failed_drawing_is_an_error_that_names_its_cause(tmp_path):
    from tetherdyn.reports.figures import Drawer

    fig = plots.plot_model()
    with Drawer(True) as drawer, pytest.raises(RuntimeError, match="FileNotFoundError"):
        drawer.save(fig, ((tmp_path / "no" / "such" / "dir" / "f.png", 50),))
        drawer.wait()


@pytest.mark.slow
def test_figures_drawn_in_a_second_process_are_the_files_drawn_in_this_one(tmp_path):
    """The whole job both ways (``ahead``: the CLI's default): the same PNG bytes."""
    made = {}
    for ahead in (False, True):
        out = tmp_path / str(ahead)
        make_figures(out, grid=16, dpi=60, ahead=ahead)
        made[ahead] = {p.name: p.read_bytes() for p in out.iterdir() if p.suffix == ".png"}
    assert sorted(made[True]) == sorted(f"{n}.png" for n in NAMES)
    assert [n for n in made[False] if made[False][n] != made[True][n]] == []
