"""The 3-D dumbbell: in-plane angle theta and out-of-plane angle phi, integrated by the
tether's unit vector so that the tether may point along the orbit normal.

Model notes section 9 give the angle equations (tau = Omega t, L~ = L/L_i, prime = d/dtau)::

    theta'' + 2 (L~'/L~)(theta' + 1) - 2 tan(phi) phi' (theta' + 1) + (3/2) sin 2 theta = 0
    phi''   + 2 (L~'/L~) phi' + [(theta' + 1)^2 + 3 cos^2 theta] sin phi cos phi = 0
    T / (m_bar Omega^2 L_i) = L~ [(theta'+1)^2 cos^2 phi + phi'^2 + 3 cos^2 theta cos^2 phi - 1]
                              - L~''

They are singular at phi = +-pi/2 (tan phi), so this module integrates the unit vector
instead.

Derivation of the unit-vector equation
--------------------------------------
Hill (orbital) frame of the centre of mass, rotating at Omega about the orbit normal:
x radial (the local vertical, outward), y along-track (the direction of motion), z along the
orbit normal r x v. The tether's unit vector, from end b to end a, is

    e = (cos phi cos theta, cos phi sin theta, sin phi),

so theta is measured from the local vertical toward the motion and phi toward the orbit
normal. The reduced mass m_bar carries the relative position rho = r_a - r_b = L e. To first
order in L/r (the dumbbell's approximation) its motion relative to the rotating frame, with
the tension T pulling the ends together, is the Clohessy-Wiltshire (Hill) equation

    rho'' + 2 z x rho' = G rho - (T / m_bar) e,      G = diag(3, 0, -1)

(nondimensional: lengths by L_i, time by 1/Omega, T by m_bar Omega^2 L_i). 2 z x rho' is the
Coriolis term; G rho is the centrifugal force plus the gravity gradient (3 x radially,
0 along-track, -z out of plane). With rho = L~ e, rho' = L~' e + L~ e',
rho'' = L~'' e + 2 L~' e' + L~ e'', division by L~ gives

    e'' = a - lambda e,
    a   = G e - 2 (L~'/L~) e' - 2 z x ((L~'/L~) e + e'),
    lambda = (T + L~'') / L~.

The constraint |e| = 1 fixes the multiplier: differentiating e.e = 1 twice gives
e.e'' = -|e'|^2, hence

    lambda = (e.a + |e'|^2) / |e|^2.

Off the constraint, with g = |e|^2 - 1, this lambda gives g'' = 0: the integrator's norm
error would random-walk (1e-5 over 200 time units of a fast spin at rtol 1e-10). The code
adds a Baumgarte term that vanishes on the constraint,

    lambda = (e.a + |e'|^2 + 2 k e.e' + (k^2 / 2) g) / |e|^2,   k = CONSTRAINT_RATE,

so that g'' + 2 k g' + k^2 g = 0: norm errors are critically damped over 1/k and stay at
the step error (1e-9 in the same run; E3 then drifts 3e-8 instead of 3e-5). The tension is
the constraint force,

    T / (m_bar Omega^2 L_i) = L~ lambda - L~''
                            = L~ (e.G e + |e'|^2 - 2 e.(z x e')) - L~''     (on |e| = 1)

and with e.G e = 3 cos^2 phi cos^2 theta - sin^2 phi, |e'|^2 = phi'^2 + cos^2 phi theta'^2 and
-2 e.(z x e') = 2 theta' cos^2 phi this is exactly the notes' formula above. Projecting
e'' = a - lambda e on the theta and phi directions gives the notes' two angle equations
(tests/test_spatial.py integrates those independently).

Jacobi integral at fixed length (L~' = 0): the Coriolis force does no work in the rotating
frame, so |rho'|^2/2 - rho.G rho/2 is constant, i.e. (divided by L~^2, plus 3/2)

    E3 = |e'|^2 / 2 + e_z^2 / 2 + (3/2)(1 - e_x^2)
       = (phi'^2 + theta'^2 cos^2 phi)/2 + sin^2(phi)/2 + (3/2)(1 - cos^2 phi cos^2 theta),

equal to the planar E at phi = 0. E3 < 3/2 keeps e_x^2 > 0: the tether never reaches the
local horizontal (theta = +-pi/2), a certain libration. E3 >= 3/2 is no certain spin: the
3-D hold is not integrable, so its outcome is watched over a finite hold.

Everything above :func:`simulate_spatial` takes and returns plain floats or numpy arrays.
"""

from __future__ import annotations

import math
from dataclasses import dataclass, field, fields
from typing import Any

import numpy as np
from scipy.integrate import solve_ivp

from tetherdyn.core import checks as _checks
from tetherdyn.core.laws import LengthLaw, make_law, start_impulse, stop_impulse
from tetherdyn.core.model import SEPARATRIX_ENERGY
from tetherdyn.core.slack import slack_intervals as _slack_intervals

from .trajectory import METHODS, SimulationResult
from .trajectory import _Phase as _PlanarPhase

#: Default hold of a 3-D run (nondimensional, 10 orbits; ended early at the first passage
#: of theta through +-pi/2). For E3 >= 3/2 the 3-D verdict is an observed passage, so the
#: hold must let slow near-separatrix motion show it. Measured (README): of 470 retrievals
#: to R = 10 from within 0.3 rad of the lower equilibrium and 0.3 rad out of plane, 3
#: (0.6 %) end "undetermined" with this hold, and a hold of 40 pi leaves the same 3 (they
#: librate: part of E3 is out-of-plane motion); of pure holds started with E3 uniform in
#: [3/2, 2), 17 % are undetermined after 20 pi and 10 % after 40 pi.
DEFAULT_HOLD_3D = 20.0 * math.pi
#: Rate (per unit tau) at which the Baumgarte term damps errors of |e| = 1 (module doc):
#: one orbital radian, slow enough to add no stiffness (k = 10 costs 50 % more steps).
CONSTRAINT_RATE = 1.0
#: A hold starting exactly at theta' = 0 is a turning point, not a change of sign: event
#: times within this (relative) distance of the hold's start are not counted.
_START_SLACK = 1e-12


# --------------------------------------------------------------------------- kinematics


def unit_vector(theta: Any, phi: Any) -> np.ndarray:
    """Tether unit vector e = (cos phi cos theta, cos phi sin theta, sin phi) (Hill frame)."""
    th, ph = np.asarray(theta, float), np.asarray(phi, float)
    return np.array([np.cos(ph) * np.cos(th), np.cos(ph) * np.sin(th), np.sin(ph)])


def unit_rate(theta: Any, phi: Any, theta_rate: Any, phi_rate: Any) -> np.ndarray:
    """de/dtau for the angles (rad) and their nondimensional rates."""
    th, ph = np.asarray(theta, float), np.asarray(phi, float)
    dth, dph = np.asarray(theta_rate, float), np.asarray(phi_rate, float)
    c, s, ct, st = np.cos(ph), np.sin(ph), np.cos(th), np.sin(th)
    return np.array([-s * ct * dph - c * st * dth, -s * st * dph + c * ct * dth, c * dph])


def angles(e: Any, w: Any) -> tuple[np.ndarray, np.ndarray, np.ndarray, np.ndarray]:
    """(theta, phi, theta', phi') from the unit vector ``e`` and its rate ``w`` (shape (3, ...)).

    theta = atan2(e_y, e_x) in (-pi, pi] (not unwrapped), phi = atan2(e_z, |e_xy|) in
    [-pi/2, pi/2]. theta' is infinite along the orbit normal (e_xy = 0), as the angle set is.
    """
    ex, ey, ez = (np.asarray(v, float) for v in e)
    wx, wy, wz = (np.asarray(v, float) for v in w)
    rho2 = ex * ex + ey * ey
    rho = np.sqrt(rho2)
    with np.errstate(divide="ignore", invalid="ignore"):
        theta_rate = (ex * wy - ey * wx) / rho2
        rho_rate = (ex * wx + ey * wy) / rho
        phi_rate = (rho * wz - ez * rho_rate) / (rho2 + ez * ez)
    return np.arctan2(ey, ex), np.arctan2(ez, rho), theta_rate, phi_rate


def energy3(e: Any, w: Any) -> np.ndarray:
    """Jacobi integral of the hold, E3 = |e'|^2/2 + e_z^2/2 + (3/2)(1 - e_x^2) (module doc)."""
    ex, _, ez = (np.asarray(v, float) for v in e)
    w = np.asarray(w, float)
    return 0.5 * np.sum(w * w, axis=0) + 0.5 * ez * ez + 1.5 * (1.0 - ex * ex)


def energy3_angles(theta: Any, phi: Any, theta_rate: Any, phi_rate: Any) -> np.ndarray:
    """E3 from the angles: (phi'^2 + theta'^2 cos^2 phi)/2 + sin^2 phi/2
    + (3/2)(1 - cos^2 phi cos^2 theta)."""
    th, ph = np.asarray(theta, float), np.asarray(phi, float)
    dth, dph = np.asarray(theta_rate, float), np.asarray(phi_rate, float)
    c2 = np.cos(ph) ** 2
    return (0.5 * (dph * dph + dth * dth * c2) + 0.5 * np.sin(ph) ** 2
            + 1.5 * (1.0 - c2 * np.cos(th) ** 2))


# --------------------------------------------------------------------------- dynamics


def unit_vector_accel(ex: float, ey: float, ez: float, wx: float, wy: float, wz: float,
                      k: float) -> tuple[float, float, float, float]:
    """(a_x, a_y, a_z, lambda) of the module docstring for e = (ex, ey, ez), e' = (wx, wy,
    wz) and L~'/L~ = k. Plain floats: :mod:`tetherdyn.maps.kernels3d` compiles this same function
    for the 3-D map."""
    ux, uy = k * ex + wx, k * ey + wy          # (L~'/L~) e + e', in-plane part
    ax = 3.0 * ex - 2.0 * k * wx + 2.0 * uy    # -2 z x u = (2 u_y, -2 u_x, 0)
    ay = -2.0 * k * wy - 2.0 * ux
    az = -ez - 2.0 * k * wz
    n2 = ex * ex + ey * ey + ez * ez
    kk = CONSTRAINT_RATE
    lam = (ex * ax + ey * ay + ez * az + wx * wx + wy * wy + wz * wz
           + 2.0 * kk * (ex * wx + ey * wy + ez * wz) + 0.5 * kk * kk * (n2 - 1.0)) / n2
    return ax, ay, az, lam


def _accel(y: Any, log_rate: float) -> tuple[float, float, float, float]:
    """:func:`unit_vector_accel` for the state y = (e, e')."""
    ex, ey, ez, wx, wy, wz = (float(v) for v in y)
    return unit_vector_accel(ex, ey, ez, wx, wy, wz, log_rate)


def rhs(y: Any, log_rate: float) -> list[float]:
    """d/dtau of y = (e_x, e_y, e_z, e_x', e_y', e_z') with L~'/L~ = ``log_rate``."""
    ax, ay, az, lam = _accel(y, log_rate)
    return [float(y[3]), float(y[4]), float(y[5]),
            ax - lam * float(y[0]), ay - lam * float(y[1]), az - lam * float(y[2])]


def tension3(y: Any, length: float, rate: float, accel: float) -> float:
    """Nondimensional tension T / (m_bar Omega^2 L_i) = L~ lambda - L~'' (module docstring)."""
    return length * _accel(y, rate / length)[3] - accel


# --------------------------------------------------------------------------- result


@dataclass(kw_only=True)
class SpatialResult:
    """Out-of-plane fields a 3-D run adds to
    :class:`~tetherdyn.dynamics.trajectory.SimulationResult`.

    Mixed into :class:`SpatialSimulationResult`; all zero for a planar run
    (phi0 = phi_rate0 = 0), whose every other number is the planar simulation's.
    """

    phi0: float = 0.0
    phi_rate0: float = 0.0
    phi_end: float = 0.0
    """phi at the end of the reel-in, rad."""
    phi_rate_end: float = 0.0
    """phi' at the end of the reel-in (nondimensional)."""
    phi_max: float = 0.0
    """max |phi| over the whole run (reel-in and hold), rad, from the turning points
    phi' = 0 found by root finding on the dense output and the ends of each phase."""
    out_of_plane_amplitude: float = 0.0
    """Amplitude of the out-of-plane libration after the reel-in, rad: max |phi| over the
    hold (turning points and the hold's ends). With no hold, the small-phi estimate
    sqrt(phi^2 + phi'^2 / w^2), w^2 = (theta' + 1)^2 + 3 cos^2 theta, at the reel's end."""
    out_of_plane_method: str = "planar"
    """How ``out_of_plane_amplitude`` was found: "hold maximum", "small-phi energy" or
    "planar" (phi identically 0)."""
    passages: int = 0
    """Passages of theta through +-pi/2 (e_x = 0) during the hold."""
    phi: np.ndarray | None = field(default=None, repr=False)
    phi_rate: np.ndarray | None = field(default=None, repr=False)

    SPATIAL_KEYS = ("phi0", "phi_rate0", "phi_end", "phi_rate_end", "phi_max",
                    "out_of_plane_amplitude", "out_of_plane_method", "passages")


@dataclass(kw_only=True)
class SpatialSimulationResult(SimulationResult, SpatialResult):
    """A :class:`~tetherdyn.dynamics.trajectory.SimulationResult` with the out-of-plane fields of
    :class:`SpatialResult`; what :func:`tetherdyn.simulate` returns. In a 3-D run
    ``energy`` is E3 and ``state`` may be "undetermined" (E3 >= 3/2 and no passage of
    theta through +-pi/2 within ``hold``)."""

    def summary(self) -> dict[str, Any]:
        out = SimulationResult.summary(self)
        out.update({k: getattr(self, k) for k in SpatialResult.SPATIAL_KEYS})
        return out


def _result_class() -> type:
    return SpatialSimulationResult


def with_plane_keys(planar: Any) -> Any:
    """The planar result ``planar`` with the 3-D fields filled with zeros (phi = 0)."""
    cls = _result_class()
    base = {f.name: getattr(planar, f.name) for f in fields(planar)}
    return cls(**base, phi=np.zeros_like(planar.theta), phi_rate=np.zeros_like(planar.theta))


# --------------------------------------------------------------------------- simulation


def is_spatial(phi0: Any, phi_rate0: Any) -> bool:
    """True when the start leaves the orbital plane (phi0 or phi_rate0 nonzero); checks both."""
    p = _checks.finite("phi0 (rad)", phi0)
    q = _checks.finite("phi_rate0 (nondimensional rate)", phi_rate0)
    return p != 0.0 or q != 0.0


class _Phase(_PlanarPhase):
    """The planar phase's length (the law, or the hold at 1/R) with the 3-D right-hand
    side and tension."""

    def fun(self, t: float, y: np.ndarray) -> list[float]:
        return rhs(y, self.log_rate(t))

    def tension(self, t: float, y: np.ndarray) -> float:
        return tension3(y, *self.values(t))


def _events(phase: _Phase, stop_at_passage: bool = False) -> list[Any]:
    """Tension zero, e_x = 0 (theta through +-pi/2; terminal if ``stop_at_passage``),
    phi' = 0 (e_z' = 0), theta' = 0."""
    def slack(t: float, y: np.ndarray) -> float:
        return phase.tension(t, y)

    def horizontal(t: float, y: np.ndarray) -> float:
        return float(y[0])

    def phi_turn(t: float, y: np.ndarray) -> float:
        return float(y[5])

    def theta_turn(t: float, y: np.ndarray) -> float:
        return float(y[0] * y[4] - y[1] * y[3])

    horizontal.terminal = stop_at_passage  # type: ignore[attr-defined]
    return [slack, horizontal, phi_turn, theta_turn]


def _abs_phi(y: np.ndarray) -> np.ndarray:
    y = np.atleast_2d(np.asarray(y, float))
    return np.abs(np.arctan2(y[..., 2], np.hypot(y[..., 0], y[..., 1])))


def simulate_spatial(
    c: float,
    ratio: float,
    theta0: float,
    omega0: float = 0.0,
    phi0: float = 0.0,
    phi_rate0: float = 0.0,
    *,
    hold: float | None = None,
    stop_at_passage: bool | None = None,
    law: str | LengthLaw = "exponential",
    rtol: float = 1e-10,
    atol: float = 1e-12,
    method: str = "DOP853",
    samples_per_unit: float = 20.0,
    stop_ramp: float = 0.0,
) -> Any:
    """Reel in from (theta0, omega0, phi0, phi_rate0) in 3-D, then hold for ``hold``.

    Parameters as :func:`tetherdyn.simulate`, plus ``phi0`` (rad, out of the orbital plane,
    positive toward the orbit normal) and ``phi_rate0`` (d phi / d tau). ``hold`` None
    means :data:`DEFAULT_HOLD_3D`, ended early at the first passage of theta through
    +-pi/2 (the verdict is then known: a fast spin would otherwise cost seconds);
    ``stop_at_passage`` (default: only for the default hold) chooses that explicitly. The
    result's ``hold`` is the hold simulated. Runs even at phi0 = phi_rate0 = 0 (then it agrees with
    the planar integrator to the tolerance, not bit for bit; :func:`tetherdyn.simulate`
    dispatches such calls to the planar code).

    Returns
    -------
    A ``SpatialSimulationResult``: every planar field, with ``energy`` = E3 at the end of the
    reel-in, ``state`` "oscillating" (E3 < 3/2, certain), "spinning" (E3 >= 3/2 and theta
    passed +-pi/2 during the reel-in or the hold) or "undetermined" (E3 >= 3/2 and no
    passage within the hold), ``amplitude`` = asin(sqrt(2 E3 / 3)) (a bound on the angle
    between the tether and the local vertical, in and out of plane, attained in the plane)
    when oscillating; plus the fields of :class:`SpatialResult`.
    """
    c, ratio, _ = _checks.reel_in(c, ratio)
    theta0 = _checks.finite("theta0 (rad)", theta0)
    omega0 = _checks.finite("omega0 (nondimensional rate)", omega0)
    phi0 = _checks.finite("phi0 (rad)", phi0)
    phi_rate0 = _checks.finite("phi_rate0 (nondimensional rate)", phi_rate0)
    if abs(phi0) > 0.5 * math.pi:
        raise ValueError(f"phi0 must be in [-pi/2, pi/2] (the angle out of the orbital "
                         f"plane), got {phi0!r}")
    if stop_at_passage is None:
        stop_at_passage = hold is None
    hold = DEFAULT_HOLD_3D if hold is None else _checks.nonnegative(
        "hold (nondimensional duration)", hold)
    rtol = _checks.positive("rtol", rtol)
    atol = _checks.positive("atol", atol)
    method = _checks.choice("method", method, METHODS)
    samples_per_unit = _checks.positive("samples_per_unit", samples_per_unit)
    if not isinstance(law, str) and stop_ramp:
        raise ValueError("stop_ramp applies to the built-in laws; a law object defines its "
                         "own stop")
    the_law = make_law(law, c, ratio, stop_ramp)
    tau_r = float(the_law.duration)
    y0 = np.concatenate([unit_vector(theta0, phi0), unit_rate(theta0, phi0, omega0,
                                                              phi_rate0)])
    reel, held = _Phase(the_law, 1.0 / ratio), _Phase(None, 1.0 / ratio)

    runs, nfev, crossings = [], 0, []
    status, message = 0, "reel-in completed"
    tumbled, passages, sign_changes = False, 0, 0
    turn_phi: list[float] = [float(_abs_phi(y0)[0])]
    hold_phi: list[float] = []
    y_end = y0
    for phase, t0, t1, tag in ((reel, 0.0, tau_r, 0), (held, tau_r, tau_r + hold, 1)):
        if t1 <= t0 or status != 0:
            continue
        sol = solve_ivp(phase.fun, (t0, t1), y_end, method=method, rtol=rtol, atol=atol,
                        dense_output=True, events=_events(phase, tag == 1 and
                                                          bool(stop_at_passage)))
        nfev += sol.nfev
        if sol.status < 0:
            status, message = -1, f"{('reel-in', 'hold')[tag]} integration failed: " \
                                  f"{sol.message}"
        crossings += list(sol.t_events[0])
        after = sol.t_events[1] > t0 + _START_SLACK * max(1.0, t0)
        turns = list(_abs_phi(sol.y_events[2]).ravel()) if sol.y_events[2].size else []
        ends = [float(_abs_phi(sol.y[:, 0])[0]), float(_abs_phi(sol.y[:, -1])[0])]
        turn_phi += turns + ends
        if tag == 0:
            tumbled = bool(np.any(after))
        else:
            passages = int(np.sum(after))
            hold_phi = turns + ends
            sign_changes = int(np.sum(sol.t_events[3] > t0 + _START_SLACK * max(1.0, t0)))
            if sol.status == 1:  # the terminal passage: spin seen, the verdict is known
                hold, t1 = float(sol.t[-1]) - t0, float(sol.t[-1])
                message += (f"; hold ended at the first passage of theta through +-pi/2, "
                            f"tau = {t1:.6g}")
            else:
                message += "; hold completed" if status == 0 else ""
        y_end = sol.y[:, -1] if tag == 0 else y_end
        runs.append((phase, sol, t0, t1 if tag == 0 else t0 + hold, tag))

    taus, ys, phases, lengths, tensions = [], [], [], [], []
    for phase, sol, t0, t1, tag in runs:
        n = max(2, math.ceil((t1 - t0) * samples_per_unit) + 1)
        t = np.linspace(t0, t1, n)
        y = sol.sol(t)
        vals = np.array([phase.values(float(ti)) for ti in t]).T
        taus.append(t)
        ys.append(y)
        phases.append(np.full(n, tag, dtype=np.int8))
        lengths.append(vals[0])
        tensions.append(np.array([tension3(y[:, i], *vals[:, i]) for i in range(n)]))
    if not runs:
        taus, ys = [np.array([0.0])], [y0.reshape(6, 1)]
        phases, lengths = [np.zeros(1, np.int8)], [np.ones(1)]
        tensions = [np.array([reel.tension(0.0, y0) if tau_r > 0 else
                              tension3(y0, 1.0, 0.0, 0.0)])]

    tau_all = np.concatenate(taus)
    y_all = np.concatenate(ys, axis=1)
    t_all = np.concatenate(tensions)
    theta, phi, theta_rate, phi_rate = angles(y_all[:3], y_all[3:])
    theta = np.unwrap(theta)
    theta += 2.0 * math.pi * round((theta0 - theta[0]) / (2.0 * math.pi))
    i_end = int(np.searchsorted(tau_all, tau_r, side="right")) - 1 if runs and tau_r > 0 \
        else 0
    th_end, ph_end, dth_end, dph_end = (float(v) for v in angles(y_end[:3], y_end[3:]))
    th_end += 2.0 * math.pi * round((float(theta[i_end]) - th_end) / (2.0 * math.pi))
    e_end = float(energy3(y_end[:3], y_end[3:]))
    oscillating = e_end < SEPARATRIX_ENERGY
    if oscillating:
        state = "oscillating"
    elif tumbled or passages:
        state = "spinning"
    else:
        state = "undetermined"
    if hold > 0.0 and hold_phi:
        oop, how = max(hold_phi), "hold maximum"
    else:
        w2 = (dth_end + 1.0) ** 2 + 3.0 * math.cos(th_end) ** 2
        oop, how = math.sqrt(ph_end**2 + dph_end**2 / w2), "small-phi energy"

    i_min = int(np.argmin(t_all))
    first = runs[0][0] if runs else reel
    slack_start = first.tension(0.0, y0) <= 0.0
    intervals = _slack_intervals(0.0, float(tau_all[-1]), crossings, slack_start)
    j_start, j_stop = start_impulse(the_law), stop_impulse(the_law)
    return _result_class()(
        c=c, ratio=ratio, theta0=theta0, omega0=omega0, law=the_law.name, hold=hold,
        tau_reel=tau_r, theta_end=th_end, omega_end=dth_end, energy=e_end, state=state,
        direction=1 if state == "spinning" and dth_end > 0 else (
            -1 if state == "spinning" else 0),
        amplitude=float(math.asin(math.sqrt(2.0 * e_end / 3.0))) if oscillating else None,
        state_sign_change=(None if hold == 0.0 else
                           ("oscillating" if sign_changes > 0 else "spinning")),
        sign_changes=sign_changes,
        tension_min=float(t_all[i_min]), tension_min_tau=float(tau_all[i_min]),
        tension_max=float(np.max(t_all)),
        slack=bool(intervals) or float(t_all[i_min]) <= 0.0,
        slack_intervals=intervals, tumbled=tumbled,
        stop_ramp=float(getattr(the_law, "stop_ramp", 0.0)), start_impulse=j_start,
        stop_impulse=j_stop, stop_slack=j_stop < 0.0, start_slack=j_start < 0.0,
        nfev=int(nfev), status=status, message=message, rtol=rtol, atol=atol, method=method,
        tau=tau_all, theta=theta, omega=theta_rate, length=np.concatenate(lengths),
        tension=t_all, phase=np.concatenate(phases),
        phi0=phi0, phi_rate0=phi_rate0, phi_end=ph_end, phi_rate_end=dph_end,
        phi_max=float(max(turn_phi)), out_of_plane_amplitude=float(oop), out_of_plane_method=how,
        passages=passages, phi=phi, phi_rate=phi_rate,
    )


# --------------------------------------------------------------------------- amplification


#: Start of the amplification study: 1 deg out of plane (small: the linear regime).
AMPLIFICATION_PHI0 = math.radians(1.0)
#: Hold over which the amplitude is measured: pi, about one out-of-plane period
#: 2 pi / sqrt(1 + 3 cos^2 theta) (between pi and 1.3 pi during the in-plane libration).
AMPLIFICATION_HOLD = math.pi


@dataclass
class Amplification:
    """Out-of-plane amplification over a (c~, R) grid: starts at rest on the lower
    equilibrium (theta0 = x1*(c~)) with phi0 out of plane, phi'0 = 0."""

    c: np.ndarray
    ratio: np.ndarray
    phi0: float
    hold: float
    factor: np.ndarray
    """out_of_plane_amplitude / phi0, shape (c, ratio); NaN where the run spins."""
    state: np.ndarray
    """The 3-D verdict of each run (str array)."""
    linear: np.ndarray
    """The linearisation's envelope growth exp(c~ tau_r) = R, shape (c, ratio)."""


def amplification(c_values: Any, ratios: Any, *, phi0: float = AMPLIFICATION_PHI0,
                  hold: float = AMPLIFICATION_HOLD, law: str = "exponential") -> Amplification:
    """Measure the amplification of a small out-of-plane start over the reel-in.

    Each run starts at rest on the lower equilibrium x1* = asin(4 c~/3)/2 of its c~
    (0 < c~ < 3/4), phi0 out of plane, and reels in to R (> 1); the factor is the
    out-of-plane amplitude over the following ``hold`` (max |phi|) divided by phi0.
    """
    cs = _checks.finite_array("c", c_values)
    rs = _checks.finite_array("ratios", ratios)
    if np.any(cs <= 0.0) or np.any(cs >= 0.75):
        raise ValueError("c must be in (0, 3/4): the lower equilibrium exists there")
    if np.any(rs <= 1.0):
        raise ValueError("ratios must be > 1 (retrievals)")
    phi0 = _checks.positive("phi0 (rad)", phi0)
    factor = np.full((cs.size, rs.size), np.nan)
    state = np.empty((cs.size, rs.size), dtype=object)
    for i, c in enumerate(cs):
        x1 = 0.5 * math.asin(4.0 * float(c) / 3.0)
        for j, r in enumerate(rs):
            res = simulate_spatial(float(c), float(r), x1, 0.0, phi0, 0.0, hold=hold,
                                   law=law, samples_per_unit=2.0)
            state[i, j] = res.state
            if res.state != "spinning":
                factor[i, j] = res.out_of_plane_amplitude / phi0
    return Amplification(c=cs, ratio=rs, phi0=phi0, hold=hold, factor=factor,
                         state=state.astype(str), linear=np.broadcast_to(rs, factor.shape))
