"""The recorder's storage (fem_mooring.record_table): rows of named blocks in one buffer."""

from __future__ import annotations

import numpy as np
import pytest

from fem_mooring.record_table import RecordTable


def _table(chunk_rows: int = 2) -> RecordTable:
    tab = RecordTable({"time": (), "v": (2, 3), "w": (4,)})
    assert tab.chunk_rows >= 16  # half a megabyte of rows, at least 16
    tab.chunk_rows = chunk_rows  # small chunks: the test crosses many of them
    return tab


def _fill_row(tab: RecordTable, i: int) -> None:
    row = tab.row()
    row[0] = i
    tab.in_row(row, "v")[:] = i + np.arange(6).reshape(2, 3)
    tab.in_row(row, "w")[:] = -i
    tab.commit()


def test_the_blocks_hold_their_rows_across_the_chunks():
    tab = _table(chunk_rows=2)
    assert tab.width == 1 + 6 + 4 and len(tab) == 0
    for i in range(9):  # 5 chunks of 2 rows
        _fill_row(tab, i)
        assert tab.block("time").tolist() == list(range(i + 1))
    assert len(tab) == 9
    assert tab.block("time").tolist() == list(range(9))
    v = tab.block("v")
    assert v.shape == (9, 2, 3)
    for i in range(9):
        assert np.array_equal(v[i], i + np.arange(6).reshape(2, 3))
    assert np.array_equal(tab.block("w", 3), -np.arange(3)[:, None] * np.ones((3, 4)))


def test_a_row_filled_but_not_committed_is_not_in_the_table():
    tab = _table()
    _fill_row(tab, 1)
    row = tab.row()
    row[:] = 99.0  # an output interrupted before its commit
    assert len(tab) == 1 and tab.block("time").tolist() == [1.0]
    _fill_row(tab, 2)  # the next output overwrites it
    assert tab.block("time").tolist() == [1.0, 2.0]
    assert not np.any(tab.block("v") == 99.0)


def test_fill_replaces_the_rows_and_trim_cuts_them():
    tab = _table()
    _fill_row(tab, 0)
    n = 5
    data = {
        "time": np.arange(n) * 0.1,
        "v": np.ones((n, 2, 3)),
        "w": np.zeros((n, 4)),
    }
    tab.fill(data)
    assert len(tab) == n and np.array_equal(tab.block("time"), data["time"])
    assert np.array_equal(tab.block("v"), data["v"])
    _fill_row(tab, 7)  # appends after the filled rows
    assert tab.block("time").tolist()[-1] == 7.0 and len(tab) == n + 1
    tab.trim(3)
    assert len(tab) == 3 and tab.block("v").shape == (3, 2, 3)
    assert tab.block("time").tolist() == [0.0, 0.1, 0.2]
    tab.trim(10)  # never longer than what it holds
    assert len(tab) == 3


def test_an_interrupted_output_leaves_the_recorder_as_it_was(monkeypatch):
    """An exception inside an output (e.g. a KeyboardInterrupt in the read-out) records
    nothing: every series keeps the same number of samples."""
    from tests.unit.test_diagnostics import _leg_recorder

    dyn, rec, x = _leg_recorder(True)
    rec(0.0, x)

    def interrupted(*a, **k):
        raise KeyboardInterrupt

    monkeypatch.setattr(rec._readout, "record_func", interrupted)
    with pytest.raises(KeyboardInterrupt):
        rec(0.1, x)
    rec.trim()
    arrays = rec.arrays()
    assert {len(a) for a in arrays.values()} == {1}
