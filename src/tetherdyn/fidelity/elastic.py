"""Two point masses in inverse-square gravity on an elastic tether that cannot push.

The tether vector rho = r_a - r_b is free (two degrees of freedom); its unstretched length
L0(t) follows the length law. With l = |rho|:

    T = max(0, EA (l - L0) / L0 + D (l' - L0'))   if l > L0,   else 0 (slack)
    rho'' = dg - (T / m_bar) rho / l,      M R'' = m_a g(r_a) + m_b g(r_b)

so a slack tether is a real event: both masses fly free until it tightens again. The run
starts with the tether stretched by the rigid model's initial tension, T0 / EA, and moving
with the law, so that a stiff tether follows the rigid model without a start-up transient.

A controller flies this tether through a winch: :mod:`tetherdyn.fidelity.elastic_control`.
"""

from __future__ import annotations

import math

import numpy as np

from tetherdyn.core import checks as _checks
from tetherdyn.core import limits
from tetherdyn.core.model import tension as rigid_tension

from .gravity import frame_angles, pair_gravity
from .manoeuvre import Manoeuvre, SILength, initial_orbit
from .runs import Trajectory, planar_trajectory, run_model, scan_pieces


def check_tether(stiffness: float, damping: float) -> tuple[float, float]:
    """EA and D within the ranges of :mod:`tetherdyn.core.limits`.

    Parameters
    ----------
    stiffness : float
        Axial stiffness EA, N.
    damping : float
        Damping D, N s/m.

    Returns
    -------
    (float, float)
        EA (N) and D (N s/m).

    Raises
    ------
    ValueError
        Either out of its range (the message gives it).

    Examples
    --------
    >>> check_tether(1e7, 50)
    (10000000.0, 50.0)
    """
    ea = _checks.bounded("EA (axial stiffness)", stiffness, limits.MIN_STIFFNESS,
                         limits.MAX_STIFFNESS, "N", "from a rubber band to a steel bar")
    dmp = _checks.bounded("damping D", damping, 0.0, limits.MAX_DAMPING, "N s/m")
    return ea, dmp


def spring_tension(ea: float, dmp: float, stretched: float, rate: float, rest: float,
                   rest_rate: float) -> float:
    """The tether's tension T = max(0, EA (l - L0) / L0 + D (l' - L0')), 0 where slack.

    Parameters
    ----------
    ea, dmp : float
        EA (N) and D (N s/m).
    stretched, rate : float
        The stretched length l (m) and its rate (m/s).
    rest, rest_rate : float
        The unstretched length L0 (m) and its rate (m/s).

    Returns
    -------
    float
        T, N.

    Examples
    --------
    >>> spring_tension(1e6, 0.0, 1001.0, 0.0, 1000.0, 0.0), spring_tension(1e6, 0, 999, 0, 1e3, 0)
    (1000.0, 0.0)
    """
    if stretched <= rest:
        return 0.0
    return max(0.0, ea * (stretched - rest) / rest + dmp * (rate - rest_rate))


def spring_tensions(ea: float, dmp: float, stretched, rate, rest, rest_rate) -> np.ndarray:
    """:func:`spring_tension` on arrays (the same law, vectorised).

    >>> spring_tensions(1e6, 0.0, np.array([1001.0, 999.0]), 0.0, 1000.0, 0.0).tolist()
    [1000.0, 0.0]
    """
    pull = np.maximum(0.0, ea * (stretched - rest) / rest + dmp * (rate - rest_rate))
    return np.where(stretched > rest, pull, 0.0)


def simulate_elastic(m: Manoeuvre, stiffness: float, *, damping: float = 0.0,
                     rtol: float = 1e-10, samples_per_unit: float = limits.SAMPLES_PER_UNIT,
                     max_steps: float | None = limits.VALIDATE_MAX_STEPS,
                     progress=None) -> Trajectory:
    """Run the elastic two-mass model: a tether of axial stiffness EA and damping D that
    carries no compression, so slack is a real event.

    Parameters
    ----------
    m : Manoeuvre
        The manoeuvre.
    stiffness : float
        EA, N.
    damping : float
        D, N s/m.
    rtol : float
        DOP853 relative tolerance.
    samples_per_unit : float
        Samples per unit tau.
    max_steps, progress
        The step cap and progress callback, as :func:`~tetherdyn.fidelity.runs.run_model`.

    Returns
    -------
    Trajectory
        With the exact slack intervals (tau) and tension extremes (N); ``extra["stretch"]``
        is the stretched length |rho| (m).

    Examples
    --------
    >>> from tetherdyn.fidelity import Manoeuvre
    >>> m = Manoeuvre(altitude=300e3, mass_a=1e5, mass_b=500.0, length_initial=20e3,
    ...               ratio=2.0, c=0.5, theta0=0.1, hold=0.5)
    >>> r = simulate_elastic(m, 1e7)
    >>> r.model, r.state, len(r.slack_intervals)
    ('elastic, EA = 1e+07 N', 'oscillating', 2)
    """
    ea, dmp = check_tether(stiffness, damping)
    mb = m.m_bar
    length = SILength(m)

    def tension_of(t: float, s: np.ndarray) -> float:
        rx, ry, wx, wy = s[4:8]
        stretched = math.hypot(rx, ry)
        L0, L0d, _ = length(t)
        return spring_tension(ea, dmp, stretched, (rx * wx + ry * wy) / stretched, L0, L0d)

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
        return spring_tensions(ea, dmp, stretched, (rx * wx + ry * wy) / stretched, L0, L0d)

    x0, y0, vx0, vy0 = initial_orbit(m, False)
    L0, L0d, L0dd = length(0.0)
    scale = mb * m.orbit_rate**2 * m.length_initial
    t0 = max(0.0, float(rigid_tension(m.theta0, m.omega0, 1.0, L0dd / (m.length_initial *
                                                                         m.orbit_rate**2))) * scale)
    strain = t0 / ea
    l0, ld0 = L0 * (1 + strain), L0d * (1 + strain)
    phi_dot = vy0 / x0 + m.omega0 * m.orbit_rate
    c, sn = math.cos(m.theta0), math.sin(m.theta0)
    s0 = [x0, y0, vx0, vy0, l0 * c, l0 * sn, ld0 * c - l0 * phi_dot * sn,
          ld0 * sn + l0 * phi_dot * c]
    atol = [1e-7, 1e-7, 1e-10, 1e-10, 1e-9, 1e-9, 1e-12, 1e-12]
    t, s, nfev, pieces = run_model("the elastic model", f, s0, m, rtol=rtol, atol=atol,
                                   samples_per_unit=samples_per_unit, max_steps=max_steps,
                                   progress=progress)
    # slack where l <= L0, located exactly on the dense output (not from events, which
    # miss two crossings inside one step), and the exact extremes of the tension
    slack = scan_pieces(pieces, margin, m, deriv=margin_rate)
    ext = scan_pieces(pieces, tensions, m)
    nu, nu_dot = frame_angles(s[0], s[1], s[2], s[3])
    phi = np.unwrap(np.arctan2(s[5], s[4]))
    stretch = np.hypot(s[4], s[5])
    dphi = (s[4] * s[7] - s[5] * s[6]) / (stretch * stretch)
    return planar_trajectory(f"elastic, EA = {ea:g} N", m, t, phi - nu,
                             (dphi - nu_dot) / m.orbit_rate, tensions(t, s), ext, slack.intervals,
                             nfev, {"stretch": stretch}, rigid=False)
