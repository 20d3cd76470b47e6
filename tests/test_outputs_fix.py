"""Output defects of issue 12 found by an outside review (CliRunner, in-process)."""

from __future__ import annotations

import math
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

    units = json.loads(res.output)["units"]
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
