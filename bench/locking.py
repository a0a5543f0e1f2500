"""Volumetric locking of the displacement-only solid and the mixed (u, p_s) solid (issue 25 item 1).

Three parts (each writes its table to bench/results/, docs/solid.md quotes them):

  study     the perturbation method at (gamma, Wo) = (1, 2), eps the paper's, nu = 0.45 ... 0.4999,
            the fast mesh with its solid rows x1, x2, x4 (ny_solid 8, 16, 32), displacement and mixed
            solid: max|U_Y(T=0)| and max|<P>/beta| (what summary.json's UY_T0_sim and P1_sim hold),
            the change per doubling of the solid rows, with the theory's combined foundation model
            beside them; and the `poisson` rule's numbers (Wo = gamma = 1, no backflow term):
            rmse(<P>/beta) / max|<P1>| for both solids.            -> bench/results/locking.md
  device    the paper's device in SI units (G fixed, so only K changes with nu) from nu = 0.45 to the
            incompressible 0.5, mixed solid, perturbation method, fast mesh (solid rows x1, x2):
            max|u_y(T=0)| [um] and max|<p>| [Pa], their change from nu = 0.5 beside the theory's
            Winkler deflection C_W p0 max|Re UY0a| (which vanishes like 1 - 2 nu).
                                                                     -> bench/results/incompressible.md
  methods   every method at nu = 0.4999 (the groups, and the device) and 0.5 (the device) through
            `alefsi simulate` (fast preset; the time domain also with MUMPS): exit code, finite, the
            SI mean pressure and deflection, Newton/LU and harmonic-balance iterations, wall time
            (2 shared cores: timings are noisy).                   -> appended to incompressible.md

    .venv/bin/python bench/locking.py [study|device|methods|all]
"""
from __future__ import annotations

import json
import os
import subprocess
import sys
import tempfile
import time
from pathlib import Path

import numpy as np

ROOT = Path(__file__).resolve().parents[1]
sys.path.insert(0, str(ROOT))
RESULTS = ROOT / "bench" / "results"

NUS = (0.45, 0.47, 0.49, 0.499, 0.4999)
ROWS = (1, 2, 4)
FORMS = ("displacement", "mixed")
DEVICE = dict(h0=45e-6, b0=45e-6, l=1.4504e-3, rho_f=13204.0, mu_f=0.12, omega=17951.94,
              G=0.59e6 / 2.9, p0=7584.3)
DEVICE_FLAGS = ["--h0", "45e-6", "--b0", "45e-6", "--l", "1.4504e-3", "--G", str(0.59e6 / 2.9),
                "--rho-f", "13204", "--mu-f", "0.12", "--omega", "17951.94", "--p0", "7584.3"]


def _perturbation(case, **kw):
    from alefsi.case import preset
    from alefsi.perturbation.run import simulate_perturbation
    t0 = time.perf_counter()
    r = simulate_perturbation(case, preset("fast", **kw), quiet=True)
    return r, time.perf_counter() - t0


def _theory(d):
    import theory
    th = theory.for_case(d)
    return float(np.max(np.abs(np.real(th["UY0a"])))), float(np.max(np.abs(th["P1"]))), th


def study() -> str:
    from alefsi.case import Case
    lines = ["# Locking study: displacement vs mixed solid (perturbation method, fast mesh)", "",
             "(gamma, Wo) = (1, 2), eps_f = eps_s the paper's (0.0310), Case.from_dimensionless (the "
             "groups fixed, G follows nu).  Solid rows x1, x2, x4 = ny_solid 8, 16, 32 (fluid rows 12, "
             "nz 256 graded, as the fast preset).  max|U_Y(T=0)| is summary.json's max|UY_T0_sim| "
             "(first harmonic + mean at T = 0; its maximum sits in the clamped inlet's layer, "
             "Z ~ 0.01-0.03), max|<P>/beta| its max|P1_sim|.  d(x2) = change from x1 to x2, "
             "d(x4) from x2 to x4.  theory: the combined foundation model (eq:UYa0_soln, <P1>).  "
             "`python bench/locking.py study`.", "",
             "| nu | solid | max abs U_Y(T=0) x1 / x2 / x4 | d(x2), d(x4) | max abs <P>/beta x1 / x2 / x4 "
             "| d(x2), d(x4) | theory max abs U_Y(T=0), <P1> |", "|" + "---|" * 7]
    data = {}
    for nu in NUS:
        case = Case.from_dimensionless(2.0, 1.0, nu=nu)
        uy_th, p1_th, _ = _theory(case.groups)
        for form in FORMS:
            uy, p1 = [], []
            for m in ROWS:
                r, wall = _perturbation(case, ny_solid=8 * m, solid_form=form)
                uy.append(float(np.max(np.abs(r.UY_T0))))
                p1.append(float(np.max(np.abs(r.P1_sim))))
                print(f"  nu {nu} {form} x{m}: {uy[-1]:.4f} {p1[-1]:.4f} ({wall:.1f} s)", flush=True)
            data[(nu, form)] = (uy, p1)
            d = lambda a: f"{100 * (a[1] / a[0] - 1):+.2f} %, {100 * (a[2] / a[1] - 1):+.2f} %"
            lines.append(f"| {nu:g} | {form} | {uy[0]:.4f} / {uy[1]:.4f} / {uy[2]:.4f} | {d(uy)} "
                         f"| {p1[0]:.4f} / {p1[1]:.4f} / {p1[2]:.4f} | {d(p1)} "
                         f"| {uy_th:.4f}, {p1_th:.4f} |")
            print(lines[-1], flush=True)
    lines += ["", "The `poisson` rule's numbers (docs/validity.md): Wo = gamma = 1, the paper's eps, no "
              "backflow term, fast mesh (x1): rmse(<P>/beta) against the theory's <P1>, in % of "
              "max|<P1>|, and rmse_P (the primary pressure).", "",
              "| nu | theory max abs <P1> | displacement: rmse_P1 (%), rmse_P | mixed: rmse_P1 (%), "
              "rmse_P |", "|---|---|---|---|"]
    for nu in (0.45, 0.47, 0.48, 0.49, 0.495, 0.499):
        case = Case.from_dimensionless(1.0, 1.0, nu=nu)
        _, p1_th, _ = _theory(case.groups)
        cells = []
        for form in FORMS:
            r, _ = _perturbation(case, solid_form=form, backflow=False)
            rm = r.summary["rmse"]
            cells.append(f"{rm['rmse_P1']:.4f} ({100 * rm['rmse_P1'] / p1_th:.0f} %), "
                         f"{rm['rmse_P']:.4f}")
        lines.append(f"| {nu:g} | {p1_th:.4f} | {cells[0]} | {cells[1]} |")
        print(lines[-1], flush=True)
    text = "\n".join(lines) + "\n"
    (RESULTS / "locking.md").write_text(text)
    return text


def _device_case(nu):
    from alefsi.case import Case
    from theory.params import PhysicalCase
    return Case.from_physical(PhysicalCase(nu=nu, **DEVICE), label=f"device nu={nu:g}")


def device() -> str:
    lines = ["# The incompressible limit of a device (SI units)", "",
             "The paper's device (h0 = b0 = 45 um, l = 1.4504 mm, G = 0.59 MPa/2.9 fixed, water-"
             "glycerol of the paper at Wo = 2, p0 = 7584.3 Pa) as nu -> 1/2: only K changes.  Mixed "
             "solid, perturbation method, fast mesh (solid rows x1 = 8; x2 = 16 in brackets).  "
             "max|u_y(T=0)| and max|<p>| in SI (summary.json's si block: UY_T0_m, P_mean_Pa); "
             "Delta = the change from nu = 0.5; C_W p0 max|Re UY0a|: the theory's deflection, "
             "whose Winkler scale C_W = (1 - 2nu)/(2(1 - nu)) b0/G vanishes at 1/2.  "
             "`python bench/locking.py device`.", "",
             "| nu | 1 - 2 nu | max abs u_y(T=0) [um] x1 (x2) | Delta u_y [um] | max abs <p> [Pa] x1 (x2) "
             "| Delta <p> [Pa] | theory C_W p0 max abs Re UY0a [um] |", "|" + "---|" * 7]
    rows = {}
    for nu in (0.45, 0.49, 0.499, 0.4999, 0.49999, 0.5):
        case = _device_case(nu)
        out = []
        for m in (1, 2):
            r, _ = _perturbation(case, ny_solid=8 * m, solid_form="mixed")
            si = r.summary["si"]
            out.append((np.asarray(si["UY_T0_m"]), np.asarray(si["P_mean_Pa"])))
        rows[nu] = out
        print(f"  nu {nu}: {np.abs(out[0][0]).max():.4g} m, {np.abs(out[0][1]).max():.4g} Pa", flush=True)
    u5, p5 = rows[0.5][0]
    for nu, out in rows.items():
        (u1, p1), (u2, p2) = out
        case = _device_case(nu)
        if case.incompressible:
            th = "(not defined)"
        else:
            uy_th, _, _ = _theory(case.groups)
            th = f"{case.physical.C_W * case.physical.p0 * uy_th * 1e6:.4g}"
        lines.append(f"| {nu:g} | {1 - 2 * nu:.0e} | {np.abs(u1).max() * 1e6:.5g} "
                     f"({np.abs(u2).max() * 1e6:.5g}) | {np.abs(u1 - u5).max() * 1e6:.3g} "
                     f"| {np.abs(p1).max():.5g} ({np.abs(p2).max():.5g}) | {np.abs(p1 - p5).max():.3g} "
                     f"| {th} |")
        print(lines[-1], flush=True)
    text = "\n".join(lines) + "\n"
    (RESULTS / "incompressible.md").write_text(text)
    return text


def _simulate(args, out: Path):
    env = dict(os.environ, ALEFSI_TRACEBACK="1")
    cmd = [sys.executable, "-m", "alefsi.cli", "simulate", *args, "--out", str(out), "--quiet"]
    t0 = time.perf_counter()
    r = subprocess.run(cmd, env=env, capture_output=True, text=True)
    wall = time.perf_counter() - t0
    s = json.loads((out / "summary.json").read_text()) if (out / "summary.json").is_file() else None
    if r.returncode != 0:
        print(r.stderr[-2000:], flush=True)
    return r.returncode, s, wall


def _si_maxima(s) -> tuple:
    """(max|<p>| [Pa], max|u_y(T=0)| [um]) of a summary: its si block, or for a case given by its
    groups the paper's units (Case.si_units: p0 and beta h0 in scaled units times them)."""
    if s["si"] is not None:
        return (float(np.abs(np.asarray(s["si"]["P_mean_Pa"])).max()),
                float(np.abs(np.asarray(s["si"]["UY_T0_m"])).max()) * 1e6)
    from alefsi.case import Case
    case = Case.from_metadata(s["case"])
    units = case.si_units
    p = np.abs(np.asarray(s["P1_sim"])).max() * case.beta * case.p0 * units.stress
    u = np.abs(np.asarray(s["UY_T0_sim"])).max() * case.beta * case.h0 * units.length
    return float(p), float(u) * 1e6


def methods() -> str:
    cases = [("groups nu = 0.4999", ["--Wo", "2", "--gamma", "1", "--nu", "0.4999"]),
             ("device nu = 0.4999", [*DEVICE_FLAGS, "--nu", "0.4999"]),
             ("device nu = 0.5", [*DEVICE_FLAGS, "--nu", "0.5"])]
    runs = [("time", []), ("time (MUMPS)", ["--lu-method", "mumps"]), ("perturbation", []),
            ("harmonic-balance", [])]
    lines = ["", "## Every method at nu = 0.4999 and 0.5 (`alefsi simulate --preset fast`)", "",
             "Exit code, whether every reduced array is finite, the largest mean pressure "
             "<p> and T = 0 deflection in SI (the groups' case: in the paper's units, "
             "Case.si_units), the iterations (time domain: coupling / fluid-structure Newton / LU "
             "factorisations; harmonic balance: harmonics K, Newton / GMRES) and the wall time "
             "(2 cores shared with other work: noisy).  `python bench/locking.py methods`.", "",
             "| case | method | exit | finite | max abs <p> [Pa] | max abs u_y(T=0) [um] | iterations "
             "| verdict | wall [s] |", "|" + "---|" * 9]
    with tempfile.TemporaryDirectory() as tmp:
        for label, cargs in cases:
            for name, extra in runs:
                method = name.split()[0]
                out = Path(tmp) / f"{len(os.listdir(tmp))}"
                code, s, wall = _simulate([*cargs, "--preset", "fast", "--method", method, *extra], out)
                if s is None:
                    lines.append(f"| {label} | {name} | {code} | - | - | - | - | - | {wall:.0f} |")
                    continue
                finite = all(np.all(np.isfinite(np.asarray(s[k], dtype=float)))
                             for k in ("P1_sim", "UY_T0_sim", "UY1_sim", "P0_sim_re"))
                p, u = _si_maxima(s)
                if method == "time":
                    it = s["iterations"]
                    its = (f"{s['steps']} steps: {it['coupling_total']} / {it['newton_fs_total']} / "
                           f"{s.get('factorizations', {}).get('fs', '-')}")
                elif method == "harmonic-balance":
                    c = s["convergence"]
                    its = (f"K = {s['harmonics']}: {c.get('newton_iterations')} / "
                           f"{c.get('gmres_iterations')}")
                else:
                    its = "-"
                lines.append(f"| {label} | {name} | {code} | {finite} | {p:.5g} | {u:.5g} | {its} "
                             f"| {s['validity']['verdict']} | {wall:.0f} |")
                print(lines[-1], flush=True)
    text = "\n".join(lines) + "\n"
    path = RESULTS / "incompressible.md"
    old = path.read_text() if path.is_file() else ""
    head = old.split("\n## Every method")[0].rstrip("\n") + "\n"
    path.write_text(head + text)
    return text


def main():
    what = sys.argv[1] if len(sys.argv) > 1 else "all"
    if what not in ("study", "device", "methods", "all"):
        raise SystemExit(__doc__)
    for name, fn in (("study", study), ("device", device), ("methods", methods)):
        if what in (name, "all"):
            print(fn())


if __name__ == "__main__":
    main()
