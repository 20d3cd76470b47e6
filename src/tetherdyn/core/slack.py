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
   by bisection to :data:`T_TOL` in t (minima and maxima alike). Without it: every local
   minimum and maximum of the sub-samples is refined by a bounded golden-section
   minimisation on its two neighbouring intervals. All brackets are refined at once
   (vectorised), so a run with 1e5 steps costs well under a second.
3. *Minimum.* The least value over the turning points, the sub-samples and the phase's end
   points (the tension jumps at the end of the reel, so an end can be the minimum).
4. *Slack intervals.* Between consecutive points of (sub-samples + turning points) ``f`` is
   monotone, so each change of the sign of ``f <= 0`` there is one zero crossing, refined by
   bisection. An interval is where ``f <= 0``, closed. A tangency (a minimum exactly at 0) is
   slack and gives a zero-length interval ``(t*, t*)``, so that ``slack`` (``minimum <= 0``)
   and "``intervals`` is not empty" are always the same statement.

:func:`slack_intervals` turns located crossings into intervals; it is the one place that
does so for every model.
"""

from __future__ import annotations

from collections.abc import Callable, Sequence
from dataclasses import dataclass, field
from typing import Any

import numpy as np

#: Sub-samples per integrator step used to bracket turning points and zero crossings: a
#: DOP853 step is one degree-7 polynomial, and 8 points per step resolve its turns.
SUBSTEP_SAMPLES = 8
#: Tolerance in t of the refinements (bisection, golden section), relative to max(1, |t|):
#: near the floating-point resolution of t, so the value at a located minimum is exact to
#: rounding (the error there is second order in the error in t).

T_TOL = 1e-14
#: Cap on the bisection / golden-section iterations (each shrinks a bracket 2x / 1.6x: 60
#: and 80 reach T_TOL from a bracket of 1e4 max(1, |t|)); a safety stop, never the limit.
MAX_ITER = 200
_GOLD = (5.0**0.5 - 1.0) / 2.0

Fn = Callable[[np.ndarray], np.ndarray]


@dataclass
class Scan:
    """Exact extremes of ``f`` on one or more phases and the intervals where ``f <= 0``.

    Parameters
    ----------
    minimum, maximum : float
        The least and greatest value of f (f's unit: the tension's, m_bar Omega^2 L_i).
    minimum_t, maximum_t : float
        Where they are, in t (tau).
    intervals : list of (float, float)
        Closed t intervals where f <= 0.
    turning : int
        Turning points located.

    Examples
    --------
    >>> from tetherdyn.core.slack import Scan
    >>> Scan(-0.1, 2.0, 3.0, 0.0, [(1.5, 2.5)]).slack
    True
    """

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
        """True if ``f <= 0`` somewhere (the tether was slack): the same as
        ``minimum <= 0`` and ``bool(intervals)``.

        >>> from tetherdyn.core.slack import Scan
        >>> Scan(0.5, 1.0, 3.0, 0.0).slack
        False
        """
        return self.minimum <= 0.0


def slack_intervals(t_start: float, t_end: float, crossings: Sequence[float],
                    slack_at_start: bool) -> list[tuple[float, float]]:
    """Intervals where a function is <= 0 on [t_start, t_end], from its zero crossings.

    ``crossings`` are the times where the state (slack or taut) changes, in order; two equal
    crossings (a tangency) give a zero-length interval.

    Parameters
    ----------
    t_start, t_end : float
        The span, in t (tau).
    crossings : sequence of float
        Times of the changes between slack and taut.
    slack_at_start : bool
        Slack (f <= 0) at ``t_start``.

    Returns
    -------
    list of (float, float)
        The closed slack intervals, increasing.

    Examples
    --------
    >>> from tetherdyn.core.slack import slack_intervals
    >>> slack_intervals(0.0, 5.0, [1.0, 2.0], True)
    [(0.0, 1.0), (2.0, 5.0)]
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


class Dense:
    """Fast vectorised evaluation of a forward :class:`scipy.integrate.OdeSolution`.

    scipy's own ``OdeSolution.__call__`` loops in Python over the steps that the points fall
    in, which costs seconds for the ~1e5 sub-samples of a stiff (elastic) run. For DOP853
    this evaluates the same degree-7 polynomials of every step at once (the coefficients
    ``F``, ``y_old``, ``t_old``, ``h`` of scipy's ``Dop853DenseOutput``); any other method, or
    a scipy without those attributes, falls back to ``OdeSolution.__call__``.

    Parameters
    ----------
    sol : scipy.integrate.OdeSolution
        The dense output of a forward ``solve_ivp`` run (``sol.sol``).

    Examples
    --------
    >>> import numpy as np
    >>> from scipy.integrate import solve_ivp
    >>> from tetherdyn.core.slack import Dense
    >>> sol = solve_ivp(lambda t, y: -y, (0.0, 1.0), [1.0], method="DOP853", rtol=1e-10,
    ...                 atol=1e-12, dense_output=True)
    >>> t = np.array([0.25, 0.5])
    >>> Dense(sol.sol)(t).shape  # (n_states, t.size)
    (1, 2)
    >>> bool(np.allclose(Dense(sol.sol)(t), sol.sol(t), rtol=1e-13, atol=1e-15))
    True
    """

    #: Points evaluated per chunk (bounds the gathered coefficients to ~30 MB for 8 states).
    CHUNK = 8192

    def __init__(self, sol: Any) -> None:
        self.sol = sol
        self._fast = False
        ip = getattr(sol, "interpolants", None)
        if (ip and getattr(sol, "ascending", False)
                and all(type(i).__name__ == "Dop853DenseOutput" for i in ip)
                and all(hasattr(i, a) for i in ip for a in ("F", "y_old", "t_old", "h"))):
            self._edges = np.asarray(sol.ts, dtype=float)
            self._t0 = np.array([i.t_old for i in ip], dtype=float)
            self._h = np.array([i.h for i in ip], dtype=float)
            self._y0 = np.stack([np.asarray(i.y_old, dtype=float) for i in ip])
            self._f = np.stack([np.asarray(i.F, dtype=float) for i in ip])
            self._fast = True

    def __call__(self, t: np.ndarray) -> np.ndarray:
        """The state at times ``t`` (1-D, within the solution's span), shape
        (n_states, t.size)."""
        t = np.asarray(t, dtype=float)
        if not self._fast:
            return np.asarray(self.sol(t), dtype=float).reshape(-1, t.size)
        out = np.empty((self._y0.shape[1], t.size))
        for lo in range(0, t.size, self.CHUNK):
            tc = t[lo:lo + self.CHUNK]
            seg = np.clip(np.searchsorted(self._edges, tc, side="left") - 1, 0,
                          self._t0.size - 1)
            x = ((tc - self._t0[seg]) / self._h[seg])[:, None]
            f = self._f[seg]
            y = np.zeros((tc.size, self._y0.shape[1]))
            k = f.shape[1]
            for i in range(k):  # Horner in x and 1 - x, as scipy's Dop853DenseOutput
                y += f[:, k - 1 - i]
                y *= x if i % 2 == 0 else 1.0 - x
            out[:, lo:lo + self.CHUNK] = (y + self._y0[seg]).T
        return out


def _xtol(t: np.ndarray) -> np.ndarray:
    return T_TOL * np.maximum(1.0, np.abs(t))


def _bisect(pred: Callable[[np.ndarray], np.ndarray], a: np.ndarray, b: np.ndarray
            ) -> np.ndarray:
    """Where the boolean ``pred`` changes, in every bracket [a, b] at once (pred(a) !=
    pred(b)): vectorised bisection to :data:`T_TOL`; returns the midpoints."""
    a, b = a.astype(float).copy(), b.astype(float).copy()
    pa = pred(a)
    for _ in range(MAX_ITER):
        open_ = (b - a) > _xtol(b)
        if not open_.any():
            break
        m = 0.5 * (a + b)
        right = pred(m) == pa  # the change is in [m, b]
        a = np.where(right, m, a)
        b = np.where(right, b, m)
    return 0.5 * (a + b)


def _golden_min(fun: Fn, a: np.ndarray, b: np.ndarray) -> np.ndarray:
    """Minimiser of ``fun`` in every bracket [a, b] at once: vectorised golden section to
    :data:`T_TOL` (each bracket holds one sampled local minimum)."""
    a, b = a.astype(float).copy(), b.astype(float).copy()
    c, d = b - _GOLD * (b - a), a + _GOLD * (b - a)
    fc, fd = np.asarray(fun(c), dtype=float), np.asarray(fun(d), dtype=float)
    for _ in range(MAX_ITER):
        if not ((b - a) > _xtol(b)).any():
            break
        left = fc < fd  # the minimum is in [a, d]: d -> b, c -> d, a new c
        a, b = np.where(left, a, c), np.where(left, d, b)  # else in [c, b]: c -> a, d -> c
        new = np.where(left, b - _GOLD * (b - a), a + _GOLD * (b - a))
        fnew = np.asarray(fun(new), dtype=float)
        c, d, fc, fd = (np.where(left, new, d), np.where(left, c, new),
                        np.where(left, fnew, fd), np.where(left, fc, fnew))
    return np.where(fc < fd, c, d)


def _turning_points(fun: Fn, deriv: Fn | None, grid: np.ndarray, vals: np.ndarray
                    ) -> np.ndarray:
    if grid.size < 2:
        return np.empty(0)
    if deriv is not None:
        up = np.asarray(deriv(grid), dtype=float) > 0.0
        i = np.flatnonzero(up[:-1] != up[1:])
        return _bisect(lambda t: np.asarray(deriv(t), dtype=float) > 0.0, grid[i],
                       grid[i + 1])
    inner = np.arange(1, grid.size - 1)
    lo = inner[(vals[inner] <= vals[inner - 1]) & (vals[inner] <= vals[inner + 1])]
    hi = inner[(vals[inner] >= vals[inner - 1]) & (vals[inner] >= vals[inner + 1])]
    return np.concatenate([
        _golden_min(fun, grid[lo - 1], grid[lo + 1]),
        _golden_min(lambda t: -np.asarray(fun(t), dtype=float), grid[hi - 1], grid[hi + 1]),
    ])


def scan(fun: Fn, steps: np.ndarray, *, deriv: Fn | None = None,
         samples_per_step: int = SUBSTEP_SAMPLES) -> Scan:
    """Exact minimum, maximum and ``f <= 0`` intervals of ``fun`` on one smooth phase.

    Parameters
    ----------
    fun
        ``f(t)`` on the phase's dense output, vectorised (1-D array in, 1-D array out; see
        :class:`Dense` for a fast evaluation of the state).
    steps
        The integrator's step times on the phase (``sol.t``), increasing; the phase is
        ``[steps[0], steps[-1]]``.
    deriv
        ``f'(t)`` in closed form, vectorised, if known; otherwise turning points come from
        a bounded (golden-section) minimisation of ``f`` (see the module docstring).
    samples_per_step
        Sub-samples per step for bracketing (:data:`SUBSTEP_SAMPLES`).

    Returns
    -------
    Scan
        The exact extremes and the slack intervals.

    Examples
    --------
    f(t) = cos t on [0, 2 pi] is <= 0 on [pi/2, 3 pi/2] and least at pi:

    >>> import numpy as np
    >>> from tetherdyn.core.slack import scan
    >>> s = scan(np.cos, np.linspace(0.0, 2 * np.pi, 9), deriv=lambda t: -np.sin(t))
    >>> round(s.minimum, 12), round(s.minimum_t, 12)
    (-1.0, 3.14159265359)
    >>> [tuple(round(x, 12) for x in iv) for iv in s.intervals]
    [(1.570796326795, 4.712388980385)]
    """
    grid = _grid(np.asarray(steps, dtype=float), int(samples_per_step))
    vals = np.asarray(fun(grid), dtype=float)
    turns = _turning_points(fun, deriv, grid, vals)
    if turns.size:
        pts = np.concatenate([grid, turns])
        pv = np.concatenate([vals, np.asarray(fun(turns), dtype=float)])
        order = np.argsort(pts, kind="stable")
        pts, pv = pts[order], pv[order]
    else:
        pts, pv = grid, vals
    i_min, i_max = int(np.argmin(pv)), int(np.argmax(pv))
    slack = pv <= 0.0
    i = np.flatnonzero(slack[:-1] != slack[1:])
    # f is monotone between consecutive points: one crossing in each bracket. A point with
    # f == 0 exactly is itself the crossing (both ends of a tangency's zero-length interval).
    a, b, fa, fb = pts[i], pts[i + 1], pv[i], pv[i + 1]
    exact = (fa == 0.0) | (fb == 0.0)
    cross = np.where(fa == 0.0, a, b)
    if (~exact).any():
        cross[~exact] = _bisect(lambda t: np.asarray(fun(t), dtype=float) <= 0.0,
                                a[~exact], b[~exact])
    intervals = slack_intervals(pts[0], pts[-1], cross.tolist(), bool(slack[0]))
    return Scan(minimum=float(pv[i_min]), minimum_t=float(pts[i_min]),
                maximum=float(pv[i_max]), maximum_t=float(pts[i_max]),
                intervals=intervals, turning=int(turns.size))


def merge(parts: Sequence[Scan]) -> Scan:
    """Combine the scans of consecutive phases: the least minimum, the greatest maximum and
    the intervals, joined where one phase's interval ends where the next one's starts.

    Parameters
    ----------
    parts : sequence of Scan
        Scans of consecutive phases, in order.

    Returns
    -------
    Scan
        The scan of the whole run.

    Examples
    --------
    >>> from tetherdyn.core.slack import Scan, merge
    >>> m = merge([Scan(-0.1, 1.0, 2.0, 0.0, [(0.5, 1.0)]),
    ...            Scan(-0.2, 1.5, 1.0, 2.0, [(1.0, 1.8)])])
    >>> m.minimum, m.intervals
    (-0.2, [(0.5, 1.8)])
    """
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


#: An impulse of the law's start or stop counts as a push only beyond this fraction of the
#: mean reel rate |1 - 1/R| / tau_r (below it, round-off of a law whose rate ends at 0).
IMPULSE_ROUNDOFF = 1e-9


def slack_verdict(tension_slack: bool, start_impulse: float, stop_impulse: float,
                  tol: float = 0.0) -> bool:
    """The one slack verdict of a rigid-tether run: the tension is <= 0 somewhere, the
    impulses of the law's start and stop included (issue 22.4).

    A law whose rate jumps needs an impulsive constraint force there (model notes section
    8); a negative impulse is a push, which a tether cannot give, so the tether goes slack
    from that instant (at the stop of an abrupt retrieval: ``stop_impulse`` = -c~/R).

    Parameters
    ----------
    tension_slack
        The continuous tension is <= 0 somewhere (``slack_intervals`` not empty).
    start_impulse, stop_impulse
        The impulses of the tension at the start and the stop, m_bar Omega L_i.
    tol
        Impulses above ``-tol`` are not pushes (round-off).

    Returns
    -------
    bool

    Examples
    --------
    >>> slack_verdict(False, 0.3, -0.03), slack_verdict(False, 0.3, 0.0)
    (True, False)
    """
    return bool(tension_slack or stop_impulse < -tol or start_impulse < -tol)
