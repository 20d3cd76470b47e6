"""``design --commands FILE.csv`` (issue 29): the reel command and state table an operator
loads into a reel controller, read back with pandas and checked against the design."""

from __future__ import annotations

import json

import numpy as np
import pytest
from click.testing import CliRunner

from tetherdyn.cli import cli
from tetherdyn.mission.design import design
from tetherdyn.mission.spec import Mission
from tetherdyn.reports.commands import COLUMNS, write_commands

MISSION = Mission(altitude="300 km", mass_a="100 t", mass_b="500 kg", length_initial="20 km",
                  length_final="2 km", duration="3 h", hold="30 min", law="uniform")


@pytest.fixture(scope="module")
def table(tmp_path_factory):
    pd = pytest.importorskip("pandas")
    d = design(MISSION)
    path = write_commands(d, tmp_path_factory.mktemp("cmd") / "commands.csv")
    return d, path, pd.read_csv(path, comment="#")


def test_columns_and_units_on_comment_lines(table):
    _, path, t = table
    assert list(t.columns) == ["time_s", "length_m", "speed_m_s", "accel_m_s2", "tension_N",
                               "theta_deg", "phase"]
    head = [ln for ln in path.read_text().splitlines() if ln.startswith("#")]
    assert head[0].startswith("# tetherdyn ") and "verdict GO" in head[0]
    for name, (unit, _) in COLUMNS.items():
        assert any(ln.startswith(f"# {name}" + (f" [{unit}]" if unit else "")) for ln in head)
    assert set(t["phase"]) == {"reel_in", "hold"}


def test_the_commands_are_the_designs_law(table):
    d, _, t = table
    reel = (t["phase"] == "reel_in").to_numpy()
    # time never goes back (the reel-in's last sample and the hold's first share their instant)
    assert t["time_s"].iloc[0] == 0.0 and np.all(np.diff(t["time_s"]) >= 0)
    assert t["length_m"].iloc[0] == pytest.approx(20e3, rel=1e-12)
    assert t["length_m"].iloc[-1] == pytest.approx(2e3, rel=1e-9)
    # the speed is the length's derivative (a central difference on the uniform reel)
    inner = reel & (t["time_s"] > 60).to_numpy() & (t["time_s"] < d.t_reel - 2 * d.stop_ramp)
    fd = np.gradient(t["length_m"][inner].to_numpy(), t["time_s"][inner].to_numpy())
    assert np.allclose(fd, t["speed_m_s"][inner], rtol=1e-6)
    assert np.abs(t["speed_m_s"]).max() == pytest.approx(d.reel_speed_max, rel=1e-6)
    assert (t["speed_m_s"][~reel] == 0).all() and (t["accel_m_s2"][~reel] == 0).all()
    # the predicted state: the design's own tension extremes and angle
    assert t["tension_N"].max() == pytest.approx(d.tension_max, rel=1e-6)
    assert t["theta_deg"].iloc[0] == pytest.approx(np.degrees(d.theta0), rel=1e-12)


def test_the_cli_writes_it_and_says_so(tmp_path):
    out = tmp_path / "c.csv"
    args = ["design", "--altitude", "300km", "--mass-a", "1e5kg", "--mass-b", "500kg",
            "--length-initial", "20km", "--length-final", "2km", "--duration", "3h",
            "--commands", str(out)]
    r = CliRunner().invoke(cli, args)
    assert r.exit_code == 0, r.output
    assert f"commands: {out}" in r.stdout and out.read_text().startswith("# tetherdyn ")
    r = CliRunner().invoke(cli, args)  # no clobber without --force
    assert r.exit_code == 2 and "--force" in r.stderr
    doc = json.loads(CliRunner().invoke(cli, [*args, "--force", "--json"]).stdout)
    assert doc["commands"] == str(out) and "decision" in doc
