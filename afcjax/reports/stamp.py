"""A committed figure says how it was made: each PNG carries, in its metadata, the command that
writes it, a hash of the code that draws it and a hash of the data it draws, so a figure drawn by
older code, or from other data than what is committed beside it, is found by a test
(tests/test_stamps.py, tests/test_redraw*.py) instead of going stale silently.

The drawing hash covers the drawing function's source, the sources of the afcjax functions it calls
(transitively) and the module-level constants they read (styles, scales, metric declarations), plus
STYLE_VERSION. The stamp names the drawer by its module path, and the hashed sources include their
import lines, so moving a module stales its figures as changing how they are drawn does: stamp
them again with `python -m afcjax.figures`.
"""
from __future__ import annotations

import dis
import hashlib
import importlib
import inspect
import struct
import types
from pathlib import Path

STYLE_VERSION = 1  # bump for a drawing change the hash cannot see (matplotlib's own defaults)
KEYS = ("afcjax-command", "afcjax-drawing", "afcjax-drawer", "afcjax-data")


def _names(code: types.CodeType):
    yield from code.co_names
    for c in code.co_consts:
        if isinstance(c, types.CodeType):
            yield from _names(c)


def _local_imports(fn) -> dict:
    """{name: object} of what fn imports from afcjax inside its body (`from ..simulation.metrics import declared`)."""
    out, consts, module = {}, [], None
    for ins in dis.get_instructions(fn):
        if ins.opname == "LOAD_CONST":
            consts = (consts + [ins.argval])[-2:]  # IMPORT_NAME follows (level, fromlist)
        elif ins.opname == "IMPORT_NAME":
            level = consts[0] if len(consts) == 2 and isinstance(consts[0], int) else 0
            module = None
            if level or ins.argval.startswith("afcjax"):
                package = fn.__module__.rsplit(".", level)[0] if level else ""
                name = ".".join(p for p in (package, ins.argval) if p)
                module = importlib.import_module(name)
        elif ins.opname == "IMPORT_FROM" and module is not None and hasattr(module, ins.argval):
            out[ins.argval] = getattr(module, ins.argval)
    return out


def _constant(value) -> bool:
    return isinstance(value, (str, int, float, tuple, dict, frozenset)) and " at 0x" not in repr(value)


def drawing_hash(fn) -> str:
    """sha256 over the sources of fn and the afcjax functions it reaches, and the constants they read."""
    seen, parts, todo = set(), [f"style {STYLE_VERSION}"], [fn]
    while todo:
        f = todo.pop()
        if f in seen:
            continue
        seen.add(f)
        parts.append(inspect.getsource(f))
        local = _local_imports(f)
        for name in sorted(set(_names(f.__code__))):
            v = local[name] if name in local else f.__globals__.get(name)
            if isinstance(v, types.FunctionType) and v.__module__.startswith("afcjax"):
                todo.append(v)
            elif _constant(v):  # a set's order follows the hash seed: sorted
                parts.append(f"{name} = {sorted(map(repr, v)) if isinstance(v, frozenset) else v!r}")
    return hashlib.sha256("\n".join(sorted(parts)).encode()).hexdigest()[:16]


def _importable(fn):
    """fn as its module's importable copy: under `python -m afcjax.x` a drawer defined in afcjax.x
    lives in __main__, whose name neither the hash's walk nor a later test can follow."""
    import sys

    spec = getattr(sys.modules["__main__"], "__spec__", None) if fn.__module__ == "__main__" else None
    return getattr(importlib.import_module(spec.name), fn.__qualname__) if spec is not None else fn


MANTISSA_BITS = 24  # 6e-8 relative: a 1-ulp difference crosses a rounding boundary once in 2^28 numbers


def data_hash(fig) -> str:
    """sha256 over the numbers and words a figure draws: every axes' limits, scales and tick
    positions, every line's points, every collection's offsets, values and path vertices (meshes,
    scatters, contours, fills), every image and every text the drawing sets (titles, labels,
    legends; automatic tick labels are only made when the figure renders, and follow from the
    tick positions). Two figures drawn from the same data by the same code hash alike, also on
    another CPU: the numbers are hashed to 1 part in 2^MANTISSA_BITS, because numpy's and
    matplotlib's vector maths (log scales, autoscaled limits) round the last bits differently on
    other instruction sets, far below a pixel."""
    import numpy as np

    h = hashlib.sha256()

    def add(a):
        m, e = np.frexp(np.ma.filled(np.ma.asarray(a, float), np.nan))  # exact: m in [0.5, 1)
        q = np.ldexp(np.round(m * 2.0**MANTISSA_BITS), e - MANTISSA_BITS) + 0.0  # + 0.0: no -0.0
        h.update(np.ascontiguousarray(q).tobytes())

    for ax in fig.axes:
        add([*ax.get_xlim(), *ax.get_ylim()])
        add(ax.get_xticks())
        add(ax.get_yticks())
        h.update(f"{ax.get_xscale()} {ax.get_yscale()}".encode())
        for line in ax.lines:
            add(line.get_xydata())
        for coll in ax.collections:
            add(coll.get_offsets())
            if coll.get_array() is not None:
                add(coll.get_array())
            for path in coll.get_paths():
                add(path.vertices)
        for image in ax.images:
            add(image.get_array())
    from matplotlib.text import Text

    for text in fig.findobj(Text):
        h.update(text.get_text().encode())
    return h.hexdigest()[:16]


def metadata(drawer, command: str, fig=None) -> dict:
    drawer = _importable(drawer)
    out = {"afcjax-command": command, "afcjax-drawing": drawing_hash(drawer),
           "afcjax-drawer": f"{drawer.__module__}.{drawer.__qualname__}"}
    return out if fig is None else {**out, "afcjax-data": data_hash(fig)}


def save_png(fig, path: Path, drawer, command: str, dpi: int = 110):
    """fig -> path (written atomically), stamped with `command`, the drawing hash of `drawer` and
    the hash of the data it draws."""
    from ..files.io import atomic_write

    stamp = metadata(drawer, command, fig)
    atomic_write(Path(path), lambda p: fig.savefig(p, dpi=dpi, format="png", metadata=stamp))


def read(path: Path) -> dict:
    """The PNG's text chunks (tEXt), {keyword: text}."""
    data, out, i = Path(path).read_bytes(), {}, 8
    while i + 8 <= len(data):
        n, kind = struct.unpack(">I4s", data[i:i + 8])
        if kind == b"tEXt":
            key, _, text = data[i + 8:i + 8 + n].partition(b"\0")
            out[key.decode("latin-1")] = text.decode("latin-1")
        i += 12 + n
    return out
