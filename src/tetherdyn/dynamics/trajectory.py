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
"""

from __future__ import annotations

import math
from dataclasses import dataclass, field
from typing import Any, ClassVar

import numpy as np

from tetherdyn.core import checks as _checks
from tetherdyn.core import limits
from tetherdyn.core.laws import LengthLaw, start_impulse, stop_impulse
from tetherdyn.core.model import SEPARATRIX_ENERGY, amplitude, energy

# The steps of simulate; METHODS and _Phase are used from here too (dynamics.spatial,
# dynamics.spatial_segment).
from ._simulate_steps import (  # noqa: F401
    METHODS,
    _checked_run,
    _integrate,
    _Phase,
    _Phases,
    _Run,
    _sample,
    _Series,
)

DEFAULT_RTOL = 1e-10
DEFAULT_ATOL = 1e-12


#: The unit of d theta / d tau and d phi / d tau: rad per unit tau (tau is a pure number).
RATE_UNITS = "rad"
#: Units of the fields of :meth:`SimulationResult.summary`, as pint unit strings. "1" is a
#: pure number: times are in tau = Omega t (2 pi is one orbit), the tension in
#: m_bar Omega^2 L_i and the impulses in m_bar Omega L_i. Rates d theta / d tau and
#: d phi / d tau are "rad" (radians per unit tau, tau being a pure number): the one unit
#: string :data:`RATE_UNITS` used for them in JSON, CSV and NetCDF alike.
#: Text fields (law, state, message, method) and flags (slack, tumbled, ...) have no unit
#: and are not listed.
SUMMARY_UNITS: dict[str, str] = {
    "c": "1", "c_tilde": "1", "ratio": "1", "theta0": "rad", "omega0": RATE_UNITS,
    "hold": "1", "tau_reel": "1", "theta_end": "rad", "omega_end": RATE_UNITS,
    "energy": "1", "margin": "1",
    "direction": "1", "amplitude": "rad", "tension_min": "1", "tension_min_tau": "1",
    "tension_max": "1", "slack_intervals": "1", "stop_ramp": "1", "start_impulse": "1",
    "stop_impulse": "1", "nfev": "1", "status": "1", "rtol": "1", "atol": "1",
    "sign_changes": "1",
    # the 3-D fields (tetherdyn.dynamics.spatial.SpatialResult.SPATIAL_KEYS)
    "phi0": "rad", "phi_rate0": RATE_UNITS, "phi_end": "rad", "phi_rate_end": RATE_UNITS,
    "phi_max": "rad", "out_of_plane_amplitude": "rad", "passages": "1",
}
#: The time series of a result written by ``simulate --out``, in file order: attribute ->
#: (units, long_name). ``phase`` is the flag of :data:`PHASES` (no unit).
SERIES: dict[str, tuple[str, str]] = {
    "theta": ("rad", "angle from the local vertical"),
    "omega": (RATE_UNITS, "d theta / d tau (per unit tau = Omega t)"),
    "length": ("1", "L / L_i"),
    "tension": ("1", "T / (m_bar Omega^2 L_i)"),
    "phase": ("", "phase of the manoeuvre"),
}
#: The series a 3-D run adds after :data:`SERIES` (a planar run's files stay as they were).
SPATIAL_SERIES: dict[str, tuple[str, str]] = {
    "phi": ("rad", "angle out of the orbital plane, toward the orbit normal"),
    "phi_rate": (RATE_UNITS, "d phi / d tau (per unit tau = Omega t)"),
}
#: The meaning of each scalar result of :meth:`SimulationResult.summary` (the ``long_name``
#: of its 0-d variable in ``simulate --out FILE.nc``); units in :data:`SUMMARY_UNITS`.
SUMMARY_LONG_NAMES: dict[str, str] = {
    "c": "nondimensional reel rate c~ = c / Omega", "c_tilde": "nondimensional reel rate c~",
    "ratio": "length ratio R = L_i / L_f", "theta0": "initial angle from the local vertical",
    "omega0": "initial d theta / d tau (per unit tau = Omega t)",
    "hold": "hold after the reel-in (tau)", "tau_reel": "duration of the reel-in (tau)",
    "theta_end": "theta at the end of the reel-in",
    "omega_end": "d theta / d tau at the end of the reel-in (per unit tau = Omega t)",
    "energy": "pendulum energy E at the end of the reel-in",
    "margin": "E - 3/2, distance from the separatrix", "direction":
    "0 oscillating, +1 spinning prograde, -1 spinning retrograde",
    "amplitude": "libration amplitude after the reel-in",
    "tension_min": "minimum tension T / (m_bar Omega^2 L_i)",
    "tension_min_tau": "tau of the minimum tension",
    "tension_max": "maximum tension T / (m_bar Omega^2 L_i)",
    "slack": "1 if the tension was <= 0 anywhere", "tumbled":
    "1 if |theta| passed pi/2 during the reel-in",
    "stop_ramp": "duration of the smooth stop (tau)",
    "start_impulse": "impulse of the tension at the start, in m_bar Omega L_i",
    "stop_impulse": "impulse of the tension at the stop, in m_bar Omega L_i",
    "stop_slack": "1 if the stop needs a push", "start_slack": "1 if the start needs a push",
    "nfev": "right-hand-side evaluations", "status": "integrator status (0: success)",
    "rtol": "integrator relative tolerance", "atol": "integrator absolute tolerance",
    "sign_changes": "sign changes of d theta / d tau during the hold",
    "slack_intervals": "closed tau intervals where the tension is <= 0 (start, end)",
    "phi0": "initial angle out of the orbital plane",
    "phi_rate0": "initial d phi / d tau (per unit tau = Omega t)",
    "phi_end": "phi at the end of the reel-in",
    "phi_rate_end": "d phi / d tau at the end of the reel-in (per unit tau = Omega t)",
    "phi_max": "maximum |phi| over the run",
    "out_of_plane_amplitude": "out-of-plane libration amplitude after the reel-in",
    "passages": "passages of theta through +-pi/2 during the hold",
}
#: The time coordinate of the series: (name, units, long_name).
SERIES_TIME = ("tau", "1", "Omega t, nondimensional time (2 pi is one orbit)")
#: The phase flag of the series: code -> name.
PHASES = {0: "reel_in", 1: "hold"}


@dataclass
class SimulationResult:
    """What one reel-in (and hold) did, with its time series and cost.

    All angles in rad, rates and times nondimensional (tau = Omega t), tension in units of
    m_bar Omega^2 L_i (:data:`SUMMARY_UNITS`; the series: :data:`SERIES`).

    Parameters
    ----------
    c, ratio, theta0, omega0, law, hold, tau_reel
        The run's inputs (see :func:`simulate`) and its reel-in duration tau_r.
    theta_end, omega_end, energy, state, direction, amplitude
        The state at the end of the reel-in and the verdict (documented below).
    state_sign_change, sign_changes
        The note's test during the hold.
    tension_min, tension_min_tau, tension_max, slack, slack_intervals
        The exact tension extremes and slack (m_bar Omega^2 L_i; tau).
    tumbled, stop_ramp, start_impulse, stop_impulse, stop_slack, start_slack
        Flags and impulses (m_bar Omega L_i).
    nfev, status, message, rtol, atol, method
        The integration's cost and settings.
    tau, theta, omega, length, tension, phase
        The sampled time series.

    Examples
    --------
    >>> import tetherdyn as td
    >>> r = td.simulate(0.3, 10.0, 0.2, hold=20.0)
    >>> r.success, round(r.margin, 4), sorted(r.summary())[:3]
    (True, -1.4673, ['amplitude', 'atol', 'c'])
    """

    UNITS: ClassVar[dict[str, str]] = SUMMARY_UNITS
    LONG_NAMES: ClassVar[dict[str, str]] = SUMMARY_LONG_NAMES
    SERIES_TIME: ClassVar[tuple[str, str, str]] = SERIES_TIME
    PHASES: ClassVar[dict[int, str]] = PHASES

    c: float
    ratio: float
    theta0: float
    omega0: float
    law: str
    hold: float
    tau_reel: float
    theta_end: float
    """theta at the end of the reel-in."""
    omega_end: float
    """theta' at the end of the reel-in."""
    energy: float
    """Pendulum energy E at the end of the reel-in."""
    state: str
    """"oscillating" (E < 3/2) or "spinning" (E >= 3/2): the exact energy test."""
    direction: int
    """0 oscillating, +1 spinning prograde (theta' > 0), -1 spinning retrograde."""
    amplitude: float | None
    """Libration amplitude asin(sqrt(2E/3)) after the reel-in, or None when spinning."""
    state_sign_change: str | None
    """The note's test: "oscillating" if theta' changes sign during the hold, else
    "spinning"; None when no hold was simulated. Needs a hold longer than half a libration
    period, which diverges at the separatrix."""
    sign_changes: int
    tension_min: float
    """The exact minimum of the tension over the run (not of the samples)."""
    tension_min_tau: float
    tension_max: float
    """The exact maximum of the tension over the run."""
    slack: bool
    """True if the tension was <= 0 anywhere (the rigid model does not hold there): exactly
    when ``tension_min <= 0``, and then ``slack_intervals`` is not empty."""
    slack_intervals: list[tuple[float, float]]
    """Closed tau intervals where the tension is <= 0; a tangency at 0 is a zero-length one."""
    tumbled: bool
    """True if |theta| passed pi/2 during the reel-in."""
    stop_ramp: float
    """Duration of the smooth stop (0: the reel stops abruptly), nondimensional."""
    start_impulse: float
    """Impulse of the tension as the reel starts, -L~'(0+), in m_bar Omega L_i (> 0: a pull)."""
    stop_impulse: float
    """Impulse of the tension as the reel stops, L~'(stop-), in m_bar Omega L_i: -c~/R for
    the abrupt exponential law, -(1 - 1/R)/tau_r for the abrupt uniform law, 0 with a
    smooth stop. Negative is a push, which a tether cannot give (model notes section 8)."""
    stop_slack: bool
    """True if the stop needs a push (``stop_impulse`` < 0): the end mass coasts inward and
    the tether goes slack right after the stop. Separate from ``slack``, the continuous
    tension criterion."""
    start_slack: bool
    """True if the start needs a push (``start_impulse`` < 0: an abrupt deployment)."""
    nfev: int
    status: int
    message: str
    rtol: float
    atol: float
    method: str
    tau: np.ndarray = field(repr=False)
    theta: np.ndarray = field(repr=False)
    omega: np.ndarray = field(repr=False)
    length: np.ndarray = field(repr=False)
    tension: np.ndarray = field(repr=False)
    phase: np.ndarray = field(repr=False)
    """0 during the reel-in, 1 during the hold."""

    @property
    def success(self) -> bool:
        """The run completed.

        Returns
        -------
        bool
            True if both phases integrated (``status == 0``).

        Examples
        --------
        >>> import tetherdyn as td
        >>> td.simulate(0.3, 10.0, 0.2).success
        True
        """
        return self.status == 0

    @property
    def margin(self) -> float:
        """E - 3/2 at the end of the reel-in: distance of the verdict from the separatrix.

        Returns
        -------
        float
            E - 3/2 (nondimensional; < 0 oscillating).

        Examples
        --------
        >>> import tetherdyn as td
        >>> td.simulate(0.3, 10.0, 0.2).margin < 0
        True
        """
        return self.energy - SEPARATRIX_ENERGY

    def series_fields(self) -> dict[str, tuple[str, str]]:
        """The time series this result has, in file order: name -> (units, long_name);
        :data:`SERIES`, and :data:`SPATIAL_SERIES` for a 3-D run."""
        fields = dict(SERIES)
        if getattr(self, "out_of_plane_method", "planar") != "planar" and \
                getattr(self, "phi", None) is not None:
            fields.update(SPATIAL_SERIES)
        return fields

    def plot(self, fig: Any = None) -> Any:
        """Phase plane, theta(tau) and tension of this run; returns the matplotlib Figure
        (:func:`tetherdyn.plots.plot_simulation`)."""
        # The pandas pattern: plotting is a backend module loaded at call time, so this
        # layer (dynamics, below plots in the import-linter layers) never imports it.
        import importlib

        return importlib.import_module("tetherdyn.plots").plot_simulation(self, fig=fig)

    def to_quantities(self) -> dict[str, Any]:
        """:meth:`summary` with every number of :attr:`UNITS` a pint quantity of its unit.

        Nondimensional results (c~, times in tau, tension in m_bar Omega^2 L_i) are pint
        dimensionless: their SI value needs the orbit rate, which a nondimensional run does
        not know. Rates per unit tau are in rad (tau is a pure number); text and flags stay
        as they are. The quantities share the package's one registry
        (:func:`tetherdyn.mission.units.registry`).

        Returns
        -------
        dict

        Examples
        --------
        >>> import tetherdyn as td
        >>> q = td.simulate(0.3, 10.0, 0.2).to_quantities()
        >>> q["theta_end"].units, q["tau_reel"].dimensionless, q["state"]
        (<Unit('radian')>, True, 'oscillating')
        """
        # Loaded at call time, like plot(): pint lives in the mission layer above this one.
        import importlib

        tables = importlib.import_module("tetherdyn.mission.unit_tables")
        return tables.to_quantities(self.summary(), self.UNITS)

    def summary(self) -> dict[str, Any]:
        """The scalar outcome as plain Python values (angles rad, JSON-ready).

        Returns
        -------
        dict
            The scalar fields, ``slack_intervals`` as lists, ``margin``, and with a hold the
            sign-change test's ``state_sign_change`` and ``sign_changes``: the JSON of
            ``tetherdyn simulate``.

        Examples
        --------
        >>> import tetherdyn as td
        >>> s = td.simulate(0.3, 10.0, 0.2, hold=5.0).summary()
        >>> s["state"], "state_sign_change" in s
        ('oscillating', True)
        """
        out: dict[str, Any] = {
            k: getattr(self, k)
            for k in (
                "c", "ratio", "theta0", "omega0", "law", "hold", "tau_reel", "theta_end",
                "omega_end", "energy", "state", "direction", "amplitude", "tension_min",
                "tension_min_tau", "tension_max", "slack", "tumbled", "stop_ramp",
                "start_impulse", "stop_impulse", "stop_slack", "start_slack", "nfev",
                "status", "message", "rtol", "atol", "method",
            )
        }
        out["slack_intervals"] = [list(iv) for iv in self.slack_intervals]
        out["margin"] = self.margin
        out["c_tilde"] = self.c  # the same c~, by the name the design output uses
        if self.state_sign_change is not None:
            out["state_sign_change"] = self.state_sign_change
            out["sign_changes"] = self.sign_changes
        return out


def estimate_steps(c: float, ratio: float, omega0: float, hold: float) -> float:
    """Estimated DOP853 steps of a reel-in of tau_r = ln(R)/c~ and a hold (before running).

    A librating trajectory takes about :data:`~tetherdyn.core.limits.STEPS_PER_TAU` steps per
    unit tau; a spinning one about :data:`~tetherdyn.core.limits.STEPS_PER_RADIAN` more per
    radian turned. A start faster than any libration (|1 + omega0| > sqrt 3, in inertial
    terms) keeps its angular momentum L~^2 (1 + theta'), so its rate grows like R(tau)^2:
    it turns about |1 + omega0| (R^2 - 1) / (2 c~) radians during the reel-in and
    |1 + omega0| R^2 per unit of hold. A trajectory that only starts spinning during the
    reel-in is not foreseen here: the run-time count in :func:`simulate` stops it at the
    same cap.

    Parameters
    ----------
    c : float
        Nondimensional reel rate c~.
    ratio : float
        R = L_i / L_f.
    omega0 : float
        Initial rate theta' (nondimensional).
    hold : float
        Duration of the hold in tau (nondimensional).

    Returns
    -------
    float
        The estimated number of integrator steps.

    Examples
    --------
    >>> from tetherdyn.dynamics.trajectory import estimate_steps
    >>> round(estimate_steps(0.3, 10.0, 0.0, 20.0))
    277
    """
    tau_r = math.log(ratio) / c if c != 0.0 else 0.0
    r2 = ratio * ratio
    spin = max(0.0, abs(1.0 + omega0) - math.sqrt(3.0))
    turned = spin * (((r2 - 1.0) / (2.0 * c) if c != 0.0 else 0.0) + r2 * hold)
    return limits.STEPS_PER_TAU * (tau_r + hold) + limits.STEPS_PER_RADIAN * turned


def simulate(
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
    samples_per_unit: float = 20.0,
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
        "undetermined"); both zero (the default) runs the planar model, whose numbers are
        unchanged, with the 3-D fields of the result filled with zeros.
    hold
        Nondimensional duration of the hold after the reel-in (>= 0). None: 0 for a planar
        run, :data:`tetherdyn.dynamics.spatial.DEFAULT_HOLD_3D` for a 3-D one.
    law
        "exponential" (the note's), "uniform", or a :class:`~tetherdyn.core.laws.LengthLaw`.
    rtol, atol
        Integrator tolerances (defaults 1e-10, 1e-12).
    method
        A :func:`scipy.integrate.solve_ivp` method, DOP853 by default.
    samples_per_unit
        Density of the returned time series (points per unit tau, at least 2 per phase;
        lowered so that a long run returns at most
        :data:`~tetherdyn.core.limits.MAX_SERIES_SAMPLES` points).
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
    >>> r.slack, round(r.tension_min, 3)
    (False, 0.255)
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
    phases = _integrate(run, budget)
    series = _sample(run, phases)
    return spatial.with_plane_keys(_result(run, phases, series))


def _result(run: _Run, phases: _Phases, series: _Series) -> SimulationResult:
    """The verdict (the exact energy test at the end of the reel-in) and the result."""
    y_end, scan = phases.y_end, series.scan
    e_end = float(energy(y_end[0], y_end[1]))
    _checks.finite_results("simulate", {"theta_end": y_end[0], "omega_end": y_end[1],
                                        "energy": e_end, "theta": series.y,
                                        "tension": series.tension})
    oscillating = e_end < SEPARATRIX_ENERGY
    j_start, j_stop = start_impulse(run.law), stop_impulse(run.law)
    return SimulationResult(
        c=run.c, ratio=run.ratio, theta0=run.theta0, omega0=run.omega0, law=run.law.name,
        hold=run.hold, tau_reel=run.tau_r, theta_end=float(y_end[0]),
        omega_end=float(y_end[1]), energy=e_end,
        state="oscillating" if oscillating else "spinning",
        direction=0 if oscillating else (1 if y_end[1] > 0 else -1),
        amplitude=float(amplitude(e_end)) if oscillating else None,
        state_sign_change=(None if run.hold == 0.0 else
                           ("oscillating" if phases.sign_changes > 0 else "spinning")),
        sign_changes=phases.sign_changes,
        tension_min=scan.minimum, tension_min_tau=scan.minimum_t,
        tension_max=scan.maximum, slack=scan.slack, slack_intervals=scan.intervals,
        tumbled=bool(phases.tumbled),
        stop_ramp=float(getattr(run.law, "stop_ramp", 0.0)), start_impulse=j_start,
        stop_impulse=j_stop, stop_slack=j_stop < 0.0, start_slack=j_start < 0.0,
        nfev=int(phases.nfev), status=phases.status,
        message=phases.message, rtol=run.rtol, atol=run.atol, method=run.method,
        tau=series.tau, theta=series.y[0], omega=series.y[1], length=series.length,
        tension=series.tension, phase=series.phase,
    )
