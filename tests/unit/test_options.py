"""PETSc options and time-step inputs are validated before anything runs; a run that makes
no progress stops with a diagnosis.

The command runs in-process (``cli.main``, ``check --no-build``: the validation that
``run`` and ``check`` both do first) except where the subject is the process itself.
"""

import math
import os
import subprocess
import sys

import numpy as np
import pytest

from fem_mooring import guards
from fem_mooring.errors import NumericalFailure, SceneError
from fem_mooring.timestepping import UNSUPPORTED_TYPES, Integrator
from tests.helpers import CASES, ROOT, run_cmd
from tests.unit.test_cli_fuzz import assert_option_refusal, run_main

SCENE = str(CASES / "line2_cyclic.toml")  # t_end = 50 s, ssp/rks3


def check(*args: str) -> tuple[int, str]:
    return run_main(["check", SCENE, "--no-build", *args])


def refusal(args, field: str, *words: str) -> str:
    """The one-line refusal of ``args``: exit 2, naming ``field`` and ``words``."""
    code, err = check(*args)
    assert code == 2, (args, err)
    assert_option_refusal(err)
    assert err.startswith(f"fem-mooring: error: {field}: "), err
    for w in words:
        assert w in err, (w, err)
    return err


def test_valid_options_pass():
    assert check("-ts_type", "bdf", "-ts_dt", "0.01", "-snes_rtol", "1e-8")[0] == 0
    assert check("-ts_type", "rk", "-ts_rk_type", "5dp", "-ts_monitor")[0] == 0
    assert check("--set", "time.petsc.ts_ssp_nstages=9")[0] == 0


def test_stage_count_petsc_rejects_only_at_a_step_is_named():
    """rks3 with 5 stages: PETSc refuses it in the first step (the stability function)."""
    refusal(["-ts_ssp_nstages", "5"], "-ts_ssp_nstages", "square number")
    refusal(["--set", "time.petsc.ts_ssp_nstages=5"], "time.petsc.ts_ssp_nstages", "'5'")
    refusal(["-ts_ssp_nstages", "0"], "-ts_ssp_nstages", "1 to 63")


@pytest.mark.parametrize("value", ["0", "-1", "nan", "-inf", "51"])
def test_step_outside_its_range_is_refused(value):
    refusal(["-ts_dt", value], "-ts_dt", "time step")
    refusal(["--set", f"time.petsc.ts_dt={value}"], "time.petsc.ts_dt", "time step")


def test_step_below_the_progress_floor_is_refused():
    floor = guards.MIN_STEP_FRACTION * 50.0
    refusal(["-ts_dt", repr(floor / 10)], "-ts_dt", f"{floor:.3g}")
    assert check("-ts_dt", repr(floor * 10))[0] == 0


def test_unknown_option_lists_close_matches_and_has_a_way_out():
    err = refusal(["-ts_tyoe", "bdf"], "-ts_tyoe", "unknown PETSc option", "-ts_type")
    assert "--allow-unused-options" in err
    refusal(["--set", 'time.petsc.ts_tyoe="bdf"'], "time.petsc.ts_tyoe", "ts_type")
    refusal(["-ts_type", "bdf", "-ts_ssp_nstages", "4"], "-ts_ssp_nstages", "ts_type ssp")
    code, err = check("--allow-unused-options", "-ts_tyoe", "bdf")
    assert code == 0
    assert err.startswith("fem-mooring: warning: -ts_tyoe: ") and "-ts_type" in err, err


@pytest.mark.parametrize("ts_type", sorted(UNSUPPORTED_TYPES))
def test_ts_types_that_cannot_run_are_refused_by_name(ts_type):
    """Some of these end PETSc with a segmentation fault at the first step."""
    refusal(["-ts_type", ts_type], "-ts_type", repr(ts_type))


def test_errors_only_a_step_finds_are_refused_before_the_run():
    """Adaptors PETSc cannot use, found by the trial steps on y' = -y."""
    refusal(["-ts_adapt_type", "history"], "PETSc options (-ts_adapt_type)", "History")
    refusal(["-ts_adapt_type", "cfl"], "PETSc options (-ts_adapt_type)", "CFL")
    refusal(["-ts_adapt_type", "foo"], "-ts_adapt_type", "'foo'")
    refusal(["-static_ksp_type", "foo"], "-static_ksp_type", "'foo'")


def test_options_do_not_leak_into_the_next_command():
    assert check("-ts_type", "foo")[0] == 2
    assert check()[0] == 0


def test_full_check_refuses_what_reached_the_stability_function():
    """The issue's case: ``check SCENE -ts_ssp_nstages 5`` built the system and crashed."""
    code, err = run_main(["check", SCENE, "-ts_ssp_nstages", "5"])
    assert code == 2, err
    assert err.startswith("fem-mooring: error: -ts_ssp_nstages: "), err


@pytest.mark.parametrize("value", ["0", "-1"])
def test_run_refuses_a_bad_step_before_the_statics_and_keeps_results(tmp_path, value):
    """``-ts_dt 0`` hung ``run`` at t = 0; ``-ts_dt -1`` failed with exit 3 after the statics."""
    out = tmp_path / "out"
    out.mkdir()
    (out / "summary.json").write_text('{"complete": true}')
    env = {**os.environ, "PYTHONPATH": str(ROOT)}
    p = subprocess.run(
        run_cmd("line2_cyclic.toml", "--out", str(out), "-ts_dt", value),
        capture_output=True,
        text=True,
        env=env,
        timeout=120,
    )
    assert p.returncode == 2, p.stderr[-2000:]
    assert_option_refusal(p.stderr)
    assert "statics" not in p.stdout
    assert (out / "summary.json").read_text() == '{"complete": true}'


# ------------------------------------------------------------------ no progress -------
class Collapsing:
    """y' = -y whose CFL step collapses to ``small`` after t = 0.01 s."""

    size, cable_size, degree, lines = 1, 0, 1, []

    def __init__(self, small: float):
        self.small, self.t = small, 0.0

    def new_vector(self):
        from petsc4py import PETSc

        return PETSc.Vec().createSeq(1, comm=PETSc.COMM_SELF)

    def stable_dt(self, cfl, x):
        return cfl * (1e-3 if self.t < 0.01 else self.small)

    def rhs(self, t, x, f):
        self.t = t
        f[:] = -x


def test_collapsing_step_stops_the_run_with_a_diagnosis():
    s = Collapsing(small=1e-14)
    integ = Integrator(s, ts_type="ssp", cfl=1.0, force_cfl=True, energy_guard=False,
                       resolution_guard=False)  # fmt: skip
    integ.ts.setMaxSteps(1000)  # without the guard: 1e14 steps; PETSc stops at 1000
    with pytest.raises(NumericalFailure, match="no progress at t = 0.01") as exc:
        integ.run(np.array([1.0]), 0.0, [1.0])
    assert "CFL control" in str(exc.value) and "floor" in str(exc.value)
    assert integ.steps < 100
    ok = Integrator(Collapsing(small=1e-6), ts_type="ssp", cfl=1.0, force_cfl=True,
                    energy_guard=False, resolution_guard=False)  # fmt: skip
    x = ok.run(np.array([1.0]), 0.0, [0.02])  # small steps above the floor: it goes on
    assert math.isclose(x[0], math.exp(-0.02), rel_tol=1e-6)


def test_steps_that_leave_the_time_unchanged_stop_the_run():
    g = guards.ProgressGuard(10.0, 0.0, "the fixed step")
    assert all(g.check_time(1e-3 * k) is None for k in range(1, 100))
    fails = [g.check_time(0.099) for _ in range(guards.STALL_STEPS)]
    assert fails[:-1] == [None] * (guards.STALL_STEPS - 1)
    assert "no progress at t = 0.099" in str(fails[-1])


def test_integrator_refuses_a_zero_step_itself():
    with pytest.raises(SceneError, match="time.dt"):
        Integrator(Collapsing(1e-3), ts_type="ssp", dt=0.0, energy_guard=False,
                   resolution_guard=False)  # fmt: skip


def test_version_names_the_libraries():
    import dolfinx
    import petsc4py

    import fem_mooring

    p = subprocess.run(
        [sys.executable, "-m", "fem_mooring", "--version"],
        capture_output=True,
        text=True,
        env={**os.environ, "PYTHONPATH": str(ROOT)},
        timeout=120,
    )
    assert p.returncode == 0, p.stderr
    assert f"fem-mooring {fem_mooring.__version__}" in p.stdout
    assert f"DOLFINx {dolfinx.__version__}" in p.stdout
    assert f"petsc4py {petsc4py.__version__}" in p.stdout and "PETSc 3." in p.stdout
