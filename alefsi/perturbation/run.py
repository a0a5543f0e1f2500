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
from alefsi.fem.monolithic import MonolithicProblem
from alefsi.output.results import reduce_series
from alefsi.output.summary import inlet_pressure
from alefsi.output.writer import RunWriter

from .solver import AMPLITUDE, N_PHASES, Perturbation, PerturbationSolver

__all__ = ["simulate_perturbation", "periodic_state"]

NOTE = ("order-beta solution: first harmonic and cycle mean (no second harmonic); the series and the "
        "T = 0 values are their sum on the cycle's phases")


def simulate_perturbation(case: Case, numerics: Numerics = None, out=None, quiet: bool = False,
                          compare: bool = True, problem: MonolithicProblem = None,
                          theory: str = "paper", overwrite: bool = False, comm=None):
    """One case by the perturbation method -> alefsi.output.results.RunResult (module docstring).
    `problem`: a MonolithicProblem of the same mesh to reuse (sweeps); out: the run folder (None
    writes nothing; a finished run there is replaced only with overwrite=True)."""
    num = preset("fast") if numerics is None else numerics
    with RunWriter(out, case, num, "perturbation", quiet=quiet, compare=compare,
                   theory=theory, overwrite=overwrite) as writer:
        writer.start()
        return _run(case, num, problem, writer, comm)


def _series(pb: MonolithicProblem, pert: Perturbation, case, times) -> dict:
    """The reduced series on the phases `times`: first harmonic + mean, sampled."""
    smp = pb.sampler
    s1r, s1i, s2 = (smp.reduced(x, x, case) for x in (pert.w1.real, pert.w1.imag, pert.w2))
    ph = np.exp(1j * times)
    series = {}
    for k in s2:
        first = np.outer(ph, s1r[k] + 1j * s1i[k]) if np.ndim(s2[k]) else ph * (s1r[k] + 1j * s1i[k])
        series[k] = np.real(first) + s2[k]
    return series


def _run(case, num, pb, writer, comm=None):
    t0 = time.perf_counter()
    pb = MonolithicProblem(case, num, comm=comm) if pb is None else pb.for_case(case)
    solver = PerturbationSolver(pb)
    t_setup = time.perf_counter() - t0
    pert = solver.solve()
    spc = num.steps_per_cycle
    times = num.dt * np.arange(1, spc + 1)
    series = _series(pb, pert, case, times)
    result = reduce_series(series, times, pb.Z, spc, case.beta)
    # <P>/beta at fixed SPATIAL points: the reference-point mean minus <uhat . grad p>
    P1_spatial = result.P1_sim - pb.spatial_correction(pert.w1) / (case.p0 * case.beta)
    wall = time.perf_counter() - t0
    mesh = pb.sizes()
    extras = {"timings": pert.timings, "phases_of_the_mean": N_PHASES, "amplitude_s": AMPLITUDE,
              "tau_M_dt": num.stab_dt, "control": case.control,
              "inlet_pressure": inlet_pressure(case, *pert.p_in),
              "P1_spatial_sim": P1_spatial, "note": NOTE}
    part = solver.backflow_part(pert)
    backflow_P1 = None
    if part is not None:          # the mean the outlet backflow term drives (exact: a linear solve)
        smp = pb.sample(part)
        backflow_P1 = smp["P"] / case.beta
        extras["backflow_part"] = {"P1_sim": backflow_P1, "Q1_in_sim": float(smp["Q_in"]) / case.beta,
                                   "note": "the part of <P>/beta and <Q>/beta the outlet backflow "
                                           "term drives; the model's answer is the total minus it"}
    else:
        extras["backflow_part"] = None
    writer.summary(result, mesh=mesh, steps=0, wall_time_s=wall, setup_time_s=t_setup, extras=extras,
                   backflow_P1=backflow_P1)
    writer.write_periodic_fields(lambda T: np.real(pert.w1 * np.exp(1j * T)) + pert.w2, pert.w2,
                                 pb.deformed_fields)
    writer.finish(result, series={"Z": pb.Z, "times": times, **series},
                  snapshot=lambda: pb.snapshot(pert.w1.real + pert.w2, times[-1]))
    writer.log(f"[alefsi] perturbation: {mesh['cells']} cells, {wall:.2f} s")
    return result


def periodic_state(case: Case, numerics: Numerics, channel) -> tuple:
    """The perturbation FEM's state at T = 0, Re[w1] + <w2>, as a dof vector of the monolithic layout
    on `channel` (a time-domain run's initial state, init="perturbation") and what was done."""
    sol = PerturbationSolver(MonolithicProblem(case, numerics, channel=channel)).solve()
    return np.real(sol.w1) + sol.w2, {"init": "perturbation"}
