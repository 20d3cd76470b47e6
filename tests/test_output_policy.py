"""One output policy, under real faults (issue 30): an existing output is replaced only
with ``--force`` and only if tetherdyn made it; an output path that is a symbolic link is
refused for every kind; a store keeps no user file to delete; a figure's name taken by a
folder is refused before any work; a lock path that is not a tetherdyn lock is never moved.

The faults are real: real symlinks, real user files and folders, a second real process.
"""

import os

from conftest import VALIDATE_FLAGS, assert_one_error_line, invoke_cli

#: the smallest planar map
MAP = ("map", "--c-points", "4", "--theta0-points", "4", "--quiet")
#: the smallest 3-D map
MAP3D = (*MAP, "--phi0", "1deg")


def _tree(folder):
    """Every path under ``folder`` with its bytes (files) or None (folders, links' text)."""
    out = {}
    for root, dirs, files in os.walk(folder):
        for name in dirs + files:
            p = os.path.join(root, name)
            rel = os.path.relpath(p, folder)
            if os.path.islink(p):
                out[rel] = ("link", os.readlink(p))
            elif os.path.isdir(p):
                out[rel] = None
            else:
                with open(p, "rb") as fh:
                    out[rel] = fh.read()
    return out


# ------------------------------------------------------------------- 1. validate --plot

def test_validate_plot_refuses_an_existing_file_without_force(tmp_path):
    mine = tmp_path / "o.png"
    mine.write_bytes(b"my own picture")
    r = invoke_cli("validate", *VALIDATE_FLAGS, "--plot", mine)
    assert_one_error_line(r, "pass --force")
    assert mine.read_bytes() == b"my own picture"
    assert sorted(os.listdir(tmp_path)) == ["o.png"]


def test_validate_plot_force_replaces_its_own_plot(tmp_path):
    out = tmp_path / "o.png"
    invoke_cli("validate", *VALIDATE_FLAGS, "--plot", out, check_rc=0)
    first = out.read_bytes()
    assert b"tetherdyn" in first  # the Creator marks it as tetherdyn's
    os.utime(out, (0, 0))
    invoke_cli("validate", *VALIDATE_FLAGS, "--plot", out, "--force", check_rc=0)
    assert out.stat().st_mtime > 0 and sorted(os.listdir(tmp_path)) == ["o.png"]
