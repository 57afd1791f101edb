"""CFD reference studies of buoy D0 (docs/cfd.md): forced surge and steady towing.

Forced sinusoidal surge in still water recovers the added-mass coefficient (DNV's 0.61
for D0, paper Table 3) on each mesh level, reported like Table B.7; steady towing gives
the drag coefficient of the finite cylinder in cross flow.

    .venv/bin/python -m verification.cfd_study surge --meshes M1,M2,M3 --out results/cfd
    .venv/bin/python -m verification.cfd_study drag --meshes M1,M2 --out results/cfd
    .venv/bin/python -m verification.cfd_study drag --meshes M1,M2 --turbulence realizableKE

``--turbulence realizableKE`` runs the paper's model (its Section 2.5) in place of k-omega
SST; its runs go to ``OUT/<study>_<mesh>_realizableKE`` and ``OUT/<study>_realizableKE.json``.
"""

from __future__ import annotations

import argparse
import json
import sys
from pathlib import Path

from fem_mooring.cfd import coefficients, driver, results
from fem_mooring.cfd.mesh import with_motion_speed
from fem_mooring.cfd.options import TURBULENCE_MODELS, CaseOptions
from fem_mooring.cfd.trajectory import sinusoid, towing


def surge(
    mesh: str,
    out: Path,
    *,
    amplitude: float = 0.25,
    period: float = 5.0,
    cycles: float = 4.0,
    fit_cycles: float = 2.0,
    buoy: str = "D0",
    turbulence: str = "kOmegaSST",
    nice: int = 10,
    progress: bool = True,
) -> dict:
    """One forced-surge run; its summary with the fitted C_M, C_D over the last cycles."""
    traj = sinusoid(amplitude, period, cycles, dt=period / 200)
    t_end = cycles * period
    opts = CaseOptions(
        buoy=buoy,
        mesh=mesh,
        amplitude=amplitude,
        end_time=t_end,
        max_dt=period / 200,
        write_interval=period / 2,
        turbulence=turbulence,
    )
    opts = with_motion_speed(opts, traj)
    s = driver.execute(
        out,
        opts,
        traj,
        nice=nice,
        progress=progress,
        fit_window=(t_end - fit_cycles * period, t_end),
    )
    s.update(
        amplitude=amplitude,
        period=period,
        kc=2 * 3.141592653589793 * amplitude / opts.cylinder.diameter,
    )
    return s


def drag(
    mesh: str,
    out: Path,
    *,
    speed: float = 0.05,
    flow_times: float = 20.0,
    buoy: str = "D0",
    turbulence: str = "kOmegaSST",
    nice: int = 10,
    progress: bool = True,
) -> dict:
    """One steady-towing run of ``flow_times`` D/U; mean C_D over its second half.

    The whole mesh moves with the body, so the box does not grow with the towed distance.
    """
    opts0 = CaseOptions(buoy=buoy)
    unit = opts0.cylinder.diameter / speed  # D / U [s]
    duration = flow_times * unit
    traj = towing(speed, duration, ramp=2.0 * unit, dt=0.02 * unit)
    opts = CaseOptions(
        buoy=buoy,
        mesh=mesh,
        amplitude=opts0.cylinder.diameter,
        end_time=duration,
        max_dt=0.02 * unit,
        write_interval=duration / 4,
        turbulence=turbulence,
    )
    opts = with_motion_speed(opts, traj)
    s = driver.execute(out, opts, traj, nice=nice, progress=progress)
    cyl = opts.cylinder
    cd, sd = coefficients.steady_drag(
        results.read_loads(out),
        speed=speed,
        rho=opts.rho,
        diameter=cyl.diameter,
        height=cyl.height,
        window=(0.5 * duration, duration),
    )
    s.update(speed=speed, reynolds=speed * cyl.diameter / opts.nu, c_d=cd, c_d_std=sd)
    return s


def main(argv: list[str] | None = None) -> int:
    p = argparse.ArgumentParser(
        description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter
    )
    p.add_argument("study", choices=("surge", "drag"))
    p.add_argument("--meshes", default="M1", help="comma-separated mesh levels, e.g. M1,M2,M3")
    p.add_argument("--out", type=Path, default=Path("results/cfd"))
    p.add_argument("--json", type=Path, default=None, help="the table (default OUT/STUDY.json)")
    p.add_argument(
        "--turbulence",
        default="kOmegaSST",
        choices=sorted(TURBULENCE_MODELS),
        help="the RANS model (realizableKE: the paper's)",
    )
    p.add_argument("--quiet", action="store_true")
    a = p.parse_args(argv)
    tag = "" if a.turbulence == "kOmegaSST" else f"_{a.turbulence}"
    rows = []
    for m in a.meshes.split(","):
        run = surge if a.study == "surge" else drag
        folder = a.out / f"{a.study}_{m}{tag}"
        rows.append(run(m, folder, turbulence=a.turbulence, progress=not a.quiet))
        r = rows[-1]
        key = (
            f"C_M {r['fit']['c_m']:.3f}  C_D {r['fit']['c_d']:.3f}"
            if a.study == "surge"
            else f"C_D {r['c_d']:.3f}"
        )
        pf = r["cost"]["pimpleFoam"]
        print(
            f"{m}: {r['cells']} cells  {key}  y+ max {r['yplus_max']:.0f}  "
            f"pimpleFoam {pf['wall_s']:.0f} s wall, {pf['cpu_s']:.0f} s CPU",
            flush=True,
        )
    path = a.json or a.out / f"{a.study}{tag}.json"
    path.parent.mkdir(parents=True, exist_ok=True)
    path.write_text(json.dumps(rows, indent=1) + "\n")
    return 0


if __name__ == "__main__":
    sys.exit(main())
