"""Closed-loop mission design: a feedback law flown on a mission, checked in physical units.

The open-loop :func:`tetherdyn.mission.design.design` prescribes the length; here the
mission's length law is the *command* of a controller (:mod:`tetherdyn.core.control`),
which :func:`tetherdyn.maps.control.control_cells` flies from every start of the window
theta0 - err, theta0, theta0 + err (:data:`WINDOW_STARTS` starts evenly spread). The plan is
GO when every start passes every check:

- ``ends_librating`` and ``amplitude_within_limit``: the end energy (after the hold, for a
  tension law) gives an amplitude within ``amplitude_limit``;
- ``tension_above_limit``: the least tension >= ``tension_limit`` (and > 0: taut), and
  ``tension_below_max`` when ``tension_max`` is set;
- ``reel_speed_within_max`` / ``reel_accel_within_max`` when those are set;
- ``reel_stopped`` (a rate law reaches L_f) and ``length_reached``: the length at the end
  of the run within :data:`LENGTH_TOLERANCE` of L_f;
- ``stop_needs_no_push``: a rate law stopped abruptly needs a push (its rate jumps to
  zero: slack), so it needs a stop ramp. With the mission's ``stop_ramp = "auto"`` a rate
  law flies the first of :data:`AUTO_RAMPS` (in units of the open-loop reel-in time, at
  most 2 tau_r) whose plan is GO, else the longest; a tension law needs none (its length
  is a state, its tension bounded).

:func:`fastest_controlled` finds the shortest commanded reel-in at fixed gains (a scan of
c~ then bisection of the first GO-to-NO-GO edge, as the open-loop search), and
:func:`gains_scan` the gains with the largest amplitude margin on a grid.
"""

from __future__ import annotations

import math
from dataclasses import dataclass, field, replace
from typing import Any

import numpy as np

from tetherdyn.core import checks as _checks
from tetherdyn.core import control as _control
from tetherdyn.core import scaling
from tetherdyn.core.model import amplitude
from tetherdyn.maps.control import control_cells

from .spec import Mission, check_mission, nondimensional

__all__ = ["ControlledDesign", "design_controlled", "fastest_controlled", "gains_scan"]

#: Starts flown across the window theta0 +- angle error (odd: theta0 itself is one).
WINDOW_STARTS = 5
#: The length at the end of the run may differ from L_f by this fraction.
LENGTH_TOLERANCE = 0.01
#: c~ points of the fastest scan, its range (the equilibria exist up to 3/4), and the
#: bisection's relative tolerance on c~.
FASTEST_POINTS, FASTEST_C_MAX, FASTEST_RTOL = 24, 0.75, 1e-4
#: Stop ramps an "auto" rate-law plan tries, as fractions of the open-loop reel-in time.
AUTO_RAMPS = (0.02, 0.05, 0.1, 0.2, 0.5, 1.0, 2.0)
#: Grid of the gains scan (points per gain) and the ranges scanned.
SCAN_POINTS = 7
SCAN_RANGES = {"a": (3.5, 12.0), "b": (0.25, 4.0), "k": (0.0, 1.5)}


@dataclass
class ControlledDesign:
    """A controlled plan and its verdict (:func:`design_controlled`); SI units, rad."""

    mission: Mission
    control: str
    gains: dict[str, float]
    c_tilde: float
    theta0: float
    angle_error: float
    starts: list[float]
    stop_ramp: float
    t_reel: float
    amplitude_end: float
    tension_min: float
    tension_max: float
    reel_speed_max: float
    reel_accel_max: float
    length_end: float
    length_final: float
    tension_saturated: float
    checks: dict[str, bool] = field(default_factory=dict)
    reel_speed_range: tuple[float, float] = (math.nan, math.nan)
    reel_accel_range: tuple[float, float] = (math.nan, math.nan)

    @property
    def go(self) -> bool:
        """Every check passes."""
        return all(self.checks.values())

    @property
    def failed(self) -> list[str]:
        """The checks that fail."""
        return [k for k, ok in self.checks.items() if not ok]

    @property
    def amplitude_margin(self) -> float:
        """amplitude_limit - amplitude_end (rad; > 0 passes)."""
        return self.mission.amplitude_limit - self.amplitude_end

    def summary(self) -> dict[str, Any]:
        """The decision first, then the plan and its figures (JSON-ready)."""
        return {"go": self.go, "failed": self.failed, "control": self.control,
                "gains": self.gains, "t_reel": self.t_reel, "rate": self.c_tilde,
                "theta0": self.theta0, "angle_error": self.angle_error,
                "starts": self.starts, "stop_ramp": self.stop_ramp,
                "amplitude_end": self.amplitude_end,
                "amplitude_margin": self.amplitude_margin,
                "tension_min": self.tension_min, "tension_max": self.tension_max,
                "reel_speed_max": self.reel_speed_max, "reel_accel_max": self.reel_accel_max,
                "length_end": self.length_end, "length_final": self.length_final,
                "tension_saturated": self.tension_saturated,
                "reel_speed_range": list(self.reel_speed_range),
                "reel_accel_range": list(self.reel_accel_range), "checks": dict(self.checks)}

    def _decision(self) -> str:
        """GO, or NO-GO with the checks that fail."""
        return "GO" if self.go else f"NO-GO: fails {', '.join(self.failed)}"

    def _shown(self) -> list[tuple[str, str]]:
        """The plan's figures as (name, value with its unit), the law first."""
        from tetherdyn.files.reprs import number

        return [("control", self.control),
                ("gains", ", ".join(f"{k}={v:g}" for k, v in self.gains.items())),
                ("t_reel", number(self.t_reel, "s")),
                ("amplitude_end", f"{math.degrees(self.amplitude_end):.3g} deg"),
                ("amplitude_margin", f"{math.degrees(self.amplitude_margin):.3g} deg"),
                ("tension_min", number(self.tension_min, "N")),
                ("tension_max", number(self.tension_max, "N")),
                ("length_end", number(self.length_end, "m")),
                ("tension_saturated", number(self.tension_saturated, "s")),
                ("reel_speed_max", number(self.reel_speed_max, "m/s")),
                ("reel_accel_max", number(self.reel_accel_max, "m/s^2")),
                ("stop_ramp", number(self.stop_ramp, "s"))]

    def __repr__(self) -> str:
        """``ControlledDesign(GO, control=..., gains=(...), t_reel=... s, ...)``: the
        decision first, at most :data:`tetherdyn.files.reprs.MAX_REPR` characters.

        >>> from tetherdyn.mission.config import mission_from
        >>> from tetherdyn.mission.config import preset
        >>> tss = mission_from({**preset("tss-1r"), "amplitude_limit": "10 deg"})
        >>> repr(design_controlled(tss, "rate-damping", {"k": 0.6}))[:56]
        'ControlledDesign(GO, control=rate-damping, gains=(k=0.6)'
        """
        from tetherdyn.files.reprs import plain

        fields = [(k, f"({v})" if k == "gains" else v) for k, v in self._shown()]
        return plain("ControlledDesign", self._decision(), fields)

    def _repr_html_(self) -> str:
        """A notebook's view: the decision first (GO green, NO-GO red, with the checks that
        fail), then the law, its gains and the plan's figures with their units."""
        from tetherdyn.files.reprs import card

        name = f": {self.mission.name}" if self.mission.name else ""
        return card(f"Closed-loop design{name}", self._decision(), self.go, self._shown(),
                    f"The {self.control} law flown from {len(self.starts)} start(s), the "
                    "mission's law its command.")


#: Units of :meth:`ControlledDesign.summary` (pint strings).
UNITS = {"t_reel": "s", "stop_ramp": "s", "rate": "1", "theta0": "rad", "angle_error": "rad",
         "starts": "rad",
         "amplitude_end": "rad", "amplitude_margin": "rad", "tension_min": "N",
         "tension_max": "N", "reel_speed_max": "m/s", "reel_accel_max": "m/s^2",
         "length_end": "m", "length_final": "m", "tension_saturated": "s",
         "reel_speed_range": "m/s", "reel_accel_range": "m/s^2"}


def end_amplitude(e: np.ndarray) -> np.ndarray:
    """Libration amplitude of end energies (rad, :func:`tetherdyn.core.model.amplitude`),
    pi/2 at or past the separatrix: a spin exceeds any amplitude limit."""
    return np.nan_to_num(amplitude(e), nan=math.pi / 2)


def design_controlled(m: Mission, control: str, gains: dict[str, Any] | None = None, *,
                      angle_error: float = 0.0, theta0: float | None = None,
                      omega0: float | None = None) -> ControlledDesign:
    """Fly ``control`` on mission ``m`` (its law the command) over the start window.

    Parameters
    ----------
    m : Mission
        The mission (its duration or rate sets the commanded c~; its hold, one orbit by
        default, is the time a tension law flies on after the command ends).
    control : str
        A controller of :data:`tetherdyn.core.control.CONTROLLERS`.
    gains : dict, optional
        Its gains (defaults for the others).
    angle_error : float
        The start window's half-width (rad).
    theta0 : float, optional
        The nominal start (rad); default the mission's, else the commanded reel-in's
        lower equilibrium.
    omega0 : float, optional
        The start rate (per unit tau); default the mission's (rad/s, divided by Omega).

    Returns
    -------
    ControlledDesign

    Examples
    --------
    >>> from tetherdyn.mission.config import mission_from
    >>> from tetherdyn.mission.control_design import design_controlled
    >>> from tetherdyn.mission.config import preset
    >>> tss = mission_from({**preset("tss-1r"), "amplitude_limit": "10 deg"})
    >>> d = design_controlled(tss, "rate-damping", {"k": 0.6}, angle_error=0.0175)
    >>> d.go, round(d.t_reel), d.failed
    (True, 10957, [])
    """
    m = check_mission(m)
    ctl = _control.get_controller(control)
    fixed = ctl.check(gains)
    err = _checks.nonnegative("angle error", angle_error)
    omega, _, c, ratio = nondimensional(m)
    if theta0 is None:
        theta0 = m.theta0 if m.theta0 is not None else 0.5 * math.asin(min(1.0, 4 * c / 3))
    omega0 = m.omega0 / omega if omega0 is None else _checks.finite("omega0", omega0)
    theta0 = _checks.finite("theta0", theta0)
    starts = np.linspace(theta0 - err, theta0 + err, WINDOW_STARTS) if err > 0 else \
        np.array([theta0])
    hold = 2.0 * math.pi if m.hold is None else m.hold * omega
    plan = _Plan(m, ctl, fixed, c, ratio, theta0, err, starts, omega0, hold)
    if not isinstance(m.stop_ramp, str):
        return _fly(plan, m.stop_ramp * omega)
    if ctl.kind == _control.TENSION:
        return _fly(plan, 0.0)
    tau_r = math.log(ratio) / c
    for frac in AUTO_RAMPS:
        d = _fly(plan, min(frac, 2.0) * tau_r)
        if d.go:
            break
    return d


@dataclass(frozen=True)
class _Plan:
    """What :func:`design_controlled` checked, flown at each stop ramp it tries: the
    mission, the controller and its gains, the commanded c~ and R, the nominal start
    theta0 (rad), the angle error (rad), the starts of the window (rad), theta0' (per unit
    tau) and the hold (tau)."""

    m: Mission
    ctl: Any
    fixed: dict[str, float]
    c: float
    ratio: float
    theta0: float
    err: float
    starts: np.ndarray
    omega0: float
    hold: float


def _fly(plan: _Plan, ramp: float) -> ControlledDesign:
    """The plan with stop ramp ``ramp`` (tau), flown from its starts, and its checks."""
    m, ctl, fixed, c, ratio = plan.m, plan.ctl, plan.fixed, plan.c, plan.ratio
    theta0, err, starts, omega0, hold = (plan.theta0, plan.err, plan.starts, plan.omega0,
                                         plan.hold)
    omega = scaling.orbital_rate_at_altitude(m.altitude)
    control = ctl.name
    r = control_cells(starts, c, ratio, control, fixed, omega0=omega0, law=m.law,
                      stop_ramp=ramp, hold=hold)
    m_bar = scaling.reduced_mass(m.mass_a, m.mass_b)
    t_scale = scaling.tension_scale(m_bar, omega, m.length_initial)
    speed_scale = m.length_initial * omega
    amp = end_amplitude(r["energy_end"])
    t_min, t_max = float(np.min(r["tension_min"])) * t_scale, \
        float(np.max(r["tension_max"])) * t_scale
    speed = float(np.max(np.maximum(np.abs(r["speed_min"]), np.abs(r["speed_max"]))))
    accel = float(np.max(np.maximum(np.abs(r["accel_min"]), np.abs(r["accel_max"]))))
    length_final = r["length_final"] * m.length_initial
    checks = {
        "ends_librating": bool(np.all(r["state"] == 0)),
        "amplitude_within_limit": bool(np.all(amp <= m.amplitude_limit)),
        "tension_above_limit": t_min >= m.tension_limit and t_min > 0.0,
        "reel_stopped": bool(np.all(r["finished"] == 1)),
        "length_reached": bool(np.all(np.abs(length_final - m.length_final)
                                      <= LENGTH_TOLERANCE * m.length_final)),
        "stop_needs_no_push": ctl.kind == _control.TENSION or ramp > 0.0,
    }
    if m.tension_max is not None:
        checks["tension_below_max"] = t_max <= m.tension_max
    if m.reel_speed_max is not None:
        checks["reel_speed_within_max"] = speed * speed_scale <= m.reel_speed_max
    if m.reel_accel_max is not None:
        checks["reel_accel_within_max"] = accel * speed_scale * omega <= m.reel_accel_max
    return ControlledDesign(
        mission=m, control=control, gains=fixed, c_tilde=c, theta0=theta0, angle_error=err,
        starts=starts.tolist(), stop_ramp=ramp / omega,
        t_reel=float(np.max(r["tau_reel"])) / omega,
        amplitude_end=float(np.max(amp)), tension_min=t_min, tension_max=t_max,
        reel_speed_max=speed * speed_scale, reel_accel_max=accel * speed_scale * omega,
        length_end=float(np.max(r["length_end"])) * m.length_initial,
        length_final=float(np.max(length_final)),
        tension_saturated=float(np.max(r["tension_saturated"])) / omega, checks=checks,
        reel_speed_range=(float(np.min(r["speed_min"])) * speed_scale,
                          float(np.max(r["speed_max"])) * speed_scale),
        reel_accel_range=(float(np.min(r["accel_min"])) * speed_scale * omega,
                          float(np.max(r["accel_max"])) * speed_scale * omega))


def _at(m: Mission, c: float) -> Mission:
    """The mission reeled in at commanded c~ (its duration set from c~)."""
    omega = scaling.orbital_rate_at_altitude(m.altitude)
    return replace(m, duration=math.log(m.length_initial / m.length_final) / (c * omega),
                   rate=None)


def fastest_controlled(m: Mission, control: str, gains: dict[str, Any] | None = None, *,
                       angle_error: float = 0.0) -> ControlledDesign | None:
    """The shortest commanded reel-in at fixed gains that is GO (None if none on the scan).

    The commanded c~ is scanned on :data:`FASTEST_POINTS` points up to
    :data:`FASTEST_C_MAX`; from the fastest GO point the edge to the next NO-GO point is
    bisected to :data:`FASTEST_RTOL` in c~, and the design there is returned.
    """
    m = check_mission(m)
    cs = np.geomspace(1e-3, FASTEST_C_MAX, FASTEST_POINTS)
    go = [design_controlled(_at(m, c), control, gains, angle_error=angle_error).go for c in cs]
    if not any(go):
        return None
    i = max(j for j, ok in enumerate(go) if ok)
    lo = cs[i]
    hi = cs[i + 1] if i + 1 < cs.size else None
    if hi is not None:
        while hi - lo > FASTEST_RTOL * lo:
            mid = 0.5 * (lo + hi)
            if design_controlled(_at(m, mid), control, gains, angle_error=angle_error).go:
                lo = mid
            else:
                hi = mid
    return design_controlled(_at(m, lo), control, gains, angle_error=angle_error)


def gains_scan(m: Mission, control: str, gains: dict[str, Any] | None = None, *,
               angle_error: float = 0.0) -> tuple[dict[str, float], list[dict[str, Any]]]:
    """The gains with the largest amplitude margin among the GO plans of a grid.

    The law's main gains (a and b for a tension law, k for rate damping) are scanned on
    :data:`SCAN_POINTS` points over :data:`SCAN_RANGES`, the others fixed as given.

    Returns
    -------
    (dict, list of dict)
        The best gains (ValueError if no plan of the grid is GO) and every row of the scan
        (its gains, ``go``, ``amplitude_margin`` in rad and ``tension_min`` in N).
    """
    ctl = _control.get_controller(control)
    base = ctl.check(gains)
    names = ["k"] if ctl.kind == _control.RATE else ["a", "b"]
    grids = [np.linspace(*SCAN_RANGES[n], SCAN_POINTS) for n in names]
    rows = []
    for values in np.array(np.meshgrid(*grids, indexing="ij")).reshape(len(names), -1).T:
        g = {**base, **dict(zip(names, map(float, values), strict=True))}
        d = design_controlled(m, control, g, angle_error=angle_error)
        rows.append({"gains": g, "go": d.go, "amplitude_margin": d.amplitude_margin,
                     "tension_min": d.tension_min})
    good = [row for row in rows if row["go"]]
    if not good:
        raise ValueError(f"no gains of the scan make the {control} plan GO; the scan: "
                         + ", ".join(f"{n} in {SCAN_RANGES[n]}" for n in names))
    best = max(good, key=lambda row: row["amplitude_margin"])
    return best["gains"], rows
