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


def test_no_slack_refresh_reaches_the_runs_configuration(monkeypatch, tmp_path):
    """``--no-slack-refresh``: every run is the study's row without the slack refresh."""
    from verification import bench_trade as bt

    seen = []

    def fake(cfg, period, repeats):
        seen.append(dict(cfg))
        return {"failure": "not run"}

    monkeypatch.setattr(bt, "run_ours", fake)
    ref = tmp_path / "t.json"
    ref.write_text(json.dumps({"results": [{"period": 5.0, "reference": {}}]}))
    assert ts.main(["--reference", str(ref), "--tols", "1e-3,2e-3", "--no-slack-refresh"]) == 0
    assert [c.get("slack") for c in seen] == [False, False]
    assert all("time.slack_refresh=false" in bt.overrides(c, 5.0) for c in seen)
    seen.clear()
    assert ts.main(["--reference", str(ref), "--tols", "1e-3"]) == 0
    assert "slack" not in seen[0]
