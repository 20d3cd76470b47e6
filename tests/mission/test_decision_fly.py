"""Issue 22: one decision a designer can fly.

The fastest answer is GO and flies as ``design --duration T --stop-ramp D``; shorter
durations are NO-GO; the default design is GO with a designed stop, its start central in
its window; the text, the JSON and the report carry the same decision.

Independent references, written here: the planar dumbbell with the smooth stop ramp
(docs/guide/model.md, "The stop of the reel": p(tau), L~ = exp(-c~ p)) integrated by scipy's
DOP853 at rtol 1e-11, and its rigid tension T = L~ (x2^2 + 2 x2 + 3 cos^2 x1) - L~''
sampled every 0.002 tau (the ramps' dips are >= 0.1 tau wide here, so the samples find the
least tension to ~1e-5 of the dip's depth).
"""

from __future__ import annotations

import json
import math
from dataclasses import replace

import numpy as np
import pytest
from click.testing import CliRunner
from scipy.integrate import solve_ivp

from tetherdyn.cli import cli
from tetherdyn.mission.config import preset
from tetherdyn.mission.design import design
from tetherdyn.mission.search import fastest
from tetherdyn.mission.spec import Mission

ERR = {"tss-1r": (25.0, 1.0), "tips": (20.0, 1.0), "seds-2": (15.0, 0.5)}


def _law(ct: float, ratio: float, ramp: float):
    """(L~, L~', L~'') of the exponential law with the cosine stop ramp, written out."""
    tau_r = math.log(ratio) / ct
    t1 = tau_r - 0.5 * ramp

    def f(t: float) -> tuple[float, float, float]:
        if t <= t1:
            p, p1, p2 = t, 1.0, 0.0
        elif t < t1 + ramp:
            s = (t - t1) / ramp
            p = t1 + ramp * (0.5 * s + math.sin(math.pi * s) / (2 * math.pi))
            p1 = 0.5 * (1 + math.cos(math.pi * s))
            p2 = -0.5 * math.pi * math.sin(math.pi * s) / ramp
        else:
            p, p1, p2 = tau_r, 0.0, 0.0
        ell = math.exp(-ct * p)
        return ell, -ct * ell * p1, ct * ct * ell * p1 * p1 - ct * ell * p2

    return f, t1 + ramp


def _reference(ct: float, ratio: float, theta0: float, ramp: float) -> tuple[float, float]:
    """(end energy, least tension over the reel-in and stop) by scipy."""
    law, t_end = _law(ct, ratio, ramp)

    def rhs(t, y):
        ell, d1, _ = law(t)
        return [y[1], -2 * (d1 / ell) * (1 + y[1]) - 1.5 * math.sin(2 * y[0])]

    ts = np.arange(0.0, t_end, 0.002)
    ts = np.append(ts, t_end)
    sol = solve_ivp(rhs, (0.0, t_end), [theta0, 0.0], method="DOP853", rtol=1e-11,
                    atol=1e-13, t_eval=ts)
    x1, x2 = sol.y
    tens = []
    for t, a, b in zip(ts, x1, x2, strict=True):
        ell, _, d2 = law(t)
        tens.append(ell * (b * b + 2 * b + 3 * math.cos(a) ** 2) - d2)
    return 0.5 * x2[-1] ** 2 + 1.5 * math.sin(x1[-1]) ** 2, min(tens)


def _mission(name: str) -> Mission:
    lim, _ = ERR[name]
    return Mission(**{**preset(name), "amplitude_limit": f"{lim}deg"})


@pytest.mark.slow
@pytest.mark.parametrize("name", list(ERR))
def test_fastest_answer_flies_and_shorter_does_not(name):
    m = _mission(name)
    err = math.radians(ERR[name][1])
    f = fastest(m, err)
    at = replace(m, duration=f.t_reel, rate=None, stop_ramp=f.stop_ramp)
    d = design(at, angle_error=err)
    assert d.go, [k for k, ok in d.checks.items() if not ok]
    assert d.stop_ramp == pytest.approx(f.stop_ramp)
    assert d.theta0 == pytest.approx(f.theta0, abs=1e-9)
    # the independent reference at the answer's starts: within the amplitude limit, taut
    e_lim = 1.5 * math.sin(m.amplitude_limit) ** 2
    ramp = f.stop_ramp * d.orbit_rate
    for th in (d.theta0 - err, d.theta0, d.theta0 + err):
        e, t_min = _reference(d.c_tilde, d.ratio, th, ramp)
        # the window's edges are bisected to 1e-9 rad; the energy there can be at the limit
        assert e <= e_lim + 1e-6
        assert t_min > 0.0
    for fac in (0.97, 0.9, 0.8):
        short = design(replace(m, duration=f.t_reel * fac, rate=None), angle_error=err)
        assert not short.go, (fac, short.checks)


def _reference_window(ct: float, ratio: float, around: float, ramp: float, e_lim: float,
                      n: int = 121, half: float = 0.06) -> tuple[float, float] | None:
    """The run of starts (scipy, n on around +- half) that end within e_lim, holding
    ``around``."""
    th = np.linspace(around - half, around + half, n)
    ok = np.array([_reference(ct, ratio, x, ramp)[0] <= e_lim for x in th])
    j = n // 2
    if not ok[j]:
        return None
    a, b = j, j
    while a > 0 and ok[a - 1]:
        a -= 1
    while b < n - 1 and ok[b + 1]:
        b += 1
    return float(th[a]), float(th[b])


@pytest.mark.slow
def test_three_percent_shorter_has_no_window_by_an_independent_scan():
    """TSS-1R 25 deg / 1 deg: at 3 % shorter than the answer, scipy finds the run of starts
    holding the equilibrium narrower than 2 deg (spacing 1e-3 rad: +-1 cell)."""
    m = _mission("tss-1r")
    err = math.radians(1.0)
    f = fastest(m, err)
    short = design(replace(m, duration=0.97 * f.t_reel, rate=None), angle_error=err)
    e_lim = 1.5 * math.sin(m.amplitude_limit) ** 2
    w = _reference_window(short.c_tilde, short.ratio, short.theta_lower,
                          short.stop_ramp * short.orbit_rate, e_lim)
    assert w is None or w[1] - w[0] < 2 * err - 1e-3


@pytest.fixture(scope="module")
def default_run(tmp_path_factory):
    out = tmp_path_factory.mktemp("report") / "rep"
    r = CliRunner().invoke(cli, ["design", "--preset", "tss-1r", "--json", "--report",
                                 str(out)])
    assert r.exit_code == 0, r.output
    text = CliRunner().invoke(cli, ["design", "--preset", "tss-1r"])
    assert text.exit_code == 0, text.output
    return json.loads(r.output[r.output.index("{"):]), text.output, (out / "index.html")


def test_default_design_is_go_with_a_designed_stop(default_run):
    out, text, page = default_run
    assert out["go"] and out["decision"]["go"]
    assert out["stop_ramp_designed"] and out["stop_ramp"] > 0
    # the designed ramp is 10 % over the shortest safe one
    assert out["stop_ramp"] == pytest.approx(1.1 * out["recommended_stop_ramp"], rel=1e-9)
    assert out["decision"]["stop_ramp"] == out["stop_ramp"]
    assert "rate" in out and "orbit_rate" in out and out["c"] == out["rate"]
    assert any("deprecated" in w for w in out["warnings"])
    # the text and the report carry the same decision, duration and ramp
    ramp = f"{out['stop_ramp']:.4g} s"
    assert text.splitlines()[1].startswith("decision: GO") or "decision: GO" in text
    assert ramp in text
    html = page.read_text()
    assert "GO" in html and ramp in html.replace("\u2009", " ").replace("&nbsp;", " ")


def test_default_design_start_is_central(default_run):
    out, _, _ = default_run
    lo, hi = out["theta0_margins"]
    width = lo + hi
    assert min(lo, hi) >= 0.4 * width
    w = out["theta0_window"]
    assert w[0] < out["theta0"] < w[1]


def test_abrupt_stop_is_no_go_and_slack():
    m = Mission(**preset("tss-1r"), stop_ramp=0)
    d = design(m)
    assert not d.go and d.slack and d.stop_slack
    assert not d.checks["no_stop_slack"]


def test_designed_ramp_keeps_the_window_taut_by_the_reference():
    """The 3 h TSS-1R plan: scipy's least tension from theta0 +- 1 deg through the designed
    stop is positive, and with the shortest safe ramp / 2 it is not (the ramp matters)."""
    d = design(Mission(**preset("tss-1r")), angle_error=math.radians(1))
    ramp = d.stop_ramp * d.orbit_rate
    err = math.radians(1)
    for th in (d.theta0 - err, d.theta0 + err):
        assert _reference(d.c_tilde, d.ratio, th, ramp)[1] > 0.0
    half = 0.5 * d.recommended_stop_ramp * d.orbit_rate
    assert min(_reference(d.c_tilde, d.ratio, th, half)[1]
               for th in (d.theta0 - err, d.theta0, d.theta0 + err)) < 0.0


@pytest.mark.slow
def test_fastest_honours_theta0_and_its_answer_flies():
    """Issue 23.4: --fastest --theta0 X searches around X: the answer starts there, its
    window holds X +- err, and flown as a design it is GO; by the reference, every start of
    X +- err ends within the limit and taut through the stop."""
    m = replace(_mission("tss-1r"), theta0=math.radians(5.0))
    err = math.radians(1.0)
    f = fastest(m, err)
    assert f.theta0 == pytest.approx(math.radians(5.0), abs=1e-15)
    d = design(replace(m, duration=f.t_reel, rate=None, stop_ramp=f.stop_ramp),
               angle_error=err)
    assert d.go and d.theta0 == pytest.approx(math.radians(5.0), abs=1e-15)
    e_lim = 1.5 * math.sin(m.amplitude_limit) ** 2
    for th in (d.theta0 - err, d.theta0 + err):
        e, t_min = _reference(d.c_tilde, d.ratio, th, f.stop_ramp * d.orbit_rate)
        assert e <= e_lim + 1e-6 and t_min > 0.0


@pytest.mark.slow
@pytest.mark.parametrize("ramp_s", [60.0, 10.0])
def test_fastest_with_a_short_given_ramp_is_taut_by_the_reference(ramp_s):
    """Issue 23.2: with a short given stop ramp (shorter than the fast pass's step, 173 s at
    300 km) the answer and every band edge stay taut through the stop by the reference
    (the code's tension through the ramp is exact, not sampled 0.05 tau apart)."""
    m = replace(_mission("tss-1r"), stop_ramp=ramp_s)
    err = math.radians(1.0)
    f = fastest(m, err)
    omega = math.sqrt(3.986004418e14 / (6378137.0 + 300e3) ** 3)
    ramp = ramp_s * omega
    for b in f.bands:
        for ct in (b.c_tilde_high,) if b.open_low else (b.c_tilde_low, b.c_tilde_high):
            d = design(replace(m, rate=ct * omega, duration=None), angle_error=err)
            assert d.go, (ct, d.checks)
            for th in (d.theta0 - err, d.theta0, d.theta0 + err):
                assert _reference(ct, 10.0, th, ramp)[1] > 0.0, (ct, th)
