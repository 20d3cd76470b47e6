"""The compiled 3-D map (maps.spatial.spatial_map, ``map --phi0``) against the scipy-based 3-D
simulation cell by cell, the early-exit rule, and the CLI in-process.

simulate_spatial (scipy DOP853 with root-found events, the Python right-hand side, the
full reel-in) is the reference; the map's kernel is a separate compiled implementation
with its own stepping and an early exit. Both run at rtol 1e-10: E3 agrees to 1e-7
relative where neither stops early.
"""

import json
import math

import numpy as np
import pytest
import xarray as xr
from click.testing import CliRunner

from tetherdyn.cli import cli
from tetherdyn.dynamics.spatial import simulate_spatial
from tetherdyn.maps.spatial import spatial_map

TH = np.array([-1.0, 0.17, 0.32, 0.6, 1.2])  # the middle three: the rows' lower equilibria
C = np.array([0.25, 0.45, 0.7])


@pytest.fixture(scope="module")
def cells():
    ds = spatial_map(TH, C, 5.0, 0.15, 0.05, method="dop853")  # the adaptive kernel
    ref = [[simulate_spatial(float(c), 5.0, float(t), 0.0, 0.15, 0.05) for t in TH]
           for c in C]
    return ds, ref


def test_map_cells_match_the_scipy_simulation(cells):
    ds, ref = cells
    kinds = set()
    for i in range(C.size):
        for j in range(TH.size):
            r, s = ref[i][j], int(ds.state.values[i, j])
            kind = {0: "oscillating", 1: "spinning", 2: "spinning", 3: "undetermined"}[s]
            assert kind == r.state, (C[i], TH[j])
            kinds.add(kind)
            if r.energy < 2.5:  # no early exit possible: E3 and phi at the reel's end
                assert ds.energy.values[i, j] == pytest.approx(r.energy, rel=1e-7)
                assert ds.phi_end.values[i, j] == pytest.approx(r.phi_end, abs=1e-7)
            else:  # stopped early at E3 > 5/2, a lower bound of the final E3
                assert 2.5 < ds.energy.values[i, j] <= r.energy * (1 + 1e-7)
            assert bool(ds.tumbled.values[i, j]) == r.tumbled
    assert {"oscillating", "spinning"} <= kinds


def test_early_exit_rule_e3_never_falls_below_five_halves():
    """While the tether shortens, E3 > 5/2 never comes back down (dE3/dtau >= 0 once
    |e'| >= 1): check along scipy trajectories of spinning retrievals."""
    for args, law in [((0.3, 10.0, 0.3, 0.0, 0.2, 0.0), "exponential"),
                      ((0.4, 8.0, 0.35, 0.0, 0.15, 0.05), "exponential"),
                      ((0.2, 5.0, 0.2, 0.0, -0.3, 0.2), "uniform")]:
        r = simulate_spatial(*args, hold=0.0, law=law, samples_per_unit=50)
        c2 = np.cos(r.phi) ** 2
        e3 = (0.5 * (r.phi_rate**2 + r.omega**2 * c2) + 0.5 * np.sin(r.phi) ** 2
              + 1.5 * (1.0 - c2 * np.cos(r.theta) ** 2))
        above = np.nonzero(e3 > 2.5)[0]
        assert above.size
        assert np.all(np.diff(e3[above[0]:]) > -1e-9)


def test_map_dataset_and_bad_input():
    ds = spatial_map([0.1, 0.2], [0.3], 10.0, math.radians(1.0))
    assert ds.state.dims == ("c", "theta0") and ds.attrs["phi0"] == math.radians(1.0)
    assert "undetermined" in ds.state.attrs["flag_meanings"]
    assert ds.attrs["hold"] == pytest.approx(20 * math.pi)
    with pytest.raises(ValueError, match="phi0"):
        spatial_map([0.1], [0.3], 10.0, 2.0)
    with pytest.raises(ValueError):
        spatial_map([0.1], [0.3], 1.0, 0.1)


def test_cli_map_phi0(tmp_path):
    out = tmp_path / "m.nc"
    args = ["map", "--ratio", "5", "--c-points", "3", "--theta0-points", "4", "--phi0",
            "2deg", "--out", str(out), "--json"]
    res = CliRunner().invoke(cli, args)
    assert res.exit_code == 0, res.output
    summary = json.loads(res.stdout)  # progress and notes go to stderr
    assert summary["cells"] == 12 and summary["phi0"] == pytest.approx(math.radians(2))
    with xr.open_dataset(out) as ds:
        assert ds.state.shape == (3, 4)
        assert sum(summary[k] for k in ("oscillating", "spinning_prograde",
                                        "spinning_retrograde", "undetermined")) == 12
    for bad in (["--out", str(tmp_path / "m.txt")], ["--resume"], ["--phi0", "91deg"]):
        res = CliRunner().invoke(cli, [*args[:-3], "--out", str(tmp_path / "x.nc"), *bad])
        assert res.exit_code == 2, bad
        assert res.output.strip().splitlines()[-1].startswith("error:")
