"""Smoke test of the cable benchmark (verification/bench_cable.py): fields, not timings."""

from __future__ import annotations

import json

import pytest

from verification import bench_cable

POSITIVE = (
    "dofs",
    "steps",
    "rhs_calls",
    "mean_dt_s",
    "wall_time_s",
    "cpu_time_s",
    "time_per_step_s",
    "cpu_time_per_step_s",
    "time_per_rhs_s",
    "vector_assembly_time_s",
    "vector_assembly_calls",
    "assembly_time_s",
    "rest_time_s",
    "assembly_fraction",
    "loop_rhs_time_s",
    "loop_assembly_time_s",
    "tension_min_N",
    "tension_max_N",
    "tension_range_N",
    "tension_static_N",
)


def check_record(rec: dict, t_end: float) -> None:
    for key in POSITIVE:
        assert key in rec, key
        assert rec[key] > 0, (key, rec[key])
    assert rec["assembly_fraction"] < 1.0
    assert rec["tension_min_N"] < rec["tension_max_N"]
    lo, hi = rec["tension_window_s"]
    assert 0.0 <= lo < hi <= t_end + 1e-9
    assert rec["mean_dt_s"] == pytest.approx(t_end / rec["steps"])


def test_quick_path_writes_json(tmp_path, capsys):
    """``--quick`` (P = 4, N = 10, ssp) shortened to 2 s writes every field, all positive."""
    out = tmp_path / "bench.json"
    assert bench_cable.main(["--quick", "--t-end", "2.0", "--json", str(out)]) == 0
    data = json.loads(out.read_text())
    assert data["case"]["t_end_s"] == 2.0
    assert data["environment"]["dolfinx"]
    (rec,) = data["records"]
    assert (rec["degree"], rec["elements"], rec["integrator"]) == (4, 10, "ssp")
    assert rec["dofs"] == 9 * 5 * 10
    assert rec["step_control"].startswith("CFL")
    check_record(rec, 2.0)
    assert "range kN" in capsys.readouterr().out


def test_implicit_case_fields():
    """A short fixed-step BDF case also times its Jacobian assembly."""
    result = bench_cable.run(degrees=(2,), elements=(5,), integrators=("bdf",), t_end=0.5)
    (rec,) = result["records"]
    check_record(rec, 0.5)
    assert rec["integrator"] == "bdf"
    assert rec["steps"] == 50  # fixed dt = 0.01 s
    assert rec["matrix_assembly_calls"] > 0
    assert rec["matrix_assembly_time_s"] > 0
