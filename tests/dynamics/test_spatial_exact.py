"""The 3-D simulate's exact tension extremes and slack intervals, and its work caps.

Reference: an independent Cartesian Hill-frame integration written here, not the production
unit-vector code. The reduced mass's relative position rho (lengths by L_i, time by
1/Omega) obeys the Clohessy-Wiltshire equation with the tension as the force that keeps
|rho| = L~(tau):

    rho'' = a0 - T rho / L~,     a0 = -2 z x rho' + diag(3, 0, -1) rho,
    T = (rho.a0 + |rho'|^2 - L~ L~'' - L~'^2) / L~        (from d^2/dtau^2 |rho|^2 / 2)

(T in m_bar Omega^2 L_i). At the abrupt stop of the exponential law the radial velocity
-c~/R is removed (the impulse of model notes section 8), as the rigid model does. It is
integrated by scipy's DOP853 at rtol 1e-12, its tension sampled every 1e-4 in tau and the
least sample refined by a bounded scalar minimisation on the dense output; the zero
crossings by brentq.

Tolerances: the production run is at rtol 1e-10, the reference at 1e-12; over ~20 time
units the state, hence the tension, could differ by ~1e-8 (measured: minima within 5e-11,
crossings within 2e-10), so extremes are checked to 1e-7 and crossing times to 1e-6 (a
crossing's error is the tension's divided by its slope, measured >= 0.5 here). Sampling
the production series instead (20 per unit tau) misses the minimum by 1e-3 to 1e-1 (the
first case below: 0.0159 sampled against 0.0142), so these tolerances can tell exact from
sampled.
"""

from __future__ import annotations

import math

import numpy as np
import pytest
from click.testing import CliRunner
from scipy.integrate import solve_ivp
from scipy.optimize import brentq, minimize_scalar

from tetherdyn.cli import cli
from tetherdyn.core import limits
from tetherdyn.dynamics.spatial import simulate_spatial

RTOL_REF = 1e-12
DT_REF = 1e-4  # reference tension samples: 1e-4 apart (the minimum is refined after)
TOL_EXTREME = 1e-7
TOL_CROSSING = 1e-6


def _a0(r: np.ndarray, v: np.ndarray) -> np.ndarray:
    return np.array([2.0 * v[1] + 3.0 * r[0], -2.0 * v[0], -r[2]])


def _tension(y, ell, d1, d2):
    """T from the constraint; y of shape (6,) or (6, n)."""
    r, v = y[:3], y[3:]
    dot = np.sum(r * _a0(r, v), axis=0) + np.sum(v * v, axis=0)
    return (dot - ell * d2 - d1 * d1) / ell


def reference(c, ratio, theta0, omega0, phi0, dphi0, hold):
    """[(t0, t1, tension(t), dense solution)] of the Cartesian integration, reel-in then hold."""
    e = np.array([math.cos(phi0) * math.cos(theta0), math.cos(phi0) * math.sin(theta0),
                  math.sin(phi0)])
    de = np.array([-math.sin(phi0) * math.cos(theta0) * dphi0
                   - math.cos(phi0) * math.sin(theta0) * omega0,
                   -math.sin(phi0) * math.sin(theta0) * dphi0
                   + math.cos(phi0) * math.cos(theta0) * omega0,
                   math.cos(phi0) * dphi0])
    tau_r = math.log(ratio) / c
    y = np.concatenate([e, -c * e + de])  # rho = L~ e, rho' = L~' e + L~ e' at tau = 0
    out = []
    for t0, t1, held in ((0.0, tau_r, False), (tau_r, tau_r + hold, True)):
        if t1 <= t0:
            continue

        def lens(t, held=held):
            if held:
                return 1.0 / ratio, 0.0, 0.0
            ell = np.exp(-c * np.asarray(t))
            return ell, -c * ell, c * c * ell

        def rhs(t, y, lens=lens):
            ell, d1, d2 = lens(t)
            r, v = y[:3], y[3:]
            return np.concatenate([v, _a0(r, v) - _tension(y, ell, d1, d2) * r / ell])

        sol = solve_ivp(rhs, (t0, t1), y, method="DOP853", rtol=RTOL_REF, atol=1e-14,
                        dense_output=True)
        assert sol.success
        out.append((t0, t1, lambda t, s=sol.sol, lens=lens: _tension(s(t), *lens(t)),
                    sol.sol))
        y = sol.y[:, -1].copy()
        r = y[:3]
        y[3:] -= (r @ y[3:]) / (r @ r) * r  # the stop removes the radial velocity
    return out


def reference_scan(phases):
    """(min, tau of min, max, zero crossings) of the reference tension."""
    best_lo, best_hi, crossings = (math.inf, 0.0), -math.inf, []
    for t0, t1, f, _ in phases:
        t = np.linspace(t0, t1, max(3, int((t1 - t0) / DT_REF) + 1))
        v = f(t)
        i = int(np.argmin(v))
        lo = (float(v[i]), float(t[i]))
        if 0 < i < t.size - 1:
            m = minimize_scalar(lambda x, f=f: float(f(x)), bounds=(t[i - 1], t[i + 1]),
                                method="bounded", options={"xatol": 1e-13})
            lo = min(lo, (float(m.fun), float(m.x)))
        best_lo = min(best_lo, lo)
        best_hi = max(best_hi, float(v.max()))
        for k in np.flatnonzero(np.sign(v[:-1]) != np.sign(v[1:])):
            crossings.append(brentq(lambda x, f=f: float(f(x)), t[k], t[k + 1], xtol=1e-14))
    return best_lo[0], best_lo[1], best_hi, crossings


CASES = [
    # a retrograde spin whose shallow tension dip (min 0.0142) the 20/unit samples miss by 12 %
    (0.1, 2.0, 0.0, -2.5, 0.1, 0.0, 5.0),
    # slack twice (two intervals) while spinning out of plane
    (0.1, 2.0, 0.0, -2.2, 0.1, 0.05, 3.0),
    # 0.3 rad out of plane through a 10:1 retrieval: it ends spinning (E3 = 93), held
    (0.2, 10.0, 0.3, 0.0, 0.3, 0.05, 8.0),
    # a libration 0.05 rad out of plane, amplified to 0.5 rad by the 10:1 retrieval
    (0.2, 10.0, 0.15, 0.0, 0.05, 0.01, 8.0),
]


@pytest.mark.parametrize("case", CASES)
def test_tension_extremes_and_slack_match_cartesian_reference(case):
    c, ratio, th, om, ph, dph, hold = case
    r = simulate_spatial(c, ratio, th, om, ph, dph, hold=hold, samples_per_unit=1.0)
    lo, lo_t, hi, crossings = reference_scan(reference(c, ratio, th, om, ph, dph, hold))
    assert r.tension_min == pytest.approx(lo, abs=TOL_EXTREME)
    assert r.tension_max == pytest.approx(hi, abs=1e-6)  # the reference max is sampled
    assert r.tension_max >= hi - TOL_EXTREME
    assert r.tension_slack == (lo <= 0.0)
    # the one verdict: also slack from the abrupt stop, which needs a push (-c~/R < 0)
    assert r.stop_slack and r.slack
    ends = sorted(x for iv in r.slack_intervals for x in iv)
    assert len(ends) == len(crossings)
    np.testing.assert_allclose(ends, sorted(crossings), atol=TOL_CROSSING)
    if lo < -0.01:  # a clear minimum: its time too (the tension is flat there, so 1e-4)
        assert r.tension_min_tau == pytest.approx(lo_t, abs=1e-4)


def test_extremes_do_not_depend_on_the_series_density():
    a = simulate_spatial(0.1, 2.0, 0.0, -2.5, 0.1, 0.0, hold=5.0, samples_per_unit=0.5)
    b = simulate_spatial(0.1, 2.0, 0.0, -2.5, 0.1, 0.0, hold=5.0, samples_per_unit=50.0)
    assert a.tension_min == b.tension_min and a.tension_max == b.tension_max
    assert b.tension.min() > b.tension_min + 1e-4  # the samples alone would miss it


def test_planar_limit_of_the_exact_minimum():
    """At phi = 0 the 3-D run's exact minimum is the planar run's (a different
    formulation, theta and theta', and the planar closed-form dT/dtau)."""
    import tetherdyn as td

    p = td.simulate(0.3, 5.0, 0.4, -0.6, hold=6.0)
    s = simulate_spatial(0.3, 5.0, 0.4, -0.6, 0.0, 0.0, hold=6.0)
    assert s.tension_min == pytest.approx(p.tension_min, abs=TOL_EXTREME)
    assert s.tension_max == pytest.approx(p.tension_max, rel=TOL_EXTREME)  # a spin: T ~ 30
    assert s.tension_min_tau == pytest.approx(p.tension_min_tau, abs=1e-4)


# --------------------------------------------------------------------------- work caps


def test_estimate_beyond_the_cap_is_refused_before_running():
    with pytest.raises(limits.WorkLimitError, match="needs about"):
        simulate_spatial(0.2, 10.0, 0.1, 0.0, 0.1, 0.0, hold=1e4, max_steps=1000)


def test_spin_up_is_stopped_at_the_cap():
    # starts librating (the estimate passes) and spins up during a 100:1 reel-in
    with pytest.raises(limits.WorkLimitError, match="stopped after 200 steps"):
        simulate_spatial(0.5, 100.0, 0.7, 0.0, 0.1, 0.0, hold=0.0, max_steps=200)


def test_progress_is_reported_in_3d():
    calls = []
    simulate_spatial(0.2, 10.0, 0.1, 0.0, 0.1, 0.0, progress=lambda d, t: calls.append((d, t)))
    assert calls and all(0 <= d <= t for d, t in calls)


def test_3d_range_checks_match_the_planar_ones():
    with pytest.raises(ValueError, match="phi_rate0"):
        simulate_spatial(0.2, 10.0, 0.1, 0.0, 0.1, 2 * limits.MAX_OMEGA0)
    with pytest.raises(ValueError, match="hold"):
        simulate_spatial(0.2, 10.0, 0.1, 0.0, 0.1, 0.0, hold=2 * limits.MAX_TAU)


def test_cli_max_steps_reaches_the_3d_run():
    res = CliRunner().invoke(cli, ["simulate", "--c", "0.5", "--ratio", "100", "--theta0",
                                   "0.7", "--phi0", "1deg", "--hold", "0",
                                   "--max-steps", "200"])
    assert res.exit_code == 2, res.output
    lines = [ln for ln in res.output.splitlines() if ln.strip()]
    assert len(lines) == 1 and lines[0].startswith("error:") and "200" in lines[0]
    ok = CliRunner().invoke(cli, ["simulate", "--c", "0.2", "--ratio", "10", "--theta0",
                                  "0.1", "--phi0", "1deg", "--max-steps", "5000", "--json"])
    assert ok.exit_code == 0, ok.output


# --------------------------------------------------------------------------- simulate --out


def _cartesian_e(case, tau):
    """(e, e') of the Cartesian reference's reel-in at ``tau``: e = rho / L~,
    e' = (rho' - L~' e) / L~."""
    c, ratio, th, om, ph, dph, _ = case
    ((_, _, _, sol),) = reference(c, ratio, th, om, ph, dph, 0.0)
    y = sol(tau)
    ell = np.exp(-c * tau)
    e = y[:3] / ell
    return e, (y[3:] + c * ell * e) / ell


@pytest.mark.parametrize("suffix", [".csv", ".nc"])
def test_out_has_phi_series_in_3d_and_planar_files_unchanged(tmp_path, suffix):
    import xarray as xr

    case = (0.2, 10.0, 0.15, 0.0, 0.05, 0.01, 0.0)  # librates, |phi'| < 1
    c, ratio, th, _, ph, dph, _ = case
    path = tmp_path / f"run3{suffix}"
    res = CliRunner().invoke(cli, ["simulate", "--c", str(c), "--ratio", str(ratio),
                                   "--theta0", str(th), "--phi0", str(ph), "--phi-rate0",
                                   str(dph), "--hold", "0", "--out", str(path)])
    assert res.exit_code == 0, res.output
    if suffix == ".nc":
        ds = xr.load_dataset(path, engine="h5netcdf")
        assert ds["phi"].attrs["units"] == "rad" and "orbital plane" in \
            ds["phi"].attrs["long_name"]
        assert ds["phi_rate"].attrs == {"units": "rad",
                                        "long_name": "d phi / d tau (per unit tau = Omega t)"}
        tau, phi, dphi = ds["tau"].values, ds["phi"].values, ds["phi_rate"].values
    else:
        import csv

        with open(path) as fh:  # '#' lines first (the run, each column's unit)
            rows = list(csv.reader(line for line in fh if not line.startswith("#")))
        assert rows[0] == ["tau", "theta", "omega", "length", "tension", "phase", "phi",
                           "phi_rate"]
        assert {r[5] for r in rows[1:]} <= {"reel_in", "hold"}  # the phase by name
        data = np.array([r[:5] + r[6:] for r in rows[1:]], dtype=float)
        tau, phi, dphi = data[:, 0], data[:, 5], data[:, 6]
    # the series against the independent Cartesian integration (rho = L~ e)
    e = _cartesian_e(case, tau)
    np.testing.assert_allclose(phi, np.arcsin(e[0][2]), atol=1e-8)
    np.testing.assert_allclose(dphi, e[1][2] / np.sqrt(1.0 - e[0][2] ** 2), atol=1e-8)
    # a planar run's file keeps its six columns
    flat = tmp_path / f"run2{suffix}"
    res = CliRunner().invoke(cli, ["simulate", "--c", "0.2", "--ratio", "10", "--theta0",
                                   "0.3", "--out", str(flat)])
    assert res.exit_code == 0, res.output
    if suffix == ".nc":
        ds = xr.load_dataset(flat, engine="h5netcdf")
        names = {n for n in ds.data_vars if "tau" in ds[n].dims}
        assert names == {"theta", "omega", "length", "tension", "phase"}
    else:
        header = next(line for line in flat.read_text().splitlines()
                  if not line.startswith("#"))
        assert header == "tau,theta,omega,length,tension,phase"
