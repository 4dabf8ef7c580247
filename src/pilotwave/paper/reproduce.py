"""`pilotwave reproduce`: run every recipe through the ordinary sweep and plot code.

Each figure is drawn to ``DIR/figN.png`` and ``DIR/figN.pdf``; the sweeps behind it are Zarr
stores in ``DIR/stores/``. A rerun resumes unfinished stores and reuses finished ones, so a
second run only redraws.
"""

from __future__ import annotations

import math
import time
from pathlib import Path

import numpy as np

from ..config import PRESET, T_END
from ..errors import ParameterError
from ..model import Params
from ..simulation import simulate
from ..warmup import CompileAhead
from .recipes import FIGURES, Figure, MapPanel
from .runner import (BAR_STEPS, MIN_CHUNK, STORE_DIR, Options, chunk_size_for,  # noqa: F401
                     clip_range, curve, dip_and_peak, note, run_map, run_trajectory,
                     store_path)  # (the runner's names, re-exported: their old home)

# ---------------------------------------------------------------------------------------------
# figure builders: each returns a matplotlib Figure


def _grid_figure(n: int, columns: int, width: float = 4.2, height: float = 3.4):
    # imported here: pilotwave.plot loads matplotlib (heavy), needed only to draw
    from ..plot.style import new_figure

    rows = math.ceil(n / columns)
    fig = new_figure(width * columns, height * rows)
    return fig, rows


def label_panel(ax, label: str) -> None:
    """Prefix the title the plot drew with "(label)"; a centred title moves to the left, a
    right-hand one (placed there to clear a legend above the axes) stays right."""
    texts = {loc: ax.get_title(loc=loc) for loc in ("center", "left", "right")}
    loc = "right" if texts["right"] else "left"
    title = texts["right"] or texts["center"] or texts["left"]
    for where in texts:
        ax.set_title("", loc=where)
    ax.set_title(f"({label}) {title}".rstrip(), loc=loc, fontsize=9)


def point_title(point: tuple[float, float, float, float]) -> str:
    return r"$(A, B, \sigma, r) = $" + "({:g}, {:g}, {:g}, {:g})".format(*point)


def build_fig1(fig_spec: Figure, opts: Options):
    # imported here: pilotwave.plot loads matplotlib (heavy), needed only to draw
    from ..plot import schematic

    panel = fig_spec.panels[0]
    A, B, sigma, r = panel.point
    ds = simulate(Params(sigma, r, A, B), "walker", t_end=min(opts.t_end, 200.0), dt_out=0.1,
                  preset=opts.preset)
    state = [float(ds[v][-1]) for v in ("x", "X", "Y", "Z")]
    return schematic(state, Params(sigma, r, A, B))


def build_fig2(fig_spec: Figure, opts: Options):
    # imported here: pilotwave.plot loads matplotlib (heavy), needed only to draw
    from ..plot import stability_summary

    return stability_summary()


OVERLAY_GIDS = ("stability_curve", "free_walker")
LEGEND_ENTRY_INCHES = 2.0     # width of one entry of the figure legend (the longest: r = r_c)


def figure_legend(fig, axes, codes: list[np.ndarray]) -> None:
    """One legend below all panels: every class drawn in any map and every overlay line drawn
    in any panel (by label, once each), so no panel gets a legend of its own that would push
    the columns apart or miss an overlay drawn elsewhere."""
    # imported here: pilotwave.plot loads matplotlib (heavy), needed only to draw
    from ..plot.style import behavior_handles

    present = np.concatenate([np.ravel(c) for c in codes]) if codes else None
    handles = behavior_handles(present) if codes else []
    seen: dict[str, object] = {}
    for ax in axes:
        for line in ax.get_lines():
            label = line.get_label()
            if line.get_gid() in OVERLAY_GIDS and not label.startswith("_"):
                seen.setdefault(label, line)
    handles += list(seen.values())
    if handles:
        per_row = max(1, int(fig.get_size_inches()[0] // LEGEND_ENTRY_INCHES))
        fig.legend(handles=handles, loc="outside lower center", ncol=min(len(handles), per_row),
                   frameon=False, handlelength=1.6)


def build_maps_and_trajectories(fig_spec: Figure, opts: Options):
    """Figs. 3, 5, 6, 8: maps (and trajectories) on a grid of panels, one legend below."""
    # imported here: pilotwave.plot loads matplotlib (heavy), needed only to draw
    from ..plot import behavior_map, space_time, velocity_map

    fig, rows = _grid_figure(len(fig_spec.panels), fig_spec.columns)
    axes = fig.subplots(rows, fig_spec.columns, squeeze=False).ravel()
    codes = []
    for ax, panel in zip(axes, fig_spec.panels):
        if isinstance(panel, MapPanel):
            ds = run_map(panel, opts)
            if panel.kind == "velocity":
                velocity_map(ds, ax=ax)
            else:
                behavior_map(ds, ax=ax, legend=False)
                codes.append(ds["behavior"].values)
        else:
            ds = run_trajectory(panel, opts, dt_out=0.05)
            space_time(ds, ax=ax, t_range=clip_range(panel.t_range, opts.t_end))
            ax.set_title(point_title(panel.point))
        if len(fig_spec.panels) > 1:
            label_panel(ax, panel.label)
    for ax in axes[len(fig_spec.panels):]:
        ax.set_visible(False)
    figure_legend(fig, axes, codes)
    return fig


INSET_FREE = 0.62   # fig4: fraction of the axes height the data keeps below an inset


def build_fig4(fig_spec: Figure, opts: Options):
    """Space-time (with inset for b) beside the (X, Y, Z) phase portrait, one row per panel."""
    # imported here: pilotwave.plot loads matplotlib (heavy), needed only to draw
    from ..plot import phase_space, space_time
    from ..plot.style import new_figure

    n = len(fig_spec.panels)
    fig = new_figure(10.0, 3.3 * n)
    gs = fig.add_gridspec(n, 2, width_ratios=[1.75, 1.0], wspace=0.0)   # the 3-D cell about square
    for i, panel in enumerate(fig_spec.panels):
        ds = run_trajectory(panel, opts, dt_out=0.01)
        ax = fig.add_subplot(gs[i, 0])
        t_range = clip_range(panel.t_range, opts.t_end)
        space_time(ds, ax=ax, t_range=t_range)
        ax.set_title(point_title(panel.point))
        label_panel(ax, panel.label)
        if panel.inset is not None:
            lo, hi = clip_range(panel.inset, opts.t_end)
            y0, y1 = ax.get_ylim()             # data in the lower 62 %, the inset above it
            ax.set_ylim(y0, y0 + (y1 - y0) / INSET_FREE)
            ins = ax.inset_axes([0.6, INSET_FREE + 0.04, 0.38, 0.94 - INSET_FREE])
            space_time(ds, ax=ins, t_range=(lo, hi), max_lines=40)
            ins.set_title("")
            ins.tick_params(labelsize=6)
            ins.set_xlabel("")
            ins.set_ylabel("")
            ins.set_gid("inset")
        ax3 = fig.add_subplot(gs[i, 1], projection="3d")
        phase_space(ds, ax=ax3, t_range=t_range)
        ax3.set_box_aspect(None, zoom=0.95)
        ax3.set_anchor("W")   # against the space-time panel: no blank gap between them
    return fig


def build_fig7(fig_spec: Figure, opts: Options):
    """(a) classes and (b) |<X>| over (B, X0); (c) the two curves, under (a) with the same B
    range; (d), (e) the velocity series at the walker curve's dip and the rest curve's first
    small peak, marked in (c) by labelled arrows pointing at the curves."""
    # imported here: pilotwave.plot loads matplotlib (heavy), needed only to draw
    from ..model import InitialCondition
    from ..plot import behavior_map, velocity_map, velocity_series
    from ..plot.maps import edges
    from ..plot.style import new_figure

    panels = {p.label: p for p in fig_spec.panels}
    fig = new_figure(11.0, 9.0)
    gs = fig.add_gridspec(2, 2, height_ratios=[1.0, 1.0])
    grid = run_map(panels["a"], opts)
    maps = []
    for k, (draw, lab) in enumerate(((behavior_map, "a"), (velocity_map, "b"))):
        a = fig.add_subplot(gs[0, k])
        draw(grid, ax=a, **({"legend": False} if lab == "a" else {}))
        if a.get_legend() is not None:     # the figure's legend below names the overlays
            a.get_legend().remove()
        label_panel(a, lab)
        maps.append(a)
    walker = run_map(panels["c"], opts)
    rest = run_map(panels["c0"], opts)
    ax = fig.add_subplot(gs[1, 0])
    curves = {}
    for key, ds, style, color, lab in (("walker", walker, "-.", "#1f4fd6", r"$X_0=\sqrt{r-1}$"),
                                       ("rest", rest, "-", "#d62728", r"$X_0=0$")):
        B, v, _ = curve(ds)
        ax.plot(B, v, style, color=color, label=lab, lw=1.2)
        curves[key] = (B, v)
    bx = edges(grid["B"].values, "B")
    for a in maps + [ax]:                    # one B range for (a), (b) and (c)
        a.set_xlim(bx.min(), bx.max())
    ax.set_ylim(0.0, 1.15)
    ax.set_xlabel(r"$B$")
    ax.set_ylabel(r"$|\langle X\rangle|/\sqrt{r-1}$")
    ax.legend(frameon=False, loc="lower left")
    ax.set_title("(c) " + r"$A=1,\ \sigma=r=10$", loc="left", fontsize=9)
    codes = [grid["behavior"].values]
    figure_legend(fig, maps, codes)
    b_dip, b_peak = dip_and_peak(walker, rest)
    fixed = panels["c"].fixed
    right = gs[1, 1].subgridspec(2, 1)
    dx = 0.05 * (bx.max() - bx.min())      # (d) to the left, (e) to the right: apart even at one B
    marks = ((b_dip, 3.0, "d", "walker", 0.25, -dx), (b_peak, 0.0, "e", "rest", 0.45, dx))
    for k, (B, X0, lab, key, rise, shift) in enumerate(marks):
        a = fig.add_subplot(right[k, 0])
        if B is None:
            a.text(0.5, 0.5, f"({lab}) no such point on this grid", ha="center",
                   transform=a.transAxes)
            a.set_axis_off()
            continue
        cb, cv = curves[key]
        y = float(np.interp(B, cb, cv))
        ax.annotate(f"({lab})", xy=(B, y), xytext=(B + shift, min(y + rise, 1.1)), ha="center",
                    fontsize=8, arrowprops=dict(arrowstyle="->", lw=0.9),
                    gid=f"arrow_{lab}")
        ds = simulate(Params(fixed["sigma"], fixed["r"], fixed["A"], B),
                      InitialCondition("custom", X0=X0), t_end=opts.t_end, dt_out=0.01,
                      preset=opts.preset)
        velocity_series(ds, ax=a, t_range=clip_range((1950.0, 2000.0), opts.t_end))
        a.set_title(f"({lab}) $B = {B:.3f}$, $X_0 = {X0:g}$", loc="left", fontsize=9)
    return fig


BUILDERS = {"fig1": build_fig1, "fig2": build_fig2, "fig3": build_maps_and_trajectories,
            "fig4": build_fig4, "fig5": build_maps_and_trajectories,
            "fig6": build_maps_and_trajectories, "fig7": build_fig7,
            "fig8": build_maps_and_trajectories}


def reproduce(out: str | Path, *, quick: bool = False, only: list[str] | None = None,
              grid: int | None = None, t_end: float = T_END, preset: str = PRESET,
              scheduler: str | None = None, progress: bool = True,
              report: str | Path | bool | None = True, early_exit: bool = True) -> dict[str, object]:
    """Draw the paper's figures (``only``: a subset, e.g. ["fig5"]) into ``out`` and write the
    report on them (``report``: True for ``out/report.md``, a path, or False/None for none).
    ``progress``: a line on stderr as each store starts and ends and while kernels compile,
    and a bar per store on a terminal."""
    # imported here: pilotwave.plot loads matplotlib (heavy), needed only to draw
    from ..plot import save
    from ..sweep.progress import COMPILING, bar_is_live, on_compile

    names = list(FIGURES) if not only else list(only)
    for name in names:
        if name not in FIGURES:
            raise ParameterError("only", name, f"must be one of {', '.join(FIGURES)}")
    opts = Options(Path(out), quick=quick, grid=grid, t_end=t_end, preset=preset,
                   scheduler=scheduler, progress=progress, early_exit=bool(early_exit))
    opts.out.mkdir(parents=True, exist_ok=True)
    written: dict[str, list[str]] = {}
    seconds: dict[str, float] = {}
    current = [""]
    compiles = [0]

    def compiling() -> None:
        compiles[0] += 1
        if not bar_is_live():    # a bar says it in its label
            note(opts, f"{current[0]}: {COMPILING}; later runs load them from the disk cache"
                 if compiles[0] == 1 else f"{current[0]}: compiling another kernel (once)")

    def compiled(s: float) -> None:
        if not bar_is_live():
            note(opts, f"{current[0]}: kernels compiled in {s:.0f} s")

    # on a cold cache, the kernels compile in worker processes, two at a time, while the
    # first figures are drawn (a cluster's workers compile their own)
    needs = [w for name in names for w in warmups_of(name)] if scheduler is None else []
    with on_compile(compiling, compiled), CompileAhead(needs) as ahead:
        if ahead.running:
            note(opts, f"compiling {len(ahead.running)} kernels ahead, in parallel (once; later "
                 f"runs load them from the disk cache): {', '.join(ahead.running)}")
        for name in names:
            current[0] = name
            t0 = time.perf_counter()
            waited = ahead.wait(warmups_of(name))
            if waited >= 1.0:
                note(opts, f"{name}: waited {waited:.0f} s for its kernels to compile")
            fig = BUILDERS[name](FIGURES[name], opts)
            add_suptitle(fig, f"{name}: {FIGURES[name].caption}")
            paths = []
            for suffix in (".png", ".pdf"):
                path = opts.out / f"{name}{suffix}"
                fig_path = save(fig, path) if suffix == ".pdf" else _save_keep(fig, path)
                paths.append(str(fig_path))
            written[name] = paths
            seconds[name] = time.perf_counter() - t0
            note(opts, f"{name}: drawn in {seconds[name]:.1f} s ({', '.join(paths)})")
        summary: dict[str, object] = {"out": str(opts.out), "figures": written, "seconds": seconds,
                                      "sweep_seconds": opts.timings, "resolution": opts.resolution}
        if report is not None and report is not False:
            from .report import write_report

            current[0] = "report"
            path = opts.out / REPORT_NAME if report is True else Path(report)
            summary["report"] = str(write_report(opts, path, names))
            note(opts, f"report written to {summary['report']}")
    return summary


REPORT_NAME = "report.md"


def warmups_of(name: str) -> list[str]:
    """The kernels (``warmup`` names) that drawing figure ``name`` runs: the one-trajectory
    kernel (trajectory panels, the report's points) and the lane kernel of each map panel's
    model."""
    maps = [f"lanes-{p.model}" for p in FIGURES[name].panels if isinstance(p, MapPanel)]
    return list(dict.fromkeys(["rows-full", *maps]))


def add_suptitle(fig, text: str) -> None:
    """The figure's title, wrapped to the figure's width (a long caption would run off both
    sides of a narrow figure); a ``$...$`` math segment is never split."""
    # imported here: pilotwave.plot loads matplotlib (heavy), needed only to draw
    import re

    chars = max(30, int(fig.get_size_inches()[0] * 11))   # ~ 10 pt characters per line
    lines, line = [], ""
    for word in re.findall(r"\S*\$[^$]*\$\S*|\S+", text):
        if line and len(line) + 1 + len(word) > chars:
            lines.append(line)
            line = word
        else:
            line = f"{line} {word}" if line else word
    fig.suptitle("\n".join(lines + [line]), fontsize=10)


def _save_keep(fig, path: Path) -> str:
    """Write a PNG without closing the figure (the PDF is written next)."""
    path.parent.mkdir(parents=True, exist_ok=True)
    fig.savefig(path, dpi=150)
    return str(path)
