"""The README quotes committed result files; these tests keep the quotes and the files in step."""
from pathlib import Path

import pandas as pd
import pytest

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
