"""A kept Jacobian (``time.jacobian_lag``) is rebuilt where a cable node crosses between
slack and taut: the law's kink, where the tangent stiffness jumps."""

import numpy as np

from fem_mooring.timestepping import Integrator
from tests.regression.test_failure_stability import line2


def test_slack_pattern_marks_the_slack_nodes():
    s, x0 = line2()
    integ = Integrator(s, ts_type="bdf", dt=0.01, jacobian_lag=10)
    x = x0.copy()
    nodes = x.reshape(-1, 9)
    nodes[:, 6:9] = (1.01, 0.0, 0.0)  # every node taut
    nodes[3, 6:9] = (0.0, 0.99, 0.0)  # node 3 slack, node 5 exactly unstretched
    nodes[5, 6:9] = (0.0, 0.0, 1.0)
    pattern = integ._slack_pattern(x)
    assert pattern.shape == (nodes.shape[0],)
    assert np.flatnonzero(pattern).tolist() == [3, 5]


def _built_at(monkeypatch, flips: set[int], slack_refresh: bool = True) -> tuple:
    """(the Jacobian requests, numbered, at which one was built; steps) of Line 2 under
    BDF with a lag of 1000 and the slack pattern scripted to change at the requests
    numbered in ``flips``."""
    s, x0 = line2()
    integ = Integrator(
        s,
        ts_type="bdf",
        dt=0.01,
        jacobian_lag=1000,
        energy_guard=False,
        resolution_guard=False,
        slack_refresh=slack_refresh,
    )
    calls, built = {"n": -1, "state": 0}, []

    def scripted(x):
        calls["n"] += 1
        if calls["n"] in flips:
            calls["state"] ^= 1
        return np.array([calls["state"]], dtype=bool) if integ.slack_refresh else None

    build = s.ijacobian

    def counted(*args):
        built.append(calls["n"])
        return build(*args)

    monkeypatch.setattr(integ, "_slack_pattern", scripted)
    monkeypatch.setattr(s, "ijacobian", counted)
    integ.run(x0, 0.0, [0.2])
    assert len(built) == integ.jacobian_builds
    return set(built), integ.step_count, calls["n"] + 1


def test_a_kept_jacobian_is_rebuilt_when_the_slack_pattern_changes(monkeypatch):
    base, steps, n = _built_at(monkeypatch, set())
    kept = sorted(set(range(n)) - base)
    assert steps == 20 and len(kept) >= 6  # kept across steps
    flips = set(kept[1:6:2])  # requests that kept the Jacobian
    got, _, _ = _built_at(monkeypatch, flips)
    assert flips <= got
    off, _, _ = _built_at(monkeypatch, flips, slack_refresh=False)
    assert not flips & off


def test_every_jacobian_built_has_a_reason():
    s, x0 = line2()
    integ = Integrator(
        s, ts_type="bdf", dt=0.01, jacobian_lag=5, energy_guard=False, resolution_guard=False
    )
    integ.run(x0, 0.0, [0.1, 0.2])
    stats = integ.newton_stats()
    reasons = stats["jacobian_reasons"]
    assert sum(reasons.values()) == stats["jacobians"] > 1
    assert reasons["first"] == 1  # then slow Newton iterations, the lag
    assert set(reasons) <= {"first", "age", "shift", "newton", "slack"}
    assert stats["jacobian_reshifts"] >= 1  # the BDF start changes the shift: recombined
    fresh = Integrator(s, ts_type="bdf", dt=0.01, energy_guard=False, resolution_guard=False)
    fresh.run(x0, 0.0, [0.05])
    assert set(fresh.newton_stats()["jacobian_reasons"]) == {"every"}


def test_recombine_off_rebuilds_for_a_new_shift_and_the_scene_field_is_checked():
    import pytest

    from fem_mooring.errors import SceneError
    from fem_mooring.scene import load
    from tests.helpers import CASES

    s, x0 = line2()
    kw = {"ts_type": "bdf", "dt": 0.01, "jacobian_lag": 5, "energy_guard": False}
    off = Integrator(s, resolution_guard=False, recombine=False, **kw)
    off.run(x0, 0.0, [0.1, 0.2])
    stats = off.newton_stats()
    assert stats["jacobian_reshifts"] == 0 and stats["jacobian_reasons"].get("shift", 0) >= 1
    assert load(CASES / "line2_cyclic.toml", ["time.recombine=false"]).time.recombine is False
    assert load(CASES / "line2_cyclic.toml").time.recombine is True
    with pytest.raises(SceneError, match="time.recombine"):
        load(CASES / "line2_cyclic.toml", ["time.recombine=2"])


def test_slack_refresh_off_keeps_the_jacobian_to_its_age_and_the_scene_field_is_checked():
    import pytest

    from fem_mooring.errors import SceneError
    from fem_mooring.runner import prepare
    from fem_mooring.scene import load
    from tests.helpers import CASES

    s, x0 = line2()
    x = x0.copy()
    x.reshape(-1, 9)[:, 6:9] = (0.5, 0.0, 0.0)  # every node slack
    off = Integrator(s, ts_type="bdf", dt=0.01, jacobian_lag=10, slack_refresh=False)
    assert off._slack_pattern(x) is None
    on = Integrator(s, ts_type="bdf", dt=0.01, jacobian_lag=10)
    assert on._slack_pattern(x).all()
    sets = ["time.ts_type='bdf'", "time.dt=0.01", "time.jacobian_lag=10"]
    scene = load(CASES / "line2_cyclic.toml", [*sets, "time.slack_refresh=false"])
    assert scene.time.slack_refresh is False
    assert prepare(scene).integ.slack_refresh is False
    assert load(CASES / "line2_cyclic.toml").time.slack_refresh is True
    with pytest.raises(SceneError, match="time.slack_refresh"):
        load(CASES / "line2_cyclic.toml", ["time.slack_refresh='no'"])
    for where, why in (([], "is explicit"), (sets[:2], "jacobian_lag is 1")):
        scene = load(CASES / "line2_cyclic.toml", [*where, "time.slack_refresh=false"])
        with pytest.raises(SceneError, match=f"time.slack_refresh.*{why}"):
            prepare(scene)
