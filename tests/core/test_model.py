"""Model functions and unit conversions against hand-computed values."""

import math

import numpy as np
import pytest

import tetherdyn as td
from tetherdyn.core import scaling


def test_orbital_rate_300km():
    # model notes section 6: 300 km gives Omega = 1.1569e-3 rad/s, period 90.5 min
    om = scaling.orbital_rate_at_altitude(300e3)
    assert om == pytest.approx(math.sqrt(3.986004418e14 / (6678.137e3) ** 3), rel=1e-15)
    assert om == pytest.approx(1.1569e-3, abs=5e-8)
    assert scaling.orbital_period(om) / 60 == pytest.approx(90.5, abs=0.05)


def test_conversions():
    om = 1.2e-3
    assert scaling.c_tilde(2.4e-4, om) == pytest.approx(0.2)
    assert scaling.tau(1000.0, om) == pytest.approx(1.2)
    assert scaling.time(1.2, om) == pytest.approx(1000.0)
    assert scaling.reduced_mass(1e5, 500.0) == pytest.approx(1e5 * 500 / 100500)
    assert scaling.reel_rate(20e3, 2e3, 3 * 3600) == pytest.approx(math.log(10) / 10800)
    assert scaling.tension_scale(2.0, om, 1e4) == pytest.approx(2.0 * om**2 * 1e4)
    with pytest.raises(ValueError, match="mass_a"):
        scaling.reduced_mass(-1.0, 2.0)


def test_energy_amplitude_tension():
    assert float(td.energy(0.0, 1.0)) == 0.5
    assert float(td.energy(math.pi / 2, 0.0)) == 1.5
    x = 0.3
    assert float(td.amplitude(td.energy(x, 0.0))) == pytest.approx(x, abs=1e-15)
    assert np.isnan(td.amplitude(1.6))
    # vertical, at rest, held: T = 3 m_bar Omega^2 L (gravity gradient)
    assert float(td.tension(0.0, 0.0, 1.0, 0.0)) == 3.0
