"""Closed-loop design (issue 25): ``design --control`` against an independent SciPy flight of
the rate-damping law written here (its amplitude, its least tension through a short stop
ramp, in SI units), the fastest search's edge, the gains scan, and the CLI's contract.

Tolerances: SciPy's DOP853 at rtol 1e-12, its least tension found on its dense output (401
samples per phase, then a bounded scalar minimisation around the least, xatol 1e-12)
against the kernel's: 1e-7 relative covers the two integrations' ~1e-10.
"""

from __future__ import annotations

import json
import math

import numpy as np
import pytest
from click.testing import CliRunner
from scipy.integrate import solve_ivp

from tetherdyn.cli import cli
from tetherdyn.core import scaling
from tetherdyn.maps.control import control_cells
from tetherdyn.mission.config import mission_from, preset
from tetherdyn.mission.control_design import (
    FASTEST_RTOL,
    _at,
    design_controlled,
    fastest_controlled,
    gains_scan,
)

REF = {"method": "DOP853", "rtol": 1e-12, "atol": 1e-14, "dense_output": True}
SAMPLES = 401


def _least(fn, t0, t1):
    from scipy.optimize import minimize_scalar

    ts = np.linspace(t0, t1, SAMPLES)
    vals = [fn(t) for t in ts]
    i = int(np.argmin(vals))
    lo, hi = ts[max(i - 1, 0)], ts[min(i + 1, SAMPLES - 1)]
    m = minimize_scalar(fn, bounds=(lo, hi), method="bounded", options={"xatol": 1e-12})
    return min(vals[i], m.fun)


def ref_rate_damping(th0, c, k, ratio, ramp, with_tension=True):
    """(end energy, least tension) of the rate-damping law with its stop ramp, from the
    issue's equations; T~ = L~[(w+1)^2 - 1 + 3 cos^2] - L~'' with L~'' = L~ (r^2 + r')."""
    lam1 = -math.log(ratio) + 0.5 * c * ramp

    def scale(t, t1):
        if t1 is None:
            return 1.0, 0.0
        sg = min(1.0, (t - t1) / ramp)
        return 0.5 * (1 + math.cos(math.pi * sg)), -0.5 * math.pi * math.sin(math.pi * sg) / ramp

    def f(t, y, t1):
        s, _ = scale(t, t1)
        r = s * (-c + k * y[1])
        return [y[1], -2 * r * (1 + y[1]) - 1.5 * math.sin(2 * y[0]), r]

    def tension(t, y, t1):
        s, ds = scale(t, t1)
        r = s * (-c + k * y[1])
        wd = -2 * r * (1 + y[1]) - 1.5 * math.sin(2 * y[0])
        ell = math.exp(y[2])
        return ell * ((y[1] + 1) ** 2 - 1 + 3 * math.cos(y[0]) ** 2) - ell * (
            r * r + ds * (-c + k * y[1]) + s * k * wd)

    def stop(t, y, t1):
        return y[2] - lam1
    stop.terminal, stop.direction = True, -1
    s1 = solve_ivp(f, (0, 500), [th0, 0.0, 0.0], args=(None,), events=stop, **REF)
    t_a = s1.t[-1]
    s2 = solve_ivp(f, (t_a, t_a + ramp), s1.y[:, -1], args=(t_a,), **REF)
    y = s2.y[:, -1]
    least = math.nan
    if with_tension:
        least = min(_least(lambda t: tension(t, s1.sol(t), None), 0.0, t_a),
                    _least(lambda t: tension(t, s2.sol(t), t_a), t_a, t_a + ramp))
    return 0.5 * y[1] ** 2 + 1.5 * math.sin(y[0]) ** 2, least


@pytest.fixture(scope="module")
def tss():
    return mission_from({**preset("tss-1r"), "amplitude_limit": "10 deg"})


@pytest.mark.slow  # flies the controllers' kernel (~12 s of a core to compile cold)
@pytest.mark.parametrize("ramp", [0.05, 0.25])
def test_least_tension_through_a_short_ramp_is_exact(ramp):
    # the kernel's steps are longer than these dips: the minimum must be located inside
    r = control_cells([0.107, 0.141], 0.1843, 10.0, "rate-damping", {"k": 0.6},
                      stop_ramp=ramp)
    for j, th0 in enumerate((0.107, 0.141)):
        e, least = ref_rate_damping(th0, 0.1843, 0.6, 10.0, ramp)
        assert r["energy_end"][j] == pytest.approx(e, abs=1e-9)
        assert r["tension_min"][j] == pytest.approx(least, rel=1e-7)


@pytest.mark.slow  # flies the controllers' kernel (~12 s of a core to compile cold)
def test_design_matches_the_reference_in_si_units(tss):
    d = design_controlled(tss, "rate-damping", {"k": 0.6}, angle_error=math.radians(1.0))
    omega = scaling.orbital_rate_at_altitude(tss.altitude)
    unit = scaling.tension_scale(scaling.reduced_mass(tss.mass_a, tss.mass_b), omega,
                                 tss.length_initial)
    refs = [ref_rate_damping(th0, d.c_tilde, 0.6, 10.0, d.stop_ramp * omega)
            for th0 in d.starts]
    amp = max(math.asin(math.sqrt(e / 1.5)) for e, _ in refs)
    assert d.amplitude_end == pytest.approx(amp, abs=1e-7)
    assert d.tension_min == pytest.approx(min(t for _, t in refs) * unit, rel=1e-7)
    assert d.go and d.stop_ramp > 0  # "auto" gave the rate law a ramp
    assert len(d.starts) == 5 and d.starts[0] == pytest.approx(d.theta0 - math.radians(1))
    abrupt = design_controlled(__import__("dataclasses").replace(tss, stop_ramp=0.0),
                               "rate-damping", {"k": 0.6})
    assert abrupt.failed == ["stop_needs_no_push"]


@pytest.mark.slow  # flies the controllers' kernel (~12 s of a core to compile cold)
def test_fastest_is_go_and_its_edge_is_not(tss):
    d = fastest_controlled(tss, "rate-damping", {"k": 0.6}, angle_error=math.radians(1.0))
    assert d is not None and d.go
    past = design_controlled(_at(tss, d.c_tilde * (1 + 3 * FASTEST_RTOL)), "rate-damping",
                             {"k": 0.6}, angle_error=math.radians(1.0))
    assert not past.go
    # faster than the nominal 3 h, and the answer's worst start checked independently
    assert d.t_reel < 3 * 3600
    omega = scaling.orbital_rate_at_altitude(tss.altitude)
    e = max(ref_rate_damping(th0, d.c_tilde, 0.6, 10.0, d.stop_ramp * omega, False)[0]
            for th0 in d.starts)
    assert math.asin(math.sqrt(e / 1.5)) <= tss.amplitude_limit + 1e-9


@pytest.mark.slow  # flies the controllers' kernel (~12 s of a core to compile cold)
def test_gains_scan_returns_the_largest_margin_go_row(tss):
    best, rows = gains_scan(tss, "rupp", angle_error=math.radians(1.0))
    good = [r for r in rows if r["go"]]
    assert best == max(good, key=lambda r: r["amplitude_margin"])["gains"]
    assert len(rows) == 49 and {"a", "b", "t_min"} == set(best)


@pytest.mark.slow  # flies the controllers' kernel (~12 s of a core to compile cold)
def test_cli_design_control_json_and_refusals(tmp_path, monkeypatch):
    r = CliRunner().invoke(cli, ["design", "--preset", "tss-1r", "--amplitude-limit", "10deg",
                                 "--control", "rate-damping", "--gain", "k=0.6", "--json"])
    assert r.exit_code == 0, r.output
    doc = json.loads(r.output)
    assert doc["go"] is True and doc["control"] == "rate-damping"
    assert doc["units"]["t_reel"] == "s" and doc["units"]["tension_min"] == "N"
    assert doc["units"]["reel_speed_max"] == "m/s"
    # the keys: control, gains, length_end, tension_saturated, reel extremes (signed)
    for key in ("control", "gains", "length_end", "tension_saturated", "reel_speed_range",
                "reel_accel_range", "reel_speed_max", "reel_accel_max"):
        assert key in doc, key
    assert doc["units"]["reel_speed_range"] == "m/s"
    assert doc["units"]["reel_accel_range"] == "m/s^2"
    lo, hi = doc["reel_speed_range"]
    assert lo < 0.0 and doc["reel_speed_max"] == pytest.approx(max(-lo, hi), rel=1e-12)
    lo, hi = doc["reel_accel_range"]
    assert doc["reel_accel_max"] == pytest.approx(max(-lo, hi), rel=1e-12)
    monkeypatch.chdir(tmp_path)
    for args, message in (
            (["--control", "rupp", "--compare-laws"], "does not take --compare-laws yet"),
            (["--gain", "a=4"], "--gain needs --control"),
            (["--control", "rupp", "--gain", "k=1"], "has no gain 'k'")):
        r = CliRunner().invoke(cli, ["design", "--preset", "tss-1r", *args])
        assert r.exit_code == 2 and message in r.output, r.output
    assert list(tmp_path.iterdir()) == []


@pytest.mark.slow  # flies the controllers' kernel (~12 s of a core to compile cold)
def test_dispersion_counts_failures_like_an_independent_flight_of_its_draws(tss):
    from tetherdyn.mission.control_dispersion import dispersion_controlled
    from tetherdyn.mission.dispersion_sampling import Sigmas

    n, seed = 40, 7
    sig = Sigmas(theta=math.radians(6.0), c=0.2)
    tss = __import__("dataclasses").replace(tss, amplitude_limit=math.radians(7.2))
    r = dispersion_controlled(tss, "rate-damping", {"k": 0.6}, n, sig, sigma_gain=0.2,
                              seed=seed)
    plan = r["plan"]
    omega = scaling.orbital_rate_at_altitude(tss.altitude)
    # the documented draws: (n, 4) normals for theta0, rate, c, L_f, then (n, gains)
    rng = np.random.default_rng(seed)
    draw = rng.standard_normal((n, 4))
    g = rng.standard_normal((n, 1))
    fails = 0
    amps = []
    for j in range(n):
        e, _ = ref_rate_damping(plan["theta0"] + sig.theta * draw[j, 0],
                                plan["rate"] * (1 + sig.c * draw[j, 2]),
                                0.6 * (1 + 0.2 * g[j, 0]), 10.0, plan["stop_ramp"] * omega,
                                False)
        amp = math.asin(math.sqrt(e / 1.5)) if e < 1.5 else math.pi / 2
        amps.append(amp)
        fails += amp > tss.amplitude_limit
    assert 0 < fails < n  # the errors are large enough to fail some samples
    assert r["p_amplitude"] == pytest.approx(fails / n)
    assert r["amplitude_percentiles"]["50"] == pytest.approx(np.percentile(amps, 50),
                                                               abs=1e-7)
    with pytest.raises(ValueError, match="planar"):
        dispersion_controlled(tss, "rupp", None, 10, Sigmas(phi=0.01))
    with pytest.raises(ValueError, match=r"gain sigma must be at most 0\.3"):
        dispersion_controlled(tss, "rupp", None, 10, Sigmas(), sigma_gain=0.5)


@pytest.mark.slow  # flies the controllers' kernel (~12 s of a core to compile cold)
def test_cli_design_control_dispersion():
    r = CliRunner().invoke(cli, ["design", "--preset", "tss-1r", "--amplitude-limit", "10deg",
                                 "--control", "rupp", "--gain", "a=8", "--gain", "b=3",
                                 "--dispersion", "300", "--sigma-theta", "1deg",
                                 "--sigma-gain", "10%", "--json"])
    assert r.exit_code == 0, r.output
    doc = json.loads(r.stdout)
    assert doc["dispersion"]["samples"] == 300 and doc["dispersion"]["sigma_gain"] == 0.1
    assert doc["dispersion"]["gains_dispersed"] == ["a", "b"]
    assert doc["units"]["dispersion.tension_min_percentiles.50"] == "N"
    r = CliRunner().invoke(cli, ["design", "--preset", "tss-1r", "--sigma-gain", "10%"])
    assert r.exit_code == 2 and "--sigma-gain needs --control" in r.output
