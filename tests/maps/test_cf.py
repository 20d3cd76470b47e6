"""Map files follow their format's conventions (CF 1.10) and open without warnings."""

from __future__ import annotations

import json
import re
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
    assert check_flags(out) == 3  # state, tumbled, uncertain (below)
    assert ds["tumbled"].dtype == bool and ds["uncertain"].dtype == bool  # read back as such


def test_sweep_coordinates_have_units(run_cli, tmp_path):
    out = tmp_path / "s.zarr"
    r = run_cli("sweep", "--ratio", "2,5", "--omega0", "0,0.1", *GRID, "--out", str(out))
    assert r.exit_code == 0, r.stderr
    with warnings.catch_warnings():
        warnings.simplefilter("error")
        ds = xr.open_zarr(out).load()
    _check_cf(ds)
    assert ds["ratio"].attrs["units"] == "1" and ds["omega0"].attrs["units"] == "1"
    assert check_flags(out) == 3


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


# --------------------------------------------------------------------------- flags (issue 29)

#: Variables that are flags or booleans in the files tetherdyn writes (by what they mean, not
#: by how the code writes them): each must be a CF flag variable.
FLAG_NAMES = re.compile(r"^(state(_\w+)?|tumbled|uncertain|agree|finished|phase|direction|"
                        r"status|slack(_(reduced|beads))?|\w+_slack|verdict\w*)$")
#: Integer variables that are counts, not flags: units "1" (CF: a pure number).
COUNT_NAMES = {"nfev", "sign_changes", "passages"}
#: A flag_meanings word (CF 1.10 section 3.5: letters, digits, and _ . + - @).
WORD = re.compile(r"^[A-Za-z0-9_.+\-@]+$")


def stored_variables(path):
    """(name, stored dtype, attributes) of every variable of a NetCDF file or Zarr store as
    written, read with netCDF4 or zarr themselves (no xarray decoding), the Zarr store's
    bookkeeping group left out."""
    path = str(path)
    if path.endswith(".nc"):
        import netCDF4

        with netCDF4.Dataset(path) as nc:
            return [(name, np.dtype(v.dtype), {k: v.getncattr(k) for k in v.ncattrs()})
                    for name, v in nc.variables.items()]
    group = zarr.open_group(path, mode="r")
    return [(name, np.dtype(arr.dtype), dict(arr.attrs)) for name, arr in group.arrays()]


def check_flags(path) -> int:
    """The one encoding of flags and booleans (CF 1.10 section 3.5), on every variable of
    ``path`` as stored: a flag or boolean (:data:`FLAG_NAMES`, or anything with a flag
    attribute) is an integer variable, never a stored boolean, with ``flag_values`` of its
    own type (distinct) and as many single-word ``flag_meanings``, a ``long_name`` and no
    ``units``; a boolean (values 0, 1) is int8. Any other integer variable is a count with
    units "1". Returns the number of flag variables seen."""
    flags = 0
    for name, dtype, attrs in stored_variables(path):
        assert dtype != np.bool_, f"{path}: {name} stored as booleans, not an int8 flag"
        is_flag = bool(FLAG_NAMES.match(name)) or "flag_values" in attrs \
            or "flag_meanings" in attrs
        if not is_flag:
            if np.issubdtype(dtype, np.integer):
                assert name in COUNT_NAMES and attrs.get("units") == "1", \
                    f"{path}: integer {name} is neither a flag nor a count"
            continue
        flags += 1
        assert np.issubdtype(dtype, np.integer), f"{path}: flag {name} is {dtype}"
        assert "units" not in attrs, f"{path}: flag {name} has units {attrs['units']!r}"
        assert isinstance(attrs.get("long_name"), str) and attrs["long_name"], name
        values = np.asarray(attrs.get("flag_values"))
        meanings = str(attrs.get("flag_meanings", "")).split(" ")
        assert values.size and len(meanings) == values.size, f"{path}: {name} {attrs}"
        assert all(WORD.match(w) for w in meanings), f"{path}: {name} {meanings}"
        assert len(set(values.tolist())) == values.size, f"{path}: {name} repeats a value"
        if path.suffix == ".nc":  # Zarr attributes are JSON: they carry no integer type
            assert values.dtype == dtype, f"{path}: {name} flag_values {values.dtype}"
        if sorted(values.tolist()) == [0, 1]:
            assert dtype == np.int8, f"{path}: boolean {name} is {dtype}, not int8"
    return flags


#: One of every file kind the command line writes (small grids), and the flags each holds.
FILE_KINDS = {
    "map.zarr": (["map", *GRID], 3),
    "map.nc": (["map", *GRID], 3),
    "map3d.zarr": (["map", *GRID, "--phi0", "0.05", "--hold", "3"], 3),
    "map3d.nc": (["map", *GRID, "--phi0", "0.05", "--hold", "3"], 3),
    "phi_map.nc": (["map", "--axes", "theta0,phi0", "--c", "0.3", "--theta0-points", "4",
                    "--phi0-points", "3", "--quiet"], 3),
    "sweep.zarr": (["sweep", "--ratio", "2,5", "--omega0", "0,0.1", *GRID], 3),
    "sweep.nc": (["sweep", "--ratio", "2,5", *GRID], 3),
    "sweep3d.zarr": (["sweep", "--ratio", "2,5", "--phi0", "0,0.05", "--hold", "3", *GRID], 3),
    "sweep3d.nc": (["sweep", "--ratio", "2,5", "--phi0", "0,0.05", "--hold", "3", *GRID], 3),
    "control.nc": (["map", "--control", "rate-damping", "--axes", "theta0,k", "--c", "0.3",
                    "--k-range", "0", "0.6", "--gain-points", "2", "--theta0-points", "3"], 2),
    "simulate.nc": (["simulate", "--c", "0.3", "--ratio", "10", "--theta0", "0.2", "--hold",
                     "2"], 8),
    "simulate3d.nc": (["simulate", "--c", "0.3", "--ratio", "10", "--theta0", "0.2", "--phi0",
                       "0.01", "--hold", "2"], 8),
    "gap_map.nc": (["validate", "--altitude", "300km", "--mass-a", "1e5kg", "--mass-b", "500kg",
                    "--length-initial", "20km", "--ratio", "2", "--hold", "0.5",
                    "--stop-ramp", "0.5", "--elastic", "1e5N", "--gap-map", "--beads", "2",
                    "--tether-density", "1e-5kg/m", "--c-range", "0.3", "0.4", "--c-points",
                    "2", "--theta0-points", "2", "--theta0-range", "-1.0", "0.1"], 5),
}
#: The cheap kinds, checked by the default suite (with map.zarr, map.nc and sweep.zarr
#: above); every other kind: the slow test below.
QUICK_KINDS = ("map3d.zarr", "sweep3d.nc", "simulate.nc", "phi_map.nc")
CHECKED_ABOVE = ("map.zarr", "map.nc", "sweep.zarr")


def _written(run_cli, tmp_path, kind):
    args, flags = FILE_KINDS[kind]
    out = tmp_path / kind
    r = run_cli(*args, "--out", str(out))
    assert r.exit_code == 0, r.stderr
    return out, flags


@pytest.mark.parametrize("kind", QUICK_KINDS)
def test_flags_have_one_encoding_in_files(run_cli, tmp_path, kind):
    out, flags = _written(run_cli, tmp_path, kind)
    assert check_flags(out) == flags


@pytest.mark.slow
@pytest.mark.parametrize("kind", sorted(set(FILE_KINDS) - {*QUICK_KINDS, *CHECKED_ABOVE}))
def test_flags_have_one_encoding_in_every_file_kind(run_cli, tmp_path, kind):
    out, flags = _written(run_cli, tmp_path, kind)
    assert check_flags(out) == flags


def test_the_flag_check_can_fail(tmp_path):
    """Each rule catches its breach: a stored boolean, a flag with units, meanings that do
    not match the values, a boolean wider than int8, an integer that is neither."""
    from tetherdyn.files.atomic import write_dataset

    base = {"long_name": "x"}
    cases = {
        "stored as booleans": ({"tumbled": ("i", np.array([True, False]), base)}, ".zarr"),
        "has units": ({"state": ("i", np.int8([0, 1]), {**base, "units": "1", "flag_values":
                       np.int8([0, 1]), "flag_meanings": "a b"})}, ".nc"),
        "flag": ({"direction": ("i", np.int8([0, 1]), {**base, "flag_values": np.int8([0, 1]),
                  "flag_meanings": "only_one"})}, ".nc"),
        "not int8": ({"slack": ("i", np.int32([0, 1]), {**base, "flag_values": np.int32([0, 1]),
                      "flag_meanings": "false true"})}, ".nc"),
        "neither a flag nor a count": ({"steps": ("i", np.int64([3, 4]), base)}, ".nc"),
    }
    for i, (message, (data, suffix)) in enumerate(cases.items()):
        out = tmp_path / f"bad{i}{suffix}"
        ds = xr.Dataset(data)
        if suffix == ".zarr":  # as tetherdyn wrote it before issue 29: Zarr booleans
            ds.to_zarr(out, consolidated=False)
        else:
            write_dataset(ds, out)
        with pytest.raises(AssertionError, match=message):
            check_flags(out)


def test_a_boolean_is_written_as_a_flag_and_read_back_as_booleans(tmp_path):
    """The writers' one encoding (files.atomic): a boolean is int8 0/1 with "false true" in
    NetCDF and in Zarr alike, and xarray hands it back as booleans."""
    from tetherdyn.files.atomic import write_dataset

    ds = xr.Dataset({"tumbled": ("i", np.array([True, False]), {"long_name": "tumbled"})})
    for suffix in (".nc", ".zarr"):
        out = tmp_path / f"b{suffix}"
        write_dataset(ds, out)
        assert check_flags(out) == 1
        ((_, dtype, attrs),) = stored_variables(out)
        assert dtype == np.int8 and attrs["flag_meanings"] == "false true"
        back = xr.open_dataset(out, engine="zarr" if suffix == ".zarr" else None)
        assert back["tumbled"].dtype == bool and back["tumbled"].values.tolist() == [True, False]


def test_a_store_written_before_issue_29_still_opens_and_resumes(run_cli, tmp_path):
    """Stores on disk hold Zarr booleans without flag attributes (the old encoding): they
    open as booleans, and an interrupted one resumes into its own arrays, to the values of
    a fresh map."""
    from tetherdyn.maps.outputs import open_map

    fresh, old = tmp_path / "new.zarr", tmp_path / "old.zarr"
    grid = ["--c-points", "4", "--theta0-points", "8", "--chunks", "2", "8", "--quiet"]
    for out in (fresh, old):
        assert run_cli("map", *grid, "--theta0-range", "-1.5", "1.5", "--out",
                       str(out)).exit_code == 0
    group = zarr.open_group(str(old), mode="r+", use_consolidated=False)
    for name in ("tumbled", "uncertain"):  # as tetherdyn wrote them before issue 29
        values, attrs = np.asarray(group[name]).astype(bool), dict(group[name].attrs)
        del group[name]
        arr = group.create_array(name, shape=values.shape, chunks=(2, 8), dtype=bool,
                                 fill_value=False, dimension_names=("c", "theta0"),
                                 attributes={"long_name": attrs["long_name"]})
        arr[:] = values
    stats = group["tetherdyn/chunk_stats"]
    stats[1] = np.zeros(stats.shape[1:], np.int64)  # the second band of rows not done
    group.attrs["complete"] = False
    with warnings.catch_warnings():  # zarr: consolidated v3 metadata is not in the spec
        warnings.simplefilter("ignore")
        zarr.consolidate_metadata(str(old))
    assert run_cli("map", *grid, "--theta0-range", "-1.5", "1.5", "--out", str(old),
                   "--resume").exit_code == 0
    a, b = open_map(old), open_map(fresh)
    assert a["tumbled"].dtype == bool and a["uncertain"].dtype == bool
    for name in ("state", "tumbled", "uncertain", "energy"):
        xr.testing.assert_equal(a[name].reset_coords(drop=True), b[name].reset_coords(drop=True))
    assert zarr.open_group(str(old), mode="r")["tumbled"].dtype == bool  # its own encoding
    assert int(a["tumbled"].sum()) > 0  # the grid reaches starts that tumble


def test_a_run_file_has_a_strictly_increasing_time_and_keeps_both_sides_of_the_stop(
        run_cli, tmp_path):
    """CF: a coordinate variable is strictly monotonic. A run with a hold samples the
    reel-in's end and the hold's start at the same tau; the file keeps both (the abrupt
    stop's tension jumps there), the second one float later. Read as stored (netCDF4)."""
    import netCDF4

    import tetherdyn as td

    out = tmp_path / "run.nc"
    run_cli("simulate", "--c", "0.3", "--ratio", "10", "--theta0", "0.2", "--hold", "5",
            "--out", out, check_rc=0)
    with netCDF4.Dataset(out) as nc:
        tau = np.asarray(nc["tau"][:])
        phase = np.asarray(nc["phase"][:])
        tension = np.asarray(nc["tension"][:])
        comment = nc["tau"].getncattr("comment")
    assert np.all(np.diff(tau) > 0.0) and "strictly increasing" in comment
    r = td.simulate(0.3, 10.0, 0.2, hold=5.0)  # the run itself, independently
    k = int(np.flatnonzero(np.diff(r.tau) <= 0.0)[0])  # its repeated time: the stop
    assert r.phase[k] == 0 and r.phase[k + 1] == 1 and tau.size == r.tau.size
    assert tau[k + 1] == np.nextafter(r.tau[k], np.inf)
    assert phase[k] == 0 and phase[k + 1] == 1
    np.testing.assert_array_equal(tension, r.tension)  # both sides kept, values untouched
    assert tension[k] != tension[k + 1]  # the abrupt stop: the tension jumps there
