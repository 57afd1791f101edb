"""PETSc options: passed through from the command line, named in errors.

Options from the command line (``-ts_type bdf -snes_monitor``) go into PETSc's options
database unchanged (:func:`insert`; :func:`remove` takes them out again); the scene's
``time.petsc`` table gives defaults.  :mod:`fem_mooring.options_check` validates them
before a run.  :func:`option_error` turns a PETSc error into one line naming the option,
:func:`used` asks PETSc whether it read an option.
"""

from __future__ import annotations

import ctypes
import math
import re

from petsc4py import PETSc

from .compat import RENAMED_OPTIONS, options_renamed, user_option_name
from .errors import SceneError

_cli_keys: list[str] = []
_allow_unused = False


def insert(args: list[str]) -> list[str]:
    """Put every ``-key [value]`` of ``args`` into PETSc's options database.

    The keys are remembered for the validation (:mod:`fem_mooring.options_check`) and
    :func:`remove`.

    Returns:
        The keys inserted (without the leading dash).
    """
    opts = PETSc.Options()
    i, keys = 0, []
    while i < len(args):
        key = args[i]
        if not key.startswith("-") or len(key) < 2:
            raise ValueError(f"PETSc option expected, got {key!r}")
        value = None
        if i + 1 < len(args) and not _is_option(args[i + 1]):
            value = args[i + 1]
            i += 1
        name = key.lstrip("-")
        if not name or not name.isprintable() or any(c.isspace() for c in name):
            raise SceneError(key, "not a PETSc option name (expected -name [value])")
        opts.setValue(name, "" if value is None else value)
        keys.append(name)
        i += 1
    _cli_keys.extend(k for k in keys if k not in _cli_keys)
    return keys


def remove() -> None:
    """Take the command line's options out of PETSc's database again."""
    opts = PETSc.Options()
    for k in _cli_keys:
        opts.delValue(k)
    _cli_keys.clear()
    allow_unused(False)


def allow_unused(flag: bool = True) -> None:
    """Warn about options PETSc reads nowhere instead of refusing them."""
    global _allow_unused
    _allow_unused = bool(flag)


def unused_allowed() -> bool:
    """Whether options PETSc reads nowhere are warned about rather than refused."""
    return _allow_unused


def cli_keys() -> list[str]:
    """The options the command line inserted (without the leading dash)."""
    return list(_cli_keys)


def _is_option(word: str) -> bool:
    if not word.startswith("-"):
        return False
    try:
        float(word)
        return False
    except ValueError:
        return True


# ------------------------------------------------------------------ option naming -----
def option_field(key: str, inserted, scene_options) -> str:
    """The field that set a PETSc option: the scene's, or ``-key`` from the command line.

    A renamed option set under its new name by ``compat.alias_petsc_options`` is named by
    the old name the user wrote.
    """
    key = user_option_name(key, inserted)
    if key not in inserted:
        return f"-{key}"
    if key == "ts_type":
        return "time.ts_type"
    return f"time.petsc.{key}" if key in scene_options else f"PETSc option -{key}"


def option_error(exc: Exception, inserted, scene_options, values=None) -> SceneError:
    """A :class:`SceneError` naming the PETSc option whose value PETSc rejected.

    PETSc quotes the bad value (``Unknown TS type: foo``, ``Input string abc has no
    integer value``); the option holding it is named by its scene field, or by ``-name``
    when it came from the command line.  ``values`` adds option values no longer in the
    database (the scene's, removed after the integrator was built).
    """
    reason = first_line(exc)
    # PETSc 3.22 ends a quoted value with a full stop ("Newly set value nan. less than ...")
    padded = " " + re.sub(r"\.(\s|$)", r" \1", reason.replace(":", " ").replace('"', " ")) + " "
    known = {**(values or {}), **PETSc.Options().getAll()}
    for old, new in RENAMED_OPTIONS.items():  # the new name's copy is not the user's value
        if new in inserted and old in known:
            known.pop(new, None)
    words = padded.lower()

    def score(k: str, v: str) -> tuple:
        user = k in _cli_keys or k in scene_options  # before the integrator's defaults
        named = " ".join(k.split("_")[-2:]) in words  # "KSP type" for ksp_type
        return (user, named, len(v))

    quoted = [
        (score(k, str(v)), k, str(v)) for k, v in known.items() if str(v) and f" {v} " in padded
    ]
    if not quoted:
        return SceneError(suspects(scene_options), reason)
    _, key, value = max(quoted)  # a user's value, named, longest: "foo" before a stray "4"
    return SceneError(
        option_field(key, inserted, scene_options), f"PETSc rejected {value!r}: {reason}"
    )


def suspects(scene_options) -> str:
    """The user's options, as the field of an error PETSc does not pin on one option."""
    cli = [f"-{k}" for k in _cli_keys]
    scene = [f"time.petsc.{k}" for k in scene_options]
    return "PETSc options" + (f" ({', '.join(cli + scene)})" if cli or scene else "")


def first_line(exc: Exception) -> str:
    """The PETSc error's reason line, without its traceback of C frames."""
    lines = [ln.strip() for ln in str(exc).splitlines() if ln.strip()]
    keep = [ln for ln in lines if "failed due to" in ln or "DIVERGED" in ln]
    return (keep or lines or ["PETSc error"])[-1].removeprefix("[0] ")


# ------------------------------------------------------------------ used options ------
def _library():
    """PETSc's shared library as loaded by petsc4py (None where it cannot be found)."""
    try:
        with open("/proc/self/maps") as f:
            paths = [ln.split()[-1] for ln in f if "libpetsc" in ln and ".so" in ln]
        lib = ctypes.CDLL(paths[0])
        fn = lib.PetscOptionsUsed
    except (OSError, IndexError, AttributeError):
        return None
    fn.argtypes = [ctypes.c_void_p, ctypes.c_char_p, ctypes.POINTER(ctypes.c_int)]
    return fn


_USED = _library()


def used(key: str) -> bool | None:
    """Whether PETSc has read option ``key`` (None: PETSc does not say, not checked).

    A renamed option (``compat.RENAMED_OPTIONS``) counts as read when PETSc read either
    name: after 3.22 PETSc reads the new name, set beside the old one.
    """
    if _USED is None:
        return None
    if key in _read_as_new:
        return True
    if options_renamed() and key in RENAMED_OPTIONS:
        return bool(_used(key) or _used(RENAMED_OPTIONS[key]))
    return _used(key)


_read_as_new: set[str] = set()
"""Old names of renamed options whose new-name copy PETSc read (the copy is deleted after
set-up, and its read flag with it: :func:`note_renamed_reads` keeps the fact)."""


def note_renamed_reads(inserted, prefix: str = "") -> None:
    """Before the copies ``compat.alias_petsc_options`` set are deleted: remember which
    were read, so :func:`used` of the user's old name stays true."""
    for old, new in RENAMED_OPTIONS.items():
        if new in inserted and _used(prefix + new):
            _read_as_new.add(old)
        elif new in inserted:
            _read_as_new.discard(old)


def _used(key: str) -> bool | None:
    flag = ctypes.c_int(0)
    if _USED(None, key.encode(), ctypes.byref(flag)) != 0:
        return None
    return bool(flag.value)


def fresh(keys) -> None:
    """Mark options as not yet read (set again: PETSc keeps a read flag per entry)."""
    opts = PETSc.Options()
    for k in keys:
        _read_as_new.discard(k)
        if opts.hasName(k):
            v = opts.getString(k)
            opts.delValue(k)
            opts.setValue(k, v)


def check_step(dt: float, t_end: float | None, field: str) -> None:
    """Refuse a step that is not finite, below the progress floor, or above ``t_end``."""
    from .guards import MIN_STEP_FRACTION

    if not math.isfinite(dt) or dt <= 0.0:
        raise SceneError(field, f"time step {dt:g} s: must be a finite number above 0 s")
    if t_end is None:
        return
    floor = MIN_STEP_FRACTION * t_end
    if not floor <= dt <= t_end:
        raise SceneError(
            field,
            f"time step {dt:g} s is outside [{floor:.3g}, {t_end:g}] s "
            f"({MIN_STEP_FRACTION:g} × t_end to t_end)",
        )
