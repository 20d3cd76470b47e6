"""The segments of a run, planar or 3-D: the integrator's default tolerances, the work
estimate (:func:`estimate_steps`), the inputs checked once (:func:`_checked_run`, which
:func:`tetherdyn.dynamics.spatial.simulate_spatial` uses too), the reel-in and the hold
integrated (:func:`_integrate`, one :class:`_Segment` each), and the series sampled with the
exact tension scan (:func:`_sample`). :mod:`tetherdyn.dynamics.trajectory` turns their output
into the planar result.

A *segment* is one smooth piece of the length law integrated on its own (the reel-in, or the
hold at 1/R); "phase" is kept for the results' public ``phase`` flag (0 reel-in, 1 hold).
"""

from __future__ import annotations

import math
from dataclasses import dataclass
from typing import Any

import numpy as np

from tetherdyn.core import checks as _checks
from tetherdyn.core import limits
from tetherdyn.core import slack as _slack
from tetherdyn.core.laws import LengthLaw, make_law, start_impulse, stop_impulse
from tetherdyn.core.model import rhs_scalar, tension, tension_rate

#: Default integrator tolerances of a run (planar or 3-D): relative and absolute.
DEFAULT_RTOL = 1e-10
DEFAULT_ATOL = 1e-12


def estimate_steps(c: float, ratio: float, omega0: float, hold: float) -> float:
    """Estimated DOP853 steps of a reel-in of tau_r = ln(R)/c~ and a hold (before running).

    A librating trajectory takes about :data:`~tetherdyn.core.limits.STEPS_PER_TAU` steps per
    unit tau; a spinning one about :data:`~tetherdyn.core.limits.STEPS_PER_RADIAN` more per
    radian turned. A start faster than any libration (|1 + omega0| > sqrt 3, in inertial
    terms) keeps its angular momentum L~^2 (1 + theta'), so its rate grows like R(tau)^2:
    it turns about |1 + omega0| (R^2 - 1) / (2 c~) radians during the reel-in and
    |1 + omega0| R^2 per unit of hold. A trajectory that only starts spinning during the
    reel-in is not foreseen here: the run-time count of
    :func:`~tetherdyn.dynamics.trajectory.simulate` stops it at the same cap.

    Parameters
    ----------
    c, ratio, omega0, hold : float
        The run's c~, R = L_i / L_f, initial theta' and hold (in tau), as
        :func:`~tetherdyn.dynamics.trajectory.simulate` takes them (nondimensional).

    Returns
    -------
    float
        The estimated number of integrator steps.

    Examples
    --------
    >>> from tetherdyn.dynamics.segments import estimate_steps
    >>> round(estimate_steps(0.3, 10.0, 0.0, 20.0))
    277
    """
    tau_r = math.log(ratio) / c if c != 0.0 else 0.0
    r2 = ratio * ratio
    spin = max(0.0, abs(1.0 + omega0) - math.sqrt(3.0))
    turned = spin * (((r2 - 1.0) / (2.0 * c) if c != 0.0 else 0.0) + r2 * hold)
    return limits.STEPS_PER_TAU * (tau_r + hold) + limits.STEPS_PER_RADIAN * turned


#: The solve_ivp methods a run may use.
METHODS = ("DOP853", "RK45", "Radau", "LSODA")


class _Segment:
    """Length as a function of tau during one segment: the law, or the hold at 1/R."""

    def __init__(self, law: LengthLaw | None, held: float) -> None:
        self.law, self.held = law, held

    def values(self, t: float) -> tuple[float, float, float]:
        if self.law is None:
            return self.held, 0.0, 0.0
        return float(self.law.length(t)), float(self.law.rate(t)), float(self.law.accel(t))

    def arrays(self, t: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
        if self.law is None:
            return np.full_like(t, self.held), np.zeros_like(t)
        return np.asarray(self.law.length(t), float), np.asarray(self.law.accel(t), float)

    def log_rate(self, t: float) -> float:
        """L~'/L~ at tau = t, the coefficient of the angular equation."""
        if self.law is None:
            return 0.0
        if hasattr(self.law, "log_rate"):
            return float(self.law.log_rate(float(t)))
        return float(self.law.rate(t)) / float(self.law.length(t))  # a duck-typed law

    def fun(self, t: float, y: np.ndarray) -> tuple[float, float]:
        """The solver's right-hand side (:func:`tetherdyn.core.model.rhs_scalar`)."""
        return rhs_scalar(y[0], y[1], self.log_rate(t))

    def tension_scan(self, sol: Any) -> _slack.Scan:
        """Exact tension extremes and slack intervals of this segment on ``sol``'s dense
        output (via dT/dtau when the law has ``jerk``, else by bounded minimisation)."""
        dense = _slack.Dense(sol.sol)

        def fun(t: np.ndarray) -> np.ndarray:
            y = dense(t)
            ell, acc = self.arrays(t)
            return tension(y[0], y[1], ell, acc)

        jerk = None if self.law is None else getattr(self.law, "jerk", None)
        deriv = None
        if self.law is None or callable(jerk):
            def deriv(t: np.ndarray) -> np.ndarray:
                y = dense(t)

                if self.law is None:
                    z = np.zeros_like(t)
                    return tension_rate(y[0], y[1], np.full_like(t, self.held), z, z, z)
                law = self.law
                return tension_rate(y[0], y[1], law.length(t), law.rate(t), law.accel(t),
                                    jerk(t))  # type: ignore[misc]
        return _slack.scan(fun, sol.t, deriv=deriv)


def _event(fn: Any) -> Any:
    def event(t: float, y: np.ndarray) -> float:
        return fn(t, y)

    event.terminal = False  # type: ignore[attr-defined]
    return event


def _segment_run(segment: _Segment, t0: float, t1: float, y0: list[float],
                 events: list[Any], run: _Run, budget: limits.Budget) -> Any:
    """One segment integrated from t0 to t1 with the run's method and tolerances."""
    from scipy.integrate import solve_ivp  # lazily: scipy is most of the import time

    return solve_ivp(budget.wrap(segment.fun), (t0, t1), y0, method=run.method,
                     rtol=run.rtol, atol=run.atol, dense_output=True, events=events)


@dataclass(frozen=True)
class _Run:
    """The validated inputs of one run, planar or 3-D (nondimensional, angles rad)."""

    c: float
    ratio: float
    theta0: float
    omega0: float
    hold: float
    law: LengthLaw
    tau_r: float
    rtol: float
    atol: float
    method: str
    samples_per_unit: float
    """Already lowered so that the series has at most MAX_SERIES_SAMPLES points."""
    max_steps: float | None
    phi0: float = 0.0
    phi_rate0: float = 0.0


@dataclass
class _Segments:
    """What the integration of the reel-in and the hold gave."""

    runs: list[tuple[_Segment, Any, float, float, int]]
    """(segment, solve_ivp solution, tau start, tau end, phase tag) of each segment run."""
    y_end: np.ndarray
    """(theta, theta') at the end of the reel-in."""
    nfev: int = 0
    tumbled: bool = False
    sign_changes: int = 0
    status: int = 0
    message: str = "reel-in completed"


@dataclass
class _Series:
    """The sampled time series of a run and its exact tension scan."""

    tau: np.ndarray
    y: np.ndarray
    length: np.ndarray
    tension: np.ndarray
    phase: np.ndarray
    scan: _slack.Scan


def _checked_run(c: float, ratio: float,  # noqa: PLR0913 (simulate's inputs as given, checked once)
                 theta0: float, omega0: float, hold: float | None,
                 law: str | LengthLaw, rtol: float, atol: float, method: str,
                 samples_per_unit: float, max_steps: float | None, stop_ramp: float, *,
                 phi0: float | None = None, phi_rate0: float | None = None) -> _Run:
    """Validate the inputs of a run once, build its law, refuse too much work.

    The one check of :func:`~tetherdyn.dynamics.trajectory.simulate` and
    :func:`~tetherdyn.dynamics.spatial.simulate_spatial`: a 3-D run gives ``phi0`` and
    ``phi_rate0`` (checked after ``omega0``), whose rate adds to the spin of the step
    estimate; a planar run leaves them None. ``hold`` None is 0.
    """
    spatial = phi0 is not None
    c, ratio, _ = _checks.reel_in(c, ratio)
    theta0 = _checks.angle("theta0 (rad)", theta0)
    omega0 = _checks.rate("omega0 (nondimensional rate)", omega0)
    if spatial:
        phi0 = _checks.finite("phi0 (rad)", phi0)
        phi_rate0 = _checks.rate("phi_rate0 (nondimensional rate)", phi_rate0)
        if abs(phi0) > 0.5 * math.pi:
            raise ValueError(f"phi0 must be in [-pi/2, pi/2] (the angle out of the orbital "
                             f"plane), got {phi0!r}")
        if abs(phi0) == 0.5 * math.pi and phi_rate0 == 0.0:
            # e = +-z, e' = 0 whatever theta0 and omega0 (cos phi0 = 0): it stays there, and
            # its tension L~ (0 - 1) - L~'' < 0 is a compression a tether cannot carry
            raise ValueError("phi0 = +-pi/2 with phi_rate0 = 0 is the equilibrium along the "
                             "orbit normal, where the tether is compressed (tension -L~ - "
                             "L~'' < 0): no retrieval to classify; start off it")
    hold = _checks.duration("hold (nondimensional duration)", 0.0 if hold is None else hold)
    max_steps = limits.check_cap("max_steps", max_steps)
    rtol = _checks.positive("rtol", rtol)
    atol = _checks.positive("atol", atol)
    method = _checks.choice("method", method, METHODS)
    samples_per_unit = _checks.positive("samples_per_unit", samples_per_unit)
    if not isinstance(law, str) and stop_ramp:
        raise ValueError("stop_ramp applies to the built-in laws; a law object defines its "
                         "own stop")
    the_law = make_law(law, c, ratio, stop_ramp)
    tau_r = float(the_law.duration)
    if tau_r > limits.MAX_TAU:
        raise ValueError(f"law.duration must be at most {limits.MAX_TAU:g}, got {tau_r:g}")
    # A 3-D run: the in-plane estimate with the out-of-plane rate's share of the spin, since
    # |e'| is what shortens the steps and |e'|^2 = phi'^2 + cos^2 phi theta'^2.
    phi0, phi_rate0 = (phi0, phi_rate0) if spatial else (0.0, 0.0)
    spin = math.copysign(math.hypot(omega0, phi_rate0), omega0 if omega0 else 1.0)
    limits.refuse(f"simulate ({'3-D, ' if spatial else ''}tau_r = {tau_r:.4g}, "
                  f"hold = {hold:.4g})", estimate_steps(c, ratio, spin, hold), max_steps)
    span = tau_r + hold
    samples_per_unit = min(samples_per_unit, limits.MAX_SERIES_SAMPLES / max(span, 1.0))
    return _Run(c, ratio, theta0, omega0, hold, the_law, tau_r, rtol, atol, method,
                samples_per_unit, max_steps, phi0, phi_rate0)


def _common_fields(run: _Run, scan: _slack.Scan, hold: float,
                   sign_changes: int) -> dict[str, Any]:
    """The result fields a planar and a 3-D run fill alike: the inputs, the exact tension
    scan, the impulses of the law's start and stop, the hold's sign-change test (``hold``:
    the hold simulated) and the integrator's settings."""
    j_start, j_stop = start_impulse(run.law), stop_impulse(run.law)
    # an impulse within round-off of 0 is none (a smooth user law's rate at its end is
    # ~1e-17, not a push): the tolerance is relative to the mean reel rate |1 - 1/R| / tau_r
    tol = _slack.IMPULSE_ROUNDOFF * abs(1.0 - 1.0 / run.ratio) / run.tau_r if run.tau_r > 0 else 0.0
    return dict(
        c=run.c, ratio=run.ratio, theta0=run.theta0, omega0=run.omega0, law=run.law.name,
        hold=hold, tau_reel=run.tau_r,
        state_sign_change=(None if hold == 0.0 else
                           ("oscillating" if sign_changes > 0 else "spinning")),
        sign_changes=sign_changes,
        tension_min=scan.minimum, tension_min_tau=scan.minimum_t,
        tension_max=scan.maximum, slack=_slack.slack_verdict(scan.slack, j_start, j_stop, tol),
        tension_slack=scan.slack, slack_intervals=scan.intervals,
        stop_ramp=float(getattr(run.law, "stop_ramp", 0.0)), start_impulse=j_start,
        stop_impulse=j_stop, stop_slack=j_stop < -tol, start_slack=j_start < -tol,
        rtol=run.rtol, atol=run.atol, method=run.method)


def _tumble(t: float, y: np.ndarray) -> float:
    """Event: cos theta = 0, |theta| passing pi/2."""
    return math.cos(y[0])


def _rate_zero(t: float, y: np.ndarray) -> float:
    """Event: theta' = 0 (a sign change of theta' during the hold)."""
    return float(y[1])


def _integrate(run: _Run, budget: limits.Budget) -> _Segments:
    """The reel-in under the law (events: tumbling), then the hold at 1/R (events: theta'
    = 0), each with dense output; the hold is skipped after a failed reel-in."""
    out = _Segments(runs=[], y_end=np.array([run.theta0, run.omega0]))
    tau_r, hold = run.tau_r, run.hold
    if tau_r > 0.0:
        reel = _Segment(run.law, 1.0 / run.ratio)
        sol = _segment_run(reel, 0.0, tau_r, [run.theta0, run.omega0], [_event(_tumble)],
                           run, budget)
        out.nfev += sol.nfev
        if sol.status != 0:
            out.status, out.message = -1, f"reel-in integration failed: {sol.message}"
        out.tumbled = len(sol.t_events[0]) > 0
        out.y_end = sol.y[:, -1]
        out.runs.append((reel, sol, 0.0, tau_r, 0))
    if hold > 0.0 and out.status == 0:
        held = _Segment(None, 1.0 / run.ratio)
        sol = _segment_run(held, tau_r, tau_r + hold, list(out.y_end), [_event(_rate_zero)],
                           run, budget)
        out.nfev += sol.nfev
        if sol.status != 0:
            out.status, out.message = -1, f"hold integration failed: {sol.message}"
        # A start of the hold exactly at theta' = 0 is a turning point, not a change of sign.
        out.sign_changes = int(np.sum(sol.t_events[0] > tau_r + 1e-12 * max(1.0, tau_r)))
        out.runs.append((held, sol, tau_r, tau_r + hold, 1))
        out.message += "; hold completed" if out.status == 0 else ""
    return out


def _sample(run: _Run, segments: _Segments) -> _Series:
    """The time series on an even grid of each segment, and the exact tension scan."""
    taus, ys, tags, lengths, tensions = [], [], [], [], []
    for segment, sol, t0, t1, tag in segments.runs:
        n = max(2, math.ceil((t1 - t0) * run.samples_per_unit) + 1)
        t = np.linspace(t0, t1, n)
        y = sol.sol(t)
        ell, acc = segment.arrays(t)
        taus.append(t)
        ys.append(y)
        tags.append(np.full(n, tag, dtype=np.int8))
        lengths.append(ell)
        tensions.append(tension(y[0], y[1], ell, acc))
    if not segments.runs:  # zero-duration manoeuvre, no hold: the initial state only
        taus = [np.array([0.0])]
        ys = [np.array([[run.theta0], [run.omega0]])]
        tags = [np.zeros(1, np.int8)]
        lengths = [np.ones(1)]
        tensions = [tension(run.theta0, run.omega0, 1.0, 0.0).reshape(1)]
    t_all = np.concatenate(tensions)
    if segments.runs:
        scan = _slack.merge([seg.tension_scan(sol) for seg, sol, *_ in segments.runs])
    else:
        t0 = float(t_all[0])
        scan = _slack.Scan(minimum=t0, minimum_t=0.0, maximum=t0, maximum_t=0.0,
                           intervals=[(0.0, 0.0)] if t0 <= 0.0 else [])
    return _Series(tau=np.concatenate(taus), y=np.concatenate(ys, axis=1),
                   length=np.concatenate(lengths), tension=t_all,
                   phase=np.concatenate(tags), scan=scan)
