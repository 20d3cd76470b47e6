"""The 3-D dumbbell's integration: a reel-in and a hold of the tether's unit vector
(:mod:`tetherdyn.core.spatial`, the model and its derivation), the verdict (oscillating,
spinning or undetermined), the out-of-plane amplitude and the exact tension extremes.

With phi0 = phi_rate0 = 0 :func:`tetherdyn.simulate` runs the planar model instead and
returns its planar result (:func:`with_plane_keys` makes a 3-D one of it, the out-of-plane
fields zero). One segment of the run (right-hand side, tension, events) is a
:class:`SpatialSegment`; the result, :class:`SpatialSimulationResult`, is the planar
:class:`~tetherdyn.dynamics.trajectory_result.SimulationResult` with the out-of-plane
fields a 3-D run adds (:class:`SpatialResult`).
"""

from __future__ import annotations

import math
from dataclasses import dataclass, field, fields
from typing import Any, ClassVar

import numpy as np
from scipy.integrate import solve_ivp

from tetherdyn.core import checks as _checks
from tetherdyn.core import limits
from tetherdyn.core import slack as _slack
from tetherdyn.core.laws import LengthLaw
from tetherdyn.core.model import SEPARATRIX_ENERGY, turning_angle
from tetherdyn.core.spatial import (
    DEFAULT_HOLD_3D,
    angles,
    energy3,
    rhs,
    tension3,
    unit_rate,
    unit_vector,
    unit_vector_accel,
)

from .segments import DEFAULT_ATOL, DEFAULT_RTOL, _checked_run, _common_fields
from .segments import _Segment as _PlanarSegment
from .trajectory_result import SERIES, SPATIAL_SERIES, SimulationResult

#: A hold starting exactly at theta' = 0 is a turning point, not a change of sign: event
#: times within this (relative) distance of the hold's start are not counted.
_START_SLACK = 1e-12


def _result_class() -> type:
    return SpatialSimulationResult


def with_plane_keys(planar: Any) -> Any:
    """A planar result with the 3-D fields filled with zeros (phi = 0).

    Parameters
    ----------
    planar
        A :class:`~tetherdyn.dynamics.trajectory_result.SimulationResult`.

    Returns
    -------
    SpatialSimulationResult
        The same numbers, ``phi`` and ``phi_rate`` zero series, the out-of-plane scalars 0
        and ``out_of_plane_method`` "planar".

    Examples
    --------
    >>> import tetherdyn as td
    >>> r = with_plane_keys(td.simulate(0.3, 10.0, 0.2))
    >>> type(r).__name__, r.out_of_plane_method, float(abs(r.phi).max())
    ('SpatialSimulationResult', 'planar', 0.0)
    """
    cls = _result_class()
    base = {f.name: getattr(planar, f.name) for f in fields(planar)}
    return cls(**base, phi=np.zeros_like(planar.theta), phi_rate=np.zeros_like(planar.theta))


# --------------------------------------------------------------------------- simulation


def is_spatial(phi0: Any, phi_rate0: Any) -> bool:
    """Whether a start leaves the orbital plane (checks both values are finite).

    Parameters
    ----------
    phi0
        Start angle out of the plane, rad.
    phi_rate0
        Start d phi / d tau (nondimensional).

    Returns
    -------
    bool
        True when either is nonzero (the 3-D model is needed).

    Examples
    --------
    >>> is_spatial(0.0, 0.0), is_spatial(0.0, 1e-3)
    (False, True)
    """
    p = _checks.finite("phi0 (rad)", phi0)
    q = _checks.finite("phi_rate0 (nondimensional rate)", phi_rate0)
    return p != 0.0 or q != 0.0


#: Points per solver step at which theta is unwrapped: the angle moves by well under pi in a
#: quarter of an accurate step, so no turn is lost however fast the spin.
UNWRAP_POINTS_PER_STEP = 4


def _unwrapped_theta(sol: Any, t: np.ndarray) -> np.ndarray:
    """theta (rad, continuous: turns counted) at the times ``t`` of one segment.

    Unwrapping the output series alone loses turns once the spin is faster than half a turn
    per sample (an audit found theta_end = 101.2 for 201.8 at |theta'| ~ 300), so theta is
    unwrapped on the solver's own steps, subdivided, with the series times merged in.
    """
    steps = np.asarray(sol.t, dtype=float)
    frac = np.arange(UNWRAP_POINTS_PER_STEP) / UNWRAP_POINTS_PER_STEP
    sub = (steps[:-1, None] + frac[None, :] * np.diff(steps)[:, None]).ravel()
    inside = sub[(sub >= t[0]) & (sub <= t[-1])]
    fine = np.union1d(inside, t)
    y = _slack.Dense(sol.sol)(fine)
    theta = np.unwrap(angles(y[:3], y[3:])[0])
    return theta[np.searchsorted(fine, t)]


def passage_direction(y: np.ndarray) -> int:
    """Direction of a passage of theta through +-pi/2 at the state ``y`` = (e, e') (Hill
    frame, e_x = 0 there): +1 prograde (theta increasing), -1 retrograde.

    Examples
    --------
    >>> passage_direction(np.array([0.0, 1.0, 0.0, -0.5, 0.0, 0.0]))  # e_x falling at +pi/2
    1
    """
    ex, ey, dex, dey = float(y[0]), float(y[1]), float(y[3]), float(y[4])
    return 1 if ex * dey - ey * dex > 0.0 else -1


def _direction(state: str, reel: list[int], hold: list[int], rate_end: float) -> int:
    """A spin's direction: that of the passage of theta through +-pi/2 that decided it (the
    last of the reel-in, else the hold's first). Out of the plane theta' can change sign
    between passages, so its sign at the reel's end (``rate_end``, used only if no passage
    was seen) is not the spin's direction; the 3-D map records the same passage."""
    if state != "spinning":
        return 0
    if reel:
        return reel[-1]
    if hold:
        return hold[0]
    return 1 if rate_end > 0 else -1


@dataclass
class _SpatialSegments:
    """What the integration of the 3-D reel-in and hold gave (:func:`_integrate_spatial`)."""

    runs: list[tuple[SpatialSegment, Any, float, float, int]]
    """(segment, solve_ivp solution, tau start, tau end, phase tag) of each segment run."""
    y_end: np.ndarray
    """The state at the end of the reel-in."""
    hold: float
    """The hold simulated (shorter than asked when it ended at the first passage)."""
    nfev: int = 0
    status: int = 0
    message: str = "reel-in completed"
    tumbled: bool = False
    passages: int = 0
    sign_changes: int = 0
    reel_dirs: list[int] = field(default_factory=list)
    hold_dirs: list[int] = field(default_factory=list)
    turn_phi: list[float] = field(default_factory=list)
    hold_phi: list[float] = field(default_factory=list)


def _integrate_spatial(run: Any, y0: np.ndarray, budget: limits.Budget,
                       stop_at_passage: bool) -> _SpatialSegments:
    """The 3-D reel-in under the law (events: passages of theta through +-pi/2, turning
    points of phi), then the hold at 1/R (also theta' = 0; the first passage terminal with
    ``stop_at_passage``), each with dense output; the hold is skipped after a failure."""
    tau_r, hold = run.tau_r, run.hold
    reel = SpatialSegment(run.law, 1.0 / run.ratio)
    held = SpatialSegment(None, 1.0 / run.ratio)
    out = _SpatialSegments(runs=[], y_end=y0, hold=hold, turn_phi=[float(abs_phi(y0)[0])])
    for segment, t0, t1, tag in ((reel, 0.0, tau_r, 0), (held, tau_r, tau_r + hold, 1)):
        if t1 <= t0 or out.status != 0:
            continue
        sol = solve_ivp(budget.wrap(segment.fun), (t0, t1), out.y_end, method=run.method,
                        rtol=run.rtol, atol=run.atol, dense_output=True,
                        events=segment_events(segment, tag == 1 and stop_at_passage))
        out.nfev += sol.nfev
        if sol.status < 0:
            out.status = -1
            out.message = f"{('reel-in', 'hold')[tag]} integration failed: {sol.message}"
        after = sol.t_events[0] > t0 + _START_SLACK * max(1.0, t0)
        dirs = [passage_direction(y) for y in sol.y_events[0][after]]
        turns = list(abs_phi(sol.y_events[1]).ravel()) if sol.y_events[1].size else []
        ends = [float(abs_phi(sol.y[:, 0])[0]), float(abs_phi(sol.y[:, -1])[0])]
        out.turn_phi += turns + ends
        if tag == 0:
            out.tumbled = bool(np.any(after))
            out.reel_dirs = dirs
            out.y_end = sol.y[:, -1]
            out.runs.append((segment, sol, t0, t1, tag))
            continue
        out.hold_dirs = dirs
        out.passages = int(np.sum(after))
        out.hold_phi = turns + ends
        out.sign_changes = int(np.sum(sol.t_events[2] > t0 + _START_SLACK * max(1.0, t0)))
        if sol.status == 1:  # the terminal passage: spin seen, the verdict is known
            out.hold = float(sol.t[-1]) - t0
            out.message += (f"; hold ended at the first passage of theta through +-pi/2, "
                            f"tau = {float(sol.t[-1]):.6g}")
        else:
            out.message += "; hold completed" if out.status == 0 else ""
        out.runs.append((segment, sol, t0, t0 + out.hold, tag))
    return out


def _sampled(run: Any, runs: list[tuple[SpatialSegment, Any, float, float, int]],
             y0: np.ndarray, reel: SpatialSegment) -> tuple[Any, ...]:
    """The sampled series of the segments run (``samples_per_unit``; the angle unwrapped
    across them) and their merged exact tension scan; the initial state alone when no
    segment ran: ``(taus, ys, phases, lengths, tensions, thetas, scan)``, lists of arrays."""
    tau_r = run.tau_r
    taus, ys, phases, lengths, tensions, thetas = [], [], [], [], [], []
    for segment, sol, t0, t1, tag in runs:
        n = max(2, math.ceil((t1 - t0) * run.samples_per_unit) + 1)
        t = np.linspace(t0, t1, n)
        y = _slack.Dense(sol.sol)(t)
        theta_run = _unwrapped_theta(sol, t)
        if thetas:  # continue from the previous segment's last angle
            theta_run += 2.0 * math.pi * round((thetas[-1][-1] - theta_run[0]) / (2.0 * math.pi))
        thetas.append(theta_run)
        taus.append(t)
        ys.append(y)
        phases.append(np.full(n, tag, dtype=np.int8))
        lengths.append(segment.arrays(t)[0])
        tensions.append(segment.tensions(t, y))
    if runs:
        scan = _slack.merge([segment.tension_scan(sol) for segment, sol, *_ in runs])
    else:  # zero-duration manoeuvre, no hold: the initial state only
        taus, ys = [np.array([0.0])], [y0.reshape(6, 1)]
        phases, lengths = [np.zeros(1, np.int8)], [np.ones(1)]
        t_0 = reel.tension(0.0, y0) if tau_r > 0 else tension3(y0, 1.0, 0.0, 0.0)
        tensions = [np.array([t_0])]
        scan = _slack.Scan(minimum=t_0, minimum_t=0.0, maximum=t_0, maximum_t=0.0,
                           intervals=[(0.0, 0.0)] if t_0 <= 0.0 else [])
    return taus, ys, phases, lengths, tensions, thetas, scan


def simulate_spatial(  # noqa: PLR0913 (the public run: scipy solve_ivp's options and the model's)
    c: float,
    ratio: float,
    theta0: float,
    omega0: float = 0.0,
    phi0: float = 0.0,
    phi_rate0: float = 0.0,
    *,
    hold: float | None = None,
    stop_at_passage: bool | None = None,
    law: str | LengthLaw = "exponential",
    rtol: float = DEFAULT_RTOL,
    atol: float = DEFAULT_ATOL,
    method: str = "DOP853",
    samples_per_unit: float = limits.SAMPLES_PER_UNIT,
    stop_ramp: float = 0.0,
    max_steps: float | None = limits.SIMULATE_MAX_STEPS,
    progress: Any = None,
) -> Any:
    """Reel in from (theta0, omega0, phi0, phi_rate0) in 3-D, then hold for ``hold``.

    Parameters
    ----------
    c, ratio, theta0, omega0, phi0, phi_rate0, law, rtol, atol, method, samples_per_unit
        As :func:`~tetherdyn.dynamics.trajectory.simulate`; ``phi0`` and ``phi_rate0`` are
        positional here.
    stop_ramp, max_steps, progress
        As :func:`~tetherdyn.dynamics.trajectory.simulate` (the cap's estimate counts the
        out-of-plane rate in the spin).
    hold
        Nondimensional duration of the hold after the reel-in (>= 0). None:
        :data:`DEFAULT_HOLD_3D`, ended early at the first passage of theta through
        +-pi/2 (the verdict is then known). The result's ``hold`` is the hold simulated.
    stop_at_passage
        End the hold at the first passage (default: only for the default hold).

    Returns
    -------
    SpatialSimulationResult
        Every planar field, with ``energy`` = E3 at the end of the reel-in, ``state``
        "oscillating" (E3 < 3/2, certain), "spinning" (theta passed +-pi/2 during the
        reel-in or the hold) or "undetermined" (E3 >= 3/2 and no passage within the hold),
        ``amplitude`` = asin(sqrt(2 E3 / 3)) (a bound on the angle between the tether and
        the local vertical, attained in the plane) when oscillating, ``tension_min``,
        ``tension_max`` and ``slack_intervals`` exact to the integrator's tolerance
        (tension in m_bar Omega^2 L_i); plus the fields of
        :class:`SpatialResult`. Runs even at phi0 = phi_rate0 = 0 (then
        it agrees with the planar integrator to the tolerance, not bit for bit;
        :func:`tetherdyn.simulate` dispatches such calls to the planar code).

    Raises
    ------
    ValueError
        Bad inputs (ranges in :mod:`tetherdyn.core.limits`) or work beyond ``max_steps``.

    Examples
    --------
    A 10:1 retrieval from the lower equilibrium of c~ = 0.2, 1 deg out of plane:

    >>> import math
    >>> r = simulate_spatial(0.2, 10.0, 0.1373, 0.0, math.radians(1.0), 0.0, hold=5.0)
    >>> r.state, round(math.degrees(r.out_of_plane_amplitude), 2)
    ('oscillating', 9.96)
    >>> r.tension_slack, round(r.tension_min, 4), r.slack  # slack: the abrupt stop pushes
    (False, 0.245, True)
    """
    if stop_at_passage is None:
        stop_at_passage = hold is None
    run = _checked_run(c, ratio, theta0, omega0, DEFAULT_HOLD_3D if hold is None else hold,
                       law, rtol, atol, method, samples_per_unit, max_steps, stop_ramp,
                       phi0=phi0, phi_rate0=phi_rate0)
    c, ratio, theta0, omega0, hold = run.c, run.ratio, run.theta0, run.omega0, run.hold
    phi0, phi_rate0, the_law, tau_r = run.phi0, run.phi_rate0, run.law, run.tau_r
    budget = limits.Budget("simulate (3-D)", run.max_steps, run.method, tau_r + hold, progress,
                           hint=lambda y: f"|e'| = {float(np.linalg.norm(y[3:])):.3g}: it "
                                          "spins up, which shortens every step")
    y0 = np.concatenate([unit_vector(theta0, phi0), unit_rate(theta0, phi0, omega0,
                                                              phi_rate0)])
    reel = SpatialSegment(the_law, 1.0 / ratio)
    seg = _integrate_spatial(run, y0, budget, bool(stop_at_passage))
    y_end, hold = seg.y_end, seg.hold
    taus, ys, phases, lengths, tensions, thetas, scan = _sampled(run, seg.runs, y0, reel)

    tau_all = np.concatenate(taus)
    y_all = np.concatenate(ys, axis=1)
    t_all = np.concatenate(tensions)
    theta, phi, theta_rate, phi_rate = angles(y_all[:3], y_all[3:])
    if thetas:
        theta = np.concatenate(thetas)
    theta += 2.0 * math.pi * round((theta0 - theta[0]) / (2.0 * math.pi))
    i_end = int(np.searchsorted(tau_all, tau_r, side="right")) - 1 if seg.runs and tau_r > 0 \
        else 0
    th_end, ph_end, dth_end, dph_end = (float(v) for v in angles(y_end[:3], y_end[3:]))
    th_end += 2.0 * math.pi * round((float(theta[i_end]) - th_end) / (2.0 * math.pi))
    e_end = float(energy3(y_end[:3], y_end[3:]))
    _checks.finite_results("simulate (3-D)", {"theta_end": th_end, "phi_end": ph_end,
                                              "energy": e_end, "state": y_all,
                                              "tension": t_all})
    oscillating = e_end < SEPARATRIX_ENERGY
    if oscillating:
        state = "oscillating"
    elif seg.tumbled or seg.passages:
        state = "spinning"
    else:
        state = "undetermined"
    if hold > 0.0 and seg.hold_phi:
        oop, how = max(seg.hold_phi), "hold maximum"
    else:
        w2 = (dth_end + 1.0) ** 2 + 3.0 * math.cos(th_end) ** 2
        oop, how = math.sqrt(ph_end**2 + dph_end**2 / w2), "small-phi energy"

    return _result_class()(
        **_common_fields(run, scan, hold, seg.sign_changes),
        theta_end=th_end, omega_end=dth_end, energy=e_end, state=state,
        direction=_direction(state, seg.reel_dirs, seg.hold_dirs, dth_end),
        amplitude=float(turning_angle(e_end)) if oscillating else None,
        tumbled=seg.tumbled, nfev=int(seg.nfev), status=seg.status, message=seg.message,
        tau=tau_all, theta=theta, omega=theta_rate, length=np.concatenate(lengths),
        tension=t_all, phase=np.concatenate(phases),
        phi0=phi0, phi_rate0=phi_rate0, phi_end=ph_end, phi_rate_end=dph_end,
        phi_max=float(max(seg.turn_phi)), out_of_plane_amplitude=float(oop),
        out_of_plane_method=how, passages=seg.passages, phi=phi, phi_rate=phi_rate,
    )


# ---- one segment of a 3-D run (reel-in or hold) --------------------------------------
class SpatialSegment(_PlanarSegment):
    """The planar segment's length (the law, or the hold at 1/R) with the 3-D right-hand
    side and tension."""

    def fun(self, t: float, y: np.ndarray) -> list[float]:
        return rhs(y, self.log_rate(t))

    def tension(self, t: float, y: np.ndarray) -> float:
        return tension3(y, *self.values(t))

    def tensions(self, t: np.ndarray, y: np.ndarray) -> np.ndarray:
        """The tension at times ``t`` (1-D) of states ``y`` (shape (6, t.size)), vectorised:
        :func:`tension3` term by term (:func:`unit_vector_accel` is plain arithmetic)."""
        ell, acc = self.arrays(t)
        if self.law is None:
            k = np.zeros_like(t)
        else:
            k = np.asarray(self.law.rate(t), float) / ell
        lam = unit_vector_accel(*y, k)[3]
        return ell * lam - acc

    def tension_scan(self, sol: Any) -> _slack.Scan:
        """Exact tension extremes and slack intervals of this segment on ``sol``'s dense
        output (:func:`tetherdyn.core.slack.scan`, turning points by bounded minimisation)."""
        dense = _slack.Dense(sol.sol)
        return _slack.scan(lambda t: self.tensions(t, dense(t)), sol.t)


def segment_events(segment: SpatialSegment, stop_at_passage: bool = False) -> list[Any]:
    """e_x = 0 (theta through +-pi/2; terminal if ``stop_at_passage``), phi' = 0
    (e_z' = 0), theta' = 0."""
    def horizontal(t: float, y: np.ndarray) -> float:
        return float(y[0])

    def phi_turn(t: float, y: np.ndarray) -> float:
        return float(y[5])

    def theta_turn(t: float, y: np.ndarray) -> float:
        return float(y[0] * y[4] - y[1] * y[3])

    horizontal.terminal = stop_at_passage  # type: ignore[attr-defined]
    return [horizontal, phi_turn, theta_turn]


def abs_phi(y: np.ndarray) -> np.ndarray:
    """|phi| (rad) of one state (shape (6,): e, e') or of states in rows (shape (k, 6)),
    as an array of 1 or k values."""
    y = np.atleast_2d(np.asarray(y, float))
    return np.abs(np.arctan2(y[..., 2], np.hypot(y[..., 0], y[..., 1])))


# ---- the result of a 3-D run -------------------------------------------------------
@dataclass(kw_only=True)
class SpatialResult:
    """Out-of-plane fields a 3-D run adds to
    :class:`~tetherdyn.dynamics.trajectory_result.SimulationResult`.

    Mixed into :class:`SpatialSimulationResult` (a planar run returns the planar
    :class:`~tetherdyn.dynamics.trajectory_result.SimulationResult`, which has none of them).

    Parameters
    ----------
    phi0, phi_rate0
        The start out of the orbital plane: angle (rad, toward the orbit normal) and
        d phi / d tau (nondimensional).
    phi_end, phi_rate_end
        phi (rad) and phi' at the end of the reel-in.
    phi_max
        max |phi| over the whole run, rad.
    out_of_plane_amplitude
        Amplitude of the out-of-plane libration after the reel-in, rad.
    out_of_plane_method
        How it was found: "hold maximum", "small-phi energy" or "planar".
    passages
        Passages of theta through +-pi/2 during the hold.
    phi, phi_rate
        The time series of phi (rad) and phi' at the result's ``tau``.

    Examples
    --------
    >>> SpatialResult().out_of_plane_method
    'planar'
    """

    phi0: float = 0.0
    """Start angle out of the orbital plane, rad."""
    phi_rate0: float = 0.0
    """Start d phi / d tau (nondimensional)."""
    phi_end: float = 0.0
    """phi at the end of the reel-in, rad."""
    phi_rate_end: float = 0.0
    """phi' at the end of the reel-in (nondimensional)."""
    phi_max: float = 0.0
    """max |phi| over the whole run (reel-in and hold), rad, from the turning points
    phi' = 0 found by root finding on the dense output and the ends of each phase."""
    out_of_plane_amplitude: float = 0.0
    """Amplitude of the out-of-plane libration after the reel-in, rad: max |phi| over the
    hold (turning points and the hold's ends). With no hold, the small-phi estimate
    sqrt(phi^2 + phi'^2 / w^2), w^2 = (theta' + 1)^2 + 3 cos^2 theta, at the reel's end."""
    out_of_plane_method: str = "planar"
    """How ``out_of_plane_amplitude`` was found: "hold maximum", "small-phi energy" or
    "planar" (phi identically 0)."""
    passages: int = 0
    """Passages of theta through +-pi/2 (e_x = 0) during the hold."""
    phi: np.ndarray | None = field(default=None, repr=False)
    phi_rate: np.ndarray | None = field(default=None, repr=False)

    SPATIAL_KEYS = ("phi0", "phi_rate0", "phi_end", "phi_rate_end", "phi_max",
                    "out_of_plane_amplitude", "out_of_plane_method", "passages")


@dataclass(kw_only=True, repr=False)  # SimulationResult's short repr, not the fields'
class SpatialSimulationResult(SimulationResult, SpatialResult):
    """A :class:`~tetherdyn.dynamics.trajectory_result.SimulationResult` with the out-of-plane
    fields of :class:`SpatialResult`; what :func:`tetherdyn.simulate` returns for a start out
    of the orbital plane (phi0 or phi_rate0 nonzero).

    In a 3-D run ``energy`` is E3 and ``state`` may be "undetermined" (E3 >= 3/2 and no
    passage of theta through +-pi/2 within ``hold``).

    Parameters
    ----------
    **fields
        Those of both parents (angles rad, rates and times nondimensional, tension in
        m_bar Omega^2 L_i), by keyword.

    Examples
    --------
    >>> import tetherdyn as td
    >>> r = td.simulate(0.2, 10.0, 0.14, phi0=0.01)
    >>> type(r).__name__, r.state
    ('SpatialSimulationResult', 'oscillating')
    """

    DEPRECATED_KEYS: ClassVar[tuple[str, ...]] = ()  # its out-of-plane keys are its own

    def series_fields(self) -> dict[str, tuple[str, str]]:
        """The planar series and phi, phi_rate (:data:`SPATIAL_SERIES`), in file order."""
        return {**SERIES, **SPATIAL_SERIES}

    def _shown(self) -> list[tuple[str, str]]:
        from tetherdyn.files.reprs import number as n

        rows = SimulationResult._shown(self)
        rows.insert(3, ("out_of_plane_amplitude", n(self.out_of_plane_amplitude, "rad")))
        return rows

    def summary(self) -> dict[str, Any]:
        """The scalar outcome, planar keys and :data:`SpatialResult.SPATIAL_KEYS`.

        Returns
        -------
        dict
            Plain Python values (angles rad), JSON-ready.

        Examples
        --------
        >>> import tetherdyn as td
        >>> s = td.simulate(0.2, 10.0, 0.14, phi0=0.01).summary()
        >>> s["out_of_plane_method"], round(s["phi0"], 3)
        ('hold maximum', 0.01)
        """
        out = SimulationResult.summary(self)
        out.update({k: getattr(self, k) for k in SpatialResult.SPATIAL_KEYS})
        return out
