"""Paper Fig. 11 for buoy D0: quadrature (Eqs. 12-13) against independent (Eqs. 19-20) drag.

(a) drag force along i against pitch rate for several surge velocities, and (b) drag
moment about j against surge velocity for several pitch rates. The buoy moves with surge
velocity ``v_i`` and pitch rate ``omega_j`` in still water (relative velocity ``-v_i``).

Usage: ``python3 verification/fig11_drag.py [--out results/fig11_drag.png] [--points 7]``.
"""

from __future__ import annotations

import argparse
import sys
from pathlib import Path

import numpy as np

try:
    import buoy
except ImportError:  # running from a source checkout without installation
    sys.path.insert(0, str(Path(__file__).resolve().parents[1]))
    import buoy

#: Surge velocities of panel (b) [m/s] and the curves of panel (a). The paper does not
#: print its ranges; these bracket the decay test (v_x = 1 m/s, omega_y = 0.54 rad/s).
SURGE_VELOCITIES = np.linspace(0.0, 1.0, 41)
SURGE_LEVELS = (0.25, 0.5, 1.0)
#: Pitch rates of panel (a) [rad/s] and the curves of panel (b).
PITCH_RATES = np.linspace(0.0, 0.5, 26)
PITCH_LEVELS = (0.25, 0.5, 1.0)


def drag_loads(model: buoy.NoHydro, surge: float, pitch: float) -> tuple[float, float]:
    """Return (F_i [N], M_j [N m]) of ``model`` for surge velocity and pitch rate."""
    force, moment = model.loads((-surge, 0.0, 0.0), (0.0, pitch, 0.0))
    return float(force[0]), float(moment[1])


def fig11_data(
    cylinder: buoy.Cylinder = buoy.D0,
    n_points: int = 7,
    rho: float = 1025.0,
    surge_velocities: np.ndarray = SURGE_VELOCITIES,
    pitch_rates: np.ndarray = PITCH_RATES,
    surge_levels: tuple[float, ...] = SURGE_LEVELS,
    pitch_levels: tuple[float, ...] = PITCH_LEVELS,
) -> dict[str, np.ndarray]:
    """Compute the numbers of Fig. 11.

    Returns:
        Dict with ``pitch_rates``, ``surge_levels``, ``force_quad`` and ``force_ind``
        (shape (len(surge_levels), len(pitch_rates)), [N]) for panel (a), and
        ``surge_velocities``, ``pitch_levels``, ``moment_quad``, ``moment_ind``
        (shape (len(pitch_levels), len(surge_velocities)), [N m]) for panel (b), plus
        ``moment_ratio`` = moment_quad / moment_ind (NaN where the ind moment is zero).
    """
    quad = buoy.make_hydro_model("quad", cylinder, rho=rho, n_points=n_points)
    ind = buoy.make_hydro_model("ind", cylinder, rho=rho)
    sv, pr = np.asarray(surge_velocities, float), np.asarray(pitch_rates, float)
    out = {
        "pitch_rates": pr,
        "surge_levels": np.asarray(surge_levels, float),
        "surge_velocities": sv,
        "pitch_levels": np.asarray(pitch_levels, float),
    }
    for key, model in (("quad", quad), ("ind", ind)):
        force = [[drag_loads(model, v, w)[0] for w in pr] for v in surge_levels]
        moment = [[drag_loads(model, v, w)[1] for v in sv] for w in pitch_levels]
        out[f"force_{key}"] = np.array(force)
        out[f"moment_{key}"] = np.array(moment)
    with np.errstate(divide="ignore", invalid="ignore"):
        out["moment_ratio"] = np.where(
            out["moment_ind"] != 0.0, out["moment_quad"] / out["moment_ind"], np.nan
        )
    return out


def plot(data: dict[str, np.ndarray], out: Path, title: str = "D0") -> None:
    """Write the two-panel figure to ``out`` (PNG)."""
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    fig, (ax_a, ax_b) = plt.subplots(1, 2, figsize=(10, 4), constrained_layout=True)
    for i, v in enumerate(data["surge_levels"]):
        x = data["pitch_rates"]
        (line,) = ax_a.plot(x, data["force_quad"][i] / 1e3, label=f"quad, $v_i$ = {v:g} m/s")
        ax_a.plot(
            x, data["force_ind"][i] / 1e3, "--", color=line.get_color(), label=f"ind, {v:g} m/s"
        )
    ax_a.set_xlabel(r"pitch rate $\omega_j$ [rad/s]")
    ax_a.set_ylabel(r"drag force $F_i$ [kN]")
    ax_a.set_title(f"(a) {title}: surge drag force")
    for i, w in enumerate(data["pitch_levels"]):
        x = data["surge_velocities"]
        label = rf"quad, $\omega_j$ = {w:g} rad/s"
        (line,) = ax_b.plot(x, data["moment_quad"][i] / 1e3, label=label)
        ax_b.plot(
            x, data["moment_ind"][i] / 1e3, "--", color=line.get_color(), label=f"ind, {w:g} rad/s"
        )
    ax_b.set_xlabel(r"surge velocity $v_i$ [m/s]")
    ax_b.set_ylabel(r"drag moment $M_j$ [kN m]")
    ax_b.set_title(f"(b) {title}: pitch drag moment")
    for ax in (ax_a, ax_b):
        ax.grid(True, alpha=0.3)
        ax.legend(fontsize=7)
    out.parent.mkdir(parents=True, exist_ok=True)
    fig.savefig(out, dpi=150)
    plt.close(fig)


def main(argv: list[str] | None = None) -> None:
    """Command-line entry point: write the PNG and print the moment ratios."""
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--out", type=Path, default=Path("results/fig11_drag.png"))
    parser.add_argument("--points", type=int, default=7, help="GLL points of the quad model")
    args = parser.parse_args(argv)
    data = fig11_data(n_points=args.points)
    plot(data, args.out)
    for i, w in enumerate(data["pitch_levels"]):
        v_max = data["surge_velocities"][-1]
        ratio = data["moment_ratio"][i, -1]
        print(f"omega_j = {w:g} rad/s: M_quad / M_ind at v_i = {v_max:g} m/s is {ratio:.3f}")
    print(f"wrote {args.out}")


if __name__ == "__main__":
    main()
