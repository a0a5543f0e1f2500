"""Checkpoint/restart of a run directory (issue 6).

A run directory holds
  run.json        the inputs (case metadata, numerics) and their key, written when the run starts;
  checkpoint.npz  every time level the scheme needs (vp, vp_old, vp_old2, uhat, uhat_old, uhat_old2:
                  velocity/pressure and mesh displacement at t_n, t_{n-1}, t_{n-2}), the reduced
                  series up to step n, iteration counters and the loop bookkeeping.  Written to a
                  temporary file and renamed (alefsi.output.rundir), so a kill during the write leaves the
                  previous checkpoint intact.  Removed when the run completes (summary.json written).
`alefsi simulate --resume DIR` rebuilds the case and numerics from run.json, checks the key and the
vector sizes, loads the checkpoint and continues.  No dolfin import here.
"""
from __future__ import annotations

import hashlib
import json
from pathlib import Path

import numpy as np

from alefsi.errors import CheckpointError, RunExistsError
from alefsi.output.rundir import SUMMARY, json_default, write_json_atomic, write_npz_atomic

__all__ = ["STATE_FIELDS", "NON_ARITHMETIC", "run_key", "write_run_input", "read_run_input", "save_checkpoint",
           "load_checkpoint", "CheckpointError", "CHECKPOINT", "RUN_INPUT", "checkpoint_step",
           "refuse_to_overwrite"]

CHECKPOINT = "checkpoint.npz"
RUN_INPUT = "run.json"
# the solver's time levels (FSISolver attribute names)
STATE_FIELDS = ("vp", "vp_old", "vp_old2", "uhat", "uhat_old", "uhat_old2")
FORMAT = 1


# Numerics fields that do not change the arithmetic of a successful step (a resume may change them)
NON_ARITHMETIC = ("max_retries", "progress_every")


def run_key(case, numerics) -> str:
    """sha256 of the inputs that determine the arithmetic of a run: the case metadata and every
    numerics field but NON_ARITHMETIC that differs from its default (so a field added to Numerics
    later, at its default, leaves the keys of earlier runs unchanged)."""
    import dataclasses
    defaults = {f.name: f.default for f in dataclasses.fields(numerics)}
    d = numerics.as_dict()
    num = {k: v for k, v in d.items() if k not in NON_ARITHMETIC
           and json.dumps(v, default=json_default) != json.dumps(_plain(defaults[k]), default=json_default)}
    blob = json.dumps({"case": case.metadata(), "numerics": num}, sort_keys=True,
                      default=json_default)
    return hashlib.sha256(blob.encode()).hexdigest()


def _plain(v):
    return list(v) if isinstance(v, tuple) else v


def write_run_input(run_dir, case, numerics) -> None:
    """run.json: the inputs, their key and (not part of the key) the provenance of the process."""
    from alefsi.output.provenance import provenance
    write_json_atomic(Path(run_dir) / RUN_INPUT, {"format": FORMAT, "key": run_key(case, numerics),
                                                  "case": case.metadata(),
                                                  "numerics": numerics.as_dict(),
                                                  "provenance": provenance()})


def read_run_input(run_dir):
    """(case, numerics) of a run directory, from its run.json."""
    from alefsi.config.case import Case, Numerics
    path = Path(run_dir) / RUN_INPUT
    if not path.is_file():
        raise CheckpointError(f"{path} not found: not a run directory written by `alefsi simulate`")
    try:
        d = json.loads(path.read_text())
        case, num = Case.from_metadata(d["case"]), Numerics.from_dict(d["numerics"])
    except (json.JSONDecodeError, KeyError, TypeError, ValueError) as exc:
        raise CheckpointError(f"{path} is unreadable: {exc}") from None
    if run_key(case, num) != d.get("key"):
        raise CheckpointError(f"{path}: its key does not match its inputs (edited by hand, or written "
                              f"by another alefsi version)")
    return case, num


def save_checkpoint(run_dir, key: str, step: int, state: dict, arrays: dict, info: dict) -> Path:
    """state: STATE_FIELDS -> 1-D arrays; arrays: reduced series [:step]; info: JSON-able bookkeeping."""
    missing = [f for f in STATE_FIELDS if f not in state]
    if missing:
        raise ValueError(f"checkpoint state lacks {missing}")
    path = Path(run_dir) / CHECKPOINT
    payload = {f"state_{k}": np.asarray(v) for k, v in state.items()}
    payload.update({f"series_{k}": np.asarray(v) for k, v in arrays.items()})
    payload["meta"] = np.array(json.dumps({"format": FORMAT, "key": key, "step": int(step),
                                           "info": info}, default=json_default))
    write_npz_atomic(path, **payload)
    return path


def load_checkpoint(run_dir, key: str, sizes: dict):
    """(step, state, arrays, info) from run_dir/checkpoint.npz; sizes: STATE_FIELDS -> vector length."""
    path = Path(run_dir) / CHECKPOINT
    if not path.is_file():
        raise CheckpointError(f"{path} not found: nothing to resume (the run wrote no checkpoint yet; "
                              f"start it again without --resume)")
    try:
        with np.load(path, allow_pickle=False) as z:
            meta = json.loads(str(z["meta"]))
            state = {k[6:]: z[k].copy() for k in z.files if k.startswith("state_")}
            arrays = {k[7:]: z[k].copy() for k in z.files if k.startswith("series_")}
    except Exception as exc:       # zipfile/json errors: a damaged file must not look resumable
        raise CheckpointError(f"{path} is damaged: {exc}") from None
    if meta.get("format") != FORMAT:
        raise CheckpointError(f"{path}: checkpoint format {meta.get('format')} != {FORMAT}")
    if meta.get("key") != key:
        raise CheckpointError(f"{path} belongs to other inputs than {Path(run_dir) / RUN_INPUT}")
    for f in STATE_FIELDS:
        if f not in state:
            raise CheckpointError(f"{path} lacks the time level {f}")
        if state[f].shape != (sizes[f],):
            raise CheckpointError(f"{path}: {f} has {state[f].shape[0]} entries, the rebuilt solver "
                                  f"{sizes[f]} (different mesh?)")
        if not np.all(np.isfinite(state[f])):
            raise CheckpointError(f"{path}: {f} holds NaN/Inf")
    return int(meta["step"]), state, arrays, meta.get("info", {})


def checkpoint_step(run_dir) -> int | None:
    """The step a run folder's checkpoint.npz holds (None if there is none or it is unreadable)."""
    path = Path(run_dir) / CHECKPOINT
    try:
        with np.load(path, allow_pickle=False) as z:
            return int(json.loads(str(z["meta"]))["step"])
    except Exception:            # missing or damaged: the caller only reports it
        return None


def refuse_to_overwrite(run_dir, overwrite: bool) -> None:
    """Raise RunExistsError when run_dir holds a finished run or a checkpoint and not overwrite."""
    d = Path(run_dir)
    if overwrite or not d.is_dir():
        return
    if (d / SUMMARY).is_file():
        raise RunExistsError(f"{d} holds a finished run ({SUMMARY}): choose another --out, or give "
                             f"--overwrite to replace it")
    if (d / CHECKPOINT).is_file():
        step = checkpoint_step(d)
        at = f" at step {step}" if step is not None else ""
        raise RunExistsError(f"{d} holds a resumable checkpoint{at}: continue it with `alefsi "
                             f"simulate --resume {d}`, or give --overwrite to start again")
