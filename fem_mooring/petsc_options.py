"""Pass PETSc command-line options (``-ts_type bdf -snes_monitor``) through unchanged."""

from __future__ import annotations

from petsc4py import PETSc


def insert(args: list[str]) -> list[str]:
    """Put every ``-key [value]`` of ``args`` into PETSc's options database.

    Returns the arguments that are not PETSc options (none: everything after the first
    option-looking word is treated as PETSc's).
    """
    opts = PETSc.Options()
    i = 0
    while i < len(args):
        key = args[i]
        if not key.startswith("-") or len(key) < 2:
            raise ValueError(f"PETSc option expected, got {key!r}")
        value = None
        if i + 1 < len(args) and not _is_option(args[i + 1]):
            value = args[i + 1]
            i += 1
        opts.setValue(key.lstrip("-"), "" if value is None else value)
        i += 1
    return []


def _is_option(word: str) -> bool:
    if not word.startswith("-"):
        return False
    try:
        float(word)
        return False
    except ValueError:
        return True
