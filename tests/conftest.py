"""Shared fixtures: the command line in-process (click's CliRunner) and, for the few checks
that need a real process (entry point, signals, kill -9), as a subprocess; and the one table
of bad command-line inputs every command must reject with exit 2 and one ``error:`` line."""

from __future__ import annotations

import os
import signal
import subprocess
import sys
from pathlib import Path

import pytest
from click.testing import CliRunner

# numba's parallel kernels run on OpenMP (libgomp), whose idle threads spin after each
# parallel region by default. Two test workers, each with its threads and its real child
# processes, share the two cores: threads that sleep when idle leave the cores to the
# work. Measured on a fresh clone, warm, at load ~1 (2026-12-24): the default suite 88.8 s
# wall and 159 s of CPU spinning, 79.1 s and 144 s passive. Set before any kernel runs, so
# libgomp reads it when it loads; every child process inherits it.
os.environ.setdefault("OMP_WAIT_POLICY", "PASSIVE")

from tetherdyn.cli import cli

# A shell without job control starts background jobs with SIGINT ignored, and Python then
# keeps it ignored, as do the processes it starts (an ignored signal survives exec). The
# tests that press Ctrl-C on a real child need the default: catching SIGINT here makes every
# child start with it (a caught signal is reset to the default on exec).
if signal.getsignal(signal.SIGINT) is signal.SIG_IGN:
    signal.signal(signal.SIGINT, signal.default_int_handler)

#: A subprocess that has not finished by then is hung (the slowest real one takes ~10 s).
SUBPROCESS_TIMEOUT = 300

#: Seconds each of the longest test files takes from a cold compile cache (``pytest
#: --durations=0`` with an empty ``NUMBA_CACHE_DIR``, 2026-12-25, load ~1). Only the order in
#: which xdist hands work to the two workers depends on it: the longest first, so that
#: neither worker is left with a long file at the end while the other idles. A stale value
#: costs balance, never a result.
FILE_SECONDS = {
    "test_spatial_outputs_lock.py": 24.2, "test_explore.py": 19.7, "test_fidelity.py": 16.5,
    "test_dispersion.py": 15.2, "test_control.py": 14.4, "test_control_cli.py": 11.9,
    "test_dispersion_ramp.py": 11.6, "test_figures.py": 10.3, "test_beads.py": 9.7,
    "test_fastest.py": 9.2, "test_store_safety.py": 9.1, "test_spatial_sign_change.py": 7.7,
    "test_inputs.py": 7.0, "test_report.py": 6.8, "test_sweep.py": 6.0,
    "test_decision_fly.py": 5.4, "test_spatial_exact.py": 4.9, "test_output_policy.py": 4.9,
    "test_validate_slack.py": 4.6, "test_tension_min.py": 3.5, "test_sweep3d.py": 3.5,
    "test_control_map.py": 3.1, "test_control_fidelity.py": 2.9, "test_presentation.py": 2.7,
    "test_spatial_input_checks.py": 2.7, "test_cf.py": 2.5, "test_spatial.py": 2.5,
    "test_pdf.py": 2.4, "test_map3d_files.py": 2.4, "test_dispersion3d.py": 2.3,
    "test_law_registry.py": 2.3, "test_integrity.py": 2.0, "test_spatial_caps.py": 1.8,
    "test_control_design.py": 1.8,
}

#: Test files that need the same long compile (a cold numba compile of the kernel named)
#: run on one worker, one after another: on two workers at once each would compile it (the
#: cache is written only when a compile ends), ~12 s of CPU twice for the controllers'.
KERNEL_FAMILIES = {
    # control_rows (~12 s cold) and control_cell (~12 s; the inertial model's tension law)
    "controllers": ("test_control.py", "test_control_cli.py", "test_control_map.py",
                    "test_control_design.py", "test_fidelity.py"),
    # the planar dispersion's lock-step (~7 s) and the 3-D batch
    "dispersions": ("test_dispersion.py", "test_dispersion_ramp.py", "test_dispersion3d.py"),
}
_FAMILY_OF = {name: family for family, names in KERNEL_FAMILIES.items() for name in names}


def _scope_of(path: str) -> str:
    """The unit xdist hands to one worker: a kernel family, else the file."""
    return _FAMILY_OF.get(Path(path).name, path)


def _seconds_of(scope_name: str) -> float:
    if scope_name in KERNEL_FAMILIES:
        return sum(FILE_SECONDS.get(n, 0.0) for n in KERNEL_FAMILIES[scope_name])
    return FILE_SECONDS.get(Path(scope_name).name, 0.0)


def pytest_collection_modifyitems(config, items):
    """The longest units first (:data:`FILE_SECONDS`, a family's summed;
    ``--no-loadscope-reorder`` in addopts keeps xdist from reordering by test count);
    within a unit, the written order."""
    items.sort(key=lambda item: -_seconds_of(_scope_of(str(item.path))))


def pytest_xdist_make_scheduler(config, log):
    """``--dist loadfile`` with :data:`KERNEL_FAMILIES` as single units."""
    if config.getvalue("dist") != "loadfile":
        return None
    from xdist.scheduler import LoadFileScheduling

    class FamilyScheduling(LoadFileScheduling):
        def _split_scope(self, nodeid: str) -> str:
            return _scope_of(nodeid.split("::", 1)[0])

    return FamilyScheduling(config, log)


def invoke_cli(*args, check_rc: int | None = None):
    """Invoke ``tetherdyn ARGS...`` in-process; ``check_rc`` asserts the exit status.

    The result has ``exit_code``, ``stdout`` and ``stderr`` (click >= 8.2 keeps them apart)
    and ``exception``. The group's own error handling turns input errors into exit status 2
    and one ``error:`` line on stderr; CliRunner catches the SystemExit.
    """
    result = CliRunner().invoke(cli, [str(a) for a in args])
    if check_rc is not None:
        assert result.exit_code == check_rc, (result.stdout, result.stderr, result.exception)
    return result


@pytest.fixture
def run_cli():
    """:func:`invoke_cli`: the command line in-process."""
    return invoke_cli


@pytest.fixture
def run_subprocess():
    """Run ``python -m tetherdyn ARGS...`` as a real process (only where one is essential:
    the entry point's exit codes)."""

    def run(*args, check_rc: int | None = None):
        proc = subprocess.run([sys.executable, "-m", "tetherdyn", *map(str, args)],
                              capture_output=True, text=True, timeout=SUBPROCESS_TIMEOUT)
        if check_rc is not None:
            assert proc.returncode == check_rc, proc.stderr
        return proc

    return run


@pytest.fixture
def popen_cli():
    """Start ``python -m tetherdyn ARGS...`` in the background, to be signalled; killed at
    teardown if it is still running."""
    started: list[subprocess.Popen] = []

    def start(*args) -> subprocess.Popen:
        proc = subprocess.Popen([sys.executable, "-m", "tetherdyn", *map(str, args)],
                                stdout=subprocess.PIPE, stderr=subprocess.PIPE, text=True)
        started.append(proc)
        return proc

    yield start
    for proc in started:
        if proc.poll() is None:
            proc.kill()
            proc.communicate(timeout=60)


def assert_one_error_line(result, needle: str) -> None:
    """Exit status 2, exactly one line on stderr, beginning ``error:`` and naming
    ``needle``; no traceback, nothing on stdout."""
    assert result.exit_code == 2, (result.stdout, result.stderr, result.exception)
    lines = result.stderr.strip().splitlines()
    assert len(lines) == 1 and lines[0].startswith("error:"), result.stderr
    assert needle in lines[0], result.stderr
    assert "Traceback" not in result.stderr and result.stdout == ""


# --------------------------------------------------------------------------- bad input

DESIGN_FLAGS = ("--altitude", "300km", "--mass-a", "1e5kg", "--mass-b", "500kg",
                "--length-initial", "20km", "--length-final", "2km", "--duration", "3h")
VALIDATE_FLAGS = ("--altitude", "300km", "--mass-a", "1e5kg", "--mass-b", "500kg",
                  "--length-initial", "20km", "--ratio", "10", "--c", "0.2", "--theta0", "0.15")

#: The valid options a command's bad-input case is added to; ``{tmp}`` is a fresh folder
#: that must stay empty (nothing half-written).
BASE_ARGS: dict[str, tuple[str, ...]] = {
    "simulate": ("--out", "{tmp}/x.csv"),
    "equilibria": (),
    "frobnicate": (),
    "map": ("--quiet", "--out", "{tmp}/bad.nc"),
    "sweep": ("--c-points", "4", "--theta0-points", "4", "--out", "{tmp}/x.zarr", "--quiet"),
    "figures": ("--out", "{tmp}/f", "--quiet"),
    "design": DESIGN_FLAGS,
    "validate": VALIDATE_FLAGS,
}

SIM = ("--c", "0.2", "--ratio", "10", "--theta0", "0.1")

#: (command, its bad options, a word the one error line must contain)
BAD_INPUT: list[tuple[str, tuple[str, ...], str]] = [
    ("simulate", ("--c", "nan", "--ratio", "10", "--theta0", "0.1"), "finite"),
    ("simulate", ("--c", "0.2", "--ratio", "inf", "--theta0", "0.1"), "finite"),
    ("simulate", ("--c", "abc", "--ratio", "10", "--theta0", "0.1"), "not a number"),
    ("simulate", ("--c", "0.2", "--ratio", "10", "--theta0", "12grad"), "not an angle"),
    ("simulate", ("--c", "0.2", "--ratio", "0", "--theta0", "0.1"), "ratio"),
    ("simulate", ("--c", "0.2", "--ratio", "-2", "--theta0", "0.1"), "ratio"),
    ("simulate", ("--c", "0", "--ratio", "10", "--theta0", "0.1"), "c~ = 0"),
    ("simulate", ("--c", "-0.2", "--ratio", "10", "--theta0", "0.1"), "sign of c~"),
    ("simulate", (*SIM, "--hold", "-1"), "hold"),
    ("simulate", (*SIM, "--law", "cubic"), "law"),
    ("simulate", (*SIM, "--bogus"), "bogus"),
    ("simulate", ("--c", "0.2", "--ratio", "10"), "theta0"),
    ("simulate", ("--c", "1e308", "--ratio", "10", "--theta0", "0.1"), "|c~| must be"),
    ("simulate", ("--c", "0.2", "--ratio", "1e300", "--theta0", "0.1"), "between"),
    ("simulate", (*SIM[:-2], "--theta0", "0.1", "--out", "{tmp}/x.txt"), ".csv"),
    ("equilibria", ("--c", "nan"), "finite"),
    ("frobnicate", (), "frobnicate"),
    ("map", ("--c-range", "0.3", "0.1"), "reversed"),
    ("map", ("--c-range", "0.3", "0.3", "--c-points", "5"), "empty"),
    ("map", ("--c-points", "0"), "c points"),
    ("map", ("--theta0-points", "-3"), "theta0 points"),
    ("map", ("--c-range", "0", "0.5"), "c~ = 0"),
    ("map", ("--c-range", "nan", "0.5"), "finite"),
    ("map", ("--ratio", "0"), "ratio"),
    ("map", ("--criterion", "vibes"), "criterion"),
    ("map", ("--c-points", "200000", "--theta0-points", "200000"), "zarr"),
    ("sweep", ("--ratio", "1:2"), "A:B:N"),
    ("sweep", ("--ratio", "2,x"), "not a number"),
    ("sweep", ("--omega0", "0:1:0"), "N in"),
    ("sweep", ("--ratio", "2,2"), "distinct"),
    ("sweep", ("--workers", "2", "--scheduler", "tcp://127.0.0.1:1"), "not both"),
    ("sweep", ("--scheduler", "nonsense::"), "malformed"),
    ("sweep", ("--scheduler", "tcp://127.0.0.1:port"), "malformed"),
    ("figures", ("--ratio", "0"), "--ratio"),
    ("figures", ("--ratio", "0.5"), "--ratio"),
    ("figures", ("--c", "-0.2"), "--c"),
    ("figures", ("--format", "gif"), "--format"),
    ("figures", ("--dpi", "5"), "--dpi"),
    ("design", ("--altitude", "3 kg"), "--altitude"),
    ("design", ("--altitude", "50km"), "100 km"),
    ("design", ("--mass-b", "0kg"), "mass_b"),
    ("design", ("--length-final", "30km"), "shorter"),
    ("design", ("--rate", "1e-4 1/s"), "not both"),
    ("design", ("--theta0", "abc"), "--theta0"),
    ("design", ("--law", "cubic"), "law"),
    ("design", ("--preset", "apollo"), "unknown preset"),
    ("design", ("--bogus", "1"), "bogus"),
    ("validate", ("--elastic", "-1N"), "EA"),
    ("validate", ("--eccentricity", "1"), "eccentricity"),
    ("validate", ("--eccentricity", "-0.1"), "eccentricity"),
    ("validate", ("--ratio", "0.5"), "sign of c~"),
    ("validate", ("--damping", "-2"), "damping"),
    ("validate", ("--elastic", "3 kg"), "--elastic"),
    ("validate", ("--j2", "--elastic", "1e6N"), "cannot be combined"),
]


def bad_argv(command: str, args: tuple[str, ...], tmp: Path) -> list[str]:
    """The full argument list of a :data:`BAD_INPUT` case, outputs under ``tmp``."""
    argv = [command, *BASE_ARGS[command], *args]
    return [a.replace("{tmp}", str(tmp)) for a in argv]


@pytest.fixture(params=BAD_INPUT, ids=[f"{c}-{n}" for c, _, n in BAD_INPUT])
def bad_input(request):
    """One case of :data:`BAD_INPUT`: (command, bad options, expected word)."""
    return request.param


# --------------------------------------------------------------------------- Zarr progress


def chunks_done(path) -> int:
    """Chunks a map or sweep store records as done (0 while it cannot be read yet)."""
    import zarr

    try:
        return int(zarr.open_group(str(path), mode="r")["tetherdyn/chunk_stats"][..., 0].sum())
    except Exception:
        return 0


def records_written(path) -> int:
    """Chunks recorded so far, by counting the chunk_stats record files (one per finished
    chunk): ~1 ms, where reading the records through Zarr takes ~0.1 s a poll, long enough
    for a small map to finish between two polls."""
    records = os.path.join(path, "tetherdyn", "chunk_stats", "c")
    return sum(len(files) for _, _, files in os.walk(records))


# --------------------------------------------------------------------------- browser

#: Debian's Chromium (``.ci/run`` installs it with apt), driven by Playwright.
CHROMIUM = "/usr/bin/chromium"
#: Headless, and nothing that needs a GPU, a sandbox this machine lacks, or the network.
CHROMIUM_ARGS = ["--headless", "--no-sandbox", "--disable-gpu", "--disable-quic",
                 "--no-first-run", "--disable-background-networking",
                 "--disable-component-update", "--disable-sync"]
#: Milliseconds a local page may take to load or update on a loaded 2-core machine.
UI_TIMEOUT = 60_000
#: For a page step whose server compiles a kernel cold first (the explorer's suite servers
#: start with --no-warm-controllers): the controllers' ~25 s of compile, on a slow hour
#: of a shared 2-core host and beside a test computing its own reference, took over 60 s.
COMPILE_TIMEOUT = 240_000


def need_browser() -> None:
    """Playwright and Chromium, or else fail in CI (``CI`` set) and skip locally, saying why."""
    reason = None
    try:
        import playwright.sync_api  # noqa: F401
    except ImportError:
        reason = "the playwright package is not installed (pip install '.[test]')"
    if reason is None and not os.path.exists(CHROMIUM):
        reason = f"no Chromium at {CHROMIUM} (apt-get install chromium; .ci/run does)"
    if reason is not None:
        if os.environ.get("CI"):
            pytest.fail(f"browser tests need a browser in CI: {reason}")
        pytest.skip(reason)


@pytest.fixture(scope="module")
def browser(request, tmp_path_factory):
    """A headless Chromium (a persistent context with its own profile), one per test module;
    the module's ``BROWSER_OPTIONS`` (e.g. viewport, accept_downloads) are passed to
    Playwright's ``launch_persistent_context``."""
    need_browser()
    from playwright.sync_api import sync_playwright

    options = getattr(request.module, "BROWSER_OPTIONS", {})
    with sync_playwright() as p:
        ctx = p.chromium.launch_persistent_context(
            str(tmp_path_factory.mktemp("chromium-profile")), executable_path=CHROMIUM,
            args=CHROMIUM_ARGS, headless=True, **options)
        yield ctx
        ctx.close()


@pytest.fixture
def page(browser):
    """A new page of :func:`browser`; ``page.errors`` collects its console errors and
    uncaught exceptions."""
    page = browser.new_page()
    page.errors = []
    page.on("console", lambda m: page.errors.append(m.text) if m.type == "error" else None)
    page.on("pageerror", lambda e: page.errors.append(str(e)))
    yield page
    page.close()
