"""A tiny OpenFOAM case, a handful of steps: mesh motion, restart, failure (docs/cfd.md).

Needs Debian's OpenFOAM (``apt-get install -y openfoam``, or ``make cfd``); skipped with
that reason where it is missing. About 2 500 cells, 0.2 s simulated.
"""

from __future__ import annotations

import json
import shutil
import subprocess
import sys

import numpy as np
import pytest

from fem_mooring.cfd import case, foam, results, run, trajectory
from fem_mooring.cfd.options import CaseOptions
from tests.helpers import cli_env

pytestmark = pytest.mark.skipif(
    not foam.available(), reason="OpenFOAM is not installed (apt-get install -y openfoam)"
)

END = 0.2


def _tilting_motion() -> trajectory.Trajectory:
    """Translation and rotation about all three axes, sampled every 0.05 s."""
    t = np.linspace(0.0, 0.4, 9)
    rot = [
        trajectory.axis_rotation(2, 0.8 * s)
        @ trajectory.axis_rotation(0, 0.3 * s)
        @ trajectory.axis_rotation(1, -0.5 * s)
        for s in t
    ]
    d = np.column_stack([0.5 * t, -0.2 * t, 0.1 * t])
    return trajectory.Trajectory(t, d, np.array(rot), np.eye(3))


@pytest.fixture(scope="module")
def tiny(tmp_path_factory):
    out = tmp_path_factory.mktemp("cfd") / "tiny"
    traj = _tilting_motion()
    opts = CaseOptions(mesh="tiny", amplitude=traj.amplitude, end_time=END, write_interval=0.1)
    case.write_case(out, opts, traj)
    cells = run.build_mesh(out, nice=10)
    run.solve(out, END, nice=10, progress=False)
    return out, traj, cells


def test_the_mesh_moves_exactly_as_the_table_says(tiny):
    out, traj, cells = tiny
    assert 1000 < cells < 10000
    p0 = results.read_points(out / "constant/polyMesh/points")
    for k, name in ((2, "0.1"), (4, "0.2")):
        moved = results.read_points(out / name / "polyMesh/points")
        expected = trajectory.transform_points(traj, k, p0)
        scale = np.abs(p0).max()
        assert np.abs(moved - expected).max() <= 10.0 ** (1 - trajectory.TABLE_DIGITS) * scale


def test_a_killed_run_resumes_from_the_latest_complete_time(tiny):
    out, _, _ = tiny
    before = results.read_loads(out)
    assert before.time[-1] == pytest.approx(END) and np.all(np.isfinite(before.force))
    # a kill during the write of t = 0.2: its points file cut short
    points = out / "0.2" / "polyMesh" / "points"
    points.write_text(points.read_text()[: points.stat().st_size // 2])
    assert run.drop_incomplete(out) == pytest.approx(0.1) and not (out / "0.2").exists()
    run.solve(out, END, nice=10, progress=False)
    after = results.read_loads(out)
    assert np.all(np.diff(after.time) > 0) and after.time[-1] == pytest.approx(END)
    assert (out / "postProcessing/forces/0.1").is_dir()
    scale = np.abs(before.force).max()
    assert np.abs(after.force[-1] - before.force[-1]).max() < 1e-6 * scale


def test_a_failed_tool_ends_in_one_message_with_its_log(tmp_path):
    args = ["--surge", "0.25,5", "--cycles", "1", "--mesh", "tiny", "--out", str(tmp_path / "c")]
    cmd = [sys.executable, "-m", "fem_mooring", "cfd"]
    r = subprocess.run([*cmd, "case", *args], capture_output=True, text=True, env=cli_env())
    assert r.returncode == 0, r.stderr
    (tmp_path / "c/system/blockMeshDict").write_text("FoamFile { version 2.0; }\nvertices (;\n")
    r = subprocess.run(
        [*cmd, "run", "--quiet", *args], capture_output=True, text=True, env=cli_env(), timeout=120
    )
    assert r.returncode == 3 and "Traceback" not in r.stderr
    assert r.stderr.startswith("fem-mooring: cfd: blockMesh failed (exit 1); last lines of ")
    assert "FOAM FATAL" in r.stderr
    assert not (tmp_path / "c/summary.json").exists()


def test_the_tools_find_their_project_directory():
    assert shutil.which("pimpleFoam") and (foam.project_dir() / "etc/controlDict").is_file()


def test_cfd_run_stopped_by_sigterm_resumes_with_the_same_command(tmp_path):
    import signal
    import time

    out = tmp_path / "c"
    cmd = [
        sys.executable,
        "-m",
        "fem_mooring",
        "cfd",
        "run",
        "--quiet",
        "--surge",
        "0.25,5",
        "--cycles",
        "0.6",
        "--mesh",
        "tiny",
        "--out",
        str(out),
    ]
    proc = subprocess.Popen(cmd, stderr=subprocess.PIPE, text=True, env=cli_env())
    log = out / "log.pimpleFoam"
    deadline = time.monotonic() + 120
    while time.monotonic() < deadline and proc.poll() is None:
        times = [
            float(x.split()[-1])
            for x in (log.read_text().splitlines() if log.exists() else [])
            if x.startswith("Time = ")
        ]
        if times and times[-1] > 1.0:
            break
        time.sleep(0.05)
    proc.send_signal(signal.SIGTERM)
    err = proc.communicate(timeout=60)[1]
    assert proc.returncode == 128 + signal.SIGTERM and "Traceback" not in err
    assert err.strip() == (
        "fem-mooring: stopped by SIGTERM; the same command resumes from the latest time written"
    )
    assert not (out / "summary.json").exists()
    stopped = run.drop_incomplete(out)
    assert 0 < stopped < 3.0
    r = subprocess.run(cmd, capture_output=True, text=True, env=cli_env(), timeout=300)
    assert r.returncode == 0, r.stderr
    assert log.read_text().count("Starting time loop") == 2  # one log, appended on resume
    assert json.loads((out / "cost.json").read_text())["pimpleFoam"]["wall_s"] > 0
    loads = results.read_loads(out)
    assert np.all(np.diff(loads.time) > 0) and loads.time[-1] == pytest.approx(3.0)
    assert (out / "postProcessing" / "forces" / f"{stopped:g}").is_dir()


def test_the_papers_realizable_k_epsilon_case_runs_and_resumes(tmp_path):
    """The paper's model (realizable k-epsilon, Spalding's continuous wall function): the
    tiny case runs 0.2 s to finite loads with OpenFOAM's realizableKE and its epsilon
    field, and a cut epsilon in the last write is dropped on resume."""
    out = tmp_path / "ke"
    traj = _tilting_motion()
    opts = CaseOptions(
        mesh="tiny",
        amplitude=traj.amplitude,
        end_time=END,
        write_interval=0.1,
        turbulence="realizableKE",
    )
    case.write_case(out, opts, traj)
    run.build_mesh(out, nice=10)
    run.solve(out, END, nice=10, progress=False)
    log = (out / "log.pimpleFoam").read_text()
    assert "realizableKE" in log and "Solving for epsilon" in log and "omega" not in log
    loads = results.read_loads(out)
    assert loads.time[-1] == pytest.approx(END) and np.all(np.isfinite(loads.force))
    assert np.abs(loads.force[-1]).max() > 0
    eps = out / "0.2" / "epsilon"
    eps.write_text(eps.read_text()[: eps.stat().st_size // 2])
    assert run.drop_incomplete(out) == pytest.approx(0.1) and not (out / "0.2").exists()
