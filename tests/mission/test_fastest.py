"""``design --fastest``: every feasible band of c~, and the global fastest, against an
independent integration (issues 22/23: the stop is designed, the start is the robust start
of its window).

The reference here is written from model notes sections 2 and 4 and docs/guide/model.md's "The
stop of the reel", and shares no code with tetherdyn: scipy's DOP853 (rtol 1e-11) on

    x2' = -2 (L~'/L~)(1 + x2) - (3/2) sin 2 x1,

with the smooth stop ramp of duration D written out as a warped time p(tau): p = tau before
tau_1 = tau_r - D/2, and p = tau_1 + D (s/2 + sin(pi s) / (2 pi)), s = (tau - tau_1)/D,
across the ramp (the reel stops at tau_1 + D = tau_r + D/2, where p = tau_r). Then
L~ = f(p) (exponential f = exp(-c~ p); uniform f = 1 + slope p, slope = -(1 - 1/R)/tau_r),
L~' = f'(p) p', L~'' = f''(p) p'^2 + f'(p) p'', p' = (1 + cos pi s)/2,
p'' = -(pi / 2D) sin pi s, and the rigid tension T / (m_bar Omega^2 L_i) =
L~ (x2^2 + 2 x2 + 3 cos^2 x1) - L~''. The integration is split at the ramp's edges (where
p''' jumps). Many starts are integrated at once as one vector system (the step is shared;
scipy's RMS error norm then bounds the error of each start by about sqrt(n) rtol, still
~1e-9 in E).

A start is acceptable by this reference when it ends (after the stop, at constant length)
with E = x2^2/2 + (3/2) sin^2 x1 <= (3/2) sin^2(limit) and |x1| < pi/2 (x1 is not wrapped, so
a spin that went over the top ends beyond pi/2). The reference window at a c~ is the run of
acceptable starts that holds the lower equilibrium asin(4 c~/3)/2, its edges bisected here.
A c~ is feasible when that window holds theta0 +- error (so its width is at least 2 error)
and the tension stays above the limit through the stop from theta0 +- error and theta0.
The code's designed ramp D, or its start theta0, may be taken as an INPUT of the reference;
the verdict is always the reference's.
"""

import json
import math
from dataclasses import replace

import numpy as np
import pytest
from click.testing import CliRunner
from scipy.integrate import solve_ivp
from scipy.optimize import minimize_scalar

from tetherdyn.cli import cli
from tetherdyn.mission.bands import EDGE_TOL, hold_tension_factor
from tetherdyn.mission.design import design
from tetherdyn.mission.search import fastest
from tetherdyn.mission.spec import Mission
from tetherdyn.mission.start_stop import plan, reel_tension

# TSS-1R (src/tetherdyn/mission/config.py): 300 km, 1e5 kg + 518 kg, 20.7 km -> 2.07 km.
TSS = dict(altitude=300e3, mass_a=1e5, mass_b=518.0, length_initial=20.7e3,
           length_final=2.07e3, duration=3 * 3600.0)
R = 10.0
LIMIT, ERROR = math.radians(25.0), math.radians(1.0)
E_LIMIT = 1.5 * math.sin(LIMIT) ** 2
#: Starts of the independent window check.
N_STARTS = 301
#: Integration error of the independent check in E (rtol 1e-11 over reel-ins of a few tau,
#: with the sqrt(n) of the shared RMS norm: ~1e-9), with a factor 10 of room.
E_TOL = 1e-8


def orbit_rate(altitude):
    """Omega = sqrt(mu / r^3), WGS-84 mu and equatorial radius (the code's Omega, an
    input of the reference for s <-> tau, is checked against it to 1e-9)."""
    return math.sqrt(3.986004418e14 / (6378137.0 + altitude) ** 3)


#: Omega at 300 km (test_design.py works it by hand: 1.1568736e-3 rad/s).
OMEGA = orbit_rate(300e3)
assert abs(OMEGA / 1.1568736e-3 - 1.0) < 1e-7
#: Tension scale m_bar Omega^2 L_i of TSS-1R, N (14.28 N).
SCALE = 1e5 * 518.0 / (1e5 + 518.0) * OMEGA**2 * 20.7e3
RTOL, ATOL = 1e-11, 1e-12


# ---------------------------------------------------------------------------------------
# The independent reference
# ---------------------------------------------------------------------------------------

def length_law(c, law, ramp, ratio=R):
    """(L~, L~', L~'') at tau (scalar or array) of the law with the smooth stop ramp
    ``ramp`` (tau; > 0), and the ramp's edges (tau_1, tau_end)."""
    tau_r = math.log(ratio) / c
    assert 0.0 < ramp <= 2.0 * tau_r
    t1 = tau_r - 0.5 * ramp
    slope = -(1.0 - 1.0 / ratio) / tau_r

    def terms(tau):
        tau = np.asarray(tau, dtype=float)
        s = np.clip((tau - t1) / ramp, 0.0, 1.0)
        before = tau <= t1
        p = np.where(before, tau, t1 + ramp * (0.5 * s + np.sin(np.pi * s) / (2 * np.pi)))
        p1 = np.where(before, 1.0, 0.5 * (1.0 + np.cos(np.pi * s)))
        p2 = np.where(before, 0.0, -(np.pi / (2.0 * ramp)) * np.sin(np.pi * s))
        if law == "exponential":
            f = np.exp(-c * p)
            f1, f2 = -c * f, c * c * f
        else:
            f, f1, f2 = 1.0 + slope * p, slope + 0.0 * p, 0.0 * p
        return f, f1 * p1, f2 * p1 * p1 + f1 * p2

    return terms, t1, t1 + ramp


def integrate(c, th0, ramp, law="exponential", w0=0.0, hold=0.0, dense=False, ratio=R):
    """All starts ``th0`` at once through the reel-in, its stop (and a hold at the final
    length): the end state (x1, x2) after the stop, and the solutions of each phase."""
    th0 = np.atleast_1d(np.asarray(th0, dtype=float))
    n = th0.size
    terms, t1, t_end = length_law(c, law, ramp, ratio)

    def rhs(t, y):
        ell, d1, _ = terms(t)
        x1, x2 = y[:n], y[n:]
        return np.concatenate([x2, -2.0 * (d1 / ell) * (1.0 + x2) - 1.5 * np.sin(2.0 * x1)])

    def hold_rhs(t, y):
        return np.concatenate([y[n:], -1.5 * np.sin(2.0 * y[:n])])

    y = np.concatenate([th0, np.full(n, float(w0))])
    sols, end = [], None
    for a, b, f in ((0.0, t1, rhs), (t1, t_end, rhs), (t_end, t_end + hold, hold_rhs)):
        if b <= a:
            continue
        sol = solve_ivp(f, (a, b), y, method="DOP853", rtol=RTOL, atol=ATOL,
                        dense_output=dense)
        assert sol.status == 0
        y = sol.y[:, -1]
        sols.append((a, b, f is rhs, sol))
        if b == t_end:
            end = y
    return end[:n], end[n:], sols


def energies(c, th0, ramp, law="exponential", w0=0.0):
    """End energy of each start (inf where it ends beyond +-pi/2, a spin)."""
    x1, x2 = integrate(c, th0, ramp, law, w0)[:2]
    e = 0.5 * x2**2 + 1.5 * np.sin(x1) ** 2
    return np.where(np.abs(x1) < 0.5 * math.pi, e, math.inf)


def least_tension(c, th0, ramp, law="exponential", w0=0.0, hold=0.0, ratio=R):
    """Least tension T / (m_bar Omega^2 L_i) over the reel-in, its stop (and a hold) of
    each start: sampled every 2e-3 tau at full rate and in the hold, 4001 times across the
    ramp, and each sampled minimum refined on the dense output (bounded Brent to 1e-10 tau).
    """
    th0 = np.atleast_1d(np.asarray(th0, dtype=float))
    n = th0.size
    terms, _, _ = length_law(c, law, ramp, ratio)
    sols = integrate(c, th0, ramp, law, w0, hold, dense=True, ratio=ratio)[2]
    out = np.full(n, math.inf)
    for a, b, reeling, sol in sols:
        def tension(t, j, sol=sol, reeling=reeling):
            y = sol.sol(t)
            x1, x2 = y[j], y[n + j]
            if reeling:
                ell, _, d2 = terms(t)
            else:
                ell, d2 = 1.0 / ratio, 0.0
            return ell * (x2 * x2 + 2.0 * x2 + 3.0 * np.cos(x1) ** 2) - d2

        k = 4001 if reeling and a > 0.0 else max(3, math.ceil((b - a) / 2e-3) + 1)
        ts = np.linspace(a, b, k)
        for j in range(n):
            tj = tension(ts, j)
            i = int(np.argmin(tj))
            lo, hi = ts[max(i - 1, 0)], ts[min(i + 1, k - 1)]
            r = minimize_scalar(lambda t, j=j: float(tension(t, j)), bounds=(lo, hi),
                                method="bounded", options={"xatol": 1e-10})
            out[j] = min(out[j], float(tj[i]), float(r.fun))
    return out


def equilibrium(c):
    return 0.5 * math.asin(4.0 * c / 3.0)


def window(c, ramp, law="exponential", e_lim=E_LIMIT, w0=0.0, half=0.12, n=241,
           rounds=4, k=16):
    """The reference window at c~ with the stop ramp ``ramp``: the run of acceptable starts
    holding the lower equilibrium, on a grid of ``n`` starts over +-``half``, each edge then
    narrowed ``rounds`` times by ``k`` starts inside its bracket (the grid's 1e-3 rad / 17^4:
    the edges to ~1.2e-8 rad, the inner ends of the brackets returned). None when the
    equilibrium itself fails."""
    x = equilibrium(c)
    while True:  # the grid widened (same spacing) until the run ends inside it
        th = np.linspace(x - half, x + half, n)  # n odd: th[n // 2] is the equilibrium
        ok = energies(c, th, ramp, law, w0) <= e_lim
        j = n // 2
        if not ok[j]:
            return None
        a, b = j, j
        while a > 0 and ok[a - 1]:
            a -= 1
        while b < n - 1 and ok[b + 1]:
            b += 1
        if a > 0 and b < n - 1:
            break
        assert half < 1.0, "no edge within 1 rad of the equilibrium"
        half, n = 2 * half, 2 * n - 1
    lo, hi = [th[a], th[a - 1]], [th[b], th[b + 1]]  # (inside, outside)
    for _ in range(rounds):
        pl = np.linspace(*lo, k + 2)[1:-1]
        ph = np.linspace(*hi, k + 2)[1:-1]
        good = energies(c, np.concatenate([pl, ph]), ramp, law, w0) <= e_lim
        for pts, g, br in ((pl, good[:k], lo), (ph, good[k:], hi)):
            m = 0
            while m < k and g[m]:
                m += 1
            br[:] = [pts[m - 1] if m else br[0], pts[m] if m < k else br[1]]
    return float(lo[0]), float(hi[0])


# ---------------------------------------------------------------------------------------
# Fixtures
# ---------------------------------------------------------------------------------------

@pytest.fixture(scope="module")
def tss():
    calls = []
    f = fastest(Mission(**TSS, amplitude_limit=LIMIT), ERROR,
                progress=lambda k, n: calls.append((k, n)))
    return f, calls


@pytest.fixture
def designs_once(monkeypatch):
    """Each nominal design computed once in a test: the JSON and the text run of one command
    need the same designs, and :func:`~tetherdyn.mission.design.design` is deterministic (a
    frozen Mission in, the same Design out; its own checks: tests/mission/test_design.py)."""
    import functools

    from tetherdyn.mission import decision
    from tetherdyn.mission import design as design_module

    once = functools.cache(design_module.design)
    monkeypatch.setattr(design_module, "design", once)  # the CLI's nominal design
    monkeypatch.setattr(decision, "design", once)  # nominal_checks' designs


def starts3(f):
    return [f.theta0 - ERROR, f.theta0, f.theta0 + ERROR]


# ---------------------------------------------------------------------------------------
# The answer, its window, its stop and its tension
# ---------------------------------------------------------------------------------------

def test_fastest_is_feasible_by_an_independent_check(tss):
    f, _ = tss
    ramp = f.stop_ramp * OMEGA  # the code's designed ramp, an input of the reference
    # every start across theta0 +- error ends within the limit (the edges are ~1.7e-6 in E
    # inside it here: far beyond E_TOL)
    e = energies(f.c_tilde, np.linspace(f.theta0 - ERROR, f.theta0 + ERROR, N_STARTS), ramp)
    assert e.max() <= E_LIMIT + E_TOL
    # the reference window, bisected here from the lower equilibrium, holds theta0 +- error
    # (to its edges' resolution, 2e-8 rad) and theta0 is central: both margins >= 40 %
    lo, hi = window(f.c_tilde, ramp)
    assert lo <= f.theta0 - ERROR + 2e-8 and hi >= f.theta0 + ERROR - 2e-8
    assert min(f.theta0 - lo, hi - f.theta0) >= 0.4 * (hi - lo)
    # the answer is at the edge of feasibility: the width is 2 error to ~1e-5 (the code's
    # edges are bisected to 1e-6 in c~, which moves the width by ~4e-5 of itself)
    assert (hi - lo) / (2 * ERROR) == pytest.approx(1.0, abs=1e-4)
    assert f.t_reel == pytest.approx(math.log(R) / (f.c_tilde * OMEGA), rel=1e-7)
    # issue 22/23's measured answer (one band from the scan's start to the answer)
    assert f.c_tilde == pytest.approx(0.577971, abs=2e-6)
    assert f.t_reel == pytest.approx(3443.7, abs=0.2)
    assert f.stop_ramp == pytest.approx(469.6, abs=0.2)


def test_tension_min_matches_an_independent_integration(tss):
    f, _ = tss
    ramp = f.stop_ramp * OMEGA
    # through the reel-in and its stop from theta0 - err, theta0 and theta0 + err ...
    reel = least_tension(f.c_tilde, starts3(f), ramp)
    # ... and over a hold of one orbit (2 pi: longer than the libration period, ~3.6)
    # from theta0, whose closed form (hold_tension_factor, tested below) the code adds
    hold = least_tension(f.c_tilde, [f.theta0], ramp, hold=2 * math.pi)
    t_min = min(reel.min(), hold.min()) * SCALE
    assert reel.min() > 0.0
    # the code samples 64 times across the ramp with a parabola through each sampled
    # minimum; measured 2.5e-6 relative (6e-7 N) here, so 1e-5 relative
    assert t_min == pytest.approx(f.tension_min, rel=1e-5)
    # the designed ramp is 1.10 x the shortest safe one: with the shortest, the reference
    # tension still stays >= 0 (the code bisects it to 1e-3 relative, from above) ...
    shortest = ramp / 1.1
    assert least_tension(f.c_tilde, starts3(f), shortest).min() >= 0.0
    # ... and 0.5 % shorter it goes slack (the dip moves by ~2.6 N per unit of ln D, so
    # 5e-3 is ~1.3e-2 N below zero here: far beyond the reference's error)
    assert least_tension(f.c_tilde, starts3(f), 0.995 * shortest).min() < 0.0


def test_worst_amplitude_is_the_window_worst(tss):
    f, _ = tss
    e = energies(f.c_tilde, np.linspace(f.theta0 - ERROR, f.theta0 + ERROR, N_STARTS),
                 f.stop_ramp * OMEGA)
    # the true worst over theta0 +- error, from the dense sampling: at the edge of
    # feasibility it is at an end, the limit itself to ~2e-7 rad (the ends are inside the
    # window by ~2e-7 rad); 1e-6 rad (the code takes the ends by its reference and the
    # window's map-slice cells between)
    assert f.worst_amplitude <= LIMIT and f.amplitude_margin >= 0.0
    assert math.asin(math.sqrt(e.max() / 1.5)) == pytest.approx(f.worst_amplitude, abs=1e-6)


def test_edges_and_above_are_infeasible_by_an_independent_check(tss):
    f, _ = tss
    top = f.bands[-1]

    def infeasible(c):
        # the code's designed ramp at c (an input); the verdict: the reference window
        # (None: the equilibrium itself ends beyond the limit) is narrower than 2 error
        p = plan(c, R, 0.0, "exponential", LIMIT, 0.0, angle_error=ERROR)
        if p.stop_ramp is None:  # no ramp at all keeps the tension: checked elsewhere
            return True
        w = window(c, p.stop_ramp)
        return w is None or w[1] - w[0] < 2 * ERROR

    # 10 x the edge tolerance above the top edge: the width is short of 2 error by ~2.6e-4
    # of itself (9e-6 rad), far beyond the reference edges' 2e-8 rad
    assert infeasible(top.c_tilde_high + 10 * EDGE_TOL)
    # between the bands and above the top band (to 3/4) nothing is feasible
    gaps = [c for a, b in zip(f.bands[:-1], f.bands[1:], strict=True)
            for c in np.linspace(a.c_tilde_high, b.c_tilde_low, 5)[1:-1]]
    for c in [*gaps, *np.linspace(top.c_tilde_high, 0.749, 8)[1:]]:
        assert infeasible(float(c)), c
    # inside each band (a sample), feasible with the code's plan (start and ramp as inputs)
    for b in f.bands:
        for c in np.linspace(b.c_tilde_low, b.c_tilde_high, 4)[1:-1]:
            p = plan(float(c), R, 0.0, "exponential", LIMIT, 0.0, angle_error=ERROR)
            th = np.linspace(p.theta0 - ERROR, p.theta0 + ERROR, 61)
            assert energies(float(c), th, p.stop_ramp).max() <= E_LIMIT + E_TOL, c
            assert least_tension(float(c), [th[0], p.theta0, th[-1]], p.stop_ramp).min() > 0


def test_bands_sorted_disjoint_and_every_edge_and_middle_is_go(tss):
    f, calls = tss
    lows = [b.c_tilde_low for b in f.bands]
    highs = [b.c_tilde_high for b in f.bands]
    assert all(lo < hi for lo, hi in zip(lows, highs, strict=True))
    assert all(h < lo for h, lo in zip(highs[:-1], lows[1:], strict=True))  # disjoint, sorted
    assert f.c_tilde == max(highs) == f.bands[-1].c_tilde_high
    # issue 22's measurement: one band [0.02, 0.577971], open below (the scan's start)
    assert len(f.bands) == 1 and f.bands[0].open_low and lows[0] == 0.02
    b = f.bands[-1]
    assert b.t_reel_low == pytest.approx(f.t_reel, rel=1e-12)
    assert b.relative_width == pytest.approx((b.c_tilde_high - b.c_tilde_low)
                                             / (b.c_tilde_high + b.c_tilde_low))
    assert f.next_c_tilde > f.c_tilde
    assert calls and calls[-1][0] == calls[-1][1] and len(calls) == calls[-1][1]
    # "bands list GO plans only": each band's edges and middle flown by the nominal design
    # with the same angle error and the stop designed there (auto) pass every check
    m = Mission(**TSS, amplitude_limit=LIMIT)
    for b in f.bands:
        for c in (b.c_tilde_low, 0.5 * (b.c_tilde_low + b.c_tilde_high), b.c_tilde_high):
            d = design(replace(m, duration=math.log(R) / (c * OMEGA)), angle_error=ERROR)
            assert d.go, (c, d.checks)
    # the answer flown with its own ramp (issue 22's `design --duration T --stop-ramp D`)
    d = design(replace(m, duration=f.t_reel, rate=None, stop_ramp=f.stop_ramp),
               angle_error=ERROR)
    assert d.go, d.checks
    assert d.theta0 == pytest.approx(f.theta0, abs=1e-9)
    assert d.window_tension_min == pytest.approx(f.tension_min, rel=1e-9)


# ---------------------------------------------------------------------------------------
# The exact tension through a ramp and the hold tension
# ---------------------------------------------------------------------------------------

@pytest.mark.parametrize("law", ["exponential", "uniform"])
@pytest.mark.parametrize("ramp_s", [1.0, 10.0, 60.0, 85.0, 300.0])
def test_reel_tension_against_an_independent_integration(law, ramp_s):
    # the 3 h TSS-1R reel-in (c~ = ln 10 / (Omega 3 h) = 0.18429), from 7.1 deg
    c, th0 = math.log(R) / (OMEGA * 3 * 3600.0), 0.1241
    ramp = ramp_s * OMEGA
    ref = float(least_tension(c, [th0], ramp, law)[0])
    # samples 0.05 tau apart at full rate and 64 across the ramp, each sampled minimum
    # refined by a parabola (its error ~ h^3 T''' / 16 ~ 1e-7 of the dip's scale); the
    # reference's is ~1e-10 (dense output, Brent to 1e-10 tau): 1e-6 relative, with 1e-7 of
    # absolute room for a minimum near zero (the dip of 85 s is at ~0 here)
    assert reel_tension(c, R, th0, 0.0, law, ramp) == pytest.approx(ref, rel=1e-6, abs=1e-7)
    assert reel_tension(c, R, th0, 0.0, law, 0.0) == -math.inf  # abrupt: a push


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


# ---------------------------------------------------------------------------------------
# The command line
# ---------------------------------------------------------------------------------------

def test_cli_fastest_json_and_table(tss, monkeypatch, designs_once):
    f, _ = tss
    seen = []

    def same_search(m, err, **kwargs):  # the search is the fixture's (tested above)
        seen.append((m, err))
        return f

    monkeypatch.setattr("tetherdyn.mission.search.fastest", same_search)
    runner = CliRunner()
    args = ["design", "--preset", "tss-1r", "--amplitude-limit", "25deg", "--fastest",
            "--angle-error", "1deg"]
    res = runner.invoke(cli, [*args, "--json"])
    m, err = seen[0]
    assert err == pytest.approx(ERROR, rel=1e-15) and m.amplitude_limit == pytest.approx(LIMIT)
    assert (m.altitude, m.mass_a, m.mass_b, m.length_initial, m.length_final) == (
        TSS["altitude"], TSS["mass_a"], TSS["mass_b"], TSS["length_initial"],
        TSS["length_final"])
    assert m.stop_ramp == "auto"  # the search designs the stop
    assert res.exit_code == 0, res.output
    out = json.loads(res.stdout)
    # the design rendered is the answer's: its duration, its ramp and its start, GO
    assert out["t_reel"] == pytest.approx(f.t_reel, rel=1e-12)
    assert out["stop_ramp"] == pytest.approx(f.stop_ramp, rel=1e-12)
    assert out["theta0"] == pytest.approx(f.theta0, abs=1e-12)
    assert out["go"] is True and all(out["checks"].values())
    assert {"window_covers_angle_error", "window_tension_above_limit"} <= set(out["checks"])
    d = out["decision"]
    assert d["basis"] == "fastest" and d["go"] is True and d["failed"] == []
    assert d["t_reel"] == pytest.approx(f.t_reel, rel=1e-12)
    assert d["stop_ramp"] == pytest.approx(f.stop_ramp, rel=1e-12)
    fj = out["fastest"]
    for k in ("t_reel", "c_tilde", "worst_amplitude", "tension_min", "stop_ramp", "theta0"):
        assert fj[k] == pytest.approx(getattr(f, k), rel=1e-9)
    assert fj["nominal_checks"]["checks"] == out["checks"]
    assert fj["nominal_checks"]["go"] is True
    assert fj["nominal_checks"]["stop_ramp"] == pytest.approx(f.stop_ramp, rel=1e-12)
    assert out["units"]["fastest.stop_ramp"] == "s"
    assert out["units"]["fastest.theta0"] == "rad"
    assert len(fj["bands"]) == len(f.bands)
    assert set(fj["bands"][0]) >= {"c_tilde_low", "c_tilde_high", "t_reel_low",
                                   "t_reel_high", "worst_amplitude", "tension_min",
                                   "relative_width"}
    # text output: the decision first, then the bands table, every number with its unit
    from tetherdyn.mission.units import format_quantity as q

    res = runner.invoke(cli, args)
    assert res.exit_code == 0, res.output
    assert res.stdout.startswith(
        f"decision: GO, fly the exponential law for t_r = {q(f.t_reel, 's')}, c~ = "
        f"{q(f.c_tilde, '', 6)}, stop ramp {q(f.stop_ramp, 's')}")
    first = res.stdout.splitlines()[0]
    assert (f"the fastest reel-in that tolerates a {q(ERROR, 'rad')} start error"
            in first)
    assert "reel rates c~ by band" in res.stdout and "least tension" in res.stdout
    assert q(f.bands[-1].c_tilde_high, "", 6) in res.stdout
    assert q(f.bands[-1].tension_min, "N") in res.stdout
    # the one band reaches the scan's slowest rate: "open", no width (issue 22.9)
    assert "≤ 0.02 (open)" in res.stdout and "±93.3 %" not in res.stdout


def test_cli_fastest_says_the_ramp_is_designed(tss, monkeypatch, designs_once):
    f, _ = tss
    monkeypatch.setattr("tetherdyn.mission.search.fastest", lambda m, err, **kw: f)
    args = ["design", "--preset", "tss-1r", "--amplitude-limit", "25deg", "--fastest",
            "--angle-error", "1deg"]
    res = CliRunner().invoke(cli, args)
    assert res.exit_code == 0, res.output
    assert " (designed), the fastest reel-in" in res.stdout.splitlines()[0]


def test_cli_fastest_bad_angle_error():
    res = CliRunner().invoke(cli, ["design", "--preset", "tss-1r", "--fastest",
                                   "--angle-error", "-1deg"])
    assert res.exit_code == 2
    lines = res.output.splitlines()
    assert sum(x.startswith("error:") for x in lines) == 1 and "angle error" in res.output
    assert "done in" not in res.output  # refused before any work


# ---------------------------------------------------------------------------------------
# Slow: the uniform law, other presets, a tension limit, a nonzero start rate
# ---------------------------------------------------------------------------------------

def no_ramp_keeps_taut(c, starts, limit, law="exponential", w0=0.0):
    """The reference's verdict on "no stop ramp keeps these starts above ``limit``": the
    least tension stays below it for 40 ramps over (0, 2 tau_r] (geometric from 1e-4
    2 tau_r, as the code's scan, and 15 more over the last factor 2)."""
    longest = 2.0 * math.log(R) / c
    ramps = np.concatenate([np.geomspace(1e-4, 1.0, 25), np.linspace(0.5, 1.0, 15)])
    return all(least_tension(c, starts, longest * x, law, w0).min() < limit for x in ramps)


def check_fastest(f, *, law="exponential", lim=LIMIT, err=ERROR, w0=0.0, tension_nd=0.0,
                  omega=OMEGA, edges=True):
    """The reference's verdicts on a fastest answer ``f`` (nondimensional ``tension_nd``
    limit): the answer feasible; 10 x EDGE_TOL above it, in every gap and above the top
    band (to 3/4) infeasible, with the code's plan (start, ramp) at each c~ as input."""
    e_lim = 1.5 * math.sin(lim) ** 2
    assert f.rate / f.c_tilde == pytest.approx(omega, rel=1e-9)
    ramp = f.stop_ramp * omega
    th = np.linspace(f.theta0 - err, f.theta0 + err, 201)
    assert energies(f.c_tilde, th, ramp, law, w0).max() <= e_lim + E_TOL
    lo, hi = window(f.c_tilde, ramp, law, e_lim, w0)
    assert lo <= f.theta0 - err + 2e-8 and hi >= f.theta0 + err - 2e-8
    assert min(f.theta0 - lo, hi - f.theta0) >= 0.4 * (hi - lo)
    t = least_tension(f.c_tilde, [th[0], f.theta0, th[-1]], ramp, law, w0)
    assert t.min() > 0.0 and t.min() >= tension_nd * (1 - 1e-6)
    if not edges:
        return

    def infeasible(c):
        p = plan(c, R, w0, law, lim, tension_nd, angle_error=err)
        if p.stop_ramp is None:  # the code says no ramp keeps the error window taut
            x = equilibrium(c) if p.theta0 is None else p.theta0
            return no_ramp_keeps_taut(c, [x - err, x, x + err], max(tension_nd, 0.0),
                                      law, w0)
        w = window(c, p.stop_ramp, law, e_lim, w0)
        return w is None or w[1] - w[0] < 2 * err

    top = f.bands[-1]
    assert infeasible(top.c_tilde_high + 10 * EDGE_TOL)
    gaps = [c for a, b in zip(f.bands[:-1], f.bands[1:], strict=True)
            for c in np.linspace(a.c_tilde_high, b.c_tilde_low, 5)[1:-1]]
    for c in [*gaps, *np.linspace(top.c_tilde_high, 0.749, 8)[1:]]:
        assert infeasible(float(c)), c


@pytest.mark.slow  # ~13 s: its own fastest search
def test_uniform_law_fastest_by_an_independent_check():
    f = fastest(Mission(**TSS, amplitude_limit=LIMIT, law="uniform"), ERROR)
    # the start window still holds the exponential law's lower equilibrium, reeled in at
    # a uniform rate
    check_fastest(f, law="uniform")
    assert f.c_tilde == f.bands[-1].c_tilde_high and len(f.bands) > 2
    # measured here (TSS-1R 25 deg / 1 deg): c~ 0.390372, 5099 s, ten bands
    assert f.c_tilde == pytest.approx(0.390372, abs=2e-6)


#: (preset, limit deg, error deg, the answer's c~ and t_r (s), its bands): issue 22's
#: measurements (TiPS 0.4839 / 4798 s there, before the robust start; 0.484087 / 4797 s
#: now), pinned to 1e-4 in c~ and 1 s.
PRESET_CASES = [
    ("seds-2", 15.0, 0.5, 0.3760, 5352.0, None),
    ("tips", 20.0, 1.0, 0.48409, 4797.0, 2),
    ("yes2", 40.0, 2.0, None, None, None),
]


@pytest.mark.slow
@pytest.mark.parametrize(("name", "lim", "err", "c_tilde", "t_reel", "bands"), PRESET_CASES)
def test_other_presets_by_an_independent_check(name, lim, err, c_tilde, t_reel, bands):
    from tetherdyn.mission.config import preset

    lim, err = math.radians(lim), math.radians(err)
    m = Mission(**{**preset(name), "amplitude_limit": lim})
    assert m.length_initial / m.length_final == pytest.approx(R)
    f = fastest(m, err)
    check_fastest(f, lim=lim, err=err, omega=orbit_rate(m.altitude))
    if c_tilde is not None:
        assert f.c_tilde == pytest.approx(c_tilde, abs=1e-4)
        assert f.t_reel == pytest.approx(t_reel, abs=1.0)
    if bands is not None:
        assert len(f.bands) == bands


@pytest.fixture(scope="module")
def tension_limited():
    # 2.9 N: above the hold tension at the 25 deg limit (2.80 N), below the full-rate
    # tension near the end of the reel-in; the ramp designed for it is long (~3100 s)
    return fastest(Mission(**TSS, amplitude_limit=LIMIT, tension_limit=2.9), ERROR)


@pytest.mark.slow
def test_tension_limit_answer_by_an_independent_check(tension_limited):
    f, limit_n = tension_limited, 2.9
    check_fastest(f, tension_nd=limit_n / SCALE, edges=False)
    ramp = f.stop_ramp * OMEGA
    reel = least_tension(f.c_tilde, starts3(f), ramp)
    hold = least_tension(f.c_tilde, [f.theta0], ramp, hold=2 * math.pi)
    t_min = min(reel.min(), hold.min()) * SCALE
    assert t_min >= limit_n * (1 - 1e-6)
    assert t_min == pytest.approx(f.tension_min, rel=1e-5)  # as the default test's


@pytest.mark.slow
@pytest.mark.xfail(reason="the top edge is where the first-pass ramp search (around the "
                   "equilibrium +- err) finds no ramp, but its geometric scan (factor 1.47) "
                   "misses a passing interval of ramps (~0.70-0.83 x 2 tau_r just above the "
                   "edge, by the reference and by reel_tension itself); see the report",
                   strict=True)
def test_tension_limit_edge_by_an_independent_check(tension_limited):
    check_fastest(tension_limited, tension_nd=2.9 / SCALE)


@pytest.mark.slow
def test_nonzero_initial_rate_by_an_independent_check():
    w = math.radians(0.002)  # rad/s: x2(0) = w / Omega = 0.0302 for every start
    f = fastest(Mission(**TSS, amplitude_limit=LIMIT, omega0=w), ERROR)
    check_fastest(f, w0=w / OMEGA)
    if len(f.bands) > 1:  # the top band's lower edge: 10 EDGE_TOL below it, infeasible
        c = f.bands[-1].c_tilde_low - 10 * EDGE_TOL
        p = plan(c, R, w / OMEGA, "exponential", LIMIT, 0.0, angle_error=ERROR)
        w_ = None if p.stop_ramp is None else window(c, p.stop_ramp, w0=w / OMEGA)
        assert w_ is None or w_[1] - w_[0] < 2 * ERROR


def test_the_shortest_ramp_needs_a_start():
    """No start is no question: the search refuses it, where it returned the shortest
    candidate (every start of none passes)."""
    from tetherdyn.mission.start_stop import shortest_stop_ramp
    from tetherdyn.numerics.planar import reference_shortest_ramp
    from tetherdyn.numerics.primitives import LAW_EXPONENTIAL, law_params

    with pytest.raises(ValueError, match="at least one start angle"):
        shortest_stop_ramp(0.18429, 10.0, [], 0.0, "exponential", 0.0)
    for starts, ramps in ((np.empty(0), np.geomspace(1e-3, 1.0, 5)),
                          (np.array([0.1]), np.empty(0))):
        with pytest.raises(ValueError, match="at least one start and one candidate"):
            reference_shortest_ramp(starts, 0.0, LAW_EXPONENTIAL,
                                    law_params(LAW_EXPONENTIAL, 0.18429, 10.0), 0.0, ramps,
                                    1e-3, 0.05, 64, 1e-10, 1e-12)
