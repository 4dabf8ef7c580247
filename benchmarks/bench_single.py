"""Single-trajectory speed of the pilotwave kernel against scipy (issue 2, item 8).

One trajectory of eq. (3) to t = 2000 from the paper's stationary IC (pi/B, 0, 0, 0) at
(A, B, sigma, r) = (1, 5, 10, 10) and (1, 5, 20, 15), presets `paper` and `reference`,
through

* pilotwave, trajectory mode (samples every dt_out = 0.1, features, no Lyapunov) and with the
  Lyapunov exponent (variational equations),
* scipy ``solve_ivp`` RK45 and DOP853 at the same rtol/atol and max step, with the same output
  grid (``t_eval``), right-hand side as a plain Python function (the usual use),
* a plain scalar numba DP5 (this file: no dense output, features or compensation) as the
  machine calibration: the issue quotes ~190 ns per step for it "on this kind of machine", so
  the ratio pilotwave / plain is what to compare across machines;

then the batch mode (``simulation.run_batch``, features only, one trajectory per thread).
Everything runs in one process; numba is warmed up first and only integration is timed
(best of ``--repeat`` runs for numba, one run for scipy).

    /work/venv/bin/python benchmarks/bench_single.py [--repeat 5] [--quick] [--json FILE]

``--quick`` integrates to t = 200 instead of 2000 (a smoke test, not a benchmark).
"""

from __future__ import annotations

import argparse
import json
import math
import os
import platform
import sys
import time

import numba
import numpy as np
import scipy
from scipy.integrate import DOP853, RK45, solve_ivp

from pilotwave.model import FULL, InitialCondition, Params
from pilotwave.simulation import run_batch
from pilotwave.solvers import dopri5 as D
from pilotwave.solvers import layout as L
from pilotwave.solvers.options import options
from pilotwave.solvers.presets import max_step_for, resolve_settings

POINTS = [(1.0, 5.0, 10.0, 10.0), (1.0, 5.0, 20.0, 15.0)]   # (A, B, sigma, r)
PRESETS = ["paper", "reference"]
DT_OUT = 0.1


# ---------------------------------------------------------------- the calibration DP5

@numba.njit(cache=True, inline="always")
def _plain_rhs(y, p, o):
    s, r, A, B = p[0], p[1], p[2], p[3]
    o[0] = y[1]
    o[1] = s * (y[2] - y[1] + A * math.sin(B * y[0]))
    o[2] = -y[1] * y[3] + r * y[1] - y[2]
    o[3] = y[1] * y[2] - y[3]


@numba.njit(cache=True)
def plain_dp5(y, p, t_end, rtol, atol, h_max):
    """Textbook adaptive DP5 (Hairer's norm and PI controller), eq. (3) hard-wired, state only;
    returns the number of attempted steps."""
    n = 4
    k1 = np.empty(n); k2 = np.empty(n); k3 = np.empty(n); k4 = np.empty(n)
    k5 = np.empty(n); k6 = np.empty(n); k7 = np.empty(n); ys = np.empty(n); yn = np.empty(n)
    _plain_rhs(y, p, k1)
    h = min(1e-3, h_max)
    t = 0.0
    facold = 1e-4
    steps = 0
    while t < t_end:
        if t + h > t_end:
            h = t_end - t
        for i in range(n):
            ys[i] = y[i] + h * D.A21 * k1[i]
        _plain_rhs(ys, p, k2)
        for i in range(n):
            ys[i] = y[i] + h * (D.A31 * k1[i] + D.A32 * k2[i])
        _plain_rhs(ys, p, k3)
        for i in range(n):
            ys[i] = y[i] + h * (D.A41 * k1[i] + D.A42 * k2[i] + D.A43 * k3[i])
        _plain_rhs(ys, p, k4)
        for i in range(n):
            ys[i] = y[i] + h * (D.A51 * k1[i] + D.A52 * k2[i] + D.A53 * k3[i] + D.A54 * k4[i])
        _plain_rhs(ys, p, k5)
        for i in range(n):
            ys[i] = y[i] + h * (D.A61 * k1[i] + D.A62 * k2[i] + D.A63 * k3[i] + D.A64 * k4[i]
                                + D.A65 * k5[i])
        _plain_rhs(ys, p, k6)
        for i in range(n):
            yn[i] = y[i] + h * (D.B1 * k1[i] + D.B3 * k3[i] + D.B4 * k4[i] + D.B5 * k5[i]
                                + D.B6 * k6[i])
        _plain_rhs(yn, p, k7)
        err = 0.0
        for i in range(n):
            sk = atol + rtol * max(abs(y[i]), abs(yn[i]))
            e = h * (D.E1 * k1[i] + D.E3 * k3[i] + D.E4 * k4[i] + D.E5 * k5[i] + D.E6 * k6[i]
                     + D.E7 * k7[i])
            err += (e / sk) ** 2
        err = math.sqrt(err / n)
        steps += 1
        fac11 = err ** 0.17
        fac = max(0.1, min(5.0, fac11 / facold ** 0.04 / 0.9))
        if err <= 1.0:
            facold = max(err, 1e-4)
            t += h
            for i in range(n):
                y[i] = yn[i]
                k1[i] = k7[i]
            h = min(h / fac, h_max)
        else:
            h = h / min(5.0, fac11 / 0.9)
    return steps


# ---------------------------------------------------------------- scipy with step counting

def full_rhs_py(t, y, sigma, r, A, B):
    x, X, Y, Z = y
    return np.array([X, sigma * (Y - X + A * math.sin(B * x)), -X * Z + r * X - Y, X * Y - Z])


class CountingMixin:
    """Counts accepted steps and dense-output evaluations (DOP853's cost 3 extra calls)."""

    def __init__(self, *a, **kw):
        super().__init__(*a, **kw)
        self.accepted = 0
        self.dense_calls = 0

    def _step_impl(self):
        ok, msg = super()._step_impl()
        self.accepted += 1
        return ok, msg

    def _dense_output_impl(self):
        self.dense_calls += 1
        return super()._dense_output_impl()


class CountingRK45(CountingMixin, RK45):
    pass


class CountingDOP853(CountingMixin, DOP853):
    pass


_LAST_SOLVER: dict[str, object] = {}


def _remember(cls):
    class Remembering(cls):
        def __init__(self, *a, **kw):
            super().__init__(*a, **kw)
            _LAST_SOLVER["solver"] = self
    return Remembering


def run_scipy(method, y0, p, t_end, rtol, atol, h_max):
    """Time solve_ivp; returns (seconds, attempted steps, accepted steps, final state)."""
    cls = {"RK45": CountingRK45, "DOP853": CountingDOP853}[method]
    grid = np.arange(int(math.floor(t_end / DT_OUT * (1 + 1e-12))) + 1) * DT_OUT
    t0 = time.perf_counter()
    sol = solve_ivp(full_rhs_py, (0.0, t_end), y0, method=_remember(cls), rtol=rtol, atol=atol,
                    max_step=h_max, t_eval=grid, args=(p.sigma, p.r, p.A, p.B))
    elapsed = time.perf_counter() - t0
    s = _LAST_SOLVER["solver"]
    # nfev = 2 (f(t0) and the initial-step probe) + stages per attempt + dense extras
    stages = 6 if method == "RK45" else 12
    extra = 0 if method == "RK45" else 3 * s.dense_calls
    attempted = (sol.nfev - 2 - extra) / stages
    return elapsed, attempted, s.accepted, sol.y[:, -1]


# ---------------------------------------------------------------- pilotwave

def run_pilotwave(y0, p, t_end, settings, h_max, lyapunov, repeat):
    n = int(math.floor(t_end / DT_OUT * (1 + 1e-12))) + 1
    best = math.inf
    for _ in range(repeat):
        y = y0.copy()
        samples = np.empty((n, 4))
        feats = np.zeros(L.N_FEATURES)
        ring = np.full((64, 5), np.nan)
        t0 = time.perf_counter()
        D.integrate(FULL.rhs, FULL.jvp, y, FULL.pack(p), h_max,
                    options(t_end, 0.5 * t_end, settings.rtol, settings.atol, DT_OUT,
                            settings.max_steps, 0.0, lyapunov), samples, feats, ring)
        best = min(best, time.perf_counter() - t0)
    steps = feats[L.STEPS_ACCEPTED] + feats[L.STEPS_REJECTED]
    return best, steps, feats[L.STEPS_ACCEPTED], y


def run_plain(y0, p, t_end, settings, h_max, repeat):
    best = math.inf
    for _ in range(repeat):
        y = y0.copy()
        t0 = time.perf_counter()
        steps = plain_dp5(y, FULL.pack(p), t_end, settings.rtol, settings.atol, h_max)
        best = min(best, time.perf_counter() - t0)
    return best, steps


def run_batch_mode(points, t_end, preset, lyapunov, rows_per_point, repeat):
    s = resolve_settings(preset)
    P, Y0, H = [], [], []
    for (A, B, sigma, r) in points:
        p = Params(sigma, r, A, B)
        y0 = FULL.initial_state(p, InitialCondition("stationary"))
        for k in range(rows_per_point):
            P.append(FULL.pack(p))
            Y0.append(y0)
            H.append(max_step_for(FULL, p, y0, t_end, s))
    P, Y0, H = np.array(P), np.array(Y0), np.array(H)
    best = math.inf
    for _ in range(repeat):
        res = run_batch(FULL, P, Y0, H, t_end=t_end, t_window=0.5 * t_end, settings=s,
                        dt_out=DT_OUT, lyapunov=lyapunov)
        best = min(best, res.elapsed_s)
    steps = float(np.sum(res.features[:, L.STEPS_ACCEPTED] + res.features[:, L.STEPS_REJECTED]))
    return best, steps, len(P)


# ---------------------------------------------------------------- driver

def machine_info():
    model = "unknown"
    try:
        with open("/proc/cpuinfo") as fh:
            for line in fh:
                if line.startswith("model name"):
                    model = line.split(":", 1)[1].strip()
                    break
    except OSError:
        pass
    load = os.getloadavg() if hasattr(os, "getloadavg") else (math.nan,) * 3
    return {"nproc": os.cpu_count(), "cpu": model, "numba_threads": numba.get_num_threads(),
            "python": platform.python_version(), "numpy": np.__version__,
            "scipy": scipy.__version__, "numba": numba.__version__,
            "date": time.strftime("%Y-%m-%d %H:%M UTC", time.gmtime()),
            "loadavg_at_start": [round(x, 2) for x in load]}


def main(argv=None):
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--repeat", type=int, default=5, help="numba runs per case (best is kept)")
    ap.add_argument("--quick", action="store_true", help="t_end = 200 (smoke test)")
    ap.add_argument("--no-scipy", action="store_true", help="skip scipy (kernel work)")
    ap.add_argument("--json", help="also write the results to this JSON file")
    args = ap.parse_args(argv)
    t_end = 200.0 if args.quick else 2000.0

    info = machine_info()
    print("machine:", json.dumps(info))

    # warm-up: compile (or load from the cache) every kernel used below
    wp = Params(10.0, 10.0, 1.0, 5.0)
    wy = FULL.initial_state(wp, InitialCondition("stationary"))
    ws = resolve_settings("paper")
    for lyap in (False, True):
        run_pilotwave(wy, wp, 1.0, ws, 0.1, lyap, 1)
    run_plain(wy, wp, 1.0, ws, 0.1, 1)
    for lyap in (False, True):
        run_batch_mode(POINTS, 1.0, "paper", lyap, 1, 1)

    rows = []
    for (A, B, sigma, r) in POINTS:
        p = Params(sigma, r, A, B)
        y0 = FULL.initial_state(p, InitialCondition("stationary"))
        for preset in PRESETS:
            s = resolve_settings(preset)
            h_max = max_step_for(FULL, p, y0, t_end, s)
            row = {"point": [A, B, sigma, r], "preset": preset, "rtol": s.rtol, "atol": s.atol,
                   "h_max": h_max}
            t_pw, st_pw, acc_pw, y_pw = run_pilotwave(y0, p, t_end, s, h_max, False, args.repeat)
            t_ly, st_ly, _, _ = run_pilotwave(y0, p, t_end, s, h_max, True, args.repeat)
            t_pl, st_pl = run_plain(y0, p, t_end, s, h_max, args.repeat)
            row.update(pw_s=t_pw, pw_steps=st_pw, pw_accepted=acc_pw,
                       pw_ns_step=t_pw / st_pw * 1e9, pw_lyap_ns_step=t_ly / st_ly * 1e9,
                       plain_ns_step=t_pl / st_pl * 1e9, plain_steps=st_pl)
            if not args.no_scipy:
                for method in ("RK45", "DOP853"):
                    ts, att, acc, _ = run_scipy(method, y0, p, t_end, s.rtol, s.atol, h_max)
                    row[f"{method}_s"] = ts
                    row[f"{method}_steps"] = att
                    row[f"{method}_accepted"] = acc
                    row[f"{method}_ns_step"] = ts / att * 1e9
                    row[f"{method}_ratio_traj"] = ts / t_pw
                    row[f"{method}_ratio_step"] = (ts / att) / (t_pw / st_pw)
            rows.append(row)
            print_row(row)
            sys.stdout.flush()

    # batch mode: 1 thread gives the kernel's cost per step inside the prange loop; all threads
    # the throughput (per-thread cost above the 1-thread figure = cores not really free)
    batch = []
    all_threads = numba.get_num_threads()
    rows_per_point = 2 * all_threads
    for nthreads in sorted({1, all_threads}):
        numba.set_num_threads(nthreads)
        for preset in PRESETS:
            for lyap in (False, True):
                tb, sb, nb_ = run_batch_mode(POINTS, t_end, preset, lyap, rows_per_point,
                                             max(1, args.repeat // 2))
                b = {"preset": preset, "lyapunov": lyap, "trajectories": nb_,
                     "threads": nthreads, "wall_s": tb, "steps": sb,
                     "wall_ns_step": tb / sb * 1e9, "thread_ns_step": tb * nthreads / sb * 1e9,
                     "trajectories_per_s": nb_ / tb}
                batch.append(b)
                print(f"batch {preset:9s} lyapunov={int(lyap)} {nb_} trajectories on {nthreads} "
                      f"thread(s): {b['wall_s']:.3f} s, {b['wall_ns_step']:.0f} ns/step wall, "
                      f"{b['thread_ns_step']:.0f} ns/step per thread, "
                      f"{b['trajectories_per_s']:.1f} trajectories/s")
    numba.set_num_threads(all_threads)
    info["loadavg_at_end"] = [round(x, 2) for x in os.getloadavg()]
    print("load average at the end:", info["loadavg_at_end"])
    if args.json:
        with open(args.json, "w") as fh:
            json.dump({"machine": info, "t_end": t_end, "single": rows, "batch": batch}, fh,
                      indent=1)
    return 0


def print_row(row):
    A, B, sigma, r = row["point"]
    head = f"(A,B,sigma,r)=({A:g},{B:g},{sigma:g},{r:g}) {row['preset']:9s}"
    print(f"{head} pilotwave: {row['pw_steps']:.0f} steps, {row['pw_s'] * 1e3:.2f} ms, "
          f"{row['pw_ns_step']:.0f} ns/step (with Lyapunov {row['pw_lyap_ns_step']:.0f}); "
          f"plain numba DP5 {row['plain_ns_step']:.0f} ns/step "
          f"(pilotwave/plain {row['pw_ns_step'] / row['plain_ns_step']:.2f})")
    for method in ("RK45", "DOP853"):
        if f"{method}_s" in row:
            print(f"{'':{len(head)}s} scipy {method}: {row[method + '_steps']:.0f} steps, "
                  f"{row[method + '_s']:.2f} s, {row[method + '_ns_step']:.0f} ns/step; "
                  f"pilotwave faster x{row[method + '_ratio_traj']:.0f} per trajectory, "
                  f"x{row[method + '_ratio_step']:.0f} per step")


if __name__ == "__main__":
    sys.exit(main())
