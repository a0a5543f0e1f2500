"""Paper vs published-script theory variants on the paper's 12 simulated cases (prints markdown tables).

    PYTHONPATH=. .venv/bin/python bench/theory_variants.py [--nz 201]

Cases: gamma in {0.5, 0.75, 1, 1.5} x Wo in {1, 2, 3}, theta and vartheta from
theory.params.paper_foundation(gamma) (the paper's geometry, eps_f = eps_s = h0/l), nu = 0.45.
Table 1: both variants evaluated exactly (method='exact', quadrature='exact', nz stations on [0, 1]);
RMS differences are over those stations (|.| of the complex difference for P0a).
Table 2: the published script's theory (variant='published-script', method='bvp',
quadrature='published', 50 stations) against the paper's exact theory and against the exact
evaluation of the published-script variant (the quadrature + BVP part of the difference).
"""
from __future__ import annotations

import argparse


import numpy as np  # noqa: E402

import theory  # noqa: E402
from theory.params import PAPER, Dimensionless, paper_eps, paper_foundation  # noqa: E402

GAMMAS = (0.5, 0.75, 1.0, 1.5)
WOS = (1.0, 2.0, 3.0)
BETA = 0.0034          # the paper's beta; it does not enter any quantity tabulated here


def case(Wo: float, gamma: float) -> Dimensionless:
    """The paper's dimensionless case at nominal (Wo, gamma); theta, vartheta = paper_foundation(gamma)."""
    eps = float(paper_eps(gamma))
    d = Dimensionless(Wo=Wo, gamma=gamma, beta=BETA, nu=PAPER.nu, eps_f=eps, eps_s=eps)
    th, vth = paper_foundation(gamma)
    assert abs(d.theta - th) < 1e-15 and abs(d.vartheta - vth) < 1e-15
    return d


def rms(a) -> float:
    return float(np.sqrt(np.mean(np.abs(a) ** 2)))


def main(argv=None):
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--nz", type=int, default=201, help="stations of the exact evaluation (table 1)")
    args = ap.parse_args(argv)

    rows1, rows2, rows1k = [], [], []
    for g in GAMMAS:
        for Wo in WOS:
            d = case(Wo, g)
            pa = theory.for_case(d, nz=args.nz)
            ps = theory.for_case(d, nz=args.nz, variant="published-script")
            rows1.append((g, Wo, d.theta, d.vartheta, abs(pa["kappa"]), abs(ps["kappa"]),
                          np.max(np.abs(pa["P1"])), np.max(np.abs(ps["P1"])), pa["Q1"], ps["Q1"],
                          rms(pa["P0a"] - ps["P0a"]), rms(pa["P1"] - ps["P1"]),
                          rms(pa["UY1"] - ps["UY1"]), rms(pa["UZ1"] - ps["UZ1"])))
            rows1k.append((g, Wo, abs(ps["kappa"] / pa["kappa"] - 1)))
            sc = theory.for_case(d, method="bvp", variant="published-script", quadrature="published")
            Zs = sc["Z"]
            pa50 = theory.streaming(d.Wo, d.gamma, d.theta, d.vartheta, Z=Zs)
            ps50 = theory.streaming(d.Wo, d.gamma, d.theta, d.vartheta, Z=Zs, variant="published-script")
            rows2.append((g, Wo, pa["Q1"], sc["Q1"], (sc["Q1"] - pa["Q1"]) / pa["Q1"],
                          (sc["Q1"] - ps["Q1"]) / ps["Q1"], rms(sc["P1"] - pa50.P1), rms(sc["P1"] - ps50.P1)))

    print(f"Table 1. Paper vs published-script variant, exact evaluation ({args.nz} stations).\n")
    print("| gamma | Wo | theta | vartheta | abs(kappa) paper | abs(kappa) script | max abs<P1> paper "
          "| max abs<P1> script | <Q1> paper | <Q1> script | RMS dP0a | RMS d<P1> | RMS d<U_Y>/beta "
          "| RMS d<U_Z>/beta |")
    print("|" + "---|" * 14)
    for r in rows1:
        print("| {:.2f} | {:.0f} | {:.5f} | {:.5f} | {:.5f} | {:.5f} | {:.5f} | {:.5f} | {:.5f} | {:.5f} "
              "| {:.2e} | {:.2e} | {:.2e} | {:.2e} |".format(*r))
    print("\nTable 2. The published script's theory (published-script, bvp, 50-station trapezoid) "
          "against the exact evaluations.\n")
    print("| gamma | Wo | <Q1> paper exact | <Q1> script theory | rel. diff. vs paper | rel. diff. vs "
          "script variant exact | RMS d<P1> vs paper | RMS d<P1> vs script variant exact |")
    print("|" + "---|" * 8)
    for r in rows2:
        print("| {:.2f} | {:.0f} | {:.5f} | {:.5f} | {:+.2e} | {:+.2e} | {:.2e} | {:.2e} |".format(*r))
    a = np.array(rows1)
    print(f"\nrange |kappa| script/paper - 1: {np.min(a[:, 5] / a[:, 4] - 1):+.4f} .. "
          f"{np.max(a[:, 5] / a[:, 4] - 1):+.4f};  <Q1> script/paper - 1: "
          f"{np.min(a[:, 9] / a[:, 8] - 1):+.4f} .. {np.max(a[:, 9] / a[:, 8] - 1):+.4f};  max|<P1>| "
          f"script/paper - 1: {np.min(a[:, 7] / a[:, 6] - 1):+.4f} .. {np.max(a[:, 7] / a[:, 6] - 1):+.4f};  "
          f"|kappa_s/kappa_p - 1|: {min(r[-1] for r in rows1k):.4f} .. {max(r[-1] for r in rows1k):.4f}")


if __name__ == "__main__":
    main()
