"""The page's Bokeh figures and the data they draw (no Panel here, no server state).

The map is one ``image`` glyph: the colour layer plus, in the same row of its data source, one
array per hovered quantity (Bokeh's hover reads the pixel of every 2-D array of the row), so a
256 x 256 map is a few hundred kB per update instead of 65,536 glyphs. Classes use the paper's
colours (``analysis.COLORS``), not-yet-computed cells are transparent.
"""

from __future__ import annotations

import math
from typing import Mapping

import numpy as np
import xarray as xr
from bokeh.models import (BoxAnnotation, ColorBar, ColumnDataSource, CustomJSHover, HoverTool,
                          Legend, LegendItem, LinearColorMapper, Range1d)
from bokeh.palettes import Viridis256
from bokeh.plotting import figure

from ..analysis import COLORS, Behavior
from ..plot.maps import stability_curve_points

CLASS_PALETTE = [COLORS[b] for b in Behavior]
CLASS_NAMES = [b.name for b in Behavior]
COLOUR_LABELS = {"behavior": "behaviour", "speed": "|<X>|", "lyapunov": "Lyapunov exponent",
                 "period": "period"}
HOVERED = ("behavior", "speed", "lyapunov", "period")
IMAGE_GEOMETRY = ("x", "y", "dw", "dh", "xc", "yc")   # image columns fixed by the grid
MAP_FRAME = 420          # px, width and height of the map's frame (the browser test relies on it)
MAP_BORDER = 70          # px, left and bottom borders (fixed so a cell's pixel is known)
TOOLS = "pan,wheel_zoom,box_zoom,reset"
LINE_COLOR = "#222222"
WINDOW_COLOR = "#f2c200"


def cell_edges(c: np.ndarray) -> tuple[float, float]:
    """(left, right) edges of an evenly spaced axis of cell centres ``c``."""
    c = np.asarray(c, dtype=float)
    if c.size == 1:
        half = 0.5 if c[0] == 0 else 0.05 * abs(c[0])
    else:
        half = 0.5 * (c[-1] - c[0]) / (c.size - 1)
    return float(c[0] - half), float(c[-1] + half)


def nearest(c: np.ndarray, v: float) -> int | None:
    """Index of the cell of centres ``c`` that contains ``v`` (None outside the map)."""
    lo, hi = cell_edges(c)
    if not lo <= v <= hi:
        return None
    return int(np.argmin(np.abs(np.asarray(c) - v)))


def map_figure() -> tuple[figure, ColumnDataSource, dict[str, LinearColorMapper], ColorBar,
                          ColumnDataSource, ColumnDataSource]:
    """The map: figure, image source, colour mappers by colouring, colour bar, overlay-line
    source and selected-cell source."""
    p = figure(frame_width=MAP_FRAME, frame_height=MAP_FRAME, tools=TOOLS + ",tap",
               min_border_left=MAP_BORDER, min_border_bottom=MAP_BORDER, min_border_right=20,
               min_border_top=30, name="map", title="map", x_range=Range1d(0, 1),
               y_range=Range1d(0, 1))
    class_mapper = LinearColorMapper(palette=CLASS_PALETTE, low=-0.5, high=len(CLASS_PALETTE) - 0.5,
                                     nan_color=(0, 0, 0, 0))
    value_mapper = LinearColorMapper(palette=Viridis256, nan_color=(0, 0, 0, 0))
    src = ColumnDataSource(data=empty_image())
    img = p.image(image="image", x="x", y="y", dw="dw", dh="dh", source=src,
                  color_mapper=class_mapper, name="map-image")
    names = CustomJSHover(code=f"const n = {CLASS_NAMES!r};"
                               " return Number.isFinite(value) ? n[Math.round(value)] : 'not computed';")
    p.add_tools(HoverTool(renderers=[img], tooltips=[
        ("cell", "(@xc{0.0000}, @yc{0.0000})"), ("class", "@behavior{custom}"),
        ("|<X>|", "@speed{0.0000}"), ("Lyapunov", "@lyapunov{0.0000}"),
        ("period", "@period{0.000}")], formatters={"@behavior": names}))
    bar = ColorBar(color_mapper=value_mapper, visible=False, width=12)
    p.add_layout(bar, "right")
    lines = ColumnDataSource(data={"xs": [], "ys": [], "label": []})
    overlay = p.multi_line("xs", "ys", source=lines, color="black", line_width=1.6)
    sel = ColumnDataSource(data={"x": [], "y": [], "w": [], "h": []})
    p.rect("x", "y", "w", "h", source=sel, fill_alpha=0, line_color="white", line_width=2.5)
    p.rect("x", "y", "w", "h", source=sel, fill_alpha=0, line_color="black", line_width=1)
    legend_classes(p, overlay)
    return p, src, {"behavior": class_mapper, "value": value_mapper}, bar, lines, sel


def legend_classes(p: figure, overlay) -> None:
    """A legend of the paper's four classes (and diverged) and the overlay lines, below the
    map (inside the frame it would take the clicks meant for the cells under it)."""
    items = [LegendItem(label={"field": "label"}, renderers=[overlay])]
    for b in Behavior:
        r = p.scatter([math.nan], [math.nan], marker="square", size=12, color=COLORS[b])
        items.append(LegendItem(label=b.name.replace("_", "-"), renderers=[r]))
    p.add_layout(Legend(items=items, location="center", orientation="horizontal",
                        label_text_font_size="8pt", spacing=4, padding=2), "below")


def empty_image() -> dict[str, list]:
    data: dict[str, list] = {"image": [], "x": [], "y": [], "dw": [], "dh": [], "xc": [], "yc": []}
    data.update({n: [] for n in HOVERED})
    return data


def image_data(colour: np.ndarray, hovered: Mapping[str, np.ndarray], xc: np.ndarray,
               yc: np.ndarray) -> dict[str, list]:
    """The image source's row: arrays (n_x, n_y) transposed to Bokeh's (rows = y). The values
    go as float32 (half the bytes to serialise, send and decode on every redraw; class codes
    are exact, and the hover prints 4 digits); the cell centres keep float64."""
    x0, x1 = cell_edges(xc)
    y0, y1 = cell_edges(yc)
    X, Y = np.meshgrid(xc, yc)
    data: dict[str, list] = {"image": [shown_values(colour)], "x": [x0], "y": [y0],
                             "dw": [x1 - x0], "dh": [y1 - y0], "xc": [X], "yc": [Y]}
    data.update({n: [shown_values(hovered[n])] for n in HOVERED})
    return data


def shown_values(v: np.ndarray) -> np.ndarray:
    """A map's (n_x, n_y) values as the image draws them: transposed, float32."""
    return np.ascontiguousarray(np.asarray(v).T, dtype=np.float32)


def same_geometry(shown: Mapping[str, list], data: Mapping[str, list]) -> bool:
    """True when the image source's ``shown`` data already holds ``data``'s grid (the columns
    ``IMAGE_GEOMETRY``): a later snapshot of the same map then sends only the values."""
    return shown.keys() == data.keys() and all(
        len(shown[k]) == len(data[k]) == 1 and np.array_equal(shown[k][0], data[k][0])
        for k in IMAGE_GEOMETRY)


def overlay_lines(x: str, y: str, fixed: Mapping[str, float], model: str, ic: str,
                  xlim: tuple[float, float], ylim: tuple[float, float]
                  ) -> dict[str, list]:
    """The r = r_c curve (paper eq. 5; full model started at rest or as a free walker, as
    ``plot.maps.shows_stability_curve`` decides; (sigma, r) or (A, B) axes)
    and the free-walker speeds X0 = +-sqrt(r - 1) on maps with an X0 axis."""
    out: dict[str, list] = {"xs": [], "ys": [], "label": []}
    ds = xr.Dataset(attrs={**{k: float(v) for k, v in fixed.items()}, "model": model,
                           "initial_condition": ic})
    pts = stability_curve_points(ds, x, y, xlim, ylim)
    if pts is not None:
        out["xs"].append(list(pts[0]))
        out["ys"].append(list(pts[1]))
        out["label"].append("r = r_c")
    if "X0" in (x, y):
        other, lim = (y, ylim) if x == "X0" else (x, xlim)
        if other == "r":
            r = np.linspace(max(min(lim), 1.0), max(max(lim), 1.0), 400)
            branches = [(r, s * np.sqrt(r - 1.0)) for s in (1.0, -1.0)]
        elif fixed.get("r", 0.0) > 1.0:
            v = math.sqrt(fixed["r"] - 1.0)
            line = np.array(lim, dtype=float)
            branches = [(line, np.full(2, s * v)) for s in (1.0, -1.0)]
        else:
            branches = []
        for o, v in branches:
            xs, ys = (v, o) if x == "X0" else (o, v)
            out["xs"].append(list(xs))
            out["ys"].append(list(ys))
            out["label"].append("X0 = ±sqrt(r-1)")
    return out


def series_figure(name: str, ylabel: str, x_range=None) -> tuple[figure, ColumnDataSource,
                                                                 BoxAnnotation]:
    """A time series (x(t) or X(t)) with the analysis window shaded."""
    kw = {"x_range": x_range} if x_range is not None else {}
    p = figure(height=170, width=520, tools=TOOLS, name=name, **kw)
    src = ColumnDataSource(data={"t": [], "v": []})
    p.line("t", "v", source=src, color=LINE_COLOR, line_width=1)
    box = BoxAnnotation(left=0, right=0, fill_color=WINDOW_COLOR, fill_alpha=0.2)
    p.add_layout(box)
    p.yaxis.axis_label = ylabel
    return p, src, box


def phase_figure(name: str) -> tuple[figure, ColumnDataSource]:
    p = figure(height=200, width=200, tools=TOOLS, name=name)
    src = ColumnDataSource(data={"a": [], "b": []})
    p.line("a", "b", source=src, color=COLORS[Behavior.back_and_forth], line_width=0.8)
    return p, src


def wave_figure() -> tuple[figure, ColumnDataSource, ColumnDataSource]:
    """The wave field h(x, t) over the potential with the particle (paper Fig. 1 style)."""
    p = figure(height=220, width=520, tools=TOOLS, name="wave", title="wave field h(x, t)")
    field = ColumnDataSource(data={"x": [], "h": [], "u": []})
    p.varea(x="x", y1=0, y2="h", source=field, fill_color=COLORS[Behavior.stationary],
            fill_alpha=0.3)
    p.line("x", "h", source=field, color=COLORS[Behavior.stationary], line_width=1.4,
           legend_label="h(x, t)")
    p.line("x", "u", source=field, color=COLORS[Behavior.back_and_forth], line_width=1.2,
           legend_label="potential (A/B) cos(Bx), shifted")
    dot = ColumnDataSource(data={"x": [], "h": []})
    p.scatter("x", "h", source=dot, size=10, color=COLORS[Behavior.stationary],
              line_color="black")
    p.legend.location = "top_right"
    p.legend.label_text_font_size = "8pt"
    p.xaxis.axis_label = "x"
    return p, field, dot


def set_colouring(renderer, mappers: dict[str, LinearColorMapper], bar: ColorBar, colour: str,
                  values: np.ndarray) -> None:
    """Switch the image between class colours and a continuous quantity."""
    if colour == "behavior":
        renderer.glyph.color_mapper = mappers["behavior"]
        bar.visible = False
        return
    m = mappers["value"]
    finite = values[np.isfinite(values)]
    lo, hi = (float(finite.min()), float(finite.max())) if finite.size else (0.0, 1.0)
    if not hi > lo:
        hi = lo + 1.0
    m.low, m.high = lo, hi
    renderer.glyph.color_mapper = m
    bar.visible = True
    bar.title = COLOUR_LABELS[colour]
