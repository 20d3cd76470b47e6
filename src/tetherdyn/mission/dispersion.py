"""Monte Carlo dispersions of a retrieval design: the probability of failing a check.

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
  :mod:`tetherdyn.numerics.spatial`), which adds P(undetermined) (E3 >= 3/2 without a passage of
  pi/2 within the 3-D hold) and the out-of-plane amplitude; its minimum tension is taken
  over the reel-in and the mission's hold as simulated (the 3-D hold has no closed form).

The engines: :mod:`.dispersion_planar` (the batch map engine's splitting, with DOP853
rechecks; its compiled kernels in :mod:`tetherdyn.numerics.planar`) and
:mod:`.dispersion_spatial` (the 3-D unit-vector DOP853); the error model, draws and samples:
:mod:`.dispersion_sampling`; what the engines return and its statistics:
:mod:`.dispersion_result`. This module runs them for a mission (:func:`dispersion`;
a ``stop_ramp`` of ``"auto"`` is resolved first, :func:`resolved`) and finds the fastest
reel rate for a required P(fail) (:func:`fastest_p_fail`: a sample fails when it spins,
ends beyond the amplitude limit, goes slack anywhere, the stop included, or exceeds the
mission's largest tension, reel speed or acceleration; with ``"auto"`` each rate's stop
ramp is sized for the dispersion, :func:`sized_stop_ramp`) or, deprecated, P(spin)
(:func:`fastest_p_spin`); their results are :mod:`.dispersion_result`
(:class:`~.dispersion_result.Dispersion`, the JSON ``dispersion`` object,
:class:`~.dispersion_result.FastestPFail` and :class:`~.dispersion_result.FastestPSpin`).

Probabilities carry Wilson score intervals (95 %). The same seed gives the same numbers.
"""

from __future__ import annotations

import math
import time
from collections.abc import Callable
from dataclasses import dataclass, replace
from typing import Any

import numpy as np

from tetherdyn.core import checks as _checks
from tetherdyn.core import scaling
from tetherdyn.core.laws import ends_at_rest
from tetherdyn.maps.spec import DEFAULT_STEP

from .dispersion_planar import planar_engine
from .dispersion_result import (
    Z95,
    Dispersion,
    FastestPFail,
    FastestPSpin,
    Outcomes,
    percentiles,
    wilson,
)
from .dispersion_sampling import (
    SIGMA_NAMES,
    Sigmas,
    check_samples,
    draws,
    nominal_start,
    samples_of,
)
from .dispersion_spatial import spatial_engine
from .start_stop import reel_extremes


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


def _flown_ramp(m: Any) -> float:
    """The stop ramp (s) a mission with ``stop_ramp == "auto"`` flies: the design's
    (:attr:`tetherdyn.mission.design.Design.stop_ramp` of
    :func:`tetherdyn.mission.design.design` at its default angle error: the shortest
    smooth stop that keeps the tension above the limit through the stop for the starts
    of its error window, times :data:`tetherdyn.mission.spec.AUTO_RAMP_MARGIN`).

    (It stood in for the design's ramp until the design resolved ``"auto"`` itself: the
    nominal start's :func:`tetherdyn.mission.start_stop.shortest_stop_ramp` times the
    margin. The CLI passes the design's flown mission, already resolved.)

    Parameters
    ----------
    m
        A validated :class:`~tetherdyn.mission.spec.Mission` (SI).

    Returns
    -------
    float
        The ramp, s.

    Examples
    --------
    >>> from tetherdyn.mission.spec import check_mission, Mission
    >>> m = check_mission(Mission(altitude=300e3, mass_a=1e5, mass_b=518.0,
    ...                           length_initial=20.7e3, length_final=2.07e3,
    ...                           duration=3 * 3600.0))
    >>> 85 < _flown_ramp(m) < 400  # 1.1 times the shortest safe one over the window
    True
    """
    from .design import design

    return float(design(m).stop_ramp)


def resolved(m: Any) -> Any:
    """The mission with its stop ramp resolved (``"auto"``: :func:`_flown_ramp`), checked.

    Parameters
    ----------
    m
        A :class:`~tetherdyn.mission.spec.Mission`.

    Returns
    -------
    Mission
        Checked, ``stop_ramp`` in seconds.

    Examples
    --------
    >>> from tetherdyn.mission.spec import Mission
    >>> m = Mission(altitude=300e3, mass_a=1e5, mass_b=518.0, length_initial=20.7e3,
    ...             length_final=2.07e3, duration=3 * 3600.0, stop_ramp=60.0)
    >>> resolved(m).stop_ramp
    60.0
    """
    from .spec import AUTO, check_mission

    m = check_mission(m)
    if m.stop_ramp == AUTO:
        m = check_mission(replace(m, stop_ramp=_flown_ramp(m)))
    return m


def dispersion(mission: Any, samples: int, sigmas: Sigmas, seed: int | None = 0, *,
               z: np.ndarray | None = None, threads: int | None = None,
               step: float = DEFAULT_STEP, method: str = "lockstep") -> Dispersion:
    """Monte Carlo dispersion of a retrieval around its nominal start.

    Parameters
    ----------
    mission
        A :class:`tetherdyn.mission.spec.Mission` (its ``duration`` or ``rate`` fixes c~;
        a ``stop_ramp`` of ``"auto"`` is resolved first, :func:`resolved`).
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
        Probabilities with Wilson 95 % intervals (P(spin), P(amplitude > limit),
        P(slack): the tension at or below the limit anywhere, the stop included, so an
        abrupt stop's push makes every sample slack; P(success): every check passed,
        the mission's largest tension, reel speed and acceleration included where given,
        and P(fail) = 1 - P(success)), percentiles of the final amplitude (rad and deg;
        inf where spinning), of the least and largest tension (N) and of the largest reel
        speed (m/s) and acceleration (m/s^2), the stop ramp flown (s; ``"auto"``
        resolved by :func:`resolved`), counters. In 3-D the least tension is over the
        reel-in and the mission's hold (one orbit by default); the largest is not computed.

    Raises
    ------
    ValueError, TypeError
        A bad mission, sigmas, count, seed or draws.

    Examples
    --------
    A 3-D dispersion: 1 deg out of plane, amplified by the 10:1 reel-in, with a 5 min
    stop:

    >>> import math
    >>> from dataclasses import dataclass, replace
    >>> from tetherdyn.mission.spec import Mission
    >>> m = Mission(altitude=300e3, mass_a=1e5, mass_b=518.0, length_initial=20.7e3,
    ...             length_final=2.07e3, duration=3 * 3600.0, stop_ramp=300.0)
    >>> d = dispersion(m, 100, Sigmas(theta=math.radians(2.0), phi=math.radians(1.0)))
    >>> d.engine, d.p_slack, round(math.degrees(d.percentiles["out_of_plane_amplitude"]["50"]))
    ('spatial', 0.0, 8)

    An abrupt stop needs a push from every sample's tether: all are slack.

    >>> a = dispersion(replace(m, stop_ramp=0.0), 100, Sigmas(theta=math.radians(2.0)))
    >>> a.p_slack, a.p_success, a.stop_push
    (1.0, 0.0, True)
    """
    from .spec import energy_limit, nondimensional

    t_start = time.perf_counter()
    m = resolved(mission)
    if not isinstance(sigmas, Sigmas):
        raise TypeError(f"sigmas must be a Sigmas, got {sigmas!r}")
    sig = sigmas.validated()
    n = check_samples(samples)
    name = engine_for(sig)
    if name == "spatial" and m.tension_max is not None:
        raise ValueError("the 3-D dispersion does not compute the largest tension: give no "
                         "tension_max with out-of-plane sigmas")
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
    extra: dict[str, Any] = {"t_max_limit": (math.inf if m.tension_max is None
                                             else m.tension_max / scale)}
    if name != "planar":
        extra = {"hold_tau": 2.0 * math.pi if m.hold is None else m.hold * orbit_rate}
    out = ENGINES[name](s, m.law, ramp, energy_limit(m.amplitude_limit),
                        m.tension_limit / scale, hold, step=step, threads=threads,
                        method=method, **extra)
    return _summarise(m, _Draw(n, seed, sig, name, float(theta0)), s, out, ramp, scale,
                      time.perf_counter() - t_start)


@dataclass(frozen=True)
class _Draw:
    """What a dispersion drew: its sample count, seed, sigmas, engine and nominal start
    (rad), as its :class:`Dispersion` echoes them."""

    samples: int
    seed: int | None
    sigmas: Sigmas
    engine: str
    theta0: float


def _summarise(m: Any, draw: _Draw, s: Any, out: Outcomes, ramp: float, scale: float,
               seconds: float) -> Dispersion:
    """The :class:`Dispersion` of an engine's outcomes: every check per sample."""
    from .spec import energy_limit, nondimensional

    n, seed, sig, name, theta0 = (draw.samples, draw.seed, draw.sigmas, draw.engine,
                                  draw.theta0)

    orbit_rate = nondimensional(m)[0]
    k_spin = int(out.spin.sum())
    exceed = ~np.isfinite(out.amplitude) | (out.energy > energy_limit(m.amplitude_limit))
    t_n = out.tension_min * scale
    has_tension = not np.all(np.isnan(t_n))
    # an abrupt stop needs a push of -L~'(stop-) (-c~/R, exponential) from every sample's
    # tether, which it cannot give: each sample is slack at the stop (issue 22.4); a table
    # that ends at rest stops without one
    stop_push = ramp == 0.0 and not ends_at_rest(m.law)
    slack = (t_n <= m.tension_limit) | stop_push
    speed, accel = reel_extremes(m.law, s.c_tilde, s.ratio, ramp)
    speed = speed * orbit_rate * m.length_initial  # m/s
    accel = accel * orbit_rate**2 * m.length_initial  # m/s^2
    t_max = None if out.tension_max is None else out.tension_max * scale
    over_t = (None if m.tension_max is None or t_max is None else t_max > m.tension_max)
    over_v = None if m.reel_speed_max is None else speed > m.reel_speed_max
    over_a = None if m.reel_accel_max is None else accel > m.reel_accel_max
    fail = exceed | slack
    if out.undetermined is not None:
        fail = fail | out.undetermined
    for extra in (over_t, over_v, over_a):
        if extra is not None:
            fail = fail | extra
    k_fail = int(fail.sum())
    k_und = 0 if out.undetermined is None else int(out.undetermined.sum())

    def prob(mask: np.ndarray | None) -> tuple[float | None, tuple[float, float] | None]:
        if mask is None:
            return None, None
        return float(mask.mean()), wilson(int(mask.sum()), n)

    amp_pct = percentiles(out.amplitude)
    pct: dict[str, dict[str, float | None] | None] = {
        "amplitude": amp_pct,
        "amplitude_deg": {k: (None if v is None else math.degrees(v))
                          for k, v in amp_pct.items()},
        "out_of_plane_amplitude": (None if out.out_of_plane_amplitude is None
                                   else percentiles(out.out_of_plane_amplitude)),
        "tension_min": percentiles(t_n) if has_tension else None,
        "tension_max": (percentiles(t_max) if t_max is not None and has_tension
                        else None),
        "reel_speed_max": percentiles(speed),
        "reel_accel_max": percentiles(accel),
    }
    p_t, p_t_ci = prob(over_t)
    p_v, p_v_ci = prob(over_v)
    p_a, p_a_ci = prob(over_a)
    p_success = 1.0 - k_fail / n if has_tension else None
    lo, hi = wilson(n - k_fail, n)
    return Dispersion(
        samples=n, seed=None if seed is None else int(seed), sigmas=sig.as_dict(),
        theta0=theta0, omega0=float(m.omega0), engine=name, p_spin=k_spin / n,
        p_spin_ci=wilson(k_spin, n), p_exceed=float(exceed.mean()),
        p_exceed_ci=wilson(int(exceed.sum()), n),
        p_slack=float(slack.mean()) if has_tension else None,
        p_slack_ci=wilson(int(slack.sum()), n) if has_tension else None,
        p_undetermined=k_und / n, p_undetermined_ci=wilson(k_und, n),
        percentiles=pct,  # type: ignore[arg-type]
        rechecked=out.rechecked,
        tension_rechecked=out.tension_rechecked, failed=out.failed, evaluations=out.evals,
        seconds=seconds, tension_scale=scale, data=s, outcomes=out,
        p_success=p_success, p_success_ci=(lo, hi) if has_tension else None,
        p_fail=None if p_success is None else k_fail / n,
        p_fail_ci=wilson(k_fail, n) if has_tension else None,
        p_tension_max=p_t, p_tension_max_ci=p_t_ci, p_reel_speed=p_v, p_reel_speed_ci=p_v_ci,
        p_reel_accel=p_a, p_reel_accel_ci=p_a_ci, stop_ramp=ramp / orbit_rate,
        stop_push=bool(stop_push), success=None if not has_tension else ~fail)


# --------------------------------------------------------------------------- fastest

#: Samples per scan row of :func:`fastest_p_fail` (and :func:`fastest_p_spin`), in units of
#: z^2 / target: with no failure among N = 4 z^2 / target samples the Wilson upper end is
#: target / 4, so a rate passes while up to about half the target's share of samples fail
#: (N = 15,366 for 1e-3).
SAMPLES_PER_TARGET = 4.0
#: Largest target probability accepted (beyond it "required P" is no design goal).
MAX_P_SPIN_TARGET = 0.5
#: Relative tolerance of the shortest stop ramp sized for a dispersion
#: (:func:`sized_stop_ramp`): well inside ``AUTO_RAMP_MARGIN``'s 10 %.
SIZED_RAMP_REL_TOL = 0.01
#: First ramp tried by :func:`sized_stop_ramp`, as a fraction of the longest one.
SIZED_RAMP_START = 0.01


def check_p_spin_target(p_spin_max: Any, name: str = "p_spin_max") -> float:
    """Check a required probability (P(spin) or P(fail)).

    Parameters
    ----------
    p_spin_max
        The target probability.
    name
        Its name in the error message.

    Returns
    -------
    float
        It, in (0, ``MAX_P_SPIN_TARGET``].

    Examples
    --------
    >>> check_p_spin_target(1e-3)
    0.001
    """
    target = _checks.finite(name, p_spin_max)
    if not 0.0 < target <= MAX_P_SPIN_TARGET:
        raise ValueError(f"{name} must be in (0, {MAX_P_SPIN_TARGET:g}], got {target:g}")
    return target


def check_p_fail_target(p_fail_max: Any) -> float:
    """Check a required P(fail): :func:`check_p_spin_target` under its own name.

    >>> check_p_fail_target(0.01)
    0.01
    """
    return check_p_spin_target(p_fail_max, "p_fail_max")


def sized_stop_ramp(m: Any, sig: Sigmas, z: np.ndarray, *, threads: int | None = None
                    ) -> float | None:
    """The shortest stop ramp (s) that keeps the dispersed samples' tension above the
    limit through the stop, times ``AUTO_RAMP_MARGIN`` (``stop_ramp == "auto"`` under a
    dispersion, issue 23.3).

    A sample needs the ramp when it would otherwise pass (no spin, amplitude within the
    limit, the tension above the limit before the ramp): the ramp is the shortest with
    which none of those has its tension at or below the limit on the ramp (a geometric
    scan up from ``SIZED_RAMP_START`` of the longest ramp, 2 min tau_r, then bisection
    in log D to ``SIZED_RAMP_REL_TOL``), times the margin, at most the longest.

    Parameters
    ----------
    m
        A validated planar :class:`~tetherdyn.mission.spec.Mission` (its ``stop_ramp``
        is ignored).
    sig, z
        The sigmas and standard-normal draws (shape (6, N)).
    threads
        Worker threads.

    Returns
    -------
    float or None
        The ramp, s; None if even the longest ramp leaves such a sample slack.

    Examples
    --------
    >>> import math
    >>> from tetherdyn.mission.spec import check_mission, Mission
    >>> m = check_mission(Mission(altitude=300e3, mass_a=1e5, mass_b=518.0,
    ...                           length_initial=20.7e3, length_final=2.07e3,
    ...                           duration=3 * 3600.0, stop_ramp=0.0))
    >>> z = draws(300, 1)
    >>> r = sized_stop_ramp(m, Sigmas(theta=math.radians(1.0), c=0.02), z)
    >>> r > _flown_ramp(m)  # the dispersion's samples need more than the nominal start
    True
    """
    from .spec import AUTO_RAMP_MARGIN, energy_limit, nondimensional

    n = z.shape[1]
    orbit_rate = nondimensional(m)[0]
    s = samples_of(replace(m, stop_ramp=0.0), sig, z, n)
    longest = 2.0 * float(np.min(np.log(s.ratio) / s.c_tilde)) * (1.0 - 1e-9)
    scale = scaling.tension_scale(scaling.reduced_mass(m.mass_a, m.mass_b), orbit_rate,
                                  m.length_initial)
    limit = m.tension_limit / scale
    e_lim = energy_limit(m.amplitude_limit)

    def ok(d: float) -> bool:
        o = planar_engine(s, m.law, d, e_lim, limit, False, threads=threads)
        assert o.tension_stop_min is not None and o.tension_main_min is not None
        keen = ~o.spin & (o.energy <= e_lim) & (o.tension_main_min > limit)
        return not bool(np.any(keen & (o.tension_stop_min <= limit)))

    hi = SIZED_RAMP_START * longest
    lo = 0.0
    while not ok(hi):
        if hi >= longest:
            return None
        lo, hi = hi, min(2.0 * hi, longest)
    if lo == 0.0:
        lo = hi / 2.0
        while lo > 1e-6 * longest and ok(lo):
            hi, lo = lo, lo / 2.0
    while hi - lo > SIZED_RAMP_REL_TOL * lo:
        mid = math.sqrt(lo * hi)
        if ok(mid):
            hi = mid
        else:
            lo = mid
    return min(AUTO_RAMP_MARGIN * hi, longest) / orbit_rate


def fastest_p_fail(m: Any, p_fail_max: float, sigmas: Sigmas, seed: int | None = 0, *,
                   samples: int | None = None, threads: int | None = None,
                   progress: Callable[[int, int], None] | None = None) -> FastestPFail:
    """Largest c~ (shortest t_r) whose P(fail) upper bound is <= ``p_fail_max``.

    A sample fails when it misses any check of :class:`Dispersion` (``p_fail``): it spins,
    ends beyond the amplitude limit, goes slack anywhere (the stop included: an abrupt
    stop fails every sample), or exceeds the mission's largest tension, reel speed or
    reel acceleration. The rows of :func:`tetherdyn.mission.search.scan_grid` are tested
    from the fastest (3/4) down with the same standard-normal draws at every rate
    (common random numbers) around the recommended start at that rate (the lower
    equilibrium; the mission's ``theta0`` is ignored, as in ``fastest``); the first row
    that passes is the top of the highest feasible band, and its edge with the row above
    is bisected to ``EDGE_TOL``. With ``stop_ramp == "auto"`` every tested rate flies the
    ramp sized for the dispersion (:func:`sized_stop_ramp`), reported as ``stop_ramp``;
    a row whose spin and amplitude failures alone put the lower end of the Wilson
    interval above the target fails before its ramp is sized (those hardly depend on
    the ramp). A feasible sliver narrower than a row spacing can be missed.

    Parameters
    ----------
    m
        A :class:`~tetherdyn.mission.spec.Mission` (its rate or duration is replaced).
    p_fail_max
        The required P(fail) (upper 95 % bound), in (0, 1/2].
    sigmas
        Planar :class:`Sigmas` (rad, rad/s, relative).
    seed
        Seed of the draws.
    samples
        Samples per tested rate (default ceil(``SAMPLES_PER_TARGET`` z^2 /
        ``p_fail_max``)).
    threads
        Worker threads (default: all cores).
    progress
        Optional ``progress(done, total)`` over the scan rows.

    Returns
    -------
    FastestPFail
        The largest feasible c~, its c (1/s), reel-in time (s) and stop ramp (s), and the
        dispersion there.

    Raises
    ------
    ValueError
        No rate keeps P(fail) within the target, or out-of-plane sigmas.

    Examples
    --------
    >>> import math
    >>> from tetherdyn.mission.spec import Mission
    >>> m = Mission(altitude=300e3, mass_a=1e5, mass_b=518.0, length_initial=20.7e3,
    ...             length_final=2.07e3, duration=3 * 3600.0)
    >>> f = fastest_p_fail(m, 0.05, Sigmas(theta=math.radians(1.0), c=0.02), samples=300)
    >>> 0.0 < f.c_tilde < 0.75, f.p_fail_ci[1] <= 0.05, f.stop_ramp > 0.0
    (True, True, True)
    """
    return _fastest(m, check_p_fail_target(p_fail_max), sigmas, seed, "fail",
                    samples=samples, threads=threads, progress=progress)


def fastest_p_spin(m: Any, p_spin_max: float, sigmas: Sigmas, seed: int | None = 0, *,
                   samples: int | None = None, threads: int | None = None,
                   progress: Callable[[int, int], None] | None = None) -> FastestPSpin:
    """Largest c~ (shortest t_r) whose P(spin) upper bound is <= ``p_spin_max``.

    Kept for one release beside :func:`fastest_p_fail` (``--p-spin-max``, deprecated for
    ``--p-fail-max``): the same search with P(spin) alone as the criterion, verdicts only
    (no tension) at each tested rate; the full dispersion at the answer. With
    ``stop_ramp == "auto"`` each tested rate flies the ramp sized for the dispersion
    (:func:`sized_stop_ramp`), as in :func:`fastest_p_fail`.

    Parameters
    ----------
    m
        A :class:`~tetherdyn.mission.spec.Mission` (its rate or duration is replaced).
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
    >>> from tetherdyn.mission.spec import Mission
    >>> m = Mission(altitude=300e3, mass_a=1e5, mass_b=518.0, length_initial=20.7e3,
    ...             length_final=2.07e3, duration=3 * 3600.0, stop_ramp=120.0)
    >>> f = fastest_p_spin(m, 0.05, Sigmas(theta=math.radians(3.0)), samples=300)
    >>> 0.0 < f.c_tilde < 0.75, f.p_spin_ci[1] <= 0.05
    (True, True)
    """
    return _fastest(m, check_p_spin_target(p_spin_max), sigmas, seed, "spin",
                    samples=samples, threads=threads, progress=progress)


def _fastest(m: Any, target: float, sigmas: Sigmas, seed: int | None, criterion: str, *,
             samples: int | None, threads: int | None,
             progress: Callable[[int, int], None] | None) -> Any:
    """The search of :func:`fastest_p_fail` (``criterion`` "fail") and
    :func:`fastest_p_spin` ("spin"): a scan from the fastest rate down to the first that
    passes, then a bisection of the edge to :data:`~tetherdyn.mission.bands.EDGE_TOL`."""
    from .search import scan_grid
    from .spec import check_mission

    sig = sigmas.validated()
    engine_for(sig)
    if sig.out_of_plane:
        raise ValueError(f"fastest by P({criterion}) is planar only here")
    n = check_samples(math.ceil(SAMPLES_PER_TARGET * Z95**2 / target)
                      if samples is None else samples)
    base = check_mission(replace(m, duration=None, rate=1.0, theta0=None))
    at = _RateTest(base, sig, seed, n, criterion, target, threads)
    grid = scan_grid(base.length_initial / base.length_final)
    lo, found_m, hi_ct = _scan_then_bisect(at, grid, progress)
    if found_m is None:
        raise ValueError(f"no reel rate from c~ = {grid[0]:g} to 3/4 keeps P({criterion}) "
                         f"<= {target:g} (95 % upper bound, {n} samples) with these sigmas")
    c = lo * at.orbit_rate
    final = dispersion(found_m, n, sig, seed, threads=threads)
    common = dict(c_tilde=lo, c=c, t_reel=math.log(base.length_initial
                                                   / base.length_final) / c,
                  samples=n, p_spin=final.p_spin, p_spin_ci=final.p_spin_ci,
                  next_c_tilde=hi_ct if hi_ct is not None else float(grid[-1]),
                  rows=at.tested, dispersion=final.summary())
    if criterion == "spin":
        return FastestPSpin(p_spin_max=target, **common)  # type: ignore[arg-type]
    return FastestPFail(p_spin_max=target, p_fail_max=target,  # type: ignore[arg-type]
                        p_fail=final.p_fail, p_fail_ci=final.p_fail_ci,
                        stop_ramp=float(found_m.stop_ramp), **common)


def _scan_then_bisect(at: _RateTest, grid: np.ndarray,
                      progress: Callable[[int, int], None] | None
                      ) -> tuple[float, Any, float | None]:
    """The fastest passing c~ of ``grid`` (scanned from its fast end), its edge with the
    next faster one bisected: ``(c~, its mission, the failing c~ above it or None)``;
    ``(nan, None, ...)`` if no rate passes."""
    from .bands import EDGE_TOL

    hi_ct = None
    found, found_m = None, None
    for i, ct in enumerate(grid[::-1]):
        if progress is not None:
            progress(i + 1, grid.size)
        ok, _, mm = at(float(ct))
        if ok:
            found, found_m = float(ct), mm
            break
        hi_ct = float(ct)
    if found is None or found_m is None:
        return math.nan, None, hi_ct
    lo = found
    if hi_ct is not None:
        while hi_ct - lo > EDGE_TOL:
            mid = 0.5 * (lo + hi_ct)
            ok, _, mm = at(mid)
            if ok:
                lo, found_m = mid, mm
            else:
                hi_ct = mid
    return lo, found_m, hi_ct


class _RateTest:
    """The test of one reel rate of :func:`_fastest`: ``at(ct)`` is (passes, the P's upper
    bound, the rate's mission with its ramp) at c~ = ct, with the same draws at every rate;
    :attr:`tested` counts the rates tested."""

    def __init__(self, base: Any, sig: Sigmas, seed: int | None, n: int, criterion: str,
                 target: float, threads: int | None) -> None:
        from .spec import AUTO, energy_limit, nondimensional

        self.base, self.sig, self.seed, self.n = base, sig, seed, n
        self.criterion, self.target, self.threads = criterion, target, threads
        self.auto = base.stop_ramp == AUTO
        self.orbit_rate = nondimensional(base)[0]
        self.z = draws(n, seed)
        self.e_lim = energy_limit(base.amplitude_limit)
        self.scale = scaling.tension_scale(scaling.reduced_mass(base.mass_a, base.mass_b),
                                           self.orbit_rate, base.length_initial)
        self.hold = base.hold is None or base.hold > 0.0
        self.tested = 0

    def __call__(self, ct: float) -> tuple[bool, float, Any]:
        self.tested += 1
        base = self.base
        mm = replace(base, rate=ct * self.orbit_rate,
                     stop_ramp=0.0 if self.auto else base.stop_ramp)
        ramped = self._sized(mm) if self.auto else self._given_ramp_fits(mm)
        if ramped is None:
            return False, 1.0, mm
        return self._bound(ramped, ct)

    def _sized(self, mm: Any) -> Any:
        """The rate's mission with its ramp sized for the draws (``--stop-ramp auto``), or
        None when the rate fails before (spin and amplitude hardly depend on the ramp: a
        row they fail alone, their count's lower Wilson end above the target, fails) or
        no ramp keeps the samples taut."""
        n, e_lim = self.n, self.e_lim
        s0 = samples_of(mm, self.sig, self.z, n)
        o0 = planar_engine(s0, mm.law, 0.0, e_lim, 0.0, False, threads=self.threads,
                           tension=False)
        bad = o0.spin if self.criterion == "spin" else o0.spin | (o0.energy > e_lim)
        if wilson(int(bad.sum()), n)[0] > self.target:
            return None
        ramp_s = sized_stop_ramp(mm, self.sig, self.z, threads=self.threads)
        return None if ramp_s is None else replace(mm, stop_ramp=ramp_s)

    def _given_ramp_fits(self, mm: Any) -> Any:
        """The rate's mission, or None if the given ramp is longer than this fast a reel-in
        (twice the shortest sample's)."""
        s0 = samples_of(replace(mm, stop_ramp=0.0), self.sig, self.z, self.n)
        if mm.stop_ramp * self.orbit_rate > 2.0 * float(np.min(np.log(s0.ratio)
                                                               / s0.c_tilde)):
            return None
        return mm

    def _bound(self, mm: Any, ct: float) -> tuple[bool, float, Any]:
        """Whether the rate's P upper bound is within the target, the bound, the mission."""
        n, e_lim, scale = self.n, self.e_lim, self.scale
        s = samples_of(mm, self.sig, self.z, n)
        ramp = mm.stop_ramp * self.orbit_rate
        if self.criterion == "spin":
            out = planar_engine(s, mm.law, ramp, e_lim, 0.0, False, threads=self.threads,
                                tension=False)
            hi = wilson(int(out.spin.sum()), n)[1]
            return hi <= self.target, hi, mm
        t_max = math.inf if mm.tension_max is None else mm.tension_max / scale
        out = planar_engine(s, mm.law, ramp, e_lim, mm.tension_limit / scale, self.hold,
                            threads=self.threads, t_max_limit=t_max)
        d = _summarise(mm, _Draw(n, self.seed, self.sig, "planar", nominal_start(mm, ct)), s,
                       out, ramp, scale, 0.0)
        assert d.p_fail_ci is not None
        hi = d.p_fail_ci[1]
        return hi <= self.target, hi, mm
