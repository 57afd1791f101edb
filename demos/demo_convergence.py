# %% [markdown]
# # Convergence in $h$ and $P$, and the work it costs, on one line
#
# One line of $L = 10$ m with the stiffening visco-elastic law of the manufactured
# solutions (`verification/mms.py`: $T = C_1\varepsilon + C_2\varepsilon^2 +
# C_3\varepsilon^3 + \xi\dot\varepsilon$, shaped like the paper's Table 1 rope) moves
# along an exact solution $r_e(s, t)$; the source that makes it exact is derived from the
# same UFL terms the solver uses. The $L^2$ errors of $r$ and $v$ at $t = 0.25$ s measure
# the spatial discretisation (a fifth-order Runge–Kutta method at a small CFL number keeps
# the time error below them).
#
# **h-convergence.** For a smooth solution, DG($P$) with an upwind-type flux converges in
# $L^2$ like $e \approx C\,h^{P+1}$. The observed order between two meshes is
#
# $$ p_{\text{obs}} = \frac{\log(e_N/e_{2N})}{\log 2}. $$
#
# The theory guarantees $P + \tfrac12$ for the local Lax–Friedrichs flux on a general
# mesh, and $P + 1$ is what is usually seen. Here odd $P$ reach $P + 1$ at once; even $P$
# approach it from below (about 2.8 for $P = 2$, 4.5–4.9 for $P = 4$,
# `docs/verification.md`). LLF is the central flux plus a jump penalty
# $\tfrac12\lambda[\![U]\!]$; for a wave system the leading error of the central part
# cancels between the two characteristic families for odd $P$ only, so even $P$ carry an
# $h^{P+1/2}$-like component that fades slowly with refinement.
#
# (At $P = 5$ the error reaches the round-off floor, about $10^{-12}$, near $N = 32$, so
# the $h$-study stops at $P = 4$.)
#
# **p-convergence.** At a fixed mesh, the error of a smooth (analytic) solution falls
# exponentially in $P$, $e \approx C \rho^{-P}$, until round-off.
#
# **Work.** The explicit step is $\Delta t = \mathrm{CFL}\,h/(\lambda(2P+1))$, so a run to a
# fixed time takes $\propto N(2P+1)$ steps of $\propto N(P+1)$ unknowns: the work (steps
# times unknowns, a machine-independent count of the right-hand side's cost) grows like
# $W \propto N^2 P^2$, and $e \propto W^{-(P+1)/2}$. On a work–precision plot each degree
# is a line of slope $-(P+1)/2$; a higher degree reaches a small error with less work.

# %%
import json
import os
from pathlib import Path

import matplotlib

matplotlib.use("Agg")
import matplotlib.pyplot as plt
import numpy as np

from fem_mooring.console import setup_logging
from verification import mms

setup_logging()  # the form compiler's build log: warnings only
ROOT = Path(__file__).resolve().parents[1]
SMALL = os.environ.get("FEM_MOORING_DEMO_SIZE", "full") == "small"
FIGURES = Path(os.environ.get("FEM_MOORING_DEMO_FIGURES", ROOT / "docs" / "demos"))
FIGURES.mkdir(parents=True, exist_ok=True)
CASE = mms.CASES["tension_polynomial_viscoelastic"]
H_DEGREES = (1, 2, 3) if SMALL else (1, 2, 3, 4)
H_ELEMENTS = (4, 8, 16) if SMALL else (2, 4, 8, 16, 32)
P_ELEMENTS = 4
P_DEGREES = (1, 2, 3, 4) if SMALL else (1, 2, 3, 4, 5, 6, 7)

# %% [markdown]
# ## h-convergence
#
# `mms.solve(case, P, N)` runs one manufactured solution and returns its errors, the
# number of unknowns and of steps; `mms.add_rates` adds the observed orders.

# %%
h_study = mms.add_rates([mms.solve(CASE, p, n) for p in H_DEGREES for n in H_ELEMENTS])
print(mms.format_table(h_study))


def finest(p: int) -> dict:
    """The record of degree p on the finest mesh (its rate is the finest pair's)."""
    return [r for r in h_study if r["degree"] == p][-1]


for p in H_DEGREES:
    kind = "odd" if p % 2 else "even"
    print(f"P = {p} ({kind}): finest-pair order {finest(p)['rate_r']:.2f} (P + 1 = {p + 1})")

# %% [markdown]
# ## p-convergence
#
# The same solution on $N = 4$ elements, $P = 1, 2, \dots$

# %%
p_study = [mms.solve(CASE, p, P_ELEMENTS) for p in P_DEGREES]
p_errors = np.array([r["error_r"] for r in p_study])
decay = np.exp(-np.polyfit(P_DEGREES, np.log(p_errors), 1)[0])
for r in p_study:
    print(f"P = {r['degree']}: error_r {r['error_r']:.3e}, error_v {r['error_v']:.3e}")
print(f"mean reduction per degree: a factor {decay:.1f}")

# %% [markdown]
# ## The plots
#
# Left: $h$-convergence with the $h^{P+1}$ slopes (dotted). Middle: $p$-convergence on a
# semi-logarithmic scale, where exponential convergence is a straight line. Right: the
# work–precision plot of the $h$-study, error against steps × unknowns.

# %%
fig, (ax1, ax2, ax3) = plt.subplots(1, 3, figsize=(14, 4))
for p in H_DEGREES:
    rs = [r for r in h_study if r["degree"] == p]
    n = np.array([r["elements"] for r in rs])
    e = np.array([r["error_r"] for r in rs])
    work = np.array([r["steps"] * r["dofs"] for r in rs], dtype=float)
    ax1.loglog(n, e, "o-", label=f"P = {p}")
    ax1.loglog(n, e[-1] * (n / n[-1]) ** -(p + 1.0), "k:", lw=0.8)
    ax3.loglog(work, e, "o-", label=f"P = {p}")
ax1.set(xlabel="elements N", ylabel="$L^2$ error of r [m]", title="h-convergence")
ax1.legend()
ax2.semilogy(P_DEGREES, p_errors, "o-")
ax2.set(xlabel="degree P", ylabel="$L^2$ error of r [m]", title=f"p-convergence, N = {P_ELEMENTS}")
ax3.set(xlabel="work: steps × unknowns", ylabel="$L^2$ error of r [m]", title="work–precision")
ax3.legend()
fig.tight_layout()
fig.savefig(FIGURES / "convergence.png", dpi=110)

# %% [markdown]
# ## Work for a given accuracy
#
# The work each degree needs to reach the error of $P = 1$ on its finest mesh,
# interpolated along its work–precision line (in logarithms; extrapolated from the two
# nearest runs when even its coarsest mesh is more accurate).


# %%
def work_for(p: int, target: float) -> float:
    """Steps × unknowns degree p needs for the error ``target`` [m] (log interpolation)."""
    rs = [r for r in h_study if r["degree"] == p]
    e = np.log([r["error_r"] for r in rs])
    w = np.log([r["steps"] * r["dofs"] for r in rs])
    if e.min() <= np.log(target) <= e.max():
        return float(np.exp(np.interp(np.log(target), e[::-1], w[::-1])))
    pair = slice(0, 2) if np.log(target) > e.max() else slice(-2, None)  # extrapolate
    return float(np.exp(np.polyval(np.polyfit(e[pair], w[pair], 1), np.log(target))))


target = finest(1)["error_r"]
work = {p: work_for(p, target) for p in H_DEGREES}
for p, w in work.items():
    print(f"P = {p}: {w:.3g} for an error of {target:.2e} m")

# %% [markdown]
# ## What this demo checks
#
# Odd $P$ reach $P + 1 - 0.3$ on the finest pair of meshes and even $P$ at least
# $P + \tfrac12 - 0.1$ (the guaranteed rate, less a pre-asymptotic margin); the
# $p$-errors fall monotonically, by a mean factor above 3 per degree; and every $P > 1$
# reaches the finest $P = 1$ error with less work than $P = 1$.

# %%
results = {
    "rates_r": {p: finest(p)["rate_r"] for p in H_DEGREES},
    "rates_v": {p: finest(p)["rate_v"] for p in H_DEGREES},
    "p_errors": p_errors.tolist(),
    "p_decay_per_degree": decay,
    "work_at_p1_finest_error": work,
}
print(json.dumps(results, indent=1))
if os.environ.get("FEM_MOORING_DEMO_RESULTS"):
    Path(os.environ["FEM_MOORING_DEMO_RESULTS"]).write_text(json.dumps(results))
for p in H_DEGREES:
    floor = p + 1 - 0.3 if p % 2 else p + 0.4
    assert finest(p)["rate_r"] >= floor and finest(p)["rate_v"] >= floor, (p, finest(p))
assert np.all(np.diff(np.log(p_errors)) < 0), p_errors
assert decay > 3.0, decay
assert all(work[p] < work[1] for p in H_DEGREES if p > 1), work
