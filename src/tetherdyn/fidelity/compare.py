"""Reduced model against a higher-fidelity one on the same manoeuvre (``tetherdyn validate``)."""

from __future__ import annotations

import math
from typing import Any

import numpy as np

from tetherdyn import _checks, limits

from .common import Manoeuvre, Trajectory, estimate_steps, hold_state, wrap
from .eccentric import simulate_eccentric
from .elastic import check_tether, simulate_elastic
from .inertial import simulate_inertial


def reduced(m: Manoeuvre, *, max_steps: float | None = limits.VALIDATE_MAX_STEPS,
            progress: Any = None) -> Trajectory:
    """The dumbbell on the manoeuvre's orbit: the core model (circular) or the eccentric
    libration equation (e > 0), in the same terms as the higher-fidelity models."""
    if m.eccentricity > 0.0:
        return simulate_eccentric(m, max_steps=max_steps)
    from tetherdyn import scaling, simulate

    r = simulate(m.c, m.ratio, m.theta0, m.omega0, hold=m.hold, law=m.law,
                 stop_ramp=m.stop_ramp, max_steps=max_steps, progress=progress)
    scale = scaling.tension_scale(m.m_bar, m.omega, m.length_initial)
    return Trajectory(model="reduced (planar dumbbell)", tau=r.tau, theta=r.theta,
                      omega=r.omega, tension=r.tension * scale, tau_reel=r.tau_reel,
                      theta_end=r.theta_end, omega_end=r.omega_end,
                      state=hold_state(r.tau, r.theta, r.tau_reel),
                      slack_intervals=list(r.slack_intervals),
                      tension_max=r.tension_max * scale, tension_min=r.tension_min * scale,
                      tension_min_tau=r.tension_min_tau, nfev=r.nfev)


def compare(m: Manoeuvre, *, j2: bool = False, elastic: float | None = None,
            damping: float = 0.0, max_steps: float | None = limits.VALIDATE_MAX_STEPS,
            progress: Any = None) -> tuple[dict[str, Any], Trajectory, Trajectory]:
    """Run both models; return the comparison summary and the two trajectories.

    The work is estimated first (:func:`~tetherdyn.fidelity.common.estimate_steps`) and
    refused beyond ``max_steps`` DOP853 steps (None: no cap), then counted during each run.
    A NaN or infinite result is a ValueError, never a verdict.
    """
    max_steps = limits.check_cap("max_steps", max_steps)
    if elastic is not None:
        if j2:
            raise ValueError("--elastic and --j2 cannot be combined (the elastic model has "
                             "point-mass gravity)")
        elastic, damping = check_tether(elastic, damping)
    limits.refuse(f"validate ({(m.length_law().duration + m.hold) / (2 * math.pi):.3g}"
                  f" orbits, e = {m.eccentricity:g})",
                  estimate_steps(m, stiffness=elastic, damping=damping), max_steps)
    red = reduced(m, max_steps=max_steps, progress=progress)
    if elastic is not None:
        hi = simulate_elastic(m, elastic, damping=damping, max_steps=max_steps,
                              progress=progress)
    else:
        hi = simulate_inertial(m, j2=j2, max_steps=max_steps, progress=progress)
    reel = hi.tau <= hi.tau_reel
    diff = np.abs(hi.theta[reel] - np.interp(hi.tau[reel], red.tau, red.theta))
    out: dict[str, Any] = {
        "model_reduced": red.model,
        "model_inertial": hi.model,
        "tau_reel": red.tau_reel,
        "theta_end_reduced": float(wrap(red.theta_end)),
        "theta_end_inertial": float(wrap(hi.theta_end)),
        "omega_end_reduced": red.omega_end,
        "omega_end_inertial": hi.omega_end,
        "max_theta_difference": float(np.max(diff)) if diff.size else 0.0,
        "state_reduced": red.state,
        "state_inertial": hi.state,
        "verdicts_agree": red.state == hi.state,
        "tension_max_reduced": red.tension_max,
        "tension_max_inertial": hi.tension_max,
        "tension_min_reduced": red.tension_min,
        "tension_min_inertial": hi.tension_min,

        "length_over_radius": m.length_initial / m.perigee,
        "hold": m.hold,
    }
    _checks.finite_results("validate", {
        k: v for k, v in out.items() if isinstance(v, float) or k == "max_theta_difference"})
    _checks.finite_results("validate", {"theta (reduced)": red.theta,
                                        "theta (higher fidelity)": hi.theta,
                                        "tension (higher fidelity)": hi.tension})
    if elastic is not None:
        out["slack_intervals"] = [list(iv) for iv in hi.slack_intervals]
        out["slack_intervals_reduced"] = [list(iv) for iv in red.slack_intervals]
    return out, red, hi
