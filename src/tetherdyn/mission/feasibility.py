"""The feasibility of one reel rate c~ for the fastest search (:func:`.search.fastest`):
the window of starts around the recommended one through a row of the batch map engine, its
worst start by the DOP853 reference, the tension over the reel-in (compiled reference or
:func:`~tetherdyn.dynamics.trajectory.simulate`) and the hold (closed form), and the
bisection of a band's edge (:class:`_Search`).

Nondimensional inside (tau = Omega t, angles rad); tensions are returned in N.
"""

from __future__ import annotations

import math

import numpy as np

from tetherdyn.core import scaling
from tetherdyn.core.equilibria import equilibria
from tetherdyn.core.model import SEPARATRIX_ENERGY
from tetherdyn.core.search import bisect_edge
from tetherdyn.dynamics.trajectory import simulate

from .bands import (
    EDGE_TOL,
    END_STATE_SPACING,
    MAX_STARTS,
    MIN_STARTS,
    REFERENCE_BAND,
    TENSION_CONFIRM,
    TENSION_SAMPLE,
    TENSION_SAMPLE_ERROR,
    hold_tension_factor,
)
from .spec import Mission, acceptable, energy_limit


class _Search:
    """Feasibility of a reel rate c~ for one mission and start error (see :func:`fastest`)."""

    def __init__(self, m: Mission, err: float, starts: int | None) -> None:
        self.m, self.err = m, err
        self.orbit_rate = scaling.orbital_rate_at_altitude(m.altitude)
        self.ratio = m.length_initial / m.length_final
        self.w0 = m.omega0 / self.orbit_rate
        self.ramp = m.stop_ramp * self.orbit_rate
        self.e_limit = energy_limit(m.amplitude_limit)
        self.scale = scaling.tension_scale(scaling.reduced_mass(m.mass_a, m.mass_b),
                                           self.orbit_rate, m.length_initial)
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
