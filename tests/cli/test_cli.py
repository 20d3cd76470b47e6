"""The command line: in-process through click's CliRunner, and once through its real entry
point (``python -m tetherdyn``) for the exit codes a shell sees."""

import json
import math

import pandas as pd
import pytest
import xarray as xr
from conftest import assert_one_error_line, bad_argv


def test_entry_point_exit_codes_subprocess(run_subprocess):
    """The real process: exit 0 with JSON on stdout, exit 2 with one error line."""
    ok = run_subprocess("equilibria", "--c", "0.3", "--json", check_rc=0)
    assert json.loads(ok.stdout)["exists"] is True and ok.stderr == ""
    bad = run_subprocess("equilibria", "--c", "nan")
    assert bad.returncode == 2 and bad.stdout == ""
    lines = bad.stderr.strip().splitlines()
    assert len(lines) == 1 and lines[0].startswith("error:") and "finite" in lines[0]


def test_equilibria_json(run_cli):
    out = json.loads(run_cli("equilibria", "--c", "0.3", "--json", check_rc=0).stdout)
    assert out["c"] == 0.3 and out["exists"] is True
    assert [e["branch"] for e in out["equilibria"]] == ["lower", "upper"]
    low = out["equilibria"][0]
    assert set(low) >= {"branch", "theta", "eigenvalues", "discriminant", "trace",
                        "determinant", "type", "label"}
    assert low["theta"] == pytest.approx(0.5 * math.asin(0.4))
    assert low["type"] == "unstable focus" and low["label"] == "spiral"
    assert out["equilibria"][1]["type"] == "saddle"


def test_equilibria_none_is_valid(run_cli):
    out = json.loads(run_cli("equilibria", "--c", "0.9", "--json", check_rc=0).stdout)
    assert {k: out[k] for k in ("c", "exists", "equilibria")} == {
        "c": 0.9, "exists": False, "equilibria": []}
    text = run_cli("equilibria", "--c", "0.9", check_rc=0)
    assert "no equilibria" in text.stdout


def test_simulate_json_and_table(run_cli):
    r = run_cli("simulate", "--c", "0.3", "--ratio", "10", "--theta0", "11.789deg", "--hold",
                "15", "--json", check_rc=0)
    out = json.loads(r.stdout)
    for key in ("theta_end", "omega_end", "energy", "state", "amplitude", "tension_min",
                "slack", "tumbled", "tau_reel", "state_sign_change"):
        assert key in out
    assert out["theta0"] == pytest.approx(math.radians(11.789))
    assert out["state"] == out["state_sign_change"] == "oscillating"
    assert out["tau_reel"] == pytest.approx(math.log(10) / 0.3)
    table = run_cli("simulate", "--c", "0.5", "--ratio", "10", "--theta0", "1.5", check_rc=0)
    assert "spinning" in table.stdout


def test_simulate_writes_csv_and_netcdf(run_cli, tmp_path):
    for name in ("traj.csv", "traj.nc"):
        path = tmp_path / name
        run_cli("simulate", "--c", "0.2", "--ratio", "5", "--theta0", "0.1", "--hold", "5",
                "--out", path, check_rc=0)
        assert path.is_file()
        if name.endswith(".nc"):
            ds = xr.open_dataset(path, engine="h5netcdf")
            assert ds.attrs["state"] == "oscillating" and ds.sizes["tau"] > 100
            assert set(ds.data_vars) >= {"theta", "omega", "length", "tension", "phase"}
            ds.close()
        else:
            data = pd.read_csv(path, comment="#")
            assert list(data.columns[:6]) == ["tau", "theta", "omega", "length", "tension",
                                              "phase"] and data["theta"][0] == 0.1
    # no clobber without --force, and with it the file is replaced
    before = (tmp_path / "traj.csv").read_text()
    p = run_cli("simulate", "--c", "0.2", "--ratio", "5", "--theta0", "0.1", "--out",
                tmp_path / "traj.csv")
    assert_one_error_line(p, "--force")
    assert (tmp_path / "traj.csv").read_text() == before
    run_cli("simulate", "--c", "0.2", "--ratio", "5", "--theta0", "0.1", "--out",
            tmp_path / "traj.csv", "--force", check_rc=0)
    assert (tmp_path / "traj.csv").read_text() != before  # hold 0 now: a shorter series
    assert not [f for f in tmp_path.iterdir() if f.name.startswith(".")]


def test_bad_input_is_one_error_line(run_cli, bad_input, tmp_path):
    """Every command's input errors (the table in conftest.py): exit 2, one ``error:`` line
    naming the problem, no traceback, nothing written."""
    command, args, needle = bad_input
    out = tmp_path / "out"
    out.mkdir()
    assert_one_error_line(run_cli(*bad_argv(command, args, out)), needle)
    assert list(out.iterdir()) == []


def test_unwritable_output_folder(run_cli):
    p = run_cli("simulate", "--c", "0.2", "--ratio", "10", "--theta0", "0.1", "--out",
                "/proc/tetherdyn.csv")
    assert_one_error_line(p, "")
    assert p.stderr.startswith("error: cannot write in '/proc'")


def test_help_and_version(run_cli):
    assert run_cli("--help", check_rc=0).stdout.count("simulate") >= 1
    assert "tetherdyn" in run_cli("--version", check_rc=0).stdout
