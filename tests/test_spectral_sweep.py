"""Spectral and envelope metrics in a linear-only sweep (docs/MODEL.md 9.1-9.2): the rows equal
the Python API's values, the statuses name loops without a stationary RMS, and nothing integrates."""
import numpy as np
import pandas as pd

from afcjax.simulation import core
from afcjax import envelope, sweep
from afcjax.analysis import spectral

FILE = """
name: spectral_small
model: {spectral_road: rational}
base:
  disturbance: {road: {class: C, speed: 25}}
controllers:
  - pd
  - {controller: afc, loop: sampled, mass: fixed, label: afc_sampled}
axes:
  vehicle.payload: [0, 250]
metrics: [spectral_aw, spectral_tyre_load_rms, spectral_travel_rms, envelope_efficiency]
"""


def test_linear_only_sweep_rows_equal_the_api(tmp_path):
    f = tmp_path / "s.yaml"
    f.write_text(FILE)
    assert sweep.main([str(f), "--out", str(tmp_path / "out"), "--quiet"]) == 0
    df = pd.read_csv(tmp_path / "out" / "results.csv")
    over = {"disturbance.road.gd0": 256e-6, "disturbance.road.speed": 25.0, "vehicle.payload": [0.0, 250.0]}
    api = spectral.analyse("pd", overrides=over, road="rational")
    pd_rows = df[df.controller == "pd"].sort_values("vehicle.payload")
    assert list(pd_rows.status) == ["ok", "ok"] and (pd_rows.steps == 0).all()
    for k in ("spectral_aw", "spectral_tyre_load_rms", "spectral_travel_rms"):
        np.testing.assert_allclose(pd_rows[k], api[k], rtol=1e-12)
    p, _ = core.batch_params(over)
    eff = envelope.efficiency(p, api.spectral_accel_rms**2, api.spectral_tyre_load_rms**2, api.spectral_travel_rms**2)
    np.testing.assert_allclose(pd_rows.envelope_efficiency, eff["envelope_efficiency"], rtol=1e-12)
    assert (pd_rows.envelope_efficiency < 1).all()
    sampled = df[df.controller == "afc_sampled"]
    assert list(sampled.status) == ["sampled_loop"] * 2 and sampled.spectral_aw.isna().all()
    summary = pd.read_csv(tmp_path / "out" / "summary.csv").set_index("controller")
    # an efficiency's worst case is its smallest value
    assert summary.loc["pd", "envelope_efficiency_worst"] == float(f"{min(pd_rows.envelope_efficiency):.6g}")
