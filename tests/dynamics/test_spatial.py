"""The 3-D dumbbell (tetherdyn.dynamics.spatial, simulate(phi0=...)) against independent references.

References written here, sharing no code with the package:

- ``cartesian``: the reduced-mass relative position rho (3 components, not a unit vector)
  in the Hill frame, rho'' = -2 z x rho' + diag(3, 0, -1) rho - (T/L) rho, with the tension
  T solved from the second derivative of the constraint |rho|^2 = L^2:
  T = (rho.f + |rho'|^2 - L L'' - L'^2) / L, f = -2 z x rho' + G rho; at an abrupt stop
  the constraint's impulse removes the radial part of rho'. The length law (exponential,
  uniform, smooth stop) is written here from its formulas.
- ``angle_equations``: the notes' section 9 equations for (theta, phi) integrated directly
  (valid away from phi = +-pi/2), with the notes' tension formula.

Tolerances: the references run DOP853 at rtol 1e-12, the package at its default 1e-10; over
the few tens of time units of these runs both are good to ~1e-9, so 1e-7 on angles (rad)
and tension (m_bar Omega^2 L_i, values O(1)) leaves a margin of ~100 and still fails on any
wrong term (a wrong sign of the Coriolis term changes theta by O(1e-1)).
"""

import math

import numpy as np
import pytest
from click.testing import CliRunner
from scipy.integrate import solve_ivp

from tetherdyn import simulate
from tetherdyn.cli import cli
from tetherdyn.core.spatial import DEFAULT_HOLD_3D
from tetherdyn.dynamics.spatial import simulate_spatial

RTOL_REF, ATOL_REF = 1e-12, 1e-13
TOL = 1e-7


# --------------------------------------------------------------------------- references


def law_funcs(c, ratio, law, ramp):
    """(L, L', L'') of tau and the reel's duration, from the law formulas (laws docstring)."""
    tau_n = math.log(ratio) / c
    if law == "exponential":
        def f(p):
            v = math.exp(-c * p)
            return v, -c * v, c * c * v
    else:
        k = -(1.0 - 1.0 / ratio) / tau_n

        def f(p):
            return 1.0 + k * p, k, 0.0
    t1 = tau_n - ramp / 2.0
    dur = tau_n + ramp / 2.0

    def length(t):
        if t > dur:
            return 1.0 / ratio, 0.0, 0.0
        if ramp == 0.0 or t <= t1:
            return f(t)
        s = (t - t1) / ramp
        p = t1 + ramp * (s / 2.0 + math.sin(math.pi * s) / (2.0 * math.pi))
        p1 = (1.0 + math.cos(math.pi * s)) / 2.0
        p2 = -math.pi * math.sin(math.pi * s) / (2.0 * ramp)
        g, g1, g2 = f(p)
        return g, g1 * p1, g2 * p1 * p1 + g1 * p2

    return length, dur


def start_vector(theta, phi, dtheta, dphi):
    e = np.array([math.cos(phi) * math.cos(theta), math.cos(phi) * math.sin(theta),
                  math.sin(phi)])
    e_theta = np.array([-math.sin(theta), math.cos(theta), 0.0])
    e_phi = np.array([-math.sin(phi) * math.cos(theta), -math.sin(phi) * math.sin(theta),
                      math.cos(phi)])
    return e, dtheta * math.cos(phi) * e_theta + dphi * e_phi


def cartesian(c, ratio, theta0, omega0, phi0, dphi0, law, ramp, hold, t_eval):
    """(tau, rho unit vectors (3, n), tension (n,)) from the Cartesian Hill-frame model."""
    length, dur = law_funcs(c, ratio, law, ramp)

    def accel(t, s, in_reel):
        x, y, z, u, v, w = (float(q) for q in s)
        L, L1, L2 = length(t) if in_reel else (1.0 / ratio, 0.0, 0.0)
        fx, fy, fz = 2.0 * v + 3.0 * x, -2.0 * u, -z
        T = (x * fx + y * fy + z * fz + u * u + v * v + w * w - L * L2 - L1 * L1) / L
        k = T / L
        return [u, v, w, fx - k * x, fy - k * y, fz - k * z], T

    out_t, out_e, out_T = [], [], []
    e, w = start_vector(theta0, phi0, omega0, dphi0)
    L0, L10, _ = length(0.0)
    y = np.concatenate([L0 * e, L10 * e + L0 * w])
    for a, b, in_reel in ((0.0, dur, True), (dur, dur + hold, False)):
        if b <= a:
            continue

        def fun(t, s, in_reel=in_reel):
            return accel(t, s, in_reel)[0]

        te = t_eval[((t_eval >= a) if in_reel else (t_eval > a)) & (t_eval <= b)]
        sol = solve_ivp(fun, (a, b), y, method="DOP853", rtol=RTOL_REF, atol=ATOL_REF,
                        dense_output=True)
        assert sol.status == 0
        s = sol.sol(te)
        out_t.append(te)
        out_e.append(s[:3] / np.linalg.norm(s[:3], axis=0))
        out_T.append([accel(t, s[:, i], in_reel)[1] for i, t in enumerate(te)])
        y = sol.y[:, -1].copy()
        # the stop: L' jumps to 0, the constraint impulse removes the radial velocity
        u = y[:3] / np.linalg.norm(y[:3])
        y[3:] -= (y[3:] @ u) * u
    return np.concatenate(out_t), np.concatenate(out_e, axis=1), np.concatenate(out_T)


def angle_equations(c, ratio, theta0, omega0, phi0, dphi0, law, ramp, hold, t_eval):
    """(tau, theta, phi, tension) from the notes' section 9 equations."""
    length, dur = law_funcs(c, ratio, law, ramp)
    out = []
    y = [theta0, omega0, phi0, dphi0]
    for a, b, in_reel in ((0.0, dur, True), (dur, dur + hold, False)):
        if b <= a:
            continue

        def lv(t, in_reel=in_reel):
            return length(t) if in_reel else (1.0 / ratio, 0.0, 0.0)

        def fun(t, s, lv=lv):
            th, dth, ph, dph = s
            L, L1, _ = lv(t)
            k = L1 / L
            ddth = (-2.0 * k * (dth + 1.0) + 2.0 * math.tan(ph) * dph * (dth + 1.0)
                    - 1.5 * math.sin(2.0 * th))
            ddph = (-2.0 * k * dph - ((dth + 1.0) ** 2 + 3.0 * math.cos(th) ** 2)
                    * math.sin(ph) * math.cos(ph))
            return [dth, ddth, dph, ddph]

        te = t_eval[((t_eval >= a) if in_reel else (t_eval > a)) & (t_eval <= b)]
        sol = solve_ivp(fun, (a, b), y, method="DOP853", rtol=RTOL_REF, atol=ATOL_REF,
                        dense_output=True)
        s = sol.sol(te)
        for i, t in enumerate(te):
            th, dth, ph, dph = s[:, i]
            L, _, L2 = lv(t)
            T = L * ((dth + 1.0) ** 2 * math.cos(ph) ** 2 + dph**2
                     + 3.0 * math.cos(th) ** 2 * math.cos(ph) ** 2 - 1.0) - L2
            out.append((t, th, ph, T))
        y = sol.y[:, -1]
    return np.array(out).T


def unit_from_angles(theta, phi):
    return np.array([np.cos(phi) * np.cos(theta), np.cos(phi) * np.sin(theta), np.sin(phi)])


CASES = [
    # c, R, theta0, omega0, phi0, phi_rate0, law, stop_ramp
    (0.3, 10.0, 0.3, 0.0, 0.2, 0.0, "exponential", 0.0),
    (0.2, 5.0, 0.2, 0.0, -0.3, 0.2, "uniform", 0.0),
    (-0.3, 0.2, 0.2, 0.0, 0.1, -0.1, "exponential", 0.0),
    (-0.25, 0.4, -0.1, 0.05, 0.3, 0.0, "uniform", 0.0),
    (0.4, 8.0, 0.35, 0.0, 0.15, 0.05, "exponential", 1.0),
    (0.3, 4.0, 0.2, -0.1, -0.2, 0.3, "uniform", 2.0),
]
HOLD = 5.0


def _samples(r):
    """The package's samples, with the reel's last point (tau_r appears twice) dropped
    from the hold so that each tau has one tension."""
    keep = np.ones(r.tau.size, bool)
    keep[1:] &= np.diff(r.tau) != 0.0
    return keep


@pytest.mark.parametrize("case", CASES)
def test_against_cartesian_hill_frame(case):
    c, R, th0, om0, ph0, dph0, law, ramp = case
    r = simulate(c, R, th0, om0, phi0=ph0, phi_rate0=dph0, law=law, stop_ramp=ramp,
                 hold=HOLD)
    assert r.success and r.out_of_plane_method == "hold maximum"
    keep = _samples(r)
    tau, e_ref, T_ref = cartesian(c, R, th0, om0, ph0, dph0, law, ramp, HOLD, r.tau[keep])
    e = unit_from_angles(r.theta[keep], r.phi[keep])
    assert np.max(np.abs(e - e_ref)) < TOL
    assert np.max(np.abs(r.tension[keep] - T_ref)) < TOL
    assert abs(r.phi_end - math.asin(e_ref[2][np.argmin(np.abs(tau - r.tau_reel))])) < TOL


@pytest.mark.parametrize("case", CASES)
def test_against_angle_equations(case):
    c, R, th0, om0, ph0, dph0, law, ramp = case
    r = simulate(c, R, th0, om0, phi0=ph0, phi_rate0=dph0, law=law, stop_ramp=ramp,
                 hold=HOLD)
    keep = _samples(r)
    _, th, ph, T = angle_equations(c, R, th0, om0, ph0, dph0, law, ramp, HOLD, r.tau[keep])
    assert np.max(np.abs(r.theta[keep] - th)) < TOL
    assert np.max(np.abs(r.phi[keep] - ph)) < TOL
    assert np.max(np.abs(r.tension[keep] - T)) < TOL


# --------------------------------------------------------------------------- planar limit


PLANAR_KEYS = {
    "c", "ratio", "theta0", "omega0", "law", "hold", "tau_reel", "theta_end", "omega_end",
    "energy", "state", "direction", "amplitude", "tension_min", "tension_min_tau",
    "tension_max", "slack", "tumbled", "stop_ramp", "start_impulse", "stop_impulse",
    "stop_slack", "start_slack", "nfev", "status", "message", "rtol", "atol", "method",
    "slack_intervals", "margin",
}
SPATIAL_KEYS = {"phi0", "phi_rate0", "phi_end", "phi_rate_end", "phi_max",
                "out_of_plane_amplitude"}


def test_planar_limit_is_the_planar_model_exactly():
    base = simulate(0.3, 10.0, 0.25, 0.05, hold=3.0)
    for kw in ({"phi0": 0.0, "phi_rate0": 0.0}, {"phi0": -0.0}, {"phi_rate0": 0}):
        r = simulate(0.3, 10.0, 0.25, 0.05, hold=3.0, **kw)
        assert r.summary() == base.summary()
        np.testing.assert_array_equal(r.theta, base.theta)
        np.testing.assert_array_equal(r.tension, base.tension)
    s = base.summary()
    assert PLANAR_KEYS <= set(s) and SPATIAL_KEYS <= set(s)
    assert all(s[k] == 0.0 for k in SPATIAL_KEYS)
    with pytest.warns(DeprecationWarning, match="phi0="):  # a planar result has no phi
        assert not np.any(base.phi)
    # a planar run keeps the planar default hold (none), not the 3-D one
    assert simulate(0.3, 10.0, 0.25).hold == 0.0
    # the numbers are the planar model's: energy against tests/reference.py (independent)
    from reference import reference_energy

    e_ref, _, _ = reference_energy(0.3, 10.0, 0.25, 0.05)
    assert abs(base.energy - e_ref) < 1e-9


def test_unit_vector_integrator_at_phi_zero_stays_in_plane_and_matches_planar():
    base = simulate(0.3, 10.0, 0.25, 0.05, hold=3.0)
    r = simulate_spatial(0.3, 10.0, 0.25, 0.05, 0.0, 0.0, hold=3.0)
    assert not np.any(r.phi)  # e_z'' = -(1 + lambda) e_z - ...: exactly 0 from 0
    np.testing.assert_allclose(r.theta, base.theta, rtol=0, atol=1e-8)
    np.testing.assert_allclose(r.tension, base.tension, rtol=0, atol=1e-8)
    assert abs(r.energy - base.energy) < 1e-9 and r.state == base.state


# --------------------------------------------------------------------------- E3


def e3_of(r):
    c2 = np.cos(r.phi) ** 2
    return (0.5 * (r.phi_rate**2 + r.omega**2 * c2) + 0.5 * np.sin(r.phi) ** 2
            + 1.5 * (1.0 - c2 * np.cos(r.theta) ** 2))


def test_e3_conserved_over_a_long_hold():
    """A libration 0.3 rad out of plane, held 120 time units (~33 in-plane and ~38
    out-of-plane periods): E3 (computed here from the angles) constant to 3e-9 relative.
    The error grows linearly, ~1.5e-11 per unit time at rtol 1e-10 (measured 3.2e-9 over
    200): a drift of 1e-6 (a missing Baumgarte term, a wrong Coriolis sign) fails."""
    r = simulate(0.3, 10.0, 0.2, 0.0, phi0=0.03, phi_rate0=0.01, hold=120.0)
    assert r.state == "oscillating" and r.phi_max > 0.25
    e3 = e3_of(r)[r.phase == 1]
    assert np.max(np.abs(e3 - e3[0])) / e3[0] < 3e-9
    assert abs(e3[0] - r.energy) < 1e-9
    # and E3 is not constant while the length changes (the test can fail)
    assert np.ptp(e3_of(r)[r.phase == 0]) > 1e-3


@pytest.mark.parametrize("theta0, phi0, dphi0, e3", [
    (1.2, 0.4, 0.2, 1.49), (0.3, 0.9, 0.2, 1.4999), (-0.8, -0.5, -0.3, 1.49),
    (0.3, 0.75, 0.0, 1.4999),
])
def test_e3_below_separatrix_never_reaches_the_horizontal(theta0, phi0, dphi0, e3):
    """A pure hold (c~ = 0, R = 1) started with E3 just under 3/2 (theta'0 solved here from
    E3): e_x^2 >= 1 - 2 E3/3 > 0 throughout 60 time units, no passage, 'oscillating'."""
    rest = (0.5 * dphi0**2 + 0.5 * math.sin(phi0) ** 2
            + 1.5 * (1.0 - math.cos(phi0) ** 2 * math.cos(theta0) ** 2))
    omega0 = math.sqrt(2.0 * (e3 - rest)) / math.cos(phi0)
    r = simulate(0.0, 1.0, theta0, omega0, phi0=phi0, phi_rate0=dphi0, hold=60.0)
    assert abs(r.energy - e3) < 1e-12 and abs(float(e3_of(r)[0]) - e3) < 1e-12
    ex = np.cos(r.theta) * np.cos(r.phi)
    assert np.min(ex * ex) >= 1.0 - e3 / 1.5 - 1e-9
    assert r.state == "oscillating" and r.passages == 0
    assert r.amplitude == pytest.approx(math.asin(math.sqrt(2.0 * e3 / 3.0)), abs=1e-12)


def test_e3_above_separatrix_spins_or_is_undetermined():
    """Just above 3/2 in the plane's neighbourhood the tether passes the horizontal."""
    r = simulate(0.0, 1.0, 0.0, math.sqrt(3.0) * 1.01, phi0=0.01, hold=50.0)
    assert r.energy > 1.5 and r.state == "spinning" and r.passages > 0
    short = simulate(0.0, 1.0, 0.0, math.sqrt(3.0) * 1.01, phi0=0.01, hold=0.5)
    assert short.state == "undetermined" and short.hold == 0.5


def test_default_hold_for_3d():
    r = simulate(0.3, 10.0, 0.2, phi0=0.01)
    assert r.hold == DEFAULT_HOLD_3D and r.phase[-1] == 1 and r.state == "oscillating"
    # a spin: the default hold ends at the first passage (e_x = 0 there, to the root
    # finder's accuracy); an explicit hold runs in full and sees more passages
    s = simulate(0.3, 10.0, 0.3, phi0=0.2)
    assert s.state == "spinning" and 0.0 < s.hold < DEFAULT_HOLD_3D and s.passages == 1
    assert abs(math.cos(s.theta[-1]) * math.cos(s.phi[-1])) < 1e-9
    assert s.tau[-1] == pytest.approx(s.tau_reel + s.hold)
    full = simulate(0.3, 10.0, 0.3, phi0=0.2, hold=10.0)
    assert full.hold == 10.0 and full.passages > 1 and full.state == "spinning"


# --------------------------------------------------------------------------- the pole


#: theta'0 that sends the tether from (theta, phi, phi') = (0, 1.2, 1.2) over the orbit
#: normal (found with scipy.optimize.minimize_scalar on the distance of phi_max to pi/2).
OVER_THE_POLE = -1.0287143443799416


def _cartesian_hold(theta0, omega0, phi0, dphi0, t_eval):
    """The Cartesian reference for a pure hold at L = 1: (unit vectors, tension)."""
    def parts(s):
        x, y, z, u, v, w = (float(q) for q in s)
        fx, fy, fz = 2.0 * v + 3.0 * x, -2.0 * u, -z
        T = x * fx + y * fy + z * fz + u * u + v * v + w * w
        return [u, v, w, fx - T * x, fy - T * y, fz - T * z], T

    def fun(t, s):
        return parts(s)[0]

    e, w = start_vector(theta0, phi0, omega0, dphi0)
    sol = solve_ivp(fun, (0.0, t_eval[-1]), np.concatenate([e, w]), method="DOP853",
                    rtol=RTOL_REF, atol=ATOL_REF, dense_output=True)
    s = sol.sol(t_eval)
    T = np.array([parts(s[:, i])[1] for i in range(t_eval.size)])
    return s[:3] / np.linalg.norm(s[:3], axis=0), T


def test_through_the_orbit_normal():
    """A tether sent over the orbit normal (theta'0 found by minimising the distance to the
    pole: |phi| reaches pi/2 within 1e-9 rad, where tan(phi) in the angle equations is
    ~1e11): the unit vector integrates through it, matches the Cartesian reference, E3
    holds. A start on the pole itself (phi0 = pi/2) works too."""
    r = simulate_spatial(0.0, 1.0, 0.0, OVER_THE_POLE, 1.2, 1.2, hold=12.0)
    assert r.success and r.phi_max > 0.5 * math.pi - 1e-9
    e_ref, T_ref = _cartesian_hold(0.0, OVER_THE_POLE, 1.2, 1.2, r.tau)
    e = unit_from_angles(r.theta, r.phi)
    assert np.max(np.abs(e - e_ref)) < TOL
    assert np.max(np.abs(r.tension - T_ref)) < TOL
    e3 = e3_of(r)
    finite = np.isfinite(e3)  # theta' is infinite exactly on the pole only
    assert np.max(np.abs(e3[finite] - r.energy)) < 1e-8
    on = simulate_spatial(0.0, 1.0, 0.3, 0.0, 0.5 * math.pi, -0.8, hold=12.0)
    e_ref, T_ref = _cartesian_hold(0.3, 0.0, 0.5 * math.pi, -0.8, on.tau)
    assert np.max(np.abs(unit_from_angles(on.theta, on.phi) - e_ref)) < TOL
    assert on.phi_max == 0.5 * math.pi


# --------------------------------------------------------------------------- amplification


def test_small_phi_amplification_at_the_lower_equilibrium():
    """1 deg out of plane at the lower equilibrium, R = 10: phi obeys
    phi'' - 2 c~ phi' + w^2 phi = 0, w^2 = 1 + 3 cos^2 x1* (theta stays at x1*), solved here
    in closed form; the end of the reel-in agrees to 2 % (nonlinear terms are O(phi^2),
    phi ~ 0.2 rad at the end), the hold's amplitude is about R times phi0."""
    c, R = 0.3, 10.0
    x1 = 0.5 * math.asin(4.0 * c / 3.0)
    phi0 = math.radians(1.0)
    r = simulate(c, R, x1, 0.0, phi0=phi0)
    w2 = 1.0 + 3.0 * math.cos(x1) ** 2
    wd = math.sqrt(w2 - c * c)
    t = r.tau_reel
    g = math.exp(c * t)
    a, b = phi0, -c * phi0 / wd
    phi_lin = g * (a * math.cos(wd * t) + b * math.sin(wd * t))
    dphi_lin = c * phi_lin + g * wd * (-a * math.sin(wd * t) + b * math.cos(wd * t))
    amp_lin = math.hypot(phi_lin, dphi_lin / math.sqrt(w2))
    amp_end = math.hypot(r.phi_end, r.phi_rate_end / math.sqrt(w2))
    assert amp_end == pytest.approx(amp_lin, rel=0.02)
    assert abs(r.theta_end - x1) < 0.02  # theta stays near x1* (second-order coupling)
    factor = r.out_of_plane_amplitude / phi0
    assert 0.8 * R < factor < 1.3 * R
    # the growth of the envelope is exp(c~ tau_r) = R for the linearisation
    assert g == pytest.approx(R, rel=1e-12)


# --------------------------------------------------------------------------- CLI


def test_cli_simulate_phi0_json():
    import json

    res = CliRunner().invoke(cli, ["simulate", "--c", "0.3", "--ratio", "10", "--theta0",
                                   "0.2", "--phi0", "1deg", "--phi-rate0", "0.01", "--json"])
    assert res.exit_code == 0, res.output
    out = json.loads(res.output)
    assert SPATIAL_KEYS | PLANAR_KEYS <= set(out)
    assert out["phi0"] == pytest.approx(math.radians(1.0))
    assert out["hold"] == pytest.approx(DEFAULT_HOLD_3D)
    assert out["state"] in ("oscillating", "spinning", "undetermined")
    planar = json.loads(CliRunner().invoke(cli, ["simulate", "--c", "0.3", "--ratio", "10",
                                                 "--theta0", "0.2", "--json"]).output)
    assert planar["hold"] == 0.0 and planar["phi_end"] == 0.0


@pytest.mark.parametrize("args", [["--phi0", "abc"], ["--phi0", "100deg"],
                                  ["--phi-rate0", "nan"], ["--phi0", "inf"]])
def test_cli_simulate_bad_phi(args):
    res = CliRunner().invoke(cli, ["simulate", "--c", "0.3", "--ratio", "10", "--theta0",
                                   "0.2", *args])
    assert res.exit_code == 2
    assert res.output.strip().splitlines()[-1].startswith("error:")


def test_library_bad_phi():
    with pytest.raises(ValueError, match="phi0"):
        simulate(0.3, 10.0, 0.2, phi0=2.0)
    with pytest.raises(TypeError, match="phi_rate0"):
        simulate(0.3, 10.0, 0.2, phi_rate0="1")
    with pytest.raises(ValueError, match="phi0"):
        simulate(0.3, 10.0, 0.2, phi0=math.nan)


# --------------------------------------------------------------------------- equilibria


def _phi_accel(theta, dtheta, phi, dphi, c):
    """phi'' from the notes' section 9 equation, exponential law (L~'/L~ = -c~)."""
    return (2.0 * c * dphi - ((dtheta + 1.0) ** 2 + 3.0 * math.cos(theta) ** 2)
            * math.sin(phi) * math.cos(phi))


@pytest.mark.parametrize("c", [-0.5, -0.2, 0.0, 0.3, 0.7, 0.75])
def test_out_of_plane_linearisation(c):
    from tetherdyn.core.equilibria import equilibria

    h = 1e-6
    for e in equilibria(c):
        o = e.out_of_plane
        # the Jacobian by central differences of the nonlinear phi equation at phi = 0
        th = e.theta
        d_phi = (_phi_accel(th, 0.0, h, 0.0, c) - _phi_accel(th, 0.0, -h, 0.0, c)) / (2 * h)
        d_dphi = (_phi_accel(th, 0.0, 0.0, h, c) - _phi_accel(th, 0.0, 0.0, -h, c)) / (2 * h)
        np.testing.assert_allclose(o.jacobian, [[0.0, 1.0], [d_phi, d_dphi]], atol=1e-8)
        assert o.frequency == pytest.approx(math.sqrt(-d_phi), rel=1e-8)
        ev = np.sort_complex(np.linalg.eigvals(np.array([[0.0, 1.0], [d_phi, d_dphi]])))
        np.testing.assert_allclose(np.sort_complex(o.eigenvalues), ev, atol=1e-7)
        expected = "center" if c == 0 else ("unstable focus" if c > 0 else "stable focus")
        assert o.type == expected


@pytest.mark.parametrize("c, ratio", [(0.3, 10.0), (0.1, 3.0), (0.7, 20.0), (-0.3, 0.2)])
def test_out_of_plane_growth_over_the_reel_in(c, ratio):
    """Integrate the linear phi equation over tau_r = ln(R)/c~ from two starts: the
    envelope sqrt(phi^2 + ((phi' - c~ phi)/w_d)^2) (exact for the anti-damped oscillator)
    grows by exactly R."""
    from tetherdyn.core.equilibria import equilibria

    lower = equilibria(c)[0]
    w2 = 1.0 + 3.0 * math.cos(lower.theta) ** 2
    wd = math.sqrt(w2 - c * c)
    tau_r = math.log(ratio) / c
    for y0 in ([1e-3, 0.0], [0.0, 1e-3]):
        sol = solve_ivp(lambda t, y: [y[1], 2.0 * c * y[1] - w2 * y[0]], (0.0, tau_r), y0,
                        method="DOP853", rtol=1e-12, atol=1e-16)

        def env(y):
            return math.hypot(y[0], (y[1] - c * y[0]) / wd)

        measured = env(sol.y[:, -1]) / env(y0)
        assert measured == pytest.approx(lower.out_of_plane.growth(ratio), rel=1e-8)
        assert measured == pytest.approx(ratio, rel=1e-8)


def test_cli_equilibria_out_of_plane():
    import json

    res = CliRunner().invoke(cli, ["equilibria", "--c", "0.3", "--ratio", "10", "--json"])
    assert res.exit_code == 0, res.output
    out = json.loads(res.output)
    lower = out["equilibria"][0]
    assert {"theta", "eigenvalues", "type", "label"} <= set(lower)  # the planar keys stay
    o = lower["out_of_plane"]
    assert o["type"] == "unstable focus" and o["growth"] == pytest.approx(10.0)
    assert o["frequency"] == pytest.approx(math.sqrt(1 + 3 * math.cos(lower["theta"]) ** 2))
    plain = json.loads(CliRunner().invoke(cli, ["equilibria", "--c", "0.3", "--json"]).output)
    assert "growth" not in plain["equilibria"][0]["out_of_plane"]
    bad = CliRunner().invoke(cli, ["equilibria", "--c", "0.3", "--ratio", "0.5"])
    assert bad.exit_code == 2 and bad.output.strip().startswith("error:")


# --------------------------------------------------------------------------- figure


def test_amplification_study_and_its_figure():
    """The measured factors follow the linearisation's R (the envelope growth exp(c~ tau_r))
    within 35 % (the O(1) phase factor of the focus and the in-plane libration's
    modulation of the frequency); the figure draws exactly those numbers."""
    from tetherdyn.dynamics.amplification import amplification
    from tetherdyn.plots.spatial import plot_amplification

    amp = amplification([0.1, 0.5], [2.0, 10.0])
    assert np.all(amp.state == "oscillating")
    np.testing.assert_allclose(amp.factor, amp.linear, rtol=0.35)
    ax = plot_amplification(amp).axes[0]
    lines = {ln.get_label(): ln for ln in ax.get_lines()}
    np.testing.assert_array_equal(lines[r"$\tilde c$ = 0.1"].get_ydata(), amp.factor[0])
    lin = next(ln for k, ln in lines.items() if k.startswith("linearisation"))
    np.testing.assert_array_equal(lin.get_ydata(), [2.0, 10.0])
    assert ax.get_xscale() == "log" and "R" in ax.get_xlabel()
    with pytest.raises(ValueError, match="c must be"):
        amplification([0.8], [2.0])


def test_phi0_at_the_orbit_normal_is_refused_as_the_compressed_equilibrium(run_cli):
    # e = +-z, e' = 0: Hill's z'' + z = 0 holds it there with tension L~ (0 - 1) - L~'' < 0
    for phi0 in (math.pi / 2, -math.pi / 2):
        with pytest.raises(ValueError, match="equilibrium along the orbit normal"):
            simulate(0.2, 10.0, 0.1, phi0=phi0)
    r = run_cli("simulate", "--c", "0.2", "--ratio", "10", "--theta0", "0.1", "--phi0",
                "90deg")
    assert r.exit_code == 2 and r.stderr.count("\n") == 1
    assert r.stderr.startswith("error: phi0 = +-pi/2") and "compressed" in r.stderr
