"""``design --fastest``: every feasible band of c~, and the global fastest, against an
independent integration.

The reference here is written from model notes section 2 and shares no code with tetherdyn:
scipy's DOP853 (rtol 1e-11) on x2' = -2 (L~'/L~)(1 + x2) - (3/2) sin 2 x1, all starts of a
window integrated at once as one vector system (the step is shared; scipy's RMS error norm
then bounds the error of each start by about sqrt(n) rtol, still ~1e-9 in E). A c~ is
feasible by this check when every one of ``N_STARTS`` starts evenly across
centre +- error (centre = asin(4 c~/3)/2, rate 0) ends with E = x2^2/2 + (3/2) sin^2 x1 at
or below (3/2) sin^2(limit).
"""

import json
import math

import numpy as np
import pytest
from click.testing import CliRunner
from scipy.integrate import solve_ivp

from tetherdyn.cli import cli
from tetherdyn.mission.design import EDGE_TOL, Mission, fastest, hold_tension_factor

# TSS-1R (src/tetherdyn/mission/presets.py): 300 km, 1e5 kg + 518 kg, 20.7 km -> 2.07 km.
TSS = dict(altitude=300e3, mass_a=1e5, mass_b=518.0, length_initial=20.7e3,
           length_final=2.07e3, duration=3 * 3600.0)
R = 10.0
LIMIT, ERROR = math.radians(25.0), math.radians(1.0)
E_LIMIT = 1.5 * math.sin(LIMIT) ** 2
#: Starts of the independent window check (the code's default for this case is 175).
N_STARTS = 301
#: Integration error of the independent check in E (rtol 1e-11 over the short reel-ins,
#: with the sqrt(n) of the shared RMS norm), and the margin beyond it a verdict must clear.
E_TOL = 1e-8
#: Omega at 300 km (test_design.py works it by hand: 1.1568736e-3 rad/s).
OMEGA = 1.1568736e-3


def log_rate(c, law, tau_r):
    if law == "exponential":
        return lambda t: -c
    slope = -(1.0 - 1.0 / R) / tau_r
    return lambda t: slope / (1.0 + slope * t)


def window_energies(c, law="exponential", n=N_STARTS, error=ERROR):
    """End-of-reel energies of n starts across centre +- error, and the starts."""
    centre = 0.5 * math.asin(4.0 * c / 3.0)
    th0 = np.linspace(centre - error, centre + error, n)
    tau_r = math.log(R) / c
    g = log_rate(c, law, tau_r)

    def f(t, y):
        x1, x2 = y[:n], y[n:]
        return np.concatenate([x2, -2.0 * g(t) * (1.0 + x2) - 1.5 * np.sin(2.0 * x1)])

    sol = solve_ivp(f, (0.0, tau_r), np.concatenate([th0, np.zeros(n)]), method="DOP853",
                    rtol=1e-11, atol=1e-12)
    assert sol.status == 0
    x1, x2 = sol.y[:n, -1], sol.y[n:, -1]
    return 0.5 * x2**2 + 1.5 * np.sin(x1) ** 2, th0


def worst(c, law="exponential", n=N_STARTS):
    return float(window_energies(c, law, n)[0].max())


@pytest.fixture(scope="module")
def tss():
    calls = []
    f = fastest(Mission(**TSS, amplitude_limit=LIMIT), ERROR,
                progress=lambda k, n: calls.append((k, n)))
    return f, calls


@pytest.fixture(scope="module")
def tss_uniform():
    return fastest(Mission(**TSS, amplitude_limit=LIMIT, law="uniform"), ERROR)


@pytest.fixture
def designs_once(monkeypatch):
    """Each nominal design computed once in a test: the JSON and the text run of one command
    need the same designs, and :func:`~tetherdyn.mission.design.design` is deterministic (a
    frozen Mission in, the same Design out; its own checks: tests/test_design.py)."""
    import functools

    from tetherdyn.mission import decision
    from tetherdyn.mission import design as design_module

    once = functools.cache(design_module.design)
    monkeypatch.setattr(design_module, "design", once)  # the CLI's nominal design
    monkeypatch.setattr(decision, "design", once)  # nominal_checks' designs


def test_fastest_is_feasible_by_an_independent_check(tss):
    f, _ = tss
    assert worst(f.c_tilde) <= E_LIMIT + E_TOL
    # the reported worst amplitude is the true worst over the window (the code refines an
    # interior maximum; the independent dense sampling can only come out at or below it)
    assert f.worst_amplitude <= LIMIT
    assert math.asin(math.sqrt(worst(f.c_tilde) / 1.5)) == pytest.approx(
        f.worst_amplitude, abs=1e-6)
    assert f.t_reel == pytest.approx(math.log(R) / (f.c_tilde * OMEGA), rel=1e-7)


def test_edges_and_gaps_are_infeasible_by_an_independent_check(tss):
    f, _ = tss
    top = f.bands[-1]
    # 10 x the edge tolerance beyond the top band's upper edge: fails by far more than E_TOL
    assert worst(top.c_tilde_high + 10 * EDGE_TOL) > E_LIMIT + E_TOL
    assert worst(top.c_tilde_low + 10 * EDGE_TOL) <= E_LIMIT + E_TOL
    assert worst(top.c_tilde_low - 10 * EDGE_TOL) > E_LIMIT + E_TOL
    # between the bands and above the top band (to 3/4) nothing is feasible
    gap = np.linspace(f.bands[0].c_tilde_high, top.c_tilde_low, 7)[1:-1]
    above = np.linspace(top.c_tilde_high, 0.749, 8)[1:]
    for c in [*gap, *above]:
        assert worst(float(c), n=61) > E_LIMIT, c
    # inside each band (a sample), feasible; the worst amplitude at its middle as reported
    for b in f.bands:
        for c in np.linspace(b.c_tilde_low, b.c_tilde_high, 4)[1:-1]:
            assert worst(float(c), n=61) <= E_LIMIT + E_TOL, c
        e_mid = worst(0.5 * (b.c_tilde_low + b.c_tilde_high))
        assert math.asin(math.sqrt(e_mid / 1.5)) == pytest.approx(b.mid_amplitude, abs=1e-6)
        assert b.mid_amplitude <= b.worst_amplitude <= LIMIT


def test_several_bands_and_fastest_in_the_top_one(tss):
    f, calls = tss
    assert len(f.bands) >= 2
    lows = [b.c_tilde_low for b in f.bands]
    highs = [b.c_tilde_high for b in f.bands]
    assert all(lo < hi for lo, hi in zip(lows, highs, strict=True))
    assert all(h < lo for h, lo in zip(highs[:-1], lows[1:], strict=True))  # disjoint, sorted
    assert f.c_tilde == max(highs) == f.bands[-1].c_tilde_high
    # the independent audit of issue 10: the band [0.4296, 0.4668], t_r ~ 4264 s, beats the
    # monotonic answer 0.3748 (5310 s) that is the first band's top edge
    assert f.bands[-1].c_tilde_low == pytest.approx(0.4296, abs=1e-4)
    assert f.c_tilde == pytest.approx(0.4668, abs=1e-4)
    assert f.bands[0].c_tilde_high == pytest.approx(0.3748, abs=1e-4)
    assert f.t_reel == pytest.approx(4264, abs=2)
    b = f.bands[-1]
    assert b.t_reel_low == pytest.approx(f.t_reel, rel=1e-12)
    assert b.relative_width == pytest.approx((b.c_tilde_high - b.c_tilde_low)
                                             / (b.c_tilde_high + b.c_tilde_low))
    assert f.next_c_tilde > f.c_tilde
    assert calls and calls[-1][0] == calls[-1][1] and len(calls) == calls[-1][1]


def tension_series(c, th0, law="exponential", hold=0.0, samples=20001):
    """Independent tension T / (m_bar Omega^2 L_i) along a reel-in (and a hold), at
    ``samples`` evenly spaced times of each phase."""
    tau_r = math.log(R) / c
    g = log_rate(c, law, tau_r)

    def f(t, y):
        return [y[1], -2.0 * g(t) * (1.0 + y[1]) - 1.5 * math.sin(2.0 * y[0])]

    sol = solve_ivp(f, (0.0, tau_r), [th0, 0.0], method="DOP853", rtol=1e-11, atol=1e-12,
                    dense_output=True)
    t = np.linspace(0.0, tau_r, samples)
    x1, x2 = sol.sol(t)
    if law == "exponential":
        ell, acc = np.exp(-c * t), c * c * np.exp(-c * t)
    else:
        ell, acc = 1.0 + (-(1.0 - 1.0 / R) / tau_r) * t, 0.0 * t
    out = [ell * (x2**2 + 2 * x2 + 3 * np.cos(x1) ** 2) - acc]
    if hold:
        def p(t, y):
            return [y[1], -1.5 * math.sin(2.0 * y[0])]

        h = solve_ivp(p, (0.0, hold), sol.y[:, -1], method="DOP853", rtol=1e-11,
                      atol=1e-12, dense_output=True)
        y1, y2 = h.sol(np.linspace(0.0, hold, samples))
        out.append((y2**2 + 2 * y2 + 3 * np.cos(y1) ** 2) / R)
    return np.concatenate(out)


def test_tension_min_matches_an_independent_integration(tss):
    f, _ = tss
    # tension scale m_bar Omega^2 L_i in N
    m_bar = 1e5 * 518.0 / (1e5 + 518.0)
    scale = m_bar * OMEGA**2 * 20.7e3
    # 11 starts across the window, its ends included: the least tension is at an end here
    # (41 starts gave the same minimum to all 16 digits)
    _, th0 = window_energies(f.c_tilde, n=11)
    # every start over the reel-in plus a hold of one orbit (2 pi: longer than the libration
    # period, ~3.6), so the libration's own tension minimum is in it
    t_min = min(tension_series(f.c_tilde, float(x), hold=2 * math.pi).min() for x in th0)
    assert t_min * scale == pytest.approx(f.tension_min, rel=2e-3)
    assert t_min > 0


@pytest.mark.parametrize("law", ["exponential", "uniform"])
def test_reel_tension_screen_against_an_independent_integration(law):
    from tetherdyn.mission.design import _Search

    s = _Search(Mission(**TSS, amplitude_limit=LIMIT, law=law), ERROR, None)
    c, th0 = 0.45, 0.3
    n = math.ceil(math.log(R) / c / 0.05)  # the screen's samples, 0.05 apart in tau
    t = tension_series(c, th0, law, samples=n + 1)
    # the same sample times of the same solution: agreement to the integrators' error
    assert s.reel_tension(c, th0) == pytest.approx(t.min(), rel=1e-8)


@pytest.mark.parametrize("amp_deg", [5.0, 25.0, 40.0, 60.0])
def test_hold_tension_factor_against_a_libration(amp_deg):
    a = math.radians(amp_deg)

    def p(t, y):
        return [y[1], -1.5 * math.sin(2.0 * y[0])]

    sol = solve_ivp(p, (0.0, 8.0), [a, 0.0], method="DOP853", rtol=1e-12, atol=1e-13,
                    dense_output=True)  # 8 > the libration period (<= ~4.5 below 60 deg)
    x1, x2 = sol.sol(np.linspace(0.0, 8.0, 200001))
    brute = float(np.min(x2**2 + 2 * x2 + 3 * np.cos(x1) ** 2))
    assert hold_tension_factor(1.5 * math.sin(a) ** 2) == pytest.approx(brute, abs=1e-6)


def test_uniform_law_fastest_by_an_independent_check(tss_uniform):
    f = tss_uniform
    # the start stays the exponential law's lower equilibrium, reeled in at a uniform rate
    assert worst(f.c_tilde, "uniform") <= E_LIMIT + E_TOL
    assert worst(f.c_tilde + 10 * EDGE_TOL, "uniform") > E_LIMIT + E_TOL
    for c in np.linspace(f.c_tilde, 0.749, 8)[1:]:
        assert worst(float(c), "uniform", n=61) > E_LIMIT, c
    # the monotonic search answered 47547 s (issue 10: about 6x too slow)
    assert f.t_reel < 47547 / 5 and len(f.bands) > 2
    assert f.c_tilde == f.bands[-1].c_tilde_high


def test_cli_fastest_json_and_table(tss, monkeypatch, designs_once):
    f, _ = tss
    seen = []

    def same_search(m, err, **kwargs):  # the search is the fixture's (tested above)
        seen.append((m, err))
        return f

    monkeypatch.setattr("tetherdyn.mission.design.fastest", same_search)
    runner = CliRunner()
    args = ["design", "--preset", "tss-1r", "--amplitude-limit", "25deg", "--fastest",
            "--angle-error", "1deg"]
    res = runner.invoke(cli, [*args, "--json"])
    m, err = seen[0]
    assert err == pytest.approx(ERROR, rel=1e-15) and m.amplitude_limit == pytest.approx(LIMIT)
    assert (m.altitude, m.mass_a, m.mass_b, m.length_initial, m.length_final) == (
        TSS["altitude"], TSS["mass_a"], TSS["mass_b"], TSS["length_initial"],
        TSS["length_final"])
    assert res.exit_code == 0, res.output
    out = json.loads(res.stdout)
    fj = out["fastest"]
    for k in ("t_reel", "c_tilde", "worst_amplitude", "tension_min"):
        assert fj[k] == pytest.approx(getattr(f, k), rel=1e-9)
    assert len(fj["bands"]) == len(f.bands)
    assert set(fj["bands"][0]) >= {"c_tilde_low", "c_tilde_high", "t_reel_low",
                                   "t_reel_high", "worst_amplitude", "tension_min",
                                   "relative_width"}
    # text output: the decision first, then the bands table, every number with its unit
    from tetherdyn.mission.units import format_quantity

    res = runner.invoke(cli, args)
    assert res.exit_code == 0, res.output
    # the abrupt stop at the answer needs a push: NO-GO (tests/test_fastest_decision.py)
    assert res.stdout.startswith("decision: NO-GO, the exponential law for t_r = "
                                 + format_quantity(f.t_reel, "s"))
    assert "reel rates c~ by band" in res.stdout and "least tension" in res.stdout
    assert format_quantity(f.bands[-1].c_tilde_high, "", 6) in res.stdout
    assert format_quantity(f.bands[-1].tension_min, "N") in res.stdout
    assert "±4.16 %" in res.stdout  # the top band's rate tolerance


def test_cli_fastest_bad_angle_error():
    res = CliRunner().invoke(cli, ["design", "--preset", "tss-1r", "--fastest",
                                   "--angle-error", "-1deg"])
    assert res.exit_code == 2
    lines = res.output.splitlines()
    assert sum(x.startswith("error:") for x in lines) == 1 and "angle error" in res.output
    assert "done in" not in res.output  # refused before any work


PRESET_CASES = [  # (preset inputs, limit, error, law, the old monotonic answer t_r in s)
    (dict(altitude=350e3, mass_a=900.0, mass_b=23.0, length_initial=19.8e3,
          length_final=1.98e3), 15.0, 0.5, "exponential", 7049.7),
    (dict(altitude=1022e3, mass_a=37.7, mass_b=10.8, length_initial=4e3,
          length_final=400.0), 20.0, 1.0, "exponential", 9448.5),
    (dict(altitude=280e3, mass_a=6500.0, mass_b=6.0, length_initial=31.7e3,
          length_final=3.17e3), 40.0, 2.0, "exponential", 5006.8),
]


@pytest.mark.slow
@pytest.mark.parametrize(("preset", "lim", "err", "law", "old"), PRESET_CASES)
def test_other_presets_by_an_independent_check(preset, lim, err, law, old):
    lim, err = math.radians(lim), math.radians(err)
    f = fastest(Mission(**preset, duration=1e4, amplitude_limit=lim, law=law), err)
    e_lim = 1.5 * math.sin(lim) ** 2
    ratio = preset["length_initial"] / preset["length_final"]
    assert ratio == R

    def w(c):
        return float(window_energies(c, law, error=err)[0].max())

    assert w(f.c_tilde) <= e_lim + E_TOL
    assert w(f.c_tilde + 10 * EDGE_TOL) > e_lim + E_TOL
    for c in np.linspace(f.c_tilde, 0.749, 8)[1:]:
        assert w(float(c)) > e_lim, c
    assert f.t_reel < 0.9 * old  # issue 10: 16 to 29 % shorter than the monotonic answer


@pytest.mark.slow
def test_tension_limit_sets_the_top_edge_by_an_independent_check():
    limit_n = 2.79  # N: between the reel-in minimum at the unlimited answer (2.76 N) and
    # the hold's (2.80 N), so the top band's upper edge is set by the tension
    f = fastest(Mission(**TSS, amplitude_limit=LIMIT, tension_limit=limit_n), ERROR)
    m_bar = 1e5 * 518.0 / (1e5 + 518.0)
    scale = m_bar * OMEGA**2 * 20.7e3

    def t_min(c):
        _, th0 = window_energies(c, n=41)
        return scale * min(tension_series(c, float(x), hold=2 * math.pi).min() for x in th0)

    assert f.c_tilde < 0.4668 and f.tension_min == pytest.approx(limit_n, abs=1e-4)
    # 1e-3 in c~ moves the tension by ~6e-3 N, well beyond the ~1e-3 N by which the code's
    # samples (0.05 apart in tau) can miss the true minimum
    assert t_min(f.c_tilde - 1e-3) >= limit_n
    assert t_min(f.c_tilde + 1e-3) < limit_n
    assert worst(f.c_tilde + 1e-3) <= E_LIMIT  # the amplitude alone would still pass there


@pytest.mark.slow
def test_nonzero_initial_rate_by_an_independent_check():
    w = math.radians(0.002)  # rad/s: x2(0) = w / Omega = 0.0302 for every start
    f = fastest(Mission(**TSS, amplitude_limit=LIMIT, omega0=w), ERROR)
    w0 = w / OMEGA

    def worst_w(c):
        n = 201
        centre = 0.5 * math.asin(4.0 * c / 3.0)
        th0 = np.linspace(centre - ERROR, centre + ERROR, n)

        def rhs(t, y):
            return np.concatenate([y[n:], 2.0 * c * (1.0 + y[n:]) - 1.5 * np.sin(2.0 * y[:n])])

        sol = solve_ivp(rhs, (0.0, math.log(R) / c), np.concatenate([th0, np.full(n, w0)]),
                        method="DOP853", rtol=1e-11, atol=1e-12)
        return float(np.max(0.5 * sol.y[n:, -1] ** 2 + 1.5 * np.sin(sol.y[:n, -1]) ** 2))

    assert worst_w(f.c_tilde) <= E_LIMIT + E_TOL
    assert worst_w(f.c_tilde + 10 * EDGE_TOL) > E_LIMIT + E_TOL
    assert worst_w(f.bands[-1].c_tilde_low - 10 * EDGE_TOL) > E_LIMIT + E_TOL
    for c in np.linspace(f.c_tilde, 0.749, 8)[1:]:
        assert worst_w(float(c)) > E_LIMIT, c
