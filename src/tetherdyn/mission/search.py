"""The fastest safe reel-in: a scan of every c~ with the batch map engine, searches
between the scan rows, and edges bisected with the DOP853 reference (:func:`fastest`)."""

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
from tetherdyn.dynamics.trajectory import simulate

from .bands import (
    EDGE_TOL,
    END_STATE_SPACING,
    EXTREMUM_REACH,
    MAX_SLIVER_SEARCHES,
    MAX_STARTS,
    MIN_STARTS,
    REFERENCE_BAND,
    ROWS_PER_FINGER,
    SCAN_C_START,
    SCAN_C_STEP,
    TENSION_CONFIRM,
    TENSION_SAMPLE,
    TENSION_SAMPLE_ERROR,
    Band,
    Fastest,
    hold_tension_factor,
)
from .spec import Mission, acceptable, check_mission, energy_limit


class _Search:
    """Feasibility of a reel rate c~ for one mission and start error (see :func:`fastest`)."""

    def __init__(self, m: Mission, err: float, starts: int | None) -> None:
        self.m, self.err = m, err
        self.omega = scaling.orbital_rate_at_altitude(m.altitude)
        self.ratio = m.length_initial / m.length_final
        self.w0 = m.omega0 / self.omega
        self.ramp = m.stop_ramp * self.omega
        self.e_limit = energy_limit(m.amplitude_limit)
        self.scale = scaling.tension_scale(scaling.reduced_mass(m.mass_a, m.mass_b),
                                           self.omega, m.length_initial)
        if starts is None:
            need = math.ceil(2.0 * err * self.ratio / END_STATE_SPACING)
            starts = min(MAX_STARTS, max(MIN_STARTS, need))
        n = int(starts)
        if n != starts or n < 3:
            raise ValueError(f"starts must be an integer >= 3, got {starts!r}")
        self.offsets = np.linspace(-err, err, n | 1)
        self.evaluations = 0
        self._checked: dict[tuple[float, str], tuple[bool, float, float]] = {}

    @staticmethod
    def centre(ct: float) -> float | None:
        """The recommended start (lower equilibrium of the exponential law) or None."""
        eqs = equilibria(ct)
        return eqs[0].theta if eqs else None

    def _row(self, ct: float) -> tuple[np.ndarray, np.ndarray, np.ndarray] | None:
        """(starts, end energies, states) of the window at ``ct`` from one row of the batch
        map engine, or None without an equilibrium."""
        from tetherdyn.maps.api import compute_block, make_spec

        x = self.centre(ct)
        if x is None:
            return None
        th = x + self.offsets
        spec = make_spec(th, [ct], self.ratio, self.w0, law=self.m.law, stop_ramp=self.ramp)
        block = compute_block(spec, slice(0, 1), slice(0, th.size))
        self.evaluations += th.size
        return th, block.energy[0], block.state[0]

    def scan_row(self, ct: float) -> tuple[float, float]:
        """(worst end-of-reel energy, its start) over the window by the map engine (inf if
        a start spins or there is no equilibrium)."""
        row = self._row(ct)
        if row is None:
            return math.inf, math.nan
        if np.any(row[2] != 0):
            return math.inf, float(row[0][int(np.argmax(row[2] != 0))])
        k = int(np.argmax(row[1]))
        return float(row[1][k]), float(row[0][k])

    def worst_start(self, ct: float) -> tuple[float, float]:
        """(worst energy, its start) over the window, by the DOP853 reference.

        The map engine's row ranks the starts (its energy error, ~1e-6 at most for
        librating cells, is far below ``REFERENCE_BAND``); every start within
        ``REFERENCE_BAND`` of its maximum, and both window ends, are recomputed with the
        reference, and a bounded Brent search refines an interior maximum between its
        neighbouring samples.
        """
        from scipy.optimize import minimize_scalar

        from tetherdyn.maps.api import make_spec, reference

        row = self._row(ct)
        if row is None:
            return math.inf, math.nan
        th, e_map, state = row
        if np.any(state != 0):
            k = int(np.argmax(state != 0))
            return math.inf, float(th[k])
        spec = make_spec(th, [ct], self.ratio, self.w0, law=self.m.law, stop_ramp=self.ramp)

        def e_of(t: float) -> float:
            self.evaluations += 1
            return float(reference(spec, ct, float(t))[0])

        near = np.flatnonzero(e_map >= e_map.max() - REFERENCE_BAND)
        cand = sorted({0, th.size - 1, *near.tolist()})
        e_ref = {k: e_of(th[k]) for k in cand}
        k = max(e_ref, key=e_ref.__getitem__)
        worst, where = e_ref[k], float(th[k])
        if 0 < k < th.size - 1 and worst < SEPARATRIX_ENERGY:
            r = minimize_scalar(lambda t: -e_of(t), bounds=(th[k - 1], th[k + 1]),
                                method="bounded", options={"xatol": 1e-10})
            if -r.fun > worst:
                worst, where = float(-r.fun), float(r.x)
        return worst, where

    def reel_tension(self, ct: float, th0: float) -> float:
        """Sampled tension minimum of the reel-in from (th0, omega0), nondimensional: the
        compiled DOP853 reference (:func:`tetherdyn.maps.kernels.reference_tension_min`, the
        map's reference tolerances) with samples ``TENSION_SAMPLE`` apart, as in
        :func:`simulate`."""
        from tetherdyn.maps import kernels
        from tetherdyn.maps.api import MapSpec

        law = kernels.LAW_CODES[self.m.law]
        lawp = kernels.law_params(law, ct, self.ratio, self.ramp)
        tau_end = lawp[kernels.P_RAMP_START] + lawp[kernels.P_RAMP]
        n = max(1, math.ceil(tau_end / TENSION_SAMPLE))
        t_min, _, ok = kernels.reference_tension_min(
            th0, self.w0, law, lawp, n, MapSpec.ref_rtol, MapSpec.ref_atol)
        self.evaluations += 1
        return float(t_min) if ok else -math.inf

    def tension_min(self, ct: float, worst_e: float, worst_th: float, *,
                confirm: bool = False) -> float:
        """Smallest tension (N) over the reel-in at the window's ends, centre and worst
        start, and over the hold at the worst energy (closed form,
        :func:`hold_tension_factor`). ``confirm``: simulate the reel-ins with
        :func:`simulate` instead of the compiled reference."""
        x = self.centre(ct)
        assert x is not None
        t_min = math.inf
        for th in (x - self.err, x, x + self.err, worst_th):
            if confirm:
                t = simulate(ct, self.ratio, float(th), self.w0, law=self.m.law,
                             stop_ramp=self.ramp).tension_min
                self.evaluations += 1
            else:
                t = self.reel_tension(ct, float(th))
                if t - max(self.m.tension_limit, 0.0) / self.scale < TENSION_SAMPLE_ERROR:
                    # the samples may hide a lower minimum (a shallow slack): take the exact
                    t = simulate(ct, self.ratio, float(th), self.w0, law=self.m.law,
                                 stop_ramp=self.ramp).tension_min
                    self.evaluations += 1
            t_min = min(t_min, t)

        t_min = min(t_min, hold_tension_factor(worst_e) / self.ratio)
        return t_min * self.scale

    def check(self, ct: float, mode: str = "screen") -> tuple[bool, float, float]:
        """(feasible, worst energy, tension min N) at ``ct``: every start acceptable by the
        reference, and the tether taut (> 0) and at or above the tension limit.

        ``mode``: "amplitude" skips the tension (NaN), "screen" takes it from the compiled
        reference (:meth:`reel_tension`), "confirm" from :func:`simulate`.
        """
        key = (ct, mode)
        if key not in self._checked:
            worst, where = self.worst_start(ct)
            if not acceptable(worst, self.e_limit):
                self._checked[key] = (False, worst, math.nan)
            elif mode == "amplitude":
                self._checked[key] = (True, worst, math.nan)
            else:
                t_min = self.tension_min(ct, worst, where, confirm=mode == "confirm")
                self._checked[key] = (t_min > 0.0 and t_min >= self.m.tension_limit, worst,
                                      t_min)
        return self._checked[key]

    def edge(self, inside: float, outside: float) -> tuple[float, float]:
        """Bisect between a feasible and an infeasible c~ to ``EDGE_TOL``; returns the last
        feasible and the first infeasible c~ found.

        The amplitude test is always the reference's. When the tension at ``inside`` is
        far from the limit (more than ``TENSION_CONFIRM``, relative; over one scan row it
        changes by far less) the bisection tests the amplitude alone, then the tension at
        the edge found; otherwise (or if that fails) it bisects with the screened tension, and where
        that is close to the limit confirms with :func:`simulate`, bisecting again that way
        if the confirmation fails.
        """
        modes = ["screen", "confirm"]
        if not self.tension_close(inside):
            modes.insert(0, "amplitude")
        lo, hi = inside, outside
        for mode in modes:
            inside, outside = bisect_edge(lambda x, mode=mode: self.check(x, mode)[0], lo, hi,
                                          EDGE_TOL)
            if mode == "confirm":
                break
            if self.check(inside)[0] and (not self.tension_close(inside)
                                          or self.check(inside, "confirm")[0]):
                break
        return inside, outside

    def tension_close(self, ct: float) -> bool:
        """Whether the screened tension minimum at ``ct`` is near the limit (or zero)."""
        t_min = self.check(ct)[2]
        bound = max(self.m.tension_limit, 0.0)
        return not t_min - bound > TENSION_CONFIRM * abs(t_min)


def fastest(m: Mission, angle_error: float, *, starts: int | None = None,
            progress: Callable[[int, int], None] | None = None) -> Fastest:
    """Largest c~ (shortest t_r) for which every start within ``angle_error`` of the
    recommended one ends oscillating within the amplitude limit, with the tether taut;
    and every band of such c~.

    Feasibility is not monotonic in c~: the map's fingers make separate bands. So:

    1. scan: c~ from ``SCAN_C_START`` to 3/4 (beyond it the lower equilibrium, the
       recommended start, does not exist) on :func:`scan_grid` (``ROWS_PER_FINGER`` rows per
       finger period, at most ``SCAN_C_STEP`` apart); at each c~, ``starts`` starts evenly
       across centre +- angle_error (centre the lower equilibrium of the exponential law at
       that c~, whatever the law; rate the mission's omega0) form one row of the batch map
       engine, whose worst end energy is compared with the limit's (:func:`energy_limit`);
    2. between rows: local extrema of the worst energy near the limit are searched
       (bounded Brent, map engine) for a narrow band or a narrow infeasible finger;
    3. tension: checked at every row that passes 1 (reel-in at the window's ends, centre
       and worst start with the compiled reference, :meth:`_Search.reel_tension`; hold in
       closed form from the worst energy, :func:`hold_tension_factor`); a failing row
       splits its band. The tension has the fingers of the end state too (the deviation
       from the equilibrium turns with the same phase), which the grid resolves alike;
    4. edges: each band's edges are bisected to ``EDGE_TOL`` in c~ with the DOP853
       reference on the same starts (the worst start refined by a Brent search) and the
       tension, confirmed with :func:`simulate` where it is near the limit
       (:meth:`_Search.edge`); the answer's tension is always from :func:`simulate`.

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
        Starts sampled across the window (default: enough that neighbouring starts end
        ``END_STATE_SPACING`` apart after the ~R-fold error growth, 33 to 1025).
    progress
        Called as ``progress(done, total)`` over the scan rows.

    Returns
    -------
    Fastest
        The top edge of the highest band, with its worst amplitude (rad), tension min (N)
        and every band.

    Examples
    --------
    A 20.7 km tether reeled in to half its length, every start within 1 deg of the
    recommended one ending within 25 deg (three starts across the window, for speed):

    >>> import math
    >>> m = Mission(altitude="300 km", mass_a="100 t", mass_b="518 kg",
    ...             length_initial="20.7 km", length_final="10.35 km", duration="3 h",
    ...             amplitude_limit="25deg")
    >>> f = fastest(m, math.radians(1), starts=3)
    >>> round(f.c_tilde, 5), round(f.t_reel), len(f.bands)
    (0.55635, 1077, 1)
    """
    base = check_mission(replace(m, duration=None, rate=1.0))
    err = _checks.positive("angle error (rad)", angle_error)
    s = _Search(base, err, starts)
    grid = scan_grid(s.ratio)
    worst, where = np.empty(grid.size), np.empty(grid.size)
    for k, ct in enumerate(grid):
        worst[k], where[k] = s.scan_row(float(ct))
        if progress is not None:
            progress(k + 1, grid.size)
    ok = worst <= s.e_limit
    _between_rows(s, grid, worst, where, ok)
    tens = np.full(grid.size, math.nan)
    for k in np.flatnonzero(ok):
        tens[k] = s.tension_min(float(grid[k]), float(worst[k]), float(where[k]))
        ok[k] = tens[k] > 0.0 and tens[k] >= base.tension_limit
    bands = [_refine(s, grid, worst, tens, a, b) for a, b in _runs(ok)]
    bands = [b for b in bands if b is not None]
    if not bands:
        raise ValueError(
            f"no reel rate keeps a start within {math.degrees(err):g} deg of the recommended "
            f"one within the {math.degrees(base.amplitude_limit):g} deg amplitude limit "
            f"(R = {s.ratio:g}); relax the limit or the angle error")
    top, info, beyond = bands[-1]
    ct = top.c_tilde_high
    worst_amp = float(amplitude(info))
    c = ct * s.omega
    return Fastest(c_tilde=ct, rate=c, t_reel=math.log(s.ratio) / c, angle_error=err,
                   worst_amplitude=worst_amp, amplitude_margin=base.amplitude_limit - worst_amp,
                   next_c_tilde=beyond,
                   tension_min=s.check(ct, "confirm")[2], evaluations=s.evaluations,
                   bands=[b[0] for b in bands], starts=int(s.offsets.size))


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


def _between_rows(s: _Search, grid: np.ndarray, worst: np.ndarray, where: np.ndarray,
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


def _refine(s: _Search, grid: np.ndarray, worst: np.ndarray, tens: np.ndarray, a: int,
            b: int) -> tuple[Band, float, float] | None:
    """Bisect the edges of the band of scan rows a..b and summarise it: (band, worst
    energy at its top edge, the first infeasible c~ found above it) or None."""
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
    edges = [s.check(ct) for ct in (lo, hi)]
    good, e_mid, t_mid = s.check(mid)
    if not (edges[0][0] and edges[1][0]):
        return None
    rows = slice(lo_k, hi_k + 1)
    e_max = max(float(np.max(worst[rows])), edges[0][1], edges[1][1], e_mid)
    t_min = min(float(np.min(tens[rows])), edges[0][2], edges[1][2],
                t_mid if good else math.inf)
    ln_r = math.log(s.ratio)
    band = Band(c_tilde_low=lo, c_tilde_high=hi, t_reel_low=ln_r / (hi * s.omega),
                t_reel_high=ln_r / (lo * s.omega), worst_amplitude=float(amplitude(e_max)),
                mid_amplitude=float(amplitude(e_mid)) if e_mid < SEPARATRIX_ENERGY else math.nan,
                tension_min=t_min, relative_width=(hi - lo) / (hi + lo), open_low=lo_k == 0)
    return band, edges[1][1], beyond
