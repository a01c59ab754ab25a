"""Plant realistic bugs in a copy of the package, one at a time, and run the tests against each.

Not part of CI. Each bug recompiles what it touches; by default the tests stop at the first
failure (-x), which is enough to show the bug is caught and keeps a pass to about a minute per
bug on 2 cores; --all-failures runs every test file to count them. Every bug must be caught by
at least one test; the table goes into TESTING.md.

    python benchmarks/mutation_probe.py [--only NAME ...] [--all-failures] [--out FILE]
"""
from __future__ import annotations

import argparse
import json
import os
import re
import shutil
import subprocess
import sys
import tempfile
import time
from pathlib import Path

ROOT = Path(__file__).resolve().parent.parent
# The test files run against every bug, cheap and broad ones first (each run stops at the first
# failure); the notebooks, README and Dask files exercise the same code through slower paths.
TESTS = ["tests/test_dopri.py", "tests/test_model.py", "tests/test_reference.py", "tests/test_simulate.py",
         "tests/test_paper.py", "tests/test_scenarios.py", "tests/test_sweep.py", "tests/test_badinput.py",
         "tests/test_linear.py", "tests/test_comparators.py", "tests/test_sensors.py", "tests/test_ride.py",
         "tests/test_ilc.py", "tests/test_spectral.py", "tests/test_spectral_sim.py", "tests/test_envelope.py",
         "tests/test_front.py", "tests/test_tune.py", "tests/test_registry.py"]

# name: (file, text to replace (must occur once), replacement, what the bug is)
MUTANTS = {
    "wheel_damping_sign": ("afcjax/physics/model.py", "- v.c * (y[VU] - y[VS]) - fa\n", "+ v.c * (y[VU] - y[VS]) - fa\n",
                           "the sign of the wheel's damping term flipped"),
    "no_fresh_f_after_landing": ("afcjax/simulation/dopri.py", "fresh = lambda: jnp.where(land, f(t_new, y_new[rows], args), ks[6])",
                                 "fresh = lambda: ks[6]", "no fresh f after a breakpoint landing (FSAL across a jump)"),
    "butcher_5th_digit": ("afcjax/simulation/dopri.py", "[19372 / 6561,", "[19373 / 6561,",
                          "one Butcher coefficient off in the 5th digit (19372/6561 -> 19373/6561)"),
    "resume_ignored": ("afcjax/sweep.py", "todo = (j for j in all_jobs(spec, size) if chunk_path(out, j[0], j[1]).name not in have)",
                       "todo = all_jobs(spec, size)", "resume ignored: every chunk recomputed"),
    "error_norm_old_y_only": ("afcjax/simulation/dopri.py", "rtol * jnp.maximum(jnp.abs(y0), jnp.abs(y1))", "rtol * jnp.abs(y0)",
                              "error scale from the step's start only (not max(abs y0, abs y1))"),
    "step_exponent_quarter": ("afcjax/simulation/dopri.py", "jnp.exp(-0.2 * jnp.log(", "jnp.exp(-0.25 * jnp.log(",
                              "step-size controller exponent 1/4 instead of 1/5"),
    "sample_update_dropped": ("afcjax/simulation/dopri.py", "y_new = jnp.where(at_sample, update(t_new, y5, args), y5) if sampled else y5",
                              "y_new = y5", "the sampled loop's update map never applied after t = 0"),
    "ilc_derivative_sign": ("afcjax/physics/model.py", "dm = p.gains.A * m.e + p.gains.B * m.de", "dm = p.gains.A * m.e - p.gains.B * m.de",
                            "ILC law with B e' of the wrong sign (e' = -z_s')"),
    "filter_uses_true_mass": ("afcjax/physics/model.py", "return fa - mhat * a_s", "return fa - sprung_mass(p) * a_s",
                              "the AFC estimate uses the true mass instead of M^"),
    "e_rms_without_sqrt": ("afcjax/simulation/metrics.py", '"e_rms": Metric("m", "RMS track error", formula=_rms("e2"))',
                           '"e_rms": Metric("m", "RMS track error", formula=lambda w: w.integral("e2") / w.T)',
                           "e_rms without its square root"),
    "tyre_load_without_wheel": ("afcjax/physics/model.py", "(v.ms0 + v.payload * v.payload_weight + v.mu) * v.g + c.on",
                                "(v.ms0 + v.payload * v.payload_weight) * v.g + c.on",
                                "F_st (the tyre-load normaliser) without the wheel's weight"),
    "e_ss_over_whole_run": ("afcjax/simulation/metrics.py", 'w.integral("abs_e_last_2s") / min(2.0, w.T)', 'w.integral("abs_e_last_2s") / w.T',
                            "e_ss averaged over the whole run instead of the last 2 s"),
    "travel_is_body_only": ("afcjax/physics/model.py", "travel_abs=jnp.abs(y[ZS] - y[ZU])", "travel_abs=jnp.abs(y[ZS])",
                            "travel_max from z_s alone"),
    "tyre_bound_ignored": ("afcjax/physics/model.py", "| (jnp.abs(dy[i_ft]) > b.tyre_deflection * p.vehicle.kt))", ")",
                           "the tyre-deflection runaway bound never tested"),
    "grid_index_column_major": ("afcjax/files/scenarios.py", "sub = np.unravel_index(idx, self.shape)",
                                "sub = np.unravel_index(idx, self.shape, order='F')",
                                "grid index mapped column-major (rows get other scenarios' values)"),
    "chunk_rows_off_by_one": ("afcjax/runs/chunks.py", "df[k] = np.asarray(out.metrics[k])[:n]",
                              "df[k] = np.asarray(out.metrics[k])[1:n + 1]", "a chunk's metric rows shifted by one"),
    # the modules added since the first probe: roads, ride, comparators, sensors, linear, learning,
    # spectral metrics, the envelope and the fronts
    "road_psd_exponent": ("afcjax/physics/roads.py", "power = (hi**e - lo**e) / e * N0**w", "power = (hi**e - lo**e) / e * N0**(w + 0.1)",
                          "ISO 8608 band power with N0^(w + 0.1): every band 0.1 decades off its class"),
    "road_table_curvature": ("afcjax/physics/roads.py", "return table_spacing() ** 6 / 46080", "return table_spacing() ** 6 / 4608",
                             "the road table's stated error bound 10x too loose"),
    "wk_transition_q": ("afcjax/physics/ride.py", "Q4 = 0.63", "Q4 = 0.68", "the ISO 2631 Wk transition's Q 0.63 -> 0.68"),
    "vdv_square_root": ("afcjax/simulation/metrics.py", 'jnp.sqrt(jnp.sqrt(w.integral("aw4")))', 'jnp.sqrt(w.integral("aw4"))',
                        "VDV as a square root instead of a fourth root"),
    "liftoff_half_load": ("afcjax/physics/model.py", "(ft_free > static_wheel_load(p))", "(ft_free > 0.5 * static_wheel_load(p))",
                          "lift-off counted at half the static wheel load"),
    "stop_force_sign": ("afcjax/physics/model.py", "return -p.stops.k * (d - jnp.clip(d, -gap, gap))",
                        "return p.stops.k * (d - jnp.clip(d, -gap, gap))", "bump stops pushing the wrong way"),
    "groundhook_sign": ("afcjax/physics/controllers.py", "+ g.c_gnd * m.vu", "- g.c_gnd * m.vu", "groundhook with c_gnd of the wrong sign"),
    "lqi_wheel_speed_sign": ("afcjax/physics/controllers.py", "- k[3] * m.vu", "+ k[3] * m.vu", "LQI's wheel-speed feedback of the wrong sign"),
    "lag_twice_as_slow": ("afcjax/physics/model.py", "rate = (usat - fa) / tau", "rate = (usat - fa) / (2 * tau)",
                          "the actuator's first-order lag with 2 tau"),
    "force_scale_sign": ("afcjax/physics/model.py", "f_m = (1 + s.force_scale) * fa", "f_m = (1 - s.force_scale) * fa",
                         "the force sensor's scale error of the wrong sign"),
    "growth_rate_half": ("afcjax/linear/__init__.py", "growth_rate=np.log(rho) / lin.Ts)", "growth_rate=np.log(rho) / (2 * lin.Ts))",
                         "the sampled loop's growth rate ln(rho) / (2 T_s)"),
    "wheel_mode_least_wheel": ("afcjax/linear/__init__.py", 'wheel = np.argmax(np.where(cplx & (s.imag > 0), m["wheel_share"], -1.0), 1)',
                               'wheel = np.argmin(np.where(cplx & (s.imag > 0), m["wheel_share"], 9.0), 1)',
                               "wheel_hop_damping read off the mode with the least wheel participation"),
    "ilc_forgetting_toward_zero": ("afcjax/physics/learning.py", "new = (1.0 - col(tr.gamma)) * raw + col(tr.gamma * afc.mass0)",
                                   "new = (1.0 - col(tr.gamma)) * raw", "trial ILC forgetting toward 0 instead of M^_0"),
    "mass_drift_ignored": ("afcjax/analysis/trials.py", "out &= np.abs(m[-1] - m[-2]) <= MASS_DRIFT * np.abs(m[-1])", "pass",
                           "ILC `converged` blind to the estimate's drift"),
    "rational_road_variance": ("afcjax/analysis/spectral.py", "return A, 2 * math.pi**2 * N0**2 * road.gd0 * v",
                               "return A, math.pi**2 * N0**2 * road.gd0 * v", "the rational road's white-noise intensity halved"),
    "nondominated_weak": ("afcjax/analysis/front.py", "& np.any(others < F[i], 1))", ")",
                          "a front point dropped when another merely equals it (weak dominance)"),
}


# The test files that exercise a module most directly run first: with -x a bug is reported as soon
# as any test fails, and every file still runs until one does, so the verdict is the same.
# Bugs in model.py whose nearest tests live elsewhere, by name.
FIRST_BY_BUG = {"liftoff_half_load": ["tests/test_ride.py"], "stop_force_sign": ["tests/test_ride.py"],
                "lag_twice_as_slow": ["tests/test_comparators.py"], "force_scale_sign": ["tests/test_sensors.py"],
                "vdv_square_root": ["tests/test_ride.py"]}
FIRST = {"roads": ["tests/test_ride.py"], "ride": ["tests/test_ride.py"], "controllers": ["tests/test_comparators.py"],
         "linear": ["tests/test_linear.py"], "learning": ["tests/test_ilc.py"], "trials": ["tests/test_ilc.py"],
         "spectral": ["tests/test_spectral.py"], "front": ["tests/test_front.py"], "sensors": ["tests/test_sensors.py"]}


def ordered(file, tests, name=None):
    first = [t for t in FIRST_BY_BUG.get(name, FIRST.get(Path(file).stem, [])) if t in tests]
    return first + [t for t in tests if t not in first]


def run_one(name, tests, timeout, first_only=True):
    file, old, new, _ = MUTANTS[name]
    tests = ordered(file, tests, name)
    with tempfile.TemporaryDirectory(prefix=f"mut-{name}-") as tmp:
        tmp = Path(tmp)
        for part in ("afcjax", "tests", "sweeps", "docs", "pyproject.toml"):  # docs: the generated references
            src = ROOT / part
            (shutil.copytree if src.is_dir() else shutil.copy2)(src, tmp / part)
        target = tmp / file
        text = target.read_text()
        if text.count(old) != 1:
            return dict(name=name, error=f"pattern found {text.count(old)} times in {file}")
        target.write_text(text.replace(old, new))
        env = dict(os.environ, PYTHONPATH=str(tmp))  # AFCJAX_CACHE_DIR, if set, is shared: keys are HLO hashes
        where = subprocess.run([sys.executable, "-c", "import afcjax; print(afcjax.__file__)"], cwd=tmp, env=env,
                               capture_output=True, text=True).stdout.strip()
        if not where.startswith(str(tmp)):  # an installed afcjax would shadow the planted bug
            return dict(name=name, error=f"the copy was not imported (got {where})")
        t0 = time.perf_counter()
        r = subprocess.run([sys.executable, "-m", "pytest", "-q", "-p", "no:cacheprovider", "-rfE",
                            *(["-x"] if first_only else []), *tests],
                           cwd=tmp, env=env, capture_output=True, text=True, timeout=timeout)
        wall = time.perf_counter() - t0
        # a failed test or an error (in a fixture, say) both catch the bug
        failed = sorted(set(re.findall(r"^(?:FAILED|ERROR) (\S+?)(?: - |$)", r.stdout, re.M)))
        m = re.search(r"(\d+) failed", r.stdout)
        e = re.search(r"(\d+) errors?", r.stdout)
        p = re.search(r"(\d+) passed", r.stdout)
        return dict(name=name, failed=(int(m.group(1)) if m else 0) + (int(e.group(1)) if e else 0),
                    passed=int(p.group(1)) if p else 0,
                    tests=failed, wall=wall, rc=r.returncode)


def main(argv=None):
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--only", nargs="*", help="bugs to plant (default: all)")
    ap.add_argument("--tests", nargs="*", default=TESTS, help="test files to run against each bug")
    ap.add_argument("--out", type=Path, default=ROOT / "benchmarks" / "mutation_probe.md")
    ap.add_argument("--timeout", type=int, default=1200)
    ap.add_argument("--all-failures", action="store_true", help="run every test against each bug (slow)")
    ap.add_argument("--log", type=Path, help="append each bug's result to this JSON-lines file as it finishes")
    a = ap.parse_args(argv)
    rows = []
    for name in a.only or list(MUTANTS):
        res = run_one(name, a.tests, a.timeout, first_only=not a.all_failures)
        rows.append(res)
        print(f"{name}: {res.get('failed', '?')} failed / {res.get('passed', '?')} passed "
              f"in {res.get('wall', 0):.0f} s {res.get('error', '')} {' '.join(res.get('tests', [])[:2])}", flush=True)
        if a.log:  # one JSON line per bug as it finishes: a stopped run keeps what it found
            with open(a.log, "a") as f:
                f.write(json.dumps(res) + "\n")
    head = "first test that failed (-x)" if not a.all_failures else "tests that failed"
    lines = [f"| bug planted | {head} | which (first 4) |", "|---|---|---|"]
    for r in rows:
        desc = MUTANTS[r["name"]][3]
        if "error" in r:
            lines.append(f"| {desc} | not planted: {r['error']} | |")
            continue
        which = ", ".join(f"`{t.split('::')[-1]}`" for t in r["tests"][:4]) + (" …" if len(r["tests"]) > 4 else "")
        count = f"{r['failed']} of {r['failed'] + r['passed']}" if a.all_failures else f"after {r['passed']} passed"
        lines.append(f"| {desc} (`{r['name']}`) | {count} | {which} |")
    a.out.write_text("\n".join(lines) + "\n")
    print("\n".join(lines))
    missed = [r["name"] for r in rows if r.get("failed", 0) == 0]
    if missed:
        print(f"NOT CAUGHT: {missed}")
    return 1 if missed else 0


if __name__ == "__main__":
    sys.exit(main())
