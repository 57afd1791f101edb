"""Median wall time of one ``RigidBody.rhs`` call per hydrodynamic model (buoy D0).

Usage: ``python3 verification/bench_buoy.py``. Prints one line per model, writes nothing.
"""

from __future__ import annotations

import sys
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


def bench(model: str) -> float:
    """Return the median time of one rhs call [us] for ``model`` on buoy D0."""
    body = buoy.RigidBody.from_cylinder(buoy.D0, model)
    state = buoy.make_state(
        (20.0, 0.0, -33.2),
        buoy.from_axis_angle((0.0, 1.0, 0.0), 0.2),
        (0.8, 0.05, -0.1),
        (0.02, 0.4, 0.01),
    )
    forces = np.array([[2.0e4, 0.0, -5.5e4]])
    body.rhs(0.0, state, forces)
    times = timeit.repeat(lambda: body.rhs(0.0, state, forces), number=NUMBER, repeat=REPEAT)
    return float(np.median(times)) / NUMBER * 1e6


def main() -> None:
    """Print the median microseconds per rhs call for every model."""
    for model in ("quad", "ind", "xyz", "none"):
        print(f"{model:5s} {bench(model):7.2f} us per rhs call (median of {REPEAT}x{NUMBER})")


if __name__ == "__main__":
    main()
