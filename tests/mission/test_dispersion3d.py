"""3-D dispersions: the minimum tension (N), P(slack) and the out-of-plane amplitude of 3-D
samples, against an independent scipy Monte Carlo.

The independent Monte Carlo is written here, in Cartesian Hill-frame form (not the
production unit-vector code): the reduced mass's relative position rho, with
rho'' = a0 - T rho / L~, a0 = -2 z x rho' + diag(3, 0, -1) rho and the tension from the
constraint |rho| = L~, T = (rho.a0 + |rho'|^2 - L~ L~'' - L~'^2) / L~ (nondimensional, in
m_bar Omega^2 L_i). All samples are one vector: the reel-in in a per-sample rescaled time
s = tau / tau_r, then the hold (one orbit, 2 pi, the mission's default) after the abrupt
stop removes the radial velocity (model notes section 8). scipy's DOP853 at rtol 1e-11;
the tension sampled 1e-3 apart in s (the least sample, its parabola refinement), |phi| =
asin(|rho_z| / |rho|) over the hold.

Tolerances:
- sample by sample (the same draws, passed in as ``z``): the least tension within 2e-4 of
  the hanging tension 3/R (the engine's measured worst error is 1e-4 of it, the
  reference's sampling error ~1e-6) and max |phi| within 2e-4 rad;
- statistically (independent draws): with the production's P(slack) p from N = 4000
  samples and k of the reference's 400 below the limit, a binomial test of k against p
  (p-value > 1e-3, two-sided; the production's own error, sqrt(p(1-p)/4000) ~ 0.008, is
  well inside the reference's ~0.024); each tension percentile q_p of the production
  must hold a fraction of the reference samples below it consistent with p (the same
  test).
"""

from __future__ import annotations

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
from tetherdyn.mission.dispersion import dispersion
from tetherdyn.mission.dispersion_sampling import Sigmas, draws
from tetherdyn.mission.spec import Mission

# The 3-D dispersion's batch kernel takes ~3-7 s of a core to compile cold: the slow
# set (CI runs it), to keep the default suite within 90 s.
pytestmark = pytest.mark.slow

#: TSS-1R's orbit and masses, a 10:1 reel-in in 3 h (c~ = 0.184), abrupt stop, one orbit's
#: hold; the tension limit sits near the median least tension so that P(slack) ~ 0.4.
MISSION = Mission(altitude=300e3, mass_a=1e5, mass_b=518.0, length_initial=20.7e3,
                  length_final=2.07e3, duration=3 * 3600.0, tension_limit=3.0,
                  stop_ramp=0.0)
SIGMAS = Sigmas(theta=math.radians(3.0), rate=math.radians(5e-4), c=0.02,
                length_final=0.01, phi=math.radians(3.0), phi_rate=1e-5)
N_PAIRED, N_REF, N_PROD = 60, 400, 4000
P_MIN = 1e-3


def independent_mc(m, sig, z):
    """(least tension, max |phi| over the hold, ratio) per sample, nondimensional."""
    omega = scaling.orbital_rate_at_altitude(m.altitude)
    c = math.log(m.length_initial / m.length_final) / m.duration
    ct = c * (1.0 + sig.c * z[2]) / omega
    ratio = m.length_initial / (m.length_final * (1.0 + sig.length_final * z[3]))
    th = 0.5 * math.asin(4.0 * c / omega / 3.0) + sig.theta * z[0]  # the lower equilibrium
    w = sig.rate * z[1] / omega
    ph, dph = sig.phi * z[4], sig.phi_rate * z[5] / omega
    tau_r = np.log(ratio) / ct
    n = z.shape[1]
    e = np.array([np.cos(ph) * np.cos(th), np.cos(ph) * np.sin(th), np.sin(ph)])
    de = np.array([-np.sin(ph) * np.cos(th) * dph - np.cos(ph) * np.sin(th) * w,
                   -np.sin(ph) * np.sin(th) * dph + np.cos(ph) * np.cos(th) * w,
                   np.cos(ph) * dph])

    def tension(r, v, ell, d1, d2):
        a0 = np.array([2.0 * v[1] + 3.0 * r[0], -2.0 * v[0], -r[2]])
        return (np.sum(r * a0, axis=0) + np.sum(v * v, axis=0) - ell * d2 - d1 * d1) / ell, a0

    def lengths(tau, held):
        """(L~, L~', L~'') of every sample at tau, shape (n,) or (n, m)."""
        k = ct.reshape(ct.shape + (1,) * (np.ndim(tau) - 1))
        if held:
            ell = np.ones_like(tau) / ratio.reshape(k.shape)
            return ell, 0.0 * ell, 0.0 * ell
        ell = np.exp(-k * tau)
        return ell, -k * ell, k * k * ell

    def phase(y0, span, held):
        def f(s, y):
            r, v = y[:3 * n].reshape(3, n), y[3 * n:].reshape(3, n)
            ls = lengths(s * span, held)
            t, a0 = tension(r, v, *ls)
            return np.concatenate([(v * span).ravel(), ((a0 - t * r / ls[0]) * span).ravel()])

        sol = solve_ivp(f, (0.0, 1.0), y0, method="DOP853", rtol=1e-11, atol=1e-13,
                        dense_output=True)
        assert sol.success
        s = np.linspace(0.0, 1.0, 1001)
        ys = sol.sol(s)
        r = ys[:3 * n].reshape(3, n, -1)
        v = ys[3 * n:].reshape(3, n, -1)
        t = tension(r, v, *lengths(s[None, :] * span[:, None], held))[0]  # (n, samples)
        i = np.argmin(t, axis=1)
        lo = t[np.arange(n), i]
        inner = (i > 0) & (i < s.size - 1)
        j = np.flatnonzero(inner)
        y0_, y1_, y2_ = t[j, i[j] - 1], t[j, i[j]], t[j, i[j] + 1]
        den = y0_ - 2.0 * y1_ + y2_
        lo[j] = np.minimum(lo[j], y1_ - (y2_ - y0_) ** 2 / (8.0 * np.where(den > 0, den,
                                                                            np.inf)))
        phi = np.arcsin(np.abs(r[2]) / np.sqrt(np.sum(r * r, axis=0))).max(axis=1)
        return sol.y[:, -1], lo, phi

    y0 = np.concatenate([e.ravel(), (-ct * e + de).ravel()])
    y1, t_reel, _ = phase(y0, tau_r, False)
    r, v = y1[:3 * n].reshape(3, n), y1[3 * n:].reshape(3, n)
    v = v - np.sum(r * v, axis=0) / np.sum(r * r, axis=0) * r  # the stop's impulse
    _, t_hold, phi = phase(np.concatenate([r.ravel(), v.ravel()]), np.full(n, 2 * math.pi),
                           True)
    return np.minimum(t_reel, t_hold), phi, ratio


@pytest.fixture(scope="module")
def paired():
    z = draws(N_PAIRED, 21)
    r = dispersion(MISSION, N_PAIRED, SIGMAS, seed=21, z=z)
    return r, independent_mc(MISSION, SIGMAS, z)


def test_tension_and_phi_sample_by_sample(paired):
    r, (t_ref, phi_ref, ratio) = paired
    o = r.outcomes
    assert r.engine == "spatial"
    np.testing.assert_allclose(o.tension_min / (3.0 / ratio), t_ref / (3.0 / ratio),
                               rtol=0, atol=2e-4)
    osc = np.isfinite(o.out_of_plane_amplitude)
    assert osc.sum() > N_PAIRED // 2
    np.testing.assert_allclose(o.out_of_plane_amplitude[osc], phi_ref[osc], rtol=0,
                               atol=2e-4)
    # newtons: the JSON percentiles are the order statistics of the scaled minima
    scale = r.tension_scale
    assert r.percentiles["tension_min"]["50"] == pytest.approx(
        float(np.percentile(t_ref * scale, 50, method="inverted_cdf")), rel=1e-3)


@pytest.fixture(scope="module")
def unpaired():
    """The production's N_PROD samples and the reference's N_REF others (other draws)."""
    prod = dispersion(MISSION, N_PROD, SIGMAS, seed=3)
    t_ref, _, _ = independent_mc(MISSION, SIGMAS, draws(N_REF, 4))
    return prod, t_ref


def _p_taut_slack(prod):
    """P(least rigid tension <= the limit): P(slack) but for the abrupt stop's push."""
    return float(np.mean(prod.outcomes.tension_min * prod.tension_scale
                         <= MISSION.tension_limit))


def test_p_slack_and_tension_percentiles_against_an_independent_monte_carlo(unpaired):
    prod, t_ref = unpaired
    # the abrupt stop needs a push from every sample's tether: all slack (issue 22.4)
    assert prod.p_slack == 1.0 and prod.stop_push and prod.p_success == 0.0
    p = _p_taut_slack(prod)
    assert 0.2 < p < 0.8  # well between 0 and 1
    t_ref_n = t_ref * prod.tension_scale
    k = int(np.sum(t_ref_n <= MISSION.tension_limit))
    assert binomtest(k, N_REF, p).pvalue > P_MIN
    for p, q in prod.percentiles["tension_min"].items():
        below = int(np.sum(t_ref_n <= q))
        assert binomtest(below, N_REF, int(p) / 100).pvalue > P_MIN, (p, q, below)


def test_the_percentile_test_can_fail(unpaired):
    """The same binomial tests reject a tension off by 30 % (the least tension's spread is
    wide): they have power here."""
    prod, t_ref = unpaired
    below = int(np.sum(1.3 * t_ref * prod.tension_scale <= prod.percentiles[
        "tension_min"]["50"]))
    assert binomtest(below, N_REF, 0.5).pvalue < P_MIN
    k = int(np.sum(1.3 * t_ref * prod.tension_scale <= MISSION.tension_limit))
    assert binomtest(k, N_REF, _p_taut_slack(prod)).pvalue < P_MIN


def test_same_seed_same_numbers_and_threads_do_not_matter():
    a = dispersion(MISSION, 300, SIGMAS, seed=9, threads=1)
    b = dispersion(MISSION, 300, SIGMAS, seed=9, threads=2)
    sa, sb = a.summary(), b.summary()
    sa.pop("seconds"), sb.pop("seconds")
    assert sa == sb


def test_no_hold_leaves_the_hold_out_of_the_minimum():
    held = dispersion(MISSION, 200, SIGMAS, seed=5)
    bare = dispersion(dataclasses.replace(MISSION, hold=0.0), 200, SIGMAS, seed=5)
    assert np.all(bare.outcomes.tension_min >= held.outcomes.tension_min)
    # the hanging tension at the final length, 3/R, exceeds the reel-in's 3/R - c~^2/R
    assert np.any(bare.outcomes.tension_min > held.outcomes.tension_min)


def test_a_hold_of_one_orbit_is_no_sliver_of_a_failed_piece():
    """The hold is split at its windows (the out-of-plane amplitude's 2 pi, the verdict's
    and the tension's holds); a hold of one orbit as a user writes it, 2 pi / Omega in
    seconds, differs from 2 pi by an ulp at 270 km, and the piece between the two windows
    was a sliver below the least step: every sample whose piece it was failed. A piece
    shorter than any step is empty now (what it would move is below the integrator's
    accuracy)."""
    from tetherdyn.mission.spec import nondimensional

    m = dataclasses.replace(MISSION, altitude=270e3, stop_ramp=240.0)
    w = nondimensional(m)[0]
    assert (2.0 * math.pi / w) * w != 2.0 * math.pi  # the sliver is there
    r = dispersion(dataclasses.replace(m, hold=2.0 * math.pi / w), 200, SIGMAS, seed=0,
                   threads=1)
    assert r.failed == 0
    ref = dispersion(dataclasses.replace(m, hold=2.0 * math.pi / w * (1 + 1e-9)), 200,
                     SIGMAS, seed=0, threads=1)
    assert np.array_equal(r.outcomes.spin, ref.outcomes.spin)  # the same verdicts


def test_cli_3d_dispersion_reports_p_slack(capsys):
    args = ["design", "--preset", "tss-1r", "--tension-limit", "3", "--dispersion", "200",
            "--sigma-theta", "3deg", "--sigma-phi", "3deg", "--json"]
    res = CliRunner().invoke(cli, args)
    assert res.exit_code == 0, res.output
    out = json.loads(res.stdout)["dispersion"]
    assert out["engine"] == "spatial" and 0.0 < out["p_slack"] < 1.0
    assert set(out["percentiles"]["tension_min"]) == {"5", "50", "95", "99"}
    dispersion_table(out, 3.0)
    text = capsys.readouterr().out
    assert "tension <= 3 N" in text and "least tension (N)" in text and "phi 3 deg" in text
