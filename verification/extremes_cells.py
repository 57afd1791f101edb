"""The cells of the stability matrix (``fem-mooring verify extremes``).

Each cell is a scene, an integrator and an end time; :mod:`verification.extremes` runs it,
classifies the outcome and compares it with its reference.  Scenes are built from the
files in ``cases/`` with overrides, or from small dictionaries validated by
:func:`fem_mooring.scene.parse`, so every cell goes through the same validation as a run.
"""

from __future__ import annotations

import math
from collections.abc import Callable
from dataclasses import dataclass, field
from pathlib import Path

import numpy as np

from fem_mooring.scene import Scene, load, parse

ROOT = Path(__file__).resolve().parents[1]
LINE2 = ROOT / "cases" / "line2_cyclic.toml"
LEG = ROOT / "cases" / "leg_D0_cyclic.toml"

ROPE = {"gamma0": 4.9, "diameter": 0.08, "density": 1362.0, "cmn": 1.0, "cdn": 1.0, "cdt": 0.1}
"""The seed polyester rope's mass, diameter and hydrodynamic coefficients (paper Table 1)."""
EA_ROPE = 5.8238e6  # its small-strain stiffness C_1 [N]


@dataclass(frozen=True)
class Cell:
    """One cell of the matrix.

    Attributes:
        group: the matrix block (``cfl``, ``implicit``, ``degree``, ``stiffness``, ``snap``,
            ``long``, ``pretension``, ``bound``).
        label: the cell's name in the tables.
        scene: t_end [s] -> the validated :class:`Scene`.
        t_end: end time [s] of the full matrix.  fast_t_end: end time in ``--fast`` (None:
            not in the fast subset).
        ts_type, cfl, dt, options, force_cfl: the integrator (dt None: CFL control).
        initial: optional system -> initial state (instead of the scene's statics).
        reference: compare with the same cell at half the step.
        output_dt: output interval [s] (tension sampling).
    """

    group: str
    label: str
    scene: Callable[[float], Scene]
    t_end: float
    fast_t_end: float | None = None
    ts_type: str = "ssp"
    cfl: float = 0.5
    dt: float | None = None
    options: tuple = ()
    force_cfl: bool = False
    initial: Callable | None = None
    reference: bool = True
    output_dt: float = 0.05
    notes: str = field(default="", compare=False)

    @property
    def integrator(self) -> str:
        """Short description of the integrator, e.g. ``ssp CFL 0.5`` or ``bdf Δt 0.1 s``."""
        opts = "".join(f" {k.removeprefix('ts_')}={v}" for k, v in self.options)
        step = f"Δt {self.dt:g} s" if self.dt is not None else f"CFL {self.cfl:g}"
        return f"{self.ts_type}{opts} {step}" + (" (forced)" if self.force_cfl else "")


# ------------------------------------------------------------------ scenes ------------
def line2(sets: list[str] | tuple = ()) -> Callable[[float], Scene]:
    """Seed Line 2 alone (``cases/line2_cyclic.toml``) with overrides."""
    return lambda t_end: load(LINE2, [*sets, f"time.t_end={t_end}"])


def leg(amplitude: float, sets: list[str] | tuple = ()) -> Callable[[float], Scene]:
    """The seed leg with buoy D0, fairlead at T_p = 4 s and amplitude ``amplitude`` [m]."""
    base = ["lines.line2.end.period=4.0", f"lines.line2.end.amplitude={amplitude}"]
    return lambda t_end: load(LEG, [*base, *sets, f"time.periods={t_end / 4.0}"])


def single_line(
    *,
    length: float,
    start: list[float],
    end: dict,
    law: dict,
    terms: list[str],
    elements: int,
    degree: int,
    statics: bool = True,
    seabed: dict | None = None,
    output_dt: float = 0.05,
    discretisation: dict | None = None,
) -> Callable[[float], Scene]:
    """One line of the seed rope's mass and diameter in 90 m of still water."""

    def build(t_end: float) -> Scene:
        env = {"depth": 90.0}
        if seabed:
            env["seabed"] = seabed
        return parse(
            {
                "name": "extremes",
                "environment": env,
                "materials": {"rope": {**law, **ROPE}},
                "lines": [
                    {
                        "name": "line",
                        "material": "rope",
                        "length": length,
                        "elements": elements,
                        "terms": ["tension", *terms],
                        "start": {"type": "fixed", "position": start},
                        "end": end,
                    }
                ],
                "discretisation": {"degree": degree, **(discretisation or {})},
                "time": {"t_end": t_end, "output_dt": min(output_dt, t_end)},
                "statics": {"enabled": statics},
            }
        )

    return build


def straight_slack(system) -> np.ndarray:
    """Every line straight between its end positions, at rest, and slack (|q| = span/L)."""
    x = np.zeros(system.size)
    X = x.reshape(-1, 9)
    for k, line in enumerate(system.lines):
        a = np.asarray(line.spec.start.position, float)
        b = np.asarray(line.spec.end.position, float)
        nodes = system.line_nodes[k].ravel()
        s = line.s_nodes.ravel() / line.spec.length
        X[nodes, 0:3] = a + np.outer(s, b - a)
        X[nodes, 6:9] = (b - a) / line.spec.length
    return x


def _linear(ea: float) -> dict:
    return {"law": "linear", "EA": ea}


def _fairlead(center, amplitude=0.5, period=5.0, ramp=1.0) -> dict:
    return {
        "type": "circle",
        "center": list(center),
        "amplitude": amplitude,
        "period": period,
        "ramp_periods": ramp,
    }


# ------------------------------------------------------------------ cells -------------
def _cfl_cells() -> list[Cell]:
    base = line2(["lines.line2.end.ramp_periods=1.0"])
    out = [
        Cell("cfl", f"CFL {c:g}", base, 6.0, 1.0 if c in (0.5, 1.5) else None, cfl=c)
        for c in (0.1, 0.5, 0.9, 1.5, 3.0)
    ]
    out += [
        Cell("cfl", f"CFL {c:g} forced", base, 6.0, 1.0, cfl=c, force_cfl=True, reference=False)
        for c in (1.5, 3.0)
    ]
    return out


def _implicit_cells() -> list[Cell]:
    base = line2(["lines.line2.end.ramp_periods=1.0"])
    schemes = [
        ("bdf", ()),
        ("theta", (("ts_theta_theta", "0.5"), ("ts_theta_endpoint", "1"))),
        ("beuler", ()),
    ]
    out = []
    for ts_type, opts in schemes:
        for dt in (0.01, 0.03, 0.1):
            fast = 2.0 if dt == 0.1 else None
            out.append(
                Cell(
                    "implicit",
                    f"{ts_type} Δt {dt:g}",
                    base,
                    6.0,
                    fast,
                    ts_type=ts_type,
                    dt=dt,
                    options=opts,
                    output_dt=dt * math.ceil(0.05 / dt - 1e-9),
                )
            )
    out.append(
        Cell(
            "implicit",
            "bdf order 4 Δt 0.1",
            base,
            10.0,
            None,
            ts_type="bdf",
            dt=0.1,
            options=(("ts_bdf_order", "4"),),
            output_dt=0.1,
            reference=False,
        )
    )
    return out


NODES = 50
"""Nodes per line (N (P + 1)) of the degree study, as in the seed's P = 4, N = 10."""


def _degree_cells() -> list[Cell]:
    out = []
    for p in range(1, 9):
        n = max(1, round(NODES / (p + 1)))
        sets = [
            "lines.line2.end.ramp_periods=1.0",
            f"discretisation.degree={p}",
            f"lines.line2.elements={n}",
        ]
        fast = 1.0 if p == 8 else None
        out.append(Cell("degree", f"P = {p}, N = {n}", line2(sets), 6.0, fast))
    return out


def _stiffness_cells() -> list[Cell]:
    out = []
    for e in range(3, 11):
        ea = 10.0**e
        sets = [
            f'materials.polyester={{law = "linear", EA = {ea:g}, gamma0 = 4.9, '
            "diameter = 0.08, density = 1362.0}",
            "lines.line2.elements=5",
            "discretisation.degree=2",
            "lines.line2.end.ramp_periods=0.5",
        ]
        fast = {3: 1.0, 10: 0.1}.get(e)
        out.append(Cell("stiffness", f"EA = 1e{e} N", line2(sets), 3.0, fast))
    return out


VISCOSITY = 'discretisation.limiter="viscosity"'
"""Override that turns shock capturing on with its default parameters."""


def _snap_cells() -> list[Cell]:
    out = []
    for a in (0.5, 1.0, 2.0, 5.0):
        label = f"leg D0, T_p = 4 s, a = {a:g} m"
        out.append(Cell("snap", label, leg(a), 16.0, None, output_dt=0.02))
        if a >= 2.0:
            out.append(
                Cell("snap", label + ", viscosity", leg(a, [VISCOSITY]), 16.0, None, output_dt=0.02)
            )
    for lim in (None, {"limiter": "viscosity"}):
        drop = single_line(
            length=100.0,
            start=[0.0, 0.0, -86.0],
            end={"type": "fixed", "position": [80.0, 0.0, -86.0]},
            law=_linear(EA_ROPE),
            terms=["gravity", "added_mass", "drag", "seabed"],
            elements=10,
            degree=2,
            statics=False,
            discretisation=lim,
        )
        label = "slack line dropped on the seabed" + (", viscosity" if lim else "")
        out.append(Cell("snap", label, drop, 20.0, 2.5, initial=straight_slack))
    return out


def kicked(speed: float) -> Callable:
    """Initial state: the static equilibrium plus v = speed · sin(π s/L) ẑ [m/s]."""

    def initial(system) -> np.ndarray:
        from fem_mooring.statics import StaticSolver

        x = StaticSolver(system).solve()
        X = x.reshape(-1, 9)
        for k, line in enumerate(system.lines):
            nodes = system.line_nodes[k].ravel()
            X[nodes, 5] = speed * np.sin(np.pi * line.s_nodes.ravel() / line.spec.length)
        return x

    return initial


def _long_cells() -> list[Cell]:
    def hanging(ea: float, statics: bool) -> Callable[[float], Scene]:
        return single_line(
            length=100.0,
            start=[0.0, 0.0, -50.0],
            end={"type": "fixed", "position": [80.0, 0.0, -50.0]},
            law=_linear(ea),
            terms=["gravity"],
            elements=4,
            degree=2,
            statics=statics,
            output_dt=10.0,
        )

    cn = (("ts_theta_theta", "0.5"), ("ts_theta_endpoint", "1"))
    return [
        Cell(
            "long",
            "EA = 1e4 N, static + 1 m/s kick, 1e4 s",
            hanging(1e4, True),
            1.0e4,
            100.0,
            initial=kicked(1.0),
            reference=False,
            output_dt=10.0,
        ),
        Cell(
            "long",
            "EA = 1e4 N, dropped slack, 1e4 s",
            hanging(1e4, False),
            1.0e4,
            None,
            initial=straight_slack,
            reference=False,
            output_dt=10.0,
        ),
        Cell(
            "long",
            "seed rope, static + 0.1 m/s kick, 1e4 s",
            hanging(EA_ROPE, True),
            1.0e4,
            None,
            ts_type="theta",
            dt=0.5,
            options=cn,
            initial=kicked(0.1),
            reference=False,
            output_dt=10.0,
        ),
        Cell(
            "long",
            "seed rope, dropped slack, 1e4 s",
            hanging(EA_ROPE, False),
            1.0e4,
            None,
            ts_type="theta",
            dt=0.5,
            options=cn,
            initial=straight_slack,
            reference=False,
            output_dt=10.0,
        ),
    ]


def _pretension_cells() -> list[Cell]:
    span = 180.0
    out = []
    for label, strain, terms in (
        ("pretension 1e-6 EA, no gravity", 1e-6, ["added_mass", "drag"]),
        ("exactly unstretched, no gravity", 0.0, ["added_mass", "drag"]),
        ("exactly unstretched, with gravity", 0.0, ["gravity", "added_mass", "drag"]),
    ):
        for lim in (None, {"limiter": "viscosity"}):
            sc = single_line(
                length=span / (1.0 + strain),
                start=[0.0, 0.0, -50.0],
                end=_fairlead([span, 0.0, -50.0], ramp=1.0),
                law=_linear(EA_ROPE),
                terms=terms,
                elements=10,
                degree=4,
                discretisation=lim,
            )
            name = label + (", viscosity" if lim else "")
            out.append(Cell("pretension", name, sc, 10.0, 2.0 if lim is None else None))
    return out


def _bound_cells() -> list[Cell]:
    """Forced CFL at 0.97 and 1.03 times the computed bound on a conservative line."""
    from fem_mooring.stability import Scheme, cfl_bound

    ssp = Scheme("ssp", (("ts_ssp_type", "rks3"), ("ts_ssp_nstages", "4")))
    out = []
    for p, n in ((2, 17), (4, 10), (8, 6)):
        sc = single_line(
            length=180.0,
            start=[0.0, 0.0, -50.0],
            end=_fairlead([180.0 * 1.003, 0.0, -50.0], ramp=1.0),
            law=_linear(EA_ROPE),
            terms=[],
            elements=n,
            degree=p,
        )
        bound = cfl_bound(ssp, p)
        for f in (0.97, 1.03):
            out.append(
                Cell(
                    "bound",
                    f"P = {p}, CFL = {f:g} × {bound:.3f}",
                    sc,
                    3.0,
                    None,
                    cfl=f * bound,
                    force_cfl=True,
                    reference=False,
                )
            )
    return out


def all_cells() -> list[Cell]:
    """Every cell of the full matrix, in table order."""
    return [
        *_cfl_cells(),
        *_implicit_cells(),
        *_degree_cells(),
        *_stiffness_cells(),
        *_snap_cells(),
        *_long_cells(),
        *_pretension_cells(),
        *_bound_cells(),
    ]


__all__ = ["Cell", "all_cells", "kicked", "leg", "line2", "single_line", "straight_slack"]
