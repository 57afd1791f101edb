"""Static solves of slack and taut lines against the closed-form elastic catenary.

Two families of slack ratios L/chord, each a line between two fixed points (P = 3):

* suspended (no seabed term): the rope of ``cases/catenary_slack.toml`` (γ0 = 90 kg/m,
  d = 0.3 m, EA = 3e8 N) from (0, 0, −90) to (150, 0, −20), L/chord = 1.0 … 2.0;
* grounded: the chain of ``cases/catenary_seabed.toml`` (γ0 = 126 kg/m, d = 0.144 m,
  EA = 1e8 N) from an anchor on its resting level on the seabed (depth 90 m, the penalty
  contact's static penetration w/(k_b d) = 2.5 mm below it) to (100, 0, 0),
  L/chord = 1.0 … 1.3.  A tensioned grounded equilibrium needs X > L − Z, here
  L/chord < 1.41.

Each asserts the horizontal and vertical tension components at both ends, taken from the
static flux (:func:`fem_mooring.statics.static_end_tension`), against
:mod:`fem_mooring.catenary`, and a bound on the Newton iterations.  The closed forms are
checked first against the end conditions, the catenary ODE, the independent
:func:`verification.analytic.elastic_catenary` and MoorPy.

Measured (DOLFINx 0.5.2, PETSc 3.18), relative to the largest end tension; Newton
iterations of all stages (stiffness and pseudo-transient continuation steps in brackets):

    suspended, N = 24   L/chord 1.00  1.25  1.50  1.75  2.00
      iterations                  1     3     3     4     7
      error                  5.6e-10 3.1e-7 8.6e-7 2.1e-6 5.3e-6
    suspended, N = 12    iterations 1, 4, 11, 37 (2), 51 (2); error ≤ 7.2e-5
    L/chord = 1.5, N = 12/24/48: error 2.4e-5, 8.6e-7, 5.6e-8
    grounded, N = 24    L/chord 1.00  1.10  1.20  1.30
      iterations                  1     3     9    19
      error                  1.1e-10 5.1e-5 2.1e-4 1.1e-3
    L/chord = 1.1, N = 12/24/48: error 1.2e-3, 5.1e-5, 1.5e-5

Slack grounded lines (H/T_max 4 % to 1 %, touchdown bend radius H/w = 3.8 to 1.0 m
against elements of 7.5 m at N = 24):

    L/chord                1.33        1.35        1.38
      N = 12           161 (4)      50 (2)     247 (3, 7)
      N = 24            60 (1)     119 (3)     278 (5, 7)
      N = 48            18          127 (3)     233 (3, 7)
      error, N = 24    2.6e-3      1.5e-3      1.2e-3

The grounded error is limited by the touchdown point inside an element (a kink of the
tangent's derivative) and, on fine meshes, by the penalty contact's transition length
(H/(k_b d))^½ ≈ 0.2–0.3 m, which the rigid-seabed closed form does not have.
"""

from __future__ import annotations

import math

import numpy as np
import pytest

from fem_mooring import catenary
from verification.analytic import elastic_catenary
from verification.statics_family import (
    CHAIN,
    DEPTH,
    ROPE,
    ends,
    static_line,
    tension_error,
    weight,
)

MAX_ITERATIONS = 60  # Newton iterations of one static solve, all stages
SUSPENDED = (1.0, 1.25, 1.5, 1.75, 2.0)
GROUNDED = (1.0, 1.1, 1.2, 1.3)
SLACK = (1.33, 1.35, 1.38)  # grounded, H/T_max 4 % to 1 %
SLACK_MAX_ITERATIONS = 400  # ≈ 1.5 × the most measured (278); a failure ends in NumericalFailure


# ------------------------------------------------------------------ closed forms -------


@pytest.mark.parametrize("ratio", [0.999, 1.0, 1.1, 1.5, 2.0, 4.0])
def test_suspended_closed_form(ratio):
    """End conditions to 1e-9 m and dx/ds = H/T + H/EA, dz/ds = V/T + V/EA at mid-span."""
    w, EA, X, Z = weight(ROPE), ROPE["ea"], 150.0, 70.0
    L = ratio * math.hypot(X, Z)
    c = catenary.suspended(L, w, EA, X, Z)
    x, z = c.position(np.array([L]))
    assert abs(x[0] - X) < 1e-9 and abs(z[0] - Z) < 1e-9
    s, h = 0.5 * L, 1e-3
    (x1, x2), (z1, z2) = c.position(np.array([s - h, s + h]))
    qx, qz = c.strain_vector(s)
    np.testing.assert_allclose([(x2 - x1) / (2 * h), (z2 - z1) / (2 * h)], [qx, qz], rtol=1e-7)
    assert c.end_tensions[2] - c.end_tensions[1] == pytest.approx(w * L, rel=1e-12)


@pytest.mark.parametrize("ratio", [1.03, 1.06, 1.1, 1.2, 1.3, 1.4])
def test_grounded_closed_form(ratio):
    """Anchor on the seabed: suspended up to L/chord ≈ 1.05, then grounded; both against
    the independent fsolve-based reference (1e-9)."""
    w, EA, X, Z = weight(CHAIN), CHAIN["ea"], 100.0, 90.0
    L = ratio * math.hypot(X, Z)
    placed = catenary.between([0, 0, -DEPTH], [X, 0, Z - DEPTH], L, w, EA, seabed_z=-DEPTH)
    c = placed.catenary
    assert (c.grounded_length > 0.0) == (ratio > 1.05)
    assert c.V0 >= 0.0  # never below the seabed
    H, V = elastic_catenary(X, Z, L, EA, w)
    assert c.H == pytest.approx(H, rel=1e-9)
    assert c.end_tensions[2] == pytest.approx(V, rel=1e-9)
    np.testing.assert_allclose(placed.position(np.array([L]))[0], [X, 0, Z - DEPTH], atol=1e-9)


def test_suspended_against_moorpy():
    """MoorPy's catenary with the anchor lifted off the seabed (CB < 0) gives the same
    fairlead forces."""
    cat = pytest.importorskip("moorpy.Catenary").catenary
    w, EA, X, Z = weight(ROPE), ROPE["ea"], 150.0, 70.0
    L = 1.5 * math.hypot(X, Z)
    c = catenary.suspended(L, w, EA, X, Z)
    fx, fz = cat(X, Z, L, EA, w, CB=-1000.0, Tol=1e-12, MaxIter=500)[2:4]
    assert abs(fx) == pytest.approx(c.H, rel=1e-6)
    assert abs(fz) == pytest.approx(c.end_tensions[2], rel=1e-6)


def test_reversed_line_is_the_same_catenary():
    """A line from the fairlead (s = 0) to the anchor (s = L) is the same catenary run
    backwards: r(s) and −q(s), and the tension vector along s changes sign."""
    w, EA = weight(CHAIN), CHAIN["ea"]
    A, B = np.array([0.0, 0.0, -DEPTH]), np.array([100.0, 0.0, 0.0])
    L = 1.2 * float(np.linalg.norm(B - A))
    fwd = catenary.between(A, B, L, w, EA, seabed_z=-DEPTH)
    back = catenary.between(B, A, L, w, EA, seabed_z=-DEPTH)
    s = np.linspace(0.0, L, 9)
    np.testing.assert_allclose(back.position(s), fwd.position(L - s), atol=1e-9)
    np.testing.assert_allclose(back.strain_vector(s), -fwd.strain_vector(L - s), atol=1e-12)
    np.testing.assert_allclose(back.tension_vector(s), -fwd.tension_vector(L - s), rtol=1e-12)


def test_no_tensioned_equilibrium():
    """A grounded line longer than X + Z has none: one clear error."""
    with pytest.raises(ValueError, match="pile up"):
        catenary.grounded(200.0, 1000.0, 1e8, 100.0, 90.0)


# ------------------------------------------------------------------ FE statics ---------


@pytest.mark.parametrize("ratio", SUSPENDED)
def test_suspended_family(ratio):
    """N = 24: converged within MAX_ITERATIONS, (H, V) at both ends within 2e-5."""
    system, solver, x, placed = static_line(ratio, 24, grounded=False)
    assert solver.iterations <= MAX_ITERATIONS
    assert placed.catenary.grounded_length == 0.0
    assert tension_error(system, x, placed) < 2e-5


@pytest.mark.parametrize("ratio", SUSPENDED)
def test_suspended_family_coarse(ratio):
    """N = 12 (the mesh of the reported failure): converged within MAX_ITERATIONS."""
    system, solver, x, placed = static_line(ratio, 12, grounded=False)
    assert solver.iterations <= MAX_ITERATIONS
    assert tension_error(system, x, placed) < 2e-4


@pytest.mark.parametrize("ratio", GROUNDED)
def test_grounded_family(ratio):
    """N = 24: converged within MAX_ITERATIONS, (H, V) at both ends within 3e-3."""
    system, solver, x, placed = static_line(ratio, 24, grounded=True)
    assert solver.iterations <= MAX_ITERATIONS
    assert (placed.catenary.grounded_length > 0.0) == (ratio > 1.0)
    assert tension_error(system, x, placed) < 3e-3


@pytest.mark.parametrize("elements", [12, 24, 48])
@pytest.mark.parametrize("ratio", SLACK)
def test_slack_grounded_lines_converge(ratio, elements):
    """Touchdown bend radius H/w of 3.8 to 1.0 m, below the element length (15, 7.5 and
    3.7 m): the statics converge (table above) with (H, V) at both ends within 2e-2
    (N = 12) and 3e-3 (N = 24, 48)."""
    system, solver, x, placed = static_line(ratio, elements, grounded=True)
    assert solver.iterations <= SLACK_MAX_ITERATIONS
    assert placed.catenary.grounded_length > 0.0
    assert tension_error(system, x, placed) < (2e-2 if elements == 12 else 3e-3)


@pytest.mark.parametrize(("grounded", "ratio", "factor"), [(False, 1.5, 8.0), (True, 1.1, 2.0)])
def test_error_falls_with_refinement(grounded, ratio, factor):
    """N = 12, 24, 48: every doubling lowers the tension error at least ``factor`` times
    (suspended: rate ≥ 3 for P = 3; grounded: the touchdown kink and the penalty
    contact's transition length limit it)."""
    errs = []
    for n in (12, 24, 48):
        system, _, x, placed = static_line(ratio, n, grounded)
        errs.append(tension_error(system, x, placed))
    assert errs[0] > factor * errs[1] and errs[1] > factor * errs[2], errs


# ------------------------------------------------------------------ at rest ------------

SOFT = {"rope": 3e6, "chain": 1e6}  # EA [N] of the stepped families: 10 s in a few seconds
REST = [
    (False, 2.0),
    (True, 1.3),
    pytest.param(False, 1.0, marks=pytest.mark.slow),
    pytest.param(False, 1.25, marks=pytest.mark.slow),
    pytest.param(False, 1.5, marks=pytest.mark.slow),
    pytest.param(False, 1.75, marks=pytest.mark.slow),
    pytest.param(True, 1.0, marks=pytest.mark.slow),
    pytest.param(True, 1.1, marks=pytest.mark.slow),
    pytest.param(True, 1.2, marks=pytest.mark.slow),
]


@pytest.mark.parametrize(("grounded", "ratio"), REST)
def test_static_state_stays_at_rest(monkeypatch, grounded, ratio):
    """10 s of SSP-RK3 (CFL 0.5) from the balanced static state (N = 12): the kinetic
    energy stays below 1e-15 of the strain energy and no node moves by 1e-9 m.

    Measured (EA = 3e6 N rope, 1e6 N chain): largest kinetic energy 5e-20 J (suspended
    L/chord = 1.0, strain energy 5.4e4 J) and 2e-21 J (grounded), 930–1860 steps.
    """
    from fem_mooring.energy import line_energy
    from fem_mooring.timestepping import Integrator

    monkeypatch.setitem(CHAIN if grounded else ROPE, "ea", SOFT["chain" if grounded else "rope"])
    system, _, x0, _ = static_line(ratio, 12, grounded)
    system.set_balance(x0)
    kin, moved = [], []

    def record(t, x):
        kin.append(line_energy(system, x, 0)["kinetic"])
        moved.append(float(np.abs(x - x0).reshape(-1, 9)[:, 0:3].max()))

    Integrator(system, ts_type="ssp", cfl=0.5).run(x0, 0.0, np.linspace(0, 10, 11)[1:], record)
    assert len(kin) == 11  # t = 0 and the 10 output times
    assert max(kin) < 1e-15 * line_energy(system, x0, 0)["strain"]
    assert max(moved) < 1e-9


def test_unbalanced_static_state_moves():
    """Without the balance the static state is not a rest state of the dynamics: the
    rope of the reported energy-guard stop (L = 180 m, N = 12, EA = 3e8 N) starts with
    accelerations of about 5 m/s² (measured 4.95 m/s²); with it, exactly zero."""
    system, _, x0, _ = static_line(
        180.0 / float(np.linalg.norm(np.subtract(*ends(False)))), 12, False
    )
    out = np.empty_like(x0)
    system.rhs(0.0, x0, out)
    assert np.abs(out.reshape(-1, 9)[:, 3:6]).max() > 1.0
    system.set_balance(x0)
    system.rhs(0.0, x0, out)
    assert not np.any(out)
