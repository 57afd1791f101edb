"""Bookkeeping of the work-precision study (verification/bench_trade.py), synthetic rows."""

from __future__ import annotations

import pytest

from verification import bench_trade as bt


def _row(code, t, scale, self_err=None):
    ref = {
        "tension_range_B": 2e4,
        "tension_range_C": 4e4,
        "surge_amplitude": 1.5,
        "pitch_amplitude": 0.4,
    }
    r = {q: v * (1 + scale) for q, v in ref.items()}
    r.update(code=code, label=f"{code} {t}", wall_time_s=t, family=code)
    r["error"] = bt.errors(r, ref)
    if self_err is not None:
        own = {q: r[q] / (1 + self_err) for q in ref}
        r["error_self"] = bt.errors(r, own)
    return r


def test_errors_take_the_largest_relative_error():
    ref = {
        "tension_range_B": 10.0,
        "tension_range_C": 20.0,
        "surge_amplitude": 1.0,
        "pitch_amplitude": 2.0,
    }
    rec = {**ref, "tension_range_C": 21.0, "pitch_amplitude": 1.9}
    e = bt.errors(rec, ref)
    assert e["tension_range_C"] == pytest.approx(0.05)
    assert e["max"] == pytest.approx(0.05)


def test_targets_pick_the_cheapest_and_form_the_ratio():
    ours = [_row("fem", 100.0, 0.005), _row("fem", 50.0, 0.02), _row("fem", 300.0, 0.0005)]
    md = [_row("md", 1.0, 1.0, self_err=0.005), _row("md", 10.0, 1.0, self_err=0.0001)]
    t = bt.targets(ours, md)
    assert t["0.01"]["fem_mooring"]["wall_time_s"] == 100.0
    assert t["0.01"]["moordyn_vs_our_reference"] is None  # the model floor: never reached
    assert t["0.01"]["moordyn_vs_own_reference"]["wall_time_s"] == 1.0
    assert t["0.01"]["ratio_to_moordyn_own"] == pytest.approx(100.0)
    assert t["0.001"]["fem_mooring"]["wall_time_s"] == 300.0
    assert t["0.001"]["ratio_to_moordyn_own"] == pytest.approx(30.0)


def test_configuration_overrides_name_scene_fields():
    sets = bt.overrides({"degree": 3, "n1": 4, "n2": 8, "ts": "bdf", "dt": 0.01}, 4.0)
    assert "discretisation.degree=3" in sets
    assert "lines.line2.elements=8" in sets
    assert "time.dt=0.01" in sets and "lines.line2.end.period=4.0" in sets


def test_retry_configuration_sets_the_petsc_option():
    cfg = {"degree": 4, "n1": 3, "n2": 5, "ts": "bdf", "dt": 0.02, "retry": True}
    assert "time.petsc.ts_max_snes_failures=-1" in bt.overrides(cfg, 5.0)
    assert bt.label(cfg) == "P4 N3/5 bdf retry dt 0.02 s"
    plain = dict(cfg, retry=False)
    assert "time.petsc.ts_max_snes_failures=-1" not in bt.overrides(plain, 5.0)


def test_resume_runs_only_the_missing_configurations(monkeypatch):
    """A resumed study keeps the reference, the runs and MoorDyn's rows it has."""
    calls = []
    ref = {"tension_range_B": 2e4, "tension_range_C": 4e4, "surge_amplitude": 1.5}
    ref["pitch_amplitude"] = 0.4

    def fake(cfg, period, repeats, extra=()):
        calls.append(bt.label(cfg))
        return {**ref, "wall_time_s": 1.0, "times_s": [1.0]}

    monkeypatch.setattr(bt, "run_ours", fake)
    monkeypatch.setattr(bt, "run_moordyn", lambda *a, **k: {**ref, "wall_time_s": 0.1})
    a, b = ({"degree": d, "n1": 3, "n2": 5, "ts": "ssp", "cfl": 0.5} for d in (2, 4))
    plan = {"sets": [], "reference": a, "reference_check": b, "configs": [a]}
    plan.update(md_segments=(), md_fractions=(), md_reference={"segments": 5, "dt": 1e-3})
    first = bt.study(5.0, 1, plan, log=lambda *x: None)
    md_row = {**_row("md", 0.5, 0.1), "code": "moordyn"}
    first.update(moordyn=[md_row], moordyn_available=True)
    calls.clear()
    plan["configs"] = [a, b]
    again = bt.study(5.0, 1, plan, log=lambda *x: None, previous=first)
    assert calls == [bt.label(b)]  # no reference, no check, no repeat of a
    assert [r["label"] for r in again["fem_mooring"]] == [bt.label(a), bt.label(b)]
    assert again["moordyn"] == [md_row]


def test_rosenbrock_and_aided_bdf_rows_load_as_scenes():
    """The lag, ramp and Rosenbrock-W rows set fields the scene accepts, and their labels
    name what differs."""
    from fem_mooring import scene as scene_mod

    rows = [c for c in bt.CONFIGS if c["ts"] == "rosw" or c.get("lag", 1) > 1]
    assert {c["ts"] for c in rows} == {"rosw", "bdf"}
    for cfg in rows:
        sets = bt.overrides(cfg, 5.0)
        sc = scene_mod.load(bt.SCENE, sets)
        assert sc.time.ts_type == cfg["ts"] and sc.time.jacobian_lag == cfg["lag"]
        assert f"lag {cfg['lag']}" in bt.label(cfg)
        if cfg["ts"] == "rosw":
            assert sc.time.petsc["ts_rosw_type"] == bt.ROSW_TYPE
        if cfg.get("ramp"):
            assert sc.time.slack_ramp == cfg["ramp"] and "ramp" in bt.label(cfg)
        assert sc.time.slack_refresh is (cfg.get("slack") is not False)
        assert ("no slack refresh" in bt.label(cfg)) is (cfg.get("slack") is False)
        dt_max = float(sc.time.petsc["ts_adapt_dt_max"]) if cfg.get("adapt") else None
        assert dt_max in (None, cfg.get("dt_max", bt.ADAPT_DT_MAX))
        assert ("dt_max" in bt.label(cfg)) is ("dt_max" in cfg)
    assert any(c.get("slack") is False for c in rows)
    assert any("dt_max" in c for c in rows)
    assert len({bt.label(c) for c in bt.CONFIGS}) == len(bt.CONFIGS)
