"""The project's two kinds of user-facing failure."""

from __future__ import annotations


class SceneError(ValueError):
    """Bad input in a scene: names the field and the allowed values.

    Attributes:
        field: dotted path of the offending field, e.g. ``lines[0].length``.
    """

    def __init__(self, field: str, message: str):
        self.field = _one_line(str(field))
        super().__init__(f"{self.field}: {_one_line(str(message))}")


def _one_line(text: str) -> str:
    """``text`` with unprintable characters (newlines, controls) escaped: one clean line."""
    if text.isprintable():
        return text
    return "".join(c if c.isprintable() else c.encode("unicode_escape").decode() for c in text)


class NumericalFailure(RuntimeError):
    """A run that produced a non-finite state or lost convergence.

    Attributes:
        time: simulation time of the failure [s].  line, element: where, when known.
    """

    def __init__(self, message: str, *, time: float | None = None, line=None, element=None):
        self.time, self.line, self.element = time, line, element
        super().__init__(message)
