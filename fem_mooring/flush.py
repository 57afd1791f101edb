"""Partial results and checkpoints at a cadence during a run.

:class:`PeriodicWriter` is the integrator's output callback: it records every output
time and, at the cadences of the scene's ``[output]`` table, rewrites the partial
``results.h5`` (``complete = false``) and the checkpoint.  Both are due at output times
only, so what they hold is always a prefix of the run's output series.
"""

from __future__ import annotations

import math
import sys
import time
from collections.abc import Callable

import numpy as np


def _next_multiple(t: float, every: float) -> float:
    """The first multiple of ``every`` [s] after ``t`` [s] (``inf`` when ``every`` is 0)."""
    if every <= 0:
        return math.inf
    return every * (math.floor(t / every + 1e-9) + 1)


class PeriodicWriter:
    """Output callback ``(t, x)`` that records and writes partial files at a cadence.

    Args:
        record: the recorder, called at every output time.
        write_partial: ``write_partial(t)`` writes the partial results at time t [s].
        write_checkpoint: ``write_checkpoint(t, x)`` writes a checkpoint (None: never).
        flush_every: simulated time between partial writes [s] (0: never).
        flush_wall: wall-clock time after which the next output also writes [s] (0: never).
        flush_gap: least wall-clock time between the last write and one that
            ``flush_every`` makes due [s]: a due write waits for the first output after
            the gap (0: none). Bounds the cost of the partial writes of a fast run.
        checkpoint_every: simulated time between checkpoints [s] (0: never).
        t0: the start time [s]; cadences count in multiples of the interval from t = 0.
        write_at_start: also write (and checkpoint, when enabled) at the first call.
        clock: wall clock [s] (``time.monotonic``).
        warn: where a failed write is reported; the run goes on.
    """

    def __init__(
        self,
        record: Callable[[float, np.ndarray], None],
        write_partial: Callable[[float], None],
        write_checkpoint: Callable[[float, np.ndarray], None] | None = None,
        *,
        flush_every: float = 10.0,
        flush_wall: float = 60.0,
        flush_gap: float = 0.0,
        checkpoint_every: float = 0.0,
        t0: float = 0.0,
        write_at_start: bool = True,
        clock: Callable[[], float] = time.monotonic,
        warn: Callable[[str], None] | None = None,
    ):
        self.record = record
        self.write_partial = write_partial
        self.write_checkpoint = write_checkpoint if checkpoint_every > 0 else None
        self.flush_every = flush_every
        self.flush_wall = flush_wall
        self.flush_gap = flush_gap
        self.checkpoint_every = checkpoint_every
        self.clock = clock
        self.warn = warn or (lambda msg: print(f"fem-mooring: warning: {msg}", file=sys.stderr))
        self.next_flush = _next_multiple(t0, flush_every)
        self.next_checkpoint = _next_multiple(t0, checkpoint_every)
        self.last_wall = clock()
        self.first = write_at_start
        self.flushes = 0
        self.checkpoints = 0

    def _due(self, t: float, target: float) -> bool:
        return t >= target - 1e-9 * max(1.0, abs(target))

    def __call__(self, t: float, x: np.ndarray) -> None:
        self.record(t, x)
        ckpt = self.write_checkpoint is not None and (
            self.first or self._due(t, self.next_checkpoint)
        )
        since = self.clock() - self.last_wall
        wall = self.flush_wall > 0 and since >= self.flush_wall
        cadence = self._due(t, self.next_flush) and since >= self.flush_gap
        if ckpt or wall or self.first or cadence:
            self._safely(self.write_partial, t)
            self.flushes += 1
            self.last_wall = self.clock()
            self.next_flush = _next_multiple(t, self.flush_every)
        if ckpt:
            self._safely(self.write_checkpoint, t, x)
            self.checkpoints += 1
            self.next_checkpoint = _next_multiple(t, self.checkpoint_every)
        self.first = False

    def _safely(self, fn, *args) -> None:
        """A full disk or a vanished directory must not end the run: report and go on."""
        try:
            fn(*args)
        except OSError as exc:
            self.warn(
                f"could not write {getattr(fn, '__name__', 'file')} at t = {args[0]:g} s: {exc}"
            )
