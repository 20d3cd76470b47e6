"""The elastic tether flying the controllers through its winch (issue 25): an independent
integration of the same physics written here, the rigid limits at their expected orders, and
``validate --control ... --elastic`` with its gap to the dumbbell, with units."""

import json
import math

import numpy as np
import pytest
from scipy.integrate import solve_ivp

from tetherdyn.core import scaling
from tetherdyn.fidelity import Manoeuvre
from tetherdyn.fidelity.elastic import check_winch_mass, simulate_elastic_controlled
from tetherdyn.maps.control import fly_controlled

MU = scaling.MU_EARTH
ALT, MA, MB = 300e3, 1e5, 500.0


def _manoeuvre(length: float, **kw) -> Manoeuvre:
    return Manoeuvre(altitude=ALT, mass_a=MA, mass_b=MB, length_initial=length,
                     **{"ratio": 2.0, "c": 0.5, "theta0": 0.1, "hold": 0.5, **kw})


# ------------------------------------------------------------------ an independent flight


def _reference(m: Manoeuvre, control: str, gains: dict, ea: float, mw: float = 0.0,  # noqa: PLR0915 (the independent flight in one piece, as the notes write it)
               ) -> tuple[float, float, float]:
    """(theta, theta', l / L_i) at the end of the run, in polar coordinates: the CM's
    (r, nu) and the tether's (l, phi), so theta = phi - nu directly (the package integrates
    Cartesian CM and tether vectors), the two masses' gravity written out, the spring
    tension along the tether, the winch of the elastic_control module docstring, the
    exponential command without a ramp written out; solve_ivp at rtol 1e-12.
    """
    r0 = scaling.R_EARTH + ALT
    w = math.sqrt(MU / r0**3)
    M, mb = MA + MB, MA * MB / (MA + MB)
    li, c, R = m.length_initial, m.c, m.ratio
    t_r = math.log(R) / (c * w)

    def accelerations(y, T):
        """(r'', nu'', l'', phi'') of state (r, nu, l, phi, r', nu', l', phi', ...)."""
        r, nu, ell, phi, rd, nud, ld, phid = y[:8]
        # the masses at R +- arm * rho, in the CM's polar axes (e_r, e_nu)
        ca, sa = math.cos(phi - nu), math.sin(phi - nu)
        acc = []
        for arm, mass in ((MB / M, MA), (-MA / M, MB)):
            x, z = r + arm * ell * ca, arm * ell * sa
            d3 = (x * x + z * z) ** 1.5
            acc.append((-MU * x / d3, -MU * z / d3, mass))
        (gax, gaz, _), (gbx, gbz, _) = acc
        Ar, An = (MA * gax + MB * gbx) / M, (MA * gaz + MB * gbz) / M
        dgx, dgz = gax - gbx, gaz - gbz  # in (e_r, e_nu); to the tether's (e_l, e_phi)
        dgl, dgp = dgx * ca + dgz * sa, -dgx * sa + dgz * ca
        return (Ar + r * nud**2, (An - 2 * rd * nud) / r,
                dgl - T / mb + ell * phid**2, (dgp - 2 * ld * phid) / ell)

    def measured(y):
        return y[2], y[6], (y[7] - y[5]) / w

    def spring(ell, lu):
        return max(0.0, ea * (ell - lu) / lu) if ell > lu else 0.0

    def pair(y, T):
        return [*y[4:8], *accelerations(y, T)]

    def start(l0, ld0):
        return [r0, 0.0, l0, m.theta0, 0.0, w, ld0, w + m.omega0 * w]

    if control == "rate-damping":
        k = gains["k"]

        def f(s_of):
            def rhs(t, y):
                lud = y[8] * w * s_of(t) * (-c + k * measured(y)[2])
                return [*pair(y, spring(y[2], y[8])), lud]
            return rhs

        r = -c + k * m.omega0
        ddth = -2.0 * r * (1.0 + m.omega0) - 1.5 * math.sin(2.0 * m.theta0)
        T0 = mb * w * w * li * ((m.omega0 + 1) ** 2 - 1 + 3 * math.cos(m.theta0) ** 2
                                - (r * r + k * ddth))
        eps = T0 / ea
        y = [*start(li * (1 + eps), li * w * r * (1 + eps)), li]
        target = -math.log(R) + 0.5 * c * m.stop_ramp

        def stop(t, y):
            return math.log(y[8] / li) - target

        stop.terminal, stop.direction = True, -1
        opts = dict(method="DOP853", rtol=1e-12, atol=1e-14)
        a = solve_ivp(f(lambda t: 1.0), (0.0, 10 * t_r), y, events=[stop], **opts)
        assert a.status == 1
        t1, d = a.t[-1], m.stop_ramp / w
        b = solve_ivp(f(lambda t: 0.5 * (1 + math.cos(math.pi * min(1.0, (t - t1) / d)))),
                      (t1, t1 + d), a.y[:, -1], **opts)
        end = solve_ivp(f(lambda t: 0.0), (t1 + d, t1 + d + m.hold / w), b.y[:, -1], **opts)
    else:
        a_, b_, g_ = gains["a"], gains["b"], gains.get("g", 0.0)
        t_min, t_max = gains.get("t_min", 0.0), gains.get("t_max", math.inf)

        def command(t):
            return math.exp(-c * w * t) if t < t_r else 1.0 / R

        def winch(t, y):
            ell, ld, om = measured(y)
            lc = command(t)
            tt = a_ * (ell / li - lc) + b_ * ld / (li * w) + 3 * lc + g_ * om
            return mb * w * w * li * min(t_max, max(t_min, tt))

        def rhs(t, y):
            T = spring(y[2], y[8])
            return [*pair(y, T), y[9], (T - winch(t, y)) / mw]

        ld0 = -c * w * li
        tc0 = mb * w * w * li * min(t_max, max(t_min, 3.0 - b_ * c + g_ * m.omega0))
        x = 1.0 / (1.0 + tc0 / ea)
        y = [*start(li, ld0), li * x, ld0 * x]
        opts = dict(method="DOP853", rtol=1e-12, atol=1e-14)
        a = solve_ivp(rhs, (0.0, t_r), y, **opts)
        end = solve_ivp(rhs, (t_r, t_r + m.hold / w), a.y[:, -1], **opts)
    yk = end.y[:, -1]
    return yk[3] - yk[1], measured(yk)[2], yk[2] / li


@pytest.mark.parametrize("control, gains, kw, mw, ea", [
    ("rate-damping", {"k": 0.6}, {"stop_ramp": 0.5, "theta0": -0.3}, 0.0, 1e5),
    # Kissel's libration-rate feedback read from the tether's direction; a soft tether and
    # a heavy drum (the tether-reel mode's period 19 s): cheap
    ("kissel", {"a": 4.0, "b": 1.0, "g": -1.0}, {"theta0": 0.3, "omega0": 0.1}, 50.0, 1e5),
    # the winch tension at its upper limit for the first part of the reel-in (~6 s under
    # load: the tether-reel mode at rtol 1e-13)
    pytest.param("saturated", {"a": 4.0, "b": 1.0, "t_max": 2.0}, {"theta0": 0.2}, 50.0,
                 1e6, marks=pytest.mark.slow),
])
@pytest.mark.slow  # flies the controllers' kernel (~12 s of a core to compile cold)
def test_the_package_flies_the_elastic_controller_as_an_independent_integration(
        control, gains, kw, mw, ea):
    # A different formulation (polar coordinates of the CM and of the tether) of the same
    # equations: the end state agrees to 1e-8. The polar reference has converged to 1e-12
    # at rtol 1e-12 (its change from 1e-12 to 1e-13: 4e-12); the package's Cartesian CM
    # converges more slowly (theta's error 2e-7 at its default rtol 1e-10, 1.3e-8 at 1e-12,
    # rate damping on EA = 1e6 N), so it runs at 1e-13 here: measured 1.7e-10 (rate
    # damping, EA = 1e5 N), 1.2e-13 (Kissel), 7e-14 (saturated).
    m = _manoeuvre(20e3, **kw)
    ref = _reference(m, control, gains, ea, mw)
    r = simulate_elastic_controlled(m, control, ea, gains, winch_mass=mw or 10.0,
                                    rtol=1e-13)
    got = (r.theta[-1], r.omega[-1], r.extra["length"][-1] / m.length_initial)
    dth = (got[0] - ref[0] + math.pi) % (2 * math.pi) - math.pi
    assert abs(dth) < 1e-8 and abs(got[1] - ref[1]) < 1e-8 and abs(got[2] - ref[2]) < 1e-8
    if control == "saturated":  # the limit was active: the winch held T_max for a while
        t_w = r.extra["winch_tension"] / (m.m_bar * m.orbit_rate**2 * m.length_initial)
        assert np.mean(np.isclose(t_w, 2.0, rtol=1e-12)) > 0.05


# ------------------------------------------------------------------ the rigid limits


def _gap(m: Manoeuvre, control: str, gains: dict, ea: float, mw: float = 10.0) -> np.ndarray:
    """(theta, theta', l / L_i) at the run's end: elastic minus the compiled dumbbell."""
    s, _ = fly_controlled(m.c, m.ratio, m.theta0, control, gains, omega0=m.omega0,
                          stop_ramp=m.stop_ramp, hold=m.hold)
    r = simulate_elastic_controlled(m, control, ea, gains, winch_mass=mw)
    return np.array([r.theta[-1] - s["theta_end"], r.omega[-1] - s["omega_end"],
                     r.extra["length"][-1] / m.length_initial - s["length_final"]])


def _richardson(gaps: list[np.ndarray]) -> tuple[float, float]:
    """For gaps at a parameter halved twice: the ratio of the successive changes (2 at
    first order) and the extrapolated gap at the parameter's limit (its largest entry)."""
    d1, d2 = gaps[0] - gaps[1], gaps[1] - gaps[2]
    j = int(np.argmax(np.abs(d2)))
    return float(d1[j] / d2[j]), float(np.max(np.abs(2.0 * gaps[2] - gaps[1])))


@pytest.mark.slow  # flies the controllers' kernel (~12 s of a core to compile cold)
def test_the_rate_law_on_the_elastic_tether_tends_to_the_dumbbell_at_first_order_in_1_over_ea():
    # The ideal speed winch reels the unstretched length; the tether stretches by T / EA,
    # so the gap changes at first order in 1 / EA (successive changes in the ratio 2,
    # measured 2.0); what is left at EA -> oo is the two-mass model's own O(L / r) gap to
    # the orbital-frame dumbbell, below 3 L / r (the inertial model's bound, tests of
    # test_fidelity.py). L = 200 m: 3 L / r = 9e-5, T ~ 0.35 N, strains 7e-4 to 2e-4.
    # The rigid pair flying the same law (the inertial model) is the limit itself: the gap
    # to it halves with each doubling of EA (measured ratios 2.0).
    from tetherdyn.fidelity.inertial import simulate_inertial_controlled

    m = _manoeuvre(200.0, stop_ramp=0.5)
    gaps = [_gap(m, "rate-damping", {"k": 0.6}, ea) for ea in (500.0, 1000.0, 2000.0)]
    ratio, limit = _richardson(gaps)
    assert 1.8 < ratio < 2.2
    assert limit < 3.0 * 200.0 / (scaling.R_EARTH + ALT)
    r = simulate_inertial_controlled(m, "rate-damping", {"k": 0.6})
    s, _ = fly_controlled(m.c, m.ratio, m.theta0, "rate-damping", {"k": 0.6},
                          stop_ramp=m.stop_ramp, hold=m.hold)
    rigid = np.array([r.theta[-1] - s["theta_end"], r.omega[-1] - s["omega_end"],
                      r.extra["length"][-1] / m.length_initial - s["length_final"]])
    to_rigid = [np.max(np.abs(g - rigid)) for g in gaps]
    assert 1.8 < to_rigid[0] / to_rigid[1] < 2.2 and 1.8 < to_rigid[1] / to_rigid[2] < 2.2


@pytest.mark.slow  # ~5 s under load: three elastic runs with stiff tether-reel modes
def test_a_tension_law_on_the_elastic_tether_tends_to_the_rigid_run_at_first_order_in_m_w():
    # The brake winch's drum adds its mass m_w to the radial equation (T = T_w + m_w l_u''
    # on the slow manifold): the gap to the rigid two-mass model flying the same law in the
    # same gravity (the inertial model) halves with m_w (measured ratios 1.97, 1.99), and
    # the gap to the dumbbell tends to the rigid model's O(L / r), below 3 L / r = 9e-5 at
    # L = 200 m (the second-order Richardson extrapolation of three runs: measured 5.3e-5,
    # within 1e-6 of the rigid model's own gap, 5.2e-5: the residual is O(m_w^3)).
    # EA = 2 kN on 200 m (10 N/m): the tether-reel mode's period 6 to 9 s. EA hardly
    # enters: 8 kN moves the gap by 2e-6 of its 8e-3.
    from tetherdyn.fidelity.inertial import simulate_inertial_controlled

    m = _manoeuvre(200.0)
    gains = {"a": 4.0, "b": 1.0}
    gaps = [_gap(m, "rupp", gains, 2e3, mw) for mw in (20.0, 10.0, 5.0)]
    r = simulate_inertial_controlled(m, "rupp", gains)
    s, _ = fly_controlled(m.c, m.ratio, m.theta0, "rupp", gains, hold=m.hold)
    rigid = np.array([r.theta[-1] - s["theta_end"], r.omega[-1] - s["omega_end"],
                      r.extra["length"][-1] / m.length_initial - s["length_final"]])
    to_rigid = [np.max(np.abs(g - rigid)) for g in gaps]
    assert 1.8 < to_rigid[0] / to_rigid[1] < 2.2 and 1.8 < to_rigid[1] / to_rigid[2] < 2.2
    limit = (8.0 * gaps[2] - 6.0 * gaps[1] + gaps[0]) / 3.0
    assert np.max(np.abs(limit)) < 3.0 * 200.0 / (scaling.R_EARTH + ALT)
    assert np.max(np.abs(limit - rigid)) < 1e-5


def test_the_fidelity_models_fly_rate_damping_on_the_exponential_law_only():
    """The rate law feeds back on the exponential law's rate: the inertial and elastic
    models refuse another law before any flight (they flew it as the exponential)."""
    from tetherdyn.fidelity.inertial import simulate_inertial_controlled

    m = _manoeuvre(20e3, law="uniform")
    for fly in (lambda: simulate_inertial_controlled(m, "rate-damping", {"k": 0.6}),
                lambda: simulate_elastic_controlled(m, "rate-damping", 1e6, {"k": 0.6})):
        with pytest.raises(ValueError, match="law must be 'exponential', got 'uniform'"):
            fly()


def test_the_winch_mass_is_checked_at_the_boundary():
    with pytest.raises(ValueError, match="winch mass"):
        check_winch_mass(0.0)
    with pytest.raises(ValueError, match="winch mass"):
        check_winch_mass(math.nan)


# ------------------------------------------------------------------ validate


FLAGS = ("--altitude", "300km", "--mass-a", "1e5kg", "--mass-b", "500kg",
         "--length-initial", "20km", "--ratio", "2", "--c", "0.5", "--theta0", "0.1",
         "--hold", "0.5", "--stop-ramp", "0.5")


@pytest.mark.slow  # ~3.5 s under load: EA = 1e7 N, a thousand axial cycles
def test_validate_flies_the_rate_law_on_the_elastic_tether_and_reports_its_gap(run_cli):
    # EA = 1e7 N (a realistic tether): the gap to the dumbbell is reported with its units,
    # each the difference of the two runs' figures as written.
    p = run_cli("validate", *FLAGS, "--control", "rate-damping", "--gain", "k=0.6",
                "--elastic", "1e7N", "--json")
    assert p.exit_code == 0, p.stderr
    out = json.loads(p.stdout)
    assert out["model"].startswith("elastic") and out["stiffness"] == 1e7
    assert out["theta_end_difference"] == out["theta_end_elastic"] - out["theta_end_reduced"]
    assert out["length_final_difference"] == pytest.approx(
        out["length_final_elastic"] - out["length_final_reduced"], abs=1e-9)
    assert out["max_difference"] >= abs(out["theta_end_difference"])
    # its O(L / r) at 20 km (3 L / r = 9e-3), the strain's share on top of it small
    assert 0.0 < out["max_difference"] < 9e-3 and out["verdicts_agree"]
    assert (out["units"]["theta_end_difference"], out["units"]["length_final_difference"],
            out["units"]["stiffness"], out["units"]["tau_reel_elastic"]) == ("rad", "m", "N", "1")
    # every number of the JSON has its unit, the slack intervals' too (tau, 1)
    from tetherdyn.cli.validate import CONTROL_UNITS
    from tetherdyn.mission.units import missing_units

    assert missing_units({k: v for k, v in out.items() if k not in ("units", "inputs")},
                         out["units"]) == []
    assert CONTROL_UNITS["slack_intervals_elastic"] == "1"


@pytest.mark.slow  # flies the controllers' kernel (~12 s of a core to compile cold)
def test_validate_text_reports_the_elastic_tension_law_gap_with_units(run_cli, tmp_path):
    plot = tmp_path / "overlay.png"
    p = run_cli("validate", *FLAGS, "--control", "rupp", "--elastic", "1e5N",
                "--winch-mass", "40kg", "--plot", str(plot))
    assert plot.stat().st_size > 5000  # theta(tau) of both runs
    assert p.exit_code == 0, p.stderr
    text = p.stdout
    assert "difference of theta at the end" in text and "winch mass" in text
    assert "40 kg" in text and "100000 N" in text and "rad" in text


@pytest.mark.slow  # flies the controllers' kernel (~12 s of a core to compile cold)
def test_validate_flies_rate_damping_on_the_inertial_model_too(run_cli):
    # without --elastic the rigid pair reels L' = L Omega s (-c~ + k theta'): its gap to the
    # dumbbell is O(L / r) (2 km: 3 L / r = 9e-4; measured 2.4e-4), tau_reel its own
    flags = [f if f != "20km" else "2km" for f in FLAGS]
    p = run_cli("validate", *flags, "--control", "rate-damping", "--json")
    assert p.exit_code == 0, p.stderr
    out = json.loads(p.stdout)
    assert out["model"] == "inertial, rate-damping" and out["verdicts_agree"]
    assert out["max_difference"] < 3.0 * 2e3 / (scaling.R_EARTH + ALT)
    assert abs(out["tau_reel_difference"]) < 3.0 * 2e3 / (scaling.R_EARTH + ALT)
    assert out["units"]["tau_reel_inertial"] == "1" and "stiffness" not in out


@pytest.mark.slow  # flies the controllers' kernel (~12 s of a core to compile cold)
def test_validate_agrees_when_both_models_spin(run_cli):
    # k = 0 from 1.4 rad: both spin; the dumbbell names the direction (spinning_prograde),
    # the pair says "spinning": the verdicts agree (found by an outside audit: they did not)
    p = run_cli("validate", "--altitude", "300km", "--mass-a", "1e5", "--mass-b", "500",
                "--length-initial", "2km", "--ratio", "4", "--c", "0.5", "--hold", "0.5",
                "--theta0", "1.4", "--control", "rate-damping", "--gain", "k=0", "--json")
    assert p.exit_code == 0, p.stderr
    out = json.loads(p.stdout)
    assert out["state_reduced"].startswith("spinning") and out["state_inertial"] == "spinning"
    assert out["verdicts_agree"]


@pytest.mark.parametrize("extra, message", [
    (("--control", "rupp", "--winch-mass", "5kg"), "needs --control with a tension law"),
    (("--control", "rate-damping", "--elastic", "1e7N", "--winch-mass", "5kg"),
     "needs --control with a tension law"),
    (("--winch-mass", "5kg"), "is an option of --control"),
    (("--control", "rupp", "--elastic", "1e7N", "--winch-mass", "0kg"), "winch mass"),
    (("--control", "rupp", "--elastic", "1e7N", "--beads", "10"), "does not take --beads"),
    (("--control", "rupp", "--elastic", "1e7N", "--plot", "x.txt"), ".png"),
    # a run past its cap says what sets its step (it flies: the controllers' kernel, ~12 s
    # of a core to compile cold, so a slow check)
    pytest.param(("--control", "rupp", "--elastic", "1e7N", "--max-steps", "200"),
                 "the tether-reel mode's period, 0.875 s, sets the step",
                 marks=pytest.mark.slow),
])
def test_validate_control_refuses_in_one_line(run_cli, extra, message, monkeypatch):
    """Each refusal is one line, exit 2, and (but for the step cap, met in flight) made
    before anything flies."""
    if "--max-steps" not in extra:
        def no_flight(*args, **kwargs):
            raise AssertionError("flown before the inputs were checked")
        monkeypatch.setattr("tetherdyn.maps.control.fly_controlled", no_flight)
    p = run_cli("validate", *FLAGS, *extra)
    assert p.exit_code == 2 and message in p.stderr, p.stderr
    assert "Traceback" not in p.stderr and len(p.stderr.strip().splitlines()) == 1
