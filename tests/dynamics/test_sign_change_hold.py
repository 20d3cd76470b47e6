"""The sign-change criterion needs a hold longer than half a libration period (issue 10)."""

from __future__ import annotations

import math

import numpy as np
import pytest
from click.testing import CliRunner
from scipy.integrate import solve_ivp

from tetherdyn.cli import cli
from tetherdyn.core.model import HALF_PERIOD_MIN, libration_period, sign_change_reach


def _half_period(amp):
    """Time from the turning point theta = amp to the next one, by own integration."""
    def f(t, y):
        return [y[1], -1.5 * math.sin(2 * y[0])]

    def turn(t, y):
        return y[1]
    turn.direction = 1.0  # theta' rises back through 0 at the far turning point
    turn.terminal = True
    sol = solve_ivp(f, (0, 100), [amp, 0.0], method="DOP853", rtol=1e-12, atol=1e-14,
                    events=turn)
    return float(sol.t_events[0][0])


@pytest.mark.parametrize("amp", [1e-3, 0.3, 0.8, 1.3, 1.5])
def test_libration_period_against_own_pendulum_integration(amp):
    assert 0.5 * float(libration_period(amp)) == pytest.approx(_half_period(amp), rel=1e-9)


def test_reach_is_the_amplitude_whose_half_period_is_the_hold():
    for hold in (2.0, 3.0, 6.0):
        a = sign_change_reach(hold)
        assert _half_period(a) == pytest.approx(hold, rel=1e-8)
    assert sign_change_reach(0.5 * HALF_PERIOD_MIN) == 0.0
    assert HALF_PERIOD_MIN == pytest.approx(0.5 * 2 * math.pi / math.sqrt(3), rel=1e-15)


def test_cli_refuses_a_hold_no_libration_fits_and_warns_on_a_short_one(tmp_path):
    runner = CliRunner()
    base = ["map", "--ratio", "10", "--c-points", "4", "--theta0-points", "4",
            "--criterion", "sign-change", "--quiet"]
    r = runner.invoke(cli, [*base, "--hold", "1", "--out", str(tmp_path / "a.nc")])
    assert r.exit_code == 2 and "shorter than half the shortest libration" in r.stderr
    assert not (tmp_path / "a.nc").exists()
    r = runner.invoke(cli, [*base, "--hold", "3", "--out", str(tmp_path / "b.nc")])
    assert r.exit_code == 0
    assert "warning:" in r.stderr and "72.0 deg" in r.stderr
    r = runner.invoke(cli, [*base, "--out", str(tmp_path / "c.nc")])  # default hold 40
    assert r.exit_code == 0 and "warning" not in r.stderr
    assert np.isfinite(sign_change_reach(40.0))
