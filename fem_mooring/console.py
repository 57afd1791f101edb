"""What the command shows a person: logs, a progress line, the summary table, versions.

* :func:`setup_logging` — quiet by default: the FFCx/cffi just-in-time compiler's
  ``INFO`` lines (``running build_ext``, the gcc command lines) go to a log file (``run``:
  ``OUT/run.log``) and to stderr only with ``--verbose``;
* :class:`Progress` — one line on a terminal: simulated time, steps, wall time, ETA;
* :func:`summary_table` — the headline quantities of ``summary.json`` with units;
* :func:`versions` — fem_mooring, DOLFINx, PETSc and petsc4py.
"""

from __future__ import annotations

import logging
import math
import sys
import time
from pathlib import Path

_MARK = "_fem_mooring"


def setup_logging(verbose: bool = False, log_file: Path | None = None) -> None:
    """Route log records: WARNING and above to stderr (INFO too when ``verbose``), and
    everything from INFO to ``log_file`` when given.

    The level is set on the stderr handlers, not only on the root logger: the cffi build
    that FFCx runs lowers the root logger's threshold to INFO while it compiles.
    """
    root = logging.getLogger()
    reset_logging()
    level = logging.INFO if verbose else logging.WARNING
    if not root.handlers:  # what FFCx's logging.basicConfig() would add, at our level
        h = logging.StreamHandler()
        h.setFormatter(logging.Formatter(logging.BASIC_FORMAT))
        setattr(h, _MARK, True)
        root.addHandler(h)
    for h in root.handlers:
        if type(h) is logging.StreamHandler:  # stderr handlers (not pytest's, not files)
            h.setLevel(level)
    if log_file is not None:
        f = logging.FileHandler(log_file, mode="a", encoding="utf-8")
        f.setLevel(logging.INFO)
        f.setFormatter(logging.Formatter("%(asctime)s %(levelname)s %(name)s: %(message)s"))
        setattr(f, _MARK, True)
        root.addHandler(f)
    root.setLevel(logging.INFO if verbose or log_file is not None else logging.WARNING)


def reset_logging() -> None:
    """Remove the handlers :func:`setup_logging` added (closing the log file)."""
    root = logging.getLogger()
    for h in list(root.handlers):
        if getattr(h, _MARK, False):
            root.removeHandler(h)
            h.close()


def versions() -> str:
    """``fem-mooring 0.1.0`` and the versions of DOLFINx, PETSc and petsc4py it runs on."""
    import petsc4py
    from petsc4py import PETSc

    from . import __version__

    try:
        import dolfinx

        dolfinx_version = dolfinx.__version__
    except ImportError:  # pragma: no cover - the code needs it to run, not to say so
        dolfinx_version = "not installed"
    try:
        import ufl

        ufl_version = ufl.__version__
    except (ImportError, AttributeError):
        ufl_version = "?"
    petsc = ".".join(str(v) for v in PETSc.Sys.getVersion())
    return (
        f"fem-mooring {__version__}\n"
        f"DOLFINx {dolfinx_version} (UFL {ufl_version})\n"
        f"PETSc {petsc}, petsc4py {petsc4py.__version__}\n"
        f"Python {sys.version.split()[0]}"
    )


def _clock(seconds: float) -> str:
    if not math.isfinite(seconds):
        return "--:--"
    s = int(round(seconds))
    return (
        f"{s // 3600}:{s // 60 % 60:02d}:{s % 60:02d}" if s >= 3600 else f"{s // 60}:{s % 60:02d}"
    )


class Progress:
    """A one-line progress display of a run on a terminal (nothing when not enabled).

    Args:
        t0, t_end: start and end time [s].  enabled: show it (a terminal, not ``--quiet``).
        stream: where it is drawn (stderr).  every: least wall time between redraws [s].
    """

    WIDTH = 24

    def __init__(self, t0: float, t_end: float, enabled: bool, stream=None, every: float = 0.2):
        self.t0, self.t_end, self.enabled = float(t0), float(t_end), bool(enabled)
        self.stream = stream or sys.stderr
        self.every = every
        self.start = time.perf_counter()
        self.first: tuple[float, float] | None = None  # (wall, t) of the first update
        self.last_draw = -math.inf
        self.shown = False

    def line(self, t: float, steps: int, wall: float, rate: float | None = None) -> str:
        """The text of the display at simulated time t [s] after ``wall`` seconds.

        ``rate``: wall seconds per simulated second of the stepping so far (for the ETA;
        by default ``wall`` over the simulated time).
        """
        span = max(self.t_end - self.t0, 1e-300)
        frac = min(max((t - self.t0) / span, 0.0), 1.0)
        if rate is None:
            rate = wall / (t - self.t0) if t > self.t0 else math.inf
        eta = rate * (self.t_end - t) if frac < 1.0 else 0.0
        fill = int(round(frac * self.WIDTH))
        bar = "#" * fill + "." * (self.WIDTH - fill)
        return (
            f"t = {t:.4g} / {self.t_end:g} s [{bar}] {100 * frac:5.1f} %  steps {steps}  "
            f"wall {_clock(wall)}  ETA {_clock(eta)}"
        )

    def update(self, t: float, steps: int) -> None:
        """Redraw (at most every ``every`` seconds) at simulated time t [s]."""
        if not self.enabled:
            return
        now = time.perf_counter()
        if now - self.last_draw < self.every and t < self.t_end:
            return
        self.last_draw = now
        if self.first is None:
            self.first = (now, t)
        w0, t0 = self.first
        rate = (now - w0) / (t - t0) if t > t0 else math.inf
        self.stream.write("\r" + self.line(t, steps, now - self.start, rate) + "\x1b[K")
        self.stream.flush()
        self.shown = True

    def close(self) -> None:
        """End the display's line (the next output starts on a fresh line)."""
        if self.shown:
            self.stream.write("\n")
            self.stream.flush()
            self.shown = False


def _kN(v) -> str:
    return "-" if v is None else f"{v / 1e3:#.4g}"


LEG_ROWS = (
    ("surge_amplitude", "surge amplitude", "m", 1.0),
    ("heave_amplitude", "heave amplitude", "m", 1.0),
    ("pitch_amplitude", "pitch amplitude", "deg", 180.0 / math.pi),
    ("phase_x", "phase x (Eq. 27)", "deg", 180.0 / math.pi),
)


def _line_rows(lines: dict) -> list[str]:
    cols = ("T0 start", "T0 end", "range start", "range end", "T min", "T max")
    keys = ("T0_start", "T0_end", "tension_range_start", "tension_range_end")
    rows = [
        f"  {'line':<12}" + "".join(f"{c:>12}" for c in cols) + f"{'min strain':>12}  slack",
        f"  {'':<12}" + "".join(f"{'[kN]':>12}" for _ in cols) + f"{'[-]':>12}",
    ]
    for name, d in lines.items():
        vals = [d.get(k) for k in (*keys, "tension_min", "tension_max")]
        strain = d.get("strain_min")
        rows.append(
            f"  {name:<12}"
            + "".join(f"{_kN(v):>12}" for v in vals)
            + (f"{strain:>12.3g}" if isinstance(strain, int | float) else f"{'-':>12}")
            + f"  {'yes' if d.get('slack') else 'no'}"
        )
    return rows


def summary_table(summary: dict, out: Path) -> str:
    """A short human summary of a run: status, the headline quantities with units,
    warnings, and where the files are (``summary.json`` has everything)."""
    s = summary
    rows = [
        f"{s.get('scene', '?')}: {s.get('status', '?')}",
        f"  simulated    {s.get('t_end') or 0:g} s in {s.get('steps', 0)} steps "
        f"({s.get('ts_type')}, P = {s.get('degree')}, {s.get('dofs')} dofs)",
        f"  wall time    {s.get('wall_time_s', 0):.1f} s "
        f"(stepping {s.get('stepping_time_s') or 0:.1f} s)",
    ]
    if s.get("lines"):
        rows += ["  end tensions (T0 at t = 0; ranges, min and max over the summary window):"]
        rows += _line_rows(s["lines"])
    leg = [
        f"  {label:<22} {s[k] * scale:.4g} {unit}"
        for k, label, unit, scale in LEG_ROWS
        if isinstance(s.get(k), int | float)
    ]
    for p in [k.removeprefix("T0_") for k in s if k.startswith("T0_")]:
        vals = [s.get(f"{q}_{p}") for q in ("T0", "tension_range", "tension_min")]
        if all(isinstance(v, int | float) for v in vals):
            T0, rng, low = (_kN(v) for v in vals)
            leg.append(f"  {'at point ' + p:<22} T0 {T0} kN, range {rng} kN, min {low} kN")
    if s.get("decay_peak_periods"):
        peaks = ", ".join(f"{p:.3g}" for p in s["decay_peak_periods"])
        leg.append(f"  {'decay peak periods':<22} {peaks} s")
    rows += leg
    warn = s.get("resolution_warning")
    if warn:
        rows.append(f"  warning: {warn['message'].removeprefix('warning: ')}")
    if s.get("failure"):
        rows.append(f"  failure: {s['failure']}")
    out = Path(out)
    files = (
        [p.name + ("/" if p.is_dir() else "") for p in sorted(out.iterdir())]
        if out.is_dir()
        else []
    )
    rows.append(f"  files in {out}/: {', '.join(files)}")
    return "\n".join(rows)
