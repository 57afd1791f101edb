"""Checkpoints of a run: ``checkpoint.h5``, and restarting from one.

A checkpoint holds what the time integration needs to continue exactly as an
uninterrupted run would: the monolithic TS state X (every line and body), the TS time, the
step number and the current step size, plus the output series recorded so far (so the
restarted run's results are the whole run's) and a hash of the scene.  It is written at an
output time, under a temporary name and renamed into place (``output._atomic``).

Restarting a one-step integrator (the default SSP-RK3, with Δt from the CFL condition
re-evaluated from the state at every step, or a fixed Δt) reproduces the uninterrupted
step sequence, hence its results to round-off.  A multistep method (``bdf``) restarts its
history at the checkpoint, as at t = 0.
"""

from __future__ import annotations

import hashlib
import json
from dataclasses import dataclass
from pathlib import Path

import numpy as np

from .errors import SceneError
from .output import Recorder, _atomic

FORMAT = 1
NAME = "checkpoint.h5"


def scene_hash(raw: dict) -> str:
    """SHA-256 of a scene's content (after ``--set`` overrides), without its ``[output]``
    table: cadences of files do not change the solution, everything else does."""
    data = {k: v for k, v in raw.items() if k != "output"}
    text = json.dumps(data, sort_keys=True, separators=(",", ":"), default=repr)
    return hashlib.sha256(text.encode()).hexdigest()


@dataclass
class Checkpoint:
    """The state of a run at an output time.

    Attributes:
        state: the TS state vector X.  time: TS time [s].  dt: current step size [s].
        steps: steps taken.  rhs_calls: right-hand-side evaluations so far.
        wall_time_s: wall time spent before the checkpoint [s].
        scene_hash: :func:`scene_hash` of the scene.  ts_type: the PETSc TS type.
        records: the output series (:meth:`fem_mooring.output.Recorder.arrays`).
        balance: the cable system's static balance R_s
            (:meth:`fem_mooring.system.CableSystem.set_balance`), or None.
    """

    state: np.ndarray
    time: float
    dt: float
    steps: int
    rhs_calls: int
    wall_time_s: float
    scene_hash: str
    ts_type: str
    records: dict
    balance: tuple | None = None


def write(path: Path, ck: Checkpoint) -> None:
    """Write a checkpoint atomically, synced to disk."""
    import h5py

    def do(tmp):
        with h5py.File(tmp, "w") as f:
            f.attrs["format"] = FORMAT
            for k in ("time", "dt", "steps", "rhs_calls", "wall_time_s", "scene_hash", "ts_type"):
                f.attrs[k] = getattr(ck, k)
            f.create_dataset("state", data=np.asarray(ck.state, float))
            g = f.create_group("records")
            for k, a in ck.records.items():
                g.create_dataset(k, data=a)
            for i, a in enumerate(ck.balance or ()):
                f.create_dataset(f"balance{i}", data=np.asarray(a, float))

    _atomic(Path(path), do, sync=True)


def read(path: Path) -> Checkpoint:
    """Read a checkpoint.

    Raises:
        SceneError: (field ``--restart``) when the file is missing or not a checkpoint.
    """
    import h5py

    path = Path(path)
    try:
        with h5py.File(path, "r") as f:
            if int(f.attrs.get("format", -1)) != FORMAT:
                raise SceneError("--restart", f"{path} is not a fem_mooring checkpoint")
            records: dict = {}
            f["records"].visititems(
                lambda name, obj: (
                    records.__setitem__(name, obj[()]) if isinstance(obj, h5py.Dataset) else None
                )
            )
            return Checkpoint(
                state=f["state"][()],
                time=float(f.attrs["time"]),
                dt=float(f.attrs["dt"]),
                steps=int(f.attrs["steps"]),
                rhs_calls=int(f.attrs["rhs_calls"]),
                wall_time_s=float(f.attrs["wall_time_s"]),
                scene_hash=str(f.attrs["scene_hash"]),
                ts_type=str(f.attrs["ts_type"]),
                records=records,
                balance=tuple(f[f"balance{i}"][()] for i in range(2) if f"balance{i}" in f) or None,
            )
    except (OSError, KeyError) as exc:
        raise SceneError("--restart", f"cannot read checkpoint {path} ({exc})") from None


def check(ck: Checkpoint, scene_raw: dict, size: int, ts_type: str, rec: Recorder) -> None:
    """Refuse a checkpoint of another scene or integrator; restore ``rec`` from it.

    Raises:
        SceneError: naming ``--restart`` (other scene, other state size, unreadable
            records) or ``time.ts_type`` (other integrator).
    """
    if ck.scene_hash != scene_hash(scene_raw):
        raise SceneError(
            "--restart",
            "the checkpoint is from a different scene (scene hash differs); restart with "
            "the scene and --set overrides of the checkpointed run",
        )
    if ck.state.shape != (size,):
        raise SceneError("--restart", f"state has {ck.state.size} values, the scene {size}")
    if ck.ts_type != ts_type:
        raise SceneError(
            "time.ts_type", f"the checkpoint was written by ts_type {ck.ts_type!r}, not {ts_type!r}"
        )
    try:
        rec.restore(ck.records)
    except (KeyError, ValueError) as exc:
        raise SceneError("--restart", f"records do not fit the scene ({exc})") from None
    if not len(rec) or abs(rec.times[-1] - ck.time) > 1e-9 * max(1.0, abs(ck.time)):
        raise SceneError("--restart", "records do not end at the checkpoint time")
