"""Single-trajectory simulation: reel-in under a length law, then an optional hold.

The integrator is scipy's adaptive DOP853 (8th order, Dormand-Prince) with rtol = 1e-10 and
atol = 1e-12 by default. With these tolerances the pendulum energy of the hold phase is
conserved to ~1e-11 relative over hundreds of libration periods (tested), far below any
tolerance that matters to a verdict away from the separatrix E = 3/2.

Events are located by root finding on the dense output: passage of |theta| through pi/2
during the reel-in (``tumbled``: cos theta = 0) and, during the hold, sign changes of theta'
(the note's own oscillation test, section V). The tension's minimum, maximum and slack
intervals are exact, not sampled: :mod:`tetherdyn.core.slack` locates every turning point of the
tension on the dense output (roots of dT/dtau, :func:`tetherdyn.core.model.tension_rate`, when the
law has ``jerk``; a bounded minimisation otherwise) and every zero crossing.

``slack`` is the one slack verdict: the continuous tension <= 0 somewhere
(``tension_slack``, with ``slack_intervals``) or an impulse of the law that is a push
(``stop_slack``: every abrupt retrieval stop, from the stop instant on; ``start_slack``).
"""

from __future__ import annotations

from typing import Any

from tetherdyn._lazy import moved_names
from tetherdyn.core import checks as _checks
from tetherdyn.core import limits
from tetherdyn.core.laws import LengthLaw
from tetherdyn.core.model import SEPARATRIX_ENERGY, amplitude, energy

from .segments import (
    DEFAULT_ATOL,
    DEFAULT_RTOL,
    _checked_run,
    _common_fields,
    _integrate,
    _Run,
    _sample,
    _Segments,
    _Series,
)

# The result and its tables live in .trajectory_result; re-exported here, where they were.
from .trajectory_result import SimulationResult

__all__ = ["simulate"]

#: Names this module used to re-export, each with the module that defines it: they
#: still import from here, with a DeprecationWarning, until 0.2.
MOVED = {**dict.fromkeys(("METHODS", "estimate_steps"), "tetherdyn.dynamics.segments"),
         **dict.fromkeys(("PHASES", "RATE_UNITS", "SERIES", "SERIES_TIME", "SPATIAL_SERIES",
                          "SUMMARY_LONG_NAMES", "SUMMARY_UNITS"),
                         "tetherdyn.dynamics.trajectory_result")}
__getattr__ = moved_names(__name__, MOVED)

def simulate(  # noqa: PLR0913 (the public run: scipy solve_ivp's options and the model's)
    c: float,
    ratio: float,
    theta0: float,
    omega0: float = 0.0,
    *,
    phi0: float = 0.0,
    phi_rate0: float = 0.0,
    hold: float | None = None,
    law: str | LengthLaw = "exponential",
    rtol: float = DEFAULT_RTOL,
    atol: float = DEFAULT_ATOL,
    method: str = "DOP853",
    samples_per_unit: float = limits.SAMPLES_PER_UNIT,
    max_steps: float | None = limits.SIMULATE_MAX_STEPS,
    progress: Any = None,
    stop_ramp: float = 0.0,
) -> SimulationResult:
    """Reel in from (theta0, omega0) for tau_r = ln(R)/c~, then hold the length for ``hold``.

    Parameters
    ----------
    c
        Nondimensional reel rate c~ = c / Omega (> 0 retrieves, < 0 deploys).
    ratio
        R = L_i / L_f (> 1 retrieves). Its sign must match c~.
    theta0, omega0
        Initial angle from the local vertical (rad) and nondimensional rate d theta / d tau.
    phi0, phi_rate0
        Initial angle out of the orbital plane (rad, positive toward the orbit normal,
        |phi0| <= pi/2) and its nondimensional rate. Either nonzero runs the 3-D dumbbell
        (:func:`tetherdyn.dynamics.spatial.simulate_spatial`: ``energy`` is E3, ``state`` may be
        "undetermined"); both zero (the default) runs the planar model and returns a planar
        result (no out-of-plane fields: those it had up to 0.1.0, all 0, warn for one
        release).
    hold
        Nondimensional duration of the hold after the reel-in (>= 0). None: 0 for a planar
        run, :data:`tetherdyn.core.spatial.DEFAULT_HOLD_3D` for a 3-D one.
    law
        "exponential" (the note's), "uniform", or a :class:`~tetherdyn.core.laws.LengthLaw`.
    rtol, atol
        Integrator tolerances (defaults 1e-10, 1e-12).
    method
        A :func:`scipy.integrate.solve_ivp` method, DOP853 by default.
    samples_per_unit
        Density of the returned time series (points per unit tau, at least 2 per phase;
        lowered so that a long run returns at most
        :data:`~tetherdyn.core.limits.MAX_SERIES_SAMPLES` points). The tension's extremes
        and slack intervals do not depend on it: they are exact on the dense output.
    stop_ramp
        Duration D of the smooth stop of a built-in law (nondimensional, 0 <= D <= 2 tau_r;
        0: the abrupt stop of the note). The rate is brought to zero over D, centred on the
        abrupt stop, and the final length is still L_f (:mod:`tetherdyn.core.laws`).
    max_steps
        Cap on integrator steps (default :data:`~tetherdyn.core.limits.SIMULATE_MAX_STEPS`;
        None: no cap). The work is estimated before the run (:func:`estimate_steps`) and
        counted during it; either beyond the cap is a ValueError.
    progress
        Optional ``progress(done, total)`` called now and then with tau done and the span.

    Returns
    -------
    SimulationResult
        The verdict, the exact tension extremes, the impulses and the time series (for a
        3-D start, a :class:`~tetherdyn.dynamics.spatial.SpatialSimulationResult`).

    Raises
    ------
    ValueError
        Bad inputs (ranges in :mod:`tetherdyn.core.limits`), work beyond ``max_steps``, or a
        non-finite result.

    Examples
    --------
    Reel in from rest at 0.2 rad to a tenth of the length at c~ = 0.3, then hold:

    >>> import tetherdyn as td
    >>> r = td.simulate(0.3, 10.0, 0.2, hold=20.0)
    >>> r.state, round(r.amplitude, 4), round(r.tau_reel, 4)
    ('oscillating', 0.1482, 7.6753)
    >>> round(r.tension_min, 3), r.tension_slack, r.stop_slack, r.slack  # the stop pushes
    (0.255, False, True, True)
    >>> type(r).__name__, type(td.simulate(0.3, 10.0, 0.2, phi0=0.01)).__name__
    ('SimulationResult', 'SpatialSimulationResult')
    """
    from . import spatial

    if spatial.is_spatial(phi0, phi_rate0):
        return spatial.simulate_spatial(
            c, ratio, theta0, omega0, phi0, phi_rate0, hold=hold, law=law, rtol=rtol,
            atol=atol, method=method, samples_per_unit=samples_per_unit, stop_ramp=stop_ramp,
            max_steps=max_steps, progress=progress)
    run = _checked_run(c, ratio, theta0, omega0, hold, law, rtol, atol, method,
                       samples_per_unit, max_steps, stop_ramp)
    budget = limits.Budget("simulate", run.max_steps, run.method, run.tau_r + run.hold,
                           progress, hint=lambda y: f"|theta'| = {abs(float(y[1])):.3g}: it "
                                                   "spins up, which shortens every step")
    segments = _integrate(run, budget)
    series = _sample(run, segments)
    return _result(run, segments, series)


def _result(run: _Run, segments: _Segments, series: _Series) -> SimulationResult:
    """The verdict (the exact energy test at the end of the reel-in) and the result."""
    y_end, scan = segments.y_end, series.scan
    e_end = float(energy(y_end[0], y_end[1]))
    _checks.finite_results("simulate", {"theta_end": y_end[0], "omega_end": y_end[1],
                                        "energy": e_end, "theta": series.y,
                                        "tension": series.tension})
    oscillating = e_end < SEPARATRIX_ENERGY
    return SimulationResult(
        **_common_fields(run, scan, run.hold, segments.sign_changes),
        theta_end=float(y_end[0]), omega_end=float(y_end[1]), energy=e_end,
        state="oscillating" if oscillating else "spinning",
        direction=0 if oscillating else (1 if y_end[1] > 0 else -1),
        amplitude=float(amplitude(e_end)) if oscillating else None,
        tumbled=bool(segments.tumbled), nfev=int(segments.nfev), status=segments.status,
        message=segments.message, tau=series.tau, theta=series.y[0], omega=series.y[1],
        length=series.length, tension=series.tension, phase=series.phase,
    )
