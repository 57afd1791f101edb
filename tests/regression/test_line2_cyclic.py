"""Regression: a short run of the default scene, summary pinned with named tolerances.

Stored numbers: tests/regression/data/line2_cyclic_10s.json, written by
``python -m tests.regression.test_line2_cyclic`` (rerun only after an intended change,
and say why in the commit).
"""

import json
from pathlib import Path

import numpy as np
import pytest

from fem_mooring.runner import run_scene
from fem_mooring.scene import load
from tests.helpers import CASES

DATA = Path(__file__).parent / "data" / "line2_cyclic_10s.json"
SETS = ["time.t_end=10.0", "time.output_dt=0.05"]

# named tolerances
TOL_STATIC_TENSION = 1e-6  # relative; the static solve converges to round-off
TOL_DYNAMIC_TENSION = 1e-4  # relative; explicit SSP-RK3, same dt sequence
TOL_STEPS = 0  # the CFL-controlled step sequence is deterministic


def summary_of(tmp: Path) -> dict:
    s = run_scene(load(CASES / "line2_cyclic.toml", SETS), tmp, log=lambda *a: None)
    ln = s["lines"]["line2"]
    return {
        "T0_start": ln["T0_start"],
        "T0_end": ln["T0_end"],
        "tension_range_end": ln["tension_range_end"],
        "tension_max": ln["tension_max"],
        "tension_min": ln["tension_min"],
        "steps": s["steps"],
        "dofs": s["dofs"],
    }


def test_line2_cyclic_summary(tmp_path):
    got = summary_of(tmp_path)
    ref = json.loads(DATA.read_text())
    assert got["dofs"] == ref["dofs"]
    assert abs(got["steps"] - ref["steps"]) <= TOL_STEPS
    for k in ("T0_start", "T0_end"):
        assert got[k] == pytest.approx(ref[k], rel=TOL_STATIC_TENSION), k
    for k in ("tension_range_end", "tension_max", "tension_min"):
        assert got[k] == pytest.approx(ref[k], rel=TOL_DYNAMIC_TENSION), k
    # outputs exist and are complete
    import h5py

    with h5py.File(tmp_path / "results.h5") as f:
        assert bool(f.attrs["complete"])
        assert np.isclose(f["time"][-1], 10.0)
        assert f["lines/line2/tension_ends"].attrs["units"] == "N"
    assert (tmp_path / "tensions.png").stat().st_size > 10_000


if __name__ == "__main__":
    import tempfile

    with tempfile.TemporaryDirectory() as d:
        DATA.parent.mkdir(exist_ok=True)
        DATA.write_text(json.dumps(summary_of(Path(d)), indent=2) + "\n")
        print(DATA.read_text())
