"""Sweeps over (Wo, gamma) in one process: `alefsi sweep` (issue 12).

With method="perturbation" one PerturbationSolver per mesh (a mesh per gamma at fixed eps rule and
beta: l = 1/eps_f(gamma)) is built and its compiled forms, factorisation structure and sampling
operators are reused for every Wo; method="time" runs the time-domain model case by case.  Writes
DIR/sweep.csv (one row per case), DIR/sweep_profiles.npz (per case the streaming pressure profile
<P>/beta(Z) at the stations: arrays Wo, gamma, Z, P1 with one row of P1 per case, in the CSV's order)
and the model-validity map DIR/sweep_map.png/.pdf: the RMS difference between the lubrication theory
and the FEM of <P1> and of the first harmonic P0 over (Wo, gamma), the paper's 12 simulated cases
marked.
"""
from __future__ import annotations

import csv
import time
from pathlib import Path

import numpy as np

from alefsi.config.case import Case
from alefsi.config.presets import preset
from alefsi.errors import InputError

from . import methods

__all__ = ["sweep", "write", "COLUMNS"]

COLUMNS = ("Wo", "gamma", "beta", "eps", "cells", "wall_s", "rmse_P0", "rmse_P1", "max_P1_sim",
           "max_P1_theory", "Q1_sim", "Q1_theory")


def _case(Wo, gamma, beta, eps, control="pressure"):
    kw = {} if eps is None else {"eps_f": eps}
    return Case.from_dimensionless(float(Wo), float(gamma), beta=beta, label=f"Wo={Wo:g} gamma={gamma:g}",
                                   control=control, **kw)


def _row(case, result, wall, cells) -> dict:
    s, g = result.summary, case.groups
    th = s["rmse"]["theory"]
    return {"Wo": g.Wo, "gamma": g.gamma, "beta": g.beta, "eps": g.eps_f, "cells": cells,
            "wall_s": wall, "rmse_P0": s["rmse"]["rmse_P0a_harmonic"], "rmse_P1": s["rmse"]["rmse_P1"],
            "max_P1_sim": float(np.max(result.P1_sim)), "max_P1_theory": float(np.max(th["P1"])),
            "Q1_sim": float(s["Q1_in_sim"]), "Q1_theory": float(th["Q1"]),
            "Z_profile": np.asarray(result.Z, dtype=float), "P1_profile": np.asarray(result.P1_sim, dtype=float)}


def _progress(k, n, row, t0) -> str:
    elapsed = time.perf_counter() - t0
    left = elapsed / k * (n - k)
    return (f"[sweep] {k}/{n} ({100 * k // n}%) Wo={row['Wo']:g} gamma={row['gamma']:g}: "
            f"rmse_P1 {row['rmse_P1']:.4f} rmse_P0 {row['rmse_P0']:.4f} ({row['wall_s']:.1f} s); "
            f"elapsed {elapsed:.0f} s, about {left:.0f} s left")


def sweep(Wos, gammas, *, method="perturbation", numerics=None, beta=0.0034, eps=None, out=None,
          log=print, control="pressure", jobs: int = 1) -> list:
    """Every (Wo, gamma) of the grid, gamma outer and Wo inner; rows as dicts (COLUMNS + the profile
    arrays Z_profile, P1_profile).  log(msg) receives one progress line per case (count, percentage,
    elapsed, estimated time left).  jobs > 1 (perturbation method): the gamma values (one mesh
    each) are shared among `jobs` processes; the rows are the serial sweep's, in its order."""
    num = preset("fast") if numerics is None else numerics
    if method not in methods.METHODS:
        raise InputError(f"method must be one of {sorted(methods.METHODS)} (got {method!r})")
    if jobs < 1:
        raise InputError(f"jobs must be >= 1 (got {jobs})")
    gammas = list(dict.fromkeys(float(g) for g in gammas))
    if jobs > 1 and method == "perturbation" and len(gammas) > 1:
        rows = _sweep_parallel(Wos, gammas, num, beta, eps, control, jobs, log)
    else:
        rows = _sweep_serial(Wos, gammas, num, beta, eps, control, method, log)
    if out is not None:
        write(rows, out)
    return rows


def _sweep_group(Wos, j, gamma, num, beta, eps, control, queue) -> int:
    """The j-th gamma (one mesh) in a worker process; every row goes to `queue` as it is done, as
    (its index in the serial sweep's order, row)."""
    rows = _sweep_serial(Wos, [gamma], num, beta, eps, control, "perturbation", lambda m: None,
                         on_row=lambda k, row: queue.put((j * len(Wos) + k, row)))
    return len(rows)


def _sweep_parallel(Wos, gammas, num, beta, eps, control, jobs, log) -> list:
    """The gamma groups on a pool of spawned processes; rows collected from a queue as they finish
    (progress lines in the parent), a worker's failure raised here."""
    import multiprocessing as mp
    import queue as _queue
    from concurrent.futures import ProcessPoolExecutor
    ctx = mp.get_context("spawn")
    n, got, t0 = len(Wos) * len(gammas), [], time.perf_counter()
    with ctx.Manager() as manager, ProcessPoolExecutor(max_workers=min(jobs, len(gammas)),
                                                       mp_context=ctx) as pool:
        q = manager.Queue()
        futs = [pool.submit(_sweep_group, Wos, j, g, num, beta, eps, control, q)
                for j, g in enumerate(gammas)]
        while len(got) < n:
            try:
                got.append(q.get(timeout=0.5))
                log(_progress(len(got), n, got[-1][1], t0))
            except _queue.Empty:
                for f in futs:
                    if f.done() and f.exception() is not None:
                        raise f.exception()
                if all(f.done() for f in futs) and q.empty():
                    raise RuntimeError(f"sweep workers ended after {len(got)} of {n} cases")
    return [row for _, row in sorted(got, key=lambda x: x[0])]


def _sweep_serial(Wos, gammas, num, beta, eps, control, method, log, on_row=None) -> list:
    """The grid in this process (a frequency-domain method builds one solver per mesh and reuses
    it); on_row(k, row) after case k."""
    cases = [(float(w), float(g)) for g in gammas for w in Wos]
    rows, t0 = [], time.perf_counter()
    solver = None
    for k, (Wo, g) in enumerate(cases, 1):
        case = _case(Wo, g, beta, eps, control)
        t = time.perf_counter()
        solver = methods.reusable(method, case, num, solver)    # one per mesh (frequency domain)
        kw = {"solver": solver} if solver is not None else {}
        result = methods.run(method, case, num, quiet=True, **kw)
        cells = result.summary["mesh"]["cells"]
        wall = time.perf_counter() - t
        rows.append(_row(case, result, wall, cells))
        if on_row is not None:
            on_row(k - 1, rows[-1])
        log(_progress(k, len(cases), rows[-1], t0))
    return rows


def write(rows, out) -> list:
    """DIR/sweep.csv, DIR/sweep_profiles.npz (when the rows carry profiles) and the map
    DIR/sweep_map.png, .pdf; returns the paths."""
    out = Path(out)
    out.mkdir(parents=True, exist_ok=True)
    path = out / "sweep.csv"
    with open(path, "w", newline="") as fh:
        w = csv.DictWriter(fh, fieldnames=COLUMNS)
        w.writeheader()
        for r in rows:
            w.writerow({k: (f"{r[k]:.10g}" if isinstance(r[k], float) else r[k]) for k in COLUMNS})
    paths = [path]
    if rows and all("P1_profile" in r for r in rows):
        paths.append(out / "sweep_profiles.npz")
        np.savez(paths[-1], Wo=[r["Wo"] for r in rows], gamma=[r["gamma"] for r in rows],
                 Z=rows[0]["Z_profile"], P1=np.vstack([r["P1_profile"] for r in rows]))
    from alefsi.figures.sweep_map import plot_map  # matplotlib: only when drawn
    return [*paths, *plot_map(rows, out / "sweep_map")]
