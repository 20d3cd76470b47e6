"""The 3-D writers check their inputs before they touch the output (issue 14 follow-up).

``map --phi0``, ``map --axes theta0,phi0`` and ``sweep --phi0`` (and their library writers
:func:`~tetherdyn.maps.spatial.write_spatial_map`,
:func:`~tetherdyn.maps.spatial.write_phi_map`,
:func:`~tetherdyn.maps.spatial_sweep.sweep`) validate every input first: a bad one is one
``error:`` line (exit 2) and the output's folder is left exactly as it was. Checked here
with what a killed run leaves beside the output (a stale lock of a dead pid, a temporary
file or store): the next *valid* run would take over the lock and remove them
(tests/maps/test_spatial_outputs_lock.py), so a bad input that reached the output's lock would
show here as a changed listing. The folder's own mtime is compared too: nothing was even
created and removed there (not the writability probe of the output checks).
"""

from __future__ import annotations

import json
import os
import socket
import subprocess
import sys
from pathlib import Path

import pytest
from conftest import assert_one_error_line

from tetherdyn.files import atomic as io
from tetherdyn.files import locks
from tetherdyn.maps.spatial import write_phi_map, write_spatial_map
from tetherdyn.maps.spatial_sweep import sweep

#: small valid grids: the bad input added to them is the only thing wrong
MAP3D = ["map", "--ratio", "10", "--c-points", "2", "--theta0-points", "3", "--quiet"]
PHIMAP = ["map", "--axes", "theta0,phi0", "--ratio", "10", "--phi0-points", "2",
          "--theta0-points", "3", "--quiet"]
SWEEP3D = ["sweep", "--ratio", "10", "--c-points", "2", "--theta0-points", "3", "--quiet"]


def leave_a_killed_run(out: Path) -> None:
    """What a run killed while writing ``out`` leaves: its lock (of a pid that is gone)
    and its temporary (a NetCDF file's, or a store's ``new`` folder, empty as a run killed
    before its first write leaves it)."""
    gone = subprocess.Popen([sys.executable, "-c", "pass"])
    gone.wait()
    locks.lock_path(out).write_text(json.dumps({"pid": gone.pid,
                                                "host": socket.gethostname()}))
    tmp = io.temp_sibling(out, "file" if out.suffix == ".nc" else "new")
    if out.suffix == ".nc":
        tmp.with_name(tmp.name + ".tmp").write_bytes(b"half a NetCDF file")
    else:
        tmp.mkdir()


def snapshot(folder: Path) -> tuple[int, list[tuple[str, bytes, int]]]:
    """The folder's mtime (ns) and every entry under it: (path, bytes, mtime ns)."""
    entries = []
    for q in sorted(folder.rglob("*")):
        st = q.lstat()
        entries.append((str(q.relative_to(folder)), q.read_bytes() if q.is_file() else b"",
                        st.st_mtime_ns))
    return folder.lstat().st_mtime_ns, entries


@pytest.fixture(params=["m.nc", "m.zarr"])
def out(request, tmp_path):
    """An output (each format) with a killed run's leftovers beside it."""
    p = tmp_path / "maps" / request.param
    p.parent.mkdir()
    leave_a_killed_run(p)
    return p


CLI_CASES = {
    "map3d-phi0-2rad": (MAP3D, ["--phi0", "2"], "phi0 must be in [-pi/2, pi/2]"),
    "map3d-negative-ratio": (MAP3D, ["--phi0", "1deg", "--ratio", "-10"], "must be > 0"),
    "map3d-bad-law": (MAP3D, ["--phi0", "1deg", "--law", "bogus"], "--law"),
    "map3d-hold": (MAP3D, ["--phi0", "1deg", "--hold", "-1"], "hold"),
    "phimap-phi0-2rad": (PHIMAP, ["--c", "0.3", "--phi0-range", "0", "2"],
                         "phi0 must be in [-pi/2, pi/2]"),
    "phimap-c-sign": (PHIMAP, ["--c", "-0.3"], "sign"),
    "phimap-omega0": (PHIMAP, ["--c", "0.3", "--omega0", "1000"], "omega0"),
    "sweep3d-phi0-2rad": (SWEEP3D, ["--phi0", "0,2"], "phi0 must be in [-pi/2, pi/2]"),
    "sweep3d-negative-ratio": (SWEEP3D, ["--phi0", "0.1", "--ratio", "-5"], "ratio"),
    "sweep3d-bad-law": (SWEEP3D, ["--phi0", "0.1", "--law", "bogus"], "--law"),
}


@pytest.mark.parametrize("case", list(CLI_CASES))
def test_bad_input_leaves_the_output_folder_as_it_was(out, run_cli, case):
    base, bad, needle = CLI_CASES[case]
    before = snapshot(out.parent)
    assert len(before[1]) >= 2  # the lock and the temporary are there
    r = run_cli(*base, *bad, "--out", out)
    assert_one_error_line(r, needle)
    assert snapshot(out.parent) == before


API_CASES = {
    "map3d-phi0-2rad": (write_spatial_map, ([0.2], [0.3], 10.0, 2.0), {},
                        "phi0 must be in"),
    "map3d-negative-ratio": (write_spatial_map, ([0.2], [0.3], -10.0, 0.1), {}, "ratio"),
    "map3d-theta0-7rad": (write_spatial_map, ([0.2, 7.0], [0.3], 10.0, 0.1), {},
                          "theta0 must be between"),
    "map3d-bad-law": (write_spatial_map, ([0.2], [0.3], 10.0, 0.1), {"law": "bogus"},
                      "law"),
    "map3d-c-zero": (write_spatial_map, ([0.2], [0.0, 0.3], 10.0, 0.1), {}, "nonzero"),
    "map3d-bad-method": (write_spatial_map, ([0.2], [0.3], 10.0, 0.1), {"method": "rk4"},
                         "method"),
    "phimap-phi0-2rad": (write_phi_map, ([0.2], [0.0, 2.0], 0.3, 10.0), {},
                         "phi0 must be in"),
    "phimap-bad-law": (write_phi_map, ([0.2], [0.0], 0.3, 10.0), {"law": "bogus"}, "law"),
    "phimap-stop-ramp": (write_phi_map, ([0.2], [0.1], 0.3, 10.0), {"stop_ramp": 1e6},
                         "stop"),
}


@pytest.mark.parametrize("case", list(API_CASES))
def test_bad_input_to_the_library_writers_touches_nothing(out, case):
    writer, args, kw, needle = API_CASES[case]
    before = snapshot(out.parent)
    with pytest.raises(ValueError, match=needle):
        writer(str(out), *args, **kw)
    assert snapshot(out.parent) == before


@pytest.mark.parametrize("kw, needle", [({"phi0": [0.0, 2.0]}, "phi0 must be in"),
                                        ({"phi0": 0.1, "law": "bogus"}, "law"),
                                        ({"phi0": [0.1, 0.1]}, "distinct")])
def test_bad_input_to_the_3d_sweep_touches_nothing(out, kw, needle):
    before = snapshot(out.parent)
    with pytest.raises(ValueError, match=needle):
        sweep([0.2, 1.2], [0.3], 10.0, out=out, **kw)
    assert snapshot(out.parent) == before


def test_resume_with_other_parameters_is_refused_before_the_lock(tmp_path):
    """A 3-D sweep store resumed with other options is refused as the planar store is: up
    front, before its lock is taken or a dead run's leftovers are cleaned."""
    p = tmp_path / "s.zarr"
    sweep([0.2, 1.2], [0.3], 10.0, phi0=[0.0, 0.1], out=p)
    leave_a_killed_run(p)
    before = snapshot(tmp_path)
    with pytest.raises(ValueError, match="made with different phi0"):
        sweep([0.2, 1.2], [0.3], 10.0, phi0=[0.0, 0.2], out=p, resume=True)
    # every entry as it was: the stale lock and temporary still there, the store unread
    # and unwritten (the folder's own mtime moves: the output check's writability probe)
    assert snapshot(tmp_path)[1] == before[1]


def test_a_valid_run_then_cleans_up(out, run_cli):
    """The leftovers are real ones: the next valid run takes over and removes them (so
    the tests above would see a bad input that got as far as the lock)."""
    r = run_cli(*MAP3D, "--phi0", "1deg", "--out", out)
    assert r.exit_code == 0, r.stderr
    assert "took over the stale lock" in r.stderr
    assert sorted(os.listdir(out.parent)) == [out.name]
