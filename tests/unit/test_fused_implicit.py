"""The fused coupled implicit residual (one compiled call) equals the Python one.

On random perturbed states and rates of the seed leg, for every drag model and inertia
form, with the fairlead on its circle and held fixed: the cable rows of the fused
residual equal those of the Python path to 1e-13; the end forces, which the fused call
takes from the boundary fluxes of F and the Python path from the end trace (two formulas
of the same force whose rounding differs, see tests/unit/test_fused_rhs.py), to 1e-12 of
their size; the body rows equal U_t − rhs(U, forces) of the plain body with the fused
call's forces to 1e-13. BDF2 runs with and without the fused call agree to 1e-10; the
scenes it cannot evaluate keep the Python residual with the reason recorded; a state it
cannot use gives what the Python path gives.
"""

import dataclasses
import zlib

import numpy as np
import pytest

from buoy.inertia import INERTIA_FORMS
from fem_mooring import coupling_kernels as ck
from fem_mooring.coupling import Attachment, CoupledSystem
from fem_mooring.replicate import replicate
from fem_mooring.runner import build_bodies, build_system
from fem_mooring.scene import load
from fem_mooring.timestepping import Integrator
from tests.helpers import CASES
from tests.unit.test_fused_rhs import FAIRLEADS, MODELS, assert_close, coupled, scene
from tests.unit.test_fused_rhs import random_states as _states

FORCE_RTOL = 1e-12


@pytest.fixture(scope="module")
def cables():
    """The leg's cable system per fairlead on the compiled backend, built once."""
    return {f: build_system(scene(f, "compiled")) for f in FAIRLEADS}


def random_states(sc, dyn, n: int, seed: int):
    """(t, x, x_t): :func:`tests.unit.test_fused_rhs.random_states` and random rates."""
    rng = np.random.default_rng(seed + 1)
    out = []
    for t, x in _states(sc, dyn, n, seed):
        xd = rng.normal(size=x.size) * np.abs(x).clip(1e-2, 10.0)
        out.append((t, x, xd))
    return out


def residual(dyn, t, x, xd, python: bool = False) -> np.ndarray:
    out = np.full(dyn.size, np.nan)
    (dyn.ifunction_python if python else dyn.ifunction)(t, x, xd, out)
    return out


def check(fused: CoupledSystem, python: CoupledSystem, t, x, xd) -> np.ndarray:
    """The fused residual against the Python one, part by part (see the module)."""
    got = residual(fused, t, x, xd)
    assert fused.fused_implicit is not None, fused.fused_implicit_note
    ref = residual(python, t, x, xd, python=True)
    nc = fused.nc
    assert_close(got[:nc], ref[:nc], nc)
    trace = python.end_forces(x[:nc])
    f = fused.fused_implicit
    starts = f.bint[:, ck.B_ROW]  # the body's first row in the point arrays
    for i, b in enumerate(fused.bodies):
        mine = f.forces[starts[i] : starts[i] + b.n_attachments]
        tol = FORCE_RTOL * np.abs(trace[i]).max()
        np.testing.assert_allclose(mine, trace[i], rtol=0, atol=tol)
        o = nc + 13 * i
        plain = xd[o : o + 13] - b.rhs(t, x[o : o + 13], mine.copy())
        assert_close(got[o : o + 13], plain, 0)
    return got


@pytest.mark.parametrize("fairlead", FAIRLEADS)
@pytest.mark.parametrize("form", INERTIA_FORMS)
@pytest.mark.parametrize("model", MODELS)
def test_fused_implicit_equals_python(cables, model, form, fairlead):
    sets = [f"bodies.0.model={model!r}", f"bodies.0.inertia_form={form!r}"]
    sc = scene(fairlead, "compiled", sets)
    cab = cables[fairlead]
    fused, python = coupled(cab, sc, True, True), coupled(cab, sc, True, False)
    fused.ifunction_python = None  # the fused call must not fall back
    seed = zlib.crc32(f"implicit {model} {form} {fairlead}".encode())
    for t, x, xd in random_states(sc, fused, 5, seed):
        check(fused, python, t, x, xd)
        # the other readers of u and u_t see what the Python path leaves there
        np.testing.assert_array_equal(cab.udot.x.array, xd[: fused.nc])


@pytest.mark.parametrize(
    "extra",
    [["environment.current=[0.4, 0.1, 0.0]"], ["time.slack_ramp=1e-2"]],
    ids=["current", "slack_ramp"],
)
def test_fused_implicit_with_a_current_and_the_slack_ramp(extra):
    """A current (the body's flow, the cable's drag) and the ramped rate term of the law
    (in the UFL forms, so in the fluxes; in the trace formula separately)."""
    sc = scene("circle", "compiled", extra)
    cab = build_system(sc)
    fused, python = coupled(cab, sc, True, True), coupled(cab, sc, True, False)
    for t, x, xd in random_states(sc, fused, 4, seed=23):
        check(fused, python, t, x, xd)


def test_fused_implicit_with_shock_capturing():
    """The artificial viscosity (a coefficient updated before each step) reaches the call."""
    sc = scene("circle", "compiled", ['discretisation.limiter="viscosity"'])
    cab = build_system(sc)
    assert cab.shock is not None
    fused, python = coupled(cab, sc, True, True), coupled(cab, sc, True, False)
    for t, x, xd in random_states(sc, fused, 3, seed=43):
        fused.prepare_step(x)  # the viscosity of the state
        assert np.any(cab.shock.nu.x.array)
        check(fused, python, t, x, xd)


def test_fused_implicit_with_two_bodies():
    """Two copies of the leg (two bodies, four attachments) with different drag models."""
    sc = replicate(scene("circle", "compiled"), 2)
    sc = dataclasses.replace(
        sc, bodies=[sc.bodies[0], dataclasses.replace(sc.bodies[1], model="ind")]
    )
    cab = build_system(sc)
    fused, python = coupled(cab, sc, True, True), coupled(cab, sc, True, False)
    assert len(fused.bodies) == 2 and len(fused.attachments) == 4
    for t, x, xd in random_states(sc, fused, 3, seed=29):
        got = check(fused, python, t, x, xd)
        assert np.abs(got[fused.nc : fused.nc + 13] - got[fused.nc + 13 :]).max() > 1e-3


def test_fused_implicit_fallbacks_are_named(cables):
    """Waves (no compiled wave kinematics) and plain bodies keep the Python residual."""
    sc = scene("circle", "compiled")
    cab = cables["circle"]
    waves = build_bodies(load(CASES / "leg_D0_waves.toml", []), True)
    dyn = CoupledSystem(cab, waves, [Attachment(*a) for a in sc.attachments])
    for d, why in ((dyn, "no compiled form"), (coupled(cab, sc, False, True), "plain Python")):
        (t, x, xd), *_ = random_states(sc, d, 1, seed=31)
        residual(d, t, x, xd)
        assert d.fused_implicit is None and why in d.fused_implicit_note
    d = coupled(cab, sc, True, False)
    residual(d, t, x, xd)
    assert d.fused_implicit is None and d.fused_implicit_note == "not requested"


def test_fused_implicit_unusable_states_as_the_python_path(cables):
    """A NaN body state gives a NaN residual; a zero quaternion names the quaternion."""
    sc = scene("circle", "compiled")
    cab = cables["circle"]
    fused, python = coupled(cab, sc, True, True), coupled(cab, sc, True, False)
    (t, x, xd), *_ = random_states(sc, fused, 1, seed=37)
    x = x.copy()
    x[fused.nc + 8] = np.nan
    assert np.all(np.isnan(residual(fused, t, x, xd)))
    assert np.all(np.isnan(residual(python, t, x, xd, python=True)))
    x[fused.nc + 8] = 0.0
    x[fused.nc + 3 : fused.nc + 7] = 0.0
    with pytest.raises(ValueError, match="quaternion"):
        residual(fused, t, x, xd)


def test_bdf2_runs_agree_with_and_without_the_fused_residual(cables):
    """BDF2 on the leg from a state that is not at rest: the states after 10 steps of
    20 ms with the fused residual and with the Python one agree to 1e-10."""
    sc = scene("circle", "compiled")
    cab = cables["circle"]
    (_, x0, _), *_ = random_states(sc, coupled(cab, sc, True, False), 1, seed=41)
    nc = cab.size
    x0[nc + 3 : nc + 7] = (1.0, 0.0, 0.0, 0.0)  # the body upright and at rest
    x0[nc + 7 : nc + 13] = 0.0
    out = []
    for fuse in (True, False):
        dyn = coupled(cab, sc, True, fuse)
        integ = Integrator(dyn, ts_type="bdf", dt=0.02, energy_guard=False, resolution_guard=False)
        out.append((integ.run(x0.copy(), 0.0, [0.2]), dyn))
    (xf, df), (xp, dp) = out
    assert df.fused_implicit is not None and dp.fused_implicit is None
    scale = np.abs(xp).max()
    assert np.abs(xf - x0).max() > 1e-4 * scale  # it moved
    assert np.abs(xf - xp).max() <= 1e-10 * scale
