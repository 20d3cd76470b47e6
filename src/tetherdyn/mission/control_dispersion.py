"""Monte Carlo dispersions of a closed-loop plan: start, reel rate, final length and gains.

The plan is :func:`tetherdyn.mission.control_design.design_controlled`'s (its stop ramp
included, as designed). Each sample draws independent Gaussian errors (the open-loop
dispersion's :class:`~tetherdyn.mission.dispersion_sampling.Sigmas`: the start angle and
rate; the commanded reel rate c and the final length L_f, relative) and, new here, a
relative error ``sigma_gain`` on every gain of the law (the same draw scales none but its
own gain). :func:`tetherdyn.maps.control.control_samples` flies them all, compiled.

A sample *fails* if it ends spinning, beyond the amplitude limit, with its least tension
at or below zero or the tension limit, its reel not stopped, or past ``tension_max``,
``reel_speed_max`` or ``reel_accel_max`` where the mission sets them. Probabilities come
with 95 % Wilson intervals, as the open-loop dispersion's.
"""

from __future__ import annotations

import math
from typing import Any

import numpy as np

from tetherdyn.core import checks as _checks
from tetherdyn.core import control as _control
from tetherdyn.core import scaling
from tetherdyn.maps.control import control_samples

from .control_design import design_controlled, end_amplitude
from .dispersion_result import wilson
from .dispersion_sampling import Sigmas
from .spec import Mission, check_mission, nondimensional

__all__ = ["PERCENTILES", "dispersion_controlled"]

#: Percentiles reported (amplitude, least tension).
PERCENTILES = (1.0, 5.0, 50.0, 95.0)
#: The largest relative gain sigma accepted (a gain's sign must stay certain).
MAX_GAIN_SIGMA = 0.3


def dispersion_controlled(m: Mission, control: str, gains: dict[str, Any] | None,
                          samples: int, sigmas: Sigmas, *, sigma_gain: float = 0.0,
                          seed: int = 0, angle_error: float = 0.0) -> dict[str, Any]:
    """P(fail) and percentiles of a controlled plan under dispersed errors.

    Parameters
    ----------
    m : Mission
    control : str
        A controller of :data:`tetherdyn.core.control.CONTROLLERS`.
    gains : dict
        Its nominal gains.
    samples : int
        Monte Carlo samples (>= 1).
    sigmas : Sigmas
        The errors' standard deviations (planar only: no ``phi``, ``phi_rate``).
    sigma_gain : float
        Relative standard deviation of every gain (0.1 for 10 %), at most
        :data:`MAX_GAIN_SIGMA`.
    seed : int
        The generator's seed (same seed, same numbers).
    angle_error : float
        The start error the plan (its stop ramp) is designed for, rad.

    Returns
    -------
    dict
        ``samples``, ``p_success``/``p_fail`` with ``*_interval``, ``p_spin``,
        ``p_slack``, ``p_amplitude``, the percentiles of ``amplitude`` (rad) and
        ``tension_min`` (N), and the ``plan`` flown (its summary).

    Examples
    --------
    >>> from tetherdyn.mission.config import mission_from
    >>> from tetherdyn.mission.control_dispersion import dispersion_controlled
    >>> from tetherdyn.mission.dispersion_sampling import Sigmas
    >>> from tetherdyn.mission.config import preset
    >>> tss = mission_from({**preset("tss-1r"), "amplitude_limit": "10 deg"})
    >>> r = dispersion_controlled(tss, "rate-damping", {"k": 0.6}, 200,
    ...                           Sigmas(theta=0.0175, c=0.02), sigma_gain=0.1)
    >>> r["samples"], r["p_fail"] < 0.05
    (200, True)
    """
    m = check_mission(m)
    sig = sigmas.validated()
    if sig.phi > 0.0 or sig.phi_rate > 0.0:
        raise ValueError("a closed-loop dispersion is planar: it takes no --sigma-phi or "
                         "--sigma-phi-rate")
    n = int(_checks.positive("samples", samples))
    sigma_gain = _checks.nonnegative("sigma_gain", sigma_gain)
    if sigma_gain > MAX_GAIN_SIGMA:
        raise ValueError(f"the gain sigma must be at most {MAX_GAIN_SIGMA:g} (relative), "
                         f"got {sigma_gain:g}")
    plan = design_controlled(m, control, gains, angle_error=angle_error)
    omega, _, c, ratio = nondimensional(m)
    rng = np.random.default_rng(seed)
    draw = rng.standard_normal((n, 4))
    th0 = plan.theta0 + sig.theta * draw[:, 0]
    om0 = (m.omega0 + sig.rate * draw[:, 1]) / omega
    cs = c * (1.0 + sig.c * draw[:, 2])
    ratios = ratio / (1.0 + sig.length_final * draw[:, 3])
    names = list(plan.gains)
    g_draw = rng.standard_normal((n, len(names)))
    ctl = _control.get_controller(control)
    # T~min stays where it is (a floor, not a feedback gain); t_max likewise
    fixed_names = {"t_min", "t_max"}
    sample_gains = [{k: v * (1.0 + (0.0 if k in fixed_names else sigma_gain * g_draw[j, i]))
                     for i, (k, v) in enumerate(plan.gains.items())} for j in range(n)]
    hold = 2.0 * math.pi if m.hold is None else m.hold * omega
    r = control_samples(th0, om0, cs, ratios, control, sample_gains, law=m.law,
                        stop_ramp=plan.stop_ramp * omega, hold=hold)
    unit = scaling.tension_scale(scaling.reduced_mass(m.mass_a, m.mass_b), omega,
                                 m.length_initial)
    e = r["energy_end"]
    amp = end_amplitude(e)
    tmin = r["tension_min"] * unit
    spin = r["state"] != 0
    slack = (tmin <= 0.0) | (ctl.kind == _control.RATE and plan.stop_ramp == 0.0)
    over = amp > m.amplitude_limit
    fail = spin | slack | over | (tmin < m.tension_limit) | (r["finished"] == 0)
    speed = np.maximum(np.abs(r["speed_min"]), np.abs(r["speed_max"])) * m.length_initial \
        * omega
    accel = np.maximum(np.abs(r["accel_min"]), np.abs(r["accel_max"])) * m.length_initial \
        * omega ** 2
    if m.tension_max is not None:
        fail |= r["tension_max"] * unit > m.tension_max
    if m.reel_speed_max is not None:
        fail |= speed > m.reel_speed_max
    if m.reel_accel_max is not None:
        fail |= accel > m.reel_accel_max
    k_fail = int(fail.sum())

    def p(mask: np.ndarray) -> float:
        return float(np.mean(mask))

    return {
        "samples": n, "seed": seed, "control": control, "sigma_gain": sigma_gain,
        "sigmas": sig.as_dict(), "p_success": 1.0 - k_fail / n,
        "p_success_interval": list(wilson(n - k_fail, n)), "p_fail": k_fail / n,
        "p_fail_interval": list(wilson(k_fail, n)), "p_spin": p(spin), "p_slack": p(slack),
        "p_amplitude": p(over),
        "amplitude_percentiles": dict(zip((f"{q:g}" for q in PERCENTILES),
                                          np.percentile(amp, PERCENTILES).tolist(),
                                          strict=True)),
        "tension_min_percentiles": dict(zip((f"{q:g}" for q in PERCENTILES),
                                            np.percentile(tmin, PERCENTILES).tolist(),
                                            strict=True)),
        "plan": plan.summary(), "gains_dispersed": [k for k in names if k not in fixed_names],
    }


#: Units of :func:`dispersion_controlled`'s summary (pint strings).
UNITS = {"sigma_gain": "1", "p_success": "1", "p_fail": "1", "p_spin": "1", "p_slack": "1",
         "p_amplitude": "1", "amplitude_percentiles.*": "rad",
         "tension_min_percentiles.*": "N"}
