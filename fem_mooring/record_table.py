"""Rows of floats in fixed-size chunks: the storage of the recorder's time series.

A :class:`RecordTable` holds one row per output time, every recorded quantity a block of
columns of it (a name and a shape per row). :meth:`RecordTable.row` hands out the next
row to fill in place, so the compiled read-out of an output
(:mod:`fem_mooring.output_row`) writes its numbers straight into the table;
:meth:`RecordTable.commit` then counts the row. A row filled but not committed (an
interrupted output) is not part of the table, so every block always holds the same number
of samples. :meth:`RecordTable.block` gathers a block over the committed rows.

The rows live in chunks of about half a megabyte, not in one buffer that doubles: the
first writes into a freshly allocated buffer of tens of megabytes cost 17 µs per row on
the machine of docs/performance.md (against 0.6 µs in chunks), which made the recorder
of a 2 500-output run three times as costly as its read-out.
"""

from __future__ import annotations

import math

import numpy as np

#: bytes per chunk of rows (at least :data:`MIN_CHUNK_ROWS` rows)
CHUNK_BYTES = 2**19
MIN_CHUNK_ROWS = 16


class RecordTable:
    """Committed rows of named column blocks.

    Args:
        blocks: per block, its name and its shape per row (a tuple of ints; ``()`` for
            one number), in column order.
    """

    def __init__(self, blocks: dict[str, tuple[int, ...]]):
        self.shapes = {name: tuple(shape) for name, shape in blocks.items()}
        self.columns: dict[str, tuple[int, int]] = {}
        c = 0
        for name, shape in self.shapes.items():
            size = math.prod(shape)
            self.columns[name] = (c, c + size)
            c += size
        self.width = c
        self.chunk_rows = max(MIN_CHUNK_ROWS, CHUNK_BYTES // (8 * max(1, c)))
        self.n = 0
        self._chunks: list[np.ndarray] = []
        self._cache: dict[str, np.ndarray] = {}

    def __len__(self) -> int:
        return self.n

    def row(self) -> np.ndarray:
        """The next row (width,), to fill in place; :meth:`commit` counts it."""
        k, i = divmod(self.n, self.chunk_rows)
        if k == len(self._chunks):
            self._chunks.append(np.empty((self.chunk_rows, self.width)))
        return self._chunks[k][i]

    def commit(self) -> None:
        """Count the row :meth:`row` handed out."""
        self.n += 1
        self._cache.clear()

    def block(self, name: str, n: int | None = None) -> np.ndarray:
        """Block ``name`` over the first ``n`` committed rows (default all), shape
        (n, *shape), gathered from the chunks (an array of its own, reused until the next
        commit: do not write into it)."""
        n = self.n if n is None else max(0, min(n, self.n))
        out = self._cache.get(name)
        if out is None:
            a, z = self.columns[name]
            parts = [c[:, a:z] for c in self._chunks]
            whole = np.concatenate(parts) if parts else np.zeros((0, z - a))
            out = self._cache[name] = whole[: self.n].reshape((self.n, *self.shapes[name]))
        return out[:n]

    def in_row(self, row: np.ndarray, name: str) -> np.ndarray:
        """Block ``name`` of one row (of :meth:`row`) in its shape, a view."""
        a, z = self.columns[name]
        return row[a:z].reshape(self.shapes[name])

    def fill(self, data: dict[str, np.ndarray]) -> None:
        """Replace the rows by ``data`` (per block, (n, *shape), the same n for all)."""
        n = len(next(iter(data.values()))) if data else 0
        C = self.chunk_rows
        self._chunks = [np.empty((C, self.width)) for _ in range(-(-n // C))]
        for name, a in data.items():
            s, e = self.columns[name]
            a = np.asarray(a, float).reshape(n, e - s)
            for k, chunk in enumerate(self._chunks):
                part = a[k * C : (k + 1) * C]
                chunk[: len(part), s:e] = part
        self.n = n
        self._cache.clear()

    def trim(self, n: int) -> None:
        """Keep the first ``n`` rows."""
        self.n = max(0, min(n, self.n))
        self._cache.clear()
