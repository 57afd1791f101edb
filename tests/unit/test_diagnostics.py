"""The per-step reductions of the step control and the energy guard
(:mod:`fem_mooring.diagnostics`): compiled and plain kernels equal, and both equal to the
formulas they implement written out here with NumPy."""

from dataclasses import dataclass

import numpy as np
import pytest
from scipy.integrate import quad

from fem_mooring.diagnostics import LineDiagnostics
from fem_mooring.laws import Law, make_law
from fem_mooring.line import EndSpec, LineSpec
from fem_mooring.system import CableSystem, Environment
from tests.helpers import POLYESTER, Bilinear, Exponential

TOL = 1e-12
DEPTH = 20.0
SEABED = {"stiffness": 3e6, "damping": 3e5, "friction": 0.5, "velocity_scale": 0.01}


def _moving(t):
    return np.array([40.0 + 0.1 * t, 0.0, -5.0]), np.array([0.4, -0.2, 0.3])


#: The laws of the two lines: the polynomial of the compiled loops, user laws evaluated
#: with NumPy (a kink, a smooth one), and both kinds in one system.
LAWS = {
    "polynomial": (None, None),
    "bilinear": (Bilinear(5.8238e6, 2.0e7, 0.005), Bilinear(5.8e6, 1.5e7, 0.004, 2.38e3)),
    "exponential": (Exponential(5.8238e6, 0.01), Exponential(5.8e6, 0.02, 2.38e3)),
    "mixed": (Bilinear(5.8238e6, 2.0e7, 0.005), None),
}


def _system(law2=None, law1=None):
    """Two lines: a grounded one with a prescribed moving end and a visco-elastic one
    pulled by a force end; every branch of the kernels is taken."""
    law1 = law1 or make_law("polynomial", coefficients=POLYESTER)
    law2 = law2 or make_law("polynomial", coefficients=POLYESTER[:3], damping=2.38e3)
    a = LineSpec(
        "grounded",
        45.0,
        3,
        law1,
        4.9,
        0.08,
        1362.0,
        {"gravity": {}, "seabed": SEABED, "drag": {"cdn": 1.0, "cdt": 0.1}},
        EndSpec("fixed", np.array([0.0, 0.0, -DEPTH])),
        EndSpec("motion", np.array([40.0, 0.0, -5.0]), motion=_moving),
    )
    b = LineSpec(
        "pulled",
        30.0,
        2,
        law2,
        4.9,
        0.08,
        1362.0,
        {"drag": {"cdn": 1.2, "cdt": 0.2}},
        EndSpec("fixed", np.array([0.0, 5.0, -DEPTH])),
        EndSpec("force", force=np.array([3e4, 0.0, 1e4])),
    )
    return CableSystem([a, b], degree=3, env=Environment(depth=DEPTH))


def _state(s, seed=0):
    """Random taut and slack nodes, some below the seabed, moving."""
    rng = np.random.default_rng(seed)
    X = np.zeros((s.n_nodes, 9))
    X[:, 0] = rng.uniform(0.0, 40.0, s.n_nodes)
    X[:, 2] = -DEPTH + rng.uniform(-0.5, 4.0, s.n_nodes)
    X[:, 3:6] = rng.standard_normal((s.n_nodes, 3))
    X[:, 6:9] = rng.standard_normal((s.n_nodes, 3)) * 0.004
    X[:, 6] += rng.uniform(0.995, 1.012, s.n_nodes)
    X[s.line_nodes[0][1, 2], 2] = -DEPTH - 0.3  # in the bed
    return X.ravel()


def _oracle_maxima(s, x):
    out = []
    X = x.reshape(-1, 9)
    for k, line in enumerate(s.lines):
        V = X[s.line_nodes[k].ravel()]
        eps = np.linalg.norm(V[:, 6:9], axis=1) - 1.0
        law = line.spec.law
        kt = np.array([law.tangent(max(e, 0.0)) for e in eps])
        out.append(
            [max(kt.max(), 0.0), np.linalg.norm(V[:, 3:6], axis=1).max(), (-DEPTH - V[:, 2]).max()]
        )
    return np.array(out)


def _oracle_powers(s, x, qdot):
    """Σ F·v_b at the motion ends (F = −(T q/|q| n − λ γ0 (v − v_b)), λ γ0 = (k_t γ0)^½),
    f·v at force ends, and −Σ (v·R_v + T q/|q|·R_q) of the balance, per line."""
    X = x.reshape(-1, 9)
    Xd = qdot.reshape(-1, 9)
    out = np.zeros(len(s.lines))
    for k, line in enumerate(s.lines):
        law, g0 = line.spec.law, line.spec.gamma0
        for which, n in ((0, -1.0), (1, 1.0)):
            end = line.ends[which]
            cell = s.line_nodes[k][0 if which == 0 else -1]
            w = line.end_weights[which]
            val, qd = w @ X[cell], w @ Xd[cell, 6:9]
            v, q = val[3:6], val[6:9]
            if line.spec.terms.get("seabed") is None and hasattr(end, "force"):
                out[k] += np.dot(end.force.value, v)
                continue
            vb = np.asarray(end.velocity.value)
            stretch = np.linalg.norm(q)
            eps = stretch - 1.0
            T = 0.0
            if eps > 0:
                T = max(law.elastic(eps) + law.damping * np.dot(q, qd) / stretch, 0.0)
            lam_g0 = np.sqrt(max(law.tangent(max(eps, 0.0)), law.reference_stiffness) * g0)
            F = -(T * q / stretch * n - lam_g0 * (v - vb))
            out[k] -= np.dot(F, vb)
        if s.balance is not None:
            nodes = s.line_nodes[k].ravel()
            R = sum(s.balance).reshape(-1, 9)[nodes]
            V = X[nodes]
            stretch = np.linalg.norm(V[:, 6:9], axis=1)
            T = np.where(stretch > 1.0, law.elastic(stretch - 1.0), 0.0)
            out[k] -= np.sum(V[:, 3:6] * R[:, 3:6]) + np.sum(
                (T / stretch)[:, None] * V[:, 6:9] * R[:, 6:9]
            )
    return out


def _rel(a, b):
    return np.max(np.abs(a - b)) / np.max(np.abs(b))


@pytest.mark.parametrize("laws", LAWS)
@pytest.mark.parametrize("seed", [0, 1, 2])
def test_maxima_compiled_plain_and_formula_agree(seed, laws):
    law1, law2 = LAWS[laws]
    s = _system(law2, law1)
    x = _state(s, seed)
    ref = _oracle_maxima(s, x)
    comp = s.diagnostics.maxima(x).copy()
    plain = LineDiagnostics(s, plain=True).maxima(x).copy()
    assert s.diagnostics.compiled
    assert ref[0, 2] > 0.0 and ref[1, 0] > 0.0  # a node in the bed, a taut node
    assert _rel(comp, ref) < TOL
    assert _rel(plain, ref) < TOL


@pytest.mark.parametrize("laws", LAWS)
@pytest.mark.parametrize("balanced", [False, True])
def test_powers_compiled_plain_and_formula_agree(balanced, laws):
    law1, law2 = LAWS[laws]
    s = _system(law2, law1)
    x = _state(s, 3)
    s.update_time(0.7)
    if balanced:
        s.set_balance(_state(s, 4))
        s.update_time(0.7)
    s.udot.x.array[:] = np.random.default_rng(5).standard_normal(s.size) * 1e-3
    ref = _oracle_powers(s, x, s.udot.x.array)
    comp = s.diagnostics.powers(x).copy()
    plain = LineDiagnostics(s, plain=True).powers(x).copy()
    assert np.all(np.abs(ref) > 0.0)
    assert _rel(comp, ref) < 1e-11
    assert _rel(plain, ref) < 1e-11


@pytest.mark.parametrize("laws", LAWS)
def test_step_control_reads_the_maxima(laws):
    """stable_dt and the drag/friction eigenvalues from the maxima, as documented."""
    law1, law2 = LAWS[laws]
    s = _system(law2, law1)
    x = _state(s, 6)
    ref = _oracle_maxima(s, x)
    p2 = 2 * s.degree + 1
    dt = min(
        0.5 * ln.h / (np.sqrt(max(ref[k, 0], ln.spec.law.reference_stiffness) / 4.9) * p2)
        for k, ln in enumerate(s.lines)
    )
    law2 = s.lines[1].spec.law
    dt = min(dt, 0.5 * s.lines[1].h ** 2 * 4.9 / (law2.damping * p2**2))
    assert s.stable_dt(0.5, x) == pytest.approx(dt, rel=1e-13)
    eig = s.source_eigenvalues(x)
    drag0 = -1025.0 * 0.08 * max(1.0, np.pi * 0.1) * ref[0, 1] / 4.9
    fric = -0.5 * 3e6 * 0.08 * ref[0, 2] / (0.01 * 4.9)
    assert np.min(np.abs(eig - drag0)) < 1e-12 * abs(drag0)
    assert np.min(np.abs(eig - fric)) < 1e-12 * abs(fric)


def test_a_law_that_overrides_the_polynomial_is_refused():
    """A subclass of the polynomial Law that changes its tension would be ignored by the
    form (its constants) and the compiled loops (its coefficients): refused at once,
    naming the way out."""

    @dataclass(frozen=True)
    class Doubled(Law):
        def elastic(self, eps):
            return 2.0 * super().elastic(eps)

    with pytest.raises(TypeError, match="overrides elastic.*subclass fem_mooring.laws.Constit"):
        Doubled((1e6,))


def test_a_law_that_is_not_a_constitutive_law_is_refused():
    class Duck:
        coefficients = (1e6,)

    with pytest.raises(TypeError, match="not a fem_mooring.laws.ConstitutiveLaw; subclass it"):
        LineSpec("duck", 10.0, 2, Duck(), 1.0, 0.1, 1000.0)


def _oracle_energies(s, x):
    X = x.reshape(-1, 9)
    out = []
    for k, line in enumerate(s.lines):
        spec = line.spec
        nodes = s.line_nodes[k].ravel()
        w = s.node_weight[nodes]
        v, q = X[nodes, 3:6], X[nodes, 6:9]
        stretch = np.linalg.norm(q, axis=1)
        eps = np.maximum(stretch - 1.0, 0.0)
        kin = 0.5 * spec.gamma0 * np.sum(v * v, axis=1)
        ma = s.node_added_mass[nodes]
        t = q / stretch[:, None]
        vn = v - np.sum(t * v, axis=1)[:, None] * t
        kin = kin + 0.5 * ma * np.sum(vn * vn, axis=1)
        W = _strain_energy(spec.law, eps)
        wg = spec.gamma0 * 9.81 * (1.0 - 1025.0 / spec.density) if "gravity" in spec.terms else 0
        out.append([w @ kin, w @ W, w @ (wg * X[nodes, 2])])
    return np.array(out)


def _strain_energy(law, eps):
    """∫_0^ε T_e: the polynomial's closed form, adaptive quadrature (split at a knee) for
    another law."""
    if law.coefficients:
        return sum(c * eps ** (i + 2) / (i + 2) for i, c in enumerate(law.coefficients))
    out = []
    for e in eps:
        cut = min(getattr(law, "knee", e), e)
        parts = [(0.0, cut), (cut, e)]
        out.append(
            sum(quad(lambda x: float(law.elastic(x)), a, b, epsrel=1e-14)[0] for a, b in parts)
        )
    return np.array(out)


@pytest.mark.parametrize("laws", LAWS)
def test_energies_compiled_plain_and_formula_agree(laws):
    from fem_mooring.line import LineSpec as LS

    law1, law2 = LAWS[laws]
    s = _system(law2, law1)
    # the same lines with added mass (the normal-velocity part of the kinetic energy)
    specs = [LS(**{**ln.spec.__dict__}) for ln in s.lines]
    for sp in specs:
        sp.terms = {**sp.terms, "added_mass": {"cmn": 1.0}}
    s = CableSystem(specs, degree=3, env=Environment(depth=DEPTH))
    x = _state(s, 7)
    ref = _oracle_energies(s, x)
    comp = s.diagnostics.energies(x).copy()
    plain = LineDiagnostics(s, plain=True).energies(x).copy()
    assert np.all(np.abs(ref[:, :2]) > 0.0) and ref[0, 2] != 0.0 and ref[1, 2] == 0.0
    np.testing.assert_allclose(comp, ref, rtol=1e-12)
    np.testing.assert_allclose(plain, ref, rtol=1e-12)


def _oracle_end_tensions(s, x, qdot, ramp=0.0):
    """T = max(T_e(ε) + ξ r q·q_t/|q|, 0) for ε > 0 (else 0), r = min(ε/δ, 1), and T q/|q|
    at both ends of every line, from the end traces written out with NumPy."""
    X, Xd = x.reshape(-1, 9), qdot.reshape(-1, 9)
    T, tv = [], []
    for k, line in enumerate(s.lines):
        law = line.spec.law
        for which in (0, 1):
            cell = s.line_nodes[k][0 if which == 0 else -1]
            w = line.end_weights[which]
            q, qd = w @ X[cell, 6:9], w @ Xd[cell, 6:9]
            stretch = np.linalg.norm(q)
            eps = stretch - 1.0
            t = 0.0
            if eps > 0:
                r = min(eps / ramp, 1.0) if ramp else 1.0
                t = max(law.elastic(eps) + r * law.damping * np.dot(q, qd) / stretch, 0.0)
            T.append(t)
            tv.append(t * q / stretch)
    return np.array(T), np.array(tv)


@pytest.mark.parametrize("laws", LAWS)
@pytest.mark.parametrize("seed", [0, 1, 2])
@pytest.mark.parametrize("ramp", [0.0, 0.004])
def test_end_tensions_compiled_plain_queries_and_formula_agree(seed, laws, ramp):
    from fem_mooring.output import end_tension_vector

    law1, law2 = LAWS[laws]
    s = _system(law2, law1)
    s.slack_ramp = ramp
    x = _state(s, seed)
    qdot = np.random.default_rng(seed + 10).standard_normal(x.size) * 0.05
    s.udot.x.array[:] = qdot
    T, tv = s.diagnostics.end_tensions(x)
    Tp, tvp = LineDiagnostics(s, plain=True).end_tensions(x)
    To, tvo = _oracle_end_tensions(s, x, qdot, ramp)
    assert _rel(T, To) < TOL and _rel(tv, tvo) < TOL
    np.testing.assert_array_equal(T, Tp)
    np.testing.assert_array_equal(tv, tvp)
    # the per-end read-outs the recorder used to call: the trace summed by NumPy's matmul
    # (its order of the sum varies with the NumPy version), so equal to round-off, which
    # T(ε) amplifies by |q|/ε ≈ 100 at these strains
    for k in range(len(s.lines)):
        pair = [s.end_tension(k, 0, x), s.end_tension(k, 1, x)]
        np.testing.assert_allclose(T[2 * k : 2 * k + 2], pair, rtol=TOL, atol=0)
        vec = end_tension_vector(s, k, x, pair)
        np.testing.assert_allclose(tv[2 * k : 2 * k + 2], vec, rtol=TOL, atol=1e-9)


@pytest.mark.parametrize("laws", LAWS)
@pytest.mark.parametrize("seed", [0, 1, 2])
@pytest.mark.parametrize("ramp", [0.0, 0.004])
def test_end_forces_compiled_plain_and_queries_agree(seed, laws, ramp):
    law1, law2 = LAWS[laws]
    s = _system(law2, law1)
    s.slack_ramp = ramp
    x = _state(s, seed)
    s.udot.x.array[:] = np.random.default_rng(seed + 20).standard_normal(x.size) * 0.05
    for line in s.lines:  # end velocities of the motion ends, as a body would set them
        for end in line.ends:
            if hasattr(end, "velocity"):
                end.velocity.value[:] = np.random.default_rng(seed).standard_normal(3)
    F = s.diagnostics.end_forces(x)
    np.testing.assert_array_equal(F, LineDiagnostics(s, plain=True).end_forces(x))
    for k, line in enumerate(s.lines):
        for which in (0, 1):
            if not hasattr(line.ends[which], "velocity"):  # a force end: no holder
                continue
            ref = s.end_force(k, which, x)  # to round-off (see the test above)
            np.testing.assert_allclose(F[2 * k + which], ref, rtol=TOL, atol=1e-9)


def _leg_recorder(compiled_bodies: bool):
    """The seed leg (3 + default elements), its coupled system with the bodies compiled
    or in plain Python, a recorder of it and a perturbed state."""
    from fem_mooring.coupling import Attachment, CoupledSystem
    from fem_mooring.output import Recorder
    from fem_mooring.runner import build_bodies, prepare
    from fem_mooring.scene import load
    from tests.helpers import CASES
    from tests.unit.test_backend import _leg_state

    prep = prepare(load(CASES / "leg_D0_cyclic.toml", ["lines.line1.elements=3"]))
    dyn = prep.dynamic
    if not compiled_bodies:
        bodies = build_bodies(prep.scene, compiled=False)
        dyn = CoupledSystem(dyn.cable, bodies, [Attachment(*a) for a in prep.scene.attachments])
    rng = np.random.default_rng(5)
    x = _leg_state(prep) + 1e-3 * rng.normal(size=dyn.size)
    return dyn, Recorder(dyn), x


@pytest.mark.parametrize("compiled_bodies", [True, False])
def test_the_recorders_records_equal_the_queries_to_the_bit(compiled_bodies):
    """One output of the seed leg: every line's positions, velocities and strain (one
    gather of all lines' nodes) equal ``line_values`` and ``strain`` line by line, the end
    tensions ``end_tensions``, the attachment forces ``end_forces`` (the bodies' kinematics
    compiled in the read-out's call, or in Python before it); a later output leaves the
    earlier records unchanged."""
    dyn, rec, x = _leg_recorder(compiled_bodies)
    assert rec._readout.python_bodies is not compiled_bodies
    s, nc = dyn.cable, dyn.cable.size
    rec(0.5, x)
    T, tv = s.diagnostics.end_tensions(x[:nc])
    for k in range(len(s.lines)):
        vals = s.line_values(k, x[:nc])
        assert np.array_equal(rec.positions[k][0], vals[..., 0:3].reshape(-1, 3))
        assert np.array_equal(rec.velocities[k][0], vals[..., 3:6].reshape(-1, 3))
        assert np.array_equal(rec.strain[k][0], s.strain(k, x[:nc]).ravel())
        assert np.array_equal(rec.tension[k][0], T[2 * k : 2 * k + 2])
        assert np.array_equal(rec.tension_vector[k][0], tv[2 * k : 2 * k + 2])
    assert np.array_equal(rec.body_states[0][0], x[nc:])
    dyn.set_end_data(x)
    F = dyn.end_forces(x[:nc])
    # the trace formula compiled and through the per-end queries: round-off of the largest
    # force (NumPy 2.4 sums the end trace in another order)
    assert np.max(np.abs(rec.body_forces[0][0] - F[0])) <= 1e-12 * np.max(np.abs(F[0]))
    assert np.any(F[0] != 0.0)
    first = [a.copy() for a in (rec.positions[0][0], rec.strain[1][0])]
    rec(0.52, 1.01 * x)
    assert np.array_equal(rec.positions[0][0], first[0])
    assert np.array_equal(rec.strain[1][0], first[1])
    assert not np.array_equal(rec.positions[0][1], first[0])
    assert rec.times.tolist() == [0.5, 0.52]


@pytest.mark.parametrize("compiled_bodies", [True, False])
@pytest.mark.parametrize("bad", ["inf", "zero quaternion"])
def test_an_output_of_an_unusable_body_state_records_nan_forces(compiled_bodies, bad):
    """A body state that is not finite, or whose quaternion is zero, gets NaN attachment
    forces in its output (the lines' records are still computed), not an exception."""
    dyn, rec, x = _leg_recorder(compiled_bodies)
    nc = dyn.cable.size
    rec(0.0, x)
    y = x.copy()
    if bad == "inf":
        y[nc + 7] = np.inf
    else:
        y[nc + 3 : nc + 7] = 0.0
    rec(0.1, y)
    assert np.all(np.isnan(rec.body_forces[0][1]))
    assert np.all(np.isfinite(rec.tension[0][1]))
    assert np.array_equal(rec.body_states[0][1], y[nc:])
    assert np.all(np.isfinite(rec.body_forces[0][0]))


@pytest.mark.parametrize("laws", LAWS)
@pytest.mark.parametrize("ramp", [0.0, 0.004])
@pytest.mark.parametrize("plain", [False, True])
def test_the_output_readout_equals_the_separate_readouts_to_the_bit(laws, ramp, plain):
    """:class:`OutputReadout` (one call for the recorder) gives the end tensions, the
    holder forces and every node's r, v, ε of the separate read-outs, bit for bit, compiled
    and plain, with a law the loops do not evaluate too."""
    from fem_mooring.output_row import OutputReadout

    law1, law2 = LAWS[laws]
    s = _system(law2, law1)
    s.slack_ramp = ramp
    x = _state(s, 3)
    s.udot.x.array[:] = np.random.default_rng(30).standard_normal(x.size) * 0.05
    for line in s.lines:
        for end in line.ends:
            if hasattr(end, "velocity"):
                end.velocity.value[:] = np.random.default_rng(31).standard_normal(3)
    d = LineDiagnostics(s, plain=plain)
    T, tv, F, R, V, E = OutputReadout(d, plain=plain)(x)
    To, tvo = d.end_tensions(x)
    np.testing.assert_array_equal(T, To)
    np.testing.assert_array_equal(tv, tvo)
    np.testing.assert_array_equal(F, d.end_forces(x))
    X = s.nodal(x)[d.nodes]
    np.testing.assert_array_equal(R, X[:, 0:3])
    np.testing.assert_array_equal(V, X[:, 3:6])
    strain = np.concatenate([s.strain(k, x).ravel() for k in range(len(s.lines))])
    np.testing.assert_array_equal(E, strain)
    assert np.any(F != 0.0) and np.any(T != 0.0)
