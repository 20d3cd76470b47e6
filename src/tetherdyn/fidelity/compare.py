"""Reduced model against a higher-fidelity one on the same manoeuvre (``tetherdyn validate``)."""

from __future__ import annotations

from typing import Any

import numpy as np

from .common import Manoeuvre, Trajectory, hold_state, wrap
from .eccentric import simulate_eccentric
from .elastic import simulate_elastic
from .inertial import simulate_inertial


def reduced(m: Manoeuvre) -> Trajectory:
    """The dumbbell on the manoeuvre's orbit: the core model (circular) or the eccentric
    libration equation (e > 0), in the same terms as the higher-fidelity models."""
    if m.eccentricity > 0.0:
        return simulate_eccentric(m)
    from tetherdyn import scaling, simulate

    r = simulate(m.c, m.ratio, m.theta0, m.omega0, hold=m.hold, law=m.law,
                 stop_ramp=m.stop_ramp)
    scale = scaling.tension_scale(m.m_bar, m.omega, m.length_initial)
    return Trajectory(model="reduced (planar dumbbell)", tau=r.tau, theta=r.theta,
                      omega=r.omega, tension=r.tension * scale, tau_reel=r.tau_reel,
                      theta_end=r.theta_end, omega_end=r.omega_end,
                      state=hold_state(r.tau, r.theta, r.tau_reel),
                      slack_intervals=list(r.slack_intervals),
                      tension_max=r.tension_max * scale, tension_min=r.tension_min * scale,
                      tension_min_tau=r.tension_min_tau, nfev=r.nfev)


def compare(m: Manoeuvre, *, j2: bool = False, elastic: float | None = None,
            damping: float = 0.0) -> tuple[dict[str, Any], Trajectory, Trajectory]:
    """Run both models; return the comparison summary and the two trajectories."""
    red = reduced(m)
    if elastic is not None:
        if j2:
            raise ValueError("--elastic and --j2 cannot be combined (the elastic model has "
                             "point-mass gravity)")
        hi = simulate_elastic(m, elastic, damping=damping)
    else:
        hi = simulate_inertial(m, j2=j2)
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
    if elastic is not None:
        out["slack_intervals"] = [list(iv) for iv in hi.slack_intervals]
        out["slack_intervals_reduced"] = [list(iv) for iv in red.slack_intervals]
    return out, red, hi
