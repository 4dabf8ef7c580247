"""The explore app's state logic, without a browser: the form, coarse-to-fine order,
cancellation, the kernel gate, store reading and the orbit of a cell."""

from __future__ import annotations

import shlex
import subprocess
import sys
import threading
import time

import numpy as np
import pytest

from pilotwave.analysis import Behavior
from pilotwave.explore import refine
from pilotwave.explore.jobs import (MIN_CHUNK, CancelToken, KernelGate, MapJob, MapRunner,
                                    next_chunk_size)
from pilotwave.explore.request import DEFAULTS, MAX_RESOLUTION, parse_form
from pilotwave.sweep import make_spec, run_sweep

SMALL = dict(DEFAULTS, x_axis="B", x_min="1", x_max="9", y_axis="A", y_min="0", y_max="2",
             resolution="5", t_end="60")


# -- the form -----------------------------------------------------------------------------

@pytest.mark.parametrize("field,value,where", [
    ("x_min", "", "x_min"), ("x_min", "nan", "x_min"), ("y_max", "inf", "y_max"),
    ("x_max", "0.5", "x_max"),          # min > max
    ("x_max", "1", "x_max"),            # empty range (min == max)
    ("resolution", "0", "resolution"), ("resolution", str(MAX_RESOLUTION + 1), "resolution"),
    ("resolution", "2.5", "resolution"), ("sigma", "abc", "sigma"), ("sigma", "-1", "sigma"),
    ("t_end", "0", "t_end"), ("y_axis", "B", "y_axis"),
])
def test_bad_field_is_named_and_nothing_is_requested(field, value, where):
    req, errors = parse_form(dict(SMALL, **{field: value}))
    assert req is None
    assert set(errors) == {where}, errors
    assert errors[where]


@pytest.mark.parametrize("modes", ["0", "257", "x"])
def test_bad_multimode_modes(modes):
    req, errors = parse_form(dict(SMALL, model="multimode", modes=modes))
    assert req is None and set(errors) == {"modes"}


def test_a_swept_quantity_needs_no_fixed_value():
    req, errors = parse_form(dict(SMALL, A="", B="nan"))     # both on the axes: ignored
    assert errors == {} and "A" not in req.fixed and "B" not in req.fixed


def test_sweep_command_is_the_same_sweep():
    """The command shown on the page, parsed the way `pilotwave sweep` parses it, is the
    request's sweep (same canonical JSON, hence the same store)."""
    req, _ = parse_form(dict(SMALL, model="multimode", wave="bessel", modes="8"))
    args = shlex.split(req.sweep_command("x.zarr"))[2:]
    vary = [args[i + 1] for i, a in enumerate(args) if a == "--vary"]
    opts = {args[i][2:]: args[i + 1] for i in range(len(args) - 1)
            if args[i].startswith("--") and args[i] != "--vary" and not args[i - 1] == "--vary"}
    from pilotwave.cli.options import early_exit_choice, model_spec

    model = model_spec(opts["model"], opts.get("wave"), int(opts["modes"]), None)
    early_exit = early_exit_choice(False if "--no-early-exit" in args else None)
    spec = make_spec(vary, model=model, ic=opts["ic"], t_end=float(opts["t-end"]),
                     preset=opts["preset"], early_exit=early_exit,
                     **{k: float(opts[k]) for k in ("sigma", "r")})
    assert spec.to_json() == req.spec().to_json()


# -- coarse to fine -------------------------------------------------------------------------

@pytest.mark.parametrize("shape", [(1, 1), (5, 5), (16, 16), (17, 40), (64, 64), (256, 256)])
def test_levels_cover_every_cell_once_coarse_first(shape):
    lv = refine.levels(shape)
    cells = np.concatenate([c for _, c in lv])
    assert np.array_equal(np.sort(cells), np.arange(np.prod(shape)))
    strides = [s for s, _ in lv]
    assert strides[-1] == 1 and strides == sorted(strides, reverse=True)
    first = lv[0][1]
    assert first.size <= max(refine.COARSE, 1) ** 2 * 4   # about COARSE x COARSE first
    if max(shape) >= 2 * refine.COARSE:
        assert lv[0][0] > 1


def test_fill_shows_the_block_corner_until_computed():
    vals = np.arange(16.0).reshape(4, 4)
    done = np.zeros((4, 4), bool)
    done[::2, ::2] = True
    shown = refine.fill(np.where(done, vals, np.nan), done, 2)
    assert shown[1, 1] == vals[0, 0] and shown[3, 2] == vals[2, 2]
    done[1, 1] = True
    shown = refine.fill(np.where(done, vals, np.nan), done, 2)
    assert shown[1, 1] == vals[1, 1] and shown[1, 0] == vals[0, 0]


def test_chunk_size_follows_the_rate():
    assert next_chunk_size(32, 32, 0.01, 0.25) == 64                 # grows at most 2x
    assert next_chunk_size(512, 512, 1.0, 0.25) == 128               # too slow: shrinks
    assert next_chunk_size(32, 32, 10.0, 0.25) == MIN_CHUNK


# -- jobs with a stand-in kernel ------------------------------------------------------------

def fake_evaluate(points, config, kernel="auto", delay=0.0, lyapunov_pass="auto"):
    """A stand-in kernel taking ``delay`` seconds per point."""
    n = len(points["A"])
    time.sleep(delay * n)
    beh = (points["A"] > 1.0).astype(float) + (points["B"] > 5.0)
    out = {k: np.zeros(n) for k in ("flags", "mean_velocity", "lyapunov", "period",
                                    "maxima_per_period", "wavelengths_per_period", "status",
                                    "lyapunov_computed", "steps_accepted", "steps_rejected")}
    out["behavior"] = beh
    out["sample_mean_velocity_run"] = points["A"] * points["B"]
    return out


def small_spec(n=32):
    return make_spec([f"B=1:9:{n}", f"A=0:2:{n}"], sigma=8, r=15, t_end=60.0)


def test_progressive_snapshots_end_in_the_full_grid():
    spec = small_spec()
    snaps = []
    job = MapJob(1, spec, lambda s: snaps.append((s.n_done, s.stride, s.shown("behavior").copy())),
                 evaluate=fake_evaluate)
    final = job.run()
    assert final.finished and final.done.all() and final.stride == 1
    n_done = [n for n, _, _ in snaps]
    assert n_done == sorted(n_done) and n_done[-1] == spec.size
    # a complete coarse level (here the 16 x 16 one) is drawn over the whole map
    first = next(s for s in snaps if s[1] == 2)
    assert first[0] == 16 * 16 and np.isfinite(first[2]).all()
    pts = spec.points((slice(None), slice(None)))
    ref = fake_evaluate(pts, spec.config)["behavior"].reshape(spec.shape)
    assert np.array_equal(final.values["behavior"], ref)


def test_cancel_stops_within_a_chunk_and_the_next_job_runs():
    spec = small_spec(64)
    published = []
    lock = threading.Lock()

    errors = []

    def publish(s):
        with lock:
            published.append((s.job, s.n_done, s.cancelled, s.finished))
            errors.append(s.error)

    # 1 ms per point: the 4,096 cells take ~4 s, chunks settle at ~250 points
    runner = MapRunner(publish, evaluate=lambda p, c, **kw: fake_evaluate(p, c, delay=1e-3))
    runner.submit(spec)
    time.sleep(0.5)
    runner.submit(small_spec(8))
    assert runner.wait(30)
    first = [p for p in published if p[0] == 1]
    second = [p for p in published if p[0] == 2]
    assert first[-1][2] and first[-1][1] < spec.size, (first[-3:], errors)   # cancelled
    assert second[-1][3] and second[-1][1] == 64              # the new map completed
    # nothing of job 1 was published after job 2 started
    assert published.index(second[0]) > published.index(first[-1])


def test_gate_lets_urgent_work_go_first():
    gate = KernelGate()
    order = []
    release = threading.Event()

    def hold():
        with gate.background():
            release.wait(5)

    t = threading.Thread(target=hold)
    t.start()
    time.sleep(0.05)

    def run(kind):
        with getattr(gate, kind)():
            order.append(kind)

    bg = threading.Thread(target=run, args=("background",))
    bg.start()
    time.sleep(0.05)
    ur = threading.Thread(target=run, args=("urgent",))
    ur.start()
    time.sleep(0.05)
    release.set()
    for th in (t, bg, ur):
        th.join(5)
    assert order == ["urgent", "background"]


def test_cancel_token():
    t = CancelToken()
    assert not t.cancelled
    t.cancel()
    assert t.cancelled


# -- the real kernel ----------------------------------------------------------------------

def test_map_job_equals_the_sweep_engine():
    """Computed coarse to fine in small chunks, the map is the sweep of the same grid."""
    spec = make_spec(["B=1:9:5", "A=0:2:5"], sigma=8, r=15, t_end=60.0, preset="paper")
    job = MapJob(1, spec, lambda s: None, chunk_seconds=1e-6)     # smallest chunks
    final = job.run()
    ds = run_sweep(spec, None, progress=False)
    for n in ("behavior", "lyapunov", "period", "sample_mean_velocity_run"):
        np.testing.assert_array_equal(final.values[n], ds[n].values.astype(float))


def test_orbit_of_the_paper_cell():
    """(A, B, sigma, r) = (1, 5, 8, 15), paper Fig. 3(d): back-and-forth, period ~3.38."""
    from pilotwave.explore.orbit import compute_orbit

    cfg = make_spec(["A=1:1:1"], B=5, sigma=8, r=15, preset="paper").config
    o = compute_orbit({"A": 1.0, "B": 5.0, "sigma": 8.0, "r": 15.0}, cfg)
    assert o.behavior == "back_and_forth"
    assert o.features["period"] == pytest.approx(3.38, abs=0.02)
    assert any("periodic" in r for r in o.reasons)
    assert o.samples.shape == (o.time.size, 4) and o.time[-1] == pytest.approx(2000.0)
    xs, h = o.wave(o.time.size - 1)
    # h(x_d) from the state: (r - Z)/r at x = x_d (paper's definition of Z)
    k = o.time.size - 1
    assert np.interp(o.samples[k, 0], xs, h) == pytest.approx(
        (15.0 - o.samples[k, 3]) / 15.0, abs=1e-3)


# -- stores ---------------------------------------------------------------------------------

def test_store_map_and_spec_round_trip(tmp_path):
    from pilotwave.explore.stored import StoredMap

    spec = make_spec(["B=1:9:3", "A=0:2:4", "sigma=6,8"], r=15, t_end=60.0, preset="paper")
    path = tmp_path / "s.zarr"
    ds = run_sweep(spec, path, progress=False, chunk_size=8)
    st = StoredMap.open(path)
    assert st.spec.to_json() == spec.to_json()
    assert (st.x, st.y, st.third) == ("B", "A", "sigma")
    for k in range(2):
        arr = st.slice(k)["behavior"]
        ref = ds["behavior"].isel(sigma=k).transpose("B", "A").values
        np.testing.assert_array_equal(arr, ref.astype(float))
    assert st.point(2, 1, 1) == {"r": 15.0, "B": 9.0, "A": 2.0 / 3.0, "sigma": 8.0}
    assert st.progress() == (3, 3)


def test_incomplete_store_shows_what_is_done(tmp_path, monkeypatch):
    from pilotwave.explore.stored import StoredMap
    from pilotwave.sweep import SweepInterrupted
    from storecheck import interrupt_after_chunks

    spec = make_spec(["B=1:9:4", "A=0:2:4"], sigma=8, r=15, t_end=60.0, preset="paper")
    path = tmp_path / "part.zarr"
    interrupt_after_chunks(monkeypatch, 2)
    with pytest.raises(SweepInterrupted):
        run_sweep(spec, path, progress=False, chunk_size=4)
    st = StoredMap.open(path)
    assert st.progress() == (2, 4)
    beh = st.slice(0)["behavior"]
    assert np.isfinite(beh).sum() == 8 and np.isnan(beh).sum() == 8
    assert st.spec.to_json() == spec.to_json()


def test_not_a_store_is_the_cli_one_line_error(tmp_path):
    bad = tmp_path / "x.zarr"
    bad.mkdir()
    (bad / "junk.txt").write_text("x")
    r = subprocess.run([sys.executable, "-m", "pilotwave", "explore", str(bad)],
                       capture_output=True, text=True, timeout=120)
    assert r.returncode == 2
    assert r.stderr.count("\n") == 1 and "store" in r.stderr and "Traceback" not in r.stderr


def test_png_dataset_draws_as_a_paper_map():
    """The page's map (NaN where not computed) drawn by pilotwave.plot, classes unchanged."""
    from pilotwave.explore.export import map_dataset
    from pilotwave.plot import behavior_map
    from pilotwave.plot.maps import behavior_codes

    beh = np.array([[0.0, 1.0, np.nan], [2.0, 3.0, 1.0]])
    vals = {"behavior": beh, "speed": np.abs(beh), "lyapunov": beh * 0, "period": beh}
    ds = map_dataset("B", "A", np.array([1.0, 2.0]), np.array([0.0, 0.5, 1.0]), vals,
                     {"sigma": 8.0, "r": 15.0, "model": "full", "initial_condition": "stationary"})
    codes = behavior_codes(ds["behavior"])
    assert codes.mask.tolist() == np.isnan(beh).tolist()
    fig = behavior_map(ds)
    assert fig.axes[0].get_xlabel() == "$B$" and "sigma" in fig.axes[0].get_title()


def test_loopback_hosts_and_urls():
    from pilotwave.explore.server import free_port, is_loopback, url_of

    assert is_loopback("127.0.0.1") and is_loopback("::1") and is_loopback("localhost")
    assert not is_loopback("0.0.0.0") and not is_loopback("192.168.1.4")
    assert url_of("::1", 5006) == "http://[::1]:5006/"
    assert 0 < free_port("127.0.0.1") < 65536


def test_bad_port_is_a_one_line_error():
    r = subprocess.run([sys.executable, "-m", "pilotwave", "explore", "--port", "70000"],
                       capture_output=True, text=True, timeout=120)
    assert r.returncode == 2 and r.stderr.startswith("pilotwave: error: port")


def test_overlays_follow_the_closed_forms():
    """r = r_c (eq. 5) on an (A, B) map is the hyperbola AB = (r - 1)(sigma + 1)/sigma; on an
    X0 map the free walker's X0 = +-sqrt(r - 1)."""
    from pilotwave.explore.figures import overlay_lines

    out = overlay_lines("B", "A", {"sigma": 8.0, "r": 15.0}, "full", "stationary",
                        (0.05, 10.0), (0.0, 2.0))
    assert out["label"] == ["r = r_c"]
    B, A = np.array(out["xs"][0]), np.array(out["ys"][0])
    np.testing.assert_allclose(A * B, 14.0 * 9.0 / 8.0, rtol=1e-12)
    walker = overlay_lines("B", "A", {"sigma": 8.0, "r": 15.0}, "full", "walker",
                           (0.05, 10.0), (0.0, 2.0))   # as the paper's Fig. 6(b): r_c drawn too
    np.testing.assert_allclose(np.array(walker["xs"][0]) * np.array(walker["ys"][0]),
                               14.0 * 9.0 / 8.0, rtol=1e-12)
    assert overlay_lines("B", "A", {"sigma": 8.0, "r": 15.0}, "lowmemory", "stationary",
                         (0.05, 10.0), (0.0, 2.0))["xs"] == []      # eq. 5 is the full model's
    out = overlay_lines("x0", "X0", {"sigma": 8.0, "r": 10.0, "A": 1.0, "B": 5.0}, "full",
                        "custom", (0.0, 1.0), (-5.0, 5.0))
    assert sorted(ys[0] for ys in out["ys"]) == [-3.0, 3.0]


def test_a_redraw_of_the_same_grid_sends_only_the_values():
    from pilotwave.explore.figures import (HOVERED, IMAGE_GEOMETRY, empty_image, image_data,
                                           same_geometry)

    xc, yc = np.linspace(0.0, 1.0, 4), np.linspace(2.0, 3.0, 3)
    vals = {n: np.zeros((4, 3)) for n in HOVERED}
    first = image_data(vals["behavior"], vals, xc, yc)
    later = image_data(vals["behavior"] + 1.0, {n: v + 1.0 for n, v in vals.items()}, xc, yc)
    assert set(IMAGE_GEOMETRY) < set(first) and same_geometry(first, later)
    assert not same_geometry(empty_image(), first)      # a new job's first snapshot: all of it
    assert not same_geometry(first, image_data(vals["behavior"], vals, xc, yc + 0.5))
    wider = {n: np.zeros((5, 3)) for n in HOVERED}
    assert not same_geometry(first, image_data(wider["behavior"], wider, np.linspace(0, 1, 5), yc))


def test_a_stores_commands_reproduce_it(tmp_path):
    """The page's `pilotwave sweep` command of a store (built from its spec, options that
    differ from the defaults included) writes the same sweep; its `classify` command of a
    cell gives the stored class."""
    import json

    from pilotwave.explore.command import classify_command, sweep_command
    from pilotwave.explore.stored import StoredMap

    def cli(args):
        r = subprocess.run([sys.executable, "-m", "pilotwave", *args], capture_output=True,
                           text=True, timeout=600)
        assert r.returncode == 0, r.stderr
        return r.stdout

    first = tmp_path / "a.zarr"
    cli(["sweep", "--vary", "B=1:9:2", "--vary", "A=0.5:1.5:2", "--sigma", "8", "--r", "15",
         "--t-end", "40", "--dt-out", "0.05", "--window", "0.25", "--preset", "paper",
         "--rtol", "1e-4", "--no-lyapunov", "--store", str(first), "--json"])
    st = StoredMap.open(first)
    again = tmp_path / "b.zarr"
    command = sweep_command(st.spec, str(again))
    assert "--no-lyapunov" in command and "--rtol 0.0001" in command
    cli(shlex.split(command)[1:] + ["--json"])
    assert StoredMap.open(again).ds.attrs["spec"] == st.ds.attrs["spec"]
    point = st.point(1, 0)
    out = json.loads(cli(shlex.split(classify_command(st.spec.config, point))[1:]))
    assert out["behavior"] == Behavior(int(st.slice(0)["behavior"][1, 0])).name


def test_missing_panel_is_a_one_line_error():
    code = ("import sys; sys.modules['panel'] = None\n"
            "from pilotwave.cli import main; main(['explore'])")
    r = subprocess.run([sys.executable, "-c", code], capture_output=True, text=True, timeout=120)
    assert r.returncode == 2
    assert r.stderr == "pilotwave: error: explore needs Panel: pip install \"pilotwave[explore]\"\n"


def test_snapshots_are_drawn_latest_only_and_throttled():
    """The page draws a map's first snapshot, the first of each completed level and its last at
    once, others at most once per redraw_s and only the latest; a snapshot that comes too soon
    is drawn by a timer."""
    from pilotwave.explore.snapshots import LatestSnapshot

    class Doc:
        def __init__(self):
            self.ticks, self.timers = [], []

        def add_next_tick_callback(self, cb):
            self.ticks.append(cb)

        def add_timeout_callback(self, cb, ms):
            self.timers.append((cb, ms))

        def run_ticks(self):
            ticks, self.ticks = self.ticks, []
            for cb in ticks:
                cb()

    doc, drawn = Doc(), []
    box = LatestSnapshot(doc, lambda d: drawn.append(d["n"]) or True, redraw_s=60.0)
    box.put({"job": 1, "level": 4, "last": False, "n": 1})
    doc.run_ticks()
    assert drawn == [1]                                   # a new job's first snapshot: at once
    box.put({"job": 1, "level": 4, "last": False, "n": 2})
    box.put({"job": 1, "level": 4, "last": False, "n": 3})
    doc.run_ticks()
    assert drawn == [1] and len(doc.timers) == 1          # too soon: one timer, nothing drawn
    assert 0 < doc.timers[0][1] <= 60_000
    box._last_draw -= 61.0                                # the timer fires when redraw_s is up
    doc.timers.pop()[0]()
    assert drawn == [1, 3]                                # only the latest
    box.put({"job": 1, "level": 2, "last": False, "n": 30})
    doc.run_ticks()
    assert drawn == [1, 3, 30] and not doc.timers         # a level completed: at once
    box.put({"job": 1, "level": 2, "last": False, "n": 31})
    doc.run_ticks()
    assert drawn == [1, 3, 30] and len(doc.timers) == 1   # the same level again: throttled
    doc.timers.pop()
    box.put({"job": 1, "level": 4, "last": True, "n": 4})
    doc.run_ticks()
    assert drawn == [1, 3, 30, 4]                         # the last snapshot: at once
    box.put({"job": 2, "level": 4, "last": False, "n": 5})
    doc.run_ticks()
    assert drawn == [1, 3, 30, 4, 5]                      # a new job: at once
    skipped = LatestSnapshot(doc, lambda d: False, redraw_s=60.0)
    skipped.put({"job": 3, "level": 4, "last": False, "n": 6})
    doc.run_ticks()
    skipped.put({"job": 3, "level": 4, "last": False, "n": 7})   # nothing drawn: no throttle yet
    doc.run_ticks()
    assert not doc.timers
    held, drawn = LatestSnapshot(doc, lambda d: drawn.append(d["n"]) or True, held=True), []
    for n in (8, 9):                                      # computed before the page has loaded
        held.put({"job": 1, "level": 4, "last": n == 9, "n": n})
        doc.run_ticks()
    assert drawn == [] and not doc.timers
    held.release()
    assert drawn == [9]                                   # the page loaded: the latest at once
