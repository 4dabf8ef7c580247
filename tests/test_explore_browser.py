"""`pilotwave explore` in a real browser: Debian's Chromium, headless, driven by Playwright.

The server runs as the user runs it (``python -m pilotwave explore``, loopback, a free port)
and is stopped with Ctrl-C (SIGINT), which must end it cleanly. The page is loaded with a small
grid in its query string; the checks are the paper's: at (A, B, sigma, r) = (1, 5, 8, 15)
(Fig. 3(d)) the orbit is back-and-forth with period ~3.38, at sigma = 20 the cell is runaway.
Both hold from t_end = 300 on at the paper preset (measured: period 3.3774 at t_end 300, 500,
1000; 3.3775 at 2000; sigma = 20 runaway with 3 wavelengths per period at all four), so the
test runs t_end = 500 (a margin) on a 5 x 5 map.
"""

from __future__ import annotations

import os
import re
import shlex
import shutil
import signal
import subprocess
import sys
import time
from pathlib import Path

import numpy as np
import pytest

pytestmark = pytest.mark.browser

CHROMIUM = os.environ.get("PILOTWAVE_CHROMIUM", "/usr/bin/chromium")
CHROMIUM_ARGS = ["--headless", "--no-sandbox", "--disable-gpu", "--disable-quic", "--no-first-run",
                 "--disable-background-networking", "--disable-component-update", "--disable-sync"]
# the first map may include compiling the kernels (~70 s each on a loaded 2-core machine)
FIRST_MAP_S = 900
STEP_S = 300
# 5 x 5 cells with (A, B) = (1, 5) at the centre
SMALL = "x_axis=B&x_min=1&x_max=9&y_axis=A&y_min=0&y_max=2&resolution=5&sigma=8&r=15&t_end=500&preset=paper"
SCREENSHOT_ENV = "PILOTWAVE_EXPLORE_SCREENSHOT"   # also write the screenshot there (docs)


def have_browser() -> bool:
    try:
        import playwright  # noqa: F401
    except ImportError:
        return False
    return Path(CHROMIUM).exists()


needs_browser = pytest.mark.skipif(not have_browser(), reason=f"needs playwright and {CHROMIUM}")


def same_pilotwave_env() -> dict[str, str]:
    """The environment for a subprocess that imports the pilotwave this test imports (and so
    shares its compiled-kernel cache)."""
    import pilotwave

    env = dict(os.environ)
    env["PYTHONPATH"] = os.pathsep.join([str(Path(pilotwave.__file__).resolve().parents[1]),
                                         env.get("PYTHONPATH", "")])
    return env


def with_server_log(server: "Server", exc: BaseException) -> AssertionError:
    """Stop the server after a failed check; the failure, with the server's stderr (compile
    notices, tracebacks) and the time, so that a failure in CI says what the server did."""
    try:
        rc, out, err = server.stop()
    except Exception as stop_exc:  # noqa: BLE001 - report the original failure anyway
        rc, err = None, f"(server did not stop: {stop_exc!r})"
    return AssertionError(f"{type(exc).__name__}: {exc}\n--- server exit {rc}, stderr "
                          f"(last 4000 characters), {time.strftime('%H:%M:%S')} ---\n{err[-4000:]}")


class Server:
    def __init__(self, *args: str) -> None:
        env = same_pilotwave_env()
        self.proc = subprocess.Popen([sys.executable, "-m", "pilotwave", "explore", *args],
                                     stdout=subprocess.PIPE, stderr=subprocess.PIPE, text=True,
                                     env=env)
        line = self.proc.stdout.readline()
        m = re.search(r"(http://127\.0\.0\.1:\d+/)", line)
        if not m:
            self.proc.kill()
            raise AssertionError(f"no URL printed: {line!r} {self.proc.stderr.read()}")
        self.url = m.group(1)

    def stop(self) -> tuple[int, str, str]:
        """Ctrl-C, as a user stops it."""
        self.proc.send_signal(signal.SIGINT)
        out, err = self.proc.communicate(timeout=60)
        return self.proc.returncode, out, err


@pytest.fixture
def browser(tmp_path):
    from playwright.sync_api import sync_playwright

    with sync_playwright() as pw:
        ctx = pw.chromium.launch_persistent_context(
            str(tmp_path / "chromium-profile"), executable_path=CHROMIUM, args=CHROMIUM_ARGS,
            headless=True, viewport={"width": 1500, "height": 1000})
        try:
            yield ctx
        finally:
            ctx.close()


def inner(css: str) -> str:
    """The selector of a text pane's content (``view.text`` wraps it in ``.pw-text``) or of
    an element of that content."""
    return css if css.startswith((".pw-class", ".pw-period", ".pw-map-class")) else \
        f"{css} .pw-text"


def text(page, css: str) -> str:
    return page.locator(inner(css)).first.inner_text()


def wait_text(page, css: str, pattern: str, timeout_s: float) -> str:
    """Wait until the element's text matches ``pattern``; return the text. A map status that
    says "failed" ends the wait at once (with the page's message)."""
    deadline = time.monotonic() + timeout_s
    last = ""
    while time.monotonic() < deadline:
        loc = page.locator(inner(css))
        if loc.count():
            last = loc.first.inner_text()
            if re.search(pattern, last):
                return last
            if css == ".pw-status" and "failed" in last:
                raise AssertionError(f"the map failed: {last!r}")
        page.wait_for_timeout(200)
    raise AssertionError(f"{css}: {pattern!r} not seen in {timeout_s} s; last text {last!r}")


def click_cell(page, x: float, y: float) -> None:
    """Click the map at data coordinates (x, y), located through Bokeh's own view of the plot
    (its frame's pixel box and the axis ranges)."""
    box = page.evaluate("""() => {
        const doc = Bokeh.documents[0];
        const fig = doc.get_model_by_name('map');
        const view = Bokeh.index.find_one(fig);
        const r = view.canvas_view.el.getBoundingClientRect();
        const f = view.frame.bbox;
        return {left: r.left + f.x0, top: r.top + f.y0, width: f.x1 - f.x0, height: f.y1 - f.y0,
                x0: fig.x_range.start, x1: fig.x_range.end, y0: fig.y_range.start,
                y1: fig.y_range.end};
    }""")
    px = box["left"] + (x - box["x0"]) / (box["x1"] - box["x0"]) * box["width"]
    py = box["top"] + (box["y1"] - y) / (box["y1"] - box["y0"]) * box["height"]
    page.mouse.click(px, py)


def shown_classes(page) -> np.ndarray:
    """The class codes the page's map image holds (rows = vertical axis)."""
    data = page.evaluate("""() => {
        const r = Bokeh.documents[0].get_model_by_name('map-image');
        const img = r.data_source.data.behavior[0];
        return {values: Array.from(img, v => Number.isFinite(v) ? v : -1),
                shape: img.shape ?? null};
    }""")
    return np.array(data["values"], dtype=float)


@needs_browser
def test_live_map_click_and_recompute(browser, tmp_path):
    server = Server()
    try:
        page = browser.new_page()
        page.goto(server.url + "?" + SMALL, wait_until="domcontentloaded", timeout=120_000)
        wait_text(page, ".pw-status", r"map \d+ done", FIRST_MAP_S)
        assert "counts:" in text(page, ".pw-counts")

        t0 = time.monotonic()
        click_cell(page, 5.0, 1.0)
        summary = wait_text(page, ".pw-orbit", r"back_and_forth|runaway|stationary|irregular",
                            STEP_S)
        click_s = time.monotonic() - t0
        assert "A = 1" in summary and "B = 5" in summary and "sigma = 8" in summary
        assert text(page, ".pw-class") == "back_and_forth"
        assert float(text(page, ".pw-period")) == pytest.approx(3.38, abs=0.02)
        assert text(page, ".pw-map-class") == "back_and_forth"
        print(f"click to drawn orbit: {click_s:.2f} s")

        # sigma = 20: the map is recomputed and the same cell is runaway
        sigma = page.locator(".pw-field-sigma input")
        sigma.fill("20")
        sigma.press("Enter")
        wait_text(page, ".pw-status", r"map 2 done", STEP_S)
        wait_text(page, ".pw-orbit", r"sigma = 20", STEP_S)
        assert text(page, ".pw-class") == "runaway"
        assert text(page, ".pw-map-class") == "runaway"
        assert "--sigma 20.0" in text(page, ".pw-commands")

        # bad input: a message beside the field, nothing computed, the server lives on
        res = page.locator(".pw-field-resolution input")
        res.fill("0")
        res.press("Enter")
        wait_text(page, ".pw-error-resolution", r"whole number from 1 to 256", 30)
        assert "not computed" in text(page, ".pw-status")
        x_max = page.locator(".pw-field-x_max input")
        res.fill("5")
        res.press("Enter")
        x_max.fill("nan")
        x_max.press("Enter")
        wait_text(page, ".pw-error-x_max", r"not a finite number", 30)
        x_max.fill("9")
        x_max.press("Enter")
        wait_text(page, ".pw-status", r"map \d+ done", STEP_S)

        # leave with something: a store through the sweep engine, identical to the store of
        # the `pilotwave sweep` command the page shows; the figure as a PNG
        saved = tmp_path / "page.zarr"
        path = page.locator(".pw-store-path input")
        path.fill(str(saved))
        path.press("Enter")
        page.locator(".pw-save-store button").click()
        wait_text(page, ".pw-save-msg", r"saved", STEP_S)
        command = text(page, ".pw-commands").splitlines()[1]
        assert command.startswith("pilotwave sweep ")
        cli = tmp_path / "cli.zarr"
        args = shlex.split(command)[2:]
        args[args.index("--store") + 1] = str(cli)
        subprocess.run([sys.executable, "-m", "pilotwave", "sweep", *args], check=True,
                       capture_output=True, env=same_pilotwave_env(), timeout=STEP_S)
        from pilotwave.sweep import open_store

        a, b = open_store(saved), open_store(cli)
        assert a.attrs["spec"] == b.attrs["spec"]
        for name in a.data_vars:
            np.testing.assert_array_equal(a[name].values, b[name].values)
        with page.expect_download(timeout=STEP_S * 1000) as dl:
            page.locator(".pw-png button").click()
        png = tmp_path / "map.png"
        dl.value.save_as(str(png))
        assert png.read_bytes()[:8] == b"\x89PNG\r\n\x1a\n"

        shot = tmp_path / "explore.png"
        page.screenshot(path=str(shot), full_page=True)
        assert shot.stat().st_size > 10_000
        if os.environ.get(SCREENSHOT_ENV):
            shutil.copy(shot, os.environ[SCREENSHOT_ENV])
    except BaseException as exc:
        raise with_server_log(server, exc) from exc
    rc, out, err = server.stop()
    assert rc == 0, err
    assert "stopped" in out and "Traceback" not in err


@needs_browser
def test_store_shows_its_classes(browser, tmp_path):
    store = tmp_path / "s.zarr"
    env = same_pilotwave_env()
    subprocess.run([sys.executable, "-m", "pilotwave", "sweep", "--vary", "B=1:9:4", "--vary",
                    "A=0.5:2:3", "--sigma", "8", "--r", "15", "--preset", "paper", "--store",
                    str(store), "--json"], check=True, capture_output=True, env=env, timeout=900)
    from pilotwave.analysis import Behavior
    from pilotwave.sweep import open_store

    ds = open_store(store)
    stored = ds["behavior"].transpose("A", "B").values.astype(float)   # rows = vertical (A)
    server = Server(str(store))
    try:
        page = browser.new_page()
        page.goto(server.url, wait_until="domcontentloaded", timeout=120_000)
        wait_text(page, ".pw-status", r"store .*complete", STEP_S)
        np.testing.assert_array_equal(shown_classes(page), stored.ravel())
        counts = text(page, ".pw-counts")
        for b in Behavior:
            n = int(np.count_nonzero(stored == b.value))
            assert (f"{b.name} {n}" in counts) == (n > 0), counts
        # a click recomputes that trajectory with the store's spec: the same class
        click_cell(page, float(ds.B.values[2]), float(ds.A.values[1]))
        wait_text(page, ".pw-orbit", r"sigma = 8", STEP_S)
        assert text(page, ".pw-class") == Behavior(int(stored[1, 2])).name
    except BaseException as exc:
        raise with_server_log(server, exc) from exc
    rc, out, err = server.stop()
    assert rc == 0, err


@needs_browser
@pytest.mark.parametrize("model, query", [
    ("lowmemory", "model=lowmemory"),
    ("multimode", "model=multimode&wave=bessel&modes=4"),
])
def test_other_models_map_and_click(browser, model, query):
    """The model picked in the form runs the map and the clicked orbit: the cell (A, B) =
    (1, 5) at sigma = 8, r = 15 reports the class that the Python API gives that model with the
    page's settings (t_end 500, paper preset), on the map and in the orbit panel."""
    from pilotwave.analysis import RunConfig, classify_point
    from pilotwave.model import InitialCondition, Params
    from pilotwave.model.multimode import multimode_model
    from pilotwave.solvers import resolve_settings

    m = multimode_model("bessel", modes=4) if model == "multimode" else model
    res = classify_point(Params(sigma=8.0, r=15.0, A=1.0, B=5.0), InitialCondition("stationary"),
                         RunConfig(model=m, t_end=500.0, settings=resolve_settings("paper")))
    expected = res["behavior"]   # runaway for both (the full model: back_and_forth)
    server = Server()
    try:
        page = browser.new_page()
        page.goto(server.url + "?" + SMALL + "&" + query, wait_until="domcontentloaded",
                  timeout=120_000)
        wait_text(page, ".pw-status", r"map \d+ done", FIRST_MAP_S)
        click_cell(page, 5.0, 1.0)
        wait_text(page, ".pw-orbit", r"sigma = 8", STEP_S)
        assert text(page, ".pw-class") == expected
        assert text(page, ".pw-map-class") == expected
        assert float(text(page, ".pw-period")) == pytest.approx(res["period"], rel=1e-3)
        assert f"--model {model}" in text(page, ".pw-commands")
    except BaseException as exc:
        raise with_server_log(server, exc) from exc
    rc, out, err = server.stop()
    assert rc == 0, err
    assert "Traceback" not in err


def cpu_seconds(pid: int | str) -> float:
    """User + system CPU seconds of process ``pid`` so far (/proc)."""
    fields = Path(f"/proc/{pid}/stat").read_text().rsplit(")", 1)[1].split()
    return (int(fields[11]) + int(fields[12])) / os.sysconf("SC_CLK_TCK")


@pytest.mark.skipif(not Path("/proc/self/stat").exists(), reason="reads /proc")
def test_a_request_that_never_becomes_a_page_stops_its_map():
    """The page's first map starts when the server builds the document (view.UNSEEN_S): a GET
    with no browser behind it (a probe) must not keep the cores busy with a 128 x 128 map."""
    import urllib.request

    from pilotwave.explore.view import UNSEEN_S

    server = Server()
    try:
        deadline = time.time() + FIRST_MAP_S     # the server's own warm-up (compiling, if cold)
        while time.time() < deadline:
            c0 = cpu_seconds(server.proc.pid)
            time.sleep(0.5)
            if cpu_seconds(server.proc.pid) - c0 < 0.05:
                break
        with urllib.request.urlopen(server.url + "?resolution=128", timeout=60) as r:
            assert r.status == 200
        time.sleep(2.0)
        c0 = cpu_seconds(server.proc.pid)
        time.sleep(1.0)
        busy = cpu_seconds(server.proc.pid) - c0
        assert busy > 0.5, "the map did not start with the document"
        time.sleep(UNSEEN_S)
        c0 = cpu_seconds(server.proc.pid)
        time.sleep(1.5)
        assert cpu_seconds(server.proc.pid) - c0 < 0.3, "the unseen page's map kept running"
    finally:
        code, _, err = server.stop()
    assert code == 0, err
