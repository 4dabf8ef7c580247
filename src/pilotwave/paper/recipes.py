"""One declarative recipe per figure of the paper (ranges, initial conditions, resolution).

The paper's source gives captions but no axis ranges. The ranges below contain every parameter
point its text names and agree with what the text says of each map (Sec. IV-VI):

* Fig. 3: sigma in [0.2, 40], r in [0.2, 50] (the text's points reach sigma = 20, r = 40; the
  lobes and the band just above r_c lie inside).
* Figs. 5, 6(a, b), 8: A in [0.01, 4], B in [0.05, 10] (B = 9 of Fig. 4c and A = 2 of Fig. 6c
  inside, and the stability curve AB = (r-1)(sigma+1)/sigma visible for (sigma, r) = (5, 20),
  (35, 35), (10, 20) and (10, 10); B = 0 is excluded because the initial position is pi/B, and
  A = 0 because there the trough IC is an exact equilibrium with no round-off perturbation).
* Fig. 6(c-f): x0 over two potential wavelengths 2 * 2 pi / B, X0 in [-2, 2] sqrt(r-1), so the
  free-walking speeds +-sqrt(r-1) are inside.
* Fig. 7: B in [0.1, 6] (the dips near B = 1.5 and B = 3), X0 in [0, 2 sqrt(r-1)].

All maps use the ``default`` preset (rtol 1e-6 with the step cap): it leaves an unstable
trough at the physical rate max Re(lambda); the ``paper`` preset (ode45 defaults) is available
with ``--preset paper`` and is compared in docs/reproduction.md.
"""

from __future__ import annotations

import math
from dataclasses import dataclass, field


@dataclass(frozen=True)
class Axis:
    name: str
    start: float
    stop: float
    n: int            # full resolution
    n_quick: int      # --quick

    def count(self, quick: bool, override: int | None = None) -> int:
        if override is not None:
            return max(1, min(override, self.n))
        return self.n_quick if quick else self.n


@dataclass(frozen=True)
class MapPanel:
    """A 1-D or 2-D sweep drawn as a behaviour map, a |<X>| map or a curve."""

    label: str
    axes: tuple[Axis, ...]
    fixed: dict[str, float]
    ic: str = "stationary"
    model: str = "full"
    kind: str = "behavior"          # behavior | velocity | strip
    title: str = ""

    @property
    def store_name(self) -> str:
        return self.title or self.label


@dataclass(frozen=True)
class TrajectoryPanel:
    label: str
    point: tuple[float, float, float, float]      # (A, B, sigma, r), as in the captions
    ic: str = "stationary"
    X0: float | None = None
    kind: str = "space_time"                      # space_time | intricate | velocity
    t_range: tuple[float, float] | None = None
    inset: tuple[float, float] | None = None


@dataclass(frozen=True)
class Figure:
    name: str
    caption: str
    panels: tuple = field(default_factory=tuple)
    columns: int = 3


def AB_axes() -> tuple[Axis, Axis]:
    return (Axis("A", 0.01, 4.0, 200, 32), Axis("B", 0.05, 10.0, 200, 32))


def basin_axes(B: float, r: float) -> tuple[Axis, Axis]:
    u = math.sqrt(r - 1.0)
    return (Axis("x0", 0.0, 4.0 * math.pi / B, 200, 32), Axis("X0", -2.0 * u, 2.0 * u, 200, 32))


SIGMA_R = (Axis("sigma", 0.2, 40.0, 200, 32), Axis("r", 0.2, 50.0, 200, 32))

FIGURES: dict[str, Figure] = {
    "fig1": Figure("fig1", "Schematic: particle, sinusoidal potential and wave field $h(x, t)$ "
                   r"of a real state (runaway walker, $(A, B, \sigma, r) = (1, 0.5, 10, 10)$)",
                   (TrajectoryPanel("a", (1.0, 0.5, 10.0, 10.0), kind="schematic"),), 1),
    "fig2": Figure("fig2", "Linear stability of the stationary states (eqs. 4-6)", (), 2),
    "fig3": Figure("fig3", r"$(\sigma, r)$ maps and example trajectories", (
        MapPanel("a", SIGMA_R, {"A": 1.0, "B": 5.0}, title="fig3a"),
        MapPanel("b", SIGMA_R, {"A": 1.0, "B": 0.5}, title="fig3b"),
        MapPanel("c", SIGMA_R, {"A": 0.5, "B": 0.5}, title="fig3c"),
        TrajectoryPanel("d", (1.0, 5.0, 8.0, 15.0), t_range=(1900.0, 2000.0)),
        TrajectoryPanel("e", (1.0, 5.0, 20.0, 15.0), t_range=(1900.0, 2000.0)),
        TrajectoryPanel("f", (1.0, 5.0, 4.5, 19.5), t_range=(1000.0, 2000.0)),
    )),
    "fig4": Figure("fig4", "Intricate unsteady behaviours: space-time and phase space", (
        TrajectoryPanel("a", (1.0, 5.0, 10.0, 10.0), kind="intricate", t_range=(1900.0, 2000.0)),
        TrajectoryPanel("b", (1.0, 5.0, 10.0, 40.0), kind="intricate", t_range=(1000.0, 2000.0),
                        inset=(1500.0, 1510.0)),
        TrajectoryPanel("c", (1.05, 9.0, 10.0, 10.0), kind="intricate", t_range=(1000.0, 2000.0)),
        TrajectoryPanel("d", (0.6, 1.55, 10.0, 10.0), kind="intricate", t_range=(1000.0, 2000.0)),
    ), 2),
    "fig5": Figure("fig5", "$(A, B)$ maps: interference effects", tuple(
        MapPanel(lab, AB_axes(), {"sigma": s, "r": r}, title=f"fig5{lab}")
        for lab, (s, r) in zip("abcdef", [(5, 20), (35, 35), (10, 20), (20, 50), (10, 100), (10, 10)])
    )),
    "fig6": Figure("fig6", "Multistability: walker IC maps and basins of attraction", (
        MapPanel("a", AB_axes(), {"sigma": 35.0, "r": 35.0}, ic="walker", title="fig6a"),
        MapPanel("b", AB_axes(), {"sigma": 10.0, "r": 10.0}, ic="walker", title="fig6b"),
    ) + tuple(
        MapPanel(lab, basin_axes(B, r), {"A": A, "B": B, "sigma": s, "r": r}, ic="custom",
                 title=f"fig6{lab}")
        for lab, (A, B, s, r) in zip("cdef", [(2, 0.5, 35, 35), (1, 5, 10, 10), (1, 3.9, 10, 10),
                                               (1, 5.9, 10, 10)])
    )),
    "fig7": Figure("fig7", r"Bragg-like dips: $|\langle X\rangle|$ against $B$", (
        MapPanel("a", (Axis("B", 0.1, 6.0, 200, 32), Axis("X0", 0.0, 6.0, 200, 24)),
                 {"A": 1.0, "sigma": 10.0, "r": 10.0}, ic="custom", title="fig7ab"),
        MapPanel("b", (Axis("B", 0.1, 6.0, 200, 32), Axis("X0", 0.0, 6.0, 200, 24)),
                 {"A": 1.0, "sigma": 10.0, "r": 10.0}, ic="custom", kind="velocity",
                 title="fig7ab"),
        MapPanel("c", (Axis("B", 0.1, 6.0, 600, 120),), {"A": 1.0, "sigma": 10.0, "r": 10.0,
                                                         "X0": 3.0}, ic="custom", kind="strip",
                 title="fig7c_walker"),
        MapPanel("c0", (Axis("B", 0.1, 6.0, 600, 120),), {"A": 1.0, "sigma": 10.0, "r": 10.0,
                                                          "X0": 0.0}, ic="custom", kind="strip",
                 title="fig7c_rest"),
    ), 2),
    "fig8": Figure("fig8", r"Low-memory model (eq. 8): $(A, B)$ map at $\sigma = r = 5$", (
        MapPanel("a", AB_axes(), {"sigma": 5.0, "r": 5.0}, model="lowmemory", title="fig8"),
    ), 1),
}


def named_points() -> dict[str, list[dict[str, float]]]:
    """Every parameter point the paper's text names, by figure (for the range tests)."""
    f4 = [(1, 5, 10, 10), (1, 5, 10, 40), (1.05, 9, 10, 10), (0.6, 1.55, 10, 10)]
    f3 = [(1, 5, 8, 15), (1, 5, 20, 15), (1, 5, 4.5, 19.5)] + f4
    pts = {"fig3": [dict(A=a, B=b, sigma=s, r=r) for a, b, s, r in f3],
           "fig5": [dict(A=a, B=b) for a, b, s, r in f4] + [dict(A=2.0, B=0.5)],
           "fig7": [dict(B=1.5, X0=3.0), dict(B=3.0, X0=3.0), dict(B=3.0, X0=0.0)]}
    return pts
