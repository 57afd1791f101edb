"""``verification.tolerance_sweep`` refuses what it cannot use, with exit code 2."""

import json

from verification import tolerance_sweep as ts


def test_missing_reference_or_period_or_bad_tolerances_exit_2(tmp_path, capsys):
    assert ts.main(["--reference", str(tmp_path / "none.json")]) == 2
    assert "no bench trade results" in capsys.readouterr().err
    ref = tmp_path / "t.json"
    ref.write_text(json.dumps({"results": [{"period": 4.0, "reference": {}}]}))
    assert ts.main(["--period", "5", "--reference", str(ref)]) == 2
    assert "no results at T_p = 5 s" in capsys.readouterr().err
    assert ts.main(["--period", "4", "--reference", str(ref), "--tols", "1e-3,x"]) == 2
    assert "--tols must be numbers" in capsys.readouterr().err
