"""Sweep/tune file loading and validation, atomic writes. Errors name the file, key path and line."""
from __future__ import annotations

import hashlib
import json
import logging
import math
import os
import re
import shutil
import sys
import tempfile
from pathlib import Path

import yaml

from ..physics import params as P

LOG = logging.getLogger(__name__)


class MissingData(FileNotFoundError):
    """A redraw (`--redraw`, python -m afcjax.figures) found no data to draw from: the message
    names the file and the command that writes it."""


def need(path: Path, command: str) -> Path:
    """path, or MissingData naming it and the command that writes it (a redraw's input)."""
    if not Path(path).is_file():
        raise MissingData(f"{path} is missing: run `{command}`")
    return Path(path)


def fresh(meta: Path, spec_hash: str, command: str) -> None:
    """MissingData unless the results beside `meta` (a sweep's or ILC file's meta.json) were made by
    the file whose hash is spec_hash: a redraw never draws an older file's data under a newer file's axes."""
    doc = json.loads(need(meta, command).read_text())
    if doc.get("sweep_hash", doc.get("hash")) != spec_hash:
        raise MissingData(f"{meta.parent} holds the results of another version of the file: run `{command}`")


def redraw_command(redraw, *args) -> int:
    """A command's --redraw: run its redraw, print each figure written, or exit 2 naming the missing data."""
    try:
        for path in redraw(*args):
            print(f"-> {path} (redrawn)")
    except MissingData as e:
        print(f"error: --redraw: {e}", file=sys.stderr)
        return 2
    return 0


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


class Loader(yaml.SafeLoader):
    """SafeLoader with the YAML 1.2 core schema's booleans, integers and floats. YAML 1.1 (PyYAML)
    reads on/off/yes/no as booleans (the key `on:` of disturbance.constant.on would become True),
    1e-6 as a string, 010 as octal 8 and 1:40 as the base-60 number 100."""

    def construct_yaml_int(self, node):  # decimal (010 is 10), 0o octal, 0x hexadecimal; no _, 0b or base 60
        text = self.construct_scalar(node)
        sign, body = (-1 if text[0] == "-" else 1, text[1:]) if text[0] in "+-" else (1, text)
        base = {"0o": 8, "0x": 16}.get(body[:2], 10)
        return sign * int(body[2:] if base != 10 else body, base)


_CORE = "tag:yaml.org,2002:"
Loader.yaml_implicit_resolvers = {
    ch: [(tag, rx) for tag, rx in rs if tag not in (_CORE + "bool", _CORE + "int", _CORE + "float")]
    for ch, rs in yaml.SafeLoader.yaml_implicit_resolvers.items()
}
Loader.add_implicit_resolver(_CORE + "bool", re.compile(r"^(?:true|True|TRUE|false|False|FALSE)$"), list("tTfF"))
Loader.add_implicit_resolver(_CORE + "int", re.compile(r"^(?:[-+]?[0-9]+|0o[0-7]+|0x[0-9a-fA-F]+)$"),
                             list("-+0123456789"))
Loader.add_implicit_resolver(_CORE + "float", re.compile(
    r"^(?:[-+]?(?:\.[0-9]+|[0-9]+(?:\.[0-9]*)?)(?:[eE][-+]?[0-9]+)?|[-+]?\.(?:inf|Inf|INF)|\.(?:nan|NaN|NAN))$"),
    list("-+0123456789."))
Loader.add_constructor(_CORE + "int", Loader.construct_yaml_int)

MAX_FILE_BYTES = 1 << 20  # a sweep or tune file is a page of YAML; anything bigger is not one


MAX_DEPTH = 16  # nesting levels; a sweep file uses at most 5


def _refuse_anchors_and_depth(path, text):
    """Anchors, aliases and deep nesting are refused from the event stream, before anything is
    built: expanding nested aliases (a "billion laughs") grows without bound, composing thousands
    of nested brackets overflows Python's stack, and no afcjax file needs either."""
    depth = 0
    for ev in yaml.parse(text, Loader=Loader):
        name = getattr(ev, "anchor", None)
        if isinstance(ev, yaml.AliasEvent) or name is not None:
            what = f"alias *{name}" if isinstance(ev, yaml.AliasEvent) else f"anchor &{name}"
            raise FileError(path, "", ev.start_mark.line + 1,
                            f"YAML {what}: anchors (&) and aliases (*) are not supported; write the values out")
        depth += isinstance(ev, yaml.CollectionStartEvent) - isinstance(ev, yaml.CollectionEndEvent)
        if depth > MAX_DEPTH:
            raise FileError(path, "", ev.start_mark.line + 1,
                            f"nested more than {MAX_DEPTH} levels deep; a sweep or tune file needs at most 5")


def _refuse_duplicates(path, node, prefix=""):
    """PyYAML keeps the last of two equal keys without a word; name both lines instead."""
    if isinstance(node, yaml.MappingNode):
        seen = {}
        for k, v in node.value:
            key = f"{prefix}.{k.value}" if prefix else str(k.value)
            if key in seen:
                raise FileError(path, key, k.start_mark.line + 1,
                                f"duplicate key (first given on line {seen[key]}); keep one")
            seen[key] = k.start_mark.line + 1
            _refuse_duplicates(path, v, key)
    elif isinstance(node, yaml.SequenceNode):
        for i, v in enumerate(node.value):
            _refuse_duplicates(path, v, f"{prefix}[{i}]")


def read_text(path) -> str:
    """The file as UTF-8 text, or a FileError that says why it is not one."""
    path = Path(path)
    try:
        if path.is_dir():
            raise FileError(path, "", None, "is a directory; give a YAML file")
        size = path.stat().st_size
        if size > MAX_FILE_BYTES:
            raise FileError(path, "", None, f"is {size} bytes; a sweep or tune file is at most {MAX_FILE_BYTES} bytes")
        raw = path.read_bytes()
    except FileNotFoundError:
        raise FileError(path, "", None, "no such file") from None
    except OSError as e:
        raise FileError(path, "", None, f"cannot read it ({e.strerror or e.__class__.__name__})") from None
    if b"\0" in raw:
        raise FileError(path, "", None, "is a binary file (it contains NUL bytes); give a YAML text file")
    try:
        return raw.decode("utf-8")
    except UnicodeDecodeError as e:
        line = raw[:e.start].count(b"\n") + 1
        raise FileError(path, "", line, f"is not UTF-8 text (byte 0x{raw[e.start]:02x} at offset {e.start}); "
                        "save it as UTF-8") from None


class Doc:
    """A parsed YAML file plus the line of every key, for error messages."""

    def __init__(self, path):
        self.path = Path(path)
        self.text = read_text(path)
        try:
            _refuse_anchors_and_depth(path, self.text)
            node = yaml.compose(self.text, Loader=Loader)
            _refuse_duplicates(path, node)
            self.data = yaml.load(self.text, Loader=Loader)
        except yaml.YAMLError as e:
            mark = getattr(e, "problem_mark", None)
            line = mark.line + 1 if mark else None
            raise FileError(path, "", line, f"YAML syntax error: {getattr(e, 'problem', None) or e}") from None
        self.lines = _lines(node) if node is not None else {}
        if self.data is None:
            raise FileError(path, "", None, "the file is empty; a sweep or tune file is a mapping (name:, axes:, ...)")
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
    return {dict: "a mapping", list: "a list", str: "a string", bool: "a boolean", type(None): "nothing"}.get(
        type(x), type(x).__name__)


def number(doc: Doc, key, x, *, integer=False, finite=True):
    """x if it is a number (an integer if asked); finite unless `finite=False` (parameter values,
    whose own rules say where inf is allowed: params.check_value)."""
    ok = isinstance(x, int) if integer else isinstance(x, (int, float))
    if isinstance(x, bool) or not ok:
        shown = str(x).lower() if isinstance(x, bool) else repr(x)  # as YAML wrote it
        raise doc.error(key, f"must be {'an integer' if integer else 'a number'}; got {type_name(x)} {shown}")
    if finite and not math.isfinite(x):
        raise doc.error(key, f"must be a finite number; got {x}")
    return x


def label_index(doc, key, path, value):
    """A label axis value (an ISO road class letter) -> its index, as the scenarios store it."""
    labels = P.LABELS[path]
    if not isinstance(value, str) or value.upper() not in labels:
        raise doc.error(key, f"{path} must be one of {', '.join(labels)}; got {value!r}")
    return labels.index(value.upper())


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
        inner = flatten(doc, v, path, key) if isinstance(v, dict) else {}
        for p_, (_, k_) in inner.items():
            if p_ in out:  # a dotted and a nested key for one parameter
                raise doc.error(k_, f"sets {p_} a second time (also {out[p_][1]}); give it once")
        if isinstance(v, dict):
            out.update(inner)
        elif path in out:
            raise doc.error(key, f"sets {path} a second time (also {out[path][1]}); give it once")
        elif path in P.PATHS:
            out[path] = (number(doc, key, v, finite=False), key)
        elif path in P.LABELS:  # a road class letter, stored as its index
            out[path] = (float(label_index(doc, key, path, v)), key)
        else:
            hint = P.closest(path, P.PATHS)
            raise doc.error(key, f"unknown parameter {path!r}" + (f"; did you mean {hint!r}?" if hint else ""))
    if not prefix:
        refuse_two_ways(doc, {p: k for p, (_, k) in out.items()})
    return out


def refuse_two_ways(doc: Doc, keys: dict) -> None:
    """A derived axis and the parameter it sets (actuator.bandwidth and actuator.tau) in one mapping:
    one would silently win. keys: {path: the file key that sets it}."""
    for d, derived in P.DERIVED.items():
        if d in keys and derived.target in keys:
            raise doc.error(keys[d], f"{d} sets {derived.target}, which {keys[derived.target]} also sets; give one")


def run_or_refuse(file, fn):
    """(fn(), 0); a FileError or ValueError instead prints `error: ...` on stderr and gives (None, 2):
    the CLIs' bad-input contract (a message, exit code 2, no traceback)."""
    import sys

    try:
        return fn(), 0
    except FileError as e:
        print(f"error: {e}", file=sys.stderr)
    except ValueError as e:
        print(f"error: {file}: {e}", file=sys.stderr)
    return None, 2


def check_out(out: Path):
    """An output folder must be a folder we can write, or a path whose existing part is one; checked
    before any work, so that a run never computes and then fails to save."""
    out = Path(out)
    for p in [out, *out.parents]:
        if p.is_symlink() and not p.exists():
            raise FileError(out, "--out", None, f"{p} is a symbolic link to {os.readlink(p)}, which does not exist")
        if p.exists():
            if not p.is_dir():
                raise FileError(out, "--out", None, f"{p} is an existing file, not a folder; give a folder")
            if not os.access(p, os.W_OK | os.X_OK):
                raise FileError(out, "--out", None, f"cannot write into {p} (permission denied); give another folder")
            return


def refuse_out(out: Path) -> int:
    """check_out for the commands without an input file: 0, or 2 after printing why."""
    import sys

    try:
        check_out(out)
    except FileError as e:
        print(f"error: {e}", file=sys.stderr)
        return 2
    return 0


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
        LOG.info("wrote %s", path)
    finally:
        if os.path.exists(tmp):
            os.unlink(tmp)


def atomic_text(path: Path, text: str):
    atomic_write(path, lambda p: p.write_text(text))


def atomic_json(path: Path, obj):
    atomic_text(path, json.dumps(obj, indent=2, default=str) + "\n")


def terminal_table(df, key: str | None = None) -> str:
    """df as text that fits the terminal ($COLUMNS, else 100): as is where it fits; a short table
    (<= 12 rows) with a `key` column turned so that each row of df is a column headed by its key;
    otherwise wrapped into blocks of columns."""
    width = shutil.get_terminal_size((100, 24)).columns
    fits = lambda text: max(map(len, text.splitlines()), default=0) <= width
    text = df.to_string(index=False)
    if fits(text):
        return text
    if key is not None and key in df and len(df) <= 12:
        whole = lambda x: float(x).is_integer() and abs(x) < 1e15  # noqa: E731  (counts: all their digits)
        turned = df.set_index(key).T.to_string(float_format=lambda x: f"{x:.0f}" if whole(x) else f"{x:.6g}")
        if fits(turned):
            return turned
    return df.to_string(index=False, line_width=width)
