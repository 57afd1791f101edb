"""Unstable settings end in a diagnosis naming the cause (docs/stability.md)."""

import subprocess
import sys

import numpy as np
import pytest

from fem_mooring.errors import NumericalFailure, SceneError
from fem_mooring.guards import ENERGY_GROWTH_TOL
from fem_mooring.runner import build_system
from fem_mooring.scene import load
from fem_mooring.statics import StaticSolver
from fem_mooring.timestepping import Integrator
from tests.helpers import CASES, cli_env
from verification import extremes_cells as ec


def line2(*sets):
    sc = load(CASES / "line2_cyclic.toml", ["lines.line2.end.ramp_periods=0.2", *sets])
    s = build_system(sc)
    return s, StaticSolver(s).solve()


def run(s, x0, t_end, **kw):
    integ = Integrator(s, **kw)
    return integ, integ.run(x0, 0.0, np.linspace(0.0, t_end, 11)[1:])


def test_cfl_above_the_bound_is_refused_by_the_command():
    cmd = [
        sys.executable,
        "-m",
        "fem_mooring",
        "run",
        str(CASES / "line2_cyclic.toml"),
        "--set",
        "time.cfl=1.5",
        "--out",
        "/nonexistent/never-written",
    ]
    p = subprocess.run(cmd, capture_output=True, text=True, env=cli_env())
    assert p.returncode == 2, p.stderr[-2000:]
    assert "Traceback" not in p.stderr
    assert "time.cfl" in p.stderr and "stability bound 1.2" in p.stderr
    assert "force_cfl" in p.stderr


def test_cfl_just_below_the_bound_is_accepted():
    s, x0 = line2()
    integ, x = run(s, x0, 0.5, cfl=1.15)
    assert np.all(np.isfinite(x)) and integ.balance.relative_growth <= ENERGY_GROWTH_TOL


def test_forced_unstable_cfl_is_stopped_by_the_energy_guard():
    s, x0 = line2()
    with pytest.raises(NumericalFailure) as err:
        run(s, x0, 2.0, cfl=1.5, force_cfl=True)
    msg = str(err.value)
    assert "energy grew" in msg and "line 'line2'" in msg
    assert "unstable" in msg and "CFL number 1.5" in msg and "bound 1.2" in msg


def test_non_finite_state_names_line_and_cfl():
    s, x0 = line2()
    with pytest.raises(NumericalFailure) as err:
        run(s, x0, 1.0, cfl=3.0, force_cfl=True, energy_guard=False)
    msg = str(err.value)
    assert "non-finite state" in msg and "line 'line2'" in msg
    assert "CFL number 3 above the stability bound 1.2" in msg


def test_fixed_explicit_step_above_the_bound_is_refused():
    s, x0 = line2()
    dt = 2.0 * s.stable_dt(1.0, x0)  # CFL 2 > 1.2
    with pytest.raises(NumericalFailure, match="fixed step .* CFL number 2"):
        run(s, x0, 0.1, dt=dt)


def drop(elements: int):
    """The slack line of the matrix dropped onto the seabed (c_b d/γ0 = 4.9e3 1/s)."""
    sc = ec.single_line(
        length=100.0,
        start=[0.0, 0.0, -80.0],
        end={"type": "fixed", "position": [80.0, 0.0, -80.0]},
        law={"law": "linear", "EA": ec.EA_ROPE},
        terms=["gravity", "seabed"],
        elements=elements,
        degree=2,
        statics=False,
    )(8.0)
    s = build_system(sc)
    return s, ec.straight_slack(s)


def test_seabed_damper_limits_the_explicit_step():
    """N = 4: the CFL step (2.3 ms) exceeds the damper's limit (1.05 ms for SSP-RK3 with four
    stages); without the limit the state became non-finite at t = 5.1 s.  The step follows
    the damper and the drop completes with a finite state.  (This coarse line is stopped by
    the energy guard at 1.7 s and by the front guard at 2.4 s, before contact: both are off
    here, the subject is the step limit.)"""
    s, x0 = drop(4)
    assert s.stable_dt(0.5, x0) > 2e-3
    integ, x = run(s, x0, 8.0, cfl=0.5, energy_guard=False, resolution_guard=False)
    assert np.all(np.isfinite(x))
    assert np.min(x.reshape(-1, 9)[:, 2]) < -89.9  # it reached the seabed


def test_fixed_step_above_the_seabed_limit_is_refused():
    s, x0 = drop(4)
    with pytest.raises(NumericalFailure, match="stiff local forces"):
        run(s, x0, 0.1, dt=2e-3)


def test_lost_newton_convergence_is_named():
    """BDF of order 4 is not A-stable: its DG modes near the imaginary axis grow until
    Newton fails (measured: at t = 5.7 s with Δt = 0.1 s)."""
    s, x0 = line2("lines.line2.end.ramp_periods=1.0")
    with pytest.raises(NumericalFailure) as err:
        run(s, x0, 10.0, ts_type="bdf", dt=0.1, options={"ts_bdf_order": 4})
    msg = str(err.value)
    assert "DIVERGED_NONLINEAR_SOLVE" in msg and "Newton lost convergence" in msg


def test_scene_force_cfl_must_be_boolean():
    with pytest.raises(SceneError, match="time.force_cfl"):
        load(CASES / "line2_cyclic.toml", ["time.force_cfl=1"])


def test_energy_guard_is_quiet_at_the_start_of_a_pretensioned_leg():
    """The seed leg from its statics has almost no motion energy in its first steps; the
    discrete balance's O(1e-8) mismatch there must not read as growth (it did with a
    scale floor of 1e-9 of the strain energy: stopped at t = 0.014 s)."""
    from fem_mooring import guards
    from fem_mooring.runner import initial_state, prepare
    from fem_mooring.scene import load
    from verification import bench_trade as bt

    cfg = {"degree": 2, "n1": 3, "n2": 5, "ts": "ssp", "cfl": 0.5}
    sc = load(bt.SCENE, bt.overrides(cfg, 5.0))
    prep = prepare(sc)
    x0 = initial_state(prep, log=lambda *a: None)
    prep.integ.run(x0, 0.0, np.linspace(0.01, 0.3, 30))
    b = prep.integ.balance
    assert b is not None and b.growth > 0.0
    assert b.relative_growth < guards.ENERGY_GROWTH_TOL
