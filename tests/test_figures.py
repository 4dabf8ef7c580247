"""Figures ready for a paper: every text inside the canvas, a legend entry for every overlay
drawn, the overlays where the paper has them, nothing hidden under an inset or a label.

The paper's figure builders run here on synthetic sweeps and trajectories (``run_map``,
``run_trajectory`` and ``simulate`` replaced), so the layout is tested without integrating;
``tests/test_paper.py`` runs the same builders on real (tiny) sweeps.
"""

from __future__ import annotations

import math

import matplotlib

matplotlib.use("Agg")

import numpy as np  # noqa: E402
import pytest  # noqa: E402
import xarray as xr  # noqa: E402
from matplotlib.backends.backend_agg import FigureCanvasAgg  # noqa: E402
from matplotlib.text import Text  # noqa: E402

from pilotwave.analysis.classify import Behavior, cf_attrs  # noqa: E402
from pilotwave.paper import FIGURES, MapPanel  # noqa: E402
import importlib  # noqa: E402

rp = importlib.import_module("pilotwave.paper.reproduce")   # the module, not the function

OVERLAYS = ("stability_curve", "free_walker")


# --------------------------------------------------------------------------------------------
# the checks


def renderer(fig):
    canvas = FigureCanvasAgg(fig)
    canvas.draw()
    return canvas.get_renderer()


def drawn_texts(fig) -> list[tuple[str, object]]:
    """(text, window extent) of every non-empty text the figure draws (a tick label outside
    the view is not drawn, so it is not counted)."""
    seen = []
    original = Text.draw

    def draw(self, rend):
        original(self, rend)
        if self.get_visible() and self.get_text().strip():
            seen.append((self.get_text(), self.get_window_extent(rend)))

    Text.draw = draw
    try:
        renderer(fig)
    finally:
        Text.draw = original
    return seen


def assert_text_inside_canvas(fig) -> None:
    """Every drawn text's window extent lies inside the figure (1 px of slack)."""
    drawn = drawn_texts(fig)
    assert drawn
    box = fig.bbox
    for text, e in drawn:
        assert (e.x0 >= box.x0 - 1 and e.x1 <= box.x1 + 1 and e.y0 >= box.y0 - 1
                and e.y1 <= box.y1 + 1), (text[:60], e.bounds, box.bounds)


def legend_labels(fig) -> set[str]:
    legends = list(fig.legends) + [ax.get_legend() for ax in fig.axes if ax.get_legend()]
    return {t.get_text() for lg in legends for t in lg.get_texts()}


def overlay_lines(fig, gid: str | None = None) -> list:
    return [ln for ax in fig.axes for ln in ax.get_lines()
            if ln.get_gid() in (OVERLAYS if gid is None else (gid,))]


def assert_every_overlay_in_a_legend(fig) -> None:
    labels = legend_labels(fig)
    for line in overlay_lines(fig):
        named = [ln.get_label() for ln in overlay_lines(fig, line.get_gid())
                 if not ln.get_label().startswith("_")]
        assert named and all(n in labels for n in named), (line.get_gid(), named, labels)


def panel_axes(fig, label: str):
    """The axes whose title starts with "(label)"."""
    for ax in fig.axes:
        for loc in ("left", "center", "right"):
            if ax.get_title(loc=loc).startswith(f"({label})"):
                return ax
    raise AssertionError(f"no panel ({label})")


# --------------------------------------------------------------------------------------------
# synthetic stand-ins for the sweeps and trajectories


def fake_map(panel: MapPanel, opts) -> xr.Dataset:
    dims = tuple(a.name for a in panel.axes)
    coords = {a.name: np.linspace(a.start, a.stop, 9 if len(panel.axes) == 2 else 60)
              for a in panel.axes}
    shape = tuple(len(c) for c in coords.values())
    rng = np.random.default_rng(len(panel.store_name))
    if len(dims) == 1:        # a Fig. 7(c) strip: runaway walkers with a dip and a peak
        B = coords[dims[0]]
        behavior = np.full(shape, Behavior.runaway, dtype=np.int8)
        v = 3.0 * (0.8 + 0.15 * np.cos(3 * B) - 0.4 * np.exp(-((B - 3.0) / 0.2) ** 2))
    else:
        behavior = rng.integers(0, 4, size=shape).astype(np.int8)
        v = np.where(behavior == Behavior.runaway, 3.0, 0.0) + 0.1 * rng.random(shape)
    ds = xr.Dataset(coords={d: np.asarray(c, dtype=np.float64) for d, c in coords.items()})
    ds["behavior"] = (dims, behavior, cf_attrs())
    for name in ("mean_velocity", "sample_mean_velocity", "sample_mean_velocity_run"):
        ds[name] = (dims, v)
    ds.attrs.update(model=panel.model, initial_condition=panel.ic, swept=" ".join(dims),
                    **panel.fixed)
    return ds


def fake_trajectory(A: float, B: float, sigma: float, r: float, t_end: float, dt: float = 0.05):
    t = np.arange(0.0, t_end + dt / 2, dt)
    x = math.pi / B + 1.2 * np.sin(1.7 * t) + 0.002 * t * np.sin(0.01 * t)
    X = np.gradient(x, t)
    ds = xr.Dataset({"x": ("time", x), "X": ("time", X), "Y": ("time", np.cos(1.3 * t)),
                     "Z": ("time", 5 + np.sin(t))}, coords={"time": t})
    ds.attrs.update(A=A, B=B, sigma=sigma, r=r, model="full", initial_condition="stationary")
    return ds


@pytest.fixture(scope="module")
def built(tmp_path_factory):
    """``built(name)``: the paper's figure ``name`` drawn from the stand-ins (once per module)."""
    cache: dict[str, object] = {}
    opts = rp.Options(out=tmp_path_factory.mktemp("fig"), t_end=2000.0, progress=False)
    with pytest.MonkeyPatch.context() as mp:
        mp.setattr(rp, "run_map", fake_map)
        mp.setattr(rp, "run_trajectory",
                   lambda panel, opts, dt_out=0.01: fake_trajectory(*panel.point, opts.t_end))
        mp.setattr(rp, "simulate", lambda p, ic, t_end, dt_out, preset="default":
                   fake_trajectory(p.A, p.B, p.sigma, p.r, t_end, dt_out))

        def get(name: str):
            if name not in cache:
                fig = rp.BUILDERS[name](FIGURES[name], opts)
                rp.add_suptitle(fig, f"{name}: {FIGURES[name].caption}")
                cache[name] = fig
            return cache[name]

        yield get


# --------------------------------------------------------------------------------------------
# the paper's figures


@pytest.mark.parametrize("name", list(FIGURES))
def test_every_text_inside_the_canvas_and_every_overlay_in_a_legend(name, built):
    fig = built(name)
    assert_text_inside_canvas(fig)
    assert_every_overlay_in_a_legend(fig)


@pytest.mark.parametrize("name, panels, gid", [
    ("fig3", "abc", "stability_curve"),          # "The black curve in panels (a)-(c)"
    # "The black curve shows the linear stability curve"; at (sigma, r) = (20, 50) and (10, 100)
    # (d, e) the curve AB = (r-1)(sigma+1)/sigma = 51, 109 lies beyond A <= 4, B <= 10
    ("fig5", "abcf", "stability_curve"),
    ("fig6", "ab", "stability_curve"),           # the text reads the black curve of Fig. 6(b)
    ("fig6", "cdef", "free_walker"),             # "black horizontal solid lines ... +-sqrt(r-1)"
    ("fig7", "a", "free_walker"),                # "The black horizontal line ... sqrt(r-1)"
])
def test_overlays_where_the_paper_has_them(name, panels, gid, built):
    fig = built(name)
    for label in panels:
        ax = panel_axes(fig, label)
        assert [ln for ln in ax.get_lines() if ln.get_gid() == gid], (name, label, gid)


def test_fig4_potential_maxima_black_and_the_inset_hides_no_data(built):
    fig = built("fig4")
    ax = panel_axes(fig, "b")
    (inset,) = [c for c in ax.child_axes if c.get_gid() == "inset"]
    r = renderer(fig)
    box = inset.get_window_extent(r)
    (line,) = [ln for ln in ax.get_lines() if ln.get_gid() != "free_walker"][:1]
    pts = ax.transData.transform(np.column_stack(line.get_data()))
    inside = ((pts[:, 0] > box.x0) & (pts[:, 0] < box.x1) & (pts[:, 1] > box.y0)
              & (pts[:, 1] < box.y1))
    assert not inside.any()
    for a in fig.axes:
        for c in a.collections:
            if c.get_gid() == "potential_maxima":
                assert np.allclose(c.get_colors()[:, :3], 0.0)


def test_fig4_phase_portraits_are_large_and_beside_their_time_series(built):
    """Each (X, Y, Z) portrait (with its labels) takes over a quarter of the width, sits
    within 5 % of the width of its space-time panel (no blank gap) and inside the canvas."""
    fig = built("fig4")
    r = renderer(fig)
    width = fig.bbox.width
    flat = sorted((a for a in fig.axes if a.name != "3d" and a.get_gid() != "inset"
                   and a.get_visible()), key=lambda a: -a.get_position().y0)
    cubes = sorted((a for a in fig.axes if a.name == "3d"), key=lambda a: -a.get_position().y0)
    assert len(flat) == len(cubes) == 4
    for a, cube in zip(flat, cubes):
        t = cube.get_tightbbox(r)
        assert t.width / width > 0.25
        assert 0.0 <= (t.x0 - a.get_window_extent(r).x1) / width < 0.05
        assert t.x1 <= fig.bbox.x1 + 1 and t.x0 >= fig.bbox.x0 - 1


def test_fig7_arrows_are_labelled_apart_and_point_at_the_curves(built):
    fig = built("fig7")
    ax = panel_axes(fig, "c")
    arrows = {t.get_gid(): t for t in ax.texts if str(t.get_gid()).startswith("arrow_")}
    assert set(arrows) == {"arrow_d", "arrow_e"}
    r = renderer(fig)
    d, e = (arrows[k].get_window_extent(r) for k in ("arrow_d", "arrow_e"))
    assert not d.overlaps(e)
    for key, curve in (("arrow_d", 0), ("arrow_e", 1)):
        B, y = arrows[key].xy
        xs, ys = ax.get_lines()[curve].get_data()
        assert y == pytest.approx(np.interp(B, xs, ys))      # the tip is on the curve
    # (c) has the B range of (a)
    assert ax.get_xlim() == pytest.approx(panel_axes(fig, "a").get_xlim())
    assert ax.get_xlim() == pytest.approx(panel_axes(fig, "b").get_xlim())
    labels = legend_labels(fig)
    assert not any(r"\pm" in t for t in labels)                 # only +sqrt(r-1) is drawn
    titles = [a.get_title(loc=loc) for a in fig.axes for loc in ("left", "center", "right")]
    assert not any("|<" in t for t in titles + [fig.get_suptitle()])


def test_single_panel_figures_carry_no_panel_letter(built):
    fig = built("fig8")
    assert not any(ax.get_title(loc=loc).startswith("(a)") for ax in fig.axes
                   for loc in ("left", "center", "right"))


@pytest.mark.parametrize("name", ["fig3", "fig5"])
def test_map_columns_evenly_spaced(name, built):
    """One figure legend below the panels, none beside (a) pushing the columns apart."""
    fig = built(name)
    renderer(fig)
    assert fig.legends and not any(ax.get_legend() for ax in fig.axes)
    top = sorted((ax for ax in fig.axes if ax.get_visible()),
                 key=lambda a: (-round(a.get_position().y0, 2), a.get_position().x0))[:3]
    x0 = [a.get_position().x0 for a in top]
    widths = [a.get_position().width for a in top]
    gaps = np.diff(x0)
    assert max(gaps) - min(gaps) < 0.02 and max(widths) - min(widths) < 0.02


def test_captions_use_mathtext():
    for fig in FIGURES.values():
        for word in ("sigma", "|<X>|"):
            plain = fig.caption.replace(r"\sigma", "")
            assert word not in plain, (fig.name, fig.caption)


# --------------------------------------------------------------------------------------------
# the other figures


def test_schematic_labels_clear_the_wave():
    from pilotwave.model import Params
    from pilotwave.plot import schematic
    from pilotwave.plot.theory import wave_field

    state = (math.pi / 0.5 + 0.7, 2.8, 2.9, 1.5)
    fig = schematic(state, Params(10.0, 10.0, 1.0, 0.5))
    assert_text_inside_canvas(fig)
    ax = fig.axes[0]
    r = renderer(fig)
    x = np.linspace(*ax.get_xlim(), 400)
    crest = ax.transData.transform(np.column_stack([x, wave_field(x, state, 10.0)]))
    for t in ax.texts:
        if t.get_text().startswith(("propulsion", "drag")):
            e = t.get_window_extent(r)
            under = crest[(crest[:, 0] >= e.x0) & (crest[:, 0] <= e.x1), 1]
            assert under.size and e.y0 > under.max(), t.get_text()


def test_simulate_plot_shows_a_readable_window_and_the_whole_run():
    from pilotwave.plot import trajectory_panel
    from pilotwave.plot.trajectory import SHOWN_WINDOW

    ds = fake_trajectory(1.0, 5.0, 8.0, 15.0, 2000.0, dt=0.1)
    fig = trajectory_panel(ds)
    assert_text_inside_canvas(fig)
    (over,) = [a for a in fig.axes if a.get_gid() == "overview"]
    assert over.get_xlim() == pytest.approx((0.0, 2000.0))
    shown = [a for a in fig.axes if a is not over]
    for a in shown:
        lo, hi = a.get_xlim()
        assert hi == pytest.approx(2000.0) and hi - lo == pytest.approx(SHOWN_WINDOW, rel=0.01)


def test_localisation_regime_names_inside_and_clear_of_the_markers():
    from pilotwave.plot.ensemble import localisation_figure

    S = np.linspace(0.0, 2.0, 11)
    summary = xr.Dataset({"bounded_fraction": ("strength", np.linspace(0, 1, 11)),
                          "alpha": ("strength", np.linspace(2, 0, 11)),
                          "speed": ("strength", np.linspace(3, 0, 11)),
                          "n_realisations": ("strength", np.full(11, 16))},
                         coords={"strength": S})
    summary.attrs.update(model="full+disorder[kind=phase,strength=0,seed=0]", A=1.0, B=2.0,
                         sigma=10.0, r=10.0, initial_condition="walker")
    fig = localisation_figure(summary)
    assert_text_inside_canvas(fig)
    r = renderer(fig)
    names = {"ballistic", "diffusive", "localised"}
    found = [t for t in fig.findobj(Text) if t.get_text() in names and t.get_visible()]
    assert {t.get_text() for t in found} == names
    ax2 = fig.axes[1]
    data_box = ax2.get_window_extent(r)
    for t in found:       # outside the data area, so no marker can cover it
        assert t.get_window_extent(r).x0 >= data_box.x1 - 1
