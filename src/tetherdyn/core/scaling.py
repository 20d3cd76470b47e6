"""Conversions between dimensional (SI) and nondimensional quantities.

Plain floats in SI units (m, s, kg, N, rad); the unit library is used only at the CLI and
mission-design edge. Constants: Earth's mu, equatorial radius and J2, below (WGS 84 / EGM).
"""

from __future__ import annotations

import math
from typing import Any

from . import checks as _checks
from .limits import (
    MAX_ALTITUDE,
    MAX_LENGTH_OVER_RADIUS,
    MAX_MASS,
    MIN_ALTITUDE,
    MIN_LENGTH,
    MIN_MASS,
)

#: Earth's gravitational parameter, m^3 / s^2.
MU_EARTH = 3.986004418e14
#: Earth's equatorial radius, m.
R_EARTH = 6378.137e3
#: Earth's second zonal harmonic (unnormalised).
J2_EARTH = 1.08262668e-3


def orbital_rate(radius: float, mu: float = MU_EARTH) -> float:
    """Circular-orbit angular rate Omega = sqrt(mu / r0^3), rad/s, for radius ``r0`` in m.

    Parameters
    ----------
    radius : float
        Orbit radius r0 from the centre of the Earth, m (> 0).
    mu : float
        Gravitational parameter, m^3/s^2 (the Earth's by default).

    Returns
    -------
    float
        Omega, rad/s.

    Examples
    --------
    >>> from tetherdyn.core.scaling import orbital_rate
    >>> round(orbital_rate(6_678_137.0), 7)
    0.0011569
    """
    r = _checks.positive("orbit radius (m)", radius)
    m = _checks.positive("gravitational parameter mu (m^3/s^2)", mu)
    return math.sqrt(m / r**3)


def orbital_rate_at_altitude(altitude: float, mu: float = MU_EARTH) -> float:
    """Omega (rad/s) of a circular orbit ``altitude`` metres above the equatorial radius:
    :func:`orbital_rate` at r0 = R_EARTH + altitude (``mu`` as there).

    >>> from tetherdyn.core.scaling import orbital_rate_at_altitude
    >>> round(orbital_rate_at_altitude(300e3), 7)
    0.0011569
    """
    h = _checks.finite("altitude (m)", altitude)
    if h <= -R_EARTH:
        raise ValueError(f"altitude must be above the Earth's centre, got {h!r} m")
    return orbital_rate(R_EARTH + h, mu)


def orbital_period(orbit_rate: float) -> float:
    """Orbital period 2 pi / Omega in seconds.

    Parameters
    ----------
    orbit_rate : float
        Orbital rate Omega, rad/s (> 0).

    Returns
    -------
    float
        The period, s.

    Examples
    --------
    >>> import math
    >>> from tetherdyn.core.scaling import orbital_period
    >>> orbital_period(2 * math.pi / 5400.0)
    5400.0
    """
    return 2.0 * math.pi / _checks.positive("Omega (rad/s)", orbit_rate)


def reduced_mass(mass_a: float, mass_b: float) -> float:
    """m_bar = m_a m_b / (m_a + m_b), kg.

    Parameters
    ----------
    mass_a, mass_b : float
        The two end masses, kg (> 0).

    Returns
    -------
    float
        m_bar, kg.

    Examples
    --------
    >>> from tetherdyn.core.scaling import reduced_mass
    >>> reduced_mass(1.0, 1.0)
    0.5
    """
    a = _checks.positive("mass_a (kg)", mass_a)
    b = _checks.positive("mass_b (kg)", mass_b)
    return a * b / (a + b)


def reel_rate(length_initial: float, length_final: float, duration: float) -> float:
    """Exponential-law rate c = ln(L_i / L_f) / t_r, 1/s (note eq. 4).

    Parameters
    ----------
    length_initial, length_final : float
        L_i and L_f, m (> 0).
    duration : float
        Reel-in time t_r, s (> 0).

    Returns
    -------
    float
        c, 1/s (> 0 for a retrieval, L_f < L_i).

    Examples
    --------
    >>> import math
    >>> from tetherdyn.core.scaling import reel_rate
    >>> reel_rate(20.0, 2.0, 3600.0) == math.log(10.0) / 3600.0
    True
    """
    li = _checks.positive("initial length (m)", length_initial)
    lf = _checks.positive("final length (m)", length_final)
    tr = _checks.positive("reel-in duration (s)", duration)
    return math.log(li / lf) / tr


def c_tilde(c: float, orbit_rate: float) -> float:
    """Nondimensional reel rate c~ = c / Omega.

    Parameters
    ----------
    c : float
        Reel rate, 1/s.
    orbit_rate : float
        Orbital rate Omega, rad/s.

    Returns
    -------
    float
        c~ (nondimensional).

    Examples
    --------
    >>> from tetherdyn.core.scaling import c_tilde
    >>> c_tilde(3e-4, 1e-3)
    0.3
    """
    return _checks.finite("c (1/s)", c) / _checks.positive("Omega (rad/s)", orbit_rate)


def tau(t: float, orbit_rate: float) -> float:
    """Nondimensional time tau = Omega t.

    Parameters
    ----------
    t : float
        Time, s.
    orbit_rate : float
        Orbital rate Omega, rad/s.

    Returns
    -------
    float
        tau (nondimensional: radians of orbit travelled).

    Examples
    --------
    >>> from tetherdyn.core.scaling import tau
    >>> tau(1000.0, 1e-3)
    1.0
    """
    return _checks.finite("t (s)", t) * _checks.positive("Omega (rad/s)", orbit_rate)


def time(tau_: float, orbit_rate: float) -> float:
    """Dimensional time t = tau / Omega, s.

    Parameters
    ----------
    tau_ : float
        Nondimensional time tau.
    orbit_rate : float
        Orbital rate Omega, rad/s.

    Returns
    -------
    float
        t, s.

    Examples
    --------
    >>> from tetherdyn.core.scaling import time
    >>> time(1.0, 1e-3)
    1000.0
    """
    return _checks.finite("tau", tau_) / _checks.positive("Omega (rad/s)", orbit_rate)


def tension_scale(m_bar: float, orbit_rate: float, length_initial: float) -> float:
    """Tension unit m_bar Omega^2 L_i, N: multiply the nondimensional tension by this.

    Parameters
    ----------
    m_bar : float
        Reduced mass, kg.
    orbit_rate : float
        Orbital rate Omega, rad/s.
    length_initial : float
        L_i, m.

    Returns
    -------
    float
        The tension unit, N.

    Examples
    --------
    >>> from tetherdyn.core.scaling import tension_scale
    >>> round(tension_scale(500.0, 1e-3, 20e3), 9)
    10.0
    """
    return (
        _checks.positive("reduced mass (kg)", m_bar)
        * _checks.positive("Omega (rad/s)", orbit_rate) ** 2
        * _checks.positive("initial length (m)", length_initial)
    )


def tethered_pair(altitude: Any, mass_a: Any, mass_b: Any, length_initial: Any,
                  length_final: Any) -> tuple[float, float, float, float, float]:
    """The orbit and the tethered pair of a retrieval, in SI; one check for the mission
    design (:func:`tetherdyn.mission.spec.check_mission`) and the higher-fidelity models
    (:class:`tetherdyn.fidelity.Manoeuvre`), with the bounds of :mod:`tetherdyn.core.limits`.

    Parameters
    ----------
    altitude : object
        Altitude of the circular orbit, or of the perigee, m.
    mass_a, mass_b : object
        The end masses, kg.
    length_initial, length_final : object
        The tether's initial and final lengths, m (the final one shorter).

    Returns
    -------
    altitude, mass_a, mass_b, length_initial, length_final : float
        The same, as floats (m, kg, kg, m, m).

    Examples
    --------
    >>> from tetherdyn.core.scaling import tethered_pair
    >>> tethered_pair(300e3, 1e5, 500, 20e3, 2e3)
    (300000.0, 100000.0, 500.0, 20000.0, 2000.0)
    >>> tethered_pair(20000e3, 1e5, 500, 3000e3, 2e3)
    Traceback (most recent call last):
    ...
    ValueError: a 3000 km tether is too long for the orbit radius (26378.1 km): the models \
need L <= 10 % of it
    """
    alt = _checks.finite("altitude (m)", altitude)
    if alt < MIN_ALTITUDE:
        raise ValueError(f"altitude must be >= {MIN_ALTITUDE / 1e3:g} km for an orbit, got "
                         f"{alt / 1e3:g} km")
    if alt > MAX_ALTITUDE:
        raise ValueError(f"altitude must be at most {MAX_ALTITUDE / 1e3:g} km (the Moon's "
                         f"distance; the models have Earth's gravity only), got {alt:g} m")
    ma = _checks.bounded("mass_a (kg)", mass_a, MIN_MASS, MAX_MASS, "kg")
    mb = _checks.bounded("mass_b (kg)", mass_b, MIN_MASS, MAX_MASS, "kg")
    li = _checks.positive("initial length (m)", length_initial)
    lf = _checks.positive("final length (m)", length_final)
    if lf < MIN_LENGTH:
        raise ValueError(f"final length must be at least {MIN_LENGTH:g} m (shorter is not a "
                         f"tether), got {lf:g} m")
    if lf >= li:
        raise ValueError(
            f"final length ({lf:g} m) must be shorter than the initial length ({li:g} m) "
            "for a retrieval")
    r = R_EARTH + alt
    if li > MAX_LENGTH_OVER_RADIUS * r:
        raise ValueError(
            f"a {li / 1e3:g} km tether is too long for the orbit radius ({r / 1e3:g} km): "
            f"the models need L <= {100 * MAX_LENGTH_OVER_RADIUS:g} % of it")
    below = li * ma / (ma + mb)
    if alt - below < 0.0:
        raise ValueError(
            f"the lower end mass would hang {below / 1e3:g} km below the centre of mass, "
            f"under the ground at {alt / 1e3:g} km altitude: shorten the tether")
    return alt, ma, mb, li, lf
