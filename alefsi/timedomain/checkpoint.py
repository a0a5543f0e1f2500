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

import json
from pathlib import Path

import numpy as np

from alefsi.errors import CheckpointError
from alefsi.output.rundir import CHECKPOINT, RUN_INPUT, json_default, write_npz_atomic

__all__ = ["STATE_FIELDS", "save_checkpoint", "load_checkpoint"]

# the solver's time levels (alefsi.timedomain.levels.TimeLevels)
STATE_FIELDS = ("vp", "vp_old", "vp_old2", "uhat", "uhat_old", "uhat_old2")
FORMAT = 1


def save_checkpoint(run_dir, key: str, step: int, state: dict, arrays: dict, info: dict) -> Path:
    """state: STATE_FIELDS -> 1-D arrays; arrays: reduced series [:step]; info: JSON-able bookkeeping."""
    missing = [f for f in STATE_FIELDS if f not in state]
    if missing:
        raise RuntimeError(f"checkpoint state lacks {missing}")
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
