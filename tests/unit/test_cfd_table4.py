"""``verification.cfd_table4``: which runs it compares with the converged iteration, its
refusal of an unconverged one, and the ``ind`` inverse model it adds on CFD-like loads."""

import json

import numpy as np
import pytest

from verification import cfd_table4 as t4

KEYS = ("C_M1", "C_M2", "C_D1", "C_D2")


def _record(converged: bool = True) -> dict:
    first = dict(zip(KEYS, (0.68, 0.65, 0.85, 9.6), strict=True))
    last = dict(zip(KEYS, (0.683, 0.648, 0.851, 9.76), strict=True))
    return {
        "converged": converged,
        "iterations": 2,
        "coefficients": last,
        "rows": [{"coefficients_out": first}, {"coefficients_out": last}],
    }


def test_the_rows_are_the_converged_reference_and_the_compared_coefficients():
    from fem_mooring.cfd.iterate import dnv

    ind = dict(zip(KEYS, (0.7, 0.6, 0.9, 9.0), strict=True))
    fits = {"quad": {"coefficients": _record()["coefficients"]}, "ind": {"coefficients": ind}}
    rows = t4.rows(_record(), fits, "D0")
    assert list(rows)[0] == "reference"
    assert rows["reference"] == ("quad", _record()["coefficients"])
    assert rows["quad DNV"] == ("quad", dnv("D0")) and rows["ind DNV"] == ("ind", dnv("D0"))
    assert rows["quad, first iteration"] == ("quad", _record()["rows"][0]["coefficients_out"])
    assert rows["ind, inverse model on the last CFD loads"] == ("ind", ind)
    assert rows["quad, paper Table 3"][1] == dict(zip(KEYS, (0.66, 0.57, 0.73, 6.5), strict=True))
    assert rows["ind, paper Table 3"][0] == "ind"
    assert len({t4.folder(n) for n in rows}) == len(rows)
    assert "quad, the iteration's start" not in rows  # begun from DNV's (unrecorded here)
    rec = _record()
    rec["rows"][0]["coefficients_in"] = dnv("D0")
    assert "quad, the iteration's start" not in t4.rows(rec, fits, "D0")
    start = dict(zip(KEYS, (0.7, 0.6, 0.8, 9.0), strict=True))
    rec["rows"][0]["coefficients_in"] = start  # begun with cfd iterate --start
    given = t4.rows(rec, fits, "D0")
    assert given["quad, the iteration's start"] == ("quad", start)
    assert len({t4.folder(n) for n in given}) == len(given) == len(rows) + 1
    assert t4.folder("quad, the iteration's start") == "quad_the_iterations_start"
    assert t4.folder("quad, paper Table 3") == "quad_paper_Table_3"  # the folders kept


def test_an_unconverged_or_missing_iteration_is_refused(tmp_path):
    with pytest.raises(SystemExit, match="no iterations.json"):
        t4.last_cfd(tmp_path)
    (tmp_path / "iterations.json").write_text(json.dumps(_record(converged=False)))
    with pytest.raises(SystemExit, match="has not converged"):
        t4.last_cfd(tmp_path)
    (tmp_path / "iterations.json").write_text(json.dumps(_record()))
    assert t4.last_cfd(tmp_path)[1] == 2


def test_the_ind_inverse_model_recovers_its_coefficients_from_cfd_like_loads(tmp_path):
    """Loads of the ind model with known C on a pitching, surging run, as OpenFOAM's forces
    object writes them (inertial, moment about the mesh origin): ``model="ind"`` recovers
    C, and the quad model does not."""
    from fem_mooring.cfd.inverse import identify_cfd
    from tests.helpers import cfd_like_loads

    c = np.array([0.65, 0.57, 0.69, 6.5])  # Table 3, D0 ind
    start = 10.0
    loads = cfd_like_loads(tmp_path, "ind", c, start)
    got = {
        m: np.array(
            [
                identify_cfd(tmp_path, loads, start=start, window=(5.0, 20.0), model=m)[
                    "coefficients"
                ][k]
                for k in KEYS
            ]
        )  # fmt: skip
        for m in ("ind", "quad")
    }
    assert np.allclose(got["ind"], c, rtol=1e-6)
    assert not np.allclose(got["quad"], c, rtol=1e-3)


def test_a_buoy_the_legs_do_not_run_is_refused(tmp_path):
    """--buoy D2 against the D0 scene, or against legs of D0, ends in one message."""
    import h5py

    from buoy.geometry import D0, D2

    leg = tmp_path / "it2" / "leg"
    leg.mkdir(parents=True)
    with h5py.File(leg / "results.h5", "w") as f:
        g = f.create_group("bodies/buoy")
        g.attrs["diameter"], g.attrs["height"] = D0.diameter, D0.height
    t4.check_buoy(tmp_path, 2, "D0", [])
    with pytest.raises(SystemExit, match="bodies.0.buoy='D2'"):
        t4.check_buoy(tmp_path, 2, "D2", [])
    with pytest.raises(SystemExit, match="give --buoy D0"):
        t4.check_buoy(tmp_path, 2, "D2", ["bodies.0.buoy='D2'"])
    with h5py.File(leg / "results.h5", "w") as f:
        g = f.create_group("bodies/buoy")
        g.attrs["diameter"], g.attrs["height"] = D2.diameter, D2.height
    t4.check_buoy(tmp_path, 2, "D2", ["bodies.0.buoy='D2'"])
