"""Conversions between dimensional (SI) and nondimensional quantities.

Plain floats in SI units (m, s, kg, N, rad); the unit library is used only at the CLI and
mission-design edge. Constants from ``shared/docs/model-notes.md`` section 6.
"""

from __future__ import annotations

import math

from . import checks as _checks

#: Earth's gravitational parameter, m^3 / s^2.
MU_EARTH = 3.986004418e14
#: Earth's equatorial radius, m.
R_EARTH = 6378.137e3
#: Earth's second zonal harmonic (unnormalised).
J2_EARTH = 1.08262668e-3


def orbital_rate(radius: float, mu: float = MU_EARTH) -> float:
    """Circular-orbit angular rate Omega = sqrt(mu / r0^3), rad/s, for radius ``r0`` in m."""
    r = _checks.positive("orbit radius (m)", radius)
    m = _checks.positive("gravitational parameter mu (m^3/s^2)", mu)
    return math.sqrt(m / r**3)


def orbital_rate_at_altitude(altitude: float, mu: float = MU_EARTH) -> float:
    """Omega (rad/s) of a circular orbit ``altitude`` metres above the equatorial radius."""
    h = _checks.finite("altitude (m)", altitude)
    if h <= -R_EARTH:
        raise ValueError(f"altitude must be above the Earth's centre, got {h!r} m")
    return orbital_rate(R_EARTH + h, mu)


def orbital_period(orbit_rate: float) -> float:
    """Orbital period 2 pi / Omega in seconds."""
    return 2.0 * math.pi / _checks.positive("Omega (rad/s)", orbit_rate)


def reduced_mass(mass_a: float, mass_b: float) -> float:
    """m_bar = m_a m_b / (m_a + m_b), kg."""
    a = _checks.positive("mass_a (kg)", mass_a)
    b = _checks.positive("mass_b (kg)", mass_b)
    return a * b / (a + b)


def reel_rate(length_initial: float, length_final: float, duration: float) -> float:
    """Exponential-law rate c = ln(L_i / L_f) / t_r, 1/s (note eq. 4)."""
    li = _checks.positive("initial length (m)", length_initial)
    lf = _checks.positive("final length (m)", length_final)
    tr = _checks.positive("reel-in duration (s)", duration)
    return math.log(li / lf) / tr


def c_tilde(c: float, orbit_rate: float) -> float:
    """Nondimensional reel rate c~ = c / Omega."""
    return _checks.finite("c (1/s)", c) / _checks.positive("Omega (rad/s)", orbit_rate)


def tau(t: float, orbit_rate: float) -> float:
    """Nondimensional time tau = Omega t."""
    return _checks.finite("t (s)", t) * _checks.positive("Omega (rad/s)", orbit_rate)


def time(tau_: float, orbit_rate: float) -> float:
    """Dimensional time t = tau / Omega, s."""
    return _checks.finite("tau", tau_) / _checks.positive("Omega (rad/s)", orbit_rate)


def tension_scale(m_bar: float, orbit_rate: float, length_initial: float) -> float:
    """Tension unit m_bar Omega^2 L_i, N: multiply the nondimensional tension by this."""
    return (
        _checks.positive("reduced mass (kg)", m_bar)
        * _checks.positive("Omega (rad/s)", orbit_rate) ** 2
        * _checks.positive("initial length (m)", length_initial)
    )
