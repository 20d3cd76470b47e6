"""Reduced model against a higher-fidelity one on the same manoeuvre (``tetherdyn validate``).

**The fidelity-gap map (``tetherdyn validate --gap-map``): the dumbbell and the bead model
over a coarse theta0-c~ grid of one mission, where their verdicts agree and how far their
libration amplitudes differ. A figure of where the simple model holds**.

Each cell runs :func:`~tetherdyn.fidelity.compare.reduced` (the dumbbell) and
:func:`~tetherdyn.fidelity.beads.simulate_beads` on the mission with that c~ and theta0,
cells in a thread pool (the bead kernel releases the GIL). The Dataset is CF-1.10, written
atomically through the map outputs' claim (no clobber without ``force``, one writer).
"""

from __future__ import annotations

import math
import os
import time
from concurrent.futures import ThreadPoolExecutor
from dataclasses import replace
from typing import Any

import numpy as np

from tetherdyn.core import checks as _checks
from tetherdyn.core import limits

from .beads import BODY_STEPS_PER_STEP, BeadTether, simulate_beads
from .beads import estimate_steps as bead_steps
from .eccentric import simulate_eccentric
from .elastic import check_tether, simulate_elastic
from .inertial import simulate_inertial
from .manoeuvre import Manoeuvre
from .runs import Trajectory, estimate_steps, hold_state, wrap


def reduced(m: Manoeuvre, *, max_steps: float | None = limits.VALIDATE_MAX_STEPS,
            progress: Any = None) -> Trajectory:
    """The dumbbell on the manoeuvre's orbit, in the same terms as the higher-fidelity models:
    the core model (:func:`tetherdyn.simulate`, circular) or the eccentric libration equation
    (:func:`~tetherdyn.fidelity.eccentric.simulate_eccentric`, e > 0); tension in N.

    Parameters
    ----------
    m : Manoeuvre
        The manoeuvre.
    max_steps, progress
        The step cap and progress callback, as :func:`~tetherdyn.fidelity.runs.run_model`.

    Returns
    -------
    Trajectory

    Examples
    --------
    >>> from tetherdyn.fidelity import Manoeuvre
    >>> m = Manoeuvre(altitude=300e3, mass_a=1e5, mass_b=500.0, length_initial=20e3,
    ...               ratio=2.0, c=0.5, theta0=0.1, hold=0.5)
    >>> r = reduced(m)
    >>> r.model, r.state, round(r.tension_max, 3)
    ('reduced (planar dumbbell)', 'oscillating', 37.353)
    """
    if m.eccentricity > 0.0:
        return simulate_eccentric(m, max_steps=max_steps)
    from tetherdyn import simulate
    from tetherdyn.core import scaling

    r = simulate(m.c, m.ratio, m.theta0, m.omega0, hold=m.hold, law=m.law,
                 stop_ramp=m.stop_ramp, max_steps=max_steps, progress=progress)
    scale = scaling.tension_scale(m.m_bar, m.orbit_rate, m.length_initial)
    return Trajectory(model="reduced (planar dumbbell)", tau=r.tau, theta=r.theta,
                      omega=r.omega, tension=r.tension * scale, tau_reel=r.tau_reel,
                      theta_end=r.theta_end, omega_end=r.omega_end,
                      state=hold_state(r.tau, r.theta, r.tau_reel),
                      slack_intervals=list(r.slack_intervals),
                      tension_max=r.tension_max * scale, tension_min=r.tension_min * scale,
                      tension_min_tau=r.tension_min_tau, nfev=r.nfev, slack=r.slack,
                      stop_slack=r.stop_slack)


def reduced_3d(m: Manoeuvre, *, max_steps: float | None = limits.VALIDATE_MAX_STEPS,
               progress: Any = None) -> tuple[Trajectory, Any]:
    """The 3-D dumbbell (:func:`tetherdyn.dynamics.spatial.simulate_spatial`) on the
    manoeuvre, in the higher-fidelity models' terms, and the core's own result.

    Parameters
    ----------
    m : Manoeuvre
        The manoeuvre, with its phi0 and phi_rate0.

    Returns
    -------
    (Trajectory, SpatialResult)
        The run (tension in N) and the core's result (E3, state).

    Examples
    --------
    >>> from dataclasses import replace
    >>> from tetherdyn.fidelity import Manoeuvre
    >>> m = Manoeuvre(altitude=300e3, mass_a=1e5, mass_b=500.0, length_initial=20e3,
    ...               ratio=2.0, c=0.5, theta0=0.1, hold=0.5)
    >>> r, core = reduced_3d(replace(m, phi0=0.05))
    >>> r.model, r.state, core.state
    ('reduced (3-D dumbbell)', 'oscillating', 'oscillating')
    """
    from tetherdyn.core import scaling
    from tetherdyn.dynamics.spatial import simulate_spatial

    from .inertial import hold_state_3d

    r = simulate_spatial(m.c, m.ratio, m.theta0, m.omega0, m.phi0, m.phi_rate0, hold=m.hold,
                         law=m.law, stop_ramp=m.stop_ramp, max_steps=max_steps,
                         progress=progress)
    scale = scaling.tension_scale(m.m_bar, m.orbit_rate, m.length_initial)
    ex = np.cos(r.theta) * np.cos(r.phi)
    return Trajectory(model="reduced (3-D dumbbell)", tau=r.tau, theta=r.theta, omega=r.omega,
                      tension=r.tension * scale, tau_reel=r.tau_reel, theta_end=r.theta_end,
                      omega_end=r.omega_end, state=hold_state_3d(r.tau, ex, r.tau_reel),
                      slack_intervals=list(r.slack_intervals),
                      tension_max=r.tension_max * scale, nfev=r.nfev,
                      extra={"phi": r.phi, "phi_rate": r.phi_rate, "phi_end": r.phi_end,
                             "phi_rate_end": r.phi_rate_end}, slack=r.slack,
                      stop_slack=r.stop_slack), r


def compare_3d(m: Manoeuvre, *, j2: bool = False,
               max_steps: float | None = limits.VALIDATE_MAX_STEPS, progress: Any = None
               ) -> tuple[dict[str, Any], Trajectory, Trajectory]:
    """The 3-D reduced model against the 3-D inertial two-mass model (angles relative to the
    local vertical and orbit plane of the actual centre of mass).

    Parameters
    ----------
    m : Manoeuvre
        The manoeuvre (circular orbit, phi0 or phi_rate0 nonzero).
    j2 : bool
        Earth's J2 in the inertial model.

    Returns
    -------
    (dict, Trajectory, Trajectory)
        The comparison (the keys of :func:`compare`'s planar summary, tension minima left out,
        and the out-of-plane ones: ``phi_end_*``, ``phi_rate_end_*``, ``phi_max_*``,
        ``max_phi_difference``, ``state_reduced_e3``, ``energy_reduced_e3``), the reduced and
        the inertial run.

    Examples
    --------
    >>> from dataclasses import replace
    >>> from tetherdyn.fidelity import Manoeuvre
    >>> m = Manoeuvre(altitude=300e3, mass_a=1e5, mass_b=500.0, length_initial=20e3,
    ...               ratio=2.0, c=0.5, theta0=0.1, hold=0.5)
    >>> out, red, hi = compare_3d(replace(m, phi0=0.05))
    >>> out["verdicts_agree"], out["max_theta_difference"] < 0.01, out["higher_fidelity"]
    (True, True, 'inertial')
    """
    from .inertial import simulate_inertial_3d

    red, core = reduced_3d(m, max_steps=max_steps, progress=progress)
    hi = simulate_inertial_3d(m, j2=j2, max_steps=max_steps, progress=progress)
    reel = hi.tau <= hi.tau_reel
    d_theta = np.abs(hi.theta[reel] - np.interp(hi.tau[reel], red.tau, red.theta))
    d_phi = np.abs(hi.extra["phi"][reel] - np.interp(hi.tau[reel], red.tau, red.extra["phi"]))
    out = _summary(m, red, hi, d_theta, "inertial")
    out.update({
        "phi_end_reduced": red.extra["phi_end"],
        "phi_end_inertial": hi.extra["phi_end"],
        "phi_rate_end_reduced": red.extra["phi_rate_end"],
        "phi_rate_end_inertial": hi.extra["phi_rate_end"],
        "phi_max_reduced": float(np.max(np.abs(red.extra["phi"]))),
        "phi_max_inertial": float(np.max(np.abs(hi.extra["phi"]))),
        "max_phi_difference": float(np.max(d_phi)) if d_phi.size else 0.0,
        "state_reduced_e3": core.state,
        "energy_reduced_e3": core.energy,
        "phi0": m.phi0,
        "phi_rate0": m.phi_rate0,
    })
    for k in ("tension_min_reduced", "tension_min_inertial"):
        del out[k]  # the 3-D models give the sampled maximum only
    return out, red, hi


def compare(m: Manoeuvre, *, j2: bool = False, elastic: float | None = None,  # noqa: PLR0913 (documented entry point; options keyword-only)
            damping: float = 0.0, max_steps: float | None = limits.VALIDATE_MAX_STEPS,
            progress: Any = None, beads: int | None = None, density: float | None = None,
            drag: bool = False) -> tuple[dict[str, Any], Trajectory, Trajectory]:
    """Run the reduced and a higher-fidelity model on one manoeuvre; return the comparison
    summary and the two trajectories.

    The work is estimated first (:func:`~tetherdyn.fidelity.runs.estimate_steps`) and
    refused beyond ``max_steps`` DOP853 steps (None: no cap), then counted during each run.
    A NaN or infinite result is a ValueError, never a verdict. A start out of the orbital
    plane (``m.phi0`` or ``m.phi_rate0`` nonzero) compares the 3-D models
    (:func:`compare_3d`; circular orbit, rigid tether only).

    Parameters
    ----------
    m : Manoeuvre
        The manoeuvre.
    j2 : bool
        Earth's J2 in the inertial model.
    elastic : float or None
        An elastic tether's axial stiffness EA, N (None: the rigid inertial model).
    damping : float
        The elastic tether's damping D, N s/m.
    max_steps, progress
        The step cap and progress callback, as :func:`~tetherdyn.fidelity.runs.run_model`.
    beads, density, drag
        Add the bead model (:mod:`.beads`): N beads, the tether's linear density (kg/m),
        drag on the beads; it takes the elastic tether's EA and damping (``elastic`` must
        be given) and adds its keys (:func:`add_beads`).

    Returns
    -------
    (dict, Trajectory, Trajectory)
        The summary (angles rad, wrapped; rates d theta / d tau; tensions N; ``hold`` and
        ``tau_reel`` in tau; the higher-fidelity model's keys end in its name, ``_inertial``
        or ``_elastic``; with an elastic tether also ``slack_intervals_elastic`` and
        ``slack_intervals_reduced`` (tau; ``..._s`` the same in s) and
        ``slack_elastic``/``slack_reduced``
        (:func:`slack_summary`)); the slack verdicts (:func:`slack_check`:
        ``slack_agree``, ``slack_verdicts``, ``stop_slack_reduced`` and the ``warnings``
        list); ``upper_mass`` "a" (mass a is the upper end, :class:`Manoeuvre`); the
        reduced and the higher-fidelity run. ``verdicts_agree`` compares the libration
        verdicts only.

    Examples
    --------
    >>> from dataclasses import replace
    >>> from tetherdyn.fidelity import Manoeuvre
    >>> m = Manoeuvre(altitude=300e3, mass_a=1e5, mass_b=500.0, length_initial=20e3,
    ...               ratio=2.0, c=0.5, theta0=0.1, hold=0.5)
    >>> out, red, hi = compare(m)
    >>> out["verdicts_agree"], round(out["max_theta_difference"], 4)
    (True, 0.0029)
    >>> out, _, _ = compare(m, elastic=1e7)
    >>> out["higher_fidelity"], out["slack_elastic"]["count"], out["slack_agree"]
    ('elastic', 2, True)
    >>> out["warnings"][0][:68]
    'the elastic model (elastic, EA = 1e+07 N) goes slack where the rigid'
    >>> out, _, _ = compare(replace(m, stop_ramp=0.5), elastic=1e7)
    >>> out["slack_verdicts"], out["slack_agree"], out["warnings"]
    ({'reduced': False, 'elastic': False}, True, [])
    """
    max_steps = limits.check_cap("max_steps", max_steps)
    if m.spatial:
        if elastic is not None or m.eccentricity > 0.0:
            raise ValueError("a 3-D validate (phi0 or phi_rate0 nonzero) has the rigid "
                             "tether on a circular orbit only: drop --elastic and "
                             "--eccentricity")
        return compare_3d(m, j2=j2, max_steps=max_steps, progress=progress)
    if elastic is not None:
        if j2:
            raise ValueError("--elastic and --j2 cannot be combined (the elastic model has "
                             "point-mass gravity)")
        elastic, damping = check_tether(elastic, damping)
    tether = bead_tether(beads, density, elastic, damping, drag)
    what = (f"validate ({(m.length_law().duration + m.hold) / (2 * math.pi):.3g}"
            f" orbits, e = {m.eccentricity:g})")
    limits.refuse(what, estimate_steps(m, stiffness=elastic, damping=damping), max_steps)
    if tether is not None:

        limits.refuse(f"the bead model of {what}", bead_steps(m, tether) * (tether.beads + 2),
                      _bead_cap(max_steps), "body-steps")
    red = reduced(m, max_steps=max_steps, progress=progress)
    if elastic is not None:
        hi = simulate_elastic(m, elastic, damping=damping, max_steps=max_steps,
                              progress=progress)
    else:
        hi = simulate_inertial(m, j2=j2, max_steps=max_steps, progress=progress)
    reel = hi.tau <= hi.tau_reel
    diff = np.abs(hi.theta[reel] - np.interp(hi.tau[reel], red.tau, red.theta))
    out = _summary(m, red, hi, diff, "elastic" if elastic is not None else "inertial")
    _checks.finite_results("validate", {
        k: v for k, v in out.items() if isinstance(v, float) or k == "max_theta_difference"})
    _checks.finite_results("validate", {"theta (reduced)": red.theta,
                                        "theta (higher fidelity)": hi.theta,
                                        "tension (higher fidelity)": hi.tension})
    if elastic is not None:
        # named by their model (issue 12); in tau, and in s from the start of the reel-in
        for name, run in (("elastic", hi), ("reduced", red)):
            out[f"slack_intervals_{name}"] = [list(iv) for iv in run.slack_intervals]
            out[f"slack_intervals_{name}_s"] = _in_seconds(run.slack_intervals, m)
        out["slack_elastic"] = slack_summary(hi, m)
        out["slack_reduced"] = slack_summary(red, m)
    else:  # the planar rigid inertial model: named, and under the old key too
        iv = [list(iv) for iv in hi.slack_intervals]
        out["slack_intervals_inertial"] = out["slack_intervals"] = iv
        out["slack_intervals_inertial_s"] = _in_seconds(iv, m)
    if tether is not None:
        from .beads import simulate_beads

        cap = _bead_cap(max_steps)
        bd = simulate_beads(m, tether, max_steps=None if cap is None else cap / (tether.beads + 2),
                            progress=progress)
        add_beads(out, m, red, bd)
    return out, red, hi


def _bead_cap(max_steps: float | None) -> float | None:
    """The bead model's cap in body-steps (Verlet steps times bodies) of ``--max-steps``."""
    from .beads import BODY_STEPS_PER_STEP

    return None if max_steps is None else max_steps * BODY_STEPS_PER_STEP


def bead_tether(beads: int | None, density: float | None, elastic: float | None,
                damping: float, drag: bool) -> Any:
    """The :class:`~tetherdyn.fidelity.beads.BeadTether` of ``validate --beads`` (None
    without), every option checked before any run.

    Parameters
    ----------
    beads : int or None
        N (None: no bead model).
    density : float or None
        Linear density, kg/m.
    elastic : float or None
        EA, N (required with beads).
    damping : float
        D, N s/m.
    drag : bool
        Drag on the beads.

    Returns
    -------
    BeadTether or None

    Examples
    --------
    >>> bead_tether(20, 8e-3, 1e6, 0.0, False).beads
    20
    >>> bead_tether(20, 8e-3, None, 0.0, False)
    Traceback (most recent call last):
    ...
    ValueError: --beads needs --elastic EA, the tether's axial stiffness (e.g. --elastic 1e6N)
    """
    if beads is None:
        if density is not None or drag:
            raise ValueError("--tether-density and --drag are the bead model's: add --beads N")
        return None
    from .beads import BeadTether

    if elastic is None:
        raise ValueError("--beads needs --elastic EA, the tether's axial stiffness "
                         "(e.g. --elastic 1e6N)")
    if density is None:
        raise ValueError("--beads needs --tether-density, the tether's linear density "
                         "(e.g. --tether-density 8g/m)")
    return BeadTether(beads, density, elastic, damping, drag=drag)


def add_beads(out: dict[str, Any], m: Manoeuvre, red: Trajectory, bd: Trajectory) -> None:
    """Add the bead model's run to a planar comparison: its ``*_beads`` keys (those of
    :data:`MODEL_KEYS`, ``slack_beads`` (:func:`slack_summary`), ``slack_intervals_beads``
    and ``..._s``, ``max_theta_difference_beads`` over the reel-in), ``tether_mass`` (kg),
    ``beads``, ``beads_left``, ``bead_segment`` (m), ``reel_offset`` (m) and
    ``bead_steps``; ``verdicts_agree`` and ``slack_agree`` then hold for every model,
    ``slack_verdicts`` and ``warnings`` take the bead model's.

    Parameters
    ----------
    out : dict
        The comparison of :func:`compare` (changed in place).
    m : Manoeuvre
        The manoeuvre.
    red, bd : Trajectory
        The reduced and the bead run (:func:`~tetherdyn.fidelity.beads.simulate_beads`).
    """
    reel = bd.tau <= bd.tau_reel
    diff = np.abs(bd.theta[reel] - np.interp(bd.tau[reel], red.tau, red.theta))
    values = {"model": bd.model, "theta_end": float(wrap(bd.theta_end)),
              "omega_end": bd.omega_end, "state": bd.state, "tension_max": bd.tension_max,
              "tension_min": bd.tension_min}
    out.update({f"{k}_beads": values[k] for k in MODEL_KEYS})
    _checks.finite_results("validate", {"theta (beads)": bd.theta,
                                        "tension (beads)": bd.tension})
    out["max_theta_difference_beads"] = float(np.max(diff)) if diff.size else 0.0
    out["verdicts_agree"] = bool(out["verdicts_agree"] and bd.state == red.state)
    check = slack_check(m, red, bd, "beads")
    out["slack_agree"] = bool(out["slack_agree"] and check["slack_agree"])
    out["slack_verdicts"]["beads"] = bool(bd.slack)
    out["warnings"] += check["warnings"]
    out["slack_intervals_beads"] = [list(iv) for iv in bd.slack_intervals]
    out["slack_intervals_beads_s"] = _in_seconds(bd.slack_intervals, m)
    out["slack_beads"] = slack_summary(bd, m)
    ex = bd.extra
    out.update({"tether_mass": ex["tether_mass"], "beads": int(ex["masses"].shape[1] - 2),
                "beads_left": int(ex["beads_left"][-1]), "bead_segment": ex["segment"],
                "reel_offset": ex["reel_offset"], "bead_steps": ex["steps"]})


def _in_seconds(intervals: list, m: Manoeuvre) -> list[list[float]]:
    """Intervals in tau as [start, end] lists in s from the start of the reel-in (t = tau /
    Omega0)."""
    return [[a / m.orbit_rate, b / m.orbit_rate] for a, b in intervals]


#: The keys of :func:`_summary` that take the higher-fidelity model's name as suffix.
MODEL_KEYS = ("model", "theta_end", "omega_end", "state", "tension_max", "tension_min")


def _summary(m: Manoeuvre, red: Trajectory, hi: Trajectory, diff: np.ndarray,
             label: str) -> dict[str, Any]:
    """The comparison keys both the planar and the 3-D comparison report.

    ``label`` names the higher-fidelity model in the keys ("inertial" or "elastic"; an
    elastic run has no ``*_inertial`` keys: its results are labelled elastic).
    ``higher_fidelity`` says which it is.
    """
    out: dict[str, Any] = {
        "higher_fidelity": label,
        "model_reduced": red.model,
        "tau_reel": red.tau_reel,
        "theta_end_reduced": float(wrap(red.theta_end)),
        "omega_end_reduced": red.omega_end,
        "max_theta_difference": float(np.max(diff)) if diff.size else 0.0,
        "state_reduced": red.state,
        "verdicts_agree": red.state == hi.state,
        "tension_max_reduced": red.tension_max,
        "tension_min_reduced": red.tension_min,
        "length_over_radius": m.length_initial / m.perigee,
        "hold": m.hold,
        "upper_mass": UPPER_MASS,
    }
    values = {"model": hi.model, "theta_end": float(wrap(hi.theta_end)),
              "omega_end": hi.omega_end, "state": hi.state, "tension_max": hi.tension_max,
              "tension_min": hi.tension_min}
    out.update({f"{k}_{label}": values[k] for k in MODEL_KEYS})
    out.update(slack_check(m, red, hi, label))
    return out


#: Which end mass is the upper one (farther from the Earth at theta = 0) in every
#: higher-fidelity model: the tether vector rho = r_a - r_b points up the local vertical
#: at theta = 0 (:attr:`Manoeuvre.arms`). The reduced dumbbell is symmetric in the two.
UPPER_MASS = "a"


def _overlaps(iv: tuple[float, float], others: list) -> bool:
    return any(a <= iv[1] and iv[0] <= b for a, b in others)


def slack_check(m: Manoeuvre, red: Trajectory, hi: Trajectory, label: str) -> dict[str, Any]:
    """The slack verdicts of the two models side by side, and a warning where the
    higher-fidelity model goes slack where the rigid reduced one does not.

    Both verdicts follow one rule (:attr:`Trajectory.slack`): a rigid tether is slack when
    its tension is <= 0 anywhere, the push of an abrupt stop included; the elastic tether
    when it goes slack. The warning is given when the higher-fidelity model is slack
    while the reduced one is not, or when it goes slack in an interval that overlaps none
    of the reduced model's continuous slack intervals (an abrupt stop's push tells that the
    rigid model goes slack at the stop, not what the tether then does): it names the
    model, the number of its slack intervals, the snap load (the largest tension once the
    tether has first gone slack, :func:`slack_summary`) and its ratio to the reduced
    model's peak tension.

    Parameters
    ----------
    m : Manoeuvre
        The manoeuvre (for Omega0 and t_r).
    red, hi : Trajectory
        The reduced and the higher-fidelity run.
    label : str
        The higher-fidelity model's key name ("inertial" or "elastic").

    Returns
    -------
    dict
        ``slack_agree`` (the two verdicts are the same), ``slack_verdicts`` (model ->
        bool), ``stop_slack_reduced`` (the reduced model's stop needs a push) and
        ``warnings`` (a list of lines, empty without one).

    Examples
    --------
    >>> import numpy as np
    >>> from tetherdyn.fidelity import Trajectory
    >>> m = Manoeuvre(altitude=300e3, mass_a=1e5, mass_b=500.0, length_initial=20e3,
    ...               ratio=10.0, c=0.2, theta0=0.1, stop_ramp=1.0)
    >>> tau = np.linspace(0.0, 4.0, 5)
    >>> red = Trajectory("rigid", tau, tau, tau, np.full(5, 2.0), 1.0, 0.0, 0.0,
    ...                  "oscillating", tension_max=2.0)
    >>> hi = Trajectory("soft", tau, tau, tau, np.array([2.0, 0.0, 9.0, 0.0, 7.0]), 1.0,
    ...                 0.0, 0.0, "oscillating", slack_intervals=[(0.9, 1.1), (2.9, 3.2)],
    ...                 tension_max=9.5, tension_max_tau=2.1, slack=True)
    >>> out = slack_check(m, red, hi, "elastic")
    >>> out["slack_agree"], out["slack_verdicts"]
    (False, {'reduced': False, 'elastic': True})
    >>> print(out["warnings"][0].replace(": ", ":" + chr(10)))
    the elastic model (soft) goes slack where the rigid reduced model does not:
    2 slack intervals, snap load 9.5 N (4.75 times the reduced model's peak tension, 2 N)
    """
    out: dict[str, Any] = {"slack_agree": bool(red.slack) == bool(hi.slack),
                           "slack_verdicts": {"reduced": bool(red.slack),
                                              label: bool(hi.slack)},
                           "stop_slack_reduced": bool(red.stop_slack), "warnings": []}
    apart = [iv for iv in hi.slack_intervals if not _overlaps(iv, red.slack_intervals)]
    if not hi.slack or (red.slack and not apart):
        return out
    if hi.slack_intervals:
        s = slack_summary(hi, m)
        what = f"{s['count']} slack interval{'s' if s['count'] != 1 else ''}"
        snap = s["snap_load_max"]
        if snap is not None and math.isfinite(snap):
            ratio = (f"{snap / red.tension_max:.3g} times the reduced model's peak tension, "
                     f"{red.tension_max:.4g} N" if red.tension_max > 0 else
                     "the reduced model's peak tension is not positive")
            what += f", snap load {snap:.4g} N ({ratio})"
    else:  # the 3-D inertial model's tension is sampled
        what = f"least sampled tension {float(np.min(hi.tension)):.4g} N"
    where = "'s tension stays positive" if red.slack else " does not"
    line = f"the {label} model ({hi.model}) goes slack where the rigid reduced model{where}: {what}"
    if red.stop_slack:
        line += (f"; the reduced model is slack only through the push its abrupt stop needs "
                 f"at t_r = {m.t_reel:.6g} s, and does not say what the tether does after it")
    out["warnings"].append(line)
    return out


def slack_summary(traj: Trajectory, m: Manoeuvre) -> dict[str, Any]:
    """The slack of a run in a few numbers, times in s from the start of the reel-in.

    Parameters
    ----------
    traj : Trajectory
        A run with its exact slack intervals (tau) and tension series (N).
    m : Manoeuvre
        Its manoeuvre (for Omega0, to turn tau into seconds).

    Returns
    -------
    dict
        ``count`` of slack intervals, ``duration`` (their total, s), ``first`` (start of
        the first, s), ``last`` (end of the last, s), all None without slack; and
        ``snap_load_max``, the largest tension once the tether has first gone slack (N):
        the exact maximum if it falls after that, else the largest sample (the snap loads
        as the tether re-tightens).

    Examples
    --------
    >>> import numpy as np
    >>> from tetherdyn.fidelity import Trajectory
    >>> tau = np.linspace(0.0, 4.0, 5)
    >>> t = Trajectory("x", tau, tau, tau, np.array([5.0, 0.0, 9.0, 0.0, 7.0]), 1.0, 0.0, 0.0,
    ...                "oscillating", slack_intervals=[(0.9, 1.1), (2.9, 3.2)],
    ...                tension_max=9.5, tension_max_tau=2.1)
    >>> m = Manoeuvre(altitude=300e3, mass_a=1e5, mass_b=500.0, length_initial=20e3,
    ...               ratio=10.0, c=0.2, theta0=0.1)
    >>> s = slack_summary(t, m)
    >>> s["count"], round(s["duration"] * m.orbit_rate, 12), s["snap_load_max"]
    (2, 0.5, 9.5)
    """
    iv = traj.slack_intervals
    if not iv:
        return {"count": 0, "duration": 0.0, "first": None, "last": None,
                "snap_load_max": None}
    start = iv[0][0]
    after = traj.tau >= start
    peak = float(np.max(traj.tension[after])) if after.any() else math.nan
    if traj.tension_max_tau >= start:
        peak = max(peak, traj.tension_max)
    return {"count": len(iv), "duration": sum(b - a for a, b in iv) / m.orbit_rate,
            "first": start / m.orbit_rate, "last": iv[-1][1] / m.orbit_rate, "snap_load_max": peak}


# ---- the fidelity-gap map ------------------------------------------------------------
#: The most cells of a gap map (each is a bead run of up to seconds).
MAX_GAP_CELLS = 10_000
#: Default points per axis.
GAP_POINTS = 8
#: State codes (the map's: :data:`tetherdyn.maps.schema.STATE_NAMES`).
OSCILLATING, PROGRADE, RETROGRADE = 0, 1, 2
#: The bead model's state in a cell whose run passed its step cap (``state_beads``'s fill).
FAILED = -1


def hold_amplitude(run: Trajectory) -> tuple[int, float]:
    """(state code, amplitude in rad) of a run's hold: the largest |theta - k pi| over the
    hold's samples (k pi the libration centre) while it librates, NaN when it spins
    (prograde: theta' > 0 over most of the hold, retrograde: < 0).

    Examples
    --------
    >>> tau = np.linspace(0.0, 10.0, 1001)
    >>> run = Trajectory("x", tau, 0.3 * np.sin(tau), tau, tau, 5.0, 0.0, 0.0, "oscillating")
    >>> code, amp = hold_amplitude(run)
    >>> code, round(amp, 4)
    (0, 0.3)
    """
    held = run.tau >= run.tau_reel
    theta = run.theta[held] if held.any() else run.theta[-1:]
    if run.state != "oscillating":  # by the rate (a fast spin aliases the sampled angle)
        rate = np.median(run.omega[held] if held.any() else run.omega[-1:])
        return (PROGRADE if rate >= 0 else RETROGRADE), math.nan
    k = round(float(theta[0]) / math.pi)
    return OSCILLATING, float(np.max(np.abs(theta - k * math.pi)))


def _cell(m: Manoeuvre, tether: BeadTether, cap: float | None) -> dict[str, float]:
    from .compare import reduced

    red = reduced(m, max_steps=limits.VALIDATE_MAX_STEPS)
    s_red, a_red = hold_amplitude(red)
    out = {"state_reduced": s_red, "amplitude_reduced": a_red,
           "theta_end_reduced": red.theta_end, "slack_reduced": bool(red.slack)}
    try:
        bd = simulate_beads(m, tether, max_steps=cap)
    except limits.WorkLimitError:  # one cell past its cap: marked, the map goes on
        return {**out, "state_beads": FAILED, "amplitude_beads": math.nan,
                "theta_end_beads": math.nan, "slack_beads": False,
                "tension_min_beads": math.nan}
    s_bd, a_bd = hold_amplitude(bd)
    return {**out, "state_beads": s_bd, "amplitude_beads": a_bd,
            "theta_end_beads": bd.theta_end, "slack_beads": bool(bd.slack),
            "tension_min_beads": bd.tension_min}


#: Each variable's CF attributes.
GAP_ATTRS: dict[str, dict[str, Any]] = {
    "amplitude_reduced": {"long_name": "dumbbell libration amplitude in the hold (NaN when "
                                       "spinning)", "units": "rad"},
    "amplitude_beads": {"long_name": "bead-model libration amplitude in the hold (NaN when "
                                     "spinning)", "units": "rad"},
    "amplitude_difference": {"long_name": "amplitude_beads - amplitude_reduced (NaN unless "
                                          "both librate)", "units": "rad"},
    "theta_end_reduced": {"long_name": "dumbbell angle at the end of the reel-in",
                          "units": "rad"},
    "theta_end_beads": {"long_name": "bead-model angle (station to subsatellite line) at the "
                                     "end of the reel-in", "units": "rad"},
    "tension_min_beads": {"long_name": "least segment tension of the bead model",
                          "units": "N"},
}


def gap_map(m: Manoeuvre, tether: BeadTether, c: np.ndarray, theta0: np.ndarray, *,
            threads: int | None = None, max_steps: float | None = limits.VALIDATE_MAX_STEPS,
            progress=None) -> Any:
    """The fidelity-gap map of mission ``m`` (its c~ and theta0 replaced cell by cell).

    Parameters
    ----------
    m : Manoeuvre
        The mission (altitude, masses, L_i, R, law, hold, stop ramp).
    tether : BeadTether
        The bead tether.
    c, theta0 : ndarray
        The axes: c~ (1) and theta0 (rad).
    threads : int or None
        Cells run at once (None: the cores).
    max_steps : float or None
        Each cell's cap as ``validate --max-steps`` (DOP853 steps; the bead model's in
        body-steps, :data:`~tetherdyn.fidelity.beads.BODY_STEPS_PER_STEP` each).
    progress : callable or None
        ``progress(done, total)`` in cells.

    Returns
    -------
    xarray.Dataset
        On dims (c, theta0): ``state_reduced``, ``state_beads`` (0 oscillating, 1 spinning
        prograde, 2 spinning retrograde), ``agree`` (1 where the libration verdicts,
        oscillating or spinning, are the same, as ``validate``'s ``verdicts_agree``),
        ``amplitude_reduced``, ``amplitude_beads``, ``amplitude_difference`` (rad),
        ``theta_end_*`` (rad), ``slack_reduced``, ``slack_beads`` (1 slack),
        ``tension_min_beads`` (N); CF global attributes and the mission's, ``failed`` the
        cells whose bead run passed its cap (``state_beads`` -1, its values NaN).

    Examples
    --------
    >>> m = Manoeuvre(altitude=300e3, mass_a=1e5, mass_b=500.0, length_initial=20e3,
    ...               ratio=2.0, c=0.5, theta0=0.0, hold=1.0, stop_ramp=0.5)
    >>> ds = gap_map(m, BeadTether(2, 1e-4, 1e6), np.array([0.5]), np.array([0.1]))
    >>> int(ds.agree[0, 0]), ds.amplitude_difference.attrs["units"]
    (1, 'rad')
    """
    import xarray as xr

    from tetherdyn.maps import schema

    n_cells = c.size * theta0.size
    if n_cells > MAX_GAP_CELLS:
        raise ValueError(f"a gap map has at most {MAX_GAP_CELLS:,} cells (each a bead run); "
                         f"got {c.size} x {theta0.size} = {n_cells:,}")
    cells = [replace(m, c=float(ci), theta0=float(tj)) for ci in c for tj in theta0]
    cap = None if max_steps is None else max_steps * BODY_STEPS_PER_STEP
    work = sum(bead_steps(cm, tether) for cm in cells) * (tether.beads + 2)
    limits.refuse(f"a gap map of {n_cells} cells", work,
                  None if cap is None else cap * n_cells, "body-steps")
    per_cell = None if cap is None else cap / (tether.beads + 2)
    t0 = time.perf_counter()
    workers = max(1, min(threads or os.cpu_count() or 1, n_cells))
    with ThreadPoolExecutor(workers) as pool:
        futures = [pool.submit(_cell, cm, tether, per_cell) for cm in cells]
        results = []
        for k, fut in enumerate(futures):
            results.append(fut.result())
            if progress is not None:
                progress(k + 1, n_cells)
    shape = (c.size, theta0.size)
    grid = {k: np.array([r[k] for r in results]).reshape(shape) for k in results[0]}
    flags = {"flag_values": schema.STATE_FLAGS, "flag_meanings": schema.STATE_MEANINGS}
    yes_no = {"flag_values": np.array([0, 1], np.int8), "flag_meanings": "false true"}
    data = {
        "state_reduced": (grid["state_reduced"].astype(np.int8),
                          {"long_name": "dumbbell state in the hold", **flags}),
        "state_beads": (grid["state_beads"].astype(np.int8),
                        {"long_name": "bead-model state in the hold",
                         "flag_values": np.concatenate([np.array([FAILED], np.int8),
                                                        schema.STATE_FLAGS]),
                         "flag_meanings": f"step_cap_reached {schema.STATE_MEANINGS}"}),
        "agree": (((grid["state_reduced"] == OSCILLATING)
                   == (grid["state_beads"] == OSCILLATING)).astype(np.int8)
                  & (grid["state_beads"] != FAILED),
                  {"long_name": "the two models' libration verdicts (oscillating or "
                                "spinning) agree", **yes_no}),
        "amplitude_difference": (grid["amplitude_beads"] - grid["amplitude_reduced"], {}),
        "slack_reduced": (grid["slack_reduced"].astype(np.int8),
                          {"long_name": "the dumbbell's tension <= 0 somewhere (an abrupt "
                                        "stop's push included)", **yes_no}),
        "slack_beads": (grid["slack_beads"].astype(np.int8),
                        {"long_name": "a bead-model segment went slack", **yes_no}),
    }
    for k in ("amplitude_reduced", "amplitude_beads", "theta_end_reduced", "theta_end_beads",
              "tension_min_beads"):
        data[k] = (grid[k].astype(float), {})
    attrs = schema.cf_attrs(
        "tetherdyn fidelity-gap map: dumbbell against a lumped-mass tether",
        f"planar dumbbell (scipy DOP853) and bead model (N = {tether.beads}, velocity "
        "Verlet, numba) of one retrieval on a theta0-c~ grid",
        "state 0 oscillating, 1 spinning prograde, 2 spinning retrograde in the hold; angles "
        "in rad, c~ and durations nondimensional (tau = Omega t), tensions in N",
        "velocity Verlet (bead model), step 0.5 / stiffest axial frequency",
        time.perf_counter() - t0)
    attrs["reference_integrator"] = "scipy DOP853, rtol 1e-10 (the dumbbell)"
    attrs.update({"altitude_m": m.altitude, "mass_a_kg": m.mass_a, "mass_b_kg": m.mass_b,
                  "length_initial_m": m.length_initial, "ratio": m.ratio, "law": m.law,
                  "hold": m.hold, "stop_ramp": m.stop_ramp, "beads": tether.beads,
                  "tether_density_kg_per_m": tether.density,
                  "tether_mass_kg": tether.mass(m), "elastic_N": tether.stiffness,
                  "damping_N_s_per_m": tether.damping, "drag": int(tether.drag),
                  "agree_share": float(np.mean(data["agree"][0])),
                  "failed": int(np.sum(grid["state_beads"] == FAILED))})
    coords = {"c": ("c", c, schema.VAR_ATTRS["c"]),
              "theta0": ("theta0", theta0, schema.VAR_ATTRS["theta0"])}
    return xr.Dataset({k: (("c", "theta0"), v, {**GAP_ATTRS.get(k, {}), **a})
                       for k, (v, a) in data.items()}, coords=coords, attrs=attrs)


def write_gap_map(ds: Any, path: str | os.PathLike[str], *, force: bool = False) -> None:
    """Write a gap map to a NetCDF file atomically, under the map outputs' lock and output
    policy (:func:`tetherdyn.maps.outputs.claim`).

    Parameters
    ----------
    ds : xarray.Dataset
        From :func:`gap_map`.
    path : str or os.PathLike
        FILE.nc.
    force : bool
        Replace an existing file tetherdyn made.
    """
    from tetherdyn.files import atomic
    from tetherdyn.maps.outputs import claim

    check_gap_out(path, force=force)
    with claim(path, force=force) as p:
        atomic.write_netcdf(ds, p)


def check_gap_out(path: str | os.PathLike[str], *, force: bool = False) -> None:
    """Refuse a gap map's output before any work: a .nc file, the map outputs' rules
    (:func:`tetherdyn.maps.outputs.check_out`).

    Examples
    --------
    >>> check_gap_out("gap.zarr")
    Traceback (most recent call last):
    ...
    ValueError: a gap map is one NetCDF file: --out must end in .nc (got 'gap.zarr')
    """
    from pathlib import Path

    from tetherdyn.maps.outputs import check_out

    if Path(path).suffix.lower() != ".nc":
        raise ValueError(f"a gap map is one NetCDF file: --out must end in .nc (got "
                         f"{str(path)!r})")
    check_out(path, force=force)
