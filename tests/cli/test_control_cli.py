"""The ``control`` command and the ``--control`` paths of ``simulate`` and ``map``, in
process: their numbers against the closed forms and an independent SciPy run, their files
read back, and bad input refused with one line and exit 2."""

from __future__ import annotations

import json
import math

import numpy as np
import pytest
import xarray as xr
from click.testing import CliRunner
from scipy.integrate import solve_ivp

from tetherdyn.cli import cli


def _run(*args: str) -> object:
    return CliRunner().invoke(cli, list(args))


def test_control_json_is_the_rupp_polynomial_and_writes_the_region(tmp_path):
    png = tmp_path / "region.png"
    r = _run("control", "--law", "rupp", "--gain", "a=5", "--gain", "b=0.5", "--json",
             "--out", str(png))
    assert r.exit_code == 0, r.output
    doc = json.loads(r.output)
    a, b = 5.0, 0.5
    want = np.sort_complex(np.roots([1, b, a + 4, 3 * b, 3 * (a - 3)]))
    got = np.sort_complex(np.array([complex(*z) for z in doc["eigenvalues"]]))
    assert np.allclose(got, want, atol=1e-6)
    assert doc["stable"] is True and doc["gains"] == {"a": 5.0, "b": 0.5, "t_min": 0.0}
    assert png.read_bytes()[:8] == b"\x89PNG\r\n\x1a\n"
    r = _run("control", "--law", "rupp", "--gain", "a=2", "--json")
    assert json.loads(r.output)["stable"] is False  # a < 3


@pytest.mark.slow  # flies the controllers' kernel (~12 s of a core to compile cold)
def test_simulate_control_matches_scipy_and_writes_its_series(tmp_path):
    out = tmp_path / "run.csv"
    r = _run("simulate", "--c", "0.3", "--ratio", "10", "--theta0", "-0.5", "--control",
             "rate-damping", "--gain", "k=0.6", "--hold", "0", "--json", "--out", str(out))
    assert r.exit_code == 0, r.output
    doc = json.loads(r.output)

    def f(t, y):
        rate = -0.3 + 0.6 * y[1]
        return [y[1], -2 * rate * (1 + y[1]) - 1.5 * math.sin(2 * y[0]), rate]

    def stop(t, y):
        return y[2] + math.log(10.0)
    stop.terminal, stop.direction = True, -1
    ref = solve_ivp(f, (0, 100), [-0.5, 0, 0], method="DOP853", rtol=1e-12, atol=1e-14,
                    events=stop)
    assert doc["tau_reel"] == pytest.approx(ref.t[-1], abs=1e-6)
    assert doc["theta_end"] == pytest.approx(ref.y[0, -1], abs=1e-6)
    assert doc["control"] == "rate-damping" and doc["gains"] == {"k": 0.6}
    assert doc["stop_impulse"] < 0 and doc["slack"] is True  # the abrupt stop's push
    assert doc["units"]["tau_reel"] == "1" and doc["units"]["theta_end"] == "rad"
    # the keys, with units: the length at the stop, time at a tension limit (none:
    # a rate law), the reel-speed and acceleration extremes against SciPy's steps
    assert doc["length_end"] == pytest.approx(0.1, abs=1e-12)
    assert doc["tension_saturated"] == 0.0
    speed = np.exp(ref.y[2]) * (-0.3 + 0.6 * ref.y[1])
    assert doc["reel_speed_min"] == pytest.approx(speed.min(), abs=1e-3)
    assert doc["reel_speed_max"] == pytest.approx(speed.max(), abs=1e-3)
    assert doc["reel_accel_min"] < 0.0 < doc["reel_accel_max"]
    for key in ("length_end", "tension_saturated", "reel_speed_min", "reel_speed_max",
                "reel_accel_min", "reel_accel_max"):
        assert doc["units"][key] == "1", key
    lines = out.read_text().splitlines()
    assert lines[0].startswith("#") and lines[2] == "tau,theta,omega,length,rate,tension"
    data = np.loadtxt(out, delimiter=",", skiprows=3)
    assert data[-1, 3] == pytest.approx(0.1, abs=1e-12)  # the final length, L~ = 1/R


@pytest.mark.slow  # the controlled map's lock-step kernels (~12 s of a core to compile cold)
def test_map_control_over_a_gain_is_cf_and_k0_is_open_loop(tmp_path):
    out = tmp_path / "k.nc"
    r = _run("map", "--control", "rate-damping", "--axes", "theta0,k", "--c", "0.3",
             "--k-range", "0", "0.6", "--gain-points", "2", "--theta0-points", "21",
             "--out", str(out), "--json")
    assert r.exit_code == 0, r.output
    with xr.open_dataset(out, engine="h5netcdf") as ds:
        assert ds["state"].dims == ("k", "theta0")
        assert ds["state"].attrs["flag_meanings"].split()[0] == "oscillating"
        assert ds.attrs["control"] == "rate-damping" and ds["theta0"].attrs["units"] == "rad"
        for key in ("Conventions", "title", "history", "source", "references"):  # CF globals
            assert isinstance(ds.attrs.get(key), str) and ds.attrs[key], key
        for name in ds.coords:  # CF: a coordinate has no missing values, so no _FillValue
            assert "_FillValue" not in ds[name].encoding, name
        assert ds["finished"].dtype == np.int8 and "units" not in ds["finished"].attrs
        from tetherdyn.maps.api import retrieval_map

        ol = retrieval_map(ds["theta0"].values, [0.3], 10.0)
        assert (ds["state"].sel(k=0.0).values == ol["state"].values.reshape(-1)).all()


@pytest.mark.parametrize(("args", "message"), [
    (("control", "--law", "rupp", "--gain", "k=1"), "has no gain 'k'"),
    (("control", "--law", "rupp", "--gain", "a"), "--gain takes NAME=VALUE"),
    (("control", "--law", "rupp", "--gain", "a=x"), "is not a number"),
    (("control", "--law", "rupp", "--gain", "a=4", "--gain", "a=5"), "--gain a is given twice"),
    (("simulate", "--c", "0.3", "--ratio", "10", "--theta0", "0.1", "--gain", "a=4"),
     "--gain needs --control"),
    (("simulate", "--c", "0.3", "--ratio", "10", "--theta0", "0.1", "--control", "rupp",
      "--phi0", "0.1"), "planar"),
    (("simulate", "--c", "0.3", "--ratio", "10", "--theta0", "0.1", "--control",
      "rate-damping", "--law", "uniform"), "law must be 'exponential', got 'uniform'"),
    (("map", "--control", "rate-damping", "--ratio", "10", "--law", "uniform", "--out",
      "x.nc"), "law must be 'exponential', got 'uniform'"),
    (("map", "--control", "rupp", "--resume", "--out", "x.zarr"), "does not take --resume"),
    (("map", "--control", "rate-damping", "--axes", "theta0,k", "--out", "x.nc"),
     "needs the reel rate --c"),
    (("map", "--control", "rate-damping", "--axes", "theta0,k", "--c", "0.3", "--out",
      "x.nc"), "needs --k-range"),
])
def test_bad_control_input_is_one_line_exit_2(args, message, tmp_path, monkeypatch):
    monkeypatch.chdir(tmp_path)
    r = _run(*args)
    assert r.exit_code == 2, r.output
    assert message in r.output and "Traceback" not in r.output
    assert list(tmp_path.iterdir()) == []  # nothing written


def test_the_region_figure_is_the_routh_hurwitz_region():
    from tetherdyn.plots.control import REGION_POINTS, plot_stability_region

    fig = plot_stability_region("rupp", {"a": 4, "b": 1})
    ax = fig.axes[0]
    mesh = ax.collections[0]
    zeta = np.asarray(mesh.get_array()).reshape(REGION_POINTS, REGION_POINTS)
    a = np.linspace(0.0, 10.0, REGION_POINTS)
    b = np.linspace(-1.0, 4.0, REGION_POINTS)
    aa, bb = np.meshgrid(a, b)
    inside = (aa > 3.0) & (bb > 0.0)
    off_edge = (np.abs(aa - 3.0) > 0.05) & (np.abs(bb) > 0.05)
    assert ((zeta > 0) == inside)[off_edge].all()


@pytest.mark.slow  # ~2.5 s under load: four maps through the CLI and NetCDF
def test_sweep_control_stacks_maps_over_r_and_omega0_and_matches_scipy(tmp_path):
    out = tmp_path / "sw.nc"
    r = _run("sweep", "--control", "rate-damping", "--gain", "k=0.6", "--ratio", "5,10",
             "--omega0", "0,0.1", "--c-range", "0.2", "0.4", "--c-points", "2",
             "--theta0-range", "-1", "1", "--theta0-points", "3", "--out", str(out), "--json")
    assert r.exit_code == 0, r.output
    assert json.loads(r.output)["cells"] == 24

    def ref_state(th0, om0, c, ratio):  # the rate law, independent of the package
        def f(t, y):
            rate = -c + 0.6 * y[1]
            return [y[1], -2 * rate * (1 + y[1]) - 1.5 * math.sin(2 * y[0]), rate]

        def stop(t, y):
            return y[2] + math.log(ratio)
        stop.terminal, stop.direction = True, -1
        s = solve_ivp(f, (0, 200), [th0, om0, 0.0], method="DOP853", rtol=1e-12,
                      atol=1e-14, events=stop)
        e = 0.5 * s.y[1, -1] ** 2 + 1.5 * math.sin(s.y[0, -1]) ** 2
        return 0 if e < 1.5 else (1 if s.y[1, -1] > 0 else 2)

    with xr.open_dataset(out, engine="h5netcdf") as ds:
        assert ds["state"].dims == ("ratio", "omega0", "c", "theta0")
        assert ds["ratio"].values.tolist() == [5.0, 10.0] and ds.attrs["control"] == "rate-damping"
        for i, ratio in enumerate((5.0, 10.0)):  # a corner of each (R, omega0) map
            for j, om0 in enumerate((0.0, 0.1)):
                assert int(ds["state"][i, j, 1, 2]) == ref_state(1.0, om0, 0.4, ratio)
    r = _run("sweep", "--control", "rupp", "--phi0", "1deg", "--out", str(out))
    assert r.exit_code == 2 and "does not take --phi0" in r.output


def test_every_command_offers_every_controller():
    """simulate, map, sweep and design take each law of CONTROLLERS (kissel included): the
    choices are the registry's, not a list per command."""
    import click

    from tetherdyn.cli import cli
    from tetherdyn.core.control import CONTROLLERS

    for name in ("simulate", "map", "sweep", "design"):
        opt = next(p for p in cli.commands[name].params if p.name == "control")
        assert isinstance(opt.type, click.Choice), name
        assert sorted(opt.type.choices) == sorted(CONTROLLERS) and "kissel" in CONTROLLERS, name
