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
"""

from __future__ import annotations

import math

import numpy as np

from tetherdyn.core import limits

from . import gravity, manoeuvre, runs
from .manoeuvre import Manoeuvre
from .runs import Trajectory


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
