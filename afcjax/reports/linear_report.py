"""`python -m afcjax.linear` (also `afcjax linear`, `python -m afcjax.reports.linear_report`): modes,
frequency responses and the figures of the linear analysis (docs/MODEL.md 8.5), for the shipped controllers at the paper's
nominal point, and the sampled loop's stability band over the simulated `afc_mass` map.

Writes to results/linear/: modes.csv, frf.csv, vehicles.csv, z_plane.csv, root_locus.csv, aw_psd.csv,
wheel_hop_damping.csv and, when results/afc_mass_linear/cells.csv and results/afc_mass/cells.csv exist,
band.csv and band_failed.csv; then draws every figure from those files (`--redraw` draws them again
without analysing anything).
"""
from __future__ import annotations

import dataclasses
from pathlib import Path

import numpy as np
import pandas as pd

from .. import cli, linear
from ..simulation import core
from ..files import io
from . import linear_plots, stamp
from ..physics import params as P
from .plots import finish_axes

CONTROLLERS = {  # label -> analyse() keywords
    "passive": dict(controller="passive"),
    "pd": dict(controller="pd"),
    "pid": dict(controller="pid"),
    "lqi": dict(controller="lqi"),
    "afc (filtered)": dict(controller="afc"),
    "afc (ideal)": dict(controller="afc", loop="ideal"),
}
FREQS = np.logspace(-1, np.log10(50.0), 400)  # Hz
SIGMA_RUN = np.log(100.0) / 20.0  # 1/s: a deviation grows 100x within a 20 s run
MASS_ESTIMATE = "mass estimate (ilc: neutral at equilibrium, analysed fixed)"  # modes.csv's row beyond the eigenvalues
COMMAND = "python -m afcjax.linear"
BAND_CELLS = (Path("results/afc_mass_linear/cells.csv"), Path("results/afc_mass/cells.csv"))


def tables(controllers=CONTROLLERS, overrides=None):
    """(modes DataFrame, FRF DataFrame, {label: (Linearised, modes)}) at one operating point each."""
    rows, frf, out = [], [], {}
    for label, kw in controllers.items():
        kw = dict(kw)
        own = kw.pop("base", {})  # a sweep file's controller base (its tuned gains)
        lin, _ = linear.analyse(overrides={**(overrides or {}), **own}, **kw)
        m = linear.modes(lin)
        out[label] = (lin, m)
        for i, s in enumerate(m["eig"][0]):
            rows.append({"controller": label, "mode": i, "real": s.real, "imag": s.imag, "freq_hz": m["freq_hz"][0, i],
                         "damping": m["damping"][0, i], "label": m["label"][0, i], "status": lin.status[0]})
        if kw.get("controller") == "afc" and kw.get("mass", "ilc") == "ilc":
            rows.append({"controller": label, "mode": len(m["eig"][0]), "real": 0.0, "imag": 0.0, "freq_hz": 0.0,
                         "damping": np.nan, "label": MASS_ESTIMATE,
                         "status": lin.status[0]})
        H = linear.frequency_response(lin, FREQS)[0]
        for o, name in enumerate(linear.OUTPUTS):
            for j, inp in enumerate(linear.INPUTS):
                frf.append(pd.DataFrame({"controller": label, "f_hz": FREQS, "output": name, "input": inp,
                                         "magnitude": np.abs(H[:, o, j]), "phase_deg": np.degrees(np.angle(H[:, o, j]))}))
    return pd.DataFrame(rows), pd.concat(frf, ignore_index=True), out


def unresolved_peak(mag) -> bool:
    """A resonance sharper than the frequency grid (its peak 10x both neighbours): an undamped mode,
    whose true peak is infinite."""
    k = int(np.argmax(mag))
    return 0 < k < len(mag) - 1 and mag[k] > 10 * max(mag[k - 1], mag[k + 1])


def magnitude_range(frf: pd.DataFrame) -> tuple:
    """(floor, ceiling) of a magnitude panel from its data: a decade below the smallest value of any
    response that is not identically 0, and a decade above the largest resolved peak (an undamped
    one is clipped there). With nothing to scale by: 1e-3 and no clip."""
    live = [g.magnitude.to_numpy() for _, g in frf.groupby("controller") if g.magnitude.max() > 1e-9]
    floor = 0.1 * min((m[m > 0].min() for m in live), default=1e-2)
    resolved = [m.max() for m in live if not unresolved_peak(m)]
    return floor, 10 * max(resolved) if resolved else np.inf


def unwrapped_phase(deg) -> np.ndarray:
    """Phase unwrapped along frequency, shifted by whole turns so that it ends in (-180, 180]: at
    high frequency the passive spring and damper set every response, so all end on one branch."""
    phase = np.degrees(np.unwrap(np.radians(deg)))
    return phase - 360 * np.ceil((phase[-1] - 180) / 360)


def bode_figure(frf: pd.DataFrame, vehicles=()):
    """Body-acceleration and tyre-load transmissibility, magnitude and phase. `ideal` is drawn
    honestly: its body response is identically 0 (drawn at the floor) and its wheel hop undamped
    (the peak is clipped at the ceiling). vehicles: the params.Vehicle of the loops drawn; each
    distinct one marks its invariant point on the acceleration panel (no controller changes
    |z_s''/z_r| there, docs/MODEL.md 9.1)."""
    from .plots import plt
    from ..analysis.spectral import invariant_points

    fig, ax = plt.subplots(2, 2, figsize=(11, 7), sharex=True, layout="constrained")
    panels = (("accel", "body acceleration / road (1/s²)"), ("tyre_force", "tyre load / road (N/m)"))
    for col, (out, title) in enumerate(panels):
        sel = frf[(frf.output == out) & (frf.input == "zr")]
        floor, ceil = magnitude_range(sel)
        for label, g in sel.groupby("controller", sort=False):
            mag = np.clip(g.magnitude.to_numpy(), floor, ceil)
            line, = ax[0, col].loglog(g.f_hz, mag, label=label)
            phase = unwrapped_phase(g.phase_deg.to_numpy())
            ax[1, col].semilogx(g.f_hz, np.where(g.magnitude > 1e-9 * frf.magnitude.max(), phase, np.nan),
                                color=line.get_color())
            if out == "accel" and g.magnitude.max() < 1e-9:
                ax[0, col].annotate(f"{label}: identically 0", (g.f_hz.iloc[2], floor), xytext=(0, 8),
                                    textcoords="offset points", fontsize=8, color=line.get_color())
            if out == "tyre_force" and unresolved_peak(g.magnitude.to_numpy()):
                k = int(np.argmax(g.magnitude.to_numpy()))
                ax[0, col].annotate(f"{label}: undamped wheel hop,\ninfinite at {g.f_hz.iloc[k]:.1f} Hz",
                                    (g.f_hz.iloc[k], min(g.magnitude.max(), ceil)), xytext=(-8, -6), ha="right",
                                    textcoords="offset points", fontsize=8,
                                    color=line.get_color())
        if out == "accel":
            marks = {(float(q["f1_hz"]), float(q["accel_per_road"])) for q in map(invariant_points, vehicles)}
            for i, (f1, gain) in enumerate(sorted(marks)):
                ax[0, col].plot(f1, gain, "kD", ms=7, mfc="none", mew=1.5, zorder=5, label=None if i else
                                "invariant point k_t/m_s at sqrt(k_t/m_u)/2π Hz: every loop passes through it, "
                                "but ideal AFC, whose wheel hop is undamped there")
        ax[0, col].set_title(title)
        ax[0, col].set_ylabel("magnitude")
        ax[1, col].set_ylabel("phase (deg)")
        ax[1, col].set_xlabel("frequency (Hz)")
        for a in ax[:, col]:
            a.grid(alpha=0.3, which="both")
    fig.legend(*ax[0, 0].get_legend_handles_labels(), loc="outside lower center", ncols=4, fontsize=8)
    fig.suptitle("Transmissibility from the road, linearised at the paper's operating point")
    return fig


def pole_figure(models: dict):
    from .plots import plt

    fig, ax = plt.subplots(figsize=(7.5, 5.5), layout="constrained")
    markers = "os^vDx"
    for i, ((label, (_, m)), mk) in enumerate(zip(models.items(), markers)):
        s = m["eig"][0]
        style = dict(color=f"C{i}") if mk == "x" else dict(facecolors="none", edgecolors=f"C{i}")
        ax.scatter(s.real, s.imag, marker=mk, label=label, s=44, lw=1.2, **style)
        far = s[s.real < -60]
        for z in far:
            ax.annotate(f"{label}: {z.real:.0f}", (-60, 0), xytext=(4, 6 + 10 * list(models).index(label)),
                        textcoords="offset points", fontsize=7)
    ax.axvline(0, color="0.3", lw=0.8)
    ax.set_xlim(-60, 5)
    finish_axes(ax, "Re s (1/s)", "Im s (rad/s)", "Closed-loop poles (poles left of -60 1/s named at the edge)")
    return fig


def wheel_hop_table(ratios=np.linspace(0.3, 2.5, 89), taus=(0.002, 0.005, 0.01, 0.02)) -> pd.DataFrame:
    """Wheel-hop damping of the filtered AFC loop (M^ fixed) over M^/m_s x tau_f, and the passive
    car's (the same in every row)."""
    R, T = np.meshgrid(ratios, taus)
    _, m = linear.analyse("afc", mass="fixed", overrides={"afc.mass0_ratio": R.ravel(), "afc.tau_f": T.ravel()})
    _, mp = linear.analyse("passive")
    return pd.DataFrame({"mass0_ratio": R.ravel(), "tau_f": T.ravel(), "wheel_hop_damping": m["wheel_hop_damping"],
                         "passive_wheel_hop_damping": mp["wheel_hop_damping"][0]})


def wheel_hop_figure(table: pd.DataFrame):
    """Wheel-hop damping of the filtered AFC loop against M^/m_s for several filter time constants
    (from 0.3 m_s: below about 0.25 m_s the wheel and filter modes mix and the label is ambiguous);
    table: wheel_hop_table."""
    from .plots import plt

    fig, ax = plt.subplots(figsize=(7.5, 4.8), layout="constrained")
    for tau, g in table.groupby("tau_f", sort=False):
        ax.plot(g.mass0_ratio, g.wheel_hop_damping, label=f"tau_f = {tau * 1e3:g} ms")
    ax.axhline(table.passive_wheel_hop_damping.iloc[0], color="0.4", ls=":", label="passive")
    ax.axhline(0, color="0.3", lw=0.8)
    finish_axes(ax, "M^ / m_s", "wheel-hop damping ratio", "What AFC (filtered loop, M^ fixed) leaves of the wheel-hop damping")
    return fig


def band_figure(lin_cells: pd.DataFrame, sim_cells: pd.DataFrame):
    """The exact growth rate of the sampled loop over M^_0/m_s x T_s, its sigma = 0 and
    sigma = ln(100)/20 s contours, and the simulated afc_mass map's failed cells."""
    import matplotlib.colors as mcolors

    from .plots import plt

    x, y = "afc.mass0_ratio", "afc.Ts"
    g = lin_cells.pivot(index=y, columns=x, values="growth_rate")
    X, Y, S = g.columns.to_numpy(), g.index.to_numpy() * 1e3, g.to_numpy()
    fig, ax = plt.subplots(figsize=(8.5, 5.2), layout="constrained")
    norm = mcolors.SymLogNorm(linthresh=0.05, vmin=-np.nanmax(np.abs(S)), vmax=np.nanmax(np.abs(S)))
    mesh = ax.pcolormesh(X, Y, S, cmap="RdBu_r", norm=norm, shading="nearest")
    cb = fig.colorbar(mesh, ax=ax)
    decades = 10.0 ** np.arange(-1, np.floor(np.log10(norm.vmax)) + 1)  # none inside the linear band: they overlap
    cb.set_ticks(np.concatenate([-decades[::-1], [0.0], decades]))
    cb.set_label("growth rate sigma = ln(rho) / T_s (1/s), symmetric log scale")
    ax.contour(X, Y, S, levels=[0.0], colors="k", linewidths=1.4)
    ax.contour(X, Y, S, levels=[SIGMA_RUN], colors="k", linewidths=1.4, linestyles="--")
    bad = sim_cells[sim_cells.failed.astype(bool)]
    ax.scatter(bad[x], bad[y] * 1e3, marker="x", s=14, color="0.15", lw=0.8)
    from matplotlib.lines import Line2D

    ax.legend(handles=[Line2D([], [], color="k", lw=1.4, label="sigma = 0: unstable to the right / below"),
                       Line2D([], [], color="k", ls="--", lw=1.4, label=f"sigma = {SIGMA_RUN:.2f} 1/s: 100x in 20 s"),
                       Line2D([], [], color="0.15", marker="x", ls="", label="simulated 20 s run failed (afc_mass)")],
              fontsize=8, loc="upper left")
    ax.set_xlabel("M^_0 / m_s")
    ax.set_ylabel("sample period T_s (ms)")
    ax.set_title("Sampled AFC loop (mass fixed): exact stability against the simulated map")
    return fig


def _selection(args):
    """(controllers {label: analyse keywords}, overrides) from --controller or a sweep FILE."""
    if args.file:
        from ..files import sweepfile

        spec = sweepfile.load(args.file)
        ctrls = {c.label: dict(controller=c.controller, loop=c.loop, mass=c.mass, outer=c.outer,
                               base=P.resolve_derived(dict(c.base))) for c in spec.controllers}
        return ctrls, P.resolve_derived(dict(spec.base))
    if args.controller:
        for flag, default in (("loop", "filtered"), ("mass", "ilc"), ("outer", "pd")):
            if getattr(args, flag) != default and args.controller != "afc":
                raise io.FileError("command line", f"--{flag}", None, f"chooses AFC's {flag}; --controller "
                                   f"{args.controller} has none (use --controller afc)")
        kw = dict(controller=args.controller, loop=args.loop, mass=args.mass, outer=args.outer)
        return {args.controller if args.controller != "afc" else f"afc ({args.loop})": kw}, {}
    return CONTROLLERS, {}


def main(argv=None):
    ap = cli.parser(prog="afcjax linear", description="Linear analysis: modes, frequency responses, "
                    "Bode and pole figures, wheel-hop damping, and the sampled loop's band.",
                    quiet="no progress lines")
    ap.add_argument("file", nargs="?", help="a sweep file: analyse its controllers at its base point")
    ap.add_argument("--controller", choices=P.CONTROLLERS, help="analyse this controller only (default: passive, "
                    "pd, pid, lqi, afc filtered and ideal)")
    ap.add_argument("--loop", default="filtered", choices=P.LOOPS, help="AFC's loop (default filtered; AFC only)")
    ap.add_argument("--mass", default="ilc", choices=P.MASS_LAWS,
                    help="AFC's mass law (default ilc; the linear loop holds M^ fixed; AFC only)")
    ap.add_argument("--outer", default="pd", choices=P.OUTERS, help="the outer law AFC wraps (default pd; AFC only)")
    ap.add_argument("--out", type=Path, default=Path("results/linear"), help="output folder (default results/linear)")
    ap.add_argument("--redraw", action="store_true", help="draw the figures again from the CSVs in the output folder, "
                    "without analysing anything")
    args = cli.parse(ap, argv)
    if args.redraw:
        return io.redraw_command(redraw, args.out)
    chosen, code = io.run_or_refuse(args.file, lambda: (io.check_out(args.out), _selection(args))[1])
    if code:
        return code
    controllers, overrides = chosen
    args.out.mkdir(parents=True, exist_ok=True)
    say = (lambda *_: None) if args.quiet else (lambda m: print(m, flush=True))
    say(f"linearising {len(controllers)} configuration(s): modes and frequency responses ...")
    modes, frf, _ = tables(controllers, overrides)
    vehicles = [core.batch_params({**overrides, **kw.get("base", {})})[0].vehicle for kw in controllers.values()]
    vehicles = pd.DataFrame([{"controller": label, **{f.name: float(np.ravel(getattr(veh, f.name))[0])
                                                      for f in dataclasses.fields(P.Vehicle)}}
                             for label, veh in zip(controllers, vehicles)])  # bode's and disturbance's invariant points
    data = {"modes": (modes, "%.8g"), "frf": (frf, "%.6g"), "vehicles": (vehicles, "%.10g")}
    say("the sampled loop's z-plane, the filtered loop's root loci and the a_w PSD on a class C road ...")
    data["z_plane"] = (linear_plots.z_plane_table(base=overrides), "%.8g")  # a FILE's base, else the paper's
    data["root_locus"] = (linear_plots.root_locus_table(base=overrides), "%.8g")
    data["aw_psd"] = (linear_plots.aw_psd_table(base=overrides), "%.8g")
    say("wheel-hop damping over M^_0 / m_s and the filter time constant ...")
    data["wheel_hop_damping"] = (wheel_hop_table(), "%.6g")
    if all(p.is_file() for p in BAND_CELLS):
        grid, failed = band_tables(*(pd.read_csv(p) for p in BAND_CELLS))
        io.atomic_write(args.out / "band.csv", lambda p: grid.to_csv(p, float_format="%.6g"))
        data["band_failed"] = (failed, "%.6g")
    else:
        print(f"no {' or '.join(map(str, BAND_CELLS))}: band.png " + ("drawn from the band.csv already there"
              if (args.out / "band.csv").is_file() else "not drawn") + " (python -m afcjax.sweep "
              "sweeps/afc_mass_linear.yaml writes the cells)")
    for name, (table, fmt) in data.items():
        io.atomic_write(args.out / f"{name}.csv", lambda p: table.to_csv(p, index=False, float_format=fmt))
    written = _draw(args.out, strict=False)
    print(io.terminal_table(modes))
    print(f"-> {args.out}/ ({', '.join(p.name for p in written)}; {', '.join(f'{n}.csv' for n in data)}"
          + (", band.csv" if (args.out / "band.csv").is_file() else "") + ")")
    return 0


def band_tables(lin_cells: pd.DataFrame, sim_cells: pd.DataFrame) -> tuple:
    """What band_figure draws: the growth rate on the M^_0/m_s x T_s grid (T_s down, M^_0/m_s
    across: 200 x 200 numbers, not 40 000 rows) and the simulated map's failed cells."""
    x, y = "afc.mass0_ratio", "afc.Ts"
    grid = lin_cells.pivot(index=y, columns=x, values="growth_rate")
    return grid, sim_cells.loc[sim_cells.failed.astype(bool), [x, y, "failed"]]


def read_band(out: Path) -> tuple:
    """band_figure's (lin_cells, sim_cells) from band.csv and band_failed.csv."""
    grid = pd.read_csv(out / "band.csv", index_col=0)
    grid.columns = grid.columns.astype(float)
    lin = grid.rename_axis(columns="afc.mass0_ratio").melt(ignore_index=False, value_name="growth_rate").reset_index()
    return lin, pd.read_csv(out / "band_failed.csv")


def _need(out: Path, names, command=COMMAND) -> None:
    for name in names:
        io.need(out / name, command)


def _draw(out: Path, strict: bool) -> list[Path]:
    """Every figure from the CSVs in `out`. band.png needs band.csv and band_failed.csv: without
    them it is skipped, or (strict, a committed band.png without its data) refused."""
    from .plots import plt

    _need(out, ["modes.csv", "frf.csv", "vehicles.csv", "z_plane.csv", "root_locus.csv", "aw_psd.csv",
                "wheel_hop_damping.csv"])
    band = all((out / n).is_file() for n in ("band.csv", "band_failed.csv"))
    if strict and not band and (out / "band.png").is_file():
        _need(out, ["band.csv", "band_failed.csv"],
              "python -m afcjax.sweep sweeps/afc_mass_linear.yaml` and `python -m afcjax.linear")
    read = lambda name: pd.read_csv(out / f"{name}.csv")
    modes, frf = read("modes"), read("frf")
    vehicles = [P.Vehicle(**{f.name: float(row[f.name]) for f in dataclasses.fields(P.Vehicle)})
                for _, row in read("vehicles").iterrows()]
    eig = modes[modes.label != MASS_ESTIMATE]
    models = {label: (None, {"eig": (g.real.to_numpy() + 1j * g.imag.to_numpy())[None]})
              for label, g in eig.groupby("controller", sort=False)}
    drawers = {"bode": bode_figure, "disturbance": linear_plots.disturbance_figure, "poles": pole_figure,
               "z_plane": linear_plots.z_plane_figure, "root_locus": linear_plots.root_locus_figure,
               "aw_psd": linear_plots.aw_psd_figure, "wheel_hop_damping": wheel_hop_figure, "band": band_figure}
    figs = {}
    if frf.magnitude.notna().any():  # the sampled loop has no frequency response
        figs["bode"], figs["disturbance"] = bode_figure(frf, vehicles), linear_plots.disturbance_figure(frf, vehicles)
    figs["poles"] = pole_figure(models)
    for name in ("z_plane", "root_locus", "aw_psd", "wheel_hop_damping"):
        figs[name] = drawers[name](read(name))
    if band:
        figs["band"] = band_figure(*read_band(out))
    written = []
    for name, fig in figs.items():
        stamp.save_png(fig, out / f"{name}.png", drawers[name], COMMAND)
        plt.close(fig)
        written.append(out / f"{name}.png")
    return written


def redraw(out: Path) -> list[Path]:
    """Draw this command's figures again from the files committed in `out` (no simulation)."""
    return _draw(Path(out), strict=True)


if __name__ == "__main__":
    cli.run(main)
