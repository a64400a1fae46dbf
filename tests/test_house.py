"""House rules that keep the layout honest (#28): no import circle between the project's modules, no SQL
outside the results store, no file of the project pointing outside the checkout."""

import ast
import subprocess
from pathlib import Path

from tests.conftest import ROOT

PACKAGES = ("orchestrator", "workers", "dashboards")


def _modules() -> dict[str, Path]:
    mods = {}
    for package in PACKAGES:
        for path in (ROOT / package).rglob("*.py"):
            parts = path.relative_to(ROOT).with_suffix("").parts
            mods[".".join(parts[:-1] if parts[-1] == "__init__" else parts)] = path
    return mods


def _imports(mods: dict[str, Path]) -> dict[str, set[str]]:
    """module -> the project modules it imports, at module level or inside a function (a lazy import
    still ties the two modules together)."""

    def resolve(name: str) -> str | None:
        while name and name not in mods:
            name = name.rpartition(".")[0]
        return name or None

    graph: dict[str, set[str]] = {m: set() for m in mods}
    for mod, path in mods.items():
        for node in ast.walk(ast.parse(path.read_text())):
            if isinstance(node, ast.ImportFrom) and node.module and node.level == 0:
                targets = [resolve(f"{node.module}.{a.name}") or resolve(node.module) for a in node.names]
            elif isinstance(node, ast.Import):
                targets = [resolve(a.name) for a in node.names]
            else:
                continue
            graph[mod] |= {t for t in targets if t and t != mod}
    return graph


def _cycles(graph: dict[str, set[str]]) -> list[list[str]]:
    """Strongly connected components of more than one module (Tarjan)."""
    index: dict[str, int] = {}
    low: dict[str, int] = {}
    stack: list[str] = []
    out: list[list[str]] = []

    def visit(v: str) -> None:
        index[v] = low[v] = len(index)
        stack.append(v)
        for w in graph[v]:
            if w not in index:
                visit(w)
                low[v] = min(low[v], low[w])
            elif w in stack:
                low[v] = min(low[v], index[w])
        if low[v] == index[v]:
            component = []
            while True:
                w = stack.pop()
                component.append(w)
                if w == v:
                    break
            if len(component) > 1:
                out.append(sorted(component))

    for v in sorted(graph):
        if v not in index:
            visit(v)
    return out


def test_the_cycle_finder_finds_a_circle():
    assert _cycles({"a": {"b"}, "b": {"c"}, "c": {"a"}, "d": {"a"}}) == [["a", "b", "c"]]


def test_no_import_circle_between_the_projects_modules():
    assert _cycles(_imports(_modules())) == []


def test_no_sql_outside_the_results_store():
    store = {ROOT / "orchestrator" / "store.py", ROOT / "orchestrator" / "store_schema.py"}
    offenders = []
    for folder in (*PACKAGES, "scripts", "benchmarks"):
        for path in (ROOT / folder).rglob("*.py"):
            text = path.read_text()
            if path not in store and ("import sqlite3" in text or "SELECT " in text):
                offenders.append(str(path.relative_to(ROOT)))
    assert offenders == []


def test_no_project_file_points_outside_the_checkout():
    """Tests and .ci may read the lab's shared folder; a user's clone has none, so nothing else cites it. Text
    files only (-I): scanning the committed stores and checkpoints whole took 15 s of the fast tier, for none."""
    hits = subprocess.run(["git", "grep", "-I", "-l", "../shared", "--", ".", ":!tests", ":!.ci"], cwd=ROOT,
                          capture_output=True, text=True).stdout.split()
    assert hits == []


def test_only_the_method_objects_branch_on_a_methods_name():
    """base / pcd / cfg are objects (orchestrator/methods.py); code reads what a method can do, never its name."""
    owner = ROOT / "orchestrator" / "methods.py"
    offenders = []
    for package in PACKAGES:
        for path in (ROOT / package).rglob("*.py"):
            for node in ast.walk(ast.parse(path.read_text())):
                if path != owner and isinstance(node, ast.Compare) and any(
                        isinstance(c, ast.Constant) and c.value in ("base", "pcd", "cfg")
                        for c in (node.left, *node.comparators)):
                    offenders.append(f"{path.relative_to(ROOT)}:{node.lineno}")
    assert offenders == []


def test_the_wire_contract_is_neutral():
    """The policy server and client import the contract (workers/contract.py), not a policy family."""
    graph = _imports(_modules())
    remote = {m: deps for m, deps in graph.items() if m.startswith("workers.remote")}
    assert all(not any(d.startswith("workers.policies") for d in deps) for deps in remote.values()), remote
    assert any("workers.contract" in deps for deps in remote.values())
    assert "workers.contract" in graph["workers.policies.ar.policy"]
