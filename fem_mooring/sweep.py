"""Parameter sweeps: the product of grids, one run per point, resumable, in parallel.

    fem-mooring sweep SCENE.toml --grid lines.line2.end.period=1,2,3 --grid bodies.0.buoy=D0,D2
                     --workers 2 --out DIR

Each point runs in its own subdirectory ``DIR/<key>=<value>_...``.  A point whose
``summary.json`` says ``complete`` (for the same scene) next to a complete ``results.h5``
is skipped on a rerun, so a killed sweep resumes where it stopped: points that were in
flight are run again, from their ``checkpoint.h5`` when they wrote one
(``output.checkpoint_every``).  A point that fails numerically is recorded with its
diagnosis and the sweep goes on.  Locally the points run on ``concurrent.futures``
processes; under MPI

    mpiexec -n K python -m mpi4py.futures -m fem_mooring sweep ... --executor mpi

runs them on ``mpi4py.futures``' K − 1 workers.  The envelope table (``envelope.csv``) and
the paper-style envelope figure (``envelope.png``, Fig. 7/12 layout) are written at the end.
"""

from __future__ import annotations

import csv
import itertools
import json
import sys
import time
from pathlib import Path

from .errors import SceneError


def parse_grid(items: list[str]) -> list[tuple[str, list[str]]]:
    """``key=v1,v2,...`` items to (key, [values])."""
    out = []
    for it in items:
        if "=" not in it:
            raise SceneError(f"--grid {it}", "expected key=v1,v2,...")
        k, vals = it.split("=", 1)
        values = [v.strip() for v in vals.split(",") if v.strip()]
        if not values:
            raise SceneError(f"--grid {k}", "no values")
        out.append((k.strip(), values))
    return out


def point_name(assign: list[tuple[str, str]]) -> str:
    """Directory name of a point: the last part of each key with its value."""
    return "_".join(f"{k.split('.')[-1]}={v}" for k, v in assign).replace("/", "-")


def _toml_value(v: str) -> str:
    try:
        float(v)
        return v
    except ValueError:
        return v if v in ("true", "false") or v.startswith(("[", '"')) else f'"{v}"'


def _restart_point(out: Path, sc) -> Path | None:
    """The point's own checkpoint, if it holds this scene (else the point starts afresh)."""
    from . import checkpoint

    f = out / checkpoint.NAME
    if not f.exists():
        return None
    try:
        ok = checkpoint.read(f).scene_hash == checkpoint.scene_hash(sc.raw)
    except SceneError:
        ok = False
    return f if ok else None


def _worker_context():
    """The workers' start method: ``fork`` where there is one (POSIX), as Python up to 3.13
    chose on Linux.  Python 3.14 defaults to ``forkserver``, whose server imports the
    caller's main module again: a script that runs a sweep at its top level (a demo) would
    run again inside it, and the pool breaks (``ConnectionResetError``)."""
    import multiprocessing as mp

    return mp.get_context("fork") if "fork" in mp.get_all_start_methods() else None


def run_point(scene_path: str, sets: list[str], out: str) -> dict:
    """Run one point (in a worker process); returns its summary or its failure.

    A point killed earlier continues from its checkpoint when it has one of this scene.
    """
    _init_petsc_self()
    from . import scene as scene_mod
    from .console import setup_logging
    from .errors import NumericalFailure
    from .output import write_json
    from .runner import run_scene

    t0 = time.perf_counter()
    out_p = Path(out)
    out_p.mkdir(parents=True, exist_ok=True)
    # as ``run``: the JIT compiler's INFO lines go to the point's run.log, not the console
    setup_logging(log_file=out_p / "run.log")
    try:
        sc = scene_mod.load(scene_path, sets)
        text = Path(scene_path).read_text() + "\n# overrides: " + " ".join(sets) + "\n"
        restart = _restart_point(out_p, sc)
        return run_scene(sc, out_p, text, log=lambda *a: None, restart=restart)
    except NumericalFailure as exc:
        s = (
            json.loads((out_p / "summary.json").read_text())
            if (out_p / "summary.json").exists()
            else {"complete": False}
        )
        s.update(failure=str(exc), complete=False)
        return s
    except Exception as exc:  # noqa: BLE001 - a point's failure must not stop the sweep
        out_p.mkdir(parents=True, exist_ok=True)
        s = {
            "complete": False,
            "status": "failed",
            "failure": f"{type(exc).__name__}: {exc}",
            "wall_time_s": time.perf_counter() - t0,
        }
        write_json(out_p / "summary.json", s)
        return s


def _init_petsc_self() -> None:
    """Initialise PETSc on COMM_SELF in a worker: under ``mpi4py.futures`` a PETSc
    initialisation on COMM_WORLD would wait for ranks that are busy serving the pool."""
    import petsc4py

    if not getattr(petsc4py, "_fem_mooring_init", False):
        try:
            from mpi4py import MPI

            petsc4py.init(comm=MPI.COMM_SELF)
        except Exception:  # noqa: BLE001 - already initialised: nothing to do
            pass
        petsc4py._fem_mooring_init = True


def is_complete(d: Path, digest: str | None = None) -> bool:
    """Whether a point directory holds a complete run (of the scene with hash ``digest``).

    Complete means: ``summary.json`` (written last by a run) says so, its ``scene_hash``
    is ``digest`` (summaries without one predate the hash and are taken as they are), and
    ``results.h5`` is readable and says so too.  Partial results, a run killed before its
    summary, and a point of an edited scene are not complete.
    """
    f = d / "summary.json"
    if not f.exists():
        return False
    try:
        s = json.loads(f.read_text())
    except (json.JSONDecodeError, UnicodeDecodeError):
        return False
    if not (isinstance(s, dict) and s.get("complete") is True):
        return False
    if digest is not None and s.get("scene_hash", digest) != digest:
        return False
    import h5py

    try:
        with h5py.File(d / "results.h5", "r") as h:
            return bool(h.attrs.get("complete", False))
    except OSError:
        return False


def _progress(done: int, total: int, name: str, msg: str, t0: float) -> None:
    w = 30
    fill = int(w * done / max(total, 1))
    bar = "#" * fill + "." * (w - fill)
    print(
        f"[{bar}] {done}/{total} {time.perf_counter() - t0:7.1f} s  {name}: {msg}",
        flush=True,
        file=sys.stderr,
    )


def sweep(
    scene_path: Path,
    grids: list[str],
    out: Path,
    workers: int = 1,
    sets: list[str] | None = None,
    executor: str = "process",
) -> list[dict]:
    """Run the product of the grids; returns one record per point (grid values + summary)."""
    from . import scene as scene_mod
    from .checkpoint import scene_hash

    scene_mod.load(scene_path, sets)  # validate the base scene once, in this process
    grid = parse_grid(grids)
    keys = [k for k, _ in grid]
    points = [
        list(zip(keys, vals, strict=True)) for vals in itertools.product(*[v for _, v in grid])
    ]
    digests = {}
    for assign in points:  # validate every point before running any
        sc = scene_mod.load(scene_path, (sets or []) + [f"{k}={_toml_value(v)}" for k, v in assign])
        digests[point_name(assign)] = scene_hash(sc.raw)
    out.mkdir(parents=True, exist_ok=True)
    todo = [a for a in points if not is_complete(out / point_name(a), digests[point_name(a)])]
    t0 = time.perf_counter()
    print(
        f"sweep: {len(points)} points, {len(points) - len(todo)} already complete",
        file=sys.stderr,
        flush=True,
    )
    done = 0
    for a in points:
        if a not in todo:
            done += 1
            _progress(done, len(points), point_name(a), "skipped (already complete)", t0)
    if executor == "mpi":
        from mpi4py.futures import MPIPoolExecutor as Pool

        pool = Pool()
    else:
        from concurrent.futures import ProcessPoolExecutor

        pool = ProcessPoolExecutor(max_workers=max(1, workers), mp_context=_worker_context())
    with pool:
        futs = {}
        for a in todo:
            s = (sets or []) + [f"{k}={_toml_value(v)}" for k, v in a]
            futs[pool.submit(run_point, str(scene_path), s, str(out / point_name(a)))] = a
        from concurrent.futures import as_completed

        for f in as_completed(futs):
            res = f.result()
            msg = "ok" if res.get("complete") else f"FAILED ({res.get('failure')})"
            if res.get("restarted_at") is not None:
                msg += f" (continued from its checkpoint at t = {res['restarted_at']:g} s)"
            done += 1
            _progress(done, len(points), point_name(futs[f]), msg, t0)
    records = []
    for a in points:
        d = out / point_name(a)
        s = json.loads((d / "summary.json").read_text()) if (d / "summary.json").exists() else {}
        rec = {k.split(".")[-1]: v for k, v in a}
        rec.update({k: v for k, v in s.items() if not isinstance(v, dict | list)})
        if "resolution_warning" in s:  # time [s] of the first unresolved front, or empty
            w = s["resolution_warning"]
            rec["front_warning_t"] = "" if not w else w["time"]
        rec["dir"] = d.name
        records.append(rec)
    write_envelope(out, records, [k.split(".")[-1] for k in keys])
    return records


def write_envelope(out: Path, records: list[dict], keys: list[str]) -> None:
    """``envelope.csv`` and ``envelope.png`` of a sweep."""
    cols = list(dict.fromkeys(c for r in records for c in r))
    tmp = out / ".envelope.csv.tmp"
    with tmp.open("w", newline="") as fh:
        w = csv.DictWriter(fh, fieldnames=cols)
        w.writeheader()
        w.writerows(records)
    tmp.replace(out / "envelope.csv")
    if any("period" == k for k in keys):
        plot_envelope(out / "envelope.png", records, keys)


def _true(v) -> bool:
    """Truth of a value from a summary (bool) or from the CSV table (text)."""
    return v is True or v == "True"


PANELS = [
    ("surge_amplitude", "η̂_x [m]"),
    ("heave_amplitude", "η̂_z [m]"),
    ("pitch_amplitude", "θ̂ [deg]"),
    ("phase_x", "φ̂_x [deg]"),
    ("tension_range_C", "τ̂_C [kN]"),
    ("tension_range_B", "τ̂_B [kN]"),
]


def plot_envelope(path: Path, records: list[dict], keys: list[str]) -> None:
    """Envelope figure in the paper's Fig. 7 layout (filled markers: a line went slack)."""
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt
    import numpy as np

    others = [k for k in keys if k != "period"]
    groups: dict = {}
    for r in records:
        groups.setdefault(tuple(str(r.get(k)) for k in others), []).append(r)
    fig, axes = plt.subplots(3, 2, figsize=(10, 9), sharex=True)
    scale = {
        "pitch_amplitude": np.degrees(1.0),
        "phase_x": np.degrees(1.0),
        "tension_range_C": 1e-3,
        "tension_range_B": 1e-3,
    }
    markers = "osd^v<>p*h"
    for gi, (g, rs) in enumerate(sorted(groups.items())):
        rs = sorted((r for r in rs if _true(r.get("complete"))), key=lambda r: float(r["period"]))
        if not rs:
            continue
        tp = [float(r["period"]) for r in rs]
        slack = [_true(r.get("slack_line1")) or _true(r.get("slack_line2")) for r in rs]
        label = ", ".join(g) if g else None
        for ax, (key, ylab) in zip(axes.T.ravel(), PANELS, strict=True):
            y = [float(r.get(key, np.nan)) * scale.get(key, 1.0) for r in rs]
            (ln,) = ax.plot(tp, y, "-", lw=1, label=label)
            m = markers[gi % len(markers)]
            for xi, yi, sl in zip(tp, y, slack, strict=True):
                ax.plot(
                    xi,
                    yi,
                    m,
                    color=ln.get_color(),
                    markerfacecolor=ln.get_color() if sl else "white",
                )
            ax.set_ylabel(ylab)
    for ax in axes[-1]:
        ax.set_xlabel("T_p [s]")
    if groups and any(groups):
        axes[0, 0].legend(fontsize=8)
    fig.suptitle("envelope (filled markers: a line goes slack)")
    fig.tight_layout()
    tmp = path.with_name(f".{path.name}.tmp")
    fig.savefig(tmp, dpi=110, format="png")
    tmp.replace(path)
    plt.close(fig)
