"""The domain and the mesh dictionaries (blockMesh background, snappyHexMesh body).

The box is centred on the body's start position, the body's centre at the origin. Along
x (the leg's plane, the surge direction) it extends ``amplitude + upstream D`` either side;
along y ``lateral D`` and along z ``lateral max(D, h/2)`` (docs/cfd.md gives the sizes and
the blockage). The whole mesh
follows the body, so these distances hold at every time.

The prismatic layers on the body are sized for the motion (:func:`layer_spec`): the first
layer from a target y+ at the largest speed of a body point, through a flat-plate
skin-friction estimate; as many layers, growing by ``layer_expansion``, as it takes to
reach half the cell outside them.
"""

from __future__ import annotations

import dataclasses
import math
from dataclasses import dataclass

import numpy as np

from .options import CaseOptions


@dataclass(frozen=True)
class Domain:
    """Box, its background cells and the refinement box the body's wake sweeps.

    Attributes:
        lower, upper: corners [m].  cells: background cells per direction.
        region_lower, region_upper: corners of the refinement box [m].
    """

    lower: tuple[float, float, float]
    upper: tuple[float, float, float]
    cells: tuple[int, int, int]
    region_lower: tuple[float, float, float]
    region_upper: tuple[float, float, float]

    @property
    def size(self) -> np.ndarray:
        """Edge lengths [m]."""
        return np.subtract(self.upper, self.lower)

    def blockage(self, frontal_area: float) -> float:
        """Frontal area of the body over the box's cross-section normal to x [-]."""
        return frontal_area / float(self.size[1] * self.size[2])


def reach(cyl) -> float:
    """Distance of the cylinder's farthest point (a rim) from its centre [m]."""
    return 0.5 * math.hypot(cyl.diameter, cyl.height)


def with_motion_speed(opts: CaseOptions, traj, given: bool = False) -> CaseOptions:
    """``opts`` with ``speed`` the largest speed of a body point along ``traj`` [m/s]
    (:meth:`Trajectory.largest_speed` within :func:`reach`), the design speed of
    :func:`layer_spec`, unless it was ``given``."""
    if given:
        return opts
    speed = traj.largest_speed(reach(opts.cylinder))
    return dataclasses.replace(opts, speed=max(speed, 1e-3))


def domain(opts: CaseOptions) -> Domain:
    """The box for the options (sizes in diameters D of the buoy, paper Table 2)."""
    cyl, lv = opts.cylinder, opts.level
    d, rim = cyl.diameter, reach(cyl)
    # vertically the body reaches h/2 from its centre: a slender buoy (D2, h = 3.9 D) gets
    # a box as tall as its height asks (D0, h/2 < D, keeps lateral D)
    up = max(d, 0.5 * cyl.height)
    half = np.array([opts.amplitude + opts.upstream * d, opts.lateral * d, opts.lateral * up])
    cells = tuple(max(2, int(math.ceil(2 * h / lv.cell))) for h in half)
    half = 0.5 * lv.cell * np.array(cells)  # cubic background cells
    region = np.array([opts.amplitude + rim + d, rim + 0.5 * d, rim + 0.5 * d])
    region = np.minimum(region, 0.9 * half)
    return Domain(tuple(-half), tuple(half), cells, tuple(-region), tuple(region))


def block_mesh_dict(dom: Domain) -> dict:
    """``system/blockMeshDict``: one hex block, all six faces the ``farfield`` patch."""
    (x0, y0, z0), (x1, y1, z1) = dom.lower, dom.upper
    verts = [
        (x0, y0, z0),
        (x1, y0, z0),
        (x1, y1, z0),
        (x0, y1, z0),
        (x0, y0, z1),
        (x1, y0, z1),
        (x1, y1, z1),
        (x0, y1, z1),
    ]
    vtext = (
        "(\n"
        + "\n".join("    " + "(" + " ".join(f"{c:.12g}" for c in v) + ")" for v in verts)
        + "\n)"
    )
    faces = "((0 3 2 1) (4 5 6 7) (0 1 5 4) (2 3 7 6) (0 4 7 3) (1 2 6 5))"
    nx, ny, nz = dom.cells
    patch = f"    farfield\n    {{\n        type patch;\n        faces {faces};\n    }}"
    return {
        "convertToMeters": 1,
        "vertices": vtext,
        "blocks": f"(hex (0 1 2 3 4 5 6 7) ({nx} {ny} {nz}) simpleGrading (1 1 1))",
        "edges": "()",
        "boundary": f"(\n{patch}\n)",
        "mergePatchPairs": "()",
    }


#: Thickness of the outermost layer over the cell size at the body [-] (the transition to the
#: refined cells; the value the levels used as ``finalLayerThickness`` before).
FINAL_LAYER_FRACTION = 0.5
#: Most layers :func:`layer_spec` gives; a target that needs more is refused.
MAX_LAYERS = 30


def skin_friction(reynolds: float) -> float:
    """Local skin-friction coefficient of a turbulent flat plate [-].

    Schlichting's empirical fit, ``c_f = (2 log10 Re_x - 0.65)^-2.3`` for Re_x < 1e9
    (H. Schlichting, *Boundary-Layer Theory*, 7th ed., McGraw-Hill 1979, the turbulent
    smooth flat plate at zero incidence; the estimate behind the usual first-cell-height
    calculators). It is the standard
    a-priori estimate of the wall shear for sizing a first cell, not the shear on a bluff
    body: the flow accelerated around the rims shears more, the stagnation region less.

    Args:
        reynolds: Re_x = U x / nu [-], at least 1e3 (where the fit stays positive and finite).
    """
    re_x = max(float(reynolds), 1e3)
    return (2.0 * math.log10(re_x) - 0.65) ** -2.3


@dataclass(frozen=True)
class LayerSpec:
    """The prismatic layers on the body (``addLayersControls`` with absolute sizes).

    Attributes:
        layers: number of layers.  first: thickness of the layer on the wall [m].
        expansion: growth ratio [-].  final: thickness of the outermost layer [m].
        total: thickness of all layers [m].  speed: the design speed [m/s].
        reynolds: U D / nu [-].  cf: skin friction of :func:`skin_friction` [-].
        u_tau: friction velocity U sqrt(c_f / 2) [m/s].
        yplus: the estimate u_tau (first / 2) / nu at the first cell centre [-].
    """

    layers: int
    first: float
    expansion: float
    final: float
    total: float
    speed: float
    reynolds: float
    cf: float
    u_tau: float
    yplus: float

    def to_dict(self) -> dict:
        """Plain values, for ``summary.json``."""
        return {k: getattr(self, k) for k in self.__dataclass_fields__}


def layer_spec(opts: CaseOptions) -> LayerSpec | None:
    """Layers on the body for the motion's largest speed and a target y+ (None: no layers).

    With U = ``opts.speed`` (the largest speed of a body point), x = D (the diameter) and
    nu: ``Re = U D / nu``, ``c_f`` of :func:`skin_friction`, ``u_tau = U sqrt(c_f / 2)``. The
    first cell centre sits at half the first layer, so the first layer for the target
    ``y+`` (``opts.yplus``) is ``t_y = 2 y+ nu / u_tau``. The layer count ``n`` is the
    smallest, and at least the level's ``layers``, for which layers growing by
    ``r = opts.layer_expansion`` from ``t_y`` reach the outermost thickness
    ``t_f = FINAL_LAYER_FRACTION`` times the cell at the body: ``n = max(n_level,
    1 + ceil(ln(t_f / t_y) / ln r))``. The first layer is then ``t_1 = t_f / r^(n-1)``, in
    (t_y / r, t_y] when the speed sets n (the estimated y+ is between the target / r and
    the target), thinner than t_y when the level's least count does (slow motions).

    Raises:
        SceneError: ``cfd.yplus`` when the target needs more than :data:`MAX_LAYERS`.
    """
    from ..errors import SceneError

    lv = opts.level
    if lv.layers <= 0:
        return None
    d, nu, u, r = opts.cylinder.diameter, opts.nu, opts.speed, opts.layer_expansion
    reynolds = u * d / nu
    cf = skin_friction(reynolds)
    u_tau = u * math.sqrt(0.5 * cf)
    t_y = 2.0 * opts.yplus * nu / u_tau
    t_f = FINAL_LAYER_FRACTION * lv.body_cell
    need = 1 + math.ceil(math.log(t_f / t_y) / math.log(r) - 1e-9) if t_y < t_f else 1
    n = max(lv.layers, need)
    if n > MAX_LAYERS:
        lowest = opts.yplus * t_f / (t_y * r ** (MAX_LAYERS - 1))
        raise SceneError(
            "cfd.yplus",
            f"must be in [{lowest:.3g}, 1000] [-] on mesh {opts.mesh} at {u:g} m/s "
            f"(at most {MAX_LAYERS} layers); got {opts.yplus:g}",
        )
    first = t_f / r ** (n - 1)
    total = first * (r**n - 1) / (r - 1)
    return LayerSpec(
        layers=n,
        first=first,
        expansion=r,
        final=t_f,
        total=total,
        speed=u,
        reynolds=reynolds,
        cf=cf,
        u_tau=u_tau,
        yplus=0.5 * first * u_tau / nu,
    )


#: snappyHexMesh's quality limits (the values of OpenFOAM's caseDicts meshQualityDict).
MESH_QUALITY = {
    "maxNonOrtho": 65,
    "maxBoundarySkewness": 20,
    "maxInternalSkewness": 4,
    "maxConcave": 80,
    "minVol": 1e-13,
    "minTetQuality": 1e-15,
    "minArea": -1,
    "minTwist": 0.02,
    "minDeterminant": 0.001,
    "minFaceWeight": 0.05,
    "minVolRatio": 0.01,
    "minTriangleTwist": -1,
    "nSmoothScale": 4,
    "errorReduction": 0.75,
    # The limits of the layer addition (``nRelaxedIter 0``): a dozen thin layers round the
    # rims fail the snap stage's tet-quality, determinant, face-weight and twist tests and
    # bend faces past 75 degrees; docs/cfd.md ("Boundary layers") gives the layers kept on
    # the leg cases on M1 with the snap stage's limits (9 %) and with partly relaxed ones.
    "relaxed": {
        "maxNonOrtho": 80,
        "minTetQuality": -1e30,
        "minDeterminant": 1e-6,
        "minFaceWeight": 0.01,
        "minTwist": -1,
        "minVolRatio": 0.001,
    },
}

#: Least fraction of the requested layers snappyHexMesh must keep on the body (mean over
#: its faces) for the case to be solved (:func:`check_layers`).
MIN_LAYER_FRACTION = 0.9


def snappy_dict(opts: CaseOptions, dom: Domain) -> dict:
    """``system/snappyHexMeshDict``: the body ``buoy`` (wall) with layers, a wake box.

    The layers are given in absolute sizes (``relativeSizes false``): ``nSurfaceLayers``,
    ``firstLayerThickness`` and ``expansionRatio`` of :func:`layer_spec`; ``minThickness``,
    below which snappyHexMesh drops the layers of a face, is the first layer's thickness.
    The layer addition checks the mesh against ``MESH_QUALITY["relaxed"]`` from its first
    iteration (``nRelaxedIter 0``).
    """
    lv = opts.level
    inside = np.array(dom.upper) * np.array([0.61, 0.53, 0.47])  # a point in the water
    spec = layer_spec(opts)
    return {
        "castellatedMesh": True,
        "snap": True,
        "addLayers": spec is not None,
        "geometry": {
            "buoy.stl": {"type": "triSurfaceMesh", "name": "buoy"},
            "wake": {"type": "searchableBox", "min": dom.region_lower, "max": dom.region_upper},
        },
        "castellatedMeshControls": {
            "maxLocalCells": 2000000,
            "maxGlobalCells": 4000000,
            "minRefinementCells": 0,
            "maxLoadUnbalance": 0.1,
            "nCellsBetweenLevels": 3,
            "features": "()",
            "refinementSurfaces": {
                "buoy": {"level": (lv.surface, lv.surface), "patchInfo": {"type": "wall"}}
            },
            "resolveFeatureAngle": 30,
            "refinementRegions": {"wake": {"mode": "inside", "levels": f"((1e15 {lv.region}))"}},
            "locationInMesh": tuple(float(c) for c in inside),
            "allowFreeStandingZoneFaces": True,
        },
        "snapControls": {
            "nSmoothPatch": 3,
            "tolerance": 2.0,
            "nSolveIter": 50,
            "nRelaxIter": 5,
            "nFeatureSnapIter": 10,
            "implicitFeatureSnap": True,
            "explicitFeatureSnap": False,
            "multiRegionFeatureSnap": False,
        },
        "addLayersControls": {
            "relativeSizes": False,
            "layers": {"buoy": {"nSurfaceLayers": spec.layers if spec else 1}},
            "expansionRatio": opts.layer_expansion,
            "firstLayerThickness": spec.first if spec else 0.1 * lv.body_cell,
            "minThickness": spec.first if spec else 0.01 * lv.body_cell,
            "nGrow": 0,
            "featureAngle": 130,
            "slipFeatureAngle": 30,
            "nRelaxIter": 5,
            "nSmoothSurfaceNormals": 3,
            "nSmoothNormals": 3,
            "nSmoothThickness": 10,
            "maxFaceThicknessRatio": 0.5,
            "maxThicknessToMedialRatio": 0.3,
            "minMedialAxisAngle": 90,
            "nBufferCellsNoExtrude": 0,
            "nLayerIter": 50,
            "nRelaxedIter": 0,
        },
        "meshQualityControls": MESH_QUALITY,
        "writeFlags": "()",
        "mergeTolerance": 1e-6,
    }


def check_layers(opts: CaseOptions, kept: dict | None) -> None:
    """Stop when snappyHexMesh kept too few of the layers :func:`layer_spec` asked for.

    Args:
        kept: :func:`results.read_layers` of the case's ``log.snappyHexMesh``.
    Raises:
        LayerFailure: fewer than :data:`MIN_LAYER_FRACTION` of the layers kept (or no layer
            table in the log although layers were asked for).
    """
    spec = layer_spec(opts)
    if spec is None:
        return
    if kept is None:
        raise LayerFailure(
            f"snappyHexMesh reported no layers on the body (asked for {spec.layers}); "
            "see log.snappyHexMesh"
        )
    if kept["fraction"] < MIN_LAYER_FRACTION:
        raise LayerFailure(
            f"snappyHexMesh kept {kept['layers']:g} of {kept['requested']} layers on the body "
            f"({100 * kept['fraction']:.0f} %, at least {100 * MIN_LAYER_FRACTION:.0f} % "
            "needed for the wall functions' y+); see log.snappyHexMesh, or change "
            "cfd.yplus or cfd.layer_expansion in another folder"
        )


class LayerFailure(RuntimeError):
    """The mesh lacks the boundary layers the case asked for."""
