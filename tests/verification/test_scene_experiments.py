"""Textbook experiments set up in scene files alone (cases/), against closed forms.

1. ``cases/plucked_string.toml``: a taut string released from a half-sine mode
   (``[lines.initial]``) oscillates at f = (n/2ℓ) sqrt(T/γ).
2. ``cases/axial_ramp.toml``: an end pulled along the line (``motion = "ramp"``) sends a
   strain front that reaches the fixed end after L/sqrt(EA/γ0).
3. A ``motion = "table"`` sampled from a circle motion reproduces the circle run, with an
   error that falls at the interpolant's order as the table spacing is halved.
4. The end tension components of a hanging line in equilibrium: equal horizontal parts at
   its two ends, vertical parts that differ by the submerged weight of the line.

Each run goes through :func:`fem_mooring.runner.run_scene` (the ``run`` command's code) and
is read back from its ``results.h5``.  The numbers quoted were measured with DOLFINx 0.5.2
and PETSc 3.18.
"""

from __future__ import annotations

import json
from pathlib import Path

import h5py
import numpy as np
import pytest
from helpers_analytic import zero_crossings

from fem_mooring.output import Recorder
from fem_mooring.runner import initial_state, prepare, run_scene
from fem_mooring.scene import load
from tests.helpers import CASES
from verification.analytic import axial_transit_time, taut_string_period


def run(case: str, sets: list[str], out: Path):
    """Run ``cases/<case>`` with overrides; (scene, time [s], line 0's datasets of
    results.h5 as arrays)."""
    sc = load(CASES / case, sets)
    run_scene(sc, out, log=lambda *a: None)
    with h5py.File(out / "results.h5", "r") as f:
        g = f[f"lines/{sc.lines[0].name}"]
        return sc, f["time"][()], {k: g[k][()] for k in g}


def simulate(case: str, sets: list[str]):
    """The run of ``cases/<case>`` without its files: the runner's statics, initial state
    and integrator, recorded at the output times; (scene, time [s], end tensions [N])."""
    sc = load(CASES / case, sets)
    prep = prepare(sc)
    rec = Recorder(prep.dynamic)
    x0 = initial_state(prep, log=lambda *a: None)
    n = int(round(sc.time.t_end / sc.time.output_dt))
    times = np.linspace(0.0, sc.time.t_end, n + 1)[1:]
    prep.integ.run(x0, 0.0, times, lambda t, x: rec(t, x))  # (an empty Recorder is falsy)
    return sc, np.asarray(rec.times), np.asarray(rec.tension[0])


def pretension(sc) -> tuple[float, float]:
    """(ε0 [-], T0 [N]) of the straight line between its end positions."""
    ln = sc.lines[0]
    chord = np.linalg.norm(np.asarray(ln.end.position) - np.asarray(ln.start.position))
    eps = chord / ln.length - 1.0
    return float(eps), float(ln.law.elastic(eps))


# --------------------------------------------------------------------------------------
# 1. plucked string
# --------------------------------------------------------------------------------------


@pytest.mark.parametrize("mode,sets", [(1, []), (2, ["time.t_end=7.3"])])
def test_plucked_string_period(tmp_path, mode, sets):
    """Transverse period of mode n within 0.2 % of 2 L sqrt(γ0 (1 + ε0)/T0)/n.

    The string of ``cases/plucked_string.toml`` (L = 10 m, ε0 = 0.1, T0 = 10 N, P = 4,
    N = 8) starts from the half-sine mode n of 1 cm.  The modal amplitude Σ y_i sin(nπ s_i/L)
    over the nodes of results.h5, sampled every 33 ms over 2.2 periods, gives the zero
    crossings (local cubics), fitted as t_k = t_0 + k T/2.  Measured relative error:
    −7.9e-6 (n = 1), see the test output for n = 2.
    """
    sets = [*sets, f"lines.0.initial.displacement.mode={mode}"]
    sc, t, g = run("plucked_string.toml", sets, tmp_path)
    L = sc.lines[0].length
    eps, T0 = pretension(sc)
    y = g["position"][:, :, 1]
    amp = y @ np.sin(mode * np.pi * g["s"] / L)
    assert np.max(np.abs(amp)) > 0.0
    crossings = zero_crossings(t, amp)
    assert len(crossings) == 4
    measured = 2.0 * np.polyfit(np.arange(len(crossings)), crossings, 1)[0]
    exact = taut_string_period(L, sc.lines[0].gamma0, T0, eps, mode=mode)
    print(
        f"mode {mode}: period {measured:.6f} s, exact {exact:.6f} s, "
        f"relative error {measured / exact - 1.0:.2e}"
    )
    assert abs(measured / exact - 1.0) < 2e-3


# --------------------------------------------------------------------------------------
# 2. axial ramp
# --------------------------------------------------------------------------------------


def test_axial_ramp_arrival(tmp_path):
    """Arrival of the axial front at the fixed end within 0.2 % of L/sqrt(EA/γ0).

    ``cases/axial_ramp.toml``: L = 10 m, EA = 100 N, γ0 = 1 kg/m (c = 10 m/s), ε0 = 0.1;
    the end at s = 0 is pulled along −x at V = |D|/τ = 0.02 m/s, its velocity rising as a
    cosine step over w = 0.2 s.  At the fixed end the tension rises by 2 γ0 c V (the
    reflected front), half of it at t = L/c + w/2.  The arrival is that half-rise time
    (output samples every 5 ms, linear between them) minus w/2.  A front travelling at the
    physical speed c (1 + ε0) would arrive 9 % early.  Measured: arrival/(L/c) − 1 =
    2.3e-4; the mean incident jump at s = 0 and the mean doubled one at s = L (after the
    front's dispersive tail of ±0.4 %) within 1e-3.
    """
    sc, t, g = run("axial_ramp.toml", [], tmp_path)
    ln = sc.lines[0]
    ramp = ln.start.motion
    EA = ln.law.coefficients[0]
    _, T0 = pretension(sc)
    c = np.sqrt(EA / ln.gamma0)
    V = np.linalg.norm(ramp.D) / ramp.duration
    jump = ln.gamma0 * c * V
    T = g["tension_ends"]
    rise_far, rise_near = T[:, 1] - T0, T[:, 0] - T0
    i = int(np.argmax(rise_far > jump))
    assert i > 0
    t_half = t[i - 1] + (jump - rise_far[i - 1]) * (t[i] - t[i - 1]) / (
        rise_far[i] - rise_far[i - 1]
    )
    arrival = t_half - ramp.t_start - 0.5 * ramp.smoothing
    exact = axial_transit_time(ln.length, EA, ln.gamma0)
    print(f"arrival {arrival:.6f} s, exact {exact:.6f} s, error {arrival / exact - 1:.2e}")
    assert abs(arrival / exact - 1.0) < 2e-3
    incident = (t > 0.5 * exact) & (t < 0.9 * exact)
    np.testing.assert_allclose(rise_near[incident].mean(), jump, rtol=1e-3)
    reflected = t > 1.5 * exact
    np.testing.assert_allclose(rise_far[reflected].mean(), 2.0 * jump, rtol=1e-3)


# --------------------------------------------------------------------------------------
# 3. a table motion sampled from a circle
# --------------------------------------------------------------------------------------

BASE = ["lines.0.elements=5", "time.t_end=3.0", "time.dt=0.01", "time.output_dt=0.01"]
CIRCLE = "{type='circle', center=[0.0, 0.0, 0.0], amplitude=0.05, period=2.0, ramp_periods=%g}"


def table_errors(tmp_path, interpolation: str, ramp_periods: float, spacings):
    """Max end-tension difference [N] of table runs against the circle run, per spacing.

    The end at s = 0 of ``cases/axial_ramp.toml`` moves on the circle (a = 5 cm, T_p = 2 s,
    x–z plane) instead of the ramp; each table samples that circle's motion object (its
    positions, and its velocities for ``hermite``) every Δ seconds into a CSV file.  Both
    runs use the same fixed step, so they differ only by the interpolation.
    """
    sc, _, ref = simulate("axial_ramp.toml", [*BASE, "lines.0.start=" + CIRCLE % ramp_periods])
    circle = sc.lines[0].start.motion
    errs = []
    for dt in spacings:
        ts = np.arange(0.0, 3.0 + 0.5 * dt, dt)
        rows = ["time,x,y,z,vx,vy,vz"]
        for tt in ts:
            r, v = circle(tt)
            rows.append(",".join(f"{c:.17g}" for c in (tt, *r, *v)))
        csv = tmp_path / f"circle_{dt:g}.csv"
        csv.write_text("\n".join(rows) + "\n")
        table = f"{{type='motion', motion='table', file='{csv}', interpolation='{interpolation}'}}"
        _, _, tension = simulate("axial_ramp.toml", [*BASE, "lines.0.start=" + table])
        errs.append(float(np.max(np.abs(tension - ref))))
    errs = np.array(errs)
    pairs = np.log2(errs[:-1] / errs[1:])
    order = np.polyfit(np.log(spacings), np.log(errs), 1)[0]
    print(
        f"{interpolation}, ramp_periods {ramp_periods}: errors {errs} N, "
        f"orders {pairs}, fitted {order:.2f}"
    )
    return errs, order


def test_hermite_table_reproduces_the_circle(tmp_path):
    """The circle scene itself (cosine ramp over one period): a ``hermite`` table of its
    positions and velocities at Δ = 0.2, 0.1, 0.05 s, knots on the ramp's end.  The tension
    at the moving end follows the end velocity (γ0 c v_b), whose error is O(Δ³).  Measured
    (N = 5, P = 4, Δt = 10 ms, 3 s): max end-tension errors 8.3e-3, 1.2e-3, 8.8e-5 N of a
    6 N tension range; fitted order 3.28 (pairwise 2.82, 3.74)."""
    errs, order = table_errors(tmp_path, "hermite", 1.0, (0.2, 0.1, 0.05))
    assert order > 2.7


def test_cubic_table_reproduces_a_smooth_circle(tmp_path):
    """A ``cubic`` (not-a-knot spline) table of positions only, of the circle without a
    ramp (a motion with no kink): the velocity error, hence the tension error, is O(Δ³).
    Measured: 5.6e-2, 8.4e-3, 8.1e-4 N; fitted order 3.05 (pairwise 2.74, 3.36).  (With
    the ramp, the circle's acceleration jumps at the ramp's end, which a C2 spline cannot
    follow: the error there falls only like Δ; docs/scenes.md.)"""
    errs, order = table_errors(tmp_path, "cubic", 0.0, (0.2, 0.1, 0.05))
    assert order > 2.7


# --------------------------------------------------------------------------------------
# 4. tension components of a hanging line
# --------------------------------------------------------------------------------------


def test_static_tension_components(tmp_path):
    """``cases/line2_cyclic.toml`` at its statics (gravity and buoyancy only act): with
    t = q/|q| along increasing s, equilibrium of the whole line gives T(L) t(L) − T(0) t(0)
    = w L ẑ, w = g γ0 (1 − ρ/ρ_c) the submerged weight per unstretched metre [N/m].  So the
    horizontal parts at the two ends agree and the vertical parts differ by w L (2.16 kN);
    results.h5 and summary.json carry the same numbers.  Measured (P = 4, N = 10): the
    horizontal parts agree to 1.2e-9 relative, ΔV/(w L) − 1 = −2.4e-9 (the static
    solver's tolerance)."""
    sc, t, g = run("line2_cyclic.toml", ["time.t_end=0.05", "time.output_dt=0.05"], tmp_path)
    ln, env = sc.lines[0], sc.environment
    w = env.g * ln.gamma0 * (1.0 - env.rho / ln.density)
    H, V, vec = (g[f"tension_{k}_ends"][0] for k in ("horizontal", "vertical", "vector"))
    np.testing.assert_allclose(np.linalg.norm(vec, axis=1), g["tension_ends"][0], rtol=1e-14)
    np.testing.assert_allclose(H[1], H[0], rtol=1e-6)
    np.testing.assert_allclose(V[1] - V[0], w * ln.length, rtol=1e-6)
    summary = json.loads((tmp_path / "summary.json").read_text())["lines"][ln.name]
    for i, end in enumerate(("start", "end")):
        assert summary[f"T0_{end}_horizontal"] == H[i] and summary[f"T0_{end}_vertical"] == V[i]
        assert summary[f"T0_{end}_vector"] == list(vec[i]) and summary[f"T0_{end}"] > 0.0
    print(
        f"H: {H} N, V: {V} N, dV/(wL) - 1 = {(V[1] - V[0]) / (w * ln.length) - 1:.2e}, "
        f"dH/H = {H[1] / H[0] - 1:.2e}"
    )
