"""The on-disk cache of the compiled loops.

:mod:`fem_mooring.backend.loops` is copied into ``$FEM_MOORING_CACHE`` (default
``~/.cache/fem_mooring``) under a name keyed by a hash of its source and of the numba and
llvmlite versions, and imported from there: numba's ``cache=True`` then keeps the machine
code next to the copy, outside the source tree, and a second run of any scene loads it
instead of compiling.  The loops hold no form: the kernels, gather maps and entity
lists are their arguments, so one cache entry serves every scene.

:mod:`fem_mooring.backend.coupled_loops` (the fused coupled right-hand side) is cached the
same way, under a key that also hashes the files whose functions it compiles
(``loops.py``, :mod:`fem_mooring.coupling_kernels`, :mod:`buoy.kernels`): numba checks
only the time stamp of the caller's file, so an edit of a callee makes a new entry.
The recorder's read-out (:mod:`fem_mooring.output_row`) likewise.
"""

from __future__ import annotations

import hashlib
import importlib.util
import os
import sys
from pathlib import Path

_MODULES: dict[str, object] = {}
_HERE = Path(__file__).parent


def cache_dir() -> Path:
    """The cache directory (``$FEM_MOORING_CACHE`` or ``~/.cache/fem_mooring``)."""
    env = os.environ.get("FEM_MOORING_CACHE")
    return Path(env) if env else Path.home() / ".cache" / "fem_mooring"


def loops():
    """The compiled-loop module, imported from its cached copy (written on first use)."""
    return _cached("fem_mooring_loops", _HERE / "loops.py", ())


def coupled_loops():
    """The fused coupled right-hand side's module, imported from its cached copy."""
    import buoy.kernels

    from .. import coupling_kernels, line_kernels  # line_kernels: OVERFLOW of the checks

    deps = (
        _HERE / "loops.py",
        Path(coupling_kernels.__file__),
        Path(buoy.kernels.__file__),
        Path(line_kernels.__file__),
    )
    return _cached("fem_mooring_coupled", _HERE / "coupled_loops.py", deps)


def output_row():
    """The recorder's read-out (:mod:`fem_mooring.output_row`), imported from its cached
    copy (keyed also by the kernels it calls)."""
    import buoy.kernels

    from .. import coupling_kernels, line_kernels, output_row

    deps = (Path(line_kernels.__file__), Path(coupling_kernels.__file__))
    deps += (Path(buoy.kernels.__file__),)
    return _cached("fem_mooring_output_row", Path(output_row.__file__), deps)


def _cached(stem: str, source: Path, deps: tuple[Path, ...]):
    """The module ``source`` imported from its copy in :func:`cache_dir`, named ``stem``
    and a hash of its text, of the ``deps`` files' texts and of the numba and llvmlite
    versions."""
    if stem in _MODULES:
        return _MODULES[stem]
    import llvmlite
    import numba

    src = source.read_text()
    texts = [src, *(d.read_text() for d in deps), numba.__version__, llvmlite.__version__]
    key = hashlib.sha256("\0".join(texts).encode()).hexdigest()[:16]
    name = f"{stem}_{key}"
    path = cache_dir() / f"{name}.py"
    if not path.exists():
        path.parent.mkdir(parents=True, exist_ok=True)
        tmp = path.with_suffix(f".{os.getpid()}.tmp")
        tmp.write_text(src)
        tmp.replace(path)  # atomic: parallel runs see the whole file or none
    spec = importlib.util.spec_from_file_location(name, path)
    mod = importlib.util.module_from_spec(spec)
    sys.modules[name] = mod
    spec.loader.exec_module(mod)
    _MODULES[stem] = mod
    return mod
