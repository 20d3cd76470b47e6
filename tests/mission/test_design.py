"""Mission design in physical units against hand-computed values, closed forms and forward
simulation."""

import json
import math

import numpy as np
import pytest
from conftest import DESIGN_FLAGS, assert_one_error_line

import tetherdyn as td
from tetherdyn.mission import units
from tetherdyn.mission.design import design
from tetherdyn.mission.search import fastest
from tetherdyn.mission.spec import Mission

BASE = dict(altitude=300e3, mass_a=1e5, mass_b=500.0, length_initial=20e3,
            length_final=2e3, duration=3 * 3600.0)


@pytest.fixture(scope="module")
def base_no_hold():
    """The design of BASE without a hold and with the abrupt stop, from the lower equilibrium
    (the closed forms below are of that start; the default start is the window's robust
    one, tests/mission/test_decision_fly.py), shared by the checks of its numbers below."""
    omega = math.sqrt(3.986004418e14 / (6378137.0 + 300e3) ** 3)
    ct = math.log(10.0) / (3 * 3600.0) / omega
    return design(Mission(**BASE, hold=0.0, stop_ramp=0.0,
                          theta0=0.5 * math.asin(4.0 * ct / 3.0)))


def test_orbit_rate_period_and_c_tilde_by_hand(base_no_hold):
    d = base_no_hold
    # Omega = sqrt(3.986004418e14 / (6378137 + 300000)^3), worked by hand: 1.1568736e-3 rad/s
    assert d.orbit_rate == pytest.approx(1.1568736e-3, rel=1e-7)
    assert d.period == pytest.approx(5431.177, rel=1e-6)  # 2 pi / Omega = 90.52 min
    # c = ln(10) / 10800 s = 2.1320232e-4 1/s; c~ = c / Omega = 0.18429181
    assert d.rate == pytest.approx(2.1320232e-4, rel=1e-7)
    assert d.c_tilde == pytest.approx(0.18429181, rel=1e-7)
    assert d.reduced_mass == pytest.approx(1e5 * 500 / 100500)
    tips = design(Mission(altitude=1022e3, mass_a=37.7, mass_b=10.8, length_initial=4e3,
                          length_final=400.0, duration=3 * 3600.0))
    # r0 = 7400.137 km: Omega = 9.9176607e-4 rad/s, period 6335.35 s
    assert tips.orbit_rate == pytest.approx(9.9176607e-4, rel=1e-7)
    assert tips.period == pytest.approx(6335.350, rel=1e-6)


def test_tension_in_newtons_matches_closed_form_at_equilibrium_start(base_no_hold):
    d = base_no_hold
    x = 0.5 * math.asin(4 * d.c_tilde / 3)
    assert d.theta0 == pytest.approx(x, abs=1e-15) and d.state == "oscillating"
    # T = m_bar Omega^2 L (3 cos^2 x1 - c~^2) with L from L_i (start) to L_f (end)
    k = d.reduced_mass * d.orbit_rate**2 * (3 * math.cos(x) ** 2 - d.c_tilde**2)
    assert d.tension_max == pytest.approx(k * 20e3, rel=1e-8)
    assert d.tension_min == pytest.approx(k * 2e3, rel=1e-8)
    assert d.amplitude == pytest.approx(x, abs=1e-8)
    assert d.growth_predicted == 10.0 and 5 < d.growth_measured < 30
    lo, hi = d.theta0_window
    assert lo < x < hi


@pytest.mark.parametrize(
    ("text", "dim", "si"),
    [("300km", "length", 3e5), ("500 m", "length", 500.0), ("3h", "time", 10800.0),
     ("90 min", "time", 5400.0), ("20 s", "time", 20.0), ("10deg", "angle", math.radians(10)),
     ("0.2 rad", "angle", 0.2), ("5kg", "mass", 5.0), ("2 t", "mass", 2000.0),
     ("0.01deg/s", "rate", math.radians(0.01)), ("2 N", "force", 2.0)],
)
def test_unit_parsing(text, dim, si):
    assert units.parse(text, dim) == pytest.approx(si, rel=1e-15)


@pytest.mark.slow  # ~5-11 s; fast independent checks of fastest: tests/mission/test_fastest.py
def test_fastest_verified_by_forward_simulation():
    lim, err = math.radians(25), math.radians(1)
    m = Mission(**BASE, amplitude_limit=lim)
    f = fastest(m, err)
    assert 0 < f.c_tilde < f.next_c_tilde < 0.75 and f.amplitude_margin >= 0
    assert f.t_reel == pytest.approx(math.log(10) / (f.c_tilde * design(m).orbit_rate), rel=1e-12)

    omega = design(m).orbit_rate
    ramp = f.stop_ramp * omega

    def worst(ct, centre, n=41):
        """Worst final amplitude of n starts across centre +- err, forward-simulated with
        the answer's stop ramp (simulate's own exact tension: taut throughout)."""
        amps = []
        for k in range(n):
            th = centre - err + 2 * err * k / (n - 1)
            r = td.simulate(ct, 10.0, th, stop_ramp=ramp)
            assert not r.slack  # the designed stop keeps every start of the window taut
            amps.append(math.inf if r.amplitude is None else r.amplitude)
        return max(amps)

    # at the returned t_r, from its start +- err: within the limit (at the window's edge)
    assert worst(f.c_tilde, f.theta0) <= lim + 1e-7
    # just beyond (a shorter t_r), no start of the same window passes +- err: the window,
    # found here by forward simulation of a fine row of starts, is narrower than 2 err
    beyond = f.next_c_tilde
    x = 0.5 * math.asin(4 * beyond / 3)
    th = np.linspace(x - 3 * err, x + 3 * err, 601)
    ok = np.array([(r := td.simulate(beyond, 10.0, t, stop_ramp=ramp)).amplitude is not None
                   and r.amplitude <= lim for t in th])
    j = int(np.argmin(np.abs(th - x)))
    a = b = j
    while a > 0 and ok[a - 1]:
        a -= 1
    while b < th.size - 1 and ok[b + 1]:
        b += 1
    assert not ok[j] or th[b] - th[a] < 2 * err + 2 * (th[1] - th[0])


def test_no_equilibria_warns():
    d = design(Mission(**{**BASE, "duration": 600.0}))
    assert not d.equilibria_exist and d.warnings and d.state == "spinning" and not d.go


@pytest.mark.parametrize(
    ("change", "match"),
    [(dict(altitude=50e3), "100 km"), (dict(mass_a=-1.0), "mass_a"),
     (dict(length_final=30e3), "shorter"), (dict(rate=1e-4), "exactly one"),
     (dict(duration=None), "exactly one"), (dict(amplitude_limit=2.0), "90 deg")],
)
def test_design_bad_input(change, match):
    with pytest.raises(ValueError, match=match):
        design(Mission(**{**BASE, **change}))


@pytest.fixture
def cli(run_cli):
    """``tetherdyn design ARGS...`` in-process."""
    return lambda *args: run_cli("design", *args)


FLAGS = list(DESIGN_FLAGS)


@pytest.mark.slow  # 2-5 s; CI runs it in the slow suite (default suite <= 90 s)
def test_design_cli_json_and_report(tmp_path, cli):
    p = cli(*FLAGS, "--amplitude-limit", "10deg", "--json", "--compare-laws", "--report",
            str(tmp_path / "rep"))
    assert p.exit_code == 0, p.stderr
    out = json.loads(p.stdout)
    for key in ("omega", "period", "reduced_mass", "c", "c_tilde", "tau_reel",
                "equilibria_exist", "theta_lower", "theta_upper", "theta0", "state",
                "amplitude", "tension_min", "tension_max", "slack", "theta0_window"):
        assert key in out, key
    assert set(out["compare_laws"]) == {"exponential", "uniform"}
    for f in ("index.html", "history.png", "map.png", "window.png"):
        assert (tmp_path / "rep" / f).stat().st_size > 1000
    assert "GO" in (tmp_path / "rep" / "index.html").read_text()


def test_presets_config_and_override(tmp_path, cli):
    p = cli("--preset", "list")
    assert p.exit_code == 0 and all(n in p.stdout for n in ("tss-1r", "seds-2", "tips",
                                                             "yes2"))
    cfg = tmp_path / "m.toml"
    cfg.write_text('altitude = "350 km"\nduration = "2 h"\namplitude_limit = "20deg"\n')
    p = cli("--preset", "tss-1r", "--config", str(cfg), "--altitude", "400km", "--json")
    assert p.exit_code == 0, p.stderr
    out = json.loads(p.stdout)
    assert out["mission"]["altitude"] == 400e3  # flag beats config beats preset
    assert out["mission"]["duration"] == 7200.0 and out["mission"]["mass_b"] == 518.0
    p = cli("--preset", "tss-1r", "--rate", "2e-4 1/s", "--json")  # rate replaces duration
    assert p.exit_code == 0 and json.loads(p.stdout)["c"] == 2e-4


def test_design_cli_config_errors(tmp_path, cli):
    bad = tmp_path / "bad.toml"
    bad.write_text('altitude = "300 km"\nspeed = 3\n')
    assert_one_error_line(cli(*FLAGS, "--config", str(bad)), "unknown key(s) speed")
    bad.write_text('duration = "1 h"\nrate = "1e-4 1/s"\n')
    assert_one_error_line(cli(*FLAGS, "--config", str(bad)), "not both")
    assert_one_error_line(cli("--altitude", "300km"), "missing")
