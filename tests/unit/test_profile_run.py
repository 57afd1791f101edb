"""verification/profile_run.py: the parts of a run add up to its stepping time."""

from verification import profile_run as pr


def test_parts_of_a_short_adaptive_run_add_up():
    cfg = {"degree": 2, "n1": 2, "n2": 3, "ts": "rosw", "dt": 0.01, "lag": 20, "adapt": 0.01}
    import verification.bench_trade as bt

    base = bt.overrides

    def short(c, period, extra=()):
        return [*base(c, period, extra), "time.periods=0.4"]

    bt.overrides = short
    try:
        res = pr.run_once(cfg, 5.0)
    finally:
        bt.overrides = base
    parts = res["parts_s"]
    assert set(pr.PARTS) <= set(parts)
    assert abs(sum(parts.values()) - res["stepping_cpu_s"]) < 1e-9
    assert all(v >= 0.0 for k, v in parts.items() if not k.startswith("rest"))
    assert res["outputs"] == 101  # t = 0 and every 20 ms of 2 s
    assert parts["coupled residuals"] > 0 and parts["recorder at the outputs"] > 0
    assert parts["interpolated output states"] > 0  # the adaptive rows interpolate
    text = pr.markdown({**res, "label": bt.label(cfg), "period": 5.0})
    assert "µs per output" in text and "τ̂_B" in text


def test_compare_runs_the_override_alongside(monkeypatch):
    """``--compare time.recombine=false``: two profiles, the second without recombined
    Jacobians (the short adaptive run changes its step, so the first has some)."""
    import verification.bench_trade as bt

    cfg = {"degree": 2, "n1": 2, "n2": 3, "ts": "rosw", "dt": 0.01, "lag": 20, "adapt": 0.01}
    base = bt.overrides
    monkeypatch.setattr(bt, "overrides", lambda c, p, e=(): [*base(c, p, e), "time.periods=0.4"])
    on, off = pr.profile(cfg, 5.0, 1, compare="time.recombine=false")
    assert on["jacobian_reshifts"] > 0 and off["jacobian_reshifts"] == 0
    assert off["label"].endswith("--set time.recombine=false")
