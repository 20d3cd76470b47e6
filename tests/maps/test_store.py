"""Map files: Zarr and NetCDF round trips, resume after real interruptions (a real process
killed with SIGKILL or stopped with SIGINT), and the map command's outputs."""

import json
import math
import signal
import time

import h5py
import numpy as np
import pytest
import zarr
from conftest import assert_one_error_line, chunks_done, records_written

import tetherdyn as td
from tetherdyn.maps import api, store
from tetherdyn.maps.api import compute_in_memory
from tetherdyn.maps.inputs import build_grid, make_spec
from tetherdyn.maps.schema import VARIABLES
from tetherdyn.maps.spec import as_sweep

#: 32 x 256 cells at small c~ (long reel-ins) in 64 chunks of ~10 ms each (mostly the Zarr
#: writes): long enough after the first 3 chunks for a signal to land mid-run.
GRID = ["--ratio", "10", "--c-range", "0.002", "0.03", "--c-points", "32",
        "--theta0-points", "256", "--chunks", "1", "128", "--threads", "2", "--quiet"]


def assert_same_maps(a, b):
    for k in VARIABLES:
        np.testing.assert_array_equal(a[k].values, b[k].values, err_msg=k)
    np.testing.assert_array_equal(a["c"].values, b["c"].values)
    np.testing.assert_array_equal(a["theta0"].values, b["theta0"].values)
    for k in ("ratio", "omega0", "law", "criterion", "refined", "rechecked", "changed"):
        assert a.attrs[k] == b.attrs[k], k


@pytest.fixture(scope="module")
def spec():
    th = np.linspace(-np.pi / 2, np.pi / 2, 40)
    return make_spec(th, np.linspace(0.05, 0.75, 12), 10.0, chunks=(5, 16))


@pytest.mark.parametrize("suffix", [".zarr", ".nc"])
def test_round_trip(tmp_path, spec, suffix):
    path = tmp_path / f"m{suffix}"
    summary = api.write_map(spec, path)
    ds = td.open_map(path)
    mem = compute_in_memory(as_sweep(spec))
    assert_same_maps(ds, mem)
    assert ds["state"].dtype == np.int8 and ds["tumbled"].dtype == bool
    assert summary["cells"] == 480
    assert summary["oscillating_fraction"] == pytest.approx(float(np.mean(mem["state"] == 0)))
    if suffix == ".zarr":  # finished: flagged complete, every chunk recorded as done
        group = zarr.open_group(str(path), mode="r")
        assert group.attrs["complete"] is True
        assert np.all(group["tetherdyn/chunk_stats"][..., 0] == 1)
        assert int(group["tetherdyn/chunk_stats"][..., store.STATS.index("cells")].sum()) == 480
    else:  # a real NetCDF-4 (HDF5) file, state stored as int8
        with h5py.File(path, "r") as f:
            assert f["state"].dtype == np.int8 and f["state"].shape == (12, 40)
    # reopen the file again: identical
    assert_same_maps(td.open_map(path), ds)
    with pytest.raises(ValueError, match="exists"):
        api.write_map(spec, path)
    assert not [p for p in tmp_path.iterdir() if p.name.startswith(".")]


def test_resume_rejects_other_parameters(tmp_path, spec):
    path = tmp_path / "m.zarr"
    api.write_map(spec, path)
    other = make_spec(spec.theta0, spec.c, 5.0, chunks=spec.chunks)
    with pytest.raises(ValueError, match="different ratio"):
        api.write_map(other, path, resume=True)
    # other chunks or another grid give other array shapes: said as such, not as damage
    rows, cols = spec.chunks
    with pytest.raises(ValueError, match="made with different chunks"):
        api.write_map(make_spec(spec.theta0, spec.c, spec.ratio,
                                     chunks=(rows + 1, cols)), path, resume=True)
    with pytest.raises(ValueError, match="made with different c grid"):
        api.write_map(make_spec(spec.theta0, spec.c[:-1], spec.ratio,
                                     chunks=spec.chunks), path, resume=True)
    with pytest.raises(ValueError, match=r"only \.zarr"):
        api.write_map(spec, tmp_path / "m.nc", resume=True)


@pytest.fixture(scope="module")
def uninterrupted():
    """The GRID map computed in one go, in memory (the map a store of it holds, as
    test_round_trip checks; ~0.1 s where writing the 64-chunk store takes ~1 s), and its
    number of chunks."""
    th, c = build_grid(10.0, (0.002, 0.03), 32, (-math.pi / 2, math.pi / 2), 256)
    sw = api.make_sweep(th, c, 10.0, 0.0, chunks=(1, 128))
    return compute_in_memory(sw), sw.n_chunks


#: kill -9 mid-map then --resume is also, fast, test_store_safety.py's
#: test_second_writer_is_refused_and_a_killed_writer_resumes_identically: here it runs with
#: the slow checks
#: the slow checks (Ctrl-C's exit 130 is test_inputs.py's test_ctrl_c_during_long_work_is_exit_130)
@pytest.mark.parametrize("sig", [pytest.param(signal.SIGKILL, marks=pytest.mark.slow),
                                 pytest.param(signal.SIGINT, marks=pytest.mark.slow)])
def test_interrupt_then_resume_equals_uninterrupted(tmp_path, sig, uninterrupted, popen_cli,
                                                    run_cli):
    """A real process killed (kill -9) or interrupted (Ctrl-C) mid-map leaves whole chunks;
    --resume finishes the store to equal the uninterrupted map value for value."""
    reference, total = uninterrupted
    path = tmp_path / "cut.zarr"
    proc = popen_cli("map", *GRID, "--out", path)
    deadline = time.time() + 120
    while records_written(path) < 3 and time.time() < deadline and proc.poll() is None:
        time.sleep(0.01)
    proc.send_signal(sig)
    _, err = proc.communicate(timeout=60)
    done = chunks_done(path)
    assert 0 < done < total, f"interrupted after {done}/{total} chunks"
    if sig == signal.SIGINT:
        assert proc.returncode == 130 and "error: interrupted" in err
        assert "Traceback" not in err
    else:
        assert proc.returncode == -signal.SIGKILL
    with pytest.raises(ValueError, match="incomplete"):
        td.open_map(path)
    out = run_cli("map", *GRID, "--out", path, "--resume", "--json", check_rc=0)
    resumed = td.open_map(path)
    assert resumed.attrs["resumed"] is True
    assert_same_maps(resumed, reference)
    assert json.loads(out.stdout)["cells"] == 32 * 256


def test_map_existing_output_needs_force(tmp_path, run_cli):
    out = tmp_path / "m.nc"
    small = ["--c-points", "4", "--theta0-points", "5", "--quiet"]
    run_cli("map", *small, "--out", out, check_rc=0)
    before = out.stat().st_mtime_ns
    p = run_cli("map", *small, "--out", out)
    assert_one_error_line(p, "--force")
    assert out.stat().st_mtime_ns == before
    p = run_cli("map", *small, "--out", out, "--force", "--json", "--boundaries",
                tmp_path / "b.csv", check_rc=0)
    summary = json.loads(p.stdout)
    for key in ("cells", "oscillating_fraction", "seconds", "rechecked", "changed"):
        assert key in summary
    text = (tmp_path / "b.csv").read_text()  # a commented header, then the columns
    assert text.startswith("# tetherdyn") and "\nc,theta0_boundary,state_below" in text
