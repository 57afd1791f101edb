"""verification.forms_table: the envelope of two inertial forms side by side."""

import json
import math

from verification.forms_table import from_runs, from_table, markdown


def _run(root, buoy, tp, **s):
    d = root / f"buoy={buoy}_period={tp}"
    d.mkdir(parents=True)
    (d / "summary.json").write_text(json.dumps({"complete": True, **s}))


def test_runs_against_a_table(tmp_path):
    _run(tmp_path, "D0", 5, surge_amplitude=1.484, pitch_amplitude=math.radians(23.1),
         tension_range_B=36560.0, tension_range_C=45140.0)  # fmt: skip
    table = tmp_path / "t.md"
    table.write_text("| D0 | 5 | 1.529 | 0.410 | 22.9 | 84 | 21.0 | 45.1 | line 2 | 109 |\n")
    paper, kirchhoff = from_table(table), from_runs([tmp_path])
    assert paper[("D0", 5.0)] == {"eta_x": 1.529, "theta": 22.9, "tau_B": 21.0, "tau_C": 45.1}
    assert kirchhoff[("D0", 5.0)]["tau_B"] == 36.56
    row = markdown(paper, kirchhoff).splitlines()[-1]
    assert row.startswith("| D0 | 5 | 1.529 → 1.484 (-3 %)") and "21.0 → 36.6 (+74 %)" in row
