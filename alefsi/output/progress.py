"""Progress a person can read: percentage, elapsed time and ETA on long work.

    eta_text(done, total, elapsed)   '43% (65/150 steps), elapsed 0:12, ETA 0:16'
    Bar(total, label)                a one-line bar redrawn in place on stderr when it is a terminal
                                     (nothing when it is not, or when disabled: --quiet)
No dolfin import, no module-level state.
"""
from __future__ import annotations

import sys
import time

__all__ = ["fmt_duration", "eta_text", "Bar"]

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
