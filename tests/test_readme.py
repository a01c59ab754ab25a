"""The README quotes committed result files; these tests keep the quotes and the files in step."""
from pathlib import Path

import pandas as pd
import pytest
import yaml

ROOT = Path(__file__).resolve().parent.parent
README = (ROOT / "README.md").read_text()


@pytest.mark.parametrize("name,label", [("pd", "PD (kp, kd, ka)"), ("afc", "AFC (kp, kd, ka, A, B)")])
def test_tuning_table_matches_the_committed_csvs(name, label):
    """The row is rebuilt from results/tune-<name>/comparison.csv (afcjax tune) and nelder_mead.csv
    (benchmarks/tune_baseline.py) and must appear in the README as it is."""
    comp = pd.read_csv(ROOT / f"results/tune-{name}/comparison.csv").set_index("gains")
    nm = pd.read_csv(ROOT / f"results/tune-{name}/nelder_mead.csv")
    adam = nm[nm.method == "adam"].iloc[0]
    steps, n = int(adam.evaluations), int(adam.simulations // adam.evaluations)
    assert adam.best_objective == pytest.approx(comp.loc["tuned", "objective"], rel=1e-5)
    nms = nm[nm.method == "nelder-mead"]
    quoted = "; ".join(f"{r.best_objective:.3f} after {int(r.simulations)}" + (" sims" if i == 0 else "")
                       for i, r in enumerate(nms.itertuples()))
    row = (f"| {label} | {comp.loc['paper', 'objective']:.4g} | {comp.loc['tuned', 'objective']:.4g} | "
           f"{steps * n} ({steps} steps × {n}, {int(adam.tangents)} tangents) | {quoted} |")
    assert row in README, row


FLAT = " ".join(README.split())  # the README's prose with line breaks as spaces


def _cells(name):
    return pd.read_csv(ROOT / f"results/{name}/cells.csv")


def test_ride_paragraph_matches_the_committed_cells():
    """The numbers of "Ride on random roads" against results/ride*/cells.csv (the maps' values)."""
    c = _cells("ride")
    at = lambda ctrl, v, m, k: c[(c.controller == ctrl) & (c["disturbance.road.speed"] == v)
                                 & (c["vehicle.payload"] == m)][k].iloc[0]
    ratio = c[c.controller == "afc"].aw.to_numpy() / c[c.controller == "passive"].aw.to_numpy()
    assert f"`aw` is within {round((ratio.min() - 1) * 100)}% to +{round((ratio.max() - 1) * 100)}% of passive's" in FLAT
    assert f"It is higher in {(ratio > 1).sum()} of the {ratio.size} cells" in FLAT
    assert f"off the road for {at('afc', 40, 0, 'liftoff_share'):.0%} of the window" in FLAT
    assert c[c.controller != "afc"].liftoff_share.max() == 0  # "never for passive or PD"
    quote = (f"{at('afc', 10, 0, 'aw'):.2f} against {at('passive', 10, 0, 'aw'):.2f} m/s² at 10 m/s, "
             f"{at('afc', 40, 0, 'aw'):.2f} against {at('passive', 40, 0, 'aw'):.2f} at 40 m/s")
    assert quote in FLAT, quote
    empty = c[c["vehicle.payload"] == 0]
    lo_hi = lambda ctrl: (empty[empty.controller == ctrl].ride_tyre_load_rms.min(),
                          empty[empty.controller == ctrl].ride_tyre_load_rms.max())
    assert "{:.2f} to {:.2f} of the static wheel load".format(*lo_hi("afc")) in FLAT
    assert "against {:.2f} to {:.2f} for passive".format(*lo_hi("passive")) in FLAT
    k = _cells("ride_class")
    at = lambda ctrl, cls, v, m: k[(k.controller == ctrl) & (k["disturbance.road.class"] == cls)
                                   & (k["disturbance.road.speed"] == v)][m].iloc[0]
    assert f"({at('afc', 'E', 40, 'aw'):.1f} against {at('passive', 'E', 40, 'aw'):.1f} m/s²)" in FLAT
    assert f"{at('afc', 'E', 40, 'aw') / at('passive', 'E', 40, 'aw'):.2f} of passive's on class E" in FLAT
    assert f"{at('afc', 'C', 25, 'liftoff_share'):.0%} of the window on class C at 25 m/s" in FLAT


def test_headline_paragraph_matches_the_committed_cells():
    """"Where AFC breaks": the payload_hw numbers against results/payload_hw/cells.csv, the capacity
    line from docs/MODEL.md 8.4, and the comparison table against results/compare/."""
    c = _cells("payload_hw")
    f_star = (c["disturbance.constant.force"] + c["vehicle.payload"] * 9.81) * (1 + 18812 / 250000) + 18812 * 0.04
    inside = c[f_star <= 10000]
    by = {k: g for k, g in inside.groupby("controller")}
    assert f"Inside the line ({len(by['afc'])} of {len(c[c.controller == 'afc'])} cells" in FLAT
    assert f"`e_ss` at most {by['afc'].e_ss.max() * 1e3:.2f} mm" in FLAT
    assert f"its median `e_max_after_2s` is {by['afc'].e_max_after_2s.median() * 1e3:.1f} mm" in FLAT
    band = by["afc"][by["afc"].e_max_after_2s <= 0.005]
    assert f"only up to {band['vehicle.payload'].max():.0f} kg of payload ({len(band) / len(by['afc']):.0%} of the cells)" in FLAT
    assert f"(`e_ss` at most {by['pid'].e_ss.max() * 1e3:.1f} mm), but its median error after 2 s is {by['pid'].e_max_after_2s.median() * 1e2:.1f} cm" in FLAT
    lqi = c.assign(beyond=f_star > 10000)[c.controller == "lqi"]
    assert (f"fails (`max_steps`) in the {int(lqi[lqi.beyond].failed.sum())} cells beyond the line and in "
            f"{int(lqi[~lqi.beyond].failed.sum())} cells") in FLAT
    t = pd.read_csv(ROOT / "results/compare/tuned_vs_tuned.csv").set_index("controller")
    for ctrl, r in t.iterrows():
        row = (f"| {ctrl} | {r.objective:.3f} | {1e3 * r.nominal_e_max_after_2s:.1f} / {1e3 * r.worst_e_max_after_2s:.1f} | "
               f"{r.nominal_fa_peak / 1e3:.1f} / {r.worst_fa_peak / 1e3:.1f} |")
        assert row in README, row


def test_envelope_paragraph_matches_the_committed_points():
    """"The ride envelope": the table and the numbers against results/envelope/points.csv."""
    p = pd.read_csv(ROOT / "results/envelope/points.csv")
    g = lambda c, gains, m, k: float(p[(p.controller == c) & (p.gains == gains) & (p.payload == m)][k].iloc[0])
    eta = lambda c, gains: f"{g(c, gains, 0, 'envelope_efficiency_aw'):.2f} / {g(c, gains, 300, 'envelope_efficiency_aw'):.2f}"
    for c in p.controller.unique():
        tuned = eta(c, "tuned") if ((p.controller == c) & (p.gains == "tuned")).any() else "–"
        assert f"| {c} | {eta(c, 'default')} | {tuned} |" in FLAT, c
    star = lambda m: g("passive", "default", m, "envelope_efficiency_aw") * g("passive", "default", m, "aw")
    assert f"best possible a_w is {star(0):.2f} m/s² against its {g('passive', 'default', 0, 'aw'):.2f}" in FLAT
    assert f"{star(300):.2f} against {g('passive', 'default', 300, 'aw'):.2f} with 300 kg" in FLAT
    assert 0.75 < star(0) / g("passive", "default", 0, "aw") < 0.85  # "about 20% better"
    # "none has both a lower tyre load and a lower a_w" than passive, at either payload
    for m in (0, 300):
        here = p[(p.payload == m) & (p.controller != "passive")]
        assert not ((here.aw < g("passive", "default", m, "aw")) & (here.tyre_load_rms < g("passive", "default", m, "tyre_load_rms"))).any()
    lqi = lambda k: g("lqi", "default", 0, k) / g("passive", "default", 0, k) - 1
    assert f"({g('lqi', 'default', 0, 'aw'):.2f} against {g('passive', 'default', 0, 'aw'):.2f} m/s²), paid for with {100 * lqi('travel_rms'):.0f}% more travel and {100 * lqi('tyre_load_rms'):.0f}% more tyre load" in FLAT
    assert lqi("aw") < 0 and (p[(p.payload == 0) & (p.gains == "default") & ~p.controller.isin(["lqi", "passive"])].aw > g("passive", "default", 0, "aw")).all()
    best = p.loc[p[p.payload == 0].envelope_efficiency_aw.idxmax()], p.loc[p[p.payload == 300].envelope_efficiency_aw.idxmax()]
    assert all((b.controller, b.gains) == ("pd", "default") for b in best)  # "the highest eta_aw of all"
    pd_vs = lambda k: g("pd", "default", 0, k) / g("passive", "default", 0, k) - 1
    assert f"at {100 * pd_vs('tyre_load_rms'):.0f}% more tyre load and {-100 * pd_vs('travel_rms'):.0f}% less travel than passive" in FLAT
    assert g("hook", "default", 0, "envelope_efficiency_aw") < g("passive", "default", 0, "envelope_efficiency_aw")  # "only with a payload"
    assert g("hook", "default", 300, "envelope_efficiency_aw") > g("passive", "default", 300, "envelope_efficiency_aw")
    afc_all = p[p.controller.str.startswith("afc") & (p.payload == 0)].envelope_efficiency_aw
    assert f"eta_aw {afc_all.min():.2f}–{afc_all.max():.2f} on the empty car in every variant" in FLAT
    others = p[~p.controller.str.startswith("afc") & (p.payload == 0) & (p.envelope_efficiency_aw <= afc_all.max())]
    assert set(zip(others.controller, others.gains)) == {("pd", "tuned"), ("hook", "tuned")}  # "only ... are as low"
    afc = lambda k: g("afc", "default", 0, k) / g("passive", "default", 0, k)
    assert abs(afc("aw") - 1) < 0.03
    assert f"at {afc('tyre_load_rms'):.1f}× passive's tyre load and {afc('travel_rms'):.1f}× its travel" in FLAT
    for c in ("pd", "hook"):  # "twice the travel and 1.7-1.9 times the tyre load of their defaults, a_w of 3.9-4.3"
        ratio = lambda k: g(c, "tuned", 0, k) / g(c, "default", 0, k)
        assert 1.95 <= ratio("travel_rms") <= 2.25 and 1.65 <= ratio("tyre_load_rms") <= 1.95
        assert 3.85 <= g(c, "tuned", 0, "aw") <= 4.35
    t = yaml.safe_load((ROOT / "results/tune-pd/tuned.yaml").read_text())["base"]["gains"]
    assert f"K_a K_p = {t['ka'] * t['kp'] / 1e3:.0f} kN/m for PD" in FLAT
    c = _cells("ride")
    r = c[c.controller == "hook"].aw.to_numpy() / c[c.controller == "passive"].aw.to_numpy()
    assert f"`aw` within +{100 * (r.min() - 1):.1f}% to +{100 * (r.max() - 1):.1f}% of passive's" in FLAT
    assert c[c.controller == "hook"].liftoff_share.max() == 0


def test_payload_hw_paragraph_matches_the_committed_results():
    """"Inside the line": which controller has the smallest e_max_after_2s per cell of
    results/payload_hw/cells.csv, with the line from plots.capacity_force and the file's own actuator."""
    from afcjax.reports import plots

    r = _cells("payload_hw")  # two axes: one cell per scenario, rounded to 6 figures (failed: NaN)
    base = {f"actuator.{k}": v for k, v in yaml.safe_load((ROOT / "sweeps/payload_hw.yaml").read_text())["base"]["actuator"].items()}
    r["margin"] = plots.capacity_force(base, r["vehicle.payload"]) - r["disturbance.constant.force"]
    cells = r[r.margin > 0].pivot_table(index=["vehicle.payload", "disturbance.constant.force"], columns="controller",
                                        values="e_max_after_2s")
    margin = r[(r.margin > 0) & (r.controller == "afc")].set_index(cells.index.names).margin.reindex(cells.index)
    best = cells.idxmin(axis=1)
    lost = best != "afc"
    assert set(best[lost]) == {"lqi"}
    ratio = cells.afc[lost] / cells.lqi[lost]
    quote = (f"smallest error after 2 s in {(~lost).sum()} of the {len(cells)} cells (in the other {lost.sum()}, at "
             f"{cells.index.get_level_values(0)[lost].min():.0f} kg and more and {margin[lost].min() / 1e3:.1f}–"
             f"{margin[lost].max() / 1e3:.1f} kN inside the line, LQI's is {round((ratio.min() - 1) * 100)}–"
             f"{round((ratio.max() - 1) * 100)}% lower)")
    assert quote in FLAT, quote


def test_actuator_paragraph_matches_the_committed_cells():
    """"Below 4.5 kN no controller holds (a–b cm)": the range of every controller's cells there."""
    c = _cells("afc_actuator")
    low = c[c["actuator.f_max"] < 4500].e_max_after_2s
    assert f"Below 4.5 kN no controller holds ({low.min() * 100:.1f}–{low.max() * 100:.1f} cm)" in FLAT


def test_front_convergence_counts_match_the_committed_fronts():
    """The convergence counts of "Trade-off fronts" against results/tune-front_*/front.csv."""
    parts = []
    for c in ("passive", "pd", "pid", "lqi", "hook", "afc", "afc_hook"):
        f = pd.read_csv(ROOT / f"results/tune-front_{c}/front.csv")
        fr = f[f.kind == "front"]
        parts.append(f"{c} {int(fr.converged.sum())} of {len(fr)} (median {fr.steps.median():g} steps)")
    assert "; ".join(parts) in FLAT, "; ".join(parts)
