"""The page's form and its texts: field labels and choices, the starting values (from the
query string), the quantities a map is coloured by, and the HTML of the text panes."""

from __future__ import annotations

import html

import numpy as np

from ..analysis import Behavior
from ..plot.trajectory import decimate
from .command import classify_command, sweep_command
from .request import AXES, COLOURS, DEFAULTS, ICS, MODELS, PRESETS, WAVES

# the form's fields, top to bottom
FORM_FIELDS = ("model", "wave", "modes", "decay", "ic", "x_axis", "x_min", "x_max", "y_axis",
               "y_min", "y_max", "resolution", "A", "B", "sigma", "r", "x0", "X0", "t_end",
               "preset", "colour")
LABELS = {"x_min": "horizontal min", "x_max": "horizontal max", "y_min": "vertical min",
          "y_max": "vertical max", "resolution": "resolution (points per axis, <= 256)",
          "x0": "x0 (custom IC; blank: pi/B)", "X0": "X0 (custom IC)", "t_end": "t_end",
          "modes": "modes (multimode)", "decay": "decay (bessel-gauss)", "x_axis": "horizontal axis",
          "y_axis": "vertical axis", "ic": "initial condition", "wave": "wave (multimode)",
          "colour": "colour by"}
CHOICES = {"model": MODELS, "wave": ("",) + WAVES, "ic": ICS, "x_axis": AXES, "y_axis": AXES,
           "preset": PRESETS, "colour": COLOURS}


def initial_form(args: dict[str, list[bytes]]) -> dict[str, str]:
    """The form's starting values: the defaults, overridden by the page's query string
    (``/?sigma=20&resolution=32``: a view can be bookmarked or shared)."""
    form = dict(DEFAULTS)
    for k, v in args.items():
        if k in form and v:
            raw = v[-1]
            form[k] = raw.decode("utf-8", "replace") if isinstance(raw, bytes) else str(raw)
    return form


def display_values(values: dict[str, np.ndarray]) -> dict[str, np.ndarray]:
    """The four colourable/hovered quantities of a map's arrays."""
    return {"behavior": values["behavior"], "speed": np.abs(values["sample_mean_velocity_run"]),
            "lyapunov": values["lyapunov"], "period": values["period"]}


def counts_text(behavior: np.ndarray) -> str:
    b = behavior[np.isfinite(behavior)].astype(int)
    parts = [f"{x.name} {int(np.count_nonzero(b == x.value))}" for x in Behavior
             if np.any(b == x.value)]
    return "counts: " + (", ".join(parts) if parts else "none yet")


def thin(a: np.ndarray, b: np.ndarray) -> np.ndarray:
    return decimate(a, b, max_points=3000)


def text(content: str) -> str:
    """A text pane's HTML, inside an element the browser test (and CSS) can find through
    Panel's shadow DOM."""
    return f"<div class='pw-text'>{content}</div>"


def point_text(point: dict[str, float]) -> str:
    return ", ".join(f"{k} = {v:g}" for k, v in point.items())


def status_text(s) -> str:
    """The status line of a map snapshot (``jobs.MapSnapshot``)."""
    shape = " x ".join(str(n) for n in s.spec.shape)
    if s.error:
        return f"map {s.job}: <b style='color:#b00020'>failed</b>: {html.escape(s.error)}"
    if s.cancelled:
        return f"map {s.job}: cancelled after {s.n_done} of {s.n_total} cells"
    first = f", first pass {s.first_pass_s:.2f} s" if s.first_pass_s is not None else ""
    if s.finished:
        return (f"map {s.job} <b class='pw-done'>done</b>: {shape} cells in "
                f"{s.elapsed_s:.2f} s{first}")
    return (f"map {s.job}: computing {shape}, {s.n_done} of {s.n_total} cells, "
            f"showing every {s.stride}{'st' if s.stride == 1 else 'th'} cell, "
            f"{s.elapsed_s:.1f} s{first}")


def commands_html(spec, store: str, selected) -> str:
    """The `pilotwave sweep` command of the map (``spec`` into ``store``) and the `classify`
    command of the selected cell (None: none selected)."""
    lines = [sweep_command(spec, store)]
    if selected is not None:
        lines.append(classify_command(spec.config, selected))
    return ("reproduce this view:<pre style='white-space:pre-wrap;font-size:11px'>"
            + "\n".join(html.escape(s) for s in lines) + "</pre>")
