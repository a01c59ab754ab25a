#!/usr/bin/env bash
# The GPU check of the performance issue, prepared but not yet run on a GPU (none was lent as of
# 2026-12-15): the payload sweep, then afcjax against diffrax at 1e4-1e6 lanes, on whatever single
# accelerator JAX sees. Needs a CUDA build of jax in the environment (pip install -e '.[bench]'
# "jax[cuda12]"); nothing in afcjax assumes a CPU: one device runs plain jit with no shard_map, the
# default chunk is 32 768 lanes per accelerator (parallel.lanes_per_device) and the CPU-only XLA
# options are not passed (core.compiler_options).
#
#     bash benchmarks/gpu_check.sh [OUT_DIR]
set -euo pipefail
out=${1:-results/gpu}
mkdir -p "$out"
python -c "import jax; d = jax.devices()[0]; print(d.platform, d.device_kind)" | tee "$out/device.txt"
AFCJAX_CACHE_DIR=off python -m afcjax.sweep sweeps/payload.yaml --out "$out/payload" --quiet --overwrite
python -c "import json; m = {**json.load(open('$out/payload/meta.json')), **json.load(open('$out/payload/run.json'))}; print('payload sweep:', m['rows'], 'rows in', round(m['wall_time_s'], 1), 's,', round(m['rows_per_s']), 'rows/s')" | tee -a "$out/device.txt"
for n in 10000 100000 1000000; do
  python benchmarks/throughput.py --n "$n" --n-acc 2 --solvers afcjax,diffrax 2>&1 | tail -4 | tee "$out/throughput_$n.txt"
done
