"""Mission design in physical units: from orbit, masses, lengths and duration to a decision.

Plain SI floats in and out (m, s, kg, N, rad, rad/s); units are parsed at the CLI edge
(:mod:`tetherdyn.mission.units`). The dynamics are the nondimensional ones of
:mod:`tetherdyn.core.model`, mapped with :mod:`tetherdyn.core.scaling`.

The recommended start is the lower equilibrium with zero rate (model notes section 5): the
system stays there for the whole reel-in, then librates with amplitude x1* = asin(4c~/3)/2.
A state with theta' = 0 and theta = x1* is the forward turning point of a libration of that
amplitude, which is where the reel-in should begin. Errors in the start grow by about
R = L_i/L_f over the reel-in, whatever c~ (notes section 5).
"""

from __future__ import annotations

import math
from collections.abc import Callable
from dataclasses import asdict, dataclass, field, replace
from typing import Any

import numpy as np

from tetherdyn.core import checks as _checks
from tetherdyn.core import limits, scaling
from tetherdyn.core.equilibria import EXISTENCE_LIMIT, equilibria
from tetherdyn.core.laws import LAW_NAMES
from tetherdyn.core.limits import MAX_ALTITUDE, MAX_MASS, MIN_ALTITUDE, MIN_LENGTH, MIN_MASS
from tetherdyn.core.model import SEPARATRIX_ENERGY, amplitude
from tetherdyn.core.search import bisect_edge
from tetherdyn.dynamics.trajectory import SimulationResult, estimate_steps, simulate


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
    stop_ramp: float = 0.0
    """Duration of the smooth stop of the reel, s (0: abrupt, which needs a push)."""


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
    _checks.nonnegative("stop ramp (s)", m.stop_ramp)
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
    stop_ramp: float
    """Duration of the smooth stop flown, s."""
    stop_impulse: float
    """Impulse the rigid tether must give as the reel stops, N s (< 0: a push)."""
    stop_slack: bool
    """True if the stop needs a push: the tether goes slack right after it."""
    recommended_stop_ramp: float | None
    """Shortest smooth stop (s) that keeps the tension above the limit through the stop;
    None if no ramp up to 2 t_r does (see ``warnings``)."""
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

    def plot(self, fig: Any = None) -> Any:
        """Angle and tension (N) against time (min), the stop of the reel zoomed; returns
        the matplotlib Figure (:func:`tetherdyn.plots.design.plot_history`)."""
        # The pandas pattern: plotting is a backend module loaded at call time, so this
        # layer (mission, below plots in the import-linter layers) never imports it.
        import importlib

        return importlib.import_module("tetherdyn.plots.design").plot_history(self, fig=fig)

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
                 points: int = 1201, tol: float = 1e-9, stop_ramp: float = 0.0
                 ) -> tuple[tuple[float, float] | None, np.ndarray, np.ndarray]:
    """Start angles around ``centre`` that end oscillating within ``amplitude_limit``.

    A 1-D slice of the map engine locates the contiguous run of acceptable cells that holds
    ``centre``; its two edges are refined by bisection with the DOP853 reference to ``tol``.
    Returns (window or None, slice theta0, slice energy).
    """
    from tetherdyn.maps.api import make_spec, reference
    from tetherdyn.maps.api import retrieval_map as run

    lo_th, hi_th = max(-math.pi / 2, centre - half_width), min(math.pi / 2, centre + half_width)
    th = np.linspace(lo_th, hi_th, points)
    # No cap of its own: 1201 cells of one reel-in, bounded by the trajectory's cap.
    ds = run(th, [c_tilde], ratio, omega0, law=law, stop_ramp=stop_ramp, max_steps=None)
    e = ds["energy"].values[0]
    e_limit = energy_limit(amplitude_limit)
    ok = (ds["state"].values[0] == 0) & (e <= e_limit)
    j = int(np.argmin(np.abs(th - centre)))
    if not ok[j]:
        return None, th, e
    spec = make_spec(th, [c_tilde], ratio, omega0, law=law, stop_ramp=stop_ramp)

    def good(x: float) -> bool:
        return acceptable(reference(spec, c_tilde, x)[0], e_limit)

    def edge(inside: float, outside: float) -> float:
        return bisect_edge(good, inside, outside, tol)[0]

    a = j
    while a > 0 and ok[a - 1]:
        a -= 1
    b = j
    while b < th.size - 1 and ok[b + 1]:
        b += 1
    low = edge(th[a], th[a - 1]) if a > 0 else th[0]
    high = edge(th[b], th[b + 1]) if b < th.size - 1 else th[-1]
    return (float(low), float(high)), th, e


#: Candidate stop ramps, as fractions of 2 tau_r (the longest ramp), scanned geometrically.
RAMP_FRACTIONS = np.geomspace(1e-4, 1.0, 25)
#: Relative tolerance of the shortest stop ramp's bisection.
RAMP_REL_TOL = 1e-3
#: Samples across the stop ramp in the design's time series (so its tension can be drawn),
#: within a bound on the density of the whole series.
RAMP_SAMPLES = 100
MAX_SAMPLES_PER_UNIT = 2000.0


def shortest_stop_ramp(c_tilde: float, ratio: float, theta0: float, omega0: float, law: str,
                       limit: float) -> float | None:
    """Shortest smooth stop D (nondimensional) with which the tension stays above ``limit``
    (nondimensional; a limit of 0 asks for a taut tether, > 0) through the whole reel-in and
    its stop (:attr:`SimulationResult.tension_min`, the exact minimum).

    The ramp's deceleration costs tension ~ c~ (pi/2) / D L~_f, so short ramps fail and long
    ones pass: a geometric scan over (0, 2 tau_r], then bisection between the last failing
    and first passing ramp to ``RAMP_REL_TOL``. None if even the longest ramp fails (the
    tension is already too low before the stop, say).
    """
    tau_r = math.log(ratio) / c_tilde

    def ok(d: float) -> bool:
        r = simulate(c_tilde, ratio, theta0, omega0, law=law, stop_ramp=d)
        if r.slack or r.stop_slack:
            return False
        return r.tension_min > limit if limit == 0.0 else r.tension_min >= limit

    grid = 2.0 * tau_r * RAMP_FRACTIONS
    first = next((k for k, d in enumerate(grid) if ok(float(d))), None)
    if first is None:
        return None
    if first == 0:
        return float(grid[0])
    lo, hi = float(grid[first - 1]), float(grid[first])
    return bisect_edge(ok, hi, lo, RAMP_REL_TOL * lo)[0]


def design(m: Mission, *, max_steps: float | None = limits.SIMULATE_MAX_STEPS) -> Design:
    """Analyse one retrieval manoeuvre.

    ``max_steps`` caps the integrator steps of its trajectory simulations (default
    :data:`~tetherdyn.core.limits.SIMULATE_MAX_STEPS`; None: no cap); the window's map slice is
    bounded by the same reel-in. Work beyond it is refused before it starts.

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
    ramp = m.stop_ramp * omega
    sim = simulate(ct, ratio, theta0, w0, hold=hold_s * omega, law=m.law, stop_ramp=ramp,
                   samples_per_unit=(min(MAX_SAMPLES_PER_UNIT, RAMP_SAMPLES / ramp) if ramp
                                     else 20.0), max_steps=max_steps)
    scale = scaling.tension_scale(m_bar, omega, m.length_initial)
    limit = m.tension_limit / scale
    best_ramp = shortest_stop_ramp(ct, ratio, theta0, w0, m.law, limit)
    if best_ramp is None:
        warnings.append("no smooth stop up to twice the reel-in time keeps the tension above "
                        "the limit through the stop")
    delta = 1e-6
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
        mission=m, omega=omega, period=period, reduced_mass=m_bar, c=c, c_tilde=ct,
        tau_reel=tau_r, t_reel=tau_r / omega, ratio=ratio, equilibria_exist=bool(eqs),
        theta_lower=lower, theta_upper=upper, theta0=theta0, omega0=m.omega0,
        recommended=recommended, state=sim.state, amplitude=sim.amplitude,
        tension_min=sim.tension_min * scale, tension_max=sim.tension_max * scale,
        slack=sim.slack, slack_intervals=[(a / omega, b / omega) for a, b in
                                          sim.slack_intervals],
        growth_predicted=ratio, growth_measured=growth, theta0_window=window,
        stop_ramp=m.stop_ramp, stop_impulse=sim.stop_impulse * scale / omega,
        stop_slack=sim.stop_slack,
        recommended_stop_ramp=None if best_ramp is None else best_ramp / omega,
        checks=checks, warnings=warnings, simulation=sim, window_theta=wth,
        window_energy=we)


#: c~ where the band scan starts: below it t_r = ln R / (c~ Omega) exceeds a day (27.6 h
#: for TSS-1R), never the fastest answer; the lowest band is then reported ``open_low``.
SCAN_C_START = 0.02
#: Largest spacing of the band scan in c~.
SCAN_C_STEP = 1e-3
#: Scan rows per finger: the end state turns about the equilibrium by the phase
#: phi = w tau_r = w ln R / c~ (w <= sqrt 3, the libration frequency), and the worst energy
#: of a +-window repeats when phi changes by pi, i.e. every pi c~^2 / (w ln R) in c~; eight
#: rows per such period resolve it (a peak between rows exceeds the higher row by at most
#: ~1/4 of the difference between neighbouring rows, for a sinusoid).
ROWS_PER_FINGER = 8
#: Absolute tolerance in c~ to which every band edge is bisected.
EDGE_TOL = 1e-6
#: Spacing of neighbouring starts' end states that the start sampling aims for, rad: errors
#: grow by about R over the reel-in (model notes section 5), so starts 2e-3 / R apart end
#: about 2e-3 rad apart, finer than any libration feature that fits below the amplitude limit.
END_STATE_SPACING = 2e-3
#: Fewest and most starts sampled across the +-angle_error window (odd: the centre is one).
MIN_STARTS, MAX_STARTS = 33, 1025
#: Starts whose map-engine end energy is within this of the row's maximum are recomputed
#: with the DOP853 reference when the worst start of a window is sought.
REFERENCE_BAND = 1e-4
#: Spacing in tau of the tension samples along a reel-in (that of :func:`simulate`).
TENSION_SAMPLE = 0.05
#: Relative distance of the screened tension minimum from the limit below which a band edge
#: is confirmed with :func:`simulate` (at the same samples the two agree to ~1e-9).
TENSION_CONFIRM = 0.05
#: Nondimensional margin above the limit within which a sampled (screened) reel-in tension
#: minimum is replaced by :func:`simulate`'s exact one: samples TENSION_SAMPLE apart miss the
#: minimum by up to max|T''| TENSION_SAMPLE^2 / 8, and the issue-10 audit saw up to 1.4e-2.
TENSION_SAMPLE_ERROR = 0.05
#: A local extremum of the worst energy over the scan rows is searched between its
#: neighbours only if it lies within this many neighbour differences of the limit (four
#: times the ~1/4 a resolved peak can hide, see ``ROWS_PER_FINGER``).
EXTREMUM_REACH = 1.0
#: Largest number of local minima (maxima) of the worst energy between infeasible
#: (feasible) scan rows searched for a narrow band (a narrow infeasible finger).
MAX_SLIVER_SEARCHES = 40


def hold_tension_factor(e: float) -> float:
    """Minimum of x2^2 + 2 x2 + 3 cos^2 x1 over a libration of energy ``e`` at fixed length.

    The hold tension is T / (m_bar Omega^2 L_i) = (1/R) (x2^2 + 2 x2 + 3 cos^2 x1). With
    x2^2 = 2E - 3 s, s = sin^2 x1 in [0, 2E/3], the bracket on the retrograde half
    (x2 < 0) is f(s) = 2E + 3 - 6 s - 2 sqrt(2E - 3 s), with f'(s) = -6 + 3 / sqrt(2E - 3 s).
    If 2E >= 1/4, f is least where sqrt(2E - 3 s) = 1/2: f = 5/2 - 2E; otherwise f' > 0
    throughout and the least is at s = 0 (the bottom of the swing): 2E + 3 - 2 sqrt(2E).
    So the hold stays taut exactly while E < 5/4 (amplitude < 65.9 deg).
    """
    if 2.0 * e >= 0.25:
        return 2.5 - 2.0 * e
    return 2.0 * e + 3.0 - 2.0 * math.sqrt(max(2.0 * e, 0.0))


@dataclass
class Band:
    """A contiguous run of reel rates c~ for which the whole start window is acceptable."""

    c_tilde_low: float
    c_tilde_high: float
    t_reel_low: float
    """Shortest reel-in time of the band (at ``c_tilde_high``), s."""
    t_reel_high: float
    """Longest reel-in time of the band (at ``c_tilde_low``), s."""
    worst_amplitude: float
    """Largest final libration amplitude over the band's checked rates and starts, rad (at
    an edge set by the amplitude it is the limit)."""
    mid_amplitude: float
    """Worst final amplitude over the start window at the band's middle c~, rad."""
    tension_min: float
    """Smallest tension over the band's checked rates and starts, reel-in and hold, N."""
    relative_width: float
    """Robustness to a rate error: every c within +-relative_width of the band's middle
    (c_low + c_high)/2 is feasible, i.e. (c_high - c_low) / (c_high + c_low)."""
    open_low: bool
    """True when the band reaches down to the scan's start ``SCAN_C_START`` (not an edge)."""


@dataclass
class Fastest:
    """The shortest reel-in that tolerates a start error, its margins, and every band."""

    c_tilde: float
    c: float
    t_reel: float
    angle_error: float
    worst_amplitude: float
    amplitude_margin: float
    """amplitude_limit - worst amplitude over the error window, rad."""
    next_c_tilde: float
    """The infeasible c~ within ``EDGE_TOL`` above the answer that bounds its bisection
    (3/4 if the top band reaches it)."""
    tension_min: float
    evaluations: int
    """Trajectories integrated (map-engine cells, reference cells and simulations)."""
    bands: list[Band] = field(default_factory=list)
    """Every feasible band of c~, slowest first; the answer is the top edge of the last."""
    starts: int = 0
    """Starts sampled across the +-angle_error window at each c~."""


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
    """
    base = validate(replace(m, duration=None, rate=1.0))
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
    return Fastest(c_tilde=ct, c=c, t_reel=math.log(s.ratio) / c, angle_error=err,
                   worst_amplitude=worst_amp, amplitude_margin=base.amplitude_limit - worst_amp,
                   next_c_tilde=beyond,
                   tension_min=s.check(ct, "confirm")[2], evaluations=s.evaluations,
                   bands=[b[0] for b in bands], starts=int(s.offsets.size))


def scan_grid(ratio: float) -> np.ndarray:
    """The c~ rows of the band scan: from ``SCAN_C_START`` to 3/4, spaced
    min(``SCAN_C_STEP``, pi c~^2 / (sqrt 3 ln R ``ROWS_PER_FINGER``))."""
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
