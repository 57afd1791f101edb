"""The on-disk cache of the compiled loops.

:mod:`fem_mooring.backend.loops` is copied into ``$FEM_MOORING_CACHE`` (default
``~/.cache/fem_mooring``) under a name keyed by a hash of its source and of the numba and
llvmlite versions, and imported from there: numba's ``cache=True`` then keeps the machine
code next to the copy, outside the source tree, and a second run of any scene loads it
instead of compiling.  The loops hold no form: the kernels, gather maps and entity
lists are their arguments, so one cache entry serves every scene.
"""

from __future__ import annotations

import hashlib
import importlib.util
import os
import sys
from pathlib import Path

_MODULE = None


def cache_dir() -> Path:
    """The cache directory (``$FEM_MOORING_CACHE`` or ``~/.cache/fem_mooring``)."""
    env = os.environ.get("FEM_MOORING_CACHE")
    return Path(env) if env else Path.home() / ".cache" / "fem_mooring"


def loops():
    """The compiled-loop module, imported from its cached copy (written on first use)."""
    global _MODULE
    if _MODULE is not None:
        return _MODULE
    import llvmlite
    import numba

    src = (Path(__file__).parent / "loops.py").read_text()
    key = hashlib.sha256(
        f"{src}\0{numba.__version__}\0{llvmlite.__version__}".encode()
    ).hexdigest()[:16]
    name = f"fem_mooring_loops_{key}"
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
    _MODULE = mod
    return mod
