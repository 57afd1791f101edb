"""Median time of one ``RigidBody.rhs`` call per hydrodynamic model, plain and compiled (D0).

Both evaluations run the same functions of :mod:`buoy.kernels`: as plain Python
(``RigidBody(...)``) and compiled by numba (``RigidBody(..., compiled=True)``,
:mod:`buoy.compiled`; compiled, or loaded from numba's cache, before timing). For each
model and evaluation the script times ``REPEAT`` blocks of ``NUMBER`` calls with the wall
clock and the process CPU clock and prints the medians per call [us]; it writes nothing.

Usage: ``python -m verification.bench_buoy [--number 2000] [--repeat 15]``.
"""

from __future__ import annotations

import argparse
import sys
import time
from collections.abc import Callable
from pathlib import Path

import numpy as np

try:
    import buoy
except ImportError:  # running from a source checkout without installation
    sys.path.insert(0, str(Path(__file__).resolve().parents[1]))
    import buoy

NUMBER = 2000
REPEAT = 15
MODELS = ("quad", "ind", "xyz", "none")


def median_times(call: Callable[[], object], number: int, repeat: int) -> tuple[float, float]:
    """Median wall and CPU time of one ``call()`` over ``repeat`` blocks of ``number`` [us]."""
    wall, cpu = [], []
    for _ in range(repeat):
        w0, c0 = time.perf_counter(), time.process_time()
        for _ in range(number):
            call()
        wall.append(time.perf_counter() - w0)
        cpu.append(time.process_time() - c0)
    return float(np.median(wall)) / number * 1e6, float(np.median(cpu)) / number * 1e6


def bench(
    model: str, compiled: bool, number: int = NUMBER, repeat: int = REPEAT
) -> tuple[float, float]:
    """Median (wall, CPU) time of one rhs call [us] for ``model`` on buoy D0."""
    body = buoy.RigidBody.from_cylinder(buoy.D0, model, compiled=compiled)
    state = buoy.make_state(
        (20.0, 0.0, -33.2),
        buoy.from_axis_angle((0.0, 1.0, 0.0), 0.2),
        (0.8, 0.05, -0.1),
        (0.02, 0.4, 0.01),
    )
    forces = np.array([[2.0e4, 0.0, -5.5e4]])
    body.rhs(0.0, state, forces)  # compiles (or loads from the cache) when compiled
    return median_times(lambda: body.rhs(0.0, state, forces), number, repeat)


def main(argv: list[str] | None = None) -> None:
    """Print the median microseconds per rhs call for every model, plain and compiled."""
    p = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    p.add_argument("--number", type=int, default=NUMBER, help="calls per timed block")
    p.add_argument("--repeat", type=int, default=REPEAT, help="timed blocks")
    a = p.parse_args(argv)
    print(f"us per rhs call, median of {a.repeat} x {a.number} (buoy D0, one attachment)")
    print("model   plain wall  plain CPU  compiled wall  compiled CPU  speed-up (wall)")
    for model in MODELS:
        pw, pc = bench(model, False, a.number, a.repeat)
        cw, cc = bench(model, True, a.number, a.repeat)
        print(f"{model:5s} {pw:12.2f} {pc:10.2f} {cw:14.2f} {cc:13.2f} {pw / cw:14.1f}")


if __name__ == "__main__":
    main()
