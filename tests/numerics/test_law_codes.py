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
    assert math.isnan(planar.known_tension_sample(UNKNOWN, p, 1.0, 0.1, 0.0))
    assert math.isnan(planar.known_rhs(UNKNOWN, p, 1.0, 0.1, 0.0)[1])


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
            assert planar.known_rhs(law, p, t, 0.1, 0.2) == planar.rhs(law, p, t, 0.1, 0.2)
            assert (planar.known_tension_sample(law, p, t, 0.1, 0.2)
                    == planar.tension_sample(law, p, t, 0.1, 0.2))
    # the hold has a log rate and drift, no length (nor a tension) of its own
    assert primitives.log_rate(primitives.LAW_HOLD, lawp(), 1.0) == 0.0
    for f in (primitives.length, primitives.length_accel):
        with pytest.raises(ValueError, match="unknown length-law code"):
            f(primitives.LAW_HOLD, lawp(), 1.0)
    for code in (UNKNOWN, primitives.LAW_HOLD):
        with pytest.raises(ValueError, match="unknown length-law code"):
            planar.tension_sample(code, lawp(), 1.0, 0.1, 0.0)
    with pytest.raises(ValueError, match="unknown length-law code"):
        planar.rhs(UNKNOWN, lawp(), 1.0, 0.1, 0.0)


def test_every_kernel_refuses_an_unknown_code_on_entry():
    """The maps' kernels (the dispersions': the slow test below)."""
    calls = {
        "planar reference": lambda: planar.reference_cell(
            0.1, 0.0, UNKNOWN, lawp(), 1.0, MapSpec.ref_rtol, MapSpec.ref_atol),
        "3-D cell": lambda: spatial.cell(
            0.1, 0.0, 0.05, 0.0, UNKNOWN, lawp(), 1.0, 1e-10, 1e-12, 1.5, False),
    }
    for name, call in calls.items():
        with pytest.raises(ValueError, match="unknown length-law code"):
            call()  # the loops alone would give NaN: the entry's check raises
        print(name, "refused")


@pytest.mark.slow  # the dispersions' kernels compile only in the slow set (~10 s cold)
@pytest.mark.parametrize("code", [UNKNOWN, primitives.LAW_HOLD])
def test_the_dispersion_kernels_refuse_an_unknown_code_and_the_hold(code):
    """The dispersions' lock-step block and rows, on entry: an unknown code, and the hold's
    (no length law to fly a reel-in or its tension by)."""
    one = np.ones(3)
    res = ([np.empty(3) for _ in range(3)] + [np.empty((3, planar.N_TENSION))]
           + [np.zeros(3, np.bool_) for _ in range(2)])
    calls = {
        "lock-step block": lambda: planar.lockstep_block(
            0.1 * one, 0 * one, C * one, R * one, code, lawp(0.3), 0.3, 0.2, 2, 1, 8,
            1.5, 1e-3, 1e-10, 1e-12, True, planar.DRIFT, planar.KICK, *res),
        "batch rows": lambda: planar.planar_batch(
            0.1 * one, 0 * one, C * one, R * one, code, lawp(0.3), 0.3, 0.2, 2, 1.5,
            1.5, 1e-3, 1e-10, 1e-12, True, planar.DRIFT, planar.KICK, *res),
    }
    for name, call in calls.items():
        with pytest.raises(ValueError, match="unknown length-law code"):
            call()  # the loops alone would give NaN: the entry's check raises
        print(name, "refused")


def test_the_tension_kernels_refuse_the_hold_code():
    """The hold (a law code with no length) is no law to fly a reel-in or its tension by: the
    tension kernels refuse it on entry, as they did when their loops raised (the
    dispersions' kernels: the slow test above)."""
    hold = primitives.LAW_HOLD
    calls = [
        lambda: planar.reference_reel_tension(0.1, 0.0, hold, lawp(0.3), 0.05, 64, 1e-10,
                                              1e-12),
        lambda: planar.reference_shortest_ramp(np.array([0.1]), 0.0, hold, lawp(), 0.0,
                                               np.geomspace(1e-3, 1.0, 5), 1e-3, 0.05, 64,
                                               1e-10, 1e-12),
    ]
    for call in calls:
        with pytest.raises(ValueError, match="unknown length-law code"):
            call()


def test_a_sliver_of_a_last_step_does_not_shrink_the_next_interval():
    """The sampled tension carries the integrator's step from interval to interval; a last
    step cut to a sliver to land on an interval's end must not become the next interval's
    first step (below the smallest step allowed, 1e-14, the run would stop as failed)."""
    p = lawp(0.3)
    # a first step one ulp short of the interval (accepted at these tolerances): the
    # second and last step is a sliver of 1.1e-16, which times any growth stays tiny
    h0 = float(np.nextafter(1.0, 0.0))
    a, b, _, _, nf, ok, h = planar._dop853(0, p, 0.0, 1.0, 0.1, 0.0, 1e-3, 1e-6, False, h0)
    assert ok and nf == 1 + 2 * planar.N_STAGES  # two steps: the long one and the sliver
    assert h > 0.1  # the proposal is the step the sliver was cut from, not the sliver's
    a2, b2, _, _, _, ok2, _ = planar._dop853(0, p, 1.0, 2.0, a, b, 1e-3, 1e-6, False, h)
    ref = planar._dop853(0, p, 0.0, 2.0, 0.1, 0.0, 1e-12, 1e-14, False, 0.0)
    assert ok2 and abs(a2 - ref[0]) < 1e-3 and abs(b2 - ref[1]) < 1e-3



@pytest.mark.slow  # compiles the 3-D step loop as an entry of its own (the dispersions')
def test_a_sliver_of_a_3d_pieces_last_step_does_not_shrink_the_next_piece():
    """The 3-D dispersions carry the step from piece to piece (reel-in, ramp, the hold's
    windows): a last step cut to a sliver to land on a piece's end must not become the next
    piece's first step, as in the planar loop above."""
    p = lawp(0.3)
    th, ph = 0.1, 0.05
    y0 = np.array([math.cos(ph) * math.cos(th), math.cos(ph) * math.sin(th), math.sin(ph),
                   0.0, 0.0, 0.0])
    obs = np.full(spatial.NOBS, math.inf)
    args = (1e-3, 1e-6, spatial.TYPED_STOP_NEVER, math.inf, spatial.TYPED_FALSE,
            spatial.TYPED_FALSE, spatial.TYPED_FALSE, obs)
    y = y0.copy()
    hs = np.array([float(np.nextafter(1.0, 0.0))])  # one ulp short: a sliver follows
    _, nf, ok, _ = spatial._dop853(0, p, 0.0, 0.0, 1.0, y, *args, hs)
    assert ok and nf == 1 + 2 * spatial.N_STAGES  # the long step and the sliver
    assert hs[0] > 0.1  # the step the sliver was cut from, not the sliver's growth
    _, _, ok2, _ = spatial._dop853(0, p, 0.0, 1.0, 2.0, y, *args, hs)
    ref, hr = y0.copy(), np.zeros(1)
    spatial._dop853(0, p, 0.0, 0.0, 2.0, ref, 1e-12, 1e-14, *args[2:], hr)
    assert ok2 and np.abs(y - ref).max() < 1e-3
