"""Reading a MoorDyn v2 input file into its sections and rows (no interpretation).

MoorDyn's layout (``MoorDyn::ReadInFile`` in MoorDyn2.cpp, docs/inputs.rst): a section
starts at a line holding ``---`` and the section's name; a table section has a label row
and a unit row before its data rows; OPTIONS rows are ``value name``.  Fields are split
on blanks.  Every row keeps its line number and text so that an error can quote them.
"""

from __future__ import annotations

from dataclasses import dataclass, field
from pathlib import Path

from .errors import SceneError

#: Section name → MoorDyn's accepted headers (a header line containing one of them).
SECTIONS = {
    "LINE TYPES": ("LINE DICTIONARY", "LINE TYPES"),
    "ROD TYPES": ("ROD DICTIONARY", "ROD TYPES"),
    "BODIES": ("BODIES", "BODY LIST", "BODY PROPERTIES"),
    "RODS": ("RODS", "ROD LIST", "ROD PROPERTIES"),
    "POINTS": (
        "POINTS",
        "POINT LIST",
        "POINT PROPERTIES",
        "CONNECTION PROPERTIES",
        "NODE PROPERTIES",
    ),
    "LINES": ("LINES", "LINE LIST", "LINE PROPERTIES"),
    "OPTIONS": ("OPTIONS",),
    "OUTPUTS": ("OUTPUTS", "OUTPUT"),
}
#: The file's first header and its end marker: no rows of their own.
_PASSIVE = ("MOORDYN INPUT FILE", "NEED THIS LINE", "END")


@dataclass(frozen=True)
class Row:
    """One data row: ``lineno`` (1-based), ``text`` and its blank-separated ``fields``."""

    lineno: int
    text: str
    fields: tuple[str, ...]


@dataclass
class MoorDynFile:
    """A MoorDyn input file's rows by section.

    Attributes:
        path: the file.  title: the free text after the first header.
        sections: section name (a key of :data:`SECTIONS`) → its data rows.
        unknown: header text → rows of a section this reader does not know.
    """

    path: Path
    title: str = ""
    sections: dict[str, list[Row]] = field(default_factory=dict)
    unknown: dict[str, list[Row]] = field(default_factory=dict)

    def rows(self, name: str) -> list[Row]:
        """The data rows of section ``name`` (none when it is absent)."""
        return self.sections.get(name, [])


def _section(header: str) -> str | None:
    up = header.upper()
    for name, keys in SECTIONS.items():
        if any(k in up for k in keys):
            return name
    return None


def read(path: str | Path) -> MoorDynFile:
    """Split a MoorDyn input file into sections and rows.

    Raises:
        SceneError: the file cannot be read, or a section appears twice.
    """
    p = Path(path)
    try:
        lines = p.read_text().splitlines()
    except OSError as exc:
        raise SceneError(str(p), f"cannot read MoorDyn input file ({exc.strerror})") from None
    except UnicodeDecodeError as exc:
        raise SceneError(str(p), f"not text (byte {exc.start})") from None
    out = MoorDynFile(path=p)
    current: list[Row] | None = None
    skip = 0
    for k, text in enumerate(lines, start=1):
        if "---" in text:
            name = _section(text)
            header = text.strip("- \t").strip()
            if name is None and any(m in header.upper() for m in _PASSIVE):
                current, skip = None, 0
                if k == 1 and len(lines) > 1:
                    out.title = lines[1].strip()
                continue
            if name in out.sections:
                raise SceneError(f"{p}:{k}", f"section {name} appears a second time: {text!r}")
            current = []
            if name is None:
                out.unknown[header or text.strip()] = current
            else:
                out.sections[name] = current
            skip = 0 if name in ("OPTIONS", "OUTPUTS") else 2
            continue
        if current is None:
            continue
        if skip:
            skip -= 1
            continue
        if text.strip():
            current.append(Row(k, text, tuple(text.split())))
    return out
