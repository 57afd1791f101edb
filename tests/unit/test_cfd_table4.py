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
    import h5py

    from buoy.geometry import D0
    from buoy.identify import InverseModel
    from buoy.quaternion import rotation_matrix
    from buoy.records import BuoyDescription
    from buoy.signal import differentiate
    from fem_mooring.cfd import results
    from fem_mooring.cfd.inverse import identify_cfd

    buoy = BuoyDescription.from_cylinder(D0)
    t = np.arange(0.0, 30.0 + 1e-9, 0.02)
    w = 2 * np.pi / 5.0
    states = np.zeros((len(t), 13))
    states[:, 0] = 20 + 1.4 * np.sin(w * t)
    states[:, 2] = -33 + 0.5 * np.sin(w * t + 0.4)
    theta = 0.2 + 0.4 * np.sin(w * t + 1.0)
    states[:, 3], states[:, 5] = np.cos(theta / 2), np.sin(theta / 2)
    states[:, 7] = 1.4 * w * np.cos(w * t)
    states[:, 9] = 0.5 * w * np.cos(w * t + 0.4)
    states[:, 11] = 0.4 * w * np.cos(w * t + 1.0)
    with h5py.File(tmp_path / "results.h5", "w") as f:
        f["time"] = t
        g = f.create_group("bodies/buoy")
        g["state"] = states
        for k, v in buoy.as_attrs().items():
            g.attrs[k] = v
    c = np.array([0.65, 0.57, 0.69, 6.5])  # Table 3, D0 ind
    inv = InverseModel(buoy, "ind", "kirchhoff", dofs=range(6))
    acc = differentiate(t, states[:, 7:13], "savgol")
    start = 10.0
    origin = states[np.argmin(np.abs(t - start)), :3]
    force, moment = np.zeros((len(t), 3)), np.zeros((len(t), 3))
    for n in range(len(t)):
        a6, d3 = inv.hydro_columns(states[n], acc[n])
        load = a6 @ c + d3
        rt = rotation_matrix(states[n, 3:7]).T
        force[n] = rt @ load[:3]
        moment[n] = rt @ load[3:] + np.cross(states[n, :3] - origin, force[n])
    keep = t >= start
    loads = results.Loads(t[keep] - start, force[keep], moment[keep], force[keep], 0 * force[keep])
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
