"""The tabulated length law (--law table:FILE.csv, issue 26) against closed forms and an
independent SciPy integration written here: the table sampled from the exponential law
reproduces it (length, rate, accel), in simulate and in a map; bad files are one error line."""

import math

import numpy as np
import pytest
from conftest import assert_one_error_line, invoke_cli
from scipy.integrate import solve_ivp

import tetherdyn as td
from tetherdyn.maps import lawcodes
from tetherdyn.numerics import primitives

C, R = 0.3, 10.0
TAU_R = math.log(R) / C


def write(path, rows, header="time_s,length_m,speed_m_s,accel_m_s2", comment="# a test"):
    text = (comment + "\n" if comment else "") + header + "\n"
    text += "".join(",".join(f"{v:.17g}" for v in row) + "\n" for row in rows)
    path.write_text(text)
    return f"table:{path}"


@pytest.fixture(scope="module")
def sampled(tmp_path_factory):
    """The exponential law L = 2 km exp(-c t) sampled at 41 unequal times, physical units
    (any: only the shape is flown), with speed and accel; and at 201 without them."""
    d = tmp_path_factory.mktemp("tables")
    big_t, l0 = 3600.0, 2000.0
    k = math.log(R) / big_t
    t = big_t * np.linspace(0.0, 1.0, 41) ** 1.3
    ell = l0 * np.exp(-k * t)
    with_d = write(d / "exp.csv", np.column_stack([t, ell, -k * ell, k * k * ell]))
    t2 = np.linspace(0.0, big_t, 201)
    plain = write(d / "exp_plain.csv", np.column_stack([t2, l0 * np.exp(-k * t2)]),
                  header="time_s,length_m")
    return with_d, plain


def test_table_reproduces_the_exponential_it_was_sampled_from(sampled):
    tau = np.linspace(0.0, TAU_R, 777)
    ell = np.exp(-C * tau)  # the closed form: L~ = exp(-c~ tau)
    for law, tol in zip(sampled, (1e-12, 1e-7), strict=True):
        tab = td.make_law(law, C, R)
        assert tab.duration == pytest.approx(TAU_R, rel=1e-14)
        np.testing.assert_allclose(tab.length(tau), ell, rtol=tol, atol=0)
        np.testing.assert_allclose(tab.rate(tau), -C * ell, rtol=50 * tol, atol=0)
        np.testing.assert_allclose(tab.accel(tau), C * C * ell, rtol=500 * tol, atol=0)
        # the compiled kernels evaluate the same pieces
        lawp = lawcodes.LAWS[law].params(C, R, 0.0)
        for t in (0.0, 1.234, 5.0, TAU_R):
            e = math.exp(-C * t)
            assert primitives.length(primitives.LAW_TABLE, lawp, t) == pytest.approx(e, rel=tol)
            assert primitives.log_rate(primitives.LAW_TABLE, lawp, t) == pytest.approx(
                -C, rel=50 * tol)


def _scipy_amplitude(theta0):
    """The exponential reel-in, integrated here: x2' = 2 c~ (1 + x2) - (3/2) sin 2 x1."""
    sol = solve_ivp(lambda t, y: [y[1], 2 * C * (1 + y[1]) - 1.5 * math.sin(2 * y[0])],
                    (0.0, TAU_R), [theta0, 0.0], rtol=1e-12, atol=1e-12)
    x1, x2 = sol.y[:, -1]
    e = 0.5 * x2 * x2 + 1.5 * math.sin(x1) ** 2
    return math.asin(math.sqrt(2 * e / 3))


def test_simulate_with_the_table_flies_the_exponential(sampled):
    for theta0 in (0.1, 0.2):
        ref = _scipy_amplitude(theta0)
        r = td.simulate(C, R, theta0, law=sampled[0], stop_ramp=1.0)  # a ramp on a table
        assert r.law == sampled[0]
        r0 = td.simulate(C, R, theta0, law=sampled[0])
        assert r0.amplitude == pytest.approx(ref, abs=1e-8)
        assert r.stop_impulse == 0.0 and r0.stop_impulse == pytest.approx(-C / R, rel=1e-10)


def test_map_with_the_table_gives_the_exponential_verdicts(sampled):
    th = np.linspace(-1.5, 1.5, 121)
    cs = np.linspace(0.05, 0.7, 40)
    tab = td.retrieval_map(th, cs, R, law=sampled[0])
    ref = td.retrieval_map(th, cs, R)
    far = np.abs(ref.energy.values - 1.5) > 1e-3  # away from the separatrix
    assert far.mean() > 0.95
    np.testing.assert_array_equal(tab.state.values[far], ref.state.values[far])
    np.testing.assert_allclose(tab.energy.values[far], ref.energy.values[far], atol=1e-6)
    assert tab.attrs["law"] == sampled[0]


def test_unknown_law_code_is_an_error_not_the_uniform_formula():
    lawp = lawcodes.LAWS["uniform"].params(C, R)
    for f in (primitives.length, primitives.log_rate, primitives.length_accel):
        with pytest.raises(ValueError, match="unknown length-law code"):
            f(7, lawp, 1.0)


@pytest.mark.parametrize(("rows", "header", "needle"), [
    ([[0, 100], [0, 50]], "time_s,length_m", "time_s must increase strictly"),
    ([[0, 100], [1, -5]], "time_s,length_m", "length_m must be positive"),
    ([[0, 100], [1, math.nan]], "time_s,length_m", "not finite"),
    ([[0, 100], [1, 50], [2, 60]], "time_s,length_m", "only shorten"),
    ([[0, 100], [1, 50]], "t,L", "columns must be"),
    ([[0, 100], [1, 100]], "time_s,length_m", "nothing is reeled"),
    ([[0, 100, 1, 0], [1, 50, 0, 0]], "time_s,length_m,speed_m_s,accel_m_s2", "wrong sign"),
])
def test_bad_tables_are_one_error_line(tmp_path, rows, header, needle):
    law = write(tmp_path / "bad.csv", rows, header=header)
    r = invoke_cli("simulate", "--c", "0.3", "--ratio", "10", "--theta0", "0.1", "--law", law)
    assert_one_error_line(r, needle)


def test_too_many_rows_and_a_missing_file(tmp_path, monkeypatch):
    from tetherdyn.files import length_table

    monkeypatch.setattr(length_table, "MAX_ROWS", 5)
    law = write(tmp_path / "long.csv", [[t, 100 - t] for t in range(8)],
                header="time_s,length_m")
    assert_one_error_line(invoke_cli("simulate", "--law", law), "more than the 5 allowed")
    assert_one_error_line(invoke_cli("simulate", "--law", f"table:{tmp_path}/none.csv"),
                          "cannot be read")


def test_design_takes_the_tables_lengths_and_duration(tmp_path):
    """A mission table (physical units) sets L_i, L_f and t_r; at the same c~ and R it
    designs as the exponential law does."""
    from tetherdyn.mission.design import design
    from tetherdyn.mission.spec import Mission

    big_t = 3 * 3600.0
    k = math.log(10.0) / big_t
    t = np.linspace(0.0, big_t, 61)
    ell = 20e3 * np.exp(-k * t)
    law = write(tmp_path / "m.csv", np.column_stack([t, ell, -k * ell, k * k * ell]))
    base = dict(altitude=300e3, mass_a=1e5, mass_b=500.0, amplitude_limit=math.radians(10),
                hold=0.0, stop_ramp=90.0)
    d_tab = design(Mission(length_initial=1.0, length_final=0.5, duration=1.0, law=law,
                           **base))
    d_exp = design(Mission(length_initial=20e3, length_final=2e3, duration=big_t, **base))
    assert d_tab.mission.length_initial == 20e3 and d_tab.t_reel == pytest.approx(big_t)
    assert d_tab.go == d_exp.go
    assert d_tab.amplitude == pytest.approx(d_exp.amplitude, abs=1e-8)
    assert d_tab.reel_speed_max == pytest.approx(d_exp.reel_speed_max, rel=1e-9)


@pytest.mark.slow  # the planar dispersion's lock-step kernel (~10 s of a core to compile cold)
def test_dispersion_of_a_table_is_the_exponentials(tmp_path):
    """The same mission as a table of its exponential law: the same Monte Carlo outcome
    (same seed, same draws, the same reel-in flown)."""
    from tetherdyn.mission.dispersion import dispersion
    from tetherdyn.mission.dispersion_sampling import Sigmas
    from tetherdyn.mission.spec import Mission

    big_t = 3 * 3600.0
    k = math.log(10.0) / big_t
    t = np.linspace(0.0, big_t, 61)
    ell = 20e3 * np.exp(-k * t)
    law = write(tmp_path / "m.csv", np.column_stack([t, ell, -k * ell, k * k * ell]))
    base = dict(altitude=300e3, mass_a=1e5, mass_b=500.0, amplitude_limit=math.radians(10),
                hold=0.0, stop_ramp=90.0, theta0=0.13, length_initial=20e3,
                length_final=2e3, duration=big_t)
    sig = Sigmas(theta=math.radians(0.5), c=0.02)
    a = dispersion(Mission(**base, law=law), 400, sig, seed=3)
    b = dispersion(Mission(**base), 400, sig, seed=3)
    assert (a.p_spin, a.p_exceed, a.p_slack) == (b.p_spin, b.p_exceed, b.p_slack)
    assert 0.0 < a.p_exceed < 1.0
