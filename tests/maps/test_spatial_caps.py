"""Bounded 3-D work (issue 30.15, 30.16): every 3-D map and sweep entry point applies the
planar map's work cap (its estimate, :func:`tetherdyn.maps.inputs.work_steps`, plus the
hold of the cells out of the plane), ``--max-steps``, the hold's bound, the chunk (slice)
cap and ``--threads``, before any work or file, with one ``error:`` line and exit 2; and
a long 3-D computation stops on SIGINT with exit 130 and one line, keeping the finished
slices of a .zarr sweep."""

import json
import math
import os
import select
import signal
import subprocess
import sys
import time
from pathlib import Path

import numpy as np
import pytest
import xarray as xr
from click.testing import CliRunner

import tetherdyn as td
from tetherdyn.cli import cli
from tetherdyn.core.limits import MAP_MAX_STEPS, WorkLimitError
from tetherdyn.maps.inputs import build_grid, make_sweep, work_steps
from tetherdyn.maps.spatial import phi_map, spatial_map
from tetherdyn.maps.spatial_sweep import sweep

#: The issue's 3-D map: the planar map refuses this grid at 2.95e11 cell-steps.
HUGE = ["--c-range", "1e-5", "1e-4", "--c-points", "1000", "--theta0-points", "1000"]
SMALL = ["--c-points", "3", "--theta0-points", "4"]


def _refused(tmp_path, args, why):
    """One ``error:`` line with ``why``, exit 2, nothing written (no output, no lock)."""
    before = set(os.listdir(tmp_path))
    t0 = time.perf_counter()
    r = CliRunner().invoke(cli, args)
    seconds = time.perf_counter() - t0
    lines = r.stderr.strip().splitlines()
    assert r.exit_code == 2 and len(lines) == 1, (args, r.output)
    assert lines[0].startswith("error:") and why in lines[0], (args, lines)
    assert set(os.listdir(tmp_path)) == before, args
    assert seconds < 5.0, (args, seconds)  # refused before any work
    return lines[0]


@pytest.mark.parametrize("out", ["m.nc", "m.zarr"])
def test_every_3d_entry_point_has_the_planar_work_cap(tmp_path, out):
    o = str(tmp_path / out)
    planar = make_sweep(*build_grid(10.0, (1e-5, 1e-4), 1000, (-math.pi / 2, math.pi / 2),
                                    1000), 10.0, max_steps=None)
    assert f"{work_steps(planar):.3g}" == "2.95e+11"
    line = _refused(tmp_path, ["map", "--phi0", "1deg", *HUGE, "--out", o],
                    "needs about 2.95e+11 fast-pass cell-steps, more than the cap of 2e+10")
    assert "--max-steps" in line
    _refused(tmp_path, ["map", "--axes", "theta0,phi0", "--c", "1e-5", "--phi0-points",
                        "1000", "--theta0-points", "1000", "--out", o], "cap of 2e+10")
    _refused(tmp_path, ["sweep", "--phi0", "0.01,0.02", *HUGE, "--out", o], "cap of 2e+10")
    # --max-steps is honoured by the 3-D paths (down as well as up)
    _refused(tmp_path, ["map", "--phi0", "1deg", *SMALL, "--max-steps", "10", "--out", o],
             "more than the cap of 10")
    _refused(tmp_path, ["map", "--axes", "theta0,phi0", "--c", "0.3", "--phi0-points", "3",
                        "--theta0-points", "4", "--max-steps", "10", "--out", o], "cap of 10")
    _refused(tmp_path, ["sweep", "--phi0", "0.1", *SMALL, "--max-steps", "10", "--out", o],
             "cap of 10")


def test_the_hold_is_bounded_and_counted(tmp_path):
    o = str(tmp_path / "m.nc")
    for args in (["map", "--phi0", "1deg"], ["map", "--axes", "theta0,phi0", "--c", "0.3"],
                 ["sweep", "--phi0", "0.1"]):
        _refused(tmp_path, [*args, *SMALL, "--hold", "1e12", "--out", o],
                 "hold must be at most 1e+10")
        # within the bound, a hold that makes the work too long is refused by the cap
        _refused(tmp_path, [*args, *SMALL, "--hold", "1e10", "--out", o], "cap of 2e+10")
    # the hold is counted for the cells out of the plane only (the plane's never hold)
    r = CliRunner().invoke(cli, ["sweep", "--phi0", "0", *SMALL, "--hold", "1e10",
                                 "--out", o, "--quiet", "--json"])
    assert r.exit_code == 0, r.output
    with pytest.raises(ValueError, match="hold must be at most"):
        spatial_map([0.1], [0.3], 10.0, 0.1, hold=1e12)
    with pytest.raises(WorkLimitError, match="cap of 1e\\+06"):
        phi_map([0.1, 0.2], [0.1], 0.3, 10.0, hold=1e6, max_steps=1e6)
    # the estimate: the planar one plus the hold of every cell out of the plane
    # (2 x 2 x (ln 10 / 0.3 / 0.2 + 1) = 81 for the reel-in, 2 x (1e5 / 0.2 + 1) the hold)
    with pytest.raises(WorkLimitError, match=r"needs about 1e\+06 fast-pass cell-steps"):
        sweep([0.1, 0.2], [0.3], 10.0, phi0=[0.0, 0.1], hold=1e5, max_steps=9e5)
    sweep([0.1, 0.2], [0.3], 10.0, phi0=[0.0, 0.1], hold=1e3, max_steps=2e4)
    assert sweep([0.1, 0.2], [0.3], 10.0, phi0=0.1, hold=1e-3,
                 max_steps=None).state.shape == (1, 2)


def test_the_slice_cap_and_threads(tmp_path):
    o = str(tmp_path / "s.zarr")
    _refused(tmp_path, ["sweep", "--phi0", "0:0.1:1000", "--ratio", "2:10:101", "--c-points",
                        "1", "--theta0-points", "1", "--out", o],
             "1.01e+05 slices is more than 100,000")
    for args in (["map", "--phi0", "1deg"], ["map", "--axes", "theta0,phi0", "--c", "0.3"],
                 ["sweep", "--phi0", "0.1"]):
        _refused(tmp_path, [*args, *SMALL, "--threads", "0", "--out", o],
                 "threads must be from 1 to 256")
    # --threads is used: one thread gives the default's map, value for value
    got = {}
    for threads in ("1", None):
        out = tmp_path / f"m{threads}.nc"
        r = CliRunner().invoke(cli, ["map", "--phi0", "1deg", *SMALL, "--out", str(out),
                                     "--quiet", "--json",
                                     *(["--threads", threads] if threads else [])])
        assert r.exit_code == 0, r.output
        with xr.open_dataset(out) as ds:
            got[threads] = ds.load()
        assert json.loads(r.stdout)["cells"] == 12
    for k in ("energy", "state", "phi_end"):
        assert np.array_equal(got["1"][k].values, got[None][k].values, equal_nan=True)


def test_default_cap_leaves_the_readme_maps(tmp_path):
    """docs/guide/out-of-plane.md's 3-D maps are far inside the cap (hold counted at 20 pi)."""
    from tetherdyn.maps.spatial_inputs import refuse_work

    th = np.linspace(-math.pi / 2, math.pi / 2, 1000)
    refuse_work("the README's 3-D map", th, np.linspace(7.5e-4, 0.75, 1000), 10.0, 0.0,
                copies=1, held_cells=10**6, hold=20 * math.pi, law="exponential", step=0.2,
                margin=1e-2, stop_ramp=0.0, max_steps=MAP_MAX_STEPS)


# --------------------------------------------------------------------------- Ctrl-C

#: seconds to wait for the child's first progress report past the first (the kernels
#: compiled or loaded, the long work under way); more when the machine is loaded
READY_TIMEOUT = 120.0


def _interrupt(tmp_path, args):
    """Run the CLI in a child, SIGINT it once its progress has moved past the start (the
    long 3-D work itself), return (exit code, stderr, seconds from the signal to exit)."""
    code = ("import sys\n"
            "from tetherdyn.cli import cli, render\n"
            "Bar = render.Progress\n"
            "class Told(Bar):\n"
            "    def __call__(self, done, total):\n"
            "        if done > 0 and not getattr(self, 'said', False):\n"
            "            self.said = print('ready', flush=True) or True\n"
            "        return super().__call__(done, total)\n"
            "render.Progress = Told\n"
            "import tetherdyn.cli.maps as m\n"
            "m.Progress = Told\n"
            f"cli({args!r})\n")
    env = {**os.environ, "PYTHONPATH": str(Path(td.__file__).parents[1])}
    p = subprocess.Popen([sys.executable, "-c", code], stdout=subprocess.PIPE,
                         stderr=subprocess.PIPE, text=True, env=env, cwd=tmp_path,
                         preexec_fn=lambda: signal.signal(signal.SIGINT, signal.SIG_DFL))
    try:
        assert select.select([p.stdout], [], [], READY_TIMEOUT)[0], "no progress reported"
        assert p.stdout.readline().strip() == "ready"
        t0 = time.perf_counter()
        p.send_signal(signal.SIGINT)
        _, err = p.communicate(timeout=60)
        seconds = time.perf_counter() - t0
    finally:
        p.kill()
    return p.returncode, err, seconds


@pytest.mark.slow  # ~6 s; fast: test_ctrl_c_stops_a_3d_map (the theta0-phi0 one) and, in
# process, tests/maps/test_sweep3d.py::test_zarr_written_slice_by_slice_keeps_finished_slices...
def test_ctrl_c_stops_a_3d_sweep_and_keeps_its_finished_slices(tmp_path):
    # 40 slices of 100 x 100 cells with a long hold: about a minute of work
    args = ["sweep", "--phi0", "0.01:0.2:40", "--c-points", "100", "--theta0-points", "100",
            "--hold", "2000", "--out", "s.zarr"]
    rc, err, seconds = _interrupt(tmp_path, args)
    assert rc == 130 and err.strip().splitlines()[-1] == "error: interrupted", err
    assert "Traceback" not in err and seconds < 30.0
    with xr.open_zarr(tmp_path / "s.zarr", consolidated=False) as ds:
        assert ds.attrs["complete"] is False
        state = ds.state.values
    # the finished chunks are kept (streamed as the planar store's), the rest not computed
    done = state >= 0
    assert 1 <= done.sum() < state.size and np.all(state[~done] == -1)


@pytest.mark.parametrize("args", [
    pytest.param(["map", "--phi0", "1deg", "--c-points", "400", "--theta0-points", "1000",
                  "--hold", "3000", "--out", "m.nc"], marks=pytest.mark.slow),  # ~2.5 s
    # ~3 s of a child; Ctrl-C on a real child stays in the default suite for the planar
    # map (tests/cli/test_inputs.py) and the explorer
    pytest.param(["map", "--axes", "theta0,phi0", "--c", "0.3", "--phi0-range", "0.001",
                  "0.01", "--phi0-points", "400", "--theta0-points", "1000", "--hold", "3000",
                  "--out", "m.zarr"], marks=pytest.mark.slow),
])
def test_ctrl_c_stops_a_3d_map(tmp_path, args):
    """Long rows make small blocks (:data:`tetherdyn.maps.spatial_engine.BLOCK_STEPS`),
    so the signal is heard within a block: exit 130, one line, no output."""
    rc, err, seconds = _interrupt(tmp_path, args)
    assert rc == 130 and err.strip().splitlines()[-1] == "error: interrupted", err
    assert "Traceback" not in err and seconds < 30.0
    assert not (tmp_path / args[-1]).exists()  # written whole or not at all
