"""Folder locks: a run folder, a sweep folder or a run-cache entry being written by a live process
refuses a second writer (and a --resume), with the pid in the message.

The lock is the file FOLDER/.alefsi.lock, created exclusively (O_CREAT | O_EXCL: one creator wins,
also on a shared file system), holding the owner's pid, host, start time and command.  A lock whose
process is gone (same host, pid not running) is stale: it is taken over, with a note.  A lock of
another host cannot be checked: it is refused, naming the file to remove if that process is gone.
Released when the owner is done (also on an error or Ctrl-C); a process killed with SIGKILL leaves
a stale lock, which the next writer takes over.
"""
from __future__ import annotations

import json
import os
import socket
import sys
import time
from pathlib import Path

from alefsi.errors import RunLockedError

__all__ = ["FolderLock", "LOCK", "lock_holder"]

LOCK = ".alefsi.lock"


def _alive(pid: int) -> bool:
    """A process with this pid runs on this host (a zombie counts as gone)."""
    try:
        os.kill(pid, 0)
    except ProcessLookupError:
        return False
    except PermissionError:            # exists, owned by another user
        return True
    try:
        with open(f"/proc/{pid}/stat") as fh:
            return fh.read().split(")")[-1].split()[0] != "Z"
    except OSError:
        return True


def _read(path: Path) -> dict | None:
    try:
        return json.loads(path.read_text())
    except (OSError, ValueError):
        return None


def lock_holder(folder) -> dict | None:
    """The live owner of FOLDER's lock ({pid, host, started, command}), None when unlocked or stale."""
    info = _read(Path(folder) / LOCK)
    if not info:
        return None
    if info.get("host") == socket.gethostname() and not _alive(int(info.get("pid", -1))):
        return None
    return info


class FolderLock:
    """`with FolderLock(folder, "run folder"):` -- refuses (RunLockedError) while another live
    process holds it; takes a stale one over (note(msg) is told)."""

    def __init__(self, folder, what: str = "folder", note=None):
        self.folder, self.what = Path(folder), what
        self.path = self.folder / LOCK
        self.note = note or (lambda msg: print(f"alefsi: note: {msg}", file=sys.stderr))
        self.held = False

    def acquire(self) -> "FolderLock":
        self.folder.mkdir(parents=True, exist_ok=True)
        me = {"pid": os.getpid(), "host": socket.gethostname(),
              "started": time.strftime("%Y-%m-%d %H:%M:%S"),
              "command": " ".join(["alefsi", *sys.argv[1:]])}
        for _ in range(3):
            try:
                fd = os.open(self.path, os.O_CREAT | os.O_EXCL | os.O_WRONLY, 0o644)
            except FileExistsError:
                self._refuse_or_take_over()
                continue
            with os.fdopen(fd, "w") as fh:
                fh.write(json.dumps(me))
            self.held = True
            return self
        raise RunLockedError(f"{self.folder}: could not take the lock {self.path} (other processes "
                             f"keep taking it)")

    def _refuse_or_take_over(self) -> None:
        info = _read(self.path)
        if info is None:                 # being written this instant, or garbage: look again
            time.sleep(0.05)
            info = _read(self.path)
            if info is None:
                self._take_over("unreadable")
                return
        pid, host = int(info.get("pid", -1)), info.get("host", "?")
        if host != socket.gethostname():
            raise RunLockedError(f"{self.folder} ({self.what}) is locked by process {pid} on host "
                                 f"{host} since {info.get('started', '?')}; if that process is gone, "
                                 f"remove {self.path}")
        if pid == os.getpid() or _alive(pid):
            raise RunLockedError(f"{self.folder} ({self.what}) is being written by process {pid} "
                                 f"(started {info.get('started', '?')}: {info.get('command', '?')}); "
                                 f"wait for it to finish or stop it (kill {pid})")
        self._take_over(f"of process {pid}, which is not running")

    def _take_over(self, why: str) -> None:
        stale = self.path.with_name(f"{LOCK}.stale.{os.getpid()}")
        try:
            os.replace(self.path, stale)      # one of several racing takers gets the file
        except FileNotFoundError:
            return
        stale.unlink(missing_ok=True)
        self.note(f"took over the stale lock {self.path} ({why})")

    def release(self) -> None:
        if self.held:
            info = _read(self.path)
            if info and int(info.get("pid", -1)) == os.getpid():
                self.path.unlink(missing_ok=True)
            self.held = False

    def __enter__(self):
        return self.acquire()

    def __exit__(self, *exc):
        self.release()
        return False
