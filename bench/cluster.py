"""Many cases beyond one process (issue 20): a 24-case perturbation sweep serial, on a local pool
(--jobs 2) and on the MPI engine (mpiexec -n 3: 1 scheduler + 2 workers), side by side in one run,
whole commands timed (start-up included); the rows compared; and the projected wall time of the
paper's 12 cases at the paper's resolution as a Slurm job array with k ranks per task.

    python bench/cluster.py [--out bench/results/cluster.md] [--repeat N]

Run it on an otherwise idle machine (it says what else was running: the load average before each
command, and waits up to 10 min for the 1-minute load to fall below 0.5 before each round).  The
form cache is warmed by a first small run.  --repeat N: N rounds of the three commands, one after
the other; the table has every round and the median ratio to serial.  The MPI rows also give the
CPU seconds of the scheduler rank (rank 0) and of the workers.
"""
from __future__ import annotations

import argparse
import csv
import os
import shutil
import subprocess
import sys
import tempfile
import time
from pathlib import Path

GRID = ["--Wo", "0.5:3:6", "--gamma", "0.25,0.5,1,2", "--preset", "fast", "--quiet"]
ROOT = Path(__file__).resolve().parents[1]
# per-step wall of --preset paper at mshr 700 (187,911 cells), measured on this 2-core machine
# (bench/results/published.md): 1 rank 4.807 s, 2 ranks 2.984 s; 2450 steps per case
PAPER_STEP_S = {1: 4.807, 2: 2.984}
PAPER_STEPS = 2450


def _env():
    return dict({k: v for k, v in os.environ.items() if not k.startswith(("OMPI_", "PMIX_", "PMI_"))},
                PYTHONPATH=str(ROOT))


def _load() -> float:
    return os.getloadavg()[0]


# each rank as `python -c WRAP ...`: the command, then its own CPU seconds into a file per rank
WRAP = ("import os, resource, sys\n"
        "from alefsi.cli import main\n"
        "code = main()\n"
        "r = resource.getrusage(resource.RUSAGE_SELF)\n"
        "open(os.environ['ALEFSI_BENCH_CPU'] + '.' + os.environ.get('OMPI_COMM_WORLD_RANK', '0'), 'w')"
        ".write(str(r.ru_utime + r.ru_stime))\n"
        "sys.exit(code)\n")


def _quiet(limit=0.5, wait=600.0) -> None:
    t0 = time.monotonic()
    while _load() > limit and time.monotonic() - t0 < wait:
        time.sleep(10)


def _timed(cmd, cpu_file=None) -> tuple:
    load = _load()
    env = _env()
    if cpu_file is not None:
        env["ALEFSI_BENCH_CPU"] = str(cpu_file)
    t0 = time.perf_counter()
    r = subprocess.run(cmd, capture_output=True, text=True, env=env)
    wall = time.perf_counter() - t0
    if r.returncode != 0:
        raise SystemExit(f"{' '.join(cmd)} failed:\n{r.stderr[-3000:]}")
    return wall, load


def _cpu(cpu_file) -> tuple:
    """(rank 0's CPU seconds, the other ranks' together) of an MPI run."""
    f = Path(cpu_file)
    got = {int(p.suffix[1:]): float(p.read_text()) for p in f.parent.glob(f.name + ".*")}
    return got.get(0, float("nan")), sum(v for k, v in got.items() if k != 0)


def _rows(d) -> list:
    with open(Path(d) / "sweep.csv") as fh:
        return list(csv.DictReader(fh))


def _max_diff(a, b) -> float:
    worst = 0.0
    for x, y in zip(a, b):
        for k in x:
            if k in ("wall_s", "validity", "validity_reasons"):
                continue
            worst = max(worst, abs(float(x[k]) - float(y[k])))
    return worst


def sweeps(tmp: Path, repeat: int = 1) -> list:
    py = [sys.executable, "-m", "alefsi.cli"]
    mpirun = ["mpirun", "-n", "3", "--oversubscribe"] + (["--allow-run-as-root"] if os.geteuid() == 0 else [])
    subprocess.run(py + ["sweep", "--Wo", "1", "--gamma", "1", "--preset", "fast", "--quiet", "--out",
                         str(tmp / "warm")], env=_env(), capture_output=True)
    out = []
    for k in range(repeat):
        _quiet()
        runs = [("serial", py + ["sweep", *GRID, "--out", str(tmp / f"serial{k}")], tmp / f"serial{k}", None),
                ("local pool, --jobs 2", py + ["sweep", *GRID, "--jobs", "2", "--out", str(tmp / f"pool{k}")],
                 tmp / f"pool{k}", None),
                ("MPI engine, mpiexec -n 3", mpirun + [sys.executable, "-c", WRAP, "sweep", *GRID, "--engine",
                                                       "mpi", "--out", str(tmp / f"mpi{k}")], tmp / f"mpi{k}",
                 tmp / f"cpu{k}")]
        for name, cmd, d, cpu_file in runs:
            wall, load = _timed(cmd, cpu_file)
            cpu = _cpu(cpu_file) if cpu_file is not None else None
            out.append((k, name, wall, load, d, cpu))
            print(f"round {k + 1}: {name}: {wall:.1f} s (load before {load:.2f})"
                  + (f"; CPU s rank 0 {cpu[0]:.1f}, workers {cpu[1]:.1f}" if cpu else ""), flush=True)
    return out


def main(argv) -> int:
    ap = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    ap.add_argument("--out", type=Path, default=ROOT / "bench/results/cluster.md")
    ap.add_argument("--repeat", type=int, default=1, help="rounds of the three commands")
    a = ap.parse_args(argv)
    out, repeat = a.out, a.repeat
    if shutil.which("mpirun") is None:
        raise SystemExit("mpirun not installed")
    tmp = Path(tempfile.mkdtemp(prefix="alefsi-cluster-"))
    res = sweeps(tmp, repeat)
    serial = {k: (wall, d) for k, name, wall, load, d, cpu in res if name == "serial"}
    lines = ["# Many cases beyond one process (bench/cluster.py)", "",
             f"24-case perturbation sweep (`alefsi sweep {' '.join(GRID)}`), whole commands, one "
             f"after the other on this {os.cpu_count()}-core machine, warm form cache, {repeat} "
             f"round(s); the 1-minute load average before each command (other users' work included: "
             f"each round waited up to 10 min for it to fall below 0.5).  CPU: the seconds of the "
             f"scheduler rank (rank 0) and of the two workers together.", "",
             "| round | run | wall s | / serial | load before | CPU s rank 0 / workers "
             "| max abs difference of the rows |",
             "|---|---|---|---|---|---|---|"]
    ratios = {}
    for k, name, wall, load, d, cpu in res:
        diff = _max_diff(_rows(serial[k][1]), _rows(d))
        ratios.setdefault(name, []).append(wall / serial[k][0])
        c = f"{cpu[0]:.1f} / {cpu[1]:.1f}" if cpu else "-"
        lines.append(f"| {k + 1} | {name} | {wall:.1f} | {wall / serial[k][0]:.2f} | {load:.2f} | {c} | "
                     f"{diff:.1e} |")
    lines += ["", "Median ratio to serial: " + "; ".join(
        f"{name} {sorted(v)[len(v) // 2]:.2f}" for name, v in ratios.items()) + "."]
    lines += ["", "Projected wall of the paper's 12 cases at the paper's resolution (`--preset paper`, "
              "mshr 700, 2450 steps each) as a job array (`alefsi reproduce --emit-jobs slurm "
              "--ranks-per-task k`), every task running at once: the wall of one case at k ranks, "
              "then the figures (minutes).  k = 1, 2 from the per-step walls measured here "
              "(bench/results/published.md); k = 4, 8 by Amdahl's law with the parallel fraction "
              "of the 1 -> 2 speed-up (an assumption: not measurable on 2 cores).", "",
              "| ranks per task k | s/step | one case (= the array's wall) h | core-hours for 12 |",
              "|---|---|---|---|"]
    s1, s2 = PAPER_STEP_S[1], PAPER_STEP_S[2]
    f = 2 * (1 - s2 / s1)                      # Amdahl: s2/s1 = (1 - f) + f/2
    for k in (1, 2, 4, 8):
        step = PAPER_STEP_S.get(k, s1 * ((1 - f) + f / k))
        hours = step * PAPER_STEPS / 3600
        how = "measured" if k in PAPER_STEP_S else f"Amdahl, f = {f:.2f}"
        lines.append(f"| {k} | {step:.2f} ({how}) | {hours:.2f} | {12 * k * hours:.0f} |")
    out.write_text("\n".join(lines) + "\n")
    print("\n".join(lines))
    shutil.rmtree(tmp, ignore_errors=True)
    return 0


if __name__ == "__main__":
    sys.exit(main(sys.argv[1:]))
