"""One case by harmonic balance, written like any run (alefsi.output.writer): the reduced arrays of
the other methods (the trigonometric interpolant of the 2K+1 phases on the cycle's steps_per_cycle
phases), summary.json (provenance, SI units, RMSEs, validity) with the harmonics of the pressure
along Z and the convergence record, series.npz, snapshot_T0.npz, run.json, run.log.
"""
from __future__ import annotations

import time

import numpy as np

from alefsi.config.case import Case
from alefsi.config.numerics import Numerics
from alefsi.config.presets import preset
from alefsi.fem.monolithic import MonolithicProblem
from alefsi.output.rundir import LOG
from alefsi.output.summary import inlet_pressure
from alefsi.output.writer import RunWriter

from .balance import (
    BudgetExceeded,
    HarmonicBalanceError,
    fourier_coefficients,
    reduce_periodic,
    solve_periodic,
    trig_interpolate,
)

__all__ = ["simulate_harmonic_balance", "periodic_state"]


def simulate_harmonic_balance(case: Case, numerics: Numerics = None, out=None, quiet: bool = False,
                              compare: bool = True, problem: MonolithicProblem = None,
                              theory: str = "paper", overwrite: bool = False, comm=None):
    """The periodic state of `case` by harmonic balance (numerics.harmonics harmonics, default by
    beta) -> alefsi.output.results.RunResult with the other methods' reduced arrays.  problem: a
    MonolithicProblem of the same mesh to reuse (sweeps); the solver's options are numerics.hb_*."""
    num = preset("fast") if numerics is None else numerics
    with RunWriter(out, case, num, "harmonic-balance", quiet=quiet, compare=compare,
                   theory=theory, overwrite=overwrite) as writer:
        writer.start()
        return _run(case, num, problem, writer, comm)


def _run(case, num, pb, writer, comm):
    t0 = time.perf_counter()
    pb = MonolithicProblem(case, num, comm=comm) if pb is None else pb.for_case(case)
    t_setup = time.perf_counter() - t0
    try:
        state, pb = solve_periodic(case, num, K=num.harmonics, problem=pb,
                                   progress=writer.progress, **num.hb_options())
    except HarmonicBalanceError as exc:
        _failed(exc, case, num, writer)
        raise
    K, rec = state.K, state.record
    t1 = time.perf_counter()
    result, series, times, _, P_harm = reduce_periodic(state, pb, num.steps_per_cycle)
    wall = time.perf_counter() - t0
    extras = {"harmonics": K, "phases": 2 * K + 1, "tau_M_dt": num.stab_dt, "control": case.control,
              "inlet_pressure": _inlet_pressure(case, state, pb),
              "reduce_time_s": time.perf_counter() - t1, "convergence": rec,
              "P_harmonics_re": P_harm.real, "P_harmonics_im": P_harm.imag,
              "note": (f"harmonic balance, K = {K}: the series and the T = 0 values are the "
                       f"trigonometric interpolant through the {2 * K + 1} phases")}
    writer.summary(result, mesh=pb.sizes(), steps=0, wall_time_s=wall, setup_time_s=t_setup,
                   extras=extras)
    result.P_harmonics = P_harm
    writer.write_periodic_fields(lambda T: trig_interpolate(state.W, np.array([T]))[0],
                                 state.harmonics[0].real, pb.deformed_fields)
    writer.finish(result, series={"Z": pb.Z, "times": times, **series},
                  snapshot=lambda: pb.snapshot(state.W[0], times[-1]))
    writer.log(f"[alefsi] harmonic balance K={K}: {rec['newton_iterations']} Newton, "
               f"{rec['gmres_iterations']} GMRES iterations, {wall:.2f} s")
    return result


SHORT = 800            # characters of a failure's message at most (the history goes to run.log)


def _failed(exc, case, num, writer) -> None:
    """A failed solve: its whole history into run.log, and its message made short: the beta asked
    for and reached (the solver's reason), what to try, where the history is."""
    writer.note(exc.details or f"harmonic balance: residual history [{', '.join(f'{x:.3e}' for x in exc.history)}]")
    K = exc.record.get("K", num.harmonics)
    try_ = [f"more harmonics (--harmonics {K + 1})" if K else "more harmonics (--harmonics)"]
    if isinstance(exc, BudgetExceeded):
        try_.append("a longer budget (--hb-max-time)")
    else:
        try_.append(f"more continuation steps (--hb-max-continuation {2 * max(num.hb_max_continuation, 6)})")
    log = None if writer.path is None else (writer.out / f"{LOG}.unfinished" if writer.staged
                                             else writer.path / LOG)
    where = f"every attempt's history: {log}" if log is not None else "give --out to keep the history"
    tail = f". Try {', '.join(try_)}; {where}"
    room = SHORT - len(tail) - len("alefsi: simulation failed: ")
    reason = exc.reason if len(exc.reason) <= room else exc.reason[:room - 3] + "..."
    exc.retell(reason + tail)


def _inlet_pressure(case, state, pb) -> dict:
    """summary["inlet_pressure"]: p0 cos T under pressure control; under flow control the harmonics
    of the inlet-pressure unknown over the phases (Re[A e^{iT}] + <p_in>)."""
    if case.control != "flow":
        return inlet_pressure(case, case.p0, 0.0)
    c = fourier_coefficients(np.array([pb.inlet_pressure(w) for w in state.W]))
    return inlet_pressure(case, 2 * c[1], c[0].real)


def periodic_state(case: Case, numerics: Numerics, channel) -> tuple:
    """The harmonic-balance state at T = 0 as a dof vector of the monolithic layout on `channel` (a
    time-domain run's initial state, init="harmonic-balance") and what was done."""
    pb = MonolithicProblem(case, numerics, channel=channel)
    state, _ = solve_periodic(case, numerics, K=numerics.harmonics, problem=pb,
                              **numerics.hb_options())
    return state.W[0][:pb.dim], {"init": "harmonic-balance", "harmonics": state.K,
                        "newton_iterations": state.record["newton_iterations"]}
