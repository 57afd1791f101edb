"""Checkpoint and restart: a restarted run reproduces the uninterrupted one to round-off.

The explicit default integrator takes Δt from the CFL condition on the current state and
shortens steps to land on output times; a restart from a checkpoint at an output time
must therefore give the same step sequence, the same final state X and the same series.
"""

import json
import os
import shutil
import signal
import subprocess
import time
from pathlib import Path

import h5py
import numpy as np
import pytest

from fem_mooring import checkpoint, runner
from fem_mooring.runner import run_scene
from fem_mooring.scene import load
from tests.helpers import CASES, ROOT, run_cmd

RTOL = 1e-12  # relative; the same step sequence gives the same numbers up to round-off

SCENES = {
    "cable": ("line2_cyclic.toml", ["time.t_end=3.0", "output.checkpoint_every=1.0"]),
    "leg": (
        "leg_D0_cyclic.toml",
        ["time.periods=0.5", "lines.line2.end.period=4.0", "output.checkpoint_every=0.5"],
    ),
}


def assert_same_results(a: Path, b: Path) -> None:
    """Every dataset of two results.h5 files agrees to RTOL of its largest value."""
    with h5py.File(a / "results.h5") as fa, h5py.File(b / "results.h5") as fb:
        assert bool(fa.attrs["complete"]) and bool(fb.attrs["complete"])
        names = []
        fa.visititems(lambda n, o: names.append(n) if isinstance(o, h5py.Dataset) else None)
        assert names
        for n in names:
            x, y = fa[n][()], fb[n][()]
            assert x.shape == y.shape, n
            np.testing.assert_allclose(y, x, rtol=RTOL, atol=RTOL * np.abs(x).max(), err_msg=n)


def final_state(d: Path) -> tuple[np.ndarray, float, int]:
    ck = checkpoint.read(d / checkpoint.NAME)
    return ck.state, ck.time, ck.steps


@pytest.mark.parametrize("name", list(SCENES))
def test_restart_reproduces_the_uninterrupted_run(tmp_path, monkeypatch, name):
    case, sets = SCENES[name]
    sc = load(CASES / case, sets)
    write = checkpoint.write
    mid = tmp_path / "mid.h5"

    def keep_first_mid_run_checkpoint(path, ck):
        write(path, ck)
        if 0.0 < ck.time < sc.time.t_end - 0.1 and not mid.exists():
            shutil.copy(path, mid)

    monkeypatch.setattr(checkpoint, "write", keep_first_mid_run_checkpoint)
    full = run_scene(sc, tmp_path / "full", log=lambda *a: None)
    monkeypatch.setattr(checkpoint, "write", write)
    t_mid = checkpoint.read(mid).time

    def no_statics(*a, **k):
        raise AssertionError("a restart must not solve the statics")

    monkeypatch.setattr(runner, "initial_state", no_statics)
    again = run_scene(sc, tmp_path / "again", log=lambda *a: None, restart=mid)
    assert again["restarted_at"] == t_mid and full["restarted_at"] is None
    assert (again["steps"], again["rhs_calls"]) == (full["steps"], full["rhs_calls"])
    x_full, t_full, n_full = final_state(tmp_path / "full")
    x_again, t_again, n_again = final_state(tmp_path / "again")
    assert t_full == t_again == pytest.approx(sc.time.t_end) and n_full == n_again
    np.testing.assert_allclose(x_again, x_full, rtol=RTOL, atol=RTOL * np.abs(x_full).max())
    assert_same_results(tmp_path / "full", tmp_path / "again")
    for line, s in full["lines"].items():
        for k, v in s.items():
            assert again["lines"][line][k] == pytest.approx(v, rel=RTOL), (line, k)


def _cmd(out: Path, *extra: str) -> list[str]:
    return run_cmd(
        "line2_cyclic.toml",
        "--set",
        "time.t_end=6.0",
        "--set",
        "output.checkpoint_every=0.5",
        "--out",
        str(out),
        *extra,
    )


ENV = {**os.environ, "PYTHONPATH": str(ROOT)}


def _checkpoint_time(path: Path) -> float:
    try:
        with h5py.File(path, "r") as f:
            return float(f.attrs["time"])
    except (OSError, KeyError):
        return -1.0


def test_killed_run_resumes_from_its_checkpoint(tmp_path):
    """``run`` killed after a checkpoint, then ``run --resume``: the uninterrupted results."""
    ref = subprocess.run(_cmd(tmp_path / "ref"), capture_output=True, text=True, env=ENV)
    assert ref.returncode == 0, ref.stderr[-2000:]
    out = tmp_path / "killed"
    p = subprocess.Popen(
        _cmd(out),
        env=ENV,
        stdout=subprocess.DEVNULL,
        stderr=subprocess.DEVNULL,
        start_new_session=True,
    )
    deadline = time.monotonic() + 120
    try:
        while _checkpoint_time(out / checkpoint.NAME) <= 0.0:
            assert p.poll() is None and time.monotonic() < deadline
            time.sleep(0.02)
    finally:
        os.killpg(p.pid, signal.SIGKILL)
        p.wait(timeout=30)
    t_kill = _checkpoint_time(out / checkpoint.NAME)
    assert 0.0 < t_kill < 6.0
    assert not json.loads((out / "summary.json").read_text())["complete"]
    r = subprocess.run(_cmd(out, "--resume"), capture_output=True, text=True, env=ENV)
    assert r.returncode == 0, r.stderr[-2000:]
    assert "statics skipped" in r.stdout
    s = json.loads((out / "summary.json").read_text())
    assert s["complete"] and s["restarted_at"] >= t_kill
    assert s["steps"] == json.loads((tmp_path / "ref" / "summary.json").read_text())["steps"]
    assert_same_results(tmp_path / "ref", out)
    np.testing.assert_allclose(
        final_state(out)[0], final_state(tmp_path / "ref")[0], rtol=RTOL, atol=RTOL * 1e3
    )


def test_checkpoint_of_another_scene_is_refused(tmp_path):
    base = ["--set", "time.t_end=1.0", "--set", "output.checkpoint_every=1.0"]
    r = subprocess.run(
        _cmd(tmp_path / "a")[:-2] + [*base, "--out", str(tmp_path / "a")],
        capture_output=True,
        text=True,
        env=ENV,
    )
    assert r.returncode == 0, r.stderr[-2000:]
    ck = tmp_path / "a" / checkpoint.NAME
    for extra in (["--set", "time.cfl=0.4"], ["--set", "lines.line2.length=182.0"]):
        cmd = _cmd(tmp_path / "b")[:-2] + [*base, *extra, "--out", str(tmp_path / "b")]
        p = subprocess.run(cmd + ["--restart", str(ck)], capture_output=True, text=True, env=ENV)
        assert p.returncode == 2, p.stderr[-2000:]
        assert "Traceback" not in p.stderr
        err = [ln for ln in p.stderr.splitlines() if ln.startswith("fem-mooring:")]
        assert err == [ln for ln in p.stderr.splitlines() if ln.strip()]
        assert len(err) == 1 and err[0].startswith("fem-mooring: error: --restart:")
        assert "different scene" in err[0]
    not_a_checkpoint = tmp_path / "a" / "results.h5"
    p = subprocess.run(
        _cmd(tmp_path / "c") + ["--restart", str(not_a_checkpoint)],
        capture_output=True,
        text=True,
        env=ENV,
    )
    assert p.returncode == 2 and "--restart" in p.stderr and "Traceback" not in p.stderr


def test_restart_of_a_run_with_interpolated_outputs(tmp_path, monkeypatch):
    """With ``time.outputs = "interpolate"`` a checkpoint holds the interpolated state at
    its output time: the restart steps on from there (its steps differ from the
    uninterrupted run's), keeps the series before it and follows the run after it within
    the scheme's error."""
    sets = [
        "time.periods=0.5",
        "discretisation.degree=2",
        "lines.line1.elements=2",
        "lines.line2.elements=3",
        "time.ts_type='rosw'",
        "time.petsc.ts_rosw_type='ra34pw2'",
        "time.dt=0.03",
        "time.output_dt=0.02",
        "time.outputs='interpolate'",
        "output.checkpoint_every=1.0",
    ]
    sc = load(CASES / "leg_D0_cyclic.toml", sets)
    write, mid = checkpoint.write, tmp_path / "mid.h5"

    def keep_first_mid_run_checkpoint(path, ck):
        write(path, ck)
        if 0.0 < ck.time < sc.time.t_end - 0.1 and not mid.exists():
            shutil.copy(path, mid)

    monkeypatch.setattr(checkpoint, "write", keep_first_mid_run_checkpoint)
    run_scene(sc, tmp_path / "full", log=lambda *a: None)
    monkeypatch.setattr(checkpoint, "write", write)
    t_mid = checkpoint.read(mid).time
    assert abs(t_mid / 0.03 - round(t_mid / 0.03)) > 1e-6  # an interpolated output time
    run_scene(sc, tmp_path / "again", log=lambda *a: None, restart=mid)
    with h5py.File(tmp_path / "full" / "results.h5") as fa:
        with h5py.File(tmp_path / "again" / "results.h5") as fb:
            assert bool(fb.attrs["complete"])
            t = fa["time"][()]
            np.testing.assert_allclose(fb["time"][()], t, atol=1e-12)
            a = next(iter(fa["bodies"].values()))["state"][()]
            b = next(iter(fb["bodies"].values()))["state"][()]
    before = t <= t_mid + 1e-12
    np.testing.assert_allclose(b[before], a[before], rtol=0, atol=1e-12)
    gap = np.max(np.abs(b[~before, :3] - a[~before, :3]))
    assert 0.0 < gap < 1e-3  # [m]: another step sequence, the same motion
