"""CFD reference studies (slow; docs/cfd.md): forced surge and steady towing of buoy D0.

Forced sinusoidal surge, A = 0.25 m, T = 5 s (KC = 0.75), fitted over the last 2 of 4
periods: C_M within 15 % of DNV's 0.61 (paper Table 3, D0^DNV) and converging under mesh
refinement. Steady towing at Re = 1.05e5: C_D of the finite cylinder in cross flow against
the published 0.65 (Wieselsberger's finite cylinders in White, Fluid Mechanics: 0.64 at
L/D = 1, 0.68 at L/D = 2, free ends, Re ~ 1e4-1e5, interpolated to h/D = 1.155), inside
the band of the mesh levels, with k-omega SST and with the paper's realizable k-epsilon.
``FEM_MOORING_CFD_STUDY`` keeps the runs in that folder (resumable) instead of tmp.
"""

from __future__ import annotations

import os
from pathlib import Path

import pytest

from buoy.geometry import D0
from fem_mooring.cfd import foam
from verification import cfd_study

pytestmark = [
    pytest.mark.slow,
    pytest.mark.skipif(not foam.available(), reason="OpenFOAM is not installed (make cfd)"),
]

#: Published drag coefficient of a free-ended circular cylinder in cross flow at h/D = 1.15.
C_D_PUBLISHED = 0.64 + (0.68 - 0.64) * (D0.height / D0.diameter - 1.0)


@pytest.fixture(scope="module")
def folder(tmp_path_factory) -> Path:
    env = os.environ.get("FEM_MOORING_CFD_STUDY")
    return Path(env) if env else tmp_path_factory.mktemp("cfd_study")


def test_forced_surge_on_the_coarse_mesh_recovers_the_dnv_added_mass(folder):
    s = cfd_study.surge("M1", folder / "surge_M1", progress=False)
    assert abs(s["fit"]["c_m"] - D0.c_m1) <= 0.15 * D0.c_m1
    assert s["fit"]["r2"] > 0.95


def test_the_added_mass_converges_under_mesh_refinement(folder):
    c = [
        cfd_study.surge(m, folder / f"surge_{m}", progress=False)["fit"]["c_m"]
        for m in ("M1", "M2", "M3")
    ]
    assert all(abs(x - D0.c_m1) <= 0.15 * D0.c_m1 for x in c)
    assert abs(c[2] - c[1]) < abs(c[1] - c[0])


@pytest.mark.parametrize("turbulence", ["kOmegaSST", "realizableKE"])
def test_steady_drag_band_of_the_meshes_holds_the_published_value(folder, turbulence):
    # the study's tow: U = 0.05 m/s, Re = U D / nu = 1.05e5; k-omega SST and the paper's
    # realizable k-epsilon (the folders of `cfd_study drag --turbulence`)
    tag = "" if turbulence == "kOmegaSST" else f"_{turbulence}"
    cds = [
        cfd_study.drag(m, folder / f"drag_{m}{tag}", turbulence=turbulence, progress=False)["c_d"]
        for m in ("M1", "M2")
    ]
    spread = abs(cds[1] - cds[0])
    assert min(cds) - spread <= C_D_PUBLISHED <= max(cds) + spread
