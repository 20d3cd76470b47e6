"""Monte Carlo dispersions of a retrieval design: the probability of ending spinning.

Plain SI floats in and out (rad, rad/s, relative fractions, N); units are parsed at the CLI
edge. A mission's nominal start (its ``theta0``, or the recommended start: the lower
equilibrium) is perturbed by independent Gaussian errors of

- the start angle theta0 (``theta``, rad) and the start rate d theta/dt (``rate``, rad/s);
- the reel rate c (``c``, relative: c~ = c/Omega and tau_r = ln R / c~ change);
- the final length L_f (``length_final``, relative: R = L_i/L_f and tau_r change; the reel
  runs at rate c until the length reaches L_f);
- the out-of-plane angle and rate (``phi``, ``phi_rate``): with either sigma > 0 every
  sample runs in 3-D (:func:`tetherdyn.mission.dispersion_spatial.spatial_engine`, through
  :data:`ENGINES`: the compiled unit-vector DOP853 of the 3-D map,
  :mod:`tetherdyn.maps.kernels3d`), which adds P(undetermined) (E3 >= 3/2 without a passage of
  pi/2 within the 3-D hold) and the out-of-plane amplitude; its minimum tension is taken
  over the reel-in and the mission's hold as simulated (the 3-D hold has no closed form).

The engines: :mod:`.dispersion_planar` (the batch map engine's splitting, with DOP853
rechecks; its compiled kernels in :mod:`.dispersion_kernels`) and :mod:`.dispersion_spatial`
(the 3-D unit-vector DOP853); the error model, draws and samples:
:mod:`.dispersion_sampling`; what the engines return and its statistics:
:mod:`.dispersion_outcomes`. This module runs them for a mission (:func:`dispersion`) and
finds the fastest reel rate for a required P(spin) (:func:`fastest_p_spin`); their results
are :mod:`.dispersion_result` (:class:`~.dispersion_result.Dispersion`, the JSON
``dispersion`` object, and :class:`~.dispersion_result.FastestPSpin`).

Probabilities carry Wilson score intervals (95 %). The same seed gives the same numbers.
"""

from __future__ import annotations

import math
import time
from collections.abc import Callable
from dataclasses import replace
from typing import Any

import numpy as np

from tetherdyn.core import checks as _checks
from tetherdyn.core import scaling
from tetherdyn.maps.api import DEFAULT_STEP

from .dispersion_outcomes import Z95, Outcomes, percentiles, wilson
from .dispersion_planar import planar_engine
from .dispersion_result import Dispersion, FastestPSpin
from .dispersion_sampling import (
    SIGMA_NAMES,
    Sigmas,
    check_samples,
    draws,
    nominal_start,
    samples_of,
)
from .dispersion_spatial import spatial_engine


def engine_for(sigmas: Sigmas) -> str:
    """The engine a set of sigmas needs.

    Parameters
    ----------
    sigmas
        The :class:`Sigmas`.

    Returns
    -------
    str
        "spatial" if an out-of-plane sigma is > 0, else "planar".

    Raises
    ------
    ValueError
        That engine is not in :data:`ENGINES`.

    Examples
    --------
    >>> engine_for(Sigmas(theta=0.01)), engine_for(Sigmas(phi=0.01))
    ('planar', 'spatial')
    """
    name = "spatial" if sigmas.out_of_plane else "planar"
    if name not in ENGINES:
        raise ValueError("out-of-plane dispersions (sigma phi, sigma phi rate) need the 3-D "
                         "engine, which this version does not have; give them as 0")
    return name


#: Engines by dimension: a function (samples, law, stop_ramp, e_limit, t_limit, hold, *,
#: step, threads, method) -> :class:`Outcomes` (``out_of_plane_amplitude`` filled in 3-D,
#: whose engine also takes ``hold_tau``, the hold over which the tension is observed).
ENGINES: dict[str, Callable[..., Outcomes]] = {"planar": planar_engine,
                                               "spatial": spatial_engine}


def dispersion(mission: Any, samples: int, sigmas: Sigmas, seed: int | None = 0, *,
               z: np.ndarray | None = None, threads: int | None = None,
               step: float = DEFAULT_STEP, method: str = "lockstep") -> Dispersion:
    """Monte Carlo dispersion of a retrieval around its nominal start.

    Parameters
    ----------
    mission
        A :class:`tetherdyn.mission.design.Mission` (its ``duration`` or ``rate`` fixes c~).
    samples
        Number of samples N (1 to ``MAX_SAMPLES``).
    sigmas
        :class:`Sigmas` (rad, rad/s, relative).
    seed
        Seed of ``numpy.random.default_rng``; the same seed gives the same numbers.
    z
        Standard-normal draws of shape (6, N) to use instead of :func:`draws` (rows in the
        order of :data:`SIGMA_NAMES`).
    threads
        Worker threads (default: all cores); results do not depend on it.
    step, method
        Fast-pass step and the planar engine's method (:func:`planar_engine`).

    Returns
    -------
    Dispersion
        Probabilities with Wilson 95 % intervals, percentiles of the final amplitude (rad
        and deg; inf where spinning) and of the least tension (N), counters. In 3-D the
        least tension is over the reel-in and the mission's hold (one orbit by default).

    Raises
    ------
    ValueError, TypeError
        A bad mission, sigmas, count, seed or draws.

    Examples
    --------
    A 3-D dispersion: 1 deg out of plane, amplified by the 10:1 reel-in:

    >>> import math
    >>> from tetherdyn.mission.design import Mission
    >>> m = Mission(altitude=300e3, mass_a=1e5, mass_b=518.0, length_initial=20.7e3,
    ...             length_final=2.07e3, duration=3 * 3600.0)
    >>> d = dispersion(m, 100, Sigmas(theta=math.radians(2.0), phi=math.radians(1.0)))
    >>> d.engine, d.p_slack, round(math.degrees(d.percentiles["out_of_plane_amplitude"]["50"]))
    ('spatial', 0.0, 8)
    """
    from .design import check_mission, energy_limit, nondimensional

    t_start = time.perf_counter()
    m = check_mission(mission)
    if not isinstance(sigmas, Sigmas):
        raise TypeError(f"sigmas must be a Sigmas, got {sigmas!r}")
    sig = sigmas.validated()
    n = check_samples(samples)
    name = engine_for(sig)
    if seed is not None and (isinstance(seed, bool) or int(seed) != seed or seed < 0):
        raise ValueError(f"seed must be an integer >= 0, got {seed!r}")
    if z is None:
        z = draws(n, seed)
    z = np.asarray(z, dtype=float)
    if z.shape != (len(SIGMA_NAMES), n):
        raise ValueError(f"z must have shape ({len(SIGMA_NAMES)}, {n}), got {z.shape}")
    orbit_rate, _, ct, _ = nondimensional(m)
    theta0 = nominal_start(m, ct)
    s = samples_of(m, sig, z, n)
    ramp = m.stop_ramp * orbit_rate
    scale = scaling.tension_scale(scaling.reduced_mass(m.mass_a, m.mass_b), orbit_rate,
                                  m.length_initial)
    hold = m.hold is None or m.hold > 0.0
    # the 3-D hold has no closed-form tension minimum: observed over the mission's hold
    # (one orbit by default, as design simulates it)
    extra = {} if name == "planar" else {
        "hold_tau": 2.0 * math.pi if m.hold is None else m.hold * orbit_rate}
    out = ENGINES[name](s, m.law, ramp, energy_limit(m.amplitude_limit),
                        m.tension_limit / scale, hold, step=step, threads=threads,
                        method=method, **extra)
    k_spin = int(out.spin.sum())
    exceed = ~np.isfinite(out.amplitude) | (out.energy > energy_limit(m.amplitude_limit))
    t_n = out.tension_min * scale
    has_tension = not np.all(np.isnan(t_n))
    slack = t_n <= m.tension_limit
    k_und = 0 if out.undetermined is None else int(out.undetermined.sum())
    pct: dict[str, dict[str, float | None]] = {
        "amplitude": percentiles(out.amplitude),
        "amplitude_deg": {k: (None if v is None else math.degrees(v))
                          for k, v in percentiles(out.amplitude).items()},
        "out_of_plane_amplitude": (None if out.out_of_plane_amplitude is None  # type: ignore[dict-item]
                                   else percentiles(out.out_of_plane_amplitude)),
        "tension_min": percentiles(t_n) if has_tension else None,  # type: ignore[dict-item]
    }
    return Dispersion(
        samples=n, seed=None if seed is None else int(seed), sigmas=sig.as_dict(),
        theta0=float(theta0), omega0=float(m.omega0), engine=name, p_spin=k_spin / n,
        p_spin_ci=wilson(k_spin, n), p_exceed=float(exceed.mean()),
        p_exceed_ci=wilson(int(exceed.sum()), n),
        p_slack=float(slack.mean()) if has_tension else None,
        p_slack_ci=wilson(int(slack.sum()), n) if has_tension else None,
        p_undetermined=k_und / n, p_undetermined_ci=wilson(k_und, n), percentiles=pct,
        rechecked=out.rechecked,
        tension_rechecked=out.tension_rechecked, failed=out.failed, evaluations=out.evals,
        seconds=time.perf_counter() - t_start, tension_scale=scale, data=s, outcomes=out)


# --------------------------------------------------------------------------- fastest

#: Samples per scan row of :func:`fastest_p_spin`, in units of z^2 / target: with no spin
#: among N = 4 z^2 / target samples the Wilson upper end is target / 4, so a rate passes
#: while up to about half the target's share of samples spin (N = 15,366 for 1e-3).
SAMPLES_PER_TARGET = 4.0
#: Largest target P(spin) accepted (beyond it "required P(spin)" is no design goal).
MAX_P_SPIN_TARGET = 0.5


def check_p_spin_target(p_spin_max: Any) -> float:
    """Check a required P(spin).

    Parameters
    ----------
    p_spin_max
        The target probability.

    Returns
    -------
    float
        It, in (0, ``MAX_P_SPIN_TARGET``].

    Examples
    --------
    >>> check_p_spin_target(1e-3)
    0.001
    """
    target = _checks.finite("p_spin_max", p_spin_max)
    if not 0.0 < target <= MAX_P_SPIN_TARGET:
        raise ValueError(f"p_spin_max must be in (0, {MAX_P_SPIN_TARGET:g}], got {target:g}")
    return target


def fastest_p_spin(m: Any, p_spin_max: float, sigmas: Sigmas, seed: int | None = 0, *,
                   samples: int | None = None, threads: int | None = None,
                   progress: Callable[[int, int], None] | None = None) -> FastestPSpin:
    """Largest c~ (shortest t_r) whose P(spin) upper bound is <= ``p_spin_max``.

    The rows of :func:`tetherdyn.mission.design.scan_grid` (the band scan of
    :func:`tetherdyn.mission.design.fastest`) are tested from the fastest (3/4) down, each with
    ``samples`` draws (the same standard-normal draws at every rate: common random
    numbers, so neighbouring rates differ by their dynamics, not by the sampling) around
    the recommended start at that rate (the lower equilibrium; the mission's ``theta0``
    is ignored, as in ``fastest``) with the verdict-only planar engine. The first row that
    passes is the top of the highest feasible band: its edge with the row above is
    bisected to ``EDGE_TOL``. Slower bands are not searched (the answer is the fastest).
    A feasible sliver narrower than a row spacing can be missed, as in ``fastest``.

    Parameters
    ----------
    m
        A :class:`~tetherdyn.mission.design.Mission` (its rate or duration is replaced).
    p_spin_max
        The required P(spin) (upper 95 % bound), in (0, 1/2].
    sigmas
        Planar :class:`Sigmas` (rad, rad/s, relative).
    seed
        Seed of the draws.
    samples
        Samples per tested rate (default ceil(``SAMPLES_PER_TARGET`` z^2 /
        ``p_spin_max``)).
    threads
        Worker threads (default: all cores).
    progress
        Optional ``progress(done, total)`` over the scan rows.

    Returns
    -------
    FastestPSpin
        The largest feasible c~, its c (1/s) and reel-in time (s), and the dispersion there.

    Raises
    ------
    ValueError
        No rate keeps P(spin) within the target, or out-of-plane sigmas.

    Examples
    --------
    >>> import math
    >>> from tetherdyn.mission.design import Mission
    >>> m = Mission(altitude=300e3, mass_a=1e5, mass_b=518.0, length_initial=20.7e3,
    ...             length_final=2.07e3, duration=3 * 3600.0)
    >>> f = fastest_p_spin(m, 0.05, Sigmas(theta=math.radians(3.0)), samples=300)
    >>> 0.0 < f.c_tilde < 0.75, f.p_spin_ci[1] <= 0.05
    (True, True)
    """
    from .design import EDGE_TOL, check_mission, energy_limit, nondimensional, scan_grid

    target = check_p_spin_target(p_spin_max)
    sig = sigmas.validated()
    engine_for(sig)
    if sig.out_of_plane:
        raise ValueError("fastest by P(spin) is planar only here")
    n = check_samples(math.ceil(SAMPLES_PER_TARGET * Z95**2 / target)
                      if samples is None else samples)
    base = check_mission(replace(m, duration=None, rate=1.0, theta0=None))
    orbit_rate = nondimensional(base)[0]
    z = draws(n, seed)
    e_lim = energy_limit(base.amplitude_limit)
    tested = 0

    def p_upper(ct: float) -> tuple[float, int]:
        nonlocal tested
        tested += 1
        mm = replace(base, rate=ct * orbit_rate)
        s = samples_of(mm, sig, z, n)
        out = planar_engine(s, mm.law, mm.stop_ramp * orbit_rate, e_lim, 0.0, False,
                            threads=threads, tension=False)
        k = int(out.spin.sum())
        return wilson(k, n)[1], k

    grid = scan_grid(base.length_initial / base.length_final)
    hi = None
    found = None
    for i, ct in enumerate(grid[::-1]):
        if progress is not None:
            progress(i + 1, grid.size)
        if p_upper(float(ct))[0] <= target:
            found = float(ct)
            break
        hi = float(ct)
    if found is None:
        raise ValueError(f"no reel rate from c~ = {grid[0]:g} to 3/4 keeps P(spin) <= "
                         f"{target:g} (95 % upper bound, {n} samples) with these sigmas")
    lo = found
    if hi is not None:
        while hi - lo > EDGE_TOL:
            mid = 0.5 * (lo + hi)
            if p_upper(mid)[0] <= target:
                lo = mid
            else:
                hi = mid
    c = lo * orbit_rate
    final = dispersion(replace(base, rate=c), n, sig, seed, threads=threads)
    return FastestPSpin(c_tilde=lo, c=c, t_reel=math.log(base.length_initial /
                                                         base.length_final) / c,
                        p_spin_max=target, samples=n, p_spin=final.p_spin,
                        p_spin_ci=final.p_spin_ci,
                        next_c_tilde=hi if hi is not None else float(grid[-1]), rows=tested,
                        dispersion=final.summary())
