"""Verification at large beta (issue 26 item 5): the time domain started from the harmonic-balance
state against harmonic balance, the time-refinement order, the decay of the harmonics.

    .venv/bin/python bench/large_beta.py --beta 0.1,0.2 [--spc 50,100,200] [--cycles 3]
        [--out bench/results/large_beta.md]

At (gamma, Wo) = (1, 2), fast mesh, pressure control: for each beta, harmonic balance (its default
K, or --harmonics) and then the time domain (BDF2, the fast preset) from its state at T = 0 for
--cycles cycles at each steps-per-cycle of --spc; the RMS over Z of the difference of <P>/beta and
of the first harmonic P0 over their maxima, the observed order between successive --spc, |P_k| of
harmonic balance's pressure harmonics (max over Z) relative to |P_1|.  A failed run is a row that
says why; nothing is skipped silently.
"""
from __future__ import annotations

import argparse
import math
import sys
import time
from pathlib import Path

import numpy as np

ROOT = Path(__file__).resolve().parents[1]


def _floats(text: str) -> list:
    return [float(x) for x in text.split(",") if x.strip()]


def _rms(a, b) -> float:
    a, b = np.asarray(a), np.asarray(b)
    return float(np.sqrt(np.mean(np.abs(a - b) ** 2)) / np.abs(b).max())


def one_beta(beta: float, spcs: list, cycles: int, K, mesh_motion: str = "auto") -> dict:
    import alefsi
    from alefsi.case import Case, preset
    from alefsi.errors import NewtonError
    case = Case.from_dimensionless(2.0, 1.0, beta=beta)
    out = {"beta": beta, "runs": [], "mesh_motion": mesh_motion}
    t0 = time.perf_counter()
    try:
        hb = alefsi.simulate(case, preset("fast", harmonics=K), method="harmonic-balance",
                             quiet=True, compare=False)
    except NewtonError as exc:
        out["hb_error"] = str(exc).splitlines()[0][:200]
        return out
    out["hb_s"] = time.perf_counter() - t0
    s = hb.summary
    out["K"] = s["harmonics"]
    A = np.array(s["P_harmonics_re"]) + 1j * np.array(s["P_harmonics_im"])
    amp = np.abs(A).max(axis=-1) if A.ndim > 1 else np.abs(A)
    out["decay"] = [float(a / amp[1]) for a in amp[1:]]
    out["deflection_h0"] = float(beta * np.abs(np.asarray(hb.UY)).max())
    for spc in spcs:
        num = preset("fast", steps_per_cycle=spc, cycles=cycles, init="harmonic-balance",
                     harmonics=out["K"], stab_steps_per_cycle=200, mesh_motion=mesh_motion)
        t1 = time.perf_counter()
        try:
            td = alefsi.simulate(case, num, quiet=True, compare=False)
        except NewtonError as exc:
            out["runs"].append({"spc": spc, "error": str(exc).splitlines()[0][:200]})
            continue
        out["runs"].append({"spc": spc, "wall_s": time.perf_counter() - t1,
                            "P1": _rms(td.P1_sim, hb.P1_sim), "P0": _rms(td.P0_sim, hb.P0_sim),
                            "steps": td.summary.get("steps")})
    return out


def table(results: list, load: str) -> str:
    L = ["# Large beta: the time domain from the harmonic-balance state vs harmonic balance "
         "(bench/large_beta.py)", "",
         f"{time.strftime('%Y-%m-%d %H:%M UTC', time.gmtime())}; (gamma, Wo) = (1, 2), fast mesh, "
         f"pressure control; load average before: {load} (other work on the 2 cores: wall times "
         "are noisy). tau_M's step held at T/200 in every run (--stab-steps-per-cycle 200), so "
         "the runs differ only in their time step. The time domain's mesh motion: "
         f"{results[0].get('mesh_motion', 'auto') if results else 'auto'} (auto: algebraic above beta "
         "0.05; harmonic balance always has the elastic mesh rows).", "",
         "| beta | K | HB s | max deflection / h0 | steps/cycle | RMS <P>/beta | order | RMS P0 | "
         "order | TD s | note |", "|---|---|---|---|---|---|---|---|---|---|---|"]
    for r in results:
        if "hb_error" in r:
            L.append(f"| {r['beta']:g} | - | - | - | - | - | - | - | - | - | harmonic balance "
                     f"failed: {r['hb_error']} |")
            continue
        prev = None
        for run in r["runs"]:
            head = f"| {r['beta']:g} | {r['K']} | {r['hb_s']:.0f} | {r['deflection_h0']:.3g} | {run['spc']} |"
            if "error" in run:
                L.append(head + f" - | - | - | - | - | the time domain failed: {run['error']} |")
                prev = None
                continue
            o = lambda k: ("-" if prev is None or not (prev[k] > 0 and run[k] > 0) else
                           f"{math.log(prev[k] / run[k]) / math.log(run['spc'] / prev['spc']):.2f}")
            L.append(head + f" {run['P1']:.2e} | {o('P1')} | {run['P0']:.2e} | {o('P0')} | "
                     f"{run['wall_s']:.0f} | |")
            prev = run
    L += ["", "Harmonics of harmonic balance's pressure, max over Z of |P_k| / |P_1| (k = 1 ... K):", ""]
    for r in results:
        if "decay" in r:
            L.append(f"- beta {r['beta']:g}, K = {r['K']}: " + ", ".join(f"{d:.2e}" for d in r["decay"]))
    return "\n".join(L) + "\n"


def main(argv=None) -> int:
    ap = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    ap.add_argument("--beta", default="0.1,0.2")
    ap.add_argument("--spc", default="50,100,200")
    ap.add_argument("--cycles", type=int, default=3)
    ap.add_argument("--harmonics", type=int, default=None)
    ap.add_argument("--mesh-motion", default="auto", help="the time domain's (harmonic balance: "
                    "always the elastic mesh rows)")
    ap.add_argument("--out", default=str(ROOT / "bench/results/large_beta.md"))
    a = ap.parse_args(argv)
    load = open("/proc/loadavg").read().split()[0]
    results = []
    for b in _floats(a.beta):
        results.append(one_beta(b, [int(x) for x in _floats(a.spc)], a.cycles, a.harmonics,
                                a.mesh_motion))
        print(table(results, load), file=sys.stderr)
    text = table(results, load)
    print(text)
    from alefsi.output.rundir import write_bytes_atomic
    write_bytes_atomic(Path(a.out), text.encode())
    return 0


if __name__ == "__main__":
    sys.exit(main())
