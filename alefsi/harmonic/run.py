"""One case by harmonic balance, written like any run (alefsi.output.writer): the reduced arrays of
the other methods (the trigonometric interpolant of the 2K+1 phases on the cycle's steps_per_cycle
phases), summary.json (provenance, SI units, RMSEs, validity) with the harmonics of the pressure
along Z and the convergence record, series.npz, snapshot_T0.npz, run.json, run.log.
"""
from __future__ import annotations

import time
from pathlib import Path

import numpy as np

from alefsi.config.case import Case
from alefsi.config.numerics import Numerics
from alefsi.config.presets import preset
from alefsi.fem.health import corner_note
from alefsi.fem.monolithic import MonolithicProblem
from alefsi.errors import InputError
from alefsi.output.rundir import LOG, read_periodic_state, state_mesh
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

INIT_FLAG = "--hb-init-state"


def simulate_harmonic_balance(case: Case, numerics: Numerics = None, out=None, quiet: bool = False,
                              compare: bool = True, problem: MonolithicProblem = None,
                              theory: str = "paper", overwrite: bool = False, comm=None):
    """The periodic state of `case` by harmonic balance (numerics.harmonics harmonics, default by
    beta) -> alefsi.output.results.RunResult with the other methods' reduced arrays.  problem: a
    MonolithicProblem of the same mesh to reuse (sweeps); the solver's options are numerics.hb_*."""
    num = preset("fast") if numerics is None else numerics
    init = _read_init(case, num)                  # a bad --hb-init-state: InputError, nothing written
    with RunWriter(out, case, num, "harmonic-balance", quiet=quiet, compare=compare,
                   theory=theory, overwrite=overwrite) as writer:
        writer.start()
        return _run(case, num, problem, writer, comm, init)


def _read_init(case, num):
    """numerics.hb_init_state read and checked (alefsi.output.rundir.read_periodic_state), or None."""
    if num.hb_init_state is None:
        return None
    return read_periodic_state(num.hb_init_state, case, num, flag=INIT_FLAG)


def _start(init, pb, case) -> tuple:
    """(W, p_amp) of the --hb-init-state file for solve_periodic; InputError if its phases are not
    of this problem's size (flow control: the inlet pressure one more unknown)."""
    if init is None:
        return None
    W, meta = init["W"], init["meta"]
    n = pb.dim + (1 if case.control == "flow" else 0)
    if W.shape[1] != n:
        raise InputError(f"{INIT_FLAG} {init['path']}: its phases have {W.shape[1]} unknowns, "
                         f"this run's {n} (another mesh or space)")
    # the same beta is the same deformation: the amplitude of the file's beta in this case's units
    return W, float(meta["beta"]) / case.beta * _amplitude(case)


def _amplitude(case) -> float:
    """The solver's load amplitude of the case: p0, or q0 under flow control."""
    return float(case.q0) if case.control == "flow" else float(case.p0)


def _state_meta(case, num, writer, state) -> dict:
    """What periodic_state.npz says of its phases (alefsi.output.rundir.read_periodic_state)."""
    p0 = _amplitude(case)
    frac = state.p_amp / p0
    return {"format": 1, "method": "harmonic-balance", "K": state.K, "N": 2 * state.K + 1,
            "dim": int(state.W.shape[1]), "p_amp": state.p_amp, "p0": p0, "fraction": frac,
            "beta": case.beta * frac, "case_beta": case.beta, "converged_at_case": frac == 1.0,
            "Wo": case.groups.Wo, "gamma": case.groups.gamma, "control": case.control,
            "key": writer.key, "mesh": state_mesh(case, num)}


def _run(case, num, pb, writer, comm, init=None):
    t0 = time.perf_counter()
    pb = MonolithicProblem(case, num, comm=comm) if pb is None else pb.for_case(case)
    t_setup = time.perf_counter() - t0
    start = _start(init, pb, case)
    if start is not None:
        writer.log(f"[alefsi] harmonic balance starts from {num.hb_init_state} (beta "
                   f"{init['meta'].get('beta', float('nan')):.4g}, K = {init['meta'].get('K')})")
    try:
        state, pb = solve_periodic(case, num, K=num.harmonics, problem=pb, start=start,
                                   progress=writer.progress, **num.hb_options())
    except HarmonicBalanceError as exc:
        kept, corner = None, None
        if exc.state is not None:
            kept = writer.write_periodic_state(exc.state.W, exc.state.T,
                                               _state_meta(case, num, writer, exc.state))
            corner = min(pb.corner_opening(w[:pb.dim]) for w in exc.state.W)
        _failed(exc, case, num, writer, kept, corner)
        raise
    writer.write_periodic_state(state.W, state.T, _state_meta(case, num, writer, state))
    K, rec = state.K, state.record
    t1 = time.perf_counter()
    result, series, times, _, P_harm = reduce_periodic(state, pb, num.steps_per_cycle)
    wall = time.perf_counter() - t0
    extras = {"harmonics": K, "phases": 2 * K + 1, "tau_M_dt": num.stab_dt, "control": case.control,
              "inlet_pressure": _inlet_pressure(case, state, pb),
              **dict(zip(("corner_opening", "corner_end"),
                         min(pb.corner_opening(w[:pb.dim]) for w in state.W))),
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


def _failed(exc, case, num, writer, kept=None, corner=None) -> None:
    """A failed solve: its whole history into run.log, and its message made short: the beta asked
    for and reached (the solver's reason), what to try, where the history is; corner: (opening,
    end) of the state reached (alefsi.fem.health.corner_opening), said when it is nearly shut."""
    writer.note(exc.details or f"harmonic balance: residual history [{', '.join(f'{x:.3e}' for x in exc.history)}]")
    K = exc.record.get("K", num.harmonics)
    try_ = [f"more harmonics (--harmonics {K + 1})" if K else "more harmonics (--harmonics)"]
    if isinstance(exc, BudgetExceeded):
        try_.append("a longer budget (--hb-max-time)")
    else:
        try_.append(f"more continuation steps (--hb-max-continuation {2 * max(num.hb_max_continuation, 6)})")
    if kept is not None:
        try_.append(f"going on from the state reached (--hb-init-state {kept})")
    log = None if writer.path is None else (writer.out / f"{LOG}.unfinished" if writer.staged
                                             else writer.path / LOG)
    if log is None:
        where = "give --out to keep the history"
    elif kept is not None and Path(kept).parent == Path(log).parent:
        where = f"every attempt's history: {Path(log).name} beside it"     # one path on screen
    else:
        where = f"every attempt's history: {log}"
    tail = f". Try {', '.join(try_)}; {where}"
    note = corner_note(corner) if corner is not None else ""
    if note:
        tail += f". In the state reached {note}"
    head = "alefsi: simulation failed: "
    room = max(SHORT - len(tail) - len(head), 60)
    reason = exc.reason if len(exc.reason) <= room else exc.reason[:room - 3] + "..."
    msg = reason + tail
    if len(head) + len(msg) > SHORT:                   # very long paths: the end cut, not the start
        msg = msg[:SHORT - len(head) - 3] + "..."
    exc.retell(msg)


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
    start = _start(_read_init(case, numerics), pb, case)
    state, _ = solve_periodic(case, numerics, K=numerics.harmonics, problem=pb, start=start,
                              **numerics.hb_options())
    return state.W[0][:pb.dim], {"init": "harmonic-balance", "harmonics": state.K,
                        "newton_iterations": state.record["newton_iterations"]}
