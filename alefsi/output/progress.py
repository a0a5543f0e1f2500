"""Progress a person can read: percentage, elapsed time and ETA on long work, and time estimates.

    eta_text(done, total, elapsed)   '43% (65/150 steps), elapsed 0:12, ETA 0:16'
    Bar(total, label)                a one-line bar redrawn in place on stderr when it is a terminal
                                     (nothing when it is not, or when disabled: --quiet)
    estimate_seconds(preset, numerics)  a documented per-step cost of a preset x its steps
    describe_plan(...)               what `figure N` / `reproduce` will compute, with the estimate

The per-step costs are the measurements documented in docs/simulation.md (2-core development
machine, warm form cache); they are estimates for planning, not claims about another machine.
No dolfin import, no module-level state.
"""
from __future__ import annotations

import sys
import time

__all__ = ["fmt_duration", "eta_text", "Bar", "SECONDS_PER_STEP", "SETUP_SECONDS",
           "estimate_seconds", "describe_plan"]

# preset -> (seconds per step, where it was measured); docs/simulation.md
SECONDS_PER_STEP = {
    "fast": (0.15, "0.10-0.17 s/step at 10 240 cells (docs/simulation.md, Fast path)"),
    "coarse": (0.88, "354 s for 400 steps (docs/simulation.md, Measurements)"),
    "quick": (0.18, "~27 s for 150 steps (docs/simulation.md, Measurements)"),
    "tiny": (0.055, "17.6 s cold of which 15 s setup, 48 steps (docs/simulation.md)"),
    "paper": (4.8, "4.8 s/step serial at 187 911 cells (bench/results/published.md)"),
    "paper-text": (54.0, "54 s/step at 187 884 cells (docs/simulation.md, Measurements)"),
}
SETUP_SECONDS = 2.0         # mesh, forms (warm cache), probe, sampling operators of a ~1e4-cell case
FIRST_COMPILE_SECONDS = 15.0
PERTURBATION_SECONDS = 0.8  # one perturbation-FEM case in a sweep (bench/results/perturbation.md: 96 in 75 s)


def fmt_duration(seconds: float) -> str:
    """'0:07', '12:34', '3:02:10', '2.3 d'."""
    if seconds != seconds or seconds < 0:           # NaN
        return "?"
    s = int(round(seconds))
    if s >= 2 * 86400:
        return f"{seconds / 86400:.1f} d"
    h, rem = divmod(s, 3600)
    m, s = divmod(rem, 60)
    return f"{h}:{m:02d}:{s:02d}" if h else f"{m}:{s:02d}"


def eta_text(done: int, total: int, elapsed: float, unit: str = "steps", at_most: bool = False) -> str:
    """Percentage, elapsed and remaining time of `done` of `total` units after `elapsed` seconds.

    at_most: the work may stop early (a stop tolerance), so the ETA is an upper bound."""
    pct = 100.0 * done / total if total else 100.0
    text = f"{pct:.0f}% ({done}/{total} {unit}), elapsed {fmt_duration(elapsed)}"
    if 0 < done < total:
        eta = elapsed / done * (total - done)
        text += f", ETA {'<= ' if at_most else ''}{fmt_duration(eta)}"
    return text


class Bar:
    """A progress line redrawn in place on a terminal (stderr).  Silent unless enabled and stderr is
    a terminal; redrawn at most every `every` seconds; clear() before printing other lines."""

    def __init__(self, total: int, label: str, *, enabled: bool = True, stream=None,
                 unit: str = "steps", at_most: bool = False, every: float = 0.2, width: int = 24):
        self.stream = sys.stderr if stream is None else stream
        isatty = getattr(self.stream, "isatty", lambda: False)
        self.on = bool(enabled) and bool(isatty())
        self.total, self.label, self.unit, self.at_most = max(int(total), 1), label, unit, at_most
        self.every, self.width = every, width
        self.t0 = time.monotonic()
        self._last_draw = -1e9
        self._shown = False

    def update(self, done: int, note: str = "") -> None:
        if not self.on:
            return
        now = time.monotonic()
        if done < self.total and now - self._last_draw < self.every:
            return
        self._last_draw = now
        fill = int(self.width * min(done, self.total) / self.total)
        bar = "#" * fill + "-" * (self.width - fill)
        text = eta_text(done, self.total, now - self.t0, self.unit, self.at_most)
        self.stream.write(f"\r\033[K{self.label} [{bar}] {text}{'  ' + note if note else ''}")
        self.stream.flush()
        self._shown = True

    def clear(self) -> None:
        if self.on and self._shown:
            self.stream.write("\r\033[K")
            self.stream.flush()
            self._shown = False
            self._last_draw = -1e9          # redraw at the next update

    def close(self) -> None:
        self.clear()


def estimate_seconds(preset_name: str, numerics) -> tuple:
    """(seconds, how) for one simulation of a named preset: setup + its maximum number of steps x
    the documented cost per step; (None, why) for a preset without a measurement."""
    if preset_name not in SECONDS_PER_STEP:
        return None, f"no measured cost for preset {preset_name!r}"
    per, src = SECONDS_PER_STEP[preset_name]
    n = numerics.n_steps
    bound = "at most " if numerics.stop_tol is not None else ""
    return SETUP_SECONDS + n * per, f"{bound}{n} steps x {per:g} s ({src})"


def describe_plan(what: str, to_compute: list, cached: list, preset_name: str, numerics,
                  jobs: int = 1, perturbation: int = 0) -> list:
    """Lines saying which simulations `what` will compute, which are cached, and how long;
    `perturbation` perturbation-FEM cases (periodic state, cached; `jobs` processes share a grid's
    gamma values, which the estimate, an upper bound, does not count on)."""
    lines = []
    procs = f"; {jobs} processes" if jobs > 1 else ""
    pert = (f"{what}: {perturbation} perturbation-FEM cases (periodic state, about "
            f"{PERTURBATION_SECONDS:g} s each when not cached: "
            f"{fmt_duration(perturbation * PERTURBATION_SECONDS)} at most{procs})") if perturbation else None
    if not to_compute and not cached:
        return [pert or f"{what}: theory only, no simulation"]
    case = lambda c: f"Wo={c[0]:g} gamma={c[1]:g}"                     # noqa: E731
    lines.append(f"{what}: {len(to_compute) + len(cached)} simulations (preset {preset_name}): "
                 f"{len(to_compute)} to compute, {len(cached)} cached")
    if to_compute:
        lines.append("  to compute: " + ", ".join(case(c) for c in to_compute))
        each, how = estimate_seconds(preset_name, numerics)
        if each is None:
            lines.append(f"  time: unknown ({how})")
        else:
            total = each * -(-len(to_compute) // max(jobs, 1))
            lines.append(f"  estimated {fmt_duration(total)} ({fmt_duration(each)} each: {how}; "
                         f"{max(jobs, 1)} at a time; +{FIRST_COMPILE_SECONDS:g} s if the forms "
                         f"were never compiled on this machine)")
    if cached:
        lines.append("  cached: " + ", ".join(case(c) for c in cached))
    return lines + ([pert] if pert else [])
