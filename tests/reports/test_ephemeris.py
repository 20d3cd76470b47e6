"""``design --epoch T --ephemeris FILE.oem`` (issue 29): both end bodies as a CCSDS OEM 2.0
(KVN) in EME2000, read back (by a reader of the format's own, and by ccsds-ndm where it is
installed): the bodies are the tether length apart, their centre of mass flies the circular
orbit in the plane asked for, and the velocities are the positions' derivatives."""

from __future__ import annotations

import datetime as dt
import math

import numpy as np
import pytest
from click.testing import CliRunner

from tetherdyn.cli import cli
from tetherdyn.mission.design import design
from tetherdyn.mission.spec import Mission
from tetherdyn.reports.commands import command_table
from tetherdyn.reports.ephemeris import write_oem

MISSION = Mission(altitude="300 km", mass_a="100 t", mass_b="500 kg", length_initial="20 km",
                  length_final="2 km", duration="3 h", hold="20 min")
EPOCH = "2026-03-01T00:00:00Z"


def read_kvn(text: str) -> dict[str, dict]:
    """OEM KVN segments: object name -> {"meta": {...}, "t": seconds, "x": (n, 6) SI}."""
    segments, meta, rows, where = {}, {}, [], "head"
    t0 = dt.datetime(2026, 3, 1, tzinfo=dt.UTC)
    for line in text.splitlines():
        line = line.strip()
        if line == "META_START":
            if meta:
                segments[meta["OBJECT_NAME"]] = {"meta": meta, "rows": rows}
            meta, rows, where = {}, [], "meta"
        elif line == "META_STOP":
            where = "data"
        elif where == "meta" and "=" in line:
            key, value = (s.strip() for s in line.split("=", 1))
            meta[key] = value
        elif where == "data" and line and not line.startswith("COMMENT"):
            stamp, *values = line.split()
            t = dt.datetime.fromisoformat(stamp).replace(tzinfo=dt.UTC)
            rows.append([(t - t0).total_seconds(), *map(float, values)])
    segments[meta["OBJECT_NAME"]] = {"meta": meta, "rows": rows}
    for seg in segments.values():
        a = np.array(seg.pop("rows"))
        seg["t"], seg["x"] = a[:, 0], a[:, 1:] * 1e3  # km -> m
    return segments


@pytest.fixture(scope="module")
def oem(tmp_path_factory):
    d = design(MISSION)
    path = write_oem(d, tmp_path_factory.mktemp("oem") / "retrieval.oem", EPOCH,
                     inclination=math.radians(51.6), raan=math.radians(40.0))
    return d, path, read_kvn(path.read_text(encoding="utf-8"))


def test_the_header_and_segments(oem):
    _, path, segs = oem
    text = path.read_text(encoding="utf-8")
    assert text.startswith("CCSDS_OEM_VERS = 2.0\n")
    assert list(segs) == ["TETHER END A", "TETHER END B"]
    for seg in segs.values():
        m = seg["meta"]
        assert (m["CENTER_NAME"], m["REF_FRAME"], m["TIME_SYSTEM"]) == ("EARTH", "EME2000",
                                                                         "UTC")
        assert m["START_TIME"].startswith("2026-03-01T00:00:00") and np.all(np.diff(seg["t"]) > 0)


def test_the_bodies_are_the_tether_length_apart(oem):
    d, _, segs = oem
    a, b = segs["TETHER END A"], segs["TETHER END B"]
    assert np.array_equal(a["t"], b["t"])
    table = command_table(d)
    length = np.interp(a["t"], table["time_s"], table["length_m"])
    gap = np.linalg.norm(a["x"][:, :3] - b["x"][:, :3], axis=1)
    # the file's 10 significant figures of km: ~1 mm on 6678 km
    assert np.allclose(gap, length, atol=0.01)
    assert gap[0] == pytest.approx(20e3, abs=0.01) and gap[-1] == pytest.approx(2e3, abs=0.01)


def test_the_centre_of_mass_flies_the_circular_orbit_in_its_plane(oem):
    d, _, segs = oem
    ma, mb = d.mission.mass_a, d.mission.mass_b
    cm = (ma * segs["TETHER END A"]["x"] + mb * segs["TETHER END B"]["x"]) / (ma + mb)
    r0 = (3.986004418e14 / d.orbit_rate**2) ** (1 / 3)
    assert np.allclose(np.linalg.norm(cm[:, :3], axis=1), r0, rtol=1e-9)
    assert np.allclose(np.linalg.norm(cm[:, 3:], axis=1), r0 * d.orbit_rate, rtol=1e-8)
    normal = np.cross(cm[0, :3], cm[0, 3:])
    normal /= np.linalg.norm(normal)
    assert math.degrees(math.acos(normal[2])) == pytest.approx(51.6, abs=1e-6)
    node = np.cross([0.0, 0.0, 1.0], normal)
    assert math.degrees(math.atan2(node[1], node[0])) == pytest.approx(40.0, abs=1e-6)


def test_velocities_are_the_positions_derivatives(oem):
    _, _, segs = oem
    a = segs["TETHER END A"]
    t, x = a["t"], a["x"]
    fd = np.gradient(x[:, :3], t, axis=0)
    inner = slice(5, -5)
    assert np.allclose(fd[inner], x[inner, 3:], rtol=2e-3, atol=2e-3)


@pytest.mark.slow  # ccsds-ndm (GPL, not a dependency) takes ~12 s on the ~3000 states
def test_ccsds_ndm_reads_it(oem):
    ndm = pytest.importorskip("ccsds_ndm.ndm_io")
    _, path, segs = oem
    o = ndm.NdmIo().from_path(path)
    assert [s.metadata.object_name for s in o.body.segment] == list(segs)
    first = o.body.segment[0].data.state_vector[0]
    assert first.x.value * 1e3 == pytest.approx(segs["TETHER END A"]["x"][0, 0], rel=1e-12)


def test_the_cli_checks_its_inputs_and_writes_the_file(tmp_path):
    out = tmp_path / "e.oem"
    base = ["design", "--altitude", "300km", "--mass-a", "1e5kg", "--mass-b", "500kg",
            "--length-initial", "20km", "--length-final", "2km", "--duration", "3h",
            "--hold", "0"]
    r = CliRunner().invoke(cli, [*base, "--ephemeris", str(out)])
    assert r.exit_code == 2 and "--ephemeris needs --epoch" in r.stderr and not out.exists()
    r = CliRunner().invoke(cli, [*base, "--epoch", EPOCH])
    assert r.exit_code == 2 and "--epoch needs --ephemeris FILE.oem or --czml" in r.stderr
    czml = tmp_path / "e.czml"
    r = CliRunner().invoke(cli, [*base, "--czml", str(czml), "--epoch", EPOCH])
    assert r.exit_code == 0 and f"czml: {czml}" in r.stdout and czml.read_text()[0] == "["
    r = CliRunner().invoke(cli, [*base, "--ephemeris", str(out), "--epoch", EPOCH])
    assert r.exit_code == 0 and f"ephemeris: {out}" in r.stdout
    assert read_kvn(out.read_text(encoding="utf-8"))["TETHER END B"]["meta"]["OBJECT_ID"]


def test_czml_holds_both_bodies_and_the_tether_between_them(oem, tmp_path):
    import json

    from tetherdyn.reports.ephemeris import write_czml

    d, _, segs = oem
    path = write_czml(d, tmp_path / "retrieval.czml", EPOCH, inclination=math.radians(51.6),
                      raan=math.radians(40.0))
    doc = json.loads(path.read_text(encoding="utf-8"))
    assert doc[0]["id"] == "document" and doc[0]["version"] == "1.0"
    assert doc[0]["clock"]["interval"].startswith("2026-03-01T00:00:00")
    bodies = {p["id"]: p for p in doc if "position" in p}
    assert set(bodies) == {"tether-end-a", "tether-end-b"}
    xyz = {}
    for key, p in bodies.items():
        assert p["position"]["referenceFrame"] == "INERTIAL"
        xyz[key] = np.array(p["position"]["cartesian"]).reshape(-1, 4)
    # the same states as the OEM's (m), so the same separation: the tether length
    a, b = xyz["tether-end-a"], xyz["tether-end-b"]
    assert np.allclose(a[:, 1:], segs["TETHER END A"]["x"][:, :3], atol=0.01)
    gap = np.linalg.norm(a[:, 1:] - b[:, 1:], axis=1)
    assert gap[0] == pytest.approx(20e3, rel=1e-9) and gap[-1] == pytest.approx(2e3, rel=1e-9)
    (tether,) = [p for p in doc if p["id"] == "tether"]
    assert tether["polyline"]["positions"]["references"] == ["tether-end-a#position",
                                                             "tether-end-b#position"]
