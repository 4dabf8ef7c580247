"""Behaviour classification: one pure function of the features (paper Sec. IV).

See docs/architecture.md, "Features and classification".

Every threshold lives in ``Thresholds`` with the reason for its value. The features are stored
beside the class, so a map can be re-classified with other thresholds without integrating again
(``evaluate.reclassify(open_store(path), Thresholds(...))``).
"""

from __future__ import annotations

import enum

import numpy as np

from ..config import Thresholds  # noqa: F401  (re-exported: its old home)


class Behavior(enum.IntEnum):
    """The paper's four long-time behaviours, a state growing without bound, and an
    integration that failed (the reason is in the flags: ``failure_reason``)."""

    stationary = 0       # particle at rest in a well (blue)
    back_and_forth = 1   # trapped, oscillating about a fixed location (red)
    runaway = 2          # oscillating with a net drift (yellow)
    irregular = 3        # chaotic, diffusive (purple)
    diverged = 4         # |state| grew without bound (the run ended with the state beyond 1e100)
    failed = 5           # the integration failed: non-finite values, step-size underflow, the
                         # step budget, or a start that cannot be integrated (no class known)


class Flag(enum.IntFlag):
    """Qualifiers stored beside the class (an int bit field)."""

    none = 0
    quasi_periodic = 1        # no period found but the Lyapunov exponent says not chaotic
    departing = 2             # still at rest in the first half of the window, moving later
    decaying = 4              # amplitude still decaying on the window (long transient)
    unconfirmed = 8           # not periodic and no Lyapunov exponent computed to check chaos
    few_maxima = 16           # too few velocity maxima for the period test
    lyapunov_disagrees = 32   # periodic return map but a clearly positive Lyapunov exponent
    steady = 64               # moving at constant velocity without oscillation (e.g. A = 0)
    early_exit = 128          # stopped on a periodic orbit before t_end (RunConfig.early_exit)
    # why an integration ended before t_end (status != 0); with ``failed`` or ``diverged``
    non_finite = 256          # a non-finite state or error estimate no step reduction cured
    step_underflow = 512      # the step size fell below 16 ulp of t
    step_budget = 1024        # the step budget (--max-steps) was spent before t_end
    bad_start = 2048          # ended at the start: its state or derivative is not finite
    unbounded = 4096          # the last state is beyond UNBOUNDED_STATE: diverged, not failed


# the kernel's status codes (solvers.layout.STATUS_*) -> the reason flag
STATUS_REASON = {1: Flag.non_finite, 2: Flag.step_underflow, 3: Flag.step_budget}
# a run that ended (status != 0) after its velocity-like components passed this grew without
# bound: the paper's states are O(r) (|X| < ~sqrt(r)), so 1e100 is no physical state
UNBOUNDED_STATE = 1e100
REASON_FLAGS = Flag.non_finite | Flag.step_underflow | Flag.step_budget | Flag.bad_start
# what each reason means, and the option that changes it (single-point commands' exit-3 line)
FAILURE_TEXT = {
    Flag.bad_start: ("the start cannot be integrated (its state or derivative is not finite)",
                     "check --sigma, --r, --A, --B and the initial condition"),
    Flag.non_finite: ("the state became non-finite",
                      "check that the parameters are within floating-point range, or tighten --rtol"),
    Flag.step_underflow: ("the step size underflowed",
                          "raise --max-step or loosen --rtol/--atol"),
    Flag.step_budget: ("the step budget was spent", "raise --max-steps or shorten --t-end"),
}


def failure_flags(status: np.ndarray, steps_accepted: np.ndarray,
                  final_state: np.ndarray) -> np.ndarray:
    """The reason flags of runs that ended early (0 where status is 0): the status's reason,
    ``bad_start`` when no step was accepted, ``unbounded`` when a run that did step ended with
    a velocity-like component (every component but x) beyond ``UNBOUNDED_STATE``."""
    status = np.asarray(status).reshape(-1)
    out = np.zeros(status.shape, dtype=np.int16)
    for code, flag in STATUS_REASON.items():
        out[status == code] |= flag
    steps = np.asarray(steps_accepted).reshape(-1)
    ended = status != 0
    out[ended & (steps == 0)] |= Flag.bad_start
    y = np.asarray(final_state, dtype=float).reshape(status.size, -1)[:, 1:]
    with np.errstate(invalid="ignore"):
        big = np.all(np.isfinite(y), axis=1) & (np.max(np.abs(y), axis=1, initial=0.0)
                                                 > UNBOUNDED_STATE)
    out[ended & (steps > 0) & big] |= Flag.unbounded
    return out


def failure_reason(flags: int) -> tuple[str, str]:
    """(what happened, the option to change) for a run's flags (``failed``)."""
    for flag, text in FAILURE_TEXT.items():
        if int(flags) & flag:
            return text
    return ("the integration ended before t_end", "check the solver options")


COLORS = {
    # the paper's colours (Figs. 3, 5, 6, 7)
    Behavior.stationary: "#1f4fd6",      # blue
    Behavior.back_and_forth: "#d62728",  # red
    Behavior.runaway: "#f2c200",         # yellow
    Behavior.irregular: "#7b2d9e",       # purple
    Behavior.diverged: "#222222",        # black
    Behavior.failed: "#8c564b",          # brown
}


def classify(f: dict[str, np.ndarray], thresholds: Thresholds = Thresholds()) -> tuple[np.ndarray, np.ndarray]:
    """Classes and flags from features (arrays of any common shape).

    Needs: ``status, max_abs_X, max_abs_X_early, max_abs_X_late, X_min, X_max, mean_velocity,
    lyapunov, n_maxima, maxima_per_period, x_shift_per_period, wavelength, x_window_start,
    x_final``; optional ``failure`` (``failure_flags``: why a run with status != 0 ended; without
    it the status's reason alone). A run with status != 0 is ``failed``, or ``diverged`` when its
    failure says ``unbounded``; its flags are the reason only. Returns (behavior int8, flags
    int16).
    """
    th = thresholds
    g = {k: np.asarray(v) for k, v in f.items()}
    shape = np.broadcast(*[g[k] for k in ("status", "max_abs_X", "maxima_per_period")]).shape
    beh = np.full(shape, Behavior.irregular, dtype=np.int8)
    flags = np.zeros(shape, dtype=np.int16)

    lyap = g["lyapunov"]
    has_lyap = np.isfinite(lyap)
    chaotic = has_lyap & (lyap > th.chaos_lyapunov)
    p = g["maxima_per_period"]
    periodic = p > 0
    wavelength = g["wavelength"]
    finite_wl = np.isfinite(wavelength)
    with np.errstate(invalid="ignore", divide="ignore"):
        n_shift = np.where(finite_wl, np.round(g["x_shift_per_period"] / wavelength), 0.0)
        moved = g["x_final"] - g["x_window_start"]
        moved_wl = np.where(finite_wl, np.abs(moved) / wavelength, np.inf * np.abs(moved))
        ripple = (g["X_max"] - g["X_min"]) / np.maximum(g["max_abs_X"], 1e-300)
    drifting_free = np.abs(g["mean_velocity"]) > th.drift_velocity
    one_way = np.abs(g["mean_velocity"]) > th.runaway_mean_speed * g["max_abs_X"]

    # periodic orbits: runaway when the return shifts x by n != 0 wavelengths (or, in a nearly
    # flat potential where a whole period's shift is below the return tolerance of a
    # wavelength, when the motion is one way)
    per_runaway = periodic & (np.where(finite_wl, n_shift != 0,
                                       np.abs(g["x_shift_per_period"]) > th.drift_velocity)
                              | one_way)
    beh[periodic] = Behavior.back_and_forth
    beh[per_runaway] = Behavior.runaway
    flags[periodic & chaotic] |= Flag.lyapunov_disagrees

    # not periodic: steady walker, quasi-periodic (Lyapunov ~ 0) or chaotic
    aper = ~periodic
    steady = aper & (ripple < th.steady_ripple) & drifting_free
    beh[steady] = Behavior.runaway
    flags[steady] |= Flag.steady
    few = aper & ~steady & (g["n_maxima"] < 4)
    flags[few] |= Flag.few_maxima
    quasi = aper & ~steady & has_lyap & ~chaotic
    flags[quasi] |= Flag.quasi_periodic
    beh[quasi] = np.where((moved_wl > th.runaway_wavelengths)[quasi] | one_way[quasi],
                          Behavior.runaway, Behavior.back_and_forth)
    flags[aper & ~steady & ~has_lyap] |= Flag.unconfirmed

    # transients
    early, late = g["max_abs_X_early"], g["max_abs_X_late"]
    flags[(early < th.stationary_velocity) & (late >= th.stationary_velocity)] |= Flag.departing
    decaying = (late < th.decay_ratio * early) & aper
    flags[decaying] |= Flag.decaying

    # at rest: overrides everything above
    rest = g["max_abs_X"] < th.stationary_velocity
    beh[rest] = Behavior.stationary
    flags[rest] = 0

    if "t_end" in g:  # features of an early exit are completed from the orbit
        flags[(g["status"] == 0) & (g["t_final"] < g["t_end"])] |= Flag.early_exit
    ended = g["status"] != 0
    if "failure" in g:
        why = np.broadcast_to(g["failure"], shape).astype(np.int16)
    else:
        why = np.zeros(shape, dtype=np.int16)
        for code, flag in STATUS_REASON.items():
            why[g["status"] == code] = flag
    flags[ended] = why[ended]
    beh[ended] = Behavior.failed
    beh[ended & ((why & Flag.unbounded) != 0)] = Behavior.diverged
    return beh, flags


def cf_attrs() -> dict[str, object]:
    """CF-convention attributes of the stored ``behavior`` variable."""
    return {
        "flag_values": np.array([b.value for b in Behavior], dtype=np.int8),
        "flag_meanings": " ".join(b.name for b in Behavior),
        "long_name": "long-time behaviour of the wave-particle entity",
        "colors": " ".join(COLORS[b] for b in Behavior),
    }


def flag_names(bits: int) -> list[str]:
    return [f.name for f in Flag if f.value and bits & f.value]
