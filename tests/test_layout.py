"""The package's import graph has no cycle, counting imports inside functions too: a report imports
its analysis, a registry imports the layers it updates, and never the other way round."""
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


def test_no_import_cycles():
    known = modules()
    assert {"afcjax.linear", "afcjax.envelope", "afcjax.registry"} <= set(known)
    found = cycle({m: imports(m, f, known) for m, f in known.items()})
    assert found is None, "import cycle: " + " -> ".join(found)


def test_the_cycle_finder_finds_one():
    with pytest.raises(AssertionError):
        assert cycle({"a": {"b"}, "b": {"c"}, "c": {"a"}}) is None
    assert cycle({"a": {"b"}, "b": set()}) is None
