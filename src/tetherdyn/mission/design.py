"""Mission design in physical units: from orbit, masses, lengths and duration to a decision.

The nominal design of one mission (:func:`design`, :class:`Design`): the orbit, the
equilibria, the recommended start, the reel-in simulated, its checks, the start window and
the shortest safe stop (both searched in :mod:`.start_stop`). The mission itself and its
checks live in :mod:`.spec`, the fastest safe reel-in in :mod:`.search` (with the feasibility of
one rate, results in :mod:`.bands`); all are importable from here.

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
import warnings
from dataclasses import asdict, dataclass, field
from typing import Any, ClassVar

import numpy as np

from tetherdyn._lazy import REMOVED_IN, moved_names
from tetherdyn.core import checks as _checks
from tetherdyn.core import limits, scaling
from tetherdyn.core.equilibria import equilibria
from tetherdyn.dynamics.segments import estimate_steps
from tetherdyn.dynamics.trajectory import simulate
from tetherdyn.dynamics.trajectory_result import SimulationResult

from .spec import AUTO, Mission, check_mission, nondimensional
from .start_stop import Plan, plan, reel_extremes

#: What this module defines: the nominal design (:func:`design`, :class:`Design`).
__all__ = ["DEPRECATED_KEYS_NOTE", "MAX_SAMPLES_PER_UNIT", "RAMP_SAMPLES", "Design", "design"]

#: Names this module used to re-export, each with the module that defines it: they still
#: import from here, with a DeprecationWarning, until 0.2 (:data:`REMOVED_IN`).
MOVED = {**dict.fromkeys(("MISSION_DIMENSIONS", "SI_UNITS", "acceptable", "energy_limit"),
                         "tetherdyn.mission.spec"),
         **dict.fromkeys(("RAMP_FRACTIONS", "RAMP_REL_TOL", "shortest_stop_ramp",
                          "start_window"), "tetherdyn.mission.start_stop"),
         **dict.fromkeys(("EDGE_TOL", "Band", "Fastest", "hold_tension_factor"),
                         "tetherdyn.mission.bands"),
         "scan_grid": "tetherdyn.mission.search"}
__getattr__ = moved_names(__name__, MOVED)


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
    stop_ramp_designed : bool
        True when the stop was designed (``stop_ramp="auto"``), False when given.
    angle_error : float or None
        The start error the design tolerates, rad (None: the nominal start alone).
    theta0_margins : (float, float) or None
        The start's distances to the low and high edges of its window, rad.
    window_tension_min : float
        Least tension over the reel-in, the stop and the hold from theta0 - angle_error,
        theta0 and theta0 + angle_error, N (-inf for an abrupt stop, which needs a push).
    reel_speed_max, reel_accel_max : float
        Largest reel speed abs(dL/dt) (m/s) and acceleration abs(d2L/dt2) (m/s^2), the start's
        step to full speed aside (:func:`~tetherdyn.mission.start_stop.reel_extremes`).

    Examples
    --------
    >>> m = Mission(altitude="300 km", mass_a="100 t", mass_b="500 kg",
    ...             length_initial="20 km", length_final="2 km", duration="3 h", hold=0)
    >>> d = design(m)
    >>> round(d.t_reel), round(d.c_tilde, 5), d.state, d.go, round(d.stop_ramp, 1)
    (10800, 0.18429, 'oscillating', True, 98.3)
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
    stop_ramp_designed: bool = False
    angle_error: float | None = None
    theta0_margins: tuple[float, float] | None = None
    window_tension_min: float = math.nan
    reel_speed_max: float = math.nan
    reel_accel_max: float = math.nan

    #: Unit of each numeric key of :meth:`summary` (dotted keys, pint unit strings).
    UNITS: ClassVar[dict[str, str]] = {
        "orbit_rate": "rad/s", "omega": "rad/s", "period": "s", "reduced_mass": "kg",
        "rate": "1/s", "c": "1/s",
        "c_tilde": "1", "tau_reel": "1", "t_reel": "s", "ratio": "1", "theta_lower": "rad",
        "theta_upper": "rad", "theta0": "rad", "omega0": "rad/s", "amplitude": "rad",
        "tension_min": "N", "tension_max": "N", "slack_intervals": "s",
        "growth_predicted": "1", "growth_measured": "1", "theta0_window": "rad",
        "stop_ramp": "s", "stop_impulse": "N*s", "recommended_stop_ramp": "s",
        "tension_scale": "N", "angle_error": "rad", "theta0_margins": "rad",
        "window_tension_min": "N", "reel_speed_max": "m/s", "reel_accel_max": "m/s**2",
        **{f"mission.{k}": u for k, u in Mission.UNITS.items()},
    }

    @property
    def omega(self) -> float:
        """Deprecated (removed in 0.2): the old name of :attr:`orbit_rate` (Omega, rad/s).

        ``omega`` elsewhere is d theta / d tau; the summary's key is ``orbit_rate`` (with
        ``omega`` kept one release, see :data:`DEPRECATED_KEYS`).
        """
        _deprecated("Design.omega", "Design.orbit_rate")
        return self.orbit_rate

    @property
    def c(self) -> float:
        """Deprecated (removed in 0.2): the old name of :attr:`rate` (dimensional c, 1/s;
        c~ is :attr:`c_tilde`)."""
        _deprecated("Design.c", "Design.rate")
        return self.rate

    @property
    def go(self) -> bool:
        """True if every check passes."""
        return all(self.checks.values())

    @property
    def flown_mission(self) -> Mission:
        """The mission as flown: its start and its stop ramp (s) those of this design (a
        designed stop resolved), for the dispersions and the higher-fidelity models."""
        from dataclasses import replace

        return replace(self.mission, theta0=self.theta0, stop_ramp=self.stop_ramp)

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
            scale m_bar Omega^2 L_i (N), and the deprecated keys of :data:`DEPRECATED_KEYS`
            (``c`` = ``rate``, ``omega`` = ``orbit_rate``), kept one release.
        """
        out = {k: v for k, v in asdict(self).items()
               if k not in ("mission", "simulation", "window_theta", "window_energy")}
        for old, new in DEPRECATED_KEYS.items():
            out[old] = out[new]
        out["mission"] = {k: v for k, v in asdict(self.mission).items()}
        out["go"] = self.go
        out["tension_scale"] = scaling.tension_scale(self.reduced_mass, self.orbit_rate,
                                                     self.mission.length_initial)
        return out

    def _shown(self) -> list[tuple[str, str]]:
        """The quantities a repr shows, (name, value with its unit), the decision's first."""
        from .units import format_quantity as q

        m = self.mission
        return [("law", m.law), ("t_r", q(self.t_reel, "s")), ("c~", q(self.c_tilde, "")),
                ("amplitude", "spins" if self.amplitude is None else q(self.amplitude, "rad")),
                ("amplitude_limit", q(m.amplitude_limit, "rad")),
                ("tension_min", q(self.tension_min, "N")), ("theta0", q(self.theta0, "rad")),
                ("stop_ramp", q(self.stop_ramp, "s")), ("R", q(self.ratio, "")),
                ("altitude", q(m.altitude / 1e3, "km"))]

    def _decision(self) -> str:
        failed = [k for k, ok in self.checks.items() if not ok]
        return "GO" if self.go else "NO-GO: fails " + ", ".join(failed)

    def __repr__(self) -> str:
        """At most 400 characters, the decision first.

        >>> m = Mission(altitude="300 km", mass_a="100 t", mass_b="500 kg",
        ...             length_initial="20 km", length_final="2 km", duration="3 h", hold=0)
        >>> text = repr(design(m))
        >>> text[:35], len(text) <= 400
        ('Design(GO, law=exponential, t_r=108', True)
        """
        from tetherdyn.files.reprs import plain

        return plain("Design", self._decision(), self._shown())

    def _repr_html_(self) -> str:
        """A notebook's view: the decision first (GO green, NO-GO red, with the checks that
        failed), the recommended start, then the quantities with their units."""
        from tetherdyn.files.reprs import card

        name = f": {self.mission.name}" if self.mission.name else ""
        return card(f"Retrieval design{name}", self._decision(), self.go, self._shown(),
                    self.recommended[:1].upper() + self.recommended[1:] + ".")

    def to_quantities(self) -> dict[str, Any]:
        """:meth:`summary` with every number a pint quantity of its unit; counts stay ints.

        Examples
        --------
        >>> m = Mission(altitude="300 km", mass_a="100 t", mass_b="500 kg",
        ...             length_initial="20 km", length_final="2 km", duration="3 h", hold=0)
        >>> q = design(m).to_quantities()
        >>> round(q["period"].to("min"), 2), round(q["tension_min"], 3)
        (<Quantity(90.52, 'minute')>, <Quantity(0.342, 'newton')>)
        """
        from tetherdyn.files.reprs import counts_kept

        from . import units

        summary = self.summary()
        return counts_kept(units.to_quantities(summary, self.UNITS), summary)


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
#: Keys of :meth:`Design.summary` kept one release under their old names (old -> new): in
#: ``design`` they meant other things than in ``simulate`` (where ``omega`` is d theta/d tau).
DEPRECATED_KEYS = {"c": "rate", "omega": "orbit_rate"}


def _deprecated(old: str, new: str) -> None:
    warnings.warn(f"{old} is deprecated and will be removed in tetherdyn {REMOVED_IN}; use "
                  f"{new}", DeprecationWarning, stacklevel=3)


#: The note the ``design --json`` warnings carry about them.
DEPRECATED_KEYS_NOTE = ("the keys 'c' and 'omega' are deprecated and will be removed in the "
                        "next release: read 'rate' (1/s) and 'orbit_rate' (rad/s)")


def design(m: Mission, *, angle_error: float | None = None,
           max_steps: float | None = limits.SIMULATE_MAX_STEPS) -> Design:
    """Analyse one retrieval manoeuvre: the plan to fly (start and stop), its checks and
    its margins.

    The start and the stop come from :func:`~tetherdyn.mission.start_stop.plan`, the same
    function the fastest search tests each reel rate with: the start is the robust start of
    the window of starts that end within the amplitude limit (near its centre, both margins
    to the edges at least 40 % of its width; unless ``m.theta0`` is given),
    and with ``m.stop_ramp == "auto"`` (the default) the stop ramp is the shortest that
    keeps the tension above the limit through the stop from every start within
    ``angle_error`` of it, plus 10 % (:data:`~tetherdyn.mission.spec.AUTO_RAMP_MARGIN`).

    Parameters
    ----------
    m : Mission
        The mission (checked here by :func:`check_mission`).
    angle_error : float or None
        The start-angle error to tolerate, rad: the checks then also ask that every start
        within it of the one flown ends within the amplitude limit
        (``window_covers_angle_error``) with the tether above the tension limit
        (``window_tension_above_limit``). None: the nominal start alone.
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
    2 km in 3 h, final libration within 10 deg; the stop is designed (``auto``):

    >>> import math
    >>> from tetherdyn.mission.design import Mission, design
    >>> m = Mission(altitude=300e3, mass_a=1e5, mass_b=500.0, length_initial=20e3,
    ...             length_final=2e3, duration=3 * 3600.0, amplitude_limit=math.radians(10))
    >>> d = design(m)
    >>> round(d.c_tilde, 4), round(math.degrees(d.theta0), 4), d.state, d.go
    (0.1843, 7.5706, 'oscillating', True)
    >>> round(d.stop_ramp, 1), round(d.recommended_stop_ramp, 1)  # designed, shortest safe
    (99.0, 90.0)

    The abrupt stop needs a push, so it is NO-GO:

    >>> from dataclasses import replace
    >>> [k for k, ok in design(replace(m, stop_ramp=0)).checks.items() if not ok]
    ['no_slack', 'no_stop_slack', 'tension_above_limit']
    """
    m = check_mission(m)
    max_steps = limits.check_cap("max_steps", max_steps)
    err = None if angle_error is None else _checks.nonnegative("angle error (rad)",
                                                               angle_error)
    orbit_rate, c, ct, ratio = nondimensional(m)
    _checks.reel_in(ct, ratio)
    period = scaling.orbital_period(orbit_rate)
    m_bar = scaling.reduced_mass(m.mass_a, m.mass_b)
    scale = scaling.tension_scale(m_bar, orbit_rate, m.length_initial)
    tau_r = math.log(ratio) / ct
    eqs = equilibria(ct)
    lower = next((e.theta for e in eqs if e.branch in ("lower", "merged")), None)
    upper = next((e.theta for e in eqs if e.branch in ("upper", "merged")), None)
    warnings: list[str] = []
    if not eqs:
        warnings.append(f"c~ = {ct:.6g} > 3/4: no equilibria, so no start keeps the system "
                        "still during the reel-in; slow the reel-in (longer t_r)")
    if m.length_initial / (scaling.R_EARTH + m.altitude) > SHORT_TETHER_FRACTION:
        warnings.append("the tether is not short against the orbit radius; check the "
                        "dumbbell's prediction with `tetherdyn validate`")
    w0 = m.omega0 / orbit_rate
    hold_s = period if m.hold is None else m.hold
    limits.refuse(f"design (t_r = {tau_r / orbit_rate:.4g} s, {tau_r / (2 * math.pi):.4g} orbits, "
                  f"and a hold of {hold_s:.4g} s)",
                  estimate_steps(ct, ratio, w0, hold_s * orbit_rate), max_steps)
    limit = m.tension_limit / scale
    auto = m.stop_ramp == AUTO
    p = plan(ct, ratio, w0, m.law, m.amplitude_limit, limit, angle_error=err or 0.0,
             theta0=m.theta0, stop_ramp=AUTO if auto else m.stop_ramp * orbit_rate,
             hold=hold_s > 0.0)
    theta0 = p.theta0 if p.theta0 is not None else (lower if lower is not None else 0.0)
    ramp = p.stop_ramp
    if ramp is None:  # auto and no safe ramp: fly the longest, which fails the checks
        ramp = 2.0 * tau_r
        warnings.append("no smooth stop up to twice the reel-in time keeps the tension above "
                        "the limit through the stop: the design flies the longest, 2 t_r")
    elif p.shortest_ramp is None:
        warnings.append("no smooth stop up to twice the reel-in time keeps the tension above "
                        "the limit through the stop")
    recommended = _recommended(p, lower, m.theta0, err)
    sim = simulate(ct, ratio, theta0, w0, hold=hold_s * orbit_rate, law=m.law, stop_ramp=ramp,
                   samples_per_unit=(min(MAX_SAMPLES_PER_UNIT, RAMP_SAMPLES / ramp) if ramp
                                     else SAMPLES_PER_UNIT), max_steps=max_steps)
    delta = GROWTH_PERTURBATION
    pert = simulate(ct, ratio, theta0 + delta, w0, law=m.law, stop_ramp=ramp,
                    max_steps=max_steps)
    growth = math.hypot(pert.theta_end - sim.theta_end, pert.omega_end - sim.omega_end) / delta
    speed, accel = (float(np.max(x)) for x in reel_extremes(m.law, [ct], [ratio], ramp))
    speed *= m.length_initial * orbit_rate
    accel *= m.length_initial * orbit_rate ** 2
    taut = sim.tension_min > 0.0 and not sim.stop_slack
    checks = _design_checks(m, sim, p, err, scale, speed, accel)
    margins = p.centre_margins
    return Design(
        mission=m, orbit_rate=orbit_rate, period=period, reduced_mass=m_bar, rate=c, c_tilde=ct,
        tau_reel=tau_r, t_reel=tau_r / orbit_rate, ratio=ratio, equilibria_exist=bool(eqs),
        theta_lower=lower, theta_upper=upper, theta0=theta0, omega0=m.omega0,
        recommended=recommended, state=sim.state, amplitude=sim.amplitude,
        tension_min=sim.tension_min * scale, tension_max=sim.tension_max * scale,
        slack=not taut, slack_intervals=[(a / orbit_rate, b / orbit_rate) for a, b in
                                         sim.slack_intervals],
        growth_predicted=ratio, growth_measured=growth, theta0_window=p.window,
        stop_ramp=ramp / orbit_rate, stop_impulse=sim.stop_impulse * scale / orbit_rate,
        stop_slack=sim.stop_slack,
        recommended_stop_ramp=None if p.shortest_ramp is None
        else p.shortest_ramp / orbit_rate,
        checks=checks, warnings=warnings, simulation=sim, window_theta=p.window_theta,
        window_energy=p.window_energy, stop_ramp_designed=auto, angle_error=err,
        theta0_margins=margins,
        window_tension_min=p.tension_min * scale if math.isfinite(p.tension_min)
        else p.tension_min,
        reel_speed_max=speed, reel_accel_max=accel)


def _design_checks(m: Mission, sim: Any, p: Plan, err: float | None, scale: float,
                   speed: float, accel: float) -> dict[str, bool]:
    """The checks of a design: of the run flown ``sim`` (tension in ``scale``), of its
    window ``p`` with an angle error, and of the reel limits given (``speed``, ``accel``:
    the plan's largest, SI)."""
    amp_ok = sim.amplitude is not None and sim.amplitude <= m.amplitude_limit
    taut = sim.tension_min > 0.0 and not sim.stop_slack
    checks = {
        "no_spin": sim.state == "oscillating",
        "no_slack": taut,
        "no_stop_slack": not sim.stop_slack,
        "amplitude_within_limit": bool(amp_ok),
        "tension_above_limit": taut and sim.tension_min * scale >= m.tension_limit,
    }
    if err is not None:
        checks["window_covers_angle_error"] = p.covers
        checks["window_tension_above_limit"] = bool(
            p.tension_min > 0.0 and p.tension_min * scale >= m.tension_limit)
    if m.tension_max is not None:
        checks["tension_max_within_limit"] = sim.tension_max * scale <= m.tension_max
    if m.reel_speed_max is not None:
        checks["reel_speed_within_limit"] = speed <= m.reel_speed_max
    if m.reel_accel_max is not None:
        checks["reel_accel_within_limit"] = accel <= m.reel_accel_max
    return checks


def _recommended(p: Plan, lower: float | None, given: float | None, err: float | None) -> str:
    """The recommended start, in words."""
    if given is not None:
        return f"the start theta0 = {math.degrees(given):.4f} deg is the mission's own"
    if lower is None:
        return "no recommended start: the reel-in is too fast for any equilibrium"
    if p.window is None or p.theta0 is None:
        return (f"no start ends within the amplitude limit near the lower equilibrium "
                f"theta0 = {math.degrees(lower):.4f} deg; slow the reel-in")
    lo, hi = (math.degrees(x) for x in p.window)
    a, b = (math.degrees(x) for x in p.centre_margins)
    text = (f"start at theta0 = {math.degrees(p.theta0):.4f} deg with zero rate, near the "
            f"centre of its window {lo:.4f} to {hi:.4f} deg (every start in it ends within "
            f"the amplitude limit): {a:.4f} deg from the low edge and {b:.4f} deg from the "
            f"high one (each 40 % of the width or more), the start whose worst final amplitude "
            f"over the start error is least")
    if err is not None and err > 0.0:
        text += (f", so a start error of {math.degrees(err):.4g} deg "
                 + ("is tolerated" if p.covers else "is NOT tolerated"))
    return text + (f"; the lower equilibrium, where the system would stay still through the "
                   f"reel-in, is {math.degrees(lower):.4f} deg")
