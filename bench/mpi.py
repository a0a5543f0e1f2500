"""One case, serial vs `mpirun -n 2` (issue 4: "a single case runs under mpirun -n N; measure").

    .venv/bin/python bench/mpi.py [--Wo 2 --gamma 1] [--preset fast]

Runs the case serially (SuperLU, the fast preset's choice; and MUMPS, the LU package that also runs
in parallel) and with 2 MPI ranks (MUMPS), each as a separate `alefsi simulate` process, and prints
wall times and the largest difference of the reduced outputs from the serial MUMPS run.  Run it
with both cores idle.  Writes bench/results/mpi.md.
"""
from __future__ import annotations

import argparse
import json
import os
import shutil
import subprocess
import sys
import tempfile
import time
from pathlib import Path

import numpy as np

ROOT = Path(__file__).resolve().parents[1]
ALEFSI = str(Path(sys.executable).parent / "alefsi")


def run(tag, cmd, out):
    t = time.time()
    r = subprocess.run(cmd, capture_output=True, text=True)
    wall = time.time() - t
    if r.returncode != 0:
        sys.exit(f"{tag} failed:\n{r.stdout[-3000:]}\n{r.stderr[-3000:]}")
    s = json.loads((out / "summary.json").read_text())
    return {"tag": tag, "wall": wall, "loop": s["loop_time_s"], "steps": s["steps"],
            "cells": s["mesh"]["cells"], "series": np.load(out / "series.npz"), "s": s}


def main(argv=None):
    ap = argparse.ArgumentParser()
    ap.add_argument("--Wo", type=float, default=2.0)
    ap.add_argument("--gamma", type=float, default=1.0)
    ap.add_argument("--preset", default="fast")
    a = ap.parse_args(argv)
    tmp = Path(tempfile.mkdtemp(prefix="alefsi-mpi-"))
    base = [ALEFSI, "simulate", "--Wo", str(a.Wo), "--gamma", str(a.gamma), "--preset", a.preset,
            "--no-compare", "--quiet"]
    mpi = ["mpirun", "-n", "2"] + (["--allow-run-as-root"] if os.geteuid() == 0 else [])
    rows = []
    for tag, pre, lu in (("serial, superlu", [], "superlu"), ("serial, mumps", [], "mumps"),
                         ("2 ranks, mumps", mpi, "mumps")):
        out = tmp / tag.replace(" ", "").replace(",", "_")
        rows.append(run(tag, pre + base + ["--lu-method", lu, "--out", str(out)], out))
        print(f"{tag}: {rows[-1]['wall']:.1f} s", flush=True)
    ref = rows[1]["series"]
    lines = [f"# One case serial vs MPI (Wo = {a.Wo:g}, gamma = {a.gamma:g}, preset {a.preset})", "",
             "Each row is a separate `alefsi simulate` process (wall includes start-up, mesh, form "
             "loading; warm form cache); `loop` is the time-step loop alone.", "",
             "| run | cells | steps | wall s | loop s | loop speed-up vs serial mumps | max diff P, UY, UZ vs serial mumps |",
             "|---|---|---|---|---|---|---|"]
    for r in rows:
        d = max(float(np.max(np.abs(r["series"][k] - ref[k]))) for k in ("P", "UY", "UZ"))
        lines.append(f"| {r['tag']} | {r['cells']} | {r['steps']} | {r['wall']:.1f} | {r['loop']:.1f} | "
                     f"{rows[1]['loop'] / r['loop']:.2f} | {d:.1e} |")
    text = "\n".join(lines) + "\n"
    (ROOT / "bench" / "results" / "mpi.md").write_text(text)
    print(text)
    shutil.rmtree(tmp, ignore_errors=True)


if __name__ == "__main__":
    main()
