"""The verdict machinery of the reproduction report (``paper.report``): a claim and its verdict,
the claims table, the stores a report may read, and the class fractions it quotes.

Verdicts (the rules are in ``paper.report``'s docstring): ``AGREES`` when the run meets the
claim as stated (at least ``MOST`` of the cells for "nearly all"/"only"/"mostly", every named
class at least ``SOME`` for "a mixture"), ``DIFFERS`` when it does not, ``NOT_COMPARABLE`` when
the run cannot test it.
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np

from ..analysis import Behavior
from .recipes import FIGURES, MapPanel
from .runner import run_map, store_path

NAMED = [  # (figure panel, (A, B, sigma, r), the paper's words)
    ("3(d)", (1, 5, 8, 15), "back_and_forth"),
    ("3(e)", (1, 5, 20, 15), "runaway"),
    ("3(f)", (1, 5, 4.5, 19.5), "irregular"),
    ("4(a)", (1, 5, 10, 10), "back_and_forth"),
    ("4(b)", (1, 5, 10, 40), "irregular"),
    ("4(c)", (1.05, 9, 10, 10), "irregular"),
    ("4(d)", (0.6, 1.55, 10, 10), "irregular"),
]


MOST = 0.90
SOME = 0.01
AGREES, DIFFERS, NOT_COMPARABLE = "agrees", "differs", "not comparable"


@dataclass
class Claim:
    """One claim of the paper, the verdict of this run and the number behind it."""

    where: str
    claim: str
    verdict: str
    number: str


def judged(ok: bool | None) -> str:
    return NOT_COMPARABLE if ok is None else (AGREES if ok else DIFFERS)


def claim_table(claims: list[Claim], with_where: bool = True) -> list[str]:
    head = "| figure | claim of the paper | verdict | this run |" if with_where else \
        "| claim of the paper | verdict | this run |"
    rows = [head, "|---|---|---|---|" if with_where else "|---|---|---|"]
    for c in claims:
        cells = ([c.where] if with_where else []) + [c.claim, f"**{c.verdict}**", c.number]
        rows.append("| " + " | ".join(cells) + " |")
    return rows


class Run:
    """The stores this report may read: those of the figures drawn now, and any other already
    in the output folder (never computed here)."""

    def __init__(self, opts, names: list[str]) -> None:
        self.opts, self.names = opts, set(names)

    def map(self, fig: str, label: str):
        panel = map_panel(fig, label)
        if fig in self.names or store_path(self.opts, panel).exists():
            return run_map(panel, self.opts)
        return None


def map_panel(fig: str, label: str) -> MapPanel:
    return next(p for p in FIGURES[fig].panels if isinstance(p, MapPanel) and p.label == label)


def fractions(codes: np.ndarray) -> dict[str, float]:
    codes = np.asarray(codes).ravel()
    n = max(codes.size, 1)
    return {b.name: float(np.sum(codes == b)) / n for b in Behavior}


def format_fractions(fr: dict[str, float]) -> str:
    return ", ".join(f"{k} {100 * v:.1f} %" for k, v in fr.items() if v > 0) or "none"


def transitions(codes: np.ndarray, axis: int) -> float:
    """Mean number of class changes along ``axis`` (per transect)."""
    c = np.asarray(codes)
    return float(np.mean(np.sum(np.diff(c, axis=axis) != 0, axis=axis)))



def percent(x: float) -> str:
    return "n/a" if x is None or not math.isfinite(x) else f"{100 * x:.1f} %"
