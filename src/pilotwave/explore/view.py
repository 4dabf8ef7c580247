"""The page: Panel widgets around the Bokeh figures, wired to the jobs (one ``ExploreView`` per
browser session).

Threads: widget and tap callbacks run on the server's event loop holding the document lock;
map chunks and trajectories run on worker threads (``jobs``) and hand their results back with
``Document.add_next_tick_callback``, the one Document method safe to call from another thread.
Only the newest map job's snapshots are drawn, and of those only the latest, at most once a
second (``snapshots.LatestSnapshot``).
"""

from __future__ import annotations

import html
import io
import threading
from functools import partial
from pathlib import Path
from typing import Any

import numpy as np
import panel as pn
from bokeh.events import Tap

from ..analysis import Behavior
from ..analysis.periodicity import signed_wavelengths
from ..errors import ParameterError
from . import figures as F
from .jobs import GATE, MapRunner, MapSnapshot
from .snapshots import LatestSnapshot
from .orbit import Orbit, compute_orbit
from .request import MapRequest, parse_form
from .stored import StoredMap
from .export import map_dataset, map_png, save_store
from .form import Form
from .page_text import (commands_html, counts_text, display_values,
                        initial_form, point_text, status_text, text, thin)

UNSEEN_S = 6.0   # a page's first map is stopped if the browser has not loaded the page by then


class ExploreView:
    """One session's page."""

    def __init__(self, store: Path | None = None) -> None:
        self.doc = pn.state.curdoc
        self.stored = StoredMap.open(store) if store is not None else None
        self.request: MapRequest | None = None
        self.shown: dict[str, Any] | None = None     # what the map draws now (arrays, coords)
        self.selected: dict[str, float] | None = None
        self.orbit: Orbit | None = None
        self._orbit_count = 0
        self.snapshots = LatestSnapshot(self.doc, self._draw_snapshot, held=store is None)
        self._page_seen = False
        self.runner = MapRunner(self._publish)
        self.initial = initial_form(pn.state.session_args or {})
        self._build()
        if self.stored is not None:
            self._show_store()
        else:
            # the first map is computed while the browser loads the page (~1.3 s of a
            # 64 x 64 map's ~10) and drawn once it has loaded (``_page_loaded``); a request
            # that never becomes a page (a readiness probe, a link preview) stops after UNSEEN_S
            self.request_map()
            pn.state.onload(self._page_loaded)
            self.doc.add_timeout_callback(self._drop_if_unseen, int(1000 * UNSEEN_S))

    def _page_loaded(self) -> None:
        """Event loop, the browser's page is ready: draw the map computed so far (or start it
        again if ``_drop_if_unseen`` stopped it)."""
        dropped = not self._page_seen and self.runner.cancelled()
        self._page_seen = True
        if dropped:
            self.request_map()
        self.snapshots.release()

    def _drop_if_unseen(self) -> None:
        if not self._page_seen:
            self.runner.cancel()

    # -- building ------------------------------------------------------------------------
    def _build(self) -> None:
        self.form = Form(self.initial, self._changed)
        self.fields = self.form.fields

        (self.map_fig, self.map_src, self.mappers, self.bar, self.lines,
         self.sel_src) = F.map_figure()
        # found once: a search of the figure's models on every redraw took a quarter of the
        # server's time while a map was computed (py-spy)
        self.map_image = self.map_fig.select_one({"name": "map-image"})
        self.map_fig.on_event(Tap, self._tap)
        self.status = pn.pane.HTML("", css_classes=["pw-status"], width=560)
        self.counts = pn.pane.HTML("", css_classes=["pw-counts"], width=560)
        self.third = pn.widgets.IntSlider(name="third axis", start=0, end=1, value=0,
                                          visible=False, width=400, css_classes=["pw-third"])
        self.third.param.watch(lambda e: self._later(self._show_store), "value")
        self.store_path = pn.widgets.TextInput(name="save the map as a sweep store (on the server)",
                                               value="explore.zarr", width=300,
                                               css_classes=["pw-store-path"])
        self.save_store = pn.widgets.Button(name="save store", button_type="primary",
                                            css_classes=["pw-save-store"])
        self.save_store.on_click(lambda e: self._later(self._save_store))
        self.png = pn.widgets.FileDownload(callback=self._png, filename="explore.png",
                                           label="download PNG", button_type="default",
                                           css_classes=["pw-png"])
        self.save_msg = pn.pane.HTML("", css_classes=["pw-save-msg"], width=560)
        self.commands = pn.pane.HTML("", css_classes=["pw-commands"], width=560)
        middle = pn.Column(self.third, pn.pane.Bokeh(self.map_fig), self.status, self.counts,
                           pn.Row(self.store_path, self.save_store, self.png),
                           self.save_msg, self.commands)

        self.summary = pn.pane.HTML("<i>click a cell of the map to see its orbit</i>",
                                    css_classes=["pw-orbit"], width=540)
        self.cell = pn.pane.HTML("", css_classes=["pw-cell"], width=540)
        self.sel_cell: tuple[int, int] | None = None
        self.x_fig, self.x_src, self.x_box = F.series_figure("x-t", "x")
        self.v_fig, self.v_src, self.v_box = F.series_figure("X-t", "X", self.x_fig.x_range)
        self.v_fig.xaxis.axis_label = "t"
        self.phase = [F.phase_figure(f"phase-{k}") for k in range(3)]
        self.wave_fig, self.wave_src, self.wave_dot = F.wave_figure()
        self.wave_time = pn.widgets.IntSlider(name="wave field at sample", start=0, end=1,
                                              value=0, width=500, css_classes=["pw-wave-time"])
        self.wave_time.param.watch(lambda e: self._later(self._draw_wave), "value")
        self.wave_box = pn.Column(pn.pane.Bokeh(self.wave_fig), self.wave_time, visible=False)
        self.orbit_figures = pn.Column(pn.pane.Bokeh(self.x_fig), pn.pane.Bokeh(self.v_fig),
                                       pn.Row(*(pn.pane.Bokeh(p) for p, _ in self.phase)),
                                       self.wave_box)
        self.right = pn.Column(self.cell, self.summary)
        if self.stored is not None:
            self._show_orbit_figures()
        self.layout = pn.Row(self.form.column, middle, self.right)

    def panel(self) -> pn.Row:
        return self.layout

    def _show_orbit_figures(self) -> None:
        """Put the orbit's figures on the page (once): when the first map is drawn, or at the
        first click if sooner. With the page they cost Chromium ~0.7 s per load, which the
        first map's kernel would rather have (benchmarks/RESULTS.md, "the page's weight")."""
        if self.orbit_figures not in self.right.objects:
            self.right.append(self.orbit_figures)

    # -- the form ------------------------------------------------------------------------
    def _later(self, fn) -> None:
        """Run ``fn`` on the next tick of the event loop, holding the document lock: Panel
        watchers may run without it, and the Bokeh models may only change with it."""
        self.doc.add_next_tick_callback(fn)

    def _changed(self, name: str) -> None:
        self._later(partial(self._apply, name))

    def _apply(self, name: str) -> None:
        self.form.sync_visibility()
        if name == "colour":
            self._redraw()
            return
        if self.stored is not None:
            return
        self.request_map()

    def request_map(self) -> None:
        """Check the form; start the map it asks for (cancelling the running one), or show
        what is wrong beside each bad field and compute nothing."""
        req, errors = parse_form(self.form.values())
        self.form.show_errors(errors)
        if req is None:
            self.runner.cancel()
            self.status.object = text("<b style='color:#b00020'>not computed</b>: fix the "
                                      "fields marked in red")
            return
        self.request = req
        spec = req.spec()
        job = self.runner.submit(spec)
        self.shown = None               # the old map is not this request's: blank until drawn
        self.map_src.data = F.empty_image()
        self.status.object = text(f"map {job}: starting {spec.describe()}")
        xc, yc = spec.axes[0].values, spec.axes[1].values
        xlim, ylim = F.cell_edges(xc), F.cell_edges(yc)
        self.map_fig.x_range.update(start=xlim[0], end=xlim[1])
        self.map_fig.y_range.update(start=ylim[0], end=ylim[1])
        self.map_fig.xaxis.axis_label = req.x.name
        self.map_fig.yaxis.axis_label = req.y.name
        self.map_fig.title.text = ", ".join(f"{k}={v:g}" for k, v in req.fixed.items()) + \
            f"; {req.model}, IC {req.ic}, t_end {req.t_end:g}, preset {req.preset}"
        self.lines.data = F.overlay_lines(req.x.name, req.y.name, req.fixed, req.model, req.ic,
                                          xlim, ylim)
        self.commands.object = text(self._commands_html())
        if self.selected is not None:
            sel = {k: v for k, v in self.selected.items() if k in (req.x.name, req.y.name)}
            i = F.nearest(xc, sel.get(req.x.name, np.nan)) if len(sel) == 2 else None
            j = F.nearest(yc, sel.get(req.y.name, np.nan)) if len(sel) == 2 else None
            if i is not None and j is not None:
                self._select(i, j)

    def _commands_html(self) -> str:
        """The `pilotwave sweep` command of the map and `classify` of the selected cell."""
        if self.stored is not None:
            spec, store = self.stored.spec, str(self.stored.path)
        elif self.request is not None:
            spec, store = self.request.spec(), "explore.zarr"
        else:
            return ""
        return commands_html(spec, store, self.selected)

    # -- the map ---------------------------------------------------------------------------
    def _publish(self, snap: MapSnapshot) -> None:
        """Worker thread: hand the snapshot's display arrays to the event loop (latest only)."""
        shown = {n: snap.shown(n) for n in ("behavior", "sample_mean_velocity_run",
                                            "lyapunov", "period")}
        data = {"job": snap.job, "values": display_values(shown),
                "xc": snap.spec.axes[0].values, "yc": snap.spec.axes[1].values,
                "status": status_text(snap), "raw_behavior": snap.values["behavior"].copy()}
        data["last"] = snap.finished or snap.cancelled or snap.error is not None
        data["level"] = snap.stride
        self.snapshots.put(data)

    def _draw_snapshot(self, data: dict[str, Any]) -> bool:
        """Event loop (``snapshots``): draw a snapshot of the current map job."""
        if data["job"] != self.runner.current() or self.stored is not None:
            return False
        self.shown = data
        self.status.object = text(data["status"])
        self.counts.object = text(counts_text(data["raw_behavior"]))
        self._redraw()
        self._draw_cell()
        if data["last"]:      # on the next tick: the map's last patch goes to the browser first
            self._later(self._show_orbit_figures)
        return True

    def _draw_cell(self) -> None:
        """The map's own class at the selected cell (not a coarse level's stand-in)."""
        if self.sel_cell is None or self.shown is None:
            self.cell.object = text("")
            return
        code = self.shown["raw_behavior"][self.sel_cell]
        name = Behavior(int(code)).name if np.isfinite(code) else "not computed yet"
        self.cell.object = text(f"map at the selected cell: <b class='pw-map-class'>{name}</b>")

    def _redraw(self) -> None:
        if self.shown is None:
            return
        colour = self.fields["colour"].value
        values = self.shown["values"]
        data = F.image_data(values[colour], values, self.shown["xc"], self.shown["yc"])
        if F.same_geometry(self.map_src.data, data):
            # a later snapshot of the same grid: send the browser the values only
            self.map_src.data.update({k: v for k, v in data.items() if k not in F.IMAGE_GEOMETRY})
        else:
            self.map_src.data = data
        F.set_colouring(self.map_image, self.mappers, self.bar, colour, values[colour])

    # -- a store ------------------------------------------------------------------------------
    def _show_store(self) -> None:
        st = self.stored
        assert st is not None
        for w in self.fields.values():
            if w is not self.fields["colour"]:
                w.disabled = True
        if st.third:
            vals = st.third_values
            self.third.visible = True
            self.third.end = max(1, vals.size - 1)
            self.third.name = f"{st.third} = {vals[self.third.value]:g} (index)"
        k = self.third.value if st.third else 0
        arrays = st.slice(k)
        xc, yc = st.coords()
        if yc is None:
            yc = np.array([0.0])
        self.shown = {"job": 0, "values": display_values(arrays), "xc": xc, "yc": yc,
                      "raw_behavior": arrays["behavior"]}
        xlim, ylim = F.cell_edges(xc), F.cell_edges(yc)
        self.map_fig.x_range.update(start=xlim[0], end=xlim[1])
        self.map_fig.y_range.update(start=ylim[0], end=ylim[1])
        self.map_fig.xaxis.axis_label = st.x
        self.map_fig.yaxis.axis_label = st.y or ""
        cfg = st.spec.config
        fixed = dict(st.spec.fixed)
        if st.third:
            fixed[st.third] = float(st.third_values[k])
        self.map_fig.title.text = (f"{st.path.name}: " + ", ".join(f"{a}={v:g}" for a, v in
                                                                   fixed.items())
                                   + f"; {st.ds.attrs.get('model')}, IC {cfg.ic}")
        if st.y:
            self.lines.data = F.overlay_lines(st.x, st.y, fixed, str(st.ds.attrs.get("model")),
                                              cfg.ic, xlim, ylim)
        done, total = st.progress()
        state = "complete" if done == total else f"<b>incomplete</b>: {done} of {total} chunks done"
        self.status.object = text(f"store {html.escape(str(st.path))} ({state}), shown as stored")
        self.counts.object = text(counts_text(arrays["behavior"]))
        self.save_store.disabled = True
        self.commands.object = text(self._commands_html())
        self._redraw()
        self._draw_cell()

    # -- clicking ---------------------------------------------------------------------------
    def _tap(self, event: Tap) -> None:
        if self.shown is None or event.x is None or event.y is None:
            return
        i = F.nearest(self.shown["xc"], float(event.x))
        j = F.nearest(self.shown["yc"], float(event.y))
        if i is None or j is None:
            return
        self._select(i, j)

    def _select(self, i: int, j: int) -> None:
        """Mark cell (i, j) and compute its orbit on a worker thread."""
        if self.stored is not None:
            point = self.stored.point(i, j, self.third.value if self.stored.third else 0)
            config = self.stored.spec.config
            xc, yc = self.shown["xc"], self.shown["yc"]
        else:
            if self.request is None:
                return
            spec = self.request.spec()
            xc, yc = spec.axes[0].values, spec.axes[1].values
            point = dict(self.request.fixed)
            point[self.request.x.name] = float(xc[i])
            point[self.request.y.name] = float(yc[j])
            config = spec.config
        self.selected = point
        self.sel_cell = (i, j)
        self._show_orbit_figures()
        self._draw_cell()
        wx = (F.cell_edges(xc)[1] - F.cell_edges(xc)[0]) / len(xc)
        wy = (F.cell_edges(yc)[1] - F.cell_edges(yc)[0]) / len(yc)
        self.sel_src.data = {"x": [float(xc[i])], "y": [float(yc[j])], "w": [wx], "h": [wy]}
        self._orbit_count += 1
        n = self._orbit_count
        self.summary.object = text(f"<i>computing the orbit at "
                                   f"{html.escape(point_text(point))} ...</i>")
        self.commands.object = text(self._commands_html())

        def work() -> None:
            try:
                orbit: Orbit | str = compute_orbit(point, config, GATE)
            except ParameterError as exc:
                orbit = str(exc)
            except Exception as exc:  # noqa: BLE001 - shown on the page, the server lives
                orbit = f"{type(exc).__name__}: {exc}"
            self.doc.add_next_tick_callback(partial(self._draw_orbit, n, orbit))

        threading.Thread(target=work, name=f"pilotwave-orbit-{n}", daemon=True).start()

    def _draw_orbit(self, n: int, orbit: Orbit | str) -> None:
        if n != self._orbit_count:
            return
        if isinstance(orbit, str):
            self.summary.object = text(f"<b style='color:#b00020'>no orbit</b>: {html.escape(orbit)}")
            return
        self.orbit = orbit
        f = orbit.features
        period = (f"period T = <span class='pw-period'>{f['period']:.4g}</span>, "
                  f"{signed_wavelengths(f['wavelengths_per_period'])} wavelengths per period"
                  if np.isfinite(f["period"]) else "no period")
        lyap = f"{f['lyapunov']:.4g}" if np.isfinite(f["lyapunov"]) else "not computed"
        self.summary.object = text(
            f"orbit: <b class='pw-class'>{orbit.behavior}</b> at "
            f"{html.escape(point_text(orbit.point))}<br>{period}; Lyapunov exponent {lyap}; "
            f"|&lt;X&gt;| = {abs(f['sample_mean_velocity_run']):.4g}<ul style='margin:2px'>"
            + "".join(f"<li>{html.escape(r)}</li>" for r in orbit.reasons)
            + f"</ul><small>computed in {orbit.compute_s:.2f} s</small>")
        idx = orbit.line_indices()
        t = orbit.time[idx]
        self.x_src.data = {"t": t, "v": orbit.samples[idx, 0]}
        self.v_src.data = {"t": t, "v": orbit.samples[idx, 1]}
        self.v_fig.yaxis.axis_label = orbit.variables[1]
        for box in (self.x_box, self.v_box):
            box.left, box.right = orbit.t_window, orbit.t_end
        self._draw_phase(orbit)
        self.wave_box.visible = orbit.has_wave_field
        if orbit.has_wave_field:
            self.wave_time.end = orbit.time.size - 1
            self.wave_time.value = orbit.time.size - 1
            self._draw_wave()

    def _draw_phase(self, orbit: Orbit) -> None:
        w = orbit.time >= orbit.t_window
        s = orbit.samples[w]
        names = orbit.variables
        if orbit.model == "lowmemory" or len(names) < 4:
            wl = 2 * np.pi / orbit.point["B"] if orbit.point["B"] > 0 else np.inf
            pairs = [(np.mod(s[:, 0], wl) if np.isfinite(wl) else s[:, 0], s[:, 1],
                      "x mod 2pi/B", names[1])]
        else:
            pairs = [(s[:, a], s[:, b], names[a], names[b]) for a, b in ((1, 2), (1, 3), (2, 3))]
        for k, (p, src) in enumerate(self.phase):
            if k < len(pairs):
                a, b, na, nb = pairs[k]
                keep = thin(a, b)
                src.data = {"a": a[keep], "b": b[keep]}
                p.xaxis.axis_label, p.yaxis.axis_label = na, nb
                p.visible = True
            else:
                p.visible = False

    def _draw_wave(self) -> None:
        o = self.orbit
        if o is None or not o.has_wave_field:
            return
        k = int(self.wave_time.value)
        xs, h = o.wave(k)
        A, B = o.point["A"], o.point["B"]
        base = float(np.min(h)) - 0.3
        u = (A / B) * np.cos(B * xs) if B > 0 else np.zeros_like(xs)
        span = float(np.ptp(u)) or 1.0
        u = base - 0.2 - (u - u.min()) / span * 0.8
        self.wave_src.data = {"x": xs, "h": h, "u": u}
        x_d = float(o.samples[k, 0])
        self.wave_dot.data = {"x": [x_d], "h": [float(np.interp(x_d, xs, h))]}
        self.wave_fig.title.text = f"wave field h(x, t) at t = {o.time[k]:.2f}"

    # -- leaving with something ---------------------------------------------------------------
    def _png(self) -> io.BytesIO:
        """The current map as a paper-style figure (``pilotwave.plot``)."""
        if self.shown is None:
            return io.BytesIO()
        return map_png(map_dataset(*self._axes(), self.shown["xc"], self.shown["yc"],
                                   self.shown["values"], self._attrs()),
                       self.fields["colour"].value)

    def _axes(self) -> tuple[str, str]:
        if self.stored is not None:
            return self.stored.x, self.stored.y or "row"
        assert self.request is not None
        return self.request.x.name, self.request.y.name

    def _attrs(self) -> dict[str, object]:
        """model, initial condition and fixed values of the map shown (figure titles)."""
        if self.stored is not None:
            st = self.stored
            attrs = {k: float(v) for k, v in st.spec.fixed.items()}
            if st.third:
                attrs[st.third] = float(st.third_values[self.third.value])
            return attrs | {"model": str(st.ds.attrs.get("model")), "initial_condition": st.spec.config.ic}
        assert self.request is not None
        return dict(self.request.fixed) | {"model": self.request.model,
                                           "initial_condition": self.request.ic}

    def _save_store(self, event: Any = None) -> None:
        if self.request is None:
            return
        spec = self.request.spec()
        path = self.store_path.value.strip()
        self.save_msg.object = text(f"writing {html.escape(path)} (the sweep engine, resumable) ...")

        def work() -> None:
            msg = save_store(spec, path)
            self.doc.add_next_tick_callback(partial(setattr, self.save_msg, "object", text(msg)))

        threading.Thread(target=work, name="pilotwave-save", daemon=True).start()
