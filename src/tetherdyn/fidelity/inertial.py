"""Two point masses in exact inverse-square gravity (optionally J2) on a rigid tether.

Planar, inertial frame. The centre of mass R is free; the tether vector is
rho = r_a - r_b = L(t) (cos phi, sin phi) with L prescribed by the length law, so that

    M R''  = m_a g(r_a) + m_b g(r_b)
    phi''  = (dg . e_phi - 2 L' phi') / L
    T      = m_bar (dg . e_r - L'' + L phi'^2)         (the constraint force)

with dg = g(r_a) - g(r_b), r_a = R + (m_b/M) rho, r_b = R - (m_a/M) rho. The angle from the
local vertical of the actual CM is theta = phi - nu, nu the CM's polar angle; theta > 0 leans
toward the orbital motion, as in the reduced model. To first order in L/r the dg terms give
the reduced model's -(3/2) Omega^2 L sin 2 theta and its tension.

**In 3-D** (:func:`simulate_inertial_3d`): the planar model extended out of the orbital
plane. Inertial frame
with the initial orbit in the x-y plane (the equator when J2 is on). The centre of mass R
is free; the tether vector is rho = r_a - r_b = L(t) e with |e| = 1 and L prescribed by the
length law, so that (SI, dot = d/dt)

    M R''  = m_a g(r_a) + m_b g(r_b)
    e''    = a - lambda e,     a = (dg - 2 L' e') / L,
    lambda = (e.a + |e'|^2 + 2 k e.e' + (k^2/2)(|e|^2 - 1)) / |e|^2,
    T      = m_bar (L lambda - L'')                    (the constraint force)

with dg = g(r_a) - g(r_b), r_a = R + (m_b/M) rho, r_b = R - (m_a/M) rho. lambda enforces
e.e'' = -|e'|^2 (so |e| = 1); the k terms (a Baumgarte term, k = Omega0, zero on the
constraint) damp the integrator's norm error. On the plane this is the planar model:
lambda L = dg.e_r + L phi'^2.

Angles are taken in the local-vertical/local-horizontal frame of the actual centre of mass:
x = R/|R| (local vertical), z = h/|h| with h = R x R' (orbit normal), y = z x x. With
e_H = (e.x, e.y, e.z), theta = atan2(e_H,y, e_H,x) and phi = asin(e_H,z), exactly as in the
reduced model. Their rates use the rate of e relative to that frame, e' - w_f x e, with the
frame's angular velocity w_f = (|h|/r^2) z + (r (R''.z)/|h|) x (the second term turns the
orbit plane about the local vertical; zero without out-of-plane force).
"""

from __future__ import annotations

import math
from typing import Any

import numpy as np

from tetherdyn.core import limits, scaling
from tetherdyn.core.spatial import angles, unit_rate, unit_vector

from . import gravity, manoeuvre, runs
from .manoeuvre import Manoeuvre, SILength, initial_orbit
from .runs import Trajectory, integrate, rigid_slack


def _rhs(m: Manoeuvre, j2: bool):
    mb = m.m_bar
    length = manoeuvre.SILength(m)

    def f(t: float, s: np.ndarray) -> list[float]:
        X, Y, VX, VY, phi, dphi = s
        L, Ld, _ = length(t)
        c, sn = math.cos(phi), math.sin(phi)
        ax, ay, dgx, dgy = gravity.pair_gravity(X, Y, L * c, L * sn, m, j2)
        ddphi = ((-dgx * sn + dgy * c) - 2.0 * Ld * dphi) / L
        return [VX, VY, ax, ay, dphi, ddphi]

    def tension(t: np.ndarray, s: np.ndarray, reel: bool | None = None) -> np.ndarray:
        """T (N) at times t (s) and states s (6, t.size), vectorised."""
        X, Y, _, _, phi, dphi = s
        L, _, Ldd = length.arrays(t, reel)
        c, sn = np.cos(phi), np.sin(phi)
        _, _, dgx, dgy = gravity.pair_gravity(X, Y, L * c, L * sn, m, j2)
        return mb * (dgx * c + dgy * sn - Ldd + L * dphi * dphi)

    return f, tension


def simulate_inertial(m: Manoeuvre, *, j2: bool = False, rtol: float = 1e-12,
                      samples_per_unit: float = limits.SAMPLES_PER_UNIT,
                      max_steps: float | None = limits.VALIDATE_MAX_STEPS,
                      progress=None) -> Trajectory:
    """Run the inertial rigid two-mass model (exact inverse-square gravity, optionally J2).

    Parameters
    ----------
    m : Manoeuvre
        The manoeuvre.
    j2 : bool
        Earth's J2 (equatorial orbit).
    rtol : float
        DOP853 relative tolerance.
    samples_per_unit : float
        Samples per unit tau.
    max_steps, progress
        The step cap and progress callback, as :func:`~tetherdyn.fidelity.runs.run_model`.

    Returns
    -------
    Trajectory
        theta (rad) from the local vertical of the CM, tension (the constraint force, N;
        <= 0 is slack), and the orbit in ``extra`` (x, y, vx, vy in m and m/s; nu, phi rad).

    Examples
    --------
    >>> from tetherdyn.fidelity import Manoeuvre
    >>> m = Manoeuvre(altitude=300e3, mass_a=1e5, mass_b=500.0, length_initial=20e3,
    ...               ratio=2.0, c=0.5, theta0=0.1, hold=0.5)
    >>> r = simulate_inertial(m)
    >>> r.state, round(r.theta_end, 3), round(r.tension_max, 3)
    ('oscillating', 0.807, 37.384)
    """
    f, tension = _rhs(m, j2)
    x0, y0, vx0, vy0 = manoeuvre.initial_orbit(m, j2)
    nu_dot0 = vy0 / x0
    s0 = [x0, y0, vx0, vy0, m.theta0, nu_dot0 + m.omega0 * m.orbit_rate]
    atol = [1e-7, 1e-7, 1e-10, 1e-10, 1e-13, 1e-16]
    t, s, nfev, pieces = runs.run_model("the inertial model", f, s0, m, rtol=rtol, atol=atol,
                                   samples_per_unit=samples_per_unit, max_steps=max_steps,
                                   progress=progress)
    # exact extremes and slack (T <= 0) of the constraint force on the dense output
    ext = runs.scan_pieces(pieces, tension, m)
    nu, nu_dot = gravity.frame_angles(s[0], s[1], s[2], s[3])
    return runs.planar_trajectory(
        "inertial" + (" + J2" if j2 else ""), m, t, s[4] - nu, (s[5] - nu_dot) / m.orbit_rate,
        tension(t, s), ext, ext.intervals, nfev,
        {"x": s[0], "y": s[1], "vx": s[2], "vy": s[3], "nu": nu, "nu_dot": nu_dot,
         "phi": s[4], "phi_dot": s[5]})


def invariants(m: Manoeuvre, traj: Trajectory) -> tuple[np.ndarray, np.ndarray]:
    """Total energy and angular momentum along a constant-length run without J2, both
    conserved exactly by the equations.

    Parameters
    ----------
    m : Manoeuvre
        The manoeuvre (ratio ~ 1: the length held).
    traj : Trajectory
        Its :func:`simulate_inertial` run.

    Returns
    -------
    (ndarray, ndarray)
        Energy (J) and angular momentum (kg m^2/s) at the samples.

    Examples
    --------
    >>> from dataclasses import replace
    >>> from tetherdyn.fidelity import Manoeuvre
    >>> m = Manoeuvre(altitude=300e3, mass_a=1e5, mass_b=500.0, length_initial=20e3,
    ...               ratio=2.0, c=0.5, theta0=0.1, hold=0.5)
    >>> held = replace(m, ratio=1 + 1e-12, c=1e-12, hold=6.0)
    >>> e, h = invariants(held, simulate_inertial(held))
    >>> bool(abs(e[-1] / e[0] - 1) < 1e-10 and abs(h[-1] / h[0] - 1) < 1e-10)
    True
    """
    from tetherdyn.core import scaling

    e = traj.extra
    M = m.mass_a + m.mass_b
    L = m.length_initial
    fa, fb = m.arms
    c, s = np.cos(e["phi"]), np.sin(e["phi"])
    ra = np.hypot(e["x"] + fa * L * c, e["y"] + fa * L * s)
    rb = np.hypot(e["x"] - fb * L * c, e["y"] - fb * L * s)
    kinetic = 0.5 * M * (e["vx"] ** 2 + e["vy"] ** 2) + 0.5 * m.m_bar * L**2 * e["phi_dot"] ** 2
    potential = -scaling.MU_EARTH * (m.mass_a / ra + m.mass_b / rb)
    h = M * (e["x"] * e["vy"] - e["y"] * e["vx"]) + m.m_bar * L**2 * e["phi_dot"]
    return kinetic + potential, h


def simulate_inertial_controlled(m: Manoeuvre, control: str,
                                 gains: dict[str, float] | None = None, *, j2: bool = False,
                                 rtol: float = 1e-12,
                                 samples_per_unit: float = limits.SAMPLES_PER_UNIT,
                                 max_steps: float | None = limits.VALIDATE_MAX_STEPS,
                                 progress=None) -> Trajectory:
    """The inertial rigid two-mass model flying a tension law of
    :mod:`tetherdyn.core.control` from its own state.

    The length becomes a state (L, L'), as in the dumbbell's tension laws, with the radial
    equation of the constrained pair L'' = L phi'^2 + dg . e_r - T / m_bar beside the
    module's phi''. The law reads its inputs from this model's state: L~ = L / L_i,
    L~' = L' / (L_i Omega0), theta' = (phi' - nu') / Omega0 (nu the CM's polar angle), and
    the command L~c(tau) is the manoeuvre's length law; T = m_bar Omega0^2 L_i T~. In a
    circular orbit with L << r this is the orbital-frame dumbbell (to O(L / r)). A rate
    law makes L a state through the reel rate instead (``control`` below).

    Parameters
    ----------
    m : Manoeuvre
        The manoeuvre (its law the command).
    control : str
        A name of :data:`tetherdyn.core.control.CONTROLLERS`: a tension law, or rate
        damping (its reel L' = L Omega0 s (-c~ + k theta'), its stop, ramp and hold the
        dumbbell's: :func:`tetherdyn.fidelity.runs.fly_rate_law`).
    gains : dict, optional
        Its gains (defaults for the others).
    j2, rtol, samples_per_unit, max_steps, progress
        As :func:`simulate_inertial`.

    Returns
    -------
    Trajectory
        As :func:`simulate_inertial`; ``extra["length"]`` is L (m); ``slack`` is a
        tension at or below zero (commanded, or the constraint force of a rate law);
        ``tau_reel`` a rate law's stop.

    Examples
    --------
    >>> from tetherdyn.fidelity import Manoeuvre
    >>> m = Manoeuvre(altitude=300e3, mass_a=1e5, mass_b=500.0, length_initial=2e3,
    ...               ratio=5.0, c=0.3, theta0=0.2, hold=1.0)
    >>> r = simulate_inertial_controlled(m, "rupp", {"a": 4, "b": 1})
    >>> r.state, round(float(r.extra["length"][-1]) / 2e3, 2)  # the law's 1/R, not yet
    ('oscillating', 0.19)
    """
    from tetherdyn.core import control as _control

    ctl = _control.get_controller(control)
    gp = ctl.params(gains)
    ctl.check_law(m.law)
    if ctl.kind == _control.RATE:
        return _rate_law(m, control, gp, j2, rtol, samples_per_unit, max_steps, progress)
    w, li, mb = m.orbit_rate, m.length_initial, m.m_bar
    scale = mb * w * w * li
    command = manoeuvre.SILength(m)

    def law(t: float, X: float, Y: float, VX: float, VY: float, dphi: float, L: float,
            Ld: float) -> float:
        nu_dot = (X * VY - Y * VX) / (X * X + Y * Y)
        lc = command(t)[0] / li
        return scale * _control.commanded_tension(gp[0], gp[1], gp[2], gp[3], gp[4], L / li,
                                                  Ld / (li * w), (dphi - nu_dot) / w, lc)

    def f(t: float, s: np.ndarray) -> list[float]:
        X, Y, VX, VY, phi, dphi, L, Ld = s
        c, sn = math.cos(phi), math.sin(phi)
        ax, ay, dgx, dgy = gravity.pair_gravity(X, Y, L * c, L * sn, m, j2)
        T = law(t, X, Y, VX, VY, dphi, L, Ld)
        ddphi = ((-dgx * sn + dgy * c) - 2.0 * Ld * dphi) / L
        return [VX, VY, ax, ay, dphi, ddphi, Ld, L * dphi * dphi + dgx * c + dgy * sn - T / mb]

    def tension(t: np.ndarray, s: np.ndarray, reel: bool | None = None) -> np.ndarray:
        """T (N) at times t (s) and states s (8, t.size)."""
        return np.array([law(float(tk), *(float(v) for v in s[(0, 1, 2, 3, 5, 6, 7), k]))
                         for k, tk in enumerate(np.atleast_1d(t))])

    x0, y0, vx0, vy0 = manoeuvre.initial_orbit(m, j2)
    s0 = [x0, y0, vx0, vy0, m.theta0, vy0 / x0 + m.omega0 * w, li, command(0.0)[1]]
    atol = [1e-7, 1e-7, 1e-10, 1e-10, 1e-13, 1e-16, 1e-9, 1e-12]
    t, s, nfev, pieces = runs.run_model("the inertial model", f, s0, m, rtol=rtol, atol=atol,
                                        samples_per_unit=samples_per_unit,
                                        max_steps=max_steps, progress=progress)
    ext = runs.scan_pieces(pieces, tension, m)
    nu, nu_dot = gravity.frame_angles(s[0], s[1], s[2], s[3])
    return runs.planar_trajectory(
        f"inertial{' + J2' if j2 else ''}, {control}", m, t, s[4] - nu,
        (s[5] - nu_dot) / w, tension(t, s), ext, ext.intervals, nfev,
        {"length": s[6], "length_rate": s[7], "nu": nu, "phi": s[4]}, rigid=False)


def _rate_law(m: Manoeuvre, control: str, gp: np.ndarray, j2: bool, rtol: float,
              samples_per_unit: float, max_steps: float | None, progress) -> Trajectory:
    """A rate law flown by the rigid pair: L' = L Omega0 s (-c~ + k theta') with theta'
    from this model's state, the dumbbell's stop, ramp and hold
    (:func:`tetherdyn.fidelity.runs.fly_rate_law`); T the constraint force."""
    from tetherdyn.core import control as _control

    w, li, mb, c, k = m.orbit_rate, m.length_initial, m.m_bar, m.c, gp[0]

    def rhs(fraction):
        def f(t: float, s: np.ndarray) -> list[float]:
            X, Y, VX, VY, phi, dphi, L = s
            nu_dot = (X * VY - Y * VX) / (X * X + Y * Y)
            Ld = L * w * _control.rate_log(k, c, (dphi - nu_dot) / w, fraction(t))
            cs, sn = math.cos(phi), math.sin(phi)
            ax, ay, dgx, dgy = gravity.pair_gravity(X, Y, L * cs, L * sn, m, j2)
            return [VX, VY, ax, ay, dphi, ((-dgx * sn + dgy * cs) - 2.0 * Ld * dphi) / L, Ld]
        return f

    def tension(t: np.ndarray, s: np.ndarray, fraction) -> np.ndarray:
        """T = m_bar (dg . e_r - L'' + L phi'^2) (N), L'' = Omega0 (L' r + L r'), r' from
        theta'' = (phi'' - nu'') / Omega0 and the ramp's ds/dt, vectorised."""
        X, Y, VX, VY, phi, dphi, L = s
        sc = np.array([fraction(float(x)) for x in np.atleast_1d(t)])
        dsc = np.array([fraction.rate(float(x)) for x in np.atleast_1d(t)])
        r2 = X * X + Y * Y
        nu_dot = (X * VY - Y * VX) / r2
        om = (dphi - nu_dot) / w
        r = sc * (-c + k * om)
        Ld = L * w * r
        cs, sn = np.cos(phi), np.sin(phi)
        ax, ay, dgx, dgy = gravity.pair_gravity(X, Y, L * cs, L * sn, m, j2)
        ddphi = ((-dgx * sn + dgy * cs) - 2.0 * Ld * dphi) / L
        nu_ddot = (X * ay - Y * ax) / r2 - 2.0 * (X * VX + Y * VY) * nu_dot / r2
        r_dot = dsc * (-c + k * om) + sc * k * (ddphi - nu_ddot) / w
        Ldd = w * (Ld * r + L * r_dot)
        return mb * (dgx * cs + dgy * sn - Ldd + L * dphi * dphi)

    x0, y0, vx0, vy0 = manoeuvre.initial_orbit(m, j2)
    s0 = [x0, y0, vx0, vy0, m.theta0, vy0 / x0 + m.omega0 * w, li]
    atol = [1e-7, 1e-7, 1e-10, 1e-10, 1e-13, 1e-16, 1e-9]
    pieces, nfev, tau_reel = runs.fly_rate_law("the inertial model", rhs, s0, m, 6,
                                               rtol=rtol, atol=atol, max_steps=max_steps,
                                               progress=progress)
    t, s, owned = runs.sample_pieces(pieces, m, samples_per_unit)
    ext = runs.scan_pieces(pieces, tension, m)
    tens = np.zeros(t.size)
    for p, own in zip(pieces, owned, strict=True):
        tens[own] = tension(t[own], s[:, own], p[3])
    nu, nu_dot = gravity.frame_angles(s[0], s[1], s[2], s[3])
    return runs.planar_trajectory(
        f"inertial{' + J2' if j2 else ''}, {control}", m, t, s[4] - nu,
        (s[5] - nu_dot) / w, tens, ext, ext.intervals, nfev,
        {"length": s[6], "nu": nu, "phi": s[4]}, rigid=False, tau_reel=tau_reel)


# ---- the rigid pair in 3-D -----------------------------------------------------------
def gravity3(x: float, y: float, z: float, j2: bool) -> tuple[float, float, float]:
    """Acceleration of inverse-square gravity plus (optionally) J2; z is the polar axis:
    a = -mu r/r^3 - (3/2) J2 mu R_E^2 / r^5 [x (1 - 5 z^2/r^2), y (...), z (3 - 5 z^2/r^2)].

    Parameters
    ----------
    x, y, z : float
        Position, m.
    j2 : bool
        Add Earth's J2.

    Returns
    -------
    (float, float, float)
        Acceleration, m/s^2.

    Examples
    --------
    >>> [round(a, 6) for a in gravity3(6678137.0, 0.0, 0.0, False)]
    [-8.937728, -0.0, -0.0]
    """
    r2 = x * x + y * y + z * z
    r = math.sqrt(r2)
    k = -scaling.MU_EARTH / (r2 * r)
    if not j2:
        return k * x, k * y, k * z
    q = 1.5 * scaling.J2_EARTH * scaling.R_EARTH**2 / r2
    s = 5.0 * z * z / r2
    return k * x * (1.0 + q * (1.0 - s)), k * y * (1.0 + q * (1.0 - s)), \
        k * z * (1.0 + q * (3.0 - s))


def _pair(s: np.ndarray, L: float, m: Manoeuvre, j2: bool):
    """CM acceleration and differential gravity for state s = (R, R', e, e')."""
    M = m.mass_a + m.mass_b
    fa, fb = m.arms
    X, Y, Z = s[0], s[1], s[2]
    ex, ey, ez = s[6], s[7], s[8]
    ga = gravity3(X + fa * L * ex, Y + fa * L * ey, Z + fa * L * ez, j2)
    gb = gravity3(X - fb * L * ex, Y - fb * L * ey, Z - fb * L * ez, j2)
    acc = [(m.mass_a * a + m.mass_b * b) / M for a, b in zip(ga, gb, strict=True)]
    return acc, [a - b for a, b in zip(ga, gb, strict=True)]


def _rhs_3d(m: Manoeuvre, j2: bool):
    length = SILength(m)
    k = m.orbit_rate

    def accel(t: float, s: np.ndarray) -> tuple[list[float], list[float], float, float]:
        L, Ld, Ldd = length(t)
        acc, dg = _pair(s, L, m, j2)
        e, w = s[6:9], s[9:12]
        a = [(dg[i] - 2.0 * Ld * w[i]) / L for i in range(3)]
        n2 = float(e @ e)
        lam = (sum(e[i] * a[i] for i in range(3)) + float(w @ w) + 2.0 * k * float(e @ w)
               + 0.5 * k * k * (n2 - 1.0)) / n2
        return acc, a, lam, m.m_bar * (L * lam - Ldd)

    def f(t: float, s: np.ndarray) -> list[float]:
        acc, a, lam, _ = accel(t, s)
        return [s[3], s[4], s[5], *acc, s[9], s[10], s[11],
                *(a[i] - lam * s[6 + i] for i in range(3))]

    return f, accel


def hold_state_3d(tau: np.ndarray, ex: np.ndarray, tau_reel: float) -> str:
    """"spinning" if the tether crossed the local horizontal (e_x, the local-vertical
    component, changed sign: theta through +-pi/2) during the hold, else "oscillating".

    Parameters
    ----------
    tau : ndarray
        Sample times, nondimensional.
    ex : ndarray
        Local-vertical component of the tether's unit vector.
    tau_reel : float
        End of the reel-in.

    Returns
    -------
    str

    Examples
    --------
    >>> import numpy as np
    >>> hold_state_3d(np.arange(4.0), np.array([1.0, 0.9, 0.8, 0.7]), 1.0)
    'oscillating'
    >>> hold_state_3d(np.arange(4.0), np.array([1.0, 0.9, -0.1, 0.5]), 1.0)
    'spinning'
    """
    held = tau > tau_reel
    if not held.any():
        return "oscillating"
    sign = np.sign(ex[held])
    return "spinning" if np.any(sign != sign[0]) else "oscillating"


def simulate_inertial_3d(m: Manoeuvre, *, j2: bool = False, rtol: float = 1e-12,
                         samples_per_unit: float = limits.SAMPLES_PER_UNIT,
                         max_steps: float | None = limits.VALIDATE_MAX_STEPS,
                         progress: Any = None) -> Trajectory:
    """Run the 3-D inertial rigid two-mass model on manoeuvre ``m`` (its phi0, phi_rate0).

    Parameters
    ----------
    m : Manoeuvre
        The manoeuvre (circular orbit).
    j2 : bool
        Earth's J2.
    rtol : float
        DOP853 relative tolerance.
    samples_per_unit : float
        Samples per unit tau.

    Returns
    -------
    Trajectory
        theta (rad) and tension (N, sampled); the out-of-plane angle phi (rad) and its rate
        d phi / d tau in ``extra``, with the orbit (R, V in m, m/s) and the tether's unit
        vector.

    Examples
    --------
    >>> from dataclasses import replace
    >>> from tetherdyn.fidelity import Manoeuvre
    >>> m = Manoeuvre(altitude=300e3, mass_a=1e5, mass_b=500.0, length_initial=20e3,
    ...               ratio=2.0, c=0.5, theta0=0.1, hold=0.5)
    >>> r = simulate_inertial_3d(replace(m, phi0=0.05))
    >>> r.state, round(r.theta_end, 3), round(r.extra["phi_end"], 3)
    ('oscillating', 0.809, -0.094)
    """
    f, accel = _rhs_3d(m, j2)
    x0, y0, vx0, vy0 = initial_orbit(m, j2)
    nu_dot0 = vy0 / x0
    e0 = unit_vector(m.theta0, m.phi0)
    w_hill = m.orbit_rate * unit_rate(m.theta0, m.phi0, m.omega0, m.phi_rate0)
    w0 = w_hill + np.cross([0.0, 0.0, nu_dot0], e0)
    s0 = [x0, y0, 0.0, vx0, vy0, 0.0, *e0, *w0]
    atol = [1e-7] * 3 + [1e-10] * 3 + [1e-13] * 3 + [1e-16] * 3
    span = m.length_law().duration + m.hold
    budget = limits.Budget("the 3-D inertial model", limits.check_cap("max_steps", max_steps),
                           "DOP853", span, progress, scale=m.orbit_rate)
    t, s, nfev, _ = integrate(f, s0, m, rtol=rtol, atol=atol,
                              samples_per_unit=samples_per_unit, budget=budget)
    R, V, e, w = s[0:3], s[3:6], s[6:9], s[9:12]
    r = np.linalg.norm(R, axis=0)
    h = np.cross(R.T, V.T).T
    hn = np.linalg.norm(h, axis=0)
    xh, zh = R / r, h / hn
    yh = np.cross(zh.T, xh.T).T
    tens = np.empty(t.size)
    a_normal = np.empty(t.size)
    for i, (ti, si) in enumerate(zip(t, s.T, strict=True)):
        acc, _, _, tens[i] = accel(ti, si)
        a_normal[i] = float(np.dot(acc, zh[:, i]))
    wf = zh * (hn / r**2) + xh * (r * a_normal / hn)
    rel = w - np.cross(wf.T, e.T).T
    e_h = np.array([np.sum(e * b, axis=0) for b in (xh, yh, zh)])
    w_h = np.array([np.sum(rel * b, axis=0) for b in (xh, yh, zh)])
    theta, phi, dtheta, dphi = angles(e_h, w_h)
    theta = np.unwrap(theta)
    theta += 2.0 * math.pi * round((m.theta0 - theta[0]) / (2.0 * math.pi))
    tau = t * m.orbit_rate
    tau_r = m.t_reel * m.orbit_rate
    i = int(np.argmin(np.abs(tau - tau_r)))
    theta_rate, phi_rate = dtheta / m.orbit_rate, dphi / m.orbit_rate
    # the sampled tension (this model scans no intervals) and the law's push
    slack, stop_slack = rigid_slack(m, bool(np.min(tens) <= 0.0))
    return Trajectory(
        model="inertial 3-D" + (" + J2" if j2 else ""), tau=tau, theta=theta, omega=theta_rate,
        tension=tens, tau_reel=tau_r, theta_end=float(theta[i]), omega_end=float(theta_rate[i]),
        state=hold_state_3d(tau, e_h[0], tau_r), tension_max=float(np.max(tens)), nfev=nfev,
        extra={"phi": phi, "phi_rate": phi_rate, "phi_end": float(phi[i]),
               "phi_rate_end": float(phi_rate[i]), "R": R, "V": V, "e": e, "w": w},
        slack=slack, stop_slack=stop_slack)


def invariants_3d(m: Manoeuvre, traj: Trajectory) -> tuple[np.ndarray, np.ndarray]:
    """Total energy and angular momentum vector along a 3-D run; both are conserved while
    the length is held and J2 is off.

    Parameters
    ----------
    m : Manoeuvre
        The manoeuvre (ratio ~ 1: the length held).
    traj : Trajectory
        Its :func:`simulate_inertial_3d` run.

    Returns
    -------
    (ndarray, ndarray)
        Energy (J) and angular momentum (kg m^2/s, shape (3, n)).

    Examples
    --------
    >>> from dataclasses import replace
    >>> from tetherdyn.fidelity import Manoeuvre
    >>> m = Manoeuvre(altitude=300e3, mass_a=1e5, mass_b=500.0, length_initial=20e3,
    ...               ratio=2.0, c=0.5, theta0=0.1, hold=0.5)
    >>> held = replace(m, ratio=1 + 1e-12, c=1e-12, hold=3.0, phi0=0.05)
    >>> e, h = invariants_3d(held, simulate_inertial_3d(held))
    >>> bool(abs(e[-1] / e[0] - 1) < 1e-10)
    True
    """
    x = traj.extra
    M = m.mass_a + m.mass_b
    fa, fb = m.arms
    L = m.length_initial / m.ratio
    rho, drho = L * x["e"], L * x["w"]
    ra = np.linalg.norm(x["R"] + fa * rho, axis=0)
    rb = np.linalg.norm(x["R"] - fb * rho, axis=0)
    kinetic = 0.5 * M * np.sum(x["V"] ** 2, axis=0) + 0.5 * m.m_bar * np.sum(drho**2, axis=0)
    potential = -scaling.MU_EARTH * (m.mass_a / ra + m.mass_b / rb)
    h = M * np.cross(x["R"].T, x["V"].T).T + m.m_bar * np.cross(rho.T, drho.T).T
    return kinetic + potential, h
