"""Checks of a user's inputs before any work is done, in the CLI's flag names.

Every failure is a CLIError (the CLI prints one line and exits with 2) that names the flag or the
file and says what is wrong:

  files and folders   output_dir / output_file (create missing parents, refuse a file where a folder
                      is meant and the reverse, try a real write: permissions, read-only file
                      systems), input_path;
  physics ranges      finite_positive, open_unit (eps, beta in (0, 1)), poisson;
  processes           jobs_count (--jobs >= 1; a warning beyond the usable cores);
  flags an option ignores   ignored_flags (from each Numerics field's Opt.needs);
  messages            flag_message: a validated dataclass's message with its field names replaced
                      by the flags that set them.
No dolfin import; nothing here writes except the probe files it removes at once.
"""
from __future__ import annotations

import math
import os
import re
import sys
import tempfile
from pathlib import Path

import numpy as np

from alefsi.config.numerics import options
from alefsi.errors import CLIError

__all__ = ["path_of", "output_dir", "NewFolders", "output_file", "input_path",
           "resume_folder", "finite_positive", "open_unit", "poisson",
           "nonnegative", "jobs_count", "ignored_flags", "flag_message", "fmt", "parse_range"]


def fmt(v) -> str:
    """A value as the user typed it (numbers with %g, arrays by their first offending entry)."""
    if isinstance(v, (float, np.floating)):
        return f"{float(v):g}"
    return repr(v) if isinstance(v, str) else str(v)


# --------------------------------------------------------------------------- files and folders
def _probe_write(folder: Path, what: str) -> None:
    """Create and remove a file in `folder`: the only test that sees permissions, read-only file
    systems and root's special cases alike."""
    try:
        fd, name = tempfile.mkstemp(prefix=".alefsi-probe-", dir=str(folder))
    except OSError as exc:
        raise CLIError(f"{what}: cannot write in {folder} ({exc.strerror or exc})") from None
    os.close(fd)
    os.unlink(name)


def path_of(path, flag: str) -> Path:
    """The path a flag names, ~ expanded; an empty one is refused (it would mean the current folder)."""
    if path is None or not str(path).strip():
        raise CLIError(f"{flag} is empty: give a path")
    return Path(str(path)).expanduser()


# what a command may have written into a folder it made before it refused the run (a method's
# own check after the run folder was opened): removed with the folder (NewFolders.discard)
OWN_FILES = ("run.json", "run.log", "sweep.json", ".alefsi.lock")


class NewFolders:
    """The folders one command made (output_dir records them), so that a command that then refuses
    its run removes them again (discard): a refused run leaves no folder behind."""

    def __init__(self):
        self.made = []           # outermost first

    def add(self, folders) -> None:
        self.made.extend(q.resolve() for q in folders if q.resolve() not in self.made)

    def discard(self) -> list:
        """Remove the recorded folders that hold nothing but OWN_FILES (a folder with anything else
        in it stays), innermost first; returns those removed."""
        gone = []
        for d in sorted(self.made, key=lambda q: len(q.parts), reverse=True):
            try:
                names = os.listdir(d)
                if any(n not in OWN_FILES for n in names):
                    continue
                for n in names:
                    os.unlink(d / n)
                os.rmdir(d)
                gone.append(d)
            except OSError:                # gone already, or not ours to remove after all
                continue
        self.made.clear()
        return gone


def output_dir(path, flag: str, new: NewFolders = None) -> Path:
    """A folder to write into: created (with parents) when missing; must not be a file.  `new`
    records the folders it makes (NewFolders: a command that then refuses its run removes them)."""
    p = path_of(path, flag)
    what = f"{flag} {p}"
    if p.exists() and not p.is_dir():
        raise CLIError(f"{what} is a file, not a folder")
    missing = [q for q in (p, *p.parents) if not q.exists()][::-1]
    _writable_folder(p, what, "the folder")
    if new is not None:
        new.add(missing)
    return p


def _writable_folder(folder: Path, what: str, which: str) -> None:
    """Create `folder` (with parents) and try a real write in it (CLIError naming `what`)."""
    try:
        folder.mkdir(parents=True, exist_ok=True)
    except OSError as exc:
        raise CLIError(f"{what}: cannot create {which} ({exc.strerror or exc})") from None
    _probe_write(folder, what)


def output_file(path, flag: str, *, overwrite: bool | None = None) -> Path:
    """A file to write: its folder is created when missing; a folder at `path` is refused.

    overwrite=False refuses an existing file (the message names the flag that allows it)."""
    p = path_of(path, flag)
    what = f"{flag} {p}"
    if p.is_dir():
        raise CLIError(f"{what} is a folder: give a file name (for example {p / 'out'}.<ext>)")
    if overwrite is False and p.exists():
        raise CLIError(f"{what} exists: give --overwrite to replace it")
    parent = p.parent
    if parent.exists() and not parent.is_dir():
        raise CLIError(f"{what}: {parent} is a file, not a folder")
    _writable_folder(parent, what, f"the folder {parent}")
    return p


def resume_folder(path, what: str) -> Path:
    """The folder --resume names: an existing folder (CLIError otherwise, `what` it should hold)."""
    d = Path(path)
    if not d.is_dir():
        raise CLIError(f"--resume {d}: no such folder" if not d.exists() else
                       f"--resume {d} is a file, not a {what}")
    return d


def input_path(path, what: str, *, kind: str = "any") -> Path:
    """An existing path; kind 'file' or 'dir' also checks which."""
    p = path_of(path, what)
    if not p.exists():
        raise CLIError(f"{what} {p} does not exist")
    if kind == "file" and not p.is_file():
        raise CLIError(f"{what} {p} is a folder, not a file")
    if kind == "dir" and not p.is_dir():
        raise CLIError(f"{what} {p} is a file, not a folder")
    if not os.access(p, os.R_OK):
        raise CLIError(f"{what} {p} is not readable (permission denied)")
    return p


# --------------------------------------------------------------------------- physics ranges
def _first_bad(values, bad):
    arr = np.atleast_1d(np.asarray(values, dtype=float))
    hit = np.flatnonzero(bad(arr))
    return None if hit.size == 0 else float(arr[hit[0]])


def finite_positive(flag: str, values) -> None:
    v = _first_bad(values, lambda a: ~np.isfinite(a) | (a <= 0))
    if v is not None:
        raise CLIError(f"{flag} must be finite and > 0 (got {fmt(v)})")


def nonnegative(flag: str, values) -> None:
    v = _first_bad(values, lambda a: ~np.isfinite(a) | (a < 0))
    if v is not None:
        raise CLIError(f"{flag} must be finite and >= 0 (got {fmt(v)})")


def open_unit(flag: str, value, meaning: str = "") -> None:
    """value in the open interval (0, 1)."""
    v = float(value)
    if not (math.isfinite(v) and 0.0 < v < 1.0):
        raise CLIError(f"{flag} must lie in (0, 1){' (' + meaning + ')' if meaning else ''} "
                       f"(got {fmt(v)})")


def jobs_count(jobs: int, flag: str = "--jobs") -> None:
    """A process count: >= 1; more than the usable cores is allowed but said (each process then
    runs slower, and the work is not done sooner)."""
    if jobs < 1:
        raise CLIError(f"{flag} must be >= 1 (got {jobs})")
    cores = len(os.sched_getaffinity(0)) if hasattr(os, "sched_getaffinity") else os.cpu_count()
    if cores and jobs > cores:
        print(f"alefsi: warning: {flag} {jobs} is more than the {cores} usable cores of this machine",
              file=sys.stderr)


def poisson(flag: str, value, device: bool = False) -> None:
    """nu in [0, 0.5); device=True (a device in physical units) also takes an incompressible layer,
    nu = 0.5 (the FEM's mixed solid; the paper's groups are not defined there: theory.params)."""
    v = float(value)
    if not (math.isfinite(v) and 0.0 <= v <= 0.5):
        raise CLIError(f"{flag} (Poisson ratio) must lie in [0, 0.5{']' if device else ')'} "
                       f"(got {fmt(v)})")
    if v == 0.5 and not device:
        raise CLIError(f"{flag} 0.5: the paper's groups degenerate at nu = 0.5 (C_W = 0, so gamma "
                       f"= beta = 0 and theta is infinite), so {flag} must lie in [0, 0.5) here; "
                       f"an incompressible layer is a device for the FEM: simulate --h0 --b0 --l "
                       f"--E ... {flag} 0.5 (docs/solid.md)")


# --------------------------------------------------------------------------- ignored flags
def ignored_flags(given: dict, numerics, flag_of: dict, implied: dict | None = None) -> None:
    """Refuse a flag the user gave that the chosen options ignore.

    given: Numerics field -> value the user passed; numerics: the resulting Numerics; flag_of:
    field -> CLI flag; implied: field -> the flag that implied its value (--resolution: mshr)."""
    implied = implied or {}
    for name, opt in options().items():
        if opt.needs is None:
            continue
        dep, values, instead = opt.needs
        if name in given and getattr(numerics, dep) not in values:
            how = ("given" if dep in given else f"implied by {implied[dep]}" if dep in implied
                   else "of the preset")
            raise CLIError(f"{flag_of[name]} is ignored with {flag_of.get(dep, dep)} "
                           f"{getattr(numerics, dep)} ({how}): {instead}; drop {flag_of[name]} "
                           f"or choose {flag_of.get(dep, dep)} {' or '.join(values)}")


# --------------------------------------------------------------------------- messages
def flag_message(message: str, flag_of: dict) -> str:
    """A validated dataclass's message with the field name that starts it replaced by the CLI flag
    that sets it, e.g. 'n_stations must be an integer >= 2' -> '--stations must be ...'."""
    m = re.match(r"[A-Za-z_][A-Za-z0-9_]*", message)
    if m and m.group(0) in flag_of:
        return flag_of[m.group(0)] + message[m.end():]
    return message


RANGE_HELP = "a value, a list a,b,c or a range start:stop:count (count points, both ends included)"


def parse_range(text: str, flag: str = ""):
    """'x' -> [x];  'a:b:n' -> n points from a to b (inclusive);  'a,b,c' -> list.  `flag`: the
    option's name for the message.  Repeated values are refused: they would run the same case
    twice, and they are what MATLAB's start:step:stop gives read as start:stop:count."""
    where = f"{flag + ': ' if flag else ''}"
    try:
        if ":" in text:
            parts = text.split(":")
            if len(parts) != 3:
                raise ValueError
            a, b, n = float(parts[0]), float(parts[1]), int(parts[2])
            if n < 1:
                raise ValueError
            values = np.linspace(a, b, n)
        elif "," in text:
            values = np.array([float(t) for t in text.split(",")])
        else:
            values = np.array([float(text)])
    except ValueError:
        raise CLIError(f"{where}cannot read {text!r}: use {RANGE_HELP}") from None
    uniq = np.unique(values)
    if uniq.size < values.size:
        hint = ""
        if ":" in text:
            a, step, stop = (float(x) for x in text.split(":"))
            if step > 0 and stop > a:
                count = int(round((stop - a) / step)) + 1
                hint = (f"; if you meant MATLAB's start:step:stop, that is {a:g}:{stop:g}:{count} "
                        f"here")
        raise CLIError(f"{where}{text!r} gives repeated values ({values.size} values, {uniq.size} "
                       f"distinct): the form is start:stop:count{hint}")
    return values
