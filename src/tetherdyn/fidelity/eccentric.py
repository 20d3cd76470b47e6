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
"""

from __future__ import annotations

import math

import numpy as np
from scipy.integrate import solve_ivp

from tetherdyn import limits, scaling

from .common import Manoeuvre, SILength, Trajectory, hold_state


def simulate_eccentric(m: Manoeuvre, *, rtol: float = 1e-12,
                       samples_per_unit: float = 20.0,
                       max_steps: float | None = limits.VALIDATE_MAX_STEPS) -> Trajectory:
    """Run the reduced model on the elliptic orbit of ``m``, starting at perigee.

    ``max_steps`` caps the DOP853 steps (None: no cap); a run past it is a ValueError.
    """
    max_steps = limits.check_cap("max_steps", max_steps)
    e = m.eccentricity
    p = m.semi_major * (1.0 - e * e)
    n_p = math.sqrt(scaling.MU_EARTH / p**3)
    length = SILength(m)
    t_r = m.t_reel
    t_end = t_r + m.hold / m.omega

    def f(nu: float, s: np.ndarray) -> list[float]:
        th, dth, t = s
        k = 1.0 + e * math.cos(nu)
        L, Ld, _ = length(t)
        lr = (Ld / L) / (n_p * k * k)
        ddth = (2.0 * e * math.sin(nu) * (1.0 + dth) - 2.0 * lr * k * (1.0 + dth)
                - 3.0 * math.sin(th) * math.cos(th)) / k
        return [dth, ddth, 1.0 / (n_p * k * k)]

    # theta' in nu from the nondimensional rate: theta_dot = omega0 Omega0 = theta' nu_dot
    s0 = [m.theta0, m.omega0 * m.omega / n_p, 0.0]
    budget = limits.Budget("the eccentric reduced model", max_steps, "DOP853",
                           t_end * m.omega)
    pieces, nfev, nu0 = [], 0, 0.0
    for stop in (t_r, t_end):
        def reach(nu: float, s: np.ndarray, stop: float = stop) -> float:
            return s[2] - stop

        reach.terminal = True  # type: ignore[attr-defined]
        span = (stop - s0[2]) * n_p * 4.0 / (1.0 - e) ** 2 + 1.0  # an upper bound in nu
        sol = solve_ivp(budget.wrap(f), (nu0, nu0 + span), s0, method="DOP853", rtol=rtol,
                        atol=[1e-14, 1e-14, 1e-9], dense_output=True, events=[reach])
        nfev += sol.nfev
        nu_end = float(sol.t_events[0][0]) if len(sol.t_events[0]) else float(sol.t[-1])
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
    tau = t * m.omega
    tau_r = t_r * m.omega
    i = int(np.argmin(np.abs(tau - tau_r)))
    omega = theta_dot / m.omega
    return Trajectory(model=f"reduced, e = {e:g}", tau=tau, theta=theta, omega=omega,
                      tension=tens, tau_reel=tau_r, theta_end=float(theta[i]),
                      omega_end=float(omega[i]), state=hold_state(tau, theta, tau_r),
                      tension_max=float(np.max(tens)), nfev=nfev, extra={"nu": nu})
