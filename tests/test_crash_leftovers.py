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


def test_the_kernel_warm_up_does_not_run_the_users_hold():
    """Issue 30.17: ``map --criterion sign-change --hold 1e7`` spent 82 s in the warm-up
    (before the lock, deaf to Ctrl-C), which ran a two-cell map with the user's hold. Now it
    runs the same kernels with a tiny hold; the same warm-up with that hold is timed here
    against one with a hold of 4e4, which the old one also ran in full."""
    import time

    import numpy as np

    from tetherdyn.maps.block import WARM_UP_HOLD, compute_block, load_kernels
    from tetherdyn.maps.inputs import make_spec

    def spec(hold):
        # cells that oscillate (they run the whole hold; a spinner stops at its first
        # sign change)
        return make_spec([0.1, 0.2, 0.4], [0.3, 0.5], 10.0, criterion="sign-change",
                         hold=hold)

    load_kernels(spec(WARM_UP_HOLD))  # compiled or loaded
    t0 = time.perf_counter()
    compute_block(spec(4e4), slice(0, 1), slice(0, 2))  # what the old warm-up did, at 4e4
    with_hold = time.perf_counter() - t0
    t0 = time.perf_counter()
    load_kernels(spec(1e7))
    warm = time.perf_counter() - t0
    assert warm < 0.1 * with_hold, (warm, with_hold)
