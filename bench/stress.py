"""Stress grid of the ALE-FSI solver (issue 6): where does it converge, recover or fail?

    .venv/bin/python bench/stress.py run [--jobs N] [--only grid|coarse]   # runs missing cases
    .venv/bin/python bench/stress.py report                               # -> bench/results/stress.md

grid:   beta in {0.0034, 0.01, 0.03, 0.05} x Wo in {0.5, 1, 3, 6, 10} x gamma in {0.25, 1, 5}, preset
        `fast` (Case.from_dimensionless: eps = the paper's h0/l at this gamma, nu = 0.45).
refined: the Wo in {6, 10} x gamma in {0.25, 1} corners with 3x the fluid rows (numerics or model?).
coarse: deliberately bad settings on the corners Wo in {1, 10} x gamma in {1, 5} x beta in
        {0.0034, 0.05}: a 32 x (2 + 2) mesh, 8 and 4 steps per cycle, and 4 steps per cycle with at
        most 2 coupling iterations (forces failed steps, i.e. the recovery path).
Each run's record goes to bench/results/stress_runs/<name>.json (a finished run is not redone).
Status: converged (no step failed), recovered (some step needed dt halving; count in `rec`), failed
(the error message is kept).  rmse_P1 = RMSE of <P>/beta against the O(beta) theory: its growth
with beta at fixed (Wo, gamma) is the O(beta^2) effect the theory drops.
"""
from __future__ import annotations

import argparse
import json
import sys
import time
from pathlib import Path

ROOT = Path(__file__).resolve().parents[1]
sys.path.insert(0, str(ROOT))
OUT = ROOT / "bench" / "results" / "stress_runs"
BETAS = (0.0034, 0.01, 0.03, 0.05)
WOS = (0.5, 1.0, 3.0, 6.0, 10.0)
GAMMAS = (0.25, 1.0, 5.0)
COARSE = {
    "mesh 32x(2+2)": {"nz": 32, "ny_fluid": 2, "ny_solid": 2},
    "8 steps/cycle": {"steps_per_cycle": 8},
    "4 steps/cycle": {"steps_per_cycle": 4},
    "4 steps, <=2 coupling": {"steps_per_cycle": 4, "coupling_max_iter": 2},
}
# numerics or model?  the high-Wo corners again with the Stokes layer resolved (3x fluid rows)
REFINED = {"fast, 3x fluid rows, <= 10 cycles": {"ny_fluid": 24, "cycles": 10}}


def cases(only=None):
    out = []
    if only in (None, "grid"):
        out += [("fast", {}, b, w, g) for b in BETAS for w in WOS for g in GAMMAS]
    if only in (None, "coarse"):
        out += [(c, kw, b, w, g) for c, kw in COARSE.items() for b in (0.0034, 0.05)
                for w in (1.0, 10.0) for g in (1.0, 5.0)]
    if only in (None, "refined"):
        out += [(c, kw, 0.0034, w, g) for c, kw in REFINED.items() for w in (6.0, 10.0)
                for g in (0.25, 1.0)]
    return out


def name(cfg, b, w, g):
    c = "".join(ch if ch.isalnum() else "_" for ch in cfg)
    return f"{c}_b{b:g}_Wo{w:g}_g{g:g}"


def run_one(item):
    cfg, kw, b, w, g = item
    import alefsi
    from alefsi.case import Case, preset
    from alefsi.timedomain.solver import SolverError
    case = Case.from_dimensionless(w, g, beta=b, label=f"stress {cfg}")
    num = preset("fast", **kw)
    rec = {"config": cfg, "overrides": kw, "beta": b, "Wo": w, "gamma": g}
    t = time.time()
    try:
        res = alefsi.simulate(case, num, quiet=True)
    except SolverError as exc:
        rec.update(status="failed", wall_s=time.time() - t, error=str(exc)[:600])
    else:
        s = res.summary
        rec.update(status="recovered" if s["recoveries"] else "converged", wall_s=time.time() - t,
                   recoveries=len(s["recoveries"]), cells=s["mesh"]["cells"], steps=s["steps"],
                   stopped_early=s["stopped_early"], cycle_change=s["cycle_change_P"][-1:],
                   coupling_mean=s["iterations"]["coupling_mean"],
                   coupling_max=s["iterations"]["coupling_max"],
                   newton_fs=s["iterations"]["newton_fs_total"],
                   newton_mesh=s["iterations"]["newton_mesh_total"],
                   min_det_F=s["min_det_F"], warnings=s["warnings"],
                   rmse_P=s["rmse"]["rmse_P"], rmse_P1=s["rmse"]["rmse_P1"],
                   P1_max=float(abs(res.P1_sim).max()))
    OUT.mkdir(parents=True, exist_ok=True)
    (OUT / (name(cfg, b, w, g) + ".json")).write_text(json.dumps(rec, indent=1))
    return rec


def cmd_run(args):
    todo = [c for c in cases(args.only) if not (OUT / (name(*c[:1], *c[2:]) + ".json")).exists()]
    print(f"{len(todo)} runs to do", flush=True)
    t0 = time.time()
    if args.jobs > 1:
        import multiprocessing as mp
        with mp.get_context("spawn").Pool(args.jobs) as pool:
            for i, rec in enumerate(pool.imap_unordered(run_one, todo), 1):
                _progress(i, len(todo), rec, t0)
    else:
        for i, item in enumerate(todo, 1):
            _progress(i, len(todo), run_one(item), t0)


def _progress(i, n, rec, t0):
    extra = (f"rmse_P1 {rec['rmse_P1']:.4f} rec {rec['recoveries']}" if rec["status"] != "failed"
             else rec["error"][:120])
    print(f"[{i}/{n}] {rec['config']} beta={rec['beta']:g} Wo={rec['Wo']:g} gamma={rec['gamma']:g}: "
          f"{rec['status']} in {rec['wall_s']:.1f} s; {extra} (total {time.time() - t0:.0f} s)",
          flush=True)


def _load():
    return [json.loads(p.read_text()) for p in sorted(OUT.glob("*.json"))]


def periodic(r) -> bool:
    """Reached the stop criterion (cycle change of <P>/p0 < 1e-4) within its cycles."""
    return bool(r.get("stopped_early")) or bool(r.get("cycle_change") and r["cycle_change"][-1] < 1e-4)


def resolution(r) -> list:
    return [w for w in r.get("warnings", []) if not w.startswith("not periodic")]


def cmd_report(args):
    recs = _load()
    if not recs:
        sys.exit("no stress runs yet: bench/stress.py run")
    key = {(r["config"], r["beta"], r["Wo"], r["gamma"]): r for r in recs}
    lines = ["# Stress grid (issue 6)", "",
             "Machine: 2 cores; produced by `bench/stress.py run` then `report`.  Preset `fast` unless "
             "stated (as of 2026-12-13 morning: 8,192-cell structured mesh, BDF2 50 steps/cycle, kept LU, "
             "<= 4 cycles, stop at 1e-4; the preset has since moved to 12 fluid rows, axial grading and looser "
             "coupling, which changes <P>/beta by ~1e-3).  Wall times were taken with the second core "
             "busy (other benchmarks), so they are ~1.5-2x a quiet machine's.  Status: C = converged, R<k> = recovered (k steps redone with halved steps), "
             "F = failed; the number is rmse(<P>/beta vs the O(beta) theory).  `u` = not periodic "
             "yet after the preset's 4 cycles (cycle change of <P>/p0 >= 1e-4: the streaming value "
             "still carries the start-up transient).  `!` = resolution warnings (the Stokes layer or "
             "the axial pressure length under-resolved, beta > 0.05, too few steps).", ""]
    counts = {}
    for r in recs:
        counts.setdefault(r["config"], {}).setdefault(r["status"], 0)
        counts[r["config"]][r["status"]] += 1
    lines += ["| config | converged | recovered | failed |", "|---|---|---|---|"]
    for c, d in counts.items():
        lines.append(f"| {c} | {d.get('converged', 0)} | {d.get('recovered', 0)} | {d.get('failed', 0)} |")
    lines += ["", "## Grid, preset fast: status, rmse(<P>/beta vs O(beta) theory)", "",
              "eps Wo^2 = eps_f Wo^2 is the reduced Reynolds number of the lubrication theory (eps_f = "
              "h0/l, the paper's value at this gamma): the theory needs it small.", "",
              "| Wo | gamma | eps Wo^2 | " + " | ".join(f"beta={b:g}" for b in BETAS) +
              " | wall s (beta=0.0034) | coupling mean/max | min det F (beta=0.0034 / 0.05) |",
              "|---|---|---|" + "---|" * len(BETAS) + "---|---|---|"]

    def cell(r):
        if r is None:
            return "-"
        if r["status"] == "failed":
            return "F"
        st = "C" if r["status"] == "converged" else f"R{r['recoveries']}"
        return f"{st} {r['rmse_P1']:.4f}{' u' if not periodic(r) else ''}{' !' if resolution(r) else ''}"

    from theory.params import paper_eps
    for w in WOS:
        for g in GAMMAS:
            row = [key.get(("fast", b, w, g)) for b in BETAS]
            re_ = f"{float(paper_eps(g)) * w ** 2:.3g}"
            r0 = row[0]
            cm = (f"{r0['coupling_mean']:.2f}/{r0['coupling_max']}" if r0 and r0["status"] != "failed"
                  else "-")
            dets = [f"{r['min_det_F']:.4f}" if r and r["status"] != "failed" else "-"
                    for r in (row[0], row[-1])]
            lines.append(f"| {w:g} | {g:g} | {re_} | " + " | ".join(cell(r) for r in row) +
                         f" | {r0['wall_s']:.1f} | {cm} | {' / '.join(dets)} |" if r0 else
                         f"| {w:g} | {g:g} | {re_} | " + " | ".join(cell(r) for r in row) + " | - | - | - |")
    lines += ["", "## Other settings: deliberately coarse, and the high-Wo corners refined", "",
              "| config | beta | Wo | gamma | status | steps | coupling mean/max | rmse_P | rmse_P1 | wall s | note |",
              "|---|---|---|---|---|---|---|---|---|---|---|"]
    for (c, b, w, g), r in sorted(key.items()):
        if c == "fast":
            continue
        if r["status"] == "failed":
            lines.append(f"| {c} | {b:g} | {w:g} | {g:g} | failed | - | - | - | - | {r['wall_s']:.1f} | "
                         f"{r['error'][:160]} |")
        else:
            lines.append(f"| {c} | {b:g} | {w:g} | {g:g} | {r['status']} ({r['recoveries']}) | "
                         f"{r['steps']} | {r['coupling_mean']:.2f}/{r['coupling_max']} | "
                         f"{r['rmse_P']:.4f} | {r['rmse_P1']:.4f} | {r['wall_s']:.1f} | "
                         f"{len(r['warnings'])} warnings |")
    warn = sorted({m.split(':')[0] for r in recs for m in r.get("warnings", [])})
    lines += ["", "Warnings seen (first clause): " + "; ".join(warn) if warn else ""]
    text = "\n".join(lines) + "\n"
    path = ROOT / "bench" / "results" / "stress.md"
    path.write_text(text)
    print(text)


def main(argv=None):
    ap = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    sub = ap.add_subparsers(dest="cmd", required=True)
    r = sub.add_parser("run")
    r.add_argument("--jobs", type=int, default=1)
    r.add_argument("--only", choices=["grid", "coarse", "refined"], default=None)
    sub.add_parser("report")
    args = ap.parse_args(argv)
    {"run": cmd_run, "report": cmd_report}[args.cmd](args)


if __name__ == "__main__":
    main()
