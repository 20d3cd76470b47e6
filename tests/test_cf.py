"""Map files follow their format's conventions (CF 1.10) and open without warnings."""

from __future__ import annotations

import json
import warnings

import numpy as np
import pytest
import xarray as xr
import zarr

from tetherdyn.maps import store

GRID = ["--c-points", "6", "--theta0-points", "8", "--quiet"]
GLOBAL = ("Conventions", "title", "history", "source", "references")


def _check_cf(ds):
    for key in GLOBAL:
        assert isinstance(ds.attrs.get(key), str) and ds.attrs[key], key
    assert ds.attrs["Conventions"].startswith("CF-")
    for name, coord in ds.coords.items():
        assert coord.attrs.get("units") and coord.attrs.get("long_name"), name
        assert "_FillValue" not in coord.attrs and "_FillValue" not in coord.encoding, name
    assert "chunk_stats" not in ds.variables
    for key, value in ds.attrs.items():
        assert not isinstance(value, dict), f"nested attribute {key}"
    for name in ("energy", "amplitude"):
        assert ds[name].attrs.get("units") and ds[name].attrs.get("long_name"), name
    # cf_xarray reads the state flags: the states by name
    import cf_xarray  # noqa: F401

    osc = ds["state"].cf == "oscillating"
    assert int(osc.sum()) == int((ds["state"] == 0).sum())
    assert int((ds["state"].cf == "spinning_retrograde").sum()) == int((ds["state"] == 2).sum())


@pytest.mark.parametrize("suffix", [".zarr", ".nc"])
def test_map_files_are_cf_and_open_without_warnings(run_cli, tmp_path, suffix):
    out = tmp_path / f"m{suffix}"
    r = run_cli("map", *GRID, "--out", str(out))
    assert r.exit_code == 0, r.stderr
    with warnings.catch_warnings():
        warnings.simplefilter("error")
        if suffix == ".zarr":
            ds = xr.open_zarr(out).load()
        else:
            ds = xr.open_dataset(out, engine="h5netcdf").load()
            ds4 = xr.open_dataset(out, engine="netcdf4").load()
            xr.testing.assert_identical(ds, ds4)
    _check_cf(ds)
    assert ds.sizes == {"c": 6, "theta0": 8}


def test_sweep_coordinates_have_units(run_cli, tmp_path):
    out = tmp_path / "s.zarr"
    r = run_cli("sweep", "--ratio", "2,5", "--omega0", "0,0.1", *GRID, "--out", str(out))
    assert r.exit_code == 0, r.stderr
    with warnings.catch_warnings():
        warnings.simplefilter("error")
        ds = xr.open_zarr(out).load()
    _check_cf(ds)
    assert ds["ratio"].attrs["units"] == "1" and ds["omega0"].attrs["units"] == "1"


def test_bookkeeping_lives_in_its_own_group_and_metadata_is_consolidated(run_cli, tmp_path):
    out = tmp_path / "m.zarr"
    assert run_cli("map", *GRID, "--out", str(out)).exit_code == 0
    root = json.loads((out / "zarr.json").read_text())
    assert "consolidated_metadata" in root
    group = zarr.open_group(str(out), mode="r")
    assert "chunk_stats" not in group and store.STATS_ARRAY in group
    records = np.asarray(group[store.STATS_ARRAY])
    assert np.all(records[..., 0] == 1)
    assert "sweep_params" in dict(group[store.BOOK].attrs)
