"""The law table's contract (:mod:`tetherdyn.numerics.primitives`): an unknown law code is an
error at every kernel's entry, and the unchecked ``known_*`` functions the kernels' loops run
give NaN for it, never another law's formula."""

import math

import numpy as np
import pytest

from tetherdyn.maps.lawcodes import LAWS
from tetherdyn.maps.spec import MapSpec
from tetherdyn.numerics import planar, primitives, spatial

UNKNOWN = 7
C, R = 0.2, 10.0


def lawp(ramp: float = 0.0) -> np.ndarray:
    return LAWS["exponential"].params(C, R, ramp)


def test_the_unchecked_functions_give_nan_for_an_unknown_code():
    p = lawp(0.5)
    assert math.isnan(primitives.known_length(UNKNOWN, p, 1.0))
    assert math.isnan(primitives.known_log_rate(UNKNOWN, p, 1.0))
    assert all(math.isnan(v) for v in primitives.known_length_accel(UNKNOWN, p, 1.0))
    for ramp in (False, True):
        assert all(math.isnan(v) for v in
                   primitives.known_drift_factors(UNKNOWN, p, 1.0, 0.1, ramp))
    assert math.isnan(planar.tension_sample(UNKNOWN, p, 1.0, 0.1, 0.0))


def test_the_unchecked_functions_are_the_checked_ones_on_known_codes():
    # the same value to the bit: the checked ones are the unchecked ones behind a test
    for law in (primitives.LAW_EXPONENTIAL, primitives.LAW_UNIFORM):
        p = LAWS["uniform" if law == primitives.LAW_UNIFORM else "exponential"].params(
            C, R, 0.5)
        for t in (0.0, 3.0, p[primitives.P_RAMP_START] + 0.2):
            assert primitives.known_length(law, p, t) == primitives.length(law, p, t)
            assert primitives.known_log_rate(law, p, t) == primitives.log_rate(law, p, t)
            assert (primitives.known_length_accel(law, p, t)
                    == primitives.length_accel(law, p, t))
            for ramp in (False, True):
                assert (primitives.known_drift_factors(law, p, t, 0.1, ramp)
                        == primitives.drift_factors(law, p, t, 0.1, ramp))
    # the hold has a log rate and drift, no length of its own
    assert primitives.log_rate(primitives.LAW_HOLD, lawp(), 1.0) == 0.0
    with pytest.raises(ValueError, match="unknown length-law code"):
        primitives.length(primitives.LAW_HOLD, lawp(), 1.0)


def test_every_kernel_refuses_an_unknown_code_on_entry():
    one = np.ones(3)
    res = ([np.empty(3) for _ in range(3)] + [np.empty((3, planar.N_TENSION))]
           + [np.zeros(3, np.bool_) for _ in range(2)])
    calls = {
        "planar reference": lambda: planar.reference_cell(
            0.1, 0.0, UNKNOWN, lawp(), 1.0, MapSpec.ref_rtol, MapSpec.ref_atol),
        "3-D cell": lambda: spatial.cell(
            0.1, 0.0, 0.05, 0.0, UNKNOWN, lawp(), 1.0, 1e-10, 1e-12, 1.5, False),
        "lock-step block": lambda: planar.lockstep_block(
            0.1 * one, 0 * one, C * one, R * one, UNKNOWN, lawp(0.3), 0.3, 0.2, 2, 1, 8,
            1.5, 1e-3, 1e-10, 1e-12, True, planar.DRIFT, planar.KICK, *res),
        "batch rows": lambda: planar.planar_batch(
            0.1 * one, 0 * one, C * one, R * one, UNKNOWN, lawp(0.3), 0.3, 0.2, 2, 1.5,
            1.5, 1e-3, 1e-10, 1e-12, True, planar.DRIFT, planar.KICK, *res),
    }
    for name, call in calls.items():
        with pytest.raises(ValueError, match="unknown length-law code"):
            call()  # the loops alone would give NaN: the entry's check raises
        print(name, "refused")
