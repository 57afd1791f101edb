"""The coupled mooring leg: pinned summary, invariances, energy across the joint, sweeps."""

import json
import os
import subprocess
import sys
from pathlib import Path

import numpy as np
import pytest

from fem_mooring.runner import run_scene
from fem_mooring.scene import load
from tests.helpers import CASES, ROOT

DATA = Path(__file__).parent / "data" / "leg_D0_cyclic_4s.json"
SHORT = ["time.periods=1", "lines.line2.end.period=4.0", "time.output_dt=0.02"]
PINNED = (
    "T0_B",
    "T0_C",
    "tension_range_B",
    "tension_range_C",
    "surge_amplitude",
    "heave_amplitude",
    "pitch_amplitude",
)
# named tolerances
TOL_STATIC = 1e-6  # coupled statics converge to 1e-6 of the net buoyancy
TOL_DYNAMIC = 1e-4  # same explicit step sequence, round-off only


def short_summary(tmp: Path, extra=()) -> dict:
    sc = load(CASES / "leg_D0_cyclic.toml", SHORT + list(extra))
    return run_scene(sc, tmp, log=lambda *a: None)


def test_leg_summary_pinned(tmp_path):
    """Regenerate with ``python -m tests.regression.test_leg`` after an intended change."""
    got = short_summary(tmp_path)
    ref = json.loads(DATA.read_text())
    assert got["dofs"] == ref["dofs"] and got["complete"]
    for k in ("T0_B", "T0_C"):
        assert got[k] == pytest.approx(ref[k], rel=TOL_STATIC), k
    for k in PINNED[2:]:
        assert got[k] == pytest.approx(ref[k], rel=TOL_DYNAMIC), k
    for k in (
        "tension_range_B",
        "tension_range_C",
        "surge_amplitude",
        "heave_amplitude",
        "pitch_amplitude",
        "phase_x",
        "slack_line1",
        "slack_line2",
        "steps",
        "wall_time_s",
        "stepping_time_s",
        "stepping_cpu_time_s",
    ):
        assert k in got
    assert (tmp_path / "leg.png").exists()


def test_static_pretension_matches_reference_layout(tmp_path):
    """Shared reference: massless-line pretension T1 ≈ 63.4 kN, T2 ≈ 22.0 kN; with the lines'
    weight and the nonlinear law the DG statics must land within a few per cent."""
    got = short_summary(tmp_path, ["time.periods=0.01"])
    assert got["T0_B"] == pytest.approx(63.4e3, rel=0.03)
    assert got["T0_C"] == pytest.approx(22.0e3, rel=0.03)


def _transformed(tmp, f, direction):
    """The leg with every point mapped by f (a rotation or mirror about the anchor's z)."""
    A, B, C = (np.array(p) for p in ([0.0, 0.0, -90.0], [20.0, 0.0, -35.0], [200.0, 0.0, -5.0]))

    def fmt(p, mapped=True):
        return "[" + ", ".join(f"{v:.12g}" for v in (f(p) if mapped else p)) + "]"

    return short_summary(
        tmp,
        [
            f"lines.line1.start.position={fmt(A)}",
            f"bodies.0.attachment_position={fmt(B)}",
            f'lines.line2.end={{type = "circle", center = {fmt(C)}, amplitude = 0.5, '
            f"period = 4.0, ramp_periods = 2.0, direction = {fmt(direction, False)}}}",
        ],
    )


def test_mirrored_and_rotated_leg_give_same_tensions(tmp_path):
    """Mirror x → −x (the y–z plane) and rotate by 90° about z: same tensions and motions."""
    base = short_summary(tmp_path / "a")
    mirror = _transformed(tmp_path / "m", lambda p: p * [-1, 1, 1], [-1.0, 0.0, 0.0])
    rot = _transformed(tmp_path / "r", lambda p: np.array([-p[1], p[0], p[2]]), [0.0, 1.0, 0.0])
    for other in (mirror, rot):
        for k in ("T0_B", "T0_C"):
            assert other[k] == pytest.approx(base[k], rel=TOL_STATIC), k
        for k in ("tension_range_B", "tension_range_C", "heave_amplitude", "pitch_amplitude"):
            assert other[k] == pytest.approx(base[k], rel=TOL_DYNAMIC), k


def test_reversed_line_direction_gives_same_tensions(tmp_path):
    base = short_summary(tmp_path / "a")
    rev = short_summary(
        tmp_path / "b",
        [
            'lines.line2.start={type = "circle", center = [200.0, 0.0, -5.0], amplitude = 0.5, '
            "period = 4.0, ramp_periods = 2.0}",
            'lines.line2.end={type = "body", body = "buoy", point = 0}',
            'analysis.points={B = "line1.end", C = "line2.start"}',
        ],
    )
    for k in ("T0_B", "T0_C"):
        assert rev[k] == pytest.approx(base[k], rel=1e-6), k
    for k in ("tension_range_B", "tension_range_C", "surge_amplitude"):
        assert rev[k] == pytest.approx(base[k], rel=1e-3), k


def _energy(sc, dyn, x):
    """Total mechanical energy [J] of the conservative leg (no drag, no damping)."""
    cab = dyn.cable
    X = x[: cab.size].reshape(-1, 9)
    E = 0.0
    for k, line in enumerate(cab.lines):
        nodes = cab.line_nodes[k].ravel()
        w = cab.node_weight[nodes]
        v, q, r = X[nodes, 3:6], X[nodes, 6:9], X[nodes, 0:3]
        eps = np.linalg.norm(q, axis=1) - 1.0
        c = line.spec.law.coefficients
        W = sum(ci * np.maximum(eps, 0) ** (i + 2) / (i + 2) for i, ci in enumerate(c))
        wgt = line.spec.gamma0 * 9.81 * (1 - 1025.0 / line.spec.density)
        E += np.sum(w * (0.5 * line.spec.gamma0 * np.sum(v * v, axis=1) + W + wgt * r[:, 2]))
    for i, b in enumerate(dyn.bodies):
        U = dyn.body_state(x, i)
        vb, om = U[7:10], U[10:13]  # body frame
        E += 0.5 * b.mass * vb @ vb + 0.5 * om @ b.inertia @ om
        E -= (b.rho * b.volume - b.mass) * b.gravity * U[2]
    return float(E)


def test_energy_bounded_across_the_joint():
    """Decay test with drag, added mass and damping off: E(t) never grows, decays only by
    the flux dissipation.  Measured (P = 4, SSP-RK3 at CFL 0.5, 20 s): E(t) ≤ E(0) at every
    output, loss 0.081 J = 5.6e-5 of the initial surge kinetic energy ½ m v_x² = 1450 J."""
    from fem_mooring.coupling import Attachment, CoupledStatics, CoupledSystem
    from fem_mooring.runner import (
        build_bodies,
        build_system,
        initial_coupled_state,
        set_initial_velocities,
    )
    from fem_mooring.statics import StaticSolver, initial_guess
    from fem_mooring.timestepping import Integrator

    sc = load(
        CASES / "leg_D0_decay.toml",
        [
            "bodies.0.model=none",
            "materials.polyester.damping=0.0",
            'lines.line1.terms=["tension", "gravity"]',
            'lines.line2.terms=["tension", "gravity"]',
            "time.t_end=20.0",
        ],
    )
    cab = build_system(sc)
    dyn = CoupledSystem(cab, build_bodies(sc), [Attachment(*a) for a in sc.attachments])
    x0 = initial_coupled_state(sc, dyn, initial_guess(cab))
    dyn.set_end_data(x0)
    x0 = CoupledStatics(dyn, StaticSolver(cab)).solve(x0)
    set_initial_velocities(sc, dyn, x0)
    energies = []
    Integrator(dyn, cfl=0.5).run(
        x0, 0.0, np.linspace(0, 20, 201)[1:], lambda t, x: energies.append(_energy(sc, dyn, x))
    )
    e = np.array(energies)
    kin0 = 0.5 * dyn.bodies[0].mass * 1.0  # the initial surge kinetic energy scale [J]
    assert np.all(e - e[0] <= 1e-6 * kin0)  # never grows beyond round-off of the scale
    assert 0.0 <= (e[0] - e[-1]) / kin0 < 1e-3


def test_sweep_resumes_and_records_failures(tmp_path):
    env = {**os.environ, "PYTHONPATH": str(ROOT)}
    cmd = [
        sys.executable,
        "-m",
        "fem_mooring",
        "sweep",
        str(CASES / "leg_D0_cyclic.toml"),
        "--grid",
        "lines.line2.end.period=2,3",
        "--grid",
        "time.cfl=0.5,5.0",
        "--set",
        "time.periods=0.5",
        "--workers",
        "2",
        "--out",
        str(tmp_path),
    ]
    p = subprocess.run(cmd, capture_output=True, text=True, env=env)
    assert p.returncode == 0, p.stderr[-3000:]
    rows = (tmp_path / "envelope.csv").read_text().splitlines()
    assert len(rows) == 5
    assert "front_warning_t" in rows[0].split(",")  # the front guard's warning, per point
    failed = [d for d in tmp_path.iterdir() if d.is_dir() and "cfl=5.0" in d.name]
    assert len(failed) == 2
    for d in failed:  # the CFL-violating points are recorded with their diagnosis
        s = json.loads((d / "summary.json").read_text())
        assert not s["complete"] and "CFL" in s["failure"]
    ok = tmp_path / "period=2_cfl=0.5" / "summary.json"
    stamp = ok.stat().st_mtime_ns
    p = subprocess.run(cmd, capture_output=True, text=True, env=env)
    assert "2 already complete" in p.stderr
    assert ok.stat().st_mtime_ns == stamp  # the complete point was not rerun


def test_sweep_under_mpi(tmp_path):
    """``mpiexec -n 2 python -m mpi4py.futures -m fem_mooring sweep ... --executor mpi``."""
    mpiexec = "/usr/bin/mpiexec"
    if not Path(mpiexec).exists():
        pytest.skip("mpiexec not installed")
    env = {
        **os.environ,
        "PYTHONPATH": str(ROOT),
        "OMPI_ALLOW_RUN_AS_ROOT": "1",
        "OMPI_ALLOW_RUN_AS_ROOT_CONFIRM": "1",
    }
    cmd = [
        mpiexec,
        "-n",
        "2",
        sys.executable,
        "-m",
        "mpi4py.futures",
        "-m",
        "fem_mooring",
        "sweep",
        str(CASES / "leg_D0_cyclic.toml"),
        "--grid",
        "lines.line2.end.period=2,3",
        "--set",
        "time.periods=0.25",
        "--executor",
        "mpi",
        "--out",
        str(tmp_path),
    ]
    p = subprocess.run(cmd, capture_output=True, text=True, env=env, timeout=300)
    assert p.returncode == 0, p.stderr[-3000:]
    rows = (tmp_path / "envelope.csv").read_text().splitlines()
    assert len(rows) == 3
    for d in ("period=2", "period=3"):
        assert json.loads((tmp_path / d / "summary.json").read_text())["complete"]


def test_bad_set_key_exits_2(tmp_path):
    cmd = [
        sys.executable,
        "-m",
        "fem_mooring",
        "run",
        str(CASES / "leg_D0_cyclic.toml"),
        "--set",
        "bodies.0.colour=red",
        "--out",
        str(tmp_path),
    ]
    p = subprocess.run(
        cmd, capture_output=True, text=True, env={**os.environ, "PYTHONPATH": str(ROOT)}
    )
    assert p.returncode == 2 and "bodies[0].colour" in p.stderr
    assert "Traceback" not in p.stderr


if __name__ == "__main__":
    import tempfile

    with tempfile.TemporaryDirectory() as d:
        s = short_summary(Path(d))
        DATA.write_text(json.dumps({k: s[k] for k in (*PINNED, "dofs")}, indent=2) + "\n")
        print(DATA.read_text())
