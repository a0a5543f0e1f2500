"""Run-time-vs-error benchmark of the ALE-FSI solver (issue 4).

    .venv/bin/python bench/simulation.py accept      # the 12 paper cases with the `fast` preset
    .venv/bin/python bench/simulation.py levers      # faithful + each lever alone (timed steps, extrapolated)
    .venv/bin/python bench/simulation.py reference   # refined FEM references of the 3 bench cases
    .venv/bin/python bench/simulation.py variants    # fast with one lever undone (rest start), full runs
    .venv/bin/python bench/simulation.py budget [CONFIG ...]   # error budget at gamma = 1, Wo = 2 (BUDGET)
    .venv/bin/python bench/simulation.py run CONFIG GAMMA WO   # one full run of any named config
                     # (BUDGET, CANDIDATES, "fast", "reference", "finer" = the reference check)
    .venv/bin/python bench/simulation.py methods     # the perturbation FEM and harmonic balance on the
                     # bench cases (fast mesh, reference mesh): the same chart (issue 19)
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
    "fast, rest start": ("fast v1", {"init": "rest"}),
    # which error dominates (gamma = 1, Wo = 2 only): time step halved / mesh doubled
    "fast, 2x steps": ("fast v1", {"steps_per_cycle": 100}),
    "fast, 2x mesh": ("fast v1", {"nz": 512, "ny_fluid": 16, "ny_solid": 16}),
}
VARIANT_CASES = {"fast, 2x steps": [(1.0, 2.0)], "fast, 2x mesh": [(1.0, 2.0)]}
# refined reference: 2x mesh in each direction, 2x the fast preset's steps per cycle, 3 cycles
REFERENCE = ("fast v1", {"nz": 512, "ny_fluid": 16, "ny_solid": 16, "steps_per_cycle": 100, "cycles": 3,
                      "stop_tol": None, "init": "rest"})
# Wo = 3 relaxes slowly (cycle change 5e-5 p0 after 3 cycles from rest): theory start and 4 cycles
REFERENCE_CASE = {(1.5, 3.0): {"init": "theory", "cycles": 4}}
# error budget (gamma = 1, Wo = 2 unless a case is given): fast with ONE direction refined 2x
BUDGET = {
    "fast, nz 512": ("fast v1", {"nz": 512}),
    "fast, ny_fluid 16": ("fast v1", {"ny_fluid": 16}),
    "fast, ny_solid 16": ("fast v1", {"ny_solid": 16}),
    "fast, 2x steps": VARIANTS["fast, 2x steps"],
    # 4x in one direction: observed order of convergence per direction
    "fast, nz 1024": ("fast v1", {"nz": 1024}),
    "fast, ny_fluid 32": ("fast v1", {"ny_fluid": 32}),
    "fast, 4x steps": ("fast v1", {"steps_per_cycle": 200}),
    # solver tolerances (time levers): what the looser coupling test costs in accuracy
    "fast, coupling_rtol 1e-5": ("fast v1", {"coupling_rtol": 1e-5}),
    "fast, coupling_rtol 1e-4": ("fast v1", {"coupling_rtol": 1e-4}),
    "fast, coupling_rtol 1e-3": ("fast v1", {"coupling_rtol": 1e-3}),
    "fast, coupling_rtol 1e-4, inner_rtol 0.1": ("fast v1", {"coupling_rtol": 1e-4, "inner_rtol": 0.1}),
}
# candidate fast presets and finer runs checking the reference (filled in by the measurements)
TOL = {"coupling_rtol": 1e-4, "inner_rtol": 0.1}
# the recommended new `fast` values (best compromise within 30 s, see docs/simulation.md)
RECOMMENDED = "C, ny_fluid 12, loose tol"
ACCEPT_CANDIDATES = ["fast, loose tol", RECOMMENDED]    # run on all 12 paper cases
CANDIDATES = {
    "A, ny_fluid 16, loose tol": ("fast v1", {"ny_fluid": 16, **TOL}),
    "C, ny_fluid 12, loose tol": ("fast v1", {"ny_fluid": 12, **TOL}),
    "fast, loose tol": ("fast v1", dict(TOL)),
    "B, nz 384, ny_fluid 12, loose tol": ("fast v1", {"nz": 384, "ny_fluid": 12, **TOL}),
    "D, nz 384, loose tol": ("fast v1", {"nz": 384, **TOL}),
    # single directions at (1.5, 3), loose tolerances
    "fast, loose tol, nz 512": ("fast v1", {"nz": 512, **TOL}),
    "fast, loose tol, 2x steps": ("fast v1", {"steps_per_cycle": 100, **TOL}),
}
# convergence check of the reference at (1, 2): 4x fast (2x reference) in the directions that matter
# (nz, ny_fluid, steps); ny_solid stays at the reference's 16 (its 2x effect on fast is 4e-4 / 6e-5)
FINER = ("fast v1", {"nz": 1024, "ny_fluid": 32, "ny_solid": 16, "steps_per_cycle": 200, "cycles": 3,
                  "stop_tol": None, "init": "theory"})


# the frequency-domain methods (issue 19): name -> (preset, overrides, method); the reference mesh
# and tau_M (steps_per_cycle 100) of REFERENCE with no time steps at all
_REF_MESH = {k: REFERENCE[1][k] for k in ("nz", "ny_fluid", "ny_solid", "steps_per_cycle")}
METHOD_CONFIGS = {
    "perturbation FEM, fast v1 mesh": ("fast v1", {}, "perturbation"),
    "perturbation FEM, fast mesh": ("fast", {}, "perturbation"),
    "perturbation FEM, reference mesh": ("fast v1", _REF_MESH, "perturbation"),
    "harmonic balance, fast mesh": ("fast", {}, "harmonic-balance"),
    "harmonic balance, reference mesh": ("fast v1", _REF_MESH, "harmonic-balance"),
}


# The `fast` preset as it was when the configurations above were measured (2026-12-12/13).  The
# error-budget and candidate configurations are defined relative to it, so that their records keep
# their meaning after the preset changed (it is now candidate C: ny_fluid 12, loose tolerances).
FAST_V1 = dict(mesh="structured", nz=256, ny_fluid=8, ny_solid=8, steps_per_cycle=50, cycles=4,
               stop_tol=1e-4, scheme="bdf2", newton="reuse-lu", lu_method="superlu", inner_rtol=1e-2,
               init="theory")


def _numerics(preset_name, **overrides):
    from alefsi.case import Numerics, preset
    if preset_name == "fast v1":
        return Numerics(**{**FAST_V1, **overrides})
    return preset(preset_name, **overrides)


# Axial grading toward inlet/outlet (alefsi.fem.mesh.grade, end cells 1/3 of the middle ones): the
# graded 2x reference agrees with the uniform 4x `finer` run to 3 % (P1) / 5 % (P0) at (1, 2),
# so it is the better reference; GRADED = configurations compared against it.
REFERENCE_GRADED = ("fast", {"nz": 512, "ny_fluid": 24, "ny_solid": 16, "steps_per_cycle": 100,
                             "cycles": 3, "stop_tol": None, "grade_z": 0.5, "coupling_rtol": 1e-6,
                             "inner_rtol": 1e-2})
GRADED = {"fast, grade_z 0.5": ("fast", {"grade_z": 0.5}),
          "fast, grade_z 0.5, grade_y 0.5": ("fast", {"grade_z": 0.5, "grade_y": 0.5})}


def _name(cfg, g, w):
    return f"{cfg.replace(' ', '_')}_g{g:g}_Wo{w:g}"


def _run(cfg, g, w, preset_name, overrides, timed_steps=None, method="time"):
    from alefsi.case import Case
    from alefsi.pipeline import methods
    case = Case.paper(w, g)
    num = _numerics(preset_name, **overrides)
    full_steps = num.n_steps if method == "time" else 0
    if timed_steps is not None:
        num = num.with_(cycles=1, steps_per_cycle=num.steps_per_cycle, stop_tol=None)
    t = time.time()
    if timed_steps is None:
        res = methods.run(method, case, num, quiet=True)
        s = res.summary
        rec = {"full_run": True, "wall_time_s": time.time() - t, "steps": s.get("steps", 0),
               "method": method,
               "rmse": {k: s["rmse"].get(k) for k in RMSE_KEYS}, "Z": list(s["Z"]),
               "P1_sim": list(s["P1_sim"]), "P0_re": list(s["P0_sim_re"]),
               "P0_im": list(s["P0_sim_im"]), "cycle_change_P": s.get("cycle_change_P"),
               "stopped_early": s.get("stopped_early")}
    else:
        from alefsi.timedomain.solver import FSISolver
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
                "cells": s["mesh"]["cells"], "iterations": s.get("iterations"),   # the time domain's; None for the frequency-domain methods
                "factorizations": s.get("factorizations", {})})
    if rec["full_run"] and method == "time":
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
    from alefsi.case import Case
    from alefsi.timedomain.solver import FSISolver
    num = _numerics(preset_name, **overrides).with_(nz=32, ny_fluid=4, ny_solid=3)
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


def cmd_methods():
    """The frequency-domain methods on the bench cases (each warmed on its first case by a first,
    untimed solve of the same case)."""
    for cfg, (p, ov, method) in METHOD_CONFIGS.items():
        for k, (g, w) in enumerate(BENCH_CASES):
            if k == 0:
                _run(cfg, g, w, p, ov, method=method)          # warm: forms compiled, caches
            _run(cfg, g, w, p, ov, method=method)


def _all_configs():
    return {**{k: v[:2] for k, v in LEVERS.items()}, **VARIANTS, **BUDGET, **CANDIDATES,
            "fast": ("fast", {}), "fast v1": ("fast v1", {}), "reference": REFERENCE, "finer": FINER,
            "reference, graded": REFERENCE_GRADED, **GRADED}


def cmd_budget():
    """bench/simulation.py budget [CONFIG ...]: budget configs at gamma = 1, Wo = 2."""
    names = sys.argv[2:] or list(BUDGET)
    for cfg in names:
        p, ov = BUDGET[cfg]
        warm(p, ov)
        _run(cfg, 1.0, 2.0, p, ov)


def cmd_run():
    """bench/simulation.py run CONFIG GAMMA WO: one full run of any named configuration."""
    cfg, g, w = sys.argv[2], float(sys.argv[3]), float(sys.argv[4])
    p, ov = _all_configs()[cfg]
    if cfg == "reference":
        ov = {**ov, **REFERENCE_CASE.get((g, w), {})}
    warm(p, ov)
    _run(cfg, g, w, p, ov)


def _load(cfg, g, w):
    f = RUNS / (_name(cfg, g, w) + ".json")
    return json.loads(f.read_text()) if f.exists() else None


def _diff(a, b):
    """RMS differences of <P>/beta (P1) and of the first harmonic of P (P0) between two runs."""
    P1 = np.sqrt(np.mean((np.array(a["P1_sim"]) - np.array(b["P1_sim"])) ** 2))
    P0 = np.sqrt(np.mean((np.array(a["P0_re"]) - np.array(b["P0_re"])) ** 2
                         + (np.array(a["P0_im"]) - np.array(b["P0_im"])) ** 2))
    return float(P0), float(P1)


def _pct(d, r):
    return f"{d:.2e} ({100 * d / r:.0f} %)"


def _budget_lines():
    """Error budget at (1, 2) against the reference and the finer run; candidates on the bench cases."""
    out = []
    ref, fin, fast = _load("reference", 1.0, 2.0), _load("finer", 1.0, 2.0), _load("fast v1", 1.0, 2.0)
    if ref is None or fast is None:
        return out
    out += ["", "## Error budget, gamma = 1, Wo = 2", "",
            "Each row: one full run.  d_ref / d_finer = RMS difference from the reference / from the "
            "finer run, in brackets as % of that run's own FEM-vs-theory rmse_P (for P0) or rmse_P1 "
            "(for P1).  effect = RMS change from `fast v1` (the preset before the change; what 2x or 4x refinement of that one direction "
            f"moves).  finer = `{FINER[0]}` with {FINER[1]}.", "",
            "| config | nz | ny f+s | steps/cycle | cells | steps | wall s | rmse_P | rmse_P1 | effect P0 "
            "| effect P1 | d_ref P0 | d_ref P1 | d_finer P0 | d_finer P1 |", "|" + "---|" * 15]
    cfgs = ["fast v1", "fast", *BUDGET, "fast, 2x mesh", *CANDIDATES, "reference", "finer"]
    for cfg in dict.fromkeys(cfgs):
        r = _load(cfg, 1.0, 2.0)
        if r is None:
            continue
        n = r["numerics"]
        e0, e1 = _diff(r, fast)
        cells = []
        for other in (ref, fin):
            if other is None or other is r or cfg in ("reference", "finer") and other["config"] == cfg:
                cells += ["-", "-"]
                continue
            d0, d1 = _diff(r, other)
            cells += [_pct(d0, other["rmse"]["rmse_P"]), _pct(d1, other["rmse"]["rmse_P1"])]
        out.append(f"| {cfg} | {n['nz']} | {n['ny_fluid']}+{n['ny_solid']} | {n['steps_per_cycle']} "
                   f"| {r['cells']} | {r['steps']} | {r['wall_time_s']:.1f} | {r['rmse']['rmse_P']:.4f} "
                   f"| {r['rmse']['rmse_P1']:.4f} | {e0:.2e} | {e1:.2e} | " + " | ".join(cells) + " |")
    if CANDIDATES:
        out += ["", "## Candidate `fast` presets on the 3 bench cases", "",
                "| config | overrides | gamma | Wo | cells | steps | wall s | rmse_P | rmse_P1 | d_ref P0 "
                "| d_ref P1 | d_finer P0 | d_finer P1 |", "|" + "---|" * 13]
        for cfg in ["fast v1", "fast", *CANDIDATES]:
            ov = CANDIDATES.get(cfg, ("fast", {}))[1]
            for g, w in BENCH_CASES:
                r, rf = _load(cfg, g, w), _load("reference", g, w)
                if r is None or rf is None:
                    continue
                d0, d1 = _diff(r, rf)
                f = _load("finer", g, w)
                fd = ["-", "-"] if f is None else [_pct(x, f["rmse"][k]) for x, k in
                                                   zip(_diff(r, f), ("rmse_P", "rmse_P1"))]
                out.append(f"| {cfg} | {ov} | {g:g} | {w:g} | {r['cells']} | {r['steps']} "
                           f"| {r['wall_time_s']:.1f} | {r['rmse']['rmse_P']:.4f} | {r['rmse']['rmse_P1']:.4f} "
                           f"| {_pct(d0, rf['rmse']['rmse_P'])} | {_pct(d1, rf['rmse']['rmse_P1'])} | "
                           + " | ".join(fd) + " |")
    return out


def _graded_lines():
    """Differences from the graded 2x reference on the bench cases."""
    out = ["", "## Against the graded reference (nz 512 graded toward the ends, ny 24 + 16, 100 steps/cycle)", "",
           f"`reference, graded` = `{REFERENCE_GRADED[0]}` with {REFERENCE_GRADED[1]}.  % of its own "
           "FEM-vs-theory rmse_P1 (P1) and rmse_P (P0).", "",
           "| config | gamma | Wo | cells | steps | wall s | rmse_P | rmse_P1 | d P0 | d P1 |",
           "|---|---|---|---|---|---|---|---|---|---|"]
    n = 0
    for g, w in BENCH_CASES:
        ref = _load("reference, graded", g, w)
        if ref is None:
            continue
        for cfg in ["fast v1", RECOMMENDED, "fast", *GRADED, "reference", "finer"]:
            r = _load(cfg, g, w)
            if r is None:
                continue
            d0, d1 = _diff(r, ref)
            n += 1
            out.append(f"| {cfg} | {g:g} | {w:g} | {r['cells']} | {r['steps']} | {r['wall_time_s']:.1f} "
                       f"| {r['rmse']['rmse_P']:.4f} | {r['rmse']['rmse_P1']:.4f} "
                       f"| {_pct(d0, ref['rmse']['rmse_P'])} | {_pct(d1, ref['rmse']['rmse_P1'])} |")
        out.append(f"| reference, graded | {g:g} | {w:g} | {ref['cells']} | {ref['steps']} "
                   f"| {ref['wall_time_s']:.1f} | {ref['rmse']['rmse_P']:.4f} | {ref['rmse']['rmse_P1']:.4f} | - | - |")
    return out if n else []


def cmd_report():
    lines = ["# ALE-FSI simulation benchmark (issue 4)", "",
             "Machine: 2 cores, one run at a time, form cache warm.  `faithful` = preset `coarse` "
             "(BE, 100 steps/cycle, 4 cycles, dolfin Newton re-factorising every iteration); its time "
             "and the lever-alone times are MEASURED PER STEP over the first 20 steps and EXTRAPOLATED "
             "to the full run (marked *).  `fast` = the current preset `fast` (= candidate C below with grade_z 0.5), `fast v1` = "
             "the preset before (8,192 cells, inner_rtol 1e-2, coupling_rtol 1e-6), full runs.  Reference = "
             f"`{REFERENCE[0]}` with {REFERENCE[1]} (2x mesh in each direction, 2x steps); "
             f"per case: {REFERENCE_CASE}.", "",
             "| config | gamma | Wo | cells | steps | wall s | s/step | speed-up | coupling | newton fs+mesh "
             "| LU fact. | rmse_P | rmse_UY0 | rmse_UZ0 | rmse_P1 | UY0 int | UZ0 int | d_ref P0 | d_ref P1 "
             "| ref-vs-theory P / P1 |",
             "|" + "---|" * 20]
    for g, w in BENCH_CASES:
        ref = _load("reference", g, w)
        faith = _load("faithful", g, w)
        for cfg in ["faithful", "bdf2 only", "reuse-lu only", "coarser mesh only", *VARIANTS, "fast v1",
                    "fast", "reference"]:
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
            else:
                dref = "- | -"
            refth = f"{ref['rmse']['rmse_P']:.4f} / {ref['rmse']['rmse_P1']:.4f}" if ref else "-"
            fact = r["factorizations"] or "every iteration"
            lines.append(f"| {cfg} | {g:g} | {w:g} | {r['cells']} | {r['steps']} | {r['wall_time_s']:.1f}{star} "
                         f"| {r['per_step_s']:.3f} | {sp:.1f} | {it['coupling_total']} | "
                         f"{it['newton_fs_total']}+{it['newton_mesh_total']} | {fact} | {rms} | {dref} | {refth} |")
    lines += ["", "d_ref: RMS over Z of the difference from the reference (P0: complex first harmonic of "
              "P/p0; P1: <P>/(beta p0))."]
    lines += _budget_lines()
    lines += _graded_lines()
    lines += _methods_lines()
    lines += ["", "## Acceptance: the 12 paper cases, preset `fast`", "",
              "stop_tol column: the value the run was made with (older records used 3e-4; the preset "
              "now has 1e-4).", "",
              "| gamma | Wo | stop_tol | wall s | steps | rmse_P | rmse_P1 | <= 30 s | rmse_P <= 0.015 |",
              "|---|---|---|---|---|---|---|---|---|"]
    for g, w in ALL_CASES:
        r = _load("fast", g, w)
        if r is None:
            lines.append(f"| {g:g} | {w:g} | | not run | | | | | |")
            continue
        ok_t = "yes" if r["wall_time_s"] <= 30 else "NO"
        ok_p = "yes" if r["rmse"]["rmse_P"] <= 0.015 else "NO"
        lines.append(f"| {g:g} | {w:g} | {r['numerics']['stop_tol']:g} | {r['wall_time_s']:.1f} | {r['steps']} | {r['rmse']['rmse_P']:.4f} "
                     f"| {r['rmse']['rmse_P1']:.4f} | {ok_t} | {ok_p} |")
    for cand in ACCEPT_CANDIDATES:
        lines += ["", f"## Acceptance of the candidate `{cand}` "
                  f"(`fast` with {CANDIDATES[cand][1]}), the 12 paper cases", "",
                  "| gamma | Wo | wall s | steps | cells | rmse_P | rmse_P1 | <= 30 s | rmse_P <= 0.015 |",
                  "|---|---|---|---|---|---|---|---|---|"]
        for g, w in ALL_CASES:
            r = _load(cand, g, w)
            if r is None:
                lines.append(f"| {g:g} | {w:g} | not run | | | | | | |")
                continue
            lines.append(f"| {g:g} | {w:g} | {r['wall_time_s']:.1f} | {r['steps']} | {r['cells']} "
                         f"| {r['rmse']['rmse_P']:.4f} | {r['rmse']['rmse_P1']:.4f} "
                         f"| {'yes' if r['wall_time_s'] <= 30 else 'NO'} "
                         f"| {'yes' if r['rmse']['rmse_P'] <= 0.015 else 'NO'} |")
    text = "\n".join(lines) + "\n"
    out = ROOT / "bench" / "results" / "simulation.md"
    out.write_text(text)
    print(text)
    _plot_error_vs_time()

def _methods_lines():
    """Every method against the one time-domain reference (the chart's numbers)."""
    lines = ["", "## Every method against one reference (`bench/simulation.py methods`)", "",
             "Wall time of the run in one process (mesh, forms, solve, reductions; warm form cache; "
             "the frequency-domain methods have no time steps) and d_ref as % of the reference's "
             "FEM-vs-theory RMSE (the reference is the time domain: its own time error is in the "
             "difference).", "",
             "| method / config | gamma | Wo | cells | wall s | d_ref P1 % | d_ref P0 % |",
             "|---|---|---|---|---|---|---|"]
    for cfg, g, w, r, e0, e1 in _vs_reference(["fast", "fast v1", *METHOD_CONFIGS]):
        lines.append(f"| {cfg} | {g:g} | {w:g} | {r['cells']} | {r['wall_time_s']:.1f} | "
                     f"{100 * e1:.1f} | {100 * e0:.1f} |")
    return lines


def _vs_reference(configs):
    """(cfg, gamma, Wo, record, d_ref P0 / ref rmse_P, d_ref P1 / ref rmse_P1) of every full run of
    `configs` on the bench cases that has a reference."""
    for cfg in configs:
        for g, w in BENCH_CASES:
            r, ref = _load(cfg, g, w), _load("reference", g, w)
            if r is None or ref is None or not r["full_run"]:
                continue
            d0, d1 = _diff(r, ref)
            yield cfg, g, w, r, d0 / ref["rmse"]["rmse_P"], d1 / ref["rmse"]["rmse_P1"]


def _pareto(points):
    """The points no other point beats in both wall time and error, by wall time."""
    front, best = [], float("inf")
    for a, b in sorted(points):
        if b < best:
            front.append((a, b))
            best = b
    return front


def _plot_error_vs_time():
    """bench/results/error_vs_time.png: error vs wall time of every full run with a reference."""
    pts0 = {}
    pts = {}
    configs = dict.fromkeys(["fast v1", "fast", *VARIANTS, *BUDGET, *CANDIDATES, *METHOD_CONFIGS])
    for cfg, g, w, r, e0, e1 in _vs_reference(configs):
        lab = f"({g:g},{w:g})"
        pts.setdefault(cfg, []).append((r["wall_time_s"], e1, lab))
        pts0.setdefault(cfg, []).append((r["wall_time_s"], e0, lab))
    if not pts:
        return
    import matplotlib
    matplotlib.use("Agg")
    import matplotlib.pyplot as plt
    fig, axes = plt.subplots(1, 2, figsize=(12, 5))
    markers = "os^vD<>phx*+"
    for ax, data, what in ((axes[0], pts, "P1 (<P>/beta): d_ref, % of ref. rmse_P1"),
                           (axes[1], pts0, "P0 (1st harmonic): d_ref, % of ref. rmse_P")):
        for i, (cfg, p) in enumerate(data.items()):
            p = sorted(p)
            freq = cfg in METHOD_CONFIGS                      # filled: no time steps
            ax.loglog([a for a, _, _ in p], [100 * b for _, b, _ in p], markers[i % len(markers)],
                      label=cfg, alpha=0.8, mfc=None if freq else "none", ms=6 if freq else 5)
            for a, b, lab in p:
                ax.annotate(lab, (a, 100 * b), fontsize=5)
        for k, case in enumerate(dict.fromkeys(lab for p in data.values() for _, _, lab in p)):
            front = _pareto([(a, b) for p in data.values() for a, b, lab in p if lab == case])
            ax.plot([a for a, _ in front], [100 * b for _, b in front], "-", color="0.5", lw=0.6,
                    zorder=0, label="Pareto front of each case" if k == 0 else None)
        ax.axhline(10, color="k", lw=0.8, ls="--")
        ax.axvline(30, color="k", lw=0.8, ls=":")
        ax.set_xlabel("wall time [s] (2 cores, other core partly busy)")
        ax.set_ylabel(what)
    axes[0].set_title("full runs on the 3 bench cases (filled: no time steps); dashed: 10 % goal, "
                      "dotted: 30 s", fontsize=8)
    axes[1].legend(fontsize=6, loc="upper right")
    fig.tight_layout()
    fig.savefig(ROOT / "bench" / "results" / "error_vs_time.png", dpi=120)


if __name__ == "__main__":
    {"accept": cmd_accept, "levers": cmd_levers, "reference": cmd_reference, "variants": cmd_variants,
     "report": cmd_report, "budget": cmd_budget, "run": cmd_run, "methods": cmd_methods}[sys.argv[1]]()
