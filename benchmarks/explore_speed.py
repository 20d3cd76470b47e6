"""Speed of ``tetherdyn explore`` in a real browser (Debian's Chromium via Playwright).

Measures, against a real ``tetherdyn explore --no-browser`` process on a free loopback port:

- click to trajectory: from the mouse click on a map cell until its verdict is shown
  (the simulation, the round trip and the redraw of three plots); target <= 300 ms;
- live map redraw: a 300 x 300 map, from pressing Enter on a new R until the new map is
  painted (the compiled engine, the transfer and the paint); target <= 1.5 s;
- stored map: a 1000 x 1000 map opened with ``--map``, from navigation until it is painted;
  target <= 2 s.

Each figure is the median of a few repeats, after one warm-up. It also writes the README's
and the docs' screenshot, docs/explore.png. Not a test (timings depend on the machine):

    PYTHONPATH=src python benchmarks/explore_speed.py [--quick] [--no-screenshot]
"""

from __future__ import annotations

import argparse
import json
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
TIMEOUT_MS = 120_000
TARGETS = {"click_to_trajectory_s": 0.3, "map_300_redraw_s": 1.5, "stored_1000_open_s": 2.0}
PAINTED = "() => new Promise(r => requestAnimationFrame(() => requestAnimationFrame(r)))"


def free_port() -> int:
    with socket.socket() as s:
        s.bind(("127.0.0.1", 0))
        return int(s.getsockname()[1])


def start(*extra: str) -> tuple[subprocess.Popen, str]:
    port = free_port()
    env = {**os.environ, "PYTHONPATH": str(ROOT / "src")}
    proc = subprocess.Popen([sys.executable, "-m", "tetherdyn", "explore", "--no-browser",
                             "--port", str(port), *extra], env=env, stderr=subprocess.PIPE,
                            stdout=subprocess.DEVNULL, text=True, cwd=ROOT)
    for line in proc.stderr:
        if "serving" in line:
            break
    # Keep reading (and dropping) its log: a full pipe would block the server.
    threading.Thread(target=lambda: [None for _ in proc.stderr], daemon=True).start()
    return proc, f"http://127.0.0.1:{port}/explore"


def stop(proc: subprocess.Popen) -> None:
    proc.send_signal(signal.SIGINT)
    proc.wait(30)


def open_page(page, url: str) -> float:
    t0 = time.perf_counter()
    page.goto(url)
    page.locator(".td-osc-frac").wait_for(timeout=TIMEOUT_MS)
    page.evaluate(PAINTED)
    return time.perf_counter() - t0


def command(page) -> str:
    """The ``tetherdyn simulate`` line shown for the clicked cell ("" before any)."""
    code = page.locator(".td-verdict code")
    return code.inner_text() if code.count() else ""


def click_times(page, url: str, repeats: int) -> list[float]:
    open_page(page, url)
    box = page.locator(".td-map-figure").bounding_box()
    out = []
    for k in range(repeats + 1):
        before = command(page)
        fx = 0.35 + 0.3 * k / max(1, repeats)
        t0 = time.perf_counter()
        page.mouse.click(box["x"] + fx * box["width"], box["y"] + 0.45 * box["height"])
        deadline = t0 + TIMEOUT_MS / 1000
        while command(page) == before:
            if time.perf_counter() > deadline:
                raise TimeoutError(f"no trajectory after click {k}")
            page.wait_for_timeout(5)
        page.evaluate(PAINTED)
        if k:  # the first is the warm-up
            out.append(time.perf_counter() - t0)
    return out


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
    """docs/explore.png: an oscillating cell (via the permalink) and the TSS-1R mission."""
    open_page(page, url + "?cell_c=0.3&cell_theta0=0.25")
    page.locator(".td-energy").wait_for(timeout=TIMEOUT_MS)
    page.locator(".td-d-go button").click()
    page.locator(".td-go").wait_for(timeout=TIMEOUT_MS)
    page.locator(".td-energy").wait_for(timeout=TIMEOUT_MS)
    box = page.locator(".td-map-figure").bounding_box()
    page.mouse.move(box["x"] + 0.22 * box["width"], box["y"] + 0.15 * box["height"])
    page.wait_for_timeout(500)
    page.evaluate(PAINTED)
    (ROOT / "docs").mkdir(exist_ok=True)
    page.screenshot(path=str(ROOT / "docs" / "explore.png"))


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--quick", action="store_true", help="fewer repeats, a 500 x 500 store")
    ap.add_argument("--no-screenshot", action="store_true")
    ap.add_argument("--screenshot-only", action="store_true", help="only docs/explore.png")
    args = ap.parse_args()
    repeats = 2 if args.quick else 5
    from playwright.sync_api import sync_playwright

    from tetherdyn import sweep

    results: dict[str, object] = {"load_average": os.getloadavg()[0]}
    with tempfile.TemporaryDirectory() as tmp, sync_playwright() as p:
        ctx = p.chromium.launch_persistent_context(
            str(Path(tmp) / "profile"), executable_path=CHROMIUM, args=ARGS, headless=True,
            viewport={"width": 1500, "height": 1150})
        page = ctx.new_page()
        proc, url = start()
        try:
            if args.screenshot_only:
                screenshot(page, url)
                return
            results["first_page_load_s"] = open_page(page, url)
            print("page loaded", file=sys.stderr)
            clicks = click_times(page, url, repeats)
            results["click_to_trajectory_s"] = statistics.median(clicks)
            print("clicks", clicks, file=sys.stderr)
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
    for key, target in TARGETS.items():
        if key in results:
            verdict = "ok" if results[key] <= target else "SLOWER than target"
            print(f"{key:28s} {results[key]:7.3f} s   (target {target:g} s: {verdict})")
    print(json.dumps(results, indent=2))


if __name__ == "__main__":
    main()
