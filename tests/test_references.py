"""Equation references in the code and docs name the paper's numbers.

The paper numbers its equations 1-8 in the text and A1 in the appendix: eq. (3) the Lorenz-like
model, (4) the characteristic polynomial, (5)-(6) r_c and omega^2, (7)-(8) the low-memory model
(the second-order equation and its first-order system) and (A1) the low-memory eigenvalues
(docs/architecture.md, "Layers").
"""

from __future__ import annotations

import re
from pathlib import Path

import pytest

ROOT = Path(__file__).resolve().parent.parent
PAPER_NUMBERS = {str(n) for n in range(1, 9)} | {"A1"}
LOW_MEMORY = {"7", "8", "A1"}
# "eq. 3", "eqs. (7)-(8)", "Eq. (A1)", "eqs. 4-6", "eq. (2)-(3)"
REF = re.compile(r"\b[Ee]qs?\.\s*\(?([0-9A][0-9]*|A[0-9]+)\)?(?:\s*[-,]\s*\(?([0-9A][0-9]*)\)?)?")


def sources() -> list[Path]:
    files = sorted((ROOT / "src" / "pilotwave").rglob("*.py")) + sorted((ROOT / "docs").glob("*.md"))
    return files + [ROOT / "README.md"]


def references(text: str) -> list[tuple[int, str, list[str], str]]:
    """(line number, line, the equation numbers named, the 40 characters before) for every
    reference in ``text``."""
    out = []
    for i, line in enumerate(text.splitlines(), 1):
        for m in REF.finditer(line):
            lo, hi = m.group(1), m.group(2)
            nums = [lo] if hi is None else ([str(n) for n in range(int(lo), int(hi) + 1)]
                                            if lo.isdigit() and hi.isdigit() else [lo, hi])
            out.append((i, line, nums, line[max(0, m.start() - 40):m.start()]))
    return out


def about_low_memory(before: str) -> bool:
    """The reference follows a mention of the low-memory model, with no other model named
    before it and no other reference in between."""
    hits = list(re.finditer(r"low-?memory", before, re.I))
    return (bool(hits) and not re.search(r"full|Lorenz|multi", before, re.I)
            and not re.search(r"\beqs?\.", before[hits[-1].end():], re.I))


def test_the_pattern_reads_every_form_of_reference():
    got = [nums for _, _, nums, _ in references("eq. 3; eqs. (7)-(8); Eq. (A1); eqs. 4-6; eq. (2)")]
    assert got == [["3"], ["7", "8"], ["A1"], ["4", "5", "6"], ["2"]]
    assert references("frequency, equal, seq. 9") == []
    assert about_low_memory("the low-memory model (") and not about_low_memory("low-memory and full (")


@pytest.mark.parametrize("path", sources(), ids=lambda p: str(p.relative_to(ROOT)))
def test_equation_numbers_exist_in_the_paper(path):
    for i, line, nums, _ in references(path.read_text()):
        assert set(nums) <= PAPER_NUMBERS, f"{path.name}:{i}: {line.strip()}"


@pytest.mark.parametrize("path", sources(), ids=lambda p: str(p.relative_to(ROOT)))
def test_low_memory_references_are_eqs_7_8_or_A1(path):
    for i, line, nums, before in references(path.read_text()):
        if about_low_memory(before):
            assert set(nums) <= LOW_MEMORY, f"{path.name}:{i}: {line.strip()}"
