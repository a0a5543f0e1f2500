"""Harmonic balance (issue 19): accuracy, convergence in K, cost, speed, the amplitude table.

    python bench/harmonic_balance.py limit       beta = 1e-4 vs the perturbation FEM (3 cases, K = 1..3)
    python bench/harmonic_balance.py kconv       convergence in K (1..5 vs 7) at beta 0.0034, 0.03, 0.1
    python bench/harmonic_balance.py cost        Newton / Krylov iterations and times vs beta at (1, 2)
    python bench/harmonic_balance.py speed       whole CLI processes side by side: HB and perturbation at
                                                 beta = 0.0034, HB and the time domain `fast` at 0.03,
                                                 and the time domain with 4x steps (the 'closer' check)
    python bench/harmonic_balance.py vs-td       the time domain at 50/100/200/400 steps/cycle, tau_M at
                                                 T/200, from the periodic state: rates toward the HB (long)
    python bench/harmonic_balance.py amplitude   `alefsi figure 15 --jobs 2` on an empty cache, timed
    python bench/harmonic_balance.py report      bench/results/harmonic_balance.md from the records

Case unless stated: (gamma, Wo) = (1, 2), the `fast` mesh.  Raw records: bench/results/harmonic_balance/
(JSON).  Timings are wall and CPU seconds on this 2-core machine; each record carries the load
average before it (what else was running).  The form cache is warmed by an untimed first solve.
"""
from __future__ import annotations

import json
import math
import os
import resource
import shutil
import subprocess
import sys
import tempfile
import time
from pathlib import Path

import numpy as np

ROOT = Path(__file__).resolve().parents[1]
sys.path.insert(0, str(ROOT))
REC = ROOT / "bench" / "results" / "harmonic_balance"
MD = ROOT / "bench" / "results" / "harmonic_balance.md"
CASE = (2.0, 1.0)                                   # (Wo, gamma)


def _save(name, rows):
    REC.mkdir(parents=True, exist_ok=True)
    (REC / f"{name}.json").write_text(json.dumps(rows, indent=1, default=float))
    print(f"-> {REC / (name + '.json')}")


def _load(name):
    f = REC / f"{name}.json"
    return json.loads(f.read_text()) if f.exists() else None


def _hb(case, num, pb, K, **opt):
    from alefsi.harmonic.balance import reduce_periodic, solve_periodic
    t0, c0 = time.perf_counter(), time.process_time()
    st, _ = solve_periodic(case, num, K=K, problem=pb, **opt)
    wall, cpu = time.perf_counter() - t0, time.process_time() - c0
    res, _, _, _, Ph = reduce_periodic(st, pb, num.steps_per_cycle)
    return res, Ph, st.record, wall, cpu


def _problem(case, num, problem=None):
    from alefsi.fem.monolithic import MonolithicProblem
    return MonolithicProblem(case, num) if problem is None else problem.for_case(case)


def cmd_limit():
    from alefsi.case import Case
    from alefsi.config.presets import preset
    from alefsi.perturbation.run import simulate_perturbation
    rows = []
    for Wo, g in ((2.0, 1.0), (1.0, 0.5), (3.0, 1.5)):
        case, num = Case.from_dimensionless(Wo, g, beta=1e-4), preset("fast")
        pb = _problem(case, num)
        pt = simulate_perturbation(case, num, quiet=True, compare=False, problem=pb)
        m = float(np.abs(pt.P1_sim).max())
        for K in (1, 2, 3):
            res, _, rec, wall, cpu = _hb(case, num, pb, K)
            rows.append({"Wo": Wo, "gamma": g, "K": K, "max_P1": m,
                         "dP1_rel": float(np.abs(res.P1_sim - pt.P1_sim).max() / m),
                         "dP0": float(np.abs(res.P0_sim - pt.P0_sim).max()),
                         "newton": rec["newton_iterations"], "krylov": rec["gmres_iterations"],
                         "final_residual_rel": rec["final_residual"] / rec["load_norm"]})
            print(rows[-1], flush=True)
    _save("limit", rows)


def cmd_kconv():
    from alefsi.case import Case
    from alefsi.config.presets import preset
    num, rows, ps = preset("fast"), [], None
    for beta in (0.0034, 0.03, 0.1):
        case = Case.from_dimensionless(*CASE, beta=beta)
        pb = _problem(case, num, ps)
        ps = pb
        out = {}
        for K in (1, 2, 3, 4, 5, 7):
            out[K] = _hb(case, num, pb, K)
        ref, Ph_ref = out[7][0], out[7][1]
        m = float(np.abs(ref.P1_sim).max())
        for K, (res, _, rec, wall, cpu) in out.items():
            rows.append({"beta": beta, "K": K, "K_ref": 7, "max_P1": m,
                         "dP1_rel": float(np.abs(res.P1_sim - ref.P1_sim).max() / m),
                         "dP0": float(np.abs(res.P0_sim - ref.P0_sim).max()),
                         "newton": rec["newton_iterations"], "krylov": rec["gmres_iterations"],
                         "wall_s": wall, "cpu_s": cpu,
                         "P_harmonic_max": [float(np.abs(h).max()) for h in Ph_ref]})
            print({k: v for k, v in rows[-1].items() if k != "P_harmonic_max"}, flush=True)
    _save("kconv", rows)


def cmd_cost():
    from alefsi.case import Case
    from alefsi.config.presets import preset
    from alefsi.harmonic.balance import default_K
    num, rows, ps = preset("fast"), [], None
    betas = (0.001, 0.0034, 0.01, 0.03, 0.05, 0.1, 0.15, 0.2)
    for k, beta in enumerate(betas):
        case = Case.from_dimensionless(*CASE, beta=beta)
        pb = _problem(case, num, ps)
        ps = pb
        if k == 0:
            _hb(case, num, pb, 1)                     # warm (forms, rest operators)
        load = os.getloadavg()[0]
        try:
            res, _, rec, wall, cpu = _hb(case, num, pb, default_K(beta))
        except Exception as exc:                      # say it, go on
            rows.append({"beta": beta, "K": default_K(beta), "failed": str(exc)[:1500], "load": load})
            print(rows[-1], flush=True)
            continue
        rows.append({"beta": beta, "K": rec["K"], "load": load, "wall_s": wall, "cpu_s": cpu,
                     "newton": rec["newton_iterations"], "krylov": rec["gmres_iterations"],
                     "kinds": [s["kinds"] for s in rec["steps"]],
                     "continuation_steps": len(rec["steps"]), "timings": rec["timings"],
                     "rmse_P1": None})
        print({k: v for k, v in rows[-1].items() if k != "timings"}, flush=True)
    _save("cost", rows)


# ------------------------------------------------------------------ whole processes
def _alefsi(*args):
    """(wall s, CPU s of the child, stdout) of one `alefsi ...` process."""
    env = dict(os.environ, PYTHONPATH=str(ROOT))
    before = resource.getrusage(resource.RUSAGE_CHILDREN)
    t0 = time.perf_counter()
    r = subprocess.run([sys.executable, "-m", "alefsi.cli", *map(str, args)], capture_output=True,
                       text=True, env=env)
    wall = time.perf_counter() - t0
    after = resource.getrusage(resource.RUSAGE_CHILDREN)
    if r.returncode not in (0, 2):
        raise SystemExit(f"alefsi {' '.join(map(str, args))} failed:\n{r.stderr[-3000:]}")
    cpu = (after.ru_utime - before.ru_utime) + (after.ru_stime - before.ru_stime)
    return wall, cpu, r.stdout


def _rms_run(a, b) -> tuple:
    """RMS differences (<P>/beta, first harmonic) of two run folders."""
    from alefsi.output.rundir import load_run
    x, y = load_run(a), load_run(b)
    d1 = float(np.sqrt(np.mean((x["P1_sim"] - y["P1_sim"]) ** 2)))
    d0 = float(np.sqrt(np.mean((x["P0_sim_re"] - y["P0_sim_re"]) ** 2
                               + (x["P0_sim_im"] - y["P0_sim_im"]) ** 2)))
    return d1, d0


SPEED = {   # name -> alefsi simulate arguments (beyond --Wo 2 --gamma 1 --preset fast --quiet)
    "HB beta=0.0034": ["--method", "harmonic-balance", "--beta", 0.0034],
    "perturbation beta=0.0034": ["--method", "perturbation", "--beta", 0.0034],
    "HB beta=0.03": ["--method", "harmonic-balance", "--beta", 0.03],
    "time fast beta=0.03": ["--beta", 0.03],
    "time 4x steps beta=0.03": ["--beta", 0.03, "--steps-per-cycle", 200, "--stab-steps-per-cycle", 50,
                                "--init", "harmonic-balance", "--cycles", 3],
}


def cmd_speed():
    work = Path(tempfile.mkdtemp(prefix="hb_speed_"))
    base = ["simulate", "--Wo", CASE[0], "--gamma", CASE[1], "--preset", "fast", "--quiet"]
    rows = []
    try:
        for name, extra in SPEED.items():                  # warm every form once (untimed)
            if "4x" not in name:
                _alefsi(*base, *extra, "--out", work / "warm" / name.replace(" ", "_"))
        for rep in (1, 2):
            for name, extra in SPEED.items():
                if "4x" in name and rep == 2:
                    continue
                d = work / f"{name.replace(' ', '_')}_{rep}"
                load = os.getloadavg()[0]
                wall, cpu, _ = _alefsi(*base, *extra, "--out", d)
                rows.append({"name": name, "rep": rep, "wall_s": wall, "cpu_s": cpu, "load": load,
                             "dir": str(d)})
                print(rows[-1], flush=True)
        ref = work / "time_4x_steps_beta=0.03_1"
        for r in rows:
            if "0.03" in r["name"] and "4x" not in r["name"]:
                r["rms_dP1_vs_4x"], r["rms_dP0_vs_4x"] = _rms_run(r["dir"], ref)
        _save("speed", rows)
    finally:
        shutil.rmtree(work, ignore_errors=True)


def cmd_vs_td():
    """The time domain at 50/100/200/400 steps/cycle with tau_M fixed at T/200, from the periodic
    state, tight tolerances, run until the cycle change of <P> < 1e-7 p0; the HB (K = 2, 3) with
    tau_M at T/200; RMS differences and observed rates."""
    from alefsi.case import Case
    from alefsi.config.presets import preset
    from alefsi.pipeline import methods
    case = Case.from_dimensionless(*CASE, beta=0.03)
    hb_num = preset("fast", steps_per_cycle=200)
    pb = _problem(case, hb_num)
    hb = {K: _hb(case, hb_num, pb, K)[0] for K in (2, 3)}
    rows = []
    for spc in (50, 100, 200, 400):
        num = preset("fast", steps_per_cycle=spc, stab_steps_per_cycle=200, init="harmonic-balance",
                     cycles=8, stop_tol=1e-7, coupling_rtol=1e-7, inner_rtol=1e-3)
        t0 = time.perf_counter()
        td = methods.run("time", case, num, quiet=True)
        wall = time.perf_counter() - t0
        for K, h in hb.items():
            d1 = h.P1_sim - td.P1_sim
            d0 = h.P0_sim - td.P0_sim
            rows.append({"spc": spc, "K": K, "td_wall_s": wall, "cycles": td.summary.get("cycles_completed"),
                         "rms_dP1": float(np.sqrt(np.mean(d1 ** 2))), "max_dP1": float(np.abs(d1).max()),
                         "rms_dP0": float(np.sqrt(np.mean(np.abs(d0) ** 2))),
                         "max_dP0": float(np.abs(d0).max())})
            print(rows[-1], flush=True)
        _save("vs_td", rows)


def cmd_amplitude():
    """`alefsi figure 15 --jobs 2` on an empty cache: the 72-case table's wall time."""
    work = Path(tempfile.mkdtemp(prefix="hb_amp_"))
    try:
        load = os.getloadavg()[0]
        wall, cpu, out = _alefsi("figure", 15, "--out", work / "fig", "--cache", work / "cache",
                                 "--jobs", 2)
        REC.mkdir(parents=True, exist_ok=True)
        for f in ("fig15.png", "fig15.csv", "fig15_table.md"):
            shutil.copy(work / "fig" / f, REC / f)
        rows = sorted((work / "cache").glob("harmonic_balance_grid_*/sweep.csv"))
        _save("amplitude", {"wall_s": wall, "cpu_s": cpu, "load": load, "grids": len(rows),
                            "stdout": out[-2000:]})
    finally:
        shutil.rmtree(work, ignore_errors=True)


# ------------------------------------------------------------------ the report
def _fmt(x, f=".1e"):
    return "-" if x is None else format(x, f)


def _report_limit(lines):
    rows = _load("limit")
    if not rows:
        return
    lines += ["## beta -> 0 (beta = 1e-4) against the perturbation FEM (same mesh, forms, tau_M)", "",
              "max_Z |d<P>/beta| / max|<P1>| and max_Z |dP0|; goal <= 1e-3.", "",
              "| (gamma, Wo) | K | d<P>/beta | dP0 | Newton | Krylov | final |F|/|b| |",
              "|---|---|---|---|---|---|---|"]
    lines += [f"| ({r['gamma']:g}, {r['Wo']:g}) | {r['K']} | {r['dP1_rel']:.1e} | {r['dP0']:.1e} | "
              f"{r['newton']} | {r['krylov']} | {r['final_residual_rel']:.0e} |" for r in rows]
    lines.append("")


def _report_kconv(lines):
    rows = _load("kconv")
    if not rows:
        return
    lines += ["## Convergence in K (reference K = 7)", "",
              "max_Z |d<P>/beta| / max|<P1>| / max_Z |dP0| against K = 7; the K needed for 1e-4 in both.",
              "", "| beta | " + " | ".join(f"K={k}" for k in (1, 2, 3, 4, 5)) + " | K for 1e-4 |",
              "|---|---|---|---|---|---|---|"]
    for beta in dict.fromkeys(r["beta"] for r in rows):
        rs = {r["K"]: r for r in rows if r["beta"] == beta}
        need = next((k for k in sorted(rs) if rs[k]["dP1_rel"] <= 1e-4 and rs[k]["dP0"] <= 1e-4), None)
        lines.append(f"| {beta:g} | " + " | ".join(
            f"{rs[k]['dP1_rel']:.1e} / {rs[k]['dP0']:.1e}" if k in rs else "-" for k in (1, 2, 3, 4, 5))
            + f" | {need} |")
    lines += ["", "Harmonics of P at the reference (max_Z |P_k|, k = 0..7):", ""]
    for r in rows:
        if r["K"] == 7:
            lines.append(f"- beta {r['beta']:g}: " + ", ".join(f"{x:.1e}" for x in r["P_harmonic_max"]))
    lines.append("")


def _report_cost(lines):
    rows = _load("cost")
    if not rows:
        return
    lines += ["## Cost vs beta ((1, 2), fast mesh, the default K, solve only)", "",
              "Steps: c = chord (Anderson-accelerated, kept factors), k = Newton-Krylov (GMRES, per-phase "
              "Jacobians).", "",
              "| beta | K | steps | Krylov its | wall s | CPU s | load |", "|---|---|---|---|---|---|---|"]
    for r in rows:
        if "failed" in r:
            lines.append(f"| {r['beta']:g} | {r['K']} | FAILED: {r['failed'][:200]} | | | | {r['load']:.1f} |")
            continue
        kinds = ["c" if k == "chord" else "k" for s in r["kinds"] for k in s]      # k: Newton-Krylov
        steps = " + ".join(f"{kinds.count(c)}{c}" for c in "ck" if kinds.count(c))
        lines.append(f"| {r['beta']:g} | {r['K']} | {steps} | {r['krylov']} | {r['wall_s']:.2f} | "
                     f"{r['cpu_s']:.2f} | {r['load']:.1f} |")
    lines.append("")


def _report_speed(lines):
    rows = _load("speed")
    if not rows:
        return
    lines += ["## Whole CLI processes, side by side in one run (warm form cache)", "",
              "`alefsi simulate --Wo 2 --gamma 1 --preset fast --quiet ...`; two repetitions (the "
              "4x-steps reference once).  Differences: RMS over Z against the time domain with 4x "
              "steps (200 steps/cycle, tau_M held at T/50, 3 cycles from the periodic state).", "",
              "| process | rep | wall s | CPU s | load | RMS d<P>/beta vs 4x | RMS dP0 vs 4x |",
              "|---|---|---|---|---|---|---|"]
    for r in rows:
        lines.append(f"| {r['name']} | {r['rep']} | {r['wall_s']:.2f} | {r['cpu_s']:.2f} | "
                     f"{r['load']:.1f} | {_fmt(r.get('rms_dP1_vs_4x'))} | {_fmt(r.get('rms_dP0_vs_4x'))} |")
    by = {}
    for r in rows:
        by.setdefault(r["name"], []).append(r["wall_s"])
    if "HB beta=0.03" in by and "time fast beta=0.03" in by:
        ratio = min(by["HB beta=0.03"]) / min(by["time fast beta=0.03"])
        lines += ["", f"HB / time domain `fast` at beta = 0.03 (best of two): {ratio:.2f} (goal <= 0.25)."]
    if "HB beta=0.0034" in by:
        lines.append(f"HB at beta = 0.0034 (best of two): {min(by['HB beta=0.0034']):.2f} s (goal <= 5 s).")
    lines.append("")


def _report_vs_td(lines):
    rows = _load("vs_td")
    if not rows:
        return
    lines += ["## Against the time domain under time refinement (beta = 0.03, tau_M at T/200)", "",
              "| steps/cycle | TD wall s | K | RMS d<P>/beta (max) | RMS dP0 (max) |", "|---|---|---|---|---|"]
    lines += [f"| {r['spc']} | {r['td_wall_s']:.0f} | {r['K']} | {r['rms_dP1']:.2e} ({r['max_dP1']:.2e}) | "
              f"{r['rms_dP0']:.2e} ({r['max_dP0']:.2e}) |" for r in rows]
    for K in sorted({r["K"] for r in rows}):
        rs = sorted((r for r in rows if r["K"] == K), key=lambda r: r["spc"])
        rate = lambda key: ", ".join(f"{math.log2(a[key] / b[key]):.2f}" for a, b in zip(rs, rs[1:]))  # noqa: E731
        lines.append(f"\nObserved orders, K = {K}: <P>/beta {rate('rms_dP1')}; P0 {rate('rms_dP0')}.")
    lines.append("")


def _report_amplitude(lines):
    r = _load("amplitude")
    if not r:
        return
    lines += ["## The amplitude table (Fig. 15: 12 cases x 6 beta)", "",
              f"`alefsi figure 15 --jobs 2` on an empty cache: {r['wall_s']:.0f} s wall, "
              f"{r['cpu_s']:.0f} s CPU, load {r['load']:.1f} before (goal <= 10 min); "
              f"{r['grids']} grids.  The table (harmonic_balance/fig15_table.md):", ""]
    table = REC / "fig15_table.md"
    if table.exists():
        lines += table.read_text().splitlines()[1:]
    lines.append("")


def cmd_report():
    lines = ["# Harmonic balance (issue 19): measurements", "",
             "`python bench/harmonic_balance.py <section>`; raw records in bench/results/harmonic_balance/.  "
             "Case (gamma, Wo) = (1, 2) on the `fast` mesh unless stated; 2-core machine, load average "
             "per row where timed.", ""]
    for f in (_report_limit, _report_kconv, _report_cost, _report_speed, _report_vs_td, _report_amplitude):
        f(lines)
    MD.write_text("\n".join(lines) + "\n")
    print("\n".join(lines))


if __name__ == "__main__":
    cmds = {"limit": cmd_limit, "kconv": cmd_kconv, "cost": cmd_cost, "speed": cmd_speed,
            "vs-td": cmd_vs_td, "amplitude": cmd_amplitude, "report": cmd_report}
    if len(sys.argv) != 2 or sys.argv[1] not in cmds:
        raise SystemExit(f"usage: python bench/harmonic_balance.py {{{','.join(cmds)}}}")
    cmds[sys.argv[1]]()
