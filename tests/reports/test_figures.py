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


# ----------------------------------------------------------- fig13's kernels compiled ahead
def test_compile_ahead_process_is_killed_on_the_way_out():
    """The second process never outlives the figures (here: left while still importing)."""
    import signal

    from tetherdyn.reports.figures import compile_ahead

    with compile_ahead(False) as none:
        assert none is None
    with compile_ahead(True) as proc:
        assert proc is not None and proc.poll() is None
    assert proc.returncode == -signal.SIGKILL


COMPILED = """
import sys, numpy as np
from numba.core import event
names = []
class Record(event.Listener):
    def on_start(self, ev):
        names.append(ev.data["dispatcher"].py_func.__qualname__)
    def on_end(self, ev):
        pass
event.register("numba:compile", Record())
from tetherdyn.reports.figures import PHI_MAP_HALF_WIDTH, PHI_MAP_END_ANGLE
from tetherdyn.maps.spatial import phi_map
x1 = 0.5 * np.arcsin(4 * 0.3 / 3)
phi_map(np.linspace(x1 - PHI_MAP_HALF_WIDTH, x1 + PHI_MAP_HALF_WIDTH, 41),
        np.linspace(0.0, PHI_MAP_END_ANGLE / 10.0, 21), 0.3, 10.0)
print(" ".join(names))
"""


@pytest.mark.slow
def test_compile_ahead_compiles_what_fig13_needs(tmp_path):
    """After :func:`compile_fig13` (run as the second process runs it, from an empty numba
    cache), fig13's own map in a fresh process compiles nothing of the 3-D engine: every
    kernel it calls is loaded from the cache. Fast sibling: the kill test above."""
    import os
    import subprocess
    import sys

    from tetherdyn.reports.figures import COMPILE_AHEAD

    env = {**os.environ, "NUMBA_CACHE_DIR": str(tmp_path / "cache")}
    subprocess.run([sys.executable, "-c", COMPILE_AHEAD], env=env, check=True, timeout=600)
    out = subprocess.run([sys.executable, "-c", COMPILED], env=env, check=True, timeout=600,
                         capture_output=True, text=True).stdout.split()
    assert not [n for n in out if "3d" in n or n in ("fast_groups", "fast_group",
                                                      "reference_cells", "cell")], out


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
