"""What a nominal design tolerates around its start and at its stop: the window of start
angles that end within the amplitude limit (:func:`start_window`, a map slice with edges
bisected by the DOP853 reference) and the shortest smooth stop that keeps the tension above
its limit (:func:`shortest_stop_ramp`).

Nondimensional plain floats (tau = Omega t, angles rad, tension in m_bar Omega^2 L_i); the
design (:func:`tetherdyn.mission.design.design`) converts to and from SI.
"""

from __future__ import annotations

import math

import numpy as np

from tetherdyn.core.search import bisect_edge
from tetherdyn.dynamics.trajectory import simulate

from .spec import acceptable, energy_limit


def start_window(c_tilde: float, ratio: float, omega0: float, centre: float,
                 amplitude_limit: float, law: str, *, half_width: float = 0.6,
                 points: int = 1201, tol: float = 1e-9, stop_ramp: float = 0.0
                 ) -> tuple[tuple[float, float] | None, np.ndarray, np.ndarray]:
    """Start angles around ``centre`` that end oscillating within ``amplitude_limit``.

    A 1-D slice of the map engine locates the contiguous run of acceptable cells that holds
    ``centre``; its two edges are refined by bisection with the DOP853 reference to ``tol``.

    Parameters
    ----------
    c_tilde : float
        Reel rate c~ (nondimensional).
    ratio : float
        R = L_i / L_f.
    omega0 : float
        Start rate d theta / d tau (nondimensional).
    centre : float
        The start the window is sought around, rad.
    amplitude_limit : float
        Largest final amplitude, rad.
    law : str
        Length law.
    half_width : float
        Half-width of the slice, rad.
    points : int
        Cells of the slice.
    tol : float
        Edge tolerance, rad.
    stop_ramp : float
        Smooth-stop duration (nondimensional).

    Returns
    -------
    (tuple or None, ndarray, ndarray)
        The window (low, high) in rad, or None when ``centre`` itself fails; the slice's
        start angles (rad) and end energies.

    Examples
    --------
    >>> import math
    >>> w, th, e = start_window(0.18429, 10.0, 0.0, 0.1241, math.radians(10), "exponential")
    >>> [round(x, 4) for x in w]
    [0.1183, 0.1464]
    """
    from tetherdyn.maps.api import make_spec, reference
    from tetherdyn.maps.api import retrieval_map as run

    lo_th, hi_th = max(-math.pi / 2, centre - half_width), min(math.pi / 2, centre + half_width)
    th = np.linspace(lo_th, hi_th, points)
    # No cap of its own: 1201 cells of one reel-in, bounded by the trajectory's cap.
    ds = run(th, [c_tilde], ratio, omega0, law=law, stop_ramp=stop_ramp, max_steps=None)
    e = ds["energy"].values[0]
    e_limit = energy_limit(amplitude_limit)
    ok = (ds["state"].values[0] == 0) & (e <= e_limit)
    j = int(np.argmin(np.abs(th - centre)))
    if not ok[j]:
        return None, th, e
    spec = make_spec(th, [c_tilde], ratio, omega0, law=law, stop_ramp=stop_ramp)

    def good(x: float) -> bool:
        return acceptable(reference(spec, c_tilde, x)[0], e_limit)

    def edge(inside: float, outside: float) -> float:
        return bisect_edge(good, inside, outside, tol)[0]

    a = j
    while a > 0 and ok[a - 1]:
        a -= 1
    b = j
    while b < th.size - 1 and ok[b + 1]:
        b += 1
    low = edge(th[a], th[a - 1]) if a > 0 else th[0]
    high = edge(th[b], th[b + 1]) if b < th.size - 1 else th[-1]
    return (float(low), float(high)), th, e


#: Candidate stop ramps, as fractions of 2 tau_r (the longest ramp), scanned geometrically.
RAMP_FRACTIONS = np.geomspace(1e-4, 1.0, 25)
#: Relative tolerance of the shortest stop ramp's bisection.
RAMP_REL_TOL = 1e-3


def shortest_stop_ramp(c_tilde: float, ratio: float, theta0: float, omega0: float, law: str,
                       limit: float) -> float | None:
    """Shortest smooth stop D with which the tension stays above ``limit`` through the whole
    reel-in and its stop (:attr:`SimulationResult.tension_min`, the exact minimum).

    The ramp's deceleration costs tension ~ c~ (pi/2) / D L~_f, so short ramps fail and long
    ones pass: a geometric scan over (0, 2 tau_r], then bisection between the last failing
    and first passing ramp to ``RAMP_REL_TOL``.

    Parameters
    ----------
    c_tilde : float
        Reel rate c~ (nondimensional).
    ratio : float
        R = L_i / L_f.
    theta0 : float
        Start angle, rad.
    omega0 : float
        Start rate d theta / d tau.
    law : str
        Length law.
    limit : float
        Tension limit, nondimensional (in units of m_bar Omega^2 L_i); 0 asks for a taut
        tether (> 0).

    Returns
    -------
    float or None
        D, nondimensional (tau = Omega t); None if even the longest ramp fails (the tension
        is already too low before the stop, say).

    Examples
    --------
    >>> d = shortest_stop_ramp(0.18429, 10.0, 0.1241, 0.0, "exponential", 0.0)
    >>> round(d / 1.1568736e-3)  # in seconds at 300 km (Omega = 1.1568736e-3 rad/s)
    85
    """
    tau_r = math.log(ratio) / c_tilde

    def ok(d: float) -> bool:
        r = simulate(c_tilde, ratio, theta0, omega0, law=law, stop_ramp=d)
        if r.slack or r.stop_slack:
            return False
        return r.tension_min > limit if limit == 0.0 else r.tension_min >= limit

    grid = 2.0 * tau_r * RAMP_FRACTIONS
    first = next((k for k, d in enumerate(grid) if ok(float(d))), None)
    if first is None:
        return None
    if first == 0:
        return float(grid[0])
    lo, hi = float(grid[first - 1]), float(grid[first])
    return bisect_edge(ok, hi, lo, RAMP_REL_TOL * lo)[0]
