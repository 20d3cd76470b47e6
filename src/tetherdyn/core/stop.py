"""The start and stop of the reel: their impulses, and the smooth stop ramp (warped time).

A law whose rate jumps to zero at the stop needs an impulsive constraint force there (model
notes section 8): the tension formula's -L~'' term holds a delta of weight L~'(stop-), in
units of m_bar Omega L_i (:func:`stop_impulse`); negative, a push, for a retrieval. The
start is the opposite, a delta of weight -L~'(0+) (:func:`start_impulse`).

Both built-in laws (:mod:`tetherdyn.core.laws`) take a smooth stop, ``stop_ramp = D``
(nondimensional): the law is run in a warped time, its *progress* p(tau), with

    p = tau                                   for tau <= tau_1 = tau_r - D/2,
    p = tau_1 + D S(sigma),  sigma = (tau - tau_1) / D,   for tau_1 <= tau <= tau_r + D/2,

    s(sigma) = p' = (1 + cos(pi sigma)) / 2,    S(sigma) = sigma/2 + sin(pi sigma) / (2 pi),

so the rate is brought from its full value to zero over D with zero slope at both ends
(L~'' is continuous: the tension has no jump and no impulse at the stop). Because
S(1) = 1/2, the progress at the end is tau_r: the final length is exactly 1/R, reached D/2
after the abrupt law would have stopped. With f the unramped law, L~ = f(p),
L~' = f'(p) p', L~'' = f''(p) p'^2 + f'(p) p''. The ramp needs 0 <= D <= 2 tau_r.

The scalar functions s, S and ds/dsigma are also compiled by the map kernels
(:mod:`tetherdyn.numerics.primitives`), so they use :mod:`math` and take one float.
"""

from __future__ import annotations

import math
from typing import Any

import numpy as np

from . import checks as _checks


def ramp_scale(sigma: float) -> float:
    """s(sigma) = (1 + cos(pi sigma)) / 2: the rate's fraction left, 1 at the ramp's start
    and 0 at its end (sigma in [0, 1], nondimensional).

    >>> ramp_scale(0.0), ramp_scale(1.0)
    (1.0, 0.0)
    """
    return 0.5 * (1.0 + math.cos(math.pi * sigma))


def ramp_progress(sigma: float) -> float:
    """S(sigma) = int_0^sigma s = sigma/2 + sin(pi sigma)/(2 pi): the ramp's equivalent
    time in units of D; S(1) = 1/2.

    >>> ramp_progress(1.0)
    0.5
    """
    return 0.5 * sigma + math.sin(math.pi * sigma) / (2.0 * math.pi)


def ramp_slope(sigma: float) -> float:
    """ds/dsigma = -(pi/2) sin(pi sigma).

    >>> ramp_slope(0.0)
    -0.0
    """
    return -0.5 * math.pi * math.sin(math.pi * sigma)


def check_stop_ramp(stop_ramp: Any, tau_r: float) -> float:
    """A stop-ramp duration D: finite, 0 <= D <= 2 tau_r (the ramp starts at tau_r - D/2).

    Parameters
    ----------
    stop_ramp : object
        D, nondimensional duration of the smooth stop.
    tau_r : float
        The abrupt law's reel-in duration, nondimensional.

    Returns
    -------
    float
        D.

    Examples
    --------
    >>> check_stop_ramp(1.0, 7.0)
    1.0
    >>> check_stop_ramp(15.0, 7.0)
    Traceback (most recent call last):
    ...
    ValueError: stop ramp (15) must be at most twice the reel-in duration (2 tau_r = 14): \
the ramp is centred on the abrupt stop at tau_r
    """
    d = _checks.nonnegative("stop ramp (nondimensional duration)", stop_ramp)
    if d > 2.0 * tau_r:
        raise ValueError(
            f"stop ramp ({d:g}) must be at most twice the reel-in duration "
            f"(2 tau_r = {2.0 * tau_r:g}): the ramp is centred on the abrupt stop at tau_r")
    return d


def warp(tau: Any, stop_ramp: float, ramp_start: float) -> tuple[Any, Any, Any]:
    """(p, p', p'') of the warped time at ``tau`` for a ramp of duration ``stop_ramp``
    starting at ``ramp_start`` (module docstring); p = tau without a ramp.

    Floats for a float ``tau`` (the integrator's right-hand side calls this once per
    evaluation), arrays otherwise. Times nondimensional.

    >>> warp(1.0, 0.0, 7.0)  # no ramp: p = tau
    (1.0, 1.0, 0.0)
    >>> [round(float(v), 6) for v in warp(8.0, 2.0, 7.0)]  # half-way: sigma = 1/2
    [7.81831, 0.5, -0.785398]
    """
    d, t1 = stop_ramp, ramp_start
    if isinstance(tau, float):
        if d == 0.0 or tau <= t1:
            return tau, 1.0, 0.0
        sig = min((tau - t1) / d, 1.0)
        return t1 + d * ramp_progress(sig), ramp_scale(sig), ramp_slope(sig) / d
    t = np.asarray(tau, dtype=float)
    if d == 0.0:
        return t, np.ones_like(t), np.zeros_like(t)
    sig = np.clip((t - t1) / d, 0.0, 1.0)
    ramp = t > t1
    p = np.where(ramp, t1 + d * (0.5 * sig + np.sin(np.pi * sig) / (2.0 * np.pi)), t)
    p1 = np.where(ramp, 0.5 * (1.0 + np.cos(np.pi * sig)), 1.0)
    p2 = np.where(ramp, -0.5 * np.pi * np.sin(np.pi * sig) / d, 0.0)
    return p, p1, p2


def warp_jerk(tau: np.ndarray, stop_ramp: float, ramp_start: float) -> np.ndarray:
    """p''' of the warped time: -(pi^2 / 2) cos(pi sigma) / D^2 in the ramp, 0 outside.

    It jumps at the ramp's start and end, so dT/dtau does too (the tension has a kink
    there, no jump).

    >>> warp_jerk(np.array([1.0, 9.0]), 2.0, 7.0).round(6).tolist()  # before; at the end
    [0.0, 1.233701]
    """
    t = np.asarray(tau, dtype=float)
    if not stop_ramp:
        return np.zeros_like(t)
    d, t1 = stop_ramp, ramp_start
    sig = np.clip((t - t1) / d, 0.0, 1.0)
    return np.where(t > t1, -0.5 * np.pi**2 * np.cos(np.pi * sig) / d**2, 0.0)


def start_impulse(law: Any) -> float:
    """Impulse of the tension at the start of the reel, in units of m_bar Omega L_i.

    -L~'(0+): the rate jumps from 0 to L~'(0+). Positive (a pull) for a retrieval.

    Parameters
    ----------
    law : LengthLaw
        The law.

    Returns
    -------
    float
        The impulse, m_bar Omega L_i (> 0: a pull).

    Examples
    --------
    >>> from tetherdyn.core.laws import ExponentialLaw
    >>> start_impulse(ExponentialLaw(0.3, 10.0))
    0.3
    """
    return -float(law.rate(0.0)) if law.duration > 0.0 else 0.0


def stop_impulse(law: Any) -> float:
    """Impulse of the tension at the stop of the reel, L~'(stop-), in m_bar Omega L_i.

    -c~/R for the abrupt exponential law, -(1 - 1/R)/tau_r for the abrupt uniform law, 0
    with a smooth stop (model notes section 8). Negative (a push, which a tether cannot
    give: it goes slack) for an abrupt retrieval.

    >>> from tetherdyn.core.laws import ExponentialLaw
    >>> round(stop_impulse(ExponentialLaw(0.3, 10.0)), 12)
    -0.03
    >>> stop_impulse(ExponentialLaw(0.3, 10.0, stop_ramp=1.0))
    0.0
    """
    return float(law.rate(law.duration)) + 0.0 if law.duration > 0.0 else 0.0
