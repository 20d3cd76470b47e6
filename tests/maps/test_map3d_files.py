"""The files and summaries of the 3-D maps (``map --phi0``, ``map --axes theta0,phi0``,
``sweep --phi0``): the CF global attributes of every map file, the planar maps' statistics
names, progress on stderr, rounded header comments and the help texts."""

from __future__ import annotations

import json
import math
import warnings

import pytest
import xarray as xr

#: The CF global attributes every map file has (schema.cf_attrs), and tetherdyn's own.
GLOBAL = ("Conventions", "title", "history", "source", "references", "tetherdyn_version")
#: Tiny grids: a few cells, well under a second once the kernels are loaded.
GRID = ["--c-points", "2", "--theta0-points", "3"]
PHI_GRID = ["--axes", "theta0,phi0", "--c", "0.3", "--theta0-points", "3",
            "--phi0-points", "2"]
#: The statistics of every map kind's summary (the planar map's names; the planar map's
#: summary leaves its evaluations to the file's attrs, and is kept as it is).
STATS = ("seconds", "refined", "rechecked", "changed", "oscillating_fraction")


def _open(out):
    with warnings.catch_warnings():
        warnings.simplefilter("error")
        if str(out).endswith(".zarr"):
            return xr.open_zarr(out).load()
        return xr.open_dataset(out, engine="h5netcdf").load()


def _check_global(ds):
    for key in GLOBAL:
        assert isinstance(ds.attrs.get(key), str) and ds.attrs[key], key
    assert ds.attrs["Conventions"].startswith("CF-")
    assert "3-D" in ds.attrs["title"] and "out of the orbital plane" in ds.attrs["source"]
    import cf_xarray  # noqa: F401

    for name in ("oscillating", "undetermined"):
        code = ("oscillating", "spinning_prograde", "spinning_retrograde",
                "undetermined").index(name)
        assert int((ds["state"].cf == name).sum()) == int((ds["state"] == code).sum())


@pytest.mark.parametrize("suffix", [".nc", ".zarr"])
def test_phi0_map_file_has_cf_global_attrs(run_cli, tmp_path, suffix):
    out = tmp_path / f"m3{suffix}"
    run_cli("map", "--ratio", "10", "--phi0", "1deg", *GRID, "--out", out, check_rc=0)
    ds = _open(out)
    _check_global(ds)
    assert ds.attrs["phi0"] == pytest.approx(math.radians(1.0))
    assert ds.attrs["hold"] == pytest.approx(20 * math.pi)
    assert 0.0 <= ds.attrs["undetermined_fraction"] <= 1.0
    assert "theta0-c~" in ds.attrs["title"]


@pytest.mark.parametrize("suffix", [".nc", ".zarr"])
def test_theta0_phi0_map_file_has_cf_global_attrs(run_cli, tmp_path, suffix):
    out = tmp_path / f"mphi{suffix}"
    run_cli("map", *PHI_GRID, "--out", out, check_rc=0)
    ds = _open(out)
    _check_global(ds)
    assert "theta0-phi0" in ds.attrs["title"] and ds.attrs["c"] == 0.3
    assert ds.attrs["hold"] == pytest.approx(20 * math.pi)


def _json(run_cli, *args):
    return json.loads(run_cli(*args, "--json", check_rc=0).stdout)


def test_every_map_kind_has_the_planar_statistics_names(run_cli, tmp_path):
    docs = {
        "planar": _json(run_cli, "map", *GRID, "--out", tmp_path / "p.nc", "--quiet"),
        "phi0": _json(run_cli, "map", "--phi0", "1deg", *GRID, "--out", tmp_path / "a.nc"),
        "axes": _json(run_cli, "map", *PHI_GRID, "--out", tmp_path / "b.nc"),
        "sweep": _json(run_cli, "sweep", "--phi0", "0,0.05", *GRID, "--out",
                       tmp_path / "s.nc", "--quiet"),
    }
    for kind, doc in docs.items():
        missing = [k for k in STATS if k not in doc]
        assert not missing, (kind, missing)
        assert doc["units"]["seconds"] == "s", kind
        assert "nfev" not in doc and "wall_time_s" not in doc, kind
    for kind in ("phi0", "axes", "sweep"):
        assert docs[kind]["evaluations"] > 0, kind
        assert docs[kind]["units"]["evaluations"] == "1", kind
        assert 0.0 <= docs[kind]["oscillating_fraction"] <= 1.0
    for name in ("p.nc", "a.nc", "b.nc", "s.nc"):  # the files: the same names
        ds = _open(tmp_path / name)
        assert {"seconds", "evaluations", "refined", "rechecked", "changed"} <= set(ds.attrs)
        assert "nfev" not in ds.attrs and "wall_time_s" not in ds.attrs, name


def test_boundaries_header_rounds_parameters_not_data(run_cli, tmp_path):
    import re

    import pandas as pd

    out, csv = tmp_path / "m.nc", tmp_path / "b.csv"
    run_cli("map", "--ratio", "3.3333333333333335", "--criterion", "sign-change",
            "--hold", repr(20 * math.pi), "--c-range", "0.3", "0.6", "--c-points", "2",
            "--theta0-points", "9", "--quiet", "--out", out, "--boundaries", csv,
            check_rc=0)
    text = csv.read_text()
    header = [line for line in text.splitlines() if line.startswith("#")]
    params = next(line for line in header if line.startswith("# map:"))
    assert "hold=62.8319" in params and "ratio=3.33333" in params, params
    assert not re.search(r"\d\.\d{7,}", "\n".join(header)), header  # 6 significant figures
    values = pd.read_csv(csv, comment="#")["theta0_boundary"].to_numpy()
    assert values.size and any(float(f"{v:.6g}") != v for v in values)  # data exact


def _help(run_cli, command):
    return " ".join(run_cli(command, "--help", check_rc=0).stdout.split())


def test_help_gives_the_3d_outputs_and_both_holds(run_cli, tmp_path):
    from tetherdyn.maps.inputs import DEFAULT_SIGN_CHANGE_HOLD
    from tetherdyn.maps.spatial_inputs import DEFAULT_HOLD

    assert DEFAULT_HOLD == pytest.approx(20 * math.pi) and DEFAULT_SIGN_CHANGE_HOLD == 40.0
    for command in ("map", "sweep"):
        text = _help(run_cli, command)
        hold = text[text.index("--hold"):text.index("--stop-ramp")]
        assert "default: 40" in hold and "default: 20 pi" in hold, hold
    text = _help(run_cli, "map")
    phi0 = text[text.index("--phi0 ANGLE"):text.index("--phi-rate0 ANGLE")]
    assert ".nc only" not in phi0 and ".zarr" in phi0, phi0
    run_cli("map", "--phi0", "1deg", *GRID, "--out", tmp_path / "m.zarr", check_rc=0)


@pytest.fixture
def show_progress(monkeypatch):
    """Every bar at once, and one row per block of the 3-D engine."""
    from tetherdyn.cli.render import Progress
    from tetherdyn.maps import spatial_engine

    monkeypatch.setattr(Progress, "DELAY", 0.0)
    monkeypatch.setattr(spatial_engine, "BLOCK_CELLS", 1)


@pytest.mark.parametrize(("args", "label", "rows"), [
    (["--phi0", "1deg", *GRID], "chunks", 1),  # 6 cells: one chunk
    (["--axes", "theta0,phi0", "--c", "0.3", "--theta0-points", "3", "--phi0-points", "3"],
     "rows (phi0)", 2),  # phi0 = 0 is the planar engine's row
])
def test_3d_maps_show_progress_on_stderr_only(run_cli, tmp_path, show_progress, args,
                                              label, rows):
    r = run_cli("map", *args, "--out", tmp_path / "m.nc", "--json", check_rc=0)
    assert label in r.stderr and f"{rows}/{rows}" in r.stderr, r.stderr
    assert json.loads(r.stdout)["cells"] > 0  # stdout is the JSON document alone
    quiet = run_cli("map", *args, "--out", tmp_path / "q.nc", "--quiet", check_rc=0)
    assert quiet.stderr == ""


def test_first_call_compile_is_announced(run_cli, tmp_path, monkeypatch):
    from tetherdyn.maps import spatial_engine

    monkeypatch.setattr(spatial_engine, "kernels_loaded", lambda: False)
    for n, args in enumerate((["map", "--phi0", "1deg", *GRID],
                              ["map", *PHI_GRID],
                              ["sweep", "--phi0", "0,0.05", *GRID])):
        r = run_cli(*args, "--out", tmp_path / f"m{n}.nc", "--json", check_rc=0)
        assert "compiling kernels" in r.stderr and "compiling" not in r.stdout, args
        json.loads(r.stdout)
        quiet = run_cli(*args, "--out", tmp_path / f"q{n}.nc", "--quiet", check_rc=0)
        assert "compiling" not in quiet.stderr, args


def test_blocks_of_rows_change_nothing(monkeypatch):
    """The blocks of progress are the one pass over the grid cut by rows: the same arrays
    and counts (rows are independent)."""
    import numpy as np

    from tetherdyn.maps import spatial_engine as eng

    th = np.linspace(-1.5, 1.5, 21)
    code, lawp = eng.law_rows(np.linspace(0.1, 0.7, 5), 10.0, "exponential", 0.0)
    kw = {"hold": 20 * math.pi, "step": 0.2, "margin": 1e-2, "shortening": True}
    whole = eng.compute_grid(th, np.full(5, 0.05), lawp, code, 0.0, 0.0, **kw)
    monkeypatch.setattr(eng, "BLOCK_CELLS", 2 * th.size)  # blocks of 2, 2 and 1 rows
    calls = []
    cut = eng.compute_grid(th, np.full(5, 0.05), lawp, code, 0.0, 0.0, **kw,
                           progress=lambda d, n: calls.append((d, n)))
    assert calls == [(0, 5), (2, 5), (4, 5), (5, 5)]
    assert whole["refined"] > 0  # the accuracy pass ran
    for k, v in whole.items():
        np.testing.assert_array_equal(cut[k], v, err_msg=k)
    # blocks bounded by estimated work (long rows: smaller blocks, Ctrl-C heard sooner)
    monkeypatch.setattr(eng, "BLOCK_CELLS", 65_536)
    monkeypatch.setattr(eng, "BLOCK_STEPS", th.size * 200)  # one row of c~ = 0.1 each
    calls.clear()
    cut = eng.compute_grid(th, np.full(5, 0.05), lawp, code, 0.0, 0.0, **kw,
                           progress=lambda d, n: calls.append((d, n)))
    assert calls[:3] == [(0, 5), (1, 5), (2, 5)] and calls[-1] == (5, 5)
    for k, v in whole.items():
        np.testing.assert_array_equal(cut[k], v, err_msg=k)
