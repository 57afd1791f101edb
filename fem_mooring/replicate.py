"""Independent copies of a scene in one system (``fem-mooring bench scale``).

:func:`replicate` turns a scene with lines and bodies into one with ``copies`` copies of
all of them, copy j moved by j · ``spacing`` in y and its names suffixed ``_j``; the
copy goes through the ordinary validation (:func:`fem_mooring.scene.parse`), so its
system is built as any scene's is.  Lines do not interact with each other and the
environment (gravity, seabed, water, current) does not depend on y, so the copies
evolve independently and identically.  :func:`tile_state` puts a state of the original
system (its statics, say) into every copy of the replicated one.
"""

from __future__ import annotations

import copy
from pathlib import Path

import numpy as np

from .errors import SceneError
from .scene import Scene, parse

#: The key that holds an end's position [m], by end type and by motion name.
_POSITION_KEYS = {"fixed": "position", "free": "position", "circle": "center"}
_MOTION_KEYS = {"circle": "center", "sine": "center", "ramp": "start", "step": "start"}


def _shift_end(end: dict, dy: float, bodies: dict, path: str) -> None:
    """Move an end table by ``dy`` [m] in y (in place); a body end takes the copy's body."""
    kind = end.get("type")
    if kind == "body":
        end["body"] = bodies.get(end.get("body"), end.get("body"))
        return
    key = _POSITION_KEYS.get(kind)
    if kind == "motion":
        key = _MOTION_KEYS.get(end.get("motion"))
    if key is not None and isinstance(end.get(key), list) and len(end[key]) == 3:
        end[key] = [end[key][0], end[key][1] + dy, end[key][2]]
    elif kind == "motion" and end.get("motion") == "table":
        if "file" in end:
            raise SceneError(
                f"{path}.file",
                "a motion table read from a file cannot be replicated; give "
                "the columns inline (time, x, y, z)",
            )
        if isinstance(end.get("y"), list):
            end["y"] = [v + dy for v in end["y"]]


def replicate_data(data: dict, copies: int, spacing: float) -> dict:
    """The scene dictionary ``data`` (as read from TOML) with ``copies`` copies of its
    lines and bodies, copy j moved by j · ``spacing`` [m] in y and named ``NAME_j``.

    The analysis points are kept for copy 0 (``line1.end`` becomes ``line1_0.end``).

    Raises:
        SceneError: ``copies`` below 1, or an end that cannot be moved (a motion table
            read from a file).
    """
    if isinstance(copies, bool) or not isinstance(copies, int) or copies < 1:
        raise SceneError("copies", f"expected a positive integer, got {copies!r}")
    out = copy.deepcopy(data)
    lines = data.get("lines", [])
    bodies = data.get("bodies", [])
    line_names = [ln.get("name", f"line{k + 1}") for k, ln in enumerate(lines)]
    body_names = [b.get("name", f"body{i + 1}") for i, b in enumerate(bodies)]
    out["lines"], out["bodies"] = [], []
    for j in range(copies):
        dy = j * float(spacing)
        names = {b: f"{b}_{j}" for b in body_names}
        for i, b in enumerate(bodies):
            nb = copy.deepcopy(b)
            nb["name"] = names[body_names[i]]
            if isinstance(nb.get("attachment_position"), list):
                p = nb["attachment_position"]
                nb["attachment_position"] = [p[0], p[1] + dy, p[2]]
            out["bodies"].append(nb)
        for k, ln in enumerate(lines):
            nl = copy.deepcopy(ln)
            nl["name"] = f"{line_names[k]}_{j}"
            for which in ("start", "end"):
                if isinstance(nl.get(which), dict):
                    _shift_end(nl[which], dy, names, f"lines[{k}].{which}")
            out["lines"].append(nl)
    if not bodies:
        del out["bodies"]
    points = out.get("analysis", {}).get("points")
    if isinstance(points, dict):
        out["analysis"]["points"] = {key: _first_copy(v, line_names) for key, v in points.items()}
    return out


def _first_copy(point, line_names: list[str]):
    """``LINE.end`` of the original scene as the same point of copy 0."""
    if isinstance(point, str) and "." in point:
        ln, which = point.rsplit(".", 1)
        if ln in line_names:
            return f"{ln}_0.{which}"
    return point


def replicate(scene: Scene, copies: int, spacing: float = 500.0, base: Path | None = None) -> Scene:
    """The validated scene of ``copies`` independent copies of ``scene`` (see
    :func:`replicate_data`); ``spacing``: distance between copies in y [m]; ``base``: the
    directory relative paths in the scene start from (the scene file's)."""
    return parse(replicate_data(scene.raw, copies, spacing), base=base)


def tile_state(one, x1: np.ndarray, many, copies: int, spacing: float) -> np.ndarray:
    """The state of the replicated system ``many`` with every copy in the state ``x1`` of
    the original system ``one`` (moved by j · ``spacing`` [m] in y); the static balance of
    ``one`` (:meth:`fem_mooring.system.CableSystem.set_balance`) is tiled too.

    Args:
        one, many: the original and the replicated systems (a
            :class:`~fem_mooring.system.CableSystem` or a coupled system of one).
        x1: a state of ``one``.  copies: the number of copies in ``many``.
    """
    c1, ck = _cable(one), _cable(many)
    nl, nb = len(c1.lines), _bodies(one)
    if len(ck.lines) != copies * nl or _bodies(many) != copies * nb:
        raise ValueError(f"the replicated system does not hold {copies} copies of the original")
    x = np.zeros(many.size)
    n1, nk = c1.nodal(x1[: c1.size]), ck.nodal(x[: ck.size])
    for j in range(copies):
        for m in range(nl):
            nodes = ck.line_nodes[j * nl + m]
            nk[nodes] = n1[c1.line_nodes[m]]
            nk[nodes, 1] += j * spacing  # r_y
        for i in range(nb):
            o1, ok = c1.size + 13 * i, ck.size + 13 * (j * nb + i)
            x[ok : ok + 13] = x1[o1 : o1 + 13]
            x[ok + 1] += j * spacing  # the centre of mass, y
    if c1.balance is not None:
        ck.balance = tuple(_tile_nodal(c1, b, ck, copies) for b in c1.balance)
    if nb:
        many.set_end_data(x)
    return x


def _tile_nodal(c1, b1: np.ndarray, ck, copies: int) -> np.ndarray:
    """A nodal vector of the original cable system repeated in every copy."""
    out = np.zeros(ck.size)
    n1, nk = c1.nodal(b1), ck.nodal(out)
    nl = len(c1.lines)
    for j in range(copies):
        for m in range(nl):
            nk[ck.line_nodes[j * nl + m]] = n1[c1.line_nodes[m]]
    return out


def _cable(system):
    return getattr(system, "cable", system)


def _bodies(system) -> int:
    return len(getattr(system, "bodies", ()))
