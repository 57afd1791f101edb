"""Scene files: TOML in, typed and validated objects out.

A scene lists its lines, their materials, the physics (terms) each line carries, the ends,
the discretisation and the time stepping.  Every field is checked once here; a bad value
raises :class:`fem_mooring.errors.SceneError` naming the field and the allowed range.
Paths inside a scene are resolved relative to the scene file, never the working directory.
See ``docs/scenes.md`` for the format and ``cases/`` for examples.
"""

from __future__ import annotations

import copy
import math
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any

import numpy as np
import tomllib

from buoy.inertia import INERTIA_FORMS

from . import initial as initial_state
from . import motions
from .backend import BACKENDS
from .ends import fixed_motion
from .errors import SceneError
from .fluid import Fluid
from .laws import LAW_NAMES, Law, make_law
from .line import EndSpec, LineSpec
from .terms import TERM_PARAMS, TERMS
from .viscosity import FRONT_MODES, LIMITERS, VISCOSITY_PARAMS, ViscositySpec
from .wave_scene import parse_waves
from .waves import WaveField

REQUIRED = object()
MAX_DEGREE = 10


# ----------------------------------------------------------------- typed objects ------
@dataclass(frozen=True)
class EnvironmentSpec:
    """Water, gravity and seabed.

    Attributes:
        depth: water depth [m] (seabed at z = −depth).  rho: water density [kg/m^3].
        g: gravity [m/s^2].  current: uniform current [m/s].
        seabed: seabed contact parameters (stiffness [Pa/m], damping [Pa s/m],
            friction [-], velocity_scale [m/s]).
        waves: the ``[environment.waves]`` field (None: no waves, no wave terms).
    """

    depth: float = 90.0
    rho: float = 1025.0
    g: float = 9.81
    current: tuple[float, float, float] = (0.0, 0.0, 0.0)
    seabed: dict = field(default_factory=dict)
    waves: WaveField | None = None


@dataclass(frozen=True)
class MaterialSpec:
    """A cable material (paper Table 1).

    Attributes:
        law: the constitutive law.  gamma0: mass per unstretched length [kg/m].
        diameter: hydrodynamic diameter [m].  density: material density [kg/m^3].
        cmn: normal added-mass coefficient [-].  cdn, cdt: normal/tangential drag [-].
    """

    law: Law
    gamma0: float
    diameter: float
    density: float
    cmn: float = 1.0
    cdn: float = 1.0
    cdt: float = 0.1


@dataclass(frozen=True)
class TimeSpec:
    """Time stepping.

    Attributes:
        t_end: end time [s].  output_dt: output interval [s].  cfl: CFL number [-].
        ts_type: PETSc TS type.  dt: fixed step [s] (None: CFL control).
        petsc: extra PETSc options (keys without the leading dash).
        force_cfl: run an explicit scheme above its linear stability bound (refused
            otherwise, see ``docs/stability.md``).
        jacobian_lag: implicit types keep a Jacobian (and its LU factors) for up to this
            many steps while Newton converges in two iterations and no cable node crossed
            between slack and taut [steps]; 1 (default) builds a fresh one at every Newton
            iteration (``docs/performance.md``).
        backend: how the explicit right-hand side is evaluated (:mod:`fem_mooring.backend`):
            ``"dolfinx"`` or ``"compiled"``; None (unset) takes
            :data:`fem_mooring.backend.DEFAULT`.
        slack_ramp: implicit types: the strain width δ [-] over which a law's rate term
            comes in above ε = 0 (:func:`fem_mooring.terms.rate_ramp`), so that Newton
            finds a root where a node re-tensions; 0 (default): the law as written.
        outputs: ``"steps"`` (default): every step is shortened to land on the next output
            time; ``"interpolate"``: the output times inside a step are evaluated by the TS
            type's interpolant (PETSc ``TSInterpolate``) and steps are not shortened to
            them (the last one lands on ``t_end``), for adaptive or long steps.
        step_ratio: adaptive steps are rounded down to ``dt`` × ratio^k (k an integer) so
            that a kept Jacobian (``jacobian_lag``), built for one step size, lasts while
            the adaptor's proposal stays in one band [-]; 0 (default): the proposal as is.
        recombine: a kept Jacobian asked for another step (shift a) is recombined,
            ∂F/∂u + a ∂F/∂u_t from its two parts at the state it was built for (True,
            default, on the compiled backend), or rebuilt at the new state (False).
        slack_refresh: a kept Jacobian (``jacobian_lag`` > 1) is rebuilt where a cable
            node crossed between slack and taut since it was built (True, default: the
            law's kink, where the tangent stiffness jumps; a Newton solve, BDF, needs it);
            False keeps it to its age, which a Rosenbrock-W type (a W-method, its order
            holds with an approximate Jacobian) tolerates (docs/performance.md measures
            both).
        jacobian_sparsity: the stored entries of the implicit Jacobian on the compiled
            backend: ``"probed"`` (default) those some state makes nonzero, found at
            random states when the matrix is made (a third of the entities' blocks on
            the seed leg; the LU costs half); ``"blocks"``: every entry of the cells' and
            facets' dense blocks (DOLFINx's sparsity, which the ``dolfinx`` backend always
            uses). The two give the same Jacobian.
    """

    t_end: float
    output_dt: float
    cfl: float = 0.5
    ts_type: str = "ssp"
    dt: float | None = None
    petsc: dict = field(default_factory=dict)
    force_cfl: bool = False
    jacobian_lag: int = 1
    backend: str | None = None
    slack_ramp: float = 0.0
    outputs: str = "steps"
    step_ratio: float = 0.0
    recombine: bool = True
    slack_refresh: bool = True
    jacobian_sparsity: str = "probed"


@dataclass(frozen=True)
class OutputSpec:
    """When a run writes its partial results and checkpoints (``docs/output.md``).

    Attributes:
        flush_every: simulated time between partial writes of ``results.h5`` [s]
            (0: only the final write).
        flush_wall: wall-clock time after which the next output time also flushes [s]
            (0: no wall-clock cadence).
        flush_gap: least wall-clock time between the last partial write and one that
            ``flush_every`` makes due [s]; that write waits for the first output time
            after the gap (0: none).
        checkpoint_every: simulated time between checkpoints ``checkpoint.h5`` [s]
            (0: no checkpoints).
    """

    flush_every: float = 10.0
    flush_wall: float = 60.0
    flush_gap: float = 1.0
    checkpoint_every: float = 0.0


@dataclass(frozen=True)
class BodySpec:
    """A submerged buoy (``buoy`` library).

    Attributes:
        name: label.  buoy: ``D0``, ``D1`` or ``D2`` (paper Table 2).
        model: ``quad``, ``ind``, ``xyz`` or ``none`` (paper §3).  n_points: GLL points of quad.
        scales: coefficient scale factors (scale_cm1, scale_cm2, scale_cd1, scale_cd2) [-],
            each in [0, 100] (:data:`SCALE_MAX`).
        attachment_position: initial guess of attachment point 0, buoy upright [m].
        initial_velocity: v(0) of the centre of mass, inertial [m/s] (decay test).
        keep_attachment_at_rest: choose ω(0) so that attachment 0 starts at rest (§5.1).
        inertia_form: velocity-dependent inertial terms of the body: ``kirchhoff`` (default;
            Kirchhoff's equations with the added mass), ``paper`` (Eq. 7 as printed,
            frame-inconsistent, for comparison with the paper) or ``moordyn`` (MoorDyn v2's
            form, for controlled peer comparisons); see docs/buoy.md.
    """

    name: str
    buoy: str
    model: str
    n_points: int
    scales: dict
    attachment_position: tuple[float, float, float]
    initial_velocity: tuple[float, float, float] = (0.0, 0.0, 0.0)
    keep_attachment_at_rest: bool = False
    inertia_form: str = "kirchhoff"


@dataclass(frozen=True)
class AnalysisSpec:
    """What the summary reports (paper §4.4).

    Attributes:
        period: excitation period T_p [s] for the Fourier analysis (None: no Fourier).
        cycles: number of final cycles analysed.
        points: name -> (line name, end ``start``/``end``): tension sampling points.
        window: (t0, t1) of the decay spectrum [s] (None: no spectrum).
    """

    period: float | None = None
    cycles: int = 5
    points: dict = field(default_factory=dict)
    window: tuple[float, float] | None = None


@dataclass(frozen=True)
class Scene:
    """A validated scene.

    Attributes:
        name: label.  environment, lines, degree, quadrature_degree, time, statics.
        bodies, attachments, analysis, output: see the spec classes.
        raw: the scene as a plain dictionary (after ``--set`` overrides), for metadata.
        viscosity: the shock-capturing parameters when ``[discretisation] limiter =
            "viscosity"``, else None (off, the default).
        resolution_guard: at an unresolved slack–taut front, ``"warn"`` (record it in
            the summary and go on, the default), ``"stop"`` or ``"off"``
            (``[discretisation] resolution_guard``).
        static_balance: whether the dynamics keep the static state at rest exactly
            (``[statics] balance``, default true; :meth:`CableSystem.set_balance`).
    """

    name: str
    environment: EnvironmentSpec
    lines: list[LineSpec]
    degree: int
    time: TimeSpec
    statics: bool
    quadrature_degree: int | None
    raw: dict
    bodies: list[BodySpec] = field(default_factory=list)
    attachments: list[tuple[int, int, int, int]] = field(default_factory=list)
    analysis: AnalysisSpec = field(default_factory=AnalysisSpec)
    output: OutputSpec = field(default_factory=OutputSpec)
    viscosity: ViscositySpec | None = None
    resolution_guard: str = "warn"
    static_balance: bool = True

    def fluid(self) -> Fluid:
        """The fluid seen by the lines."""
        e = self.environment
        return Fluid(density=e.rho, current=e.current, waves=e.waves)


# ---------------------------------------------------------------- validation ----------
def _table(d: Any, path: str) -> dict:
    if not isinstance(d, dict):
        raise SceneError(path, f"expected a table, got {type(d).__name__}")
    return d


def _keys(d: dict, path: str, allowed) -> None:
    for k in d:
        if k not in allowed:
            name = k if isinstance(k, str) and k.isidentifier() else repr(k)
            raise SceneError(
                f"{path}.{name}" if path else name,
                f"unknown key; allowed: {', '.join(sorted(allowed))}",
            )


_DEFAULTED = object()


def _lookup(d, key, path, default):
    """(field path, value); the value is ``_DEFAULTED`` when the key is absent and optional."""
    p = f"{path}.{key}" if path else key
    if key in d:
        return p, d[key]
    if default is REQUIRED:
        raise SceneError(p, "missing (required)")
    return p, _DEFAULTED


def _num(
    d, key, path, lo=-math.inf, hi=math.inf, default=REQUIRED, *, integer=False, lo_open=False
):
    p, v = _lookup(d, key, path, default)
    if v is _DEFAULTED:
        return default
    if isinstance(v, bool) or not isinstance(v, int | float):
        raise SceneError(p, f"expected a number, got {v!r}")
    if integer and not isinstance(v, int):
        raise SceneError(p, f"expected an integer, got {v!r}")
    if not math.isfinite(v):
        raise SceneError(p, f"must be finite, got {v!r}")
    bad = v <= lo if lo_open else v < lo
    if bad or v > hi:
        lb = "(" if lo_open else "["
        raise SceneError(p, f"{v!r} out of range {lb}{lo:g}, {hi:g}]")
    return int(v) if integer else float(v)


def _str(d, key, path, allowed=None, default=REQUIRED):
    p, v = _lookup(d, key, path, default)
    if v is _DEFAULTED:
        return default
    if not isinstance(v, str):
        raise SceneError(p, f"expected a string, got {v!r}")
    if allowed is not None and v not in allowed:
        raise SceneError(p, f"{v!r} not allowed; allowed: {', '.join(allowed)}")
    return v


def _vec3(d, key, path, default=REQUIRED):
    p, v = _lookup(d, key, path, default)
    if v is _DEFAULTED:
        return default
    if not isinstance(v, list) or len(v) != 3:
        raise SceneError(p, f"expected a list of 3 numbers [m], got {v!r}")
    for i, c in enumerate(v):
        if isinstance(c, bool) or not isinstance(c, int | float) or not math.isfinite(c):
            raise SceneError(f"{p}[{i}]", f"expected a finite number, got {c!r}")
    return tuple(float(c) for c in v)


def _environment(d: dict) -> EnvironmentSpec:
    d = _table(d, "environment")
    _keys(d, "environment", {"depth", "rho", "g", "current", "seabed", "waves"})
    sb = _table(d.get("seabed", {}), "environment.seabed")
    _keys(sb, "environment.seabed", TERM_PARAMS["seabed"])
    seabed = {
        k: _num(sb, k, "environment.seabed", lo, hi, default)
        for k, (default, lo, hi) in TERM_PARAMS["seabed"].items()
    }
    depth = _num(d, "depth", "environment", 0.0, 1.2e4, 90.0, lo_open=True)
    g = _num(d, "g", "environment", 0.0, 100.0, 9.81)
    waves = None
    if "waves" in d:
        if g <= 0.0:
            raise SceneError("environment.g", "waves need gravity: allowed (0, 100] m/s^2")
        waves = parse_waves(d["waves"], depth, g)
    return EnvironmentSpec(
        depth=depth,
        rho=_num(d, "rho", "environment", 0.0, 2000.0, 1025.0, lo_open=True),
        g=g,
        current=_vec3(d, "current", "environment", (0.0, 0.0, 0.0)),
        seabed=seabed,
        waves=waves,
    )


def _material(d: dict, path: str) -> MaterialSpec:
    d = _table(d, path)
    _keys(
        d,
        path,
        {
            "law",
            "EA",
            "coefficients",
            "damping",
            "gamma0",
            "diameter",
            "density",
            "cmn",
            "cdn",
            "cdt",
        },
    )
    law = _str(d, "law", path, LAW_NAMES)
    damping = _num(d, "damping", path, 0.0, 1e12, 0.0)
    if law in ("linear", "viscoelastic"):
        if "coefficients" in d:
            raise SceneError(f"{path}.coefficients", f"not used by law {law!r}; give EA")
        EA = _num(d, "EA", path, 0.0, 1e13, lo_open=True)
        if law == "linear" and damping:
            raise SceneError(f"{path}.damping", "law 'linear' has no damping; use 'viscoelastic'")
        lawobj = make_law(law, EA=EA, damping=damping)
    else:
        if "EA" in d:
            raise SceneError(f"{path}.EA", "not used by law 'polynomial'; give coefficients")
        c = d.get("coefficients")
        if not isinstance(c, list) or not 1 <= len(c) <= 9:
            raise SceneError(f"{path}.coefficients", "expected a list of 1 to 9 numbers [N]")
        coeffs = []
        for i, v in enumerate(c):
            if isinstance(v, bool) or not isinstance(v, int | float) or not math.isfinite(v):
                raise SceneError(f"{path}.coefficients[{i}]", f"expected a number, got {v!r}")
            coeffs.append(float(v))
        if coeffs[0] <= 0:
            raise SceneError(f"{path}.coefficients[0]", "C_1 (small-strain EA) must be > 0")
        lawobj = make_law("polynomial", coefficients=coeffs, damping=damping)
        eps = np.linspace(0.0, 0.1, 201)
        if np.any(lawobj.tangent(eps) <= 0.0):
            raise SceneError(f"{path}.coefficients", "T(ε) must increase on ε ∈ [0, 0.1]")
    gamma0 = _num(d, "gamma0", path, 0.0, 1e5, lo_open=True)
    diameter = _num(d, "diameter", path, 0.0, 10.0, lo_open=True)
    area = math.pi * diameter**2 / 4.0
    if area == 0.0:
        raise SceneError(f"{path}.diameter", f"{diameter!r} m is too small: its area underflows")
    density = _num(d, "density", path, 0.0, 1e5, gamma0 / area, lo_open=True)
    return MaterialSpec(
        law=lawobj,
        gamma0=gamma0,
        diameter=diameter,
        density=density,
        cmn=_num(d, "cmn", path, 0.0, 10.0, 1.0),
        cdn=_num(d, "cdn", path, 0.0, 10.0, 1.0),
        cdt=_num(d, "cdt", path, 0.0, 10.0, 0.1),
    )


END_KINDS = ("fixed", "circle", "motion", "free", "body")


def _end(d: Any, path: str, bodies=None, base: Path | None = None) -> EndSpec:
    d = _table(d, path)
    kind = _str(d, "type", path, END_KINDS)
    if kind == "body":
        _keys(d, path, {"type", "body", "point"})
        names = [b.name for b in bodies or []]
        bname = _str(d, "body", path, names or ["<no [[bodies]] defined>"])
        b = bodies[names.index(bname)]
        point = _num(d, "point", path, 0, 0, 0, integer=True)
        e = EndSpec("motion", position=np.array(b.attachment_position, float))
        e.body = (names.index(bname), point)
        return e
    if kind == "fixed":
        _keys(d, path, {"type", "position"})
        pos = np.array(_vec3(d, "position", path))
        return EndSpec("fixed", position=pos, motion=fixed_motion(pos))
    if kind in ("circle", "motion"):  # prescribed motions: fem_mooring/motions.py
        m = motions.parse_motion(d, path, base)
        return EndSpec("motion", position=np.array(m.position(0.0)), motion=m)
    _keys(d, path, {"type", "position"})
    return EndSpec("free", position=np.array(_vec3(d, "position", path)), force=np.zeros(3))


def _line(
    d: Any, k: int, materials: dict, env: EnvironmentSpec, bodies=None, base: Path | None = None
) -> LineSpec:
    path = f"lines[{k}]"
    d = _table(d, path)
    _keys(d, path, {"name", "material", "length", "elements", "terms", "start", "end", "initial"})
    name = _str(d, "name", path, default=f"line{k + 1}")
    mat_name = _str(d, "material", path, allowed=sorted(materials) or ["<none defined>"])
    m = materials[mat_name]
    length = _num(d, "length", path, 0.0, 1e5, lo_open=True)
    elements = _num(d, "elements", path, 1, 10000, integer=True)
    terms = d.get("terms", ["tension"])
    if not isinstance(terms, list) or not all(isinstance(t, str) for t in terms):
        raise SceneError(f"{path}.terms", f"expected a list of names from {', '.join(TERMS)}")
    for t in terms:
        if t not in TERMS:
            raise SceneError(f"{path}.terms", f"unknown term {t!r}; allowed: {', '.join(TERMS)}")
    if "tension" not in terms:
        raise SceneError(f"{path}.terms", "a line needs 'tension'")
    params = {
        "gravity": {},
        "added_mass": {"cmn": m.cmn},
        "drag": {"cdn": m.cdn, "cdt": m.cdt},
        "froude_krylov": {"cmn": m.cmn},
        "seabed": dict(env.seabed),
    }
    term_specs = {t: params[t] for t in terms if t != "tension"}
    for key in ("start", "end"):
        if key not in d:
            raise SceneError(f"{path}.{key}", "missing (required)")
    start = _end(d["start"], f"{path}.start", bodies, base)
    end = _end(d["end"], f"{path}.end", bodies, base)
    if start.kind == "free" and end.kind == "free":
        raise SceneError(f"{path}.end", "at least one end must be fixed or moving")
    gap = float(np.linalg.norm(np.asarray(end.position) - np.asarray(start.position)))
    if gap < 1e-9 * max(length, 1.0):
        raise SceneError(f"{path}.end", "coincides with the start: the ends must differ")
    for e, where in ((start, "start"), (end, "end")):
        z = float(np.asarray(e.position)[2])
        if z < -env.depth - 1e-9:
            raise SceneError(f"{path}.{where}", f"z = {z:g} m is below the seabed (−{env.depth:g})")
    held = (start.kind != "free", end.kind != "free")
    return LineSpec(
        name=name,
        length=length,
        elements=elements,
        law=m.law,
        gamma0=m.gamma0,
        diameter=m.diameter,
        density=m.density,
        terms=term_specs,
        start=start,
        end=end,
        initial=initial_state.parse_initial(
            d.get("initial"), f"{path}.initial", length, base, held=held
        ),
    )


#: Largest ``time.slack_ramp`` [-]: the ramp changes the law for 0 < ε < δ.
SLACK_RAMP_MAX = 0.01


def _time(d: Any, period: float | None = None) -> TimeSpec:
    d = _table(d, "time")
    _keys(
        d,
        "time",
        {
            "t_end",
            "periods",
            "output_dt",
            "cfl",
            "ts_type",
            "dt",
            "petsc",
            "force_cfl",
            "jacobian_lag",
            "backend",
            "slack_ramp",
            "outputs",
            "step_ratio",
            "recombine",
            "slack_refresh",
            "jacobian_sparsity",
        },
    )
    if "periods" in d:
        if "t_end" in d:
            raise SceneError("time.periods", "give either t_end or periods, not both")
        if period is None:
            raise SceneError("time.periods", "needs a periodic end motion (circle, sine) or waves")
        t_end = _num(d, "periods", "time", 0.0, 1e6, lo_open=True) * period
    else:
        t_end = _num(d, "t_end", "time", 0.0, 1e7, lo_open=True)
    petsc = _table(d.get("petsc", {}), "time.petsc")
    for k, v in petsc.items():
        if not isinstance(v, str | int | float) or isinstance(v, bool):
            raise SceneError(f"time.petsc.{k}", f"expected a string or number, got {v!r}")
    dt = _num(d, "dt", "time", 0.0, t_end, None, lo_open=True)
    force = d.get("force_cfl", False)
    if not isinstance(force, bool):
        raise SceneError("time.force_cfl", f"expected true or false, got {force!r}")
    recombine, slack_refresh = _flag(d, "recombine"), _flag(d, "slack_refresh")
    return TimeSpec(
        t_end=t_end,
        output_dt=_num(d, "output_dt", "time", 0.0, t_end, min(0.05, t_end), lo_open=True),
        cfl=_num(d, "cfl", "time", 0.0, 100.0, 0.5, lo_open=True),
        ts_type=_str(d, "ts_type", "time", default="ssp"),
        dt=dt,
        petsc={k: str(v) for k, v in petsc.items()},
        force_cfl=force,
        jacobian_lag=_num(d, "jacobian_lag", "time", 1, 10000, 1, integer=True),
        backend=_str(d, "backend", "time", BACKENDS, default=None),
        slack_ramp=_num(d, "slack_ramp", "time", 0.0, SLACK_RAMP_MAX, 0.0),
        outputs=_str(d, "outputs", "time", OUTPUT_MODES, default="steps"),
        step_ratio=_step_ratio(d),
        recombine=recombine,
        slack_refresh=slack_refresh,
        jacobian_sparsity=_str(
            d, "jacobian_sparsity", "time", JACOBIAN_SPARSITIES, default="probed"
        ),
    )


def _flag(d: dict, key: str, default: bool = True) -> bool:
    """A true/false field of ``[time]``."""
    v = d.get(key, default)
    if not isinstance(v, bool):
        raise SceneError(f"time.{key}", f"expected true or false, got {v!r}")
    return v


#: ``time.jacobian_sparsity``: which entries of the implicit Jacobian are stored.
JACOBIAN_SPARSITIES = ("probed", "blocks")
#: ``time.outputs``: where the output times come from.
OUTPUT_MODES = ("steps", "interpolate")
#: Range of ``time.step_ratio`` (besides 0, off) [-].
STEP_RATIO_RANGE = (1.05, 4.0)


def _step_ratio(d) -> float:
    r = _num(d, "step_ratio", "time", 0.0, STEP_RATIO_RANGE[1], 0.0)
    if 0.0 < r < STEP_RATIO_RANGE[0]:
        lo, hi = STEP_RATIO_RANGE
        raise SceneError("time.step_ratio", f"{r!r}: 0 (off) or in [{lo:g}, {hi:g}]")
    return r


def parse(data: dict, base: Path | None = None) -> Scene:
    """Validate a scene dictionary (as read from TOML); ``base``: the directory that
    relative paths in the scene (motion tables) start from (default: the working one)."""
    data = _table(data, "scene file")
    _keys(
        data,
        "",
        {
            "name",
            "description",
            "environment",
            "materials",
            "lines",
            "discretisation",
            "time",
            "statics",
            "bodies",
            "analysis",
            "output",
        },
    )
    env = _environment(data.get("environment", {}))
    bodies_raw = data.get("bodies", [])
    if not isinstance(bodies_raw, list):
        raise SceneError("bodies", "expected an array of tables [[bodies]]")
    bodies = [_body(b, i) for i, b in enumerate(bodies_raw)]
    mats_raw = _table(data.get("materials", {}), "materials")
    materials = {k: _material(v, f"materials.{k}") for k, v in mats_raw.items()}
    lines_raw = data.get("lines")
    if not isinstance(lines_raw, list) or not lines_raw:
        raise SceneError("lines", "expected a non-empty array of tables [[lines]]")
    lines = [_line(d, k, materials, env, bodies, base) for k, d in enumerate(lines_raw)]
    attachments = [
        (k, which, *e.body)
        for k, ln in enumerate(lines)
        for which, e in enumerate((ln.start, ln.end))
        if getattr(e, "body", None) is not None
    ]
    names = [ln.name for ln in lines]
    if len(set(names)) != len(names):
        raise SceneError("lines", f"line names must be unique, got {names}")
    degree, qd, viscosity, guard = _discretisation(data.get("discretisation", {}))
    if "time" not in data:
        raise SceneError("time", "missing (required)")
    enabled, balance = _statics(data.get("statics", {"enabled": True}), lines)
    time_spec = _time(data["time"], _excitation_period(data))
    _check_motion_coverage(lines, time_spec.t_end)
    return Scene(
        name=_str(data, "name", "", default="scene"),
        environment=env,
        lines=lines,
        degree=degree,
        time=time_spec,
        statics=enabled,
        quadrature_degree=qd,
        raw=data,
        bodies=bodies,
        attachments=attachments,
        analysis=_analysis(data.get("analysis", {}), lines, _excitation_period(data)),
        output=_output(data.get("output", {})),
        viscosity=viscosity,
        resolution_guard=guard,
        static_balance=balance,
    )


def _discretisation(raw) -> tuple[int, int | None, ViscositySpec | None, str]:
    """``[discretisation]``: the degree, the quadrature degree, the shock capturing and
    the resolution guard's mode."""
    disc = _table(raw, "discretisation")
    _keys(
        disc,
        "discretisation",
        {"degree", "quadrature_degree", "limiter", "viscosity", "resolution_guard"},
    )
    degree = _num(disc, "degree", "discretisation", 1, MAX_DEGREE, 4, integer=True)
    qd = _num(disc, "quadrature_degree", "discretisation", 1, 40, None, integer=True)
    viscosity = _viscosity(disc)
    guard = _str(disc, "resolution_guard", "discretisation", FRONT_MODES, default="warn")
    return degree, qd, viscosity, guard


def _statics(raw, lines: list) -> tuple[bool, bool]:
    """``[statics]``: enabled and balance; with the statics on, a line whose fixed ends
    are farther apart than 1.1 times its length is refused (strain above 10 %)."""
    st = _table(raw, "statics")
    _keys(st, "statics", {"enabled", "balance"})
    enabled = st.get("enabled", True)
    if not isinstance(enabled, bool):
        raise SceneError("statics.enabled", f"expected true or false, got {enabled!r}")
    balance = st.get("balance", True)
    if not isinstance(balance, bool):
        raise SceneError("statics.balance", f"expected true or false, got {balance!r}")
    if enabled:
        for k, ln in enumerate(lines):
            if all(e.kind != "free" for e in (ln.start, ln.end)):
                span = np.linalg.norm(np.asarray(ln.end.position) - np.asarray(ln.start.position))
                if span > 1.1 * ln.length:
                    raise SceneError(
                        f"lines[{k}].length",
                        f"{ln.length:g} m cannot span its ends {span:g} m apart in a static "
                        "solve (strain above 10 %)",
                    )
    return enabled, balance


def _viscosity(disc: dict) -> ViscositySpec | None:
    """Shock-capturing parameters of ``[discretisation]`` (None when the limiter is off)."""
    limiter = _str(disc, "limiter", "discretisation", LIMITERS, default="none")
    table = _table(disc.get("viscosity", {}), "discretisation.viscosity")
    _keys(table, "discretisation.viscosity", VISCOSITY_PARAMS)
    if table and limiter != "viscosity":
        raise SceneError("discretisation.viscosity", 'used only with limiter = "viscosity"')
    if limiter == "none":
        return None
    p = "discretisation.viscosity"
    return ViscositySpec(
        **{
            k: _num(table, k, p, lo, hi, default)
            for k, (default, lo, hi) in VISCOSITY_PARAMS.items()
        }
    )


def _output(d: Any) -> OutputSpec:
    d = _table(d, "output")
    _keys(d, "output", {"flush_every", "flush_wall", "flush_gap", "checkpoint_every"})
    return OutputSpec(
        flush_every=_num(d, "flush_every", "output", 0.0, 1e7, 10.0),
        flush_wall=_num(d, "flush_wall", "output", 0.0, 1e7, 60.0),
        flush_gap=_num(d, "flush_gap", "output", 0.0, 1e7, 1.0),
        checkpoint_every=_num(d, "checkpoint_every", "output", 0.0, 1e7, 0.0),
    )


def _excitation_period(data: dict) -> float | None:
    """Period [s] of the first periodic end motion, circle or sine (already validated);
    without one, the waves' period T (airy) or T_p (jonswap)."""
    for ln in data.get("lines", []):
        for key in ("start", "end"):
            p = motions.excitation_period(ln.get(key, {}))
            if p is not None:
                return p
    waves = data.get("environment", {}).get("waves", {})
    return waves.get("period", waves.get("tp"))


def _check_motion_coverage(lines: list[LineSpec], t_end: float) -> None:
    """Every table motion must reach ``time.t_end``."""
    for k, ln in enumerate(lines):
        for key in ("start", "end"):
            m = getattr(ln, key).motion
            if isinstance(m, motions.PrescribedMotion):
                motions.check_coverage(m, f"lines[{k}].{key}", t_end)


BUOYS = ("D0", "D1", "D2")
MODELS = ("quad", "ind", "xyz", "none")
SCALES = ("scale_cm1", "scale_cm2", "scale_cd1", "scale_cd2")
#: Largest coefficient scale factor [-]: a CFD-identified C_D2 of D0 is about 10 times
#: DNV's 0.9 (docs/cfd.md), so the factors reach well past 10.
SCALE_MAX = 100.0


def _body(d: Any, i: int) -> BodySpec:
    path = f"bodies[{i}]"
    d = _table(d, path)
    _keys(
        d,
        path,
        {
            "name",
            "buoy",
            "model",
            "n_points",
            "attachment_position",
            "initial_velocity",
            "keep_attachment_at_rest",
            "inertia_form",
            *SCALES,
        },
    )
    keep = d.get("keep_attachment_at_rest", False)
    if not isinstance(keep, bool):
        raise SceneError(f"{path}.keep_attachment_at_rest", f"expected true or false, got {keep!r}")
    v0 = _vec3(d, "initial_velocity", path, (0.0, 0.0, 0.0))
    if keep and (v0[1] or v0[2]):
        raise SceneError(
            f"{path}.initial_velocity",
            "keep_attachment_at_rest supports a surge velocity [v_x, 0, 0] [m/s] only",
        )
    return BodySpec(
        name=_str(d, "name", path, default=f"body{i + 1}"),
        buoy=_str(d, "buoy", path, BUOYS),
        model=_str(d, "model", path, MODELS, default="quad"),
        n_points=_num(d, "n_points", path, 2, 101, 7, integer=True),
        scales={k: _num(d, k, path, 0.0, SCALE_MAX, 1.0) for k in SCALES},
        attachment_position=_vec3(d, "attachment_position", path),
        initial_velocity=v0,
        keep_attachment_at_rest=keep,
        inertia_form=_str(d, "inertia_form", path, INERTIA_FORMS, default="kirchhoff"),
    )


def _analysis(d: Any, lines, default_period=None) -> AnalysisSpec:
    d = _table(d, "analysis")
    _keys(d, "analysis", {"period", "cycles", "points", "window"})
    pts = _table(d.get("points", {}), "analysis.points")
    names = [ln.name for ln in lines]
    points = {}
    for k, v in pts.items():
        p = f"analysis.points.{k}"
        if not isinstance(v, str) or "." not in v:
            raise SceneError(p, f"expected 'LINE.start' or 'LINE.end', got {v!r}")
        ln, which = v.rsplit(".", 1)
        if ln not in names or which not in ("start", "end"):
            raise SceneError(p, f"expected LINE.start or LINE.end with LINE in {names}")
        points[k] = (names.index(ln), 0 if which == "start" else 1)
    window = d.get("window")
    if window is not None:
        if (
            not isinstance(window, list)
            or len(window) != 2
            or not all(isinstance(w, int | float) for w in window)
            or window[0] >= window[1]
        ):
            raise SceneError("analysis.window", "expected [t0, t1] with t0 < t1 [s]")
        window = (float(window[0]), float(window[1]))
    return AnalysisSpec(
        period=_num(d, "period", "analysis", 0.0, 1e4, default_period, lo_open=True),
        cycles=_num(d, "cycles", "analysis", 1, 1000, 5, integer=True),
        points=points,
        window=window,
    )


def apply_overrides(data: dict, sets: list[str]) -> dict:
    """Apply ``key=value`` overrides (``time.t_end=10``, ``lines.0.end.period=4``).

    List items are addressed by index or by ``name``; values are parsed as TOML values
    (numbers, strings, booleans, arrays), falling back to a bare string.
    """
    out = copy.deepcopy(data)
    for item in sets:
        if "=" not in item:
            raise SceneError(item, "override must look like key=value")
        key, text = item.split("=", 1)
        try:
            value = tomllib.loads(f"v = {text}")["v"]
        except tomllib.TOMLDecodeError:
            value = text
        parts = key.strip().split(".")
        node = out
        for i, p in enumerate(parts[:-1]):
            where = ".".join(parts[: i + 1])
            if isinstance(node, list):
                node = _list_item(node, p, where)
            elif isinstance(node, dict):
                if p not in node:
                    node[p] = {}
                node = node[p]
            else:
                raise SceneError(where, "is not a table")
        last = parts[-1]
        if isinstance(node, list):
            raise SceneError(key, "cannot replace a whole list item")
        if not isinstance(node, dict):
            raise SceneError(key, "parent is not a table")
        node[last] = value
    return out


def _list_item(node: list, p: str, where: str):
    if p.isdigit():
        i = int(p)
        if i >= len(node):
            raise SceneError(where, f"index {i} out of range (0..{len(node) - 1})")
        return node[i]
    for item in node:
        if isinstance(item, dict) and item.get("name") == p:
            return item
    raise SceneError(where, "no item with that name")


def load(path: str | Path, sets: list[str] | None = None) -> Scene:
    """Read, override and validate a TOML scene file."""
    p = Path(path)
    try:
        text = p.read_text()
    except OSError as exc:
        raise SceneError(str(p), f"cannot read scene file ({exc.strerror})") from None
    except UnicodeDecodeError as exc:
        raise SceneError(str(p), f"not UTF-8 text (byte {exc.start})") from None
    try:
        data = tomllib.loads(text)
    except tomllib.TOMLDecodeError as exc:
        raise SceneError(str(p), f"malformed TOML: {exc}") from None
    return parse(apply_overrides(data, sets or []), base=p.parent)
