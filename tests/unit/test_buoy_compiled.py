"""One source, two evaluations: buoy.kernels as plain Python and compiled by numba (buoy.compiled).

The compiled right-hand side, attachment kinematics, drag loads and inertial terms equal the
plain ones to 1e-12 on random states for every drag model, inertia form and the two compiled
fluids; the comparison tells models, forms and states apart; the plain path compiles nothing.
"""

import subprocess
import sys
import zlib

import numpy as np
import pytest

from buoy import D0, D2, RigidBody, UniformCurrent, kernels
from buoy.inertia import INERTIA_FORMS, make_inertia

MODELS = ("quad", "ind", "xyz", "none")
FLUIDS = {"still": None, "current": UniformCurrent((0.8, -0.35, 0.12))}
RTOL = 1e-12


def body(model: str, form: str, fluid: str, compiled: bool, offset: float = 0.3) -> RigidBody:
    """Buoy D2 with a ballast offset (coupled added mass) and two attachment points."""
    kw = {} if FLUIDS[fluid] is None else {"fluid": FLUIDS[fluid]}
    points = [(0.1, -0.2, D2.z_b), (0.4, 0.3, 1.2)]
    return RigidBody.from_cylinder(
        D2, model, offset=offset, attachment_points=points, inertia_form=form,
        n_points=5, compiled=compiled, **kw,
    )  # fmt: skip


def random_states(n: int, seed: int) -> list[tuple[float, np.ndarray, np.ndarray]]:
    """(t, U, T_i): non-unit quaternions, large velocities, rates and forces."""
    rng = np.random.default_rng(seed)
    out = []
    for _ in range(n):
        b = rng.normal(size=4) * rng.uniform(0.5, 2.0)
        u = np.concatenate((rng.normal(0, 50, 3), b, rng.normal(0, 5, 3), rng.normal(0, 2, 3)))
        out.append((rng.uniform(0, 100), u, rng.normal(0, 1e5, (2, 3))))
    return out


def assert_close(actual: np.ndarray, expected: np.ndarray, rtol: float = RTOL) -> None:
    scale = np.abs(expected).max()
    np.testing.assert_allclose(actual, expected, rtol=rtol, atol=rtol * scale)


@pytest.mark.parametrize("fluid", FLUIDS)
@pytest.mark.parametrize("form", INERTIA_FORMS)
@pytest.mark.parametrize("model", MODELS)
def test_compiled_rhs_equals_plain(model, form, fluid):
    plain, fast = body(model, form, fluid, False), body(model, form, fluid, True)
    assert fast.compiled and not plain.compiled
    for t, u, f in random_states(25, seed=zlib.crc32(f"{model} {form} {fluid}".encode())):
        assert_close(fast.rhs(t, u, f), plain.rhs(t, u, f))
        for a, b in zip(fast.attachment_state(u), plain.attachment_state(u)):
            assert_close(a, b)
    assert fast._kernels.body_rhs.signatures  # numba ran: one compiled signature, no fallback
    assert fast._kernels.attachment_kinematics.signatures


@pytest.mark.parametrize("model", MODELS)
def test_the_comparison_tells_models_forms_and_states_apart(model):
    """A deliberately different model, form or state fails the 1e-12 comparison."""
    t, u, f = random_states(1, seed=3)[0]
    ref = body(model, "kirchhoff", "current", True).rhs(t, u, f)
    other = "ind" if model == "quad" else "quad"
    changes = [
        body(other, "kirchhoff", "current", False).rhs(t, u, f),
        body(model, "kirchhoff", "current", False).rhs(t, u * (1 + 1e-9), f),
    ]
    if model != "none":  # drag: the current matters
        changes.append(body(model, "kirchhoff", "still", False).rhs(t, u, f))
    if model != "xyz":  # rotation: the buoyancy moment (and the added mass's coupling) matter
        changes.append(body(model, "kirchhoff", "current", False, offset=0.31).rhs(t, u, f))
    if model in ("quad", "ind"):  # added mass and rotation: the inertia form matters
        changes.append(body(model, "paper", "current", False).rhs(t, u, f))
    assert_close(ref, body(model, "kirchhoff", "current", False).rhs(t, u, f))
    for changed in changes:
        with pytest.raises(AssertionError):
            assert_close(ref, changed)


def kernel_arguments(rng: np.random.Generator) -> list:
    """Random arrays in the layout of kernels.body_rhs after the ids (moderate magnitudes)."""
    return [
        rng.normal(0, 1e4, kernels.N_BODY),
        np.abs(rng.normal(0, 1e3, kernels.N_HYDRO)),
        rng.normal(0, 1e2, (3, 6)),
        rng.normal(0, 2, (2, 3)),
        *(rng.normal(0, 1e-3, (k, k)) for k in (6, 3)),
        *(rng.normal(0, 1e4, s) for s in ((3, 3), (6, 6), (6, 3))),
    ]


def test_compiled_kernels_equal_plain_for_every_id_and_an_unsteady_flow():
    """The kernels themselves, for every id combination (incl. the unsteady fluid branch that
    RigidBody only runs plain) on random constants."""
    from buoy import compiled

    rng = np.random.default_rng(11)
    for model in (kernels.NONE, kernels.QUAD, kernels.IND, kernels.XYZ):
        for form in (kernels.KIRCHHOFF, kernels.PAPER, kernels.MOORDYN):
            for fluid in (kernels.STILL, kernels.STEADY, kernels.UNSTEADY):
                args = kernel_arguments(rng)
                _, u, f = random_states(1, seed=int(rng.integers(2**31)))[0]
                flow = rng.normal(0, 2, 6)
                fast, plain = np.empty(13), [0.0] * 13
                n2 = compiled.body_rhs(fast, u, f, flow, model, form, fluid, *args)
                lists = [a.tolist() for a in (u, f, flow, *args)]
                n2_plain = kernels.body_rhs(plain, *lists[:3], model, form, fluid, *lists[3:])
                assert n2 == pytest.approx(n2_plain, rel=1e-15)
                assert_close(fast, np.array(plain))


def test_compiled_drag_and_inertia_equal_the_classes():
    from buoy import compiled
    from buoy.hydro import make_hydro_model

    rng = np.random.default_rng(5)
    for name in MODELS:
        h = make_hydro_model(name, D0, offset=0.25)
        hp, quad = np.array(h._hp), np.array(h._quad, dtype=float).reshape(3, -1)
        for _ in range(20):
            v, w = rng.normal(0, 4, 3), rng.normal(0, 2, 3)
            expected = np.concatenate(h.loads(v, w))
            assert_close(np.array(compiled.hydro_loads(h.kernel_id, *v, *w, hp, quad)), expected)
    ref = body("quad", "kirchhoff", "still", False)
    for form in INERTIA_FORMS:
        g = make_inertia(form, ref.mass, ref.inertia, ref.added_mass)
        for _ in range(20):
            v, w, vr = rng.normal(0, 4, 3), rng.normal(0, 2, 3), rng.normal(0, 4, 3)
            fast = compiled.inertia_terms(
                g.kernel_id, *v, *w, *vr, ref.mass, ref.inertia, ref.added_mass
            )
            assert_close(np.array(fast), np.array(g.terms(tuple(v), tuple(w), tuple(vr))))


class CompiledRigidBody(RigidBody):
    """RigidBody with compiled evaluation, for the invariant tests of test_buoy_inertia."""

    def __init__(self, *args, **kw):
        super().__init__(*args, compiled=True, **kw)


def test_compiled_body_keeps_the_kirchhoff_invariants():
    from tests.unit.test_buoy_inertia import isotropic_body, straight_line_error

    assert straight_line_error(isotropic_body("kirchhoff", CompiledRigidBody)) < 1e-8
    assert straight_line_error(isotropic_body("paper", CompiledRigidBody)) > 1.0


def test_compiled_refuses_other_fluids_by_name():
    class TidalStream:
        still, steady = False, False

        def velocity(self, x, t):
            return (np.sin(t), 0.0, 0.0)

        def acceleration(self, x, t):
            return (np.cos(t), 0.0, 0.0)

    with pytest.raises(ValueError, match="fluid TidalStream has no compiled form"):
        RigidBody.from_cylinder(D0, "quad", fluid=TidalStream(), compiled=True)
    plain = RigidBody.from_cylinder(D0, "quad", fluid=TidalStream())  # plain path: fine
    assert np.all(np.isfinite(plain.rhs(0.3, random_states(1, 1)[0][1], np.zeros((1, 3)))))


def test_compiled_errors_match_the_plain_ones():
    fast, plain = body("ind", "kirchhoff", "still", True), body("ind", "kirchhoff", "still", False)
    _, u, f = random_states(1, seed=2)[0]
    bad = u.copy()
    bad[3:7] = 0.0
    for b in (fast, plain):
        with pytest.raises(ValueError, match="quaternion"):
            b.rhs(0.0, bad, f)
        with pytest.raises(ValueError, match="quaternion"):
            b.attachment_state(bad)
        with pytest.raises(ValueError, match=r"attachment_forces must have shape \(2, 3\)"):
            b.rhs(0.0, u, f[:1])
        with pytest.raises(ValueError, match=r"attachment_forces must have shape \(2, 3\)"):
            b.rhs(0.0, u)


def test_plain_path_does_not_import_numba():
    code = (
        "import sys, numpy as np, buoy\n"
        "b = buoy.RigidBody.from_cylinder(buoy.D0, 'quad', fluid=buoy.UniformCurrent((1, 0, 0)))\n"
        "u = buoy.make_state((0, 0, -30), buoy.from_axis_angle((0, 1, 0), 0.2), (1, 0, 0))\n"
        "b.rhs(0.0, u, np.zeros((1, 3))); b.attachment_state(u)\n"
        "assert 'numba' not in sys.modules, 'numba imported'\n"
    )
    subprocess.run([sys.executable, "-c", code], check=True)


@pytest.mark.parametrize("form", ("kirchhoff", "paper"))
@pytest.mark.parametrize("model", MODELS)
def test_compiled_derivatives_equal_the_plain_differences(model, form):
    """buoy.linear's derivatives in one compiled call equal the plain forward differences
    over RigidBody.rhs and attachment_state (the same steps; the compiled and plain
    right-hand sides differ at round-off, which a difference step of 1e-7 turns into
    1e-9 of the derivative's scale), and the differences are derivatives: they match a
    central difference of the plain right-hand side."""
    from buoy import linear

    plain, fast = body(model, form, "current", False), body(model, form, "current", True)
    for t, u, f in random_states(4, seed=zlib.crc32(f"d {model} {form}".encode())):
        r0, dU, dT = linear.rhs_jacobian(fast, t, u, f)
        p0, pU, pT = linear.rhs_jacobian(plain, t, u, f)
        assert_close(r0, p0)
        assert_close(dU, pU, rtol=1e-7)
        assert_close(dT, pT, rtol=1e-7)
        for a, b in zip(linear.attachment_jacobian(fast, u), linear.attachment_jacobian(plain, u)):
            assert_close(a, b, rtol=1e-7)
        h = 1e-5 * np.maximum(1.0, np.abs(u))
        central = np.stack(
            [(plain.rhs(t, u + h[j] * e, f) - plain.rhs(t, u - h[j] * e, f)) / (2 * h[j])
             for j, e in enumerate(np.eye(13))], axis=1,
        )  # fmt: skip
        assert_close(dU, central, rtol=1e-4)
    assert fast._kernels.body_rhs_jacobian.signatures
    assert fast._kernels.attachment_jacobian.signatures


def test_compiled_derivatives_refuse_a_zero_quaternion_naming_it():
    from buoy import linear

    fast = body("quad", "kirchhoff", "still", True)
    u = np.zeros(13)
    for call in (lambda: linear.rhs_jacobian(fast, 0.0, u, np.zeros((2, 3))),
                 lambda: linear.attachment_jacobian(fast, u)):  # fmt: skip
        with pytest.raises(Exception, match="quaternion"):
            call()
