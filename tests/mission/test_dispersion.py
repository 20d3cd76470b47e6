"""Monte Carlo dispersions against an independent Monte Carlo with scipy, closed forms and
scipy's binomial intervals.

The independent Monte Carlo is written here: its own right-hand side
x2' = -2 (L~'/L~)(1 + x2) - (3/2) sin 2 x1 with the exponential law and the smooth stop
(L~'/L~ = -c~ p'(tau), model notes sections 2 and 8), R and c~ per sample, integrated with
scipy's DOP853 at rtol 1e-11 in a per-sample rescaled time s = tau / tau_end (all samples
in one vector), the tension L~ (x2^2 + 2 x2 + 3 cos^2 x1) - L~'' taken on a fine grid of its
dense output, and the hold integrated the same way. It uses the same standard-normal draws
(passed in as ``z``), so the comparison is sample by sample: verdicts must agree exactly
(no sample lies within 1e-6 of the separatrix, checked), not just within a binomial error.
"""

import dataclasses
import json
import math

import numpy as np
import pytest
from click.testing import CliRunner
from scipy.integrate import solve_ivp
from scipy.stats import binomtest

from tetherdyn.cli import cli
from tetherdyn.cli.design import dispersion_table
from tetherdyn.core import scaling
from tetherdyn.mission.design import design
from tetherdyn.mission.dispersion import dispersion, fastest_p_spin
from tetherdyn.mission.dispersion_planar import hold_bracket_min
from tetherdyn.mission.dispersion_result import wilson
from tetherdyn.mission.dispersion_sampling import SIGMA_NAMES, Sigmas, draws, parse_relative
from tetherdyn.mission.spec import Mission

#: TSS-1R's orbit and masses with a 10:1 reel-in in 3 h (c~ = 0.184) and a 4 min smooth stop.
MISSION = Mission(altitude=300e3, mass_a=1e5, mass_b=518.0, length_initial=20.7e3,
                  length_final=2.07e3, duration=3 * 3600.0, stop_ramp=240.0,
                  amplitude_limit=math.radians(45.0), tension_limit=2.0)
#: Large enough errors that P(spin) is about 0.2: well between 0 and 1.
SIGMAS = Sigmas(theta=math.radians(5.0), rate=1e-5, c=0.02, length_final=0.01)
N_INDEPENDENT = 400


def independent_mc(m, sig, z):
    """End energy, state at the end of the reel-in and least tension (nondimensional) per
    sample, from scipy DOP853 with this file's own equations."""
    omega = scaling.orbital_rate_at_altitude(m.altitude)
    c = math.log(m.length_initial / m.length_final) / m.duration
    ct = c * (1.0 + sig.c * z[2]) / omega
    ratio = m.length_initial / (m.length_final * (1.0 + sig.length_final * z[3]))
    x1_star = 0.5 * math.asin(4.0 * c / omega / 3.0)  # recommended start (notes section 5)
    th0 = x1_star + sig.theta * z[0]
    w0 = sig.rate * z[1] / omega
    d = m.stop_ramp * omega
    tau_r = np.log(ratio) / ct
    t1 = tau_r - 0.5 * d
    t_end = tau_r + 0.5 * d
    n = z.shape[1]

    def progress(tau):
        sig_ = np.clip((tau - t1) / d, 0.0, 1.0)
        ramp = tau > t1
        p = np.where(ramp, t1 + d * (sig_ / 2 + np.sin(np.pi * sig_) / (2 * np.pi)), tau)
        p1 = np.where(ramp, (1 + np.cos(np.pi * sig_)) / 2, 1.0)
        p2 = np.where(ramp, -np.pi / 2 * np.sin(np.pi * sig_) / d, 0.0)
        return p, p1, p2

    def f(s, y):
        a, b = y[:n], y[n:]
        tau = s * t_end
        _, p1, _ = progress(tau)
        db = 2.0 * ct * p1 * (1.0 + b) - 1.5 * np.sin(2.0 * a)
        return np.concatenate([b * t_end, db * t_end])

    sol = solve_ivp(f, (0.0, 1.0), np.concatenate([th0, w0 + 0 * th0]), method="DOP853",
                    rtol=1e-11, atol=1e-13, dense_output=True)
    assert sol.success
    a, b = sol.y[:n, -1], sol.y[n:, -1]
    e = 0.5 * b * b + 1.5 * np.sin(a) ** 2
    s = np.linspace(0.0, 1.0, 4001)
    ys = sol.sol(s)
    tau = s[:, None] * t_end[None, :]
    p, p1, p2 = progress(tau)
    ell = np.exp(-ct * p)
    acc = ct * ct * ell * p1 * p1 - ct * ell * p2
    x1, x2 = ys[:n].T, ys[n:].T
    t_reel = (ell * (x2 * x2 + 2 * x2 + 3 * np.cos(x1) ** 2) - acc).min(axis=0)
    # hold: one orbit (the design's default), length 1/R
    hold = 2.0 * math.pi

    def g(tt, y):
        return np.concatenate([y[n:], -1.5 * np.sin(2.0 * y[:n])])

    hs = solve_ivp(g, (0.0, hold), np.concatenate([a, b]), method="DOP853", rtol=1e-11,
                   atol=1e-13, dense_output=True)
    hy = hs.sol(np.linspace(0.0, hold, 4001))
    h1, h2 = hy[:n], hy[n:]
    t_hold = ((h2 * h2 + 2 * h2 + 3 * np.cos(h1) ** 2).min(axis=1)) / ratio
    return e, np.minimum(t_reel, t_hold), ratio


@pytest.fixture(scope="module")
def nominal():
    return design(MISSION)  # simulate(): an independent integrator (adaptive, not the map's)


@pytest.fixture(scope="module")
def paired():
    z = draws(N_INDEPENDENT, 11)
    r = dispersion(MISSION, N_INDEPENDENT, SIGMAS, seed=11, z=z)
    return r, independent_mc(MISSION, SIGMAS, z)


@pytest.mark.slow  # the planar dispersion's lock-step kernel (~10 s of a core to compile cold)
def test_probabilities_match_an_independent_scipy_monte_carlo(paired):
    r, (e_ref, _, _) = paired
    assert 0.1 < r.p_spin < 0.4  # well between 0 and 1
    assert np.all(np.abs(e_ref - 1.5) > 1e-6)  # no verdict beyond double precision
    spin_ref = e_ref >= 1.5
    np.testing.assert_array_equal(r.outcomes.spin, spin_ref)
    e_lim = 1.5 * math.sin(MISSION.amplitude_limit) ** 2
    exceed_ref = spin_ref | (e_ref > e_lim)
    assert r.p_spin == spin_ref.mean()
    assert r.p_exceed == exceed_ref.mean()
    # energies: the fast pass's error is <~1e-3 (maps.SPIN_EXIT_MARGIN's basis); samples
    # retired early as certainly spinning carry a lower bound > 2
    lib = ~spin_ref
    assert np.max(np.abs(r.outcomes.energy[lib] - e_ref[lib])) < 1e-4
    assert np.all(r.outcomes.energy[spin_ref] >= 1.5)


@pytest.mark.slow  # the fast-row method's batch kernel (~3-5 s of a core to compile cold)
def test_lockstep_and_fast_row_methods_agree(paired):
    r, (e_ref, _, _) = paired
    rows = dispersion(MISSION, N_INDEPENDENT, SIGMAS, seed=11, method="rows")
    np.testing.assert_array_equal(rows.outcomes.spin, r.outcomes.spin)
    lib = ~r.outcomes.spin
    # each against the independent reference: the fast pass's energy error
    assert np.max(np.abs(rows.outcomes.energy[lib] - e_ref[lib])) < 1e-4


@pytest.mark.slow  # the planar dispersion's lock-step kernel (~10 s of a core to compile cold)
def test_tension_minimum_matches_the_independent_monte_carlo(paired):
    r, (e_ref, t_ref, ratio) = paired
    # librating samples whose libration period fits in the one-orbit hold (amplitude
    # < 70 deg: period < 5.3 < 2 pi), where the closed-form hold minimum is reached
    ok = e_ref < 1.5 * math.sin(math.radians(70.0)) ** 2
    assert ok.sum() > 200
    # tolerance: 2 % of the hanging tension 3/R (the step-point parabola's O(h^3) error
    # at step 0.2 against the 4001-point dense grid); the median is far tighter
    err = np.abs(r.outcomes.tension_min[ok] - t_ref[ok]) / (3.0 / ratio[ok])
    assert err.max() < 0.02 and np.median(err) < 1e-3
    # near the limit (the second pass at step / 8): the dense grid's own resolution, ~1e-5
    t_lim = MISSION.tension_limit / r.tension_scale
    near = ok & (np.abs(t_ref - t_lim) < 0.02 * 3.0 / ratio)
    assert near.sum() >= 3
    assert np.max(np.abs(r.outcomes.tension_min[near] - t_ref[near]) / (3.0 / ratio[near])) \
        < 1e-4
    scale = r.tension_scale
    slack_ref = t_ref[ok] * scale <= MISSION.tension_limit
    slack = r.outcomes.tension_min[ok] * scale <= MISSION.tension_limit
    # a sample whose minimum lies within 1e-3 relative of the limit may differ
    near = np.abs(t_ref[ok] * scale - MISSION.tension_limit) < 1e-3 * 3.0 / ratio[ok] * scale
    assert np.all((slack == slack_ref) | near)
    assert 0.0 < slack_ref.mean() < 1.0


@pytest.mark.slow  # the planar dispersion's lock-step kernel (~10 s of a core to compile cold)
def test_zero_sigmas_reproduce_the_nominal_design(nominal):
    d = nominal
    # the design's own start (its recommended start may differ from the lower equilibrium)
    r = dispersion(dataclasses.replace(MISSION, theta0=d.theta0), 50, Sigmas(), seed=1)
    assert r.p_spin == 0.0 and r.p_exceed == 0.0
    amp = r.percentiles["amplitude"]
    assert len(set(amp.values())) == 1
    assert amp["50"] == pytest.approx(d.amplitude, abs=1e-6)
    assert r.theta0 == d.theta0
    # the design's tension minimum: reel-in and one orbit's hold, sampled 0.05 apart
    assert r.percentiles["tension_min"]["50"] == pytest.approx(d.tension_min, rel=2e-3)


@pytest.mark.slow  # the planar dispersion's lock-step kernel (~10 s of a core to compile cold)
def test_same_seed_same_numbers_and_thread_count_does_not_matter():
    a = dispersion(MISSION, 300, SIGMAS, seed=5, threads=1).summary()
    b = dispersion(MISSION, 300, SIGMAS, seed=5, threads=2).summary()
    c = dispersion(MISSION, 300, SIGMAS, seed=6).summary()
    for x in (a, b, c):
        for k in ("seconds", "evaluations"):
            x.pop(k)
    assert a == b
    assert a != c
    assert a["sigmas"] == SIGMAS.as_dict() and a["seed"] == 5 and a["samples"] == 300


@pytest.mark.parametrize(("k", "n"), [(0, 20), (1, 20), (7, 40), (20, 20), (123, 1000),
                                      (1, 100000)])
def test_wilson_interval_against_scipy(k, n):
    ci = binomtest(k, n).proportion_ci(0.95, method="wilson")
    assert wilson(k, n) == pytest.approx((ci.low, ci.high), abs=1e-12)


def test_hold_bracket_min_against_brute_force_orbits():
    # sample the orbit E = x2^2/2 + (3/2) sin^2 x1 directly: x1 on a fine grid, x2 from E
    for e in (0.01, 0.1, 0.125, 0.3, 1.0, 1.25, 1.49, 1.51, 1.6, 1.625, 1.7, 2.0, 3.5, 6.0):
        x1 = np.linspace(-math.pi / 2, math.pi / 2, 200001)
        w = 2 * e - 3 * np.sin(x1) ** 2
        x1, w = x1[w >= 0], np.sqrt(w[w >= 0])
        for sign in (1.0, -1.0):
            x2 = sign * w
            brute = (x2 * x2 + 2 * x2 + 3 * np.cos(x1) ** 2).min()
            if e < 1.5:  # a libration visits both signs
                brute = min(brute, (w * w - 2 * w + 3 * np.cos(x1) ** 2).min())
            assert float(hold_bracket_min(e, sign)) == pytest.approx(brute, abs=1e-6), (e, sign)


@pytest.mark.slow  # the planar dispersion's lock-step kernel (~10 s of a core to compile cold)
def test_percentiles_are_ordered_and_cover_their_share(paired):
    r, _ = paired
    for key in ("amplitude", "tension_min"):
        p = [r.percentiles[key][k] for k in ("5", "50", "95", "99")]
        assert p == sorted(p)
    t = r.outcomes.tension_min * r.tension_scale
    for q in ("5", "50", "95"):
        share = np.mean(t <= r.percentiles["tension_min"][q])
        assert share >= int(q) / 100 and share < int(q) / 100 + 2.0 / r.samples
    assert r.percentiles["amplitude"]["99"] == math.inf  # about 20 % spin
    # in the JSON, an infinite percentile is the string "inf" (JSON has no infinity)
    assert json.loads(json.dumps(r.summary()))["percentiles"]["amplitude"]["99"] == "inf"
    assert r.percentiles["amplitude_deg"]["5"] == pytest.approx(
        math.degrees(r.percentiles["amplitude"]["5"]))


def test_draws_are_fixed_rows_whatever_the_sigmas():
    z = draws(10, 3)
    assert z.shape == (len(SIGMA_NAMES), 10)
    np.testing.assert_array_equal(z, np.random.default_rng(3).standard_normal((6, 10)))


def test_parse_relative():
    assert parse_relative("2%", "--sigma-c") == pytest.approx(0.02)
    assert parse_relative(" 0.5 % ", "x") == pytest.approx(0.005)
    assert parse_relative("0.01", "x") == 0.01
    for bad in ("-1%", "two", "nan", "inf%", "%"):
        with pytest.raises(ValueError, match="x"):
            parse_relative(bad, "x")


def test_bad_library_input():
    with pytest.raises(ValueError, match=r"at most 0\.2"):
        dispersion(MISSION, 10, Sigmas(c=0.3))
    with pytest.raises(ValueError, match="sigma theta"):
        dispersion(MISSION, 10, Sigmas(theta=-1.0))
    with pytest.raises(ValueError, match="samples"):
        dispersion(MISSION, 0, SIGMAS)
    with pytest.raises(ValueError, match="shape"):
        dispersion(MISSION, 10, SIGMAS, z=np.zeros((6, 9)))


TSS = ["design", "--preset", "tss-1r"]


@pytest.fixture(scope="module")
def designs_once():
    """Each design computed once in this module: the CLI tests below all fly the tss-1r
    preset's nominal design, and :func:`~tetherdyn.mission.design.design` is deterministic
    (a frozen Mission in, the same Design out; its own checks: tests/mission/test_design.py)."""
    import functools

    from tetherdyn.mission import decision
    from tetherdyn.mission import design as design_module

    once = functools.cache(design_module.design)
    with pytest.MonkeyPatch.context() as mp:
        mp.setattr(design_module, "design", once)  # the CLI's nominal design
        mp.setattr(decision, "design", once)  # nominal_checks' designs
        yield once


@pytest.mark.slow  # the planar dispersion's lock-step kernel (~10 s of a core to compile cold)
def test_cli_json_keys_and_units(capsys, designs_once):
    r = CliRunner().invoke(cli, [*TSS, "--dispersion", "200", "--sigma-theta", "5deg",
                                 "--sigma-rate", "0.0005deg/s", "--sigma-c", "2%",
                                 "--sigma-length-final", "0.01", "--seed", "4", "--json"])
    assert r.exit_code == 0, r.output
    out = json.loads(r.stdout)["dispersion"]
    for key in ("samples", "p_spin", "p_spin_ci", "p_exceed", "p_slack", "percentiles",
                "sigmas", "seed", "p_success", "p_success_ci", "p_fail", "p_fail_ci",
                "stop_ramp", "encoding"):
        assert key in out
    assert out["p_success"] + out["p_fail"] == pytest.approx(1.0)
    # infinite percentiles are the string "inf" (spinning samples), "not computed" is null
    assert '"inf"' in out["encoding"] and "null" in out["encoding"]
    assert out["percentiles"]["out_of_plane_amplitude"] is None
    assert out["samples"] == 200 and out["seed"] == 4
    assert out["sigmas"]["theta"] == pytest.approx(math.radians(5))
    assert out["sigmas"]["rate"] == pytest.approx(math.radians(5e-4))
    assert out["sigmas"]["c"] == pytest.approx(0.02) and out["sigmas"]["length_final"] == 0.01
    lo, hi = out["p_spin_ci"]
    assert lo <= out["p_spin"] <= hi
    assert set(out["percentiles"]["tension_min"]) == {"5", "50", "95", "99"}
    # the text table of the same result (one design run is enough for the CLI's wiring)
    dispersion_table(out, 0.0)
    text = capsys.readouterr().out
    assert "least tension (N)" in text and "final amplitude (deg)" in text
    assert "95 % Wilson" in text and "tension <= 0 N" in text


@pytest.mark.parametrize(("args", "needle"), [
    (["--dispersion", "10", "--sigma-c", "30%"], "at most 0.2"),
    (["--dispersion", "10", "--sigma-theta", "1kg"], "--sigma-theta"),
    (["--dispersion", "10", "--sigma-length-final", "-1%"], "--sigma-length-final"),
    (["--dispersion", "10", "--sigma-phi", "-0.5deg"], "--sigma-phi"),
    (["--sigma-theta", "1deg"], "needs --dispersion"),
    (["--dispersion", "0"], "samples"),
    (["--dispersion", "10", "--seed", "-1"], "--seed"),
    (["--fastest", "--p-spin-max", "0.7", "--sigma-theta", "1deg"], "p_spin_max"),
    (["--p-spin-max", "0.01", "--sigma-theta", "1deg"], "needs --fastest"),
    (["--fastest", "--p-spin-max", "0.01"], "needs the errors"),
    (["--fastest", "--p-fail-max", "0.7", "--sigma-theta", "1deg"], "p_fail_max"),
    (["--p-fail-max", "0.01", "--sigma-theta", "1deg"], "--p-fail-max needs --fastest"),
    (["--fastest", "--p-fail-max", "0.01"], "--p-fail-max needs the errors"),
    (["--fastest", "--p-fail-max", "0.01", "--p-spin-max", "0.01", "--sigma-theta", "1deg"],
     "give one of"),
])
def test_cli_bad_sigma_exits_2_with_one_error_line(args, needle):
    r = CliRunner().invoke(cli, [*TSS, *args, "--json"])
    assert r.exit_code == 2
    lines = r.stderr.strip().splitlines()
    assert len(lines) == 1 and lines[0].startswith("error:") and needle in lines[0], r.stderr
    assert r.stdout == ""


@pytest.mark.slow  # the planar dispersion's lock-step kernel (~10 s of a core to compile cold)
def test_report_figures_show_histograms_and_starts(paired, nominal):
    from tetherdyn.maps.api import retrieval_map
    from tetherdyn.plots.dispersion import plot_dispersion_histograms, plot_dispersion_starts

    r, _ = paired
    fig = plot_dispersion_histograms(r, MISSION.amplitude_limit, MISSION.tension_limit)
    ax_a, ax_t = fig.axes
    librating = np.isfinite(r.outcomes.amplitude).sum()
    assert sum(p.get_height() for p in ax_a.patches) == librating
    assert sum(p.get_height() for p in ax_t.patches) == r.samples
    # the samples that fail a check are stacked apart (the second colour)
    failing = ~np.asarray(r.success)
    fail_bars = [p for p in ax_t.patches if p.get_facecolor() == ax_t.patches[-1].get_facecolor()]
    assert sum(p.get_height() for p in fail_bars) == failing.sum()
    assert "(rad)" in ax_a.get_xlabel() and "(N)" in ax_t.get_xlabel()
    d = nominal
    ds = retrieval_map(np.linspace(-1.5, 1.5, 30), np.linspace(0.02, 0.75, 20), d.ratio)
    fig = plot_dispersion_starts(ds, d, r)
    lines = {ln.get_label(): ln for ln in fig.axes[0].get_lines()}
    spin = lines["sample: spins"].get_xdata().size
    bad = lines["sample: fails a check, librates"].get_xdata().size
    ok = lines["sample: passes"].get_xdata().size
    assert spin == r.outcomes.spin.sum() and spin + bad == failing.sum()
    assert spin + bad + ok == r.samples


@pytest.mark.slow  # the planar dispersion's lock-step kernel (~10 s of a core to compile cold)
def test_fastest_by_p_spin_edge_checked_by_the_independent_monte_carlo():
    target = 0.05
    sig = Sigmas(theta=math.radians(1.0), c=0.02, length_final=0.01)
    f = fastest_p_spin(MISSION, target, sig, seed=2)
    # N = ceil(4 z^2 / target) = 308 samples, the same draws at every rate
    assert f.samples == math.ceil(4 * 1.959963984540054**2 / target)
    assert 0.0 < f.next_c_tilde - f.c_tilde <= 1e-6
    z = draws(f.samples, 2)
    ratio = MISSION.length_initial / MISSION.length_final
    uppers = []
    for ct in (f.c_tilde, f.next_c_tilde):
        m = dataclasses.replace(MISSION, duration=math.log(ratio) / (ct * f.c / f.c_tilde))
        e_ref, _, _ = independent_mc(m, sig, z)
        uppers.append(wilson(int(np.sum(e_ref >= 1.5)), f.samples)[1])
    assert uppers[0] <= target < uppers[1]
    assert f.p_spin_ci[1] == uppers[0]


@pytest.mark.slow  # ~5 s: the deprecated --p-spin-max path (its library twin stays fast)
def test_cli_fastest_by_p_spin_json(designs_once):
    r = CliRunner().invoke(cli, [*TSS, "--fastest", "--p-spin-max", "0.05", "--sigma-theta",
                                 "1deg", "--sigma-c", "2%", "--dispersion", "100", "--json"])
    assert r.exit_code == 0, r.output
    f = json.loads(r.stdout)["fastest"]
    assert f["samples"] == 100 and f["p_spin_max"] == 0.05
    assert f["p_spin_ci"][1] <= 0.05 and f["c_tilde"] < f["next_c_tilde"] <= 0.75
    assert f["t_reel"] == pytest.approx(math.log(10.0) / f["c"])
    assert f["dispersion"]["samples"] == 100 and "p_slack" in f["dispersion"]
    # deprecated for one release: said on stderr and in the JSON's warnings
    assert "--p-spin-max is deprecated; use --p-fail-max" in r.stderr
    assert any("--p-spin-max is deprecated" in w for w in json.loads(r.stdout)["warnings"])


@pytest.mark.slow  # the planar dispersion's lock-step kernel (~10 s of a core to compile cold)
def test_cli_fastest_by_p_fail_json(designs_once):
    r = CliRunner().invoke(cli, [*TSS, "--fastest", "--p-fail-max", "0.05", "--sigma-theta",
                                 "1deg", "--sigma-c", "2%", "--dispersion", "100", "--json"])
    assert r.exit_code == 0, r.output
    assert "deprecated" not in r.stderr
    out = json.loads(r.stdout)
    f = out["fastest"]
    assert f["samples"] == 100 and f["p_fail_max"] == 0.05 and f["criterion"] == "p_fail"
    assert f["p_fail_ci"][1] <= 0.05 and f["c_tilde"] < f["next_c_tilde"] <= 0.75
    # the stop ramp sized for the dispersion (issue 23.3), flown by the answer's dispersion
    assert f["stop_ramp"] > 0.0 and f["dispersion"]["stop_ramp"] == f["stop_ramp"]
    assert f["dispersion"]["p_fail_ci"][1] <= 0.05
    assert out["units"]["fastest.stop_ramp"] == "s"


@pytest.mark.slow  # ~7-13 s: a whole report with its dispersion section (CI: slow checks)
def test_design_report_has_the_dispersion_section(paired, nominal, tmp_path):
    from tetherdyn.reports.design_report import write_report

    r, _ = paired
    page = write_report(nominal, tmp_path / "rep", dpi=50, map_grid=40, dispersion=r)
    text = page.read_text()
    assert "Dispersion (Monte Carlo, 400 samples, seed 11)" in text
    assert 'src="dispersion.png"' in text and 'src="dispersion_starts.png"' in text
    for name in ("dispersion.png", "dispersion_starts.png"):
        assert (tmp_path / "rep" / name).stat().st_size > 1000
    pdf = (tmp_path / "rep" / "report.pdf").read_bytes()  # and the PDF beside the page
    assert pdf[:5] == b"%PDF-" and pdf.rstrip().endswith(b"%%EOF")
    assert f"P(spin) = {r.p_spin:.4g}" in text


SIGMAS_3D = dataclasses.replace(SIGMAS, phi=math.radians(2.0), phi_rate=1e-5)


#: the first 7 of the 16 samples already hold all three verdicts (asserted below); both
#: are slow checks: the 3-D dispersion's batch kernel takes ~3-7 s of a core to compile cold
@pytest.mark.slow
@pytest.mark.parametrize("checked", [7, 16])
def test_spatial_samples_against_the_scipy_3d_simulation(checked):
    from tetherdyn.dynamics.spatial import simulate_spatial

    r = dispersion(MISSION, 16, SIGMAS_3D, seed=4)
    assert r.engine == "spatial" and r.p_slack is not None  # tests/mission/test_dispersion3d.py
    s, o = r.data, r.outcomes
    omega = scaling.orbital_rate_at_altitude(MISSION.altitude)
    states = set()
    for i in range(checked):
        # scipy DOP853 on the unit vector, its own events and hold (20 pi, stopped at the
        # first passage): the verdict must agree; E3 to the engine's fast pass (rtol 1e-7,
        # measured within 2e-6; samples near a verdict are redone at 1e-10) unless the
        # kernel stopped early as certainly spinning (E3 > 5/2: a lower bound)
        ref = simulate_spatial(s.c_tilde[i], s.ratio[i], s.theta0[i], s.omega0[i], s.phi0[i],
                               s.phi_rate0[i], stop_ramp=MISSION.stop_ramp * omega)
        state = ("spinning" if o.spin[i] else "undetermined" if o.undetermined[i]
                 else "oscillating")
        states.add(state)
        assert state == ref.state, i
        if o.energy[i] < 2.5:
            assert o.energy[i] == pytest.approx(ref.energy, abs=1e-5)
        if state == "oscillating":
            # max |phi| over one orbit's hold against simulate's over 20 pi: at most the
            # longer hold's (to the fast pass's 1e-4 rad), and within 3 % of it (the 3-D
            # hold exchanges energy slowly)
            a, b = o.out_of_plane_amplitude[i], ref.out_of_plane_amplitude
            assert b * 0.97 < a <= b + 1e-4
    assert states == {"oscillating", "spinning", "undetermined"}


@pytest.mark.slow  # the 3-D dispersion's batch kernel (~3-7 s of a core to compile cold)
def test_spatial_engine_in_the_planar_limit_gives_the_planar_verdicts(paired):
    r, _ = paired
    tiny = dataclasses.replace(SIGMAS, phi=1e-12)
    z = draws(N_INDEPENDENT, 11)
    r3 = dispersion(MISSION, 200, tiny, seed=11, z=z[:, :200])
    np.testing.assert_array_equal(r3.outcomes.spin, r.outcomes.spin[:200])
    assert not r3.outcomes.undetermined.any()
    lib = ~r3.outcomes.spin
    assert np.max(np.abs(r3.outcomes.energy[lib] - r.outcomes.energy[:200][lib])) < 1e-5
    assert np.nanmax(r3.outcomes.out_of_plane_amplitude[lib]) < 1e-9


@pytest.mark.slow  # the 3-D dispersion's batch kernel (~3-7 s of a core to compile cold)
def test_cli_spatial_dispersion_json_and_table(capsys, designs_once):
    r = CliRunner().invoke(cli, [*TSS, "--dispersion", "40", "--sigma-theta", "2deg",
                                 "--sigma-phi", "1deg", "--sigma-phi-rate", "0.0001deg/s",
                                 "--json"])
    assert r.exit_code == 0, r.output
    out = json.loads(r.stdout)["dispersion"]
    assert out["engine"] == "spatial" and out["p_slack"] is not None
    assert out["sigmas"]["phi"] == pytest.approx(math.radians(1.0))
    assert set(out["percentiles"]["out_of_plane_amplitude"]) == {"5", "50", "95", "99"}
    assert 0.0 <= out["p_undetermined"] <= 1.0
    dispersion_table(out, 0.0)
    text = capsys.readouterr().out
    assert "out-of-plane amplitude (deg)" in text and "not computed in 3-D" not in text
