"""`--preset paper` against the published simulation script, side by side (issue 11).

The published script itself is NOT part of this repository: run your own copy of it (repository
Radeu/Radeu-FSI-in-2D-Deformable-Channel-with-Oscillatory-Pressure-BC, src/FSIGm1pt0Wo2.py) for a few
steps with its CSV output switched on from the first step, and point this script at its output
folder (and, for the timing table, at a file of its per-step wall times).

    bench/published.py equivalence PUBLISHED_DIR [--resolution 200] [--steps 20] [--set k=v ...]
        runs our `paper` preset (any field changed with --set) for the same steps on the same mesh,
        writes the same files into /tmp/alefsi-published-bench/<label>/ and prints the RMS
        difference, file by file and over all steps, relative to p0 (pmean), beta h0 (dispdata),
        the flow-rate amplitude (qin) and the velocity amplitude (vData).
    bench/published.py timing --resolution 700 --steps 4 [--set k=v ...]
        our per-step wall time (steps 2..), with the split: solve / published-layout output.
    bench/published.py published-timing PUBLISHED_DIR --resolution 700 [--load L]
        a record of the published script's per-step times, from the steps_timing.txt your copy of
        it wrote (columns: count t coupling newton_fs newton_mesh wall solve output ...).
    bench/published.py report
        bench/results/published.md from the records in bench/results/published_runs/*.json.
"""
from __future__ import annotations

import argparse
import json
import sys
import time
from pathlib import Path

import numpy as np

ROOT = Path(__file__).resolve().parents[1]
sys.path.insert(0, str(ROOT))          # the packages, not bench/theory.py
OUT = ROOT / "bench" / "results" / "published_runs"       # the JSON records (committed)
WORK = Path("/tmp/alefsi-published-bench")                 # our files (CSV, not committed)
FILES = ("pmean", "dispdata", "qin", "vDataIn", "vDataMid", "vDataOut")


def _numerics(resolution, sets):
    from alefsi.case import preset
    kw = {"resolution": resolution}
    for s in sets:
        k, v = s.split("=", 1)
        try:
            v = json.loads(v)
        except json.JSONDecodeError:
            pass
        kw[k] = v
    return preset("paper", **kw)


def _label(resolution, steps, sets):
    return "_".join([f"N{resolution}", f"s{steps}", *[s.replace("=", "-") for s in sets]])


def run_ours(case, num, steps, out_dir, timed=False):
    """Our solver for `steps` steps, writing the published files of every step into out_dir."""
    import dolfin

    from alefsi.timedomain.published import PublishedFiles
    from alefsi.timedomain.solver import FSISolver
    dolfin.set_log_level(dolfin.LogLevel.WARNING)
    t0 = time.perf_counter()
    solver = FSISolver(case, num)
    solver.apply_initial_conditions()
    layout = PublishedFiles(solver, out_dir)
    t_setup = time.perf_counter() - t0
    rec = []
    for n in range(1, steps + 1):
        t1 = time.perf_counter()
        info = solver.step(n, n * num.dt)
        t2 = time.perf_counter()
        if out_dir is not None:
            layout.write(n)
        t3 = time.perf_counter()
        rec.append({"n": n, "coupling": info["coupling"], "newton_fs": info["newton_fs"],
                    "newton_mesh": info["newton_mesh"], "solve_s": t2 - t1, "output_s": t3 - t2})
        print(f"  step {n}: coupling {info['coupling']} newton {info['newton_fs']}+{info['newton_mesh']}"
              f" solve {t2 - t1:.3f} s output {t3 - t2:.3f} s", flush=True)
    return {"setup_s": t_setup, "steps": rec, "cells": solver.sizes["cells"],
            "factorizations": solver.factorizations}


def _read(d: Path, name: str, c: int):
    return np.loadtxt(d / f"{name}{c:06d}.csv", delimiter=",", ndmin=2)


def compare(ours: Path, published: Path, steps: int, case) -> dict:
    """RMS differences per file kind over steps 1..steps, relative to the natural amplitudes."""
    from alefsi.timedomain.published import folder_name
    ours = ours / folder_name(case)
    u = case.si_units
    pc = case.physical
    beta_h0 = case.beta * pc.h0
    amp = {"pmean": pc.p0, "dispdata": beta_h0}
    # flow rate and velocity amplitudes from the published data themselves (max over the steps)
    for name in ("qin", "vDataIn", "vDataMid", "vDataOut"):
        amp[name] = max(np.abs(_read(published, name, c)).max() for c in range(steps))
    out = {}
    for name in FILES:
        d2, per_step = [], []
        for c in range(steps):
            a, b = _read(ours, name, c), _read(published, name, c)
            if a.shape != b.shape:
                raise ValueError(f"{name}{c:06d}: shapes {a.shape} (ours) vs {b.shape} (published)")
            d2.append(np.mean((a - b) ** 2))
            per_step.append(float(np.sqrt(d2[-1]) / amp[name]))
        out[name] = {"rms_rel": float(np.sqrt(np.mean(d2)) / amp[name]), "per_step": per_step,
                     "amplitude": float(amp[name])}
    out["units"] = {"p0_Pa": pc.p0, "beta_h0_m": beta_h0, "assumed": u.assumed}
    return out


def cmd_equivalence(args):
    from alefsi.case import Case
    case = Case.paper(2.0, 1.0)
    num = _numerics(args.resolution, args.set)
    label = _label(args.resolution, args.steps, args.set)
    out_dir = WORK / label
    print(f"{label}: {num}", flush=True)
    run = run_ours(case, num, args.steps, out_dir)
    cmp_ = compare(out_dir, Path(args.published_dir), args.steps, case)
    rec = {"kind": "equivalence", "label": label, "resolution": args.resolution, "steps": args.steps,
           "sets": args.set, "numerics": num.as_dict(), "run": run, "difference": cmp_,
           "published_dir": str(args.published_dir)}
    (OUT / f"{label}.json").write_text(json.dumps(rec, indent=1))
    for name in FILES:
        print(f"  {name:9s} RMS difference / amplitude {cmp_[name]['rms_rel']:.3e} "
              f"(last step {cmp_[name]['per_step'][-1]:.3e})")


def cmd_timing(args):
    import dolfin

    from alefsi.case import Case
    case = Case.paper(2.0, 1.0)
    num = _numerics(args.resolution, args.set)
    label = "timing_" + _label(args.resolution, args.steps, args.set)
    ranks = dolfin.MPI.size(dolfin.MPI.comm_world)
    label += f"_np{ranks}"
    out_dir = WORK / label if not args.no_output else None
    run = run_ours(case, num, args.steps, out_dir)
    st = run["steps"][1:] or run["steps"]
    rec = {"kind": "timing", "label": label, "resolution": args.resolution, "ranks": ranks,
           "sets": args.set, "numerics": num.as_dict(), "run": run,
           "per_step_solve_s": float(np.mean([s["solve_s"] for s in st])),
           "per_step_output_s": float(np.mean([s["output_s"] for s in st])),
           "load_before": args.load}
    if dolfin.MPI.rank(dolfin.MPI.comm_world) == 0:
        OUT.mkdir(parents=True, exist_ok=True)
        (OUT / f"{label}.json").write_text(json.dumps(rec, indent=1))
        print(f"{label}: solve {rec['per_step_solve_s']:.3f} s/step, output "
              f"{rec['per_step_output_s']:.3f} s/step (steps 2..{args.steps}), setup {run['setup_s']:.1f} s")


def cmd_published_timing(args):
    rows = np.loadtxt(Path(args.published_dir) / "steps_timing.txt", ndmin=2)
    st = rows[1:] if len(rows) > 1 else rows
    rec = {"kind": "published-timing", "label": f"published_N{args.resolution}_s{len(rows)}",
           "resolution": args.resolution, "steps": len(rows), "ranks": 1,
           "per_step_wall_s": float(st[:, 5].mean()), "per_step_solve_s": float(st[:, 6].mean()),
           "per_step_output_s": float(st[:, 7].mean()),
           "iterations_last": {"coupling": int(rows[-1, 2]), "newton_fs": int(rows[-1, 3]),
                               "newton_mesh": int(rows[-1, 4])},
           "load_before": args.load, "source": str(args.published_dir)}
    (OUT / f"{rec['label']}.json").write_text(json.dumps(rec, indent=1))
    print(f"{rec['label']}: wall {rec['per_step_wall_s']:.3f} s/step (solve {rec['per_step_solve_s']:.3f}, "
          f"output {rec['per_step_output_s']:.3f}), steps 2..{len(rows)}")


def cmd_report(args):
    recs = [json.loads(p.read_text()) for p in sorted(OUT.glob("*.json"))]
    lines = ["# `--preset paper` and the published script, side by side (issue 11)", "",
             "Made by bench/published.py from the records in bench/results/published_runs/.  The "
             "published script was run from a copy outside this repository (its per-step times from "
             "its own timers); the same case (gamma = 1, Wo = 2), the same mshr mesh, one run at a "
             "time; load = `uptime` before the run.", "", "## Equivalence", "",
             "RMS over the steps and the stations of (ours - published), relative to p0 (pmean), "
             "beta h0 (dispdata), the largest published |value| (qin, vData).", "",
             "| record | mesh | steps | pmean | dispdata | qin | vDataIn | vDataMid | vDataOut |",
             "|---|---|---|---|---|---|---|---|---|"]
    for r in recs:
        if r["kind"] != "equivalence":
            continue
        d = r["difference"]
        lines.append(f"| {r['label']} | mshr {r['resolution']} ({r['run']['cells']} cells) | {r['steps']} | "
                     + " | ".join(f"{d[k]['rms_rel']:.1e}" for k in FILES) + " |")
    lines += ["", "## Per-step wall time", "",
              "Steps 2.. of each run (the first step factorises and compiles).  wall = solve + output; "
              "output = the per-step files of the published layout (the published script evaluates "
              "252,053 points per step; ours applies precomputed sparse operators).", "",
              "| run | mesh | ranks | wall s/step | solve s/step | output s/step | load before | ratio ours/published |",
              "|---|---|---|---|---|---|---|---|"]
    pub = {r["resolution"]: r for r in recs if r["kind"] == "published-timing"}
    for r in sorted((r for r in recs if r["kind"] in ("timing", "published-timing")),
                    key=lambda r: (r["resolution"], r["kind"] != "published-timing", r.get("ranks", 1))):
        if r["kind"] == "published-timing":
            wall, solve, out = r["per_step_wall_s"], r["per_step_solve_s"], r["per_step_output_s"]
            name, ratio = "published script", "1"
        else:
            solve, out = r["per_step_solve_s"], r["per_step_output_s"]
            wall = solve + out
            name = f"ours, paper preset ({r['numerics']['newton']}, {r['numerics']['lu_method']})"
            p = pub.get(r["resolution"])
            ratio = f"{wall / p['per_step_wall_s']:.2f}" if p else "-"
        lines.append(f"| {name} | mshr {r['resolution']} | {r.get('ranks', 1)} | {wall:.3f} | {solve:.3f} "
                     f"| {out:.3f} | {r.get('load_before', '')} | {ratio} |")
    text = "\n".join(lines) + "\n"
    (ROOT / "bench" / "results" / "published.md").write_text(text)
    print(text)


def main(argv=None):
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    sub = ap.add_subparsers(dest="cmd", required=True)
    e = sub.add_parser("equivalence")
    e.add_argument("published_dir")
    t = sub.add_parser("timing")
    t.add_argument("--no-output", action="store_true", help="skip the published-layout files")
    t.add_argument("--load", default="", help="machine load noted before the run")
    for q in (e, t):
        q.add_argument("--resolution", type=int, default=200)
        q.add_argument("--steps", type=int, default=20)
        q.add_argument("--set", action="append", default=[], help="Numerics field=value (JSON value)")
    pt = sub.add_parser("published-timing")
    pt.add_argument("published_dir")
    pt.add_argument("--resolution", type=int, required=True)
    pt.add_argument("--load", default="")
    sub.add_parser("report")
    args = ap.parse_args(argv)
    OUT.mkdir(parents=True, exist_ok=True)
    {"equivalence": cmd_equivalence, "timing": cmd_timing, "published-timing": cmd_published_timing,
     "report": cmd_report}[args.cmd](args)


if __name__ == "__main__":
    sys.exit(main())
