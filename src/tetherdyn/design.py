"""Mission design in physical units: from orbit, masses, lengths and duration to a decision.

Plain SI floats in and out (m, s, kg, N, rad, rad/s); units are parsed at the CLI edge
(:mod:`tetherdyn.units`). The dynamics are the nondimensional ones of :mod:`tetherdyn.model`,
mapped with :mod:`tetherdyn.scaling`.

The recommended start is the lower equilibrium with zero rate (model notes section 5): the
system stays there for the whole reel-in, then librates with amplitude x1* = asin(4c~/3)/2.
A state with theta' = 0 and theta = x1* is the forward turning point of a libration of that
amplitude, which is where the reel-in should begin. Errors in the start grow by about
R = L_i/L_f over the reel-in, whatever c~ (notes section 5).
"""

from __future__ import annotations

import math
from dataclasses import asdict, dataclass, field, replace
from typing import Any

import numpy as np

from . import _checks, limits, scaling
from .equilibria import EXISTENCE_LIMIT, equilibria
from .laws import LAW_NAMES
from .limits import MAX_ALTITUDE, MAX_MASS, MIN_ALTITUDE, MIN_LENGTH, MIN_MASS
from .model import SEPARATRIX_ENERGY, amplitude
from .simulation import SimulationResult, estimate_steps, simulate


@dataclass(frozen=True)
class Mission:
    """A retrieval manoeuvre in SI units. Give exactly one of ``duration`` and ``rate``."""

    altitude: float
    """Circular-orbit altitude above the equatorial radius, m."""
    mass_a: float
    mass_b: float
    length_initial: float
    length_final: float
    duration: float | None = None
    """Reel-in time t_r, s."""
    rate: float | None = None
    """Exponential-law rate c, 1/s."""
    theta0: float | None = None
    """Initial angle, rad; None for the recommended start (the lower equilibrium)."""
    omega0: float = 0.0
    """Initial angular rate d theta / dt, rad/s."""
    hold: float | None = None
    """Simulated hold after the reel-in, s (default: one orbital period)."""
    amplitude_limit: float = math.pi / 2
    """Largest acceptable final libration amplitude, rad."""
    tension_limit: float = 0.0
    """Smallest acceptable tension, N (0: the tether must stay taut)."""
    law: str = "exponential"
    name: str = ""


def validate(m: Mission) -> Mission:
    """Check a mission once; return it with the defaults resolved."""
    alt = _checks.finite("altitude (m)", m.altitude)
    if alt < MIN_ALTITUDE:
        raise ValueError(f"altitude must be >= 100 km for an orbit, got {alt / 1e3:g} km")
    if alt > MAX_ALTITUDE:
        raise ValueError(f"altitude must be at most {MAX_ALTITUDE / 1e3:g} km (the Moon's "
                         f"distance; the model has Earth's gravity only), got {alt:g} m")
    _checks.bounded("mass_a (kg)", m.mass_a, MIN_MASS, MAX_MASS, "kg")
    _checks.bounded("mass_b (kg)", m.mass_b, MIN_MASS, MAX_MASS, "kg")
    li = _checks.positive("initial length (m)", m.length_initial)
    lf = _checks.positive("final length (m)", m.length_final)
    if lf < MIN_LENGTH:
        raise ValueError(f"final length must be at least {MIN_LENGTH:g} m (shorter is not a "
                         f"tether), got {lf:g} m")
    if lf >= li:
        raise ValueError(
            f"final length ({lf:g} m) must be shorter than the initial length ({li:g} m) "
            "for a retrieval")
    if (m.duration is None) == (m.rate is None):
        raise ValueError("give exactly one of the reel-in duration and the rate c "
                         f"(got duration={m.duration!r}, rate={m.rate!r})")
    if m.duration is not None:
        _checks.positive("duration (s)", m.duration)
    if m.rate is not None:
        _checks.positive("rate c (1/s)", m.rate)
    r0 = scaling.R_EARTH + alt
    below = li * m.mass_a / (m.mass_a + m.mass_b)
    if alt - below < 0.0:
        raise ValueError(
            f"the lower end mass would hang {below / 1e3:g} km below the centre of mass, "
            f"under the ground at {alt / 1e3:g} km altitude: shorten the tether")
    if li >= 0.5 * r0:
        raise ValueError(f"a {li / 1e3:g} km tether is not small against the orbit radius "
                         f"({r0 / 1e3:g} km)")
    if m.theta0 is not None:
        _checks.angle("theta0", m.theta0)
    omega = scaling.orbital_rate_at_altitude(alt)
    w0 = _checks.finite("omega0 (rad/s)", m.omega0)
    if abs(w0 / omega) > limits.MAX_OMEGA0:
        raise ValueError(f"|omega0| must be at most {limits.MAX_OMEGA0:g} orbital rates "
                         f"({limits.MAX_OMEGA0 * omega:.3g} rad/s at this altitude), got "
                         f"{w0:g} rad/s")
    hold = None if m.hold is None else _checks.nonnegative("hold (s)", m.hold)
    if hold is not None and hold * omega > limits.MAX_TAU:
        raise ValueError(f"hold must be at most {limits.MAX_TAU / omega:.3g} s (about "
                         f"{limits.MAX_TAU / (2 * math.pi):.2g} orbits), got {hold:g} s")
    lim = _checks.positive("amplitude limit (rad)", m.amplitude_limit)
    if lim > math.pi / 2:
        raise ValueError(f"amplitude limit must be <= 90 deg, got {math.degrees(lim):g} deg")
    _checks.finite("tension limit (N)", m.tension_limit)
    _checks.choice("law", m.law, LAW_NAMES)
    return replace(m, hold=hold)


@dataclass
class Design:
    """Everything the designer needs to decide; SI units, angles rad."""

    mission: Mission
    omega: float
    period: float
    reduced_mass: float
    c: float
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
    checks: dict[str, bool]
    simulation: SimulationResult = field(repr=False)
    """The reel-in (and hold) in nondimensional form."""
    window_theta: np.ndarray = field(repr=False)
    """theta0 of the 1-D map slice behind ``theta0_window``."""
    window_energy: np.ndarray = field(repr=False)
    warnings: list[str] = field(default_factory=list)

    @property
    def go(self) -> bool:
        return all(self.checks.values())

    def summary(self) -> dict[str, Any]:
        out = {k: v for k, v in asdict(self).items()
               if k not in ("mission", "simulation", "window_theta", "window_energy")}
        out["mission"] = {k: v for k, v in asdict(self.mission).items()}
        out["go"] = self.go
        out["tension_scale"] = scaling.tension_scale(self.reduced_mass, self.omega,
                                                     self.mission.length_initial)
        return out


def nondimensional(m: Mission) -> tuple[float, float, float, float]:
    """(Omega, c, c~, R) of a validated mission."""
    omega = scaling.orbital_rate_at_altitude(m.altitude)
    ratio = m.length_initial / m.length_final
    c = m.rate if m.rate is not None else math.log(ratio) / float(m.duration)
    return omega, c, c / omega, ratio


def energy_limit(amplitude_limit: float) -> float:
    """Largest end-of-reel-in energy whose libration stays within ``amplitude_limit``:
    E = (3/2) sin^2 of the amplitude (model notes section 4), capped at the separatrix."""
    return min(SEPARATRIX_ENERGY, 1.5 * math.sin(amplitude_limit) ** 2)


def acceptable(e: float, e_limit: float) -> bool:
    """A start is acceptable if it ends librating (E < 3/2) within the energy limit."""
    return e < SEPARATRIX_ENERGY and e <= e_limit


def start_window(c_tilde: float, ratio: float, omega0: float, centre: float,
                 amplitude_limit: float, law: str, *, half_width: float = 0.6,
                 points: int = 1201, tol: float = 1e-9) -> tuple[tuple[float, float] | None,
                                                                 np.ndarray, np.ndarray]:
    """Start angles around ``centre`` that end oscillating within ``amplitude_limit``.

    A 1-D slice of the map engine locates the contiguous run of acceptable cells that holds
    ``centre``; its two edges are refined by bisection with the DOP853 reference to ``tol``.
    Returns (window or None, slice theta0, slice energy).
    """
    from .maps import make_spec, reference
    from .maps import retrieval_map as run

    lo_th, hi_th = max(-math.pi / 2, centre - half_width), min(math.pi / 2, centre + half_width)
    th = np.linspace(lo_th, hi_th, points)
    # No cap of its own: 1201 cells of one reel-in, bounded by the trajectory's cap.
    ds = run(th, [c_tilde], ratio, omega0, law=law, max_steps=None)
    e = ds["energy"].values[0]
    e_limit = energy_limit(amplitude_limit)
    ok = (ds["state"].values[0] == 0) & (e <= e_limit)
    j = int(np.argmin(np.abs(th - centre)))
    if not ok[j]:
        return None, th, e
    spec = make_spec(th, [c_tilde], ratio, omega0, law=law)

    def good(x: float) -> bool:
        return acceptable(reference(spec, c_tilde, x)[0], e_limit)

    def edge(inside: float, outside: float) -> float:
        while abs(outside - inside) > tol:
            mid = 0.5 * (inside + outside)
            if good(mid):
                inside = mid
            else:
                outside = mid
        return inside

    a = j
    while a > 0 and ok[a - 1]:
        a -= 1
    b = j
    while b < th.size - 1 and ok[b + 1]:
        b += 1
    low = edge(th[a], th[a - 1]) if a > 0 else th[0]
    high = edge(th[b], th[b + 1]) if b < th.size - 1 else th[-1]
    return (float(low), float(high)), th, e


def design(m: Mission, *, max_steps: float | None = limits.SIMULATE_MAX_STEPS) -> Design:
    """Analyse one retrieval manoeuvre.

    ``max_steps`` caps the integrator steps of its trajectory simulations (default
    :data:`~tetherdyn.limits.SIMULATE_MAX_STEPS`; None: no cap); the window's map slice is
    bounded by the same reel-in. Work beyond it is refused before it starts.
    """
    m = validate(m)
    max_steps = limits.check_cap("max_steps", max_steps)
    omega, c, ct, ratio = nondimensional(m)
    _checks.reel_in(ct, ratio)
    period = scaling.orbital_period(omega)
    m_bar = scaling.reduced_mass(m.mass_a, m.mass_b)
    tau_r = math.log(ratio) / ct
    eqs = equilibria(ct)
    lower = next((e.theta for e in eqs if e.branch in ("lower", "merged")), None)
    upper = next((e.theta for e in eqs if e.branch in ("upper", "merged")), None)
    warnings: list[str] = []
    if not eqs:
        warnings.append(f"c~ = {ct:.4g} > 3/4: no equilibria, so no start keeps the system "
                        "still during the reel-in; slow the reel-in (longer t_r)")
    if m.length_initial / (scaling.R_EARTH + m.altitude) > 0.005:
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
    w0 = m.omega0 / omega
    hold_s = period if m.hold is None else m.hold
    limits.refuse(f"design (t_r = {tau_r / omega:.4g} s, {tau_r / (2 * math.pi):.4g} orbits, "
                  f"and a hold of {hold_s:.4g} s)",
                  estimate_steps(ct, ratio, w0, hold_s * omega), max_steps)
    sim = simulate(ct, ratio, theta0, w0, hold=hold_s * omega, law=m.law,
                   max_steps=max_steps)
    scale = scaling.tension_scale(m_bar, omega, m.length_initial)
    delta = 1e-6
    pert = simulate(ct, ratio, theta0 + delta, w0, law=m.law, max_steps=max_steps)
    growth = math.hypot(pert.theta_end - sim.theta_end, pert.omega_end - sim.omega_end) / delta
    window, wth, we = start_window(ct, ratio, w0, theta0, m.amplitude_limit, m.law)
    amp_ok = sim.amplitude is not None and sim.amplitude <= m.amplitude_limit
    checks = {
        "no_spin": sim.state == "oscillating",
        "no_slack": not sim.slack,
        "amplitude_within_limit": bool(amp_ok),
        "tension_above_limit": sim.tension_min * scale >= m.tension_limit,
    }
    return Design(
        mission=m, omega=omega, period=period, reduced_mass=m_bar, c=c, c_tilde=ct,
        tau_reel=tau_r, t_reel=tau_r / omega, ratio=ratio, equilibria_exist=bool(eqs),
        theta_lower=lower, theta_upper=upper, theta0=theta0, omega0=m.omega0,
        recommended=recommended, state=sim.state, amplitude=sim.amplitude,
        tension_min=sim.tension_min * scale, tension_max=sim.tension_max * scale,
        slack=sim.slack, slack_intervals=[(a / omega, b / omega) for a, b in
                                          sim.slack_intervals],
        growth_predicted=ratio, growth_measured=growth, theta0_window=window,
        checks=checks, warnings=warnings, simulation=sim, window_theta=wth,
        window_energy=we)


@dataclass
class Fastest:
    """The shortest reel-in that tolerates a start error, and its margins."""

    c_tilde: float
    c: float
    t_reel: float
    angle_error: float
    worst_amplitude: float
    amplitude_margin: float
    """amplitude_limit - worst amplitude over the error window, rad."""
    next_c_tilde: float
    """The smallest tried c~ above the answer, which fails."""
    tension_min: float
    evaluations: int


def _feasible(ct: float, ratio: float, w0: float, err: float, e_limit: float, law: str,
              samples: int) -> tuple[bool, float]:
    from .maps import make_spec, reference

    eqs = equilibria(ct)
    if not eqs:
        return False, math.inf
    centre = eqs[0].theta
    spec = make_spec([centre], [ct], ratio, w0, law=law)
    worst = 0.0
    for x in np.linspace(centre - err, centre + err, samples):
        e = reference(spec, ct, float(x))[0]
        worst = max(worst, e)
        if not acceptable(e, e_limit):
            return False, worst
    return True, worst


def fastest(m: Mission, angle_error: float, *, samples: int = 41,
            rel_tol: float = 1e-4) -> Fastest:
    """Largest c~ (shortest t_r) for which every start within ``angle_error`` of the
    recommended one ends oscillating within the amplitude limit, with the tether taut.

    Scans c~ over (0, 3/4), then bisects between the last feasible and the first infeasible
    value to ``rel_tol``; each candidate is checked with the DOP853 reference on ``samples``
    starts across the error window, and the answer's tension by simulation at the window's
    ends and centre. ``duration``/``rate`` of ``m`` are ignored.
    """
    base = validate(replace(m, duration=None, rate=1.0))
    err = _checks.positive("angle error (rad)", angle_error)
    omega = scaling.orbital_rate_at_altitude(base.altitude)
    ratio = base.length_initial / base.length_final
    w0 = base.omega0 / omega
    e_limit = energy_limit(base.amplitude_limit)
    scale = scaling.tension_scale(scaling.reduced_mass(base.mass_a, base.mass_b), omega,
                                  base.length_initial)
    evaluations = 0

    def ok(ct: float) -> tuple[bool, float]:
        nonlocal evaluations
        evaluations += 1
        good, worst = _feasible(ct, ratio, w0, err, e_limit, base.law, samples)
        if good:
            lower = equilibria(ct)[0].theta
            for x in (lower - err, lower, lower + err):
                r = simulate(ct, ratio, float(x), w0, law=base.law)
                if r.slack or r.tension_min * scale < base.tension_limit:
                    return False, worst
        return good, worst

    grid = np.linspace(0.005, EXISTENCE_LIMIT - 1e-6, 150)
    best = None
    for k, ct in enumerate(grid):
        good, _ = ok(float(ct))
        if good:
            best = k
        elif best is not None:
            break
    if best is None:
        raise ValueError(
            f"no reel rate keeps a start within {math.degrees(err):g} deg of the recommended "
            f"one within the {math.degrees(base.amplitude_limit):g} deg amplitude limit "
            f"(R = {ratio:g}); relax the limit or the angle error")
    lo = float(grid[best])
    hi = float(grid[best + 1]) if best + 1 < grid.size else EXISTENCE_LIMIT
    while hi - lo > rel_tol * lo:
        mid = 0.5 * (lo + hi)
        if ok(mid)[0]:
            lo = mid
        else:
            hi = mid
    _, worst_e = _feasible(lo, ratio, w0, err, e_limit, base.law, samples)
    worst_amp = float(amplitude(worst_e))  # worst_e < e_limit <= 3/2: librating
    lower = equilibria(lo)[0].theta
    t_min = min(simulate(lo, ratio, float(x), w0, law=base.law).tension_min
                for x in (lower - err, lower, lower + err)) * scale
    c = lo * omega
    return Fastest(c_tilde=lo, c=c, t_reel=math.log(ratio) / c, angle_error=err,
                   worst_amplitude=worst_amp, amplitude_margin=base.amplitude_limit - worst_amp,
                   next_c_tilde=hi, tension_min=t_min, evaluations=evaluations)
