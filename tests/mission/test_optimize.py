"""`tetherdyn optimize` (issue 26) for TSS-1R at 25 deg, against an independent SciPy
integration written here (dimensional equations of the model notes, section 1) and the
design of the exported profile."""

import json
import math

import numpy as np
import pytest
from conftest import assert_one_error_line, invoke_cli
from scipy.integrate import solve_ivp
from scipy.interpolate import BPoly

pytest.importorskip("casadi")

MU, R_EARTH = 3.986004418e14, 6378137.0
#: TSS-1R (the preset): 300 km, 1e5 kg and 518 kg, 20.7 km to 2.07 km.
ALT, MA, MB = 300e3, 1e5, 518.0
LIMIT = math.radians(25.0)


@pytest.fixture(scope="module")
def optimum(tmp_path_factory):
    d = tmp_path_factory.mktemp("opt")
    out = d / "profile.csv"
    r = invoke_cli("optimize", "--preset", "tss-1r", "--amplitude-limit", "25deg",
                   "--angle-error", "1deg", "--out", out, "--plot", d / "opt.png", "--json",
                   check_rc=0)
    return json.loads(r.stdout), out, d


@pytest.mark.slow
def test_optimum_is_shorter_than_the_fastest_exponential_and_go(optimum):
    s, out, d = optimum
    assert s["status"] == "Solve_Succeeded" and s["success"]
    # the fastest exponential design, flown: t_reel + half its stop ramp (it starts there)
    assert s["fastest_exponential_duration"] == pytest.approx(
        s["fastest_exponential_t_reel"] + 0.5 * s["fastest_exponential_stop_ramp"])
    assert s["t_reel"] < s["fastest_exponential_t_reel"] < s["fastest_exponential_duration"]
    assert s["go"] and s["verification"]["agree"] and s["verification"]["design_go"]
    assert abs(s["verification"]["amplitude_end"] - s["amplitude_end"]) < math.radians(0.05)
    assert s["amplitude_worst"] <= LIMIT
    assert (d / "opt.png").stat().st_size > 10_000
    head = [ln for ln in out.read_text().splitlines() if ln.startswith("#")]
    assert any("units:" in ln and "m/s" in ln for ln in head)


def _refly(path, theta0):
    """The exported profile flown by SciPy: L, L', L'' from the quintic Hermite through
    its rows (scipy's BPoly), theta'' = -2 (L'/L)(Omega + theta') - (3/2) Omega^2 sin 2 theta,
    T = m_bar [L ((Omega + theta')^2 - Omega^2 + 3 Omega^2 cos^2 theta) - L'']."""
    lines = [ln for ln in path.read_text().splitlines() if not ln.startswith("#")]
    assert lines[0] == "time_s,length_m,speed_m_s,accel_m_s2,tension_N"
    data = np.array([[float(x) for x in ln.split(",")] for ln in lines[1:]])
    t, ell, v, a = data[:, 0], data[:, 1], data[:, 2], data[:, 3]
    prof = BPoly.from_derivatives(t, np.column_stack([ell, v, a]))
    dl, ddl = prof.derivative(1), prof.derivative(2)
    om = math.sqrt(MU / (R_EARTH + ALT) ** 3)
    mbar = MA * MB / (MA + MB)

    def rhs(time, y):
        return [y[1], -2.0 * dl(time) / prof(time) * (om + y[1])
                - 1.5 * om * om * math.sin(2.0 * y[0])]

    sol = solve_ivp(rhs, (0.0, t[-1]), [theta0, 0.0], t_eval=t, rtol=1e-11, atol=1e-14,
                    method="DOP853")
    th, w = sol.y
    tension = mbar * (ell * ((om + w) ** 2 - om * om + 3 * om * om * np.cos(th) ** 2) - ddl(t))
    energy = 0.5 * (w[-1] / om) ** 2 + 1.5 * math.sin(th[-1]) ** 2
    return math.asin(math.sqrt(2.0 * energy / 3.0)), tension


@pytest.mark.slow
def test_exported_profile_reflown_by_scipy_ends_within_the_limit_taut(optimum):
    s, out, _ = optimum
    for dtheta in (0.0, -math.radians(1.0), math.radians(1.0)):
        amp, tension = _refly(out, s["theta0"] + dtheta)
        assert amp <= LIMIT
        assert np.all(tension > 0.0)  # the tension limit: 0 N, taut at every sample
        if dtheta == 0.0:
            assert amp == pytest.approx(s["amplitude_end"], abs=math.radians(0.01))
            assert tension.min() == pytest.approx(s["tension_min"], abs=0.01)


@pytest.mark.slow
def test_design_of_the_table_is_go_with_the_same_amplitude(optimum):
    s, out, _ = optimum
    r = invoke_cli("design", "--preset", "tss-1r", "--amplitude-limit", "25deg",
                   "--law", f"table:{out}", "--theta0", repr(s["theta0"]), "--json",
                   check_rc=0)
    d = json.loads(r.stdout)
    assert d["go"], [k for k, ok in d["checks"].items() if not ok]
    assert abs(d["amplitude"] - s["amplitude_end"]) <= math.radians(0.1)
    assert d["t_reel"] == pytest.approx(s["t_reel"], rel=1e-9)
    assert d["stop_ramp"] == 0.0  # the table ends at rest: no stop to design


def test_optimize_refuses_bad_inputs(tmp_path):
    assert_one_error_line(invoke_cli("optimize", "--preset", "tss-1r", "--angle-error",
                                     "30deg"), "--angle-error")
    assert_one_error_line(invoke_cli("optimize", "--preset", "tss-1r", "--out",
                                     tmp_path / "p.txt"), "p.txt")
