"""The compiled numerics of the controlled maps (:mod:`tetherdyn.maps.control`).

One compiled right-hand side (:func:`_rhs`) flies every controller; it compiles the laws'
own float definitions from :mod:`tetherdyn.core.control` (one implementation of each), and
branches on the phase of the run. The integrator is adaptive DOP853 on the 4-state
(theta, theta', L~ or ln L~, L~'), the tableau and step control of
:mod:`tetherdyn.maps.reference`; the least tension is located inside every step (cubic
Hermite samples of the state, then golden section with true sub-steps). A rate law's stop
is found at the accepted steps' ends (as SciPy's events) and landed on by regula falsi: a
length that dips below 1/R and comes back within one step is missed, so the tight pass is
also the more faithful one there.
"""

from __future__ import annotations

import math

import numba as nb
import numpy as np

from tetherdyn.core import control as _control
from tetherdyn.core.model import SEPARATRIX_ENERGY

from .lawcodes import P_C, P_RAMP, P_RAMP_START, _length, _log_rate
from .reference import (
    E3_WEIGHT,
    ERR_EXPONENT,
    FIRST_STEP,
    MAX_FACTOR,
    MIN_FACTOR,
    MIN_STEP_REL,
    N_STAGES,
    SAFETY,
    TABLEAU,
)
from .schema import OSCILLATING, SPINNING_PROGRADE, SPINNING_RETROGRADE

__all__ = ["CELL_FIELDS", "control_cell", "control_row", "sample_cells"]

#: The DOP853 tableau and step control are the reference integrator's (one definition).
_A, _B, _C, _E3, _E5 = TABLEAU
#: Tolerances of the fast pass and of the cells it leaves in doubt (rtol; atol = rtol/100).
FAST_RTOL, REFERENCE_RTOL = 1e-8, 1e-12
#: End energies within this of 3/2 after the fast pass are flown again. Measured on a
#: 40 x 20 (theta0, c~) grid at R = 10 against rtol 1e-12, over the cells whose end energy
#: is within 0.5 of 3/2, the fast pass's largest energy error was 2.3e-7 (rate damping),
#: 1.6e-6 (Rupp) and 9.0e-5 (saturated: the tension's kinks at its limits cost the
#: integrator order): DOUBT leaves a factor 11 over the worst.
DOUBT = 1e-3
#: A rate law whose reel has not stopped by this many open-loop reel-in times (plus
#: :data:`REEL_SLACK_TIME`) is stopped there and flagged (``finished`` 0).
REEL_TIME_FACTOR, REEL_SLACK_TIME = 4.0, 20.0
#: Iterations of the secant search that lands a step on the reel's stop (ln L~ = target).
STOP_SECANT_ITERATIONS = 60
#: ... and its tolerance on ln L~ (relative): the stop's time is then exact to ~1e-15 / c~.
STOP_TOL = 1e-15
#: Phases of a run: a tension law with the commanded law, with the commanded length held;
#: a rate law at its full rate, in its stop ramp, and its length held after the stop.
PH_TENSION, PH_TENSION_HELD, PH_RATE, PH_RATE_RAMP, PH_HELD = 0, 1, 2, 3, 4
#: Fields of a cell's result row (:func:`control_cell`).
CELL_FIELDS = ("state", "energy_end", "theta_end", "omega_end", "tau_reel", "length_end",
               "tension_min", "tension_max", "tension_saturated", "speed_min", "speed_max",
               "accel_min", "accel_max", "tumbled", "finished", "nfev", "series",
               "length_final")
(F_STATE, F_E, F_TH, F_OM, F_TAU, F_LEN, F_TMIN, F_TMAX, F_SAT, F_VMIN, F_VMAX, F_AMIN,
 F_AMAX, F_TUMBLED, F_FINISHED, F_NFEV, F_SERIES, F_LEN_FINAL) = range(len(CELL_FIELDS))
N_FIELDS = len(CELL_FIELDS)

_tension_cmd = nb.njit(cache=True, inline="always")(_control.commanded_tension)
_tension_rhs = nb.njit(cache=True, inline="always")(_control.tension_rhs)
_rate_log = nb.njit(cache=True, inline="always")(_control.rate_log)


@nb.njit(cache=True, inline="always")
def _ramp(t: float, t1: float, d: float) -> tuple[float, float]:
    """(s, ds/dtau) of the rate law's stop ramp started at t1, of duration d."""
    sig = min(max((t - t1) / d, 0.0), 1.0)
    return 0.5 * (1.0 + math.cos(math.pi * sig)), -0.5 * math.pi * math.sin(math.pi * sig) / d


@nb.njit(cache=True)
def _rhs(phase: int, gp: np.ndarray, law: int, lawp: np.ndarray, held: float, t1: float,
         t: float, y: np.ndarray, out: np.ndarray) -> float:
    """The controlled equations in ``phase``: fills out = y' and returns the tension T~."""
    th, om, x, v = y[0], y[1], y[2], y[3]
    if phase == PH_TENSION or phase == PH_TENSION_HELD:
        lc = _length(law, lawp, t) if phase == PH_TENSION else held
        tension = _tension_cmd(gp[0], gp[1], gp[2], gp[3], x, v, lc)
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
def _step(phase: int, gp: np.ndarray, law: int, lawp: np.ndarray, held: float, t1: float,
          t: float, y: np.ndarray, h: float, K: np.ndarray, ynew: np.ndarray,
          tmp: np.ndarray) -> float:
    """One DOP853 step of size h (K[0] holds f(t, y)); fills K and ynew, returns T~ there."""
    for s in range(1, N_STAGES):
        for i in range(4):
            acc = 0.0
            for r in range(s):
                acc += _A[s, r] * K[r, i]
            tmp[i] = y[i] + h * acc
        _rhs(phase, gp, law, lawp, held, t1, t + _C[s] * h, tmp, K[s])
    for i in range(4):
        acc = 0.0
        for r in range(N_STAGES):
            acc += _B[r] * K[r, i]
        ynew[i] = y[i] + h * acc
    return _rhs(phase, gp, law, lawp, held, t1, t + h, ynew, K[N_STAGES])


@nb.njit(cache=True)
def _error(K: np.ndarray, h: float, y: np.ndarray, ynew: np.ndarray, rtol: float,
           atol: float) -> float:
    e5 = e3 = 0.0
    for i in range(4):
        sc = atol + rtol * max(abs(y[i]), abs(ynew[i]))
        a5 = a3 = 0.0
        for r in range(N_STAGES + 1):
            a5 += _E5[r] * K[r, i]
            a3 += _E3[r] * K[r, i]
        e5 += (a5 / sc) ** 2
        e3 += (a3 / sc) ** 2
    if e5 == 0.0 and e3 == 0.0:
        return 0.0
    return h * e5 / math.sqrt((e5 + E3_WEIGHT * e3) * 4.0)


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


#: Interior samples per accepted step at which the tension is interpolated (cubic Hermite of
#: the state from its ends), and the golden-section iterations that refine a dip found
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
    return _step(phase, gp, law, lawp, held, t1, t, y, h, K, ynew, tmp)


@nb.njit(cache=True)
def _interior_min(phase: int, gp: np.ndarray, law: int, lawp: np.ndarray, held: float,
                  t1: float, t: float, y: np.ndarray, f0: np.ndarray, h: float,
                  y1: np.ndarray, f1: np.ndarray, left: float, right: float,
                  res: np.ndarray) -> None:
    """Fold the least tension inside an accepted step [t, t + h] into ``res``.

    The tension is sampled on the step's cubic Hermite interpolant; a dip below both ends
    and below the run's least so far is refined by golden section with true sub-steps."""
    K = np.empty((N_STAGES + 1, 4))
    yh, out, ynew, tmp = np.empty(4), np.empty(4), np.empty(4), np.empty(4)
    best, at = min(left, right), -1.0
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
        if tens < best:
            best, at = tens, u
    if at < 0.0 or best >= res[F_TMIN]:
        return
    width = 1.0 / (TENSION_SAMPLES + 1.0)
    a, b = max(at - width, 0.0), min(at + width, 1.0)
    c = b - _GOLD * (b - a)
    d = a + _GOLD * (b - a)
    fc = _probe(phase, gp, law, lawp, held, t1, t, y, f0, c * h, K, ynew, tmp)
    fd = _probe(phase, gp, law, lawp, held, t1, t, y, f0, d * h, K, ynew, tmp)
    res[F_NFEV] += 2 * N_STAGES
    for _ in range(TENSION_GOLDEN):
        if fc < fd:
            b, d, fd = d, c, fc
            c = b - _GOLD * (b - a)
            fc = _probe(phase, gp, law, lawp, held, t1, t, y, f0, c * h, K, ynew, tmp)
        else:
            a, c, fc = c, d, fd
            d = a + _GOLD * (b - a)
            fd = _probe(phase, gp, law, lawp, held, t1, t, y, f0, d * h, K, ynew, tmp)
        res[F_NFEV] += N_STAGES
    res[F_TMIN] = min(res[F_TMIN], fc, fd)


@nb.njit(cache=True)
def _fly(phase: int, gp: np.ndarray, law: int, lawp: np.ndarray, held: float, t1: float,
         t0: float, t_end: float, y: np.ndarray, target: float, rtol: float,
         res: np.ndarray, ser: np.ndarray) -> float:
    """Integrate ``phase`` from t0 until t_end or, for PH_RATE, until ln L~ = target.

    ``y`` is advanced in place; returns the time reached (the stop's, for PH_RATE)."""
    K = np.empty((N_STAGES + 1, 4))
    ynew, tmp = np.empty(4), np.empty(4)
    atol = rtol * 1e-2
    t = t0
    h = min(FIRST_STEP, t_end - t0)
    if h <= 0.0:
        return t
    tension = _rhs(phase, gp, law, lawp, held, t1, t, y, K[0])
    res[F_NFEV] += 1
    _observe(res, phase, t, y, K[0], tension, gp, 0.0, ser)
    left = tension
    f0 = np.empty(4)
    rejected = False
    while t < t_end:
        if h < MIN_STEP_REL * max(1.0, abs(t)):
            res[F_FINISHED] = 0.0
            return t
        if t + h > t_end:
            h = t_end - t
        tension = _step(phase, gp, law, lawp, held, t1, t, y, h, K, ynew, tmp)
        res[F_NFEV] += N_STAGES
        err = _error(K, h, y, ynew, rtol, atol)
        if err >= 1.0:
            h *= max(MIN_FACTOR, SAFETY * err ** ERR_EXPONENT)
            rejected = True
            continue
        if phase == PH_RATE and ynew[2] <= target:
            # Land on the stop: the step whose end has ln L~ = target (Illinois regula
            # falsi on the step size, bracketed by 0 and h).
            lo, flo, hi, fhi = 0.0, y[2] - target, h, ynew[2] - target
            hm, side = h, 0
            for _ in range(STOP_SECANT_ITERATIONS):
                hm = (lo * fhi - hi * flo) / (fhi - flo)
                tension = _step(phase, gp, law, lawp, held, t1, t, y, hm, K, ynew, tmp)
                res[F_NFEV] += N_STAGES
                fm = ynew[2] - target
                if abs(fm) <= STOP_TOL * max(1.0, abs(target)):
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
            for i in range(4):
                f0[i] = K[0, i]
            _interior_min(phase, gp, law, lawp, held, t1, t, y, f0, hm, ynew, K[N_STAGES],
                          left, tension, res)
            for i in range(4):
                y[i] = ynew[i]
            _observe(res, phase, t + hm, y, K[N_STAGES], tension, gp, hm, ser)
            res[F_FINISHED] = 1.0
            return t + hm
        factor = MAX_FACTOR if err == 0.0 else min(MAX_FACTOR, SAFETY * err ** ERR_EXPONENT)
        if rejected:
            factor = min(1.0, factor)
        for i in range(4):
            f0[i] = K[0, i]
        _interior_min(phase, gp, law, lawp, held, t1, t, y, f0, h, ynew, K[N_STAGES], left,
                      tension, res)
        t += h
        for i in range(4):
            y[i] = ynew[i]
            K[0, i] = K[N_STAGES, i]
        _observe(res, phase, t, y, K[0], tension, gp, h, ser)
        left = tension
        h *= factor
        rejected = False
    return t


@nb.njit(cache=True, nogil=True)
def control_cell(theta0: float, omega0: float, code: int, gp: np.ndarray, law: int,
                 lawp: np.ndarray, ratio: float, hold: float, rtol: float,
                 res: np.ndarray, ser: np.ndarray) -> None:
    """Fly one controlled retrieval and fill ``res`` (:data:`CELL_FIELDS`).

    ``code`` is a controller code of :mod:`tetherdyn.core.control`, ``gp`` its gains,
    (``law``, ``lawp``) the commanded length law (:mod:`tetherdyn.maps.lawcodes`), ``hold``
    the time flown after the commanded reel-in (a tension law) or after the reel's stop,
    the length held (a rate law), nondimensional. The
    accepted steps are recorded in ``ser`` while it has rows (``res["series"]`` of them:
    tau, theta, theta', L~, L~', T~); pass a (0, 6) array to record nothing.

    Examples
    --------
    >>> import math, numpy as np
    >>> from tetherdyn.maps.control_kernels import CELL_FIELDS, control_cell
    >>> from tetherdyn.maps.lawcodes import law_params
    >>> res = np.zeros(len(CELL_FIELDS))
    >>> control_cell(0.1, 0.0, 2, np.array([0.6, 0, 0, 0]), 0, law_params(0, 0.3, 10.0),
    ...              10.0, 0.0, 1e-10, res, np.empty((0, 6)))
    >>> int(res[0]), round(float(res[5]), 12)  # oscillating, stopped at L~ = 1/R
    (0, 0.1)
    """
    for i in range(N_FIELDS):
        res[i] = 0.0
    res[F_TMIN] = res[F_VMIN] = res[F_AMIN] = math.inf
    res[F_TMAX] = res[F_VMAX] = res[F_AMAX] = -math.inf
    res[F_FINISHED] = 1.0
    y = np.empty(4)
    c, d = lawp[P_C], lawp[P_RAMP]
    tau_r = math.log(ratio) / c
    if code == _control.CONTROL_RATE_DAMPING:
        y[0], y[1], y[2], y[3] = theta0, omega0, 0.0, 0.0
        target = -math.log(ratio) + 0.5 * c * d
        t_cap = REEL_TIME_FACTOR * tau_r + REEL_SLACK_TIME
        res[F_FINISHED] = 0.0  # until the reel is landed on its stop
        t = _fly(PH_RATE, gp, law, lawp, 0.0, 0.0, 0.0, t_cap, y, target, rtol, res, ser)
        if res[F_FINISHED] == 1.0 and d > 0.0:
            t = _fly(PH_RATE_RAMP, gp, law, lawp, 0.0, t, t, t + d, y, 0.0, rtol, res, ser)
        res[F_TAU], res[F_LEN] = t, math.exp(y[2])
        res[F_LEN_FINAL] = res[F_LEN]
        if res[F_FINISHED] == 1.0 and hold > 0.0:
            _fly(PH_HELD, gp, law, lawp, 0.0, 0.0, t, t + hold, y, 0.0, rtol, res, ser)
    else:
        y[0], y[1], y[2] = theta0, omega0, 1.0
        y[3] = _log_rate(law, lawp, 0.0) * _length(law, lawp, 0.0)
        t_c = lawp[P_RAMP_START] + d if d > 0.0 else tau_r
        t = _fly(PH_TENSION, gp, law, lawp, 0.0, 0.0, 0.0, t_c, y, 0.0, rtol, res, ser)
        res[F_TAU], res[F_LEN] = t, y[2]
        _fly(PH_TENSION_HELD, gp, law, lawp, 1.0 / ratio, 0.0, t, t + hold, y, 0.0, rtol, res,
             ser)
        res[F_LEN_FINAL] = y[2]
    e = 0.5 * y[1] * y[1] + 1.5 * math.sin(y[0]) ** 2
    res[F_E], res[F_TH], res[F_OM] = e, y[0], y[1]
    if e < SEPARATRIX_ENERGY:
        res[F_STATE] = OSCILLATING
    elif y[1] > 0.0:
        res[F_STATE] = SPINNING_PROGRADE
    else:
        res[F_STATE] = SPINNING_RETROGRADE


@nb.njit(cache=True, nogil=True)
def control_row(theta0: np.ndarray, omega0: float, code: int, gp: np.ndarray, law: int,
         lawp: np.ndarray, ratio: float, hold: float, out: np.ndarray) -> None:
    """A row of cells: the fast pass, then the doubtful cells again, tightly."""
    none = np.empty((0, 6))
    for j in range(theta0.size):
        control_cell(theta0[j], omega0, code, gp, law, lawp, ratio, hold, FAST_RTOL, out[j],
                     none)
        if abs(out[j, F_E] - SEPARATRIX_ENERGY) < DOUBT:
            nfev = out[j, F_NFEV]
            control_cell(theta0[j], omega0, code, gp, law, lawp, ratio, hold, REFERENCE_RTOL,
                         out[j], none)
            out[j, F_NFEV] += nfev


@nb.njit(cache=True, nogil=True)
def sample_cells(theta0: np.ndarray, omega0: np.ndarray, code: int, gps: np.ndarray, law: int,
             lawps: np.ndarray, ratios: np.ndarray, hold: float, rtol: float,
             out: np.ndarray) -> None:
    """Cells of their own inputs each (a dispersion's samples), at tolerance ``rtol``."""
    none = np.empty((0, 6))
    for j in range(theta0.size):
        control_cell(theta0[j], omega0[j], code, gps[j], law, lawps[j], ratios[j], hold, rtol,
                     out[j], none)
