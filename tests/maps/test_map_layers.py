"""The map path's seams (issue 15): an engine writes only through the sink interface, the
sink is told of a failure, and the law table's parameters are the laws' own (analytic).

References: scipy's DOP853 on the test's own right-hand side (notes section 2) for the
states; the closed forms of the two length laws for the parameters."""

import math

import numpy as np
import pytest
from scipy.integrate import solve_ivp

from tetherdyn.maps.engines import LocalEngine, run
from tetherdyn.maps.inputs import make_sweep
from tetherdyn.maps.lawcodes import LAWS
from tetherdyn.maps.sinks import Sink
from tetherdyn.numerics.primitives import P_C, P_RAMP, P_RAMP_START, P_SLOPE

RATIO = 2.0
TH = np.linspace(-1.4, 1.4, 9)
C = np.array([0.3, 0.6])


def state_of(theta0, c, ratio):
    def f(t, y):
        return [y[1], 2.0 * c * (1.0 + y[1]) - 1.5 * math.sin(2.0 * y[0])]

    sol = solve_ivp(f, (0.0, math.log(ratio) / c), [theta0, 0.0], method="DOP853",
                    rtol=1e-12, atol=1e-13)
    x1, x2 = sol.y[:, -1]
    e = 0.5 * x2 * x2 + 1.5 * math.sin(x1) ** 2
    return 0 if e < 1.5 else (1 if x2 > 0 else 2)


class RecordingSink(Sink):
    """A sink of the test's own: only the interface, no format library."""

    def __init__(self, fail_after=None):
        self.fail_after, self.calls, self.closed = fail_after, [], "not called"

    def open(self, sw):
        self.calls.append("open")
        self.state = np.full(sw.shape, -1)
        return list(sw.items())

    def write_block(self, item, block):
        if self.fail_after is not None and len(self.calls) > self.fail_after:
            raise OSError(28, "No space left on device")
        self.calls.append(item.key)
        self.state[item.region] = block.state

    def commit(self, seconds):
        self.calls.append("commit")
        return self.state, seconds

    def close(self, error=None):
        self.closed = error


def test_an_engine_writes_every_chunk_once_through_the_interface():
    sw = make_sweep(TH, C, RATIO, chunks=(1, 4))  # 2 x 3 chunks
    sink = RecordingSink()
    state, seconds = run(sw, sink, LocalEngine(2))
    keys = sink.calls[1:-1]
    assert sink.calls[0] == "open" and sink.calls[-1] == "commit" and seconds >= 0.0
    assert sorted(keys) == sorted({it.key for it in sw.items()}) and len(keys) == 6
    assert sink.closed is None  # closed without an error
    ref = [[state_of(float(x), float(c), RATIO) for x in TH] for c in C]
    assert state.tolist() == ref


def test_a_failing_write_reaches_the_sink_s_close_and_the_caller():
    sw = make_sweep(TH, C, RATIO, chunks=(1, 4))
    sink = RecordingSink(fail_after=2)
    with pytest.raises(OSError, match="No space"):
        run(sw, sink, LocalEngine(1))
    assert isinstance(sink.closed, OSError) and "commit" not in sink.calls


@pytest.mark.parametrize("law", ["exponential", "uniform"])
def test_law_table_parameters_are_the_laws_closed_forms(law):
    """L~(tau_r) = 1/R at the end of the reel-in tau_r = ln(R)/c~ (L~ = exp(-c~ tau) or
    1 + L~' tau), and the stop ramp of duration D is centred on tau_r."""
    c, ratio, ramp = 0.4, 10.0, 1.0
    p = LAWS[law].params(c, ratio, ramp)
    tau_r = math.log(ratio) / c
    assert p[P_C] == c and p[P_RAMP] == ramp
    assert p[P_RAMP_START] == pytest.approx(tau_r - ramp / 2, rel=1e-15)
    end = math.exp(-c * tau_r) if law == "exponential" else 1.0 + p[P_SLOPE] * tau_r
    assert end == pytest.approx(1.0 / ratio, rel=1e-14)
