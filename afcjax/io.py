"""Sweep/tune file loading and validation, atomic writes. Errors name the file, key path and line."""
from __future__ import annotations

import hashlib
import json
import os
import tempfile
from pathlib import Path

import yaml

from . import params as P


class FileError(ValueError):
    """A bad sweep or tune file: reported as 'FILE:LINE: key: message', exit code 2."""

    def __init__(self, file, key, line, message):
        self.file, self.key, self.line = str(file), key, line
        where = f"{file}:{line}" if line else str(file)
        super().__init__(f"{where}: {key + ': ' if key else ''}{message}")


def _lines(node, prefix="", out=None):
    """Map dotted key paths to 1-based line numbers from a composed YAML node tree."""
    out = {} if out is None else out
    if isinstance(node, yaml.MappingNode):
        for k, v in node.value:
            path = f"{prefix}.{k.value}" if prefix else str(k.value)
            out[path] = k.start_mark.line + 1
            _lines(v, path, out)
    elif isinstance(node, yaml.SequenceNode):
        for i, v in enumerate(node.value):
            path = f"{prefix}[{i}]"
            out[path] = v.start_mark.line + 1
            _lines(v, path, out)
    return out


class Doc:
    """A parsed YAML file plus the line of every key, for error messages."""

    def __init__(self, path):
        self.path = Path(path)
        try:
            self.text = self.path.read_text()
        except FileNotFoundError:
            raise FileError(path, "", None, "no such file") from None
        except (IsADirectoryError, PermissionError, UnicodeDecodeError) as e:
            raise FileError(path, "", None, f"cannot read it ({e.__class__.__name__})") from None
        try:
            node = yaml.compose(self.text, Loader=yaml.SafeLoader)
            self.data = yaml.safe_load(self.text)
        except yaml.YAMLError as e:
            mark = getattr(e, "problem_mark", None)
            line = mark.line + 1 if mark else None
            raise FileError(path, "", line, f"YAML syntax error: {getattr(e, 'problem', e)}") from None
        self.lines = _lines(node) if node is not None else {}
        if not isinstance(self.data, dict):
            raise FileError(path, "", 1, "the file must be a mapping of keys (name:, base:, ...)")
        self.hash = hashlib.sha256(self.text.encode()).hexdigest()

    def error(self, key, message):
        up = key
        line = self.lines.get(up)
        while line is None and "." in up:  # a key written in shorthand: use the enclosing key's line
            up = up.rsplit(".", 1)[0]
            line = self.lines.get(up)
        return FileError(self.path, key, line, message)


def check_keys(doc: Doc, mapping, allowed, prefix):
    if not isinstance(mapping, dict):
        raise doc.error(prefix, f"must be a mapping; got {type_name(mapping)}")
    for k in mapping:
        if k not in allowed:
            hint = P.closest(str(k), allowed)
            extra = f"; did you mean {hint!r}?" if hint else f"; allowed: {', '.join(allowed)}"
            raise doc.error(f"{prefix}.{k}" if prefix else str(k), f"unknown key{extra}")


def type_name(x):
    return {dict: "a mapping", list: "a list", str: "a string", bool: "true/false", type(None): "nothing"}.get(
        type(x), type(x).__name__)


def number(doc: Doc, key, x, *, integer=False):
    ok = isinstance(x, int) if integer else isinstance(x, (int, float))
    if isinstance(x, bool) or not ok:
        raise doc.error(key, f"must be {'an integer' if integer else 'a number'}; got {type_name(x)} {x!r}")
    return x


def flatten(doc: Doc, mapping, prefix, key_prefix) -> dict:
    """Nested or dotted parameter mapping -> {path: value}, with unknown paths reported."""
    out = {}
    if mapping is None:
        return out
    if not isinstance(mapping, dict):
        raise doc.error(key_prefix, f"must be a mapping of parameters; got {type_name(mapping)}")
    for k, v in mapping.items():
        path = f"{prefix}.{k}" if prefix else str(k)
        key = f"{key_prefix}.{k}"
        if isinstance(v, dict):
            out.update(flatten(doc, v, path, key))
        elif path in P.PATHS:
            out[path] = (number(doc, key, v), key)
        else:
            hint = P.closest(path, P.PATHS)
            raise doc.error(key, f"unknown parameter {path!r}" + (f"; did you mean {hint!r}?" if hint else ""))
    return out


def atomic_write(path: Path, write):
    """write(tmp_path) then rename over `path`: a kill never leaves a truncated file."""
    path = Path(path)
    path.parent.mkdir(parents=True, exist_ok=True)
    fd, tmp = tempfile.mkstemp(dir=path.parent, prefix=f".{path.name}.", suffix=".tmp")
    os.close(fd)
    try:
        write(Path(tmp))
        umask = os.umask(0)
        os.umask(umask)
        os.chmod(tmp, 0o666 & ~umask)  # mkstemp makes 0600; give the usual permissions
        os.replace(tmp, path)
    finally:
        if os.path.exists(tmp):
            os.unlink(tmp)


def atomic_text(path: Path, text: str):
    atomic_write(path, lambda p: p.write_text(text))


def atomic_json(path: Path, obj):
    atomic_text(path, json.dumps(obj, indent=2, default=str) + "\n")
