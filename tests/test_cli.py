"""The command line through its real entry point: a subprocess and click's CliRunner."""

import json
import math
import subprocess
import sys

import numpy as np
import pytest
import xarray as xr
from click.testing import CliRunner

from tetherdyn.cli import cli


def run(*args, check_rc=None):
    proc = subprocess.run([sys.executable, "-m", "tetherdyn", *args], capture_output=True,
                          text=True, timeout=120)
    if check_rc is not None:
        assert proc.returncode == check_rc, proc.stderr
    return proc


def test_equilibria_json_subprocess():
    out = json.loads(run("equilibria", "--c", "0.3", "--json", check_rc=0).stdout)
    assert out["c"] == 0.3 and out["exists"] is True
    assert [e["branch"] for e in out["equilibria"]] == ["lower", "upper"]
    low = out["equilibria"][0]
    assert set(low) >= {"branch", "theta", "eigenvalues", "discriminant", "trace",
                        "determinant", "type", "label"}
    assert low["theta"] == pytest.approx(0.5 * math.asin(0.4))
    assert low["type"] == "unstable focus" and low["label"] == "spiral"
    assert out["equilibria"][1]["type"] == "saddle"


def test_equilibria_none_is_valid():
    out = json.loads(run("equilibria", "--c", "0.9", "--json", check_rc=0).stdout)
    assert out == {"c": 0.9, "exists": False, "equilibria": []}
    text = CliRunner().invoke(cli, ["equilibria", "--c", "0.9"])
    assert text.exit_code == 0 and "no equilibria" in text.output


def test_simulate_json_and_table():
    r = CliRunner().invoke(cli, ["simulate", "--c", "0.3", "--ratio", "10", "--theta0",
                                 "11.789deg", "--hold", "15", "--json"])
    assert r.exit_code == 0, r.output
    out = json.loads(r.output)
    for key in ("theta_end", "omega_end", "energy", "state", "amplitude", "tension_min",
                "slack", "tumbled", "tau_reel", "state_sign_change"):
        assert key in out
    assert out["theta0"] == pytest.approx(math.radians(11.789))
    assert out["state"] == out["state_sign_change"] == "oscillating"
    assert out["tau_reel"] == pytest.approx(math.log(10) / 0.3)
    table = CliRunner().invoke(cli, ["simulate", "--c", "0.5", "--ratio", "10", "--theta0",
                                     "1.5"])
    assert table.exit_code == 0 and "spinning" in table.output


def test_simulate_writes_csv_and_netcdf(tmp_path):
    for name in ("traj.csv", "traj.nc"):
        path = tmp_path / name
        run("simulate", "--c", "0.2", "--ratio", "5", "--theta0", "0.1", "--hold", "5",
            "--out", str(path), check_rc=0)
        assert path.is_file()
        if name.endswith(".nc"):
            ds = xr.open_dataset(path, engine="h5netcdf")
            assert ds.attrs["state"] == "oscillating" and ds.sizes["tau"] > 100
            assert set(ds.data_vars) >= {"theta", "omega", "length", "tension", "phase"}
            ds.close()
        else:
            data = np.loadtxt(path, delimiter=",", skiprows=1)
            assert data.shape[1] == 6 and data[0, 1] == 0.1
    # no clobber without --force, and with it the file is replaced
    p = run("simulate", "--c", "0.2", "--ratio", "5", "--theta0", "0.1", "--out",
            str(tmp_path / "traj.csv"))
    assert p.returncode == 2 and "--force" in p.stderr
    run("simulate", "--c", "0.2", "--ratio", "5", "--theta0", "0.1", "--out",
        str(tmp_path / "traj.csv"), "--force", check_rc=0)
    assert not [f for f in tmp_path.iterdir() if f.name.startswith(".")]


BAD = [
    (["simulate", "--c", "nan", "--ratio", "10", "--theta0", "0.1"], "finite"),
    (["simulate", "--c", "0.2", "--ratio", "inf", "--theta0", "0.1"], "finite"),
    (["simulate", "--c", "abc", "--ratio", "10", "--theta0", "0.1"], "not a number"),
    (["simulate", "--c", "0.2", "--ratio", "10", "--theta0", "12grad"], "not an angle"),
    (["simulate", "--c", "0.2", "--ratio", "0", "--theta0", "0.1"], "ratio"),
    (["simulate", "--c", "0.2", "--ratio", "-2", "--theta0", "0.1"], "ratio"),
    (["simulate", "--c", "0", "--ratio", "10", "--theta0", "0.1"], "c~ = 0"),
    (["simulate", "--c", "-0.2", "--ratio", "10", "--theta0", "0.1"], "sign of c~"),
    (["simulate", "--c", "0.2", "--ratio", "10", "--theta0", "0.1", "--hold", "-1"], "hold"),
    (["simulate", "--c", "0.2", "--ratio", "10", "--theta0", "0.1", "--law", "cubic"], "law"),
    (["simulate", "--c", "0.2", "--ratio", "10", "--theta0", "0.1", "--bogus"], "bogus"),
    (["simulate", "--c", "0.2", "--ratio", "10"], "theta0"),
    (["simulate", "--c", "1e308", "--ratio", "10", "--theta0", "0.1"], "|c~| must be"),
    (["simulate", "--c", "0.2", "--ratio", "1e300", "--theta0", "0.1"], "between"),
    (["equilibria", "--c", "nan"], "finite"),
    (["frobnicate"], "frobnicate"),
]


@pytest.mark.parametrize(("args", "needle"), BAD)
def test_bad_input_subprocess(args, needle, tmp_path):
    out = tmp_path / "x.csv"
    extra = ["--out", str(out)] if args[0] == "simulate" else []
    p = run(*args, *extra)
    assert p.returncode == 2
    lines = p.stderr.strip().splitlines()
    assert len(lines) == 1 and lines[0].startswith("error:") and needle in lines[0], p.stderr
    assert "Traceback" not in p.stderr and p.stdout == ""
    assert not out.exists() and list(tmp_path.iterdir()) == []


def test_bad_output_suffix(tmp_path):
    p = run("simulate", "--c", "0.2", "--ratio", "10", "--theta0", "0.1", "--out",
            str(tmp_path / "x.txt"))
    assert p.returncode == 2 and ".csv" in p.stderr and list(tmp_path.iterdir()) == []


def test_unwritable_output_folder():
    p = run("simulate", "--c", "0.2", "--ratio", "10", "--theta0", "0.1", "--out",
            "/proc/tetherdyn.csv")
    assert p.returncode == 2 and p.stderr.startswith("error: cannot write in '/proc'")
    assert "Traceback" not in p.stderr


def test_help_and_version():
    assert run("--help", check_rc=0).stdout.count("simulate") >= 1
    assert "tetherdyn" in run("--version", check_rc=0).stdout
