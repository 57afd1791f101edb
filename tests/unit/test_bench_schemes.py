"""verification/bench_schemes.py: every configuration is a valid scene whose PETSc options
PETSc reads, and the error table compares with the same-mesh reference."""

import pytest

from verification import bench_schemes as bs
from verification import bench_trade as bt

CONFIGS = [(label, dt) for label in bs.SCHEMES for dt in bs.STEPS[label]]


@pytest.mark.parametrize(("label", "dt"), CONFIGS)
def test_configurations_are_valid_scenes_and_options(label, dt):
    from fem_mooring.options_check import check_options
    from fem_mooring.scene import load

    ts, extra = bs.SCHEMES[label]
    sc = load(bt.SCENE, bt.overrides({**bs.MESH, "ts": ts, "dt": dt}, 5.0, extra))
    t = sc.time
    assert t.ts_type == ts and t.dt == dt
    check_options(  # raises on an unread option
        t.ts_type, t.dt, t.petsc, t.t_end, t.cfl, outputs=t.outputs, step_ratio=t.step_ratio
    )


def test_markdown_reports_errors_against_the_same_mesh_reference():
    ref = {q: 1.0 for q in bt.QUANTITIES}
    row = {q: 1.01 for q in bt.QUANTITIES}
    row.update(scheme="bdf2", dt=0.02, steps=10, cpu_time_s=1.0, wall_time_s=2.0, newton=None)
    row["error"] = {"same_mesh": bt.errors(row, ref)}
    text = bs.markdown({"references": {"same_mesh": ref}, "rows": [row]})
    assert "| bdf2 | 0.02 | 10 |" in text and "1.000%" in text
