"""Strict inputs, size caps, bounded work and bounded Dask connects (issue 17, items 6-8,
11-13): every bad input is one ``error:`` line and exit 2, quickly; valid inputs near the
caps and the examples of the README and docs/guide/usage.md still run."""

import json
import math
import os
import re
import select
import signal
import socket
import subprocess
import sys
import threading
import time
from pathlib import Path

import numpy as np
import pytest
from click.testing import CliRunner

import tetherdyn as td
from tetherdyn.cli import cli
from tetherdyn.core import limits
from tetherdyn.mission import units
from tetherdyn.mission.config import merge_layers, mission_from

#: A refusal must come before any real work: well within this many seconds even on a
#: loaded two-core machine (the Dask "silent listener" case waits its 5 s timeout).
QUICK = 15.0

MISSION = ["--altitude", "300km", "--mass-a", "1e5kg", "--mass-b", "500kg",
           "--length-initial", "20km"]
DESIGN = [*MISSION, "--length-final", "2km", "--duration", "3h"]
VALIDATE = [*MISSION, "--ratio", "10", "--c", "0.2", "--theta0", "0.15"]
SMALL = ["--c-points", "4", "--theta0-points", "4"]


def invoke(args, tmp_path=None):
    """Run the CLI in-process; return (result, seconds)."""
    cwd = os.getcwd()
    if tmp_path is not None:
        os.chdir(tmp_path)
    try:
        t0 = time.perf_counter()
        result = CliRunner().invoke(cli, args)
        return result, time.perf_counter() - t0
    finally:
        os.chdir(cwd)


def assert_one_error(result, seconds, fragment):
    lines = result.stderr.strip().splitlines()
    assert result.exit_code == 2, (result.exit_code, result.stderr, result.exception)
    assert len(lines) == 1 and lines[0].startswith("error:"), result.stderr
    assert "Traceback" not in result.stderr + result.stdout
    assert fragment in lines[0], lines[0]
    assert seconds < QUICK, f"took {seconds:.1f} s"
    return lines[0]


BAD_CLI = [
    # item 8: the unit parser, from an option and every kind of text
    ([*MISSION, "--length-final", "1/0", "--duration", "3h"], "cannot read '1/0' as a length"),
    ([*MISSION, "--length-final", "2**1024", "--duration", "3h"], "like '20 km'"),
    ([*MISSION, "--length-final", "(1", "--duration", "3h"], "--length-final: cannot read"),
    ([*MISSION, "--length-final", "1e400 km", "--duration", "3h"], "not a finite length"),
    ([*MISSION, "--length-final", "2 kg", "--duration", "3h"], "not length"),
    ([*MISSION, "--length-final", "2km", "--duration", "m**9**9**9"], "--duration"),
    (["validate", *VALIDATE[:1], "1/0", *VALIDATE[2:]], "--altitude: cannot read"),
    # item 7: physically meaningful ranges, with the range in the message
    (["map", "--omega0", "1e308", "--out", "m.zarr", *SMALL], "between -100 and 100"),
    (["validate", *VALIDATE, "--elastic", "1e-300N"], "between 100 N and 1e+12 N"),
    (["validate", *VALIDATE, "--elastic", "1e7N", "--damping", "1e300"], "damping D"),
    (["validate", *VALIDATE, "--eccentricity", "0.99"], "[0, 0.9]"),
    (["validate", *VALIDATE, "--omega0", "1e6"], "between -100 and 100"),
    ([*DESIGN, "--altitude", "1e308"], "at most 380000 km"),
    ([*DESIGN, "--mass-b", "1e300kg"], "between 0.001 kg and 1e+09 kg"),
    ([*DESIGN, "--omega0", "1 rad/s"], "orbital rates"),
    # item 11: other inputs, guarded before allocating
    (["sweep", "--ratio", ",", "--out", "s.zarr", *SMALL], "has no values"),
    (["sweep", "--ratio", "2:5:99999999999", "--out", "s.zarr", *SMALL], "at most 10,000"),
    (["sweep", "--ratio", "2:5:9" + "9" * 40, "--out", "s.zarr", *SMALL], "an integer from 1"),
    (["sweep", "--omega0", ",".join(["0.1"] * 10_001), "--out", "s.zarr", *SMALL],
     "more than 10,000"),
    (["simulate", "--c", "0.3", "--ratio", "10", "--theta0", "0.1", "--omega0", "1e308"],
     "between -100 and 100"),
    (["simulate", "--c", "0.3", "--ratio", "10", "--theta0", "1e308"], "between -6.28319 rad"),
    (["map", "--c-range", "1e-300", "1e-299", "--out", "m.zarr", *SMALL], "tau_r"),
    (["map", "--c-points", "99999999999999999999999", "--out", "m.zarr"],
     "at most 1,000,000"),
    (["map", "--c-points", "100000", "--theta0-points", "100000", "--out", "m.zarr"],
     "use larger --chunks"),
    (["map", "--chunks", "100000", "100000", "--out", "m.zarr"], "computed in memory"),
    (["map", "--criterion", "sign-change", "--hold", "1e308", "--out", "m.zarr", *SMALL],
     "hold must be at most 1e+10"),
    (["sweep", "--workers", "100000", "--out", "s.zarr", *SMALL], "from 1 to 64"),
    (["sweep", "--threads", "100000", "--out", "s.zarr", *SMALL], "from 1 to 256"),
    (["sweep", "--scheduler", "inproc://", "--out", "s.zarr", *SMALL],
     "use tcp://HOST:PORT or tls://HOST:PORT"),
    (["sweep", "--scheduler", "tcp://127.0.0.1:99999", "--out", "s.zarr", *SMALL],
     "malformed scheduler address"),
    (["figures", "--grid", "100000", "--out", "figs"], "more than 1e+10"),
    # item 13: unbounded work, refused with the estimate and how to raise the cap
    (["simulate", "--c", "1e-9", "--ratio", "10", "--theta0", "0.1"],
     "needs about 2.3e+10 steps, more than the cap of 2e+05; raise it with --max-steps"),
    (["simulate", "--c", "0.3", "--ratio", "10", "--theta0", "0.1", "--hold", "1e12"],
     "hold (nondimensional duration) must be at most 1e+10"),
    (["simulate", "--c", "0.3", "--ratio", "10", "--theta0", "0.1", "--hold", "1e6"],
     "--max-steps"),
    (["simulate", "--c", "0.3", "--ratio", "10", "--theta0", "0.1", "--max-steps", "0"],
     "max_steps must be a number >= 1"),
    (["map", "--c-range", "1e-12", "2e-12", "--out", "m.zarr"], "more than 1e+10"),
    (["map", "--c-range", "1e-6", "2e-6", "--out", "m.zarr"],
     "fast-pass cell-steps, more than the cap of 2e+10"),
    (["figures", "--c", "1e-300", "--out", "figs"], "tau_r"),
    (["figures", "--c", "1e-6", "--out", "figs"], "fig5"),
    ([*MISSION, "--length-final", "2km", "--duration", "1000 years"],
     "design (t_r = 3.156e+10 s, 5.81e+06 orbits"),
    (["validate", *VALIDATE, "--eccentricity", "0.9"], "e = 0.9) needs about"),
    (["validate", *VALIDATE, "--elastic", "1e12N"], "--max-steps"),
]


@pytest.mark.parametrize(("args", "fragment"), BAD_CLI, ids=lambda a: " ".join(a)[:60]
                         if isinstance(a, list) else None)
def test_bad_cli_input_is_one_quick_error_line(args, fragment, tmp_path):
    if args[0].startswith("--"):
        args = ["design", *args]
    result, seconds = invoke(args, tmp_path)
    assert_one_error(result, seconds, fragment)
    assert list(tmp_path.iterdir()) == []  # nothing written


# --------------------------------------------------------------------------- Python API


@pytest.mark.parametrize(
    ("call", "error", "fragment"),
    [
        (lambda: td.simulate(0.3, 10.0, 1e308), ValueError, "theta0"),
        (lambda: td.simulate(0.3, 10.0, 0.1, omega0=1e308), ValueError, "omega0"),
        (lambda: td.simulate(1e-9, 10.0, 0.1), limits.WorkLimitError, "max_steps="),
        (lambda: td.simulate(0.3, 10.0, 0.1, max_steps=True), ValueError, "max_steps"),
        (lambda: td.simulate(0.3, 10.0, 0.1, hold=1e12), ValueError, "hold"),
        (lambda: td.retrieval_map([0.1], [1e-300], 10.0), ValueError, "tau_r"),
        (lambda: td.retrieval_map([0.1], [1e-6], 10.0, max_steps=1e6),
         limits.WorkLimitError, "cell-steps"),
        (lambda: td.retrieval_map(np.zeros(2_000_000), [0.3], 10.0), ValueError,
         "at most 1,000,000"),
        (lambda: td.retrieval_map([0.1], [0.3], 10.0, step=1e-300), ValueError, "step"),
        (lambda: td.sweep([0.1], [0.3], np.linspace(2, 20, 10_001)), ValueError, "10,000"),
        (lambda: units.parse([1, 2000], "length", "length_final"), TypeError, "array"),
        (lambda: units.parse(True, "length", "altitude"), TypeError, "boolean"),
        (lambda: units.parse("1/0", "length", "altitude"), ValueError, "cannot read"),
        (lambda: units.parse("2**1024", "length", "altitude"), ValueError, "cannot read"),
        (lambda: units.parse("1e999", "length", "altitude"), ValueError, "not a finite"),
    ],
)
def test_python_api_refuses(call, error, fragment):
    t0 = time.perf_counter()
    with pytest.raises(error, match=None) as info:
        call()
    assert fragment in str(info.value)
    assert time.perf_counter() - t0 < QUICK


def test_mission_and_manoeuvre_ranges():
    from tetherdyn.fidelity import Manoeuvre
    from tetherdyn.fidelity.elastic import simulate_elastic
    from tetherdyn.mission.design import design
    from tetherdyn.mission.spec import Mission

    base = dict(altitude=300e3, mass_a=1e5, mass_b=500.0, length_initial=20e3)
    with pytest.raises(ValueError, match="380000 km"):
        design(Mission(**{**base, "altitude": 1e308}, length_final=2e3, duration=1e4))
    with pytest.raises(ValueError, match=r"at least 0\.01 m"):
        design(Mission(**base, length_final=1e-300, duration=1e4))
    with pytest.raises(ValueError, match=r"\[0, 0\.9\]"):
        Manoeuvre(**base, ratio=10.0, c=0.2, theta0=0.15, eccentricity=0.99)
    m = Manoeuvre(**base, ratio=10.0, c=0.2, theta0=0.15)
    with pytest.raises(ValueError, match="EA"):
        simulate_elastic(m, 1e-300)


def test_work_cap_counts_a_trajectory_that_spins_up():
    # Starting at rest the estimate (tau_r = 23 -> ~230 steps) cannot foresee the spin-up
    # of R = 1000 (theta' grows ~R^2); the run-time count stops it at the cap instead.
    t0 = time.perf_counter()
    with pytest.raises(limits.WorkLimitError, match=r"stopped after 2,000 steps.*spins up"):
        td.simulate(0.3, 1000.0, 1.4, max_steps=2000)
    assert time.perf_counter() - t0 < QUICK


@pytest.mark.parametrize(("c", "ratio", "theta0", "omega0", "hold"), [
    (0.3, 10.0, 0.2, 0.0, 20.0),    # librates
    (0.3, 10.0, 0.2, 0.0, 200.0),   # librates, long hold
    (0.3, 3.0, 0.2, 5.0, 2.0),      # spins from the start
    (0.5, 5.0, -0.3, -20.0, 1.0),   # spins from the start, retrograde
])
def test_simulate_estimate_bounds_the_measured_steps(c, ratio, theta0, omega0, hold):
    # Independent measure: scipy's own count of right-hand-side evaluations (12 a step).
    # The estimate errs high, but not absurdly (within 10 x), for librating trajectories and
    # those that spin from the start.
    from tetherdyn.dynamics.segments import estimate_steps

    r = td.simulate(c, ratio, theta0, omega0, hold=hold, max_steps=None)
    steps = r.nfev / limits.EVALS_PER_STEP["DOP853"]
    est = estimate_steps(c, ratio, omega0, hold)
    assert steps <= est <= 10 * steps, (steps, est)
    # so a cap at the estimate does not stop it
    td.simulate(c, ratio, theta0, omega0, hold=hold, max_steps=est)


def test_map_work_estimate_and_cap_boundary():
    # work_steps against a direct sum over cells of ceil(tau_r / step) (+ hold / step).
    from tetherdyn.maps.inputs import make_sweep, work_steps

    th, c = np.linspace(-1.0, 1.0, 7), np.array([0.01, 0.1, 0.5])
    ratios = [2.0, 10.0]
    sw = make_sweep(th, c, ratios, criterion="sign-change", hold=3.0, max_steps=None)
    step = sw.base.step
    direct = sum(th.size * (math.ceil(abs(math.log(r) / cc) / step) + 3.0 / step)
                 for r in ratios for cc in c)
    est = work_steps(sw)
    assert direct <= est <= direct + len(ratios) * c.size * th.size  # ceil vs + 1
    make_sweep(th, c, ratios, criterion="sign-change", hold=3.0, max_steps=1.001 * est)
    with pytest.raises(limits.WorkLimitError,
                       match=re.escape(f"{est:.3g} fast-pass cell-steps")):
        make_sweep(th, c, ratios, criterion="sign-change", hold=3.0, max_steps=0.999 * est)


def test_valid_inputs_at_the_bounds_run():
    r = td.simulate(0.3, 1.01, limits.MAX_ANGLE, limits.MAX_OMEGA0)  # short reel-in
    assert r.status == 0 and r.state == "spinning"
    r = td.simulate(-0.3, 1 / 1.01, -limits.MAX_ANGLE, -limits.MAX_OMEGA0)
    assert r.status == 0
    ds = td.retrieval_map([-limits.MAX_ANGLE, limits.MAX_ANGLE], [0.3], 10.0,
                          omega0=limits.MAX_OMEGA0)
    assert (ds["state"].values == 1).all()  # prograde spin from theta' = +100
    assert units.parse("380000 km", "length") == limits.MAX_ALTITUDE


# --------------------------------------------------------------------------- results


def test_non_finite_results_are_errors_not_verdicts(monkeypatch):
    """What `validate --elastic 1e-300N` and `map --omega0 1e308` used to report (NaN) is now
    an error at the point where results are checked before they are reported."""
    from tetherdyn.fidelity import Manoeuvre
    from tetherdyn.fidelity import compare as compare_mod
    from tetherdyn.fidelity.compare import compare
    from tetherdyn.maps import block as maps  # the fast pass lives in block

    m = Manoeuvre(altitude=300e3, mass_a=1e5, mass_b=500.0, length_initial=20e3, ratio=10.0,
                  c=0.2, theta0=0.15)
    real = compare_mod.simulate_inertial

    def broken(*a, **k):
        traj = real(*a, **k)
        traj.omega_end = math.nan
        return traj

    monkeypatch.setattr(compare_mod, "simulate_inertial", broken)
    with pytest.raises(ValueError, match=r"non-finite result \(omega_end_inertial\)"):
        compare(m)

    real_fast = maps._fast

    def nan_fast(*a, **k):
        e, *rest = real_fast(*a, **k)
        return (np.full_like(e, np.nan), *rest)

    monkeypatch.setattr(maps, "_fast", nan_fast)
    with pytest.raises(ValueError, match="non-finite result"):
        td.retrieval_map([0.1, 0.2], [0.3], 10.0)


# --------------------------------------------------------------------------- TOML


def design_with(tmp_path, text, *extra):
    path = tmp_path / "mission.toml"
    path.write_text(text)
    return invoke(["design", "--config", str(path), *extra])


TOML_BAD = [
    ('length_final = [1, 2000]', "length_final must be a number (SI) or a string with a unit",
     "got array [1, 2000]"),
    ('altitude = [300, "km"]', "altitude must be a number", "got array"),
    ('altitude = 1979-05-27', "altitude must be a number", "got date"),
    ('altitude = 1979-05-27T07:32:00Z', "altitude", "got datetime"),
    ('altitude = true', "altitude", "got boolean"),
    ('altitude = {value = 300}', "altitude", "got table"),
    ('altitude = "1/0"', "altitude: cannot read '1/0' as a length", "like '20 km'"),
    ('altitude = "(1"', "altitude: cannot read", "a bare number is SI"),
    ('altitude = 1e400', "altitude", "not a finite"),
    ('name = 5', "name must be a string", "got int"),
]


@pytest.mark.parametrize(("line", "frag1", "frag2"), TOML_BAD)
def test_toml_wrong_types_name_the_key_and_type(line, frag1, frag2, tmp_path):
    result, seconds = design_with(tmp_path, line + "\n", *DESIGN[2:])  # no altitude flag
    message = assert_one_error(result, seconds, frag1)
    assert frag2 in message and "mission.toml" in message


def test_toml_nested_50000_deep_is_one_line(tmp_path):
    result, seconds = design_with(tmp_path, "a = " + "[" * 50_000 + "]" * 50_000 + "\n")
    assert_one_error(result, seconds, "nests arrays or tables too deeply")


def test_toml_unknown_keys_message_is_capped(tmp_path):
    n = 50_000  # 600 kB: within MAX_CONFIG_BYTES
    result, seconds = design_with(tmp_path, "".join(f"k{i:06d} = 1\n" for i in range(n)))
    line = assert_one_error(result, seconds, f"and {n - limits.MAX_LISTED_NAMES:,} more")
    assert len(line) < 400 and "k000000, k000001" in line


def test_toml_with_a_byte_order_mark_reads_as_without(tmp_path):
    """Issue 30: a file saved with a UTF-8 BOM was refused as "Invalid statement"."""
    text = 'name = "BOM"\naltitude = "300 km"\n'
    plain, _ = design_with(tmp_path, text, *DESIGN[2:], "--json")
    path = tmp_path / "bom.toml"
    path.write_bytes(b"\xef\xbb\xbf" + text.encode())
    bom, _ = invoke(["design", "--config", str(path), *DESIGN[2:], "--json"])
    assert plain.exit_code == bom.exit_code == 0, bom.stderr
    a, b = json.loads(plain.stdout), json.loads(bom.stdout)
    assert a["mission"] == b["mission"] and b["mission"]["name"] == "BOM"


@pytest.mark.parametrize(("content", "words"), [
    (b"# pad\n" * ((1 << 20) // 6 + 1), "is larger than 1,048,576 bytes (1 MiB)"),
    (b'name = "' + b"x" * 50_000 + b'"\n', "name is 50,000 characters long, more than the 256"),
    (b"altitude = '300 km" + b" " * 300 + b"'\n", "altitude is 306 characters long"),
])
def test_toml_file_size_and_text_length_are_capped(tmp_path, content, words):
    """Issue 30: a 50 MB name took 593 MB of memory and a 100 MB JSON echo; the file is
    read no further than its cap."""
    from tetherdyn.mission.config import MAX_CONFIG_BYTES

    path = tmp_path / "big.toml"
    path.write_bytes(content)
    assert len(content) > MAX_CONFIG_BYTES or b"name" in content or b"altitude" in content
    result, seconds = invoke(["design", "--config", str(path), *DESIGN[2:]])
    line = assert_one_error(result, seconds, words)
    assert "--config" in line and "big.toml" in line and len(line) < 300


@pytest.mark.parametrize(("kind", "words"), [
    ("fifo", "is not a regular file"), ("dev", "is not a regular file"),
    ("dir", "is a directory"),  # click's Path says it first
])
def test_toml_that_is_not_a_regular_file_is_one_line_without_a_wait(tmp_path, kind, words):
    from tetherdyn.mission.config import read_config

    path = {"fifo": tmp_path / "m.toml", "dir": tmp_path, "dev": "/dev/zero"}[kind]
    if kind == "fifo":
        os.mkfifo(path)  # nobody writes: an open that waited would hang here
    result, seconds = invoke(["design", "--config", str(path), *DESIGN[2:]])
    assert "--config" in assert_one_error(result, seconds, words)
    with pytest.raises(ValueError, match="is not a regular file"):  # the library, too
        read_config(str(path))


def test_toml_numbers_are_si_and_strings_take_units():
    layers = [("config m.toml", {"altitude": 300000, "mass_a": 1e5, "mass_b": "500 kg",
                                 "length_initial": "20 km", "length_final": 2000,
                                 "duration": "3 h", "name": "TOML"}),
              ("flags", {"length_final": "2.5km"})]
    m = mission_from(merge_layers(layers))
    assert (m.altitude, m.mass_a, m.mass_b, m.length_initial, m.length_final, m.duration,
            m.name) == (3e5, 1e5, 500.0, 2e4, 2500.0, 10800.0, "TOML")


# --------------------------------------------------------------------------- Dask (item 12)


class Listener:
    """A loopback TCP server in a thread that accepts connections and answers in one of
    three ways that are not Dask: like an HTTP server, as an echo, or never."""

    def __init__(self, kind):
        self.kind = kind
        self.sock = socket.socket()
        self.sock.bind(("127.0.0.1", 0))
        self.sock.listen(8)
        self.sock.settimeout(0.2)
        self.port = self.sock.getsockname()[1]
        self.stop = threading.Event()
        self.conns = []
        self.thread = threading.Thread(target=self.serve, daemon=True)
        self.thread.start()

    def serve(self):
        deadline = time.monotonic() + 60  # bounded even if a test forgets to stop it
        while not self.stop.is_set() and time.monotonic() < deadline:
            try:
                conn, _ = self.sock.accept()
            except OSError:
                continue
            self.conns.append(conn)
            threading.Thread(target=self.handle, args=(conn,), daemon=True).start()

    def handle(self, conn):
        conn.settimeout(0.2)
        deadline = time.monotonic() + 30
        while not self.stop.is_set() and time.monotonic() < deadline:
            try:
                data = conn.recv(65536)
            except TimeoutError:
                continue
            except OSError:
                return
            if not data:
                return
            if self.kind == "http":
                conn.sendall(b"HTTP/1.1 400 Bad Request\r\nContent-Length: 0\r\n\r\n")
            elif self.kind == "echo":
                conn.sendall(data)
            # "silent": read and never reply

    def close(self):
        self.stop.set()
        self.thread.join(2)
        for c in self.conns:
            c.close()
        self.sock.close()


@pytest.mark.parametrize(("kind", "fragment"), [
    ("http", "does not speak Dask's protocol"),
    ("echo", "not a Dask scheduler"),
    # waits out the command's whole 5 s timeout: slow; the fast check of the same verdict
    # at a 0.5 s timeout is test_integrity.py::test_silent_peer_is_no_answer_quickly
    pytest.param("silent", "no answer", marks=pytest.mark.slow),
])
def test_scheduler_that_is_not_dask_is_one_line(kind, fragment, tmp_path):
    srv = Listener(kind)
    try:
        result, seconds = invoke(["sweep", "--scheduler", f"tcp://127.0.0.1:{srv.port}",
                                  "--out", "s.zarr", *SMALL], tmp_path)
    finally:
        srv.close()
    line = assert_one_error(result, seconds, "cannot reach a Dask scheduler at tcp://")
    assert fragment in line and "within 5 s" in line
    assert list(tmp_path.iterdir()) == []


@pytest.mark.slow  # 5 s; fast at 0.5 s: test_integrity.py::test_refused_port_is_named_quickly
def test_scheduler_nothing_listening(tmp_path):
    s = socket.socket()
    s.bind(("127.0.0.1", 0))
    port = s.getsockname()[1]
    s.close()  # a free port: connection refused
    result, seconds = invoke(["sweep", "--scheduler", f"tcp://127.0.0.1:{port}",
                              "--out", "s.zarr", *SMALL], tmp_path)
    line = assert_one_error(result, seconds, "cannot reach a Dask scheduler")
    assert "nothing answers there" in line or "no answer" in line


# --------------------------------------------------------------------------- progress, Ctrl-C


def test_simulate_reports_progress():
    seen = []
    td.simulate(0.3, 10.0, 0.2, hold=400.0, progress=lambda d, n: seen.append((d, n)))
    assert seen and all(0 <= d <= n for d, n in seen)
    assert [d for d, _ in seen] == sorted(d for d, _ in seen) and seen[0][1] == 408


#: seconds the Ctrl-C test waits for its child's first progress report (~1 s; more when
#: the machine is loaded)
READY_TIMEOUT = 120.0


def test_ctrl_c_during_long_work_is_exit_130(tmp_path):
    # A real process and a real SIGINT (signals need one); the run would take minutes. The
    # child says 'ready' at the integration's first progress report, so the signal lands in
    # the long work itself (no fixed sleep: as sure on a loaded machine, and ~1 s shorter).
    code = ("from tetherdyn.cli import cli\n"
            "from tetherdyn.dynamics import trajectory\n"
            "run = trajectory.simulate\n"
            "def gated(*a, progress=None, **k):\n"
            "    said = []\n"
            "    def tell(done, total):\n"
            "        if not said:\n"
            "            said.append(print('ready', flush=True))\n"
            "        progress(done, total)\n"
            "    return run(*a, progress=tell, **k)\n"
            "trajectory.simulate = gated\n"
            "cli(['simulate', '--c', '0.3', '--ratio', '1000', '--theta0', '1.4', "
            "'--max-steps', '1e9'])\n")
    env = {**os.environ, "PYTHONPATH": str(Path(td.__file__).parents[1])}
    p = subprocess.Popen([sys.executable, "-c", code], stdout=subprocess.PIPE,
                         stderr=subprocess.PIPE, text=True, env=env, cwd=tmp_path)
    try:
        # (a run that never reports progress fails here, not after its minutes of work)
        assert select.select([p.stdout], [], [], READY_TIMEOUT)[0], "no progress reported"
        assert p.stdout.readline().strip() == "ready"
        p.send_signal(signal.SIGINT)
        _, err = p.communicate(timeout=30)
    finally:
        p.kill()
    assert p.returncode == 130 and err.strip().splitlines()[-1] == "error: interrupted"
    assert "Traceback" not in err


# --------------------------------------------------------------------------- README examples


def test_readme_examples_are_not_refused(tmp_path):
    runs = [
        ["simulate", "--c", "0.3", "--ratio", "10", "--theta0", "11.79deg", "--hold", "20"],
        ["simulate", "--c", "0.3", "--ratio", "10", "--theta0", "0.2", "--law", "uniform",
         "--out", "run.nc"],
        ["map", "--ratio", "10", "--c-points", "20", "--theta0-points", "20", "--out",
         "map.zarr", "--json", "--quiet"],
        # the README's options on a 4 x 4 grid (its size is not the claim: the cap below)
        ["sweep", "--ratio", "2,5,10,20", "--omega0", "-0.2:0.2:5", "--c-points", "4",
         "--theta0-points", "4", "--out", "sweep.zarr", "--quiet"],
        ["design", *DESIGN, "--amplitude-limit", "10deg", "--json"],
        ["validate", *VALIDATE, "--j2", "--json"],
        ["validate", *VALIDATE, "--eccentricity", "0.05", "--json"],
    ]
    for args in runs:
        result, _ = invoke(args, tmp_path)
        assert result.exit_code == 0, (args, result.stderr)
    # the README's default map size and a 1000 x 1000 map are far inside the work cap
    from tetherdyn.maps.inputs import make_sweep, work_steps

    c = np.linspace(0.75 / 1000, 0.75, 1000)
    est = work_steps(make_sweep(np.linspace(-1.5, 1.5, 1000), c, 10.0, max_steps=None))
    assert est < limits.MAP_MAX_STEPS / 100
