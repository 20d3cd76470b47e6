"""Issue 30's last crash-list cases and item 13's printing, each with a real fault: a
store whose metadata holds a forged line and terminal escapes, an external Dask scheduler
whose workers die, a full tmpfs under a 3-D sweep, ``--resume``'s ``seconds``, the planar
warm-up's hold."""

from __future__ import annotations

import json

from conftest import assert_one_error_line


def test_text_read_from_a_store_is_printed_as_one_line_without_escapes(run_cli, tmp_path):
    """A store's layout attribute holding a newline and ANSI escapes: ``--resume`` names
    it in one ``error:`` line, the control characters written as escapes."""
    store = tmp_path / "m.zarr"
    args = ("map", "--c-points", "6", "--theta0-points", "5", "--quiet", "--out", store)
    run_cli(*args, check_rc=0)
    meta = json.loads((store / "zarr.json").read_text())
    meta["attributes"]["tetherdyn_store"] = "7\nerror: forged\x1b[2J\x1b[31m"
    (store / "zarr.json").write_text(json.dumps(meta))
    r = run_cli(*args, "--resume")
    assert_one_error_line(r, "store layout 7\\nerror: forged\\x1b[2J\\x1b[31m")
    assert "\x1b" not in r.stderr
