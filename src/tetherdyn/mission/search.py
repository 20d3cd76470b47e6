"""The fastest safe reel-in: a scan of every c~ with the batch map engine, searches
between the scan rows, and edges bisected with the nominal design's own test
(:func:`fastest`); the feasibility of one c~ is :class:`Feasibility`.

**The feasibility of one reel rate c~ for the fastest search**.

A rate is feasible when the plan the nominal design would fly at it
(:func:`~tetherdyn.mission.start_stop.plan`: the start at the centre of its window, or the
mission's own start; the stop designed, ``auto``, or the mission's ramp) passes the checks
of :func:`~tetherdyn.mission.design.design` with the same angle error: the window holds the
start +- the error, the tension stays above the limit through the reel-in and its stop
from the start and both ends of the error window, the hold stays above it, and the reel's
speed and acceleration stay within the mission's limits. :meth:`Feasibility.check` is that
test; :meth:`Feasibility.scan_row` screens a rate cheaply for the band scan (one row of the
batch map engine at the slice's resolution, the ramp designed for the row's start).

Nondimensional inside (tau = Omega t, angles rad); tensions are returned in N.
"""

from __future__ import annotations

import math
from collections.abc import Callable
from dataclasses import replace

import numpy as np

from tetherdyn.core import checks as _checks
from tetherdyn.core import scaling
from tetherdyn.core.equilibria import EXISTENCE_LIMIT, equilibria
from tetherdyn.core.model import SEPARATRIX_ENERGY, amplitude
from tetherdyn.core.search import bisect_edge

from .bands import (
    EDGE_TOL,
    EXTREMUM_REACH,
    MAX_SLIVER_SEARCHES,
    ROWS_PER_FINGER,
    SCAN_C_START,
    SCAN_C_STEP,
    SCAN_TENSION_SAMPLE,
    WINDOW_SPACING,
    Band,
    Fastest,
    hold_tension_factor,
)
from .spec import AUTO, Mission, check_mission, energy_limit
from .start_stop import (
    designed_stop_ramp,
    plan,
    reel_extremes,
    reel_tension,
    run_around,
    start_window,
)


def fastest(m: Mission, angle_error: float, *, starts: int | None = None,
            progress: Callable[[int, int], None] | None = None) -> Fastest:
    """Largest c~ (shortest t_r) whose plan passes every check of the nominal design with
    the same angle error, and every band of such c~.

    The plan at a c~ is the one :func:`~tetherdyn.mission.design.design` flies
    (:func:`~tetherdyn.mission.start_stop.plan`): the start at the centre of its window (or
    the mission's ``theta0``: the search then stays there), the stop designed (the
    mission's ``stop_ramp="auto"``, the default) or the mission's ramp. A c~ is feasible
    when the window holds that start +- ``angle_error``, the tension stays above the limit
    through the reel-in and its stop from the start and both ends of the error window and
    through the hold, and the reel's speed, acceleration and largest tension stay within
    the mission's limits (:class:`Feasibility`). So the answer flown with
    ``design --duration T --stop-ramp D`` (its T and D) passes every check.

    Feasibility is not monotonic in c~: the map's fingers make separate bands. So:

    1. scan: c~ from ``SCAN_C_START`` to 3/4 (beyond it the lower equilibrium, the
       recommended start, does not exist) on :func:`scan_grid` (``ROWS_PER_FINGER`` rows per
       finger period, at most ``SCAN_C_STEP`` apart); at each c~ one row of the batch map
       engine across the start (:meth:`Feasibility.scan_row`: the ramp screened near the
       previous row's, the start at the centre of the row's acceptable run, the worst end
       energy over +- angle_error compared with the limit's, then the tension);
    2. between rows: local extrema of the worst energy near the limit are searched
       (bounded Brent, map engine) for a narrow band or a narrow infeasible finger;
    3. edges: each band's edges are bisected to ``EDGE_TOL`` in c~ with the design's own
       test (:meth:`Feasibility.check`, the bisected window and the exact tension through
       the stop).

    A feasible band narrower than a scan row spacing whose worst energy does not come
    near the limit at a neighbouring row can be missed; so can reel-ins slower than
    ``SCAN_C_START``.

    Parameters
    ----------
    m
        The mission; its ``duration``/``rate`` are ignored.
    angle_error
        Start-angle error to tolerate, rad (> 0).
    starts
        Ignored (kept for callers): the window's map slice has a start every
        ``WINDOW_SPACING`` rad.
    progress
        Called as ``progress(done, total)`` over the scan rows.

    Returns
    -------
    Fastest
        The top edge of the highest band, with its start, stop ramp, worst amplitude (rad),
        tension min (N) and every band.

    Examples
    --------
    A 20.7 km tether reeled in to half its length, every start within 1 deg of the
    one flown ending within 25 deg, the stop designed:

    >>> import math
    >>> m = Mission(altitude="300 km", mass_a="100 t", mass_b="518 kg",
    ...             length_initial="20.7 km", length_final="10.35 km", duration="3 h",
    ...             amplitude_limit="25deg")
    >>> f = fastest(m, math.radians(1))
    >>> round(f.c_tilde, 5), round(f.t_reel), round(f.stop_ramp), len(f.bands)
    (0.57962, 1034, 433, 1)
    """
    base = check_mission(replace(m, duration=None, rate=1.0))
    err = _checks.positive("angle error (rad)", angle_error)
    s = Feasibility(base, err)
    grid = scan_grid(s.ratio)
    worst, where = np.empty(grid.size), np.empty(grid.size)
    for k, ct in enumerate(grid):
        worst[k], where[k] = s.scan_row(float(ct))
        if progress is not None:
            progress(k + 1, grid.size)
    ok = worst <= s.e_limit
    _between_rows(s, grid, worst, where, ok)
    bands = [_refine(s, grid, worst, a, b) for a, b in _grow(s, grid, _runs(ok))]
    bands = [b for b in bands if b is not None]
    if not bands:
        raise ValueError(
            f"no reel rate keeps a start within {math.degrees(err):g} deg of the one flown "
            f"within the {math.degrees(base.amplitude_limit):g} deg amplitude limit with the "
            f"tether above its tension limit (R = {s.ratio:g}); relax the limits or the "
            "angle error")
    top, beyond = bands[-1]
    ct = top.c_tilde_high
    _, e_top, t_top, theta0, ramp = s.check(ct)
    worst_amp = float(amplitude(e_top))
    c = ct * s.orbit_rate
    return Fastest(c_tilde=ct, rate=c, t_reel=math.log(s.ratio) / c, angle_error=err,
                   worst_amplitude=worst_amp, amplitude_margin=base.amplitude_limit - worst_amp,
                   next_c_tilde=beyond, tension_min=t_top, evaluations=s.evaluations,
                   bands=[b[0] for b in bands],
                   starts=2 * round(err / WINDOW_SPACING) + 1,
                   stop_ramp=ramp / s.orbit_rate, theta0=theta0)


def scan_grid(ratio: float) -> np.ndarray:
    """The c~ rows of the band scan: from ``SCAN_C_START`` to 3/4, spaced
    min(``SCAN_C_STEP``, pi c~^2 / (sqrt 3 ln R ``ROWS_PER_FINGER``)).

    Parameters
    ----------
    ratio : float
        R = L_i / L_f.

    Returns
    -------
    ndarray
        The c~ rows, increasing.

    Examples
    --------
    >>> g = scan_grid(10.0)
    >>> g.size, float(g[0]), float(g[-1])
    (1059, 0.02, 0.75)
    """
    k = math.pi / (math.sqrt(3.0) * math.log(ratio) * ROWS_PER_FINGER)
    out = [SCAN_C_START]
    while out[-1] < EXISTENCE_LIMIT:
        out.append(out[-1] + min(SCAN_C_STEP, k * out[-1] ** 2))
    out[-1] = EXISTENCE_LIMIT
    return np.array(out)


def _runs(ok: np.ndarray) -> list[tuple[int, int]]:
    """Index ranges [a, b] (inclusive) of the runs of True in ``ok``."""
    out, k = [], 0
    while k < ok.size:
        if ok[k]:
            a = k
            while k + 1 < ok.size and ok[k + 1]:
                k += 1
            out.append((a, k))
        k += 1
    return out


def _between_rows(s: Feasibility, grid: np.ndarray, worst: np.ndarray, where: np.ndarray,
                  ok: np.ndarray) -> None:
    """Look between scan rows for what the c~ step can miss, and mark it in place.

    A narrow feasible band between infeasible rows dips the worst energy to a local minimum
    at a neighbouring row; a narrow infeasible finger inside a band raises it to a local
    maximum. Around each such row k (up to ``MAX_SLIVER_SEARCHES`` of each kind, those
    nearest the limit first) a bounded Brent search over [c_{k-1}, c_{k+1}] with the map
    engine seeks a c~ on the other side of the limit; if found, it replaces row k (its
    neighbours keep their class, so the grid stays sorted and the band edges are then
    bisected as usual).
    """
    from scipy.optimize import minimize_scalar

    inner = range(1, grid.size - 1)

    def reach(k: int) -> bool:
        step = max(abs(worst[k] - worst[k - 1]), abs(worst[k] - worst[k + 1]))
        return abs(worst[k] - s.e_limit) <= EXTREMUM_REACH * step

    dips = [k for k in inner if not (ok[k - 1] or ok[k] or ok[k + 1])
            and worst[k] <= min(worst[k - 1], worst[k + 1]) and worst[k] < SEPARATRIX_ENERGY
            and reach(k)]
    peaks = [k for k in inner if ok[k - 1] and ok[k] and ok[k + 1]
             and worst[k] >= max(worst[k - 1], worst[k + 1]) and reach(k)]
    for idx, sign in ((dips, 1.0), (peaks, -1.0)):
        idx.sort(key=lambda k: abs(worst[k] - s.e_limit))
        for k in idx[:MAX_SLIVER_SEARCHES]:
            def f(c: float, sign: float = sign) -> float:
                return sign * min(s.scan_row(c)[0], 1e3)

            r = minimize_scalar(f, bounds=(grid[k - 1], grid[k + 1]), method="bounded",
                                options={"xatol": EDGE_TOL})
            e = sign * float(r.fun)
            if (e <= s.e_limit) != bool(ok[k]):
                grid[k], ok[k] = float(r.x), e <= s.e_limit
                worst[k], where[k] = s.scan_row(grid[k])


def _grow(s: Feasibility, grid: np.ndarray, runs: list[tuple[int, int]]
          ) -> list[tuple[int, int]]:
    """The runs of feasible scan rows, each grown over the neighbouring rows that
    :meth:`Feasibility.check` finds feasible (the scan screens at the slice's resolution,
    so a row next to an edge can be screened out and still pass), merged where they meet:
    every run then ends next to a row the check fails, between which its edge is bisected."""
    out: list[tuple[int, int]] = []
    for a, b in runs:
        while a > 0 and (not out or a - 1 > out[-1][1]) and s.check(float(grid[a - 1]))[0]:
            a -= 1
        while b < grid.size - 1 and s.check(float(grid[b + 1]))[0]:
            b += 1
        if out and a <= out[-1][1] + 1:
            a = out.pop()[0]
        out.append((a, b))
    return out


def _refine(s: Feasibility, grid: np.ndarray, worst: np.ndarray, a: int, b: int
            ) -> tuple[Band, float] | None:
    """Bisect the edges of the band of scan rows a..b with :meth:`Feasibility.check` and
    summarise it: (band, the first infeasible c~ found above it) or None."""
    lo_k, hi_k = a, b
    while lo_k <= hi_k and not s.check(float(grid[lo_k]))[0]:
        lo_k += 1
    while hi_k >= lo_k and not s.check(float(grid[hi_k]))[0]:
        hi_k -= 1
    if lo_k > hi_k:
        return None
    lo = (float(grid[lo_k]) if lo_k == 0
          else s.edge(float(grid[lo_k]), float(grid[lo_k - 1]))[0])
    hi, beyond = ((float(grid[hi_k]), EXISTENCE_LIMIT) if hi_k == grid.size - 1
                  else s.edge(float(grid[hi_k]), float(grid[hi_k + 1])))
    mid = 0.5 * (lo + hi)
    checked = [s.check(ct) for ct in (lo, hi, mid)]
    if not (checked[0][0] and checked[1][0]):
        return None
    passed = [c for c in checked if c[0]]
    screened = worst[lo_k:hi_k + 1]
    screened = screened[screened <= s.e_limit]  # the rows the scan passed (not the grown)
    e_max = max(float(np.max(screened, initial=-math.inf)), *(c[1] for c in passed))
    t_min = min(c[2] for c in passed)
    e_mid = checked[2][1]
    ln_r = math.log(s.ratio)
    band = Band(c_tilde_low=lo, c_tilde_high=hi, t_reel_low=ln_r / (hi * s.orbit_rate),
                t_reel_high=ln_r / (lo * s.orbit_rate), worst_amplitude=float(amplitude(e_max)),
                mid_amplitude=float(amplitude(e_mid)) if e_mid < SEPARATRIX_ENERGY else math.nan,
                tension_min=t_min, relative_width=(hi - lo) / (hi + lo), open_low=lo_k == 0)
    return band, beyond


# ---- the feasibility of one reel rate c~ ------------------------------------------
class Feasibility:
    """Feasibility of a reel rate c~ for one mission and start error (see :func:`fastest`).

    Parameters
    ----------
    m : Mission
        The mission (checked); its ``theta0`` (if given) is the start at every rate.
    err : float
        The start error to tolerate, rad.
    """

    def __init__(self, m: Mission, err: float) -> None:
        self.m, self.err = m, err
        self.orbit_rate = scaling.orbital_rate_at_altitude(m.altitude)
        self.ratio = m.length_initial / m.length_final
        self.w0 = m.omega0 / self.orbit_rate
        self.auto = m.stop_ramp == AUTO
        self.ramp = AUTO if self.auto else float(m.stop_ramp) * self.orbit_rate
        self.e_limit = energy_limit(m.amplitude_limit)
        self.scale = scaling.tension_scale(scaling.reduced_mass(m.mass_a, m.mass_b),
                                           self.orbit_rate, m.length_initial)
        self.limit = m.tension_limit / self.scale
        self.evaluations = 0
        self._last_ramp: float | None = None
        self._checked: dict[float, tuple[bool, float, float, float, float]] = {}

    def centre(self, ct: float) -> float | None:
        """The start the window is sought around: the mission's, else the lower equilibrium
        of the exponential law (None above c~ = 3/4)."""
        if self.m.theta0 is not None:
            return float(self.m.theta0)
        eqs = equilibria(ct)
        return eqs[0].theta if eqs else None

    def _taut(self, t: float) -> bool:
        return t > 0.0 and t >= self.limit

    def _hardware(self, ct: float, ramp: float, t_max: float = -math.inf) -> bool:
        """The reel's speed and acceleration, and a tension, within the mission's limits."""
        m = self.m
        if m.tension_max is not None and t_max * self.scale > m.tension_max:
            return False
        if m.reel_speed_max is None and m.reel_accel_max is None:
            return True
        speed, accel = (float(np.max(x)) for x in reel_extremes(m.law, [ct], [self.ratio],
                                                                ramp))
        li = m.length_initial
        return ((m.reel_speed_max is None or speed * li * self.orbit_rate <= m.reel_speed_max)
                and (m.reel_accel_max is None
                     or accel * li * self.orbit_rate ** 2 <= m.reel_accel_max))

    def _ramp(self, ct: float, starts: np.ndarray) -> float | None:
        """The designed ramp at ``ct`` for ``starts``, screened (samples
        ``SCAN_TENSION_SAMPLE`` apart at full rate)."""
        self.evaluations += starts.size
        return designed_stop_ramp(ct, self.ratio, starts, self.w0, self.m.law, self.limit,
                                  sample=SCAN_TENSION_SAMPLE)[0]

    def scan_row(self, ct: float) -> tuple[float, float]:
        """(worst end energy over the start +- the error, the start) at ``ct``, screened:
        one row of the batch map engine at the window's resolution (with the stop: the
        mission's, or the ramp designed at the previous row), the start at the centre of
        the row's run of acceptable cells; then the stop designed for that start +- the
        error, and the tension (inf when the tension fails, when a start spins or there is
        no equilibrium)."""
        x = self.centre(ct)
        if x is None:
            return math.inf, math.nan
        err = self.err
        starts = np.array([x - err, x, x + err])
        if not self.auto:
            ramp: float | None = float(self.ramp)
        elif self._last_ramp is not None and self._last_ramp < 2.0 * math.log(self.ratio) / ct:
            ramp = self._last_ramp
        else:
            ramp = self._ramp(ct, starts)
        if ramp is None:
            return math.inf, x
        window, th, e = self._window(ct, x, ramp)
        if window is None:
            return math.inf, x
        if self.m.theta0 is None:
            x = 0.5 * (window[0] + window[1])
        inside = np.abs(th - x) <= err
        if not inside.any():
            return math.inf, x
        worst = float(np.max(e[inside]))
        if worst > self.e_limit:
            return worst, x
        starts = np.array([x - err, x, x + err])
        if self.auto:  # designed for these starts: their tension passes by construction
            ramp = self._ramp(ct, starts)
            self._last_ramp = ramp
            if ramp is None:
                return math.inf, x
            t_min = math.inf
        else:
            t_min = min(reel_tension(ct, self.ratio, y, self.w0, self.m.law, ramp,
                                     sample=SCAN_TENSION_SAMPLE) for y in starts)
            self.evaluations += 3
        t_min = min(t_min, hold_tension_factor(worst) / self.ratio)
        if not (self._taut(t_min) and self._hardware(ct, ramp)):
            return math.inf, x
        return worst, x

    def _window(self, ct: float, x: float, ramp: float
                ) -> tuple[tuple[float, float] | None, np.ndarray, np.ndarray]:
        """The run of acceptable starts holding ``x`` at the slice's resolution: a row
        of the batch map engine +-(3 err + 0.02) around ``x`` (the full slice of
        :func:`~tetherdyn.mission.start_stop.start_window` when the run reaches its end);
        (edges or None, starts, end energies, inf where a start spins)."""
        from tetherdyn.maps.block import compute_block
        from tetherdyn.maps.inputs import make_spec

        half = min(0.6, 3.0 * self.err + 0.02)
        n = 2 * math.ceil(half / WINDOW_SPACING) + 1
        th = np.linspace(max(-math.pi / 2, x - half), min(math.pi / 2, x + half), n)
        spec = make_spec(th, [ct], self.ratio, self.w0, law=self.m.law, stop_ramp=ramp)
        block = compute_block(spec, slice(0, 1), slice(0, th.size))
        self.evaluations += th.size
        e = np.where(block.state[0] == 0, block.energy[0], math.inf)
        good = e <= self.e_limit
        j = int(np.argmin(np.abs(th - x)))
        if not good[j]:
            return None, th, e
        a, b = run_around(good, j)
        if (a == 0 or b == th.size - 1) and half < 0.6:
            window, th, e = start_window(ct, self.ratio, self.w0, x, self.m.amplitude_limit,
                                         self.m.law, stop_ramp=ramp, refine=False)
            self.evaluations += th.size
            return window, th, e
        return (float(th[a]), float(th[b])), th, e

    def check(self, ct: float) -> tuple[bool, float, float, float, float]:
        """(feasible, worst energy over the window +- error, tension min N, start rad, stop
        ramp tau) at ``ct``: the test of :func:`~tetherdyn.mission.design.design`'s checks,
        through the same :func:`~tetherdyn.mission.start_stop.plan`."""
        if ct not in self._checked:
            self._checked[ct] = self._check(ct)
        return self._checked[ct]

    def _check(self, ct: float) -> tuple[bool, float, float, float, float]:
        p = plan(ct, self.ratio, self.w0, self.m.law, self.m.amplitude_limit, self.limit,
                 angle_error=self.err, theta0=self.m.theta0, stop_ramp=self.ramp,
                 hold=self.m.hold != 0.0)
        self.evaluations += p.window_theta.size + 40
        if p.theta0 is None or p.window is None or p.stop_ramp is None:
            return False, math.inf, math.nan, math.nan, math.nan
        th, e = p.window_theta, p.window_energy
        inside = np.abs(th - p.theta0) <= self.err
        e_lo, e0, e_hi = p.end_energy  # the reference's, from theta0 - err, theta0, + err
        # the worst over the error window: the slice's cells inside it and its two ends
        worst = max(float(np.max(e[inside], initial=-math.inf)), e_lo, e_hi)
        t_min = p.tension_min  # reel-in, stop and hold, from the start and the window's ends
        ok = (p.covers and e0 <= self.e_limit and self._taut(t_min)
              and self._hardware(ct, p.stop_ramp))
        return bool(ok), worst, t_min * self.scale, p.theta0, p.stop_ramp

    def edge(self, inside: float, outside: float) -> tuple[float, float]:
        """Bisect between a feasible and an infeasible c~ to ``EDGE_TOL`` with
        :meth:`check`; returns the last feasible and the first infeasible c~ found."""
        return bisect_edge(lambda x: self.check(x)[0], inside, outside, EDGE_TOL)
