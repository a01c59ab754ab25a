"""Regenerate the four notebooks from the cells below (committed with outputs stripped).

    python notebooks/make_notebooks.py
"""
from pathlib import Path

import nbformat as nbf

HERE = Path(__file__).parent
SETUP = """\
import os
from pathlib import Path
import numpy as np
import pandas as pd
import matplotlib.pyplot as plt
import afcjax
SMALL = os.environ.get("AFCJAX_SMALL") == "1"   # the tests run every notebook in this small mode
# Scratch output under the repository's git-ignored build/ folder, wherever the notebook is run from.
ROOT = next((p for p in [Path.cwd(), *Path.cwd().parents] if (p / "pyproject.toml").exists()), Path.cwd())
OUT = Path(os.environ.get("AFCJAX_NB_OUT", ROOT / "build" / "notebooks"))
OUT.mkdir(parents=True, exist_ok=True)
"""

NB1 = [
    ("md", """# 01 - Reproducing the paper: PD against AFC

The paper (*A preliminary study into the application of active force control strategy to an automotive
suspension system*) drives a quarter car with a 0.04 m step reference while a constant 3500 N force, a 100 N
harmonic force and a +-8 cm bump-and-hole road push it around. afcjax implements the model exactly as
`MODEL.md` pins it down (Eq. 10, f_h = 1 Hz, a 4 s one-period sine road from t = 5 s, continuous-time ILC)."""),
    ("code", SETUP),
    ("code", """\
T = 8.0 if SMALL else 20.0   # small mode (the tests): through the road's bump and hole only
tight = {"solver.rtol": 1e-8, "solver.atol": 1e-10}
runs = {c: afcjax.simulate(c, t_end=T, overrides=tight, trajectory_dt=0.002) for c in ("passive", "pd", "afc")}
pd.concat([r.metrics for r in runs.values()])[["controller", "zs_min", "zs_final", "e_max_after_2s", "fa_peak", "mhat_final", "steps"]]"""),
    ("md", """**The paper's claims**: with PD the body is pushed down about 17 cm (`zs_min`) and never reaches the
reference; AFC follows the reference to the end of the run and needs more actuator force."""),
    ("code", """\
fig, axes = plt.subplots(2, 2, figsize=(11, 6), layout="constrained")
for ax, (key, label) in zip(axes.flat, [("zs", "body travel (m)"), ("accel", "body acceleration (m/s^2)"),
                                        ("fa", "actuator force (N)"), ("e", "track error (m)")]):
    for c in ("pd", "afc"):
        ax.plot(runs[c].t, runs[c].traj[key][0], label=c)
    ax.set_xlabel("t (s)"); ax.set_ylabel(label); ax.legend(); ax.grid(alpha=.3)"""),
    ("md", """## The AFC loop: `ideal`, `filtered` or `sampled`

Read naively, AFC is an algebraic loop. `ideal` solves it exactly (M^ z_s'' = Ka PD: perfect rejection),
`filtered` runs the estimate through a 5 ms low-pass (the default), `sampled` is a digital controller
with a zero-order hold."""),
    ("code", """\
loops = {}
for loop in ("ideal", "filtered", "sampled"):
    loops[loop] = afcjax.simulate("afc", loop=loop, t_end=T, overrides={"afc.Ts": 0.001}, trajectory_dt=0.002)
for loop, r in loops.items():
    plt.plot(r.t, r.traj["zs"][0], label=loop)
plt.xlabel("t (s)"); plt.ylabel("z_s (m)"); plt.legend(); plt.xlim(0, 12)
pd.concat([r.metrics.assign(loop=k) for k, r in loops.items()])[["loop", "e_rms", "e_max_after_2s", "accel_rms", "steps"]]"""),
    ("md", """AFC estimates `-S`, every body force except the actuator's, including the suspension's own spring and
damper. It therefore cancels the damping too and leaves the wheel ringing near 10 Hz (visible in the
acceleration). That is a property of the scheme, not a bug."""),
]

NB2 = [
    ("md", """# 02 - Robustness maps

A sweep crosses parameters on a grid and runs every scenario for every controller, in parallel
on all CPU cores. Here we build one in code, run it, and read the results back."""),
    ("code", SETUP),
    ("code", """\
n = 4 if SMALL else 20
text = f'''
name: nb_payload
controllers: [pd, afc]
axes:
  vehicle.payload: {{linspace: [0, 500, {n}]}}
  disturbance.constant.force: {{linspace: [0, 5000, {n}]}}
metrics: [e_max_after_2s, e_rms]
plot: {{threshold: {{metric: e_max_after_2s, value: 0.005}}}}
'''
(OUT / "nb_payload.yaml").write_text(text)
from afcjax.files import sweepfile
from afcjax import sweep
spec = sweepfile.load(OUT / "nb_payload.yaml")
df = sweep.run(spec, OUT / "nb_payload", overwrite=True, quiet=True)
df.head()"""),
    ("code", """\
df, meta = sweep.load_results(OUT / "nb_payload")
print(meta["rows_per_s"], "rows/s on", meta["device_count"], "devices")
df.groupby("controller")[["e_max_after_2s", "e_rms"]].describe().T"""),
    ("code", """\
from afcjax.reports import plots
fig = plots.heatmap_figure(spec, df, "e_max_after_2s")"""),
    ("md", """**What the payload map says**: PD's error grows with both payload and force and never gets inside the
5 mm band; AFC stays near 1.7 mm across the whole range (its residual is the road's bump, which no payload
changes).

## The sampled AFC loop's stability band
With a fixed mass estimate, the digital AFC loop is stable only for a band of M^_0 / m_s."""),
    ("code", """\
m = 6 if SMALL else 30
text = f'''
name: nb_afc_mass
model: {{t_end: {3 if SMALL else 20}}}
controllers: [{{controller: afc, loop: sampled, mass: fixed, label: sampled}}]
axes:
  afc.mass0_ratio: {{linspace: [0.1, 3.0, {m}]}}
  afc.Ts: {{linspace: [0.0005, 0.005, {4 if SMALL else 19}]}}
metrics: [e_rms]
'''
(OUT / "nb_afc_mass.yaml").write_text(text)
spec2 = sweepfile.load(OUT / "nb_afc_mass.yaml")
df2 = sweep.run(spec2, OUT / "nb_afc_mass", overwrite=True, quiet=True)
fig = plots.heatmap_figure(spec2, df2, "e_rms")
df2.groupby("afc.mass0_ratio").status.agg(lambda s: (s == "ok").mean())"""),
]

NB3 = [
    ("md", """# 03 - Gain tuning by gradient descent

The paper picked its gains by trial runs. afcjax differentiates the whole simulation (forward mode through
its adaptive integrator) and lets optax descend on a robust objective over a batch of scenarios."""),
    ("code", SETUP),
    ("code", """\
text = open("../sweeps/tune_pd.yaml" if Path("../sweeps").exists() else "sweeps/tune_pd.yaml").read()
if SMALL:
    text = text.replace("steps: 40", "steps: 3").replace("linspace: [0, 500, 3]", "values: [0, 500]")
    text = text.replace("linspace: [0, 5000, 3]", "values: [3500]")
(OUT / "tune.yaml").write_text(text)
from afcjax import tune
from afcjax.files import tunefile
spec = tunefile.load(OUT / "tune.yaml")
hist, gains, info = tune.optimise(spec, quiet=True)
hist"""),
    ("code", """\
table = tune.write_outputs(spec, hist, gains, info, OUT / "tune")
table"""),
    ("code", """\
from IPython.display import Image
Image(filename=str(OUT / "tune" / "comparison.png"))"""),
    ("md", """The tuned PD gains cut the robust (smooth-max) objective, mostly by raising the loop gain Ka*Kp until the
soft actuator-force limit binds. Robustness before and after is the bottom-right panel: every scenario's cost,
worst first."""),
]

NB4 = [
    ("md", """# 04 - Beyond the paper: random roads, comparators, sensors, linear analysis and learning

The paper's scenario has an ideal actuator, perfect sensors, one bump and PD as the only baseline.
This notebook covers what `docs/MODEL.md` section 8 adds: ISO 8608 random roads with ride metrics,
PID and LQI tuned on the same terms as AFC, sensor errors and actuator limits, the linear
analysis of the same vector field, and the paper's learning law read over repeated trials."""),
    ("code", SETUP),
    ("md", """## Random roads and ride

A class C road at 20 m/s, four seeds (one seed is one spatial road), unilateral tyre. `aw` is the
ISO 2631-1 Wk-weighted body acceleration over the ride window; `ride_tyre_load_rms` is per static
wheel load."""),
    ("code", """\
T = 12.0 if SMALL else 36.0
seeds = range(2) if SMALL else range(4)
over = {"disturbance.road.seed": list(seeds), "tyre.unilateral": 1.0, "disturbance.constant.on": 0.0}
ride = {c: afcjax.simulate(c, road="iso8608", t_end=T, overrides=over).metrics for c in ("passive", "afc")}
pd.concat(ride.values())[["controller", "aw", "ride_tyre_load_rms", "liftoff_share", "ride_travel_max"]]"""),
    ("md", """AFC does not buy comfort here and costs road holding: its estimate cancels the suspension's own
damper, so the wheel hop near 10 Hz is left almost undamped (see the linear analysis below)."""),
    ("md", """## Comparators: what an engineer would try first

PID and LQI remove the steady error that PD keeps under the 3 500 N load. With a realistic actuator
(10 kN, 10 ms lag) every controller is compared on the paper's scenario. LQI measures the wheel's
states too, which the others do not."""),
    ("code", """\
hw = {"actuator.f_max": 1e4, "actuator.tau": 0.01, "vehicle.payload": [0.0, 300.0]}
T = 8.0 if SMALL else 20.0
rows = [afcjax.simulate(c, t_end=T, overrides=hw).metrics for c in ("pd", "pid", "lqi", "afc")]
rows.append(afcjax.simulate("afc", outer="pid", t_end=T, overrides=hw).metrics.assign(controller="afc+pid"))
pd.concat(rows)[["controller", "e_max_after_2s", "e_ss", "fa_peak", "status"]]"""),
    ("md", """## A real accelerometer

With a fixed mass estimate a bias b_a costs a steady error M^ b_a / (K_a K_p); under ILC it makes M^
drift, up for a positive bias and down for a negative one."""),
    ("code", """\
bias = {"sensors.accel_bias": [-0.5, 0.0, 0.5], "disturbance.harmonic.on": 0.0, "disturbance.road.height": 0.0}
T = 6.0 if SMALL else 20.0
fixed = afcjax.simulate("afc", mass="fixed", t_end=T, overrides=bias).metrics
ilc = afcjax.simulate("afc", mass="ilc", t_end=T, overrides=bias).metrics
g = afcjax.physics.params.Gains()
pd.DataFrame({"bias": bias["sensors.accel_bias"], "fixed: 0.04 - zs_final": 0.04 - fixed.zs_final,
              "fixed: M^ b_a / (Ka Kp)": 290.0 * np.array(bias["sensors.accel_bias"]) / (g.ka * g.kp),
              "ilc: mhat_final": ilc.mhat_final})"""),
    ("md", """## Linear analysis of the same vector field

`afcjax.linear` linearises afcjax's own f(t, y, u, p) with `jax.jacfwd` at each lane's equilibrium:
modes, damping, frequency responses, and for the digital loop its exact one-period map."""),
    ("code", """\
from afcjax import linear
for c, kw in [("passive", {}), ("pd", {}), ("afc", {}), ("afc", {"loop": "ideal"})]:
    lin, m = linear.analyse(c, **kw)
    print(f"{c:8s} {kw.get('loop', ''):8s} wheel-hop damping {m['wheel_hop_damping'][0]:.3f}")
ratios = np.linspace(0.2, 2.6, 13 if SMALL else 61)
lin, m = linear.analyse("afc", loop="sampled", mass="fixed", overrides={"afc.mass0_ratio": ratios, "afc.Ts": 0.002})
plt.semilogy(ratios, np.maximum(m["growth_rate"], 1e-4), marker=".")
plt.axhline(np.log(100) / 20, color="k", ls="--", label="100x in 20 s")
plt.xlabel("M^_0 / m_s"); plt.ylabel("growth rate sigma (1/s), floored at 1e-4"); plt.legend()
plt.title("sampled AFC loop, T_s = 2 ms: unstable where sigma > 0")"""),
    ("md", """The digital loop is unstable from about 1.5 m_s at T_s = 2 ms, but grows slowly (the wheel hop)
until about 2.1 m_s, where the fast held-force mode takes over: a 20 s simulation shows only the
second. `python -m afcjax.linear` writes the Bode and pole figures and the full band map."""),
    ("md", """## Learning over trials (`mass: ilc-trial`)

The paper writes its law as M_{k+1} = M_k + A e + B e' in a trial index. `afcjax.ilc.learn` repeats
the same task J times and learns M^_j(t) between trials through a zero-phase low-pass Q, after a
learning window t_l, with forgetting gamma (`docs/MODEL.md` 8.6). Read literally (t_l = 0, gamma = 0)
the law integrates the step's transient from trial to trial and M^ falls until the loop diverges;
the window and forgetting keep it bounded."""),
    ("code", """\
from afcjax.ilc import learn, summarise
T, J = (4.0, 4) if SMALL else (20.0, 10)
ways = {"literal": {"trial.t_l": 0.0}, "window": {"trial.t_l": 1.0 if SMALL else 2.0},
        "window + forgetting 0.2": {"trial.t_l": 1.0 if SMALL else 2.0, "trial.gamma": 0.2}}
over = {k: [w.get(k, 0.0) for w in ways.values()] for k in ("trial.t_l", "trial.gamma")}
curves = learn(J, t_end=T, overrides=over)
curves["way"] = np.array(list(ways))[curves.scenario]
fig, (a1, a2) = plt.subplots(1, 2, figsize=(10, 3.5))
for way, g in curves.groupby("way", sort=False):
    a1.semilogy(g.trial, g.e_rms, "o-", label=way)
    a2.plot(g.trial, g.mhat_min, "o-", label=way)
a1.set_xlabel("trial j"); a1.set_ylabel("e_rms (m)"); a1.legend()
a2.set_xlabel("trial j"); a2.set_ylabel("min M^_j(t) (kg)")
summarise(curves).assign(way=list(ways))[["way", "e_rms_first", "e_rms_best", "e_rms", "converged", "status"]]"""),
    ("md", """`python -m afcjax.ilc sweeps/ilc_convergence.yaml` maps where learning converges over A_T x gamma,
with and without the window; `sweeps/ilc_paper.yaml` runs the paper's gains these four ways for 20 trials."""),
]


def build(cells, name):
    nb = nbf.v4.new_notebook()
    nb.cells = [nbf.v4.new_markdown_cell(s) if k == "md" else nbf.v4.new_code_cell(s) for k, s in cells]
    for i, cell in enumerate(nb.cells):  # stable ids: regenerating changes only what the cells say
        cell.id = f"{name.split('_')[0]}-{i:02d}"
    nb.metadata["kernelspec"] = {"name": "python3", "display_name": "Python 3", "language": "python"}
    nbf.write(nb, HERE / name)


if __name__ == "__main__":
    build(NB1, "01_paper_reproduction.ipynb")
    build(NB2, "02_robustness_maps.ipynb")
    build(NB3, "03_gain_tuning.ipynb")
    build(NB4, "04_beyond_the_paper.ipynb")
