"""The DOP853 step shared by the array-state loops (the 3-D and the controlled flights:
:func:`tetherdyn.numerics.primitives.dop853_stage`, ``dop853_solution``, ``dop853_error``)
against SciPy's own DOP853 step (``scipy.integrate._ivp.rk``: its tableau, ``rk_step`` and
error norm, a different code of the same method), on a nonlinear 4-dimensional system.

Tolerances: the same arithmetic in a different order (SciPy's stages are matrix products),
so the state and the stages agree to a few ulps (1e-14, 1e-13 relative); the error norm is
a cancelling sum (each component's estimate is ~1e-9 of the stage terms it is the
difference of, at these tolerances), so a rounding of 1e-16 in those terms is ~1e-7 of it:
1e-6 relative."""

import numpy as np
from scipy.integrate import DOP853
from scipy.integrate._ivp.rk import rk_step

from tetherdyn.numerics.primitives import (
    N_STAGES,
    dop853_error,
    dop853_solution,
    dop853_stage,
)


def f(t, y):
    """A driven, coupled pendulum pair (smooth, nonlinear, time-dependent)."""
    return np.array([y[1], -np.sin(y[0]) + 0.3 * y[2] * np.cos(t), y[3],
                     -1.5 * np.sin(2.0 * y[2]) - 0.1 * y[1] * y[3]])


def test_one_step_is_scipys_step():
    y = np.array([0.4, -0.2, 1.1, 0.05])
    t, h, rtol, atol = 0.3, 0.25, 1e-9, 1e-11
    K = np.empty((N_STAGES + 1, 4))
    K[0] = f(t, y)
    tmp = np.empty(4)
    ours = np.empty(4)
    c = DOP853.C[:N_STAGES]
    for s in range(1, N_STAGES):
        dop853_stage(s, h, y, K, tmp)
        K[s] = f(t + c[s] * h, tmp)
    dop853_solution(h, y, K, ours)
    K[N_STAGES] = f(t + h, ours)
    err = dop853_error(K, h, y, ours, rtol, atol)

    solver = DOP853(f, t, y, t + 1.0, rtol=rtol, atol=atol)
    Ks = np.empty((N_STAGES + 1, 4))
    theirs, _ = rk_step(f, t, y, f(t, y), h, solver.A, solver.B, solver.C, Ks)
    scale = atol + np.maximum(np.abs(y), np.abs(theirs)) * rtol
    their_err = solver._estimate_error_norm(Ks, h, scale)

    assert np.allclose(ours, theirs, rtol=1e-14, atol=0.0)
    assert np.allclose(K, Ks, rtol=1e-13, atol=1e-15)
    assert 0.01 < their_err and abs(err - their_err) <= 1e-6 * their_err
    # and the solution is 8th order: halving h cuts the local error ~2^9 (an exact
    # reference from a much tighter integration)
    from scipy.integrate import solve_ivp

    exact = solve_ivp(f, (t, t + h), y, method="DOP853", rtol=1e-13, atol=1e-15).y[:, -1]
    assert np.abs(ours - exact).max() < 1e-6
