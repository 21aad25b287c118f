"""The package's layout as the contributor section of the README states it: no import
circle among the project's modules, the analysis never imports the simulation stages, and
no module of granwave/ grows past about 400 lines."""

from __future__ import annotations

import ast
from pathlib import Path

from tests.conftest import ROOT

PACKAGES = ("granwave", "decks", "analysis")


def _module(path: Path) -> str:
    return ".".join(path.relative_to(ROOT).with_suffix("").parts)


def import_graph() -> dict[str, set[str]]:
    """{module: the project modules it imports} for granwave/, decks/ and analysis/,
    function-level imports included."""
    graph: dict[str, set[str]] = {}
    modules = {_module(p): p for pkg in PACKAGES for p in (ROOT / pkg).glob("*.py")}
    for name, path in modules.items():
        deps: set[str] = set()
        for node in ast.walk(ast.parse(path.read_text())):
            if isinstance(node, ast.ImportFrom) and node.module:
                targets = [node.module] + [f"{node.module}.{a.name}" for a in node.names]
            elif isinstance(node, ast.Import):
                targets = [a.name for a in node.names]
            else:
                continue
            deps |= {t for t in targets if t in modules and t != name}
        graph[name] = deps
    return graph


def cycles(graph: dict[str, set[str]]) -> list[list[str]]:
    """Every import circle of ``graph`` found by a depth-first search (one path each)."""
    found, state = [], {}

    def visit(node: str, path: list[str]) -> None:
        state[node] = "open"
        for dep in sorted(graph[node]):
            if state.get(dep) == "open":
                found.append([*path[path.index(dep):], dep] if dep in path else [node, dep])
            elif dep not in state:
                visit(dep, [*path, dep])
        state[node] = "done"

    for node in sorted(graph):
        if node not in state:
            visit(node, [node])
    return found


def test_the_cycle_finder_finds_a_planted_circle():
    graph = {"a": {"b"}, "b": {"c"}, "c": {"a"}, "d": set()}
    assert cycles(graph) == [["a", "b", "c", "a"]]
    assert cycles({"a": {"b"}, "b": set()}) == []


def test_no_import_circle():
    assert cycles(import_graph()) == []


def test_the_analysis_never_imports_the_stages():
    graph = import_graph()
    bad = {m: sorted(d for d in deps if d.startswith("decks"))
           for m, deps in graph.items() if m.startswith("analysis")}
    assert {m: d for m, d in bad.items() if d} == {}


def test_granwave_imports_neither_decks_nor_analysis():
    graph = import_graph()
    assert {m: sorted(d) for m, d in graph.items() if m.startswith("granwave")
            and any(x.startswith(("decks", "analysis")) for x in d)} == {}


def test_no_granwave_module_is_over_about_400_lines():
    sizes = {p.name: len(p.read_text().splitlines()) for p in (ROOT / "granwave").glob("*.py")}
    assert {n: s for n, s in sizes.items() if s > 420} == {}


def test_each_engine_is_one_record_with_its_decks():
    """A config's engine.name is a record of granwave/engines.py, and each record's template
    folder holds the three decks the stages and the verification render."""
    from granwave.engines import ENGINES
    from granwave.schema import schema

    names = schema()["properties"]["engine"]["properties"]["name"]["enum"]
    assert sorted(names) == sorted(ENGINES)
    for rec in ENGINES.values():
        for deck in ("relax", "vibrate", "disks"):
            assert (ROOT / "templates" / rec.template(deck)).is_file(), (rec.name, deck)
