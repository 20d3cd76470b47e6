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

from .common import (
    Manoeuvre,
    SILength,
    Trajectory,
    frame_angles,
    hold_state,
    initial_orbit,
    integrate,
    pair_gravity,
    scan_pieces,
)


def _rhs(m: Manoeuvre, j2: bool):
    mb = m.m_bar
    length = SILength(m)

    def f(t: float, s: np.ndarray) -> list[float]:
        X, Y, VX, VY, phi, dphi = s
        L, Ld, _ = length(t)
        c, sn = math.cos(phi), math.sin(phi)
        ax, ay, dgx, dgy = pair_gravity(X, Y, L * c, L * sn, m, j2)
        ddphi = ((-dgx * sn + dgy * c) - 2.0 * Ld * dphi) / L
        return [VX, VY, ax, ay, dphi, ddphi]

    def tension(t: np.ndarray, s: np.ndarray, reel: bool | None = None) -> np.ndarray:
        """T (N) at times t (s) and states s (6, t.size), vectorised."""
        X, Y, _, _, phi, dphi = s
        L, _, Ldd = length.arrays(t, reel)
        c, sn = np.cos(phi), np.sin(phi)
        _, _, dgx, dgy = pair_gravity(X, Y, L * c, L * sn, m, j2)
        return mb * (dgx * c + dgy * sn - Ldd + L * dphi * dphi)

    return f, tension


def simulate_inertial(m: Manoeuvre, *, j2: bool = False, rtol: float = 1e-12,
                      samples_per_unit: float = 20.0,
                      max_steps: float | None = limits.VALIDATE_MAX_STEPS,
                      progress=None) -> Trajectory:
    """Run the inertial rigid two-mass model on manoeuvre ``m``.

    ``max_steps`` caps the DOP853 steps (None: no cap); a run past it is a ValueError.
    """
    max_steps = limits.check_cap("max_steps", max_steps)
    f, tension = _rhs(m, j2)
    x0, y0, vx0, vy0 = initial_orbit(m, j2)
    nu_dot0 = vy0 / x0
    s0 = [x0, y0, vx0, vy0, m.theta0, nu_dot0 + m.omega0 * m.omega]
    atol = [1e-7, 1e-7, 1e-10, 1e-10, 1e-13, 1e-16]
    span = m.length_law().duration + m.hold
    budget = limits.Budget("the inertial model", max_steps, "DOP853", span, progress,
                           scale=m.omega)
    pieces: list = []
    t, s, nfev, _ = integrate(f, s0, m, rtol=rtol, atol=atol,
                              samples_per_unit=samples_per_unit, pieces=pieces,
                              budget=budget)
    # exact extremes and slack (T <= 0) of the constraint force on the dense output
    ext = scan_pieces(pieces, tension, m)
    nu, nu_dot = frame_angles(s[0], s[1], s[2], s[3])
    theta = s[4] - nu
    omega = (s[5] - nu_dot) / m.omega
    tens = tension(t, s)
    tau = t * m.omega
    tau_r = m.t_reel * m.omega
    i = int(np.argmin(np.abs(tau - tau_r)))
    return Trajectory(
        model="inertial" + (" + J2" if j2 else ""), tau=tau, theta=theta, omega=omega,
        tension=tens, tau_reel=tau_r, theta_end=float(theta[i]), omega_end=float(omega[i]),
        state=hold_state(tau, theta, tau_r), slack_intervals=ext.intervals,
        tension_max=ext.maximum, tension_min=ext.minimum, tension_min_tau=ext.minimum_t,
        nfev=nfev,

        extra={"x": s[0], "y": s[1], "vx": s[2], "vy": s[3], "nu": nu, "nu_dot": nu_dot,
               "phi": s[4], "phi_dot": s[5]})


def invariants(m: Manoeuvre, traj: Trajectory) -> tuple[np.ndarray, np.ndarray]:
    """Total energy (J) and angular momentum (kg m^2/s) along a constant-length run
    without J2 (both conserved exactly by the equations)."""
    from tetherdyn.core import scaling

    e = traj.extra
    M = m.mass_a + m.mass_b
    L = m.length_initial
    fa, fb = m.mass_b / M, m.mass_a / M
    c, s = np.cos(e["phi"]), np.sin(e["phi"])
    ra = np.hypot(e["x"] + fa * L * c, e["y"] + fa * L * s)
    rb = np.hypot(e["x"] - fb * L * c, e["y"] - fb * L * s)
    kinetic = 0.5 * M * (e["vx"] ** 2 + e["vy"] ** 2) + 0.5 * m.m_bar * L**2 * e["phi_dot"] ** 2
    potential = -scaling.MU_EARTH * (m.mass_a / ra + m.mass_b / rb)
    h = M * (e["x"] * e["vy"] - e["y"] * e["vx"]) + m.m_bar * L**2 * e["phi_dot"]
    return kinetic + potential, h
