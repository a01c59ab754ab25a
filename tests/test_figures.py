"""Heatmap scales and boundaries (plots.heatmap_figure): each scale follows the metric's declaration
and the data, and each line sits where the model or the file puts it. Synthetic tables: no solve."""
from types import SimpleNamespace

import matplotlib.colors as mcolors
import numpy as np
import pandas as pd
import pytest
from matplotlib.contour import ContourSet

from afcjax.reports import plots
from afcjax.simulation.metrics import declared


def spec_for(x, y, controllers=("pd", "afc"), base=None, **plot):
    ctrls = [SimpleNamespace(label=c, base={}) for c in controllers]
    return SimpleNamespace(name="t", plot={"x": x, "y": y, "reduce": "max", "threshold": None, **plot},
                           controllers=ctrls, base=base or {}, samples=None, axes={x: None, y: None})


def table(x, xs, y, ys, values: dict, status=None):
    """values: controller -> f(X, Y) on the grid; status: controller -> f(X, Y) -> bool failed."""
    X, Y = np.meshgrid(xs, ys)
    rows = []
    for c, f in values.items():
        bad = status[c](X, Y) if status and c in status else np.zeros_like(X, bool)
        rows.append(pd.DataFrame({x: X.ravel(), y: Y.ravel(), "controller": c, "m": f(X, Y).ravel(),
                                  "status": np.where(bad.ravel(), "diverged", "ok")}))
    return pd.concat(rows, ignore_index=True)


def contours(ax, level):
    return [c for c in ax.collections if isinstance(c, ContourSet) and list(c.levels) == [level]]


def panels(fig, titles):
    return [a for a in fig.axes if a.get_title() in titles]


def test_a_signed_metric_diverges_about_zero_with_its_zero_contour():
    """growth_rate spans -5 to 1300 1/s (afc_mass_linear): a diverging map centred at 0, the
    sigma = 0 edge drawn, where linear or log colours hide it."""
    df = table("afc.mass0_ratio", np.linspace(0.5, 3, 11), "afc.tau_f", np.linspace(0.001, 0.01, 9),
               {"afc": lambda X, Y: np.where(X > 1.7, 1300 * (X - 1.7), -5 * (1.7 - X))})
    df = df.rename(columns={"m": "growth_rate"})
    fig = plots.heatmap_figure(spec_for("afc.mass0_ratio", "afc.tau_f", ("afc",)), df, "growth_rate")
    ax, = panels(fig, ("afc",))
    norm = ax.collections[0].norm
    assert isinstance(norm, mcolors.TwoSlopeNorm) and norm.vcenter == 0
    edge, = contours(ax, 0.0)
    xs = np.concatenate([p.vertices for p in edge.get_paths()])[:, 0]
    grid = np.linspace(0.5, 3, 11)
    f = np.where(grid > 1.7, 1300 * (grid - 1.7), -5 * (1.7 - grid))
    i = np.flatnonzero((f[:-1] < 0) & (f[1:] > 0))[0]  # the edge, interpolated between the cells around 1.7
    np.testing.assert_allclose(xs, grid[i] - f[i] * (grid[i + 1] - grid[i]) / (f[i + 1] - f[i]), rtol=1e-12)
    assert "diverging about 0" in " ".join([a for a in fig.axes if a is not ax][0].get_ylabel().split())


def test_two_state_results_get_exactly_their_categories():
    """converged is 0 or 1: two categorical colours named in the legend, no colour bar; a map
    with only one state present names only that one."""
    grid = ("trial.A_T", np.linspace(0.1, 1, 4), "trial.B_T", np.linspace(0, 1, 3))
    df = table(*grid, {"afc": lambda X, Y: (X > 0.5).astype(float)}).rename(columns={"m": "converged"})
    fig = plots.heatmap_figure(spec_for("trial.A_T", "trial.B_T", ("afc",)), df, "converged")
    assert len(fig.axes) == 1  # no colour bar
    names = [t.get_text() for t in fig.legends[0].get_texts()]
    assert "learning converged" in names and "not learning converged" in names
    assert isinstance(fig.axes[0].collections[0].norm, mcolors.BoundaryNorm)
    one = table(*grid, {"afc": lambda X, Y: np.ones_like(X)}).rename(columns={"m": "converged"})
    names = [t.get_text() for t in plots.heatmap_figure(spec_for("trial.A_T", "trial.B_T", ("afc",)), one,
                                                        "converged").legends[0].get_texts()]
    assert "learning converged" in names and "not learning converged" not in names


def test_magnitudes_take_a_log_scale_only_across_decades():
    info = declared("e_max_after_2s")
    assert isinstance(plots.colour_scale(np.array([0.0017, 0.47]), info)[0], mcolors.LogNorm)
    assert isinstance(plots.colour_scale(np.array([0.01, 0.2]), info)[0], mcolors.Normalize)
    assert plots.colour_scale(np.array([0.01, 0.2]), info)[2] == "linear scale"
    assert plots.colour_scale(np.array([0.0, 0.47]), info)[2] == "linear scale"  # a zero: no log


def test_capacity_line_on_a_saturation_axis_is_f_star():
    """afc_actuator's map (bandwidth x F_max): the line is F_max = F*(nominal force and payload),
    4.5 kN, from plots.steady_force; no line where F_max is an axis that stays above F*."""
    bw, fm = np.logspace(0, 2, 5), np.linspace(2000, 12000, 11)
    df = table("actuator.bandwidth", bw, "actuator.f_max", fm, {"afc": lambda X, Y: 0.01 + 0 * X})
    fig = plots.heatmap_figure(spec_for("actuator.bandwidth", "actuator.f_max", ("afc",)), df.rename(
        columns={"m": "e_rms"}), "e_rms")
    line, = contours(panels(fig, ("afc",))[0], 0.0)
    y = np.concatenate([p.vertices for p in line.get_paths()])[:, 1]
    f_star = plots.steady_force({})
    assert 4400 < f_star < 4600
    np.testing.assert_allclose(y, f_star, rtol=1e-12)
    high = table("actuator.bandwidth", bw, "actuator.f_max", fm + 5000, {"afc": lambda X, Y: 0.01 + 0 * X})
    fig = plots.heatmap_figure(spec_for("actuator.bandwidth", "actuator.f_max", ("afc",)), high.rename(
        columns={"m": "e_rms"}), "e_rms")
    assert not contours(panels(fig, ("afc",))[0], 0.0)


def test_capacity_is_not_drawn_without_saturation_or_when_turned_off():
    df = table("vehicle.payload", np.linspace(0, 500, 6), "disturbance.constant.force", np.linspace(0, 5000, 6),
               {"afc": lambda X, Y: 0.01 + 0 * X}).rename(columns={"m": "e_rms"})
    ax = lambda spec: panels(plots.heatmap_figure(spec, df, "e_rms"), ("afc",))[0]
    assert not contours(ax(spec_for("vehicle.payload", "disturbance.constant.force", ("afc",))), 0.0)  # F_max = inf
    on = dict(base={"actuator.f_max": 8000.0})
    assert contours(ax(spec_for("vehicle.payload", "disturbance.constant.force", ("afc",), **on)), 0.0)
    assert not contours(ax(spec_for("vehicle.payload", "disturbance.constant.force", ("afc",), capacity=False, **on)), 0.0)


def test_travel_maps_draw_the_stop_gap():
    """ride_travel_max declares limit stops.gap: the 8 cm contour where the travel crosses it."""
    df = table("disturbance.road.speed", np.linspace(10, 40, 7), "disturbance.road.gd0", np.linspace(1e-5, 1e-3, 5),
               {"afc": lambda X, Y: 0.02 + 0.002 * X + 60 * Y}).rename(columns={"m": "ride_travel_max"})
    fig = plots.heatmap_figure(spec_for("disturbance.road.speed", "disturbance.road.gd0", ("afc",),
                                        base={"stops.gap": 0.08}), df, "ride_travel_max")
    gap, = contours(panels(fig, ("afc",))[0], 0.08)
    X, Y = np.concatenate([p.vertices for p in gap.get_paths()]).T
    np.testing.assert_allclose(0.02 + 0.002 * X + 60 * Y, 0.08, atol=1e-12)
    assert any("stops.gap = 0.08 m" in t.get_text() for t in fig.legends[0].get_texts())


def test_ratio_maps_divide_by_the_named_controller():
    """Each cell of a ratio map is the controller's value over the reference's, on a diverging
    scale about 1; a failed reference cell fails the ratio."""
    xs, ys = np.linspace(10, 40, 4), np.linspace(0, 500, 3)
    df = table("disturbance.road.speed", xs, "vehicle.payload", ys,
               {"passive": lambda X, Y: 0.5 + 0.01 * X, "afc": lambda X, Y: (0.5 + 0.01 * X) * (0.96 + 0.0004 * Y)},
               status={"passive": lambda X, Y: (X == 40) & (Y == 500)}).rename(columns={"m": "aw"})
    fig = plots.heatmap_figure(spec_for("disturbance.road.speed", "vehicle.payload", ("passive", "afc")), df, "aw",
                               ratio_to="passive")
    ax, = panels(fig, ("afc / passive",))
    mesh = ax.collections[0]
    ratio = np.ma.filled(mesh.get_array().astype(float), np.nan).reshape(len(ys), len(xs))
    expect = 0.96 + 0.0004 * np.meshgrid(xs, ys)[1]
    expect[-1, -1] = np.nan
    np.testing.assert_allclose(ratio, expect, rtol=1e-12)
    assert isinstance(mesh.norm, mcolors.TwoSlopeNorm) and mesh.norm.vcenter == 1
    assert contours(ax, 1.0)


@pytest.mark.parametrize("metric", ["aw", "growth_rate", "converged", "ride_travel_max", "e_ss"])
def test_colour_bars_speak_words_and_units(metric):
    label = plots.metric_label(metric)
    assert label != metric and label.startswith(declared(metric).words)
    unit = {"aw": " (m/s²)", "growth_rate": " (1/s)", "converged": "", "ride_travel_max": " (m)", "e_ss": " (m)"}[metric]
    assert label == declared(metric).words + unit  # a dimensionless "1" is left out


def test_learning_curve_medians_count_failed_runs_as_worst():
    """20 runs, 12 of which fail at trial 3: the median from trial 3 on is the worst value (the line
    ends there), not the median of the 8 survivors; the share failed is drawn on its own axis."""
    trials, runs = np.arange(6), np.arange(20)
    T, S = np.meshgrid(trials, runs, indexing="ij")
    e = 0.1 * 0.5**T * (1 + S / 20)
    failed = (S < 12) & (T >= 3)
    df = pd.DataFrame({"controller": "afc", "scenario": S.ravel(), "trial": T.ravel(),
                       "e_rms": np.where(failed, np.nan, e).ravel(), "e_max_after_2s": np.where(failed, np.nan, 2 * e).ravel(),
                       "status": np.where(failed, "diverged", "ok").ravel()})
    fig = plots.learning_curves_figure(df, "t")
    ax = fig.axes[0]
    median = [ln for ln in ax.lines if ln.get_label().startswith("afc: median")][0].get_ydata()
    np.testing.assert_allclose(median[:3], np.median(e[:3], axis=1), rtol=1e-12)
    assert np.all(np.isnan(median[3:]))  # 12 of 20 at the worst value: the median is the worst
    share = [a for a in fig.axes if a.get_ylabel().startswith("failed runs")][0].lines[0].get_ydata()
    np.testing.assert_allclose(share, [0, 0, 0, 60, 60, 60])


def test_scenarios_are_labelled_by_their_parameter_values():
    assert plots.scenario_label({"vehicle.payload": 300.0, "disturbance.constant.force": 5000.0}) == \
        "payload 300 kg, constant force 5000 N"
    assert plots.scenario_label({"disturbance.road.class": "C", "afc.mass0_ratio": 2.5}) == \
        "ISO 8608 road class C, M^_0 / m_s 2.5"


def test_bode_ranges_come_from_the_data_and_phases_share_a_branch():
    """No fixed floor: a decade below the smallest live response (results/linear/frf.csv holds
    AFC's 0.0027 and LQI's 0.085 at 0.1 Hz); an undamped peak is clipped a decade above the
    damped ones; phases unwrapped to end in (-180, 180]."""
    from afcjax.reports import linear_report

    frf = pd.DataFrame({"controller": np.repeat(["a", "b", "zero", "undamped"], 4), "f_hz": np.tile([0.1, 1, 10, 20], 4),
                        "magnitude": [0.0027, 1, 800, 500, 0.085, 2, 900, 600, 0, 0, 0, 0, 0.05, 3, 1e12, 700]})
    floor, ceil = linear_report.magnitude_range(frf)
    assert floor == pytest.approx(0.00027) and ceil == pytest.approx(9000)
    assert linear_report.unresolved_peak(np.array([0.05, 3, 1e12, 700])) and not linear_report.unresolved_peak(
        np.array([0.085, 2, 900, 600]))
    phase = linear_report.unwrapped_phase(np.array([-100.0, -170.0, 170.0, 100.0]))  # unwrapped: ... -190, -260
    np.testing.assert_allclose(phase, [260.0, 190.0, 170.0, 100.0])  # one turn up: ends in (-180, 180]


def test_signed_values_across_decades_take_a_symmetric_log_scale():
    """growth rates from 0.01 to 1300 1/s: slow wheel-hop growth stays visible beside the fast one."""
    v = np.r_[-np.logspace(-2, 0.5, 50), np.logspace(-2, np.log10(1300), 50)]
    norm, cmap, note = plots.colour_scale(v, declared("growth_rate"))
    assert isinstance(norm, mcolors.SymLogNorm) and cmap == plots.DIVERGING and note.startswith("diverging symmetric log")
    assert norm(0.0) == pytest.approx(0.5) and norm(0.23) > 0.6  # 0.23 1/s reads as growth, not as zero


def test_unevenly_spaced_axes_get_one_column_per_value():
    """gamma = 0, 0.02, 0.05, 0.1, 0.2, 0.3, 0.5 (ilc_convergence): equal rows, ticked with the values."""
    gam = np.array([0.0, 0.02, 0.05, 0.1, 0.2, 0.3, 0.5])
    df = table("trial.A_T", np.logspace(2, 5, 4), "trial.gamma", gam, {"afc": lambda X, Y: 0.002 + Y * 0 + X * 0})
    fig = plots.heatmap_figure(spec_for("trial.A_T", "trial.gamma", ("afc",)), df.rename(columns={"m": "e_rms"}), "e_rms")
    ax = panels(fig, ("afc",))[0]
    np.testing.assert_allclose(ax.get_yticks(), np.arange(7))
    assert [t.get_text() for t in ax.get_yticklabels()] == ["0", "0.02", "0.05", "0.1", "0.2", "0.3", "0.5"]
    assert ax.get_xscale() == "log"  # the geometric axis keeps its values


def test_aw_maps_mark_the_iso_2631_comfort_bands_in_range():
    """The bands' lower edges (MODEL.md 9.4, metrics.COMFORT) inside the colour range, named."""
    df = table("disturbance.road.speed", np.linspace(10, 40, 4), "vehicle.payload", np.linspace(0, 500, 3),
               {"afc": lambda X, Y: 0.4 + 2.2 * (X - 10) / 30 + 0 * Y}).rename(columns={"m": "aw"})
    fig = plots.heatmap_figure(spec_for("disturbance.road.speed", "vehicle.payload", ("afc",)), df, "aw")
    side = [a for a in fig.axes if a not in panels(fig, ("afc",))][0].child_axes[0]
    assert list(side.get_yticks()) == [0.5, 0.8, 1.25, 2.0]  # 0.315 lies below the range
    assert [t.get_text() for t in side.get_yticklabels()][0] == "fairly uncomfortable > 0.5"


def test_tuning_convergence_draws_each_gains_bounds_and_names_those_it_ends_on():
    """Gains over their start on a log scale, with dashed lines at bound / start in the gain's
    colour; a gain whose best iterate (the tuned value) sits on a bound says so in the legend, even
    where a later, worse iterate left it; one inside its bounds does not."""
    hist = pd.DataFrame({"iteration": range(4), "objective": [4.0, 3.0, 2.4, 2.5],
                         "kp": [0.3, 0.9, 3.0, 2.0], "kd": [0.05, 0.06, 0.07, 0.5]})
    fig = plots.convergence_figure(hist, ["kp", "kd"], {"kp": (0.3, 0.03, 3.0), "kd": (0.05, 0.005, 0.5)})
    ax = fig.axes[1]
    assert ax.get_yscale() == "log"
    labels = [line.get_label() for line in ax.get_lines()]
    assert labels == ["kp (tuned value on its bound)", "kd"]  # kd reaches its bound only after the best iterate
    dashed = [c for c in ax.collections if c.get_linestyle()[0][1] is not None]
    levels = sorted(round(float(seg[0][1]), 12) for c in dashed for seg in c.get_segments())
    assert levels == [0.1, 0.1, 10.0, 10.0]
    plots.plt.close(fig)


def test_tuned_against_tuned_figure_draws_the_tables_values():
    """Each bar is its table value in the panel's unit: nominal and worst per controller."""
    from afcjax import compare

    t = pd.DataFrame({"controller": ["pd", "afc"], "objective": [61.6, 1.07],
                      "nominal_e_max_after_2s": [0.0162, 0.0027], "worst_e_max_after_2s": [0.0348, 0.0027],
                      "nominal_fa_peak": [14087.0, 6200.0], "worst_fa_peak": [15136.0, 15500.0],
                      "nominal_power_mean": [82.0, 100.0], "worst_power_mean": [191.0, 217.0],
                      "nominal_aw": [0.056, 0.038], "worst_aw": [0.056, 0.038]})
    fig = compare.compare_figure(t)
    heights = [[round(b.get_height(), 9) for b in ax.patches] for ax in fig.axes]
    assert heights[0] == [61.6, 1.07] and fig.axes[0].get_yscale() == "log"
    assert heights[1] == [16.2, 2.7, 34.8, 2.7]  # mm: the nominal bars, then the worst
    assert heights[2] == [14.087, 6.2, 15.136, 15.5]  # kN
    plots.plt.close(fig)


def test_paper_wheel_figure_plots_the_contact_force_that_carries_the_static_load():
    """The tyre panel is (F0 - k_t (z_u - z_r)) / F_st from the committed trajectories; over the
    last 10 s (the harmonic force's whole cycles, no road) each controller's mean is 1 to 2e-5:
    the tyre carries the static wheel load F_st, payload and constant force included."""
    from pathlib import Path

    from afcjax.physics import model
    from afcjax.physics.params import Params

    tr = pd.read_csv(Path(__file__).parent.parent / "results/paper/trajectories.csv")
    p = Params()
    fig = plots.wheel_figure(tr, p.vehicle.kt, float(model.static_wheel_load(p)), float(model.wheel_load(p)))
    lines = {line.get_label(): line for line in fig.axes[1].get_lines()}
    for ctrl, label in (("passive", "passive"), ("pd", "PD"), ("afc", "AFC + PD (ILC)")):
        t, f = lines[label].get_xdata(), lines[label].get_ydata()
        g = tr[tr.controller == ctrl]
        np.testing.assert_allclose(f, (float(model.static_wheel_load(p)) - p.vehicle.kt * (g.zu - g.zr))
                                   / float(model.wheel_load(p)), rtol=1e-12)
        assert abs(f[t >= 10].mean() - 1) < 2e-5
    assert lines["lift-off: contact force 0"].get_ydata()[0] == 0
    plots.plt.close(fig)


def test_trajectories_draw_the_mass_estimate_only_where_it_is_learned():
    t = np.linspace(0, 1, 5)
    rows = lambda ctrl, i, mhat: pd.DataFrame({"controller": ctrl, "scenario": i, "t": t, "zs": t, "e": -t, "mhat": mhat})
    learned = pd.concat([rows("afc_ilc", 0, 290 + 10 * t), rows("pid", 0, np.nan), rows("afc_fixed", 1, 290.0)])
    fig = plots.trajectories_figure(learned)
    assert len(fig.axes) == 3
    drawn = [line.get_ydata() for line in fig.axes[2].get_lines()]
    assert len(drawn) == 2 and np.allclose(drawn[0], 290 + 10 * t)  # the learned and the fixed estimate, not PID
    plots.plt.close(fig)
    fixed = pd.concat([rows("pid", 0, np.nan), rows("afc_fixed", 1, 290.0)])
    assert len(plots.trajectories_figure(fixed).axes) == 2


def test_front_figure_states_its_limits_with_units():
    """The tuning panel names each worst-lane limit of the file, with its declared unit (none for
    a unit of 1)."""
    import dataclasses
    from pathlib import Path

    from afcjax.files import tunefile

    root = Path(__file__).parent.parent
    spec = tunefile.load(root / "sweeps/front_hook.yaml")
    points = pd.read_csv(root / "results/tune-front_hook/front.csv")
    settings = dataclasses.replace(spec.front["settings"], limits=(("spectral_force_rms", 3300.0),
                                                                   ("liftoff_probability", 0.05)))
    fig = plots.front_figure(points, settings, "t")
    title = fig.axes[0].get_title()
    assert "spectral_force_rms <= 3300 N" in title and "liftoff_probability <= 0.05" in title
    assert "0.05 1" not in title
    plots.plt.close(fig)


def test_class_c_trace_draws_the_floored_contact_force_over_f_st():
    """The trace's tyre panel is max(F0 - k_t (z_u - z_r), 0) / F_st with F_st = (m_s0 + m_u) g plus
    the 3 500 N constant force (written out here), 0 where the wheel is off the road."""
    from types import SimpleNamespace

    from afcjax.physics import params as P
    from afcjax import ride_report

    v = P.Vehicle()
    t = np.linspace(6.0, 10.0, 9)
    zu = np.array([0.0, -0.01, 0.02, 0.05, 0.0, 0.0, 0.01, -0.02, 0.0])  # 0.05 m up: off the road
    traj = {"zr": np.zeros((1, 9)), "zs": np.full((1, 9), 0.04), "zu": zu[None], "fa": np.ones((1, 9))}
    runs = {c: SimpleNamespace(t=t, traj=traj) for c in ("passive", "pd", "afc")}
    fig = ride_report.trace_figure(runs)
    nominal, static = (v.ms0 + v.mu) * v.g, (v.ms0 + v.mu) * v.g + 3500.0
    assert ride_report.trace_loads() == pytest.approx((nominal, static), rel=1e-12)
    contact = fig.axes[3].get_lines()[0].get_ydata()
    np.testing.assert_allclose(contact, np.maximum(nominal - v.kt * zu, 0) / static, rtol=1e-12)
    assert contact[3] == 0.0
    plots.plt.close(fig)


def test_learning_curves_draw_the_mass_estimate_per_trial():
    """The third panel: each scenario's mean M^_j over the run per trial, its min-max band shaded."""
    trial = np.arange(4)
    df = pd.concat([pd.DataFrame({"controller": "ilc", "scenario": s, "trial": trial, "status": "ok",
                                  "e_rms": 1e-3 * (1 + trial), "e_max_after_2s": 2e-3 * (1 + trial),
                                  "mhat_mean": 290 - k * trial, "mhat_min": 280 - 2 * k * trial,
                                  "mhat_max": 300 + k * trial}) for s, k in ((0, 1.0), (1, 5.0))])
    fig = plots.learning_curves_figure(df, "t")
    ax = fig.axes[2]
    means = [line.get_ydata() for line in ax.get_lines() if len(line.get_xdata()) == 4]
    np.testing.assert_allclose(means, [290 - trial, 290 - 5.0 * trial])
    (band, _) = ax.collections[:2]
    lo, hi = band.get_paths()[0].vertices[:, 1].min(), band.get_paths()[0].vertices[:, 1].max()
    assert (lo, hi) == pytest.approx((280 - 2 * 3, 303))
    plots.plt.close(fig)


def test_stability_edge_is_where_the_one_period_map_leaves_the_unit_circle():
    """plot.stability's field (plots.stability_margin) on a sampled-AFC grid has the sign of
    ln(spectral radius) of lin.M (numpy's eigenvalues), and the map draws its 0 contour."""
    from afcjax import linear
    from afcjax.files.sweepfile import Controller

    ctrl = Controller(label="afc", controller="afc", loop="sampled", outer="pd")
    xs, ys = np.array([1.0, 1.7, 2.0]), np.array([0.0005, 0.005])
    rate = plots.stability_margin(ctrl, {}, "afc.mass0_ratio", "afc.Ts", xs, ys)
    X, Y = np.meshgrid(xs, ys)
    lin, _ = linear.analyse("afc", loop="sampled", mass="fixed",
                            overrides={"afc.mass0_ratio": X.ravel(), "afc.Ts": Y.ravel()})
    rho = np.abs(np.linalg.eigvals(lin.M)).max(1).reshape(X.shape)
    np.testing.assert_array_equal(rate > 0, rho > 1)
    assert (rate > 0).any() and (rate < 0).any()  # both sides: 1.7 m_s is unstable at 5 ms only
    np.testing.assert_allclose(rate, np.log(rho) / Y, rtol=1e-9)


def test_many_controllers_wrap_onto_even_rows_and_exact_zeros_of_a_fraction_are_marked():
    """Five panels: two rows of three, one slot removed; a fraction's cells that are exactly 0 get
    a white dot (a small lift-off share and none at all otherwise share one colour)."""
    grid = ("disturbance.road.speed", np.linspace(10, 40, 4), "vehicle.payload", np.linspace(0, 300, 3))
    ctrls = ("a", "b", "c", "d", "e")
    df = table(*grid, {c: (lambda X, Y: np.where(X > 20, 1e-3 * X, 0.0)) for c in ctrls})
    df = df.rename(columns={"m": "liftoff_share"})
    fig = plots.heatmap_figure(spec_for("disturbance.road.speed", "vehicle.payload", ctrls), df, "liftoff_share")
    maps = panels(fig, ctrls)
    assert len(maps) == 5 and sorted({round(a.get_position().y0, 3) for a in maps}).__len__() == 2
    for ax in maps:
        (dots,) = [c for c in ax.collections if c.get_offsets().shape[0] and not isinstance(c, ContourSet)
                   and c.get_offsets().shape[1] == 2 and len(c.get_offsets()) == 6]
        np.testing.assert_array_equal(np.unique(dots.get_offsets()[:, 0]), [10, 20])
    assert any("exactly 0" in t.get_text() for t in fig.legends[0].get_texts())
    plots.plt.close(fig)
    none = table(*grid, {"a": lambda X, Y: 0.0 * X, "b": lambda X, Y: 1e-3 * X}).rename(columns={"m": "liftoff_share"})
    fig = plots.heatmap_figure(spec_for("disturbance.road.speed", "vehicle.payload", ("a", "b")), none, "liftoff_share")
    a, b = panels(fig, ("a", "b"))
    assert [t.get_text() for t in a.texts] == ["0 in every cell"] and not b.texts
    plots.plt.close(fig)
