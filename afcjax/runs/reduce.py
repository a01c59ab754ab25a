"""A finished sweep's summaries, heatmap cells, status counts and worst-scenario picks, reduced
chunk file by chunk file: memory is bounded by one chunk and the number of cells, not by the
sweep's row count (a sweep of 10^9 rows assembles like one of 10^3).

Medians stay exact. `order_statistics` selects the k-th value of a streamed set by radix passes
over the values' order-preserving 64-bit keys, 16 bits a pass: a pass counts the next digit of the
keys still in play and keeps the bin holding rank k, until at most SMALL values remain, which are
then gathered and partitioned. A set of up to SMALL values takes one pass; a larger one at most
four in all (16, 32 and 48 key bits counted, then the gather; or 64 bits: one value), whatever the
values' distribution, duplicates included.
"""
from __future__ import annotations

from typing import NamedTuple

import numpy as np
import pandas as pd

from ..simulation import metrics as M

SMALL = 1 << 20  # values gathered into memory for the final selection
DIGIT = 16  # key bits resolved by each counting pass
SCATTER_POINTS = 100_000  # ok scenarios drawn per controller on a scatter (non-grid) map, about; failed ones all
_SIGN = np.uint64(1 << 63)


def sort_keys(v) -> np.ndarray:
    """float64 -> uint64 in the same order (IEEE 754 total order; NaN never reaches here)."""
    b = np.ascontiguousarray(v, np.float64).view(np.uint64)
    return np.where(b & _SIGN, ~b, b | _SIGN)


def key_values(k) -> np.ndarray:
    """The inverse of sort_keys."""
    k = np.asarray(k, np.uint64)
    return np.where(k & _SIGN, k & ~_SIGN, ~k).view(np.float64)


class _Target:
    """Rank `rank` of the set `key`, narrowed to the values whose keys start with `prefix` (`bits` long)."""

    def __init__(self, key, rank, count):
        self.key, self.want, self.rank, self.count = key, rank, rank, count  # rank: within the narrowed set
        self.prefix, self.bits = 0, 0

    def members(self, v):
        if self.bits == 0:
            return v
        return v[(sort_keys(v) >> np.uint64(64 - self.bits)) == np.uint64(self.prefix)]


def order_statistics(scan, wanted: dict) -> dict:
    """{(key, rank): the rank-th smallest value (0-based) of set `key`}.

    wanted: {key: (count, ranks)}; scan() yields, per chunk, {key: NaN-free float64 values}: the sets
    are streamed as often as the selection needs, never held whole (see the module docstring)."""
    todo = [_Target(key, r, n) for key, (n, ranks) in wanted.items() for r in sorted(set(ranks))]
    done = {}
    while todo:
        same = lambda t: (t.key, t.prefix, t.bits)  # noqa: E731  (the two ranks of one set gather its values once)
        gather = {}
        for t in todo:
            if t.count <= SMALL:
                gather.setdefault(same(t), (t, []))
        counts = {id(t): np.zeros(1 << DIGIT, np.int64) for t in todo if t.count > SMALL}
        for chunk in scan():
            for lead, parts in gather.values():
                v = chunk.get(lead.key)
                if v is not None and len(v):
                    parts.append(lead.members(v))
            for t in todo:
                v = chunk.get(t.key)
                if id(t) in counts and v is not None and len(v):
                    shift = np.uint64(64 - t.bits - DIGIT)
                    counts[id(t)] += np.bincount((sort_keys(t.members(v)) >> shift) & np.uint64((1 << DIGIT) - 1),
                                                 minlength=1 << DIGIT)
        values = {k: (np.concatenate(parts) if parts else np.zeros(0)) for k, (_, parts) in gather.items()}
        left = []
        for t in todo:
            if t.count <= SMALL:
                done[t.key, t.want] = float(np.partition(values[same(t)], t.rank)[t.rank])
                continue
            cum = np.cumsum(counts[id(t)])
            b = int(np.searchsorted(cum, t.rank, side="right"))
            t.rank -= int(cum[b - 1]) if b else 0
            t.count = int(counts[id(t)][b])
            t.prefix, t.bits = (t.prefix << DIGIT) | b, t.bits + DIGIT
            if t.bits == 64:  # every key bit fixed: one value
                done[t.key, t.want] = float(key_values(np.uint64(t.prefix)))
                continue
            left.append(t)
        todo = left
    return done


def exact_medians(scan, counts: dict) -> dict:
    """{key: median} of streamed sets of these sizes (the mean of the two middle values for an even
    count, as numpy and pandas give; NaN for an empty set)."""
    wanted = {k: (n, ((n - 1) // 2, n // 2)) for k, n in counts.items() if n}
    stats = order_statistics(scan, wanted)
    def middle(k, n):
        if not n:
            return np.nan
        lo, hi = stats[k, (n - 1) // 2], stats[k, n // 2]
        return lo if n % 2 else (lo + hi) / 2
    return {k: middle(k, n) for k, n in counts.items()}


class Reduced(NamedTuple):
    rows: int
    status_counts: dict  # {controller: {status: count}}, every status under every controller
    summary: pd.DataFrame  # summary.csv
    cells: pd.DataFrame | None  # cells.csv (grid sweeps with two plot axes)
    plot_frame: pd.DataFrame  # what the heatmaps draw: one row per (cell, status), or a scatter's sample
    positive: dict  # {metric: bool}: plot.ratio_to's controller has the metric > 0 in every ok scenario
    picks: dict  # {controller: sorted scenario indices}: trajectories.scenarios + the worst N


def sweep(spec, paths) -> Reduced:
    """Everything a sweep writes after its chunks, from paths() (the chunk files, in job order)."""
    import pyarrow.parquet as pq

    x, y, red = spec.plot["x"], spec.plot["y"], spec.plot["reduce"]
    thr = spec.plot["threshold"]
    worst = spec.trajectories["worst"]
    mets = list(dict.fromkeys([*spec.metrics, *([thr[0]] if thr else []), *([worst[0]] if worst else [])]))
    grid = bool(x and y and spec.axes) and not spec.samples
    keys = ["controller", x, y] if grid else []
    stride = max(1, -(-spec.n_scenarios() // SCATTER_POINTS))
    columns = list(dict.fromkeys(["scenario", "controller", "status", "steps", *[a for a in (x, y) if a], *mets]))

    def frames(cols=columns):
        for p in paths():
            yield pq.read_table(p, columns=cols).to_pandas()

    acc, status, cells, combos, scatter, worst_rows = {}, {}, None, None, [], {}
    for df in frames():
        ok = df.status == "ok"
        for label, g in df.groupby("controller", sort=False):
            a = acc.setdefault(label, _Totals(mets))
            a.add(g, ok[g.index], thr)
            for s, n in g.status.value_counts().items():
                status.setdefault(label, {}).setdefault(s, 0)
                status[label][s] += int(n)
            if worst:
                worst_rows[label] = _worst(worst_rows.get(label), g, ok[g.index], *worst)
        if grid:
            cells = _merge_cells(cells, _chunk_cells(df, ok, keys, mets, red), keys, red)
            combos = _merge_combos(combos, df.groupby(keys + ["status"], sort=False).size().reset_index()[keys + ["status"]])
        elif x:
            scatter.append(df.loc[~ok | _sampled(df.scenario, stride), ["controller", x, *mets, "status"]])
    medians = exact_medians(lambda: ({(lab, m): _ok_values(g, m) for lab, g in df.groupby("controller", sort=False)
                                      for m in spec.metrics} for df in frames(["controller", "status", *spec.metrics])),
                            {(lab, m): a.n_values[m] for lab, a in acc.items() for m in spec.metrics})
    summary = pd.DataFrame([a.row(lab, spec.metrics, thr, medians) for lab, a in acc.items()])
    all_status = sorted({s for d in status.values() for s in d})
    status_counts = {lab: {s: status[lab].get(s, 0) for s in all_status} for lab in sorted(status)}
    cell_table = plot_frame = None
    if grid:
        full = _finish_cells(cells, keys, mets, red)
        cell_table = full[[*keys, *spec.metrics, "failed"]]
        plot_frame = combos.merge(full.drop(columns="failed"), on=keys, how="left")
        plot_frame.loc[plot_frame.status != "ok", mets] = np.nan
    elif x:
        plot_frame = pd.concat(scatter, ignore_index=True) if scatter else pd.DataFrame()
        plot_frame.attrs["stride"] = stride
    ref = spec.plot.get("ratio_to")
    positive = {m: ref in acc and acc[ref].positive(m) for m in mets}
    picks = {}
    for c in spec.controllers:
        listed = list(spec.trajectories["scenarios"])
        top = worst_rows.get(c.label)
        picks[c.label] = sorted(set(listed + ([int(i) for i in top.scenario] if top is not None else [])))
    return Reduced(sum(a.n for a in acc.values()), status_counts, summary, cell_table, plot_frame, positive, picks)


def _sampled(scenario, stride):
    """About one scenario in `stride`, by a multiplicative hash of its index: no aliasing with a
    grid axis whose length divides the stride."""
    if stride == 1:
        return np.ones(len(scenario), bool)
    h = (scenario.to_numpy(np.uint64) * np.uint64(0x9E3779B97F4A7C15)) >> np.uint64(40)
    return (h % np.uint64(stride)) == 0


def _ok_values(g, m) -> np.ndarray:
    v = g[m].to_numpy(np.float64)[(g.status == "ok").to_numpy()]
    return v[~np.isnan(v)]


class _Totals:
    """One controller's counts and extremes, summed chunk by chunk."""

    def __init__(self, mets):
        self.n = self.n_ok = self.n_thr = self.steps_sum = 0
        self.steps_max = None
        self.lo = dict.fromkeys(mets, np.nan)  # over every row (the summary's worst), NaN skipped
        self.hi = dict.fromkeys(mets, np.nan)
        self.ok_min = dict.fromkeys(mets, np.nan)
        self.n_values = dict.fromkeys(mets, 0)  # ok rows with a value: the median's set

    def add(self, g, ok, thr):
        self.n += len(g)
        self.n_ok += int(ok.sum())
        if thr:
            self.n_thr += int((ok & (g[thr[0]] <= thr[1])).sum())
        self.steps_sum += int(g.steps.sum())
        top = g.steps.max()
        self.steps_max = top if self.steps_max is None else max(self.steps_max, top)
        for m in self.lo:
            v = g[m]
            self.lo[m] = np.fmin(self.lo[m], v.min())
            self.hi[m] = np.fmax(self.hi[m], v.max())
            self.ok_min[m] = np.fmin(self.ok_min[m], v[ok].min())
            self.n_values[m] += int(v[ok].notna().sum())

    def positive(self, m) -> bool:
        """Every ok scenario has a value > 0 (a NaN is not)."""
        return self.n_values[m] == self.n_ok and (self.n_ok == 0 or bool(self.ok_min[m] > 0))

    def row(self, label, mets, thr, medians):
        row = {"controller": label, "scenarios": self.n, "share_ok": self.n_ok / self.n}
        if thr:
            row[f"share_{thr[0]}<={thr[1]:g}"] = self.n_thr / self.n
        for m in mets:
            w = self.lo[m] if m in M.HIGHER_IS_BETTER else self.hi[m]
            row[f"{m}_worst"] = w if self.n_ok == self.n else np.nan  # a failed scenario is the worst case
            row[f"{m}_median"] = medians[label, m]
        row["steps_mean"] = self.steps_sum / self.n
        row["steps_max"] = self.steps_max
        return row


def _worst(best, g, ok, metric, k):
    """The k worst scenarios so far: failed first (they are the worst), then by the metric, the
    lowest first where lower is worse (metrics.HIGHER_IS_BETTER); ties in scenario order, so the
    pick does not depend on the chunking."""
    rows = g.assign(_bad=~ok)[["scenario", "_bad", metric]]
    both = rows if best is None else pd.concat([best, rows], ignore_index=True)
    return both.sort_values(["_bad", metric], ascending=[False, metric in M.HIGHER_IS_BETTER], na_position="first",
                            kind="stable").head(k)


_COMBINE = {"max": "max", "min": "min", "mean": "sum"}


def _chunk_cells(df, ok, keys, mets, red):
    masked = df[keys].assign(**{m: df[m].where(ok) for m in mets}, failed=~ok)
    g = masked.groupby(keys, sort=False)
    part = getattr(g[mets], _COMBINE[red])()
    if red == "mean":
        part = part.join(g[mets].count().add_suffix("__n"))
    return part.join(g["failed"].any()).reset_index()


def _merge_cells(cells, part, keys, red):
    if cells is None:
        return part
    both = pd.concat([cells, part], ignore_index=True).groupby(keys, sort=False)
    how = {c: ("any" if c == "failed" else "sum" if c.endswith("__n") else _COMBINE[red]) for c in part.columns
           if c not in keys}
    return both.agg(how).reset_index()


def _finish_cells(cells, keys, mets, red):
    if red == "mean":
        cells = cells.assign(**{m: cells[m] / cells[f"{m}__n"].where(cells[f"{m}__n"] > 0) for m in mets})
    return cells[[*keys, *mets, "failed"]]


def _merge_combos(combos, part):
    both = part if combos is None else pd.concat([combos, part], ignore_index=True)
    return both.drop_duplicates(ignore_index=True)
