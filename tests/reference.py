"""Independent reference: scipy's DOP853 on the nondimensional equations, one cell at a time.

Written from model notes section 2 directly, sharing no code with the package. A terminal
event at E = 2.5 ends a trajectory that is certainly spinning (notes section 4: once E >= 2,
|x2| >= 1 and dE/dtau = 2 c x2 (1 + x2) >= 0 during a retrieval, so E never returns below
3/2); it changes no verdict and saves hours on spinning cells at small c~.
"""

import math

import numpy as np
from scipy.integrate import solve_ivp


def reference_energy(c, ratio, theta0, omega0=0.0, law="exponential", rtol=1e-12,
                     atol=1e-13):
    tau_r = math.log(ratio) / c
    if law not in ("exponential", "uniform"):
        raise ValueError(f"the reference knows the exponential and uniform laws, not {law!r}")
    if law == "exponential":
        def log_rate(t):
            return -c
    else:
        slope = -(1.0 - 1.0 / ratio) / tau_r

        def log_rate(t):
            return slope / (1.0 + slope * t)

    def f(t, y):
        return [y[1], -2.0 * log_rate(t) * (1.0 + y[1]) - 1.5 * math.sin(2.0 * y[0])]

    def spin(t, y):
        return 0.5 * y[1] ** 2 + 1.5 * math.sin(y[0]) ** 2 - 2.5

    spin.terminal = True
    spin.direction = 1
    sol = solve_ivp(f, (0.0, tau_r), [theta0, omega0], method="DOP853", rtol=rtol,
                    atol=atol, events=[spin])
    th, om = sol.y[:, -1]
    energy = 0.5 * om**2 + 1.5 * math.sin(th) ** 2
    state = 0 if energy < 1.5 else (1 if om > 0 else 2)
    return energy, state, bool(sol.status == 1)


def reference_states(c_values, theta_values, ratio, **kw):
    out = np.empty((len(c_values), len(theta_values)))
    states = np.empty(out.shape, np.int8)
    stopped = np.empty(out.shape, bool)
    for i, c in enumerate(c_values):
        for j, th in enumerate(theta_values):
            out[i, j], states[i, j], stopped[i, j] = reference_energy(c, ratio, th, **kw)
    return out, states, stopped


def hill_rhs_3d(k):
    """The 3-D dumbbell's e'' in the Hill frame (e the tether's unit vector, x radial, z the
    orbit normal; k = L~'/L~, -c~ for the exponential law), with |e| = 1 held by its
    multiplier: written from model notes section 9 (out of the orbital plane), sharing no code with
    the package (which integrates a splitting on the sphere and its own compiled DOP853)."""
    g = np.array([3.0, 0.0, -1.0])

    def f(t, y):
        e, w = y[:3], y[3:]
        zw = np.array([-w[1], w[0], 0.0])
        ze = np.array([-e[1], e[0], 0.0])
        acc = g * e - 2 * k * w - 2 * (k * ze + zw)
        lam = e @ (g * e) - 2 * e @ zw + w @ w
        return np.concatenate([w, acc - lam * e])
    return f
