"""What the explorer's page costs the browser (issue 12): Chromium's own work per page load, and
the 64 x 64 map from page load to "done" with nothing else happening (bench_explore.py clicks a
cell while the map is computed).

For each load: wall seconds to the status "done", the browser's CPU seconds (all Chromium
processes, /proc), and Chromium's DevTools metrics (TaskDuration, ScriptDuration,
RecalcStyleDuration, RecalcStyleCount: the main thread's work while loading and drawing).

    PYTHONPATH=src python benchmarks/bench_explore_page.py [--loads 3] [--grid 64]

Chromium at /usr/bin/chromium, playwright installed, kernels compiled once beforehand. Prints
``uptime`` before and after: the machine may be shared.
"""

from __future__ import annotations

import argparse
import os
import re
import signal
import sys
import time
from pathlib import Path

sys.path.insert(0, str(Path(__file__).resolve().parent))
from bench_explore import GRID, launch_browser, start_server, uptime  # noqa: E402

METRICS = ("TaskDuration", "ScriptDuration", "RecalcStyleDuration", "RecalcStyleCount")


def chromium_cpu_s() -> float:
    """User + system CPU seconds of every running Chromium process."""
    from test_explore_browser import cpu_seconds

    total = 0.0
    for pid in filter(str.isdigit, os.listdir("/proc")):
        try:
            if "chrom" in Path(f"/proc/{pid}/cmdline").read_text():
                total += cpu_seconds(pid)
        except OSError:       # the process ended meanwhile
            continue
    return total


def main() -> None:
    ap = argparse.ArgumentParser()
    ap.add_argument("--loads", type=int, default=3)
    ap.add_argument("--grid", type=int, default=64)
    args = ap.parse_args()
    from playwright.sync_api import sync_playwright
    from test_explore_browser import wait_text

    print(uptime())
    proc, url, _, _ = start_server()
    rows = []
    try:
        with sync_playwright() as pw:
            ctx = launch_browser(pw)
            page = ctx.new_page()
            cdp = ctx.new_cdp_session(page)
            cdp.send("Performance.enable")
            for res in [5] * args.loads + [args.grid] * args.loads:
                page.goto("about:blank")
                m0 = {m["name"]: m["value"] for m in cdp.send("Performance.getMetrics")["metrics"]}
                c0, t0 = chromium_cpu_s(), time.perf_counter()
                page.goto(url + f"?resolution={res}&" + GRID, wait_until="domcontentloaded")
                status = wait_text(page, ".pw-status", r"map \d+ done", 600)
                wall = time.perf_counter() - t0
                cpu = chromium_cpu_s() - c0
                m1 = {m["name"]: m["value"] for m in cdp.send("Performance.getMetrics")["metrics"]}
                server = re.search(r"in ([\d.]+) s", status)
                rows.append((f"{res} x {res}", f"{wall:.2f}", server.group(1) if server else "?",
                             f"{cpu:.2f}", *(f"{m1[k] - m0.get(k, 0):.3g}" for k in METRICS)))
            ctx.close()
    finally:
        proc.send_signal(signal.SIGINT)
        proc.wait(60)
    print(uptime())
    print("| map | page load to done (s) | server's map (s) | Chromium CPU (s) | "
          + " | ".join(METRICS) + " |")
    print("|---" * (4 + len(METRICS)) + "|")
    for r in rows:
        print("| " + " | ".join(r) + " |")


if __name__ == "__main__":
    main()
