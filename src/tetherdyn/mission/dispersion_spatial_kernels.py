"""The compiled kernels of the 3-D dispersion engine (:mod:`.dispersion_spatial`): a batch of
samples through the unit-vector dumbbell, the least tension and max |phi| observed.

Each sample is integrated by an adaptive DOP853 (the tableau, right-hand side and step
control of :mod:`tetherdyn.maps.kernels3d`) through its reel-in (the stop ramp as a second
smooth piece), then held. Within every accepted step the state is interpolated by the
quintic Hermite polynomial of the tether's unit vector e through e, e', e'' at both ends
(error O(h^6)) and sampled at :data:`SUBSTEPS` points; there the tension
T / (m_bar Omega^2 L_i) = L~ lambda - L~'' (:func:`tetherdyn.core.spatial.tension3`, model
notes section 9) and -sin^2 phi = -e_z^2 are taken, each local minimum refined by the
parabola through it and its two neighbours (error O((h / SUBSTEPS)^3)).
"""

from __future__ import annotations

import math

import numba as nb
import numpy as np

from tetherdyn.core.model import SEPARATRIX_ENERGY
from tetherdyn.core.spatial import unit_vector_accel
from tetherdyn.maps import kernels, kernels3d
from tetherdyn.maps.kernels import TYPED_FALSE

from .dispersion_kernels import lawp_of, parabola_min

#: Hold over which a 3-D sample's out-of-plane amplitude (max |phi|) is measured: 2 pi,
#: at least one out-of-plane period 2 pi / sqrt(1 + 3 cos^2 theta) (pi to 1.3 pi).
PHI_AMPLITUDE_HOLD = 2.0 * math.pi
#: Interpolated samples per accepted step (the step's end included): the Hermite
#: polynomial's error is O(h^6), the parabola's O((h/8)^3); at 4 the tension's worst error
#: was 8 times larger (6e-4 of 3/R), at 8 it is below 1e-4 (measured, the engine's RTOL_FAST).
SUBSTEPS = 8
#: Slots of the observer array ``obs``: least tension so far and the last two tension
#: samples (t, value), then the same for -sin^2 phi.
_TMIN, _TPT, _TPV, _TQT, _TQV, _PMIN, _PPT, _PPV, _PQT, _PQV = range(10)
_NOBS = 10

_unit_vector_accel = nb.njit(cache=True, inline="always")(unit_vector_accel)


@nb.njit(cache=True, inline="always")
def _tension(law: int, lawp: np.ndarray, ell_hold: float, t: float, e: np.ndarray,
             w: np.ndarray) -> float:
    """T / (m_bar Omega^2 L_i) at tau = t for e, e' (``law`` LAW_HOLD: L~ = ell_hold)."""
    if law == kernels.LAW_HOLD:
        ell, acc, k = ell_hold, 0.0, 0.0
    else:
        ell, acc = kernels._length_accel(law, lawp, t)
        k = kernels._log_rate(law, lawp, t)
    lam = _unit_vector_accel(e[0], e[1], e[2], w[0], w[1], w[2], k)[3]
    return ell * lam - acc


@nb.njit(cache=True, inline="always")
def _observe(obs: np.ndarray, slot: int, t: float, v: float) -> None:
    """A new sample (t, v) of an observed quantity: keep its least value, refined by the
    parabola through the last three samples."""
    lo = min(obs[slot], v)
    if math.isfinite(obs[slot + 2]):
        lo = min(lo, parabola_min(obs[slot + 1], obs[slot + 2], obs[slot + 3],
                                  obs[slot + 4], t, v))
    obs[slot] = lo
    obs[slot + 1], obs[slot + 2] = obs[slot + 3], obs[slot + 4]
    obs[slot + 3], obs[slot + 4] = t, v


@nb.njit(cache=True, inline="always")
def _neg_sin2_phi(e: np.ndarray) -> float:
    """-sin^2 phi = -e_z^2 / |e|^2: its least value gives max |phi| (|phi| <= pi/2), and
    unlike |phi| it has no kink at phi = 0 (and needs no atan2)."""
    return -e[2] * e[2] / (e[0] * e[0] + e[1] * e[1] + e[2] * e[2])


@nb.njit(cache=True)
def _start_observing(obs: np.ndarray, law: int, lawp: np.ndarray, ell_hold: float,
                     t: float, y: np.ndarray, track_t: bool, track_phi: bool) -> None:
    """Begin a smooth piece: its first sample, no left neighbour (the tension jumps
    between pieces, so no parabola spans two)."""
    if track_t:
        v = _tension(law, lawp, ell_hold, t, y[:3], y[3:])
        obs[_TMIN] = min(obs[_TMIN], v)
        obs[_TPT], obs[_TPV], obs[_TQT], obs[_TQV] = -math.inf, math.inf, t, v
    if track_phi:
        v = _neg_sin2_phi(y[:3])
        obs[_PMIN] = min(obs[_PMIN], v)
        obs[_PPT], obs[_PPV], obs[_PQT], obs[_PQV] = -math.inf, math.inf, t, v


@nb.njit(cache=True)
def _dop853_observed(law: int, lawp: np.ndarray, ell_hold: float, t0: float, t1: float,
                     y: np.ndarray, rtol: float, atol: float, stop_at_passage: bool,
                     exit_energy: float, passed: bool, track_t: bool, track_phi: bool,
                     obs: np.ndarray, hs: np.ndarray) -> tuple[bool, int, bool, bool]:
    """:func:`tetherdyn.kernels3d._dop853` (the same steps and returns) that also feeds
    ``obs`` with the tension (``track_t``) and -sin^2 phi (``track_phi``) at ``SUBSTEPS``
    Hermite-interpolated points of every accepted step. ``hs[0]``: the first step (0: the
    kernels' ``FIRST_STEP``), set on return to the next step the control proposes, so that
    the next piece of a sample does not start again from a small step."""
    ns = kernels3d.N_STAGES
    K = np.empty((ns + 1, 6))
    yt, yn, f = np.empty(6), np.empty(6), np.empty(6)
    ys = np.empty(6)
    nfev = 0
    if t1 <= t0:
        return passed, nfev, True, False
    if track_t or track_phi:
        _start_observing(obs, law, lawp, ell_hold, t0, y, track_t, track_phi)
    t = t0
    h = min(hs[0] if hs[0] > 0.0 else kernels.FIRST_STEP, t1 - t0)
    kernels3d._rhs(law, lawp, t, y, f)
    nfev += 1
    rejected = False
    while t < t1:
        if h < kernels.MIN_STEP_REL * max(1.0, abs(t)):
            return passed, nfev, False, False
        if t + h > t1:
            h = t1 - t
        err = kernels3d._dop853_step(law, lawp, t, h, y, f, K, yt, yn, rtol, atol)
        nfev += ns
        if err >= 1.0:
            h *= max(kernels.MIN_FACTOR, kernels.SAFETY * err ** kernels.ERR_EXPONENT)
            rejected = True
            continue
        factor = kernels.MAX_FACTOR if err == 0.0 else \
            min(kernels.MAX_FACTOR, kernels.SAFETY * err ** kernels.ERR_EXPONENT)
        if rejected:
            factor = min(1.0, factor)
        if yn[0] * y[0] < 0.0:
            passed = True
        if track_t or track_phi:
            for q in range(1, SUBSTEPS + 1):
                s_ = q / SUBSTEPS
                if q == SUBSTEPS:
                    ys[:] = yn
                else:
                    _hermite(y, f, yn, K[ns], h, s_, ys)
                if track_t:
                    _observe(obs, _TMIN, t + s_ * h,
                             _tension(law, lawp, ell_hold, t + s_ * h, ys[:3], ys[3:]))
                if track_phi:
                    _observe(obs, _PMIN, t + s_ * h, _neg_sin2_phi(ys[:3]))
        t += h
        for i in range(6):
            y[i] = yn[i]
            f[i] = K[ns, i]
        h *= factor
        rejected = False
        hs[0] = h
        if passed and (stop_at_passage or kernels3d._energy3(y) > exit_energy):
            return passed, nfev, True, not stop_at_passage
    return passed, nfev, True, False


@nb.njit(cache=True, inline="always")
def _hermite(y0: np.ndarray, f0: np.ndarray, y1: np.ndarray, f1: np.ndarray, h: float,
             s: float, out: np.ndarray) -> None:
    """(e, e') at t0 + s h from the quintic Hermite polynomial of e through (e, e', e'')
    at both ends of a step (y = (e, e'), f = y')."""
    s2, s3 = s * s, s * s * s
    s4, s5 = s3 * s, s3 * s2
    h0, h1 = 1.0 - 10.0 * s3 + 15.0 * s4 - 6.0 * s5, s - 6.0 * s3 + 8.0 * s4 - 3.0 * s5
    h2 = 0.5 * (s2 - 3.0 * s3 + 3.0 * s4 - s5)
    h3, h4 = 10.0 * s3 - 15.0 * s4 + 6.0 * s5, -4.0 * s3 + 7.0 * s4 - 3.0 * s5
    h5 = 0.5 * (s3 - 2.0 * s4 + s5)
    d0, d1 = -30.0 * s2 + 60.0 * s3 - 30.0 * s4, 1.0 - 18.0 * s2 + 32.0 * s3 - 15.0 * s4
    d2 = 0.5 * (2.0 * s - 9.0 * s2 + 12.0 * s3 - 5.0 * s4)
    d3, d4 = 30.0 * s2 - 60.0 * s3 + 30.0 * s4, -12.0 * s2 + 28.0 * s3 - 15.0 * s4
    d5 = 0.5 * (3.0 * s2 - 8.0 * s3 + 5.0 * s4)
    for i in range(3):
        p0, v0, a0 = y0[i], y0[3 + i], f0[3 + i]
        p1, v1, a1 = y1[i], y1[3 + i], f1[3 + i]
        out[i] = h0 * p0 + h1 * h * v0 + h2 * h * h * a0 + h3 * p1 + h4 * h * v1 \
            + h5 * h * h * a1
        out[3 + i] = (d0 * p0 + d3 * p1) / h + d1 * v0 + d4 * v1 + (d2 * a0 + d5 * a1) * h


@nb.njit(cache=True, nogil=True)
def spatial_batch(theta0: np.ndarray, omega0: np.ndarray, phi0: np.ndarray,
                   dphi0: np.ndarray, c: np.ndarray, ratio: np.ndarray, law: int,
                   stop_ramp: float, verdict_hold: float, tension_hold: float,
                   with_tension: bool, rtol: float, atol: float, exit_energy: float,
                   energy: np.ndarray, state: np.ndarray, phi_amp: np.ndarray,
                   t_min: np.ndarray, failed: np.ndarray) -> int:
    """Every sample: the reel-in, then the hold split at its windows (:mod:`.dispersion_spatial`).
    Returns the function evaluations."""
    n = theta0.size
    lawp = np.empty(4)
    y = np.empty(6)
    obs = np.empty(_NOBS)
    cuts = np.empty(3)
    hs = np.zeros(1)
    evals = 0
    for i in range(n):
        lawp_of(c[i], ratio[i], stop_ramp, lawp)
        cp, sp = math.cos(phi0[i]), math.sin(phi0[i])
        ct, st = math.cos(theta0[i]), math.sin(theta0[i])
        y[0], y[1], y[2] = cp * ct, cp * st, sp
        y[3] = -sp * ct * dphi0[i] - cp * st * omega0[i]
        y[4] = -sp * st * dphi0[i] + cp * ct * omega0[i]
        y[5] = cp * dphi0[i]
        obs[_TMIN], obs[_PMIN] = math.inf, math.inf
        hs[0] = 0.0
        t1, d = lawp[kernels.P_RAMP_START], lawp[kernels.P_RAMP]
        ex = math.inf if with_tension else exit_energy
        tum, nf, ok, stopped = _dop853_observed(law, lawp, 0.0, 0.0, t1, y, rtol, atol,
                                                TYPED_FALSE, ex, TYPED_FALSE, with_tension,
                                                TYPED_FALSE, obs, hs)
        evals += nf
        if d > 0.0 and ok and not stopped:
            tum, nf, ok, stopped = _dop853_observed(law, lawp, 0.0, t1, t1 + d, y, rtol,
                                                    atol, TYPED_FALSE, ex, tum, with_tension,
                                                    TYPED_FALSE, obs, hs)
            evals += nf
        e = kernels3d._energy3(y)
        energy[i] = e
        omega_end = y[0] * y[4] - y[1] * y[3]
        osc = e < SEPARATRIX_ENERGY
        # the hold's windows: phi amplitude, tension, verdict (0: not needed)
        w_phi = PHI_AMPLITUDE_HOLD if osc else 0.0
        w_t = tension_hold if with_tension else 0.0
        w_v = verdict_hold if (not osc and not tum) else 0.0
        cuts[0], cuts[1], cuts[2] = w_phi, w_t, w_v
        cuts.sort()
        ell_hold = 1.0 / ratio[i]
        t_hold, start, passed = t1 + d, 0.0, tum
        for k in range(3):
            end = cuts[k]
            if end <= start or not ok:
                continue
            in_v = end <= w_v  # passages count within the verdict's hold only
            more = end <= w_t or end <= w_phi
            if passed and not more:
                break  # the verdict is known and nothing else is observed
            p_seg, nf, ok, _ = _dop853_observed(
                kernels.TYPED_HOLD, lawp, ell_hold, t_hold + start, t_hold + end, y, rtol,
                atol, in_v and not more, math.inf, TYPED_FALSE, end <= w_t, end <= w_phi, obs, hs)
            evals += nf
            passed = passed or (in_v and p_seg)
            start = end
        phi_amp[i] = math.asin(math.sqrt(min(1.0, -obs[_PMIN]))) if osc else math.inf
        t_min[i] = obs[_TMIN] if with_tension else math.nan
        if osc:
            state[i] = kernels3d.OSCILLATING
        elif not passed:
            state[i] = kernels3d.UNDETERMINED
        else:
            state[i] = kernels3d.PROGRADE if omega_end > 0.0 else kernels3d.RETROGRADE
        failed[i] = not ok
    return evals

