"""The coefficient-recovery study over T_p = 4..10 s and the force-noise statistics (slow).

``python -m verification.identify_study`` prints the table quoted in docs/buoy.md.
"""

import numpy as np
import pytest

import buoy
from buoy.identify import InverseModel, force_noise_std, identify, window_mask
from buoy.signal import differentiate
from verification.identify_study import (
    SCALES,
    add_force_noise,
    study,
    synthetic_history,
    true_coefficients,
)

pytestmark = pytest.mark.slow


@pytest.mark.parametrize("name", ["D0", "D2"])
def test_quad_recovery_over_the_paper_periods(name):
    res = study(buoy_name=name)
    for row in res["rows"]:
        err = row["quad"]["error"]
        assert abs(err["C_M1"]) < 0.02 and abs(err["C_M2"]) < 0.02, row["period"]
        assert abs(err["C_D1"]) < 0.05 and abs(err["C_D2"]) < 0.05, row["period"]
        assert row["ind"]["coefficients"]["C_D1"] > res["true"]["C_D1"], row["period"]


def test_noise_spread_matches_the_propagated_sigma():
    """20 seeds of 1 % force noise: the spread of C_M1 is the propagated sigma to the
    sampling error of a standard deviation from 20 values (about 16 %; allowed 0.6-1.5)."""
    cyl = buoy.named_buoy("D0", **SCALES)
    series, desc = synthetic_history(cyl, 5.0)
    clean = identify(series, desc, 5.0, cycles=3)
    shifts = [
        identify(add_force_noise(series, 0.01, seed=s), desc, 5.0, cycles=3).coefficients["C_M1"]
        - clean.coefficients["C_M1"]
        for s in range(20)
    ]
    mask = window_mask(series.time, clean.window, 5.0)
    inv = InverseModel(desc, "quad")
    acc = differentiate(series.time, np.hstack((series.velocity, series.omega)))[mask]
    A, _ = inv.system(series.select(mask), acc)
    rms = np.sqrt(np.mean(series.forces**2, axis=0))
    sigma = force_noise_std(inv, series.select(mask), A, 0.01 * rms)["C_M1"]
    ratio = float(np.std(shifts, ddof=1)) / sigma
    print(f"sigma(C_M1) {sigma:.3e}, measured {np.std(shifts, ddof=1):.3e}, ratio {ratio:.3f}")
    assert 0.6 < ratio < 1.5
    assert true_coefficients(cyl)["C_M1"] == pytest.approx(0.732)
