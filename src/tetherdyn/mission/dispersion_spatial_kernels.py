"""The compiled kernels of the 3-D dispersion engine (:mod:`.dispersion_spatial`): a batch of
samples through the unit-vector dumbbell, the least tension and max |phi| observed.

Each sample is integrated by the adaptive DOP853 loop of the 3-D maps
(:func:`tetherdyn.maps.kernels3d._dop853`, observing) through its reel-in (the stop ramp
as a second smooth piece), then held, the step carried from piece to piece. Within every
accepted step the state is interpolated by the quintic Hermite polynomial of the tether's
unit vector e through e, e', e'' at both ends (error O(h^6)) and sampled at
:data:`tetherdyn.maps.kernels3d_observe.SUBSTEPS` points; there the tension
T / (m_bar Omega^2 L_i) = L~ lambda - L~'' (:func:`tetherdyn.core.spatial.tension3`, model
notes section 9) and -sin^2 phi = -e_z^2 are taken, each local minimum refined by the
parabola through it and its two neighbours (error O((h / SUBSTEPS)^3)).
"""

from __future__ import annotations

import math

import numba as nb
import numpy as np

from tetherdyn.core.model import SEPARATRIX_ENERGY
from tetherdyn.maps import kernels, kernels3d
from tetherdyn.maps.kernels import TYPED_FALSE
from tetherdyn.maps.kernels3d_observe import NOBS, OBS_PMIN, OBS_TMIN

from .dispersion_kernels import lawp_of

#: Hold over which a 3-D sample's out-of-plane amplitude (max |phi|) is measured: 2 pi,
#: at least one out-of-plane period 2 pi / sqrt(1 + 3 cos^2 theta) (pi to 1.3 pi).
PHI_AMPLITUDE_HOLD = 2.0 * math.pi


@nb.njit(cache=True, nogil=True)
def spatial_batch(theta0: np.ndarray, omega0: np.ndarray, phi0: np.ndarray,  # noqa: PLR0915 (one compiled step loop)
                   dphi0: np.ndarray, c: np.ndarray, ratio: np.ndarray, law: int,
                   lawp0: np.ndarray, stop_ramp: float, verdict_hold: float, tension_hold: float,
                   with_tension: bool, rtol: float, atol: float, exit_energy: float,
                   energy: np.ndarray, state: np.ndarray, phi_amp: np.ndarray,
                   t_min: np.ndarray, failed: np.ndarray) -> int:
    """Every sample: the reel-in, then the hold split at its windows (:mod:`.dispersion_spatial`).
    Returns the function evaluations."""
    n = theta0.size
    lawp = lawp0.copy()  # the law's entries that do not depend on c~ and R (a table's shape)
    y = np.empty(6)
    obs = np.empty(NOBS)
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
        obs[OBS_TMIN], obs[OBS_PMIN] = math.inf, math.inf
        hs[0] = 0.0
        t1, d = lawp[kernels.P_RAMP_START], lawp[kernels.P_RAMP]
        ex = math.inf if with_tension else exit_energy
        never = kernels3d.TYPED_STOP_NEVER
        tum, nf, ok, stopped = kernels3d._dop853(law, lawp, 0.0, 0.0, t1, y, rtol, atol,
                                                never, ex, TYPED_FALSE, with_tension,
                                                TYPED_FALSE, obs, hs)
        evals += nf
        if d > 0.0 and ok and not stopped:
            tum, nf, ok, stopped = kernels3d._dop853(law, lawp, 0.0, t1, t1 + d, y, rtol,
                                                    atol, never, ex, tum, with_tension,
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
            p_seg, nf, ok, _ = kernels3d._dop853(
                kernels.TYPED_HOLD, lawp, ell_hold, t_hold + start, t_hold + end, y, rtol,
                atol, kernels3d.TYPED_STOP_PASSAGE if in_v and not more else never, math.inf,
                TYPED_FALSE, end <= w_t, end <= w_phi, obs, hs)
            evals += nf
            passed = passed or (in_v and p_seg)
            start = end
        phi_amp[i] = math.asin(math.sqrt(min(1.0, -obs[OBS_PMIN]))) if osc else math.inf
        t_min[i] = obs[OBS_TMIN] if with_tension else math.nan
        if osc:
            state[i] = kernels3d.OSCILLATING
        elif not passed:
            state[i] = kernels3d.UNDETERMINED
        else:
            state[i] = kernels3d.PROGRADE if omega_end > 0.0 else kernels3d.RETROGRADE
        failed[i] = not ok
    return evals

