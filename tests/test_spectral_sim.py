"""The band spectral metrics (docs/MODEL.md 9.1) against the simulated ISO 8608 realisation of 8.1:
the seed mean of the windowed ride metrics of 16 roads agrees with the linear loop's band
quadrature within the seed scatter (passive, PD and filtered AFC with M^ fixed, bilateral tyre)."""
import numpy as np
import pytest

import afcjax
from afcjax.analysis import spectral

SEEDS = np.arange(16.0)
BASE = {"disturbance.harmonic.on": 0.0, "disturbance.road.gd0": 256e-6, "disturbance.road.speed": 20.0, "ride.delay": 4.0}


@pytest.mark.parametrize("controller,kw", [("passive", {}), ("pd", {}), ("afc", dict(mass="fixed"))])
def test_band_metrics_equal_the_seed_mean_of_simulated_roads(controller, kw):
    r = afcjax.simulate(controller, road="iso8608", t_end=26.0, overrides={**BASE, "disturbance.road.seed": SEEDS},
                        **kw).metrics
    assert (r.status == "ok").all()
    band = spectral.analyse(controller, overrides=BASE, road="band", **kw).iloc[0]
    sim = {"spectral_accel_rms": r.ride_accel_rms, "spectral_aw": r.aw,  # both tyre loads per F_st (MODEL.md 8.2)
           "spectral_tyre_load_rms": r.ride_tyre_load_rms, "spectral_travel_rms": r.ride_travel_rms}
    for k, x in sim.items():
        x = np.asarray(x)
        se = x.std(ddof=1) / np.sqrt(len(x))
        # measured (2026-12-17) over the window [10, 26] s: within 0.25% (accel, aw, tyre) and 0.6-3.2%
        # (travel), at most 1.9 standard errors of the seed mean; the scatter itself is 0.9-7%. The window
        # starts 4 s after the fade-in (ride.delay): from 6 s the travel of PD and AFC read 3-4% high
        # over 20 s, the decay of the road's switch-on, not scatter.
        assert abs(x.mean() - band[k]) <= 3 * se, (k, x.mean(), band[k], se)
