"""Speed of ``tetherdyn explore`` in a real browser (Debian's Chromium via Playwright).

Measures, against a real ``tetherdyn explore --no-browser`` process on a free loopback port:

- first load: a fresh browser (empty cache) opening the page of a running server (kernels
  warm: the server's own warm-up visit served) until the map is painted; target <= 3 s;
- click to trajectory: from the mouse click on a map cell until its verdict is shown
  (the simulation, the round trip and the redraw of the plot shown); target <= 300 ms.
  The page shows the verdict with the reel-in (its end decides it) while the hold is
  flown; the time until the whole run is shown is printed beside it (no target);
- live map redraw: a 300 x 300 map, from pressing Enter on a new R until the new map is
  painted (the compiled engine, the transfer and the paint); target <= 1.5 s;
- stored map: a 1000 x 1000 map opened with ``--map``, from navigation until it is painted;
  target <= 2 s.

Each figure is the median of a few repeats, after one warm-up. The first two are printed
next to a **baseline measured in the same run**, on the same machine under the same load: a
bare Panel page (one Bokeh figure of the same 200 x 200 map, computed by the same
``retrieval_map`` when the page is opened, and a text that a click on it sets through the
server), served by this script (``--serve-baseline PORT``). The baseline is what any Panel
page of that map costs here now; the explorer's own cost is the difference. The load
average is printed with the figures. It also writes the README's and the docs'
screenshot, docs/explore.png. Not a test (timings depend on the machine):

    PYTHONPATH=src python benchmarks/explore_speed.py [--quick] [--no-screenshot]
"""

from __future__ import annotations

import argparse
import json
import math
import os
import signal
import socket
import statistics
import subprocess
import sys
import tempfile
import threading
import time
from pathlib import Path

import numpy as np

ROOT = Path(__file__).resolve().parents[1]
CHROMIUM = "/usr/bin/chromium"
ARGS = ["--headless", "--no-sandbox", "--disable-gpu", "--disable-quic", "--no-first-run",
        "--disable-background-networking", "--disable-component-update", "--disable-sync"]
VIEWPORT = {"width": 1500, "height": 1150}
TIMEOUT_MS = 120_000
TARGETS = {"first_load_s": 3.0, "click_to_trajectory_s": 0.3, "map_300_redraw_s": 1.5,
           "stored_1000_open_s": 2.0}
PAINTED = "() => new Promise(r => requestAnimationFrame(() => requestAnimationFrame(r)))"
#: Seconds after the warm-up visit is served before measuring (its first map computed).
SETTLE_S = 1.0


def free_port() -> int:
    with socket.socket() as s:
        s.bind(("127.0.0.1", 0))
        return int(s.getsockname()[1])


def start(*extra: str) -> tuple[subprocess.Popen, str]:
    """A ``tetherdyn explore`` server (or, with ``extra == ("baseline",)``, the baseline
    page), once it has served a warm-up visit: a measured first load is then a visitor's,
    with the kernels warm."""
    port = free_port()
    env = {**os.environ, "PYTHONPATH": str(ROOT / "src")}
    baseline = extra == ("baseline",)
    cmd = ([sys.executable, str(Path(__file__).resolve()), "--serve-baseline", str(port)]
           if baseline else [sys.executable, "-m", "tetherdyn", "explore", "--no-browser",
                             "--port", str(port), *extra])
    proc = subprocess.Popen(cmd, env=env, stderr=subprocess.PIPE, stdout=subprocess.DEVNULL,
                            text=True, cwd=ROOT)
    ready = threading.Event()

    def read() -> None:  # keep reading its log: a full pipe would block the server
        for line in proc.stderr:
            if "serving" in line:
                ready.set()

    threading.Thread(target=read, daemon=True).start()
    if not ready.wait(300):
        proc.kill()
        raise TimeoutError("the server did not start")
    url = f"http://127.0.0.1:{port}/explore"
    import urllib.request

    with urllib.request.urlopen(url, timeout=300) as r:  # a warm-up visit, as serve's own
        r.read()
    time.sleep(SETTLE_S)
    return proc, url


def serve_baseline(port: int) -> None:
    """The baseline page: one Bokeh figure of the 200 x 200 map (``retrieval_map``, computed
    when the page is opened) and a text a click sets through the server: Panel alone."""
    import panel as pn
    from bokeh.events import Tap
    from bokeh.plotting import figure

    from tetherdyn.maps.api import retrieval_map
    from tetherdyn.maps.inputs import build_grid

    th, c = build_grid(10.0, None, 200, (-math.pi / 2, math.pi / 2), 200)
    retrieval_map(th[:2], c[:1], 10.0)  # compiled, as the explorer's warm-up does

    def app() -> object:
        state = retrieval_map(th, c, 10.0)["state"].values.astype(np.uint8)
        fig = figure(width=740, height=480, css_classes=["td-map-figure"])
        fig.image(image=[state], x=th[0], y=c[0], dw=th[-1] - th[0], dh=c[-1] - c[0],
                  palette=["#1b3a6b", "#f2b134", "#d9534f"])
        status = pn.pane.HTML(f"<span class='td-osc-frac'>{np.mean(state == 0):.6f}</span>")
        cell = pn.pane.HTML("", css_classes=["td-verdict"])
        fig.on_event(Tap, lambda e: setattr(cell, "object",
                                            f"<code>{e.x:.6f} {e.y:.6f}</code>"))
        return pn.Column(status, pn.Row(pn.pane.Bokeh(fig), cell))

    server = pn.serve({"explore": app}, port=port, address="127.0.0.1", show=False,
                      start=False, websocket_origin=[f"127.0.0.1:{port}"], num_procs=1)
    server.start()
    print("serving (baseline)", file=sys.stderr, flush=True)
    server.io_loop.start()


def stop(proc: subprocess.Popen) -> None:
    proc.send_signal(signal.SIGINT)
    proc.wait(30)


def open_page(page, url: str) -> float:
    t0 = time.perf_counter()
    page.goto(url)
    page.locator(".td-osc-frac").wait_for(timeout=TIMEOUT_MS)
    page.evaluate(PAINTED)
    return time.perf_counter() - t0


def first_load(p, url: str, profile: Path) -> float:
    """One first load of ``url`` by a fresh browser (its own empty profile)."""
    ctx = p.chromium.launch_persistent_context(str(profile), executable_path=CHROMIUM,
                                               args=ARGS, headless=True, viewport=VIEWPORT)
    try:
        page = ctx.new_page()
        page.goto("about:blank")  # the browser itself started, not timed
        return open_page(page, url)
    finally:
        ctx.close()


def command(page) -> str:
    """The text the last click set: the ``tetherdyn simulate`` line ("" before any)."""
    code = page.locator(".td-verdict code")
    return code.inner_text() if code.count() else ""


def click_times(page, url: str, repeats: int) -> tuple[list[float], list[float]]:
    """Seconds from each click until its verdict is shown, and until the whole run is
    (the hold's figures too: the explorer shows the verdict and the reel-in first)."""
    open_page(page, url)
    box = page.locator(".td-map-figure").bounding_box()
    out, whole = [], []
    for k in range(repeats + 1):
        before = command(page)
        fx = 0.35 + 0.3 * k / max(1, repeats)
        page.wait_for_timeout(500)  # not a double tap with the last click
        t0 = time.perf_counter()
        page.mouse.click(box["x"] + fx * box["width"], box["y"] + 0.45 * box["height"])
        deadline = t0 + TIMEOUT_MS / 1000
        while command(page) == before:
            if time.perf_counter() > deadline:
                raise TimeoutError(f"no trajectory after click {k}")
            page.wait_for_timeout(5)
        page.evaluate(PAINTED)
        seen = time.perf_counter() - t0
        while page.locator(".td-pending").count():  # the hold still being flown
            if time.perf_counter() > deadline:
                raise TimeoutError(f"no whole run after click {k}")
            page.wait_for_timeout(5)
        page.evaluate(PAINTED)
        if k:  # the first is the warm-up
            out.append(seen)
            whole.append(time.perf_counter() - t0)
    return out, whole


def redraw_times(page, url: str, repeats: int, n: int) -> list[float]:
    from playwright.sync_api import expect

    open_page(page, f"{url}?c_points={n}&theta0_points={n}")
    out = []
    for k, ratio in enumerate(["8", "10", "6", "12", "9", "11"][:repeats + 1]):
        box = page.locator(".td-ratio input")
        box.fill(ratio)
        t0 = time.perf_counter()
        box.press("Enter")
        expect(page.locator(".td-status")).to_contain_text(f"R = {ratio},", timeout=TIMEOUT_MS)
        page.evaluate(PAINTED)
        if k:
            out.append(time.perf_counter() - t0)
    return out


def screenshot(page, url: str) -> None:
    """docs/explore.png: an oscillating cell (via the permalink), the TSS-1R mission, the
    decision, and the hover on a cell."""
    open_page(page, url + "?cell_c=0.3&cell_theta0=0.25")
    page.locator(".td-energy").wait_for(timeout=TIMEOUT_MS)
    page.locator(".td-d-go button").click()
    page.locator(".td-go").wait_for(timeout=TIMEOUT_MS)
    page.locator(".td-energy").wait_for(timeout=TIMEOUT_MS)
    box = page.locator(".td-map-figure").bounding_box()
    page.mouse.move(box["x"] + 0.16 * box["width"], box["y"] + 0.2 * box["height"])
    page.wait_for_timeout(800)
    page.evaluate(PAINTED)
    (ROOT / "docs").mkdir(exist_ok=True)
    page.screenshot(path=str(ROOT / "docs" / "explore.png"), full_page=True)


def main() -> None:  # noqa: PLR0915 (a benchmark: its measurements in print order)
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--quick", action="store_true", help="fewer repeats, a 500 x 500 store")
    ap.add_argument("--no-screenshot", action="store_true")
    ap.add_argument("--screenshot-only", action="store_true", help="only docs/explore.png")
    ap.add_argument("--serve-baseline", type=int, metavar="PORT",
                    help="serve the baseline page (what the figures are measured against)")
    args = ap.parse_args()
    if args.serve_baseline is not None:
        serve_baseline(args.serve_baseline)
        return
    repeats = 2 if args.quick else 5
    from playwright.sync_api import sync_playwright

    from tetherdyn import sweep

    results: dict[str, object] = {"load_average": os.getloadavg()[0]}
    baseline: dict[str, float] = {}
    with tempfile.TemporaryDirectory() as tmp, sync_playwright() as p:
        ctx = p.chromium.launch_persistent_context(
            str(Path(tmp) / "profile"), executable_path=CHROMIUM, args=ARGS, headless=True,
            viewport=VIEWPORT)
        page = ctx.new_page()
        if args.screenshot_only:
            proc, url = start()
            try:
                screenshot(page, url)
            finally:
                stop(proc)
                ctx.close()
            return
        # The explorer and the baseline page, both running, measured in turn.
        proc, url = start()
        base_proc, base_url = start("baseline")
        try:
            firsts: dict[str, list[float]] = {"explorer": [], "baseline": []}
            for k in range(3):
                for name, u in (("explorer", url), ("baseline", base_url)):
                    firsts[name].append(first_load(p, u, Path(tmp) / f"{name}-{k}"))
            results["first_load_s"] = statistics.median(firsts["explorer"])
            baseline["first_load_s"] = statistics.median(firsts["baseline"])
            print("first loads", firsts, file=sys.stderr)
            clicks, wholes = click_times(page, url, repeats)
            base_clicks, _ = click_times(page, base_url, repeats)
            results["click_to_trajectory_s"] = statistics.median(clicks)
            results["click_to_whole_run_s"] = statistics.median(wholes)
            baseline["click_to_trajectory_s"] = statistics.median(base_clicks)
            print("clicks", clicks, "whole runs", wholes, "baseline", base_clicks,
                  file=sys.stderr)
        finally:
            stop(base_proc)
        results["load_average_after_clicks"] = os.getloadavg()[0]
        try:
            redraws = redraw_times(page, url, min(repeats, 3), 300)
            results["map_300_redraw_s"] = statistics.median(redraws)
            print("redraws", redraws, file=sys.stderr)
            if not args.no_screenshot:
                screenshot(page, url)
        finally:
            stop(proc)
        n = 500 if args.quick else 1000
        store = Path(tmp) / "map.nc"
        t0 = time.perf_counter()
        sweep(np.linspace(-np.pi / 2, np.pi / 2, n), np.linspace(0.75 / n, 0.75, n), 10.0,
              out=store)
        results[f"stored_{n}_compute_s"] = time.perf_counter() - t0
        proc, url = start("--map", str(store))
        try:
            opens = [open_page(page, url) for _ in range(min(repeats, 3))]
            results[f"stored_{n}_open_s"] = statistics.median(opens)
        finally:
            stop(proc)
        ctx.close()
    results["baseline"] = baseline
    print(f"load average {results['load_average']:.2f} at the start, "
          f"{results['load_average_after_clicks']:.2f} after the clicks")
    if "click_to_whole_run_s" in results:
        print(f"{'click_to_whole_run_s':24s} {results['click_to_whole_run_s']:7.3f} s   "
              "(the hold's figures too)")
    for key, target in TARGETS.items():
        if key in results:
            verdict = "ok" if results[key] <= target else "SLOWER than target"
            base = (f"  (baseline {baseline[key]:.3f} s, x{results[key] / baseline[key]:.2f})"
                    if key in baseline else "")
            print(f"{key:24s} {results[key]:7.3f} s{base}   target {target:g} s: {verdict}")
    print(json.dumps(results, indent=2))


if __name__ == "__main__":
    main()
