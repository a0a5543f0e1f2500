"""Run directory: summary.json, series.npz, snapshot_T0.npz (atomic writes), run.log, optional XDMF.

summary.json is written last and atomically: its presence marks a complete run.  run.json (inputs)
and checkpoint.npz (while running) are written by alefsi.timedomain.checkpoint.

XDMF fields are on the REFERENCE mesh y; to see the deformed configuration in ParaView apply
"Warp By Vector" with the field `uhat` (scale factor 1, or ~1/beta to exaggerate).
"""
from __future__ import annotations

import json
import os
import tempfile
from pathlib import Path

import numpy as np

__all__ = ["RunDir", "write_json_atomic", "write_npz_atomic", "write_bytes_atomic", "atomic_write",
           "json_default", "read_json", "SUMMARY"]

SUMMARY = "summary.json"          # its presence marks a complete run


def json_default(obj):
    if isinstance(obj, np.ndarray):
        return obj.tolist()
    if isinstance(obj, (np.floating, np.integer)):
        return obj.item()
    if isinstance(obj, np.bool_):
        return bool(obj)
    if isinstance(obj, complex):
        return [obj.real, obj.imag]
    if isinstance(obj, Path):
        return str(obj)
    raise TypeError(f"not JSON serialisable: {type(obj)}")


def _umask() -> int:
    mask = os.umask(0)
    os.umask(mask)
    return mask


def atomic_write(path, write) -> None:
    """write(fh) into a temp file in path's folder, then rename it to path (removed on failure)."""
    _atomic(path, write)


def _atomic(path: Path, write):
    path = Path(path)
    path.parent.mkdir(parents=True, exist_ok=True)
    fd, tmp = tempfile.mkstemp(prefix="." + path.name + ".", suffix=".tmp", dir=str(path.parent))
    try:
        with os.fdopen(fd, "wb") as fh:
            write(fh)
        os.chmod(tmp, 0o666 & ~_umask())          # mkstemp makes 0600; honour the umask instead
        os.replace(tmp, path)
    except BaseException:
        if os.path.exists(tmp):
            os.unlink(tmp)
        raise


def write_json_atomic(path, obj) -> None:
    data = json.dumps(obj, indent=2, default=json_default, allow_nan=True).encode()
    _atomic(path, lambda fh: fh.write(data))


def write_bytes_atomic(path, data: bytes) -> None:
    _atomic(path, lambda fh: fh.write(data))


def read_json(path, what: str = "") -> dict:
    """A JSON file; a missing, unreadable or truncated file is a ValueError naming it."""
    path = Path(path)
    try:
        text = path.read_text()
    except FileNotFoundError:
        raise ValueError(f"{path} not found{' (' + what + ')' if what else ''}") from None
    except OSError as exc:
        raise ValueError(f"cannot read {path}: {exc.strerror or exc}") from None
    try:
        return json.loads(text)
    except json.JSONDecodeError as exc:
        raise ValueError(f"{path} is not valid JSON (truncated or edited?): {exc.msg} at line "
                         f"{exc.lineno}") from None


def write_npz_atomic(path, **arrays) -> None:
    _atomic(path, lambda fh: np.savez_compressed(fh, **arrays))


class RunDir:
    """One run folder: summary.json, series.npz, run.log, fields.xdmf (optional)."""

    def __init__(self, path, quiet: bool = False):
        self.path = Path(path)
        self.path.mkdir(parents=True, exist_ok=True)
        self.quiet = quiet
        self._log = open(self.path / "run.log", "a", buffering=1)
        self._xdmf = None
        self._last = None                    # the last line logged (a failure is logged once)
        self.fields_name = "fields.xdmf"     # a resumed run writes to a new file (see timeloop)

    def log(self, msg: str) -> None:
        self._log.write(msg + "\n")
        self._last = msg
        if not self.quiet:
            print(msg, flush=True)

    def log_failure(self, exc: BaseException) -> None:
        """Write why the run stopped to run.log (once; the traceback only of an unexpected error:
        the expected ones carry their whole story in the message)."""
        from alefsi.errors import CheckpointError, RunExistsError, SolverError
        if self._log.closed:
            return
        if isinstance(exc, KeyboardInterrupt):
            msg = "[alefsi] INTERRUPTED (KeyboardInterrupt)"
        else:
            msg = f"[alefsi] FAILED: {exc}" if isinstance(exc, (SolverError, CheckpointError,
                                                                RunExistsError)) \
                else f"[alefsi] FAILED: {type(exc).__name__}: {exc}"
        if msg != getattr(self, "_last", None):
            self._log.write(msg + "\n")
            self._last = msg
        if not isinstance(exc, (SolverError, CheckpointError, RunExistsError, KeyboardInterrupt)):
            import traceback
            self._log.write("".join(traceback.format_exception(exc)))

    def write_summary(self, summary: dict) -> None:
        write_json_atomic(self.path / SUMMARY, summary)

    def write_series(self, **arrays) -> None:
        write_npz_atomic(self.path / "series.npz", **arrays)

    def write_snapshot(self, **arrays) -> None:
        """snapshot_T0.npz: reference-mesh vertex values at the last step (T = 0), for contours."""
        write_npz_atomic(self.path / "snapshot_T0.npz", **arrays)

    def write_fields(self, t: float, functions) -> None:
        import dolfin
        if self._xdmf is None:
            self._xdmf = dolfin.XDMFFile(str(self.path / self.fields_name))
            self._xdmf.parameters["functions_share_mesh"] = True
            self._xdmf.parameters["flush_output"] = True
        for f in functions:
            self._xdmf.write(f, t)

    def close(self) -> None:
        if self._xdmf is not None:
            self._xdmf.close()
            self._xdmf = None
        if not self._log.closed:
            self._log.close()
