"""Flow-rate control and a real device in every method (issue 25's "must show"): one table each.

    .venv/bin/python bench/flow_control.py [--out bench/results/flow_control.md] [--skip-time]

A. The glycerol-PDMS device (h0 100 um, b0 200 um, l 10 mm, E 1.5 MPa, nu 0.49, rho 1130, mu 6 mPa s,
   100 Hz, p0 10 kPa) with the default numerics of a device (the `device` preset), through the
   command line with --json: the net flow <q> of each method against the theory's.
B. The same device under flow control (--q0): exit code, "control" in summary.json, the SI block.
C. Harmonic balance vs the perturbation FEM under flow control at beta = 1e-4 (fast mesh).
D. The time domain (200 steps per cycle, 3 cycles, from the harmonic-balance state) vs harmonic
   balance under flow control at beta = 0.03, (gamma, Wo) = (1, 2), fast mesh.
Differences are RMS over Z of <P>/beta and of the first harmonic of P/p0, over their maxima.
"""
from __future__ import annotations

import argparse
import json
import os
import subprocess
import sys
import tempfile
import time
from pathlib import Path

import numpy as np

ROOT = Path(__file__).resolve().parents[1]
ALEFSI = [sys.executable, "-m", "alefsi.cli"]
DEVICE = ("--h0 100e-6 --b0 200e-6 --l 10e-3 --E 1.5e6 --nu 0.49 --rho-f 1130 --mu-f 6e-3 "
          "--omega 628.3185").split()
METHODS = ("perturbation", "harmonic-balance", "time")


def _cli(args: list) -> tuple:
    t0 = time.perf_counter()
    r = subprocess.run([*ALEFSI, *args], capture_output=True, text=True, cwd=ROOT,
                       env=dict(os.environ, PYTHONWARNINGS="ignore"))
    wall = time.perf_counter() - t0
    out = json.loads(r.stdout) if r.returncode == 0 and r.stdout.strip().startswith("{") else {}
    return r.returncode, out, wall, r.stderr.strip().splitlines()[-1:] or [""]


def _rms(a, b) -> tuple:
    a, b = np.asarray(a), np.asarray(b)
    return (float(np.sqrt(np.mean(np.abs(a - b) ** 2)) / np.abs(b).max()),
            float(np.abs(a - b).max() / np.abs(b).max()))


def device_pressure(tmp: Path, methods) -> list:
    code, th, _, err = _cli(["theory", "streaming", *DEVICE, "--p0", "10e3", "--json"])
    if code:
        raise SystemExit(f"theory failed: {err}")
    q_th = th["si"]["Q_mean_uL_min_per_mm"] if "si" in th else th["Q_mean_uL_min_per_mm"]
    rows = []
    for m in methods:
        code, s, wall, err = _cli(["simulate", *DEVICE, "--p0", "10e3", "--method", m, "--json",
                                   "--out", str(tmp / f"p_{m}")])
        q = s["si"]["model"]["Q_mean_uL_min_per_mm"] if code == 0 else float("nan")
        rows.append((m, code, q, q_th, 100 * (q / q_th - 1), wall, err[0][:60] if code else ""))
        print(f"A {m}: exit {code}, <q> {q:.5g} (theory {q_th:.5g}), {wall:.1f} s", file=sys.stderr)
    return rows


def device_flow(tmp: Path, methods, q0: float) -> list:
    rows = []
    for m in methods:
        code, s, wall, err = _cli(["simulate", *DEVICE, "--q0", f"{q0:g}", "--method", m, "--json",
                                   "--out", str(tmp / f"q_{m}")])
        control = json.loads((tmp / f"q_{m}" / "summary.json").read_text()).get("control") \
            if code == 0 else "-"
        si = s.get("si", {}).get("model", {}) if code == 0 else {}
        rows.append((m, code, control, si.get("Q_mean_uL_min_per_mm", float("nan")),
                     si.get("P_amplitude_inlet_Pa", float("nan")), wall))
        print(f"B {m}: exit {code}, control {control}, {wall:.1f} s", file=sys.stderr)
    return rows


def hb_vs_perturbation() -> dict:
    import alefsi
    from alefsi.case import Case, preset
    case = Case.from_dimensionless(2.0, 1.0, beta=1e-4, control="flow")
    pt = alefsi.simulate(case, preset("fast"), method="perturbation", quiet=True, compare=False)
    hb = alefsi.simulate(case, preset("fast"), method="harmonic-balance", quiet=True, compare=False)
    p = lambda r: complex(*r.summary["inlet_pressure"]["amplitude_over_p_c"])
    return {"P1": _rms(hb.P1_sim, pt.P1_sim), "P0": _rms(hb.P0_sim, pt.P0_sim),
            "p_in": abs(p(hb) - p(pt)) / abs(p(pt))}


def time_vs_hb(spc: int = 200) -> dict:
    import alefsi
    from alefsi.case import Case, preset
    case = Case.from_dimensionless(2.0, 1.0, beta=0.03, control="flow")
    t0 = time.perf_counter()
    hb = alefsi.simulate(case, preset("fast", steps_per_cycle=spc), method="harmonic-balance",
                         quiet=True, compare=False)
    t1 = time.perf_counter()
    td = alefsi.simulate(case, preset("fast", steps_per_cycle=spc, cycles=3, init="harmonic-balance"),
                         quiet=True, compare=False)
    t2 = time.perf_counter()
    p = lambda r: complex(*r.summary["inlet_pressure"]["amplitude_over_p_c"])
    return {"P1": _rms(td.P1_sim, hb.P1_sim), "P0": _rms(td.P0_sim, hb.P0_sim),
            "p_in": abs(p(td) - p(hb)) / abs(p(hb)), "hb_s": t1 - t0, "td_s": t2 - t1,
            "q_in": td.summary["Q_in_harmonic"], "steps": td.summary.get("steps")}


def main(argv=None) -> int:
    ap = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    ap.add_argument("--out", default=str(ROOT / "bench/results/flow_control.md"))
    ap.add_argument("--skip-time", action="store_true", help="leave the time domain out of A and B")
    ap.add_argument("--q0", type=float, default=5e-5, help="B's flow amplitude [m^2/s per unit width]")
    a = ap.parse_args(argv)
    methods = METHODS[:2] if a.skip_time else METHODS
    load = open("/proc/loadavg").read().split()[0]
    with tempfile.TemporaryDirectory() as d:
        tmp = Path(d)
        A = device_pressure(tmp, methods)
        B = device_flow(tmp, methods, a.q0)
    C = hb_vs_perturbation()
    D = time_vs_hb()
    L = ["# Flow control and a real device in every method (bench/flow_control.py)", "",
         f"{time.strftime('%Y-%m-%d %H:%M UTC', time.gmtime())}; load average before: {load}; "
         "whole CLI processes for A and B (form cache warm), in-process runs for C and D.", "",
         "## A. The glycerol-PDMS device, default numerics (the `device` preset), p0 = 10 kPa, 100 Hz", "",
         "| method | exit | <q> uL/min per mm | theory | difference % | wall s | note |",
         "|---|---|---|---|---|---|---|"]
    L += [f"| {m} | {c} | {q:.5g} | {t:.5g} | {e:+.2f} | {w:.1f} | {n} |" for m, c, q, t, e, w, n in A]
    L += ["", f"## B. The same device under flow control, --q0 {a.q0:g} m^2/s per unit width", "",
          "| method | exit | summary control | <q> uL/min per mm | inlet pressure amplitude Pa | wall s |",
          "|---|---|---|---|---|---|"]
    L += [f"| {m} | {c} | {k} | {q:.5g} | {p:.5g} | {w:.1f} |" for m, c, k, q, p, w in B]
    L += ["", "## C. Harmonic balance vs the perturbation FEM, flow control, beta = 1e-4, (1, 2), fast mesh",
          "", "| quantity | RMS / max | max / max |", "|---|---|---|",
          f"| <P>/beta | {C['P1'][0]:.2e} | {C['P1'][1]:.2e} |",
          f"| P0 (first harmonic of P/p0) | {C['P0'][0]:.2e} | {C['P0'][1]:.2e} |",
          f"| inlet pressure amplitude (relative) | {C['p_in']:.2e} | |", "",
          "## D. Time domain (200 steps/cycle, 3 cycles from the harmonic-balance state) vs harmonic "
          "balance, flow control, beta = 0.03, (1, 2), fast mesh", "",
          "| quantity | RMS / max | max / max |", "|---|---|---|",
          f"| <P>/beta | {D['P1'][0]:.2e} | {D['P1'][1]:.2e} |",
          f"| P0 | {D['P0'][0]:.2e} | {D['P0'][1]:.2e} |",
          f"| inlet pressure amplitude (relative) | {D['p_in']:.2e} | |", "",
          f"Inflow's first harmonic in the time domain: {D['q_in']} (target 1); harmonic balance "
          f"{D['hb_s']:.0f} s, time domain {D['td_s']:.0f} s ({D['steps']} steps).", ""]
    text = "\n".join(L)
    print(text)
    from alefsi.output.rundir import write_bytes_atomic
    write_bytes_atomic(Path(a.out), text.encode())
    return 0


if __name__ == "__main__":
    sys.exit(main())
