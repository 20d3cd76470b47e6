"""One higher-fidelity run: integration with a step cap and progress, the result in the
reduced model's terms, the hold's verdict and the tension scan."""

from __future__ import annotations

import itertools
import math
from dataclasses import dataclass, field

import numpy as np

from tetherdyn.core import limits
from tetherdyn.core.laws import ramp_scale, ramp_slope
from tetherdyn.core.slack import Dense, Scan, merge, scan

from .manoeuvre import Manoeuvre


def wrap(theta: np.ndarray | float) -> np.ndarray:
    """Angles wrapped to [-pi/2, pi/2): theta and theta + pi are one dumbbell orientation.

    Parameters
    ----------
    theta : float or ndarray
        Angles, rad.

    Returns
    -------
    ndarray
        The wrapped angles, rad.

    Examples
    --------
    >>> [round(float(x), 6) for x in wrap([0.1, 3.0, -2.0])]
    [0.1, -0.141593, 1.141593]
    """
    return np.mod(np.asarray(theta) + math.pi / 2, math.pi) - math.pi / 2


@dataclass
class Trajectory:
    """A model's run in the reduced model's terms (tau = Omega0 t, theta rad).

    Attributes
    ----------
    model : str
        The model's name.
    tau : ndarray
        Sample times, nondimensional.
    theta : ndarray
        Continuous (unwrapped) angle of the tether from the local vertical of the CM, rad.
    omega : ndarray
        d theta / d tau.
    tension : ndarray
        Tension, N.
    tau_reel : float
        End of the reel-in, nondimensional.
    theta_end, omega_end : float
        Angle (rad) and rate at the end of the reel-in.
    state : str
        "spinning" if |theta| reached pi/2 during the hold, else "oscillating".
    slack_intervals : list of (float, float)
        Intervals (tau) where the tether was slack (exact, :mod:`tetherdyn.core.slack`).
    slack : bool
        The run's one slack verdict (issue 22.4). A rigid tether: its tension (the
        constraint force) <= 0 anywhere, the impulse of the law's stop or start included
        (an abrupt retrieval stop needs a push, model notes section 8:
        :func:`rigid_slack`), as :attr:`tetherdyn.SimulationResult.slack`. The elastic
        tether: it went slack (``slack_intervals`` not empty), the push being a real event
        there.
    stop_slack : bool
        The law's stop needs a push (the rigid model's detail of ``slack``).
    tension_max, tension_min : float
        Exact extremes of the tension, N (a minimum <= 0 for a rigid model means slack).
    tension_min_tau, tension_max_tau : float
        Where they occur, tau.
    nfev : int
        Right-hand-side evaluations.
    extra : dict
        Model-specific series.

    Examples
    --------
    >>> import numpy as np
    >>> t = Trajectory("x", np.zeros(2), np.zeros(2), np.zeros(2), np.ones(2), 1.0, 0.0,
    ...                0.0, "oscillating")
    >>> t.state, t.slack_intervals, t.slack
    ('oscillating', [], False)
    """

    model: str
    tau: np.ndarray
    theta: np.ndarray
    omega: np.ndarray
    tension: np.ndarray
    tau_reel: float
    theta_end: float
    omega_end: float
    state: str
    slack_intervals: list[tuple[float, float]] = field(default_factory=list)
    tension_max: float = math.nan
    tension_min: float = math.nan
    tension_min_tau: float = math.nan
    nfev: int = 0
    tension_max_tau: float = math.nan
    extra: dict[str, np.ndarray] = field(default_factory=dict, repr=False)
    slack: bool = False
    stop_slack: bool = False

    def _shown(self) -> list[tuple[str, str]]:
        """The run's figures as (name, value with its unit)."""
        from tetherdyn.files.reprs import number

        return [("model", self.model), ("theta_end", number(self.theta_end, "rad")),
                ("omega_end", number(self.omega_end)), ("tau_reel", number(self.tau_reel)),
                ("tension_min", number(self.tension_min, "N")),
                ("tension_max", number(self.tension_max, "N")),
                ("slack", number(self.slack)),
                ("slack_intervals", str(len(self.slack_intervals))),
                ("samples", str(int(np.size(self.tau)))), ("nfev", str(self.nfev))]

    def __repr__(self) -> str:
        """``Trajectory(oscillating, model=..., theta_end=... rad, ...)``: the verdict
        first, no arrays, at most :data:`tetherdyn.files.reprs.MAX_REPR` characters.

        >>> t = Trajectory("x", np.zeros(2), np.zeros(2), np.zeros(2), np.ones(2), 1.0, 0.0,
        ...                0.0, "oscillating")
        >>> repr(t)[:55]
        'Trajectory(oscillating, model=x, theta_end=0 rad, omega'
        """
        from tetherdyn.files.reprs import plain

        return plain("Trajectory", self.state, self._shown())

    def _repr_html_(self) -> str:
        """A notebook's view: the verdict first (green when it librates and stays taut),
        then the run's figures with their units."""
        from tetherdyn.files.reprs import card

        verdict = f"{self.state}{', slack' if self.slack else ''}"
        return card(f"Trajectory: {self.model}", verdict,
                    self.state == "oscillating" and not self.slack, self._shown())


def rigid_slack(m: Manoeuvre, tension_slack: bool) -> tuple[bool, bool]:
    """The slack verdict of a rigid-tether run of ``m``: (slack, stop_slack).

    The rule of :attr:`tetherdyn.SimulationResult.slack`: the tension <= 0 anywhere, or an
    impulse of the law's start or stop that is a push (beyond round-off,
    :data:`tetherdyn.core.slack.IMPULSE_ROUNDOFF` of the mean reel rate).

    Parameters
    ----------
    m : Manoeuvre
        Its length law.
    tension_slack : bool
        The continuous tension was <= 0 somewhere.

    Returns
    -------
    (bool, bool)
        The verdict and whether the stop needs a push.

    Examples
    --------
    >>> m = Manoeuvre(altitude=300e3, mass_a=1e5, mass_b=500.0, length_initial=20e3,
    ...               ratio=2.0, c=0.5, theta0=0.1, hold=0.5)
    >>> rigid_slack(m, False)  # the abrupt stop pushes
    (True, True)
    >>> from dataclasses import replace
    >>> rigid_slack(replace(m, stop_ramp=0.5), False)
    (False, False)
    """
    from tetherdyn.core.laws import start_impulse, stop_impulse
    from tetherdyn.core.slack import IMPULSE_ROUNDOFF, slack_verdict

    law = m.length_law()
    tau_r = float(law.duration)
    tol = IMPULSE_ROUNDOFF * abs(1.0 - 1.0 / m.ratio) / tau_r if tau_r > 0 else 0.0
    j_start, j_stop = start_impulse(law), stop_impulse(law)
    return slack_verdict(tension_slack, j_start, j_stop, tol), bool(j_stop < -tol)


def hold_state(tau: np.ndarray, theta: np.ndarray, tau_reel: float) -> str:
    """The one verdict all models share: did |theta| reach pi/2 during the hold?

    For the circular dumbbell this is the energy test (E > 3/2 passes the top, E < 3/2
    librates with amplitude < pi/2), given a hold long enough to reach the top.

    Parameters
    ----------
    tau : ndarray
        Sample times, nondimensional.
    theta : ndarray
        Unwrapped angles, rad.
    tau_reel : float
        End of the reel-in.

    Returns
    -------
    str
        "spinning" or "oscillating".

    Examples
    --------
    >>> import numpy as np
    >>> tau = np.linspace(0, 2, 5)
    >>> hold_state(tau, np.array([0.1, 0.2, 0.3, 0.2, 0.1]), 1.0)
    'oscillating'
    >>> hold_state(tau, np.array([0.1, 0.2, 0.3, 1.0, 2.0]), 1.0)
    'spinning'
    """
    held = tau > tau_reel
    if not held.any():
        return "oscillating" if abs(float(wrap(theta[-1]))) < math.pi / 2 else "spinning"
    start = theta[np.argmax(held) - 1] if np.argmax(held) > 0 else theta[0]
    k = round(float(start) / math.pi)  # the libration centre: 0 or a multiple of pi
    excursion = np.max(np.abs(theta[held] - k * math.pi))
    return "spinning" if excursion >= math.pi / 2 else "oscillating"


def scan_pieces(pieces: list, fun, m: Manoeuvre, *, deriv=None) -> Scan:
    """Exact extremes and ``f <= 0`` intervals of ``fun`` over the pieces that
    :func:`integrate` recorded.

    Parameters
    ----------
    pieces : list
        (solution, t0, t1) of each piece, or (solution, t0, t1, tag).
    fun : callable
        ``fun(t, state, reel)``, vectorised: t in s, state (n, t.size), ``reel`` True on the
        reel-in piece (the piece's tag instead, when it has one).
    m : Manoeuvre
        For Omega0.
    deriv : callable or None
        d fun / dt with the same signature, if known.

    Returns
    -------
    tetherdyn.core.slack.Scan
        minimum, maximum (in fun's units), their times and the intervals, in tau = Omega0 t.

    Examples
    --------
    >>> m = Manoeuvre(altitude=300e3, mass_a=1e5, mass_b=500.0, length_initial=20e3,
    ...               ratio=2.0, c=0.5, theta0=0.1, hold=0.5)
    >>> pieces = []
    >>> f = lambda t, y: [0.0]
    >>> _ = integrate(f, [1.0], m, rtol=1e-10, atol=1e-12, pieces=pieces)
    >>> s = scan_pieces(pieces, lambda t, y, reel: y[0] - 0.5, m)
    >>> round(s.minimum, 12), s.intervals
    (0.5, [])
    """
    parts = []
    for piece in pieces:
        sol, a = piece[0], piece[1]
        dense, reel = Dense(sol.sol), (piece[3] if len(piece) > 3 else a == 0.0)
        parts.append(scan(lambda t, d=dense, r=reel: fun(t, d(t), r), sol.t,
                          deriv=None if deriv is None else
                          (lambda t, d=dense, r=reel: deriv(t, d(t), r))))
    out = merge(parts)
    out.intervals = [(a * m.orbit_rate, b * m.orbit_rate) for a, b in out.intervals]
    out.minimum_t *= m.orbit_rate
    out.maximum_t *= m.orbit_rate
    return out


def estimate_steps(m: Manoeuvre, *, stiffness: float | None = None,
                   damping: float = 0.0) -> float:
    """Estimated DOP853 steps of a higher-fidelity run of ``m`` (before running it).

    The orbit: :data:`~tetherdyn.core.limits.VALIDATE_STEPS_PER_ORBIT` per orbit, times
    (1 - e)^-3 on an elliptic one; the radians the tether turns, as estimated for the
    reduced model (:func:`tetherdyn.dynamics.segments.estimate_steps`); an elastic tether's
    axial oscillation (frequency sqrt(EA / (m_bar L_f))) and damping (rate D / m_bar) resolved
    in every orbit.

    Parameters
    ----------
    m : Manoeuvre
        The manoeuvre.
    stiffness : float or None
        Elastic tether's EA, N (None: rigid).
    damping : float
        Elastic tether's damping D, N s/m.

    Returns
    -------
    float
        Estimated steps.

    Examples
    --------
    >>> m = Manoeuvre(altitude=300e3, mass_a=1e5, mass_b=500.0, length_initial=20e3,
    ...               ratio=2.0, c=0.5, theta0=0.1, hold=0.5)
    >>> round(estimate_steps(m)), round(estimate_steps(m, stiffness=1e7))
    (30, 1502)
    """
    from tetherdyn.dynamics.segments import estimate_steps as rotation

    orbits = (m.length_law().duration + m.hold) / (2.0 * math.pi)
    steps = limits.VALIDATE_STEPS_PER_ORBIT * orbits / (1.0 - m.eccentricity) ** 3
    turned = rotation(m.c, m.ratio, m.omega0, m.hold) - rotation(m.c, m.ratio, 0.0, m.hold)
    steps += limits.VALIDATE_STEPS_PER_RADIAN / limits.STEPS_PER_RADIAN * turned
    if stiffness is not None:
        axial = math.sqrt(stiffness / (m.m_bar * m.length_initial / m.ratio)) / m.orbit_rate
        steps += orbits * limits.ELASTIC_STEPS_PER_AXIAL_CYCLE * axial
        period = 2.0 * math.pi / m.orbit_rate
        steps += orbits * limits.ELASTIC_STEPS_PER_DAMPING_TIME * period * damping / m.m_bar
    return steps


def integrate(fun, y0: list[float], m: Manoeuvre, *, rtol: float, atol, events=None,  # noqa: PLR0913 (documented entry point; options keyword-only)
              samples_per_unit: float = limits.SAMPLES_PER_UNIT, pieces: list | None = None,
              budget: limits.Budget | None = None):
    """Integrate the reel-in (0 .. t_r) and the hold in two pieces (the law's L'' jumps at
    t_r) with scipy's DOP853.

    Parameters
    ----------
    fun : callable
        Right-hand side ``fun(t, y)``, t in s.
    y0 : list of float
        Initial state.
    m : Manoeuvre
        Its t_r and hold.
    rtol, atol : float or array
        Tolerances.
    events : list or None
        solve_ivp events.
    samples_per_unit : float
        Samples per unit tau of the returned series.
    pieces : list or None
        Receives (solution, t0, t1) of each piece, for :func:`scan_pieces`.
    budget : tetherdyn.core.limits.Budget or None
        Counts the evaluations and stops a run past its cap.

    Returns
    -------
    (ndarray, ndarray, int, list)
        Sample times (s), states, evaluations, event times per event.

    Examples
    --------
    >>> m = Manoeuvre(altitude=300e3, mass_a=1e5, mass_b=500.0, length_initial=20e3,
    ...               ratio=2.0, c=0.5, theta0=0.1, hold=0.5)
    >>> t, y, nfev, _ = integrate(lambda t, y: [1.0], [0.0], m, rtol=1e-10, atol=1e-12)
    >>> round(float(y[0, -1] - t[-1]), 9)  # y' = 1 from 0
    0.0
    """
    from scipy.integrate import solve_ivp

    t_r = m.t_reel
    t_end = t_r + m.hold / m.orbit_rate
    if budget is not None:
        fun = budget.wrap(fun)
    samples_per_unit = min(samples_per_unit,
                           limits.MAX_SERIES_SAMPLES / max(1.0, (t_end * m.orbit_rate)))
    ts, ys, nfev = [], [], 0
    ev_times: list[list[float]] = [[] for _ in (events or [])]
    y = list(y0)
    for k, (a, b) in enumerate(((0.0, t_r), (t_r, t_end))):
        if b <= a:
            continue
        sol = solve_ivp(fun, (a, b), y, method="DOP853", rtol=rtol, atol=atol,
                        dense_output=True, events=events)
        if sol.status != 0:
            raise RuntimeError(f"integration failed: {sol.message}")
        nfev += sol.nfev
        if pieces is not None:
            pieces.append((sol, a, b))
        for i, te in enumerate(sol.t_events or []):
            ev_times[i].extend(float(x) for x in te)
        n = max(2, math.ceil((b - a) * m.orbit_rate * samples_per_unit) + 1)
        t = np.linspace(a, b, n)
        if k == 1:
            t = t[1:]
        ts.append(t)
        ys.append(sol.sol(t))
        y = list(sol.y[:, -1])
    return np.concatenate(ts), np.concatenate(ys, axis=1), nfev, ev_times


def run_model(what: str, f, s0: list[float], m: Manoeuvre, *, rtol: float, atol,  # noqa: PLR0913 (documented entry point; options keyword-only)
              samples_per_unit: float, max_steps: float | None, progress=None,
              hint=None) -> tuple[np.ndarray, np.ndarray, int, list]:
    """Integrate a two-mass model over the reel-in and the hold within a step budget.

    Parameters
    ----------
    what : str
        The model, for the budget's messages ("the elastic model").
    f : callable
        Right-hand side ``f(t, state)``, SI.
    s0 : list of float
        Initial state.
    m : Manoeuvre
        The manoeuvre.
    rtol, atol : float or array
        DOP853 tolerances.
    samples_per_unit : float
        Samples per unit tau of the returned series.
    max_steps : float or None
        Cap on the DOP853 steps (None: no cap); a run past it is a
        :class:`~tetherdyn.core.limits.WorkLimitError` (a ValueError).
    progress : callable or None
        ``progress(done, total)`` in units of tau.
    hint : callable or None
        ``hint(state)`` -> str, added to the message of a run stopped by its cap.

    Returns
    -------
    t : ndarray
        Sample times, s.
    s : ndarray
        States at ``t``.
    nfev : int
        Right-hand-side evaluations.
    pieces : list
        (solution, t0, t1) of the reel-in and the hold, for :func:`scan_pieces`.

    Examples
    --------
    >>> from tetherdyn.fidelity import Manoeuvre
    >>> m = Manoeuvre(altitude=300e3, mass_a=1e5, mass_b=500.0, length_initial=20e3,
    ...               ratio=2.0, c=0.5, theta0=0.1, hold=0.5)
    >>> t, s, nfev, pieces = run_model("a test", lambda t, y: [-1e-3 * y[0]], [1.0], m, rtol=1e-10,
    ...                                atol=1e-12, samples_per_unit=20.0, max_steps=1e4)
    >>> import math; round(float(s[0, -1]) / math.exp(-1e-3 * t[-1]), 8), len(pieces)
    (1.0, 2)
    """
    max_steps = limits.check_cap("max_steps", max_steps)
    span = m.length_law().duration + m.hold
    budget = limits.Budget(what, max_steps, "DOP853", span, progress, scale=m.orbit_rate,
                           hint=hint)
    pieces: list = []
    t, s, nfev, _ = integrate(f, s0, m, rtol=rtol, atol=atol,
                              samples_per_unit=samples_per_unit, pieces=pieces,
                              budget=budget)
    return t, s, nfev, pieces


def planar_trajectory(model: str, m: Manoeuvre, t: np.ndarray, theta: np.ndarray,  # noqa: PLR0913 (documented entry point; options keyword-only)
                      theta_rate: np.ndarray, tension: np.ndarray, ext: Scan,
                      slack_intervals: list[tuple[float, float]], nfev: int,
                      extra: dict[str, np.ndarray], *, rigid: bool = True,
                      tau_reel: float | None = None) -> Trajectory:
    """The :class:`Trajectory` of a planar two-mass run: t (s) made tau = Omega0 t, the end
    of the reel-in sampled nearest tau_r, the hold's verdict (:func:`hold_state`), and the
    exact tension extremes of ``ext``.

    Parameters
    ----------
    model : str
        The model's name.
    m : Manoeuvre
        The manoeuvre.
    t : ndarray
        Sample times, s.
    theta, theta_rate : ndarray
        Angle (rad) and d theta / d tau at ``t``.
    tension : ndarray
        Tension at ``t``, N.
    ext : tetherdyn.core.slack.Scan
        Exact tension extremes (N; tau from :func:`scan_pieces`).
    slack_intervals : list of (float, float)
        Slack intervals, tau.
    nfev : int
        Right-hand-side evaluations.
    extra : dict
        Model-specific series.
    rigid : bool
        A rigid tether: ``slack`` counts the law's impulses (:func:`rigid_slack`); else
        (the elastic tether) ``slack`` is a slack interval seen.
    tau_reel : float or None
        The end of the reel-in (nondimensional) where it is state dependent (a rate law's
        stop; nan if it never stopped); default the law's tau_r.

    Returns
    -------
    Trajectory
        (the examples of :func:`~tetherdyn.fidelity.inertial.simulate_inertial` and
        :func:`~tetherdyn.fidelity.elastic.simulate_elastic` return one).
    """
    tau = t * m.orbit_rate
    tau_r = m.t_reel * m.orbit_rate if tau_reel is None else float(tau_reel)
    i = int(np.argmin(np.abs(tau - tau_r))) if math.isfinite(tau_r) else tau.size - 1
    pushed = rigid_slack(m, bool(slack_intervals))
    slack, stop_slack = pushed if rigid else (bool(slack_intervals), pushed[1])
    return Trajectory(model=model, tau=tau, theta=theta, omega=theta_rate, tension=tension,
                      tau_reel=tau_r, theta_end=float(theta[i]), omega_end=float(theta_rate[i]),
                      state=hold_state(tau, theta, tau_r), slack_intervals=slack_intervals,
                      tension_max=ext.maximum, tension_min=ext.minimum,
                      tension_min_tau=ext.minimum_t, tension_max_tau=ext.maximum_t,
                      nfev=nfev, extra=extra, slack=slack, stop_slack=stop_slack)


# ------------------------------------------------------------------ a rate law's reel

#: A rate law whose reel has not stopped by this many open-loop reel-in times (plus
#: REEL_SLACK_TIME, tau) is stopped there, as the dumbbell's
#: (:data:`tetherdyn.numerics.control.REEL_TIME_FACTOR`).
REEL_TIME_FACTOR, REEL_SLACK_TIME = 4.0, 20.0


@dataclass(frozen=True)
class ReelFraction:
    """s(t), the fraction of a rate law's reel rate left (:mod:`tetherdyn.core.control`):
    1 at the full rate, the stop ramp's (1 + cos(pi sigma)) / 2 over its duration from
    ``start``, 0 held.

    Attributes
    ----------
    phase : str
        "reel", "ramp" or "held".
    start : float
        The ramp's start, s.
    duration : float
        The ramp's duration, s.

    Examples
    --------
    >>> ramp = ReelFraction("ramp", 10.0, 4.0)
    >>> ramp(10.0), ramp(12.0), ramp(14.0), round(ramp.rate(12.0), 6)
    (1.0, 0.5, 0.0, -0.392699)
    """

    phase: str
    start: float = 0.0
    duration: float = 0.0

    def _sigma(self, t: float) -> float:
        return min(max((t - self.start) / self.duration, 0.0), 1.0)

    def __call__(self, t: float) -> float:
        if self.phase == "ramp":
            return ramp_scale(self._sigma(t))
        return 1.0 if self.phase == "reel" else 0.0

    def rate(self, t: float) -> float:
        """ds/dt, 1/s."""
        if self.phase != "ramp":
            return 0.0
        return ramp_slope(self._sigma(t)) / self.duration


def fly_rate_law(what: str, rhs, y0: list[float], m: Manoeuvre, length_index: int, *,  # noqa: PLR0913 (documented entry point; options keyword-only)
                 rtol: float, atol, max_steps: float | None, progress=None
                 ) -> tuple[list, int, float]:
    """Fly a two-mass model's rate law: the reel at its full rate until the length (state
    ``length_index``, m) reaches the dumbbell's stop, ln(L / L_i) = -ln R + c~ D / 2, the
    stop ramp over D, then the hold of ``m`` (one DOP853 piece each).

    Parameters
    ----------
    what : str
        The model, for the budget's messages.
    rhs : callable
        ``rhs(fraction)`` -> ``f(t, y)``, the right-hand side at reel fraction
        ``fraction(t)`` (a :class:`ReelFraction`).
    y0 : list of float
        The initial state.
    m : Manoeuvre
        Its c~, R, stop ramp (the law's D) and hold.
    length_index : int
        Which state is the reeled length, m.
    rtol, atol, max_steps, progress
        As :func:`run_model`.

    Returns
    -------
    pieces : list
        (solution, t0, t1, fraction) of each piece (for :func:`scan_pieces`).
    nfev : int
        Right-hand-side evaluations.
    tau_reel : float
        The reel's stop at the end of its ramp, tau (nan if it never stopped by
        :data:`REEL_TIME_FACTOR` open-loop reel-in times plus :data:`REEL_SLACK_TIME`).
    """
    from scipy.integrate import solve_ivp

    w, li, d = m.orbit_rate, m.length_initial, m.stop_ramp
    tau_r = math.log(m.ratio) / m.c
    target = -math.log(m.ratio) + 0.5 * m.c * d
    budget = limits.Budget(what, limits.check_cap("max_steps", max_steps), "DOP853",
                           tau_r + d + m.hold, progress, scale=w)

    def stop(t: float, y: np.ndarray) -> float:
        return math.log(y[length_index] / li) - target

    stop.terminal, stop.direction = True, -1.0
    pieces: list = []
    nfev, y = 0, list(y0)

    def fly(fraction: ReelFraction, a: float, b: float, events=None) -> bool:
        nonlocal nfev, y
        sol = solve_ivp(budget.wrap(rhs(fraction)), (a, b), y, method="DOP853", rtol=rtol,
                        atol=atol, dense_output=True, events=events)
        if sol.status == -1:
            raise RuntimeError(f"integration failed: {sol.message}")
        nfev += sol.nfev
        pieces.append((sol, a, float(sol.t[-1]), fraction))
        y = list(sol.y[:, -1])
        return sol.status == 1

    if not fly(ReelFraction("reel"), 0.0, (REEL_TIME_FACTOR * tau_r + REEL_SLACK_TIME) / w,
               [stop]):
        return pieces, nfev, math.nan
    t_stop = pieces[-1][2]
    t_held = t_stop + d / w
    if d > 0.0:
        fly(ReelFraction("ramp", t_stop, d / w), t_stop, t_held)
    if m.hold > 0.0:
        fly(ReelFraction("held"), t_held, t_held + m.hold / w)
    return pieces, nfev, t_held * w


def sample_pieces(pieces: list, m: Manoeuvre, samples_per_unit: float
                  ) -> tuple[np.ndarray, np.ndarray, list[np.ndarray]]:
    """Samples of the pieces (solution, t0, t1, tag) as :func:`integrate` samples its own:
    times (s), states, and which samples each piece owns (boolean masks).

    Examples
    --------
    >>> m = Manoeuvre(altitude=300e3, mass_a=1e5, mass_b=500.0, length_initial=20e3,
    ...               ratio=2.0, c=0.5, theta0=0.1, hold=0.5)
    >>> pieces, _, tau = fly_rate_law("a test", lambda s: (lambda t, y: [-m.c * m.orbit_rate
    ...                               * s(t) * y[0]]), [20e3], m, 0, rtol=1e-10, atol=1e-6,
    ...                               max_steps=None)
    >>> t, y, owned = sample_pieces(pieces, m, 20.0)
    >>> round(tau, 6), round(float(y[0, -1]), 3), [int(k.sum()) for k in owned]
    (1.386294, 10000.0, [29, 11])
    """
    w = m.orbit_rate
    per = min(samples_per_unit, limits.MAX_SERIES_SAMPLES / max(1.0, pieces[-1][2] * w))
    ts, ss = [], []
    for j, (sol, a, b, _) in enumerate(pieces):
        n = max(2, math.ceil((b - a) * w * per) + 1)
        tj = np.linspace(a, b, n)[(1 if j else 0):]
        ts.append(tj)
        ss.append(sol.sol(tj))
    t = np.concatenate(ts)
    sizes = np.cumsum([0, *(x.size for x in ts)])
    index = np.arange(t.size)
    owned = [(index >= lo) & (index < hi) for lo, hi in itertools.pairwise(sizes)]
    return t, np.concatenate(ss, axis=1), owned
