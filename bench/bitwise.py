"""Bit-for-bit record of tiny runs of every method, through the command line (a stable interface), so
that a restructuring of the package can show it changed no arithmetic.

    python bench/bitwise.py record DIR        # run the cases into DIR/<case>/, write DIR/record.npz
    python bench/bitwise.py compare A B       # every number of A/record.npz == B/record.npz?

The record holds every numeric entry of each run's summary.json (timings, provenance and paths
excepted: they differ between any two runs) and every array of its .npz files, flattened with their
names.  `compare` prints the entries that differ (with the largest difference) and exits 1 if any
does.  A few seconds per case (tiny meshes).
"""
from __future__ import annotations

import json
import os
import subprocess
import sys
from pathlib import Path

import numpy as np

CASES = {
    # the time domain: the paper's text (BE, dolfin's Newton), the fast path's numerics, the
    # published scripts' settings on a small mshr mesh, a case in physical units
    "time_be": ["simulate", "--Wo", "2", "--gamma", "1", "--preset", "tiny"],
    "time_fast": ["simulate", "--Wo", "2", "--gamma", "1", "--preset", "tiny", "--scheme", "bdf2",
                  "--newton", "reuse-lu", "--lu-method", "superlu", "--init", "theory",
                  "--inner-rtol", "0.1", "--grade-z", "0.5"],
    "time_paper": ["simulate", "--Wo", "2", "--gamma", "1", "--preset", "paper", "--resolution", "16",
                   "--steps-per-cycle", "24", "--cycles", "1", "--stations", "33"],
    "time_si": ["simulate", "--preset", "tiny", "--h0", "45e-6", "--b0", "45e-6", "--l", "1.4504e-3",
                "--E", "0.59e6", "--nu", "0.45", "--rho-f", "13204", "--mu-f", "0.12",
                "--omega", "17951.94", "--p0", "7584.3"],
    "perturbation": ["simulate", "--Wo", "2", "--gamma", "1", "--preset", "tiny", "--method",
                     "perturbation"],
    "perturbation_flow": ["simulate", "--Wo", "2", "--gamma", "1", "--preset", "tiny", "--method",
                          "perturbation", "--control", "flow"],
    "perturbation_nobackflow": ["simulate", "--Wo", "3", "--gamma", "0.5", "--preset", "tiny",
                                "--method", "perturbation", "--no-backflow"],
    "harmonic_balance": ["simulate", "--Wo", "2", "--gamma", "1", "--beta", "0.03", "--preset", "tiny",
                         "--method", "harmonic-balance"],
}
SWEEP = ["sweep", "--Wo", "1,2", "--gamma", "0.5,1", "--preset", "tiny", "--quiet"]
SKIP = {"wall_time_s", "setup_time_s", "loop_time_s", "wall_per_step_s", "timings", "provenance",
        "run_dir", "wall_s", "factor_times_s", "solve_s", "reduce_time_s"}


def _flatten(prefix: str, obj, out: dict) -> None:
    if isinstance(obj, dict):
        for k, v in obj.items():
            if k not in SKIP:
                _flatten(f"{prefix}.{k}", v, out)
    elif isinstance(obj, (list, tuple)):
        try:
            arr = np.asarray(obj, dtype=float)
            out[prefix] = arr
        except (TypeError, ValueError):
            for i, v in enumerate(obj):
                _flatten(f"{prefix}[{i}]", v, out)
    elif isinstance(obj, bool):
        out[prefix] = np.asarray(float(obj))
    elif isinstance(obj, (int, float)):
        out[prefix] = np.asarray(float(obj))


def _run(args, out: Path) -> None:
    env = dict(os.environ, ALEFSI_TRACEBACK="1")
    cmd = [sys.executable, "-m", "alefsi.cli", *args, "--out", str(out)]
    r = subprocess.run(cmd, env=env, capture_output=True, text=True)
    if r.returncode != 0:
        raise SystemExit(f"{' '.join(cmd)} failed ({r.returncode}):\n{r.stderr[-3000:]}")


def record(folder: Path) -> None:
    if folder.exists():
        raise SystemExit(f"{folder} exists: record into a new folder")
    folder.mkdir(parents=True)
    rec = {}
    for name, args in CASES.items():
        d = folder / name
        _run(args, d)
        _flatten(name + ".summary", json.loads((d / "summary.json").read_text()), rec)
        for f in sorted(d.glob("*.npz")):
            if f.name == "checkpoint.npz":
                continue
            with np.load(f) as z:
                for k in z.files:
                    rec[f"{name}.{f.stem}.{k}"] = z[k]
        print(f"{name}: {len(rec)} entries so far", flush=True)
    d = folder / "sweep"
    _run(SWEEP, d)
    import csv
    with open(d / "sweep.csv") as fh:
        for i, row in enumerate(csv.DictReader(fh)):
            for k, v in row.items():
                if k not in SKIP:
                    try:
                        rec[f"sweep.row{i}.{k}"] = np.asarray(float(v))
                    except ValueError:
                        pass
    np.savez(folder / "record.npz", **rec)
    print(f"wrote {folder / 'record.npz'} ({len(rec)} entries)")


def compare(a: Path, b: Path) -> int:
    with np.load(a / "record.npz") as za, np.load(b / "record.npz") as zb:
        ka, kb = set(za.files), set(zb.files)
        bad = 0
        for k in sorted(ka ^ kb):
            print(f"only in {'A' if k in ka else 'B'}: {k}")
        for k in sorted(ka & kb):
            x, y = za[k], zb[k]
            if x.shape != y.shape:
                print(f"{k}: shapes {x.shape} vs {y.shape}")
                bad += 1
            elif x.dtype.kind not in "biufc" or y.dtype.kind not in "biufc":   # text (a state's meta)
                if not np.array_equal(x, y):
                    print(f"{k}: differs (text)")
                    bad += 1
            elif not np.array_equal(x, y, equal_nan=True):
                diff = np.nanmax(np.abs(np.asarray(x, dtype=float) - np.asarray(y, dtype=float)))
                print(f"{k}: differs, max |A - B| = {diff:.3e}")
                bad += 1
        print(f"{len(ka & kb)} common entries, {bad} differ, {len(ka ^ kb)} in one record only")
        return 1 if bad else 0


if __name__ == "__main__":
    if len(sys.argv) >= 3 and sys.argv[1] == "record":
        record(Path(sys.argv[2]))
    elif len(sys.argv) == 4 and sys.argv[1] == "compare":
        sys.exit(compare(Path(sys.argv[2]), Path(sys.argv[3])))
    else:
        sys.exit(__doc__)
