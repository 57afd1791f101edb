"""The seed leg in regular waves (``cases/leg_D0_waves.toml``, fairlead held): a short run
completes, the waves move the line (in still water the held leg stays at its static state),
and the energy guard stands aside as it does for a current."""

from __future__ import annotations

import json
from pathlib import Path

import h5py
import numpy as np

from fem_mooring.energy import applicable
from fem_mooring.runner import prepare, run_scene
from fem_mooring.scene import load
from tests.helpers import CASES

#: 0.16 s of the 8 s wave, ramped in over 0.05 s: seconds of wall time.
SHORT = ["time.periods=0.02", "time.output_dt=0.01", "environment.waves.ramp_time=0.05"]


def test_leg_in_waves_runs(tmp_path: Path):
    sc = load(CASES / "leg_D0_waves.toml", SHORT)
    summary = run_scene(sc, tmp_path, log=lambda *a: None)
    assert json.loads((tmp_path / "summary.json").read_text())["complete"]
    with h5py.File(tmp_path / "results.h5", "r") as f:
        t = f["time"][()]
        T = f["lines/line2/tension_ends"][()]
    assert abs(t[-1] - 0.16) < 1e-9 and np.all(np.isfinite(T))
    still = load(CASES / "leg_D0_waves.toml", [*SHORT, "environment.waves.height=1e-9"])
    quiet = run_scene(still, tmp_path / "still", log=lambda *a: None)
    moved = summary["lines"]["line2"]["tension_range_end"]
    calm = quiet["lines"]["line2"]["tension_range_end"]
    assert moved > 1.0 and moved > 100 * calm  # [N]


def test_energy_guard_refuses_waves():
    prep = prepare(load(CASES / "leg_D0_waves.toml"))
    assert "waves" in applicable(prep.dynamic)
    assert applicable(prepare(load(CASES / "leg_D0_decay.toml")).dynamic) is None
