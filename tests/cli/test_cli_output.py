"""What the commands print and write (issue 12): numbers with units, JSON with the version,
the echoed inputs and a units map, help that says meaning, unit and default, messages in
flag words, and self-describing ``simulate --out`` files.

The printed numbers are checked against references written here: the note's planar equation
integrated by scipy at rtol 1e-12 with its own right-hand side, the closed-form reel-in time
ln(R)/c~, the closed-form equilibria sin(2 theta) = 4 c~ / 3 and the eigenvalues of their
Jacobian by numpy. Text shows 4 significant figures, so a printed number must match its
reference to half a unit in the 4th figure (relative 5e-4, plus rounding slack).
"""

from __future__ import annotations

import json
import math
import re
import sys
import warnings

import click
import numpy as np
import pandas as pd
import pint
import pytest
import xarray as xr
from scipy.integrate import solve_ivp

from tetherdyn import __version__
from tetherdyn.cli import cli

#: Relative agreement of a number printed with 4 significant figures (half a unit in the
#: last place is 5e-4 at worst, for a leading digit 1).
PRINTED_RTOL = 6e-4
#: No text output may hold a float printed with this many digits or more.
LONG_FLOAT = re.compile(r"\d\.\d{8,}|\d{9,}\.\d")
UREG = pint.UnitRegistry()


def reference_reel_in(c: float, ratio: float, theta0: float, omega0: float = 0.0):
    """theta, theta' at the end of an exponential reel-in: theta'' = 2 c~ (1 + theta')
    - 3/2 sin 2 theta (L'/L = -c~), by scipy at rtol 1e-12."""
    tau_r = math.log(ratio) / c

    def rhs(t, y):
        return [y[1], 2.0 * c * (1.0 + y[1]) - 1.5 * math.sin(2.0 * y[0])]

    sol = solve_ivp(rhs, (0.0, tau_r), [theta0, omega0], method="DOP853", rtol=1e-12,
                    atol=1e-14)
    return tau_r, sol.y[0, -1], sol.y[1, -1]


def rows(stdout: str) -> dict[str, str]:
    """The (quantity, value) cells of the two-column tables, keyed by the JSON key of each
    quantity (the table names it for people: tetherdyn.cli.render.LABELS)."""
    from tetherdyn.cli.render import LABELS

    keys = {name: key for key, name in LABELS.items()}
    out = {}
    for line in stdout.splitlines():
        cells = [c.strip() for c in re.split(r"\s{2,}", line.strip())]
        if len(cells) == 2 and cells[0]:
            name = cells[0].removesuffix(" (rad per unit τ)")
            out[keys.get(name, name)] = cells[1]
    return out


def first_number(text: str) -> float:
    return float(re.match(r"\s*([-+]?[0-9.]+(?:e[-+]?[0-9]+)?)", text).group(1))


def numeric_leaves(value, path=""):
    if isinstance(value, dict):
        for k, v in value.items():
            if path == "" and k in ("units", "encoding"):
                continue
            yield from numeric_leaves(v, f"{path}.{k}" if path else k)
    elif isinstance(value, list):
        for v in value:
            yield from numeric_leaves(v, path)
    elif isinstance(value, (int, float)) and not isinstance(value, bool):
        yield path


def check_json_document(doc: dict, inputs: dict) -> None:
    """The common JSON contract: the version, the echoed inputs, a flat units map that
    covers every numeric field, each unit readable by pint."""
    assert doc["tetherdyn_version"] == __version__
    for k, v in inputs.items():
        assert doc["inputs"][k] == pytest.approx(v), k
    units = doc["units"]
    missing = sorted(set(numeric_leaves(doc)) - set(units))
    assert not missing, f"numeric fields without a unit: {missing}"
    for key, unit in units.items():
        assert "[" not in key, key  # list items without an index
        UREG.parse_units(unit)  # a pint unit string


def test_simulate_text_numbers_match_an_independent_integration(run_cli):
    c, ratio, theta0 = 0.3, 10.0, 0.1
    r = run_cli("simulate", "--c", c, "--ratio", ratio, "--theta0", theta0, check_rc=0)
    table = rows(r.stdout)
    tau_r, th, om = reference_reel_in(c, ratio, theta0)
    energy = 0.5 * om**2 + 1.5 * math.sin(th) ** 2  # the pendulum energy, separatrix 3/2
    assert first_number(table["tau_reel"]) == pytest.approx(tau_r, rel=PRINTED_RTOL)
    assert table["theta_end"].endswith("°)") and " rad (" in table["theta_end"]
    assert first_number(table["theta_end"]) == pytest.approx(th, rel=PRINTED_RTOL)
    deg = float(re.search(r"\(([-0-9.]+)°\)", table["theta_end"]).group(1))
    assert deg == pytest.approx(math.degrees(th), rel=2e-3)  # degrees to 3 figures
    assert first_number(table["omega_end"]) == pytest.approx(
        om, rel=PRINTED_RTOL)
    assert first_number(table["energy"]) == pytest.approx(energy, rel=PRINTED_RTOL)
    amp = math.asin(math.sqrt(2.0 * energy / 3.0))
    assert first_number(table["amplitude"]) == pytest.approx(amp, rel=PRINTED_RTOL)
    # the abrupt stop needs a push: slack from the stop (issue 22.4), at tau_r
    assert table["slack"].startswith("yes, from the stop") and table["tumbled"] == "no"
    assert first_number(table["slack"].split("tau")[1]) == pytest.approx(tau_r,
                                                                        rel=PRINTED_RTOL)
    assert not LONG_FLOAT.search(r.stdout), r.stdout
    assert "None" not in r.stdout and "{" not in r.stdout


def test_simulate_spinning_text_has_no_none(run_cli):
    r = run_cli("simulate", "--c", "0.5", "--ratio", "10", "--theta0", "1.5", check_rc=0)
    table = rows(r.stdout)
    assert table["state"] == "spinning" and table["amplitude"] == "—"
    assert "None" not in r.stdout and not LONG_FLOAT.search(r.stdout)


def test_simulate_json_has_version_inputs_and_units(run_cli):
    r = run_cli("simulate", "--c", "0.3", "--ratio", "10", "--theta0", "12deg", "--hold",
                "6.283185307179586", "--json", check_rc=0)
    doc = json.loads(r.stdout)
    check_json_document(doc, {"c": 0.3, "ratio": 10.0, "theta0": math.radians(12.0),
                              "hold": 2 * math.pi})
    assert doc["units"]["tension_min"] == "1" and doc["units"]["theta_end"] == "rad"
    assert doc["c_tilde"] == doc["c"] == 0.3
    # every existing key is kept
    assert {"c", "ratio", "theta0", "omega0", "law", "hold", "tau_reel", "theta_end",
            "omega_end", "energy", "state", "amplitude", "tension_min", "tension_max",
            "slack", "margin", "nfev", "message"} <= set(doc)
    tau_r, th, _ = reference_reel_in(0.3, 10.0, math.radians(12.0))
    assert doc["tau_reel"] == pytest.approx(tau_r, rel=1e-12)
    assert doc["theta_end"] == pytest.approx(th, rel=1e-7)  # both at rtol ~1e-10..1e-12


def test_equilibria_text_and_json_match_the_closed_form(run_cli):
    c = 0.3
    lower = 0.5 * math.asin(4.0 * c / 3.0)  # theta' = 0: 2 c~ = 3/2 sin 2 theta
    upper = math.pi / 2 - lower

    def eig(theta):  # Jacobian of (theta', 2 c~ (1 + theta') - 3/2 sin 2 theta)
        return np.linalg.eigvals(np.array([[0.0, 1.0], [-3.0 * math.cos(2 * theta), 2 * c]]))

    doc = json.loads(run_cli("equilibria", "--c", c, "--json", check_rc=0).stdout)
    check_json_document(doc, {"c": c})
    assert doc["c_tilde"] == c and doc["units"]["equilibria.theta"] == "rad"
    assert "[real, imaginary]" in doc["encoding"]["equilibria.eigenvalues"]
    got = {e["branch"]: e for e in doc["equilibria"]}
    for branch, theta in (("lower", lower), ("upper", upper)):
        assert got[branch]["theta"] == pytest.approx(theta, rel=1e-12)
        pairs = sorted((complex(re_, im) for re_, im in got[branch]["eigenvalues"]),
                       key=lambda z: (z.real, z.imag))
        ref = sorted((complex(z) for z in eig(theta)), key=lambda z: (z.real, z.imag))
        assert np.allclose(pairs, ref, rtol=1e-10, atol=1e-12)
    text = run_cli("equilibria", "--c", c, check_rc=0).stdout
    assert f"{lower:.4g} rad ({math.degrees(lower):.3g}°)" in text
    assert not LONG_FLOAT.search(text) and "None" not in text


def test_map_summary_text_and_json_have_units(run_cli, tmp_path):
    grid = ["--c-points", "6", "--theta0-points", "8", "--quiet"]
    r = run_cli("map", *grid, "--out", tmp_path / "m.nc", "--json", check_rc=0)
    doc = json.loads(r.stdout)
    check_json_document(doc, {"c_points": 6, "theta0_points": 8, "ratio": 10.0})
    assert doc["cells"] == 48 and doc["units"]["seconds"] == "s"
    assert {"cells", "oscillating_fraction", "seconds", "shape", "dims", "uncertain"} <= \
        set(doc)
    text = run_cli("map", *grid, "--out", tmp_path / "m2.nc", check_rc=0).stdout
    table = rows(text)
    assert table["cells"] == "48" and table["seconds"].endswith(" s")
    assert re.fullmatch(r"\d+ × \d+ \(\w+ × \w+\)", table["shape"]), table["shape"]
    assert not LONG_FLOAT.search(text) and "[" not in table["shape"]


def test_simulate_out_netcdf_is_self_describing(run_cli, tmp_path):
    out = tmp_path / "run.nc"
    run_cli("simulate", "--c", "0.5", "--ratio", "10", "--theta0", "1.5", "--hold", "2",
            "--out", out, check_rc=0)
    with warnings.catch_warnings():
        warnings.simplefilter("error")
        ds = xr.open_dataset(out, engine="h5netcdf").load()
    for key in ("Conventions", "title", "source", "history", "tetherdyn_version"):
        assert isinstance(ds.attrs[key], str) and ds.attrs[key], key
    assert ds["tau"].attrs["units"] == "1" and "one orbit" in ds["tau"].attrs["long_name"]
    assert {n for n in ds.data_vars if ds[n].dims == ("tau",)} == {
        "theta", "omega", "length", "tension", "phase"}
    for name in ("theta", "omega", "length", "tension"):
        assert ds[name].attrs["units"] and ds[name].attrs["long_name"], name
        UREG.parse_units(ds[name].attrs["units"])
    assert ds["phase"].attrs["flag_meanings"] == "reel_in hold"
    # results are 0-d variables with units (issue 12), not "none" strings: a spinning run
    # has no amplitude (NaN with a comment)
    assert "none" not in [v for v in ds.attrs.values() if isinstance(v, str)]
    assert np.isnan(ds["amplitude"]) and ds["amplitude"].attrs["comment"]
    assert ds["energy"].attrs["units"] == "1" and ds["theta_end"].attrs["units"] == "rad"
    assert ds["energy"].dtype == float and ds.attrs["state"] == "spinning"
    assert int(ds["nfev"]) == ds["nfev"] and int(ds["slack"]) in (0, 1)
    assert ds["slack_intervals"].dims == ("slack_interval", "bound")
    _, th, _ = reference_reel_in(0.5, 10.0, 1.5)
    assert float(ds["theta_end"]) == pytest.approx(th, rel=1e-7)
    assert float(ds["theta"][0]) == 1.5


def test_simulate_out_3d_adds_phi_series(run_cli, tmp_path):
    argv = ["simulate", "--c", "0.2", "--ratio", "10", "--theta0", "0.15", "--phi0", "0.05",
            "--phi-rate0", "0.01", "--hold", "0"]
    run_cli(*argv, "--out", tmp_path / "r.nc", check_rc=0)
    run_cli(*argv, "--out", tmp_path / "r.csv", check_rc=0)
    ds = xr.load_dataset(tmp_path / "r.nc", engine="h5netcdf")
    assert ds["phi"].attrs["units"] == "rad" and ds["phi_rate"].attrs["units"] == "rad"
    assert "3-D" in ds.attrs["source"] and float(ds["phi"][0]) == 0.05
    df = pd.read_csv(tmp_path / "r.csv", comment="#")
    assert list(df.columns) == ["tau", "theta", "omega", "length", "tension", "phase", "phi",
                                "phi_rate"]
    np.testing.assert_array_equal(df["phi"].to_numpy(), ds["phi"].to_numpy())


def test_simulate_out_csv_names_columns_units_and_phases(run_cli, tmp_path):
    out = tmp_path / "run.csv"
    run_cli("simulate", "--c", "0.3", "--ratio", "10", "--theta0", "0.1", "--hold", "2",
            "--out", out, check_rc=0)
    header = [line for line in out.read_text().splitlines() if line.startswith("#")]
    assert any(line.startswith("# theta [rad]") for line in header)
    assert any("2 pi is one orbit" in line for line in header)
    df = pd.read_csv(out, comment="#")
    assert list(df.columns) == ["tau", "theta", "omega", "length", "tension", "phase"]
    assert set(df["phase"]) == {"reel_in", "hold"}
    tau_r, th, _ = reference_reel_in(0.3, 10.0, 0.1)
    end = df[df["phase"] == "reel_in"].iloc[-1]
    assert end["tau"] == pytest.approx(tau_r, rel=1e-12)
    assert end["theta"] == pytest.approx(th, rel=1e-7)


def _options(command: click.Command):
    return [p for p in command.params if isinstance(p, click.Option) and p.name != "help"]


def test_every_option_has_help_and_shows_its_default():
    parent = click.Context(cli, info_name="tetherdyn", **cli.context_settings)
    for name, command in cli.commands.items():
        ctx = click.Context(command, info_name=name, parent=parent)
        for opt in _options(command):
            assert opt.help and len(opt.help) > 10, (name, opt.name)
            _, text = opt.get_help_record(ctx)
            if opt.default is not None and not opt.is_flag and not opt.required:
                assert "[default:" in text or "default:" in opt.help, (name, opt.name, text)


@pytest.mark.parametrize("command, needle", [
    ("map", "Number of points on the c~ axis"),
    ("map", "Number of points on the theta0 axis"),
    ("map", "[exponential|uniform|table:FILE.csv]"),
    ("simulate", "2 pi is one orbit"),
    ("figures", "dots per inch"),
    ("validate", "N s/m"),
])
def test_help_names_meaning_and_unit(run_cli, command, needle):
    assert needle in " ".join(run_cli(command, "--help", check_rc=0).stdout.split())


@pytest.mark.parametrize("argv", [
    ["simulate", "--c", "0.3", "--ratio", "10", "--theta0", "0.1"],
    ["map", "--out", "x.nc"],
    ["sweep", "--out", "x.nc"],
    ["validate", "--altitude", "300km", "--mass-a", "1e5kg", "--mass-b", "500kg",
     "--length-initial", "20km", "--ratio", "10", "--c", "0.3", "--theta0", "0.1"],
    ["design", "--preset", "tss1r"],
])
def test_law_is_a_choice_of_the_library_table(run_cli, argv):
    from tetherdyn.core.laws import LAW_NAMES

    r = run_cli(*argv, "--law", "parabolic")
    assert r.exit_code == 2
    lines = r.stderr.strip().splitlines()
    assert len(lines) == 1 and lines[0].startswith("error:")
    assert all(law in lines[0] for law in LAW_NAMES), lines[0]


def test_messages_name_flags_not_python_keywords(run_cli, tmp_path):
    out = tmp_path / "run.csv"
    out.write_text("keep")
    r = run_cli("simulate", "--c", "0.3", "--ratio", "10", "--theta0", "0.1", "--out", out)
    assert r.exit_code == 2 and "--force" in r.stderr and "force=True" not in r.stderr
    r = run_cli("simulate", "--c", "0.3", "--ratio", "10", "--theta0", "0.1",
                "--max-steps", "10")
    assert r.exit_code == 2 and "--max-steps" in r.stderr and "max_steps=" not in r.stderr


def test_cli_import_stays_light(run_subprocess, tmp_path):
    """Importing the command line loads none of the heavy libraries (a fresh interpreter is
    essential: this process has them all)."""
    import subprocess

    code = ("import sys, tetherdyn.cli; print(sorted(m for m in ('scipy', 'numba', "
            "'xarray', 'pint', 'matplotlib', 'zarr', 'pandas', 'rich') if m in sys.modules))")
    proc = subprocess.run([sys.executable, "-c", code], capture_output=True, text=True,
                          timeout=120, check=True)
    assert proc.stdout.strip() == "[]", proc.stdout


def test_sweep_summary_json_and_text_have_units(run_cli, tmp_path):
    grid = ["--ratio", "2,5", "--c-points", "4", "--theta0-points", "5", "--quiet"]
    doc = json.loads(run_cli("sweep", *grid, "--out", tmp_path / "s.nc", "--json",
                             check_rc=0).stdout)
    check_json_document(doc, {"c_points": 4, "theta0_points": 5})
    assert doc["inputs"]["ratio"] == [2.0, 5.0] and doc["cells"] == 40
    assert doc["units"]["inputs.ratio"] == "1"
    assert doc["units"]["shape"] == "1" and doc["units"]["seconds"] == "s"
    table = rows(run_cli("sweep", *grid, "--out", tmp_path / "s2.nc", check_rc=0).stdout)
    assert table["cells"] == "40" and table["shape"].startswith("2 × ")
    assert "ratio" in table["shape"]


def test_design_flags_are_the_library_design_keys():
    """The design command's mission flags are the library's DESIGN_KEYS (one table), all
    but the mission's name."""
    from tetherdyn.mission.config import DESIGN_KEYS

    names = {p.name for p in cli.commands["design"].params}
    assert set(DESIGN_KEYS) - {"name"} <= names


@pytest.mark.parametrize("command", ["map", "sweep"])
def test_criterion_is_a_choice_of_the_library_table(run_cli, command):
    from tetherdyn.maps.criteria import CRITERIA

    r = run_cli(command, "--out", "x.nc", "--criterion", "vibes")
    assert r.exit_code == 2
    lines = r.stderr.strip().splitlines()
    assert len(lines) == 1 and all(name in lines[0] for name in CRITERIA), lines


def test_3d_summary_units_name_every_3d_state():
    from tetherdyn.maps.schema import SPATIAL_SUMMARY_UNITS, STATE_MEANINGS_3D, STATES_3D

    assert STATES_3D == tuple(STATE_MEANINGS_3D.split())
    assert set(STATES_3D) <= set(SPATIAL_SUMMARY_UNITS)


def test_theta0_phi0_map_json_has_units(run_cli, tmp_path):
    r = run_cli("map", "--axes", "theta0,phi0", "--c", "0.3", "--theta0-points", "3",
                "--phi0-points", "2", "--out", tmp_path / "p.nc", "--json", check_rc=0)
    doc = json.loads(r.stdout)
    check_json_document(doc, {"c_fixed": 0.3, "phi0_points": 2})
    assert doc["cells"] == 6 and doc["units"]["phi_rate0"] == "1"


def test_3d_sweep_json_and_text_have_units(run_cli, tmp_path):
    grid = ["--phi0", "0,0.05", "--c-points", "2", "--theta0-points", "3", "--quiet"]
    doc = json.loads(run_cli("sweep", *grid, "--out", tmp_path / "s.nc", "--json",
                             check_rc=0).stdout)
    check_json_document(doc, {"c_points": 2, "theta0_points": 3})
    assert doc["cells"] == 12 and doc["units"]["undetermined_fraction"] == "1"
    table = rows(run_cli("sweep", *grid, "--out", tmp_path / "s2.nc", check_rc=0).stdout)
    assert table["shape"].startswith("2 × ") and "phi0" in table["shape"]
    assert not LONG_FLOAT.search(" ".join(table.values()))
