"""Elementwise operations per lane and loop iteration in the optimised HLO of a solve's while loop.

What it counts: for each instruction of the loop body, the elementwise arithmetic it performs per
iteration, divided by the lane count. A fusion's loop emitter evaluates its fused expression per
output element and recomputes fused operands there (nothing is hoisted), so each fused instruction
counts the elements its consumers demand (fused_work): an operand behind a broadcast or a slice
at the consumer's size, a concatenate's operands at their share, demands through different
slices added. An unfused elementwise instruction counts its own elements. The count is an upper
bound: the emitter caches a value per index within one output element, so where several slices of
one array are each broadcast back to the output (the extremes' update masks), the chain upstream of
the broadcast is evaluated once per output element, not once per slice; the model adds them. Data movement (slice, broadcast, reshape,
concatenate, copy, dynamic-slice, tuple plumbing, constants, iota) is not counted, and neither are
reduces and custom calls (listed apart). The earlier count in NOTES.md took each fused op at its own
shape, which overstates the ops behind slices and understates those behind broadcasts.

    python benchmarks/hlo_ops.py [--lanes 1024] [--controller afc] [--road bump_hole] [--top 12] [--profile]

--profile also runs the solve once under jax.profiler and prints the time of each fusion per
iteration (XLA CPU's thunk executor records one trace event per kernel), so that a change to the
count can be set against the time it actually takes: fewer operations need not mean a faster step.
"""
from __future__ import annotations

import argparse
import collections
import glob
import gzip
import json
import re
import tempfile

import numpy as np

import afcjax  # noqa: F401
from afcjax.simulation import core
from afcjax.physics import params as P

ELEMENTWISE = {
    "add", "subtract", "multiply", "divide", "maximum", "minimum", "compare", "select", "and", "or", "xor", "not",
    "negate", "abs", "exponential", "exponential-minus-one", "log", "log-plus-one", "sqrt", "rsqrt", "cbrt", "floor",
    "ceil", "round-nearest-afz", "round-nearest-even", "convert", "power", "tanh", "sine", "cosine", "clamp", "sign",
    "is-finite", "remainder", "atan2", "shift-left", "shift-right-logical", "shift-right-arithmetic", "popcnt",
}
INSTR = re.compile(r"^\s*(?:ROOT\s+)?%?([\w.\-]+)\s*=\s*(.+?)\s+([a-z][a-z0-9\-]*)\((.*)$")
HEADER = re.compile(r"^(?:ENTRY\s+)?%?([\w.\-]+)\s.*\{\s*$")
SHAPE = re.compile(r"[a-z]+\d*\[([\d,]*)\]")


def computations(text: str) -> dict:
    """{name: [(result name, shape text, opcode, rest of line)]} from HLO text."""
    out, current = {}, None
    for line in text.splitlines():
        if current is None:
            m = HEADER.match(line)
            if m and not line[:1].isspace():  # a computation's header (instructions are indented)
                current = out.setdefault(m.group(1), [])
            continue
        if line.strip() == "}":
            current = None
            continue
        m = INSTR.match(line)
        if m:
            current.append(m.groups())
    return out


def elements(shape: str) -> int:
    """The largest array in a (possibly tuple) shape, in elements."""
    sizes = [int(np.prod([int(d) for d in dims.split(",") if d])) if dims else 1 for dims in SHAPE.findall(shape)]
    return max(sizes, default=1)


def operands(rest: str) -> list:
    """The operand names of an instruction (the text after its opcode's opening parenthesis)."""
    depth, end = 1, len(rest)
    for i, ch in enumerate(rest):
        depth += ch == "("
        depth -= ch == ")"
        if depth == 0:
            end = i
            break
    return re.findall(r"%([\w.\-]+)", rest[:end])


SAME_INDEX = ELEMENTWISE | {"broadcast", "reshape", "bitcast", "transpose", "copy", "slice", "dynamic-slice"}


def fused_work(comps, name, root_elements: int) -> tuple:
    """(elementwise evaluations, by opcode) of one call of a fused computation whose output has
    root_elements elements (a tuple: each of its parts). Each instruction is evaluated as many times
    as its consumers ask for elements: an elementwise, broadcast, reshape or slice consumer asks for
    as many as it evaluates itself (consumers in the same index space share one evaluation, so the
    largest such demand counts), a concatenate asks each operand for its share, and demands through
    different slices add up (different elements)."""
    instrs = comps.get(name, [])
    shape_of = {n: sh for n, sh, _, _ in instrs}
    same, apart = collections.defaultdict(float), collections.defaultdict(float)
    root = instrs[-1][0] if instrs else None
    work, by_op = 0.0, collections.Counter()
    for n, sh, op, rest in reversed(instrs):
        if n == root:
            demand = float(sum(elements(p) for p in SHAPE.findall(sh)) if op == "tuple" else elements(sh))
            if op == "tuple":
                for o in operands(rest):
                    same[o] = max(same[o], elements(shape_of.get(o, "")))
                continue
        else:
            demand = same[n] + apart[n]
        if op in ELEMENTWISE:
            work += demand
            by_op[op] += demand
        for o in operands(rest):
            if op == "concatenate":
                apart[o] += demand * elements(shape_of.get(o, "")) / max(elements(sh), 1)
            elif op in ("slice", "dynamic-slice"):
                apart[o] += demand
            elif op in SAME_INDEX:
                same[o] = max(same[o], demand)
            else:  # reduce, pad, ...: the operand in full
                apart[o] += elements(shape_of.get(o, ""))
    return work, by_op


def loop_body(comps: dict) -> str:
    """The body of the largest while loop (by instruction count, fusions included)."""
    bodies = [m for instrs in comps.values() for _, _, op, rest in instrs if op == "while"
              for m in re.findall(r"body=%?([\w.\-]+)", rest)]
    return max(bodies, key=lambda b: len(comps[b]))


def count_computation(comps, name, lanes):
    """(ops per lane, by opcode, fusions, other instructions, {branch: its count}) of one computation;
    a conditional's branches are counted apart (each runs only when taken)."""
    total, by_op, per_instr, other, branches = 0.0, collections.Counter(), [], collections.Counter(), {}
    for instr, shape, op, rest in comps[name]:
        n = elements(shape)
        if op == "fusion":
            called = re.search(r"calls=%?([\w.\-]+)", rest).group(1)
            work, ops = fused_work(comps, called, n)
            for k, v in ops.items():
                by_op[k] += v / lanes
            per_instr.append((work / lanes, instr, sum(1 for i in comps[called] if i[2] in ELEMENTWISE), n))
            total += work / lanes
        elif op in ELEMENTWISE:
            total += n / lanes
            by_op[op] += n / lanes
        elif op == "conditional":
            for br in re.findall(r"%([\w.\-]+)", re.search(r"branch_computations=\{([^}]*)\}", rest).group(1)):
                branches[br] = count_computation(comps, br, lanes)
        elif op not in ("parameter", "constant", "get-tuple-element", "tuple", "bitcast", "broadcast", "slice",
                        "reshape", "concatenate", "copy", "dynamic-slice", "dynamic-update-slice", "iota",
                        "transpose", "pad"):
            other[op] += 1
    return total, by_op, sorted(per_instr, reverse=True), other, branches


def count(text: str, lanes: int):
    comps = computations(text)
    body = loop_body(comps)
    return (body, len(comps[body]), *count_computation(comps, body, lanes))


def profile(compiled, p, lanes: int, top: int):
    """Run once under the profiler; print ns per lane and iteration in all and for each kernel."""
    import jax
    jax.block_until_ready(compiled(p))  # warm
    with tempfile.TemporaryDirectory() as d:
        with jax.profiler.trace(d):
            sol = jax.block_until_ready(compiled(p))
        events = json.load(gzip.open(glob.glob(f"{d}/**/*.trace.json.gz", recursive=True)[0]))["traceEvents"]
    took, calls = collections.Counter(), collections.Counter()
    for e in events:
        if e.get("ph") == "X" and not e["name"].startswith(("ThunkExecutor", "$")):
            took[e["name"]] += e["dur"]
            calls[e["name"]] += 1
    tries = np.asarray(sol.steps) + np.asarray(sol.rejected)
    iterations = int(tries.max())  # the loop runs until its slowest lane is done
    per = lambda us: us * 1e3 / iterations / lanes
    print(f"\nprofile: {iterations} iterations, {tries.mean():.0f} steps per lane on average; "
          f"kernels {per(sum(took.values())):.0f} ns per lane and iteration")
    for name, us in took.most_common(top):
        print(f"  {name}: {per(us):.1f} ns  (x{calls[name]})")


def main(argv=None):
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--lanes", type=int, default=1024)
    ap.add_argument("--controller", default="afc")
    ap.add_argument("--road", default="bump_hole")
    ap.add_argument("--top", type=int, default=12, help="list the costliest fusions")
    ap.add_argument("--profile", action="store_true", help="also time each kernel of one run")
    a = ap.parse_args(argv)
    over = {"vehicle.payload": np.linspace(0, 300, a.lanes), "solver.rtol": 1e-6, "solver.atol": 1e-9}
    static, p, _ = core.configure(P.Static(a.controller, road=a.road), over)
    compiled = core.compiled(static).lower(p).compile()
    text = compiled.as_text()
    body, n_instr, total, by_op, fusions, other, branches = count(text, a.lanes)
    print(f"# {a.controller}, road {a.road}, {a.lanes} lanes, one device, {__import__('time').strftime('%Y-%m-%d')}: "
          f"loop body {body} ({n_instr} instructions, {len(fusions)} fusions)")
    print(f"elementwise ops per lane and iteration: {total:,.0f}")
    print("by opcode: " + ", ".join(f"{k} {v:,.0f}" for k, v in by_op.most_common()))
    for br, (t, _, f, _, _) in branches.items():
        print(f"conditional branch {br}: {t:,.0f} ops per lane when taken ({len(f)} fusions)")
    if other:
        print("not counted (reduces, calls, ...): " + ", ".join(f"{k} x{v}" for k, v in other.most_common()))
    print("\ncostliest fusions (ops per lane; fused elementwise instructions, output elements):")
    for work, name, ops, n in fusions[:a.top]:
        print(f"  {name}: {work:,.0f}  ({ops} instructions, {n} elements)")
    if a.profile:
        profile(compiled, p, a.lanes, a.top)


if __name__ == "__main__":
    main()
