"""The package's import graph has no cycle, counting imports inside functions too, and its
subpackages are layers: a module imports only from its own layer or the layers below it (a report
imports its analysis, a registry imports the layers it updates, and never the other way round)."""
import ast
from pathlib import Path

import pytest

PACKAGE = Path(__file__).resolve().parent.parent / "afcjax"


def modules() -> dict:
    out = {}
    for f in PACKAGE.rglob("*.py"):
        parts = list(f.relative_to(PACKAGE.parent).with_suffix("").parts)
        out[".".join(parts[:-1] if parts[-1] == "__init__" else parts)] = f
    return out


def imports(name: str, path: Path, known) -> set:
    """The afcjax modules `name` imports anywhere in its file (`from . import x` names module x)."""
    package = name if path.name == "__init__.py" else name.rpartition(".")[0]
    out = set()
    for node in ast.walk(ast.parse(path.read_text())):
        if isinstance(node, ast.ImportFrom):
            base = node.module or ""
            if node.level:
                parts = package.split(".")[:len(package.split(".")) - node.level + 1]
                base = ".".join(parts + ([base] if base else []))
            out |= {f"{base}.{a.name}" if f"{base}.{a.name}" in known else base for a in node.names}
        elif isinstance(node, ast.Import):
            out |= {a.name for a in node.names}
    return {m for m in out if m in known and m not in (name, "afcjax")}


def cycle(graph: dict):
    """One import cycle as a list of modules, or None (depth-first search with colours)."""
    state, path = {}, []

    def visit(v):
        state[v] = "open"
        path.append(v)
        for w in sorted(graph[v]):
            if state.get(w) == "open":
                return path[path.index(w):] + [w]
            if w not in state and (found := visit(w)):
                return found
        state[v] = "done"
        path.pop()

    for v in sorted(graph):
        if v not in state and (found := visit(v)):
            return found


# Lowest first (docs/CONTRIBUTING.md, "Where code lives"). cli, the command-line conventions, imports
# nothing of afcjax; the commands (afcjax.sweep, ..., every __main__) and the registry are above all.
LAYERS = (("afcjax.cli",), ("afcjax.physics",), ("afcjax.simulation",), ("afcjax.linear",),
          ("afcjax.analysis", "afcjax.envelope"), ("afcjax.files",), ("afcjax.reports",), ("afcjax.runs",))


def layer(module: str) -> int:
    if not module.endswith(".__main__"):
        for i, names in enumerate(LAYERS):
            if any(module == n or module.startswith(n + ".") for n in names):
                return i
    return len(LAYERS)


def test_no_import_cycles():
    known = modules()
    assert {"afcjax.linear", "afcjax.envelope", "afcjax.registry"} <= set(known)
    found = cycle({m: imports(m, f, known) for m, f in known.items()})
    assert found is None, "import cycle: " + " -> ".join(found)


def test_the_cycle_finder_finds_one():
    with pytest.raises(AssertionError):
        assert cycle({"a": {"b"}, "b": {"c"}, "c": {"a"}}) is None
    assert cycle({"a": {"b"}, "b": set()}) is None


def upward(graph: dict) -> list:
    """Each import of a higher layer's module, as "importer -> imported"."""
    return sorted(f"{m} -> {i}" for m, deps in graph.items() for i in deps if layer(i) > layer(m))


def test_the_subpackages_are_layers():
    known = modules()
    found = upward({m: imports(m, f, known) for m, f in known.items()})
    assert not found, "imports from a higher layer: " + "; ".join(found)
    assert {layer(m) for m in known} == set(range(len(LAYERS) + 1)), "a layer with no module"


def test_the_layer_check_finds_an_upward_import():
    assert upward({"afcjax.physics.model": {"afcjax.runs.chunks", "afcjax.physics.params"},
                   "afcjax.linear.__main__": {"afcjax.reports.linear_report"}}) == [
        "afcjax.physics.model -> afcjax.runs.chunks"]
