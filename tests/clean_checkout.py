"""After the README's first command, is the checkout clean? (run by .ci/run in CI's clean clone)

Runs the README's first command as written, then reads `git status --porcelain`. On a machine like
the one that committed results/ it must be empty. On another CPU XLA may round differently and the
adaptive solver take slightly different steps (README: "What reproduces, and how closely"), so a
modified file is accepted only within that statement: tables (CSV, and the Parquet data the maps
draw) with the same rows, labels, counts and shares, metrics within METRIC_RTOL, step counts within
STEPS_RTOL; meta.json byte-identical; a figure changed only where a table in its folder changed too.
Anything untracked, deleted, renamed or outside those bounds fails, with the file and the column
named.
"""
from __future__ import annotations

import io
import pathlib
import re
import subprocess
import sys
import time

import numpy as np
import pandas as pd

ROOT = pathlib.Path(__file__).resolve().parents[1]
# The solver's rtol 1e-6 acts on the states; an error metric is a small difference of states (AFC's
# e_max_after_2s is 1.7 mm of a 40 mm step), so it moves by up to ~25x that, relative to itself.
METRIC_RTOL = 1e-4
STEPS_RTOL = 0.15  # step counts and rejected steps: PD's rejected read 57 on one CPU and 51 on another
TABLES = (".csv", ".parquet")


def first_command(readme: str) -> str:
    """The README's first fenced bash block."""
    return re.search(r"```bash\n(.*?)```", readme, re.S).group(1).strip()


def table_differences(name: str, old: pd.DataFrame, new: pd.DataFrame) -> list[str]:
    """What differs between two versions of a results table beyond the reproducibility statement."""
    if list(old.columns) != list(new.columns) or len(old) != len(new):
        return [f"{name}: columns or row count changed ({list(old.columns)} x {len(old)} -> "
                f"{list(new.columns)} x {len(new)})"]
    out = []
    for col in old.columns:
        a, b = old[col], new[col]
        number = lambda x: pd.api.types.is_numeric_dtype(x) and not pd.api.types.is_bool_dtype(x)
        if not (number(a) and number(b)) or col.startswith(("share_", "scenarios")):
            if not a.equals(b):
                out.append(f"{name}: column {col!r} changed (labels, flags and counts must not)")
            continue
        rtol = STEPS_RTOL if col.startswith(("steps", "rejected")) else METRIC_RTOL
        x, y = a.to_numpy(float), b.to_numpy(float)
        bad = ~(np.isclose(x, y, rtol=rtol, atol=0) | (np.isnan(x) & np.isnan(y)))
        if bad.any():
            i = int(np.flatnonzero(bad)[0])
            out.append(f"{name}: column {col!r} row {i}: {x[i]!r} -> {y[i]!r}, beyond rtol {rtol:g}")
    return out


def read_table(path: str, data: bytes) -> pd.DataFrame:
    return pd.read_parquet(io.BytesIO(data)) if path.endswith(".parquet") else pd.read_csv(io.BytesIO(data))


def judge(changes: list[tuple[str, str]], head_bytes, work_bytes) -> list[str]:
    """Problems in `git status --porcelain` entries [(code, path)], reading a file's committed and
    working versions through head_bytes(path) and work_bytes(path)."""
    problems, moved, figures = [], set(), []
    for code, path in changes:
        if code != "M":
            problems.append(f"{path}: {'untracked' if code == '??' else 'status ' + code} "
                            "(a run may only rewrite tracked files)")
        elif path.endswith(TABLES):
            problems += table_differences(path, read_table(path, head_bytes(path)), read_table(path, work_bytes(path)))
            moved.add(str(pathlib.PurePosixPath(path).parent))
        elif path.endswith(".png"):
            figures.append(path)
        else:
            problems.append(f"{path}: changed (it holds no number that rounding could move)")
    problems += [f"{p}: changed although no table in its folder did" for p in figures
                 if str(pathlib.PurePosixPath(p).parent) not in moved]
    return problems


def porcelain() -> list[tuple[str, str]]:
    """[(status code, path)]: NUL-separated, so that no path is quoted; a rename's source is skipped."""
    out = subprocess.run(["git", "status", "--porcelain=v1", "-z", "--untracked-files=all"], cwd=ROOT,
                         check=True, capture_output=True, text=True).stdout.split("\0")
    entries, i = [], 0
    while i < len(out) and out[i]:
        code, path = out[i][:2].strip(), out[i][3:]
        entries.append((code, path))
        i += 2 if code[:1] in ("R", "C") else 1
    return entries


def main() -> int:
    command = first_command((ROOT / "README.md").read_text())
    print(f"README's first command: {command}", flush=True)
    t0 = time.perf_counter()
    if subprocess.run(["bash", "-c", command], cwd=ROOT).returncode != 0:
        print("clean checkout: the README's first command failed", file=sys.stderr)
        return 1
    print(f"README's first command took {time.perf_counter() - t0:.1f} s", flush=True)
    changes = porcelain()
    if not changes:
        print("clean checkout: git status --porcelain is empty after the README's first command")
        return 0
    show = lambda p: subprocess.run(["git", "show", f"HEAD:{p}"], cwd=ROOT, check=True, capture_output=True).stdout
    problems = judge(changes, show, lambda p: (ROOT / p).read_bytes())
    for code, path in changes:
        print(f"  {code} {path}")
    if problems:
        print("clean checkout: FAILED\n  " + "\n  ".join(problems), file=sys.stderr)
        return 1
    print("clean checkout: files changed only within the README's cross-CPU statement")
    return 0


if __name__ == "__main__":
    sys.exit(main())
