"""Higher-fidelity models against physics: conserved quantities, convergence to the reduced
model as L/r0 -> 0, the J2 mean motion, the eccentric libration equation, elastic limits."""

import itertools
import json
import math

import numpy as np
import pytest
from conftest import VALIDATE_FLAGS

import tetherdyn as td
from tetherdyn.core import scaling
from tetherdyn.fidelity import (
    Manoeuvre,
    simulate_eccentric,
    simulate_elastic,
    simulate_inertial,
)
from tetherdyn.fidelity.inertial import invariants

BASE = dict(altitude=300e3, mass_a=1e5, mass_b=500.0, ratio=10.0, c=0.2, theta0=0.15)


def test_inertial_conserves_energy_and_angular_momentum():
    # a negligible reel-in (R - 1 = 1e-9), then 10 orbits at constant length, no J2
    m = Manoeuvre(altitude=300e3, mass_a=1e4, mass_b=500.0, length_initial=20e3,
                  ratio=1 + 1e-9, c=0.2, theta0=0.3, hold=20 * math.pi)
    tr = simulate_inertial(m, rtol=1e-13)
    held = tr.tau > tr.tau_reel
    e, h = invariants(m, tr)
    e, h = e[held], h[held]
    assert np.max(np.abs(e / e[0] - 1)) < 1e-10
    assert np.max(np.abs(h / h[0] - 1)) < 1e-10


def test_inertial_converges_to_reduced_in_proportion_to_length():
    red = td.simulate(0.2, 10.0, 0.15)
    errs = []
    for L in (100e3, 20e3, 4e3):  # L/r0 from 0.015 to 0.0006 (25x)
        tr = simulate_inertial(Manoeuvre(**BASE, length_initial=L, hold=0.0))
        reel = tr.tau <= tr.tau_reel
        errs.append(np.max(np.abs(tr.theta[reel] - np.interp(tr.tau[reel], red.tau,
                                                             red.theta))))
    # unequal end masses: the first neglected term (octupole) is O(L/r0)
    for a, b in itertools.pairwise(errs):
        assert a / b == pytest.approx(5.0, rel=0.2)
    assert errs[-1] < 2e-3


def test_j2_mean_motion_and_keplerian_without_it():
    m = Manoeuvre(altitude=300e3, mass_a=1e4, mass_b=500.0, length_initial=100.0,
                  ratio=1 + 1e-9, c=0.2, theta0=0.0, hold=10 * math.pi)
    r = scaling.R_EARTH + 300e3
    n = math.sqrt(scaling.MU_EARTH / r**3)
    for j2 in (False, True):
        tr = simulate_inertial(m, j2=j2)
        x = tr.extra
        radius = np.hypot(x["x"], x["y"])
        rate = (x["nu"][-1] - x["nu"][0]) / (tr.tau[-1] / m.orbit_rate)
        assert np.max(np.abs(radius / r - 1)) < 1e-8  # stays circular
        if j2:
            # circular equatorial orbit: n (1 + 3/4 J2 (R_E/r)^2) to first order in J2;
            # the neglected J2^2 term is ~1e-7
            expected = n * (1 + 0.75 * scaling.J2_EARTH * (scaling.R_EARTH / r) ** 2)
            assert rate / expected - 1 == pytest.approx(0, abs=1e-6)
            assert rate / n - 1 > 5e-4  # J2 speeds the orbit up: 7.6e-4
        else:
            assert rate / n - 1 == pytest.approx(0, abs=1e-9)


def test_eccentric_with_zero_eccentricity_is_the_circular_model():
    m = Manoeuvre(**BASE, length_initial=20e3, eccentricity=0.0)
    ecc = simulate_eccentric(m)
    red = td.simulate(0.2, 10.0, 0.15, hold=m.hold)
    assert np.max(np.abs(np.interp(red.tau, ecc.tau, ecc.theta) - red.theta)) < 1e-8


def test_eccentric_agrees_with_inertial_better_for_shorter_tethers():
    errs = []
    for L in (100e3, 20e3, 4e3):
        m = Manoeuvre(**BASE, length_initial=L, eccentricity=0.05, hold=0.0)
        ecc = simulate_eccentric(m)
        ine = simulate_inertial(m)
        errs.append(np.max(np.abs(ine.theta - np.interp(ine.tau, ecc.tau, ecc.theta))))
    assert errs[0] > errs[1] > errs[2] and errs[2] < 3e-3
    assert errs[0] / errs[2] > 10


def _elastic_vs_rigid(eas):
    m = Manoeuvre(**BASE, length_initial=20e3, hold=0.0)
    rigid = simulate_inertial(m)
    diffs = []
    for ea in eas:
        el = simulate_elastic(m, ea)
        diffs.append(np.max(np.abs(el.theta - np.interp(el.tau, rigid.tau, rigid.theta))))
        assert not el.slack_intervals
    return diffs


def test_elastic_tether_converges_to_rigid_as_one_over_ea():
    """Fast version (EA 1e4 and 1e5 N, ~1 s) of the stiff-tether check below: the stretch,
    and so the angle error, scales as 1/EA (measured 4.9e-3 and 4.9e-4 rad)."""
    diffs = _elastic_vs_rigid((1e4, 1e5))
    assert diffs[1] < 1e-3 and diffs[0] / diffs[1] == pytest.approx(10, rel=0.3)


@pytest.mark.slow
def test_stiff_elastic_tether_reproduces_rigid_model():
    diffs = _elastic_vs_rigid((1e5, 1e7))  # EA = 1e7 N: a stiff system, ~10 s
    # the stretch, and so the error, scales as 1/EA
    assert diffs[1] < 1e-5 and diffs[0] / diffs[1] == pytest.approx(100, rel=0.3)


def test_rigid_slack_case_goes_slack_in_the_elastic_model():
    # rigid tension at the start: 1 - 2 + 3 cos^2(1.4) - 0.25 < 0
    m = Manoeuvre(altitude=300e3, mass_a=1e5, mass_b=500.0, length_initial=20e3, ratio=2.0,
                  c=0.5, theta0=1.4, omega0=-1.0, hold=0.0)
    assert td.simulate(0.5, 2.0, 1.4, -1.0).slack
    el = simulate_elastic(m, 1e7)
    assert el.slack_intervals and el.slack_intervals[0][0] == 0.0
    assert np.any(el.tension == 0.0)


@pytest.fixture
def cli(run_cli):
    """``tetherdyn validate`` of a 20 km retrieval at 300 km, in-process."""
    return lambda *args: run_cli("validate", *VALIDATE_FLAGS, *args)


def test_validate_cli(tmp_path, cli):
    p = cli("--json", "--plot", str(tmp_path / "o.png"))
    assert p.exit_code == 0, p.stderr
    out = json.loads(p.stdout)
    for k in ("theta_end_reduced", "theta_end_inertial", "omega_end_reduced",
              "omega_end_inertial", "max_theta_difference", "state_reduced",
              "state_inertial"):
        assert k in out
    assert -math.pi / 2 <= out["theta_end_inertial"] < math.pi / 2
    assert out["verdicts_agree"] and (tmp_path / "o.png").stat().st_size > 5000
    # EA = 1e4 N: the flag's path to the elastic model and its key in the JSON, as with a
    # stiffer tether, at a sixth of the steps (its physics: the elastic tests above)
    p = cli("--json", "--elastic", "1e4N", "--hold", "1")
    assert p.exit_code == 0 and "slack_intervals_elastic" in json.loads(p.stdout)


def test_tether_too_long():
    with pytest.raises(ValueError, match="too long"):
        Manoeuvre(**{**BASE, "length_initial": 2000e3})


def _controlled_gap(length: float, control: str, gains: dict) -> float:
    """Largest difference of (theta, theta', L~) at the reel-in's end and the run's end
    between the inertial model flying ``control`` and the dumbbell's compiled flight."""
    from tetherdyn.fidelity.inertial import simulate_inertial_controlled
    from tetherdyn.maps.control import fly_controlled

    m = Manoeuvre(altitude=300e3, mass_a=1e5, mass_b=500.0, length_initial=length,
                  ratio=5.0, c=0.3, theta0=0.2, hold=1.0)
    r = simulate_inertial_controlled(m, control, gains)
    s, ser = fly_controlled(0.3, 5.0, 0.2, control, gains, hold=1.0)
    i = int(np.argmin(np.abs(ser["tau"] - s["tau_reel"])))  # the reel-in's end is a step's
    return max(abs(r.theta_end - ser["theta"][i]), abs(r.omega_end - ser["omega"][i]),
               abs(r.theta[-1] - s["theta_end"]), abs(r.omega[-1] - s["omega_end"]),
               abs(r.extra["length"][-1] / length - s["length_final"]))


@pytest.mark.slow  # flies the controllers' kernel (~12 s of a core to compile cold)
def test_the_inertial_model_flies_a_tension_law_as_the_dumbbell_does_for_a_short_tether():
    # Kissel's law reads theta' from the model's own state (phi' - nu'); its gap to the
    # orbital-frame dumbbell is O(L / r): measured 3.0e-5 at L = 200 m (L / r = 3e-5),
    # 3.0e-4 at 2 km. The bound 3 L / r fails for a law flown from the wrong state.
    gap = _controlled_gap(200.0, "kissel", {"a": 4.0, "b": 1.0, "g": -1.0})
    assert gap < 3.0 * 200.0 / (scaling.R_EARTH + 300e3)


@pytest.mark.slow
def test_the_controlled_inertial_gap_shrinks_with_the_tether():
    near, far = (_controlled_gap(L, "rupp", {"a": 4.0, "b": 1.0}) for L in (200.0, 2e3))
    assert 7.0 < far / near < 13.0  # first order in L / r


def _rate_gap(length: float) -> tuple[float, float]:
    """The largest end difference (theta, theta', L~, tau_reel) between the inertial model
    flying rate damping and the dumbbell's compiled flight, and that of the least tension
    relative to the largest."""
    from tetherdyn.fidelity.inertial import simulate_inertial_controlled
    from tetherdyn.maps.control import fly_controlled

    m = Manoeuvre(altitude=300e3, mass_a=1e5, mass_b=500.0, length_initial=length,
                  ratio=2.0, c=0.5, theta0=0.1, hold=0.5, stop_ramp=0.5)
    r = simulate_inertial_controlled(m, "rate-damping", {"k": 0.6})
    s, _ = fly_controlled(0.5, 2.0, 0.1, "rate-damping", {"k": 0.6}, stop_ramp=0.5,
                          hold=0.5)
    scale = m.m_bar * m.orbit_rate**2 * length
    ends = max(abs(r.theta[-1] - s["theta_end"]), abs(r.omega[-1] - s["omega_end"]),
               abs(r.extra["length"][-1] / length - s["length_final"]),
               abs(r.tau_reel - s["tau_reel"]))
    # the least tension (the dumbbell locates it inside its steps; its largest is sampled
    # at the steps only, 7e-4 low here, so it is not compared)
    tension = abs(r.tension_min / scale - s["tension_min"]) / s["tension_max"]
    return ends, tension


@pytest.mark.slow  # flies the controllers' kernel (~12 s of a core to compile cold)
def test_the_inertial_model_flies_rate_damping_as_the_dumbbell_does_for_a_short_tether():
    # The reel L' = L Omega s (-c~ + k theta') read from the model's own state, the stop,
    # ramp and hold the dumbbell's: the ends (the state-dependent tau_reel among them) and
    # the constraint force's minimum within 3 L / r of the dumbbell's (measured 2.4e-5 and
    # 8.9e-6 of T~max at L = 200 m; 2.4e-4 at 2 km, first order in L / r). A reel read from
    # the wrong state, or a tension missing its r' term, fails the bound.
    ends, tension = _rate_gap(200.0)
    bound = 3.0 * 200.0 / (scaling.R_EARTH + 300e3)
    assert ends < bound and tension < bound


@pytest.mark.slow
def test_the_inertial_rate_damping_gap_shrinks_with_the_tether():
    near, far = (_rate_gap(L)[0] for L in (200.0, 2e3))
    assert 9.0 < far / near < 11.0  # first order in L / r (measured 9.8)


CONTROL_FLAGS = ("--altitude", "300km", "--mass-a", "1e5kg", "--mass-b", "500kg",
                 "--length-initial", "2km", "--ratio", "5", "--c", "0.3", "--theta0", "0.2",
                 "--hold", "1")


@pytest.mark.slow  # ~1.3 s under load: the inertial run at rtol 1e-12 through the CLI
def test_validate_control_flies_the_law_in_both_models(run_cli):
    p = run_cli("validate", *CONTROL_FLAGS, "--control", "kissel", "--gain", "g=-1",
                "--json")
    assert p.exit_code == 0, p.stderr
    out = json.loads(p.stdout)
    assert out["control"] == "kissel" and out["gains"]["g"] == -1.0 and out["verdicts_agree"]
    # O(L / r): 3.0e-4 measured at L = 2 km, r = 6678 km
    assert out["max_difference"] < 3.0 * 2e3 / (scaling.R_EARTH + 300e3)
    assert out["units"]["length_final_inertial"] == "m"
    assert out["units"]["tension_min_inertial"] == "N"


def test_validate_control_refuses_what_it_does_not_fly_in_one_line(run_cli):
    for extra, message in ((("--control", "rupp", "--beads", "10"), "does not take --beads"),
                           (("--gain", "a=4"), "--gain needs --control")):
        p = run_cli("validate", *CONTROL_FLAGS, *extra)
        assert p.exit_code == 2 and message in p.stderr, p.stderr
        assert "Traceback" not in p.stderr and len(p.stderr.strip().splitlines()) == 1
