"""The exact minimum of a tension-like function along a dense output, and where it is <= 0.

Every model reports the tension's minimum and the intervals where the tether is slack. Taking
them from the output samples (0.05 apart in tau) misses shallow slack: a dip below zero that
lies between two samples, or two zero crossings inside one integrator step (which the
integrator's own event location cannot see, since it only compares signs at step ends). This
module finds them exactly instead, for any scalar function ``f(t)`` that is smooth on one
integration phase and can be evaluated on that phase's dense output:

1. *Bracketing.* ``f`` (or its derivative ``f'`` where the caller has it in closed form) is
   sampled at :data:`SUBSTEP_SAMPLES` evenly spaced points inside every integrator step.
   On one step the dense output is a polynomial of degree 7 (DOP853) fitted to a solution
   that the error control has resolved to ``rtol``: the state, and so ``f``, cannot turn
   more than once between sub-samples unless it varies on a scale shorter than h / 8,
   which the error control would have answered with shorter steps. A dip narrower than a
   whole step is therefore still bracketed by sub-samples. (A user length law whose L~''
   has features narrower than that, invisible to the integrator, which only sees L~'/L~, is
   outside this guarantee.)
2. *Turning points.* With ``f'``: every sign change of ``f'`` between sub-samples is refined
   by Brent's root finder to ~1e-14 in t (minima and maxima alike). Without it: every local
   minimum and maximum of the sub-samples is refined by a bounded Brent minimisation on its
   two neighbouring intervals.
3. *Minimum.* The least value over the turning points, the sub-samples and the phase's end
   points (the tension jumps at the end of the reel, so an end can be the minimum).
4. *Slack intervals.* Between consecutive points of (sub-samples + turning points) ``f`` is
   monotone, so each change of the sign of ``f <= 0`` there is one zero crossing, refined by
   Brent. An interval is where ``f <= 0``, closed. A tangency (a minimum exactly at 0) is
   slack and gives a zero-length interval ``(t*, t*)``, so that ``slack`` (``minimum <= 0``)
   and "``intervals`` is not empty" are always the same statement.

:func:`slack_intervals` turns located crossings into intervals; it is the one place that
does so for every model.
"""

from __future__ import annotations

from collections.abc import Callable, Sequence
from dataclasses import dataclass, field

import numpy as np
from scipy.optimize import brentq, minimize_scalar

#: Sub-samples per integrator step used to bracket turning points and zero crossings: a
#: DOP853 step is one degree-7 polynomial, and 8 points per step resolve its turns.
SUBSTEP_SAMPLES = 8
#: Absolute tolerance in t of the Brent refinements (root and bounded minimisation), relative
#: to max(1, |t|): near the floating-point resolution of t, so the value at a located
#: minimum is exact to rounding (the error there is second order in the error in t).
T_TOL = 1e-14

Fn = Callable[[np.ndarray], np.ndarray]


@dataclass
class Scan:
    """Exact extremes of ``f`` on one or more phases and the intervals where ``f <= 0``."""

    minimum: float
    minimum_t: float
    maximum: float
    maximum_t: float
    intervals: list[tuple[float, float]] = field(default_factory=list)
    """Closed intervals where ``f <= 0``, increasing; zero-length at a tangency."""
    turning: int = 0
    """Number of turning points located (diagnostic)."""

    @property
    def slack(self) -> bool:
        """``f <= 0`` somewhere: the same as ``minimum <= 0`` and ``bool(intervals)``."""
        return self.minimum <= 0.0


def slack_intervals(t_start: float, t_end: float, crossings: Sequence[float],
                    slack_at_start: bool) -> list[tuple[float, float]]:
    """Intervals where a function is <= 0 on [t_start, t_end], from its zero crossings.

    ``crossings`` are the times where the state (slack or taut) changes, in order; two equal
    crossings (a tangency) give a zero-length interval.
    """
    out: list[tuple[float, float]] = []
    slack, since = slack_at_start, float(t_start)
    for tc in sorted(float(x) for x in crossings):
        if slack:
            out.append((since, tc))
        else:
            since = tc
        slack = not slack
    if slack:
        out.append((since, float(t_end)))
    return out


def _grid(steps: np.ndarray, k: int) -> np.ndarray:
    steps = np.asarray(steps, dtype=float)
    if steps.size < 2:
        return steps.copy()
    frac = np.arange(k) / k
    inner = (steps[:-1, None] + np.diff(steps)[:, None] * frac).ravel()
    return np.append(inner, steps[-1])


def _scalar(fn: Fn) -> Callable[[float], float]:
    return lambda t: float(np.asarray(fn(np.array([t])), dtype=float).reshape(-1)[0])


def _xtol(t: float) -> float:
    return T_TOL * max(1.0, abs(t))


def _turning_points(fun: Fn, deriv: Fn | None, grid: np.ndarray, vals: np.ndarray
                    ) -> list[float]:
    out: list[float] = []
    if grid.size < 2:
        return out
    if deriv is not None:
        d = np.asarray(deriv(grid), dtype=float)
        g = _scalar(deriv)
        out += [float(t) for t in grid[d == 0.0]]
        for i in np.flatnonzero(np.sign(d[:-1]) * np.sign(d[1:]) < 0.0):
            a, b = float(grid[i]), float(grid[i + 1])
            out.append(float(brentq(g, a, b, xtol=_xtol(b))))
        return out
    f = _scalar(fun)
    inner = np.arange(1, grid.size - 1)
    lo = inner[(vals[inner] <= vals[inner - 1]) & (vals[inner] <= vals[inner + 1])]
    hi = inner[(vals[inner] >= vals[inner - 1]) & (vals[inner] >= vals[inner + 1])]
    for idx, sign in ((lo, 1.0), (hi, -1.0)):
        for i in idx:
            a, b = float(grid[i - 1]), float(grid[i + 1])
            res = minimize_scalar(lambda t, s=sign: s * f(t), bounds=(a, b), method="bounded",
                                  options={"xatol": _xtol(b)})
            out.append(float(res.x))
    return out


def scan(fun: Fn, steps: np.ndarray, *, deriv: Fn | None = None,
         samples_per_step: int = SUBSTEP_SAMPLES) -> Scan:
    """Exact minimum, maximum and ``f <= 0`` intervals of ``fun`` on one smooth phase.

    Parameters
    ----------
    fun
        ``f(t)`` on the phase's dense output, vectorised (1-D array in, 1-D array out).
    steps
        The integrator's step times on the phase (``sol.t``), increasing; the phase is
        ``[steps[0], steps[-1]]``.
    deriv
        ``f'(t)`` in closed form, vectorised, if known; otherwise turning points come from
        a bounded Brent minimisation of ``f`` (see the module docstring).
    samples_per_step
        Sub-samples per step for bracketing (:data:`SUBSTEP_SAMPLES`).
    """
    grid = _grid(np.asarray(steps, dtype=float), int(samples_per_step))
    vals = np.asarray(fun(grid), dtype=float)
    turns = _turning_points(fun, deriv, grid, vals)
    if turns:
        pts = np.concatenate([grid, np.asarray(turns, dtype=float)])
        pv = np.concatenate([vals, np.asarray(fun(np.asarray(turns, dtype=float)), float)])
        order = np.argsort(pts, kind="stable")
        pts, pv = pts[order], pv[order]
    else:
        pts, pv = grid, vals
    i_min, i_max = int(np.argmin(pv)), int(np.argmax(pv))
    f = _scalar(fun)
    slack = pv <= 0.0
    crossings: list[float] = []
    for i in np.flatnonzero(slack[:-1] != slack[1:]):
        a, b = float(pts[i]), float(pts[i + 1])
        fa, fb = float(pv[i]), float(pv[i + 1])
        if fa == 0.0:
            crossings.append(a)  # leaves the slack set at a (a tangency: enters at a too)
        elif fb == 0.0:
            crossings.append(b)  # enters it at b
        else:
            crossings.append(float(brentq(f, a, b, xtol=_xtol(b))))
    intervals = slack_intervals(pts[0], pts[-1], crossings, bool(slack[0]))
    return Scan(minimum=float(pv[i_min]), minimum_t=float(pts[i_min]),
                maximum=float(pv[i_max]), maximum_t=float(pts[i_max]),
                intervals=intervals, turning=len(turns))


def merge(parts: Sequence[Scan]) -> Scan:
    """Combine the scans of consecutive phases: the least minimum, the greatest maximum and
    the intervals, joined where one phase's interval ends where the next one's starts."""
    if not parts:
        raise ValueError("merge needs at least one scan")
    lo = min(parts, key=lambda s: s.minimum)
    hi = max(parts, key=lambda s: s.maximum)
    intervals: list[tuple[float, float]] = []
    for s in parts:
        for a, b in s.intervals:
            if intervals and intervals[-1][1] >= a:
                intervals[-1] = (intervals[-1][0], max(intervals[-1][1], b))
            else:
                intervals.append((a, b))
    return Scan(minimum=lo.minimum, minimum_t=lo.minimum_t, maximum=hi.maximum,
                maximum_t=hi.maximum_t, intervals=intervals,
                turning=sum(s.turning for s in parts))
