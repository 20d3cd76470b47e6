"""The feasibility of one reel rate c~ for the fastest search (:func:`.search.fastest`).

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

import numpy as np

from tetherdyn.core import scaling
from tetherdyn.core.equilibria import equilibria
from tetherdyn.core.search import bisect_edge

from .bands import EDGE_TOL, SCAN_TENSION_SAMPLE, WINDOW_SPACING, hold_tension_factor
from .spec import AUTO, Mission, energy_limit
from .start_stop import (
    designed_stop_ramp,
    plan,
    reel_extremes,
    reel_tension,
    run_around,
    start_window,
)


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
        from tetherdyn.maps.api import compute_block, make_spec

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
