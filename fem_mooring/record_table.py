"""Rows of floats in one growing buffer: the storage of the recorder's time series.

A :class:`RecordTable` holds one row per output time, every recorded quantity a block of
columns of it (a name and a shape per row). :meth:`RecordTable.row` hands out the next
row to fill in place, so the compiled read-out of an output
(:mod:`fem_mooring.output_row`) writes its numbers straight into the table;
:meth:`RecordTable.commit` then counts the row. A row filled but not committed (an
interrupted output) is not part of the table, so every block always holds the same number
of samples. :meth:`RecordTable.block` is a view of a block over the committed rows.
"""

from __future__ import annotations

import math

import numpy as np


class RecordTable:
    """Committed rows of named column blocks.

    Args:
        blocks: per block, its name and its shape per row (a tuple of ints; ``()`` for
            one number), in column order.
        capacity: rows held before the buffer first grows (it doubles when full).
    """

    def __init__(self, blocks: dict[str, tuple[int, ...]], capacity: int = 256):
        self.shapes = {name: tuple(shape) for name, shape in blocks.items()}
        self.columns: dict[str, tuple[int, int]] = {}
        c = 0
        for name, shape in self.shapes.items():
            size = math.prod(shape)
            self.columns[name] = (c, c + size)
            c += size
        self.width = c
        self.n = 0
        self._buf = np.empty((max(1, capacity), self.width))

    def __len__(self) -> int:
        return self.n

    def row(self) -> np.ndarray:
        """The next row (width,), to fill in place; :meth:`commit` counts it."""
        if self.n == self._buf.shape[0]:
            grown = np.empty((2 * self._buf.shape[0], self.width))
            grown[: self.n] = self._buf[: self.n]
            self._buf = grown
        return self._buf[self.n]

    def commit(self) -> None:
        """Count the row :meth:`row` handed out."""
        self.n += 1

    def block(self, name: str, n: int | None = None) -> np.ndarray:
        """Block ``name`` over the first ``n`` committed rows (default all), shape
        (n, *shape): a view of the buffer (valid until the buffer next grows)."""
        n = self.n if n is None else min(n, self.n)
        a, z = self.columns[name]
        return self._buf[:n, a:z].reshape((n, *self.shapes[name]))

    def in_row(self, row: np.ndarray, name: str) -> np.ndarray:
        """Block ``name`` of one row (of :meth:`row`) in its shape, a view."""
        a, z = self.columns[name]
        return row[a:z].reshape(self.shapes[name])

    def fill(self, data: dict[str, np.ndarray]) -> None:
        """Replace the rows by ``data`` (per block, (n, *shape), the same n for all)."""
        n = len(next(iter(data.values()))) if data else 0
        self._buf = np.empty((max(1, n, self._buf.shape[0]), self.width))
        for name, a in data.items():
            s, e = self.columns[name]
            self._buf[:n, s:e] = np.asarray(a, float).reshape(n, e - s)
        self.n = n

    def trim(self, n: int) -> None:
        """Keep the first ``n`` rows."""
        self.n = max(0, min(n, self.n))
