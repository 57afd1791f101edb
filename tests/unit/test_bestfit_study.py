"""The best-fit study's coefficients are the paper's Table 3, reached through the scene's
scale factors."""

import pytest

from buoy.geometry import named_buoy
from fem_mooring.scene import load
from tests.helpers import CASES
from verification.bestfit_study import TABLE3, TABLE4_PERIOD, _periods, scales


@pytest.mark.parametrize("key", list(TABLE3))
def test_scales_give_table3(key):
    buoy, model = key
    cyl = named_buoy(buoy, **scales(buoy, model))
    got = (cyl.c_m1, cyl.c_m2, cyl.c_d1, cyl.c_d2)
    assert got == pytest.approx(TABLE3[key], rel=1e-14)
    sets = [f"bodies.0.buoy={buoy!r}", f"bodies.0.model={model!r}"]
    sets += [f"bodies.0.{k}={v!r}" for k, v in scales(buoy, model).items()]
    b = load(CASES / "leg_D0_cyclic.toml", sets).bodies[0]  # within the scene's ranges
    cyl = named_buoy(b.buoy, **b.scales)
    assert (b.model, cyl.c_m1, cyl.c_m2, cyl.c_d1, cyl.c_d2) == pytest.approx(
        (model, *TABLE3[key]), rel=1e-14
    )


def test_periods_hold_the_table4_period():
    for buoy, tp in TABLE4_PERIOD.items():
        ps = [float(p) for p in _periods(buoy).split(",")]
        assert tp in ps and ps == sorted(ps) and min(ps) == 2.0 and max(ps) == 10.0
