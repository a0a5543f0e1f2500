"""Run-time-vs-error benchmark of the ALE-FSI solver (issue 4).

    .venv/bin/python bench/simulation.py accept      # the 12 paper cases with the `fast` preset
    .venv/bin/python bench/simulation.py levers      # faithful + each lever alone (timed steps, extrapolated)
    .venv/bin/python bench/simulation.py reference   # refined FEM references of the 3 bench cases
    .venv/bin/python bench/simulation.py variants    # fast with one lever undone (rest start), full runs
    .venv/bin/python bench/simulation.py report      # tables -> bench/results/simulation.md + PNG

Raw results (one JSON per run) go to bench/results/sim_runs/.  Wall times are measured on this
machine (2 cores), one run at a time; the form cache is warm (every configuration is run once for a
few steps before timing, see `warm`).
"""
from __future__ import annotations

import json
import sys
import time
from pathlib import Path

import numpy as np

ROOT = Path(__file__).resolve().parents[1]
sys.path.insert(0, str(ROOT))
RUNS = ROOT / "bench" / "results" / "sim_runs"
BENCH_CASES = [(0.5, 1.0), (1.0, 2.0), (1.5, 3.0)]
ALL_CASES = [(g, w) for g in (0.5, 0.75, 1.0, 1.5) for w in (1.0, 2.0, 3.0)]
RMSE_KEYS = ("rmse_P", "rmse_UY0", "rmse_UZ0", "rmse_P1", "rmse_UY0_interior", "rmse_UZ0_interior")
# configurations: name -> (preset, overrides, timed_steps or None for a full run)
LEVERS = {
    "faithful": ("coarse", {}, 20),
    "bdf2 only": ("coarse", {"scheme": "bdf2", "steps_per_cycle": 50}, 20),
    "reuse-lu only": ("coarse", {"newton": "reuse-lu", "lu_method": "superlu", "inner_rtol": 1e-2}, 20),
    "coarser mesh only": ("coarse", {"nz": 256}, 20),
}
# full runs of the fast preset with one lever undone
VARIANTS = {
    "fast, rest start": ("fast", {"init": "rest"}),
    # which error dominates (gamma = 1, Wo = 2 only): time step halved / mesh doubled
    "fast, 2x steps": ("fast", {"steps_per_cycle": 100}),
    "fast, 2x mesh": ("fast", {"nz": 512, "ny_fluid": 16, "ny_solid": 16}),
}
VARIANT_CASES = {"fast, 2x steps": [(1.0, 2.0)], "fast, 2x mesh": [(1.0, 2.0)]}
# refined reference: 2x mesh in each direction, 2x the fast preset's steps per cycle, 3 cycles
REFERENCE = ("fast", {"nz": 512, "ny_fluid": 16, "ny_solid": 16, "steps_per_cycle": 100, "cycles": 3,
                      "stop_tol": None, "init": "rest"})
# Wo = 3 relaxes slowly (cycle change 5e-5 p0 after 3 cycles from rest): theory start and 4 cycles
REFERENCE_CASE = {(1.5, 3.0): {"init": "theory", "cycles": 4}}


def _name(cfg, g, w):
    return f"{cfg.replace(' ', '_')}_g{g:g}_Wo{w:g}"


def _run(cfg, g, w, preset_name, overrides, timed_steps=None):
    import alefsi
    from alefsi.case import Case, preset
    case = Case.paper(w, g)
    num = preset(preset_name, **overrides)
    full_steps = num.n_steps
    if timed_steps is not None:
        num = num.with_(cycles=1, steps_per_cycle=num.steps_per_cycle, stop_tol=None)
    t = time.time()
    if timed_steps is None:
        res = alefsi.simulate(case, num, quiet=True)
        s = res.summary
        rec = {"full_run": True, "wall_time_s": time.time() - t, "steps": s["steps"],
               "rmse": {k: s["rmse"][k] for k in RMSE_KEYS}, "Z": list(s["Z"]),
               "P1_sim": list(s["P1_sim"]), "P0_re": list(s["P0_sim_re"]),
               "P0_im": list(s["P0_sim_im"]), "cycle_change_P": s["cycle_change_P"],
               "stopped_early": s["stopped_early"]}
    else:
        from alefsi.solver import FSISolver
        solver = FSISolver(case, num)
        t_setup = time.time() - t
        t1 = time.time()
        its = [solver.step(n, n * num.dt) for n in range(1, timed_steps + 1)]
        per_step = (time.time() - t1) / timed_steps
        s = {"mesh": solver.sizes, "iterations": {
            "coupling_total": sum(i["coupling"] for i in its),
            "newton_fs_total": sum(i["newton_fs"] for i in its),
            "newton_mesh_total": sum(i["newton_mesh"] for i in its)},
             "factorizations": solver.factorizations}
        rec = {"full_run": False, "timed_steps": timed_steps, "per_step_s": per_step,
               "steps": full_steps, "wall_time_s": t_setup + per_step * full_steps,
               "extrapolated": True}
    rec.update({"config": cfg, "gamma": g, "Wo": w, "numerics": num.as_dict(),
                "cells": s["mesh"]["cells"], "iterations": s["iterations"],
                "factorizations": s.get("factorizations", {})})
    if rec["full_run"]:
        rec["per_step_s"] = res.summary["loop_time_s"] / s["steps"]
    RUNS.mkdir(parents=True, exist_ok=True)
    (RUNS / (_name(cfg, g, w) + ".json")).write_text(json.dumps(rec, indent=1))
    print(f"{cfg:18s} gamma={g:g} Wo={w:g}: {rec['wall_time_s']:.1f} s, {rec['steps']} steps, "
          f"{rec['cells']} cells, {rec['iterations']}, fact {rec['factorizations']}"
          + (f", rmse_P {rec['rmse']['rmse_P']:.4f} rmse_P1 {rec['rmse']['rmse_P1']:.4f}"
             if rec["full_run"] else " (extrapolated)"), flush=True)
    return rec


def warm(preset_name, overrides):
    """Compile the forms of a configuration (2 steps of the tiny case's mesh are enough)."""
    from alefsi.case import Case, preset
    from alefsi.solver import FSISolver
    num = preset(preset_name, **overrides).with_(nz=32, ny_fluid=4, ny_solid=3)
    s = FSISolver(Case.paper(2.0, 1.0), num)
    s.step(1, num.dt); s.step(2, 2 * num.dt)


def cmd_accept():
    warm("fast", {})
    cases = ALL_CASES if len(sys.argv) < 3 else [c for c in ALL_CASES if c[1] == float(sys.argv[2])]
    for g, w in cases:
        _run("fast", g, w, "fast", {})


def cmd_levers():
    for cfg, (p, ov, n) in LEVERS.items():
        warm(p, ov)
        for g, w in BENCH_CASES:
            _run(cfg, g, w, p, ov, n)


def cmd_variants():
    for cfg, (p, ov) in VARIANTS.items():
        warm(p, ov)
        for g, w in VARIANT_CASES.get(cfg, BENCH_CASES):
            _run(cfg, g, w, p, ov)


def cmd_reference():
    warm(*REFERENCE)
    cases = BENCH_CASES if len(sys.argv) < 4 else [(float(sys.argv[2]), float(sys.argv[3]))]
    for g, w in cases:
        _run("reference", g, w, REFERENCE[0], {**REFERENCE[1], **REFERENCE_CASE.get((g, w), {})})


def _load(cfg, g, w):
    f = RUNS / (_name(cfg, g, w) + ".json")
    return json.loads(f.read_text()) if f.exists() else None


def _diff(a, b):
    """RMS differences of <P>/beta (P1) and of the first harmonic of P (P0) between two runs."""
    P1 = np.sqrt(np.mean((np.array(a["P1_sim"]) - np.array(b["P1_sim"])) ** 2))
    P0 = np.sqrt(np.mean((np.array(a["P0_re"]) - np.array(b["P0_re"])) ** 2
                         + (np.array(a["P0_im"]) - np.array(b["P0_im"])) ** 2))
    return float(P0), float(P1)


def cmd_report():
    lines = ["# ALE-FSI simulation benchmark (issue 4)", "",
             "Machine: 2 cores, one run at a time, form cache warm.  `faithful` = preset `coarse` "
             "(BE, 100 steps/cycle, 4 cycles, dolfin Newton re-factorising every iteration); its time "
             "and the lever-alone times are MEASURED PER STEP over the first 20 steps and EXTRAPOLATED "
             "to the full run (marked *).  `fast` = preset `fast`, full runs.  Reference = "
             f"`{REFERENCE[0]}` with {REFERENCE[1]} (2x mesh in each direction, 2x steps); "
             f"per case: {REFERENCE_CASE}.", "",
             "| config | gamma | Wo | cells | steps | wall s | s/step | speed-up | coupling | newton fs+mesh "
             "| LU fact. | rmse_P | rmse_UY0 | rmse_UZ0 | rmse_P1 | UY0 int | UZ0 int | d_ref P0 | d_ref P1 "
             "| ref-vs-theory P / P1 |",
             "|" + "---|" * 20]
    pts = {}
    for g, w in BENCH_CASES:
        ref = _load("reference", g, w)
        faith = _load("faithful", g, w)
        for cfg in ["faithful", "bdf2 only", "reuse-lu only", "coarser mesh only", *VARIANTS, "fast",
                    "reference"]:
            r = _load(cfg, g, w)
            if r is None:
                continue
            star = "" if r["full_run"] else "*"
            sp = faith["wall_time_s"] / r["wall_time_s"] if faith else float("nan")
            it = r["iterations"]
            rm = r.get("rmse")
            rms = " | ".join(f"{rm[k]:.4f}" for k in RMSE_KEYS) if rm else " | ".join("-" * 1 for _ in RMSE_KEYS)
            if rm and ref and cfg != "reference":
                d0, d1 = _diff(r, ref)
                dref = f"{d0:.2e} | {d1:.2e}"
                pts.setdefault(cfg, []).append((r["wall_time_s"], d1, f"({g:g},{w:g})"))
            else:
                dref = "- | -"
            refth = f"{ref['rmse']['rmse_P']:.4f} / {ref['rmse']['rmse_P1']:.4f}" if ref else "-"
            fact = r["factorizations"] or "every iteration"
            lines.append(f"| {cfg} | {g:g} | {w:g} | {r['cells']} | {r['steps']} | {r['wall_time_s']:.1f}{star} "
                         f"| {r['per_step_s']:.3f} | {sp:.1f} | {it['coupling_total']} | "
                         f"{it['newton_fs_total']}+{it['newton_mesh_total']} | {fact} | {rms} | {dref} | {refth} |")
    lines += ["", "d_ref: RMS over Z of the difference from the reference (P0: complex first harmonic of "
              "P/p0; P1: <P>/(beta p0)).", "", "## Acceptance: the 12 paper cases, preset `fast`", "",
              "| gamma | Wo | wall s | steps | rmse_P | rmse_P1 | <= 30 s | rmse_P <= 0.015 |", "|---|---|---|---|---|---|---|---|"]
    for g, w in ALL_CASES:
        r = _load("fast", g, w)
        if r is None:
            lines.append(f"| {g:g} | {w:g} | not run | | | | | |")
            continue
        ok_t = "yes" if r["wall_time_s"] <= 30 else "NO"
        ok_p = "yes" if r["rmse"]["rmse_P"] <= 0.015 else "NO"
        lines.append(f"| {g:g} | {w:g} | {r['wall_time_s']:.1f} | {r['steps']} | {r['rmse']['rmse_P']:.4f} "
                     f"| {r['rmse']['rmse_P1']:.4f} | {ok_t} | {ok_p} |")
    text = "\n".join(lines) + "\n"
    out = ROOT / "bench" / "results" / "simulation.md"
    out.write_text(text)
    print(text)
    if pts:
        import matplotlib
        matplotlib.use("Agg")
        import matplotlib.pyplot as plt
        fig, ax = plt.subplots(figsize=(6, 4))
        for cfg, p in pts.items():
            p = sorted(p)
            ax.loglog([a for a, _, _ in p], [b for _, b, _ in p], "o", label=cfg)
            for a, b, lab in p:
                ax.annotate(lab, (a, b), fontsize=6)
        ax.set_xlabel("wall time [s] (2 cores)")
        ax.set_ylabel("RMS |<P>/beta - reference|")
        ax.set_title("full runs only (faithful and lever-alone runs were extrapolated)", fontsize=8)
        ax.legend(fontsize=7)
        fig.tight_layout()
        fig.savefig(ROOT / "bench" / "results" / "error_vs_time.png", dpi=120)


if __name__ == "__main__":
    {"accept": cmd_accept, "levers": cmd_levers, "reference": cmd_reference, "variants": cmd_variants,
     "report": cmd_report}[sys.argv[1]]()
