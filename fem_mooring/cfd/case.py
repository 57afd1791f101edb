"""Writing a complete OpenFOAM case for a buoy on a prescribed trajectory (docs/cfd.md).

pimpleFoam on a ``dynamicMotionSolverFvMesh`` with the ``solidBody`` motion solver and
``tabulated6DoFMotion`` (the whole mesh moves with the body), k-omega SST with wall
functions or the paper's realizable k-epsilon (``turbulence``), a ``forces`` object on
the body patch and a ``yPlus`` object. The initial fields go to ``0.orig`` and are copied
to ``0`` once the mesh is built.
"""

from __future__ import annotations

import json
import math
from pathlib import Path

import numpy as np

from . import foamdict, mesh, stl
from .options import CaseOptions
from .trajectory import Trajectory, format_table

#: Turbulence intensity and length scale (fraction of D) of the initial and inflow k, omega.
INTENSITY, LENGTH_FRACTION = 0.01, 0.07
#: Name of the case's record of its options and sizes.
META = "fem_mooring_case.json"


def write_case(case: Path, opts: CaseOptions, traj: Trajectory) -> dict:
    """Write every file of the case into ``case`` and return its description.

    Args:
        case: the run folder.  opts: the options.  traj: the body's motion (its last time
            must reach ``opts.end_time``).
    Returns:
        The description stored in ``fem_mooring_case.json`` (options, domain, blockage).
    """
    from ..errors import SceneError

    if traj.time[-1] < opts.end_time - 1e-9:
        raise SceneError(
            "cfd.end_time",
            f"must not exceed the trajectory's {traj.time[-1]:g} s; got {opts.end_time:g}",
        )
    case = Path(case)
    cyl, dom = opts.cylinder, mesh.domain(opts)
    tris = stl.cylinder_triangles(cyl.diameter, cyl.height) @ traj.attitude0.T
    (case / "constant" / "triSurface").mkdir(parents=True, exist_ok=True)
    (case / "constant" / "triSurface" / "buoy.stl").write_text(stl.to_stl(tris))
    (case / "constant" / "6DoF.dat").write_text(format_table(traj))
    foamdict.write(case / "system" / "blockMeshDict", mesh.block_mesh_dict(dom))
    foamdict.write(case / "system" / "snappyHexMeshDict", mesh.snappy_dict(opts, dom))
    foamdict.write(case / "system" / "controlDict", control_dict(opts))
    foamdict.write(case / "system" / "fvSchemes", FV_SCHEMES)
    foamdict.write(case / "system" / "fvSolution", fv_solution(opts))
    foamdict.write(
        case / "system" / "decomposeParDict",
        {"numberOfSubdomains": 1, "method": "simple", "coeffs": {"n": (1, 1, 1)}},
    )
    foamdict.write(case / "constant" / "dynamicMeshDict", DYNAMIC_MESH)
    foamdict.write(
        case / "constant" / "transportProperties", {"transportModel": "Newtonian", "nu": opts.nu}
    )
    foamdict.write(
        case / "constant" / "turbulenceProperties",
        {
            "simulationType": "RAS",
            "RAS": {"RASModel": opts.turbulence, "turbulence": True, "printCoeffs": True},
        },
    )
    write_fields(case / "0.orig", opts, _speed(traj))
    frontal = cyl.diameter * cyl.height
    meta = {
        "options": opts.to_dict(),
        "domain": {"lower": dom.lower, "upper": dom.upper, "cells": dom.cells},
        "blockage": dom.blockage(frontal),
        "body_cell": opts.level.body_cell,
        "diameter": cyl.diameter,
        "height": cyl.height,
        "volume": cyl.volume,
        "attitude0": np.asarray(traj.attitude0).tolist(),
    }
    (case / META).write_text(json.dumps(meta, indent=1) + "\n")
    return meta


def _speed(traj: Trajectory) -> float:
    """Largest speed of the centre along the trajectory [m/s] (at least 0.1)."""
    v = np.diff(traj.displacement, axis=0) / np.diff(traj.time)[:, None]
    return max(0.1, float(np.max(np.linalg.norm(v, axis=1))))


def control_dict(opts: CaseOptions) -> dict:
    """``system/controlDict``: always ``startFrom latestTime`` (a rerun resumes)."""
    return {
        "application": "pimpleFoam",
        "startFrom": "latestTime",
        "startTime": 0,
        "stopAt": "endTime",
        "endTime": opts.end_time,
        "deltaT": min(opts.max_dt, 1e-3),
        "writeControl": "adjustable",
        "writeInterval": opts.write_interval,
        "purgeWrite": 0,
        "writeFormat": "ascii",
        "writePrecision": 14,
        "writeCompression": "off",
        "timeFormat": "general",
        "timePrecision": 10,
        "runTimeModifiable": False,
        "adjustTimeStep": True,
        "maxCo": opts.max_co,
        "maxDeltaT": opts.max_dt,
        "functions": {
            "forces": {
                "type": "forces",
                "libs": '("libforces.so")',
                "writeControl": "timeStep",
                "writeInterval": 1,
                "patches": "(buoy)",
                "rho": "rhoInf",
                "rhoInf": opts.rho,
                "CofR": (0.0, 0.0, 0.0),
                "log": False,
            },
            "yPlus": {
                "type": "yPlus",
                "libs": '("libfieldFunctionObjects.so")',
                "executeControl": "timeStep",
                "executeInterval": 1,
                "writeControl": "writeTime",
                "log": False,
            },
        },
    }


FV_SCHEMES = {
    "ddtSchemes": {"default": "backward"},
    "gradSchemes": {"default": "Gauss linear", "grad(U)": "cellLimited Gauss linear 1"},
    "divSchemes": {
        "default": "none",
        "div(phi,U)": "Gauss linearUpwind grad(U)",
        "div(phi,k)": "Gauss limitedLinear 1",
        "div(phi,omega)": "Gauss limitedLinear 1",
        "div(phi,epsilon)": "Gauss limitedLinear 1",
        "div((nuEff*dev2(T(grad(U)))))": "Gauss linear",
    },
    "laplacianSchemes": {"default": "Gauss linear limited corrected 0.5"},
    "interpolationSchemes": {"default": "linear"},
    "snGradSchemes": {"default": "limited corrected 0.5"},
    "wallDist": {"method": "meshWave"},
}

DYNAMIC_MESH = {
    "dynamicFvMesh": "dynamicMotionSolverFvMesh",
    "motionSolverLibs": '("libfvMotionSolvers.so")',
    "motionSolver": "solidBody",
    "solidBodyMotionFunction": "tabulated6DoFMotion",
    "CofG": (0.0, 0.0, 0.0),
    "timeDataFileName": '"<constant>/6DoF.dat"',
}


def fv_solution(opts: CaseOptions) -> dict:
    """``system/fvSolution``: GAMG for p, smooth solvers for U, k, omega or epsilon; PIMPLE."""
    smooth = {
        "solver": "smoothSolver",
        "smoother": "symGaussSeidel",
        "tolerance": 1e-7,
        "relTol": 0.1,
    }
    return {
        "solvers": {
            '"pcorr.*"': {
                "solver": "GAMG",
                "smoother": "GaussSeidel",
                "tolerance": 1e-5,
                "relTol": 0,
            },
            "p": {"solver": "GAMG", "smoother": "GaussSeidel", "tolerance": 1e-7, "relTol": 0.01},
            "pFinal": {"solver": "GAMG", "smoother": "GaussSeidel", "tolerance": 1e-7, "relTol": 0},
            '"(U|k|omega|epsilon)"': smooth,
            '"(U|k|omega|epsilon)Final"': {**smooth, "relTol": 0},
        },
        "PIMPLE": {
            "momentumPredictor": True,
            "correctPhi": False,
            "moveMeshOuterCorrectors": False,
            "nOuterCorrectors": opts.n_outer,
            "nCorrectors": 2,
            "nNonOrthogonalCorrectors": 1,
        },
        "relaxationFactors": {"equations": {'".*"': 1}},
    }


def write_fields(folder: Path, opts: CaseOptions, speed: float) -> None:
    """Initial and boundary fields U, p, k, omega or epsilon, nut (water at rest, far field
    open); the turbulence at ``INTENSITY`` of ``speed`` and a length of ``LENGTH_FRACTION``
    D: k = 3/2 (I U)^2, omega = k^(1/2) / (C_mu^(1/4) l), epsilon = C_mu^(3/4) k^(3/2) / l."""
    from .options import TURBULENCE_MODELS

    k0 = 1.5 * (INTENSITY * speed) ** 2
    length = LENGTH_FRACTION * opts.cylinder.diameter
    omega0 = math.sqrt(k0) / (0.09**0.25 * length)
    eps0 = 0.09**0.75 * k0**1.5 / length
    second, nut_wall = TURBULENCE_MODELS[opts.turbulence]
    far = lambda v: {"type": "inletOutlet", "inletValue": f"uniform {v}", "value": f"uniform {v}"}  # noqa: E731
    specs = {
        "U": (
            "volVectorField",
            "[0 1 -1 0 0 0 0]",
            "(0 0 0)",
            far("(0 0 0)"),
            {"type": "movingWallVelocity", "value": "uniform (0 0 0)"},
        ),
        "p": (
            "volScalarField",
            "[0 2 -2 0 0 0 0]",
            "0",
            {"type": "fixedValue", "value": "uniform 0"},
            {"type": "zeroGradient"},
        ),
        "k": (
            "volScalarField",
            "[0 2 -2 0 0 0 0]",
            f"{k0:.6g}",
            far(f"{k0:.6g}"),
            {"type": "kqRWallFunction", "value": f"uniform {k0:.6g}"},
        ),
        "omega": (
            "volScalarField",
            "[0 0 -1 0 0 0 0]",
            f"{omega0:.6g}",
            far(f"{omega0:.6g}"),
            {"type": "omegaWallFunction", "value": f"uniform {omega0:.6g}"},
        ),
        "epsilon": (
            "volScalarField",
            "[0 2 -3 0 0 0 0]",
            f"{eps0:.6g}",
            far(f"{eps0:.6g}"),
            {"type": "epsilonWallFunction", "value": f"uniform {eps0:.6g}"},
        ),
        "nut": (
            "volScalarField",
            "[0 2 -1 0 0 0 0]",
            "0",
            {"type": "calculated", "value": "uniform 0"},
            {"type": nut_wall, "value": "uniform 0"},
        ),
    }
    specs.pop("epsilon" if second == "omega" else "omega")
    for name, (cls, dims, internal, farfield, wall) in specs.items():
        entries = {
            "dimensions": dims,
            "internalField": f"uniform {internal}",
            "boundaryField": {"farfield": farfield, "buoy": wall},
        }
        foamdict.write(folder / name, entries, cls=cls)
