"""Figures: every function draws small synthetic data (and one real run) into a valid PNG."""

from __future__ import annotations

import math
import subprocess
import sys

import matplotlib

matplotlib.use("Agg")

import matplotlib.image as mpimg  # noqa: E402
import numpy as np  # noqa: E402
import pytest  # noqa: E402
import xarray as xr  # noqa: E402
from matplotlib.collections import QuadMesh  # noqa: E402
from matplotlib.figure import Figure  # noqa: E402

from pilotwave import plot  # noqa: E402
from pilotwave.analysis.classify import COLORS, Behavior, cf_attrs  # noqa: E402
from pilotwave.plot import maps, theory, trajectory  # noqa: E402

PNG_SIGNATURE = b"\x89PNG\r\n\x1a\n"


# --------------------------------------------------------------------------------------------
# helpers


def check_png(fig: Figure, path) -> np.ndarray:
    assert isinstance(fig, Figure)
    plot.save(fig, path)
    data = path.read_bytes()
    assert data[:8] == PNG_SIGNATURE
    img = mpimg.imread(path)
    assert img.ndim == 3 and img.shape[0] > 100 and img.shape[1] > 100
    assert float(img[..., :3].std()) > 0.0, "blank image"
    return img


def synthetic_trajectory(model: str = "full", n: int = 2001, t_end: float = 200.0,
                         A: float = 1.0, B: float = 5.0) -> xr.Dataset:
    t = np.linspace(0.0, t_end, n)
    x = math.pi / B + 1.5 * np.sin(0.7 * t) + 0.01 * t
    X = np.gradient(x, t)
    data = {"x": ("time", x)}
    if model == "full":
        data.update(X=("time", X), Y=("time", np.cos(1.3 * t)), Z=("time", 5 + np.sin(t)))
    else:
        data.update(v=("time", X))
    ds = xr.Dataset(data, coords={"time": t})
    ds.attrs.update(sigma=8.0, r=15.0, A=A, B=B, model=model, initial_condition="stationary")
    return ds


def sweep(dims: tuple[str, ...], coords: tuple[np.ndarray, ...], attrs: dict,
          behavior: np.ndarray | None = None, seed: int = 0) -> xr.Dataset:
    """A small Dataset with the sweep schema (no integration)."""
    rng = np.random.default_rng(seed)
    shape = tuple(len(c) for c in coords)
    ds = xr.Dataset(coords={d: np.asarray(c, dtype=np.float64) for d, c in zip(dims, coords)})
    if behavior is None:
        behavior = rng.integers(0, 4, size=shape)
    ds["behavior"] = (dims, np.asarray(behavior, dtype=np.int8), cf_attrs())
    ds["flags"] = (dims, np.zeros(shape, dtype=np.int16))
    speed = np.where(behavior == Behavior.runaway, 3.0, 0.0) + 0.1 * rng.random(shape)
    for name in ("mean_velocity", "sample_mean_velocity", "sample_mean_velocity_run",
                 "drift_velocity"):
        ds[name] = (dims, speed * rng.choice([-1.0, 1.0], size=shape))
    for name in ("lyapunov", "period", "maxima_per_period", "wavelengths_per_period",
                 "max_abs_X", "x_range"):
        ds[name] = (dims, rng.random(shape))
    maxima = np.full(shape + (16,), np.nan)
    maxima[..., :3] = rng.normal(3.0, 1.0, size=shape + (3,))
    ds["maxima_X"] = (dims + ("maximum",), maxima)
    ds["chunk_done"] = (("chunk",), np.ones(3, dtype=bool))   # bookkeeping, must be ignored
    ds.attrs.update(model="full", initial_condition="stationary")
    ds.attrs.update(attrs)
    ds.attrs["swept"] = " ".join(dims)
    return ds


def meshes(fig: Figure, gid: str) -> list[QuadMesh]:
    return [a for ax in fig.axes for a in ax.collections
            if isinstance(a, QuadMesh) and a.get_gid() == gid]


def lines(fig: Figure, gid: str) -> list:
    return [ln for ax in fig.axes for ln in ax.get_lines() if ln.get_gid() == gid]


def mesh_codes(fig: Figure) -> np.ndarray:
    (mesh,) = meshes(fig, "behavior")
    return np.ma.filled(np.ma.asarray(mesh.get_array(), dtype=float), np.nan)


SIGMA_R = dict(A=1.0, B=5.0)
A_B = dict(sigma=5.0, r=20.0)


@pytest.fixture(scope="module")
def real_run() -> xr.Dataset:
    from pilotwave.model import Params
    from pilotwave.simulation import simulate

    return simulate(Params(sigma=8.0, r=15.0, A=1.0, B=5.0), "stationary", t_end=50.0)


# --------------------------------------------------------------------------------------------
# trajectories


@pytest.mark.parametrize("model", ["full", "lowmemory"])
def test_trajectory_figures_write_pngs(tmp_path, model):
    ds = synthetic_trajectory(model)
    check_png(plot.space_time(ds), tmp_path / "st.png")
    check_png(plot.velocity_series(ds, t_range=(20, 120)), tmp_path / "v.png")
    check_png(plot.phase_space(ds), tmp_path / "ps.png")
    check_png(plot.trajectory_panel(ds), tmp_path / "panel.png")
    check_png(plot.intricate_panel(ds, inset=(50, 60)), tmp_path / "intricate.png")


def test_real_simulation_figures(tmp_path, real_run):
    check_png(plot.trajectory_panel(real_run), tmp_path / "panel.png")
    check_png(plot.intricate_panel(real_run, inset=(40, 45)), tmp_path / "intricate.png")
    check_png(plot.phase_space(real_run, t_range=(25, None)), tmp_path / "ps.png")


def test_space_time_axes_and_potential_maxima():
    ds = synthetic_trajectory(B=5.0)
    fig = plot.space_time(ds)
    (ax,) = fig.axes
    (line,) = [ln for ln in ax.get_lines()]
    t, x = line.get_data()
    assert np.array_equal(t, ds.time.values)          # time horizontal, not decimated
    assert np.array_equal(x, ds.x.values)
    lo, hi = ax.get_ylim()
    assert lo <= ds.x.min() and hi >= ds.x.max()
    (maxima,) = [c for c in ax.collections if c.get_gid() == "potential_maxima"]
    ys = sorted(seg[0][1] for seg in maxima.get_segments())
    lam = 2 * math.pi / 5.0
    expected = [k * lam for k in range(math.ceil(lo / lam), math.floor(hi / lam) + 1)
                if lo + 0.005 * (hi - lo) <= k * lam <= hi - 0.005 * (hi - lo)]
    assert len(expected) >= 3
    assert np.allclose(ys, expected)
    assert all(np.isclose(np.cos(5.0 * y), 1.0) for y in ys)   # maxima of (A/B) cos(Bx)


def test_space_time_no_potential_lines_without_potential_or_when_too_dense():
    assert not [c for ax in plot.space_time(synthetic_trajectory(A=0.0)).axes
                for c in ax.collections if c.get_gid() == "potential_maxima"]
    ds = synthetic_trajectory(B=500.0)                  # thousands of maxima in view
    assert not [c for ax in plot.space_time(ds).axes
                for c in ax.collections if c.get_gid() == "potential_maxima"]


def test_velocity_series_mean_over_shown_samples():
    ds = synthetic_trajectory()
    fig = plot.velocity_series(ds, t_range=(30.0, 90.0))
    (mean,) = lines(fig, "mean_velocity")
    shown = ds.X.sel(time=slice(30.0, 90.0)).values
    assert np.isclose(mean.get_ydata()[0], shown.mean())
    assert mean.get_linestyle() == "--"
    assert fig.axes[0].get_xlim() == (30.0, 90.0)


def test_phase_space_3d_and_lowmemory_2d():
    fig = plot.phase_space(synthetic_trajectory("full"))
    assert fig.axes[0].name == "3d"
    fig = plot.phase_space(synthetic_trajectory("lowmemory", B=2.0))
    ax = fig.axes[0]
    assert ax.name != "3d"
    xs = ax.get_lines()[0].get_xdata()
    assert np.nanmin(xs) >= 0 and np.nanmax(xs) < 2 * math.pi / 2.0   # x mod 2 pi/B
    with pytest.raises(ValueError, match="3-D"):
        plot.phase_space(synthetic_trajectory("full"), ax=Figure().add_subplot())


def test_bad_t_range():
    with pytest.raises(ValueError, match="no samples"):
        plot.space_time(synthetic_trajectory(), t_range=(1e6, 2e6))


def test_decimate_keeps_extrema_and_bounds_points():
    rng = np.random.default_rng(1)
    y = rng.normal(size=1_000_000)
    z = rng.normal(size=1_000_000)
    idx = plot.decimate(y, z, max_points=20_000)
    assert len(idx) <= 20_000
    assert np.all(np.diff(idx) > 0)
    for s in (y, z):
        assert s.argmax() in idx and s.argmin() in idx
    assert idx[0] == 0 and idx[-1] == len(y) - 1
    assert np.array_equal(plot.decimate(y[:100]), np.arange(100))
    y[10:20] = np.nan
    assert len(plot.decimate(y, max_points=1000)) <= 1000


def test_long_series_is_fast(tmp_path):
    import time

    ds = synthetic_trajectory(n=200_001, t_end=2000.0)
    t0 = time.perf_counter()
    fig = plot.trajectory_panel(ds)
    plot.save(fig, tmp_path / "long.png")
    assert time.perf_counter() - t0 < 20.0
    n_drawn = len(fig.axes[0].get_lines()[0].get_xdata())
    assert n_drawn <= trajectory.MAX_POINTS


# --------------------------------------------------------------------------------------------
# maps


SIGMA = np.array([1.0, 2.0, 4.0, 8.0, 16.0])        # non-uniform spacing
R = np.linspace(0.0, 20.0, 7)


def test_behavior_map_sigma_r_orientation_and_cells(tmp_path):
    ds = sweep(("r", "sigma"), (R, SIGMA), SIGMA_R)   # storage order r, sigma
    fig = plot.behavior_map(ds)
    ax = fig.axes[0]
    assert ax.get_xlabel() == r"$\sigma$" and ax.get_ylabel() == "$r$"
    codes = mesh_codes(fig)
    assert codes.shape == (len(R), len(SIGMA))
    assert np.array_equal(codes, ds.behavior.transpose("r", "sigma").values)
    (mesh,) = meshes(fig, "behavior")
    coords = mesh.get_coordinates()                    # (ny+1, nx+1, 2) cell corners
    xe = coords[0, :, 0]
    assert np.allclose(xe, [0.5, 1.5, 3.0, 6.0, 12.0, 20.0])   # midpoints, mirrored ends
    check_png(fig, tmp_path / "sr.png")


def test_cell_edges_of_nonnegative_quantities_stop_at_zero():
    assert np.allclose(maps.edges(np.array([0.5, 2.4, 4.3]), "B"), [0.0, 1.45, 3.35, 5.25])
    assert np.allclose(maps.edges(np.array([0.5, 2.4, 4.3]), "X0"), [-0.45, 1.45, 3.35, 5.25])
    ds = sweep(("A", "B"), (np.linspace(0.0, 2.0, 5), np.linspace(0.5, 10.0, 6)), A_B)
    ax = plot.behavior_map(ds).axes[0]
    assert ax.get_xlim()[0] == 0.0 and ax.get_ylim()[0] == 0.0


def test_behavior_map_colours_are_the_papers():
    beh = np.array([[0, 1], [2, 3]])
    ds = sweep(("sigma", "r"), (np.array([1.0, 2.0]), np.array([3.0, 4.0])), SIGMA_R, beh)
    (mesh,) = meshes(plot.behavior_map(ds), "behavior")
    rgba = mesh.to_rgba(mesh.get_array())
    expected = {b: matplotlib.colors.to_rgba(COLORS[b]) for b in Behavior}
    codes = ds.behavior.transpose("r", "sigma").values
    for (i, j), code in np.ndenumerate(codes):
        assert np.allclose(rgba[i, j], expected[Behavior(code)])


@pytest.mark.parametrize("dims, attrs, x, y", [
    (("A", "B"), A_B, "B", "A"),
    (("B", "A"), A_B, "B", "A"),
    (("X0", "x0"), dict(A=1.0, B=5.0, sigma=10.0, r=10.0, initial_condition="custom"), "x0", "X0"),
    (("X0", "B"), dict(A=1.0, sigma=10.0, r=10.0, initial_condition="custom"), "B", "X0"),
])
def test_behavior_map_orientation_follows_the_paper(dims, attrs, x, y):
    coords = tuple(np.linspace(0.1, 3.0, 4 + i) for i in range(len(dims)))
    ds = sweep(dims, coords, attrs)
    fig = plot.behavior_map(ds)
    assert fig.axes[0].get_xlabel() == maps.symbol(x)
    assert fig.axes[0].get_ylabel() == maps.symbol(y)
    assert np.array_equal(mesh_codes(fig), ds.behavior.transpose(y, x).values)


def test_behavior_map_override_axes():
    ds = sweep(("sigma", "r"), (SIGMA, R), SIGMA_R)
    fig = plot.behavior_map(ds, x="r", y="sigma")
    assert fig.axes[0].get_xlabel() == "$r$"
    assert np.array_equal(mesh_codes(fig), ds.behavior.transpose("sigma", "r").values)
    (curve,) = lines(fig, "stability_curve")           # the curve follows the swap
    from pilotwave.stability import critical_r

    xr_, ys = curve.get_data()
    assert np.allclose(xr_, critical_r(ys, 1.0, 5.0))


def test_legend_names_present_classes():
    beh = np.zeros((5, 7), dtype=int)
    beh[2:, :] = Behavior.runaway
    beh[4, 6] = Behavior.diverged
    ds = sweep(("sigma", "r"), (SIGMA, R), SIGMA_R, beh)
    legend = plot.behavior_map(ds).axes[0].get_legend()
    names = [t.get_text() for t in legend.get_texts()]
    assert names[:3] == ["stationary", "runaway", "diverged"]
    assert "back-and-forth" not in names


def test_uncomputed_cells_are_masked():
    beh = np.zeros((5, 7), dtype=int)
    beh[0, 0] = -1                                       # fill value of a missing chunk
    ds = sweep(("sigma", "r"), (SIGMA, R), SIGMA_R, beh)
    (mesh,) = meshes(plot.behavior_map(ds), "behavior")
    arr = np.ma.asarray(mesh.get_array())
    assert arr.mask[0, 0] and arr.mask.sum() == 1


# stability curve: when and where


def test_stability_curve_sigma_r():
    from pilotwave.stability import critical_r

    fig = plot.behavior_map(sweep(("sigma", "r"), (SIGMA, R), SIGMA_R))
    (curve,) = lines(fig, "stability_curve")
    s, r = curve.get_data()
    assert np.allclose(r, critical_r(s, 1.0, 5.0))
    assert np.allclose(r, 1 + 5.0 * s / (s + 1))      # paper eq. (5)
    assert curve.get_color() in ("k", "black", (0, 0, 0, 1))
    names = [t.get_text() for t in fig.axes[0].get_legend().get_texts()]
    assert any("r_c" in n for n in names)


def test_stability_curve_A_B_is_the_hyperbola():
    A = np.linspace(0.0, 4.0, 6)
    B = np.linspace(0.5, 10.0, 8)
    ds = sweep(("A", "B"), (A, B), dict(sigma=10.0, r=10.0))
    fig = plot.behavior_map(ds)
    (curve,) = lines(fig, "stability_curve")
    b, a = curve.get_data()                            # B horizontal
    c = (10.0 - 1.0) * (10.0 + 1.0) / 10.0
    assert np.allclose(a * b, c)


@pytest.mark.parametrize("change", [
    dict(initial_condition="custom"),
    dict(model="lowmemory"),
])
def test_stability_curve_only_for_full_model_started_at_rest_or_walking(change):
    for dims, coords, attrs in [(("sigma", "r"), (SIGMA, R), SIGMA_R),
                                (("A", "B"), (np.linspace(0, 4, 5), np.linspace(0.5, 10, 6)),
                                 dict(sigma=10.0, r=10.0))]:
        ds = sweep(dims, coords, {**attrs, **change})
        assert not lines(plot.behavior_map(ds), "stability_curve")
        assert not lines(plot.velocity_map(ds), "stability_curve")


def test_stability_curve_not_on_other_axes_or_when_disabled():
    ds = sweep(("x0", "X0"), (np.linspace(0, 6, 5), np.linspace(-4, 4, 6)),
               dict(A=1.0, B=5.0, sigma=10.0, r=10.0))
    assert not lines(plot.behavior_map(ds), "stability_curve")
    ds = sweep(("sigma", "r"), (SIGMA, R), SIGMA_R)
    assert not lines(plot.behavior_map(ds, stability_curve=False), "stability_curve")
    ds = sweep(("sigma", "A"), (SIGMA, R), dict(B=5.0, r=10.0))
    assert not lines(plot.behavior_map(ds), "stability_curve")


def test_stability_curve_on_walker_maps_as_in_fig6():
    """The paper's text reads the black curve of Fig. 6(b) (walker start): the trough's
    stability does not depend on where a trajectory starts."""
    ds = sweep(("A", "B"), (np.linspace(0, 4, 5), np.linspace(0.5, 10, 6)),
               dict(sigma=10.0, r=10.0, initial_condition="walker"))
    assert lines(plot.behavior_map(ds), "stability_curve")


def test_stability_curve_needs_the_stationary_ic_prefix_only():
    ds = sweep(("sigma", "r"), (SIGMA, R), {**SIGMA_R, "initial_condition": "stationary+dX=1e-08"})
    assert lines(plot.behavior_map(ds), "stability_curve")


# free-walking speeds


def test_free_walker_lines_on_x0_X0_basins():
    ds = sweep(("x0", "X0"), (np.linspace(0, 6, 5), np.linspace(-4, 4, 9)),
               dict(A=1.0, B=5.0, sigma=10.0, r=10.0, initial_condition="custom"))
    fig = plot.behavior_map(ds)
    walkers = lines(fig, "free_walker")
    assert sorted(ln.get_ydata()[0] for ln in walkers) == [-3.0, 3.0]
    assert all(ln.get_ydata()[0] == ln.get_ydata()[1] for ln in walkers)   # horizontal
    # a figure with both (Fig. 6) tells the free walker from r = r_c by the line style
    (rc,) = lines(plot.behavior_map(sweep(("sigma", "r"), (SIGMA, R), SIGMA_R)), "stability_curve")
    assert {ln.get_linestyle() for ln in walkers} == {"--"} != {rc.get_linestyle()}


def test_free_walker_line_on_B_X0_map_only_inside_the_range():
    ds = sweep(("B", "X0"), (np.linspace(0.1, 6, 5), np.linspace(0, 4, 9)),
               dict(A=1.0, sigma=10.0, r=10.0, initial_condition="custom"))
    (walker,) = lines(plot.behavior_map(ds), "free_walker")
    assert walker.get_ydata()[0] == 3.0


def test_no_free_walker_without_walking():
    ds = sweep(("x0", "X0"), (np.linspace(0, 6, 5), np.linspace(-4, 4, 9)),
               dict(A=1.0, B=5.0, sigma=10.0, r=0.8, initial_condition="custom"))
    assert not lines(plot.behavior_map(ds), "free_walker")
    ds = sweep(("sigma", "r"), (SIGMA, R), SIGMA_R)
    assert not lines(plot.behavior_map(ds), "free_walker")


# velocity maps, 3-D sweeps, 1-D sweeps, dispatch


def test_velocity_map(tmp_path):
    ds = sweep(("B", "X0"), (np.linspace(0.1, 6, 12), np.linspace(0, 4, 10)),
               dict(A=1.0, sigma=10.0, r=10.0, initial_condition="custom"))
    fig = plot.velocity_map(ds)
    assert len(fig.axes) == 2                          # the map and its colour bar
    assert "langle X" in fig.axes[1].get_ylabel()
    check_png(fig, tmp_path / "vel.png")
    fig = plot.velocity_map(ds, normalise=True)
    assert "sqrt{r-1}" in fig.axes[1].get_ylabel()
    (cs,) = [c for c in fig.axes[0].collections if c.get_gid() == "velocity"]
    top = np.abs(ds.sample_mean_velocity_run).max() / 3.0
    assert cs.levels.max() >= top and cs.levels.min() == 0.0
    check_png(fig, tmp_path / "vel_norm.png")


def test_velocity_map_normalise_needs_walking():
    ds = sweep(("A", "B"), (np.linspace(0, 2, 4), np.linspace(0.1, 2, 5)), dict(sigma=5.0, r=0.5))
    with pytest.raises(ValueError, match="r > 1"):
        plot.velocity_map(ds, normalise=True)


def test_three_dim_sweep_slices():
    A = np.array([0.5, 1.0, 1.5])
    ds = sweep(("sigma", "r", "A"), (SIGMA, R, A), dict(B=5.0))
    fig = plot.behavior_map(ds)
    assert np.array_equal(mesh_codes(fig), ds.behavior.isel(A=0).transpose("r", "sigma").values)
    assert "A=0.5" in fig.axes[0].get_title()
    fig = plot.behavior_map(ds, select={"A": 1.4})
    assert np.array_equal(mesh_codes(fig), ds.behavior.sel(A=1.5).transpose("r", "sigma").values)
    from pilotwave.stability import critical_r

    (curve,) = lines(fig, "stability_curve")        # uses the selected A
    s, r = curve.get_data()
    assert np.allclose(r, critical_r(s, 1.5, 5.0))
    fig = plot.behavior_map(ds, x="A", y="r")        # the first sigma slice
    assert np.array_equal(mesh_codes(fig), ds.behavior.isel(sigma=0).transpose("r", "A").values)
    with pytest.raises(ValueError, match="not a swept"):
        plot.behavior_map(ds, select={"B": 1.0})


def test_behavior_strip_and_bifurcation(tmp_path):
    B = np.linspace(0.2, 6.0, 40)
    beh = np.where(np.abs(B - 1.5) < 0.3, Behavior.back_and_forth, Behavior.runaway)
    ds = sweep(("B",), (B,), dict(A=1.0, sigma=10.0, r=10.0, X0=3.0,
                                   initial_condition="custom"), beh)
    fig = plot.behavior_strip(ds, normalise=True)
    codes = mesh_codes(fig)
    assert codes.shape == (1, len(B)) and np.array_equal(codes[0], beh)
    (curve,) = lines(fig, "velocity")
    assert np.allclose(curve.get_ydata(), np.abs(ds.sample_mean_velocity_run) / 3.0)
    check_png(fig, tmp_path / "strip.png")

    fig = plot.bifurcation(ds)
    (dots,) = lines(fig, "maxima")
    assert len(dots.get_xdata()) == 3 * len(B)          # NaN padding dropped
    assert dots.get_color() in ("k", "black")
    check_png(fig, tmp_path / "bif.png")


def test_behavior_strip_marks_the_stability_threshold():
    r = np.linspace(1.0, 20.0, 30)
    ds = sweep(("r",), (r,), dict(A=1.0, B=5.0, sigma=8.0))
    fig = plot.behavior_strip(ds)
    (v,) = lines(fig, "stability_curve")
    assert np.isclose(v.get_xdata()[0], 1 + 5.0 * 8.0 / 9.0, atol=1e-3)


@pytest.mark.parametrize("kind", ["behavior", "velocity", "bifurcation"])
def test_map_figure_dispatch(tmp_path, kind):
    two = sweep(("sigma", "r"), (SIGMA, R), SIGMA_R)
    one = sweep(("B",), (np.linspace(0.2, 6, 20),), dict(A=1.0, sigma=10.0, r=10.0))
    if kind != "bifurcation":
        fig = plot.map_figure(two, kind=kind)
        gid = "behavior" if kind == "behavior" else "velocity"
        assert [a for ax in fig.axes for a in ax.collections if a.get_gid() == gid]
        check_png(fig, tmp_path / f"{kind}2.png")
    fig = plot.map_figure(one, kind=kind)
    check_png(fig, tmp_path / f"{kind}1.png")
    with pytest.raises(ValueError, match="kind"):
        plot.map_figure(two, kind="nonsense")


def test_map_figure_from_a_zarr_store(tmp_path):
    ds = sweep(("A", "B"), (np.linspace(0, 2, 5), np.linspace(0.5, 10, 6)), A_B)
    store = tmp_path / "s.zarr"
    ds.to_zarr(store, mode="w", consolidated=False, zarr_format=3)
    check_png(plot.map_figure(str(store), kind="behavior"), tmp_path / "z.png")


def test_save_pdf_and_no_pyplot(tmp_path):
    code = (
        "import sys, numpy as np, xarray as xr\n"
        "from pilotwave import plot\n"
        "ds = xr.Dataset({'x': ('time', np.sin(np.arange(100.)))},"
        " coords={'time': np.arange(100.)}, attrs={'A': 1.0, 'B': 5.0})\n"
        f"plot.save(plot.space_time(ds), {str(tmp_path / 'f.pdf')!r})\n"
        "assert 'matplotlib.pyplot' not in sys.modules\n"
    )
    subprocess.run([sys.executable, "-c", code], check=True)
    assert (tmp_path / "f.pdf").read_bytes()[:5] == b"%PDF-"


# --------------------------------------------------------------------------------------------
# theory figures


def test_stability_summary(tmp_path):
    fig = plot.stability_summary(resolution=80)
    check_png(fig, tmp_path / "stab.png")
    curves = lines(fig, "critical_r")
    assert len(curves) == 4
    s, r = curves[-1].get_data()
    assert np.allclose(r, 1 + 10.0 * s / (s + 1))
    (even,) = meshes(fig, "even_growth")
    assert np.ma.asarray(even.get_array()).min() > 0     # peaks: always unstable
    (regions,) = meshes(fig, "regions")
    assert set(np.unique(np.ma.asarray(regions.get_array()))) <= {0.0, 1.0, 2.0, 3.0}


def test_odd_k_regions_split_at_r_c():
    sigma = np.array([10.0])
    r = np.array([1.0, 3.0, 4.0, 20.0])
    reg = theory.odd_k_regions(sigma, r, AB=2.5)[:, 0]
    rc = 1 + 2.5 * 10 / 11
    assert np.all((reg <= 1) == (r < rc))


def test_schematic(tmp_path):
    from pilotwave.model import Params

    state = (math.pi / 5 + 0.3, 1.5, 2.0, 3.0)
    fig = plot.schematic(state, Params(10.0, 10.0, 1.0, 5.0))
    check_png(fig, tmp_path / "schematic.png")
    assert lines(fig, "potential") and lines(fig, "particle")
    h = theory.wave_field(np.array([state[0]]), state, 10.0)
    assert np.isclose(h[0], (10.0 - 3.0) / 10.0)
    # the wave force -r dh/dx at x_d equals Y
    eps = 1e-6
    hp = theory.wave_field(np.array([state[0] - eps, state[0] + eps]), state, 10.0)
    assert np.isclose(-10.0 * (hp[1] - hp[0]) / (2 * eps), state[2], rtol=1e-6)
    check_png(plot.schematic((math.pi / 5, 0, 0, 0), dict(sigma=10, r=10, A=1, B=5)),
              tmp_path / "rest.png")


# guides of the other models: eq. 5 with r_eff = kappa r, the model's own free walker


def test_stability_curve_of_a_multimode_wave_uses_r_eff():
    """W = J0(x) exp(-(x/delta)^2) has -W''(0) = 1/2 + 2/delta^2 (Taylor: J0 ~ 1 - x^2/4), so
    its trough is stable for r (1/2 + 2/delta^2) < 1 + AB sigma/(sigma+1) (docs/multimode.md);
    W = cos x (multimode, one mode) is eq. (3): the paper's hyperbola."""
    delta = 4 * math.pi
    A, B = np.linspace(0.1, 2.0, 5), np.linspace(0.25, 6.0, 6)
    for model, kappa in [("multimode[wave=sin]", 1.0),
                         (f"multimode[wave=bessel-gauss,modes=48,decay={delta!r}]",
                          0.5 + 2 / delta ** 2)]:
        ds = sweep(("A", "B"), (A, B), dict(sigma=10.0, r=10.0, model=model,
                                            initial_condition="walker"))
        fig = plot.behavior_map(ds)
        (curve,) = lines(fig, "stability_curve")
        b, a = curve.get_data()
        assert np.allclose(a * b * 10.0 / 11.0, 10.0 * kappa - 1.0, rtol=2e-3), model
        labels = [t.get_text() for t in fig.axes[0].get_legend().get_texts()]
        assert any("r_c" in n for n in labels)
    ds = sweep(("A", "B"), (A, B), dict(sigma=10.0, r=10.0, model="full+disorder[kind=phase,"
                                        "strength=0.3,seed=7]", initial_condition="walker"))
    assert not lines(plot.behavior_map(ds), "stability_curve")     # no lattice of troughs


@pytest.mark.parametrize("model", ["lowmemory", "multimode[wave=bessel,modes=32]"])
def test_free_walker_lines_and_normalised_speed_use_the_models_walker(model):
    """On an X0 axis the free walker is the model's own: for the low-memory model the root of
    v = (r/e) sin v (eq. 8 with v' = 0), for J0 its steady speed; |<X>|/u* divides by it."""
    r = 10.0
    ds = sweep(("x0", "X0"), (np.linspace(0, 6, 5), np.linspace(-4, 4, 9)),
               dict(A=1.0, B=5.0, sigma=10.0, r=r, model=model, initial_condition="custom"))
    walkers = lines(plot.behavior_map(ds), "free_walker")
    u = sorted(ln.get_ydata()[0] for ln in walkers)
    assert len(u) == 2 and u[0] == -u[1] and u[1] != pytest.approx(3.0, abs=1e-3)
    if model == "lowmemory":
        assert u[1] == pytest.approx(r / math.e * math.sin(u[1]), abs=1e-12)
    else:
        from pilotwave.model.multimode import model_from_spec, walker_speed

        assert u[1] == pytest.approx(walker_speed(model_from_spec(model).spectrum, r), rel=1e-12)
    fig = plot.velocity_map(ds, normalise=True)
    assert "u^*" in fig.axes[1].get_ylabel()
    (cs,) = [c for c in fig.axes[0].collections if c.get_gid() == "velocity"]
    assert cs.levels.max() >= float(np.abs(ds.sample_mean_velocity_run).max()) / u[1]


def test_side_by_side_maps_share_axes_legend_and_colour_scale(tmp_path):
    """Two stores, behaviour and |<X>| rows: columns aligned across rows (one colour bar
    below, not beside one row), one class legend naming every class drawn and the guide,
    one colour scale for both |<X>| maps."""
    from pilotwave.plot.compare import compare_figure

    A, B = np.linspace(0.1, 2.0, 6), np.linspace(0.25, 6.0, 7)
    a = sweep(("A", "B"), (A, B), dict(sigma=10.0, r=10.0, initial_condition="walker"), seed=1)
    b = sweep(("A", "B"), (A, B), dict(sigma=10.0, r=10.0, initial_condition="walker",
                                       model="multimode[wave=sin]"), seed=2)
    b["sample_mean_velocity_run"] = b["sample_mean_velocity_run"] * 2.0
    fig = compare_figure([a, b], ["behavior", "velocity"])
    check_png(fig, tmp_path / "cmp.png")
    maps_ = [ax for ax in fig.axes if ax.get_label() != "<colorbar>"]
    assert len(maps_) == 4
    pos = [ax.get_position() for ax in maps_]          # row-major: (0,0) (0,1) (1,0) (1,1)
    for j in (0, 1):
        assert pos[j].x0 == pytest.approx(pos[2 + j].x0, abs=1e-3)
        assert pos[j].width == pytest.approx(pos[2 + j].width, abs=1e-3)
    (legend,) = fig.legends
    names = {t.get_text() for t in legend.get_texts()}
    drawn = set(np.unique(np.concatenate([a.behavior.values.ravel(), b.behavior.values.ravel()])))
    from pilotwave.plot.style import BEHAVIOR_LABELS

    assert {BEHAVIOR_LABELS[Behavior(int(c))] for c in drawn} <= names
    assert any("r_c" in n for n in names)
    levels = [c.levels for ax in maps_ for c in ax.collections if c.get_gid() == "velocity"]
    assert len(levels) == 2 and np.array_equal(levels[0], levels[1])
    assert levels[0].max() >= float(np.abs(b.sample_mean_velocity_run).max())
    assert "W = \\cos x" in maps_[1].get_title() and "eq. (3)" in maps_[0].get_title()
    with pytest.raises(ValueError, match="same two swept parameters"):
        compare_figure([a, sweep(("sigma", "r"), (SIGMA, R), SIGMA_R)])
