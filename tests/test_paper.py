"""The paper's figure recipes, `pilotwave reproduce` on tiny grids, the wave field and animation."""

from __future__ import annotations

import math

import numpy as np
import pytest
from scipy.integrate import simpson

from pilotwave.cli import main
from pilotwave.model import InitialCondition, Params
from pilotwave.model.full import wave_field
from pilotwave.paper import FIGURES, MapPanel, named_points
from pilotwave.simulation import simulate

PNG_SIGNATURE = b"\x89PNG\r\n\x1a\n"


def map_panels(fig: str) -> list[MapPanel]:
    return [p for p in FIGURES[fig].panels if isinstance(p, MapPanel)]


@pytest.mark.parametrize("fig", ["fig3", "fig5", "fig7"])
def test_recipe_ranges_contain_the_named_points(fig):
    for point in named_points()[fig]:
        for panel in map_panels(fig):
            axes = {a.name: a for a in panel.axes}
            if not set(point) & set(axes):
                continue
            for name, value in point.items():
                if name in axes:
                    assert axes[name].start <= value <= axes[name].stop, (panel.label, name, value)
            break
        else:
            pytest.fail(f"no panel of {fig} covers {point}")


def test_recipe_ranges_meet_the_text():
    sig, r = map_panels("fig3")[0].axes
    assert sig.stop >= 35 and r.stop >= 40
    for panel in map_panels("fig5"):
        B = next(a for a in panel.axes if a.name == "B")
        assert B.stop >= 9
    for panel in map_panels("fig6")[2:]:  # basins: both free-walking speeds inside
        X0 = next(a for a in panel.axes if a.name == "X0")
        u = math.sqrt(panel.fixed["r"] - 1)
        assert X0.start < -u and X0.stop > u
    assert all(a.n >= 200 for f in ("fig3", "fig5", "fig6", "fig8") for p in map_panels(f) for a in p.axes)


def test_wave_field_equals_direct_quadrature_of_the_history():
    """h(x, t) = int cos(x - x_d(s)) e^{-(t-s)} ds from the state (Fig. 1): a particle at rest
    since t = -inf (so Y = Z = 0) is kicked at t = 0 and integrated to t = 12."""
    p = Params(10.0, 10.0, 1.0, 0.5)
    t_end, x0 = 12.0, math.pi / 0.5
    ds = simulate(p, InitialCondition("stationary", perturbation=0.8), t_end=t_end,
                  dt_out=0.0005, preset="reference")
    t, xd = ds.time.values, ds.x.values
    state = np.array([float(ds[v][-1]) for v in ("x", "X", "Y", "Z")])
    xs = np.linspace(state[0] - 7, state[0] + 7, 9)
    direct = np.array([simpson(np.cos(x - xd) * np.exp(-(t_end - t)), x=t)
                       + math.exp(-t_end) * math.cos(x - x0) for x in xs])
    np.testing.assert_allclose(wave_field(xs, state, p.r), direct, atol=1e-9)
    # the propulsion force -r dh/dx at the particle is Y
    eps = 1e-6
    dh = (wave_field(state[0] + eps, state, p.r) - wave_field(state[0] - eps, state, p.r)) / (2 * eps)
    assert -p.r * dh == pytest.approx(state[2], abs=1e-6)


@pytest.mark.parametrize("fig", list(FIGURES))
def test_reproduce_each_figure_on_a_tiny_grid(fig, tmp_path, capsys):
    with pytest.raises(SystemExit) as exc:
        main(["reproduce", "--out", str(tmp_path), "--only", fig, "--grid", "2", "--t-end", "60",
              "--json"])
    assert exc.value.code == 0
    png = tmp_path / f"{fig}.png"
    assert png.read_bytes()[:8] == PNG_SIGNATURE
    assert (tmp_path / f"{fig}.pdf").read_bytes()[:4] == b"%PDF"
    import matplotlib.image as mpimg

    assert mpimg.imread(png).std() > 0.01
    if any(isinstance(p, MapPanel) for p in FIGURES[fig].panels):
        assert any((tmp_path / "stores").iterdir())


def test_reproduce_rejects_unknown_figure(tmp_path, capsys):
    with pytest.raises(SystemExit) as exc:
        main(["reproduce", "--out", str(tmp_path), "--only", "fig9"])
    assert exc.value.code == 2
    err = capsys.readouterr().err.strip().splitlines()
    assert len(err) == 1 and "fig9" in err[0]


def test_animate_writes_a_gif(tmp_path, capsys):
    out = tmp_path / "walk.gif"
    with pytest.raises(SystemExit) as exc:
        main(["animate", "--sigma", "10", "--r", "10", "--A", "1", "--B", "0.5", "--ic", "walker",
              "--t-end", "20", "--frames", "5", "--out", str(out)])
    assert exc.value.code == 0
    from PIL import Image

    with Image.open(out) as im:
        assert im.n_frames == 5


def test_animate_bad_suffix(tmp_path, capsys):
    with pytest.raises(SystemExit) as exc:
        main(["animate", "--sigma", "10", "--r", "10", "--A", "1", "--B", "0.5",
              "--t-end", "20", "--out", str(tmp_path / "walk.avi")])
    assert exc.value.code == 2


def test_store_names_keep_presets_and_durations_apart(tmp_path):
    from pilotwave.paper.reproduce import Options, store_path

    panel = FIGURES["fig5"].panels[0]
    names = {store_path(Options(out=tmp_path, quick=q, preset=p, t_end=t), panel).name
             for q in (True, False) for p in ("default", "paper") for t in (2000.0, 100.0)}
    assert len(names) == 8
    assert store_path(Options(out=tmp_path, quick=True), panel).name == "fig5a-quick.zarr"
    assert store_path(Options(out=tmp_path, preset="paper"), panel).name == "fig5a-full-paper.zarr"
    # early exit is reproduce's default; a run without it keeps its stores apart
    assert Options(out=tmp_path).early_exit
    assert store_path(Options(out=tmp_path, quick=True, early_exit=False),
                      panel).name == "fig5a-quick-noexit.zarr"
