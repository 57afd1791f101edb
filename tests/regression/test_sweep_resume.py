"""A sweep killed with points done and points in flight resumes: done points are skipped
(their files untouched), points in flight are run again (from their checkpoint) to the end."""

import json
import os
import signal
import subprocess
import sys
import time
from pathlib import Path

import h5py

from fem_mooring import checkpoint
from fem_mooring.sweep import is_complete
from tests.helpers import CASES, ROOT

SHORT = ("0.3", "0.4")  # t_end [s] of the points that complete before the kill
LONG = ("6", "7")  # t_end [s] of the points in flight at the kill
TIMEOUT = 240.0  # [s] wall


def _cmd(out: Path) -> list[str]:
    return [
        sys.executable,
        "-m",
        "fem_mooring",
        "sweep",
        str(CASES / "line2_cyclic.toml"),
        "--grid",
        "time.t_end=" + ",".join(SHORT + LONG),
        "--set",
        "output.flush_every=0.5",
        "--set",
        "output.checkpoint_every=0.5",
        "--workers",
        "2",
        "--out",
        str(out),
    ]


def _stamp(d: Path) -> dict:
    return {f.name: (f.stat().st_ino, f.stat().st_mtime_ns) for f in d.iterdir() if f.is_file()}


def _checkpoint_time(d: Path) -> float:
    try:
        with h5py.File(d / checkpoint.NAME, "r") as f:
            return float(f.attrs["time"])
    except (OSError, KeyError):
        return -1.0


def test_killed_sweep_skips_done_points_and_finishes_the_others(tmp_path):
    env = {**os.environ, "PYTHONPATH": str(ROOT)}
    p = subprocess.Popen(
        _cmd(tmp_path),
        env=env,
        stdout=subprocess.DEVNULL,
        stderr=subprocess.DEVNULL,
        start_new_session=True,  # the sweep and its worker processes: one process group
    )
    short = [tmp_path / f"t_end={v}" for v in SHORT]
    long = [tmp_path / f"t_end={v}" for v in LONG]
    deadline = time.monotonic() + TIMEOUT
    try:
        while not (
            all(is_complete(d) for d in short) and any(_checkpoint_time(d) > 0 for d in long)
        ):
            assert p.poll() is None, "the sweep ended before the kill"
            assert time.monotonic() < deadline, "no point in flight with a checkpoint in time"
            time.sleep(0.05)
    finally:
        os.killpg(p.pid, signal.SIGKILL)
        p.wait(timeout=30)
    assert not any(is_complete(d) for d in long), "a point in flight finished: lengthen LONG"
    stamps = {d.name: _stamp(d) for d in short}
    ckpt = {d.name: _checkpoint_time(d) for d in long}
    assert not (tmp_path / "envelope.csv").exists()

    r = subprocess.run(_cmd(tmp_path), capture_output=True, text=True, env=env, timeout=TIMEOUT)
    assert r.returncode == 0, r.stderr[-3000:]
    assert f"{len(SHORT)} already complete" in r.stderr
    for d in short:  # skipped: not recomputed, files untouched
        assert f"{d.name}: skipped (already complete)" in r.stderr
        assert _stamp(d) == stamps[d.name], d.name
    for d in long:  # redone, to the end
        assert is_complete(d), d.name
        s = json.loads((d / "summary.json").read_text())
        assert s["complete"] and s["t_end"] == float(d.name.split("=")[1])
        if ckpt[d.name] > 0:  # it had a checkpoint: it went on from there
            assert s["restarted_at"] == ckpt[d.name]
            assert "continued from its checkpoint" in r.stderr
        with h5py.File(d / "results.h5") as f:
            assert bool(f.attrs["complete"]) and f["time"][0] == 0.0
    rows = (tmp_path / "envelope.csv").read_text().splitlines()
    assert len(rows) == 1 + len(SHORT) + len(LONG)


def test_partial_or_edited_point_is_not_complete(tmp_path):
    """``is_complete`` wants a complete summary of the same scene and complete results."""
    d = tmp_path / "p"
    d.mkdir()
    (d / "summary.json").write_text(json.dumps({"complete": False, "status": "partial"}))
    assert not is_complete(d)
    (d / "summary.json").write_text(json.dumps({"complete": True, "scene_hash": "abc"}))
    assert not is_complete(d)  # no results.h5
    with h5py.File(d / "results.h5", "w") as f:
        f.attrs["complete"] = False
    assert not is_complete(d)
    with h5py.File(d / "results.h5", "w") as f:
        f.attrs["complete"] = True
    assert is_complete(d) and is_complete(d, "abc")
    assert not is_complete(d, "another scene")
    (d / "summary.json").write_text('{"complete": tr')  # torn by hand
    assert not is_complete(d)
