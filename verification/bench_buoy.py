"""Median wall and CPU time of one ``RigidBody.rhs`` call per hydrodynamic model (buoy D0).

Usage: ``python3 verification/bench_buoy.py``. Prints one line per model, writes nothing.
"""

from __future__ import annotations

import sys
import time
import timeit
from pathlib import Path

import numpy as np

try:
    import buoy
except ImportError:  # running from a source checkout without installation
    sys.path.insert(0, str(Path(__file__).resolve().parents[1]))
    import buoy

NUMBER = 2000
REPEAT = 15


def bench(model: str) -> tuple[float, float]:
    """Median wall and CPU time of one rhs call [us] for ``model`` on buoy D0."""
    body = buoy.RigidBody.from_cylinder(buoy.D0, model)
    state = buoy.make_state(
        (20.0, 0.0, -33.2),
        buoy.from_axis_angle((0.0, 1.0, 0.0), 0.2),
        (0.8, 0.05, -0.1),
        (0.02, 0.4, 0.01),
    )
    forces = np.array([[2.0e4, 0.0, -5.5e4]])
    body.rhs(0.0, state, forces)
    call = lambda: body.rhs(0.0, state, forces)  # noqa: E731
    wall = timeit.repeat(call, number=NUMBER, repeat=REPEAT)
    cpu = timeit.Timer(call, timer=time.process_time).repeat(number=NUMBER, repeat=REPEAT)
    return float(np.median(wall)) / NUMBER * 1e6, float(np.median(cpu)) / NUMBER * 1e6


def main() -> None:
    """Print the median microseconds (wall, CPU) per rhs call for every model."""
    for model in ("quad", "ind", "xyz", "none"):
        wall, cpu = bench(model)
        print(
            f"{model:5s} {wall:7.2f} us wall, {cpu:7.2f} us CPU per rhs call "
            f"(median of {REPEAT}x{NUMBER})"
        )


if __name__ == "__main__":
    main()
