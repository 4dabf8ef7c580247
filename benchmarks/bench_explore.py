"""Speed targets of `pilotwave explore` (issue 12, item 6), measured as a user meets them.

1. start-up with a warm kernel cache: from launching ``python -m pilotwave explore`` to the
   page being served (HTTP 200 on the printed URL), and to the first map of the page being
   done (a 5 x 5 map, so that the start-up and not the map dominates);
2. a 64 x 64 (A, B) map at the paper preset (rtol 1e-3, atol 1e-6), sigma = 8, r = 15,
   t_end = 2000, in the real browser: from loading the page to the status saying "done", and the
   first coarse pass (``refine.COARSE`` per axis: 8 x 8) as the server's status line reports it; plus the same map
   computed by the app's job alone (``MapJob``, no server) for the engine's share;
3. click to drawn trajectory: Playwright clicks cells of the finished map and waits until the
   orbit panel shows the new cell (the server's computation time is printed beside it).

Run (Chromium at /usr/bin/chromium, playwright installed; kernels compiled once beforehand):

    PYTHONPATH=src python benchmarks/bench_explore.py [--grid 64] [--clicks 5]

Prints a markdown table and ``uptime``; the machine may be shared, so compare under the load
shown.
"""

from __future__ import annotations

import argparse
import os
import re
import signal
import subprocess
import sys
import time
import urllib.request
from pathlib import Path

SRC = Path(__file__).resolve().parents[1] / "src"
sys.path.insert(0, str(SRC))
sys.path.insert(0, str(Path(__file__).resolve().parents[1] / "tests"))

GRID = "x_axis=B&x_min=0.05&x_max=10&y_axis=A&y_min=0&y_max=2&sigma=8&r=15&t_end=2000&preset=paper"


def uptime() -> str:
    return subprocess.run(["uptime"], capture_output=True, text=True).stdout.strip()


def start_server() -> tuple[subprocess.Popen, str, float, float]:
    """(process, url, seconds to the URL line, seconds to HTTP 200)."""
    env = dict(os.environ, PYTHONPATH=str(SRC))
    t0 = time.perf_counter()
    proc = subprocess.Popen([sys.executable, "-m", "pilotwave", "explore"], stdout=subprocess.PIPE,
                            stderr=subprocess.PIPE, text=True, env=env)
    line = proc.stdout.readline()
    t_url = time.perf_counter() - t0
    url = re.search(r"(http://\S+/)", line).group(1)
    while True:
        try:
            # a one-cell page: every request of the app page starts its map
            with urllib.request.urlopen(url + "?resolution=1", timeout=30) as r:
                if r.status == 200:
                    break
        except OSError:
            time.sleep(0.05)
    return proc, url, t_url, time.perf_counter() - t0


def launch_browser(pw):
    """Headless system Chromium in a fresh profile (a Playwright browser context)."""
    import tempfile

    from test_explore_browser import CHROMIUM, CHROMIUM_ARGS

    return pw.chromium.launch_persistent_context(
        tempfile.mkdtemp(prefix="pw-bench-"), executable_path=CHROMIUM, args=CHROMIUM_ARGS,
        headless=True, viewport={"width": 1500, "height": 1000})


def cell(value: float, lo: float, hi: float, n: int = 64) -> str:
    """The axis value of the cell containing ``value`` (axis ``lo``..``hi``, n cells), as the
    orbit panel prints it (``:g``), as a regex."""
    import numpy as np

    c = np.linspace(lo, hi, n)
    return re.escape(f"{c[np.argmin(np.abs(c - value))]:g}")


def orbit_at(B: float, A: float, n: int) -> str:
    """A pattern of the orbit panel once it shows the cell at (B, A) of the bench's map."""
    return (rf"(?s)(?=.*\bA = {cell(A, 0.0, 2.0, n)}\b)(?=.*\bB = {cell(B, 0.05, 10.0, n)}\b)"
            r".*computed in")


def engine_map(n: int) -> tuple[float, float]:
    """(first coarse pass s, total s) of the app's MapJob alone."""
    from pilotwave.explore.jobs import MapJob
    from pilotwave.explore.request import DEFAULTS, parse_form

    req, _ = parse_form(dict(DEFAULTS, resolution=str(n)))
    job = MapJob(1, req.spec(), lambda s: None)
    snap = job.run()
    return snap.first_pass_s, snap.elapsed_s


def engine_ratio(n: int, repeat: int = 2) -> list[tuple[float, float, float]]:
    """Back to back, alternating: (MapJob total, its first pass, ``evaluate_points`` on the
    whole grid in one call) seconds. The ratio is the app's cost of computing coarse to fine in
    ~0.25 s chunks, whatever the machine's load."""
    from pilotwave.analysis import evaluate_points
    from pilotwave.explore.request import DEFAULTS, parse_form

    spec = parse_form(dict(DEFAULTS, resolution=str(n)))[0].spec()
    pts = spec.points((slice(None), slice(None)))
    out = []
    for _ in range(repeat):
        first, total = engine_map(n)
        t0 = time.perf_counter()
        evaluate_points(pts, spec.config)
        out.append((total, first, time.perf_counter() - t0))
    return out


def main() -> None:
    ap = argparse.ArgumentParser()
    ap.add_argument("--grid", type=int, default=64)
    ap.add_argument("--clicks", type=int, default=5)
    ap.add_argument("--screenshot", help="after the clicks, click (A, B) = (1, 5) and save the "
                                         "page here (docs/img/explore.png)")
    ap.add_argument("--engine-only", action="store_true",
                    help="only the back-to-back MapJob / evaluate_points comparison")
    args = ap.parse_args()
    if args.engine_only:
        print(uptime())
        for total, first, whole in engine_ratio(args.grid):
            print(f"MapJob {total:.2f} s (first pass {first:.2f} s), evaluate_points in one call "
                  f"{whole:.2f} s, ratio {total / whole:.3f}")
        print(uptime())
        return
    from playwright.sync_api import sync_playwright
    from test_explore_browser import click_cell, wait_text

    print(uptime())
    rows = []
    proc, url, t_url, t_page = start_server()
    try:
        with sync_playwright() as pw:
            ctx = launch_browser(pw)
            page = ctx.new_page()
            t0 = time.perf_counter()
            page.goto(url + "?resolution=5&" + GRID, wait_until="domcontentloaded")
            wait_text(page, ".pw-status", r"map \d+ done", 600)
            rows.append(("start-up: command to page served (HTTP 200)", f"{t_page:.2f} s",
                         "<= 5 s", f"URL printed after {t_url:.2f} s"))
            rows.append(("start-up: command to first (5 x 5) map done", f"{t_page + time.perf_counter() - t0:.2f} s",
                         "", ""))
            t0 = time.perf_counter()
            page.goto(url + f"?resolution={args.grid}&" + GRID, wait_until="domcontentloaded")
            wait_text(page, ".pw-status", r"first pass", 600)
            t1 = time.perf_counter()
            click_cell(page, 5.0, 1.0)      # while the map is still being refined
            busy = wait_text(page, ".pw-orbit", r"(?s)orbit:.*computed in", 120)
            t_busy = time.perf_counter() - t1
            still = "computing" in wait_text(page, ".pw-status", r"map", 5)
            status = wait_text(page, ".pw-status", r"map \d+ done", 600)
            shown = time.perf_counter() - t0
            m = re.search(r"in ([\d.]+) s, first pass ([\d.]+) s", status)
            rows.append((f"{args.grid} x {args.grid} map, page load to 'done' in the browser",
                         f"{shown:.2f} s", "<= 10 s", f"server: {m.group(1)} s" if m else status))
            rows.append(("click while the map is computing: click to drawn orbit", f"{t_busy:.2f} s",
                         "page responsive", "map still computing after it: " + str(still)
                         + ", server " + re.search(r"computed in ([\d.]+) s", busy).group(1) + " s"))
            rows.append(("first coarse pass (8 x 8), server status", f"{m.group(2)} s" if m else "?",
                         "<= 1 s", ""))
            times = []
            for k in range(args.clicks):
                B = 0.05 + (k + 0.5) * 9.95 / args.clicks
                A = 0.2 + 1.6 * k / max(1, args.clicks - 1)
                t0 = time.perf_counter()
                click_cell(page, B, A)
                try:
                    summary = wait_text(page, ".pw-orbit", orbit_at(B, A, args.grid), 60)
                except AssertionError:
                    print(f"click {k}: A={A:.3f} B={B:.3f}: no orbit in 60 s")
                    continue
                times.append(time.perf_counter() - t0)
                srv = re.search(r"computed in ([\d.]+) s", summary).group(1)
                print(f"click {k}: A={A:.3f} B={B:.3f}: {times[-1]:.3f} s (server {srv} s)")
                page.wait_for_timeout(300)
            if args.screenshot:
                click_cell(page, 5.0, 1.0)     # (the clicks above end at A = 1.8)
                wait_text(page, ".pw-orbit", orbit_at(5.0, 1.0, args.grid), 60)
                page.wait_for_timeout(1000)
                page.screenshot(path=args.screenshot, full_page=True)
            rows.append((f"click to drawn trajectory ({args.clicks} cells, t_end 2000)",
                         f"median {sorted(times)[len(times) // 2]:.3f} s, max {max(times):.3f} s",
                         "<= 0.5 s", ""))
            ctx.close()
    finally:
        proc.send_signal(signal.SIGINT)
        proc.wait(60)
    first, total = engine_map(args.grid)
    rows.append((f"{args.grid} x {args.grid} map, MapJob alone (no server)", f"{total:.2f} s",
                 "", f"first pass {first:.2f} s"))
    print(uptime())
    print("| measure | result | target | note |\n|---|---|---|---|")
    for r in rows:
        print("| " + " | ".join(r) + " |")


if __name__ == "__main__":
    main()
