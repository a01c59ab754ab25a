"""Is a shipped front limited by its step budget? Tune it again with more L-BFGS steps and compare.

Writes a copy of a front file (default sweeps/front_lqi.yaml) with `optimizer.steps` set to --steps,
tunes it into a temporary folder (`python -m afcjax.tune`, validation included) and prints, point by
point against the committed results/tune-<name>/front.csv: the objectives, whether the point
converged and in how many steps, and its envelope efficiency. J is not compared: the ideal and
nadir points that normalise it come from the anchors, which move with the budget too. The file's
`front.exchange` applies to both runs (so a point may take several solves of that budget); the
numbers in README and NOTES.md dated 2026-12-22 compare against fronts made before the exchange.

    python benchmarks/front_budget.py [sweeps/front_lqi.yaml] [--steps 200]
"""
from __future__ import annotations

import argparse
import re
import tempfile
import time
from pathlib import Path

import pandas as pd
import yaml

from afcjax import tune

ROOT = Path(__file__).resolve().parent.parent
SHOWN = ["spectral_aw", "spectral_tyre_load_rms", "converged", "steps", "envelope_efficiency"]


def main(argv=None):
    ap = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    ap.add_argument("file", nargs="?", default=str(ROOT / "sweeps" / "front_lqi.yaml"))
    ap.add_argument("--steps", type=int, default=200)
    a = ap.parse_args(argv)
    text = Path(a.file).read_text()
    doc = yaml.safe_load(text)
    shipped = pd.read_csv(ROOT / "results" / f"tune-{doc['name']}" / "front.csv")
    budget = doc["optimizer"]["steps"]
    if a.steps == budget:
        ap.error(f"--steps {a.steps} is the file's own budget: give another")
    # the file's own text with one number changed (a YAML round trip would turn its `on:` keys into True)
    text, n = re.subn(r"^(optimizer:.*\bsteps:\s*)\d+", rf"\g<1>{a.steps}", text, flags=re.M)
    assert n == 1, f"{a.file}: no one-line `optimizer: {{..., steps: N}}` to change"
    with tempfile.TemporaryDirectory() as d:
        f = Path(d) / Path(a.file).name
        f.write_text(text)
        t0 = time.perf_counter()
        assert tune.main([str(f), "--out", str(Path(d) / "out"), "-q"]) == 0
        seconds = time.perf_counter() - t0
        longer = pd.read_csv(Path(d) / "out" / "front.csv")
    both = shipped[["point", "kind", *SHOWN]].merge(longer[["point", *SHOWN]], on="point",
                                                     suffixes=(f"_{budget}", f"_{a.steps}"))
    pd.set_option("display.width", 250)
    print(both.to_string(index=False))
    gain = both[f"envelope_efficiency_{a.steps}"] - both[f"envelope_efficiency_{budget}"]
    print(f"\n{doc['name']}: converged {int(both[f'converged_{budget}'].sum())} of {len(both)} at {budget} steps, "
          f"{int(both[f'converged_{a.steps}'].sum())} at {a.steps}; envelope efficiency change "
          f"{gain.min():+.4f} to {gain.max():+.4f} (median {gain.median():+.4f}); {a.steps} steps took {seconds:.0f} s")


if __name__ == "__main__":
    main()
