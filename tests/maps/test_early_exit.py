"""The fast pass's early exit ("certainly spinning") against an independent reference.

Issue 10 (1): the old rule stopped a cell once E > 2.05 whatever the sign of c~; during a
deployment E can fall back below 3/2, so deployment maps were wrong (1,913 of 3,600 cells at
R = 0.2, omega0 = -2.5). The reference here is scipy's DOP853 on this file's own right-hand
side, integrated to the end of the reel-in with no early exit.
"""

from __future__ import annotations

import math

import numpy as np
import pytest
from scipy.integrate import solve_ivp

import tetherdyn as td

#: Cells whose reference E is this close to 3/2 are left out: their class is decided by
#: digits beyond both integrators' tolerances (map fast pass ~1e-7 after the accuracy pass).
SEPARATRIX_GUARD = 1e-6


def _rhs_exponential(c):
    def f(t, y):
        return [y[1], 2.0 * c * (1.0 + y[1]) - 1.5 * math.sin(2.0 * y[0])]
    return f


def _reference_row(theta0, omega0, c, ratio):
    """(E at the end of the reel-in, max E during it, theta' at the end) of every theta0 of
    one c~ row, no early exit: one DOP853 solve of the row's cells stacked (they share
    tau_r), ~10 x faster than one solve a cell. scipy's error norm is the RMS over the
    components, so rtol / sqrt(cells) keeps each cell within the per-cell rtol 1e-11."""
    theta0 = np.asarray(theta0, float)
    n = theta0.size
    tau_r = math.log(ratio) / c

    def f(t, y):
        x1, x2 = y[:n], y[n:]
        return np.concatenate([x2, 2.0 * c * (1.0 + x2) - 1.5 * np.sin(2.0 * x1)])

    y0 = np.concatenate([theta0, np.full(n, float(omega0))])
    sol = solve_ivp(f, (0.0, tau_r), y0, method="DOP853", rtol=1e-11 / math.sqrt(n),
                    atol=1e-13 / math.sqrt(n), dense_output=True)
    t = np.linspace(0.0, tau_r, 400)
    dense = sol.sol(t)
    x1, x2 = dense[:n], dense[n:]
    e_max = (0.5 * x2**2 + 1.5 * np.sin(x1) ** 2).max(axis=1)
    x1e, x2e = sol.y[:n, -1], sol.y[n:, -1]
    return 0.5 * x2e**2 + 1.5 * np.sin(x1e) ** 2, e_max, x2e


def _check_map_against_reference(ratio, omega0, c, theta0):
    ds = td.retrieval_map(theta0, c, ratio, omega0)
    state = ds["state"].values
    wrong, fell_back, compared = 0, 0, 0
    for i, ci in enumerate(c):
        row = _reference_row(theta0, omega0, float(ci), ratio)
        for j, (e_end, e_max, x2e) in enumerate(zip(*row, strict=True)):
            if abs(e_end - 1.5) < SEPARATRIX_GUARD:
                continue
            compared += 1
            want = 0 if e_end < 1.5 else (1 if x2e > 0 else 2)
            wrong += int(state[i, j] != want)
            fell_back += int(e_max > 2.1 and e_end < 1.5)
    return wrong, fell_back, compared


@pytest.mark.parametrize("omega0", [-2.5, -1.0, 1.5])
def test_deployment_maps_match_reference_cell_for_cell(omega0):
    # R = 0.2 deploys (c~ < 0); a coarse version of the audit's 60 x 60 grid.
    c = np.linspace(-0.75, -0.05, 7)
    theta0 = np.linspace(-math.pi / 2, math.pi / 2, 13)
    wrong, fell_back, compared = _check_map_against_reference(0.2, omega0, c, theta0)
    assert compared >= 85
    assert wrong == 0
    if omega0 == -2.5:
        # The case the old rule got wrong: E passes 2.1 during the reel and ends below 3/2.
        assert fell_back > 0


#: 6 x 7 cells by default (the scipy reference is the cost), the former 6 x 13 in the slow run
@pytest.mark.parametrize("n_theta", [7, pytest.param(13, marks=pytest.mark.slow)])
@pytest.mark.parametrize("omega0", [-1.2, 0.8])
def test_retrieval_maps_with_initial_rate_match_reference(omega0, n_theta):
    c = np.linspace(0.15, 0.75, 6)
    theta0 = np.linspace(-math.pi / 2, math.pi / 2, n_theta)
    wrong, fell_back, compared = _check_map_against_reference(10.0, omega0, c, theta0)
    assert compared >= c.size * n_theta - 6  # at most 6 cells at the separatrix left out
    assert wrong == 0
    assert fell_back == 0  # the exact rule: under retrieval, E > 2 never returns below 3/2


def test_spin_exit_rule_is_exact_and_in_one_place():
    # Retrieval (the tether only shortens): certain once E > 2; deployment: never.
    assert td.core.model.spin_exit_energy(True) == 2.0
    assert td.core.model.spin_exit_energy(False) == math.inf
    # dE/dtau = -2 (L'/L) x2 (1 + x2) against a finite difference of E along a reference
    # trajectory (independent of the model's formula).
    c = -0.3
    sol = solve_ivp(_rhs_exponential(c), (0.0, 3.0), [0.4, -1.7], method="DOP853",
                    rtol=1e-12, atol=1e-14, dense_output=True)
    t = np.linspace(0.5, 2.5, 9)
    h = 1e-5
    e = [0.5 * y[1] ** 2 + 1.5 * np.sin(y[0]) ** 2 for y in (sol.sol(t + h), sol.sol(t - h))]
    fd = (e[0] - e[1]) / (2 * h)
    x2 = sol.sol(t)[1]
    np.testing.assert_allclose(td.core.model.energy_rate(x2, -c), fd, rtol=1e-6, atol=1e-8)


@pytest.mark.slow
@pytest.mark.parametrize("omega0", [-2.5, 1.5])
def test_audit_grid_deployment_cell_for_cell(omega0):
    # The audit's own command: map --ratio 0.2 --omega0 W --c-points 60 --theta0-points 60.
    c = np.linspace(-0.75, 0.0, 61)[:-1]
    theta0 = np.linspace(-math.pi / 2, math.pi / 2, 60)
    wrong, _, compared = _check_map_against_reference(0.2, omega0, c, theta0)
    assert compared > 3500
    assert wrong == 0
