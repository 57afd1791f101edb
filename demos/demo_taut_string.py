# %% [markdown]
# # A taut string, written out: the DG form of the cable equation step by step
#
# A string of unstretched length $L = 10$ m, $EA = 100$ N, $\gamma_0 = 1$ kg/m is held
# between two fixed points $11$ m apart (strain $\varepsilon_0 = 0.1$, tension
# $T_0 = 10$ N) and released from its first half-sine mode, 1 cm along $y$
# (`cases/plucked_string.toml`). This demo writes the discrete form of the cable equation
# (paper Eqs. 1–2, `docs/theory.md` §1 and §4) for this string in UFL by hand, steps it
# with PETSc TS, compares the period with the closed form, and then shows that the
# project's own `CableSystem` computes the same states.
#
# **The equations.** On the unstretched coordinate $s \in [0, L]$ the position $r(s, t)$
# obeys $\gamma_0 r_{tt} = \partial_s\left(T(\varepsilon)\, q/|q|\right)$ with
# $q = r_s$, $\varepsilon = |q| - 1$, $T = EA\,\varepsilon$. As a first-order system in
# $u = (r, v, q)$, $v = r_t$:
#
# $$ r_t = v, \qquad q_t - v_s = 0, \qquad \gamma_0 v_t - \partial_s\!\left(T\, q/|q|\right) = 0 .$$
#
# The last two are a conservation law $U_t + F(U)_s = 0$ for $U = (q, \gamma_0 v)$ with the
# flux $F = (-v,\, -T q/|q|)$.
#
# **Discontinuous Galerkin.** Each component is a polynomial of degree $P$ on each of the
# $N$ elements, discontinuous across them. Multiplying by a test function $\varphi$ and
# integrating by parts element by element gives
#
# $$ \int q_t\cdot\varphi_q = -\int v\cdot\varphi_q'
#    - \sum_{\text{facets}} \hat F_q \cdot [\![\varphi_q]\!], $$
#
# $$ \int \gamma_0 v_t\cdot\varphi_v = -\int T\tfrac{q}{|q|}\cdot\varphi_v'
#    - \sum_{\text{facets}} \hat F_v\cdot[\![\varphi_v]\!] + \text{ends}, $$
#
# where $[\![\varphi]\!] = \varphi^+ - \varphi^-$ and $\hat F$ is the numerical flux on a
# facet with normal $n^+$. The **local Lax–Friedrichs** (LLF) flux averages the two traces
# and adds a jump penalty scaled by the largest wave speed
# $\lambda = \sqrt{\max(dT/d\varepsilon, EA)/\gamma_0}$:
#
# $$ \hat F_q = -\{v\}\, n^+ + \tfrac12 \lambda\, (q^+ - q^-), \qquad
#    \hat F_v = -\{T q/|q|\}\, n^+ + \tfrac12 \lambda \gamma_0\, (v^+ - v^-). $$
#
# A fixed end enters through the same flux with the ghost state $v_e = -v$, $q_e = q$: the
# momentum equation receives $T q/|q|\, n - \lambda\gamma_0 v$ there and the strain
# equation nothing (`docs/theory.md` §4, "Boundary data").
#
# **Mass lumping at Gauss nodes.** The nodes of each element are the $P + 1$ Gauss–Legendre
# points, and the mass integrals $\int u_t\cdot\varphi_i$ use the $(P+1)$-point Gauss rule.
# The Lagrange basis is then orthogonal on that rule, so the mass matrix is *exactly*
# diagonal, $M_{ii} = w_i$ (the Gauss weight times the Jacobian), without any
# approximation: the rule is exact for polynomials of degree $2P + 1 \ge 2P$. The
# semi-discrete system $M u_t = R(u)$ is solved by a division, $u_t = R(u)/w$.
#
# **Time stepping.** PETSc's `TS` integrates $u_t = R(u)/w$ with the three-stage-order,
# four-stage strong-stability-preserving Runge–Kutta method (`ssp`/`rks3`) at the step
# $\Delta t = \mathrm{CFL}\; h / (\lambda (2P + 1))$ with CFL = 0.5.
#
# **The reference.** The transverse mode $n$ of a taut string has the period
# $T_n = 2\ell/(n c_t)$ with the stretched length $\ell = L(1 + \varepsilon_0)$ and the
# transverse wave speed $c_t = \sqrt{T_0/\gamma}$, $\gamma = \gamma_0/(1 + \varepsilon_0)$:
# $T_1 = 2L\sqrt{\gamma_0(1 + \varepsilon_0)/T_0} = 6.633$ s.

# %%
import json
import os
import time
from pathlib import Path

import matplotlib

matplotlib.use("Agg")
import matplotlib.pyplot as plt
import numpy as np
import ufl
from dolfinx import fem
from petsc4py import PETSc

from fem_mooring import compat
from fem_mooring.console import setup_logging
from fem_mooring.runner import initial_state, prepare
from fem_mooring.scene import load
from fem_mooring.timestepping import Integrator
from verification.analytic import taut_string_period

setup_logging()  # the form compiler's build log: warnings only
ROOT = Path(__file__).resolve().parents[1]
SMALL = os.environ.get("FEM_MOORING_DEMO_SIZE", "full") == "small"
FIGURES = Path(os.environ.get("FEM_MOORING_DEMO_FIGURES", ROOT / "docs" / "demos"))
FIGURES.mkdir(parents=True, exist_ok=True)

P, N = (3, 4) if SMALL else (4, 8)  # degree, elements
PERIODS = 1.3 if SMALL else 2.2  # simulated periods: 3 or 4 zero crossings
L, EA, GAMMA0, SPAN, AMPLITUDE = 10.0, 100.0, 1.0, 11.0, 0.01  # [m], [N], [kg/m], [m], [m]
EPS0 = SPAN / L - 1.0
T0 = EA * EPS0
T_EXACT = taut_string_period(L, GAMMA0, T0, EPS0)
print(f"P = {P}, N = {N}; exact period {T_EXACT:.6f} s")

# %% [markdown]
# ## The mesh, the space and the state
#
# One interval mesh of $[0, L]$, a DG($P$) space of 9-vectors $u = (r, v, q)$ with its
# nodes at Gauss points (`compat.dg_vector_space` chooses basix's `gl_warped` Lagrange
# variant, whose nodes for a discontinuous space are the Gauss–Legendre points).

# %%
points = np.linspace(0.0, L, N + 1)
cells = np.array([[i, i + 1] for i in range(N)], dtype=np.int64)
mesh = compat.interval_mesh(points, cells)
V = compat.dg_vector_space(mesh, P, 9)
u = fem.Function(V)
phi = ufl.TestFunction(V)


def vec(w, a):
    """Components a..a+2 of a 9-vector field as a UFL 3-vector."""
    return ufl.as_vector([w[a + i] for i in range(3)])


r, v, q = vec(u, 0), vec(u, 3), vec(u, 6)
pr, pv, pq = vec(phi, 0), vec(phi, 3), vec(phi, 6)

# %% [markdown]
# ## The residual $R(u)$ in UFL
#
# Tension and its wave speed; then the three equations with the LLF flux on the interior
# facets (`dS`) and the fixed ends on the boundary (`ds`). Volume terms use a rule of
# degree $2P + 2$, as the project does.

# %%
stretch = ufl.sqrt(ufl.dot(q, q))
strain = stretch - 1.0
T = ufl.max_value(EA * strain, 0.0)  # a rope cannot push
Tvec = T / stretch * q  # tension vector T q/|q|
lam = float(np.sqrt(EA / GAMMA0))  # LLF wave speed: the axial speed (a linear law)

n = ufl.FacetNormal(mesh)[0]
npl = n("+")
dx = ufl.dx(metadata={"quadrature_degree": 2 * P + 2})
dS = ufl.dS(metadata={"quadrature_degree": 2 * P + 2})
ds = ufl.ds(metadata={"quadrature_degree": 2 * P + 2})

R_r = ufl.inner(v, pr) * dx
Fq = -ufl.avg(v) * npl + 0.5 * lam * (q("+") - q("-"))
R_q = -ufl.inner(v, pq.dx(0)) * dx - ufl.inner(Fq, pq("+") - pq("-")) * dS
Fv = -ufl.avg(Tvec) * npl + 0.5 * lam * GAMMA0 * (v("+") - v("-"))
R_v = -ufl.inner(Tvec, pv.dx(0)) * dx - ufl.inner(Fv, pv("+") - pv("-")) * dS
R_v += ufl.inner(Tvec * n - lam * GAMMA0 * v, pv) * ds  # fixed ends: ghost v_e = -v
residual = compat.compile_form(R_r + R_q + R_v)

# %% [markdown]
# ## The lumped mass
#
# Assembling $\int \mathbf{1}\cdot\varphi_i$ with the $(P+1)$-point Gauss rule (degree
# $2P + 1$) gives the diagonal $w_i$; the momentum rows carry $\gamma_0$.

# %%
dxm = ufl.dx(metadata={"quadrature_degree": 2 * P + 1})
ones = ufl.as_vector([1.0] * 9)
weight_form = compat.compile_form(ufl.inner(ones, phi) * dxm)
weights = compat.assemble_vector(compat.create_vector(weight_form), weight_form).getArray()
mass = weights.reshape(-1, 9).copy()
mass[:, 3:6] *= GAMMA0
inv_mass = 1.0 / mass.ravel()
# check: the full consistent mass matrix on the Gauss rule is diagonal
du = ufl.TrialFunction(V)
mass_form = compat.compile_form(ufl.inner(du, phi) * dxm)
Mfull = compat.assemble_matrix(compat.create_matrix(mass_form), mass_form)
Md = Mfull.convert("dense").getDenseArray()
off_diagonal = np.max(np.abs(Md - np.diag(np.diag(Md))))
print(f"largest off-diagonal mass entry: {off_diagonal:.1e} (diagonal {np.diag(Md).max():.3f})")

# %% [markdown]
# ## PETSc TS on $u_t = R(u)/w$
#
# The right-hand side callback copies the state into the UFL coefficient, assembles $R$
# and divides by the lumped mass. The initial state: the straight string plus the half
# sine $a \sin(\pi s/L)\,\hat y$, with $q = r_s$ and $v = 0$, interpolated at the nodes.

# %%
b = compat.create_vector(residual)


def rhs(ts, t, X, F):
    """PETSc RHS callback: F = M⁻¹ R(X)."""
    u.x.array[:] = X.getArray(readonly=True)
    compat.assemble_vector(b, residual)
    F.getArray()[:] = b.getArray() * inv_mass


s_nodes = compat.dof_coordinates(V)  # one coordinate per node (block of 9)
k = np.pi / L
x0 = np.zeros((s_nodes.size, 9))
x0[:, 0] = SPAN / L * s_nodes
x0[:, 1] = AMPLITUDE * np.sin(k * s_nodes)
x0[:, 6] = SPAN / L
x0[:, 7] = AMPLITUDE * k * np.cos(k * s_nodes)
x0 = x0.ravel()

h = L / N
dt_cfl = 0.5 * h / (lam * (2 * P + 1))
every = 5  # record every 5 steps
n_out = int(np.ceil(PERIODS * T_EXACT / (every * dt_cfl)))
dt = PERIODS * T_EXACT / (every * n_out)  # at most the CFL step, landing on the outputs
times = dt * every * np.arange(n_out + 1)

opts = PETSc.Options("demo_")  # the method, as PETSc options under a prefix
opts.setValue("ts_type", "ssp")
opts.setValue("ts_ssp_type", "rks3")
opts.setValue("ts_ssp_nstages", 4)
# PETSc 3.25 renamed -ts_ssp_nstages to -ts_ssp_num_stages (and ignores the old name);
# fem_mooring.compat sets the new name beside the old one on such a PETSc
compat.alias_petsc_options(opts, [])
ts = PETSc.TS().create(comm=PETSc.COMM_SELF)
ts.setOptionsPrefix("demo_")
ts.setFromOptions()
X = PETSc.Vec().createSeq(x0.size)
ts.setRHSFunction(rhs, X.duplicate())
ts.setTimeStep(dt)
ts.setMaxTime(times[-1])
ts.setMaxSteps(10**9)
ts.setExactFinalTime(PETSc.TS.ExactFinalTime.MATCHSTEP)
own = [x0.copy()]


def monitor(ts, step, t, X):
    """Record the state every ``every`` steps."""
    if step > 0 and step % every == 0:
        own.append(X.getArray(readonly=True).copy())


ts.setMonitor(monitor)
X.getArray()[:] = x0
t_wall = time.perf_counter()
ts.solve(X)
own = np.array(own)
print(f"{ts.getStepNumber()} steps of dt = {dt:.3e} s in {time.perf_counter() - t_wall:.1f} s")

# %% [markdown]
# ## The period
#
# The modal amplitude $a_1(t) = \frac{2}{L}\int_0^L y\, \sin(\pi s/L)\, ds$ is evaluated by
# the nodal Gauss rule. Its zero crossings $t_k$ (a local cubic through four samples)
# are fitted by $t_k = t_0 + k\,T/2$.


# %%
def modal_amplitude(states):
    """a_1(t) [m] of recorded states (rows), by the nodal Gauss rule."""
    y = states.reshape(len(states), -1, 9)[:, :, 1]
    return (2.0 / L) * (y * np.sin(k * s_nodes)) @ weights.reshape(-1, 9)[:, 1]


def zero_crossings(t, a):
    """Times where a(t) changes sign, from a cubic through the four nearest samples."""
    out = []
    for i in np.nonzero(np.sign(a[:-1]) * np.sign(a[1:]) < 0)[0]:
        j = slice(max(i - 1, 0), i + 3)
        roots = np.roots(np.polyfit(t[j] - t[i], a[j], 3))
        roots = roots[np.isreal(roots)].real
        out.append(t[i] + roots[np.argmin(np.abs(roots - 0.5 * (t[i + 1] - t[i])))])
    return np.array(out)


amp = modal_amplitude(own)
crossings = zero_crossings(times, amp)
period = 2.0 * np.polyfit(np.arange(len(crossings)), crossings, 1)[0]
period_error = period / T_EXACT - 1.0
print(f"{len(crossings)} zero crossings; period {period:.6f} s, exact {T_EXACT:.6f} s")
print(f"relative period error {period_error:.2e}")

# %% [markdown]
# ## The same string through the project's `CableSystem`
#
# `cases/plucked_string.toml` describes this string. The runner builds its `CableSystem`
# (the same form, assembled from `terms.py` and `ends.py` objects), solves the statics
# (the straight string) and adds the initial half sine; the project's `Integrator` then
# steps it with the same TS method and step. Its nodes are matched with ours by their
# coordinate $s$.

# %%
sets = [f"lines.0.elements={N}", f"discretisation.degree={P}"]
prep = prepare(load(ROOT / "cases" / "plucked_string.toml", sets))
system = prep.system
xs = initial_state(prep, log=print)
s_sys = system.line_meshes[0].offset  # mesh coordinate of s = 0
s_system = (compat.dof_coordinates(system.V) - s_sys)[system.line_nodes[0].ravel()]
match = np.array([np.argmin(np.abs(s_system - s)) for s in s_nodes])  # ours -> theirs
assert np.allclose(s_system[match], s_nodes, atol=1e-12)
nodes = system.line_nodes[0].ravel()[match]
print(f"initial states differ by {np.max(np.abs(xs.reshape(-1, 9)[nodes].ravel() - x0)):.1e}")

project = []
integ = Integrator(system, ts_type="ssp", dt=dt)
integ.run(xs, 0.0, times, lambda t, x: project.append(x.reshape(-1, 9)[nodes].ravel().copy()))
project = np.array(project)
difference = np.max(np.abs(project - own)) / AMPLITUDE
amp_project = modal_amplitude(project)
period_project = (
    2.0 * np.polyfit(np.arange(len(crossings)), zero_crossings(times, amp_project), 1)[0]
)
print(f"largest state difference over the run: {difference:.1e} of the amplitude")
print(f"CableSystem period {period_project:.6f} s")

# %% [markdown]
# ## The shape
#
# The string at eight instants of the first period (the transverse displacement along
# $s$, from each element's nodal polynomial), and the modal amplitude against the exact
# standing wave $a \cos(2\pi t/T_1)$.

# %%
fig, (ax1, ax2) = plt.subplots(1, 2, figsize=(10, 3.8))
cell_s = s_nodes.reshape(N, P + 1)
srt = np.argsort(cell_s, axis=1)
cell_s = np.take_along_axis(cell_s, srt, axis=1)
one_period = np.searchsorted(times, T_EXACT)
for j in np.linspace(0, one_period, 8, endpoint=False).astype(int):
    y = np.take_along_axis(own[j].reshape(-1, 9)[:, 1].reshape(N, P + 1), srt, axis=1)
    colour = plt.cm.viridis(j / one_period)
    for e in range(N):  # each element's polynomial through its Gauss nodes
        xi = np.linspace(e * h, (e + 1) * h, 20)
        ax1.plot(xi, 100 * np.polyval(np.polyfit(cell_s[e], y[e], P), xi), color=colour)
ax1.set(xlabel="s [m]", ylabel="y [cm]", title=f"shape over one period (P = {P}, N = {N})")
ax2.plot(times, 100 * amp, label="DG (own form)")
ax2.plot(times, 100 * amp_project, "--", label="CableSystem")
ax2.plot(times, 100 * AMPLITUDE * np.cos(2 * np.pi * times / T_EXACT), ":", label="exact")
ax2.set(xlabel="t [s]", ylabel="$a_1$ [cm]", title="modal amplitude")
ax2.legend()
fig.tight_layout()
fig.savefig(FIGURES / "taut_string_shape.png", dpi=110)

# %% [markdown]
# ## What this demo checks
#
# The period is within 0.2 % of the closed form, and the hand-written form and the
# project's `CableSystem` give the same states to round-off. The period error that
# remains (about $-8\cdot10^{-6}$, the same at the small and the full size) is not the
# discretisation's: it is of the order of $(\pi a/L)^2 = 10^{-5}$, the finite amplitude
# $a$ of the release, which stretches the string as it bends; the closed form is the
# small-amplitude limit.

# %%
results = {
    "period": period,
    "period_exact": T_EXACT,
    "period_error": period_error,
    "period_cablesystem": period_project,
    "state_difference": difference,
    "off_diagonal_mass": off_diagonal,
}
print(json.dumps(results, indent=1))
if os.environ.get("FEM_MOORING_DEMO_RESULTS"):
    Path(os.environ["FEM_MOORING_DEMO_RESULTS"]).write_text(json.dumps(results))
assert len(crossings) >= 3
assert abs(period_error) < 2e-3, period_error
assert difference < 1e-8, difference
assert off_diagonal < 1e-12, off_diagonal
