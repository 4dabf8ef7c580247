"""From parameter points to classified features: the unit of work of `classify` and sweeps."""

from __future__ import annotations

import math
from dataclasses import replace

import numpy as np

from ..errors import ParameterError
from ..model import InitialCondition, Params
from ..config import N_MAXIMA_STORED, RunConfig, return_tolerance
from ..simulation import DEFAULT_RING, BatchResult, run_batch
from ..solvers import layout as L
from ..budget import check_step_budget
from ..solvers.batch import kernel_for
from .classify import REASON_FLAGS, Behavior, Flag, Thresholds, classify, failure_flags, flag_names
from .periodicity import period_tests, wavelength_of
from ..points import SWEEPABLE, prepare  # SWEEPABLE: re-exported (analysis.SWEEPABLE)

# Scalar outputs per point, in storage order, with units/meaning for the store's attributes.
OUTPUTS: dict[str, str] = {
    "behavior": "class code (see flag_meanings)",
    "flags": "qualifier bit field (see pilotwave.analysis.Flag)",
    "mean_velocity": "time mean of X on the window, (x(t_end) - x(t_w)) / (t_end - t_w)",
    "sample_mean_velocity": "mean of X over uniform samples on the window",
    "sample_mean_velocity_run": "mean of X over uniform samples on [0, t_end] (paper's <X>)",
    "drift_velocity": "x shift per period / period for periodic orbits, else mean_velocity",
    "lyapunov": "largest Lyapunov exponent on the window (variational equations)",
    "lyapunov_computed": "1 where the variational equations were integrated (every point with "
                         "lyapunov=True, else those whose class rests on the exponent), else 0",
    "period": "period of the orbit (time), NaN if not periodic",
    "maxima_per_period": "local maxima of X per period (0: no period found)",
    "wavelengths_per_period": "x shift per period in wavelengths 2 pi/B (integer), NaN if aperiodic",
    "x_shift_per_period": "x shift per period",
    "return_distance": "relative return-map distance at the detected (or best) period",
    "max_abs_X": "max |X| on the window",
    "max_abs_X_early": "max |X| on the first half of the window",
    "max_abs_X_late": "max |X| on the second half of the window",
    "x_range": "max x - min x on the window",
    "x_min": "min x on the window", "x_max": "max x on the window",
    "X_min": "min X on the window", "X_max": "max X on the window",
    "n_maxima": "local maxima of X found on the window",
    "status": "0 ok, 1 non-finite, 2 step underflow, 3 step budget exhausted",
    "t_final": "time the integration ended (t_end, or the exit time with early_exit)",
    "steps_accepted": "accepted steps", "steps_rejected": "rejected steps",
}


def evaluate_points(points: dict[str, np.ndarray], config: RunConfig = RunConfig(), *,
                    kernel: str = "auto", states: np.ndarray | None = None,
                    lyapunov_pass: str = "auto") -> dict[str, np.ndarray]:
    """Integrate and classify N points; returns named 1-D arrays (plus ``maxima_X`` (N, 16),
    ``displacement`` (N, 12): x(t_k) - x(0) at ``layout.checkpoint_times(t_end)``, and
    ``final_state`` (N, dim)).

    ``points`` maps names among A, B, sigma, r, x0, X0 (and, with a disordered model, seed and
    strength) to arrays of length N (or scalars).

    With ``config.lyapunov`` False the variational equations are skipped, and only the
    trajectories that the period test leaves undecided (not at rest, not periodic, not a steady
    walker: the class then rests on the Lyapunov exponent) are integrated again with them. The
    step sequence does not depend on the variational equations, so the classes are those of a
    run with the exponent everywhere; only periodic and resting points get no exponent (NaN).
    ``lyapunov_pass`` says how, and changes only the speed (the results are bitwise the same,
    tests/test_analysis.py): "separate" runs every point without the variational equations and
    the undecided ones again with them; "joint" runs every point once with them and drops the
    exponent where the class does not rest on it (cheaper when the undecided points, which
    never exit early, take most of the steps: an irregular map); "auto" runs a probe of every
    PROBE_STRIDE-th point separately and the rest as ``lyapunov_pass_for`` the probe says
    (batches under PROBE_MIN points: "separate").

    ``kernel`` ("auto", "lanes", "scalar"; see ``solvers.batch.integrate_batch``) changes only
    the speed: both kernels give bitwise the same results. ``states`` (N, dim): initial states
    instead of the config's rule (``points.prepare``).
    """
    if lyapunov_pass not in LYAPUNOV_PASSES:
        raise ValueError(f"lyapunov_pass must be one of {LYAPUNOV_PASSES}, got {lyapunov_pass!r}")
    model, P, Y0, H, cols = prepare(points, config, states)
    B = cols["B"]
    kernel = kernel_for(kernel, model.rhs, len(P), model.dim)   # the re-run below runs it too

    def run(rows: np.ndarray | slice, lyapunov: bool) -> BatchResult:
        return run_batch(model, P[rows], Y0[rows], H[rows], t_end=config.t_end,
                         t_window=config.t_window, settings=config.settings,
                         dt_out=config.dt_out, lyapunov=lyapunov, ring_size=DEFAULT_RING,
                         exit_tol=exit_tolerance(config), wavelengths=wavelength_of(B[rows]),
                         kernel=kernel)

    def evaluate(rows: np.ndarray | slice, joint: bool) -> dict[str, np.ndarray]:
        res = run(rows, joint)
        out = features_from_batch(without_exponent(res) if joint else res, B[rows], config,
                                  model.dim)
        out["lyapunov_computed"] = np.zeros(len(out["behavior"]), dtype=np.int8)
        undecided = np.flatnonzero(((out["flags"] & Flag.unconfirmed) != 0)
                                   & (out["status"] == 0))
        if undecided.size:
            Bu = B[rows][undecided]
            again = rows_of(res, undecided) if joint else run(np.arange(len(P))[rows][undecided],
                                                              True)
            for name, values in features_from_batch(again, Bu, config, model.dim).items():
                out[name][undecided] = values
            out["lyapunov_computed"][undecided] = 1
        return out

    if config.lyapunov:
        out = features_from_batch(run(slice(None), True), B, config, model.dim)
        out["lyapunov_computed"] = np.ones(len(P), dtype=np.int8)
        return out
    if lyapunov_pass != "auto":
        return evaluate(slice(None), lyapunov_pass == "joint")
    if len(P) < PROBE_MIN:
        return evaluate(slice(None), False)
    # "auto": a probe of every PROBE_STRIDE-th point decides how the rest is run
    probe = np.arange(0, len(P), PROBE_STRIDE)
    rest = np.setdiff1d(np.arange(len(P)), probe)
    first = evaluate(probe, False)
    second = evaluate(rest, lyapunov_pass_for(first) == "joint")
    return {name: merged(len(P), (probe, first[name]), (rest, second[name])) for name in first}


PROBE_MIN = 512        # "auto" probes batches of at least this many points ...
PROBE_STRIDE = 8       # ... on every 8th point (at least 64: the lanes fill)
JOINT_ABOVE = 1.0 / 3.0
"""With the variational equations a step costs 1.4-1.6x (benchmarks/RESULTS.md): one pass with
them beats a pass without plus a re-run of the undecided points when those take more than
about a third of the steps."""


def lyapunov_pass_for(out: dict[str, np.ndarray]) -> str:
    """"joint" when the undecided points of an evaluation (``lyapunov_computed``) took more
    than JOINT_ABOVE of its steps, else "separate": how to run similar points next (a caller
    computing a map chunk by chunk passes it to the next chunk's ``evaluate_points``)."""
    steps = out["steps_accepted"].astype(float) + out["steps_rejected"]
    total = steps.sum()
    share = steps[out["lyapunov_computed"] != 0].sum() / total if total > 0 else 0.0
    return "joint" if share > JOINT_ABOVE else "separate"


def merged(n: int, *parts: tuple[np.ndarray, np.ndarray]) -> np.ndarray:
    """One array of ``n`` rows from (rows, values) parts that cover them."""
    first = np.asarray(parts[0][1])
    out = np.empty((n,) + first.shape[1:], dtype=first.dtype)
    for rows, values in parts:
        out[rows] = values
    return out


LYAPUNOV_PASSES = ("auto", "separate", "joint")


def without_exponent(res: BatchResult) -> BatchResult:
    """``res`` as a run without the variational equations gives it: the step sequence and every
    other feature are the same (the error norm covers only the physical state), the exponent is
    NaN and its time span 0."""
    F = res.features.copy()
    F[:, L.LYAPUNOV] = np.nan
    F[:, L.LYAP_TIME] = 0.0
    return replace(res, features=F)


def rows_of(res: BatchResult, rows: np.ndarray) -> BatchResult:
    """The rows ``rows`` of a batch's result (a batch of those rows alone gives the same)."""
    return replace(res, features=res.features[rows], maxima=res.maxima[rows],
                   final_state=res.final_state[rows])


def exit_tolerance(config: RunConfig) -> float:
    """The early exit's return tolerance: a tenth of the classifier's (0: no early exit)."""
    return 0.1 * return_tolerance(config.settings.rtol) if config.early_exit else 0.0


def features_from_batch(res, B: np.ndarray, config: RunConfig, dim: int) -> dict[str, np.ndarray]:
    F = res.features
    N = F.shape[0]
    wl = wavelength_of(B)
    per = np.zeros((N, 4))
    if N:
        period_tests(res.maxima, F[:, L.N_MAXIMA], wl, return_tolerance(config.settings.rtol), per)
    f = {name: F[:, i] for i, name in enumerate(L.FEATURE_NAMES)}
    p = per[:, 0].astype(np.int32)
    periodic = p > 0
    f["maxima_per_period"] = p
    f["period"] = np.where(periodic, per[:, 1], np.nan)
    f["x_shift_per_period"] = np.where(periodic, per[:, 2], np.nan)
    f["return_distance"] = per[:, 3]
    f["wavelength"] = wl
    with np.errstate(invalid="ignore", divide="ignore"):
        f["wavelengths_per_period"] = np.where(periodic & np.isfinite(wl),
                                               np.round(per[:, 2] / wl) + 0.0, np.nan)  # -0 -> 0
        f["drift_velocity"] = np.where(periodic, per[:, 2] / per[:, 1], f["mean_velocity"])
    f["x_range"] = f["x_max"] - f["x_min"]
    f["t_end"] = config.t_end
    f["failure"] = failure_flags(F[:, L.STATUS], F[:, L.STEPS_ACCEPTED], res.final_state)
    beh, flags = classify(f, config.thresholds)
    out = {name: np.asarray(f[name]) for name in OUTPUTS if name in f}
    out["behavior"] = beh
    out["flags"] = flags
    out["status"] = F[:, L.STATUS].astype(np.int8)
    out["n_maxima"] = F[:, L.N_MAXIMA].astype(np.int64)
    out["steps_accepted"] = F[:, L.STEPS_ACCEPTED].astype(np.int64)
    out["steps_rejected"] = F[:, L.STEPS_REJECTED].astype(np.int64)
    out["maxima_X"] = last_maxima_X(res.maxima, F[:, L.N_MAXIMA].astype(np.int64))
    out["displacement"] = np.ascontiguousarray(F[:, L.DISPLACEMENT:L.DISPLACEMENT + L.N_CHECKPOINTS])
    out["final_state"] = res.final_state
    return out


def reclassify(ds, thresholds: Thresholds = Thresholds()) -> tuple[np.ndarray, np.ndarray]:
    """Classes and flags of a stored sweep (``pilotwave.sweep.open_store``) under other
    ``thresholds``, from the features stored beside the class, without integrating again.

    The store keeps the window's mean velocity rather than x(t_w) and x(t_end); the distance
    moved on the window is mean_velocity * (t_end - t_w), as the kernel defines it. With the
    stored thresholds this gives back the stored classes (tested)."""
    shape = ds["behavior"].shape
    f = {k: np.broadcast_to(ds[k].values, shape) for k in (
        "status", "max_abs_X", "max_abs_X_early", "max_abs_X_late", "X_min", "X_max",
        "mean_velocity", "lyapunov", "n_maxima", "maxima_per_period", "x_shift_per_period",
        "t_final")}
    f["failure"] = np.broadcast_to(ds["flags"].values, shape) & np.int16(REASON_FLAGS | Flag.unbounded)
    B = ds["B"].broadcast_like(ds["behavior"]).values if "B" in ds.coords else \
        np.full(shape, float(ds.attrs["B"]))
    f["wavelength"] = wavelength_of(B.ravel()).reshape(shape)
    t_end, t_window = float(ds.attrs["t_end"]), float(ds.attrs["t_window"])
    f["x_window_start"] = np.zeros(shape)
    f["x_final"] = f["mean_velocity"] * (t_end - t_window)
    f["t_end"] = t_end
    return classify(f, thresholds)


def last_maxima_X(rings: np.ndarray, n_max: np.ndarray, k: int = N_MAXIMA_STORED) -> np.ndarray:
    """The last ``k`` local maxima of X per trajectory, oldest first, NaN-padded."""
    N, K = rings.shape[0], rings.shape[1]
    out = np.full((N, k), np.nan)
    for j in range(N):
        m = int(min(n_max[j], K))
        if m == 0:
            continue
        start = n_max[j] % K if n_max[j] > K else 0
        order = (start + np.arange(m)) % K
        vals = rings[j, order, 2]
        take = vals[-k:]
        out[j, k - len(take):] = take
    return out


def classify_point(params: Params, ic: InitialCondition | str = "stationary",
                   config: RunConfig = RunConfig()) -> dict[str, object]:
    """Classify one trajectory; returns the ``classify --json`` dictionary (docs/cli.md, "JSON output")."""
    if not isinstance(params, Params):
        raise ParameterError("params", params, "must be a pilotwave.model.Params(sigma, r, A, B)")
    ic = ic if isinstance(ic, InitialCondition) else InitialCondition(ic)
    cfg = replace(config, ic=ic.kind, perturbation=ic.perturbation)
    pts: dict[str, np.ndarray] = {k: np.array([v]) for k, v in params.as_dict().items()}
    if ic.kind == "custom":
        if ic.x0 is not None:
            pts["x0"] = np.array([ic.x0])
        pts["X0"] = np.array([ic.X0])
    check_step_budget(cfg.t_end, float(prepare(pts, cfg)[3][0]), cfg.settings)
    out = evaluate_points(pts, cfg)
    res: dict[str, object] = {}
    for name in OUTPUTS:
        v = out[name][0]
        res[name] = v.item() if hasattr(v, "item") else v
    res["behavior"] = Behavior(int(out["behavior"][0])).name
    res["lyapunov_computed"] = bool(out["lyapunov_computed"][0])
    res["flags"] = flag_names(int(out["flags"][0]))
    res["maxima_X"] = [float(v) for v in out["maxima_X"][0] if math.isfinite(v)]
    res["final_state"] = [float(v) for v in out["final_state"][0]]
    return res
