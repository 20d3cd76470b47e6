"""The 3-D inertial two-mass model (the 3-D half of fidelity.inertial) against physics and the other
models: conserved quantities, the planar inertial model in the plane, convergence to the
3-D reduced model in proportion to L/r0, and ``validate --phi0`` in-process."""

import itertools
import json
import math

import numpy as np
import pytest
from click.testing import CliRunner

from tetherdyn.cli import cli
from tetherdyn.dynamics.spatial import simulate_spatial
from tetherdyn.fidelity import Manoeuvre, simulate_inertial
from tetherdyn.fidelity.compare import compare
from tetherdyn.fidelity.inertial import invariants_3d, simulate_inertial_3d

BASE = dict(altitude=300e3, mass_a=1e5, mass_b=500.0, ratio=10.0, c=0.2, theta0=0.15)


def test_inertial_3d_conserves_energy_and_angular_momentum():
    """A negligible reel-in (R - 1 = 1e-9), then 5 orbits at constant length, 0.5 rad out
    of plane: total energy and the angular momentum vector are exact invariants of the
    equations; rtol 1e-13 keeps both to 1e-10 relative."""
    m = Manoeuvre(altitude=300e3, mass_a=1e4, mass_b=500.0, length_initial=20e3,
                  ratio=1 + 1e-9, c=0.2, theta0=0.3, phi0=0.5, phi_rate0=0.3,
                  hold=10 * math.pi)
    tr = simulate_inertial_3d(m, rtol=1e-13)
    held = tr.tau > tr.tau_reel
    e, h = invariants_3d(m, tr)
    e, h = e[held], h[:, held]
    assert np.max(np.abs(tr.extra["phi"])) > 0.5
    assert np.max(np.abs(e / e[0] - 1)) < 1e-10
    assert np.max(np.linalg.norm(h - h[:, :1], axis=0)) / np.linalg.norm(h[:, 0]) < 1e-10


def test_inertial_3d_in_the_plane_is_the_planar_inertial_model():
    """phi0 = phi_rate0 = 0: the 3-D model stays in the plane and gives the planar inertial
    model's theta and tension (a different state: polar angle instead of unit vector)."""
    m = Manoeuvre(**BASE, length_initial=20e3, hold=2.0)
    a, b = simulate_inertial_3d(m), simulate_inertial(m)
    assert np.max(np.abs(a.extra["phi"])) < 1e-12
    np.testing.assert_allclose(a.theta, b.theta, rtol=0, atol=1e-9)
    np.testing.assert_allclose(a.omega, b.omega, rtol=0, atol=1e-8)
    np.testing.assert_allclose(a.tension, b.tension, rtol=1e-8)


def test_inertial_3d_converges_to_reduced_3d_in_proportion_to_length():
    """The differences in theta and phi over the reel-in shrink like L/r0 (the first
    neglected term, unequal end masses): 5x shorter tether, ~5x smaller difference."""
    red = simulate_spatial(0.2, 10.0, 0.15, 0.0, 0.05, 0.01, hold=0.0)
    errs = []
    for L in (100e3, 20e3, 4e3):
        tr = simulate_inertial_3d(Manoeuvre(**BASE, length_initial=L, phi0=0.05,
                                            phi_rate0=0.01, hold=0.0))
        reel = tr.tau <= tr.tau_reel
        d_th = np.abs(tr.theta[reel] - np.interp(tr.tau[reel], red.tau, red.theta))
        d_ph = np.abs(tr.extra["phi"][reel] - np.interp(tr.tau[reel], red.tau, red.phi))
        errs.append((np.max(d_th), np.max(d_ph)))
    for (a_th, a_ph), (b_th, b_ph) in itertools.pairwise(errs):
        assert a_th / b_th == pytest.approx(5.0, rel=0.25)
        assert a_ph / b_ph == pytest.approx(5.0, rel=0.25)
    assert max(errs[-1]) < 2e-3


def test_compare_3d_summary():
    m = Manoeuvre(**BASE, length_initial=4e3, phi0=math.radians(2.0), hold=4 * math.pi)
    out, _, _ = compare(m)
    assert out["model_inertial"].startswith("inertial 3-D")
    assert out["verdicts_agree"] and out["state_reduced_e3"] == "oscillating"
    assert abs(out["phi_end_reduced"] - out["phi_end_inertial"]) < 2e-3
    assert out["max_phi_difference"] < 2e-3
    with pytest.raises(ValueError, match="3-D"):
        compare(m, elastic=1e7)


def test_cli_validate_phi0():
    args = ["validate", "--altitude", "300km", "--mass-a", "1e5kg", "--mass-b", "500kg",
            "--length-initial", "4km", "--ratio", "10", "--c", "0.2", "--theta0", "0.15",
            "--hold", "2", "--json"]
    res = CliRunner().invoke(cli, [*args, "--phi0", "1deg", "--phi-rate0", "0.01"])
    assert res.exit_code == 0, res.output
    out = json.loads(res.output)
    assert {"phi_end_reduced", "phi_end_inertial", "max_phi_difference",
            "max_theta_difference", "verdicts_agree"} <= set(out)
    assert out["phi0"] == pytest.approx(math.radians(1.0))
    planar = json.loads(CliRunner().invoke(cli, args).output)
    assert "phi_end_reduced" not in planar and planar["model_inertial"] == "inertial"
    for bad in (["--phi0", "2"], ["--phi0", "x"], ["--phi0", "1deg", "--elastic", "1e7N"]):
        res = CliRunner().invoke(cli, [*args, *bad])
        assert res.exit_code == 2
        assert res.output.strip().splitlines()[-1].startswith("error:")


@pytest.mark.parametrize("cap", [100, 300])
def test_validate_3d_honours_the_step_cap(cap):
    # Both 3-D models count their steps: 100 stops the reduced run's estimate (~140
    # steps); 300 lets it through (~190 DOP853 steps) and stops the inertial run (~390).
    from tetherdyn.core.limits import WorkLimitError

    m = Manoeuvre(altitude=300e3, mass_a=1e5, mass_b=500.0, length_initial=20e3, ratio=2.0,
                  c=0.5, theta0=0.1, phi0=0.03)
    with pytest.raises(WorkLimitError, match="cap of"):
        compare(m, max_steps=cap)
    r = CliRunner().invoke(cli, ["validate", "--altitude", "300km", "--mass-a", "1e5kg",
                                 "--mass-b", "500kg", "--length-initial", "20km", "--ratio",
                                 "2", "--c", "0.5", "--theta0", "0.1", "--phi0", "0.03",
                                 "--max-steps", str(cap)])
    assert r.exit_code == 2 and r.output.count("error:") == 1, r.output
