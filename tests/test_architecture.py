"""The package's shape, read from its source (AST only, nothing imported): no import cycle among
pilotwave's modules, counting imports made inside functions too (docs/architecture.md,
"Layers"), and the size limits of the same page (functions ~80 lines, modules ~450 lines)."""

from __future__ import annotations

import ast
from pathlib import Path

PACKAGE = Path(__file__).resolve().parents[1] / "src" / "pilotwave"

# Import ties allowed for now, as (importer, imported) edges. Empty: every cycle is gone (the
# models take their sine from the bottom package ``numerics``, not from ``solvers``, whose lanes
# name the paper's models). Add an edge here only with the issue that will remove it.
KNOWN_CYCLE_EDGES: set[tuple[str, str]] = set()

MAX_FUNCTION_LINES = 80
MAX_MODULE_LINES = 450
# Over the limits today, to be split (a new entry needs a reason; the test fails when an entry
# is no longer needed, so the list only shrinks). The numba kernels' step loops are exempt:
# they shrink with the kernel options record (files owned by the kernel work).
KERNEL_FILES = {"solvers/dopri5.py", "solvers/features.py", "solvers/lanes.py"}
KNOWN_LONG_MODULES: set[str] = set()
KNOWN_LONG_FUNCTIONS: set[tuple[str, str]] = set()


def module_name(path: Path) -> str:
    parts = list(path.relative_to(PACKAGE.parent).with_suffix("").parts)
    if parts[-1] == "__init__":
        parts.pop()
    return ".".join(parts)


def _targets(mod: str, is_pkg: bool, node: ast.stmt, files) -> list[str]:
    """The modules an import statement needs: ``from X import a`` needs X.a when that is a
    module, else X itself (a name X defines)."""
    if isinstance(node, ast.Import):
        return [a.name for a in node.names]
    if node.level:
        base = mod.split(".") if is_pkg else mod.split(".")[:-1]
        base = base[:len(base) - (node.level - 1)]
        source = ".".join(base + ([node.module] if node.module else []))
    else:
        source = node.module or ""
    subs = [f"{source}.{a.name}" for a in node.names if f"{source}.{a.name}" in files]
    return subs + ([source] if len(subs) < len(node.names) else [])


def import_graph() -> dict[str, set[str]]:
    """module -> the pilotwave modules it imports (at module level or inside functions).

    Importing ``a.b.c`` also runs ``a`` and ``a.b`` first; those count unless they are
    packages the importer itself lives in (a package's ``__init__`` re-exporting its own
    modules is the usual layout, not a tie)."""
    files = {module_name(p): p for p in PACKAGE.rglob("*.py")}
    graph: dict[str, set[str]] = {m: set() for m in files}
    for mod, path in files.items():
        is_pkg = path.name == "__init__.py"
        own = {".".join(mod.split(".")[:k]) for k in range(1, mod.count(".") + 1)}
        for node in ast.walk(ast.parse(path.read_text(), str(path))):
            if not isinstance(node, (ast.Import, ast.ImportFrom)):
                continue
            for name in _targets(mod, is_pkg, node, files):
                parts = name.split(".")
                for k in range(1, len(parts) + 1):
                    target = ".".join(parts[:k])
                    if target in files and target != mod and (target not in own or k == len(parts)):
                        graph[mod].add(target)
    return graph


def cycles(graph: dict[str, set[str]], skip: set[tuple[str, str]] = frozenset()) -> list[list[str]]:
    """The strongly connected components with more than one module (Tarjan)."""
    index: dict[str, int] = {}
    low: dict[str, int] = {}
    stack: list[str] = []
    on: set[str] = set()
    out: list[list[str]] = []

    def visit(v: str) -> None:
        index[v] = low[v] = len(index)
        stack.append(v)
        on.add(v)
        for w in sorted(graph[v]):
            if (v, w) in skip:
                continue
            if w not in index:
                visit(w)
                low[v] = min(low[v], low[w])
            elif w in on:
                low[v] = min(low[v], index[w])
        if low[v] == index[v]:
            comp = []
            while True:
                w = stack.pop()
                on.discard(w)
                comp.append(w)
                if w == v:
                    break
            if len(comp) > 1:
                out.append(sorted(comp))

    for v in sorted(graph):
        if v not in index:
            visit(v)
    return out


def test_no_import_cycle():
    found = cycles(import_graph(), KNOWN_CYCLE_EDGES)
    assert not found, "import cycles: " + "; ".join(" <-> ".join(c) for c in found)


def test_cycle_finder_finds_a_cycle():
    assert cycles({"a": {"b"}, "b": {"c"}, "c": {"a"}, "d": {"a"}}) == [["a", "b", "c"]]
    assert cycles({"a": {"b"}, "b": set()}) == []


def _sizes():
    """(long modules, long functions outside numba kernels), as paths relative to the package."""
    modules, functions = set(), set()
    for path in sorted(PACKAGE.rglob("*.py")):
        rel = path.relative_to(PACKAGE).as_posix()
        text = path.read_text()
        if len(text.splitlines()) > MAX_MODULE_LINES and rel not in KERNEL_FILES:
            modules.add(rel)
        for node in ast.walk(ast.parse(text)):
            if not isinstance(node, (ast.FunctionDef, ast.AsyncFunctionDef)):
                continue
            numba = any("njit" in ast.unparse(d) or "jit(" in ast.unparse(d)
                        or ast.unparse(d) == "inlined"      # numerics/jit.py's decorator
                        for d in node.decorator_list)
            if node.end_lineno - node.lineno + 1 > MAX_FUNCTION_LINES and not numba:
                functions.add((rel, node.name))
    return modules, functions


def test_module_and_function_sizes():
    modules, functions = _sizes()
    assert modules <= KNOWN_LONG_MODULES, f"modules over {MAX_MODULE_LINES} lines: " \
        f"{sorted(modules - KNOWN_LONG_MODULES)}"
    assert functions <= KNOWN_LONG_FUNCTIONS, f"functions over {MAX_FUNCTION_LINES} lines: " \
        f"{sorted(functions - KNOWN_LONG_FUNCTIONS)}"
    assert modules == KNOWN_LONG_MODULES and functions == KNOWN_LONG_FUNCTIONS, \
        "a known exception is gone: remove it from the list " \
        f"{sorted((KNOWN_LONG_MODULES - modules) | (KNOWN_LONG_FUNCTIONS - functions))}"


def test_no_citation_outside_the_repository():
    """The code cites docs/, never a design file the repository does not hold."""
    root = PACKAGE.parents[1]
    hits = [f"{p.relative_to(root)}:{i}" for d in ("src", "tests")
            for p in sorted((root / d).rglob("*.py")) if p.name != "test_architecture.py"
            for i, line in enumerate(p.read_text().splitlines(), 1) if "DESIGN Sec" in line]
    assert not hits, hits



def test_no_test_hook_ships_in_the_package():
    """The sweep tests' fault injection (delays, dying workers, chunk logs) lives in
    tests/sweep_hooks.py, wrapped around the package's functions; the package reads no
    test-only environment variable."""
    hits = [p.relative_to(PACKAGE).as_posix() for p in sorted(PACKAGE.rglob("*.py"))
            if "PILOTWAVE_SWEEP_TEST" in p.read_text()]
    assert not hits, hits
    assert not (PACKAGE / "sweep" / "hooks.py").exists()
