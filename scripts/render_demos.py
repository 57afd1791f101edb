"""Run the literate demos (``demos/demo_*.py``) and render each to ``docs/demos/<name>.md``.

A demo is a Python file in the jupytext "percent" format: ``# %% [markdown]`` starts a
Markdown cell (its lines are comments, ``# `` removed), ``# %%`` a code cell.  Each demo
runs in its own process, cell by cell in one namespace; the Markdown file holds the
Markdown cells as text, the code cells as fenced ``python`` blocks, what each code cell
printed, and links to the figures a cell wrote into the output directory.

    python scripts/render_demos.py                 # every demo, full size
    python scripts/render_demos.py demo_taut_string --out docs/demos
    FEM_MOORING_DEMO_SIZE=small python scripts/render_demos.py   # the reduced size
"""

from __future__ import annotations

import argparse
import contextlib
import io
import os
import subprocess
import sys
import time
from pathlib import Path

ROOT = Path(__file__).resolve().parents[1]
DEMOS = ROOT / "demos"


def cells(source: str) -> list[tuple[str, str]]:
    """The (kind, text) cells of a percent-format file; kind is ``markdown`` or ``code``."""
    out: list[tuple[str, list[str]]] = []
    for line in source.splitlines():
        if line.startswith("# %%"):
            out.append(("markdown" if "[markdown]" in line else "code", []))
        elif out:
            out[-1][1].append(line)
        elif line.strip():
            out.append(("code", [line]))
    result = []
    for kind, lines in out:
        if kind == "markdown":
            lines = [ln[2:] if ln.startswith("# ") else ln.lstrip("#") for ln in lines]
        text = "\n".join(lines).strip("\n")
        if text.strip():
            result.append((kind, text))
    return result


def _figures(directory: Path) -> dict[Path, float]:
    return {p: p.stat().st_mtime for p in directory.glob("*.png")}


def render(demo: Path, out: Path) -> Path:
    """Execute ``demo`` cell by cell (in this process) and write ``out/<name>.md``."""
    out.mkdir(parents=True, exist_ok=True)
    namespace = {"__file__": str(demo), "__name__": "__main__"}
    parts = []
    start = time.perf_counter()
    for kind, text in cells(demo.read_text()):
        if kind == "markdown":
            parts.append(text)
            continue
        parts.append(f"```python\n{text}\n```")
        before = _figures(out)
        buffer = io.StringIO()
        with contextlib.redirect_stdout(buffer):
            exec(compile(text, str(demo), "exec"), namespace)
        printed = buffer.getvalue()
        sys.stdout.write(printed)
        if printed.strip():
            parts.append(f"```text\n{printed.rstrip()}\n```")
        for fig, mtime in sorted(_figures(out).items()):
            if before.get(fig) != mtime:
                parts.append(f"![{fig.stem}]({fig.name})")
    wall = time.perf_counter() - start
    size = os.environ.get("FEM_MOORING_DEMO_SIZE", "full")
    parts.append(
        f"---\n*Rendered from [`demos/{demo.name}`](../../demos/{demo.name}) by "
        f"`make demos` ({size} size, {wall:.0f} s).*"
    )
    md = out / f"{demo.stem}.md"
    md.write_text("\n\n".join(parts) + "\n")
    return md


def main(argv: list[str] | None = None) -> int:
    """Render the named demos (all by default), each in its own process."""
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("demos", nargs="*", help="demo names (default: every demos/demo_*.py)")
    ap.add_argument("--out", type=Path, default=ROOT / "docs" / "demos")
    ap.add_argument("--in-process", action="store_true", help=argparse.SUPPRESS)
    args = ap.parse_args(argv)
    names = args.demos or sorted(p.stem for p in DEMOS.glob("demo_*.py"))
    paths = [DEMOS / (n if n.endswith(".py") else f"{n}.py") for n in names]
    if args.in_process:
        for p in paths:
            print(f"wrote {render(p, args.out.resolve())}")
        return 0
    env = {
        **os.environ,
        "PYTHONPATH": str(ROOT),
        "FEM_MOORING_DEMO_FIGURES": str(args.out.resolve()),
    }
    status = 0
    for p in paths:
        print(f"== {p.name}", flush=True)
        cmd = [sys.executable, __file__, "--in-process", "--out", str(args.out), str(p)]
        status = subprocess.run(cmd, env=env, cwd=ROOT).returncode or status
    return status


if __name__ == "__main__":
    sys.exit(main())
