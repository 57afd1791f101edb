"""Just-in-time compilation of forms that an interruption cannot poison.

FFCx marks a form being compiled by creating an empty ``<module>.c`` in its cache (the
lock) and every other process that needs the form waits for ``<module>.c.cached``.  FFCx
removes the lock when the compilation raises an ``Exception``, but not on a
``KeyboardInterrupt`` (Ctrl-C, or SIGTERM under ``fem-mooring run``) nor on a kill: the lock
stays, and every later compilation of that form waits for FFCx's timeout (10 s) and fails
with ``TimeoutError``.  A loaded machine also makes a second process wait longer than
that for a first one's compilation.

:func:`compile_jit` is the guard every compilation of the project goes through
(:func:`fem_mooring.compat.compile_form`, ``interpolate_expression``):

- it waits up to :data:`JIT_TIMEOUT` seconds (``FEM_MOORING_JIT_TIMEOUT``) for another
  process's compilation;
- a lock that this call created and left behind (an interruption) is moved aside to
  ``<module>.c.failed``, as FFCx does for a failed compilation;
- a timeout on a lock with no finished module (a process killed while compiling) moves the
  lock aside to ``<module>.c.stale`` and compiles once more.
"""

from __future__ import annotations

import inspect
import os
import re
from collections.abc import Callable
from pathlib import Path

from .errors import SceneError

#: Seconds a compilation waits for another process's compilation of the same form.
JIT_TIMEOUT = 120
_LOCK = re.compile(r"remove (\S+?\.c)\b")


def timeout() -> int:
    """:data:`JIT_TIMEOUT`, or ``FEM_MOORING_JIT_TIMEOUT`` (whole seconds, 1 to 86 400)."""
    text = os.environ.get("FEM_MOORING_JIT_TIMEOUT")
    if text is None:
        return JIT_TIMEOUT
    try:
        value = int(text)
    except ValueError:
        value = 0
    if not 1 <= value <= 86400:
        raise SceneError(
            "FEM_MOORING_JIT_TIMEOUT", f"must be whole seconds in [1, 86400]; got {text!r}"
        )
    return value


def cache_dir() -> Path:
    """DOLFINx's JIT cache directory (``XDG_CACHE_HOME``/fenics by default)."""
    import dolfinx.jit as djit

    get = getattr(djit, "get_options", None) or djit.get_parameters
    return Path(get()["cache_dir"])


def _locks(folder: Path) -> set[str]:
    """Names of the C files (locks or sources) in the cache."""
    try:
        return {n for n in os.listdir(folder) if n.endswith(".c")}
    except OSError:
        return set()


def _unfinished(folder: Path, names: set[str]) -> list[Path]:
    """The C files among ``names`` with no finished module beside them."""
    return [folder / n for n in names if not (folder / n).with_suffix(".c.cached").exists()]


def _set_aside(lock: Path, suffix: str) -> None:
    try:
        lock.replace(lock.with_suffix(suffix))
    except OSError:  # gone already: another process finished or cleared it
        pass


def _jit_keyword(build: Callable) -> str | None:
    """The name of ``build``'s JIT options argument on this DOLFINx, if it has one."""
    try:
        params = inspect.signature(build).parameters
    except (TypeError, ValueError):
        return None
    return next((k for k in ("jit_options", "jit_params") if k in params), None)


def compile_jit(build: Callable, *args, **kwargs):
    """``build(*args, **kwargs)`` (``fem.form``, ``fem.Expression``) under the guard of
    the module docstring: its result."""
    key = _jit_keyword(build)
    if key is not None:
        kwargs = {**kwargs, key: {**kwargs.get(key, {}), "timeout": timeout()}}
    folder = cache_dir()
    for attempt in (0, 1):
        before = _locks(folder)
        try:
            return build(*args, **kwargs)
        except TimeoutError as exc:
            match = _LOCK.search(str(exc))
            lock = Path(match.group(1)) if match else None
            if attempt or lock is None or lock.with_suffix(".c.cached").exists():
                raise
            _set_aside(lock, ".c.stale")
        except BaseException:
            # an interruption (or a failure FFCx did not clean up): this call's own locks
            for lock in _unfinished(folder, _locks(folder) - before):
                _set_aside(lock, ".c.failed")
            raise
