"""The reduced libration equation on an elliptic orbit, with reel-in, in true anomaly nu.

For theta measured from the local vertical and ' = d/dnu (Modi & Misra's classical form,
plus the reel-in term; derived from phi'' = -2 (L_dot/L) phi_dot - 3 (mu/r^3) sin theta cos
theta with phi = nu + theta and Kepler's nu_dot = n_p k^2, k = 1 + e cos nu,
n_p = sqrt(mu / p^3)):

    k theta'' - 2 e sin nu (1 + theta') + 2 (L'/L) k (1 + theta') + 3 sin theta cos theta = 0

with L'/L = (L_dot/L) / (n_p k^2). Time t is integrated alongside (dt/dnu = 1/(n_p k^2)) to
drive the length law and end the reel-in at t_r. For e = 0, nu = Omega t and this is the
circular model's equation exactly. Tension from the radial equation:
T = m_bar (L [(nu_dot + theta_dot)^2 - (mu/r^3)(1 - 3 cos^2 theta)] - L_ddot).

Convention on the elliptic orbit (the same in every model of :mod:`tetherdyn.fidelity`):

- the reel-in starts at t = 0 with the centre of mass at perigee (nu = 0);
- tau = n t, with n = Omega0 = sqrt(mu / a^3) the orbit's *mean* motion, so that one orbit is
  tau = 2 pi whatever e is; c~ = c / n, tau_r = ln(R) / c~ and the hold are in this tau;
- ``omega0`` = d theta / d tau at the start = theta_dot(0) / n, theta measured from the
  local vertical (the rate relative to the rotating radial line, not an inertial rate).

The equation above is in nu, so the start converts the rate with the true anomaly's rate at
perigee, nu_dot(0) = n_p (1 + e)^2 = n (1 + e)^2 / (1 - e^2)^(3/2):

    d theta / d nu (0) = theta_dot(0) / nu_dot(0) = omega0 n / nu_dot(0)
                       = omega0 (1 - e)^(3/2) / (1 + e)^(1/2).
"""

from __future__ import annotations

import math

import numpy as np

from tetherdyn.core import limits, scaling
from tetherdyn.core.slack import Dense, merge, scan

from .manoeuvre import Manoeuvre, SILength
from .runs import Trajectory, hold_state, rigid_slack


def simulate_eccentric(m: Manoeuvre, *, rtol: float = 1e-12,
                       samples_per_unit: float = limits.SAMPLES_PER_UNIT,
                       max_steps: float | None = limits.VALIDATE_MAX_STEPS) -> Trajectory:
    """Run the reduced model on the elliptic orbit of ``m``, starting at perigee.

    ``m.omega0`` is d theta / d tau at perigee with tau = n t (n the mean motion); see the
    module docstring for the convention and its conversion to d theta / d nu.

    Parameters
    ----------
    m : Manoeuvre
        The manoeuvre (its eccentricity).
    rtol : float
        DOP853 relative tolerance.
    samples_per_unit : float
        Samples per unit tau.
    max_steps : float or None
        Cap on the DOP853 steps (None: no cap); a run past it is a ValueError.

    Returns
    -------
    Trajectory
        tau = n t, theta (rad) from the local vertical, tension (N).

    Examples
    --------
    >>> from dataclasses import replace
    >>> from tetherdyn.fidelity import Manoeuvre
    >>> m = Manoeuvre(altitude=300e3, mass_a=1e5, mass_b=500.0, length_initial=20e3,
    ...               ratio=2.0, c=0.5, theta0=0.1, hold=0.5)
    >>> r = simulate_eccentric(replace(m, eccentricity=0.01))
    >>> r.state, round(r.theta_end, 4)
    ('oscillating', 0.8228)
    """
    from scipy.integrate import solve_ivp  # lazily: scipy is most of the import time

    max_steps = limits.check_cap("max_steps", max_steps)
    e = m.eccentricity
    p = m.semi_major * (1.0 - e * e)
    n_p = math.sqrt(scaling.MU_EARTH / p**3)
    length = SILength(m)
    t_r = m.t_reel
    t_end = t_r + m.hold / m.orbit_rate

    def f(nu: float, s: np.ndarray) -> list[float]:
        th, dth, t = s
        k = 1.0 + e * math.cos(nu)
        L, Ld, _ = length(t)
        lr = (Ld / L) / (n_p * k * k)
        ddth = (2.0 * e * math.sin(nu) * (1.0 + dth) - 2.0 * lr * k * (1.0 + dth)
                - 3.0 * math.sin(th) * math.cos(th)) / k
        return [dth, ddth, 1.0 / (n_p * k * k)]

    # theta' in nu from the nondimensional rate: theta_dot = omega0 n = (d theta/d nu) nu_dot,
    # with nu_dot = n_p (1 + e cos nu)^2 = n_p (1 + e)^2 at the perigee start
    s0 = [m.theta0, m.omega0 * m.orbit_rate / (n_p * (1.0 + e) ** 2), 0.0]
    budget = limits.Budget("the eccentric reduced model", max_steps, "DOP853",
                           t_end * m.orbit_rate)
    pieces, nfev, nu0, sols = [], 0, 0.0, []
    for stop in (t_r, t_end):
        def reach(nu: float, s: np.ndarray, stop: float = stop) -> float:
            return s[2] - stop

        reach.terminal = True  # type: ignore[attr-defined]
        span = (stop - s0[2]) * n_p * 4.0 / (1.0 - e) ** 2 + 1.0  # an upper bound in nu
        sol = solve_ivp(budget.wrap(f), (nu0, nu0 + span), s0, method="DOP853", rtol=rtol,
                        atol=[1e-14, 1e-14, 1e-9], dense_output=True, events=[reach])
        nfev += sol.nfev
        nu_end = float(sol.t_events[0][0]) if len(sol.t_events[0]) else float(sol.t[-1])
        sols.append((sol, stop == t_r))
        density = min(samples_per_unit, limits.MAX_SERIES_SAMPLES / max(1.0, nu_end - nu0))
        n = max(2, math.ceil((nu_end - nu0) * density) + 1)
        nus = np.linspace(nu0, nu_end, n)
        pieces.append((nus, sol.sol(nus)))
        s0 = list(sol.sol(nu_end))
        s0[2] = stop
        nu0 = nu_end
        if stop >= t_end:
            break
    nu = np.concatenate([pieces[0][0]] + [pc[0][1:] for pc in pieces[1:]])
    s = np.concatenate([pieces[0][1]] + [pc[1][:, 1:] for pc in pieces[1:]], axis=1)
    k = 1.0 + e * np.cos(nu)
    nu_dot = n_p * k * k
    theta, t = s[0], s[2]
    theta_dot = s[1] * nu_dot
    mu_r3 = n_p**2 * k**3
    lengths = np.array([length(x) for x in t])
    tens = m.m_bar * (lengths[:, 0] * ((nu_dot + theta_dot) ** 2
                                       - mu_r3 * (1.0 - 3.0 * np.cos(theta) ** 2))
                      - lengths[:, 2])
    tau = t * m.orbit_rate
    tau_r = t_r * m.orbit_rate
    i = int(np.argmin(np.abs(tau - tau_r)))
    theta_rate = theta_dot / m.orbit_rate
    ext = _tension_scan(m, sols, n_p, length)
    slack, stop_slack = rigid_slack(m, bool(ext.intervals))
    return Trajectory(model=f"reduced, e = {e:g}", tau=tau, theta=theta, omega=theta_rate,
                      tension=tens, tau_reel=tau_r, theta_end=float(theta[i]),
                      omega_end=float(theta_rate[i]), state=hold_state(tau, theta, tau_r),
                      slack_intervals=ext.intervals, tension_max=ext.maximum,
                      tension_min=ext.minimum, tension_min_tau=ext.minimum_t, nfev=nfev,
                      extra={"nu": nu}, slack=slack, stop_slack=stop_slack)


def _tension_scan(m: Manoeuvre, sols: list, n_p: float, length: SILength):
    """Exact tension extremes (N) and slack intervals on the dense output in nu, with the
    times converted to tau through the integrated t(nu)."""
    e = m.eccentricity
    parts = []
    for sol, reel in sols:
        dense = Dense(sol.sol)

        def fun(nu: np.ndarray, dense: Dense = dense, reel: bool = reel) -> np.ndarray:
            s = dense(nu)
            k = 1.0 + e * np.cos(nu)
            nu_dot = n_p * k * k
            ell, _, ell_dd = length.arrays(s[2], reel)
            return m.m_bar * (ell * ((nu_dot + s[1] * nu_dot) ** 2
                                     - n_p**2 * k**3 * (1.0 - 3.0 * np.cos(s[0]) ** 2))
                              - ell_dd)

        def to_tau(nu: float, dense: Dense = dense) -> float:
            return float(dense(np.array([nu]))[2, 0]) * m.orbit_rate

        part = scan(fun, sol.t)
        part.intervals = [(to_tau(a), to_tau(b)) for a, b in part.intervals]
        part.minimum_t, part.maximum_t = to_tau(part.minimum_t), to_tau(part.maximum_t)
        parts.append(part)
    return merge(parts)

