"""A run killed at any moment leaves no results.h5, or a readable one: complete, or partial
and marked incomplete, never a torn file; summary.json never claims an unfinished run."""

import json
import os
import signal
import subprocess
import time
from pathlib import Path

import h5py
import numpy as np
import pytest

from fem_mooring import checkpoint
from tests.helpers import ROOT, run_cmd

FLUSH = 0.5  # [s] simulated time between partial writes
TIMEOUT = 120.0  # [s] wall: the run's first flushes take a few seconds


def _spawn(out: Path, *extra: str) -> subprocess.Popen:
    cmd = run_cmd(
        "line2_cyclic.toml",
        "--set",
        "time.t_end=60",
        "--set",
        f"output.flush_every={FLUSH}",
        "--set",
        "output.flush_gap=0",  # every write the simulated cadence makes due
        *extra,
        "--out",
        str(out),
    )
    env = {**os.environ, "PYTHONPATH": str(ROOT)}
    return subprocess.Popen(
        cmd,
        env=env,
        stdout=subprocess.DEVNULL,
        stderr=subprocess.PIPE,
        start_new_session=True,
        preexec_fn=_default_sigint,
    )


def _default_sigint() -> None:
    """A job started in the background by a shell inherits SIGINT ignored, and Python then
    leaves it ignored: give the child the default handler, as a terminal would."""
    signal.signal(signal.SIGINT, signal.SIG_DFL)


def _t_reached(path: Path) -> float:
    """The time a readable results.h5 reached, −inf while there is none."""
    try:
        with h5py.File(path, "r") as f:
            return float(f.attrs["t_reached"])
    except (OSError, KeyError):
        return -np.inf


def _kill(p: subprocess.Popen) -> None:
    os.killpg(p.pid, signal.SIGKILL)
    p.wait(timeout=30)
    p.stderr.close()


def check_killed_run(out: Path) -> float | None:
    """Assert what a killed run left; returns the time its results.h5 reached (None: none)."""
    summary = out / "summary.json"
    if summary.exists():  # readable, and never complete for a killed run
        s = json.loads(summary.read_text())
        assert s["complete"] is False and s["status"] == "partial"
    res = out / "results.h5"
    if not res.exists():
        return None
    with h5py.File(res, "r") as f:
        assert not bool(f.attrs["complete"])
        t = f["time"][()]
        assert t.size >= 1 and t[0] == 0.0
        assert np.all(np.diff(t) > 0)
        assert float(f.attrs["t_reached"]) == t[-1]
        for name in ("tension_ends", "position", "velocity", "strain"):
            d = f[f"lines/line2/{name}"][()]
            assert d.shape[0] == t.size and np.all(np.isfinite(d)), name
        return float(t[-1])


def test_killed_run_leaves_readable_partial_results(tmp_path):
    p = _spawn(tmp_path)
    deadline = time.monotonic() + TIMEOUT
    try:
        while _t_reached(tmp_path / "results.h5") < FLUSH:
            assert p.poll() is None, p.stderr.read().decode()[-2000:]
            assert time.monotonic() < deadline, "no partial flush in time"
            time.sleep(0.05)
    finally:
        _kill(p)
    t_end = check_killed_run(tmp_path)
    assert t_end is not None and t_end >= FLUSH
    assert t_end < 60.0


@pytest.mark.parametrize("delay", [0.3, 2.0, 3.0, 3.5, 4.0, 4.5])
def test_kill_at_any_moment_never_tears_a_file(tmp_path, delay):
    """A partial write at every output time (every 0.005 s, each one rewriting the whole
    growing series): after the first seconds the run spends most of its time writing, so
    a kill after an arbitrary delay mostly lands while a file is being written."""
    p = _spawn(tmp_path, "--set", "time.output_dt=0.005", "--set", "output.flush_every=0.005")
    time.sleep(delay)
    _kill(p)
    check_killed_run(tmp_path)


@pytest.mark.parametrize("sig", [signal.SIGINT, signal.SIGTERM], ids=["SIGINT", "SIGTERM"])
def test_stopped_run_keeps_results_to_the_last_output_and_resumes(tmp_path, sig):
    """Ctrl-C or SIGTERM: results and a checkpoint up to the last output time (not only the
    last periodic flush), exit 128 + N, one line on stderr; ``--resume`` then finishes."""
    # 20 s of simulated time: several seconds of stepping however fast the machine, so the
    # signal below comes while the run steps (4 s took 1 s of stepping here)
    extra = ["--set", "time.t_end=20", "--set", "output.flush_every=100"]
    extra += ["--set", "output.checkpoint_every=100"]
    p = _spawn(tmp_path, *extra)
    deadline = time.monotonic() + TIMEOUT
    while _t_reached(tmp_path / "results.h5") < 0:  # the flush at t = 0 after the statics
        assert p.poll() is None and time.monotonic() < deadline
        time.sleep(0.05)
    time.sleep(1.0)  # into the time stepping, long before the next periodic write
    p.send_signal(sig)
    _, err = p.communicate(timeout=60)
    err = err.decode()
    assert p.returncode == 128 + sig, err[-2000:]
    assert "Traceback" not in err
    assert [ln for ln in err.splitlines() if ln.startswith("fem-mooring:")] == [
        f"fem-mooring: stopped by {sig.name}; the results so far are kept (complete = false)"
    ]
    t = check_killed_run_interrupted(tmp_path)
    assert 0.0 < t < 20.0
    ck = checkpoint.read(tmp_path / checkpoint.NAME)
    assert ck.time == t
    env = {**os.environ, "PYTHONPATH": str(ROOT)}
    cmd = run_cmd("line2_cyclic.toml")
    cmd += ["--set", "time.t_end=60", "--set", f"output.flush_every={FLUSH}", *extra]
    r = subprocess.run(
        cmd + ["--out", str(tmp_path), "--resume"], capture_output=True, text=True, env=env
    )
    assert r.returncode == 0, r.stderr[-2000:]
    s = json.loads((tmp_path / "summary.json").read_text())
    assert s["complete"] and s["restarted_at"] == t and s["t_end"] == 20.0


def check_killed_run_interrupted(out: Path) -> float:
    """What a stopped run leaves: partial results saying why, up to the last output."""
    s = json.loads((out / "summary.json").read_text())
    assert s["complete"] is False and s["status"] == "interrupted"
    with h5py.File(out / "results.h5", "r") as f:
        assert not bool(f.attrs["complete"])
        t = f["time"][()]
        assert np.all(np.diff(t) > 0) and f.attrs["t_reached"] == t[-1]
        assert f.attrs["failure"] == f"interrupted at t = {t[-1]:g} s" == s["failure"]
        assert f["lines/line2/strain"].shape[0] == t.size
        return float(t[-1])
