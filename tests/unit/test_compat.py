"""The version-specific helpers of ``compat.py`` that need no mesh."""

from __future__ import annotations

import pytest
from petsc4py import PETSc

from fem_mooring import compat


def test_callback_exception_is_unwrapped():
    """petsc4py 3.22 wraps a callback's exception in PETSc.Error (``__cause__``)."""
    orig = KeyboardInterrupt("SIGTERM")
    wrapped = PETSc.Error(1)
    wrapped.__cause__ = orig
    assert compat.callback_exception(wrapped) is orig
    assert compat.callback_exception(PETSc.Error(1)) is None
    with pytest.raises(KeyboardInterrupt):
        with compat.petsc_callbacks():
            raise wrapped
    with pytest.raises(PETSc.Error):  # PETSc's own errors stay PETSc errors
        with compat.petsc_callbacks():
            raise PETSc.Error(1)


def test_renamed_options_are_aliased_only_after_3_22():
    opts = PETSc.Options("compat_test_")
    opts["ts_ssp_nstages"] = 4
    inserted: list[str] = []
    try:
        compat.alias_petsc_options(opts, inserted)
        if compat.PETSC_VERSION[:2] <= (3, 22):
            assert inserted == [] and not opts.hasName("ts_ssp_num_stages")
        else:
            assert inserted == ["ts_ssp_num_stages"]
            assert opts.getString("ts_ssp_num_stages") == "4"
    finally:
        for k in ["ts_ssp_nstages", *inserted]:
            opts.delValue(k)
