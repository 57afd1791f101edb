"""The compiled implicit path against DOLFINx's assembler: the same F(t, u, u_t), the same
Jacobian entry by entry (cable scenes and the coupled leg), a matrix whose shared CSR
values PETSc refactors, and BDF2 runs that agree."""

import numpy as np
import pytest
from petsc4py import PETSc

from fem_mooring.backend import make_implicit
from fem_mooring.laws import make_law
from fem_mooring.line import EndSpec
from fem_mooring.system import CableSystem, Environment
from tests.helpers import CASES, POLYESTER
from tests.unit.test_backend import _line, _rel, _state, compiled_only

F_TOL = 1e-13
J_TOL = 1e-12

ELASTIC = make_law("linear", EA=1e6)
VISCO = make_law("polynomial", coefficients=POLYESTER, damping=2.38e3)
ALL = {
    "gravity": {},
    "added_mass": {"cmn": 1.0},
    "drag": {"cdn": 1.0, "cdt": 0.1},
    "froude_krylov": {"cmn": 1.0},
    "seabed": {"stiffness": 3e6, "damping": 3e5, "friction": 0.3, "velocity_scale": 0.01},
}


def dense(A: PETSc.Mat) -> np.ndarray:
    """A dense copy (``convert`` alone converts the matrix itself).  The dense matrix is
    held in a name until its values are copied: ``getDenseArray`` is a view of its memory,
    which petsc4py 3.22 frees with a temporary matrix (the first entry then reads the
    allocator's pointer)."""
    D = A.copy().convert("dense")
    return D.getDenseArray().copy()


def both_implicit(s, x, xdot, a=7.0, t=0.7):
    """(F, dense J) of the DOLFINx and the compiled implicit backend at one state."""
    out = []
    for name in ("dolfinx", "compiled"):
        b = make_implicit(name, s)
        s.update_time(t)
        F = np.zeros(s.size)
        b.ifunction(x, xdot, F)
        A = b.create_matrix()
        b.ijacobian(x, xdot, a, A)
        out.append((F, dense(A)))
    return out


def _bottom_state(s, seed):
    """:func:`_state` lowered so that part of the line lies in the seabed (z_b = −20.05 m)."""
    x = _state(s, seed).reshape(-1, 9)
    x[:, 2] -= 0.05
    return x.ravel()


@compiled_only
@pytest.mark.parametrize(
    "terms_, law, shock",
    [
        ({"gravity": {}}, ELASTIC, False),
        (ALL, ELASTIC, False),
        (ALL, VISCO, False),
        ({"gravity": {}, "drag": {"cdn": 1.2, "cdt": 0.2}}, VISCO, True),
    ],
    ids=["gravity-elastic", "all-terms-elastic", "all-terms-viscoelastic", "limiter"],
)
def test_compiled_implicit_equals_dolfinx(terms_, law, shock):
    from fem_mooring.viscosity import ViscositySpec

    s = CableSystem(
        [_line(terms_, law, elements=4)],
        degree=2,
        env=Environment(depth=20.05),
        viscosity=ViscositySpec() if shock else None,
    )
    if shock:  # the element viscosity ν, a DG0 coefficient of the forms, nonzero everywhere
        s.shock.nu.x.array[:] = np.linspace(0.5, 2.0, s.shock.nu.x.array.size)
    x = _bottom_state(s, seed=1)
    xdot = 0.1 * np.random.default_rng(2).standard_normal(s.size)
    (Fd, Jd), (Fc, Jc) = both_implicit(s, x, xdot)
    assert np.max(np.abs(Fd)) > 0.0 and np.count_nonzero(Jd) > s.size
    assert _rel(Fd, Fc) < F_TOL
    assert np.max(np.abs(Jd - Jc)) <= J_TOL * np.max(np.abs(Jd))
    if "seabed" in terms_:  # the seabed acts at this state: F differs without it
        rest = {k: v for k, v in terms_.items() if k != "seabed"}
        plain = CableSystem([_line(rest, law, elements=4)], degree=2, env=Environment(depth=20.05))
        (Fp, _), _ = both_implicit(plain, x, xdot)
        assert _rel(Fd, Fp) > 1e-6
    if shock:  # ν is in the implicit forms
        s.shock.nu.x.array[:] = 0.0
        (F0, J0), _ = both_implicit(s, x, xdot)
        assert _rel(Fd, F0) > 1e-6 and _rel(Jd, J0) > 1e-6


@compiled_only
def test_compiled_jacobian_with_a_static_balance_and_the_shift():
    """The shift a enters J as DOLFINx assembles it, and ifunction keeps the balance."""
    s = CableSystem([_line(ALL, VISCO)], degree=3, env=Environment(depth=90.0))
    x = _state(s, seed=5)
    s.set_balance(x, t=0.7)
    xdot = np.zeros(s.size)
    for a in (1.0, 250.0):
        (Fd, Jd), (Fc, Jc) = both_implicit(s, x, xdot, a=a)
        assert np.max(np.abs(Jd - Jc)) <= J_TOL * np.max(np.abs(Jd))
    F = np.zeros(s.size)
    s.ifunction(0.7, x, xdot, F)  # the system's own (compiled) path with the balance
    assert np.max(np.abs(F)) < 1e-12 * np.max(np.abs(_state(s, seed=5)))


@compiled_only
@pytest.mark.parametrize("sparsity", ["blocks", "probed"])
def test_petsc_refactors_the_shared_values(sparsity):
    """The matrix shares its CSR values with the backend: a new Jacobian reaches PETSc and
    the LU solve through the same KSP changes with it (the state advances). On the blocks'
    sparsity the residual is within 1e-10 of |b| (as before the probed sparsity); on both
    the normwise backward error |A y − b| / (|A| |y|) is below 1e-16 (this J's condition
    number is ~1e8, and the probed pattern's elimination order leaves a residual of ~1e-9
    |b|, backward stable all the same: measured 6e-18)."""
    s = CableSystem([_line({"gravity": {}}, VISCO)], degree=2)
    s.jacobian_sparsity = sparsity
    assert s.implicit_backend.name == "compiled"
    x = _state(s, seed=6)
    xdot = np.zeros(s.size)
    A = s.create_jacobian()
    ksp = PETSc.KSP().create(PETSc.COMM_SELF)
    ksp.setType("preonly")
    ksp.getPC().setType("lu")
    b, y = A.createVecLeft(), A.createVecRight()
    b.getArray()[:] = np.linspace(1.0, 2.0, s.size)
    sols = []
    for a in (3.0, 300.0):
        s.ijacobian(0.2, x, xdot, a, A)
        ksp.setOperators(A)  # what SNES does after every Jacobian
        ksp.solve(b, y)
        Ad, yv = dense(A), y.getArray()
        if sparsity == "blocks":
            assert np.allclose(Ad @ yv, b.getArray(), rtol=1e-10, atol=0.0)
        res = np.max(np.abs(Ad @ yv - b.getArray()))
        assert res <= 1e-16 * np.max(np.sum(np.abs(Ad), axis=1)) * np.max(np.abs(yv))
        sols.append(y.getArray().copy())
    assert _rel(sols[0], sols[1]) > 1e-3


@compiled_only
def test_the_matrix_stores_only_the_entries_some_state_makes_nonzero():
    """The compiled Jacobian's sparsity is J's true one, found at random perturbations of
    every coefficient: far fewer entries than the entities' dense blocks, and a matrix
    created while a field of the forms is zero (the shock-capturing viscosity ν) holds
    its entries once that field is on (J equal to DOLFINx's, whose sparsity is the
    blocks')."""
    from fem_mooring.viscosity import ViscositySpec

    s = CableSystem(
        [_line(ALL, VISCO, elements=4)],
        degree=2,
        env=Environment(depth=20.05),
        viscosity=ViscositySpec(),
    )
    s.shock.nu.x.array[:] = 0.0
    c, d = make_implicit("compiled", s), make_implicit("dolfinx", s)
    Ac, Ad = c.create_matrix(), d.create_matrix()
    s.shock.nu.x.array[:] = np.linspace(0.5, 2.0, s.shock.nu.x.array.size)
    s.update_time(0.7)
    for seed in (1, 2):
        x = _bottom_state(s, seed=seed)
        xdot = 0.1 * np.random.default_rng(seed).standard_normal(s.size)
        c.ijacobian(x, xdot, 7.0, Ac)
        d.ijacobian(x, xdot, 7.0, Ad)
        Jd = dense(Ad)
        assert np.max(np.abs(Jd - dense(Ac))) <= J_TOL * np.max(np.abs(Jd))
    assert Ac.getInfo()["nz_used"] < 0.6 * Ad.getInfo()["nz_used"]


@compiled_only
def test_coupled_leg_jacobian_in_both_paths():
    """The seed leg: the coupled F and the whole coupled Jacobian (cable block written into
    the coupled matrix, body rows and columns by the chain rule) equal DOLFINx's."""
    from fem_mooring.runner import prepare
    from fem_mooring.scene import load
    from tests.unit.test_backend import _leg_state

    sets = ["time.ts_type=bdf", "time.dt=0.02", "lines.line1.elements=3"]
    out = {}
    for name in ("dolfinx", "compiled"):
        prep = prepare(load(CASES / "leg_D0_cyclic.toml", [*sets, f'time.backend="{name}"']))
        c = prep.dynamic
        assert c.cable.implicit_backend.name == name
        x = _leg_state(prep) + 1e-3 * np.sin(np.arange(c.size))
        xd = 0.01 * np.cos(np.arange(c.size))
        F = np.zeros(c.size)
        c.ifunction(0.3, x, xd, F)
        J = c.create_jacobian()
        c.ijacobian(0.3, x, xd, 10.0, J)
        out[name] = (F, dense(J))
    (Fd, Jd), (Fc, Jc) = out["dolfinx"], out["compiled"]
    nc = prep.system.size
    assert _rel(Fd, Fc) < F_TOL
    assert np.max(np.abs(Jd[:nc, :nc] - Jc[:nc, :nc])) <= J_TOL * np.max(np.abs(Jd[:nc, :nc]))
    assert np.max(np.abs(Jd[:, nc:])) > 0.0 and np.max(np.abs(Jd[nc:, :nc])) > 0.0
    assert np.max(np.abs(Jd - Jc)) <= 1e-10 * np.max(np.abs(Jd))  # body parts: differences


@compiled_only
def test_a_kept_jacobian_recombined_for_another_shift_equals_a_rebuild():
    """J = A + a B from the parts kept at the last build equals the Jacobian built for
    the new shift at the same state (the leg, with its body rows and columns, and a
    viscous cable alone); the DOLFINx path keeps no parts."""
    from fem_mooring.runner import prepare
    from fem_mooring.scene import load
    from tests.unit.test_backend import _leg_state

    sets = ["time.ts_type=bdf", "time.dt=0.02", "lines.line1.elements=3"]
    prep = prepare(load(CASES / "leg_D0_cyclic.toml", sets))
    c = prep.dynamic
    x = _leg_state(prep) + 1e-3 * np.sin(np.arange(c.size))
    xd = 0.01 * np.cos(np.arange(c.size))
    cable = CableSystem([_line(ALL, VISCO)], degree=3)
    xc = _state(cable, seed=7)
    for system, u, ud in ((c, x, xd), (cable, xc, 0.1 * np.cos(np.arange(cable.size)))):
        J = system.create_jacobian()
        system.ijacobian(0.3, u, ud, 10.0, J)
        assert system.reshift(400.0, J)
        kept = dense(J)
        system.ijacobian(0.3, u, ud, 400.0, J)
        built = dense(J)
        assert np.max(np.abs(kept - built)) <= 1e-12 * np.max(np.abs(built))
        assert np.max(np.abs(kept - built)) < 1e-6 * np.max(np.abs(built - dense_at(system, u, ud)))
    prep_d = prepare(load(CASES / "leg_D0_cyclic.toml", [*sets, 'time.backend="dolfinx"']))
    d = prep_d.dynamic
    J = d.create_jacobian()
    d.ijacobian(0.3, x, xd, 10.0, J)
    assert not d.reshift(400.0, J)


def dense_at(system, u, ud, a=10.0) -> np.ndarray:
    """The Jacobian for the shift ``a`` at (u, ud), dense."""
    J = system.create_jacobian()
    system.ijacobian(0.3, u, ud, a, J)
    return dense(J)


def _bdf_run(backend: str, steps: int = 20) -> tuple[np.ndarray, object]:
    from fem_mooring.timestepping import Integrator

    law = make_law("polynomial", coefficients=POLYESTER, damping=2.38e3)
    end = EndSpec("motion", np.array([30.3, 0.0, -19.0]))
    terms_ = {"gravity": {}, "added_mass": {"cmn": 1.0}, "drag": {"cdn": 1.0, "cdt": 0.1}}
    s = CableSystem([_line(terms_, law, end=end)], degree=2, backend=backend)
    x0 = _state(s, seed=7)
    x0.reshape(-1, 9)[:, 3:6] = 0.0
    integ = Integrator(s, ts_type="bdf", dt=0.01, energy_guard=False, resolution_guard=False)
    x = integ.run(x0, 0.0, [0.01 * steps])
    return x, integ


def _lu_counts() -> tuple[int, int]:
    ev = [PETSc.Log.Event(e).getPerfInfo()["count"] for e in ("MatLUFactorSym", "MatLUFactorNum")]
    return ev[0], ev[1]


@compiled_only
def test_bdf2_runs_agree_on_both_backends():
    """BDF2 on both backends: the same states to 1e-10; one symbolic LU factorisation per
    run and one numeric per Jacobian (PETSc's event log)."""
    PETSc.Log.begin()
    counts = []
    for backend in ("dolfinx", "compiled"):
        c0 = _lu_counts()
        counts.append((_bdf_run(backend), c0, _lu_counts()))
    ((xd, integ_d), _, _), ((xc, integ_c), _, _) = counts
    for (_, integ), (s0, n0), (s1, n1) in counts:
        assert s1 - s0 == 1 and n1 - n0 == integ.jacobian_builds
    assert integ_c.system.implicit_backend.name == "compiled"
    assert integ_d.system.implicit_backend.name == "dolfinx"
    assert integ_c.jacobian_builds > 20  # one per Newton iteration
    x0 = _state(integ_c.system, seed=7)
    assert _rel(x0, xd) > 1e-6  # the line moved
    assert _rel(xd, xc) < 1e-10


@compiled_only
def test_implicit_forms_it_cannot_read_are_refused_or_fall_back(monkeypatch):
    """Implicit forms the compiled loops cannot evaluate: a scene that asks for
    ``compiled`` is refused naming ``time.backend = "dolfinx"``; a scene that leaves the
    backend unset runs on DOLFINx's assembler and says why."""
    import tomllib

    from fem_mooring import compat
    from fem_mooring.errors import SceneError
    from fem_mooring.runner import prepare
    from fem_mooring.scene import parse

    def unreadable(compiled, ufl_form):
        raise NotImplementedError("a form layout this test makes unreadable")

    monkeypatch.setattr(compat, "form_parts", unreadable)
    data = tomllib.loads((CASES / "line2_cyclic.toml").read_text())
    data["time"].update(ts_type="bdf", dt=0.01, backend="compiled")
    data["lines"][0]["elements"] = 2
    with pytest.raises(SceneError, match='time.backend.*unreadable.*time.backend = "dolfinx"'):
        prepare(parse(data))
    del data["time"]["backend"]
    prep = prepare(parse(data))
    assert prep.system.implicit_backend.name == "dolfinx" == prep.system.backend
    assert "unreadable" in prep.system.backend_note


@compiled_only
def test_the_scene_chooses_the_stored_entries():
    """``time.jacobian_sparsity``: ``"blocks"`` stores the entities' dense blocks (the
    same Jacobian, more entries); another value is refused naming the field."""
    from fem_mooring.errors import SceneError
    from fem_mooring.runner import prepare
    from fem_mooring.scene import load
    from tests.unit.test_backend import _leg_state

    base = ["time.ts_type=bdf", "time.dt=0.02", "lines.line1.elements=3"]
    out = {}
    for mode in ("probed", "blocks"):
        prep = prepare(
            load(CASES / "leg_D0_cyclic.toml", [*base, f"time.jacobian_sparsity={mode!r}"])
        )
        c = prep.dynamic
        assert c.cable.jacobian_sparsity == mode
        x = _leg_state(prep) + 1e-3 * np.sin(np.arange(c.size))
        xd = 0.01 * np.cos(np.arange(c.size))
        J = c.create_jacobian()
        c.ijacobian(0.3, x, xd, 10.0, J)
        out[mode] = (dense(J), J.getInfo()["nz_used"])
    (Jp, n_p), (Jb, n_b) = out["probed"], out["blocks"]
    assert n_p < 0.6 * n_b
    assert np.max(np.abs(Jp - Jb)) <= J_TOL * np.max(np.abs(Jb))
    with pytest.raises(SceneError, match="time.jacobian_sparsity"):
        load(CASES / "leg_D0_cyclic.toml", ["time.jacobian_sparsity='dense'"])
