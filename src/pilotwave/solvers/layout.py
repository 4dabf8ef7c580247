"""Indices of the per-trajectory feature vector that the kernel fills.

See docs/architecture.md, "Features and classification".

The kernel writes plain float64 vectors (numba-friendly); these names make them readable.
"""

from __future__ import annotations

import math

# Status codes (feature STATUS).
STATUS_OK = 0
STATUS_NONFINITE = 1      # a non-finite state or error estimate that no step reduction cured
STATUS_UNDERFLOW = 2      # the step size fell below 16 ulp of t
STATUS_MAX_STEPS = 3      # the step budget was exhausted

STATUS = 0
STEPS_ACCEPTED = 1
STEPS_REJECTED = 2
T_FINAL = 3
X_WINDOW_START = 4        # x(t_w), from the continuous extension
X_FINAL = 5               # x(t_end)
MEAN_VELOCITY = 6         # (x(t_end) - x(t_w)) / (t_end - t_w): the exact time mean of X on the window
SAMPLE_MEAN_WINDOW = 7    # mean of X over the uniform samples t_i in [t_w, t_end]
SAMPLE_MEAN_RUN = 8       # mean of X over the uniform samples t_i in [0, t_end] (the paper's |<X>|)
MAX_ABS_X = 9             # max |X| on the window (step ends, samples and interior extrema)
X_MIN = 10                # min / max of x on the window (step ends and samples)
X_MAX = 11
V_MIN = 12                # min / max of X on the window (including interior extrema)
V_MAX = 13
LYAPUNOV = 14             # largest Lyapunov exponent on the window (NaN when not computed)
N_MAXIMA = 15             # number of local maxima of X found on the window
MAX_ABS_X_EARLY = 16      # max |X| on the first half of the window (transient detection)
LYAP_TIME = 17            # time span over which LYAPUNOV was accumulated
MAX_ABS_X_LATE = 18       # max |X| on the second half of the window (transient detection)
DISPLACEMENT = 19         # x(t_k) - x(0) at the N_CHECKPOINTS times of ``checkpoint_times``
N_CHECKPOINTS = 12        # (mean-square displacement of ensembles; NaN where not reached)
N_FEATURES = DISPLACEMENT + N_CHECKPOINTS

FEATURE_NAMES = (
    "status", "steps_accepted", "steps_rejected", "t_final", "x_window_start", "x_final",
    "mean_velocity", "sample_mean_velocity", "sample_mean_velocity_run", "max_abs_X",
    "x_min", "x_max", "X_min", "X_max", "lyapunov", "n_maxima", "max_abs_X_early", "lyapunov_time",
    "max_abs_X_late",
) + tuple(f"displacement_{k}" for k in range(N_CHECKPOINTS))
assert len(FEATURE_NAMES) == N_FEATURES


def checkpoint_time(k: int, t_end: float) -> float:
    """Time of displacement checkpoint k: t_end * 2**(k + 1 - N_CHECKPOINTS), log-spaced by
    octaves up to t_end (exact in floating point: a power-of-two scaling)."""
    return math.ldexp(t_end, k + 1 - N_CHECKPOINTS)


def checkpoint_times(t_end: float) -> list[float]:
    return [checkpoint_time(k, t_end) for k in range(N_CHECKPOINTS)]
