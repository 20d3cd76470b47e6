"""Figures: every file in every format, what they contain, and bad input."""

import math
import subprocess
import sys

import numpy as np
import pytest

import tetherdyn as td
from tetherdyn import plots
from tetherdyn.equilibria import branches
from tetherdyn.figures import make_figures

NAMES = ["fig1_model", "fig2_bifurcation", "fig3_discriminant", "fig4_phase_portrait",
         "fig5_reel_in", "fig6_map", "fig7_amplitude_map", "fig8_map_ratios",
         "fig9_eigenvalues", "fig10_tension", "fig11_fidelity", "fig12_out_of_plane"]
MAGIC = {"png": b"\x89PNG\r\n\x1a\n", "pdf": b"%PDF-", "svg": b"<?xml"}


@pytest.mark.parametrize("fmt", ["png", "pdf", "svg"])
def test_every_figure_in_every_format(tmp_path, fmt):
    written = make_figures(tmp_path, fmt=fmt, grid=48, dpi=60)
    assert [w.name for w in written] == NAMES
    for name in NAMES:
        data = (tmp_path / f"{name}.{fmt}").read_bytes()
        assert data.startswith(MAGIC[fmt]) and len(data) > 5000, name
    index = (tmp_path / "index.html").read_text()
    for name in NAMES:
        assert f'id="{name}"' in index
    assert "R</b>: 10" in index and td.__version__ in index
    assert not [p for p in tmp_path.iterdir() if p.name.startswith(".")]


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


def test_phase_portrait_without_equilibria_says_so(tmp_path):
    from tetherdyn.phase import phase_portrait

    fig = plots.plot_phase_portrait(phase_portrait(0.9))
    texts = [t.get_text() for t in fig.axes[0].texts]
    assert any("no equilibria" in t for t in texts)
    written = make_figures(tmp_path, c=0.9, grid=24, dpi=50)
    assert "no equilibria" in written[3].caption


def run(*args):
    return subprocess.run([sys.executable, "-m", "tetherdyn", *args], capture_output=True,
                          text=True, timeout=300)


@pytest.mark.parametrize(
    ("args", "needle"),
    [(["--ratio", "0"], "--ratio"), (["--ratio", "0.5"], "--ratio"), (["--c", "-0.2"], "--c"),
     (["--format", "gif"], "--format"), (["--dpi", "5"], "--dpi")],
)
def test_figures_bad_input(tmp_path, args, needle):
    p = run("figures", "--out", str(tmp_path / "f"), "--quiet", *args)
    assert p.returncode == 2 and p.stderr.startswith("error:") and needle in p.stderr
    assert not (tmp_path / "f").exists()


def test_figures_unwritable_out(tmp_path):
    blocker = tmp_path / "afile"
    blocker.write_text("x")
    p = run("figures", "--out", str(blocker / "sub"), "--quiet")
    assert p.returncode == 2 and "error:" in p.stderr and "Traceback" not in p.stderr
    p = run("figures", "--out", "/proc/tetherdyn-figures", "--quiet")
    assert p.returncode == 2 and "not writable" in p.stderr
