"""The time domain at large beta from rest (issue 26 item 2): one table.

    nice -n 5 .venv/bin/python bench/td_large_beta.py [--out bench/results/td_large_beta.md]
        [--betas 0.1,0.3,0.5] [--cycles N] [--extra "--mesh-motion elastic --coupling-relax none"]
        [--keep DIR]

(gamma, Wo) = (1, 2), the fast preset (its mesh), from rest (--init rest: the ramp of the inlet
amplitude over the first cycle), through the command line.  Per beta: the exit code, the steps
done, the wall time, min det F of the mesh map over the run (summary.json, or the failed run's
series.npz), max |U_Y|/h0 over the run (series.npz: U_Y is in units of beta h0), the recoveries
(steps redone with sub-steps) and, for a failed run, (z + u_z)/z of the first interface vertex
off the clamped inlet corner in the last good state (1 at rest; 0: the interface reaches the inlet
plane) and the reason (its first 90 characters).
"""
from __future__ import annotations

import argparse
import json
import os
import shlex
import subprocess
import sys
import tempfile
import time
from datetime import datetime, timezone
from pathlib import Path

import numpy as np

ROOT = Path(__file__).resolve().parents[1]


def corner_ratio(out: Path, beta: float) -> float:
    """(z + u_z)/z of the first interface vertex off the inlet corner in the last good state
    (checkpoint.npz of a failed run: the levels in vertex order): 1 at rest, 0 when the interface
    reaches the inlet plane z = 0."""
    from alefsi.case import Case
    from alefsi.config.numerics import Numerics
    from alefsi.fem.channel import ChannelProblem
    num = Numerics.from_dict(json.loads((out / "run.json").read_text())["numerics"])
    case = Case.from_dimensionless(2.0, 1.0, beta=beta)
    Y = ChannelProblem(case, num).cm.mesh.coordinates()
    with np.load(out / "checkpoint.npz") as z:
        u = z["state_uhat"].reshape(-1, 2)                 # vertex order (alefsi.timedomain.levels)
    itf = np.where(np.abs(Y[:, 1] - case.h0) < 1e-9)[0]
    k = itf[np.argsort(Y[itf, 0])][1]
    return float((Y[k, 0] + u[k, 0]) / Y[k, 0])


def run(beta: float, folder: Path, cycles, extra: list) -> dict:
    out = folder / f"beta{beta:g}"
    cmd = [sys.executable, "-m", "alefsi.cli", "simulate", "--Wo", "2", "--gamma", "1", "--beta",
           f"{beta:g}", "--init", "rest", "--no-compare", "--quiet", "--overwrite", "--out", str(out), *extra]
    if cycles:
        cmd += ["--cycles", str(cycles)]
    t0 = time.perf_counter()
    r = subprocess.run(cmd, capture_output=True, text=True, cwd=ROOT,
                       env=dict(os.environ, PYTHONWARNINGS="ignore"))
    wall = time.perf_counter() - t0
    row = {"beta": beta, "exit": r.returncode, "wall": wall, "steps": 0, "min_det_F": float("nan"),
           "max_UY": float("nan"), "recoveries": 0, "finite": False, "reason": ""}
    if (out / "series.npz").is_file():
        with np.load(out / "series.npz") as z:
            row["steps"] = int(len(z["times"])) if "times" in z.files else int(len(z["P"]))
            row["max_UY"] = beta * float(np.abs(z["UY"]).max()) if z["UY"].size else float("nan")
            row["finite"] = bool(all(np.all(np.isfinite(z[k])) for k in ("P", "UY", "UZ")))
            if "min_det_F" in z.files:
                row["min_det_F"] = float(z["min_det_F"])
            row["recoveries"] = int(np.sum(z["substeps"] > 1)) if "substeps" in z.files else 0
    if (out / "summary.json").is_file():
        s = json.loads((out / "summary.json").read_text())
        row["min_det_F"] = float(s.get("min_det_F", s.get("run", {}).get("min_det_F", "nan")))
    row["corner"] = corner_ratio(out, beta) if (out / "checkpoint.npz").is_file() else float("nan")
    if r.returncode:
        lines = [ln for ln in r.stderr.splitlines() if ln.strip() and "warning" not in ln]
        row["reason"] = (lines[-1] if lines else "").replace("alefsi: simulation failed: ", "")[:90]
    print(f"beta {beta:g}: exit {r.returncode}, {row['steps']} steps, {wall:.0f} s, min det F "
          f"{row['min_det_F']:.3g}, max|U_Y|/h0 {row['max_UY']:.3f} {row['reason']}", file=sys.stderr)
    return row


def table(rows: list, extra: list, cycles) -> str:
    load = os.getloadavg()
    head = ["# The time domain at large beta from rest, (gamma, Wo) = (1, 2), fast preset",
            "",
            f"Made by `bench/td_large_beta.py` on {datetime.now(timezone.utc):%Y-%m-%d %H:%M} UTC, "
            f"load average at the end {load[0]:.2f} / {load[1]:.2f} / {load[2]:.2f} (2 cores, another "
            f"agent's benchmarks alongside: wall times are indicative).  Command: `alefsi simulate "
            f"--Wo 2 --gamma 1 --beta B --init rest{' --cycles ' + str(cycles) if cycles else ''}"
            f"{' ' + shlex.join(extra) if extra else ''}`.",
            "",
            "| beta | exit | steps | wall s | min det F | max abs(U_Y)/h0 | recovered steps | finite | "
            "corner (z+u_z)/z | failure |",
            "|---|---|---|---|---|---|---|---|---|---|"]
    body = [f"| {r['beta']:g} | {r['exit']} | {r['steps']} | {r['wall']:.0f} | {r['min_det_F']:.3g} | "
            f"{r['max_UY']:.3f} | {r['recoveries']} | {'yes' if r['finite'] else 'no'} | "
            f"{r['corner']:.3f} | {r['reason'] or '-'} |" for r in rows]
    return "\n".join(head + body) + "\n"


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--out", default=None, help="write the table here (markdown) as well")
    ap.add_argument("--betas", default="0.1,0.3,0.5")
    ap.add_argument("--cycles", type=int, default=None, help="default: the preset's")
    ap.add_argument("--extra", default="", help="more flags for alefsi simulate")
    ap.add_argument("--keep", default=None, help="keep the run folders here (default: a temporary "
                    "folder, removed)")
    a = ap.parse_args()
    extra = shlex.split(a.extra)
    with tempfile.TemporaryDirectory(prefix="td_large_beta_") as tmp:
        folder = Path(a.keep or tmp)
        folder.mkdir(parents=True, exist_ok=True)
        rows = [run(float(b), folder, a.cycles, extra) for b in a.betas.split(",")]
    text = table(rows, extra, a.cycles)
    print(text)
    if a.out:
        Path(a.out).write_text(text)


if __name__ == "__main__":
    main()
