"""Mission design in physical units: from orbit, masses, lengths and duration to a decision.

The nominal design of one mission (:func:`design`, :class:`Design`): the orbit, the
equilibria, the recommended start, the reel-in simulated, its checks, the start window and
the shortest safe stop (both searched in :mod:`.start_stop`). The mission itself and its
checks live in :mod:`.spec`, the fastest safe reel-in in :mod:`.search` (the feasibility of
one rate in :mod:`.feasibility`, results in :mod:`.bands`); all are importable from here.

A :class:`Mission` takes SI numbers, strings with units or pint quantities; results are SI
floats (m, s, kg, N, rad, rad/s) with ``to_quantities()`` for pint quantities. The dynamics
are the nondimensional ones of :mod:`tetherdyn.core.model`, mapped with
:mod:`tetherdyn.core.scaling`.

The recommended start is the lower equilibrium with zero rate (model notes section 5): the
system stays there for the whole reel-in, then librates with amplitude x1* = asin(4c~/3)/2.
A state with theta' = 0 and theta = x1* is the forward turning point of a libration of that
amplitude, which is where the reel-in should begin. Errors in the start grow by about
R = L_i/L_f over the reel-in, whatever c~ (notes section 5).
"""

from __future__ import annotations

import math
from dataclasses import asdict, dataclass, field
from typing import Any, ClassVar

import numpy as np

from tetherdyn.core import checks as _checks
from tetherdyn.core import limits, scaling
from tetherdyn.core.equilibria import equilibria
from tetherdyn.dynamics.trajectory import SimulationResult, estimate_steps, simulate

from .bands import EDGE_TOL, Band, Fastest, hold_tension_factor
from .feasibility import _Search
from .search import fastest, scan_grid
from .spec import (
    MISSION_DIMENSIONS,
    SI_UNITS,
    Mission,
    acceptable,
    check_mission,
    energy_limit,
    nondimensional,
)
from .start_stop import RAMP_FRACTIONS, RAMP_REL_TOL, shortest_stop_ramp, start_window

#: What this module offers: the nominal design, and (re-exported, so that
#: ``tetherdyn.mission.design`` stays the one place to import from) the mission, the start
#: window and stop-ramp searches and the fastest search.
__all__ = [
    "EDGE_TOL", "MAX_SAMPLES_PER_UNIT", "MISSION_DIMENSIONS", "RAMP_FRACTIONS", "RAMP_REL_TOL",
    "RAMP_SAMPLES", "SI_UNITS", "Band", "Design", "Fastest", "Mission", "_Search",
    "acceptable", "check_mission", "design", "energy_limit", "fastest", "hold_tension_factor",
    "nondimensional", "scan_grid", "shortest_stop_ramp", "start_window",
]


@dataclass
class Design:
    """Everything the designer needs to decide, for one mission; SI units, angles rad.

    ``rate`` is the dimensional reel rate c (1/s), ``c_tilde`` the nondimensional
    c~ = c / Omega of the rest of the package. :meth:`summary` is the JSON object (the old
    key ``c`` kept beside ``rate``), :meth:`to_quantities` the same with pint quantities,
    and :attr:`UNITS` the unit of each of its numeric keys.

    Attributes
    ----------
    mission : Mission
        The checked mission.
    orbit_rate : float
        Orbital rate Omega, rad/s (the JSON key ``omega``; :attr:`omega` is its old name).
    period : float
        Orbital period 2 pi / Omega, s.
    reduced_mass : float
        m_a m_b / (m_a + m_b), kg.
    rate : float
        Reel rate c = ln R / t_r, 1/s.
    c_tilde : float
        Nondimensional reel rate c~ = c / Omega.
    tau_reel, t_reel : float
        Reel-in duration, nondimensional (tau_r = ln R / c~) and in s.
    ratio : float
        R = L_i / L_f.
    equilibria_exist : bool
        Whether the reel-in has equilibria (c~ <= 3/4).
    theta_lower, theta_upper : float or None
        The lower and upper equilibrium angles, rad.
    theta0 : float
        The start angle flown, rad.
    omega0 : float
        The start rate flown, rad/s.
    recommended : str
        The recommended start, in words.
    state : str
        ``"oscillating"`` or ``"spinning"`` after the reel-in.
    amplitude : float or None
        Final libration amplitude, rad (None when spinning).
    tension_min, tension_max : float
        Exact extremes of the tension over the reel-in and hold, N.
    slack : bool
        Whether the tension reached zero.
    slack_intervals : list of (float, float)
        Slack intervals, s from the start.
    growth_predicted, growth_measured : float
        Error growth factor over the reel-in: predicted (R) and measured.
    theta0_window : (float, float) or None
        Start angles that end within the amplitude limit, rad.
    stop_ramp : float
        Duration of the smooth stop flown, s.
    stop_impulse : float
        Impulse the rigid tether must give as the reel stops, N s (< 0: a push).
    stop_slack : bool
        True if the stop needs a push: the tether goes slack right after it.
    recommended_stop_ramp : float or None
        Shortest smooth stop (s) that keeps the tension above the limit through the stop;
        None if no ramp up to 2 t_r does (see ``warnings``).
    checks : dict of str to bool
        The pass/fail checks; :attr:`go` is their conjunction.
    simulation : SimulationResult
        The reel-in (and hold) in nondimensional form.
    window_theta, window_energy : ndarray
        theta0 (rad) and end energy of the 1-D map slice behind ``theta0_window``.
    warnings : list of str
        What the designer should know besides the checks.

    Examples
    --------
    >>> m = Mission(altitude="300 km", mass_a="100 t", mass_b="500 kg",
    ...             length_initial="20 km", length_final="2 km", duration="3 h", hold=0)
    >>> d = design(m)
    >>> round(d.t_reel), round(d.c_tilde, 5), d.state, d.go
    (10800, 0.18429, 'oscillating', False)
    >>> [k for k, ok in d.checks.items() if not ok]  # the abrupt stop needs a push
    ['no_stop_slack']
    """

    mission: Mission
    orbit_rate: float
    period: float
    reduced_mass: float
    rate: float
    c_tilde: float
    tau_reel: float
    t_reel: float
    ratio: float
    equilibria_exist: bool
    theta_lower: float | None
    theta_upper: float | None
    theta0: float
    omega0: float
    recommended: str
    state: str
    amplitude: float | None
    tension_min: float
    tension_max: float
    slack: bool
    slack_intervals: list[tuple[float, float]]
    growth_predicted: float
    growth_measured: float
    theta0_window: tuple[float, float] | None
    stop_ramp: float
    stop_impulse: float
    stop_slack: bool
    recommended_stop_ramp: float | None
    checks: dict[str, bool]
    simulation: SimulationResult = field(repr=False)
    window_theta: np.ndarray = field(repr=False)
    window_energy: np.ndarray = field(repr=False)
    warnings: list[str] = field(default_factory=list)

    #: Unit of each numeric key of :meth:`summary` (dotted keys, pint unit strings).
    UNITS: ClassVar[dict[str, str]] = {
        "omega": "rad/s", "period": "s", "reduced_mass": "kg", "rate": "1/s", "c": "1/s",
        "c_tilde": "1", "tau_reel": "1", "t_reel": "s", "ratio": "1", "theta_lower": "rad",
        "theta_upper": "rad", "theta0": "rad", "omega0": "rad/s", "amplitude": "rad",
        "tension_min": "N", "tension_max": "N", "slack_intervals": "s",
        "growth_predicted": "1", "growth_measured": "1", "theta0_window": "rad",
        "stop_ramp": "s", "stop_impulse": "N*s", "recommended_stop_ramp": "s",
        "tension_scale": "N", **{f"mission.{k}": u for k, u in Mission.UNITS.items()},
    }

    @property
    def omega(self) -> float:
        """Deprecated: the old name of :attr:`orbit_rate` (Omega, rad/s), kept for callers.

        ``omega`` elsewhere is d theta / d tau; the summary's key stays ``omega``.
        """
        return self.orbit_rate

    @property
    def c(self) -> float:
        """The old name of :attr:`rate` (dimensional c, 1/s; c~ is :attr:`c_tilde`)."""
        return self.rate

    @property
    def go(self) -> bool:
        """True if every check passes."""
        return all(self.checks.values())

    def plot(self, fig: Any = None) -> Any:
        """Angle and tension (N) against time (min), the stop of the reel zoomed; returns
        the matplotlib Figure (:func:`tetherdyn.plots.design.plot_history`)."""
        # The pandas pattern: plotting is a backend module loaded at call time, so this
        # layer (mission, below plots in the import-linter layers) never imports it.
        import importlib

        return importlib.import_module("tetherdyn.plots.design").plot_history(self, fig=fig)

    def summary(self) -> dict[str, Any]:
        """The JSON object of the design: SI numbers, angles rad (see :attr:`UNITS`).

        Returns
        -------
        dict
            Every attribute but the arrays, the mission as a dict, ``go``, the tension
            scale m_bar Omega^2 L_i (N) and ``c`` (= ``rate``, the old key).
        """
        out = {_SUMMARY_KEYS.get(k, k): v for k, v in asdict(self).items()
               if k not in ("mission", "simulation", "window_theta", "window_energy")}
        out["c"] = self.rate
        out["mission"] = {k: v for k, v in asdict(self.mission).items()}
        out["go"] = self.go
        out["tension_scale"] = scaling.tension_scale(self.reduced_mass, self.orbit_rate,
                                                     self.mission.length_initial)
        return out

    def to_quantities(self) -> dict[str, Any]:
        """:meth:`summary` with every number a pint quantity of its unit.

        Examples
        --------
        >>> m = Mission(altitude="300 km", mass_a="100 t", mass_b="500 kg",
        ...             length_initial="20 km", length_final="2 km", duration="3 h", hold=0)
        >>> q = design(m).to_quantities()
        >>> round(q["period"].to("min"), 2), round(q["tension_min"], 3)
        (<Quantity(90.52, 'minute')>, <Quantity(3.889, 'newton')>)
        """
        from . import unit_tables

        return unit_tables.to_quantities(self.summary(), self.UNITS)


#: Samples across the stop ramp in the design's time series (so its tension can be drawn),
#: within a bound on the density of the whole series.
RAMP_SAMPLES = 100
MAX_SAMPLES_PER_UNIT = 2000.0
#: Samples per unit tau of the time series when the stop is abrupt (simulate's default).
SAMPLES_PER_UNIT = limits.SAMPLES_PER_UNIT
#: L_i / r0 above which the dumbbell's short-tether assumption (L << r0) is doubtful and
#: the design warns to check it against the higher-fidelity models.
SHORT_TETHER_FRACTION = 0.005
#: Start-angle perturbation (rad) of the measured growth |d(end state)| / d theta0: small
#: enough to stay linear, large against the integrator's 1e-10 tolerances.
GROWTH_PERTURBATION = 1e-6
#: The JSON keys of :meth:`Design.summary` that differ from the attribute names.
_SUMMARY_KEYS = {"orbit_rate": "omega"}


def design(m: Mission, *, max_steps: float | None = limits.SIMULATE_MAX_STEPS) -> Design:
    """Analyse one retrieval manoeuvre.

    Parameters
    ----------
    m : Mission
        The mission (checked here by :func:`check_mission`).
    max_steps : float or None
        Cap on the integrator steps of each trajectory simulation (default
        :data:`~tetherdyn.core.limits.SIMULATE_MAX_STEPS`; None: no cap); the window's map
        slice is bounded by the same reel-in. Work beyond it is refused before it starts.

    Returns
    -------
    Design
        SI results (s, N, rad, rad/s), the checks and the warnings.

    Examples
    --------
    A 500 kg subsatellite on a 20 km tether below a 100 t station at 300 km, reeled in to
    2 km in 3 h, final libration within 10 deg:

    >>> import math
    >>> from tetherdyn.mission.design import Mission, design
    >>> m = Mission(altitude=300e3, mass_a=1e5, mass_b=500.0, length_initial=20e3,
    ...             length_final=2e3, duration=3 * 3600.0, amplitude_limit=math.radians(10))
    >>> d = design(m)
    >>> round(d.c_tilde, 4), round(math.degrees(d.theta0), 4), d.state
    (0.1843, 7.1123, 'oscillating')
    >>> d.checks["no_stop_slack"], round(d.recommended_stop_ramp)  # the abrupt stop pushes
    (False, 85)
    """
    m = check_mission(m)
    max_steps = limits.check_cap("max_steps", max_steps)
    orbit_rate, c, ct, ratio = nondimensional(m)
    _checks.reel_in(ct, ratio)
    period = scaling.orbital_period(orbit_rate)
    m_bar = scaling.reduced_mass(m.mass_a, m.mass_b)
    tau_r = math.log(ratio) / ct
    eqs = equilibria(ct)
    lower = next((e.theta for e in eqs if e.branch in ("lower", "merged")), None)
    upper = next((e.theta for e in eqs if e.branch in ("upper", "merged")), None)
    warnings: list[str] = []
    if not eqs:
        warnings.append(f"c~ = {ct:.4g} > 3/4: no equilibria, so no start keeps the system "
                        "still during the reel-in; slow the reel-in (longer t_r)")
    if m.length_initial / (scaling.R_EARTH + m.altitude) > SHORT_TETHER_FRACTION:
        warnings.append("the tether is not short against the orbit radius; check the "
                        "dumbbell's prediction with `tetherdyn validate`")
    if lower is not None:
        recommended = (
            f"start at the lower equilibrium theta0 = {math.degrees(lower):.4f} deg with zero "
            "rate: the forward turning point of a libration of that amplitude, so begin the "
            "reel-in as the tether reaches its forward-most swing")
    else:
        recommended = "no recommended start: the reel-in is too fast for any equilibrium"
    theta0 = m.theta0 if m.theta0 is not None else (lower if lower is not None else 0.0)
    w0 = m.omega0 / orbit_rate
    hold_s = period if m.hold is None else m.hold
    limits.refuse(f"design (t_r = {tau_r / orbit_rate:.4g} s, {tau_r / (2 * math.pi):.4g} orbits, "
                  f"and a hold of {hold_s:.4g} s)",
                  estimate_steps(ct, ratio, w0, hold_s * orbit_rate), max_steps)
    ramp = m.stop_ramp * orbit_rate
    sim = simulate(ct, ratio, theta0, w0, hold=hold_s * orbit_rate, law=m.law, stop_ramp=ramp,
                   samples_per_unit=(min(MAX_SAMPLES_PER_UNIT, RAMP_SAMPLES / ramp) if ramp
                                     else SAMPLES_PER_UNIT), max_steps=max_steps)
    scale = scaling.tension_scale(m_bar, orbit_rate, m.length_initial)
    limit = m.tension_limit / scale
    best_ramp = shortest_stop_ramp(ct, ratio, theta0, w0, m.law, limit)
    if best_ramp is None:
        warnings.append("no smooth stop up to twice the reel-in time keeps the tension above "
                        "the limit through the stop")
    delta = GROWTH_PERTURBATION
    pert = simulate(ct, ratio, theta0 + delta, w0, law=m.law, stop_ramp=ramp,
                    max_steps=max_steps)
    growth = math.hypot(pert.theta_end - sim.theta_end, pert.omega_end - sim.omega_end) / delta
    window, wth, we = start_window(ct, ratio, w0, theta0, m.amplitude_limit, m.law,
                                   stop_ramp=ramp)
    amp_ok = sim.amplitude is not None and sim.amplitude <= m.amplitude_limit
    checks = {
        "no_spin": sim.state == "oscillating",
        "no_slack": not sim.slack,
        "no_stop_slack": not sim.stop_slack,
        "amplitude_within_limit": bool(amp_ok),
        "tension_above_limit": sim.tension_min * scale >= m.tension_limit,
    }
    return Design(
        mission=m, orbit_rate=orbit_rate, period=period, reduced_mass=m_bar, rate=c, c_tilde=ct,
        tau_reel=tau_r, t_reel=tau_r / orbit_rate, ratio=ratio, equilibria_exist=bool(eqs),
        theta_lower=lower, theta_upper=upper, theta0=theta0, omega0=m.omega0,
        recommended=recommended, state=sim.state, amplitude=sim.amplitude,
        tension_min=sim.tension_min * scale, tension_max=sim.tension_max * scale,
        slack=sim.slack, slack_intervals=[(a / orbit_rate, b / orbit_rate) for a, b in
                                          sim.slack_intervals],
        growth_predicted=ratio, growth_measured=growth, theta0_window=window,
        stop_ramp=m.stop_ramp, stop_impulse=sim.stop_impulse * scale / orbit_rate,
        stop_slack=sim.stop_slack,
        recommended_stop_ramp=None if best_ramp is None else best_ramp / orbit_rate,
        checks=checks, warnings=warnings, simulation=sim, window_theta=wth,
        window_energy=we)
