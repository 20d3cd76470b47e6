"""Reduced model against a higher-fidelity one on the same manoeuvre (``tetherdyn validate``)."""

from __future__ import annotations

import math
from typing import Any

import numpy as np

from tetherdyn.core import checks as _checks
from tetherdyn.core import limits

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
    from tetherdyn import simulate
    from tetherdyn.core import scaling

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


def reduced_3d(m: Manoeuvre) -> tuple[Trajectory, Any]:
    """The 3-D dumbbell (:func:`tetherdyn.dynamics.spatial.simulate_spatial`) on the manoeuvre, in
    the higher-fidelity models' terms, and the core's result."""
    from tetherdyn.core import scaling
    from tetherdyn.dynamics.spatial import simulate_spatial

    from .inertial3d import hold_state_3d

    r = simulate_spatial(m.c, m.ratio, m.theta0, m.omega0, m.phi0, m.phi_rate0, hold=m.hold,
                         law=m.law, stop_ramp=m.stop_ramp)
    scale = scaling.tension_scale(m.m_bar, m.omega, m.length_initial)
    ex = np.cos(r.theta) * np.cos(r.phi)
    return Trajectory(model="reduced (3-D dumbbell)", tau=r.tau, theta=r.theta, omega=r.omega,
                      tension=r.tension * scale, tau_reel=r.tau_reel, theta_end=r.theta_end,
                      omega_end=r.omega_end, state=hold_state_3d(r.tau, ex, r.tau_reel),
                      slack_intervals=list(r.slack_intervals),
                      tension_max=r.tension_max * scale, nfev=r.nfev,
                      extra={"phi": r.phi, "phi_rate": r.phi_rate, "phi_end": r.phi_end,
                             "phi_rate_end": r.phi_rate_end}), r


def compare_3d(m: Manoeuvre, *, j2: bool = False) -> tuple[dict[str, Any], Trajectory,
                                                         Trajectory]:
    """The 3-D reduced model against the 3-D inertial two-mass model (angles relative to
    the local vertical and orbit plane of the actual centre of mass)."""
    from .inertial3d import simulate_inertial_3d

    red, core = reduced_3d(m)
    hi = simulate_inertial_3d(m, j2=j2)
    reel = hi.tau <= hi.tau_reel
    d_theta = np.abs(hi.theta[reel] - np.interp(hi.tau[reel], red.tau, red.theta))
    d_phi = np.abs(hi.extra["phi"][reel] - np.interp(hi.tau[reel], red.tau, red.extra["phi"]))
    out: dict[str, Any] = {
        "model_reduced": red.model,
        "model_inertial": hi.model,
        "tau_reel": red.tau_reel,
        "theta_end_reduced": float(wrap(red.theta_end)),
        "theta_end_inertial": float(wrap(hi.theta_end)),
        "omega_end_reduced": red.omega_end,
        "omega_end_inertial": hi.omega_end,
        "phi_end_reduced": red.extra["phi_end"],
        "phi_end_inertial": hi.extra["phi_end"],
        "phi_rate_end_reduced": red.extra["phi_rate_end"],
        "phi_rate_end_inertial": hi.extra["phi_rate_end"],
        "phi_max_reduced": float(np.max(np.abs(red.extra["phi"]))),
        "phi_max_inertial": float(np.max(np.abs(hi.extra["phi"]))),
        "max_theta_difference": float(np.max(d_theta)) if d_theta.size else 0.0,
        "max_phi_difference": float(np.max(d_phi)) if d_phi.size else 0.0,
        "state_reduced": red.state,
        "state_inertial": hi.state,
        "verdicts_agree": red.state == hi.state,
        "state_reduced_e3": core.state,
        "energy_reduced_e3": core.energy,
        "tension_max_reduced": red.tension_max,
        "tension_max_inertial": hi.tension_max,
        "length_over_radius": m.length_initial / m.perigee,
        "hold": m.hold,
        "phi0": m.phi0,
        "phi_rate0": m.phi_rate0,
    }
    return out, red, hi


def compare(m: Manoeuvre, *, j2: bool = False, elastic: float | None = None,
            damping: float = 0.0, max_steps: float | None = limits.VALIDATE_MAX_STEPS,
            progress: Any = None) -> tuple[dict[str, Any], Trajectory, Trajectory]:
    """Run both models; return the comparison summary and the two trajectories.

    The work is estimated first (:func:`~tetherdyn.fidelity.common.estimate_steps`) and
    refused beyond ``max_steps`` DOP853 steps (None: no cap), then counted during each run.
    A NaN or infinite result is a ValueError, never a verdict. A start out of the orbital
    plane (``m.phi0`` or ``m.phi_rate0`` nonzero) compares the 3-D models
    (:func:`compare_3d`; circular orbit, rigid tether only).
    """
    max_steps = limits.check_cap("max_steps", max_steps)
    if m.spatial:
        if elastic is not None or m.eccentricity > 0.0:
            raise ValueError("a 3-D validate (phi0 or phi_rate0 nonzero) has the rigid "
                             "tether on a circular orbit only: drop --elastic and "
                             "--eccentricity")
        return compare_3d(m, j2=j2)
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
