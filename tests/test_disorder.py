"""Disordered potentials: exact reduction at zero strength, reproducibility, validation."""

from __future__ import annotations

import math

import numpy as np
import pytest

from pilotwave.errors import ParameterError
from pilotwave.model import FULL, LOWMEMORY, InitialCondition, Params
from pilotwave.analysis.ensemble import ensemble
from pilotwave.model.disorder import (DisorderedModel, disordered, model_from_spec,
                                      parse_disorder, potential_force, realisation,
                                      well_value)
from pilotwave.model.multimode import multimode_model
from pilotwave.simulation import trajectory

P = Params(10.0, 10.0, 1.0, 5.0)


def run(model, ic="walker", t_end=300.0, params=P, lyapunov=True):
    return trajectory(params, ic, model=model, t_end=t_end, dt_out=0.25, lyapunov=lyapunov)


def same(a, b) -> bool:
    return (np.array_equal(a.samples, b.samples)
            and np.array_equal(a.features, b.features, equal_nan=True)
            and np.array_equal(a.maxima, b.maxima, equal_nan=True))


@pytest.mark.parametrize("kind", ["phase", "depth"])
@pytest.mark.parametrize("ic", ["stationary", "walker", InitialCondition("custom", X0=1.1)],
                         ids=["stationary", "walker", "custom"])
def test_zero_strength_is_the_clean_model_bit_for_bit(kind, ic):
    clean = run(FULL, ic)
    dirty = run(disordered(FULL, kind, 0.0, seed=12345), ic)
    assert same(clean, dirty)


@pytest.mark.slow
@pytest.mark.parametrize("base", [LOWMEMORY, multimode_model("bessel", 16)],
                         ids=["lowmemory", "multimode"])
def test_zero_strength_other_models(base):
    params = Params(5.0, 5.0, 1.0, 0.5) if base is LOWMEMORY else P
    for kind in ("phase", "depth"):
        assert same(run(base, "walker", params=params),
                    run(disordered(base, kind, 0.0, 3), "walker", params=params))


def test_same_seed_same_result_different_seed_different():
    for kind in ("phase", "depth"):
        a = run(disordered(FULL, kind, 0.4, seed=7))
        b = run(disordered(FULL, kind, 0.4, seed=7))
        c = run(disordered(FULL, kind, 0.4, seed=8))
        assert same(a, b)
        assert not np.array_equal(a.samples, c.samples)
        assert not np.array_equal(a.samples, run(FULL).samples)


def test_bad_strength_seed_and_kind_are_refused():
    for S in (-0.1, -1e-300, float("nan"), float("inf"), "abc", None):
        with pytest.raises(ParameterError, match="strength"):
            disordered(FULL, "phase", S, 1)
    for seed in (-1, 1.5, 2 ** 53, "x"):
        with pytest.raises(ParameterError, match="seed"):
            disordered(FULL, "phase", 0.1, seed)
    with pytest.raises(ParameterError):
        disordered(FULL, "amplitude", 0.1, 1)
    with pytest.raises(ParameterError):
        disordered(FULL, "phase", 0.1, 1, wells=-3)
    with pytest.raises(ParameterError):
        disordered(disordered(FULL, "phase", 0.1, 1), "depth", 0.1, 1)
    for text in ("phase:-1", "phase:nan", "depth", "size:0.1", "phase:x"):
        with pytest.raises(ParameterError):
            parse_disorder(text)
    assert parse_disorder("depth:0.25") == ("depth", 0.25)


def test_random_numbers_reproducible_and_uniform():
    n = np.arange(-2000, 2000)
    xi = np.array([well_value(42, int(k), 0) for k in n])
    assert np.array_equal(xi, realisation(42, n))          # numba == pure Python
    assert np.all((xi >= -1) & (xi < 1))
    assert abs(xi.mean()) < 0.05 and abs(xi.var() - 1 / 3) < 0.02
    assert abs(np.corrcoef(xi[:-1], xi[1:])[0, 1]) < 0.05
    assert not np.array_equal(xi, realisation(43, n))
    # far wells and a periodic lattice
    big = [10 ** 12, -10 ** 15]
    assert np.array_equal([well_value(42, k, 0) for k in big], realisation(42, big))
    per = realisation(42, n, wells=256)
    assert np.array_equal(per[:256], per[256:512])


@pytest.mark.parametrize("kind", ["phase", "depth"])
def test_force_is_smooth_and_jvp_consistent(kind):
    m = disordered(FULL, kind, 0.8, seed=5)
    p = m.pack(P)
    off = int(p[-1])
    assert off == 4 and p[off] == 0.8 and p[off + 1] == 5
    x = np.linspace(-3, 3, 20001)
    g = np.array([potential_force(v, p, off)[0] for v in x])
    dg = np.array([potential_force(v, p, off)[1] for v in x])
    # derivative = finite difference of the force, and the force has no jumps
    fd = np.gradient(g, x)
    assert np.max(np.abs(fd[1:-1] - dg[1:-1])) < 1e-3 * max(1.0, np.max(np.abs(dg)))
    assert np.max(np.abs(np.diff(g))) < 0.01
    # at a trough centre the phase is the well's own
    B = P.B
    for nwell in (-2, 0, 3):
        c = (2 * nwell + 1) * math.pi / B
        xi = realisation(5, [nwell])[0]
        gc = potential_force(c, p, off)[0]
        if kind == "phase":
            expect = math.sin(B * c + 0.8 * math.pi * xi)
        else:
            expect = (1 + 0.8 * xi) * math.sin(B * c)
        assert abs(gc - expect) < 1e-12
    # Jacobian against finite differences of the right-hand side
    y = np.array([0.37, 1.2, 0.8, 0.5])
    J = m.jacobian(P, y)
    eps = 1e-7
    for i in range(4):
        yp, ym = y.copy(), y.copy()
        yp[i] += eps
        ym[i] -= eps
        a, b = np.empty(4), np.empty(4)
        m.rhs(yp, p, a)
        m.rhs(ym, p, b)
        assert np.allclose((a - b) / (2 * eps), J[:, i], atol=1e-6)
    v = np.array([0.3, -0.2, 0.9, 0.1])
    out = np.empty(4)
    m.jvp(y, p, v, out)
    assert np.allclose(out, J @ v, atol=1e-12)


def test_depth_disorder_keeps_the_equilibria():
    """Depth disorder leaves the zeros k pi/B of the force where they were."""
    m = disordered(FULL, "depth", 0.7, seed=3)
    p = m.pack(P)
    out = np.empty(4)
    for k in range(-7, 8):
        m.rhs(np.array([k * math.pi / P.B, 0.0, 0.0, 0.0]), p, out)
        assert np.max(np.abs(out)) < 1e-13             # sin(k pi) round-off times sigma
    # below the weakest well's r_c = 1 + A (1 - 0.7) B sigma/(sigma + 1) = 2.36 it stays put
    tr = run(m, "stationary", params=Params(10.0, 2.0, 1.0, 5.0), lyapunov=False)
    assert np.max(np.abs(tr.samples[:, 1])) < 1e-12


def test_spec_names_round_trip():
    for m in (disordered(FULL, "phase", 0.3, 9), disordered(FULL, "depth", 1.5, 2, wells=4096),
              disordered(multimode_model("bessel", 12), "phase", 0.2, 1)):
        assert isinstance(m, DisorderedModel)
        again = model_from_spec(m.name)
        assert again.name == m.name and again.rhs is m.rhs
        assert np.array_equal(again.pack(P), m.pack(P))
    assert model_from_spec("full") is FULL


def test_ensemble_statistics():
    ds = ensemble(lambda S, n: disordered(FULL, "phase", S, n), seeds=[1, 2, 3],
                  strengths=[0.0, 0.5], params=P, ic="walker", t_end=400.0, dt_out=1.0)
    assert ds.bounded_fraction.shape == (2,) and ds.msd.shape == (2, 401)
    # clean B = 5 from the walker state: a runaway walker, ballistic MSD, never bounded
    assert ds.bounded_fraction.sel(strength=0.0) == 0.0
    assert abs(float(ds.alpha.sel(strength=0.0)) - 2.0) < 0.1
    # realisations of S = 0 are all the same trajectory
    assert np.ptp(ds.x_range.sel(strength=0.0).values) == 0.0
    with pytest.raises(ParameterError):
        ensemble(lambda S, n: FULL, seeds=[], strengths=[0.0], params=P)


# ------------------------------------------------------------ realisations as sweep axes
DIS = "full+disorder[kind=phase,strength=0.3,seed=0]"
SEEDS, STRENGTHS = [0, 1, 2], [0.0, 0.6]


def test_sweep_over_seed_and_strength_equals_per_point_models():
    from pilotwave.analysis import RunConfig, evaluate_points
    from pilotwave.analysis.ensemble import ensemble_summary
    from pilotwave.sweep import make_spec, run_sweep

    spec = make_spec(["strength=0,0.6", "seed=0:2:3"], sigma=10, r=10, A=1, B=5, ic="walker",
                     model=DIS, t_end=100.0)
    ds = run_sweep(spec, progress=False).load()
    assert ds.seed.dtype == np.float64 and ds.strength.dtype == np.float64
    assert list(ds.seed.values) == SEEDS and list(ds.strength.values) == STRENGTHS
    pts = {"sigma": 10.0, "r": 10.0, "A": 1.0, "B": 5.0}
    clean = evaluate_points(pts, RunConfig(model="full", ic="walker", t_end=100.0))
    for S in STRENGTHS:
        for n in SEEDS:
            cfg = RunConfig(model=f"full+disorder[kind=phase,strength={S},seed={n}]",
                            ic="walker", t_end=100.0)
            ref = evaluate_points(pts, cfg)
            got = ds.sel(strength=S, seed=n)
            for name in ("behavior", "mean_velocity", "x_range", "steps_accepted"):
                assert np.array_equal(got[name].values, ref[name][0]), (S, n, name)
            if S == 0.0:     # strength 0: the clean model bit for bit, whatever the seed
                for name in ("behavior", "mean_velocity", "x_range", "lyapunov"):
                    assert np.array_equal(got[name].values, clean[name][0],
                                          equal_nan=True), (n, name)   # NaN: no exponent needed
    # different seeds at S > 0 are different realisations
    assert np.unique(ds.mean_velocity.sel(strength=0.6).values).size == 3

    summ = ensemble_summary(ds)
    assert summ.bounded_fraction.dims == ("strength",) and summ.bounded_fraction.shape == (2,)
    f = summ.bounded_fraction.values
    assert np.all((f >= 0) & (f <= 1))
    assert np.array_equal(summ.n_realisations.values, [3, 3])
    assert np.allclose(summ.speed.values,
                       np.abs(ds.mean_velocity.values).mean(axis=1))
    # B = 5 from the walker state: runaway walkers, never bounded
    assert np.all(f == 0.0)
    # forced bound below every x_range -> 0, above -> 1 (the rule, not the physics)
    big = ensemble_summary(ds, bound_faraday=1e9)
    assert np.all(big.bounded_fraction.values == 1.0)
    with pytest.raises(ParameterError, match="over"):
        ensemble_summary(ds, over="A")


def test_swept_strength_and_seed_override_the_packed_vector():
    from pilotwave.analysis import RunConfig
    from pilotwave.analysis.evaluate import prepare

    model, Pk, _, _, _ = prepare({"sigma": 10.0, "r": 10.0, "A": 1.0, "B": 5.0,
                                  "strength": np.array([0.0, 0.25]), "seed": np.array([4.0, 9.0])},
                                 RunConfig(model=DIS))
    off = model.offset
    assert np.array_equal(Pk[:, off], [0.0, 0.25]) and np.array_equal(Pk[:, off + 1], [4.0, 9.0])
    assert np.array_equal(Pk[1], model_from_spec(
        "full+disorder[kind=phase,strength=0.25,seed=9]").pack(P))


def test_seed_and_strength_axes_are_refused_without_disorder_or_when_bad(capsys, tmp_path):
    from pilotwave.cli import main
    from pilotwave.analysis import RunConfig, evaluate_points
    from pilotwave.sweep import make_spec

    for vary in ("seed=0:15:16", "strength=0:1:11"):
        store = tmp_path / "clean.zarr"
        with pytest.raises(SystemExit) as exc:
            main(["sweep", "--vary", vary, "--A", "1", "--B", "5", "--sigma", "10", "--r", "10",
                  "--t-end", "100", "--store", str(store)])
        out, err = capsys.readouterr()
        assert exc.value.code == 2 and out == "" and err.count("\n") == 1, err
        assert "needs a disordered model" in err and vary.split("=")[0] in err
        assert not store.exists()
    fixed = dict(sigma=10, r=10, A=1, B=5, model=DIS, t_end=100.0)
    for vary in ("seed=0:1:3", "seed=0,1.5", "seed=-1,2"):       # 0.5 / 1.5 / -1 are no seeds
        with pytest.raises(ParameterError, match="seed"):
            make_spec([vary], **fixed)
    with pytest.raises(ParameterError, match="strength"):
        make_spec(["strength=-0.5:1:3"], **fixed)
    with pytest.raises(ParameterError, match="seed"):
        evaluate_points({"sigma": 10.0, "r": 10.0, "A": 1.0, "B": 5.0, "seed": 2.5},
                        RunConfig(model=DIS, t_end=100.0))
    with pytest.raises(ParameterError, match="must be one of .*seed, strength"):
        make_spec(["wells=0:1:2"], **fixed)


def test_cli_sweep_over_seed(capsys, tmp_path):
    from pilotwave.cli import main
    from pilotwave.plot.style import symbol
    from pilotwave.sweep import open_store

    store = tmp_path / "seeds.zarr"
    with pytest.raises(SystemExit) as exc:
        main(["sweep", "--disorder", "phase:0.5", "--vary", "seed=0:3:4", "--A", "1", "--B", "5",
              "--sigma", "10", "--r", "10", "--ic", "walker", "--t-end", "100",
              "--store", str(store)])
    capsys.readouterr()
    assert exc.value.code == 0
    ds = open_store(store)
    assert ds.seed.dtype == np.float64 and list(ds.seed.values) == [0, 1, 2, 3]
    assert "seed" in ds.seed.attrs["long_name"]
    assert symbol("seed") == r"$\mathrm{seed}$" and symbol("strength") == "$S$"


def test_ensemble_msd_exponent_through_the_sweep_engine():
    """MSD and its exponent from the stored displacements: the mean of the squares over seeds,
    2 for ballistic (runaway) walkers, and refused for a dataset without displacements."""
    from pilotwave.analysis.ensemble import ensemble_summary
    from pilotwave.solvers.layout import checkpoint_times
    from pilotwave.sweep import make_spec, run_sweep

    spec = make_spec(["strength=0,0.5", "seed=0:3:4"], sigma=10, r=10, A=1, B=5, ic="walker",
                     model=DIS, t_end=400.0)
    ds = run_sweep(spec, progress=False).load()
    assert ds.displacement.dims == ("strength", "seed", "checkpoint")
    assert ds.displacement.attrs["checkpoint_times"] == checkpoint_times(400.0)
    summ = ensemble_summary(ds)
    want = (ds.displacement.values ** 2).mean(axis=1)
    assert np.allclose(summ.msd.values, want, rtol=1e-14, atol=0)
    assert np.array_equal(summ.msd.checkpoint_time.values, checkpoint_times(400.0))
    # runaway walkers at these strengths: x - x0 ~ u t, MSD ~ t^2
    assert np.all(np.abs(summ.alpha.values - 2.0) < 0.01), summ.alpha.values
    t = np.array(checkpoint_times(400.0))
    sel = t >= 0.05 * 400.0
    slope = np.polyfit(np.log(t[sel]), np.log(want[0, sel]), 1)[0]
    assert summ.alpha.values[0] == pytest.approx(slope, rel=1e-12)
    with pytest.raises(ParameterError, match="displacement"):
        ensemble_summary(ds.drop_vars("displacement"))


def test_cli_ensemble_table_json_plot_and_errors(capsys, tmp_path):
    import json

    from pilotwave.cli import main
    from pilotwave.analysis.ensemble import ensemble_summary
    from pilotwave.sweep import open_store

    def cli(args):
        with pytest.raises(SystemExit) as exc:
            main(args)
        out, err = capsys.readouterr()
        return exc.value.code, out, err

    store = tmp_path / "ens.zarr"
    rc, _, err = cli(["sweep", "--disorder", "phase:0", "--vary", "strength=0,1.5",
                      "--vary", "seed=0:3:4", "--A", "1", "--B", "5", "--sigma", "10", "--r", "10",
                      "--ic", "walker", "--t-end", "200", "--store", str(store)])
    assert rc == 0, err
    want = ensemble_summary(open_store(store))
    rc, out, err = cli(["ensemble", str(store), "--json", "--plot", str(tmp_path / "loc.png")])
    assert rc == 0, err
    js = json.loads(out)
    assert js["coords"] == {"strength": [0.0, 1.5]} and js["n_realisations"] == [4, 4]
    assert np.allclose(js["alpha"], want.alpha.values) and js["alpha"][0] == pytest.approx(2.0, abs=0.01)
    assert np.allclose(js["bounded_fraction"], want.bounded_fraction.values)
    assert (tmp_path / "loc.png").stat().st_size > 10_000
    rc, out, _ = cli(["ensemble", str(store)])
    assert rc == 0 and "bounded_fraction" in out and "alpha" in out
    for args, needle in ((["--fit-from", "0"], "fit-from"), (["--over", "A"], "over"),
                         (["--plot", str(tmp_path / "x.txt")], "plot")):
        rc, out, err = cli(["ensemble", str(store), *args])
        assert rc == 2 and needle in err and "Traceback" not in err and err.count("\n") == 1, err
    rc, _, err = cli(["ensemble", str(tmp_path / "missing.zarr")])
    assert rc == 2 and "does not exist" in err
