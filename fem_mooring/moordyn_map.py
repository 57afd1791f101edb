"""The one mapping between fem_mooring scenes and MoorDyn v2 input files.

Both directions use these conversions: the writer ``verification/peer_moordyn.py``
(scene → MoorDyn input file) and the reader :mod:`fem_mooring.moordyn_import`
(``fem-mooring import moordyn``, MoorDyn input file → scene).  The rules (docs/scenes.md,
"MoorDyn input files"):

- *line type*: MoorDyn has one diameter for buoyancy and fluid forces.  The writer gives
  the volume-equivalent diameter d_v = √(4 γ0 / (π ρ_c)) as ``Diam`` and refers the
  coefficients to it (``Cd`` = C_Dn d_c/d_v, ``CdAx`` = C_Dt d_c/d_v, ``Ca`` =
  C_Mn (d_c/d_v)²), so that every force per length is fem_mooring's on d_c.  The reader
  takes ``Diam`` as the scene's diameter and ρ_c = ``Mass/m`` / (π d²/4): the same
  forces, with d_c given back as d_v.
- *law*: a polynomial law is written as a strain–tension table (:func:`law_table`); a
  table is read back as the polynomial of fewest terms through every table point to the
  table's printed precision (:func:`polynomial_of_table`), else refused.  A number
  ``EA`` is the linear law (``viscoelastic`` with a damping).
- *damping*: ``BA`` = ξ [N s] (MoorDyn's internal damping force is BA ε̇); a negative
  ``BA`` is MoorDyn's damping ratio ζ = −BA, ξ = ζ (L/N) √(EA γ0) (:func:`damping_of`).
- *segments*: N = elements × degree (the line's N + 1 MoorDyn nodes are the N P + 1
  nodes of a continuous degree-P line), and back elements = N / P (:func:`elements_of`).
- *buoy*: a ``Free`` body carrying a ``Rod`` fixed to it (:func:`body_rod`).
"""

from __future__ import annotations

import math

import numpy as np

#: Significant digits of the writer's line, point and option fields (``%.8g``).
LINE_DIGITS = 8
#: Significant digits of the writer's body and Rod fields (``%.10g``).
BODY_DIGITS = 10
#: MoorDyn's largest number of points in a curve (``nCoef`` in Misc.hpp).
TABLE_MAX = 30
#: Segments of the MoorDyn Rod that carries a buoy's hydrodynamics.
ROD_SEGMENTS = 40
#: The strains of the written law table: 26 points on ε ∈ [0, 0.04], then 0.05 … 0.2.
TABLE_STRAINS = np.concatenate([np.linspace(0.0, 0.04, 26), [0.05, 0.07, 0.1, 0.2]])
#: Most terms of a polynomial law in a scene (C_1..C_9).
MAX_TERMS = 9
#: MoorDyn v2's defaults of the options the scene's environment takes.
DEFAULTS = {"g": 9.80665, "rho": 1025.0, "kbot": 3.0e6, "cbot": 3.0e5}


def sig(x: float, digits: int) -> float:
    """``x`` rounded to ``digits`` significant digits (the precision of a written field)."""
    return float(f"{x:.{digits}g}")


# ------------------------------------------------------------- segments, elements ------
def segments_of(elements: int, degree: int) -> int:
    """MoorDyn segments N of a line of ``elements`` elements of degree P: N = elements P."""
    return int(elements) * int(degree)


def elements_of(segments: int, degree: int) -> tuple[int, str | None]:
    """Elements of a line of N MoorDyn segments at degree P, and a note when N / P is
    not an integer (then ⌈N / P⌉ elements: at least MoorDyn's node count)."""
    n, p = int(segments), int(degree)
    if n % p == 0:
        return n // p, None
    k = -(-n // p)
    return k, f"{n} segments are not a multiple of degree {p}: {k} elements ({k * p + 1} nodes)"


# ------------------------------------------------------------------- line types -------
def volume_diameter(gamma0: float, density: float) -> float:
    """Volume-equivalent diameter d_v = √(4 γ0 / (π ρ_c)) [m] (γ0 [kg/m], ρ_c [kg/m^3])."""
    return math.sqrt(4.0 * gamma0 / (math.pi * density))


def line_type(
    gamma0: float, diameter: float, density: float, cdn: float, cdt: float, cmn: float
) -> dict:
    """MoorDyn line-type fields of a material: ``d`` [m], ``w`` [kg/m], ``cdn``, ``can``,
    ``cdt`` [-] referred to d_v (module docstring); ``cat`` = 0, ``ei`` = 0."""
    d_v = volume_diameter(gamma0, density)
    r = diameter / d_v
    return {"d": d_v, "w": gamma0, "cdn": cdn * r, "can": cmn * r**2, "cdt": cdt * r}


def line_type_row(name: str, t: dict, ea: str, ba: float) -> str:
    """The LINE TYPES row (TypeName Diam Mass/m EA BA EI Cd Ca CdAx CaAx)."""
    return (
        f"{name} {t['d']:.8g} {t['w']:.8g} {ea} {ba:.8g} 0 {t['cdn']:.8g} {t['can']:.8g} "
        f"{t['cdt']:.8g} 0"
    )


def material_of(d: float, w: float, cdn: float, can: float, cdt: float) -> dict:
    """Scene material fields of a MoorDyn line type (``Diam`` d [m], ``Mass/m`` w [kg/m]):
    diameter d, γ0 = w, ρ_c = w / (π d²/4) to the written precision, the coefficients."""
    density = sig(w / (0.25 * math.pi * d * d), LINE_DIGITS)
    return {"gamma0": w, "diameter": d, "density": density, "cmn": can, "cdn": cdn, "cdt": cdt}


def damping_of(ba: float, ea: float, w: float, length: float, segments: int) -> float:
    """Internal damping ξ [N s] of MoorDyn's ``BA``: BA itself, or for BA < 0 (a damping
    ratio ζ = −BA) MoorDyn's ξ = ζ (L/N) √(EA w) (``Line::setup``), with EA [N] the line's
    (a table's last tension over its strain), w [kg/m], L [m] and N segments."""
    if ba >= 0.0:
        return ba
    return -ba * length / segments * math.sqrt(ea * w)


# -------------------------------------------------------------------- law tables ------
def law_table(law) -> str:
    """Strain–tension table of a law for MoorDyn (at most 30 points, :data:`TABLE_STRAINS`).

    Linear interpolation between the points is within 42 N of the Table 1 rope's law
    below 4 % strain.
    """
    T = np.asarray(law.elastic(TABLE_STRAINS), float)
    rows = "\n".join(f"{e:.9e} {t:.9e}" for e, t in zip(TABLE_STRAINS, T, strict=True))
    return f"Strain-tension curve\nStrain Tension\n(-) (N)\n{rows}"


def table_tolerance(T: np.ndarray) -> np.ndarray:
    """Allowed misfit [N] of a polynomial at table tensions T [N] printed with 10
    significant digits: twice their rounding, plus 1e-12 of the largest tension."""
    T = np.abs(np.asarray(T, float))
    return 1e-9 * T + 1e-12 * float(T.max(initial=0.0))


def polynomial_of_table(eps, T) -> tuple[list[float] | None, float, int]:
    """The fewest coefficients C_1..C_n [N] (n ≤ 9) with Σ C_i ε^i through every table
    point (ε > 0) to :func:`table_tolerance`; rounded to 8 significant digits when the
    rounded polynomial still fits.

    Returns:
        (coefficients or None, the best fit's largest misfit [N], its strain index).
    """
    e, t = np.asarray(eps, float), np.asarray(T, float)
    keep = e > 0.0
    e, t = e[keep], t[keep]
    tol = table_tolerance(t)
    scale = float(e.max())
    best = (math.inf, 0)
    for n in range(1, min(MAX_TERMS, e.size) + 1):
        A = np.stack([(e / scale) ** i for i in range(1, n + 1)], axis=1)
        c = np.linalg.lstsq(A, t, rcond=None)[0] / scale ** np.arange(1, n + 1)
        for cand in ([sig(v, LINE_DIGITS) for v in c], [float(v) for v in c]):
            miss = np.abs(_horner(cand, e) - t)
            if np.all(miss <= tol):
                return cand, float(miss.max()), int(np.argmax(miss))
            if miss.max() < best[0]:
                best = (float(miss.max()), int(np.argmax(miss)))
    return None, best[0], best[1]


def _horner(c: list[float], e: np.ndarray) -> np.ndarray:
    out = np.zeros_like(e)
    for v in reversed(c):
        out = (out + v) * e
    return out


# -------------------------------------------------------------------- the buoy --------
def body_rod(cyl, model: str, rho: float, segments: int = ROD_SEGMENTS) -> dict:
    """MoorDyn body and body-fixed Rod of a buoy (verification/peer_moordyn.py, "The buoy").

    Args:
        cyl: the equivalent cylinder (:class:`buoy.geometry.Cylinder`).
        model: fem_mooring's body model, ``quad``, ``ind`` or ``none``.
        rho: fluid density [kg/m^3].
        segments: segments of the Rod (the lumped-node rule of its drag and added mass).

    Returns:
        dict with the body's ``mass`` [kg], ``inertia`` (3,) [kg m^2], ``volume`` [m^3] and,
        unless the model is ``none``, the Rod's ``rod`` = dict(``d`` [m], ``cdn``, ``can``,
        ``cd_end``, ``ca_end`` [-], ``z_a``, ``z_b`` [m] (ends on the body axis),
        ``segments``).
    """
    D, h, V = cyl.diameter, cyl.height, cyl.volume
    inertia = [cyl.inertia_transverse, cyl.inertia_transverse, cyl.inertia_axial]
    if model == "none":  # no fluid forces on the body beyond buoyancy
        return {"mass": cyl.mass, "inertia": inertia, "volume": V}
    if model not in ("quad", "ind"):
        raise ValueError(f"buoy model {model!r} has no MoorDyn equivalent (quad, ind, none)")
    area = 0.25 * math.pi * D**2
    # MoorDyn's lumped nodes (half nodes at the ends) overestimate the added inertia
    # rho A Can integral z^2 dz = a1 h^2/12 by exactly the factor 1 + 2/N^2 (the trapezoidal
    # rule of z^2); the body's inertia takes the excess off, as MoorDyn's own Rod does for
    # a rod's mass (I_r_correction in Rod.cpp).
    excess = rho * V * cyl.c_m1 * h**2 / (6.0 * segments**2)
    inertia[0] -= excess
    inertia[1] -= excess
    rod = {
        "d": D,
        "cdn": cyl.c_d1,
        "can": cyl.c_m1,
        # two submerged ends, each 1/2 rho A CdEnd |v_q| v_q: Eq. 11's axial drag
        "cd_end": (cyl.c_d2 * area + cyl.c_d3 * D * h) / (2.0 * area),
        # two ends, each rho CaEnd (pi d^3 / 12) along the axis: a2 = rho V C_M2
        "ca_end": cyl.c_m2 * V / (2.0 * math.pi * D**3 / 12.0),
        "z_a": -0.5 * h,
        "z_b": 0.5 * h,
        "segments": int(segments),
    }
    # the Rod's buoyancy is rho g A h = rho g V: the body's own volume is zero
    return {"mass": cyl.mass, "inertia": inertia, "volume": 0.0, "rod": rod}


def body_scales(cyl, rod: dict) -> dict:
    """The scene's ``scale_cm1``, ``scale_cm2``, ``scale_cd1``, ``scale_cd2`` [-] of a
    MoorDyn Rod (``cdn``, ``can``, ``cd_end``, ``ca_end``) on the unscaled buoy ``cyl``
    (the inverse of :func:`body_rod`), to 9 significant digits."""
    D, h, V = cyl.diameter, cyl.height, cyl.volume
    area = 0.25 * math.pi * D**2
    raw = {
        "scale_cd1": rod["cdn"] / cyl.c_d1,
        "scale_cm1": rod["can"] / cyl.c_m1,
        "scale_cd2": (2.0 * area * rod["cd_end"] - cyl.c_d3 * D * h) / (cyl.c_d2 * area),
        "scale_cm2": rod["ca_end"] * 2.0 * math.pi * D**3 / 12.0 / (cyl.c_m2 * V),
    }
    return {k: sig(v, BODY_DIGITS - 1) for k, v in raw.items()}


def same_body(a: dict, b: dict, rel: float = 1e-9) -> str | None:
    """The first field where two :func:`body_rod` results differ beyond ``rel`` (the
    written precision), or None."""
    pairs = [("mass", a["mass"], b["mass"]), ("volume", a["volume"], b["volume"])]
    pairs += [(f"inertia[{i}]", x, y) for i, (x, y) in enumerate(zip(a["inertia"], b["inertia"]))]
    ra, rb = a.get("rod"), b.get("rod")
    if (ra is None) != (rb is None):
        return "rod"
    for k in ra or {}:
        pairs.append((f"rod {k}", ra[k], rb[k]))
    for name, x, y in pairs:
        if not math.isclose(x, y, rel_tol=rel, abs_tol=1e-9):
            return f"{name} {x:.10g} (buoy: {y:.10g})"
    return None
