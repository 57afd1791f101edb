"""The scene → MoorDyn mapping of verification/peer_moordyn.py (no MoorDyn needed)."""

from __future__ import annotations

import math

import numpy as np
import pytest

from fem_mooring import scene as scene_mod
from tests.helpers import CASES
from verification import peer_moordyn as pm


def _sections(text: str) -> dict[str, list[str]]:
    out, key = {}, None
    for line in text.splitlines():
        if line.startswith("---"):
            key = line.strip("- ").strip()
            out[key] = []
        elif key:
            out[key].append(line)
    return {k: v[2:] if k not in ("OPTIONS",) else v for k, v in out.items()}


def test_leg_mapping(tmp_path):
    sc = scene_mod.load(CASES / "leg_D0_cyclic.toml")
    path, (pid, motion) = pm.input_file(sc, {"line1": 5, "line2": 10}, 2e-3, tmp_path, "RK2")
    sec = _sections(path.read_text())
    (body,) = sec["BODIES"]
    f = body.split()
    assert f[1] == "Free"
    # F is B + |z_B| above it; mass; rigid inertia less the Rod's lumped-node excess
    assert float(f[4]) == pytest.approx(-35.0 + 1.837)
    assert float(f[8]) == 2900.0
    rho, V, D = 1025.0, 8.4, 2.1
    A = math.pi * D**2 / 4
    h = V / A
    n = pm.ROD_SEGMENTS
    i_rot = 2900 * (3 * 1.05**2 + h**2) / 12 - rho * V * 0.61 * h**2 / (6 * n**2)
    assert float(f[10].split("|")[0]) == pytest.approx(i_rot, rel=1e-9)
    # no volume, drag or added mass on the body itself: the Rod carries them
    assert [float(f[11]), float(f[12]), float(f[13])] == [0.0, 0.0, 0.0]
    (rtype,) = sec["ROD TYPES"]
    d, w, cd, ca, cd_end, ca_end = (float(x) for x in rtype.split()[1:])
    assert (d, w, cd, ca) == (D, 0.0, 0.57, 0.61)
    # both ends together: Eq. 11's axial drag and a2 = rho V C_M2
    assert 2 * A * cd_end == pytest.approx(0.9 * A + 0.1 * D * h, rel=1e-9)
    assert 2 * ca_end * math.pi * D**3 / 12 == pytest.approx(0.5 * V, rel=1e-9)
    (rod,) = sec["RODS"]
    r = rod.split()
    assert r[2] == "Body1" and int(r[9]) == n
    np.testing.assert_allclose([float(x) for x in r[3:9]], [0, 0, -h / 2, 0, 0, h / 2])
    kinds = [p.split()[1] for p in sec["POINTS"]]
    assert kinds == ["Fixed", "Body1", "Coupled"]
    assert pid == 3
    np.testing.assert_allclose(motion(0.0)[0], [200.0, 0.0, -5.0])
    lines = [ln.split() for ln in sec["LINES"]]
    assert [(ln[2], ln[3], ln[5]) for ln in lines] == [("1", "2", "5"), ("2", "3", "10")]


def test_line_type_refers_to_nominal_diameter(tmp_path):
    """Drag and added mass of MoorDyn's volume-equivalent diameter equal ours on d_c."""
    sc = scene_mod.load(CASES / "leg_D0_cyclic.toml")
    spec = sc.lines[0]
    row, table = pm._line_type(spec, tmp_path, "t")
    f = row.split()
    d_v, cd, ca, cdax = float(f[1]), float(f[6]), float(f[7]), float(f[8])
    # buoyancy of the volume-equivalent diameter equals γ0 ρ/ρ_c
    assert math.pi * d_v**2 / 4 * 1362.0 == pytest.approx(4.9, rel=1e-7)
    assert cd * d_v == pytest.approx(1.0 * 0.08, rel=1e-7)
    assert cdax * d_v == pytest.approx(0.1 * 0.08, rel=1e-7)
    assert ca * d_v**2 == pytest.approx(1.0 * 0.08**2, rel=1e-7)
    assert float(f[4]) == 2380.0
    rows = (tmp_path / table).read_text().splitlines()[3:]
    assert len(rows) <= 30  # MoorDyn's limit
    eps, T = np.array([[float(x) for x in r.split()] for r in rows]).T
    np.testing.assert_allclose(T, spec.law.elastic(eps), rtol=1e-9)
    # linear interpolation of the table stays within 42 N of the law below 4 % strain (41.1 N)
    e = np.linspace(0.0, 0.04, 2001)
    assert np.max(np.abs(np.interp(e, eps, T) - spec.law.elastic(e))) < 42.0


def test_unmappable_model_is_refused(tmp_path):
    sc = scene_mod.load(CASES / "leg_D0_cyclic.toml", ["bodies.0.model=xyz"])
    with pytest.raises(ValueError, match="no MoorDyn equivalent"):
        pm.input_file(sc, {"line1": 5, "line2": 10}, 2e-3, tmp_path, "RK2")
