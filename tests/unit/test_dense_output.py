"""Output times from the TS interpolant (``time.outputs = "interpolate"``) and the step
ladder of adaptive runs (``time.step_ratio``)."""

import math
from types import SimpleNamespace

import numpy as np
import pytest
from petsc4py import PETSc

from fem_mooring import scene as scene_mod
from fem_mooring.errors import SceneError
from fem_mooring.options_check import check_options
from fem_mooring.timestepping import Integrator

OMEGA = 2.0 * math.pi  # [rad/s]


class Oscillator:
    """x'' = −ω² x as (x, v), with the interface an Integrator needs; ``udot`` holds a
    rate as a cable system's does (what the interpolated outputs set)."""

    size = 2
    cable_size = 0
    degree = 1
    lines: list = []

    def __init__(self):
        self.udot = SimpleNamespace(x=SimpleNamespace(array=np.zeros(2)))

    def new_vector(self) -> PETSc.Vec:
        return PETSc.Vec().createSeq(2, comm=PETSc.COMM_SELF)

    def create_jacobian(self) -> PETSc.Mat:
        J = PETSc.Mat().createAIJ((2, 2), nnz=2, comm=PETSc.COMM_SELF)
        J.setUp()
        return J

    def stable_dt(self, cfl, x) -> float:
        return float(cfl)

    def rhs(self, t, x, f) -> None:
        f[0], f[1] = x[1], -(OMEGA**2) * x[0]

    def ifunction(self, t, x, xdot, f) -> None:
        f[0] = xdot[0] - x[1]
        f[1] = xdot[1] + OMEGA**2 * x[0]

    def ijacobian(self, t, x, xdot, a, P) -> None:
        P.setValues([0, 1], [0, 1], [[a, -1.0], [OMEGA**2, a]])
        P.assemble()


def _exact(t: float) -> np.ndarray:
    return np.array([math.cos(OMEGA * t), -OMEGA * math.sin(OMEGA * t)])


def _run(outputs: str, times, **kw):
    """Integrate the oscillator from (1, 0); (delivered (t, x, rate), steps, step sizes)."""
    osc = Oscillator()
    integ = Integrator(osc, energy_guard=False, resolution_guard=False, outputs=outputs, **kw)
    got, steps = [], []
    pre = integ._prestep

    def prestep(ts):
        pre(ts)
        steps.append(ts.getTimeStep())

    integ.ts.setPreStep(prestep)

    def cb(t, x):
        got.append((t, np.array(x), osc.udot.x.array.copy()))

    integ.run(np.array([1.0, 0.0]), 0.0, times, cb)
    return got, integ.steps, steps


def _errors(dt: float, ts_type: str, options: dict) -> tuple[float, float, float]:
    """(largest error of the interpolated outputs, of the outputs on step ends, of the rate
    set for the read-outs) of the oscillator over 2 s with outputs every 10 ms."""
    times = np.linspace(0.0, 2.0, 201)[1:]
    got, steps, _ = _run("interpolate", times, ts_type=ts_type, dt=dt, options=options)
    assert [t for t, _, _ in got[1:]] == pytest.approx(list(times), abs=1e-12)
    assert steps == round(2.0 / dt)  # the steps are not shortened to the outputs
    err = max(np.max(np.abs(x - _exact(t))) for t, x, _ in got)
    on_ends = [(t, x) for t, x, _ in got if abs(t / dt - round(t / dt)) < 1e-6]
    ends = max(np.max(np.abs(x - _exact(t))) for t, x in on_ends)
    rate = max(np.max(np.abs(r - np.array([x[1], -(OMEGA**2) * x[0]]))) for _, x, r in got[1:])
    return err, ends, rate


@pytest.mark.parametrize(
    ("ts_type", "options", "order"),
    [
        ("rosw", {"ts_rosw_type": "ra34pw2"}, 3),
        ("bdf", {}, 2),
        ("theta", {}, 2),
    ],
)
def test_interpolated_outputs_converge_at_the_schemes_order(ts_type, options, order):
    e = [_errors(dt, ts_type, options) for dt in (0.04, 0.02, 0.01)]
    for coarse, fine in zip(e, e[1:]):
        assert math.log2(coarse[0] / fine[0]) > order - 0.3  # outputs between the steps
        assert coarse[0] <= 1.05 * coarse[1]  # no worse than the steps' own error
    if ts_type == "rosw":  # the rate from the interpolant's derivative converges too
        assert math.log2(e[0][2] / e[2][2]) > 2 * 2


def test_steps_mode_shortens_the_steps_to_the_outputs():
    times = np.linspace(0.0, 2.0, 201)[1:]
    opts = {"ts_rosw_type": "ra34pw2"}
    got, steps, _ = _run("steps", times, ts_type="rosw", dt=0.04, options=opts)
    assert steps >= 200
    assert [t for t, _, _ in got[1:]] == pytest.approx(list(times), abs=1e-12)


def test_dense_and_stepped_outputs_agree_where_the_steps_land_on_them():
    times = np.linspace(0.0, 1.0, 26)[1:]  # every 40 ms, the step
    opts = {"ts_rosw_type": "ra34pw2"}
    a, _, _ = _run("interpolate", times, ts_type="rosw", dt=0.04, options=opts)
    b, _, _ = _run("steps", times, ts_type="rosw", dt=0.04, options=opts)
    for (ta, xa, _), (tb, xb, _) in zip(a, b, strict=True):
        assert ta == pytest.approx(tb, abs=1e-12)
        np.testing.assert_allclose(xa, xb, rtol=0, atol=1e-12)


def test_the_ladder_rounds_adaptive_steps_down_to_its_levels():
    times = np.linspace(0.0, 3.0, 151)[1:]
    opts = {
        "ts_rosw_type": "ra34pw2",
        "ts_adapt_type": "basic",
        "ts_rtol": 1e-4,
        "ts_atol": 1e-4,
        "ts_adapt_dt_max": 0.5,
    }
    got, n, steps = _run(
        "interpolate", times, ts_type="rosw", dt=0.01, options=opts, step_ratio=2.0
    )
    assert got[-1][0] == pytest.approx(3.0, abs=1e-12)  # reached t_end (no sliver step)
    levels = [math.log2(h / 0.01) for h in steps[:-1]]  # the last step lands on t_end
    assert all(abs(k - round(k)) < 1e-9 for k in levels), levels
    assert len({round(k) for k in levels}) >= 2  # the adaptor moved between levels
    assert max(np.max(np.abs(x - _exact(t))) for t, x, _ in got) < 1e-2


def test_without_the_ladder_the_adaptor_steps_are_taken_as_proposed():
    times = np.linspace(0.0, 3.0, 151)[1:]
    opts = {"ts_rosw_type": "ra34pw2", "ts_adapt_type": "basic", "ts_rtol": 1e-4}
    _, _, steps = _run("interpolate", times, ts_type="rosw", dt=0.01, options=opts)
    levels = [math.log2(h / 0.01) for h in steps[1:-1]]
    assert any(abs(k - round(k)) > 1e-3 for k in levels)


def test_a_type_without_an_interpolant_is_refused_before_the_run():
    with pytest.raises(SceneError, match=r"time\.outputs.*interpolant.*'ssp'"):
        check_options("ssp", 0.01, {}, 10.0, outputs="interpolate")
    assert check_options("bdf", 0.01, {}, 10.0, outputs="interpolate") == "bdf"


def test_the_ladder_needs_an_adaptive_step():
    with pytest.raises(SceneError, match=r"time\.step_ratio.*ts_adapt_type"):
        check_options("rosw", 0.01, {}, 10.0, step_ratio=2.0)
    assert check_options("rosw", 0.01, {"ts_adapt_type": "basic"}, 10.0, step_ratio=2.0)


@pytest.mark.parametrize(
    ("key", "value", "match"),
    [
        ("outputs", "'dense'", r"time\.outputs"),
        ("step_ratio", "1.01", r"time\.step_ratio.*0 \(off\) or in \[1\.05, 4\]"),
        ("step_ratio", "5", r"time\.step_ratio.*out of range"),
        ("step_ratio", "-1", r"time\.step_ratio.*out of range"),
    ],
)
def test_scene_fields_are_validated(key, value, match):
    with pytest.raises(SceneError, match=match):
        scene_mod.load("cases/leg_D0_cyclic.toml", [f"time.{key}={value}"])


def test_scene_fields_reach_the_time_spec():
    sc = scene_mod.load(
        "cases/leg_D0_cyclic.toml", ["time.outputs='interpolate'", "time.step_ratio=2"]
    )
    assert (sc.time.outputs, sc.time.step_ratio) == ("interpolate", 2.0)
    sc = scene_mod.load("cases/leg_D0_cyclic.toml")
    assert (sc.time.outputs, sc.time.step_ratio) == ("steps", 0.0)
