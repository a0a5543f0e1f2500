"""The perturbation FEM (issue 12): verification against the time domain, and speed.

    bench/perturbation.py verify   on the 3 bench cases, the time-domain FEM (BDF2, periodic, tight
                                   tolerances, the `fast` mesh) at 50, 100, 200 steps/cycle against the
                                   perturbation FEM with the same mesh, forms and tau_M: the RMS
                                   difference of <P>/beta and of the first harmonic P0 (absolute and as
                                   % of the FEM-vs-theory RMSE), observed orders; the same at beta =
                                   0.001 (200 steps/cycle) for the O(beta) content
    bench/perturbation.py speed    one case as a CLI process (3 repeats), the 12 paper cases and the
                                   96-case map as `alefsi sweep` processes, per-case times inside them,
                                   then each grid again with --jobs 2
    bench/perturbation.py report   bench/results/perturbation.md from the records
Machine: run one thing at a time; the records note `uptime` before each run.
"""
from __future__ import annotations

import json
import math
import subprocess
import sys
import time
from pathlib import Path

import numpy as np

ROOT = Path(__file__).resolve().parents[1]
sys.path.insert(0, str(ROOT))
OUT = ROOT / "bench" / "results" / "perturbation_runs"
BENCH_CASES = [(0.5, 1.0), (1.0, 2.0), (1.5, 3.0)]      # (gamma, Wo)
ALEFSI = str(Path(sys.executable).parent / "alefsi")


def _load() -> str:
    return subprocess.run(["uptime"], capture_output=True, text=True).stdout.split("average:")[-1].strip()


def rms(a):
    return float(np.sqrt(np.mean(np.abs(np.asarray(a)) ** 2)))


def _td_numerics(spc):
    from alefsi.case import preset
    return preset("fast", steps_per_cycle=spc, cycles=8, stop_tol=1e-7, coupling_rtol=1e-7,
                  inner_rtol=1e-3)


def cmd_verify():
    import alefsi
    from alefsi.case import Case
    from alefsi.perturbation.run import simulate_perturbation
    OUT.mkdir(parents=True, exist_ok=True)
    for g, w in BENCH_CASES:
        for beta, spcs in ((None, (50, 100, 200)), (0.001, (200,))):
            case = Case.paper(w, g) if beta is None else Case.from_dimensionless(w, g, beta=beta)
            for spc in spcs:
                num = _td_numerics(spc)
                t = time.time()
                pt = simulate_perturbation(case, num, quiet=True)
                t_p = time.time() - t
                t = time.time()
                td = alefsi.simulate(case, num, quiet=True)
                t_t = time.time() - t
                rec = {"gamma": g, "Wo": w, "beta": case.beta, "spc": spc, "load": _load(),
                       "d_P1": rms(td.P1_sim - pt.P1_sim), "d_P0": rms(td.P0_sim - pt.P0_sim),
                       "rmse_P1_td": td.summary["rmse"]["rmse_P1"],
                       "rmse_P0_td": td.summary["rmse"]["rmse_P0a_harmonic"],
                       "rmse_P1_pert": pt.summary["rmse"]["rmse_P1"],
                       "rmse_P0_pert": pt.summary["rmse"]["rmse_P0a_harmonic"],
                       "Q1_td": td.summary["Q1_in_sim"], "Q1_pert": pt.summary["Q1_in_sim"],
                       "Q1_theory": pt.summary["rmse"]["theory"]["Q1"],
                       "cycles_td": td.summary["cycles_completed"],
                       "cycle_change_td": td.summary["cycle_change_P"][-1], "wall_td_s": t_t,
                       "wall_pert_s": t_p}
                name = f"verify_g{g:g}_Wo{w:g}_beta{case.beta:.4g}_spc{spc}.json"
                (OUT / name).write_text(json.dumps(rec, indent=1))
                print(name, {k: (round(v, 6) if isinstance(v, float) else v) for k, v in rec.items()},
                      flush=True)


def _timed(cmd):
    t = time.perf_counter()
    r = subprocess.run(cmd, capture_output=True, text=True)
    if r.returncode != 0:
        raise RuntimeError(r.stderr[-1000:])
    return time.perf_counter() - t


def cmd_speed():
    import csv
    import tempfile
    OUT.mkdir(parents=True, exist_ok=True)
    rec = {"load_before": _load()}
    with tempfile.TemporaryDirectory() as tmp:
        single = [_timed([ALEFSI, "simulate", "--method", "perturbation", "--Wo", "2", "--gamma", "1",
                          "--quiet", "--out", f"{tmp}/one{k}"]) for k in range(3)]
        rec["one_case_cli_s"] = single
        for name, wo, gam in (("paper12", "1,2,3", "0.5,0.75,1,1.5"), ("map96", "0.25:6:24", "0.25,0.5,1,2")):
            wall = _timed([ALEFSI, "sweep", "--Wo", wo, "--gamma", gam, "--out", f"{tmp}/{name}", "--quiet"])
            rows = list(csv.DictReader(open(f"{tmp}/{name}/sweep.csv")))
            per = [float(r["wall_s"]) for r in rows]
            rec[name] = {"process_s": wall, "cases": len(rows), "per_case_median_s": float(np.median(per)),
                         "per_case_max_s": max(per), "per_case_first_of_each_mesh_s": per[0]}
            # right after, the same grid on two processes (--jobs 2: the gamma values shared)
            rec[name]["jobs2_process_s"] = _timed([ALEFSI, "sweep", "--Wo", wo, "--gamma", gam, "--jobs", "2",
                                                   "--out", f"{tmp}/{name}_j2", "--quiet"])
            if name == "map96":
                import shutil
                shutil.copy(f"{tmp}/{name}/sweep.csv", OUT / "map96_sweep.csv")
    rec["load_after"] = _load()
    (OUT / "speed.json").write_text(json.dumps(rec, indent=1))
    print(json.dumps(rec, indent=1))


def cmd_report():
    lines = ["# The perturbation FEM: verification and speed (issue 12)", "",
             "Made by bench/perturbation.py from bench/results/perturbation_runs/.  `fast` mesh (nz 256 "
             "graded, 12 + 8 rows, 10,240 cells), the paper's dimensional cases; time domain: BDF2, "
             "tight tolerances (coupling 1e-7, inner 1e-3), run until the cycle change of <P>/p0 is "
             "< 1e-7 (at most 8 cycles); the perturbation FEM with the same tau_M (dt of the row).", "",
             "## Time domain -> perturbation FEM", "",
             "| gamma | Wo | beta | steps/cycle | d <P>/beta | % of rmse_P1 | d P0 | % of rmse_P0 | "
             "<Q1> td / pert / theory | td cycles |", "|---|---|---|---|---|---|---|---|---|---|"]
    recs = [json.loads(p.read_text()) for p in sorted(OUT.glob("verify_*.json"))]
    recs.sort(key=lambda r: (r["gamma"], -r["beta"], r["spc"]))
    for r in recs:
        lines.append(f"| {r['gamma']:g} | {r['Wo']:g} | {r['beta']:.4g} | {r['spc']} | {r['d_P1']:.2e} "
                     f"| {100 * r['d_P1'] / r['rmse_P1_pert']:.1f} % | {r['d_P0']:.2e} "
                     f"| {100 * r['d_P0'] / r['rmse_P0_pert']:.1f} % | {r['Q1_td']:.5f} / {r['Q1_pert']:.5f} / "
                     f"{r['Q1_theory']:.5f} | {r['cycles_td']} |")
    lines += ["", "Observed orders (50 -> 100 -> 200 steps/cycle, paper's beta):", ""]
    for g, w in BENCH_CASES:
        rs = [r for r in recs if r["gamma"] == g and r["Wo"] == w and r["beta"] > 0.002]
        if len(rs) == 3:
            o = [(math.log2(a["d_" + k] / b["d_" + k])) for a, b in zip(rs, rs[1:]) for k in ("P1", "P0")]
            lines.append(f"- (gamma, Wo) = ({g:g}, {w:g}): <P>/beta {o[0]:.2f}, {o[2]:.2f}; P0 {o[1]:.2f}, {o[3]:.2f}")
    sp = OUT / "speed.json"
    if sp.exists():
        s = json.loads(sp.read_text())
        lines += ["", "## Speed (warm form cache)", "",
                  f"load before {s['load_before']}, after {s['load_after']}.", "",
                  "| what | wall | goal |", "|---|---|---|",
                  f"| one case, `alefsi simulate --method perturbation` process | "
                  f"{', '.join(f'{x:.2f}' for x in s['one_case_cli_s'])} s | <= 5 s |",
                  f"| 12 paper cases, one `alefsi sweep` process | {s['paper12']['process_s']:.1f} s "
                  f"(median {s['paper12']['per_case_median_s']:.2f} s per case) | <= 15 s |",
                  f"| 96-case map (24 Wo x 4 gamma), one process | {s['map96']['process_s']:.1f} s "
                  f"(median {s['map96']['per_case_median_s']:.2f} s per case, max "
                  f"{s['map96']['per_case_max_s']:.2f} s) | <= 3 min, <= 1 s per case |"]
        old = OUT / "speed_earlier.json"
        if old.exists():
            e = json.loads(old.read_text())
            lines += ["", f"An earlier run of the same commands (load before {e['load_before']}) measured "
                      f"one case {', '.join(f'{x:.2f}' for x in e['one_case_cli_s'])} s, the 12 cases "
                      f"{e['paper12']['process_s']:.1f} s (median {e['paper12']['per_case_median_s']:.2f} s), "
                      f"the 96-case map {e['map96']['process_s']:.1f} s (median "
                      f"{e['map96']['per_case_median_s']:.2f} s).  The code between the two runs did not "
                      "change the per-case work (the 12 cases by the earlier commit and by this one, "
                      "alternated twice right after this run: 16.5, 19.8 s and 17.9, 17.1 s): the "
                      "difference is this machine's speed at the time."]
        if "jobs2_process_s" in s["map96"]:
            lines += ["", "The same grids with `--jobs 2` (two processes share the gamma values; run right "
                      "after the serial one, nothing else running):", "",
                      "| grid | one process | `--jobs 2` | ratio |", "|---|---|---|---|"]
            for name, what in (("paper12", "12 paper cases"), ("map96", "96-case map")):
                a, b = s[name]["process_s"], s[name]["jobs2_process_s"]
                lines.append(f"| {what} | {a:.1f} s | {b:.1f} s | {b / a:.2f} |")
    text = "\n".join(lines) + "\n"
    (ROOT / "bench" / "results" / "perturbation.md").write_text(text)
    print(text)


if __name__ == "__main__":
    {"verify": cmd_verify, "speed": cmd_speed, "report": cmd_report}[sys.argv[1]]()
