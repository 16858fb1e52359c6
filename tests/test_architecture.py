"""The walls of the house (docs/architecture.md): import-linter's contracts in pyproject.toml, no
import cycles, and the ceilings every module keeps: cyclomatic complexity 20 per function (radon),
500 lines per module."""

from __future__ import annotations

import shutil
import subprocess
import sys
from pathlib import Path

import grimp
from radon.complexity import cc_visit

ROOT = Path(__file__).resolve().parent.parent
SRC = ROOT / "src" / "maneuver"
MAX_COMPLEXITY = 20
MAX_LINES = 500
SOURCES = sorted(p for p in SRC.rglob("*.py") if "__pycache__" not in p.parts)


def test_the_import_contracts_hold():
    exe = shutil.which("lint-imports", path=str(Path(sys.executable).parent)) or shutil.which("lint-imports")
    proc = subprocess.run([exe, "--no-cache", "--config", str(ROOT / "pyproject.toml")], cwd=ROOT,
                          capture_output=True, text=True, timeout=300)
    assert proc.returncode == 0, proc.stdout[-4000:] + proc.stderr[-2000:]
    assert "0 broken" in proc.stdout and "6 kept" in proc.stdout


def test_the_contracts_are_not_vacuous():
    # the layers hold something: the runner does import the bench adapters and the judges, the
    # reports do read the facts, and the checker the model
    graph = grimp.build_graph("maneuver", exclude_type_checking_imports=True)
    for importer, imported in (("maneuver.scheduler", "maneuver.bench"), ("maneuver.scheduler", "maneuver.criteria"),
                               ("maneuver.report", "maneuver.record"), ("maneuver.plan", "maneuver.model")):
        assert graph.find_shortest_chain(importer, imported) or graph.chain_exists(importer, imported, as_packages=True)


def test_no_module_imports_itself_round_a_cycle():
    graph = grimp.build_graph("maneuver", exclude_type_checking_imports=True)
    modules = sorted(graph.modules)
    edges = {m: set(graph.find_modules_directly_imported_by(m)) for m in modules}
    index: dict[str, int] = {}
    low: dict[str, int] = {}
    stack: list[str] = []
    on_stack: set[str] = set()
    cycles: list[list[str]] = []

    def visit(v: str) -> None:  # Tarjan's strongly connected components
        index[v] = low[v] = len(index)
        stack.append(v)
        on_stack.add(v)
        for w in edges[v]:
            if w not in index:
                visit(w)
                low[v] = min(low[v], low[w])
            elif w in on_stack:
                low[v] = min(low[v], index[w])
        if low[v] == index[v]:
            comp = []
            while True:
                w = stack.pop()
                on_stack.discard(w)
                comp.append(w)
                if w == v:
                    break
            if len(comp) > 1:
                cycles.append(sorted(comp))

    sys.setrecursionlimit(max(sys.getrecursionlimit(), 10 * len(modules)))
    for m in modules:
        if m not in index:
            visit(m)
    assert not cycles, cycles


def test_no_function_is_too_complex():
    over = []
    for path in SOURCES:
        for block in cc_visit(path.read_text(encoding="utf-8")):
            if block.complexity > MAX_COMPLEXITY:
                over.append(f"{path.relative_to(ROOT)}:{block.lineno} {block.fullname}: {block.complexity}")
    assert not over, "above complexity 20:\n" + "\n".join(over)


def test_no_module_is_too_long():
    long = [f"{p.relative_to(ROOT)}: {n} lines" for p in SOURCES
            if (n := len(p.read_text(encoding="utf-8").splitlines())) > MAX_LINES]
    assert not long, long
