"""Stability at the extremes: the fast subset of ``fem-mooring verify extremes``.

Every cell must end valid or with a diagnosis; an undetected failure is a bug (the full
matrix and its numbers: docs/stability.md, ``make verify``).
"""

import math

import numpy as np

from verification import extremes
from verification.extremes import Cell, classify
from verification.extremes_cells import line2


def test_fast_subset_has_no_undetected_failure():
    result = extremes.run_matrix(fast=True)
    cells = result["cells"]
    bad = [(r["label"], r["checks"], r["message"]) for r in cells if r["outcome"] == "undetected"]
    assert not bad
    outcomes = {r["outcome"] for r in cells}
    assert outcomes == {"valid", "diagnosed"}  # both branches are exercised
    for r in cells:
        if r["outcome"] == "diagnosed":
            assert r["message"].startswith(("NumericalFailure: ", "SceneError: "))


class _Trace:
    def __init__(self, peak, tmin, ends):
        self.t_max, self.t_min, self.finite = peak, tmin, True
        self.times = [0.1 * i for i in range(len(ends))]
        self.ends = [np.asarray(e, float) for e in ends]

    @property
    def peak(self):
        return self.t_max


class _Balance:
    def __init__(self, growth):
        self.growth, self.scale, self.drift = growth, 1.0, growth


def _run(trace, balance=None, failure=None, error=None):
    return {
        "failure": failure,
        "error": error,
        "trace": trace,
        "balance": balance,
        "wall_time_s": 0.0,
        "cpu_time_s": 0.0,
        "steps": 1,
        "dofs": 1,
    }


def test_classification_can_fail():
    """Each check turns a completed run into an undetected failure."""
    cell = Cell("cfl", "synthetic", line2(), 1.0)
    ok = _Trace(10.0, 1.0, [[1.0, 2.0], [3.0, 10.0]])
    assert classify(cell, _run(ok, _Balance(0.0)), _run(ok))["outcome"] == "valid"
    grew = classify(cell, _run(ok, _Balance(2 * extremes.TOL_ENERGY)), None)
    assert grew["outcome"] == "undetected" and "energy grew" in grew["checks"][0]
    neg = classify(cell, _run(_Trace(10.0, -1.0, [[1.0, 2.0]])), None)
    assert neg["outcome"] == "undetected"
    other = _Trace(10.0 * (1 + 2 * extremes.TOL_PEAK), 1.0, [[1.0, 2.0], [3.0, 10.0]])
    off = classify(cell, _run(other), _run(ok))
    assert off["outcome"] == "undetected" and "peak tension" in off["checks"][0]
    crash = classify(cell, _run(None, error="KeyError: 'x'"), None)
    assert crash["outcome"] == "undetected"
    told = classify(cell, _run(None, failure="NumericalFailure: non-finite state"), None)
    assert told["outcome"] == "diagnosed"
    nan = classify(cell, _run(ok, _Balance(math.nan)), None)
    assert nan["outcome"] == "undetected" and nan["energy_growth"] is None


def _dropped_slack():
    from verification.extremes_cells import all_cells

    (cell,) = [c for c in all_cells() if c.label == "EA = 1e4 N, dropped slack, 1e4 s"]
    return cell


def _run_front(mode, t_end=4.0):
    from fem_mooring.timestepping import Integrator
    from verification.extremes import _build

    cell = _dropped_slack()
    _, dyn, x0 = _build(cell, t_end)
    integ = Integrator(dyn, cfl=0.5, resolution_guard=mode)
    return integ, lambda: integ.run(x0, 0.0, np.linspace(0.5, t_end, 8))


def test_front_guard_modes():
    """ "stop" raises at the unresolved front, "warn" records the same front and goes on,
    "off" does not look; the warning's time is the stop's time."""
    import pytest

    from fem_mooring.errors import NumericalFailure

    integ, go = _run_front("stop")
    with pytest.raises(NumericalFailure, match="unresolved slack–taut front") as exc:
        go()
    t_stop = exc.value.time
    integ, go = _run_front("warn")
    x = go()
    w = integ.resolution_warning
    assert np.all(np.isfinite(x)) and w is not None
    assert w["time"] == t_stop and w["checks"] >= 1
    assert w["worst_indicator"] >= w["indicator"] > integ.fronts.level
    assert w["message"].startswith("warning: unresolved slack–taut front")
    integ, go = _run_front("off")
    go()
    assert integ.fronts is None and integ.resolution_warning is None
