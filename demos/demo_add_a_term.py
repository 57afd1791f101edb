# %% [markdown]
# # Adding a physical term: a linear seabed damper, with its MMS check
#
# Every distributed force of the cable equation (paper Eq. 1,
# $\gamma_0 r_{tt} = \partial_s(T q/|q|) + f$) is a small object in `fem_mooring/terms.py`
# whose `force(state)` returns $f$ [N per unstretched metre] as a UFL expression of the
# line's state: position $r$, velocity $v$, $q = r_s$, time, the line's constants and the
# environment. The DG system adds $\int f\cdot\varphi_v\,ds$ to the momentum residual of
# every line that lists the term, so the solver, the time stepping and both evaluation
# backends take a new term with no edit (`docs/theory.md` §3, §9).
#
# **The term.** A line lying on a soft seabed meets a lateral soil resistance. The
# built-in `seabed` term models it by regularised Coulomb friction. Here is a linear
# alternative, a viscous damper acting on the horizontal velocity $v_h = (v_x, v_y, 0)$
# wherever the line penetrates the seabed $z_b$ (penetration $p = z_b - r_z > 0$):
#
# $$ f = -\,c_s\, d\; v_h\; H(p), $$
#
# with $c_s$ [Pa·s/m] the damping per unit diameter (the convention of the seabed
# constants, MoorDyn's), $d$ the line's diameter and $H$ the Heaviside function.
#
# **The check.** The method of manufactured solutions (`verification/mms.py`) picks an
# exact motion $r_e(s, t)$ (here one that slides along the seabed, in contact everywhere),
# derives $v_e$, $q_e$, $a_e$ symbolically and adds the source
#
# $$ S = \gamma_0 a_e - \partial_s\!\left(T(\varepsilon_e)\, q_e/|q_e|\right) - f(r_e, v_e, q_e) $$
#
# to the momentum equation, built from the *same* term object. The discrete solution
# then converges to $r_e$ at the scheme's order: $P + 1$ in the $L^2$ norm for the
# upwind-type LLF flux (odd $P$; even $P$ approach it from below, see
# `demo_convergence.py`). A term whose UFL were not differentiable, or not evaluated on
# the right fields, would show a lower order. The MMS does not check the *physics* of
# the formula (a wrong sign would converge just as well to its own manufactured
# solution), so a unit check of the force on a known state comes first.

# %%
import json
import os
from pathlib import Path

import matplotlib

matplotlib.use("Agg")
import matplotlib.pyplot as plt
import numpy as np
import ufl

from fem_mooring.console import setup_logging
from fem_mooring.laws import make_law
from fem_mooring.line import EndSpec, LineSpec
from fem_mooring.system import CableSystem, Environment
from fem_mooring.terms import Term, register_term
from verification import mms

setup_logging()  # the form compiler's build log: warnings only
ROOT = Path(__file__).resolve().parents[1]
SMALL = os.environ.get("FEM_MOORING_DEMO_SIZE", "full") == "small"
FIGURES = Path(os.environ.get("FEM_MOORING_DEMO_FIGURES", ROOT / "docs" / "demos"))
FIGURES.mkdir(parents=True, exist_ok=True)
DEGREES = (1, 2) if SMALL else (1, 2, 3)
ELEMENTS = (8, 16) if SMALL else (4, 8, 16, 32)

# %% [markdown]
# ## The term
#
# A subclass of `Term` with a `name` and a `force`; `register_term` makes it buildable by
# that name, so a `LineSpec` may list it in `terms` with its parameters.


# %%
@register_term
class SeabedDamper(Term):
    """Linear lateral seabed damping f = −c_s d v_h where the line penetrates the seabed.

    Args:
        damping: c_s [Pa s/m], per unit diameter.
    """

    name = "seabed_damper"

    def __init__(self, damping: float):
        self.cs = damping

    def force(self, st):
        """Force per unit unstretched length [N/m] (UFL 3-vector)."""
        penetration = st.env.seabed_z - st.r[2]
        vh = ufl.as_vector((st.v[0], st.v[1], 0.0))
        contact = ufl.conditional(ufl.gt(penetration, 0.0), 1.0, 0.0)
        return -contact * self.cs * st.props.diameter * vh


# %% [markdown]
# ## A unit check of the formula
#
# A slack straight line ($|q| = 1$, so $T = 0$) resting 5 cm into the seabed with free ends
# and a uniform velocity: the momentum rows of the right-hand side $M^{-1}R$ are then
# $f/\gamma_0$ at every node, $-c_s d\, v_h/\gamma_0$, and zero for a line above the seabed.

# %%
CS, DIAMETER, GAMMA0, DEPTH = 2.0e3, 0.03, 1.0, 50.0  # [Pa s/m], [m], [kg/m], [m]


def resting_line(z: float) -> tuple[CableSystem, np.ndarray]:
    """A 10 m slack line at height z [m] moving at v = (0.1, −0.05, 0.02) m/s; (system, x)."""
    spec = LineSpec(
        name="bed",
        length=10.0,
        elements=4,
        law=make_law("linear", EA=100.0),
        gamma0=GAMMA0,
        diameter=DIAMETER,
        density=3000.0,
        terms={"seabed_damper": {"damping": CS}},
        start=EndSpec("free"),
        end=EndSpec("free"),
    )
    system = CableSystem([spec], degree=2, env=Environment(depth=DEPTH))
    nodes, s = system.line_nodes[0], system.lines[0].s_nodes
    x = np.zeros((system.n_nodes, 9))
    x[nodes, 0], x[nodes, 2] = s, z
    x[nodes, 3:6] = (0.1, -0.05, 0.02)
    x[nodes, 6] = 1.0
    return system, x.ravel()


velocity = np.array([0.1, -0.05, 0.02])
expected = -CS * DIAMETER * velocity * np.array([1.0, 1.0, 0.0]) / GAMMA0
unit_errors = []
for z, want in ((-DEPTH - 0.05, expected), (-DEPTH + 1.0, np.zeros(3))):
    system, x = resting_line(z)
    out = np.zeros_like(x)
    system.rhs(0.0, x, out)
    acc = out.reshape(-1, 9)[system.line_nodes[0].ravel(), 3:6]
    unit_errors.append(float(np.max(np.abs(acc - want))))
    print(f"z = {z:+.2f} m: v_t at the nodes {acc[0]}, expected {want}")
print(f"largest deviation {max(unit_errors):.1e} m/s^2")

# %% [markdown]
# ## The manufactured solution
#
# `mms.Case` names the terms and their parameters and the kind of exact solution
# (`"seabed"`: $r_e$ 5 cm below $z_b = -50$ m, sliding along $x$ at 0.2 m/s with a
# travelling wiggle of 3 cm); `mms.solve` builds the system with the source and the exact
# end motions, integrates to $t = 0.25$ s with a fifth-order Runge–Kutta method (so that
# the spatial error dominates) and returns the $L^2$ errors of $r$ and $v$.
# `mms.add_rates` gives the observed order $\log_2(e_N/e_{2N})$ between meshes.

# %%
case = mms.Case("seabed_damper", terms={"seabed_damper": {"damping": CS}}, solution="seabed")
records = mms.add_rates([mms.solve(case, p, n) for p in DEGREES for n in ELEMENTS])
print(mms.format_table(records))
final = {p: [r for r in records if r["degree"] == p][-1] for p in DEGREES}

# %% [markdown]
# ## Errors against the mesh
#
# On a log–log plot the errors fall on lines of slope $-(P + 1)$ (dotted).

# %%
fig, ax = plt.subplots(figsize=(5.5, 4))
for p in DEGREES:
    rs = [r for r in records if r["degree"] == p]
    n = np.array([r["elements"] for r in rs])
    e = np.array([r["error_r"] for r in rs])
    ax.loglog(n, e, "o-", label=f"P = {p}, order {final[p]['rate_r']:.2f}")
    ax.loglog(n, e[0] * (n / n[0]) ** -(p + 1.0), "k:", lw=0.8)
ax.set(xlabel="elements N", ylabel="$L^2$ error of r [m]", title="seabed_damper: MMS")
ax.legend()
fig.tight_layout()
fig.savefig(FIGURES / "add_a_term_mms.png", dpi=110)

# %% [markdown]
# ## What this demo checks
#
# The force on a known state is the formula's to round-off, and the observed order of
# the manufactured solution between the two finest meshes reaches $P + 1 - 0.3$ for $r$
# and $v$ (the margin of `tests/verification/test_mms.py`).

# %%
results = {
    "unit_error": max(unit_errors),
    "rates_r": {p: final[p]["rate_r"] for p in DEGREES},
    "rates_v": {p: final[p]["rate_v"] for p in DEGREES},
    "errors_r": {p: final[p]["error_r"] for p in DEGREES},
}
print(json.dumps(results, indent=1))
if os.environ.get("FEM_MOORING_DEMO_RESULTS"):
    Path(os.environ["FEM_MOORING_DEMO_RESULTS"]).write_text(json.dumps(results))
assert max(unit_errors) < 1e-12 * np.max(np.abs(expected)), unit_errors
for p in DEGREES:
    assert final[p]["rate_r"] >= p + 1 - 0.3, (p, final[p])
    assert final[p]["rate_v"] >= p + 1 - 0.3, (p, final[p])
