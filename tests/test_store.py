"""Map files: Zarr and NetCDF round trips, resume after real interruptions, CLI errors."""

import json
import signal
import subprocess
import sys
import time

import numpy as np
import pytest
import zarr

import tetherdyn as td
from tetherdyn import maps, store
from tetherdyn.sweeps import compute_in_memory

GRID = ["--ratio", "10", "--c-range", "0.002", "0.03", "--c-points", "48",
        "--theta0-points", "512", "--chunks", "1", "128", "--threads", "2", "--quiet"]


def tetherdyn(*args, **kw):
    return subprocess.run([sys.executable, "-m", "tetherdyn", *args], capture_output=True,
                          text=True, timeout=300, **kw)


def assert_same_maps(a, b):
    for k in maps.VARIABLES:
        np.testing.assert_array_equal(a[k].values, b[k].values, err_msg=k)
    np.testing.assert_array_equal(a["c"].values, b["c"].values)
    np.testing.assert_array_equal(a["theta0"].values, b["theta0"].values)
    for k in ("ratio", "omega0", "law", "criterion", "refined", "rechecked", "changed"):
        assert a.attrs[k] == b.attrs[k], k


@pytest.fixture(scope="module")
def spec():
    th = np.linspace(-np.pi / 2, np.pi / 2, 40)
    return maps.make_spec(th, np.linspace(0.05, 0.75, 12), 10.0, chunks=(5, 16))


@pytest.mark.parametrize("suffix", [".zarr", ".nc"])
def test_round_trip(tmp_path, spec, suffix):
    path = tmp_path / f"m{suffix}"
    summary = store.write_map(spec, path)
    ds = td.open_map(path)
    mem = compute_in_memory(store.as_sweep(spec))
    assert_same_maps(ds, mem)
    assert ds["state"].dtype == np.int8 and ds["tumbled"].dtype == bool
    assert summary["cells"] == 480
    assert summary["oscillating_fraction"] == pytest.approx(float(np.mean(mem["state"] == 0)))
    assert ds.attrs["complete"] if suffix == ".zarr" else True
    # reopen the file again: identical
    assert_same_maps(td.open_map(path), ds)
    with pytest.raises(ValueError, match="exists"):
        store.write_map(spec, path)
    assert not [p for p in tmp_path.iterdir() if p.name.startswith(".")]


def test_resume_rejects_other_parameters(tmp_path, spec):
    path = tmp_path / "m.zarr"
    store.write_map(spec, path)
    other = maps.make_spec(spec.theta0, spec.c, 5.0, chunks=spec.chunks)
    with pytest.raises(ValueError, match="different ratio"):
        store.write_map(other, path, resume=True)
    with pytest.raises(ValueError, match=r"only \.zarr"):
        store.write_map(spec, tmp_path / "m.nc", resume=True)


def _done_chunks(path):
    try:
        return int(zarr.open_group(str(path), mode="r")["chunk_stats"][..., 0].sum())
    except Exception:
        return 0


@pytest.mark.parametrize("sig", [signal.SIGKILL, signal.SIGINT])
def test_interrupt_then_resume_equals_uninterrupted(tmp_path, sig):
    ref = tmp_path / "ref.zarr"
    assert tetherdyn("map", *GRID, "--out", str(ref)).returncode == 0
    total = int(np.prod(zarr.open_group(str(ref), mode="r")["chunk_stats"].shape[:2]))

    path = tmp_path / "cut.zarr"
    proc = subprocess.Popen([sys.executable, "-m", "tetherdyn", "map", *GRID, "--out",
                             str(path)], stdout=subprocess.PIPE, stderr=subprocess.PIPE,
                            text=True)
    deadline = time.time() + 120
    while _done_chunks(path) < 3 and time.time() < deadline and proc.poll() is None:
        time.sleep(0.01)
    proc.send_signal(sig)
    _, err = proc.communicate(timeout=60)
    done = _done_chunks(path)
    assert 0 < done < total, f"interrupted after {done}/{total} chunks"
    if sig == signal.SIGINT:
        assert proc.returncode == 130 and "error: interrupted" in err
        assert "Traceback" not in err
    else:
        assert proc.returncode == -signal.SIGKILL
    with pytest.raises(ValueError, match="incomplete"):
        td.open_map(path)
    out = tetherdyn("map", *GRID, "--out", str(path), "--resume", "--json")
    assert out.returncode == 0, out.stderr
    resumed = td.open_map(path)
    assert resumed.attrs["resumed"] is True
    assert_same_maps(resumed, td.open_map(ref))
    assert json.loads(out.stdout)["cells"] == 48 * 512


@pytest.mark.parametrize(
    ("args", "needle"),
    [
        (["--c-range", "0.3", "0.1"], "reversed"),
        (["--c-range", "0.3", "0.3", "--c-points", "5"], "empty"),
        (["--c-points", "0"], "c points"),
        (["--theta0-points", "-3"], "theta0 points"),
        (["--c-range", "0", "0.5"], "c~ = 0"),
        (["--c-range", "nan", "0.5"], "finite"),
        (["--ratio", "0"], "ratio"),
        (["--criterion", "vibes"], "criterion"),
        (["--c-points", "200000", "--theta0-points", "200000"], "zarr"),
    ],
)
def test_map_bad_input(tmp_path, args, needle):
    out = tmp_path / "bad.nc"
    p = tetherdyn("map", "--quiet", *args, "--out", str(out))
    assert p.returncode == 2, p.stderr
    assert p.stderr.startswith("error:") and needle in p.stderr.splitlines()[0], p.stderr
    assert "Traceback" not in p.stderr and list(tmp_path.iterdir()) == []


def test_map_existing_output_needs_force(tmp_path):
    out = tmp_path / "m.nc"
    small = ["--c-points", "4", "--theta0-points", "5", "--quiet"]
    assert tetherdyn("map", *small, "--out", str(out)).returncode == 0
    before = out.stat().st_mtime_ns
    p = tetherdyn("map", *small, "--out", str(out))
    assert p.returncode == 2 and "--force" in p.stderr and out.stat().st_mtime_ns == before
    p = tetherdyn("map", *small, "--out", str(out), "--force", "--json", "--boundaries",
                  str(tmp_path / "b.csv"))
    assert p.returncode == 0, p.stderr
    summary = json.loads(p.stdout)
    for key in ("cells", "oscillating_fraction", "seconds", "rechecked", "changed"):
        assert key in summary
    assert (tmp_path / "b.csv").read_text().startswith("c,theta0_boundary,state_below")
