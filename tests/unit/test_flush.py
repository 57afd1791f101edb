"""Cadence of partial writes and checkpoints; atomic replacement of result files."""

import numpy as np
import pytest

from fem_mooring.flush import PeriodicWriter
from fem_mooring.output import _atomic


class Clock:
    def __init__(self):
        self.now = 0.0

    def __call__(self):
        return self.now


def _writer(clock=None, **kw):
    log = {"rec": [], "flush": [], "ckpt": [], "warn": []}
    w = PeriodicWriter(
        lambda t, x: log["rec"].append(t),
        lambda t: log["flush"].append(t),
        lambda t, x: log["ckpt"].append(t),
        clock=clock or Clock(),
        warn=log["warn"].append,
        **kw,
    )
    return w, log


def test_flushes_at_multiples_of_the_simulated_cadence():
    w, log = _writer(flush_every=1.0, flush_wall=0.0)
    for t in np.round(np.arange(0.0, 3.01, 0.25), 12):
        w(float(t), None)
    assert len(log["rec"]) == 13
    assert log["flush"] == [0.0, 1.0, 2.0, 3.0]
    assert log["ckpt"] == []  # checkpoints are off by default


def test_checkpoint_implies_a_flush_and_restarts_count_from_t0():
    w, log = _writer(flush_every=0.0, flush_wall=0.0, checkpoint_every=0.5, t0=1.2)
    for t in (1.2, 1.3, 1.5, 1.7, 2.0):
        w(t, None)
    assert log["ckpt"] == [1.2, 1.5, 2.0]
    assert log["flush"] == log["ckpt"]


def test_no_write_at_start_when_resuming():
    w, log = _writer(flush_every=1.0, flush_wall=0.0, t0=2.5, write_at_start=False)
    for t in (2.6, 2.9, 3.0, 3.5):
        w(t, None)
    assert log["flush"] == [3.0]


def test_wall_clock_cadence():
    clock = Clock()
    w, log = _writer(clock, flush_every=0.0, flush_wall=60.0)
    w(0.0, None)
    for t, wall in ((0.1, 30.0), (0.2, 59.0), (0.3, 61.0), (0.4, 100.0), (0.5, 121.5)):
        clock.now = wall
        w(t, None)
    assert log["flush"] == [0.0, 0.3, 0.5]


def test_a_due_write_waits_for_the_gap_since_the_last():
    """flush_every = 1 s simulated with a 1 s gap of wall time: the writes due at t = 1, 2
    come at the first outputs after the gap; a checkpoint does not wait."""
    clock = Clock()
    w, log = _writer(clock, flush_every=1.0, flush_wall=0.0, flush_gap=1.0)
    for t, wall in ((0.0, 0.0), (1.0, 0.4), (1.5, 0.9), (1.75, 1.2), (2.0, 1.5), (2.5, 2.3)):
        clock.now = wall
        w(t, None)
    assert log["flush"] == [0.0, 1.75, 2.5]
    w, log = _writer(clock, flush_every=1.0, flush_wall=0.0, flush_gap=1e9, checkpoint_every=1.0)
    for t in (0.0, 0.5, 1.0):
        w(t, None)
    assert log["ckpt"] == [0.0, 1.0] and log["flush"] == [0.0, 1.0]


def test_failed_write_is_reported_and_the_run_goes_on():
    def full_disk(t):
        raise OSError(28, "No space left on device")

    warns = []
    w = PeriodicWriter(lambda t, x: None, full_disk, flush_every=1.0, warn=warns.append)
    w(0.0, None)
    w(1.0, None)
    assert len(warns) == 2 and "No space left" in warns[0]


def test_interrupted_write_keeps_the_previous_file(tmp_path):
    f = tmp_path / "results.h5"
    _atomic(f, lambda tmp: tmp.write_text("old"))

    def torn(tmp):
        tmp.write_text("half of the new")
        raise KeyboardInterrupt

    with pytest.raises(KeyboardInterrupt):
        _atomic(f, torn, sync=True)
    assert f.read_text() == "old"
    assert [p.name for p in tmp_path.iterdir()] == ["results.h5"]  # no temporary left
