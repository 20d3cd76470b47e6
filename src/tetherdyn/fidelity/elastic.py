"""Two point masses in inverse-square gravity on an elastic tether that cannot push.

The tether vector rho = r_a - r_b is free (two degrees of freedom); its unstretched length
L0(t) follows the length law. With l = |rho|:

    T = max(0, EA (l - L0) / L0 + D (l' - L0'))   if l > L0,   else 0 (slack)
    rho'' = dg - (T / m_bar) rho / l,      M R'' = m_a g(r_a) + m_b g(r_b)

so a slack tether is a real event: both masses fly free until it tightens again. The run
starts with the tether stretched by the rigid model's initial tension, T0 / EA, and moving
with the law, so that a stiff tether follows the rigid model without a start-up transient.
"""

from __future__ import annotations

import math

import numpy as np

from tetherdyn.core import checks as _checks
from tetherdyn.core import limits
from tetherdyn.core.model import tension as rigid_tension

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


def check_tether(stiffness: float, damping: float) -> tuple[float, float]:
    """EA (N) and D (N s/m) within the ranges of :mod:`tetherdyn.core.limits`."""
    ea = _checks.bounded("EA (axial stiffness)", stiffness, limits.MIN_STIFFNESS,
                         limits.MAX_STIFFNESS, "N", "from a rubber band to a steel bar")
    dmp = _checks.bounded("damping D", damping, 0.0, limits.MAX_DAMPING, "N s/m")
    return ea, dmp


def simulate_elastic(m: Manoeuvre, stiffness: float, *, damping: float = 0.0,
                     rtol: float = 1e-10, samples_per_unit: float = 20.0,
                     max_steps: float | None = limits.VALIDATE_MAX_STEPS,
                     progress=None) -> Trajectory:
    """Run the elastic two-mass model; ``stiffness`` is EA (N), ``damping`` D (N s/m).

    ``max_steps`` caps the DOP853 steps (None: no cap); a run past it is a ValueError.
    """
    ea, dmp = check_tether(stiffness, damping)
    max_steps = limits.check_cap("max_steps", max_steps)
    mb = m.m_bar
    length = SILength(m)

    def tension_of(t: float, s: np.ndarray) -> float:
        rx, ry, wx, wy = s[4:8]
        stretched = math.hypot(rx, ry)
        L0, L0d, _ = length(t)
        if stretched <= L0:
            return 0.0
        ldot = (rx * wx + ry * wy) / stretched
        return max(0.0, ea * (stretched - L0) / L0 + dmp * (ldot - L0d))

    def f(t: float, s: np.ndarray) -> list[float]:
        X, Y, VX, VY, rx, ry, wx, wy = s
        ax, ay, dgx, dgy = pair_gravity(X, Y, rx, ry, m, False)
        k = tension_of(t, s) / (mb * math.hypot(rx, ry))
        return [VX, VY, ax, ay, wx, wy, dgx - k * rx, dgy - k * ry]

    def margin(t: np.ndarray, s: np.ndarray, reel: bool | None = None) -> np.ndarray:
        """l - L0 (m), vectorised: the tether is slack where it is <= 0."""
        return np.hypot(s[4], s[5]) - length.arrays(t, reel)[0]

    def margin_rate(t: np.ndarray, s: np.ndarray, reel: bool | None = None) -> np.ndarray:
        """d(l - L0)/dt = (rho . rho') / l - L0' (m/s), vectorised."""
        rx, ry, wx, wy = s[4:8]
        return (rx * wx + ry * wy) / np.hypot(rx, ry) - length.arrays(t, reel)[1]

    def tensions(t: np.ndarray, s: np.ndarray, reel: bool | None = None) -> np.ndarray:
        """T (N) as ``tension_of``, vectorised."""
        rx, ry, wx, wy = s[4:8]
        stretched = np.hypot(rx, ry)
        L0, L0d, _ = length.arrays(t, reel)
        ldot = (rx * wx + ry * wy) / stretched
        pull = np.maximum(0.0, ea * (stretched - L0) / L0 + dmp * (ldot - L0d))
        return np.where(stretched > L0, pull, 0.0)

    x0, y0, vx0, vy0 = initial_orbit(m, False)
    L0, L0d, L0dd = length(0.0)
    scale = mb * m.omega**2 * m.length_initial
    t0 = max(0.0, float(rigid_tension(m.theta0, m.omega0, 1.0, L0dd / (m.length_initial *
                                                                         m.omega**2))) * scale)
    strain = t0 / ea
    l0, ld0 = L0 * (1 + strain), L0d * (1 + strain)
    phi_dot = vy0 / x0 + m.omega0 * m.omega
    c, sn = math.cos(m.theta0), math.sin(m.theta0)
    s0 = [x0, y0, vx0, vy0, l0 * c, l0 * sn, ld0 * c - l0 * phi_dot * sn,
          ld0 * sn + l0 * phi_dot * c]
    atol = [1e-7, 1e-7, 1e-10, 1e-10, 1e-9, 1e-9, 1e-12, 1e-12]
    span = m.length_law().duration + m.hold
    budget = limits.Budget("the elastic model", max_steps, "DOP853", span, progress,
                           scale=m.omega)
    pieces: list = []
    t, s, nfev, _ = integrate(f, s0, m, rtol=rtol, atol=atol,
                              samples_per_unit=samples_per_unit, pieces=pieces,
                              budget=budget)
    # slack where l <= L0, located exactly on the dense output (not from events, which
    # miss two crossings inside one step), and the exact extremes of the tension
    slack = scan_pieces(pieces, margin, m, deriv=margin_rate)
    ext = scan_pieces(pieces, tensions, m)
    nu, nu_dot = frame_angles(s[0], s[1], s[2], s[3])
    phi = np.unwrap(np.arctan2(s[5], s[4]))
    stretch = np.hypot(s[4], s[5])
    dphi = (s[4] * s[7] - s[5] * s[6]) / (stretch * stretch)
    theta = phi - nu
    omega = (dphi - nu_dot) / m.omega
    tens = tensions(t, s)
    tau = t * m.omega
    tau_r = m.t_reel * m.omega
    i = int(np.argmin(np.abs(tau - tau_r)))
    return Trajectory(model=f"elastic, EA = {ea:g} N", tau=tau, theta=theta, omega=omega,
                      tension=tens, tau_reel=tau_r, theta_end=float(theta[i]),
                      omega_end=float(omega[i]), state=hold_state(tau, theta, tau_r),
                      slack_intervals=slack.intervals, tension_max=ext.maximum,
                      tension_min=ext.minimum, tension_min_tau=ext.minimum_t,
                      nfev=nfev, extra={"stretch": stretch})

