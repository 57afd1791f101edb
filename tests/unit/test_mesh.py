"""The shared interval mesh of all lines (fem_mooring.mesh)."""

import numpy as np
import pytest

from fem_mooring import compat
from fem_mooring.mesh import build_mesh


@pytest.mark.parametrize("lengths", [(57800.0, 180.6), (180.6, 57800.0), (3.0e5, 0.5, 70.0)])
def test_every_line_gets_all_its_cells_in_order(lengths):
    """A long line puts the next line's offset where a fixed 1e-12 tolerance is below the
    spacing of doubles: its last cell was lost (a fuzzed scene, 57.8 km + 181 m)."""
    elements = [5, 10, 3][: len(lengths)]
    domain, ctags, _, lines = build_mesh(lengths, elements)
    for lm, n, length in zip(lines, elements, lengths, strict=True):
        assert len(lm.cells) == n
        mids = [compat.cell_vertex_coordinates(domain, c).mean() for c in lm.cells]
        expected = lm.offset + (np.arange(n) + 0.5) * length / n
        np.testing.assert_allclose(mids, expected, rtol=1e-12, atol=1e-9 * lm.offset)
    assert sorted(ctags.values.tolist()) == sorted(
        k for k, n in enumerate(elements) for _ in range(n)
    )
