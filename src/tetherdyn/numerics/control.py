"""The compiled numerics of the controlled maps (:mod:`tetherdyn.maps.control`).

One compiled right-hand side (:func:`_rhs`) flies every controller; it compiles the laws'
own float definitions from :mod:`tetherdyn.core.control` (one implementation of each), and
branches on the phase of the run. The integrator is adaptive DOP853 on the 4-state
(theta, theta', L~ or ln L~, L~'), the tableau and step control of
the planar reference (:mod:`tetherdyn.numerics.primitives`). A flight runs in one of two modes:

- a *run* (:data:`MODE_RUN`: runs, design windows, dispersion samples) locates the least
  and the greatest tension inside every step (cubic Hermite samples of the state, then
  golden section with true sub-steps);
- a *map cell* (:data:`MODE_MAP`) needs the verdict first: its least tension is the least
  over the accepted steps' ends and their stages (no extra evaluation; it errs high by up to
  ~1e-2 of the tension's scale, see :data:`FAST_RTOL`), and a rate-law cell that is
  certainly spinning is retired at once (:data:`SPIN_EXIT`).

A rate law's stop (ln L~ = its target) is found at the accepted steps' ends, as SciPy's
events, and also inside a step, where the step's cubic Hermite interpolant of ln L~ dips
below the target and a true sub-step confirms it (a length that dips below 1/R and comes back
within one step); either is landed on by Illinois regula falsi. A dip that stays above the
target by less than :data:`GRAZE` is recorded (``graze``): the stop's time, and so the
verdict, then hangs on the integration's accuracy, and a map flies that cell again tightly.

A map's cells are flown in lock-step (:func:`control_rows`, :func:`lockstep_cells`): many
cells advanced stage by stage together, the innermost loops over cells (vectorised), each
cell with its own step size under the same control as a single flight, in MODE_MAP; the
scalar kernels above take each cell's events (a rate law's stop, graze and spin exit, a
tension law's end of command) and the cells left in doubt (:data:`DOUBT`).
"""

from __future__ import annotations

import math

import numba as nb
import numpy as np

from tetherdyn.core import control as _control
from tetherdyn.core.model import (
    OSCILLATING,
    SEPARATRIX_ENERGY,
    SPINNING_PROGRADE,
    SPINNING_RETROGRADE,
    spin_exit_energy,
)

from .primitives import (
    E3_WEIGHT,
    FIRST_STEP,
    LAW_EXPONENTIAL,
    MAX_FACTOR,
    MIN_FACTOR,
    MIN_STEP_REL,
    N_STAGES,
    P_C,
    P_RAMP,
    P_RAMP_START,
    SAFETY,
    TABLEAU,
    check_length_law,
    dop853_error,
    dop853_growth,
    dop853_shrink,
    dop853_solution,
    dop853_stage,
    fast_sin,
    known_length,
    length,
    log_rate,
)

__all__ = ["CELL_FIELDS", "control_cell", "control_row", "control_rows", "lockstep_cells",
           "sample_cells"]

#: The DOP853 tableau and step control are the reference integrator's (one definition).
_A, _B, _C, _E3, _E5 = TABLEAU
#: Tolerances of a map's fast pass and of its tight pass (rtol; atol = rtol/100). Measured
#: against the tight flight (:func:`control_cells` at REFERENCE_RTOL) on 16 x 16
#: (theta0, c~) grids, theta0 to +-1.55 rad, c~ 0.05 to 0.74, R = 3, 10 and 30, with and
#: without a stop ramp, over the cells within 0.5 of E = 3/2 (``benchmarks/control_speed.py
#: --audit``): the lock-step fast pass's largest end-energy error was 8.1e-5 for rate
#: damping (k = -0.3 to 1.5; at rtol 1e-5 a stop found or missed inside a step cost 0.8 at
#: R = 30) and 9.3e-6 for tension laws whose tension stayed inside its limits. Where a
#: tension met a limit (the tether slack under T~min = 0, a floor or a ceiling) the kink
#: costs the integrator its order and the error estimate its meaning: 2.5e-3 (Kissel,
#: g = -1.5) and 2.1e-2 (Rupp, a = 40, b = 5; 0.5 at rtol 1e-5, where flying such cells
#: again cost more than the rtol saved).
FAST_RTOL, REFERENCE_RTOL = 1e-6, 1e-12
#: A map's cells whose fast-pass end energy is within this of 3/2 are flown again: 250
#: times the worst fast-pass error above (a tension inside its limits). No cell outside it
#: changed its verdict.
DOUBT = 2e-2
#: ... and within this, a tension law's cells whose tension met a limit (12 times the worst
#: error above).
KINKED_DOUBT = 0.25
#: The second pass of a map's doubtful cells, in lock-step (rtol), and the band around 3/2
#: (and above a rate law's stop) within which its cells are flown a third time, tightly,
#: widened to MEDIUM_SHARE of the two passes' difference: the second pass's end energies
#: were within 9.4e-8 of the tight flight's for smooth cells (1000 times less than the band)
#: and within 1.0e-5 where the tension met a limit, at most 4e-3 of the difference (25 times
#: less than MEDIUM_SHARE).
MEDIUM_RTOL, MEDIUM_DOUBT, MEDIUM_SHARE = 1e-9, 1e-4, 0.1
#: A rate-law cell whose reel came within this of its stop (ln L~ above the target by less,
#: at a local minimum of the length) without reaching it is flown again as well.
GRAZE = 1e-2
#: A map's rate-law cell is retired as certainly spinning once E exceeds this while
#: k theta' <= 0: then |theta'| > 1, the reel rate s (-c~ + k theta') <= 0, and
#: dE/dtau = -2 (L~'/L~) theta' (1 + theta') >= 0 until the stop, after which E is
#: conserved (:func:`tetherdyn.core.model.spin_exit_energy`, with the open-loop map's margin
#: :data:`tetherdyn.maps.spec.SPIN_EXIT_MARGIN`, 0.05: 600 times the worst rate-law
#: fast-pass energy error above).
SPIN_EXIT = spin_exit_energy(True, 0.05)
#: A rate law whose reel has not stopped by this many open-loop reel-in times (plus
#: :data:`REEL_SLACK_TIME`) is stopped there and flagged (``finished`` 0).
REEL_TIME_FACTOR, REEL_SLACK_TIME = 4.0, 20.0
#: Iterations of the secant search that lands a step on the reel's stop (ln L~ = target).
STOP_SECANT_ITERATIONS = 60
#: ... and its tolerance on ln L~ (relative): the stop's time is then exact to ~1e-15 / c~.
STOP_TOL = 1e-15
#: ... and in a map's lock-step fast pass, whose energies are good to ~1e-3 anyway: the stop's
#: time is then exact to ~1e-11 / c~ (a landing costs a DOP853 step per iteration).
MAP_STOP_TOL = 1e-11
#: Phases of a run: a tension law with the commanded law, with the commanded length held;
#: a rate law at its full rate, in its stop ramp, and its length held after the stop
#: (numpy scalars where one kernel passes them to another: see
#: :data:`tetherdyn.numerics.primitives.TYPED_HOLD`).
PH_TENSION, PH_TENSION_HELD, PH_RATE, PH_RATE_RAMP, PH_HELD = (np.int64(k) for k in range(5))
#: Modes of a flight (see the module docstring).
MODE_MAP, MODE_RUN = np.int64(0), np.int64(1)
#: Fields of a cell's result row (:func:`control_cell`).
CELL_FIELDS = ("state", "energy_end", "theta_end", "omega_end", "tau_reel", "length_end",
               "tension_min", "tension_max", "tension_saturated", "speed_min", "speed_max",
               "accel_min", "accel_max", "tumbled", "finished", "nfev", "series",
               "length_final", "graze", "early")
(F_STATE, F_E, F_TH, F_OM, F_TAU, F_LEN, F_TMIN, F_TMAX, F_SAT, F_VMIN, F_VMAX, F_AMIN,
 F_AMAX, F_TUMBLED, F_FINISHED, F_NFEV, F_SERIES, F_LEN_FINAL, F_GRAZE,
 F_EARLY) = range(len(CELL_FIELDS))
N_FIELDS = len(CELL_FIELDS)
#: Rows of a flight's work array: two sets of DOP853 stages (rows 0-12, 13-25), the
#: refinement's four vectors (26-29), the flight's four (30-33) and the state (34).
N_WORK = 2 * N_STAGES + 11

_tension_cmd = nb.njit(cache=True, inline="always")(_control.commanded_tension)
_tension_rhs = nb.njit(cache=True, inline="always")(_control.tension_rhs)
_rate_log = nb.njit(cache=True, inline="always")(_control.rate_log)


@nb.njit(cache=True, inline="always")
def _ramp(t: float, t1: float, d: float) -> tuple[float, float]:
    """(s, ds/dtau) of the rate law's stop ramp started at t1, of duration d."""
    sig = min(max((t - t1) / d, 0.0), 1.0)
    return 0.5 * (1.0 + math.cos(math.pi * sig)), -0.5 * math.pi * math.sin(math.pi * sig) / d


@nb.njit(cache=True, inline="always")
def _commanded(phase: int, law: int, lawp: np.ndarray, held: float, t: float) -> float:
    """L~c of a tension law at tau = t in ``phase`` (``held`` once the command is held)."""
    if phase == PH_TENSION_HELD:
        return held
    if law == LAW_EXPONENTIAL and t <= lawp[P_RAMP_START]:
        return math.exp(-lawp[P_C] * t)  # known_length's own formula, before the ramp
    return known_length(law, lawp, t)


@nb.njit(cache=True, inline="always")  # inlined: Rupp's map 13 % faster, rate laws as fast
def _rhs(phase: int, gp: np.ndarray, law: int, lawp: np.ndarray, held: float, t1: float,
         t: float, y: np.ndarray, out: np.ndarray) -> float:
    """The controlled equations in ``phase``: fills out = y' and returns the tension T~."""
    th, om, x, v = y[0], y[1], y[2], y[3]
    if phase == PH_TENSION or phase == PH_TENSION_HELD:
        lc = _commanded(phase, law, lawp, held, t)
        tension = _tension_cmd(gp[0], gp[1], gp[2], gp[3], gp[4], x, v, om, lc)
        out[0], out[1], out[2], out[3] = _tension_rhs(th, om, x, v, tension)
        return tension
    s, ds = 1.0, 0.0
    if phase == PH_RATE_RAMP:
        s, ds = _ramp(t, t1, lawp[P_RAMP])
    elif phase == PH_HELD:
        s = 0.0
    c = lawp[P_C]
    r = _rate_log(gp[0], c, om, s)
    om_dot = -2.0 * r * (1.0 + om) - 1.5 * math.sin(2.0 * th)
    out[0], out[1], out[2], out[3] = om, om_dot, r, 0.0
    ell = math.exp(x)
    r_dot = ds * (-c + gp[0] * om) + s * gp[0] * om_dot
    return ell * ((om + 1.0) ** 2 - 1.0 + 3.0 * math.cos(th) ** 2) - ell * (r * r + r_dot)


@nb.njit(cache=True)
def _rate_deriv(phase: int, gp: np.ndarray, lawp: np.ndarray, t1: float, t: float,
                y: np.ndarray, out: np.ndarray) -> None:
    """y' of a rate law in ``phase`` (as :func:`_rhs`, without the tension a stage does not
    need: two transcendental calls fewer)."""
    s = 1.0
    if phase == PH_RATE_RAMP:
        s = _ramp(t, t1, lawp[P_RAMP])[0]
    elif phase == PH_HELD:
        s = 0.0
    om = y[1]
    r = _rate_log(gp[0], lawp[P_C], om, s)
    out[0], out[1], out[2], out[3] = om, -2.0 * r * (1.0 + om) - 1.5 * math.sin(2.0 * y[0]), \
        r, 0.0


@nb.njit(cache=True)
def _step(phase: int, gp: np.ndarray, law: int, lawp: np.ndarray, held: float, t1: float,
          t: float, y: np.ndarray, h: float, K: np.ndarray, ynew: np.ndarray,
          tmp: np.ndarray) -> tuple[float, float]:
    """One DOP853 step of size h (K[0] holds f(t, y)); fills K and ynew.

    Returns T~ at the step's end and the least T~ over its interior stages (a tension law's,
    which its stages compute anyway; inf for a rate law)."""
    least = math.inf
    if phase >= PH_RATE:
        for s in range(1, N_STAGES):
            dop853_stage(s, h, y, K, tmp)
            _rate_deriv(phase, gp, lawp, t1, t + _C[s] * h, tmp, K[s])
    else:
        for s in range(1, N_STAGES):
            dop853_stage(s, h, y, K, tmp)
            least = min(least, _rhs(phase, gp, law, lawp, held, t1, t + _C[s] * h, tmp, K[s]))
    dop853_solution(h, y, K, ynew)
    return _rhs(phase, gp, law, lawp, held, t1, t + h, ynew, K[N_STAGES]), least


@nb.njit(cache=True)
def _observe(res: np.ndarray, phase: int, t: float, y: np.ndarray, dy: np.ndarray,
             tension: float, gp: np.ndarray, h: float, ser: np.ndarray) -> None:
    """Fold one accepted point into the run's extremes (tension, reel speed and accel) and,
    while ``ser`` has rows left, record it there: (tau, theta, theta', L~, L~', T~)."""
    if phase <= PH_TENSION_HELD:
        speed, accel = y[3], dy[3]
        if tension <= gp[2] or tension >= gp[3]:
            res[F_SAT] += h
    else:
        ell = math.exp(y[2])
        speed = ell * dy[2]
        accel = ell * ((y[1] + 1.0) ** 2 - 1.0 + 3.0 * math.cos(y[0]) ** 2) - tension
    res[F_TMIN] = min(res[F_TMIN], tension)
    res[F_TMAX] = max(res[F_TMAX], tension)
    res[F_VMIN] = min(res[F_VMIN], speed)
    res[F_VMAX] = max(res[F_VMAX], speed)
    res[F_AMIN] = min(res[F_AMIN], accel)
    res[F_AMAX] = max(res[F_AMAX], accel)
    if abs(y[0]) > 0.5 * math.pi:
        res[F_TUMBLED] = 1.0
    n = int(res[F_SERIES])
    if n < ser.shape[0]:
        length = y[2] if phase <= PH_TENSION_HELD else math.exp(y[2])
        ser[n, 0], ser[n, 1], ser[n, 2] = t, y[0], y[1]
        ser[n, 3], ser[n, 4], ser[n, 5] = length, speed, tension
        res[F_SERIES] = n + 1


#: Interior samples per accepted step at which a run interpolates the tension (cubic Hermite
#: of the state from its ends), and the golden-section iterations that refine a dip found
#: there with true sub-steps (exact to the integrator's tolerance).
TENSION_SAMPLES, TENSION_GOLDEN = 7, 20
_GOLD = 0.5 * (math.sqrt(5.0) - 1.0)


@nb.njit(cache=True)
def _probe(phase: int, gp: np.ndarray, law: int, lawp: np.ndarray, held: float, t1: float,
           t: float, y: np.ndarray, f0: np.ndarray, h: float, K: np.ndarray,
           ynew: np.ndarray, tmp: np.ndarray) -> float:
    """The tension a sub-step of size h from (t, y) reaches (f0 = f(t, y))."""
    for i in range(4):
        K[0, i] = f0[i]
    return _step(phase, gp, law, lawp, held, t1, t, y, h, K, ynew, tmp)[0]


@nb.njit(cache=True)
def _golden(phase: int, gp: np.ndarray, law: int, lawp: np.ndarray, held: float,
            t1: float, t: float, y: np.ndarray, f0: np.ndarray, h: float, at: float,
            sgn: float, res: np.ndarray, w: np.ndarray) -> float:
    """The least of sgn T~ near u = ``at`` of the step [t, t + h], by golden section with
    true sub-steps (sgn = 1: the least tension; -1: minus the greatest)."""
    K = w[N_STAGES + 1:2 * N_STAGES + 2]
    ynew, tmp = w[2 * N_STAGES + 4], w[2 * N_STAGES + 5]
    width = 1.0 / (TENSION_SAMPLES + 1.0)
    a, b = max(at - width, 0.0), min(at + width, 1.0)
    c = b - _GOLD * (b - a)
    d = a + _GOLD * (b - a)
    fc = sgn * _probe(phase, gp, law, lawp, held, t1, t, y, f0, c * h, K, ynew, tmp)
    fd = sgn * _probe(phase, gp, law, lawp, held, t1, t, y, f0, d * h, K, ynew, tmp)
    res[F_NFEV] += 2 * N_STAGES
    for _ in range(TENSION_GOLDEN):
        if fc < fd:
            b, d, fd = d, c, fc
            c = b - _GOLD * (b - a)
            fc = sgn * _probe(phase, gp, law, lawp, held, t1, t, y, f0, c * h, K, ynew, tmp)
        else:
            a, c, fc = c, d, fd
            d = a + _GOLD * (b - a)
            fd = sgn * _probe(phase, gp, law, lawp, held, t1, t, y, f0, d * h, K, ynew, tmp)
        res[F_NFEV] += N_STAGES
    return min(fc, fd)


@nb.njit(cache=True)
def _interior_extremes(phase: int, gp: np.ndarray, law: int, lawp: np.ndarray,
                       held: float, t1: float, t: float, y: np.ndarray, f0: np.ndarray,
                       h: float, y1: np.ndarray, f1: np.ndarray, left: float,
                       right: float, res: np.ndarray, w: np.ndarray) -> None:
    """Fold the least and the greatest tension inside an accepted step [t, t + h] into
    ``res`` (a run's).

    The tension is sampled once on the step's cubic Hermite interpolant; a dip below both
    ends and below the run's least so far (a peak above both and above its greatest) is
    refined by golden section with true sub-steps (:func:`_golden`, on the second half of
    the work array ``w``)."""
    yh, out = w[2 * N_STAGES + 2], w[2 * N_STAGES + 3]
    low, at_low = min(left, right), -1.0
    high, at_high = max(left, right), -1.0
    for k in range(1, TENSION_SAMPLES + 1):
        u = k / (TENSION_SAMPLES + 1.0)
        h00 = (1.0 + 2.0 * u) * (1.0 - u) ** 2
        h10 = u * (1.0 - u) ** 2
        h01 = u * u * (3.0 - 2.0 * u)
        h11 = u * u * (u - 1.0)
        for i in range(4):
            yh[i] = h00 * y[i] + h10 * h * f0[i] + h01 * y1[i] + h11 * h * f1[i]
        tens = _rhs(phase, gp, law, lawp, held, t1, t + u * h, yh, out)
        res[F_NFEV] += 1
        if tens < low:
            low, at_low = tens, u
        if tens > high:
            high, at_high = tens, u
    if at_low >= 0.0 and low < res[F_TMIN]:
        res[F_TMIN] = min(res[F_TMIN],
                          _golden(phase, gp, law, lawp, held, t1, t, y, f0, h, at_low, 1.0,
                                  res, w))
    if at_high >= 0.0 and high > res[F_TMAX]:
        res[F_TMAX] = max(res[F_TMAX],
                          -_golden(phase, gp, law, lawp, held, t1, t, y, f0, h, at_high,
                                   -1.0, res, w))


@nb.njit(cache=True)
def _dip(x0: float, x1: float, r0: float, r1: float, h: float) -> tuple[float, float]:
    """(u, x) of the least interior minimum of the cubic Hermite interpolant of x over a step
    (x0, x1 its ends, r0, r1 their slopes, u the step's fraction), or (-1, inf)."""
    # p(u) = x0 + m0 u + (3 dx - 2 m0 - m1) u^2 + (m0 + m1 - 2 dx) u^3, m = h r
    m0, m1, dx = h * r0, h * r1, x1 - x0
    a3, a2 = m0 + m1 - 2.0 * dx, 3.0 * dx - 2.0 * m0 - m1
    # p'(u) = 3 a3 u^2 + 2 a2 u + m0 = 0; a minimum where p'' = 6 a3 u + 2 a2 > 0
    best_u, best_x = -1.0, math.inf
    qa, qb, qc = 3.0 * a3, 2.0 * a2, m0
    if qa == 0.0:
        roots = (-qc / qb if qb != 0.0 else -1.0, -1.0)
    else:
        disc = qb * qb - 4.0 * qa * qc
        if disc < 0.0:
            return best_u, best_x
        sq = math.sqrt(disc)
        roots = ((-qb - sq) / (2.0 * qa), (-qb + sq) / (2.0 * qa))
    for u in roots:
        if 0.0 < u < 1.0 and 6.0 * a3 * u + 2.0 * a2 > 0.0:
            x = x0 + u * (m0 + u * (a2 + u * a3))
            if x < best_x:
                best_u, best_x = u, x
    return best_u, best_x


@nb.njit(cache=True)
def _land(phase: int, gp: np.ndarray, law: int, lawp: np.ndarray, t: float, y: np.ndarray,
          hi: float, fhi: float, target: float, K: np.ndarray, ynew: np.ndarray,
          tmp: np.ndarray, res: np.ndarray, tol: float) -> tuple[float, float, float]:
    """Land a step from (t, y) on ln L~ = target, bracketed by 0 and hi (fhi = its ln L~ less
    the target, <= 0): Illinois regula falsi on the step size. K[0] holds f(t, y); fills K
    and ynew with the landing step. Returns its size, the tension at its end and the least
    over its stages. ``tol``: the tolerance on ln L~ (relative)."""
    lo, flo = 0.0, y[2] - target
    hm, side, tension, least = hi, 0, math.nan, math.inf
    for _ in range(STOP_SECANT_ITERATIONS):
        hm = (lo * fhi - hi * flo) / (fhi - flo)
        tension, least = _step(phase, gp, law, lawp, 0.0, 0.0, t, y, hm, K, ynew, tmp)
        res[F_NFEV] += N_STAGES
        fm = ynew[2] - target
        if abs(fm) <= tol * max(1.0, abs(target)):
            break
        if fm > 0.0:
            lo, flo = hm, fm
            if side == -1:
                fhi *= 0.5
            side = -1
        else:
            hi, fhi = hm, fm
            if side == 1:
                flo *= 0.5
            side = 1
    return hm, tension, least


@nb.njit(cache=True)
def _fly(phase: int, gp: np.ndarray, law: int, lawp: np.ndarray, held: float, t1: float,  # noqa: C901, PLR0915 (one compiled step loop)
         t0: float, t_end: float, y: np.ndarray, target: float, rtol: float, mode: int,
         h0: float, res: np.ndarray, ser: np.ndarray, w: np.ndarray) -> tuple[float, float]:
    """Integrate ``phase`` from t0 until t_end or, for PH_RATE, until ln L~ = target, first
    trying a step h0 (the last phase's).

    ``y`` is advanced in place; returns the time reached (the stop's, for PH_RATE) and the
    next step's size."""
    K = w[0:N_STAGES + 1]
    ynew, tmp, f0, y2 = w[2 * N_STAGES + 6], w[2 * N_STAGES + 7], w[2 * N_STAGES + 8], \
        w[2 * N_STAGES + 9]
    atol = rtol * 1e-2
    t = t0
    if t_end - t0 < MIN_STEP_REL * max(1.0, abs(t0)):  # empty, or a sliver below any step
        return t, h0
    h = min(h0, t_end - t0)
    tension = _rhs(phase, gp, law, lawp, held, t1, t, y, K[0])
    res[F_NFEV] += 1
    _observe(res, phase, t, y, K[0], tension, gp, 0.0, ser)
    left = tension
    rejected = False
    rate = phase == PH_RATE
    exits = mode == MODE_MAP and (rate or phase == PH_RATE_RAMP)
    while t < t_end:
        if h < MIN_STEP_REL * max(1.0, abs(t)):
            res[F_FINISHED] = 0.0
            return t, h
        h_full = h
        if t + h > t_end:
            h = t_end - t  # the last step, if accepted
        tension, least = _step(phase, gp, law, lawp, held, t1, t, y, h, K, ynew, tmp)
        res[F_NFEV] += N_STAGES
        err = dop853_error(K, h, y, ynew, rtol, atol)
        if not err < 1.0:  # rejected (a NaN error too)
            h *= dop853_shrink(err)
            rejected = True
            continue
        hit, fhit = -1.0, 0.0  # a stop inside this step: its bracket
        if rate:
            if ynew[2] <= target:
                hit, fhit = h, ynew[2] - target
            else:
                u, xm = _dip(y[2], ynew[2], K[0, 2], K[N_STAGES, 2], h)
                if u > 0.0 and xm - target < GRAZE:
                    K2 = w[N_STAGES + 1:2 * N_STAGES + 2]
                    for i in range(4):
                        K2[0, i] = K[0, i]
                    _step(phase, gp, law, lawp, held, t1, t, y, u * h, K2, y2, tmp)
                    res[F_NFEV] += N_STAGES
                    if y2[2] <= target:
                        hit, fhit = u * h, y2[2] - target
                    else:
                        res[F_GRAZE] = min(res[F_GRAZE], y2[2] - target)
        if hit > 0.0:
            hm, tension, least = _land(phase, gp, law, lawp, t, y, hit, fhit, target, K,
                                       ynew, tmp, res, STOP_TOL)
            for i in range(4):
                f0[i] = K[0, i]
            if mode == MODE_RUN:
                _interior_extremes(phase, gp, law, lawp, held, t1, t, y, f0, hm, ynew,
                              K[N_STAGES], left, tension, res, w)
            else:
                res[F_TMIN] = min(res[F_TMIN], least)
            for i in range(4):
                y[i] = ynew[i]
            _observe(res, phase, t + hm, y, K[N_STAGES], tension, gp, hm, ser)
            res[F_FINISHED] = 1.0
            return t + hm, h
        factor = dop853_growth(err, rejected)
        if mode == MODE_RUN:
            for i in range(4):
                f0[i] = K[0, i]
            _interior_extremes(phase, gp, law, lawp, held, t1, t, y, f0, h, ynew, K[N_STAGES],
                          left, tension, res, w)
        else:
            res[F_TMIN] = min(res[F_TMIN], least)
        t += h
        for i in range(4):
            y[i] = ynew[i]
            K[0, i] = K[N_STAGES, i]
        _observe(res, phase, t, y, K[0], tension, gp, h, ser)
        left = tension
        # after a last step cut short to land on t_end, the proposal is the step it was
        # cut from: a sliver's growth would be the next phase's first step (below the least)
        h = max(h * factor, h_full) if t >= t_end else h * factor
        rejected = False
        if exits and gp[0] * y[1] <= 0.0 and \
                0.5 * y[1] * y[1] + 1.5 * math.sin(y[0]) ** 2 > SPIN_EXIT:
            res[F_EARLY] = 1.0
            return t, h
    return t, h


@nb.njit(cache=True)
def _start(res: np.ndarray) -> None:
    """A cell's result row before its flight: counters 0, extremes at +-inf."""
    for i in range(N_FIELDS):
        res[i] = 0.0
    res[F_TMIN] = res[F_VMIN] = res[F_AMIN] = res[F_GRAZE] = math.inf
    res[F_TMAX] = res[F_VMAX] = res[F_AMAX] = -math.inf
    res[F_FINISHED] = 1.0


@nb.njit(cache=True)
def _verdict(res: np.ndarray, th: float, om: float) -> None:
    """The end state (theta, theta') of a cell, its energy and its state code."""
    e = 0.5 * om * om + 1.5 * math.sin(th) ** 2
    res[F_E], res[F_TH], res[F_OM] = e, th, om
    if e < SEPARATRIX_ENERGY:
        res[F_STATE] = OSCILLATING
    elif om > 0.0:
        res[F_STATE] = SPINNING_PROGRADE
    else:
        res[F_STATE] = SPINNING_RETROGRADE


@nb.njit(cache=True)
def _rate_tail(gp: np.ndarray, law: int, lawp: np.ndarray, hold: float, rtol: float,
               mode: int, t: float, h: float, res: np.ndarray, ser: np.ndarray,
               w: np.ndarray) -> None:
    """A rate-law cell after its full-rate phase ended at t (landed on the ramp's start,
    retired early or out of time), its state in ``w``: the stop ramp, the figures at the
    reel's stop, the hold and the verdict."""
    y = w[2 * N_STAGES + 10]
    zero = 0.0
    d = lawp[P_RAMP]
    if res[F_EARLY] == 1.0:
        res[F_FINISHED] = 1.0  # the reel rate is <= -c~ s from here: it stops
    elif res[F_FINISHED] == 1.0 and d > 0.0:
        t, h = _fly(PH_RATE_RAMP, gp, law, lawp, zero, t, t, t + d, y, zero, rtol, mode, h,
                    res, ser, w)
    if res[F_EARLY] == 1.0:
        res[F_TAU] = res[F_LEN] = res[F_LEN_FINAL] = math.nan
    else:
        res[F_TAU], res[F_LEN] = t, math.exp(y[2])
        res[F_LEN_FINAL] = res[F_LEN]
        if res[F_FINISHED] == 1.0 and hold > 0.0:
            _fly(PH_HELD, gp, law, lawp, zero, zero, t, t + hold, y, zero, rtol, mode, h,
                 res, ser, w)
    _verdict(res, y[0], y[1])


@nb.njit(cache=True)
def _check_law(rate: bool, law: int) -> None:
    """Raise ValueError unless ``law`` is a length law the controller can fly: any length
    law as a tension law's command, the exponential law for a rate law (it feeds back on
    that law's rate, L~'/L~ = -c~ + k theta', and reads no other law's parameters)."""
    if not rate:
        check_length_law(law)
    elif law != LAW_EXPONENTIAL:
        raise ValueError("a rate law flies the exponential law only (it feeds back on its "
                         "rate): law code must be LAW_EXPONENTIAL")


@nb.njit(cache=True)
def _check_entry(code: int, law: int) -> None:
    """Raise ValueError for an unknown controller code, or a law it cannot fly
    (:func:`_check_law`): the entry check of the kernels that take a controller's code."""
    if code not in (_control.CONTROL_RUPP, _control.CONTROL_SATURATED,
                    _control.CONTROL_RATE_DAMPING, _control.CONTROL_KISSEL):
        raise ValueError("unknown controller code")
    _check_law(code == _control.CONTROL_RATE_DAMPING, law)


@nb.njit(cache=True, nogil=True)
def _cell(theta0: float, omega0: float, code: int, gp: np.ndarray, law: int,
          lawp: np.ndarray, ratio: float, hold: float, rtol: float, mode: int,
          res: np.ndarray, ser: np.ndarray, w: np.ndarray) -> None:
    """:func:`control_cell` in ``mode``, on the work array ``w`` (N_WORK x 4)."""
    _start(res)
    y = w[2 * N_STAGES + 10]
    c, d = lawp[P_C], lawp[P_RAMP]
    tau_r = math.log(ratio) / c
    zero = 0.0
    if code == _control.CONTROL_RATE_DAMPING:
        y[0], y[1], y[2], y[3] = theta0, omega0, 0.0, 0.0
        target = -math.log(ratio) + 0.5 * c * d
        t_cap = REEL_TIME_FACTOR * tau_r + REEL_SLACK_TIME
        res[F_FINISHED] = 0.0  # until the reel is landed on its stop
        t, h = _fly(PH_RATE, gp, law, lawp, zero, zero, zero, t_cap, y, target, rtol, mode,
                    FIRST_STEP, res, ser, w)
        _rate_tail(gp, law, lawp, hold, rtol, mode, t, h, res, ser, w)
        return
    y[0], y[1], y[2] = theta0, omega0, 1.0
    y[3] = log_rate(law, lawp, 0.0) * length(law, lawp, 0.0)
    t_c = lawp[P_RAMP_START] + d if d > 0.0 else tau_r
    t, h = _fly(PH_TENSION, gp, law, lawp, zero, zero, zero, t_c, y, zero, rtol, mode,
                FIRST_STEP, res, ser, w)
    res[F_TAU], res[F_LEN] = t, y[2]
    _fly(PH_TENSION_HELD, gp, law, lawp, 1.0 / ratio, zero, t, t + hold, y, zero, rtol,
         mode, h, res, ser, w)
    res[F_LEN_FINAL] = y[2]
    _verdict(res, y[0], y[1])


@nb.njit(cache=True, nogil=True)
def control_cell(theta0: float, omega0: float, code: int, gp: np.ndarray, law: int,
                 lawp: np.ndarray, ratio: float, hold: float, rtol: float,
                 res: np.ndarray, ser: np.ndarray) -> None:
    """Fly one controlled retrieval (a run: every figure exact) and fill ``res``
    (:data:`CELL_FIELDS`).

    ``code`` is a controller code of :mod:`tetherdyn.core.control`, ``gp`` its gains,
    (``law``, ``lawp``) the commanded length law (:mod:`tetherdyn.numerics.primitives`), ``hold``
    the time flown after the commanded reel-in (a tension law) or after the reel's stop,
    the length held (a rate law), nondimensional. The
    accepted steps are recorded in ``ser`` while it has rows (``res["series"]`` of them:
    tau, theta, theta', L~, L~', T~); pass a (0, 6) array to record nothing.

    Examples
    --------
    >>> import math, numpy as np
    >>> from tetherdyn.numerics.primitives import law_params
    >>> res = np.zeros(len(CELL_FIELDS))
    >>> control_cell(0.1, 0.0, 2, np.array([0.6, 0, 0, 0, 0]), 0, law_params(0, 0.3, 10.0),
    ...              10.0, 0.0, 1e-10, res, np.empty((0, 6)))
    >>> int(res[0]), round(float(res[5]), 12)  # oscillating, stopped at L~ = 1/R
    (0, 0.1)
    """
    _check_entry(code, law)
    _cell(theta0, omega0, code, gp, law, lawp, ratio, hold, rtol, MODE_RUN, res, ser,
          np.empty((N_WORK, 4)))


@nb.njit(cache=True)
def _lockstep(rate: bool, theta0: np.ndarray, rows: np.ndarray, omega0: float,
              gp: np.ndarray, law: int, lawps: np.ndarray, ratio: float, hold: float,
              rtol: float, out: np.ndarray, ok: np.ndarray) -> None:
    """The lock-step pass of cells j of rows ``rows[j]`` (law parameters lawps[rows[j]],
    the rows in order): a tension law's in one sweep, a rate law's row by row."""
    if not rate:
        _batch_tension_row(theta0, rows, omega0, gp, law, lawps, ratio, hold, rtol, out, ok)
        return
    a = 0
    while a < theta0.size:
        b = a
        while b < theta0.size and rows[b] == rows[a]:
            b += 1
        _batch_rate_row(theta0[a:b], omega0, gp, law, lawps[rows[a]], ratio, hold, rtol,
                        out[a:b], ok[a:b])
        a = b


@nb.njit(cache=True)
def lockstep_cells(rate: bool, theta0: np.ndarray, omega0: float, gp: np.ndarray, law: int,
                   lawp: np.ndarray, ratio: float, hold: float, rtol: float, out: np.ndarray,
                   ok: np.ndarray) -> None:
    """The lock-step pass of a rate (``rate``) or tension law on the starts ``theta0`` of
    one row, at ``rtol``, into ``out`` (:data:`CELL_FIELDS`); ``ok[j]`` is False where cell
    j's step collapsed (fly it with :func:`control_cell`). The first pass of
    :func:`control_rows`, and its second."""
    _check_law(rate, law)
    lawps = np.empty((1, lawp.size))
    for i in range(lawp.size):
        lawps[0, i] = lawp[i]
    _lockstep(rate, theta0, np.zeros(theta0.size, np.int64), omega0, gp, law, lawps, ratio,
              hold, rtol, out, ok)


@nb.njit(cache=True, nogil=True)
def control_rows(theta0: np.ndarray, omega0: float, code: int, gp: np.ndarray, law: int,
                 lawps: np.ndarray, ratio: float, hold: float, out: np.ndarray) -> None:
    """Rows of map cells (row i: law parameters lawps[i], starts ``theta0``) in three
    passes, :data:`CELL_FIELDS` into ``out`` (rows x starts x fields):

    1. every cell in lock-step at :data:`FAST_RTOL`;
    2. the cells in doubt after it (an end energy within :data:`DOUBT` of 3/2, or within
       :data:`KINKED_DOUBT` where a tension met a limit, or a reel that grazed its stop
       within :data:`GRAZE`) in lock-step again, at :data:`MEDIUM_RTOL`;
    3. the cells still in doubt (within :data:`MEDIUM_DOUBT` of 3/2 or of the stop, or
       MEDIUM_SHARE of the two passes' difference), and any whose step collapsed, one by
       one at :data:`REFERENCE_RTOL`.

    A lock-step cell's reel extremes and ``tumbled`` (and a rate law's greatest tension)
    are not recorded (NaN); a cell of pass 3 has them all. ``nfev`` adds up the passes a
    cell went through."""
    _check_entry(code, law)
    none = np.empty((0, 6))
    w = np.empty((N_WORK, 4))
    m, nt = lawps.shape[0], theta0.size
    n = m * nt
    rate = code == _control.CONTROL_RATE_DAMPING
    th = np.empty(n)
    rows = np.empty(n, np.int64)
    flat = out.reshape((n, N_FIELDS))
    for i in range(m):
        for j in range(nt):
            th[i * nt + j], rows[i * nt + j] = theta0[j], i
    done = np.empty(n, np.bool_)
    _lockstep(rate, th, rows, omega0, gp, law, lawps, ratio, hold, FAST_RTOL, flat, done)
    doubt = np.empty(n, np.int64)
    k = 0
    for j in range(n):
        # a tension at a limit (a kink in the equations) costs the integrator its order and
        # its error estimate its meaning: a wider band
        kinked = not rate and (flat[j, F_TMIN] <= gp[2] or flat[j, F_TMAX] >= gp[3])
        band = KINKED_DOUBT if kinked else DOUBT
        if done[j] and (abs(flat[j, F_E] - SEPARATRIX_ENERGY) < band
                        or flat[j, F_GRAZE] < GRAZE):
            doubt[k] = j
            k += 1
    if k > 0:
        th2 = np.empty(k)
        rows2 = np.empty(k, np.int64)
        for q in range(k):
            th2[q], rows2[q] = th[doubt[q]], rows[doubt[q]]
        out2 = np.empty((k, N_FIELDS))
        ok2 = np.empty(k, np.bool_)
        _lockstep(rate, th2, rows2, omega0, gp, law, lawps, ratio, hold, MEDIUM_RTOL, out2,
                  ok2)
        for q in range(k):
            j = doubt[q]
            nfev, e_fast = flat[j, F_NFEV], flat[j, F_E]
            for i in range(N_FIELDS):
                flat[j, i] = out2[q, i]
            flat[j, F_NFEV] += nfev
            # the two passes' difference bounds the second's error (by far: see MEDIUM_DOUBT)
            band = max(MEDIUM_DOUBT, MEDIUM_SHARE * abs(flat[j, F_E] - e_fast))
            done[j] = ok2[q] and abs(flat[j, F_E] - SEPARATRIX_ENERGY) >= band \
                and flat[j, F_GRAZE] >= MEDIUM_DOUBT
    for j in range(n):
        if not done[j]:
            nfev = flat[j, F_NFEV]
            _cell(th[j], omega0, code, gp, law, lawps[rows[j]], ratio, hold, REFERENCE_RTOL,
                  MODE_MAP, flat[j], none, w)
            flat[j, F_NFEV] += nfev


@nb.njit(cache=True, nogil=True)
def control_row(theta0: np.ndarray, omega0: float, code: int, gp: np.ndarray, law: int,
                lawp: np.ndarray, ratio: float, hold: float, out: np.ndarray) -> None:
    """One row of :func:`control_rows` (``out``: starts x fields)."""
    lawps = np.empty((1, lawp.size))
    for i in range(lawp.size):
        lawps[0, i] = lawp[i]
    control_rows(theta0, omega0, code, gp, law, lawps, ratio, hold,
                 out.reshape((1, theta0.size, N_FIELDS)))


@nb.njit(cache=True, nogil=True)
def sample_cells(theta0: np.ndarray, omega0: np.ndarray, code: int, gps: np.ndarray,
                 law: int, lawps: np.ndarray, ratios: np.ndarray, hold: float, rtol: float,
                 out: np.ndarray) -> None:
    """Cells of their own inputs each (a dispersion's samples, runs), at tolerance ``rtol``."""
    _check_entry(code, law)
    none = np.empty((0, 6))
    w = np.empty((N_WORK, 4))
    for j in range(theta0.size):
        _cell(theta0[j], omega0[j], code, gps[j], law, lawps[j], ratios[j], hold, rtol,
              MODE_RUN, out[j], none, w)


# ---------------------------------------------------------------- the lock-step fast pass
#
# A map's fast pass advances a row of cells (one c~ or gain) together: one DOP853 stage
# for every active cell at a time, the innermost loops over cells (contiguous rows of
# (component, cell) arrays, the polynomial sine of the open-loop kernels: the compiler
# vectorises them). Each cell keeps its own time and step size, accepted, rejected and grown
# by :func:`_fly`'s rules on its own error norm, so each cell is integrated as it would be
# alone (a step shared by the row followed its worst cell at each moment: 1.4 to 2.8 times
# the evaluations, measured on the benchmark's grid). Per-cell events (a phase's end, a rate
# law's stop and grazes, its early spin exit) are found after each accepted step and handled
# by the scalar kernels above, from the cell's state at the step's start; a cell that is
# done leaves the sweep (the arrays are compacted).

#: The lock-step kernels compile with numpy's error model (a division by zero gives inf
#: instead of raising, so loops with a division vectorise) and with contraction into
#: fused multiply-adds only: no reassociation (the sine's Cody-Waite
#: reduction relies on the order of its operations) and no assumption of finite values
#: (T~max = inf).
_FAST = {"contract"}
#: A floor under the error norm's denominator (a step without error divides 0 by it).
_TINY = 1e-300
#: Bound of a cubic Hermite basis function of the slopes on [0, 1] (4/27), with a margin:
#: inside a step, ln L~ >= min(ends) - this h (|r0| + |r1|), so a dip towards the stop is
#: searched only where that bound comes within GRAZE of it.
HERMITE_SLOPE_BOUND = 0.15
#: Components a lock-step pass integrates: a tension law's four, a rate law's three (its
#: fourth is 0); numpy integers, so the kernels are not specialised on literals.
N_TENSION_STATE, N_RATE_STATE = np.int64(4), np.int64(3)
#: The stage indices of a step's start and end (:func:`_batch_combine_h`), typed as above
#: (a literal 0 compiled each callee once more: seconds of a cold start).
_STEP_START, _STEP_END = np.int64(0), np.int64(N_STAGES)


@nb.njit(cache=True, fastmath=_FAST, error_model="numpy")
def _batch_rate(n: int, k: float, c: float, z: np.ndarray, K: np.ndarray, s: int) -> None:
    """K[s] = (theta', theta'', ln L~') of the rate-damping law at full rate for the first
    n cells (as :func:`_rate_deriv`).

    The lock-step kernels index their (stage, component, cell) arrays in full, never
    slicing a row out of them: a slice costs its reference counting, ~20 ns, which a sweep
    over a few cells does not amortise."""
    for j in range(n):
        om = z[1, j]
        r = _rate_log(k, c, om, 1.0)
        K[s, 0, j] = om
        K[s, 1, j] = -2.0 * r * (1.0 + om) - 1.5 * fast_sin(2.0 * z[0, j])
        K[s, 2, j] = r


@nb.njit(cache=True, fastmath=_FAST, error_model="numpy", inline="always")
def _exp_small(x: float) -> float:
    """exp(x) for |x| <= :data:`EXP_RANGE`, vectorisable: the Taylor polynomial of degree 12
    at x / 64 (|x / 64| <= 1/4: truncation 2.4e-18), squared six times (relative error
    ~1e-14)."""
    u = x * (1.0 / 64.0)
    p = 1.0 / 479001600.0
    p = p * u + 1.0 / 39916800.0
    p = p * u + 1.0 / 3628800.0
    p = p * u + 1.0 / 362880.0
    p = p * u + 1.0 / 40320.0
    p = p * u + 1.0 / 5040.0
    p = p * u + 1.0 / 720.0
    p = p * u + 1.0 / 120.0
    p = p * u + 1.0 / 24.0
    p = p * u + 1.0 / 6.0
    p = p * u + 0.5
    p = p * u + 1.0
    p = p * u + 1.0
    p = p * p
    p = p * p
    p = p * p
    p = p * p
    p = p * p
    return p * p


#: The arguments :func:`_exp_small` takes (c~ tau <= ln R: R up to e^16, ~9e6).
EXP_RANGE = 16.0


@nb.njit(cache=True, fastmath=_FAST, error_model="numpy")
def _batch_combine_h(n: int, ncomp: int, s: int, h: np.ndarray, y: np.ndarray,
                     K: np.ndarray, z: np.ndarray) -> None:
    """z = the state of stage s of a DOP853 step of size h[j] from y, for the first n cells
    (``s`` = N_STAGES: the step's end, with the weights B). Zero coefficients are skipped
    and the first term written, not added, the last with the step (each pass over the cells
    is memory-bound)."""
    first, last = -1, -1
    for r in range(s):
        if (_B[r] if s == N_STAGES else _A[s, r]) != 0.0:
            last = r
            if first < 0:
                first = r
    for i in range(ncomp):
        if first < 0:
            for j in range(n):
                z[i, j] = y[i, j]
            continue
        a = _B[first] if s == N_STAGES else _A[s, first]
        if first == last:
            for j in range(n):
                z[i, j] = y[i, j] + h[j] * (a * K[first, i, j])
            continue
        for j in range(n):
            z[i, j] = a * K[first, i, j]
        for r in range(first + 1, last):
            a = _B[r] if s == N_STAGES else _A[s, r]
            if a != 0.0:
                for j in range(n):
                    z[i, j] += a * K[r, i, j]
        a = _B[last] if s == N_STAGES else _A[s, last]
        for j in range(n):  # the last term and the step in one pass
            z[i, j] = y[i, j] + h[j] * (z[i, j] + a * K[last, i, j])


@nb.njit(cache=True, fastmath=_FAST, error_model="numpy")
def _batch_errors(n: int, ncomp: int, h: np.ndarray, y: np.ndarray, ynew: np.ndarray,
                  K: np.ndarray, rtol: float, err: np.ndarray, e3: np.ndarray,
                  acc5: np.ndarray, acc3: np.ndarray) -> None:
    """err[j] = cell j's DOP853 error norm (:func:`_error`'s) for its own step h[j]."""
    atol = rtol * 1e-2
    for j in range(n):
        err[j] = 0.0
        e3[j] = 0.0
    for i in range(ncomp):
        for j in range(n):
            acc5[j] = 0.0
            acc3[j] = 0.0
        for r in range(N_STAGES + 1):
            w5, w3 = _E5[r], _E3[r]
            if w5 == 0.0 and w3 == 0.0:
                continue
            for j in range(n):
                acc5[j] += w5 * K[r, i, j]
                acc3[j] += w3 * K[r, i, j]
        for j in range(n):
            sc = atol + rtol * max(abs(y[i, j]), abs(ynew[i, j]))
            err[j] += (acc5[j] / sc) ** 2
            e3[j] += (acc3[j] / sc) ** 2
    for j in range(n):
        err[j] = h[j] * err[j] / math.sqrt(max((err[j] + E3_WEIGHT * e3[j]) * 4.0, _TINY))


@nb.njit(cache=True, fastmath=_FAST, error_model="numpy")
def _batch_tension_cmd(n: int, gp: np.ndarray, lc: np.ndarray, z: np.ndarray, K: np.ndarray,
                       s: int, tension: np.ndarray, least: np.ndarray,
                       most: np.ndarray) -> None:
    """K[s] = y' of a tension law for the first n cells, each at its commanded length lc[j],
    and T~, folded into least[j] and most[j] as well.

    The equations of :func:`tetherdyn.core.control.tension_rhs`, with cos^2 = 1 - sin^2
    and the vectorising sine, in three loops of few arrays each (the compiler's alias checks
    give up on more and leave a loop scalar)."""
    a, b, t_min, t_max, g = gp[0], gp[1], gp[2], gp[3], gp[4]
    for j in range(n):
        th, om, x, v = z[0, j], z[1, j], z[2, j], z[3, j]
        ten = _tension_cmd(a, b, t_min, t_max, g, x, v, om, lc[j])
        sn = fast_sin(th)
        K[s, 3, j] = x * ((om + 1.0) * (om + 1.0) - 1.0 + 3.0 * (1.0 - sn * sn)) - ten
        tension[j] = ten
        least[j] = min(least[j], ten)
        most[j] = max(most[j], ten)
    for j in range(n):
        K[s, 1, j] = -2.0 * (z[3, j] / z[2, j]) * (1.0 + z[1, j]) - 1.5 * fast_sin(2.0 * z[0, j])
    for j in range(n):
        K[s, 0, j] = z[1, j]
        K[s, 2, j] = z[3, j]


@nb.njit(cache=True, error_model="numpy")
def _batch_commands(n: int, s: int, law: int, lawps: np.ndarray, row: np.ndarray,
                    c: np.ndarray, held: float, fast: bool, t: np.ndarray, h: np.ndarray,
                    holding: np.ndarray, lc: np.ndarray) -> None:
    """lc[j] = L~c of cell j (of row row[j], at c~ = c[j]) at its stage s (the step's end
    for s = N_STAGES): held in the hold, else the command; the exponential law before its
    ramp by :func:`_exp_small` (``fast``), any other by :func:`_commanded`, cell by cell."""
    cs = 1.0 if s == N_STAGES else _C[s]
    if fast:
        for j in range(n):
            cmd = _exp_small(-c[j] * (t[j] + cs * h[j]))
            lc[j] = held if holding[j] else cmd
    else:
        for j in range(n):
            if holding[j]:
                lc[j] = held
            else:
                lc[j] = _commanded(PH_TENSION, law, lawps[row[j]], held, t[j] + cs * h[j])


@nb.njit(cache=True)
def _batch_tension_row(theta0: np.ndarray, rows: np.ndarray, omega0: float, gp: np.ndarray,  # noqa: C901, PLR0915 (one compiled step loop)
                       law: int, lawps: np.ndarray, ratio: float, hold: float, rtol: float,
                       out: np.ndarray, ok: np.ndarray) -> None:
    """A tension law's cells (cell j of the row of law parameters lawps[rows[j]]) in
    lock-step with a step size of each cell's own (:func:`_fly`'s control, cell by cell:
    accepted, rejected and grown as there); a cell moves from the command (to its t_c) to
    the hold (``hold`` at 1/R) on its own step. Several rows in one sweep share its fixed
    cost per step. ``ok[j]`` is False where cell j's step collapsed (then only its ``nfev`` so
    far is filled)."""
    n = theta0.size
    y, ynew, z = np.empty((4, n)), np.empty((4, n)), np.empty((4, n))
    K = np.empty((N_STAGES + 1, 4, n))
    ten, tmin, tsat = np.empty(n), np.full(n, math.inf), np.zeros(n)
    tmax, smax = np.full(n, -math.inf), np.empty(n)
    smin, err, e3, a5, a3 = np.empty(n), np.empty(n), np.empty(n), np.empty(n), np.empty(n)
    grow, shrink = np.empty(n), np.empty(n)
    t, h, t_end, lc = np.zeros(n), np.full(n, FIRST_STEP), np.empty(n), np.empty(n)
    holding, rejected = np.zeros(n, np.bool_), np.zeros(n, np.bool_)
    event = np.zeros(n, np.bool_)
    length_end, attempts, idx = np.empty(n), np.zeros(n), np.arange(n)
    c, t_c, row = np.empty(n), np.empty(n), np.empty(n, np.int64)
    w = np.empty((N_WORK, 4))
    yw = w[2 * N_STAGES + 10]
    held = 1.0 / ratio
    t_min, t_max = gp[2], gp[3]
    fast = law == LAW_EXPONENTIAL
    for j in range(n):
        lawp = lawps[rows[j]]
        d = lawp[P_RAMP]
        c[j], row[j] = lawp[P_C], rows[j]
        t_c[j] = lawp[P_RAMP_START] + d if d > 0.0 else math.log(ratio) / c[j]
        fast = fast and d == 0.0 and c[j] * t_c[j] <= EXP_RANGE
        _start(out[j])
        y[0, j], y[1, j], y[2, j] = theta0[j], omega0, 1.0
        y[3, j] = log_rate(law, lawp, 0.0) * length(law, lawp, 0.0)
        t_end[j] = t_c[j]
        lc[j] = _commanded(PH_TENSION, law, lawp, held, 0.0)
        ok[j] = True
    _batch_tension_cmd(n, gp, lc, y, K, _STEP_START, ten, tmin, tmax)
    active = n
    while active > 0:
        for j in range(active):
            if t[j] + h[j] > t_end[j]:
                h[j] = t_end[j] - t[j]
            smin[j] = math.inf
            smax[j] = -math.inf
        for s in range(1, N_STAGES):
            _batch_combine_h(active, N_TENSION_STATE, s, h, y, K, z)
            _batch_commands(active, s, law, lawps, row, c, held, fast, t, h, holding, lc)
            _batch_tension_cmd(active, gp, lc, z, K, s, ten, smin, smax)
        _batch_combine_h(active, N_TENSION_STATE, _STEP_END, h, y, K, ynew)
        _batch_commands(active, _STEP_END, law, lawps, row, c, held, fast, t, h, holding,
                        lc)
        _batch_tension_cmd(active, gp, lc, ynew, K, _STEP_END, ten, smin, smax)
        _batch_errors(active, N_TENSION_STATE, h, y, ynew, K, rtol, err, e3, a5, a3)
        _batch_factors(active, err, grow, shrink)
        if _tension_accept(active, t_min, t_max, err, grow, shrink, ten, smin, smax, t, h,
                           t_end, rejected, attempts, tmin, tmax, tsat, y, ynew, K,
                           event) == 0:
            continue
        keep = 0
        for j in range(active):
            done = False
            if event[j] and rejected[j]:  # the step collapsed
                ok[idx[j]] = False
                out[idx[j], F_NFEV] = attempts[j] * N_STAGES + 1.0
                continue  # retired, nothing filled: the caller flies it alone
            if event[j]:  # the phase's end
                t[j] = t_end[j]
                if holding[j] or hold <= 0.0:
                    done = True
                    if not holding[j]:
                        length_end[j] = y[2, j]
                else:  # the command ends: its length held from here, f anew
                    length_end[j] = y[2, j]
                    holding[j] = True
                    t_end[j] = t_c[j] + hold
                    for i in range(4):
                        yw[i] = y[i, j]
                    tj = _rhs(PH_TENSION_HELD, gp, law, lawps[row[j]], held, 0.0, t[j], yw,
                              w[0])
                    tmin[j] = min(tmin[j], tj)
                    tmax[j] = max(tmax[j], tj)
                    for i in range(4):
                        K[0, i, j] = w[0, i]
            if done:
                res = out[idx[j]]
                res[F_TAU], res[F_LEN], res[F_LEN_FINAL] = t_c[j], length_end[j], y[2, j]
                res[F_NFEV] = attempts[j] * N_STAGES + 2.0
                _unrecorded(res)
                res[F_TMIN], res[F_TMAX], res[F_SAT] = tmin[j], tmax[j], tsat[j]
                _verdict(res, y[0, j], y[1, j])
                continue
            if keep != j:
                for i in range(4):
                    y[i, keep] = y[i, j]
                    K[0, i, keep] = K[0, i, j]
                idx[keep], t[keep], h[keep], t_end[keep] = idx[j], t[j], h[j], t_end[j]
                holding[keep], rejected[keep] = holding[j], rejected[j]
                c[keep], t_c[keep], row[keep] = c[j], t_c[j], row[j]
                tmin[keep], tmax[keep], tsat[keep] = tmin[j], tmax[j], tsat[j]
                length_end[keep], attempts[keep] = length_end[j], attempts[j]
            keep += 1
        active = keep


@nb.njit(cache=True, fastmath=_FAST, error_model="numpy")
def _tension_accept(n: int, t_min: float, t_max: float, err: np.ndarray, grow: np.ndarray,
                    shrink: np.ndarray, ten: np.ndarray, smin: np.ndarray, smax: np.ndarray,
                    t: np.ndarray, h: np.ndarray, t_end: np.ndarray, rejected: np.ndarray,
                    attempts: np.ndarray, tmin: np.ndarray, tmax: np.ndarray,
                    tsat: np.ndarray, y: np.ndarray, ynew: np.ndarray, K: np.ndarray,
                    event: np.ndarray) -> int:
    """Each of the first n cells' step accepted (err < 1) or rejected, as :func:`_fly`
    does it, without branches (selects, which vectorise): the tension's extremes and time
    at a limit folded in, the state and the first stage moved on, the step grown or
    shrunk. Marks ``event`` where a cell reached its phase's end or its step collapsed and
    returns how many did."""
    count = 0
    for j in range(n):
        acc = err[j] < 1.0
        hj, tj, tend = h[j], ten[j], t[j] + h[j]
        grown = min(1.0, grow[j]) if rejected[j] else grow[j]
        tmin[j] = min(tmin[j], smin[j]) if acc else tmin[j]
        tmax[j] = max(tmax[j], smax[j]) if acc else tmax[j]
        tsat[j] += hj if acc and (tj <= t_min or tj >= t_max) else 0.0
        h[j] = hj * grown if acc else hj * shrink[j]
        t[j] = tend if acc else t[j]
        rejected[j] = not acc
        attempts[j] += 1.0
        ev = (acc and tend >= t_end[j]) or (not acc and h[j] < MIN_STEP_REL
                                           * max(1.0, abs(t[j])))
        event[j] = ev
        count += 1 if ev else 0
    for i in range(4):
        for j in range(n):
            if err[j] < 1.0:
                y[i, j] = ynew[i, j]
                K[0, i, j] = K[N_STAGES, i, j]
    return count


@nb.njit(cache=True)
def _unrecorded(res: np.ndarray) -> None:
    """The figures a map's lock-step pass does not record (NaN): the reel's speed and
    acceleration extremes, the passage of pi/2 and (a rate law's) the greatest tension."""
    res[F_VMIN] = res[F_VMAX] = res[F_AMIN] = res[F_AMAX] = math.nan
    res[F_TMAX] = res[F_TUMBLED] = math.nan


@nb.njit(cache=True)
def _batch_rate_row(theta0: np.ndarray, omega0: float, gp: np.ndarray, law: int,  # noqa: C901, PLR0915 (one compiled step loop)
                    lawp: np.ndarray, ratio: float, hold: float, rtol: float,
                    out: np.ndarray, ok: np.ndarray) -> None:
    """The fast pass of a rate law on a row's cells: the full-rate phase in lock-step with
    a step size of each cell's own (as :func:`_batch_tension_row`); each cell's stop, graze
    and early exit found after its accepted steps, as :func:`_fly` finds them, and flown on
    by the scalar kernels (:func:`_land`, :func:`_rate_tail`). ``ok[j]`` is False where
    cell j's step collapsed (nothing to trust)."""
    n = theta0.size
    y, ynew, z = np.empty((4, n)), np.empty((4, n)), np.empty((4, n))
    K = np.empty((N_STAGES + 1, 4, n))
    tmin = np.empty(n)
    err, e3, a5, a3, ten = np.empty(n), np.empty(n), np.empty(n), np.empty(n), np.empty(n)
    grow, shrink = np.empty(n), np.empty(n)
    t, h, attempts, idx = np.zeros(n), np.full(n, FIRST_STEP), np.zeros(n), np.arange(n)
    rejected = np.zeros(n, np.bool_)
    w = np.empty((N_WORK, 4))
    none = np.empty((0, 6))
    Kw, ynw, tmpw, y2w = w[0:N_STAGES + 1], w[2 * N_STAGES + 6], w[2 * N_STAGES + 7], \
        w[2 * N_STAGES + 9]
    K2w = w[N_STAGES + 1:2 * N_STAGES + 2]
    yw = w[2 * N_STAGES + 10]
    c, d, k = lawp[P_C], lawp[P_RAMP], gp[0]
    tau_r = math.log(ratio) / c
    target = -math.log(ratio) + 0.5 * c * d
    t_cap = REEL_TIME_FACTOR * tau_r + REEL_SLACK_TIME
    zero = 0.0
    for j in range(n):
        _start(out[j])
        out[j, F_FINISHED] = 0.0  # until the reel is landed on its stop
        y[0, j], y[1, j], y[2, j], y[3, j] = theta0[j], omega0, 0.0, 0.0
        K[0, 3, j] = K[N_STAGES, 3, j] = 0.0
        ok[j] = True
    fast = math.log(ratio) + GRAZE <= EXP_RANGE
    _batch_rate(n, k, c, y, K, _STEP_START)
    _batch_rate_tension(n, k, fast, y, K, _STEP_START, tmin)
    active = n
    while active > 0:
        for j in range(active):
            if t[j] + h[j] > t_cap:
                h[j] = t_cap - t[j]
        for s in range(1, N_STAGES):
            _batch_combine_h(active, N_RATE_STATE, s, h, y, K, z)
            _batch_rate(active, k, c, z, K, s)
        _batch_combine_h(active, N_RATE_STATE, _STEP_END, h, y, K, ynew)
        _batch_rate(active, k, c, ynew, K, _STEP_END)
        _batch_rate_tension(active, k, fast, ynew, K, _STEP_END, ten)
        _batch_errors(active, N_RATE_STATE, h, y, ynew, K, rtol, err, e3, a5, a3)
        _batch_factors(active, err, grow, shrink)
        keep = 0
        for j in range(active):
            attempts[j] += 1.0
            e, hj, tj = err[j], h[j], t[j]
            if e >= 1.0:
                h[j] = hj * shrink[j]
                rejected[j] = True
                if h[j] < MIN_STEP_REL * max(1.0, abs(tj)):
                    ok[idx[j]] = False
                    out[idx[j], F_NFEV] += attempts[j] * N_STAGES + 1.0
                    continue  # retired, nothing to trust: the caller flies it alone
            else:
                x0, x1 = y[2, j], ynew[2, j]
                r0, r1 = K[0, 2, j], K[N_STAGES, 2, j]
                retire = False
                if min(x0, x1) - target < GRAZE + HERMITE_SLOPE_BOUND * hj * (abs(r0)
                                                                              + abs(r1)):
                    res = out[idx[j]]
                    hit, fhit = -1.0, 0.0  # as _fly: a stop inside this step, its bracket
                    for i in range(4):
                        yw[i] = y[i, j]
                        Kw[0, i] = K[0, i, j]
                    if x1 <= target:
                        hit, fhit = hj, x1 - target
                    else:
                        u, xm = _dip(x0, x1, r0, r1, hj)
                        if u > 0.0 and xm - target < GRAZE:
                            for i in range(4):
                                K2w[0, i] = K[0, i, j]
                            _step(PH_RATE, gp, law, lawp, zero, zero, tj, yw, u * hj, K2w,
                                  y2w, tmpw)
                            res[F_NFEV] += N_STAGES
                            if y2w[2] <= target:
                                hit, fhit = u * hj, y2w[2] - target
                            else:
                                res[F_GRAZE] = min(res[F_GRAZE], y2w[2] - target)
                    if hit > 0.0:
                        hm, tension, _ = _land(PH_RATE, gp, law, lawp, tj, yw, hit, fhit,
                                               target, Kw, ynw, tmpw, res, MAP_STOP_TOL)
                        for i in range(4):
                            yw[i] = ynw[i]
                        res[F_TMIN] = tmin[j]
                        _observe(res, PH_RATE, tj + hm, yw, Kw[N_STAGES], tension, gp, hm,
                                 none)
                        res[F_FINISHED] = 1.0
                        res[F_NFEV] += attempts[j] * N_STAGES + 1.0
                        _rate_tail(gp, law, lawp, hold, rtol, MODE_MAP, tj + hm, hj, res,
                                   none, w)
                        _unrecorded(res)
                        retire = True
                if retire:
                    continue
                factor = grow[j]
                if rejected[j]:
                    factor = min(1.0, factor)
                tmin[j] = min(tmin[j], ten[j])
                for i in range(3):
                    y[i, j] = ynew[i, j]
                    K[0, i, j] = K[N_STAGES, i, j]
                t[j] = tj + hj
                h[j] = hj * factor
                rejected[j] = False
                om = y[1, j]
                sn = fast_sin(y[0, j])
                if k * om <= 0.0 and 0.5 * om * om + 1.5 * sn * sn > SPIN_EXIT:
                    res = out[idx[j]]
                    res[F_TMIN] = tmin[j]
                    res[F_EARLY] = 1.0
                    res[F_NFEV] += attempts[j] * N_STAGES + 1.0
                    for i in range(4):
                        yw[i] = y[i, j]
                    _rate_tail(gp, law, lawp, hold, rtol, MODE_MAP, t[j], h[j], res, none, w)
                    _unrecorded(res)
                    continue
                if t[j] >= t_cap:  # out of time: the reel did not stop
                    res = out[idx[j]]
                    res[F_TMIN] = tmin[j]
                    res[F_NFEV] += attempts[j] * N_STAGES + 1.0
                    for i in range(4):
                        yw[i] = y[i, j]
                    _rate_tail(gp, law, lawp, hold, rtol, MODE_MAP, t[j], h[j], res, none, w)
                    _unrecorded(res)
                    continue
            if keep != j:
                for i in range(3):
                    y[i, keep] = y[i, j]
                    K[0, i, keep] = K[0, i, j]
                idx[keep], t[keep], h[keep] = idx[j], t[j], h[j]
                rejected[keep], tmin[keep], attempts[keep] = rejected[j], tmin[j], attempts[j]
            keep += 1
        active = keep


@nb.njit(cache=True, fastmath=_FAST, error_model="numpy")
def _batch_rate_tension(n: int, k: float, fast: bool, y: np.ndarray, K: np.ndarray, s: int,
                        tension: np.ndarray) -> None:
    """T~ of the first n cells of a rate law at full rate (:func:`_rhs`'s, s = 1), from
    their states y and derivatives K[s]; L~ = e^(ln L~) by :func:`_exp_small` (``fast``, the
    row's ln R within its range) or by math.exp."""
    if fast:
        for j in range(n):
            tension[j] = _exp_small(y[2, j])
    else:
        for j in range(n):
            tension[j] = math.exp(y[2, j])
    for j in range(n):
        om, rate = y[1, j], K[s, 2, j]
        sn = fast_sin(y[0, j])
        tension[j] *= (om + 1.0) * (om + 1.0) - 1.0 + 3.0 * (1.0 - sn * sn) \
            - (rate * rate + k * K[s, 1, j])


@nb.njit(cache=True, fastmath=_FAST, error_model="numpy")
def _batch_factors(n: int, err: np.ndarray, grow: np.ndarray, shrink: np.ndarray) -> None:
    """The step factors of :func:`_fly` after an accepted (grow) and a rejected (shrink)
    step, for the first n cells: SAFETY err^(-1/8) bounded (err^(1/8) by three square
    roots, which vectorise; err = 0 grows by MAX_FACTOR)."""
    for j in range(n):
        q = math.sqrt(math.sqrt(math.sqrt(err[j])))
        grow[j] = min(MAX_FACTOR, SAFETY / q)
        shrink[j] = max(MIN_FACTOR, SAFETY / q)
