"""The same sweep through every tool a user would pick, in one run (issue 5, item 4).

Work: a G x G (A, B) grid (A in [0.01, 2], B in [0.05, 10]) at sigma = r = 10, stationary IC
(pi/B, 0, 0, 0), t = 2000, at two tolerances: rtol 1e-3 / atol 1e-6 (ode45's defaults) and
rtol 1e-8 / atol 1e-11. Every tool gets the same rtol/atol and returns the state on the uniform
grid dt = 0.1 that the sample-mean velocity needs (pilotwave: computed inside the loop, with
features and period test, no trajectory kept).

- pilotwave: ``evaluate_points`` (all threads, features on; Lyapunov on and off), i.e. what a
  sweep computes per point, through the lane kernel (the default) and through the scalar
  kernel (one trajectory per thread, the batch kernel before the lanes; same arithmetic);
- scipy ``solve_ivp`` RK45 and DOP853: a random subsample of ``--sample`` points in one
  process (a user's loop), extrapolated to the grid;
- numbalsoda ``dop853`` from a numba ``prange`` loop (skipped when numbalsoda is missing: it
  needs gfortran to build);
- diffrax ``Dopri5`` on JAX CPU, vmapped over the grid and split over ``--jax-devices`` host
  devices (skipped when jax/diffrax are missing). JIT compilation is excluded (a warm-up run).

Run (a venv with the optional tools, e.g. ``pip install jax diffrax numbalsoda``):

    python benchmarks/bench_sweep.py [--grid 16] [--sample 6] [--jax-devices 2]

Prints one markdown table: traj/s per tool and tolerance, and the ratio to pilotwave.
"""

from __future__ import annotations

import argparse
import math
import os
import sys
import time

import numpy as np

T_END = 2000.0
DT = 0.1
TOLS = ((1e-3, 1e-6), (1e-8, 1e-11))


def grid(n: int) -> tuple[np.ndarray, np.ndarray]:
    A, B = np.meshgrid(np.linspace(0.01, 2.0, n), np.linspace(0.05, 10.0, n), indexing="ij")
    return A.ravel(), B.ravel()


def initial_states(B: np.ndarray) -> np.ndarray:
    y0 = np.zeros((B.size, 4))
    y0[:, 0] = np.pi / B
    return y0


# ---------------------------------------------------------------- pilotwave
def run_pilotwave(A, B, rtol, atol, lyapunov: bool, kernel: str = "auto") -> float:
    from pilotwave.analysis import RunConfig, evaluate_points
    from pilotwave.solvers.presets import SolverSettings

    settings = SolverSettings(preset="paper", rtol=rtol, atol=atol, linear_step_cap=False)
    cfg = RunConfig(settings=settings, lyapunov=lyapunov, t_end=T_END, dt_out=DT)
    pts = {"sigma": 10.0, "r": 10.0, "A": A, "B": B}
    evaluate_points({k: (v[:2] if np.ndim(v) else v) for k, v in pts.items()},
                    RunConfig(settings=settings, lyapunov=lyapunov, t_end=10.0, dt_out=DT),
                    kernel=kernel)
    t0 = time.perf_counter()
    evaluate_points(pts, cfg, kernel=kernel)
    return time.perf_counter() - t0


# ---------------------------------------------------------------- scipy
def scipy_rhs(t, y, sigma, r, A, B):
    x, X, Y, Z = y
    return [X, sigma * (Y - X + A * math.sin(B * x)), -X * Z + r * X - Y, X * Y - Z]


def run_scipy(A, B, rtol, atol, method: str, picks: np.ndarray) -> float:
    from scipy.integrate import solve_ivp

    y0 = initial_states(B)
    t_eval = np.arange(0.0, T_END + 1e-9, DT)
    t0 = time.perf_counter()
    for j in picks:
        solve_ivp(scipy_rhs, (0.0, T_END), y0[j], method=method, rtol=rtol, atol=atol,
                  max_step=T_END / 10, t_eval=t_eval, args=(10.0, 10.0, A[j], B[j]))
    return (time.perf_counter() - t0) / len(picks) * A.size


# ---------------------------------------------------------------- numbalsoda
def run_numbalsoda(A, B, rtol, atol) -> float | None:
    try:
        import numba as nb
        import numbalsoda
        from numba import cfunc, types
    except ImportError:
        return None
    sig = types.void(types.double, types.CPointer(types.double), types.CPointer(types.double),
                     types.CPointer(types.double))

    @cfunc(sig)
    def rhs(t, u, du, p):
        du[0] = u[1]
        du[1] = p[0] * (u[2] - u[1] + p[2] * math.sin(p[3] * u[0]))
        du[2] = -u[1] * u[3] + p[1] * u[1] - u[2]
        du[3] = u[1] * u[2] - u[3]

    fp = rhs.address
    dop853 = numbalsoda.dop853

    @nb.njit(parallel=True)
    def loop(Y0, P, t_eval, rtol, atol, out):
        for j in nb.prange(Y0.shape[0]):
            usol, ok = dop853(fp, Y0[j], t_eval, data=P[j], rtol=rtol, atol=atol,
                              mxstep=10**8)
            out[j] = usol[:, 1].mean() if ok else np.nan  # the sample mean of X

    Y0 = initial_states(B)
    P = np.stack([np.full_like(A, 10.0), np.full_like(A, 10.0), A, B], axis=1)
    t_eval = np.arange(0.0, T_END + 1e-9, DT)
    out = np.empty(A.size)
    loop(Y0[:2], P[:2], t_eval[:11], rtol, atol, out[:2])  # compile
    t0 = time.perf_counter()
    loop(Y0, P, t_eval, rtol, atol, out)
    elapsed = time.perf_counter() - t0
    failed = int(np.count_nonzero(~np.isfinite(out)))
    if failed:
        print(f"numbalsoda: {failed} of {A.size} trajectories stopped early (DOP853's stiffness "
              "detection or step budget): its time covers less work", file=sys.stderr)
    return elapsed


# ---------------------------------------------------------------- diffrax
def run_diffrax(A, B, rtol, atol, devices: int) -> float | None:
    try:
        import diffrax
        import jax
        import jax.numpy as jnp
    except ImportError:
        return None
    jax.config.update("jax_enable_x64", True)

    def f(t, y, p):
        x, X, Y, Z = y
        return jnp.stack([X, p[0] * (Y - X + p[2] * jnp.sin(p[3] * x)), -X * Z + p[1] * X - Y,
                          X * Y - Z])

    ts = jnp.arange(0.0, T_END + 1e-9, DT)

    def one(y0, p):
        sol = diffrax.diffeqsolve(
            diffrax.ODETerm(f), diffrax.Dopri5(), 0.0, T_END, None, y0, args=p,
            saveat=diffrax.SaveAt(ts=ts),
            stepsize_controller=diffrax.PIDController(rtol=rtol, atol=atol, dtmax=T_END / 10),
            max_steps=4_000_000)
        return sol.ys[:, 1].mean()

    batched = jax.jit(jax.vmap(one))
    n_dev = min(devices, jax.local_device_count())
    Y0 = initial_states(B)
    P = np.stack([np.full_like(A, 10.0), np.full_like(A, 10.0), A, B], axis=1)
    if n_dev > 1:
        run = jax.pmap(jax.vmap(one))
        per = math.ceil(A.size / n_dev)
        pad = per * n_dev - A.size
        Yp = np.concatenate([Y0, Y0[:pad]]).reshape(n_dev, per, 4)
        Pp = np.concatenate([P, P[:pad]]).reshape(n_dev, per, 4)
        run(Yp, Pp).block_until_ready()     # compile
        t0 = time.perf_counter()
        run(Yp, Pp).block_until_ready()
        return time.perf_counter() - t0
    batched(Y0, P).block_until_ready()
    t0 = time.perf_counter()
    batched(Y0, P).block_until_ready()
    return time.perf_counter() - t0


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__,
                                 formatter_class=argparse.RawDescriptionHelpFormatter)
    ap.add_argument("--grid", type=int, default=16)
    ap.add_argument("--sample", type=int, default=6, help="scipy trajectories per method")
    ap.add_argument("--jax-devices", type=int, default=2)
    ap.add_argument("--skip", default="", help="comma-separated tools to skip")
    args = ap.parse_args()
    if args.jax_devices > 1 and "XLA_FLAGS" not in os.environ:
        os.environ["XLA_FLAGS"] = f"--xla_force_host_platform_device_count={args.jax_devices}"
    A, B = grid(args.grid)
    N = A.size
    picks = np.random.default_rng(0).choice(N, size=min(args.sample, N), replace=False)
    skip = set(filter(None, args.skip.split(",")))
    tools = {
        "pilotwave lanes (features + Lyapunov)": lambda r, a: run_pilotwave(A, B, r, a, True),
        "pilotwave lanes (features, no Lyapunov)": lambda r, a: run_pilotwave(A, B, r, a, False),
        "pilotwave scalar kernel (features + Lyapunov)": lambda r, a: run_pilotwave(
            A, B, r, a, True, "scalar"),
        "pilotwave scalar kernel (features, no Lyapunov)": lambda r, a: run_pilotwave(
            A, B, r, a, False, "scalar"),
        "scipy RK45 (extrapolated)": lambda r, a: run_scipy(A, B, r, a, "RK45", picks),
        "scipy DOP853 (extrapolated)": lambda r, a: run_scipy(A, B, r, a, "DOP853", picks),
        "numbalsoda DOP853, prange": lambda r, a: run_numbalsoda(A, B, r, a),
        f"diffrax Dopri5, JAX CPU x{args.jax_devices}": lambda r, a: run_diffrax(
            A, B, r, a, args.jax_devices),
    }
    rows: dict[str, list[float | None]] = {}
    for name, fn in tools.items():
        if any(s in name for s in skip):
            continue
        rows[name] = []
        for rtol, atol in TOLS:
            t = fn(rtol, atol)
            rows[name].append(t)
            shown = "n/a" if t is None else f"{t:.2f} s"
            print(f"{name}, rtol {rtol:g}: {shown}", file=sys.stderr, flush=True)
    base = rows.get("pilotwave lanes (features + Lyapunov)", [None, None])
    print(f"\n{N} trajectories ({args.grid} x {args.grid}), t = {T_END:g}, samples every {DT:g}\n")
    print("| tool | " + " | ".join(f"traj/s at rtol {r:g}" for r, _ in TOLS) + " | "
          + " | ".join(f"pilotwave speed-up at {r:g}" for r, _ in TOLS) + " |")
    print("|---|" + "---|" * (2 * len(TOLS)))
    for name, ts in rows.items():
        rate = ["n/a" if t is None else f"{N / t:.1f}" for t in ts]
        ratio = ["n/a" if t is None or b is None else f"{t / b:.2f}x" for t, b in zip(ts, base)]
        print(f"| {name} | " + " | ".join(rate) + " | " + " | ".join(ratio) + " |")


if __name__ == "__main__":
    main()
