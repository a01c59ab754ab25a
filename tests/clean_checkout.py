"""After the README's first command, is the checkout clean? (run by .ci/run in CI's clean clone)

Runs the README's first command as written, then reads `git status --porcelain`. On a machine like
the one that committed results/ it must be empty. On another CPU XLA may round differently and the
adaptive solver take slightly different steps (README: "What reproduces, and how closely"), so a
modified file is accepted only within that statement: tables with the same rows, labels and flags,
metrics within METRIC_RTOL, step counts within STEPS_RTOL, meta.json byte-identical, and figures or
the heatmap data changed only where a table changed too. Anything untracked, deleted or outside
those bounds fails, with the file and the column named.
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
METRIC_RTOL = 2e-5   # rtol 1e-6 of the solver, seen through tables rounded to 6 significant digits
STEPS_RTOL = 0.05    # PD's rejected steps read 57 on one CPU and 51 on another; totals move less
FOLLOWERS = (".png", ".parquet")  # drawn from the tables: may move only when a table moved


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
        numeric = pd.api.types.is_float_dtype(a) and pd.api.types.is_float_dtype(b)
        if not numeric or col.startswith(("share_", "scenarios")):
            if not a.equals(b):
                out.append(f"{name}: column {col!r} changed (labels, flags and counts must not)")
            continue
        rtol = STEPS_RTOL if col.startswith("steps") else METRIC_RTOL
        x, y = a.to_numpy(float), b.to_numpy(float)
        bad = ~(np.isclose(x, y, rtol=rtol, atol=0) | (np.isnan(x) & np.isnan(y)))
        if bad.any():
            i = int(np.flatnonzero(bad)[0])
            out.append(f"{name}: column {col!r} row {i}: {x[i]!r} -> {y[i]!r}, beyond rtol {rtol:g}")
    return out


def judge(changes: list[tuple[str, str]], head_text, work_text) -> list[str]:
    """Problems in `git status --porcelain` entries [(code, path)], reading a file's committed and
    working versions through head_text(path) and work_text(path)."""
    problems, tables_moved, followers = [], False, []
    for code, path in changes:
        if code != "M":
            problems.append(f"{path}: {'untracked' if code == '??' else 'status ' + code} "
                            "(a run may only rewrite tracked files)")
        elif path.endswith(".csv"):
            problems += table_differences(path, pd.read_csv(io.StringIO(head_text(path))),
                                          pd.read_csv(io.StringIO(work_text(path))))
            tables_moved = True
        elif path.endswith(FOLLOWERS):
            followers.append(path)
        else:
            problems.append(f"{path}: changed (it holds no number that rounding could move)")
    if followers and not tables_moved:
        problems += [f"{p}: changed although no table did" for p in followers]
    return problems


def porcelain() -> list[tuple[str, str]]:
    out = subprocess.run(["git", "status", "--porcelain", "--untracked-files=all"], cwd=ROOT,
                         check=True, capture_output=True, text=True).stdout
    return [(line[:2].strip(), line[3:]) for line in out.splitlines() if line]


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
    show = lambda p: subprocess.run(["git", "show", f"HEAD:{p}"], cwd=ROOT, check=True,
                                    capture_output=True, text=True).stdout
    problems = judge(changes, show, lambda p: (ROOT / p).read_text())
    for code, path in changes:
        print(f"  {code} {path}")
    if problems:
        print("clean checkout: FAILED\n  " + "\n  ".join(problems), file=sys.stderr)
        return 1
    print("clean checkout: files changed only within the README's cross-CPU statement")
    return 0


if __name__ == "__main__":
    sys.exit(main())
