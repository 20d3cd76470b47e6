"""Units, labels and wording of what the commands write and print: simulate's files, help
texts, flag names in errors, validate's JSON (found by an outside review, issue 12; in-process)."""

from __future__ import annotations

import math
import re
import warnings

import numpy as np
import pytest
import xarray as xr
from click.testing import CliRunner

from tetherdyn.cli import cli


def _run(*argv):
    return CliRunner().invoke(cli, [str(a) for a in argv])


def test_simulate_nc_results_are_0d_variables_with_units(tmp_path):
    """Each result a 0-d variable with its own units and long_name; no results_units string;
    theta' has the one unit "rad" (per unit tau) in the series and the results alike."""
    out = tmp_path / "run.nc"
    res = _run("simulate", "--c", "0.5", "--ratio", "10", "--theta0", "1.5", "--out", out)
    assert res.exit_code == 0, res.output
    with warnings.catch_warnings():
        warnings.simplefilter("error")
        ds = xr.open_dataset(out, engine="h5netcdf").load()
    assert "results_units" not in ds.attrs and "results_none" not in ds.attrs
    for key in ("c", "c_tilde", "ratio", "energy", "theta_end", "omega_end", "tension_min",
                "tau_reel", "amplitude"):
        assert ds[key].dims == () and ds[key].attrs["units"], key
        assert ds[key].attrs["long_name"], key
    # a spinning run (E > 3/2 at R = 10, c~ = 0.5 from 1.5 rad) has no amplitude
    assert ds.attrs["state"] == "spinning"
    assert math.isnan(float(ds["amplitude"])) and "spinning" in ds["amplitude"].attrs["comment"]
    assert ds["omega"].attrs["units"] == "rad" == ds["omega_end"].attrs["units"]
    assert "per unit tau" in ds["omega"].attrs["long_name"]
    # the series are as before: dim tau
    assert ds["theta"].dims == ("tau",) and ds["phase"].attrs["flag_meanings"] == "reel_in hold"


def test_simulate_csv_and_json_give_theta_rate_in_rad(tmp_path):
    out = tmp_path / "run.csv"
    res = _run("simulate", "--c", "0.2", "--ratio", "10", "--theta0", "0.2", "--out", out,
               "--json")
    assert res.exit_code == 0, res.output
    import json

    units = json.loads(res.stdout)["units"]
    assert units["omega0"] == units["omega_end"] == "rad"
    assert "# omega [rad]:" in out.read_text()


def test_simulation_result_to_quantities():
    """Angles in rad, dimensionless results dimensionless; values the summary's."""
    import tetherdyn as td

    r = td.simulate(0.3, 10.0, 0.2)
    q = r.to_quantities()
    s = r.summary()
    assert q["theta_end"].to("deg").magnitude == pytest.approx(math.degrees(s["theta_end"]))
    assert q["tau_reel"].dimensionless and q["tau_reel"].magnitude == s["tau_reel"]
    # tau_r = ln R / c~ (exponential law), independent of the result
    assert q["tau_reel"].magnitude == pytest.approx(math.log(10.0) / 0.3, rel=1e-12)
    assert q["state"] == s["state"] and q["law"] == "exponential"
    assert np.isfinite(q["energy"].magnitude) and q["energy"].dimensionless


_DESIGN = ["design", "--altitude", "300km", "--mass-a", "1e5kg", "--mass-b", "500kg",
           "--length-initial", "20km", "--length-final", "2km", "--duration", "3h"]
_MAP = ["map", "--ratio", "10", "--c-points", "3", "--theta0-points", "3", "--force"]
_VALIDATE = ["validate", "--altitude", "300km", "--mass-a", "1e5kg", "--mass-b", "500kg",
             "--length-initial", "20km", "--ratio", "2", "--c", "0.5", "--theta0", "0.15"]
_SIMULATE = ["simulate", "--c", "0.3", "--ratio", "10", "--theta0", "0.2"]
#: (arguments, the flag the one error line must name): the review's bad inputs.
_BAD = [
    ([*_DESIGN[:9], "--length-final", "-2km", "--duration", "3h"], "--length-final"),
    ([*_DESIGN, "--amplitude-limit", "400deg"], "--amplitude-limit"),
    (["simulate", "--c", "0.3", "--ratio", "10", "--theta0", "7rad"], "--theta0"),
    ([*_MAP, "--ratio", "-1"], "--ratio"),
    ([*_MAP, "--c-points", "0"], "--c-points"),
    ([*_MAP, "--criterion", "sign-change", "--hold", "-5"], "--hold"),
    ([*_DESIGN, "--dispersion", "10", "--sigma-c", "200%"], "--sigma-c"),
    ([*_DESIGN, "--dispersion", "-5"], "--dispersion"),
    ([*_VALIDATE, "--eccentricity", "1.5"], "--eccentricity"),
    ([*_MAP, "--theta0-range", "0", "10rad"], "--theta0-range"),
    ([*_SIMULATE, "--out", "r.txt"], "--out"),
    ([*_MAP, "--boundaries", "nodir/b.csv"], "--boundaries"),
    ([*_VALIDATE, "--hold", "-5"], "--hold"),
]


@pytest.mark.parametrize(("argv", "flag"), _BAD, ids=[f for _, f in _BAD])
def test_bad_input_message_names_the_flag(argv, flag, tmp_path, monkeypatch):
    monkeypatch.chdir(tmp_path)
    if argv[0] == "map":
        argv = [*argv, "--out", "m.zarr"]
    res = CliRunner().invoke(cli, argv)
    assert res.exit_code == 2, res.output
    lines = [ln for ln in res.output.splitlines() if ln.strip()]
    errors = [ln for ln in lines if ln.startswith("error:")]
    assert len(errors) == 1, res.output
    assert re.search(re.escape(flag) + r"(?![\w-])", errors[0]), res.output
    assert not any(tmp_path.iterdir())  # nothing written


def _help(command):
    res = CliRunner().invoke(cli, [command, "--help"], terminal_width=400)
    assert res.exit_code == 0
    return " ".join(res.output.split())


def test_help_texts_match_the_code():
    from tetherdyn.core import limits

    v = _help("validate")
    assert f"0 <= e <= {limits.MAX_ECCENTRICITY:g}" in v and "e < 1" not in v
    m = _help("map")
    assert "regula falsi" in m and "bisection tolerance" not in m
    for command in ("validate", "simulate", "map"):
        assert "deg per unit tau" in _help(command), command


def test_phi_rate0_in_deg_per_unit_tau_is_accepted():
    """0.5deg is 0.5 deg per unit tau: the same run as pi/360 rad per unit tau."""
    argv = ["simulate", "--c", "0.2", "--ratio", "10", "--theta0", "0.15", "--hold", "0",
            "--json", "--phi-rate0"]
    a, b = _run(*argv, "0.5deg"), _run(*argv, repr(math.pi / 360.0))
    assert a.exit_code == 0 == b.exit_code, a.output
    import json

    ja, jb = json.loads(a.stdout), json.loads(b.stdout)
    assert ja["phi_rate0"] == pytest.approx(math.radians(0.5), rel=1e-15)
    assert ja["phi_end"] == pytest.approx(jb["phi_end"], rel=1e-12)


@pytest.mark.slow  # ~10-20 s: a whole report (HTML, PDF, figures); CI runs it with the slow checks
def test_design_report_wording(tmp_path):
    """The report's 'how this was computed' matches core.slack (exact slack intervals), and
    the decision does not read 'As planned: NO-GO as planned'."""
    out = tmp_path / "rep"
    res = _run("design", "--preset", "tss-1r", "--theta0", "0.6", "--compare-laws",
               "--report", out)
    assert res.exit_code == 0, res.output
    html = " ".join((out / "index.html").read_text().split())
    assert "to the sample" not in html and "exact, not sampled" in html
    assert "As planned" not in html and "NO-GO as planned" not in html
    assert "The plan as given (the exponential reel-in" in html and "is NO-GO" in html


_ELASTIC = [*_VALIDATE, "--elastic", "1e5N", "--json"]


def test_validate_elastic_json_labels_and_slack_units():
    """No *_inertial duplicates for an elastic run; slack intervals named by model, in tau
    with their unit, and in s (tau / n, n the mean motion echoed under derived)."""
    import json

    res = _run(*_ELASTIC)
    assert res.exit_code == 0, res.output
    out = json.loads(res.stdout)
    assert out["higher_fidelity"] == "elastic"
    assert not [k for k in out if k.endswith("_inertial")], out.keys()
    assert "slack_intervals" not in out and out["slack_intervals_elastic"]
    assert out["units"]["slack_intervals_elastic"] == "1"
    assert out["units"]["slack_intervals_elastic_s"] == "s"
    n = math.sqrt(3.986004418e14 / (6378137.0 + 300e3) ** 3)  # independent mean motion
    assert out["derived"]["mean_motion"] == pytest.approx(n, rel=1e-6)
    tau_iv, s_iv = out["slack_intervals_elastic"], out["slack_intervals_elastic_s"]
    np.testing.assert_allclose(np.asarray(s_iv) * n, tau_iv, rtol=1e-6)
    assert out["slack_elastic"]["count"] == len(tau_iv)


def test_validate_inputs_echo_what_was_given():
    import json

    argv = ["validate", "--altitude", "300km", "--mass-a", "1e5kg", "--mass-b", "500kg",
            "--length-initial", "20km", "--length-final", "10km", "--duration", "1h",
            "--omega0", "0.002deg/s", "--theta0", "0.15", "--hold", "0", "--json"]
    res = _run(*argv)
    assert res.exit_code == 0, res.output
    out = json.loads(res.stdout)
    given = out["inputs"]
    assert given["length_final"] == "10km" and given["duration"] == "1h"
    assert given["omega0"] == "0.002deg/s" and given["altitude"] == "300km"
    d = out["derived"]
    n = d["mean_motion"]
    assert d["ratio"] == pytest.approx(2.0, rel=1e-12)
    assert d["c_tilde"] == pytest.approx(math.log(2.0) / (3600.0 * n), rel=1e-12)
    assert d["omega0"] == pytest.approx(math.radians(0.002) / n, rel=1e-12)
    # a planar rigid run keeps the old slack key beside the named one
    assert out["slack_intervals"] == out["slack_intervals_inertial"]
