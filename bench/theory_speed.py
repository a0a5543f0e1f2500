"""Benchmark: <Q1> over a 4 gamma x 1000 Wo sweep, `exact` vs the faithful `bvp` method.

    .venv/bin/python bench/theory_speed.py [--n-wo 1000] [--bvp-sample 24] [--out bench/results/theory.md]

`exact` runs on the full sweep (best of 5 wall-clock repeats).  `bvp` (one solve_bvp per Z quadrature
node, tol 1e-6) is timed on an evenly spaced sample of the same sweep and its time extrapolated per
case to the full sweep (marked as such); the max |difference| is over that sample.
"""
from __future__ import annotations

import argparse
import os
import platform
import time


import numpy as np  # noqa: E402

import theory  # noqa: E402
from theory.params import paper_foundation  # noqa: E402

GAMMAS = np.array([0.5, 0.75, 1.0, 1.5])


def main(argv=None):
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--n-wo", type=int, default=1000)
    ap.add_argument("--wo-max", type=float, default=10.0)
    ap.add_argument("--bvp-sample", type=int, default=24, help="cases of the sweep solved with bvp")
    ap.add_argument("--out", default=os.path.join(os.path.dirname(__file__), "results", "theory.md"))
    args = ap.parse_args(argv)

    Wo = np.linspace(0.1, args.wo_max, args.n_wo)
    W, G = np.meshgrid(Wo, GAMMAS, indexing="ij")
    th, vth = paper_foundation(G)
    n = W.size

    times = []
    for _ in range(5):
        t0 = time.perf_counter()
        ex = theory.streaming(W, G, th, vth, method="exact", Z=[0.0, 1.0])
        times.append(time.perf_counter() - t0)
    t_exact = min(times)

    pick = np.linspace(0, n - 1, args.bvp_sample).round().astype(int)
    Ws, Gs, ths, vths = (a.ravel()[pick] for a in (W, G, th, vth))
    t0 = time.perf_counter()
    bv = theory.streaming(Ws, Gs, ths, vths, method="bvp", Z=[0.0, 1.0])
    t_bvp_sample = time.perf_counter() - t0
    t_bvp = t_bvp_sample / pick.size * n
    ex_s = theory.streaming(Ws, Gs, ths, vths, method="exact", Z=[0.0, 1.0])
    dmax = float(np.max(np.abs(ex_s.Q1 - bv.Q1)))
    ap_ = theory.streaming(W, G, th, vth, method="approx", Z=[0.0, 1.0])
    d_approx = float(np.max(np.abs(ap_.Q1 - ex.Q1)))

    lines = [
        f"# theory benchmark: <Q1> for {len(GAMMAS)} gamma x {args.n_wo} Wo (Wo in [0.1, {args.wo_max:g}],"
        f" gamma in {list(GAMMAS)}, paper geometry theta/vartheta)",
        f"machine: {platform.machine()}, {os.cpu_count()} cores, python {platform.python_version()},"
        f" numpy {np.__version__}",
        "",
        "| method | cases | wall time [s] | per case [ms] | vs exact | max abs diff of <Q1> vs exact |",
        "|---|---|---|---|---|---|",
        f"| exact | {n} | {t_exact:.3f} | {1e3 * t_exact / n:.4f} | 1x | - |",
        f"| bvp (solve_bvp, tol 1e-6) | {n} (extrapolated from {pick.size}) | {t_bvp:.1f} |"
        f" {1e3 * t_bvp / n:.1f} | {t_bvp / t_exact:.0f}x slower | {dmax:.2e} (on the {pick.size} sampled cases) |",
        f"| approx (Appendix A) | {n} | - | - | - | {d_approx:.2e} (approximation error, not numerics) |",
    ]
    text = "\n".join(lines)
    print(text)
    os.makedirs(os.path.dirname(args.out), exist_ok=True)
    with open(args.out, "w") as fh:
        fh.write(text + "\n")
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
