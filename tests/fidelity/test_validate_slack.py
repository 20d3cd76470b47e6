"""``validate`` tells the truth about slack (issue 22.8) and which mass is on top (23.6).

The reference is this file's own integration of two point masses in inverse-square gravity
joined by an elastic tether that pulls only (T = EA (l - L0)/L0 where l > L0, else 0), in
inertial Cartesian coordinates of each mass, written from those definitions: no code of the
package's models is used.
"""

import json
import math

import numpy as np
import pytest
from conftest import VALIDATE_FLAGS
from scipy.integrate import solve_ivp

from tetherdyn.fidelity import Manoeuvre
from tetherdyn.fidelity.compare import compare

MU, R_E = 3.986004418e14, 6378.137e3  # model notes section 6
ALT, MA, MB, LI, RATIO, C, TH0 = 300e3, 1e5, 500.0, 20e3, 2.0, 0.5, 0.1
EA = 1e7
HOLD = 0.5  # tau after the reel-in


def reference_elastic(stop_ramp=0.0):
    """(t, tension, l - L0) on a fine grid (s, N, m) of the short retrieval, abrupt stop."""
    assert stop_ramp == 0.0
    rp = R_E + ALT
    n = math.sqrt(MU / rp**3)
    c = C * n  # 1/s
    t_r = math.log(RATIO) / c
    t_end = t_r + HOLD / n
    mbar = MA * MB / (MA + MB)

    def length(t):
        if t < t_r:
            return LI * math.exp(-c * t), -c * LI * math.exp(-c * t)
        return LI / RATIO, 0.0

    def tension(rho, t):
        l0, _ = length(t)
        ell = math.hypot(*rho)
        return EA * (ell - l0) / l0 if ell > l0 else 0.0

    def grav(p):
        r = math.hypot(*p)
        return -MU * p / r**3

    def f(t, s):
        pa, pb, va, vb = s[0:2], s[2:4], s[4:6], s[6:8]
        rho = pa - pb
        ell = math.hypot(*rho)
        pull = tension(rho, t) * rho / ell  # on b toward a; on a toward b
        return np.concatenate([va, vb, grav(pa) - pull / MA, grav(pb) + pull / MB])

    # CM on a circular orbit at perigee, tether at TH0 from the local vertical (a up),
    # turning with the orbit (theta' = 0), reeling in at the law's rate and stretched by
    # the rigid tension at the start, T0 = m_bar Omega^2 L_i (3 cos^2 theta0 - c~^2)
    t0 = mbar * n * n * LI * (3.0 * math.cos(TH0) ** 2 - C * C)
    strain = t0 / EA
    e = np.array([math.cos(TH0), math.sin(TH0)])
    e_perp = np.array([-e[1], e[0]])
    ell0, elld0 = LI * (1 + strain), -c * LI * (1 + strain)
    R, V = np.array([rp, 0.0]), np.array([0.0, math.sqrt(MU / rp)])
    rho, drho = ell0 * e, elld0 * e + ell0 * n * e_perp
    fa, fb = MB / (MA + MB), MA / (MA + MB)
    s0 = np.concatenate([R + fa * rho, R - fb * rho, V + fa * drho, V - fb * drho])
    ts, tens, gap = [], [], []
    s = s0
    for a, b in ((0.0, t_r), (t_r, t_end)):
        sol = solve_ivp(f, (a, b), s, method="DOP853", rtol=1e-11, atol=1e-9,
                        dense_output=True)
        assert sol.status == 0
        t = np.linspace(a, b, 400_001)
        y = sol.sol(t)
        rho_t = y[0:2] - y[2:4]
        ell = np.hypot(rho_t[0], rho_t[1])
        l0 = np.array([length(x)[0] for x in t]) if a == 0.0 else np.full(t.size, LI / RATIO)
        if a == 0.0:
            l0[-1] = LI * math.exp(-c * t_r)  # the reel's own side of the stop
        ts.append(t)
        gap.append(ell - l0)
        tens.append(np.where(ell > l0, EA * (ell - l0) / l0, 0.0))
        s = sol.y[:, -1]
    return np.concatenate(ts), np.concatenate(tens), np.concatenate(gap), n, t_r


def _intervals(t, gap):
    slack = gap <= 0.0
    edges = np.flatnonzero(np.diff(slack.astype(np.int8)))
    starts = [t[k + 1] for k in edges if not slack[k]]
    ends = [t[k + 1] for k in edges if slack[k]]
    if slack[0]:
        starts.insert(0, t[0])
    if slack[-1]:
        ends.append(t[-1])
    return list(zip(starts, ends, strict=True))


@pytest.fixture(scope="module")
def reference():
    return reference_elastic()


@pytest.fixture(scope="module")
def abrupt():
    m = Manoeuvre(altitude=ALT, mass_a=MA, mass_b=MB, length_initial=LI, ratio=RATIO, c=C,
                  theta0=TH0, hold=HOLD)
    return m, compare(m, elastic=EA)


def test_elastic_slack_and_snap_load_match_an_independent_integration(reference, abrupt):
    t, tens, gap, _, t_r = reference
    out = abrupt[1][0]
    ref = _intervals(t, gap)
    assert len(ref) >= 1 and ref[0][0] >= t_r - 1.0  # slack after the stop's push
    s = out["slack_elastic"]
    assert s["count"] == len(ref)
    step = t[1] - t[0]
    assert s["first"] == pytest.approx(ref[0][0], abs=2 * step)
    assert s["last"] == pytest.approx(ref[-1][1], abs=2 * step)
    snap = float(np.max(tens[t >= ref[0][0]]))
    assert s["snap_load_max"] == pytest.approx(snap, rel=1e-3)


def test_validate_reports_slack_verdicts_and_the_snap_load_warning(reference, abrupt):
    t, tens, gap = reference[:3]
    out = abrupt[1][0]
    ref = _intervals(t, gap)
    # libration verdicts as before; slack: one rule, the rigid model slack by its stop's push
    assert out["verdicts_agree"] is True
    assert out["slack_verdicts"] == {"reduced": True, "elastic": True}
    assert out["slack_agree"] is True and out["stop_slack_reduced"] is True
    assert out["upper_mass"] == "a"
    (w,) = out["warnings"]
    assert "elastic model" in w and f"{len(ref)} slack interval" in w
    snap = float(np.max(tens[t >= ref[0][0]]))
    printed = float(w.split("snap load ")[1].split(" N")[0])
    assert printed == pytest.approx(snap, rel=1e-3)
    ratio = float(w.split("(")[2].split(" times")[0])
    assert ratio == pytest.approx(snap / out["tension_max_reduced"], rel=1e-2)


def test_a_smooth_stop_keeps_both_taut_and_no_warning():
    m = Manoeuvre(altitude=ALT, mass_a=MA, mass_b=MB, length_initial=LI, ratio=RATIO, c=C,
                  theta0=TH0, hold=HOLD, stop_ramp=0.5)
    out, _, _ = compare(m, elastic=EA)
    assert out["slack_verdicts"] == {"reduced": False, "elastic": False}
    assert out["slack_agree"] and out["warnings"] == []


def test_rigid_inertial_slack_follows_the_same_rule():
    m = Manoeuvre(altitude=ALT, mass_a=MA, mass_b=MB, length_initial=LI, ratio=RATIO, c=C,
                  theta0=TH0, hold=HOLD)
    out, red, hi = compare(m)
    # the tension stays positive, but the abrupt stop needs a push: -c~/R < 0
    assert red.tension_min > 0 and hi.tension_min > 0
    assert red.slack and hi.slack and red.stop_slack and hi.stop_slack
    assert out["slack_agree"] and out["warnings"] == []


def test_validate_cli_text_and_json(run_cli):
    args = ("validate", "--altitude", "300km", "--mass-a", "1e5kg", "--mass-b", "500kg",
            "--length-initial", "20km", "--ratio", str(RATIO), "--c", str(C), "--theta0",
            str(TH0), "--hold", str(HOLD), "--elastic", "1e7N")
    r = run_cli(*args, "--json")
    assert r.exit_code == 0, r.stderr
    out = json.loads(r.stdout)
    assert out["slack_agree"] is True and out["upper_mass"] == "a"
    assert len(out["warnings"]) == 1 and "snap load" in out["warnings"][0]
    text = run_cli(*args)
    assert text.exit_code == 0, text.stderr
    lines = text.stdout.splitlines()
    assert lines[0].startswith("libration verdicts agree")
    assert lines[1].startswith("slack verdicts agree: reduced slack")
    assert lines[2].startswith("warning: the elastic model") and "snap load" in lines[2]
    assert "mass a" in text.stdout


def test_validate_help_says_mass_a_is_on_top(run_cli):
    r = run_cli("validate", "--help")
    assert r.exit_code == 0 and "the upper one" in r.stdout
    assert VALIDATE_FLAGS[2] == "--mass-a"
