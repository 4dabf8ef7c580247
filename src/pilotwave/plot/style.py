"""Shared look of every figure: symbols, paper colours, figure creation and saving.

Figures are built with the object-oriented API (``matplotlib.figure.Figure``), never through
``pyplot``: no global state, no GUI backend, safe in threads and on machines without a screen.
Rendering goes through Agg (PNG) or the PDF backend when ``save`` writes the file.
"""

from __future__ import annotations

import functools
import math
import os
from typing import Any, Callable, Mapping, TypeVar

import matplotlib as mpl
import numpy as np
from matplotlib.colors import BoundaryNorm, ListedColormap
from matplotlib.figure import Figure
from matplotlib.patches import Patch

from ..analysis.classify import COLORS, Behavior

DPI = 150

# axis symbols of the swept / fixed quantities (paper notation)
SYMBOLS: dict[str, str] = {
    "sigma": r"\sigma", "r": "r", "A": "A", "B": "B", "x0": "x_0", "X0": "X_0",
    "seed": r"\mathrm{seed}", "strength": "S",
}

# readable class names for legends (the enum names use underscores)
BEHAVIOR_LABELS: dict[Behavior, str] = {
    Behavior.stationary: "stationary",
    Behavior.back_and_forth: "back-and-forth",
    Behavior.runaway: "runaway",
    Behavior.irregular: "irregular",
    Behavior.diverged: "diverged",
    Behavior.failed: "failed",
}

STYLE: dict[str, Any] = {
    "font.size": 10,
    "axes.labelsize": 11,
    "axes.titlesize": 10,
    "legend.fontsize": 9,
    "legend.frameon": False,
    "xtick.direction": "out",
    "ytick.direction": "out",
    "mathtext.fontset": "cm",
    "savefig.dpi": DPI,
}

F = TypeVar("F", bound=Callable[..., Any])


def styled(func: F) -> F:
    """Run a figure-building function inside the package's rc context."""

    @functools.wraps(func)
    def wrapper(*args: Any, **kwargs: Any) -> Any:
        with mpl.rc_context(STYLE):
            return func(*args, **kwargs)

    return wrapper  # type: ignore[return-value]


def new_figure(width: float = 6.0, height: float = 4.0) -> Figure:
    """A new constrained-layout figure, not registered with pyplot."""
    return Figure(figsize=(width, height), layout="constrained")


def root_figure(ax: Any) -> Figure:
    """The top-level Figure holding ``ax`` (also when ``ax`` lives in a SubFigure)."""
    try:
        return ax.get_figure(root=True)
    except TypeError:  # matplotlib < 3.10
        fig = ax.figure
        return getattr(fig, "figure", fig)


def save(fig: Figure, path: str | os.PathLike[str], dpi: int = DPI) -> str:
    """Write ``fig`` to ``path`` (format from the suffix: .png, .pdf, .svg) and close it.

    Returns the path written. Parent directories are created.
    """
    path = os.fspath(path)
    parent = os.path.dirname(path)
    if parent:
        os.makedirs(parent, exist_ok=True)
    with mpl.rc_context(STYLE):
        fig.savefig(path, dpi=dpi)
    close(fig)
    return path


def close(fig: Figure) -> None:
    """Release ``fig``; only touches pyplot if the figure was created through it."""
    manager = getattr(fig.canvas, "manager", None)
    if manager is not None:
        import matplotlib.pyplot as plt  # only for figures pyplot already knows

        plt.close(fig)


# --------------------------------------------------------------------------------------------
# behaviour colours


NOT_COMPUTED_COLOR = "#d9d9d9"   # light grey: cells of an unfinished store (no class yet)
NOT_COMPUTED_LABEL = "not computed"


def not_computed_handle() -> Patch:
    """The legend patch of the cells not computed yet (an unfinished store)."""
    return Patch(facecolor=NOT_COMPUTED_COLOR, edgecolor="none", label=NOT_COMPUTED_LABEL)


def behavior_cmap() -> tuple[ListedColormap, BoundaryNorm]:
    """Colormap and norm mapping each class code to its paper colour (cells not computed
    yet: ``NOT_COMPUTED_COLOR``)."""
    codes = [b.value for b in Behavior]
    cmap = ListedColormap([COLORS[b] for b in Behavior], name="pilotwave_behavior")
    cmap = cmap.with_extremes(bad=NOT_COMPUTED_COLOR)
    norm = BoundaryNorm(np.arange(min(codes) - 0.5, max(codes) + 1.0), cmap.N)
    return cmap, norm


def behavior_handles(codes: np.ndarray | None = None) -> list[Patch]:
    """Legend patches for the classes present in ``codes`` (all four paper classes if None)."""
    if codes is None:
        present = [b for b in Behavior if b not in (Behavior.diverged, Behavior.failed)]
    else:
        values = set(int(c) for c in np.unique(np.asarray(codes)[np.isfinite(codes)]))
        present = [b for b in Behavior if b.value in values]
    return [Patch(facecolor=COLORS[b], edgecolor="none", label=BEHAVIOR_LABELS[b])
            for b in present]


# --------------------------------------------------------------------------------------------
# text helpers


def symbol(name: str) -> str:
    """``$\\sigma$`` for ``sigma`` etc.; unknown names are returned as they are."""
    return f"${SYMBOLS[name]}$" if name in SYMBOLS else name


def fmt(value: Any) -> str:
    try:
        v = float(value)
    except (TypeError, ValueError):
        return str(value)
    if math.isfinite(v) and abs(v - round(v)) < 1e-12 and abs(v) < 1e6:
        return str(int(round(v)))
    return f"{v:.4g}"


def param_text(values: Mapping[str, Any], names: tuple[str, ...] = ("A", "B", "sigma", "r")) -> str:
    """``$A=1$, $B=5$, $\\sigma=8$, $r=15$`` for the names present in ``values``."""
    parts = [f"${SYMBOLS.get(n, n)}={fmt(values[n])}$" for n in names
             if n in values and values[n] is not None]
    return ", ".join(parts)


def ic_kind(attrs: Mapping[str, Any]) -> str:
    """The initial-condition rule name (``stationary``, ``walker``, ``custom``) from attrs.

    ``simulate`` stores a description such as ``custom(x0=pi/B, X0=3.0)`` or
    ``stationary+dX=1e-08``; sweeps store the bare name.
    """
    text = str(attrs.get("initial_condition", ""))
    for sep in ("(", "+", " "):
        text = text.split(sep)[0]
    return text.strip()
