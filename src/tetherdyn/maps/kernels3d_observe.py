"""What the 3-D DOP853 loop (:func:`tetherdyn.maps.kernels3d._dop853`) observes between its
accepted steps, for the 3-D dispersions: the tension and -sin^2 phi at Hermite-interpolated
points of every step, each kept as its least value refined by a parabola through the last
three samples (the observer array ``obs``, :data:`NOBS` slots).

Pure numerics (numba, ``cache=True``, inlined into the loop).
"""

from __future__ import annotations

import math

import numba as nb
import numpy as np

from tetherdyn.core.spatial import unit_vector_accel

from .kernels import LAW_HOLD, _length_accel, _log_rate, parabola_min

_unit_vector_accel = nb.njit(cache=True, inline="always")(unit_vector_accel)


#: Interpolated samples per accepted step (the step's end included) of the observed
#: quantities of :func:`_dop853` (the 3-D dispersions' tension and out-of-plane angle): the
#: Hermite polynomial's error is O(h^6), the parabola's O((h/8)^3); at 4 the tension's worst
#: error was 8 times larger (6e-4 of 3/R), at 8 it is below 1e-4 (measured, the 3-D
#: dispersion engine's RTOL_FAST).
SUBSTEPS = 8
#: Slots of the observer array ``obs`` of :func:`_dop853`: least tension so far and the
#: last two tension samples (t, value), then the same for -sin^2 phi.
OBS_TMIN, _TPT, _TPV, _TQT, _TQV, OBS_PMIN, _PPT, _PPV, _PQT, _PQV = range(10)
NOBS = 10


@nb.njit(cache=True, inline="always")
def _tension(law: int, lawp: np.ndarray, ell_hold: float, t: float, e: np.ndarray,
             w: np.ndarray) -> float:
    """T / (m_bar Omega^2 L_i) = L~ lambda - L~'' at tau = t for e, e'
    (:func:`tetherdyn.core.spatial.tension3`; ``law`` LAW_HOLD: L~ = ell_hold)."""
    if law == LAW_HOLD:
        ell, acc, k = ell_hold, 0.0, 0.0
    else:
        ell, acc = _length_accel(law, lawp, t)
        k = _log_rate(law, lawp, t)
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
        obs[OBS_TMIN] = min(obs[OBS_TMIN], v)
        obs[_TPT], obs[_TPV], obs[_TQT], obs[_TQV] = -math.inf, math.inf, t, v
    if track_phi:
        v = _neg_sin2_phi(y[:3])
        obs[OBS_PMIN] = min(obs[OBS_PMIN], v)
        obs[_PPT], obs[_PPV], obs[_PQT], obs[_PQV] = -math.inf, math.inf, t, v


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
