"""One case by the perturbation method, written like any run (alefsi.output.writer): the reduced
arrays of a time-domain run (first harmonic + mean, reconstructed on the cycle's steps_per_cycle
phases), summary.json (provenance, SI units, RMSEs), series.npz, snapshot_T0.npz, run.json, run.log.
"""
from __future__ import annotations

import time

import numpy as np

from alefsi.config.case import Case
from alefsi.config.numerics import Numerics
from alefsi.config.presets import preset
from alefsi.fem.sampling import line_average_operator
from alefsi.fem.snapshot import vertex_fields
from alefsi.output.results import reduce_series
from alefsi.output.rundir import refuse_to_overwrite
from alefsi.output.writer import RunWriter

from .solver import AMPLITUDE, N_PHASES, Perturbation, PerturbationSolver

__all__ = ["simulate_perturbation"]

NOTE = ("order-beta solution: first harmonic and cycle mean (no second harmonic); the series and the "
        "T = 0 values are their sum on the cycle's phases")


def simulate_perturbation(case: Case, numerics: Numerics = None, out=None, quiet: bool = False,
                          compare: bool = True, solver: PerturbationSolver = None,
                          theory: str = "paper", overwrite: bool = False, comm=None):
    """One case by the perturbation method -> alefsi.output.results.RunResult (module docstring).
    `solver`: a PerturbationSolver of the same mesh to reuse (sweeps); out: the run folder (None
    writes nothing; a finished run there is replaced only with overwrite=True)."""
    num = preset("fast") if numerics is None else numerics
    if out is not None:
        refuse_to_overwrite(out, overwrite)
    with RunWriter(out, case, num, "perturbation", quiet=quiet, compare=compare,
                   theory=theory) as writer:
        writer.start()
        return _run(case, num, solver, writer, comm)


def _series(solver: PerturbationSolver, pert: Perturbation, case, times) -> dict:
    """The reduced series on the phases `times`: first harmonic + mean, sampled."""
    smp = solver.sampler
    s1r, s1i, s2 = (smp.reduced(x, x, case) for x in (pert.w1.real, pert.w1.imag, pert.w2))
    ph = np.exp(1j * times)
    series = {}
    for k in s2:
        first = np.outer(ph, s1r[k] + 1j * s1i[k]) if np.ndim(s2[k]) else ph * (s1r[k] + 1j * s1i[k])
        series[k] = np.real(first) + s2[k]
    return series


def _spatial_mean(solver: PerturbationSolver, pert: Perturbation, case, P1_sim) -> np.ndarray:
    """<P>/beta at fixed SPATIAL points: the reference-point mean minus <uhat . grad p>."""
    corr, DG = solver.spatial_correction(pert.w1)
    if not hasattr(solver, "dg_average"):
        tol = 1e-9 * case.length
        zs = np.clip(solver.sampler.Z * case.length, tol, case.length - tol)
        solver.dg_average = line_average_operator(DG, DG.dim(), zs, 0.0, case.h0)
    return P1_sim - (solver.dg_average @ corr.vector().get_local()) / (case.p0 * case.beta)


def _snapshot(solver: PerturbationSolver, pert: Perturbation, t) -> dict:
    """Vertex fields at T = 0 (first order + mean), as the time-domain snapshot_T0.npz."""
    import dolfin
    f = dolfin.Function(solver.M)
    f.vector().set_local(pert.w1.real + pert.w2)
    f.vector().apply("insert")
    v, p, u = f.split(deepcopy=True)[:3]          # (the mixed solid's p_s last)
    snap = vertex_fields(solver.cm, v, u, solver.par, p=p)
    snap["t"] = np.array(t)
    return snap


def _run(case, num, solver, writer, comm=None):
    t0 = time.perf_counter()
    if solver is None:
        solver = PerturbationSolver(case, num, comm=comm)
    else:
        solver.set_case(case)
    t_setup = time.perf_counter() - t0
    pert = solver.solve()
    spc = num.steps_per_cycle
    times = num.dt * np.arange(1, spc + 1)
    series = _series(solver, pert, case, times)
    result = reduce_series(series, times, solver.sampler.Z, spc, case.beta)
    P1_spatial = _spatial_mean(solver, pert, case, result.P1_sim)
    wall = time.perf_counter() - t0
    mesh = {"cells": solver.cm.mesh.num_cells(), "dofs": solver.M.dim(),
            "vertices": solver.cm.mesh.num_vertices()}
    extras = {"timings": pert.timings, "phases_of_the_mean": N_PHASES, "amplitude_s": AMPLITUDE,
              "tau_M_dt": num.stab_dt, "control": case.control,
              "inlet_pressure": {"amplitude_over_p_c": [pert.p_in[0].real / case.p0,
                                                        pert.p_in[0].imag / case.p0],
                                 "mean_over_beta_p_c": pert.p_in[1] / (case.p0 * case.beta)},
              "P1_spatial_sim": P1_spatial, "note": NOTE}
    part = solver.backflow_part(pert)
    backflow_P1 = None if part is None else solver.sampler.reduced(part, part, case)["P"] / case.beta
    writer.summary(result, mesh=mesh, steps=0, wall_time_s=wall, setup_time_s=t_setup, extras=extras,
                   backflow_P1=backflow_P1)
    writer.finish(result, series={"Z": solver.sampler.Z, "times": times, **series},
                  snapshot=lambda: _snapshot(solver, pert, times[-1]))
    writer.log(f"[alefsi] perturbation: {mesh['cells']} cells, {wall:.2f} s")
    return result
