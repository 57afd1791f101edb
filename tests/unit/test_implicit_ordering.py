"""Implicit runs factor their Jacobian with RCM ordering unless the scene names another."""

import pytest

from tests.helpers import CASES

LEG = [
    "time.ts_type='bdf'",
    "time.dt=0.02",
    "lines.line1.elements=3",
    "lines.line2.elements=5",
    "discretisation.degree=2",
]


def _fill(extra: list[str]) -> tuple[int, int]:
    """(nonzeros of the LU factors, of the matrix) after one BDF step of the leg."""
    from fem_mooring.runner import initial_state, prepare
    from fem_mooring.scene import load

    prep = prepare(load(CASES / "leg_D0_cyclic.toml", LEG + extra))
    x0 = initial_state(prep, log=lambda *a: None)
    prep.integ.run(x0, 0.0, [0.02])
    pc = prep.integ.ts.getSNES().getKSP().getPC()
    return int(pc.getFactorMatrix().getInfo()["nz_used"]), int(prep.integ.J.getInfo()["nz_used"])


BLOCKS = ["time.jacobian_sparsity='blocks'"]
ND = ["time.petsc.pc_factor_mat_ordering_type='nd'"]


@pytest.mark.parametrize(("extra", "fills"), [(BLOCKS, False), (BLOCKS + ND, True)])
def test_default_lu_ordering_leaves_no_fill_in_the_blocks_sparsity(extra, fills):
    factor, matrix = _fill(extra)
    assert (factor > matrix) is fills, (factor, matrix)


def test_the_probed_sparsity_factors_smaller_than_the_blocks_and_rcm_than_nd():
    """With the stored entries those some state makes nonzero (the default), RCM fills a
    little but its factors are smaller than nested dissection's and than the blocks'
    matrix itself."""
    rcm, matrix = _fill([])
    nd, _ = _fill(ND)
    _, blocks = _fill(BLOCKS)
    assert matrix < rcm < nd
    assert rcm < 0.8 * blocks, (rcm, blocks)
