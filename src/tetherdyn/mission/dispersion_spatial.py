"""The 3-D engine of the Monte Carlo dispersions: every sample through the unit-vector
dumbbell of :mod:`tetherdyn.dynamics.spatial`, compiled, with its minimum tension and
out-of-plane amplitude observed during the integration.

Each sample is integrated by an adaptive DOP853 through its reel-in, then held, with the
tension and -sin^2 phi sampled within every accepted step by a Hermite interpolant (the
compiled kernels of :mod:`tetherdyn.numerics.spatial`).

Two passes, as the planar engine's: a fast pass at ``RTOL_FAST`` for every sample, then the
reference tolerances (``RTOL_3D``, the 3-D map's) for the samples whose outcome the fast
pass's error could change (E3 near 3/2 or above it, near the amplitude limit's energy, the
tension near its limit). Measured against the exact minimum of
:func:`tetherdyn.dynamics.spatial.simulate_spatial` (:mod:`tetherdyn.core.slack`) over 40
samples of tests/mission/test_dispersion3d.py's mission: the least tension within 1.4e-5 of the
hanging tension 3/R (median 7e-7), max |phi| within 2e-6 rad; over 6000 samples of two
missions against the reference pass, within 1e-4 of 3/R and 1e-4 rad (``RTOL_FAST``).

The hold is one integration split at its windows (no restart at each output sample):

- ``PHI_AMPLITUDE_HOLD`` (one orbit) for the out-of-plane amplitude of an oscillating
  sample (max |phi|; inf unless E3 < 3/2);
- the mission's hold (one orbit by default, as :func:`tetherdyn.mission.design.design`
  simulates) for the tension, when the mission holds: the 3-D hold has no closed-form tension
  minimum (it is not integrable), so the minimum is over the hold simulated;
- ``tetherdyn.core.spatial.DEFAULT_HOLD_3D`` (20 pi) for the verdict of a sample with
  E3 >= 3/2 and no passage yet, ended at the first passage of theta through +-pi/2.

With the tension wanted the reel-in runs to its end (no early exit at E3 > 5/2).
"""

from __future__ import annotations

import math
import os

import numpy as np

from tetherdyn.core.model import (
    OSCILLATING,
    SEPARATRIX_ENERGY,
    SPINNING_PROGRADE,
    SPINNING_RETROGRADE,
    turning_angle,
)
from tetherdyn.core.parallel import map_threads
from tetherdyn.maps.lawcodes import LAW_CODES, LAWS
from tetherdyn.numerics.spatial import (
    PHI_AMPLITUDE_HOLD,
    SPIN_EXIT_ENERGY_3D,
    UNDETERMINED,
    spatial_batch,
)

from .dispersion_result import Outcomes
from .dispersion_sampling import Samples

#: Tolerances of the reference pass: those of the 3-D map
#: (:func:`tetherdyn.maps.spatial.spatial_map`).
RTOL_3D, ATOL_3D = 1e-10, 1e-12
#: Tolerances of the fast pass: 2.5 times fewer steps than the reference's (DOP853's
#: error ~ h^8). Measured against the reference pass over 3000 samples of each of two
#: missions (the benchmark's, and one with P(spin) = 0.68): E3 within 2e-6, the least
#: tension within 1e-4 of 3/R (99 % within 1.5e-5), max |phi| within 1e-4 rad (99 % within
#: 5e-6); states differed only for E3 >= 3/2 (2 of 3000), which are all rechecked.
RTOL_FAST, ATOL_FAST = 1e-7, 1e-9
#: A fast-pass sample is recomputed at the reference tolerances when its E3 is within this
#: of 3/2 or of the amplitude limit's energy (the planar engine's margin, 1e-3, thousands
#: of times the fast pass's E3 error), or E3 >= 3/2 - margin at all (its verdict comes from
#: watching the hold for a passage, which the two tolerances may see differently).
ENERGY_MARGIN_3D = 1e-3
#: ... or its least tension is within this fraction of 3/R of the tension limit (ten times
#: the fast pass's worst tension error).
TENSION_MARGIN_3D = 1e-3



def spatial_engine(s: Samples, law: str,  # noqa: PLR0913 (the engines' one interface, ENGINES)
                   stop_ramp: float, e_limit: float, t_limit: float,
                   hold: bool, *, step: float = 0.0, threads: int | None = None,
                   method: str = "lockstep", tension: bool = True,
                   hold_tau: float = PHI_AMPLITUDE_HOLD) -> Outcomes:
    """The 3-D dumbbell over every sample (module docstring), on threads.

    Parameters
    ----------
    s
        The samples (nondimensional starts, c~ and R).
    law
        "exponential" or "uniform".
    stop_ramp
        Duration of the smooth stop (nondimensional; 0: abrupt).
    e_limit, t_limit
        Energy of the amplitude limit and the tension limit (nondimensional): fast-pass
        samples near either, or near E3 = 3/2, are recomputed at the reference tolerances.
    step, method
        Not used in 3-D (the planar engine's); taken so that both engines share a
        signature.
    hold
        The mission holds the length after the reel-in: its tension enters the minimum.
    threads
        Worker threads (default: all cores); results do not depend on it.
    tension
        Compute the minimum tension (False: NaN, and spinning samples may stop early).
    hold_tau
        The mission's hold (nondimensional) over which the hold's tension is observed.

    Returns
    -------
    Outcomes
        E3 at the end of the reel-in, spin (a passage seen), the in-plane amplitude bound
        asin sqrt(2 E3 / 3) (inf unless oscillating), the least tension
        T / (m_bar Omega^2 L_i), max |phi| over ``PHI_AMPLITUDE_HOLD`` (rad) and the
        undetermined ones.

    Examples
    --------
    >>> import numpy as np
    >>> one = np.ones(1)
    >>> s = Samples(theta0=0.14 * one, omega0=0 * one, c_tilde=0.2 * one, ratio=10 * one,
    ...             phi0=0.01 * one, phi_rate0=0 * one)
    >>> o = spatial_engine(s, "exponential", 0.0, 1.5, 0.0, True)
    >>> bool(o.spin[0]), round(float(o.tension_min[0]), 3)
    (False, 0.246)
    """
    from tetherdyn.core.spatial import DEFAULT_HOLD_3D

    n = s.theta0.size
    energy, phi_amp, t_min = np.empty(n), np.empty(n), np.empty(n)
    state = np.empty(n, np.int8)
    failed = np.zeros(n, np.bool_)
    code = LAW_CODES[law]
    lawp0 = LAWS[law].params(1.0, math.e)  # c~, R set per sample (lawp_of)
    arrays = [np.ascontiguousarray(a, dtype=float) for a in (
        s.theta0, s.omega0, s.phi0, s.phi_rate0, s.c_tilde, s.ratio)]
    outs = (energy, state, phi_amp, t_min, failed)
    workers = max(1, min(threads or os.cpu_count() or 1, n))
    with_t = bool(tension)
    t_hold = float(hold_tau) if hold else 0.0

    def run(ins: list[np.ndarray], res: tuple[np.ndarray, ...], rtol: float, atol: float
            ) -> int:
        m = ins[0].size
        cut = np.linspace(0, m, min(m, 4 * workers) + 1).astype(int)

        def part(k: int) -> int:
            sl = slice(cut[k], cut[k + 1])
            return int(spatial_batch(*(a[sl] for a in ins), code, lawp0, stop_ramp,
                                      DEFAULT_HOLD_3D, t_hold, with_t, rtol, atol,
                                      SPIN_EXIT_ENERGY_3D, *(o[sl] for o in res)))

        return sum(map_threads(part, range(cut.size - 1), workers))

    evals = run(arrays, outs, RTOL_FAST, ATOL_FAST)
    near = (energy >= SEPARATRIX_ENERGY - ENERGY_MARGIN_3D) \
        | (np.abs(energy - e_limit) < ENERGY_MARGIN_3D)
    if with_t:
        near |= np.abs(t_min - t_limit) < TENSION_MARGIN_3D * 3.0 / s.ratio
    idx = np.flatnonzero(near)
    if idx.size:
        res = tuple(o[idx] for o in outs)
        evals += run([a[idx] for a in arrays], res, RTOL_3D, ATOL_3D)
        for o, r in zip(outs, res, strict=True):
            o[idx] = r
    osc = state == OSCILLATING
    amp = np.where(osc, turning_angle(energy), np.inf)
    return Outcomes(energy=energy, spin=(state == SPINNING_PROGRADE)
                    | (state == SPINNING_RETROGRADE), amplitude=amp, tension_min=t_min,
                    out_of_plane_amplitude=phi_amp,
                    undetermined=state == UNDETERMINED, rechecked=int(idx.size),
                    failed=int(failed.sum()), evals=int(evals))
