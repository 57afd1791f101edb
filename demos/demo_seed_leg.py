# %% [markdown]
# # The paper's mooring leg: statics, a decay test and a period sweep
#
# The leg of Palm & Eskilsson (2020), §4: two polyester ropes and a submerged cylindrical
# buoy (here D0, Morison drag by quadrature over the buoy, paper §3.2). Line 1 runs from
# the anchor A on the seabed (depth 90 m) to the buoy's attachment B, line 2 from B to
# the fairlead C, 5 m below the surface. The ropes follow the paper's polynomial law
# (Table 1) $T = \sum_i C_i\varepsilon^i + \xi\dot\varepsilon$ and carry gravity, normal
# added mass and Morison drag (Eq. 1). The buoy is a rigid body whose attachment moves
# with its pose (Eqs. 16–17); it feels the cables' end fluxes
# (`docs/theory.md` §7, `docs/buoy.md`).
#
# 1. **Statics.** Newton on the lines (`statics.py`) inside an outer Newton on the buoy's
#    pose: the net force and the two horizontal moments on the buoy vanish. At rest the
#    horizontal tension $H$ is constant along each rope, so $H$ at B is the same for both
#    lines.
# 2. **Decay test** (paper §5.1, Fig. 6). The fairlead is pinned and the buoy starts with
#    $v_x(0) = 1$ m/s, $\omega_y(0) = -v_x/z_B$ (B at rest). The tension at B, $\tau_B$,
#    rings down at the leg's natural periods; its amplitude spectrum over $t \in [25, 100]$ s
#    (paper Fig. 6b–d) shows them.
# 3. **Cyclic sweep** (paper §4.2, Fig. 7). The fairlead moves on a circle of radius
#    $a = 0.5$ m in the vertical plane with period $T_p$ (a cosine ramp over two periods);
#    over the last five of ten cycles the Fourier amplitudes (paper §4.4) give the buoy's
#    surge and pitch amplitudes, the phase between B and C, and the tension ranges at B
#    and C. `fem_mooring.sweep` runs one scene per $T_p$ and draws the envelope in the
#    layout of Fig. 7 (filled markers: a line went slack).
#
# The full size is the paper's discretisation ($P = 4$, 5 + 10 elements) with a 100 s decay
# and $T_p$ = 2, 4, 6, 8 s; the reduced size (tests) is $P = 2$ on 2 + 4 elements, an 8 s
# decay and two cyclic runs of three periods ($T_p$ = 2, 3 s).

# %%
import json
import os
import tempfile
import time
from pathlib import Path

import h5py
import matplotlib

matplotlib.use("Agg")
import matplotlib.pyplot as plt
import numpy as np

from fem_mooring.analysis import spectrum
from fem_mooring.console import setup_logging
from fem_mooring.runner import initial_state, prepare, run_scene
from fem_mooring.scene import load
from fem_mooring.sweep import plot_envelope, sweep

setup_logging()  # the form compiler's build log: warnings only
ROOT = Path(__file__).resolve().parents[1]
SMALL = os.environ.get("FEM_MOORING_DEMO_SIZE", "full") == "small"
FIGURES = Path(os.environ.get("FEM_MOORING_DEMO_FIGURES", ROOT / "docs" / "demos"))
FIGURES.mkdir(parents=True, exist_ok=True)
OUT = Path(tempfile.mkdtemp(prefix="seed_leg_"))  # results.h5 of every run
CYCLIC = ROOT / "cases" / "leg_D0_cyclic.toml"
DECAY = ROOT / "cases" / "leg_D0_decay.toml"
if SMALL:
    MESH = ["discretisation.degree=2", "lines.line1.elements=2", "lines.line2.elements=4"]
    DECAY_SETS = [*MESH, "time.t_end=8", "analysis.window=[3.0, 8.0]"]
    PERIODS, CYCLIC_SETS = "2,3", [*MESH, "time.periods=3", "analysis.cycles=1"]
    WINDOW = (3.0, 8.0)
else:
    MESH = []
    DECAY_SETS = []
    PERIODS, CYCLIC_SETS = "2,4,6,8", []
    WINDOW = (25.0, 100.0)

# %% [markdown]
# ## 1. Statics
#
# `prepare` builds the cable system, the buoy and the integrator from the scene;
# `initial_state` solves the whole-leg statics. The end tensions come from the cable
# system (`end_tension`, line k, end 0 or 1); the horizontal parts from the tension
# vector $T q/|q|$ at the ends.

# %%
prep = prepare(load(CYCLIC, MESH))
t0 = time.perf_counter()
x0 = initial_state(prep, log=print)
system = prep.system
print(f"statics in {time.perf_counter() - t0:.1f} s")


def end_vector(k: int, which: int) -> np.ndarray:
    """Tension vector T q/|q| [N] at an end of line k (0: s = 0, 1: s = L)."""
    q = system.end_values(k, which, x0[: system.size])[6:9]
    return system.end_tension(k, which, x0[: system.size]) * q / np.linalg.norm(q)


tau = {
    "A": system.end_tension(0, 0, x0[: system.size]),
    "B1": system.end_tension(0, 1, x0[: system.size]),
    "B2": system.end_tension(1, 0, x0[: system.size]),
    "C": system.end_tension(1, 1, x0[: system.size]),
}
H_B1, H_B2 = abs(end_vector(0, 1)[0]), abs(end_vector(1, 0)[0])
B = system.end_values(0, 1, x0[: system.size])[:3]
print("static tensions [kN]: " + ", ".join(f"{k} {v / 1e3:.2f}" for k, v in tau.items()))
print(f"B at {np.round(B, 3)} m; H at B: line 1 {H_B1 / 1e3:.3f} kN, line 2 {H_B2 / 1e3:.3f} kN")

fig, ax = plt.subplots(figsize=(8, 3.2))
for k, ln in enumerate(system.lines):
    r = system.line_values(k, x0[: system.size])[..., :3].reshape(-1, 3)
    ax.plot(r[:, 0], r[:, 2], ".-", label=ln.spec.name)
ax.plot(*B[[0, 2]], "ko", label="B (buoy)")
ax.axhline(-90.0, color="0.5", lw=0.8)
ax.set(xlabel="x [m]", ylabel="z [m]", title="static shape of the leg (nodes)")
ax.legend()
fig.tight_layout()
fig.savefig(FIGURES / "seed_leg_statics.png", dpi=110)

# %% [markdown]
# ## 2. Decay test (Fig. 6)
#
# `run_scene` runs `cases/leg_D0_decay.toml` (statics, then the free decay) and writes
# `results.h5`; the tension at B is line 1's tension at its end $s = L$.

# %%
t0 = time.perf_counter()
decay_scene = load(DECAY, DECAY_SETS)
run_scene(decay_scene, OUT / "decay", log=lambda *a: None)
print(f"decay: {decay_scene.time.t_end:g} s simulated in {time.perf_counter() - t0:.0f} s")
with h5py.File(OUT / "decay" / "results.h5") as f:
    t = f["time"][:]
    tau_B = f["lines/line1/tension_ends"][:, 1]
periods, amplitude = spectrum(t, tau_B - tau_B[0], *WINDOW)
band = (periods > 1.0) & (periods < 10.0)
peak = periods[band][np.argmax(amplitude[band])]
early = np.ptp(tau_B[t < WINDOW[0]])
late = np.ptp(tau_B[t > t[-1] - (WINDOW[0] - t[0])])
print(
    f"spectral peak of tau_B at {peak:.2f} s; range {early / 1e3:.2f} kN early, "
    f"{late / 1e3:.2f} kN at the end"
)

fig, (ax1, ax2) = plt.subplots(1, 2, figsize=(11, 3.6))
ax1.plot(t, tau_B / 1e3)
ax1.set(xlabel="t [s]", ylabel=r"$\tau_B$ [kN]", title="decay test, D0: tension at B")
ax2.plot(periods[band], amplitude[band] / 1e3)
ax2.set(
    xlabel="period [s]",
    ylabel="amplitude [kN]",
    title=rf"spectrum of $\tau_B$, t ∈ [{WINDOW[0]:g}, {WINDOW[1]:g}] s",
)
fig.tight_layout()
fig.savefig(FIGURES / "seed_leg_fig6_decay.png", dpi=110)

# %% [markdown]
# ## 3. Cyclic period sweep (Fig. 7)
#
# `sweep` runs the cyclic scene once per fairlead period (resumable; one process here) and
# returns each run's summary: the buoy's amplitudes, the phase and the tension ranges.

# %%
t0 = time.perf_counter()
records = sweep(CYCLIC, [f"lines.line2.end.period={PERIODS}"], OUT / "sweep", sets=CYCLIC_SETS)
print(f"sweep: {len(records)} runs in {time.perf_counter() - t0:.0f} s")
for r in sorted(records, key=lambda r: float(r["period"])):
    print(
        f"T_p = {float(r['period']):4.1f} s: tension range B {r['tension_range_B'] / 1e3:7.2f}"
        f" kN, C {r['tension_range_C'] / 1e3:7.2f} kN"
    )
plot_envelope(FIGURES / "seed_leg_fig7_envelope.png", records, ["period"])

# %% [markdown]
# ## What this demo checks
#
# The buoy's static equilibrium: the horizontal tensions of the two lines at B agree to
# $10^{-5}$ relative (the outer Newton's tolerance). The decay test decays: the range of
# $\tau_B$ at the end is below that of the start, and its spectrum peaks inside
# 1–10 s. Every run of the sweep completed, with positive tension ranges at B and C.

# %%
results = {
    "static_tensions": tau,
    "horizontal_balance": H_B1 / H_B2 - 1.0,
    "decay_peak_period": float(peak),
    "decay_range_ratio": float(late / early),
    "sweep": {
        str(r["period"]): {k: r.get(k) for k in ("complete", "tension_range_B", "tension_range_C")}
        for r in records
    },
}
print(json.dumps(results, indent=1, default=float))
if os.environ.get("FEM_MOORING_DEMO_RESULTS"):
    Path(os.environ["FEM_MOORING_DEMO_RESULTS"]).write_text(json.dumps(results, default=float))
assert abs(H_B1 / H_B2 - 1.0) < 1e-5, (H_B1, H_B2)
assert late < early, (late, early)
assert 1.0 < peak < 10.0, peak
assert len(records) == len(PERIODS.split(","))
assert all(str(r["complete"]).lower() == "true" for r in records), records
assert all(r["tension_range_B"] > 0 and r["tension_range_C"] > 0 for r in records)
