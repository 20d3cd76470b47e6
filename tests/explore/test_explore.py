"""``tetherdyn explore``: the CLI command, input validation, and the app in a real browser.

The browser tests drive Debian's Chromium (``/usr/bin/chromium``, installed by ``.ci/run``)
with Playwright against a real ``tetherdyn explore --no-browser`` process on a free loopback
port: a real process because the last test stops it with SIGINT (Ctrl-C). Without Chromium
they fail in CI (CI=true) and skip locally, with the reason.

What the page shows is checked against the library called independently in the test:
the oscillating fraction against :func:`tetherdyn.retrieval_map` on the same grid (exact
counts: the same deterministic computation), a clicked cell's verdict and energy against
:func:`tetherdyn.simulate` (the page prints E with 10 significant digits, so they agree to
a relative 1e-9).
"""

from __future__ import annotations

import contextlib
import math
import os
import signal
import socket
import subprocess
import sys
import time
from pathlib import Path

import numpy as np
import pytest
from click.testing import CliRunner
from conftest import COMPILE_TIMEOUT, UI_TIMEOUT, need_browser

import tetherdyn
from tetherdyn.cli import cli

#: The explorer's browser (:func:`conftest.browser`): a wide window, downloads kept.
BROWSER_OPTIONS = {"accept_downloads": True, "viewport": {"width": 1500, "height": 1150}}
#: Seconds the server may take to start (imports, kernel cache load, first session).
START_TIMEOUT = 180.0
#: Seconds Ctrl-C may take to end the process ("within a few seconds"): the server itself
#: stops at once; interpreter shutdown took up to 4.5 s at load average 14 on two cores.
STOP_TIMEOUT = 10.0
#: Relative agreement of a number printed with 10 significant digits.
PRINTED_RTOL = 1e-9
#: The folder of the tetherdyn under test (site-packages after the README's install): the
#: server runs that copy and shares its numba cache, where the checkout's src/ would
#: compile every kernel the server needs into a second cache of its own.
SRC = Path(tetherdyn.__file__).resolve().parents[1]
#: The checkout, where the server runs.
ROOT = Path(__file__).resolve().parents[2]


# --------------------------------------------------------------------------- no browser


def test_live_params_validate_like_the_cli():
    from tetherdyn.explore.inputs import MAX_LIVE_POINTS, live_params

    good = {"ratio": "10", "omega0": "0", "law": "exponential", "criterion": "energy",
            "hold": "40", "stop_ramp": "0", "c_points": "20", "theta0_points": "30",
            "c_lo": "", "c_hi": "", "theta0_lo": "-90deg", "theta0_hi": "90deg"}
    p = live_params(good)
    assert p.c.size == 20 and p.theta0.size == 30
    assert p.theta0[0] == pytest.approx(-math.pi / 2, abs=1e-15)
    assert 0.0 < p.c[0] and p.c[-1] == pytest.approx(0.75)
    bad = {"ratio": ("abc", "not a number"), "law": ("linear", "law must be one of"),
           "c_points": (str(MAX_LIVE_POINTS + 1), "live grid cap"),
           "theta0_points": ("2.5", "not a whole number"),
           "theta0_lo": ("12 kg", "theta0 from"), "stop_ramp": ("-1", ">= 0"),
           "omega0": ("nan", "finite")}
    for key, (value, message) in bad.items():
        with pytest.raises((ValueError, TypeError), match=message):
            live_params({**good, key: value})
    with pytest.raises(ValueError, match="sign of c~"):  # c~ > 0 with R < 1
        live_params({**good, "ratio": "0.5", "c_lo": "0.1", "c_hi": "0.5"})
    # the rate law flies the exponential law only: refused before the map is queued
    rate = {**good, "control": "rate-damping", "gain_k": "0.6"}
    assert live_params(rate).control == "rate-damping"
    with pytest.raises(ValueError, match="law must be 'exponential', got 'uniform'"):
        live_params({**rate, "law": "uniform"})
    assert live_params({**rate, "control": "rupp", "law": "uniform"}).law == "uniform"


def test_a_cells_verdict_is_its_reel_ins_end_whatever_the_hold():
    """The explorer shows a clicked cell's verdict with its reel-in before the hold is flown
    (the energy verdict is E at the reel-in's end): the run without the hold must give the
    whole run's verdict, to the bit, for both laws, with and without a stop ramp, at rest
    and moving, oscillating and spinning."""
    from tetherdyn import simulate

    for law in ("exponential", "uniform"):
        for ramp in (0.0, 0.5):
            for c, th, om in [(0.3, 0.5, 0.0), (0.2, 0.1, -0.05)]:  # a spin, a libration
                reel = simulate(c, 10.0, th, om, hold=0.0, law=law, stop_ramp=ramp)
                whole = simulate(c, 10.0, th, om, hold=4 * math.pi, law=law, stop_ramp=ramp)
                for key in ("state", "energy", "amplitude", "tau_reel", "theta_end"):
                    assert getattr(reel, key) == getattr(whole, key), (law, ramp, c, key)


def test_cli_explore_rejects_bad_options_with_one_error_line(tmp_path):
    runner = CliRunner()
    r = runner.invoke(cli, ["explore", "--no-browser", "--port", "70000"])
    assert r.exit_code == 2 and "error: --port must be an integer from 0 to 65535" in r.output
    r = runner.invoke(cli, ["explore", "--no-browser", "--map", str(tmp_path / "x.zarr")])
    assert r.exit_code == 2 and "error: no map at" in r.output


def test_cli_explore_warns_on_a_public_host_and_stops_on_ctrl_c(monkeypatch):
    import tetherdyn.explore as ex

    class FakeLoop:
        def start(self):
            raise KeyboardInterrupt

    class FakeServer:
        port, io_loop, stopped = 8123, FakeLoop(), False

        def start(self):
            pass

        def stop(self, wait=True):
            FakeServer.stopped = True

    seen = {}

    def fake_make_server(map_path, **kw):
        seen.update(kw)
        return FakeServer()

    monkeypatch.setattr(ex, "make_server", fake_make_server)
    r = CliRunner().invoke(cli, ["explore", "--no-browser", "--host", "0.0.0.0",
                                 "--port", "8123"])
    assert r.exit_code == 0, r.output
    assert "warning: --host 0.0.0.0 serves the explorer to anyone" in r.output
    # the address printed is one the server answers to (Host 0.0.0.0 is not: policy)
    assert "serving http://127.0.0.1:8123/explore" in r.output
    assert seen == {"port": 8123, "host": "0.0.0.0", "open_browser": False,
                    "warm_controllers": True}
    assert FakeServer.stopped and "stopped" in r.output
    r = CliRunner().invoke(cli, ["explore", "--no-browser", "--port", "8123",
                                 "--no-warm-controllers"])
    assert "warning" not in r.output and seen["host"] == "127.0.0.1"
    assert seen["warm_controllers"] is False


# --------------------------------------------------------------------------- browser


def _free_port() -> int:
    with socket.socket() as s:
        s.bind(("127.0.0.1", 0))
        return int(s.getsockname()[1])


def _drain(proc) -> list[str]:
    """Read the server's stderr on a thread (a full pipe would block the server)."""
    import threading

    lines: list[str] = []
    threading.Thread(target=lambda: lines.extend(iter(proc.stderr.readline, "")),
                     daemon=True).start()
    return lines


@contextlib.contextmanager
def _explore_server(*extra: str):
    """A ``tetherdyn explore`` server of its own, with options ``extra`` (e.g. ``--map``):
    (process, page URL)."""
    need_browser()
    port = _free_port()
    env = {**os.environ, "PYTHONPATH": str(SRC) + os.pathsep + os.environ.get("PYTHONPATH", "")}
    # The controllers compile at their first controlled map, not in the background: a cold
    # compile (~25 s of a core) in every server would slow the rest of the suite.
    proc = subprocess.Popen([sys.executable, "-m", "tetherdyn", "explore", "--no-browser",
                             "--no-warm-controllers", "--port", str(port), *extra], env=env,
                            stderr=subprocess.PIPE,
                            stdout=subprocess.DEVNULL, text=True, cwd=ROOT)
    lines = _drain(proc)
    deadline = time.monotonic() + START_TIMEOUT
    while time.monotonic() < deadline:
        if any("serving http://127.0.0.1" in line for line in lines) or proc.poll() is not None:
            break
        time.sleep(0.1)
    if proc.poll() is not None or not any("serving" in line for line in lines):
        proc.kill()
        pytest.fail("explore server did not start:\n" + "".join(lines))
    proc.lines = lines
    try:
        yield proc, f"http://127.0.0.1:{port}/explore"
    finally:
        if proc.poll() is None:
            proc.kill()
            proc.wait(10)


@pytest.fixture(scope="module")
def server():
    with _explore_server() as s:
        yield s


@pytest.fixture
def own_server():
    """A server for one test: no earlier session's work shares its two cores."""
    with _explore_server() as s:
        yield s


@pytest.fixture
def page(page, server):
    """The shared page (:func:`conftest.page`), once the server is up."""
    return page


def _open(page, url: str, query: str = "", timeout: float = UI_TIMEOUT) -> None:
    from playwright.sync_api import expect

    page.goto(url + query)
    expect(page.locator(".td-osc-frac")).to_be_visible(timeout=timeout)


def _counts(page) -> tuple[int, int]:
    return (int(page.locator(".td-osc-count").inner_text()),
            int(page.locator(".td-cells").inner_text()))


def _enter(page, css: str, text: str) -> None:
    box = page.locator(f"{css} input")
    box.fill(text)
    box.press("Enter")


def _raw_get(port: int, path: str, headers: dict[str, str]) -> tuple[int, dict, bytes]:
    """One GET with exactly ``headers`` (Host included): status, headers, body start."""
    import http.client

    conn = http.client.HTTPConnection("127.0.0.1", port, timeout=60)
    try:
        conn.putrequest("GET", path, skip_host=True, skip_accept_encoding=True)
        for key, value in headers.items():
            conn.putheader(key, value)
        conn.endheaders()
        r = conn.getresponse()
        return r.status, dict(r.getheaders()), (b"" if r.status == 101 else r.read(300))
    finally:
        conn.close()


def test_the_server_answers_only_its_own_names_and_origins(server):
    """Issue 30, items 10 and 11, at the HTTP level (the browser's view: test_explore_security):
    a rebinding Host, a foreign websocket Origin and another site's image request are
    refused with 403; the same requests by the bound address are served (200, 101)."""
    import base64

    port = int(server[1].rsplit(":", 1)[1].split("/")[0])
    own = f"127.0.0.1:{port}"
    ws = {"Upgrade": "websocket", "Connection": "Upgrade", "Sec-WebSocket-Version": "13",
          "Sec-WebSocket-Key": base64.b64encode(os.urandom(16)).decode()}
    image = {"Sec-Fetch-Site": "cross-site", "Sec-Fetch-Mode": "no-cors",
             "Sec-Fetch-Dest": "image"}
    cases = [("/explore", {"Host": own}, 200),
             ("/explore", {"Host": f"localhost:{port}"}, 200),
             ("/explore", {"Host": f"evil.example:{port}"}, 403),
             ("/explore", {"Host": f"127.0.0.1.evil.example:{port}"}, 403),
             ("/explore?c_points=1000", {"Host": own, **image}, 403),
             ("/explore/ws", {"Host": own, **ws, "Origin": f"http://{own}"}, 101),
             ("/explore/ws", {"Host": own, **ws, "Origin": f"http://evil.example:{port}"}, 403),
             ("/explore/ws", {"Host": f"evil.example:{port}", **ws,
                              "Origin": f"http://evil.example:{port}"}, 403)]
    for path, headers, status in cases:
        got, head, body = _raw_get(port, path, headers)
        assert got == status, (path, headers, got, body)
        assert (got == 403) == body.startswith(b"refused: "), body
        assert head.get("X-Frame-Options") == "DENY"  # no page of another site frames it
        assert "frame-ancestors 'none'" in head.get("Content-Security-Policy", "")
    assert server[0].poll() is None


def test_page_loads_and_the_map_renders(page, server, tmp_path):
    from PIL import Image

    from tetherdyn.explore.map_panel import STATE_COLOURS

    _open(page, server[1])
    page.wait_for_timeout(300)
    shot = tmp_path / "explore_map.png"
    page.locator(".td-map-figure").screenshot(path=str(shot))
    page.screenshot(path=str(tmp_path / "explore_page.png"))
    pixels = np.asarray(Image.open(shot).convert("RGB")).reshape(-1, 3)
    for colour in STATE_COLOURS[:2]:  # oscillating and prograde cells are drawn
        rgb = np.array([int(colour[k:k + 2], 16) for k in (1, 3, 5)])
        assert np.sum(np.all(np.abs(pixels - rgb) <= 2, axis=1)) > 500, colour
    assert page.errors == []


@pytest.mark.slow  # ~4.5 s: a live recompute and a controlled map in the page; fast:
# test_page_loads_and_the_map_renders (the map drawn) and test_hover_and_tap_... (a cell)
def test_changing_r_recomputes_and_the_fraction_matches_retrieval_map(page, server):
    from playwright.sync_api import expect

    from tetherdyn import retrieval_map
    from tetherdyn.maps.inputs import build_grid

    # A permalink sets a small grid; then R changes in the page.
    _open(page, server[1], "?c_points=40&theta0_points=60")
    _enter(page, ".td-ratio", "4")
    expect(page.locator(".td-status")).to_contain_text("R = 4,", timeout=UI_TIMEOUT)
    osc, cells = _counts(page)
    th, c = build_grid(4.0, None, 40, (-math.pi / 2, math.pi / 2), 60)
    ds = retrieval_map(th, c, 4.0)
    assert cells == 40 * 60
    assert osc == int(np.sum(ds["state"].values == 0))
    frac = float(page.locator(".td-osc-frac").inner_text())
    assert frac == pytest.approx(osc / cells, abs=5e-7)
    assert "ratio=4" in page.url  # the permalink follows the view
    # Issue 25: a controller in the page; the map shows its verdicts (control_map here),
    # and rate damping (k = 0.6 > every c~ here but the fastest) librates far more often.
    from tetherdyn.maps.control import control_map

    page.locator(".td-control select").select_option("rate-damping")
    expect(page.locator(".td-status")).to_contain_text("rate-damping control (k = 0.6)",
                                                       timeout=COMPILE_TIMEOUT)
    controlled = control_map(th, c, 4.0, "rate-damping", {"k": 0.6})
    assert _counts(page) == (int(np.sum(controlled["state"].values == 0)), cells)
    assert _counts(page)[0] > 2 * osc
    assert "control=rate-damping" in page.url and "gain_k=0.6" in page.url
    assert page.errors == []


def _shows_the_simulation_of(page, c: float, th: float) -> None:
    """The cell's panel (verdict, E, amplitude) against :func:`tetherdyn.simulate`."""
    from playwright.sync_api import expect

    from tetherdyn import simulate
    from tetherdyn.explore.inputs import DEFAULT_TRAJECTORY_HOLD

    # the panel's command line names the cell: the panel is this cell's
    expect(page.locator("code", has_text=f"--theta0 {th!r} ")).to_be_visible(
        timeout=UI_TIMEOUT)
    r = simulate(c, 10.0, th, 0.0, hold=float(f"{DEFAULT_TRAJECTORY_HOLD:.6g}"))
    assert page.locator(".td-state").inner_text() == r.state  # shown before the hold is
    expect(page.locator(".td-pending")).to_have_count(0, timeout=UI_TIMEOUT)  # then the hold
    expect(page.locator(".td-verdict")).to_contain_text(
        f"slack: {'yes' if r.slack else 'no'}, tumbled: {'yes' if r.tumbled else 'no'}")
    assert float(page.locator(".td-energy").inner_text()) == pytest.approx(
        r.energy, rel=PRINTED_RTOL)
    if r.amplitude is not None:
        shown = float(page.locator(".td-amplitude").inner_text().split()[0])
        assert shown == pytest.approx(math.degrees(r.amplitude), rel=1e-5)


@pytest.mark.slow  # ~2.5 s; fast: test_hover_and_tap_read_the_cell_under_the_mouse clicks
# cells of a map and checks the simulation shown the same way (_shows_the_simulation_of)
def test_clicking_a_cell_shows_its_simulation(page, server):
    from playwright.sync_api import expect

    from tetherdyn.explore.inputs import DEFAULT_POINTS
    from tetherdyn.maps.inputs import build_grid

    _open(page, server[1])
    box = page.locator(".td-map-figure").bounding_box()
    page.mouse.click(box["x"] + 0.45 * box["width"], box["y"] + 0.5 * box["height"])
    expect(page.locator(".td-energy")).to_be_visible(timeout=UI_TIMEOUT)
    c = float(page.locator(".td-cell-c input").input_value())
    th = float(page.locator(".td-cell-th input").input_value())
    grid_th, grid_c = build_grid(10.0, None, DEFAULT_POINTS, (-math.pi / 2, math.pi / 2),
                                 DEFAULT_POINTS)
    # snapped to a cell of the map (its centre, to a millionth of a cell)
    assert np.min(np.abs(grid_c - c)) <= 1e-6 * (grid_c[1] - grid_c[0])
    assert np.min(np.abs(grid_th - th)) <= 1e-6 * (grid_th[1] - grid_th[0])
    _shows_the_simulation_of(page, c, th)
    assert page.errors == []


@pytest.mark.slow  # a cell whose hold hits the explorer's step cap (a few seconds)
def test_a_failed_hold_keeps_the_verdict_and_the_permalink_its_hold(page, server):
    """The verdict and the reel-in come first; when the hold's run fails (here the step cap
    of a spinning cell held 4000 tau) the error shows, the pending note goes (nothing
    waits on it for ever), the downloads stay off, and the permalink's hold shown is
    the one the command line carries."""
    from playwright.sync_api import expect

    _open(page, server[1], "?cell_c=0.5325&cell_theta0=1.5707&hold_shown=4000")
    expect(page.locator(".td-hold-failed")).to_be_visible(timeout=UI_TIMEOUT)
    assert page.locator(".td-pending").count() == 0
    assert page.locator(".td-state").inner_text() == "spinning"
    expect(page.locator(".td-verdict code")).to_contain_text("--hold 4000.0 ")
    assert "hold_shown=4000" in page.url
    assert page.errors == []


@pytest.mark.slow  # ~10 s: three controlled maps and a controlled cell in the page
def test_a_controlled_map_and_cell(page, server):
    """Issue 25 in the explorer: at R = 10 and c~ = 0.3, rate damping with k = 0.6 ends
    mostly librating where the open-loop retrieval rarely does (5 % of the starts), the
    map's verdicts are :func:`tetherdyn.maps.control.control_map`'s and a clicked cell flies
    the controlled law (:func:`tetherdyn.maps.control.fly_controlled`, computed here);
    Rupp's tension law with its gains, typed in the page, likewise."""
    from playwright.sync_api import expect

    from tetherdyn import retrieval_map
    from tetherdyn.explore.inputs import DEFAULT_TRAJECTORY_HOLD
    from tetherdyn.maps.control import control_map, fly_controlled
    from tetherdyn.maps.inputs import build_grid

    nth = 60
    th, c = build_grid(10.0, (0.3, 0.3), 1, (-math.pi / 2, math.pi / 2), nth)
    _open(page, server[1], f"?c_points=1&c_lo=0.3&c_hi=0.3&theta0_points={nth}"
                           "&control=rate-damping&gain_k=0.6", timeout=COMPILE_TIMEOUT)
    damped = control_map(th, c, 10.0, "rate-damping", {"k": 0.6})
    osc = int(np.sum(damped["state"].values == 0))
    assert _counts(page) == (osc, nth)
    open_loop = float(np.mean(retrieval_map(th, c, 10.0)["state"].values == 0))
    assert osc / nth > 0.5 > 0.1 > open_loop
    _enter(page, ".td-cell-c", "0.3")
    _enter(page, ".td-cell-th", "0.4")
    expect(page.locator(".td-verdict code")).to_contain_text(  # the controlled cell's kernel
        "--control rate-damping --gain k=0.6", timeout=COMPILE_TIMEOUT)
    s, _ = fly_controlled(0.3, 10.0, 0.4, "rate-damping", {"k": 0.6},
                          hold=float(f"{DEFAULT_TRAJECTORY_HOLD:.6g}"))
    assert page.locator(".td-state").inner_text() == s["state"].replace("_", " ")
    assert float(page.locator(".td-energy").inner_text()) == pytest.approx(
        s["energy"], rel=PRINTED_RTOL)
    # Rupp's law, then its gain a typed: the map is control_map's each time
    page.locator(".td-control select").select_option("rupp")
    expect(page.locator(".td-status")).to_contain_text("rupp control (a = 4, b = 1",
                                                       timeout=UI_TIMEOUT)
    ref = control_map(th, c, 10.0, "rupp")
    assert _counts(page) == (int(np.sum(ref["state"].values == 0)), nth)
    _enter(page, ".td-gain-a", "2")
    expect(page.locator(".td-status")).to_contain_text("rupp control (a = 2, b = 1",
                                                       timeout=UI_TIMEOUT)
    ref = control_map(th, c, 10.0, "rupp", {"a": 2.0})
    assert _counts(page) == (int(np.sum(ref["state"].values == 0)), nth)
    assert "gain_a=2" in page.url
    assert page.errors == []


@pytest.mark.slow  # ~5 s; the same validation, fast: test_live_params_validate_like_the_cli
def test_bad_input_shows_an_error_and_the_server_keeps_serving(page, server):
    from playwright.sync_api import expect

    _open(page, server[1], "?c_points=30&theta0_points=30")
    _enter(page, ".td-ratio", "abc")
    expect(page.locator(".td-error")).to_contain_text("R: 'abc' is not a number",
                                                      timeout=UI_TIMEOUT)
    _enter(page, ".td-ratio", "3")
    expect(page.locator(".td-status")).to_contain_text("R = 3,", timeout=UI_TIMEOUT)
    expect(page.locator(".td-error")).to_be_hidden()
    _enter(page, ".td-cpts", "100000")
    expect(page.locator(".td-error")).to_contain_text("live grid cap", timeout=UI_TIMEOUT)
    _enter(page, ".td-cpts", "20")
    expect(page.locator(".td-status")).to_contain_text("20 c~ x 30 theta0",
                                                       timeout=UI_TIMEOUT)
    expect(page.locator(".td-error")).to_be_hidden()
    _open(page, server[1])  # a new session is served too
    assert server[0].poll() is None


@pytest.mark.slow  # ~4 s of downloads; the page itself is checked fast by the tests above
def test_exports_download_png_and_map(page, server, tmp_path):
    import xarray as xr

    _open(page, server[1], "?c_points=30&theta0_points=40")
    with page.expect_download(timeout=UI_TIMEOUT) as dl:
        page.locator(".td-dl-png button").click()
    png = tmp_path / "map.png"
    dl.value.save_as(png)
    assert dl.value.suggested_filename == "tetherdyn_map.png"
    assert png.read_bytes()[:8] == b"\x89PNG\r\n\x1a\n" and png.stat().st_size > 5000
    from PIL import Image

    from tetherdyn.explore.exports import PNG_SCALE
    from tetherdyn.explore.map_panel import MAP_HEIGHT, MAP_WIDTH

    rgba = Image.open(png).convert("RGBA")
    white = Image.new("RGBA", rgba.size, "white")  # what shows through a transparent pixel
    img = np.asarray(Image.alpha_composite(white, rgba).convert("RGB")).astype(int)
    # a useful size: the figure at PNG_SCALE pixels per CSS pixel (not 540 x 480)
    assert img.shape[:2] == (MAP_HEIGHT * PNG_SCALE, MAP_WIDTH * PNG_SCALE)
    assert img.shape[1] >= 2000
    # the legend whole: its box (#eeeeee) is drawn, and nothing touches the picture's edges
    box = np.argwhere(np.all(img == 0xEE, axis=2))
    assert box.size and box[:, 1].min() > 5 and box[:, 1].max() < img.shape[1] - 5
    for edge in (img[:, :3], img[:, -3:], img[-3:, :]):
        assert np.all(edge >= 250), "the PNG is cropped at an edge"
    osc, cells = _counts(page)
    with page.expect_download(timeout=UI_TIMEOUT) as dl:
        page.locator(".td-dl-nc button").click()
    nc = tmp_path / "map.nc"
    dl.value.save_as(nc)
    with xr.open_dataset(nc, engine="h5netcdf") as ds:
        assert ds["state"].shape == (30, 40) and cells == 1200
        assert int((ds["state"] == 0).sum()) == osc
    assert page.errors == []


@pytest.mark.slow  # ~6 s: a full design in the page; CI runs it with the slow checks
def test_designer_puts_the_mission_on_the_map(page, own_server):
    from playwright.sync_api import expect

    from tetherdyn.mission.decision import decide
    from tetherdyn.mission.design import design
    from tetherdyn.mission.spec import Mission
    from tetherdyn.reports.design_text import CHECK_NAMES, q

    _open(page, own_server[1], "?c_points=20&theta0_points=20")
    # The defaults are TSS-1R's orbit and masses, R = 10 in 3 h, a 10 deg limit; the
    # tension limit and hold typed here.
    _enter(page, ".td-d-tension_limit", "1 N")
    _enter(page, ".td-d-hold", "30 min")
    page.locator(".td-d-go button").click()
    expect(page.locator(".td-go")).to_be_visible(timeout=UI_TIMEOUT)
    d = design(Mission(altitude=300e3, mass_a=1e5, mass_b=518.0, length_initial=20.7e3,
                       length_final=2.07e3, duration=3 * 3600.0, tension_limit=1.0,
                       hold=1800.0, amplitude_limit=math.radians(10.0)),
               angle_error=math.radians(1.0))
    dec = decide(d.summary())  # issue 22's decision object, computed here
    assert page.locator(".td-go").inner_text() == ("GO" if dec["go"] else "NO-GO")
    text = page.locator(".td-design-out").inner_text()
    assert "NO GO" not in text
    # the same decision as the CLI's: its duration and its designed stop ramp
    assert f"stop ramp {q(dec['stop_ramp'], 's')} (designed)" in text
    # its advice (what to change), and the failed checks in words, never their code names
    assert dec["advice"] and page.locator(".td-advice").inner_text().endswith(dec["advice"])
    for key in dec["failed"]:
        assert CHECK_NAMES[key] in text
    assert not any(key in text for key in d.checks)
    # the plan's rows, with their units: the least tension against the 1 N typed
    shown = page.locator(".td-dec-10").inner_text()
    assert shown.startswith(f"{q(dec['tension_min'], 'N')} (limit 1 N, margin ")
    assert float(page.locator(".td-dec-5").inner_text().split()[0]) == pytest.approx(
        dec["recommended_stop_ramp"], rel=1e-3)
    lo, hi = (float(x.split()[0]) for x in page.locator(".td-dec-7").inner_text()
              .split(" to "))
    assert lo == pytest.approx(d.theta0_window[0], rel=1e-3)
    assert hi == pytest.approx(d.theta0_window[1], rel=1e-3)
    # The live map follows the mission's R.
    assert float(page.locator(".td-ratio input").input_value()) == pytest.approx(d.ratio)
    _enter(page, ".td-d-altitude", "20 km")  # below an orbit: the design's own check
    page.locator(".td-d-go button").click()
    expect(page.locator(".td-error")).to_contain_text("altitude must be >= 100 km",
                                                      timeout=UI_TIMEOUT)
    assert page.errors == []


#: Least time between two clicks (ms): Bokeh joins two clicks less than 300 ms apart,
#: wherever they are, into one double tap (``UIGestures.doubletap_threshold`` in BokehJS
#: 3.9); 200 ms of margin. The hover between two clicks counts towards it.
DOUBLE_TAP_GAP_MS = 500
#: The hover's own text, found through the shadow roots Bokeh renders into.
TOOLTIP_JS = """() => {
  let out = null;
  const walk = (n) => {
    if (n.shadowRoot) walk(n.shadowRoot);
    for (const c of n.children || []) {
      if (String(c.className) === 'bk-tooltip-content' && c.offsetParent !== null)
        out = c.innerText;
      walk(c);
    }
  };
  walk(document.body);
  return out;
}"""


def _hover(page, x: float, y: float) -> dict[str, str]:
    """Move the mouse to page pixel (x, y); the tooltip's rows, label -> text."""
    import re

    before = page.evaluate(TOOLTIP_JS)
    page.mouse.move(x, y)
    text = None
    for tries in range(200):  # until the tooltip changes (or ~1 s if it names the same cell)
        page.wait_for_timeout(50)
        text = page.evaluate(TOOLTIP_JS)
        if text and "E:" in text and (text != before or tries >= 20):
            break
    assert text, "no tooltip"
    return dict(re.findall(r"([^\n:]+):\t([^\n]+)", text))


#: Page pixels (x, y) of data points of the map figure, by Bokeh's own scales.
PIXELS_JS = """(points) => {
  const fig = Bokeh.documents[0].get_model_by_name('td-map');
  const view = Bokeh.index.get_one(fig);
  const box = view.canvas_view.el.getBoundingClientRect();
  const {x_scale, y_scale} = view.frame;
  return points.map(([x, y]) => [box.left + x_scale.compute(x), box.top + y_scale.compute(y)]);
}"""


def _colour_pixels(page, colour: str) -> int:
    """Pixels of the map figure within 2 of ``colour`` (#rrggbb), from a screenshot."""
    import io

    from PIL import Image

    shot = Image.open(io.BytesIO(page.locator(".td-map-figure").screenshot()))
    pixels = np.asarray(shot.convert("RGB")).reshape(-1, 3).astype(int)
    rgb = np.array([int(colour[k:k + 2], 16) for k in (1, 3, 5)])
    return int(np.sum(np.all(np.abs(pixels - rgb) <= 2, axis=1)))


@pytest.mark.slow  # ~6 s of browser; the page, a click and the controls stay in the default suite
def test_hover_and_tap_read_the_cell_under_the_mouse(page, server):  # noqa: PLR0915 (one browser session, end to end)
    """Issue 29, the explorer, in one page: the hover names the cell a click simulates (its
    centre, not the mouse; checked against ``ds.sel(..., method="nearest")`` of
    :func:`tetherdyn.retrieval_map` at the mouse's position), a click puts the same short
    text in the cell inputs and the permalink, the clicked cell's simulation is shown with
    a summary of numbers with units, "colour by energy" repaints the map (pixels), and the
    map has no empty band under it."""
    import re

    from playwright.sync_api import expect

    from tetherdyn import retrieval_map, simulate
    from tetherdyn.explore.inputs import DEFAULT_TRAJECTORY_HOLD
    from tetherdyn.explore.map_panel import STATE_COLOURS, STATE_NAMES
    from tetherdyn.maps.inputs import build_grid

    nc, nth = 40, 60
    _open(page, server[1], f"?c_points={nc}&theta0_points={nth}")
    th, c = build_grid(10.0, None, nc, (-math.pi / 2, math.pi / 2), nth)
    ds = retrieval_map(th, c, 10.0)
    dth, dc = th[1] - th[0], c[1] - c[0]
    state = ds["state"].values
    # An oscillating cell, and the top-left corner's diagonal neighbour: a spinning one
    # (asserted), so both the plain E and the ">= lower bound" rows are read. The mouse is
    # a third of a cell off each centre.
    targets = [tuple(np.argwhere(state == 0)[len(np.argwhere(state == 0)) // 2]),
               (nc - 2, 1)]
    assert state[targets[1]] == 1
    mice = [(th[j] + dth / 3, c[i] - dc / 3) for i, j in targets]
    pixels = page.evaluate(PIXELS_JS, [list(m) for m in mice])
    # a grid value with float noise: its 17-digit repr is what the page used to show
    assert any(len(repr(float(v))) >= 17 for v in (*th[[j for _, j in targets]],
                                                   *c[[i for i, _ in targets]]))
    last_click = -math.inf  # no click yet
    for (i, j), (mx, my), (px, py) in zip(targets, mice, pixels, strict=True):
        cell = ds.sel(theta0=mx, c=my, method="nearest")  # the cell under the mouse
        assert (float(cell.c), float(cell.theta0)) == (c[i], th[j])
        rows = _hover(page, px, py)
        th_text, c_text = rows["theta0"].split()[0], rows["c~"]
        # the cell's centre (to a millionth of a cell), not the mouse a third of a cell off
        assert abs(float(th_text) - th[j]) <= 1e-6 * dth
        assert abs(float(c_text) - c[i]) <= 1e-6 * dc
        assert len(th_text) <= 12 and len(c_text) <= 12  # short, not 17 digits
        shown = rows["E"].split()
        spinning = int(cell.state) in (1, 2)
        assert rows["state"] == STATE_NAMES[int(cell.state)]
        assert (shown[0] == ">=") == spinning and ("lower bound" in rows["E"]) == spinning
        # 6 decimals of a float32 (7 significant digits): within 6e-7 or 1e-7 relative.
        assert float(shown[1] if spinning else shown[0]) == pytest.approx(
            float(cell.energy), rel=1e-7, abs=6e-7)
        # A click selects the same cell, with the hover's text. Wait first: two clicks
        # within Bokeh's double-tap interval would be one DoubleTap event, not two taps.
        since_ms = 1e3 * (time.monotonic() - last_click)
        if since_ms < DOUBLE_TAP_GAP_MS:
            page.wait_for_timeout(DOUBLE_TAP_GAP_MS - since_ms)
        page.mouse.click(px, py)
        last_click = time.monotonic()
        expect(page.locator(".td-cell-th input")).to_have_value(th_text, timeout=UI_TIMEOUT)
        assert page.locator(".td-cell-c input").input_value() == c_text
        if (i, j) == targets[0]:  # the clicked (oscillating) cell's simulation is shown
            _shows_the_simulation_of(page, float(c_text), float(th_text))
            expect(page.locator(".td-verdict code")).to_contain_text(f"--theta0 {th_text} ")
    # the permalink holds the short texts, no 17-digit value
    expect(page.locator(".td-verdict code")).to_contain_text(f"--theta0 {th_text} ",
                                                             timeout=UI_TIMEOUT)
    assert f"cell_theta0={th_text}" in page.url and f"cell_c={c_text}" in page.url
    assert not re.search(r"\d{13,}", page.url), page.url
    # The summary tab: every number with its unit, 4 significant figures.
    page.locator(".bk-tab", has_text="summary").click()
    r = simulate(float(c_text), 10.0, float(th_text), 0.0,  # the last cell clicked
                 hold=float(f"{DEFAULT_TRAJECTORY_HOLD:.6g}"))
    expect(page.locator(".td-v-theta0")).to_have_text(
        f"{r.theta0:.4g} rad ({math.degrees(r.theta0):.3g}°)", timeout=UI_TIMEOUT)
    expect(page.locator(".td-v-tension_min")).to_have_text(re.compile(
        r"^\S+ m_bar Omega\^2 L_i$"), timeout=UI_TIMEOUT)
    assert float(page.locator(".td-v-tension_min").inner_text().split()[0]) == \
        pytest.approx(r.tension_min, rel=1e-3)
    assert page.locator(".td-v-tau_reel").inner_text().endswith("(tau = Omega t)")
    values = page.locator(".td-summary td[class^='td-v-']").all_inner_texts()
    assert len(values) > 15
    for text in values:  # no raw floats: at most 4 significant figures
        for number in re.findall(r"\d+\.\d+", text):
            assert len(number.replace(".", "").lstrip("0")) <= 4, text
    units = ("rad", "(tau = Omega t)", "(per unit tau)", "m_bar Omega^2 L_i", "L_i",
             "(nondimensional)")
    numbers = [t for t in values if re.fullmatch(r"-?[\d.e+-]+( .*)?", t)]
    for text, key in zip(values, page.locator(".td-summary td[class^='td-v-']")
                         .evaluate_all("(els) => els.map((e) => e.className)"), strict=True):
        if text in numbers and key != "td-v-nfev":
            assert any(u in text for u in units), (key, text)
    # "colour by energy" repaints the map itself: the state colours go, energies come.
    prograde = STATE_COLOURS[1]
    assert _colour_pixels(page, prograde) > 500
    page.locator(".td-colour button", has_text="energy").click()
    for _ in range(100):
        if _colour_pixels(page, prograde) < 50:
            break
        page.wait_for_timeout(100)
    assert _colour_pixels(page, prograde) < 50  # no longer drawn by state
    # by energy: the many cells at E >= 3 (the scale's top) in Viridis' last colour
    assert int(np.sum(ds["energy"].values >= 3.0)) > 100
    assert _colour_pixels(page, "#fde725") > 500
    assert "colour=energy" in page.url
    # No empty band under the map: the designer starts within 120 px of its bottom.
    expect(page.locator(".td-d-altitude")).to_be_visible(timeout=UI_TIMEOUT)
    map_box = page.locator(".td-map-figure").bounding_box()
    gap = page.locator(".td-d-altitude").bounding_box()["y"] - (map_box["y"] +
                                                                map_box["height"])
    assert 0 < gap < 120, gap
    assert page.errors == []


def test_zz_ctrl_c_stops_the_server(server):
    proc = server[0]
    assert proc.poll() is None
    t0 = time.monotonic()
    proc.send_signal(signal.SIGINT)
    proc.wait(STOP_TIMEOUT)
    assert time.monotonic() - t0 < STOP_TIMEOUT
    assert proc.returncode == 0
    time.sleep(0.2)  # the drain thread reads the last line
    assert any("stopped" in line for line in proc.lines)


@pytest.mark.slow
def test_a_stored_sweep_shows_with_sliders(browser, tmp_path):
    from playwright.sync_api import expect

    from tetherdyn import sweep

    need_browser()
    th, c = np.linspace(-1.5, 1.5, 50), np.linspace(0.02, 0.7, 30)
    store = tmp_path / "sweep.zarr"
    sweep(th, c, [4.0, 10.0], out=store)
    ds = __import__("tetherdyn").open_map(store)
    port = _free_port()
    env = {**os.environ, "PYTHONPATH": str(SRC) + os.pathsep + os.environ.get("PYTHONPATH", "")}
    proc = subprocess.Popen([sys.executable, "-m", "tetherdyn", "explore", "--no-browser",
                             "--no-warm-controllers", "--port", str(port), "--map", str(store)],
                            env=env,
                            stderr=subprocess.PIPE, stdout=subprocess.DEVNULL, text=True,
                            cwd=ROOT)
    lines = _drain(proc)
    try:
        deadline = time.monotonic() + START_TIMEOUT
        while not any("serving" in x for x in lines) and time.monotonic() < deadline:
            time.sleep(0.1)
        page = browser.new_page()
        url = f"http://127.0.0.1:{port}/explore"
        for ratio, query in ((4.0, ""), (10.0, "?ratio=10")):
            _open(page, url, query)
            expect(page.locator(".td-slider-ratio").first).to_be_visible()
            assert page.locator(".td-ratio").count() == 0  # no live controls
            osc, cells = _counts(page)
            assert cells == 50 * 30
            assert osc == int((ds["state"].sel(ratio=ratio) == 0).sum())
            assert str(store) not in page.content()  # the page never names the file
        page.close()
    finally:
        proc.send_signal(signal.SIGINT)
        proc.wait(STOP_TIMEOUT)


def test_exported_map_files_use_the_cli_writers_cf_flags(tmp_path):
    """The page's .nc and zipped .zarr downloads are written as the CLI writes its maps:
    booleans stored as CF flags (int8, 'false true'), no _FillValue on the coordinates."""
    import zipfile

    import xarray as xr
    import zarr

    import tetherdyn as td
    from tetherdyn.explore.exports import ExportPanel

    class Session(ExportPanel):  # the mixin needs only the session's map
        ds = td.retrieval_map(np.linspace(-1.5, 1.5, 6), np.linspace(0.1, 0.7, 4), 10.0)

    (tmp_path / "map.nc").write_bytes(Session()._map_nc().getvalue())
    import h5netcdf

    with h5netcdf.File(tmp_path / "map.nc", "r") as raw:  # as stored, not as xarray decodes
        assert raw.variables["tumbled"].dtype == np.int8
        assert raw.variables["tumbled"].attrs["flag_meanings"] == "false true"
        assert all("_FillValue" not in raw.variables[c].attrs for c in ("c", "theta0"))
    with xr.open_dataset(tmp_path / "map.nc") as back:  # and read back as booleans
        assert back["tumbled"].dtype == bool
    with zipfile.ZipFile(Session()._map_zarr()) as zf:
        zf.extractall(tmp_path / "map.zarr")
    stored = zarr.open_group(tmp_path / "map.zarr", mode="r")
    assert stored["tumbled"].dtype == np.int8
    assert stored["tumbled"].attrs["flag_meanings"] == "false true"
