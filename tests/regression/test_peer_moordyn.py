"""fem_mooring and MoorDyn agree where their models agree: Line 2 alone (cable only).

Skipped when the optional peer is missing (``make peers`` installs it).  The full
side-by-side study is ``python -m verification.peer_study`` (docs/reproduction.md).
"""

from __future__ import annotations

import pytest

from fem_mooring import scene as scene_mod
from tests.helpers import CASES
from verification import peer_moordyn as pm

pytestmark = pytest.mark.skipif(not pm.available(), reason=pm.MISSING)

#: Two different discretisations of the same cable model: tension ranges within 3 %.
CABLE_AGREEMENT = 0.03


def test_cable_only_tension_ranges_agree(tmp_path):
    from fem_mooring.runner import run_scene

    sets = ["discretisation.degree=2", "lines.line2.elements=5"]
    sc = scene_mod.load(CASES / "line2_cyclic.toml", sets)
    ours = run_scene(sc, tmp_path, log=lambda *a: None)["lines"]["line2"]
    md = pm.summary(sc, pm.run(sc, segments={"line2": 20}, dt=1e-3))
    assert md["tension_range_B"] == pytest.approx(ours["tension_range_start"], rel=CABLE_AGREEMENT)
    assert md["tension_range_C"] == pytest.approx(ours["tension_range_end"], rel=CABLE_AGREEMENT)
