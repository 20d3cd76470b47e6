"""The explorer's server policy (issue 30, items 10-14, 18): what it answers to, what it
refuses, what it escapes, and how it bounds and stops its work.

Fast checks: the policy's functions and workers, and ``explore --map`` on a real FIFO and
on 3-D maps (one error line, exit 2). The browser checks (slow) run a real ``tetherdyn
explore`` process and a real Chromium: a DNS-rebinding name mapped to 127.0.0.1 with
``--host-resolver-rules``, a page of another origin (a second local server) embedding the
app, and a map file whose attributes hold HTML. What the server does is read from outside
it: its CPU time in ``/proc``, the HTTP status the browser got, requests reaching a
listener the test runs.
"""

from __future__ import annotations

import http.server
import math
import os
import threading
import time
import urllib.parse

import numpy as np
import pytest
from click.testing import CliRunner
from conftest import CHROMIUM, CHROMIUM_ARGS, UI_TIMEOUT, need_browser
from test_explore import _counts, _enter, _explore_server, _open, _raw_get

from tetherdyn.cli import cli
from tetherdyn.explore import policy, work

# --------------------------------------------------------------------------- no browser


def test_loopback_is_an_address_not_a_prefix():
    for host in ("127.0.0.1", "127.255.3.4", "::1", "[::1]", "localhost", "LOCALHOST"):
        assert policy.is_loopback(host), host
    for host in ("127.evil.example", "127.0.0.1.evil.example", "0.0.0.0", "::", "10.0.0.1",
                 "1270.0.0.1", "example.org"):
        assert not policy.is_loopback(host), host
    assert policy.is_wildcard("0.0.0.0") and policy.is_wildcard("::")
    assert not policy.is_wildcard("127.0.0.1")


def test_allowed_hosts_name_the_bound_address_never_a_wildcard():
    import socket

    assert policy.allowed_hosts("127.0.0.1", 5006) == ["127.0.0.1:5006", "localhost:5006"]
    assert policy.allowed_hosts("::1", 5006) == ["[::1]:5006", "localhost:5006"]
    every = policy.allowed_hosts("0.0.0.0", 5006)
    assert not any("*" in a for a in every)
    assert f"{socket.gethostname().lower()}:5006" in every and "127.0.0.1:5006" in every
    assert all(a.endswith(":5006") for a in every)
    assert not any(a.startswith(("0.0.0.0", "[::]")) for a in every)


def test_refusal_checks_host_origin_and_fetch_metadata():
    ok = policy.allowed_hosts("127.0.0.1", 5006)
    own = {"Host": "127.0.0.1:5006"}
    assert policy.refusal(own, ok) is None
    assert policy.refusal({"Host": "LocalHost:5006"}, ok) is None
    for host in ("evil.example:5006", "127.0.0.1:5007", "127.0.0.1", "", "127.0.0.1:5006x"):
        assert "Host" in policy.refusal({"Host": host}, ok), host
    ws = {**own, "Upgrade": "websocket"}
    assert policy.refusal({**ws, "Origin": "http://127.0.0.1:5006"}, ok) is None
    for origin in ("http://evil.example:5006", "null", "", "http://127.0.0.1:5007"):
        assert "websocket" in policy.refusal({**ws, "Origin": origin}, ok), origin
    # another site's (or another port's: same-site) image, script or frame
    for site, mode, dest in (("cross-site", "no-cors", "image"),
                             ("same-site", "no-cors", "image"),
                             ("cross-site", "navigate", "iframe")):
        meta = {"Sec-Fetch-Site": site, "Sec-Fetch-Mode": mode, "Sec-Fetch-Dest": dest}
        assert "not served" in policy.refusal({**own, **meta}, ok)
    # its own page, the address bar, and a link from another site are served
    for site, mode, dest in (("same-origin", "cors", "empty"), ("none", "navigate", "document"),
                             ("cross-site", "navigate", "document")):
        meta = {"Sec-Fetch-Site": site, "Sec-Fetch-Mode": mode, "Sec-Fetch-Dest": dest}
        assert policy.refusal({**own, **meta}, ok) is None


def test_a_waiting_job_is_replaced_and_a_running_one_stops_at_its_check():
    w = work.Worker("test-worker")
    gate, ran, started = threading.Event(), [], threading.Event()
    gen = {"a": 1}
    stop = work.check(lambda: gen["a"], 1)

    def long_job():
        started.set()
        for _ in range(1000):  # a job that checks between its chunks
            gate.wait(0.01)
            stop()
        ran.append("long finished")

    w.submit("a", long_job)
    assert started.wait(10)
    w.submit("b", lambda: ran.append("b first"))
    w.submit("b", lambda: ran.append("b second"))  # replaces "b first", never started
    gen["a"] = 2  # session a moved on: the running job stops at its next check
    done = threading.Event()
    w.submit("c", done.set)
    assert done.wait(10)
    assert ran == ["b second"] and w.waiting() == 0


def _invoke_in_thread(args, seconds: float):
    """CliRunner on a thread: (result or None if still running after ``seconds``)."""
    out = {}
    t = threading.Thread(target=lambda: out.setdefault("r", CliRunner().invoke(cli, args)),
                         daemon=True)
    t.start()
    t.join(seconds)
    return out.get("r")


def test_explore_map_refuses_a_fifo_at_once(tmp_path):
    fifo = tmp_path / "map.nc"
    os.mkfifo(fifo)
    r = _invoke_in_thread(["explore", "--no-browser", "--port", "0", "--map", str(fifo)], 60)
    if r is None:  # it blocked opening the FIFO: unblock it, then fail
        with open(fifo, "wb"):
            pass
        pytest.fail("explore --map FIFO blocked")
    lines = r.output.strip().splitlines()
    assert r.exit_code == 2 and len(lines) == 1, r.output
    assert lines[0].startswith("error:") and "FIFO" in lines[0] and "Traceback" not in r.output


def test_explore_map_refuses_3d_maps_and_sweeps_with_one_line(tmp_path):
    from tetherdyn import open_map

    for out, argv in (("m3.nc", ["map"]), ("m3.zarr", ["map"]),
                      ("s3.zarr", ["sweep", "--ratio", "4,10"])):
        made = CliRunner().invoke(cli, [*argv, "--phi0", "1deg", "--c-points", "4",
                                        "--theta0-points", "5", "--quiet",
                                        "--out", str(tmp_path / out)])
        assert made.exit_code == 0, made.output
        assert open_map(tmp_path / out)["state"].shape[-2:] == (4, 5)  # complete: it opens
        r = CliRunner().invoke(cli, ["explore", "--no-browser", "--port", "0",
                                     "--map", str(tmp_path / out)])
        lines = r.output.strip().splitlines()
        assert r.exit_code == 2 and len(lines) == 1, r.output
        assert lines[0].startswith("error:") and "3-D map or sweep" in lines[0], r.output
    # the complete 3-D map's .zarr holds the same cells as its .nc
    assert np.array_equal(open_map(tmp_path / "m3.zarr")["state"].values,
                          open_map(tmp_path / "m3.nc")["state"].values)


# --------------------------------------------------------------------------- browser

#: Chromium's checks of requests into the local network (see :func:`chromium_rebinding`).
LOCAL_NETWORK_CHECKS = ("LocalNetworkAccessChecks,BlockInsecurePrivateNetworkRequests,"
                        "PrivateNetworkAccessSendPreflights,"
                        "PrivateNetworkAccessRespectPreflightResults")


def _cpu_seconds(pid: int) -> float:
    """User + system CPU time of a process (all its threads), from /proc."""
    fields = open(f"/proc/{pid}/stat").read().rsplit(")", 1)[1].split()
    return (int(fields[11]) + int(fields[12])) / os.sysconf("SC_CLK_TCK")


class _Listener:
    """A local HTTP server on a free port: serves ``pages`` (path -> HTML) and records
    every request path (a fetch the page should never make shows here)."""

    def __init__(self, pages: dict[str, str] | None = None) -> None:
        seen: list[str] = []
        served = pages or {}

        class Handler(http.server.BaseHTTPRequestHandler):
            def do_GET(self):
                seen.append(self.path)
                body = served.get(self.path.split("?")[0], "").encode()
                self.send_response(200 if body else 404)
                self.send_header("Content-Type", "text/html")
                self.end_headers()
                self.wfile.write(body)

            def log_message(self, *args):
                pass

        self.seen = seen
        self.httpd = http.server.ThreadingHTTPServer(("127.0.0.1", 0), Handler)
        self.port = self.httpd.server_address[1]
        threading.Thread(target=self.httpd.serve_forever, daemon=True).start()

    def close(self) -> None:
        self.httpd.shutdown()
        self.httpd.server_close()


@pytest.fixture(scope="module")
def chromium_rebinding():
    """A headless Chromium resolving ``evil.example`` to 127.0.0.1 (a rebinding name).

    Chromium's own local-network-access checks (newer versions) would stop the rebinding
    page's requests before they reach the server; they are turned off, as older and other
    browsers lack them, so that what is tested is the server's refusal."""
    need_browser()
    from playwright.sync_api import sync_playwright

    with sync_playwright() as p:
        b = p.chromium.launch(executable_path=CHROMIUM, headless=True,
                              args=[*CHROMIUM_ARGS,
                                    "--host-resolver-rules=MAP evil.example 127.0.0.1",
                                    f"--disable-features={LOCAL_NETWORK_CHECKS}"])
        yield b
        b.close()


@pytest.fixture(scope="module")
def live_server():
    with _explore_server() as s:
        yield s


@pytest.mark.slow  # a server and a browser of its own (~10 s)
def test_dns_rebinding_name_gets_neither_page_nor_websocket(chromium_rebinding, live_server):

    proc, url = live_server
    port = urllib.parse.urlsplit(url).port
    page = chromium_rebinding.new_page()
    console: list[str] = []
    page.on("console", lambda m: console.append(m.text))
    try:
        # evil.example resolves to this machine, as after a rebinding: refused by its Host
        r = page.goto(f"http://evil.example:{port}/explore?c_points=20&theta0_points=20")
        assert r.status == 403 and "Host" in page.inner_text("body")
        assert page.locator(".td-osc-frac").count() == 0
        # a page of that origin (the rebinding page itself, given by the test) tries the
        # websocket and a same-origin read of the app: both refused
        attack = f"http://evil.example:{port}/attack.html"
        page.route(attack, lambda route: route.fulfill(
            status=200, content_type="text/html", body="<title>attack</title>"))
        page.goto(attack)
        outcome = page.evaluate(f"""() => new Promise((resolve) => {{
            const ws = new WebSocket("ws://evil.example:{port}/explore/ws");
            ws.onopen = () => resolve("open");
            ws.onerror = () => resolve("refused");
            setTimeout(() => resolve("timeout"), 20000);
        }})""")
        assert outcome == "refused"
        # by the server (its handshake answer), not by the browser
        assert any("WebSocket" in m and "Unexpected response code: 403" in m
                   for m in console), console
        status = page.evaluate(f"""() => fetch("http://evil.example:{port}/explore")
                                       .then((r) => r.status)""")
        assert status == 403
        # the same browser and server by the bound address: served, the map computes
        _open(page, url, "?c_points=20&theta0_points=20")
        assert _counts(page)[1] == 400
    finally:
        page.close()
    assert proc.poll() is None


#: A live map of ~1.3e9 estimated cell-steps (under the live cap): ~10 s of CPU here.
HEAVY = {"c_points": 1000, "theta0_points": 1000, "c_lo": 0.006, "c_hi": 0.012}


def _heavy_cpu_seconds() -> float:
    """CPU seconds :data:`HEAVY` takes, from a tenth of its c~ rows computed here."""
    from tetherdyn import retrieval_map
    from tetherdyn.maps.inputs import build_grid

    th, c = build_grid(10.0, (HEAVY["c_lo"], HEAVY["c_hi"]), HEAVY["c_points"] // 10,
                       (-math.pi / 2, math.pi / 2), HEAVY["theta0_points"])
    retrieval_map(th[:2], c[:1], 10.0)  # compiled
    t0 = time.process_time()
    retrieval_map(th, c, 10.0)
    return 10 * (time.process_time() - t0)


@pytest.mark.slow  # a heavy map started and superseded (~30 s)
def test_cross_origin_page_starts_no_work_and_a_superseded_map_stops(chromium_rebinding,
                                                                     live_server):
    from playwright.sync_api import expect

    proc, url = live_server
    heavy = "?" + urllib.parse.urlencode(HEAVY)
    tags = "".join(f'<img src="{url}{heavy}&n={k}">' for k in range(3))
    other = _Listener({"/attack.html": f"<title>other</title>{tags}"
                                        f'<iframe src="{url}{heavy}&n=9"></iframe>'})
    page = chromium_rebinding.new_page()
    try:
        time.sleep(1.0)  # the server idle
        cpu0 = _cpu_seconds(proc.pid)
        page.goto(f"http://127.0.0.1:{other.port}/attack.html")
        page.wait_for_timeout(5000)
        attack_cpu = _cpu_seconds(proc.pid) - cpu0
        # each of the four requests reached the server and was refused (its access log)
        refused = [line for line in proc.lines
                   if line.startswith("403 GET /explore?") and "&n=" in line]
        assert sorted(line.split("&n=")[1][0] for line in refused) == ["0", "1", "2", "9"]
        assert attack_cpu < 1.0, attack_cpu  # nothing computed
        # The same address opened by the user: the heavy map starts (the CPU measure sees
        # it) ...
        page.goto(url + heavy)
        cpu1 = _cpu_seconds(proc.pid)
        deadline = time.monotonic() + 60
        while _cpu_seconds(proc.pid) - cpu1 < 2.0 and time.monotonic() < deadline:
            time.sleep(0.1)
        used = _cpu_seconds(proc.pid) - cpu1
        assert used >= 2.0 and page.locator(".td-osc-frac").count() == 0  # computing
        # ... and a smaller one supersedes it: the heavy one stops at its next chunk, so
        # far less CPU goes by before the small map is shown than the heavy one had left
        _enter(page, ".td-cpts", "20")
        _enter(page, ".td-thpts", "20")
        expect(page.locator(".td-status")).to_contain_text("20 c~ x 20 theta0",
                                                           timeout=UI_TIMEOUT)
        until_shown = _cpu_seconds(proc.pid) - cpu1 - used
        page.wait_for_timeout(300)
        cpu2 = _cpu_seconds(proc.pid)
        page.wait_for_timeout(3000)
        assert _cpu_seconds(proc.pid) - cpu2 < 0.6  # nothing runs on
        left = _heavy_cpu_seconds() - used
        assert until_shown < 0.5 * left, (until_shown, left)
    finally:
        page.close()
        other.close()


@pytest.mark.slow  # a server and a browser (~10 s)
def test_a_malicious_map_file_and_url_are_shown_as_text(chromium_rebinding, tmp_path):
    from playwright.sync_api import expect

    from tetherdyn import retrieval_map
    from tetherdyn.files.atomic import NETCDF_ENGINE

    leak = _Listener({"/control": "<title>control</title>"})
    src = f"http://127.0.0.1:{leak.port}"
    law = f'<img src="{src}/law.png" onerror="window.__pwned = 1">'
    criterion = "<script>window.__pwned = 2</script><b>bold</b>"
    ds = retrieval_map(np.linspace(-1.5, 1.5, 12), np.linspace(0.05, 0.7, 10), 10.0)
    ds.attrs.update(law=law, criterion=criterion)
    evil = tmp_path / "evil.nc"
    ds.to_netcdf(evil, engine=NETCDF_ENGINE)
    page = chromium_rebinding.new_page()
    try:
        with _explore_server("--map", str(evil)) as (_proc, url):
            # the URL carries Markdown and HTML for the error pane
            cell = urllib.parse.quote(f"![t]({src}/url.png)<img src={src}/url2.png>")
            _open(page, url, f"?cell_c={cell}&cell_theta0=0.1")
            for text in (law, criterion):  # the file's text, literally
                expect(page.locator(".td-status")).to_contain_text(text)
            error = page.locator(".td-error")
            expect(error).to_contain_text(f"![t]({src}/url.png)<img src={src}/url2.png>",
                                          timeout=UI_TIMEOUT)
            # no element made of the file's or the URL's HTML
            assert page.locator(".td-status b", has_text="bold").count() == 0
            assert page.locator(".td-status img, .td-status script, .td-error img").count() == 0
            page.wait_for_timeout(1000)
            assert page.evaluate("() => window.__pwned") is None
            assert leak.seen == []  # nothing fetched from the listener
            page.goto(f"{src}/control")  # the listener does see a fetch
            assert leak.seen == ["/control"]
    finally:
        page.close()
        leak.close()


@pytest.mark.slow  # a slow cell, a superseding one (~15 s)
def test_a_slow_cell_runs_off_the_event_loop_and_a_new_cell_supersedes_it(chromium_rebinding,
                                                                          live_server):
    from playwright.sync_api import expect

    from tetherdyn import simulate
    from tetherdyn.explore.work import CELL_MAX_STEPS

    proc, url = live_server
    port = urllib.parse.urlsplit(url).port
    slow_hold = "4000"  # ~40,000 steps, under the explorer's cell cap
    simulate(0.3, 10.0, 0.1, hold=1.0)  # compiled
    t0 = time.process_time()
    simulate(0.3, 10.0, 0.1, hold=float(slow_hold), max_steps=CELL_MAX_STEPS)
    cell_cpu = time.process_time() - t0  # what the slow cell costs, measured here
    page = chromium_rebinding.new_page()
    try:
        _open(page, url, "?c_points=20&theta0_points=20")
        _enter(page, ".td-traj-hold", slow_hold)
        _enter(page, ".td-cell-th", "0.1")
        cpu0 = _cpu_seconds(proc.pid)
        _enter(page, ".td-cell-c", "0.3")  # the slow cell starts
        while _cpu_seconds(proc.pid) - cpu0 < 0.3 * cell_cpu:
            time.sleep(0.05)
        # meanwhile the server answers another visitor at once
        t1 = time.monotonic()
        status, _, _ = _raw_get(port, "/explore", {"Host": f"127.0.0.1:{port}"})
        answered = time.monotonic() - t1
        assert status == 200 and answered < 0.5 * cell_cpu, (answered, cell_cpu)
        used = _cpu_seconds(proc.pid) - cpu0
        _enter(page, ".td-traj-hold", "1")  # a new cell: the slow one stops
        expect(page.locator("code", has_text="--hold 1.0 ")).to_be_visible(timeout=UI_TIMEOUT)
        until_shown = _cpu_seconds(proc.pid) - cpu0 - used
        assert until_shown < 0.5 * (cell_cpu - used) + 0.5, (until_shown, cell_cpu, used)
        r = simulate(0.3, 10.0, 0.1, hold=1.0)
        assert page.locator(".td-state").inner_text() == r.state
    finally:
        page.close()

