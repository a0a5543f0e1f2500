"""The run folder, the same for every method: its file names, atomic writes, run.json (the inputs and
their key), the overwrite rule, run.log, and reading a finished run back.

    run.json         the inputs (case metadata, numerics, method) and their key, written when a run
                     starts (not part of the key: the provenance of the process)
    summary.json     written last and atomically: its presence marks a complete run
    series.npz       the reduced series on the run's steps (or phases)
    snapshot_T0.npz  vertex fields at T = 0 (contour figures)
    checkpoint.npz   while a time-domain run runs (alefsi.timedomain.checkpoint)
    run.log          the run's story (appended; a failure with its reason)
Every file but run.log and the XDMF fields is written to a temp file and renamed.
XDMF fields are on the REFERENCE mesh y; to see the deformed configuration in ParaView apply
"Warp By Vector" with the field `uhat` (scale factor 1, or ~1/beta to exaggerate).
"""
from __future__ import annotations

import errno
import hashlib
import io
import json
import os
import tempfile
import traceback
from dataclasses import fields
from pathlib import Path

import numpy as np

from alefsi.config.case import Case
from alefsi.config.numerics import Numerics, options
from alefsi.errors import (CheckpointError, InputError, NewtonError, RunExistsError, RunLockedError,
                           SolverError)

from .lock import lock_holder
from .provenance import provenance

__all__ = ["RunDir", "write_atomic", "write_json_atomic", "write_npz_atomic", "write_bytes_atomic",
           "json_default", "read_json", "FULL", "SUMMARY", "RUN_INPUT", "CHECKPOINT", "SERIES", "SNAPSHOT",
           "LOG", "OUTPUTS", "PERIODIC_STATE", "state_mesh", "read_periodic_state", "run_key", "write_run_input", "read_run_input", "refuse_to_overwrite",
           "checkpoint_step", "load_run", "non_arithmetic"]

SUMMARY = "summary.json"          # its presence marks a complete run
RUN_INPUT = "run.json"
CHECKPOINT = "checkpoint.npz"
SERIES = "series.npz"
SNAPSHOT = "snapshot_T0.npz"
LOG = "run.log"
PERIODIC_STATE = "periodic_state.npz"  # harmonic balance's last converged periodic state
OUTPUTS = (SUMMARY, CHECKPOINT, SERIES, SNAPSHOT, PERIODIC_STATE)   # what an earlier run left and a new one replaces
# the Numerics fields that fix the size of a periodic state's phases (with the control and the solid's form)
STATE_MESH = ("mesh", "nz", "ny_fluid", "ny_solid", "resolution", "mshr_units")
FORMAT = 1                                            # of run.json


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


# --------------------------------------------------------------------------- atomic writes
FULL = (errno.ENOSPC, errno.EDQUOT, errno.EFBIG)       # a full disk, a quota, a file-size limit
_fdopen = os.fdopen          # how write_atomic opens its temp file (a test replaces it: a full disk)


def _umask() -> int:
    mask = os.umask(0)
    os.umask(mask)
    return mask


def _named(exc: OSError, path: Path) -> OSError:
    """exc as an OSError that names `path` (the file the user asked for, not our temp file) and
    says what is left of it (`kept`: a higher layer may say more, e.g. which rows a sweep kept)."""
    new = OSError(exc.errno, exc.strerror or str(exc), str(path))
    new.kept = getattr(exc, "kept", None) or (f"{path.name} was not written; its earlier version is "
                                               f"unchanged" if path.exists() else
                                               f"{path.name} was not written")
    return new


def write_atomic(path, write) -> None:
    """write(fh) into a temp file in path's folder, then rename it to path (removed on failure or
    an interruption: no half-written file is left).  An OSError of the write (a full disk, a quota)
    names `path` and says what is kept (its attribute `kept`)."""
    path = Path(path)
    path.parent.mkdir(parents=True, exist_ok=True)
    try:
        fd, tmp = tempfile.mkstemp(prefix="." + path.name + ".", suffix=".tmp", dir=str(path.parent))
    except OSError as exc:
        raise _named(exc, path) from None
    try:
        try:
            with _fdopen(fd, "wb") as fh:
                write(fh)
            os.chmod(tmp, 0o666 & ~_umask())          # mkstemp makes 0600; honour the umask instead
            os.replace(tmp, path)
        except OSError as exc:
            raise _named(exc, path) from None
    except BaseException:
        try:
            os.unlink(tmp)
        except OSError:
            pass
        raise


def write_json_atomic(path, obj) -> None:
    data = json.dumps(obj, indent=2, default=json_default, allow_nan=True).encode()
    write_atomic(path, lambda fh: fh.write(data))


def write_bytes_atomic(path, data: bytes) -> None:
    write_atomic(path, lambda fh: fh.write(data))


def write_npz_atomic(path, **arrays) -> None:
    """The arrays as a compressed .npz, atomically.  Zipped in memory first: a zip writer that
    fails half-way on a file (a full disk, Ctrl-C) would try to finish it when it is collected and
    print a traceback of its own; on a buffer it cannot fail."""
    buf = io.BytesIO()
    np.savez_compressed(buf, **arrays)
    write_bytes_atomic(path, buf.getbuffer())


def read_json(path, what: str = "") -> dict:
    """A JSON file; a missing, unreadable or truncated file is an InputError naming it."""
    path = Path(path)
    try:
        text = path.read_text()
    except FileNotFoundError:
        raise InputError(f"{path} not found{' (' + what + ')' if what else ''}") from None
    except OSError as exc:
        raise InputError(f"cannot read {path}: {exc.strerror or exc}") from None
    try:
        return json.loads(text)
    except json.JSONDecodeError as exc:
        raise InputError(f"{path} is not valid JSON (truncated or edited?): {exc.msg} at line "
                         f"{exc.lineno}") from None


# --------------------------------------------------------------------------- run.json and its key
def non_arithmetic() -> tuple:
    """Numerics fields that cannot change the numbers of a successful step (a resume may change
    them; the run key leaves them out): their Opt says arithmetic=False."""
    return tuple(name for name, opt in options().items() if not opt.arithmetic)


def _plain(v):
    return list(v) if isinstance(v, tuple) else v


def run_key(case, numerics, method: str = "time") -> str:
    """sha256 of the inputs that determine the arithmetic of a run: the case metadata and every
    arithmetic numerics field that differs from its default (so a field added to Numerics later, at
    its default, leaves the keys of earlier runs unchanged); other methods than the time domain
    append their name."""
    skip = non_arithmetic()
    defaults = {f.name: f.default for f in fields(numerics)}
    num = {k: v for k, v in numerics.as_dict().items() if k not in skip
           and json.dumps(v, default=json_default) != json.dumps(_plain(defaults[k]), default=json_default)}
    # the solid's form as it resolves for this case ("auto" is mixed above NU_MIXED): a displacement
    # solid adds nothing (earlier runs keep their keys), a mixed one its name, given or chosen
    num.pop("solid_form", None)
    if numerics.solid_form_for(case.nu) == "mixed":
        num["solid_form"] = "mixed"
    blob = json.dumps({"case": case.metadata(), "numerics": num}, sort_keys=True,
                      default=json_default)
    key = hashlib.sha256(blob.encode()).hexdigest()
    return key if method == "time" else f"{key}-{method}"


def write_run_input(run_dir, case, numerics, method: str = "time") -> None:
    """run.json: the inputs, the method, their key and (not part of the key) the provenance."""
    write_json_atomic(Path(run_dir) / RUN_INPUT, {"format": FORMAT, "method": method,
                                                  "key": run_key(case, numerics, method),
                                                  "case": case.metadata(),
                                                  "numerics": numerics.as_dict(),
                                                  "provenance": provenance()})


def read_run_input(run_dir):
    """(case, numerics, method) of a run directory, from its run.json."""
    path = Path(run_dir) / RUN_INPUT
    if not path.is_file():
        raise CheckpointError(f"{path} not found: not a run directory written by `alefsi simulate`")
    try:
        d = json.loads(path.read_text())
        case, num = Case.from_metadata(d["case"]), Numerics.from_dict(d["numerics"])
    except (json.JSONDecodeError, KeyError, TypeError, ValueError) as exc:
        raise CheckpointError(f"{path} is unreadable: {exc}") from None
    method = d.get("method", "time")
    if run_key(case, num, method) != d.get("key"):
        raise CheckpointError(f"{path}: its key does not match its inputs (edited by hand, or written "
                              f"by another alefsi version)")
    return case, num, method


def checkpoint_step(run_dir) -> int | None:
    """The step a run folder's checkpoint.npz holds (None if there is none or it is unreadable)."""
    path = Path(run_dir) / CHECKPOINT
    try:
        with np.load(path, allow_pickle=False) as z:
            return int(json.loads(str(z["meta"]))["step"])
    except Exception:            # missing or damaged: the caller only reports it
        return None


def state_mesh(case, numerics) -> dict:
    """What fixes the size of a periodic state of (case, numerics): the mesh fields, the control (flow
    adds the inlet pressure) and the solid's form (mixed adds p_s)."""
    d = {k: getattr(numerics, k) for k in STATE_MESH}
    if numerics.mesh == "structured":
        d.pop("resolution"), d.pop("mshr_units")
    else:
        d.pop("nz"), d.pop("ny_fluid"), d.pop("ny_solid")
    return {**d, "control": case.control, "solid_form": numerics.solid_form_for(case.nu)}


def read_periodic_state(path, case, numerics, flag: str = "--hb-init-state") -> dict:
    """A periodic_state.npz (RunWriter.write_periodic_state) to start from: {"W": (N, n) phases,
    "meta": its case, amplitude and mesh}.  InputError naming `flag` and the file when it is missing,
    unreadable or of another mesh size (state_mesh) than (case, numerics)."""
    path = Path(path)
    where = f"{flag} {path}"
    if not path.is_file():
        raise InputError(f"{where}: no such file (a run's {PERIODIC_STATE})")
    try:
        with np.load(path, allow_pickle=False) as z:
            W, meta = np.array(z["W"], dtype=float), json.loads(str(z["meta"]))
        K, p_amp = int(meta["K"]), float(meta["p_amp"])
        mesh = dict(meta["mesh"])
    except Exception as exc:              # not a zip, truncated, other arrays: one line
        raise InputError(f"{where}: not a periodic state file ({type(exc).__name__}: {exc})") from None
    if W.ndim != 2 or W.shape[0] != 2 * K + 1 or not np.all(np.isfinite(W)) or not p_amp > 0:
        raise InputError(f"{where}: not a periodic state file (phases of shape {W.shape}, K = {K})")
    want = state_mesh(case, numerics)
    for k, v in want.items():
        if mesh.get(k) != v:
            raise InputError(f"{where}: its state is for {k} = {mesh.get(k)!r}, this run has "
                             f"{k} = {v!r} (a state of another mesh size cannot start this run)")
    return {"W": W, "meta": meta, "path": str(path)}


def refuse_to_overwrite(run_dir, overwrite: bool) -> None:
    """RunLockedError when a live process writes run_dir (whatever overwrite says); RunExistsError
    when it holds a finished run or a checkpoint and not overwrite."""
    d = Path(run_dir)
    if not d.is_dir():
        return
    holder = lock_holder(d)
    if holder is not None:
        raise RunLockedError(f"{d} is being written by process {holder.get('pid')} (started "
                             f"{holder.get('started', '?')}: {holder.get('command', '?')}); wait for "
                             f"it to finish or stop it")
    if overwrite:
        return
    if (d / SUMMARY).is_file():
        raise RunExistsError(f"{d} holds a finished run ({SUMMARY}): choose another --out, or give "
                             f"--overwrite to replace it")
    if (d / CHECKPOINT).is_file():
        step = checkpoint_step(d)
        at = f" at step {step}" if step is not None else ""
        raise RunExistsError(f"{d} holds a resumable checkpoint{at}: continue it with `alefsi "
                             f"simulate --resume {d}`, or give --overwrite to start again")


def load_run(d) -> dict:
    """summary.json (with its arrays as numpy) merged with series.npz (keys series_*) and, when
    present, snapshot_T0.npz (key snapshot) of one finished run folder."""
    d = Path(d)
    try:
        s = read_json(d / SUMMARY, "a finished run")
    except InputError as exc:
        raise InputError(f"{exc}; remove {d} to compute the run again") from None
    out = {k: (np.asarray(v) if isinstance(v, list) else v) for k, v in s.items()}
    try:
        with np.load(d / SERIES) as z:
            out.update({f"series_{k}": z[k] for k in z.files})
    except (OSError, ValueError) as exc:
        raise InputError(f"{d / SERIES} is missing or damaged ({exc}): remove {d} to compute "
                         f"the run again") from None
    snap = d / SNAPSHOT
    if snap.exists():
        with np.load(snap) as z:
            out["snapshot"] = {k: z[k] for k in z.files}
    out["run_dir"] = str(d)
    return out


# --------------------------------------------------------------------------- the folder
# their message is the whole story (a failed Newton solve logs its history before it is raised)
_EXPECTED = (SolverError, NewtonError, CheckpointError, RunExistsError, RunLockedError)


class RunDir:
    """One run folder: run.log (appended), the output files, fields.xdmf (optional)."""

    def __init__(self, path, quiet: bool = False):
        self.path = Path(path)
        self.path.mkdir(parents=True, exist_ok=True)
        self.quiet = quiet
        self._log = open(self.path / LOG, "a", buffering=1)
        self._xdmf = None
        self._last = None                    # the last line logged (a failure is logged once)
        self.fields_name = "fields.xdmf"     # a resumed run writes to a new file

    def log(self, msg: str) -> None:
        self.log_only(msg)
        if not self.quiet:
            print(msg, flush=True)

    def log_only(self, msg: str) -> None:
        """A line in run.log, not on the terminal (a write that fails, e.g. on a full disk, names
        run.log)."""
        try:
            self._log.write(msg + "\n")
        except OSError as exc:
            err = OSError(exc.errno, exc.strerror or str(exc), str(self.path / LOG))
            err.kept = "the lines before it are kept"
            raise err from None
        self._last = msg

    def log_failure(self, exc: BaseException) -> None:
        """Write why the run stopped to run.log (once; the traceback only of an unexpected error:
        the expected ones carry their whole story in the message)."""
        if self._log.closed:
            return
        if isinstance(exc, KeyboardInterrupt):
            msg = "[alefsi] INTERRUPTED (KeyboardInterrupt)"
        elif isinstance(exc, _EXPECTED):
            msg = f"[alefsi] FAILED: {exc}"
        else:
            msg = f"[alefsi] FAILED: {type(exc).__name__}: {exc}"
        if msg != self._last:
            self._log.write(msg + "\n")
            self._last = msg
        if not isinstance(exc, (*_EXPECTED, InputError, KeyboardInterrupt)):
            self._log.write("".join(traceback.format_exception(exc)))

    def remove_outputs(self) -> list:
        """Remove what an earlier run left (OUTPUTS); returns the names removed."""
        gone = []
        for name in OUTPUTS:
            if (self.path / name).exists():
                (self.path / name).unlink()
                gone.append(name)
        return gone

    def write_summary(self, summary: dict) -> None:
        write_json_atomic(self.path / SUMMARY, summary)

    def write_series(self, **arrays) -> None:
        write_npz_atomic(self.path / SERIES, **arrays)

    def write_snapshot(self, **arrays) -> None:
        """snapshot_T0.npz: reference-mesh vertex values at the last step (T = 0), for contours."""
        write_npz_atomic(self.path / SNAPSHOT, **arrays)

    def write_fields(self, t: float, functions) -> None:
        import dolfin
        if self._xdmf is None:
            self._xdmf = dolfin.XDMFFile(str(self.path / self.fields_name))
            self._xdmf.parameters["functions_share_mesh"] = True
            self._xdmf.parameters["flush_output"] = True
        for f in functions:
            self._xdmf.write(f, t)

    def write_fields_checkpoint(self, name: str, functions, t: float) -> Path:
        """`name`.xdmf (+ .h5): the mesh of the Functions (XDMFFile.read reads it) and the Functions at
        time t in dolfin's checkpoint format (XDMFFile.read_checkpoint reads each back by its name),
        written in a temporary sub-folder and then moved in (the .xdmf refers to its .h5 by name: both
        move together)."""
        import dolfin
        tmp = Path(tempfile.mkdtemp(prefix=f".{name}.", dir=str(self.path)))
        try:
            f = dolfin.XDMFFile(dolfin.MPI.comm_self, str(tmp / f"{name}.xdmf"))
            f.write(functions[0].function_space().mesh())
            for fn in functions:
                f.write_checkpoint(fn, fn.name(), t, dolfin.XDMFFile.Encoding.HDF5, True)
            f.close()
            for part in sorted(tmp.iterdir(), key=lambda p: p.suffix != ".h5"):   # .h5 first
                os.replace(part, self.path / part.name)
        finally:
            for part in tmp.iterdir():
                part.unlink()
            tmp.rmdir()
        return self.path / f"{name}.xdmf"

    def close(self) -> None:
        if self._xdmf is not None:
            self._xdmf.close()
            self._xdmf = None
        if not self._log.closed:
            self._log.close()
