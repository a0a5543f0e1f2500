"""Harmonic balance at large beta (issue 26 item 5): time, Newton steps and GMRES iterations of the
solve at (gamma, Wo) = (1, 2), the `fast` mesh, beta = 0.1 ... 0.5, in one process (one mesh, the
problem reused across the betas; the form cache warmed by an untimed solve at beta = 0.01).

    python bench/harmonic_balance_large.py run LABEL [--betas 0.1,0.2] [--max-time 240] [--K K]
        solve each beta with a time budget (hb_max_time), append the rows to
        bench/results/harmonic_balance_large/LABEL.json (progress lines on stderr)
    python bench/harmonic_balance_large.py report
        print the table of every label and write bench/results/harmonic_balance_large.md
    python bench/harmonic_balance_large.py diagnose RUN/periodic_state.npz BETA [--K K]
        min det F of that state, and Newton from it rescaled to BETA: the residual by rows

Each row: converged or not, the beta reached by continuation, wall seconds of the solve, Newton
steps (of every attempt, failed ones included), GMRES iterations (all, and per Krylov step), the
factorisations, K, min det F of the mesh map over the phases of the last converged state, and the
load average before the row (what else ran).
"""
from __future__ import annotations

import argparse
import datetime
import json
import os
import sys
import time
from pathlib import Path

ROOT = Path(__file__).resolve().parents[1]
sys.path.insert(0, str(ROOT))
REC = ROOT / "bench" / "results" / "harmonic_balance_large"
MD = ROOT / "bench" / "results" / "harmonic_balance_large.md"
BETAS = (0.1, 0.2, 0.25, 0.3, 0.4, 0.5)
WO, GAMMA = 2.0, 1.0


def _loadavg() -> str:
    return " ".join(open("/proc/loadavg").read().split()[:3])


def _counts(rec: dict) -> dict:
    """Newton steps and GMRES iterations of every attempt (converged steps and failed ones)."""
    attempts = list(rec.get("steps", [])) + list(rec.get("failed_attempts", []))
    newton = sum(len(a["residuals"]) - 1 for a in attempts)
    gm = [g for a in attempts for g in a.get("gmres_iterations", [])]
    krylov = [g for g in gm if g > 0]
    for r in rec.get("K_raised", []):                 # the solves at the smaller K (K from the decay)
        newton += r["newton_iterations"]
        gm.append(r["gmres_iterations"])
    return {"newton": newton, "gmres": sum(gm), "krylov_steps": len(krylov),
            "gmres_per_krylov": (sum(krylov) / len(krylov)) if krylov else 0.0,
            "gmres_max": max(krylov) if krylov else 0, "continuation_steps": len(rec.get("steps", []))}


def run(label: str, betas, max_time: float, K=None) -> None:
    from alefsi.case import Case, preset
    from alefsi.fem.monolithic import MonolithicProblem
    from alefsi.harmonic.balance import HarmonicBalanceError, solve_periodic
    num = preset("fast", hb_max_time=max_time)
    say = lambda line: print(line, file=sys.stderr, flush=True)
    pb = MonolithicProblem(Case.from_dimensionless(WO, GAMMA, beta=0.01), num)
    solve_periodic(pb.case, num, problem=pb)                       # warm the form cache
    REC.mkdir(parents=True, exist_ok=True)
    out = REC / f"{label}.json"
    rows = json.loads(out.read_text()) if out.exists() else []
    for beta in betas:
        case = Case.from_dimensionless(WO, GAMMA, beta=beta)
        pb = pb.for_case(case)
        row = {"label": label, "beta": beta, "loadavg_before": _loadavg(),
               "date": datetime.datetime.utcnow().strftime("%Y-%m-%d %H:%M UTC")}
        t0 = time.perf_counter()
        try:
            st, _ = solve_periodic(case, num, K=K, problem=pb, progress=say, **num.hb_options())
            rec, row["converged"], row["reached"] = st.record, True, beta
            row["min_det_F"] = rec["min_det_F"]
            row["K"] = st.K
        except HarmonicBalanceError as exc:
            rec, row["converged"] = exc.record, False
            steps = exc.record.get("steps", [])
            row["reached"] = (beta * float(exc.record["reached"]) if "reached" in exc.record else
                              max([s["p_amp"] for s in steps], default=0.0) / case.p0 * beta)
            row["error"] = exc.reason[:300]
            state = getattr(exc, "state", None)
            if state is not None:
                row["min_det_F"] = float(min(pb.min_det_F(w) for w in state.W))
                row["K"] = state.K
        row["wall_s"] = time.perf_counter() - t0
        row.update(_counts(rec))
        row["K"] = row.get("K", rec.get("K"))
        row["factorisations"] = rec.get("counts", {}).get("factorisations")
        row["K_path"] = [r["K"] for r in rec.get("K_raised", [])] + [row["K"]]
        row["harmonic_decay"] = rec.get("harmonic_decay")
        row["loadavg_after"] = _loadavg()
        say(f"[bench] {json.dumps(row)}")
        rows.append(row)
        out.write_text(json.dumps(rows, indent=1, default=float))


def _where(pb, x, case, n: int = 5) -> None:
    """The n cells of smallest det F of the state x: det F, their midpoint (z, y) in h0 (y > 1:
    the solid), and the gap h/h0 above the bottom there (the wall's displacement at the top of the
    fluid)."""
    import numpy as np
    pb.min_det_F(x)                                      # builds pb._cells
    dz, Einv = pb._cells
    G = np.stack([Einv @ np.stack([x[d[:, 1]] - x[d[:, 0]], x[d[:, 2]] - x[d[:, 0]]],
                                   axis=1)[:, :, None] for d in dz], axis=1)[..., 0]
    det = np.linalg.det(np.eye(2)[None] + G)
    mesh = pb.cm.mesh
    mid = mesh.coordinates()[mesh.cells()].mean(axis=1) / case.h0
    for c in np.argsort(det)[:n]:
        print(f"  det F {det[c]:.3f} at (z, y) = ({mid[c, 0]:.3f}, {mid[c, 1]:.3f}) h0"
              f"{' (solid)' if mid[c, 1] > 1 else ' (fluid)'}")


def diagnose(state_file: str, beta: float, K=None, max_newton: int = 8) -> None:
    """Why convergence stops above the state in `state_file` (a fast-mesh run's periodic_state.npz):
    min det F of the mesh map over its phases (and where: the cell's Z), then Newton from it
    rescaled to `beta`: after it, the residual of each sub-space (fluid momentum v, continuity p,
    mesh/solid uhat) relative to the load, and min det F of the last iterate."""
    import json as _json

    import numpy as np

    from alefsi.case import Case, preset
    from alefsi.fem.monolithic import MonolithicProblem
    from alefsi.harmonic.balance import HarmonicBalance, HarmonicBalanceError, change_harmonics
    with np.load(state_file, allow_pickle=False) as z:
        W, meta = z["W"], _json.loads(str(z["meta"]))
    case = Case.from_dimensionless(WO, GAMMA, beta=beta)
    num = preset("fast")
    pb = MonolithicProblem(case, num)
    K = K or meta["K"]
    W = change_harmonics(W, K)
    p_file = meta["beta"] / beta * case.p0
    dets = [pb.min_det_F(w) for w in W]
    j = int(np.argmin(dets))
    print(f"state at beta {meta['beta']:.4g} (K = {meta['K']}): min det F over the phases "
          f"{min(dets):.3g} (phase {j} of {len(dets)}, T = {2 * np.pi * j / len(dets):.3f}); per "
          f"phase {', '.join(f'{d:.3f}' for d in dets)}")
    _where(pb, W[j], case)
    subs = {name: np.array(pb.M.sub(i).dofmap().dofs(), dtype=np.int64)
            for i, name in enumerate(("v (momentum)", "p (continuity)", "uhat (mesh, solid)"))}
    hb = HarmonicBalance(pb, K, max_newton=max_newton, progress=print)
    scale = pb.load_norm

    def split(X, p_amp, what):
        F = hb.residual(X, p_amp)
        parts = {k: float(np.sqrt(np.sum(F[:, d] ** 2) / hb.N)) / (scale * p_amp / case.p0)
                 for k, d in subs.items()}
        print(f"{what}: residual of the load by rows: "
              + ", ".join(f"{k} {v:.2e}" for k, v in parts.items())
              + f"; min det F {min(pb.min_det_F(w) for w in X):.3g}")
    W0 = hb.rescale(W, case.p0 / p_file)
    split(W0, case.p0, f"the state rescaled to beta {beta:g}")
    try:
        hb.newton(W0, case.p0, hb.tol * scale)
        print("Newton converged")
    except HarmonicBalanceError as exc:
        print(f"Newton failed: {exc.reason}")
    if getattr(hb, "last_iterate", None) is not None:
        split(hb.last_iterate, case.p0, "the last Newton iterate")


def _fmt(x, f="{:.3g}"):
    return "" if x is None else f.format(x)


def report() -> str:
    lines = ["# Harmonic balance at large beta (issue 26 item 5)", "",
             f"(gamma, Wo) = ({GAMMA:g}, {WO:g}), `fast` mesh (10,240 cells), `python "
             f"bench/harmonic_balance_large.py run LABEL` then `report`. One process per label, the "
             f"problem reused across the betas; the time budget (hb_max_time) stops a solve that "
             f"does not converge. Newton steps and GMRES iterations count every attempt (failed "
             f"continuation steps too). Labels: `before` the solver of issue 19 (with only the "
             f"progress lines and the budget of issue 26 added), `after-a-b` the first large-"
             f"amplitude path (stopped by a bug at beta 0.3), `after` with the forcing term eta_max "
             f"and --hb-raise-k on (K 4 -> 6 at 0.2; the counts of the smaller K not in the row), "
             f"`final` the committed defaults (restart 120, no K raise, a far guess not tried).", "",
             "What else ran: the machine (2 cores) was shared the whole time -- another session's "
             "full test suite and its time-domain runs at large beta, and this session's own tests "
             "and bench/bitwise.py records beside `after` and `final`; the load average before each "
             "row is in the table. Times are upper bounds; compare the Newton and GMRES counts.", ""]
    for f in sorted(REC.glob("*.json"), key=os.path.getmtime):
        rows = json.loads(f.read_text())
        lines += [f"## {f.stem}", "",
                  "| beta | converged | beta reached | K | wall s | Newton steps | continuation steps "
                  "| GMRES its | GMRES per Krylov step (max) | min det F | load avg before | date |",
                  "|---|---|---|---|---|---|---|---|---|---|---|---|"]
        for r in rows:
            lines.append(
                f"| {r['beta']:g} | {'yes' if r['converged'] else 'no'} | {_fmt(r.get('reached'), '{:.4g}')} "
                f"| {' -> '.join(str(k) for k in r.get('K_path') or [r.get('K')])} | {r['wall_s']:.1f} | {r['newton']} | "
                f"{r['continuation_steps']} | {r['gmres']} | {r['gmres_per_krylov']:.1f} "
                f"({r['gmres_max']}) | {_fmt(r.get('min_det_F'))} | {r['loadavg_before']} | "
                f"{r['date']} |")
        fails = [r for r in rows if not r["converged"]]
        if fails:
            lines += [""] + [f"- beta {r['beta']:g}: {r.get('error', '')}" for r in fails]
        lines.append("")
    text = "\n".join(lines)
    MD.write_text(text)
    return text


if __name__ == "__main__":
    ap = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    sub = ap.add_subparsers(dest="cmd", required=True)
    r = sub.add_parser("run")
    r.add_argument("label")
    r.add_argument("--betas", default=",".join(map(str, BETAS)))
    r.add_argument("--max-time", type=float, default=240.0)
    r.add_argument("--K", type=int, default=None)
    sub.add_parser("report")
    d = sub.add_parser("diagnose")
    d.add_argument("state")
    d.add_argument("beta", type=float)
    d.add_argument("--K", type=int, default=None)
    a = ap.parse_args()
    if a.cmd == "run":
        run(a.label, [float(b) for b in a.betas.split(",")], a.max_time, a.K)
    elif a.cmd == "diagnose":
        diagnose(a.state, a.beta, a.K)
    else:
        print(report())
