"""Gravity of the higher-fidelity models: point-mass Earth with J2, on one mass and on the
pair, and the orbit frame's angle."""

from __future__ import annotations

import math

import numpy as np

from tetherdyn.core import scaling

from .manoeuvre import Manoeuvre


def gravity(x: float, y: float, j2: bool) -> tuple[float, float]:
    """Acceleration of inverse-square gravity (plus J2 in the equatorial plane).

    In the equatorial plane (z = 0) the J2 term is radial: the factor
    1 + (3/2) J2 (R_E / r)^2 multiplies the point-mass term.

    Parameters
    ----------
    x, y : float or ndarray
        Position in the orbit (equatorial) plane, m.
    j2 : bool
        Add Earth's J2.

    Returns
    -------
    (float, float)
        The acceleration (x, y), m/s^2.

    Examples
    --------
    >>> gx, gy = gravity(6678137.0, 0.0, False)  # -mu / r^2 at 300 km
    >>> round(gx, 6), gy
    (-8.937728, -0.0)
    """
    r2 = x * x + y * y
    # math.sqrt for the integrator's scalars (fast), np.sqrt for arrays (vectorised tension)
    r = math.sqrt(r2) if isinstance(r2, float) else np.sqrt(r2)
    k = -scaling.MU_EARTH / (r2 * r)
    if j2:
        k *= 1.0 + 1.5 * scaling.J2_EARTH * scaling.R_EARTH**2 / r2
    return k * x, k * y


def pair_gravity(X: float, Y: float, rx: float, ry: float, m: Manoeuvre, j2: bool
                 ) -> tuple[float, float, float, float]:
    """Gravity on the pair with CM (X, Y) and tether vector rho = r_a - r_b = (rx, ry).

    Returns the CM's acceleration (m_a g_a + m_b g_b) / M and the differential gravity
    dg = g_a - g_b, with r_a = R + (m_b/M) rho and r_b = R - (m_a/M) rho.

    Parameters
    ----------
    X, Y : float
        Centre of mass, m.
    rx, ry : float
        Tether vector, m.
    m : Manoeuvre
        For the masses.
    j2 : bool
        Add Earth's J2.

    Returns
    -------
    (float, float, float, float)
        CM acceleration (x, y) and differential gravity (x, y), m/s^2.

    Examples
    --------
    >>> m = Manoeuvre(altitude=300e3, mass_a=1e5, mass_b=500.0, length_initial=20e3,
    ...               ratio=2.0, c=0.5, theta0=0.1, hold=0.5)
    >>> ax, ay, dgx, dgy = pair_gravity(6678137.0, 0.0, 20e3, 0.0, m, False)
    >>> round(dgx / (2 * m.orbit_rate**2 * 20e3), 2)  # radial gravity gradient 2 mu L / r^3
    1.0
    """
    M = m.mass_a + m.mass_b
    fa, fb = m.arms
    gax, gay = gravity(X + fa * rx, Y + fa * ry, j2)
    gbx, gby = gravity(X - fb * rx, Y - fb * ry, j2)
    return ((m.mass_a * gax + m.mass_b * gbx) / M, (m.mass_a * gay + m.mass_b * gby) / M,
            gax - gbx, gay - gby)


def frame_angles(x: np.ndarray, y: np.ndarray, vx: np.ndarray, vy: np.ndarray
                 ) -> tuple[np.ndarray, np.ndarray]:
    """(nu, nu_dot): the CM's polar angle (unwrapped) and its rate.

    Parameters
    ----------
    x, y : ndarray
        CM position, m.
    vx, vy : ndarray
        CM velocity, m/s.

    Returns
    -------
    (ndarray, ndarray)
        nu (rad) and d nu / dt (rad/s).

    Examples
    --------
    >>> import numpy as np
    >>> nu, nu_dot = frame_angles(np.array([1.0, 0.0]), np.array([0.0, 1.0]),
    ...                           np.array([0.0, -2.0]), np.array([2.0, 0.0]))
    >>> [round(float(v), 6) for v in nu], [float(v) for v in nu_dot]
    ([0.0, 1.570796], [2.0, 2.0])
    """
    nu = np.unwrap(np.arctan2(y, x))
    return nu, (x * vy - y * vx) / (x * x + y * y)
