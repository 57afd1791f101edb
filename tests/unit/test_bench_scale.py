"""Copies of the seed leg in one system (fem_mooring/replicate.py) and ``bench scale``."""

from __future__ import annotations

import json

import numpy as np
import pytest

from fem_mooring import runner
from fem_mooring.cli import main as cli_main
from fem_mooring.errors import SceneError
from fem_mooring.replicate import replicate, replicate_data, tile_state
from fem_mooring.scene import load
from verification import bench_scale

SPACING = 500.0
STEPS = 12


@pytest.fixture(scope="module")
def legs():
    """The seed leg alone and two copies of it, both from the one-leg statics."""
    scene = load(bench_scale.SCENE)
    one = runner.prepare(replicate(scene, 1, SPACING))
    x1 = runner.initial_state(one, log=lambda *a: None)
    two = runner.prepare(replicate(scene, 2, SPACING))
    x2 = tile_state(one.dynamic, x1, two.dynamic, 2, SPACING)
    return scene, one, x1, two, x2


def test_replicate_data_names_and_positions():
    data = load(bench_scale.SCENE).raw
    out = replicate_data(data, 3, 100.0)
    assert [ln["name"] for ln in out["lines"]][:3] == ["line1_0", "line2_0", "line1_1"]
    assert [b["name"] for b in out["bodies"]] == ["buoy_0", "buoy_1", "buoy_2"]
    assert out["bodies"][2]["attachment_position"] == [20.0, 200.0, -35.0]
    line1_2 = out["lines"][4]
    assert line1_2["start"]["position"] == [0.0, 200.0, -90.0]
    assert line1_2["end"]["body"] == "buoy_2"
    assert out["lines"][5]["end"]["center"] == [200.0, 200.0, -5.0]
    assert out["analysis"]["points"] == {"B": "line1_0.end", "C": "line2_0.end"}
    assert data["lines"][0]["name"] == "line1"  # the original is left as it was


def test_replicate_refuses_what_it_cannot_copy():
    data = load(bench_scale.SCENE).raw
    with pytest.raises(SceneError, match="copies"):
        replicate_data(data, 0, 100.0)
    bad = json.loads(json.dumps(data))
    bad["lines"][1]["end"] = {"type": "motion", "motion": "table", "file": "track.csv"}
    with pytest.raises(SceneError, match=r"lines\[1\]\.end\.file"):
        replicate_data(bad, 2, 100.0)


def test_two_copies_have_twice_the_dofs_and_the_same_right_hand_side(legs):
    scene, one, x1, two, x2 = legs
    assert two.dynamic.size == 2 * one.dynamic.size
    assert two.system.size == 2 * one.system.size
    assert len(two.dynamic.bodies) == 2
    out1, out2 = np.zeros(one.dynamic.size), np.zeros(two.dynamic.size)
    one.dynamic.rhs(0.3, x1, out1)
    two.dynamic.rhs(0.3, x2, out2)
    ref_nodal, ref_body = _parts(one, out1, 0)
    assert np.max(np.abs(ref_nodal)) > 1e-3  # the fairlead pulls at t = 0.3 s
    for j in range(2):
        nodal, body = _parts(two, out2, j)
        np.testing.assert_allclose(nodal, ref_nodal, rtol=0, atol=1e-10)
        np.testing.assert_allclose(body, ref_body, rtol=0, atol=1e-10)


def _parts(prep, x, j: int, n_lines: int = 2) -> tuple[np.ndarray, np.ndarray]:
    """Nodal cable values and body state of copy j of a state or right-hand side."""
    c = prep.system
    nodal = np.concatenate([c.nodal(x[: c.size])[c.line_nodes[j * n_lines + m]] for m in range(2)])
    return nodal, x[c.size + 13 * j : c.size + 13 * (j + 1)].copy()


def _copy(prep, x, j: int, n_lines: int = 2) -> tuple[np.ndarray, np.ndarray, list[float]]:
    """Nodal cable state, body state and end tensions of copy j, moved back to y = 0."""
    c = prep.system
    nodal, body = _parts(prep, x, j, n_lines)
    nodal[..., 1] -= j * SPACING
    body[1] -= j * SPACING
    tensions = [c.end_tension(j * n_lines + m, w, x[: c.size]) for m in range(2) for w in (0, 1)]
    return nodal, body, tensions


def test_each_copy_evolves_as_the_single_leg(legs):
    scene, one, x1, two, x2 = legs
    one.integ.step_count = two.integ.step_count = 0
    one.integ.ts.setMaxSteps(STEPS)
    two.integ.ts.setMaxSteps(STEPS)
    try:
        y1 = one.integ.run(x1, 0.0, [scene.time.t_end])
        t1 = one.integ.ts.getTime()
        y2 = two.integ.run(x2, 0.0, [scene.time.t_end])
        t2 = two.integ.ts.getTime()
    finally:
        one.integ.ts.setMaxSteps(10**9)
        two.integ.ts.setMaxSteps(10**9)
    assert one.integ.step_count == two.integ.step_count == STEPS
    assert t2 == pytest.approx(t1, rel=1e-12)
    ref_nodal, ref_body, ref_T = _copy(one, y1, 0)
    assert np.max(np.abs(ref_nodal[..., 3:6])) > 1e-4  # the fairlead has moved the lines
    for j in range(2):
        nodal, body, T = _copy(two, y2, j)
        np.testing.assert_allclose(nodal, ref_nodal, rtol=0, atol=1e-9)
        np.testing.assert_allclose(body, ref_body, rtol=0, atol=1e-9)
        np.testing.assert_allclose(T, ref_T, rtol=1e-10)


def test_bench_records(tmp_path, capsys):
    out = tmp_path / "scale.json"
    argv = ["--legs", "1,2", "--steps", "3", "--repeats", "1", "--json", str(out)]
    assert bench_scale.main(argv) == 0
    data = json.loads(out.read_text())
    assert [r["legs"] for r in data["records"]] == [1, 2]
    r1, r2 = data["records"]
    assert r2["dofs"] == 2 * r1["dofs"]
    for r in data["records"]:
        for key in ("wall_time_s", "cpu_time_s", "us_per_dof_step", "build_s", "statics_s"):
            assert r[key] > 0, key
        assert r["steps"] == 3
        assert r["us_per_dof_step"] == pytest.approx(
            1e6 * r["wall_time_s"] / (r["dofs"] * r["steps"])
        )
    assert set(data["ratio"]) >= {"wall", "cpu", "within_target"}
    assert "µs/dof-step" in capsys.readouterr().out


@pytest.mark.parametrize("args", [["--legs", "0,4"], ["--legs", "x"], ["--steps", "0"]])
def test_bad_arguments_name_the_option(args, capsys):
    assert cli_main(["bench", "scale", *args]) == 2
    err = capsys.readouterr().err.strip()
    assert err.startswith("fem-mooring: error: " + args[0]) and "\n" not in err
