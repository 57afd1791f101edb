"""The seed leg with its output times from the Rosenbrock-W interpolant
(``time.outputs = "interpolate"``): the steps are those of a run that lands on every
output, and the outputs between the steps lie on the scheme's interpolant."""

from pathlib import Path

import h5py
import numpy as np

from fem_mooring import scene as scene_mod
from fem_mooring.runner import run_scene

SCENE = Path(__file__).resolve().parents[2] / "cases" / "leg_D0_cyclic.toml"
BASE = [
    "discretisation.degree=2",
    "lines.line1.elements=2",
    "lines.line2.elements=3",
    "time.periods=0.4",
    "time.ts_type='rosw'",
    "time.petsc.ts_rosw_type='ra34pw2'",
    "time.dt=0.02",
]


def _series(out: Path) -> dict[str, np.ndarray]:
    with h5py.File(out / "results.h5") as f:
        body = next(iter(f["bodies"].values()))
        line = f["lines"][sorted(f["lines"])[-1]]
        return {
            "time": f["time"][:],
            "state": body["state"][:],
            "tension": line["tension_ends"][:],
            "position": line["position"][:],
        }


def _run(tmp: Path, name: str, sets: list[str]) -> dict[str, np.ndarray]:
    sc = scene_mod.load(SCENE, BASE + sets)
    summary = run_scene(sc, tmp / name, log=lambda *a: None)
    assert summary["complete"]
    return {**_series(tmp / name), "steps": summary["steps"]}


def test_interpolated_outputs_keep_the_steps_and_fill_between_them(tmp_path):
    every = _run(tmp_path, "steps", ["time.output_dt=0.02"])
    dense = _run(tmp_path, "dense", ["time.output_dt=0.01", "time.outputs='interpolate'"])
    assert dense["steps"] == every["steps"] == 100  # no step shortened to an output
    assert len(dense["time"]) == 2 * len(every["time"]) - 1
    np.testing.assert_allclose(dense["time"][::2], every["time"], atol=1e-12)
    for key in ("state", "position"):  # on the step ends: the same steps' states
        np.testing.assert_allclose(dense[key][::2], every[key], rtol=0, atol=1e-9)
    # the tension there: the same state, its rate from the interpolant instead of the
    # last stage's (the rate term ξ ε̇ of the law)
    scale = np.max(np.abs(every["tension"]))
    assert np.max(np.abs(dense["tension"][::2] - every["tension"])) < 0.01 * scale
    # between the steps: within the range of the neighbouring step ends, smoothly
    mid, lo, hi = dense["state"][1::2, :3], dense["state"][:-1:2, :3], dense["state"][2::2, :3]
    chord = np.abs(hi - lo)
    assert np.all(np.abs(mid - 0.5 * (lo + hi)) <= 0.5 * chord + 1e-6)
