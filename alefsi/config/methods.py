"""The method registry: what each method of the package is and can do, in one table that config,
fem, output, pipeline, figures and the CLI consult (a new method is one entry here, its room, and
the Numerics fields it uses naming it in their Opt.methods).  No dolfin import: the entry points
are dotted names, imported on first use (alefsi.pipeline.methods).

    entry        "module:function": run(case, numerics, out=None, quiet=False, compare=True,
                 theory="paper", overwrite=False, comm=None, **kw) -> alefsi.output.results.RunResult
    problem      "module:Class" of the per-mesh object a sweep reuses across the cases of one mesh
                 (its compiled forms, spaces, sampling operators; passed as problem=), or None
    state        "module:function" (case, numerics, channel) -> (x, info): the method's periodic
                 state at T = 0 as a dof vector of the monolithic layout on `channel`, what a
                 time-domain run can start from (Numerics.init), or None
    controls     the inlet controls it solves ("pressure": p0 cos T; "flow": q0 cos T, Appendix B)
    parallel     "ranks": one case on the ranks of an MPI job; "serial": one case per process
    resume       whether a killed run continues from its checkpoint
    inits        the initial states it starts from (Numerics.init), () if it has none
    xdmf         whether it writes full fields at Numerics.xdmf_phases
    extras       the keys its summary.json adds to the core (alefsi.output.summary)
    cost         planning estimate: ("step", {preset: (seconds per step, where measured)}) or
                 ("case", (seconds per case of a grid, where measured)); docs/benchmarks.md
"""
from __future__ import annotations

from dataclasses import dataclass
from typing import Optional

__all__ = ["MethodSpec", "METHODS", "NAMES", "spec", "FREQUENCY"]


@dataclass(frozen=True)
class MethodSpec:
    """One method of the registry (module docstring)."""
    name: str
    summary: str
    entry: str
    problem: Optional[str]
    state: Optional[str]
    controls: tuple
    parallel: str
    resume: bool
    inits: tuple
    xdmf: bool
    extras: tuple
    cost: tuple

    def solves(self, control: str) -> bool:
        return control in self.controls


_MONOLITHIC = "alefsi.fem.monolithic:MonolithicProblem"

METHODS = {
    "time": MethodSpec(
        name="time", summary="time stepping (the paper's model)",
        entry="alefsi.timedomain.loop:simulate", problem=None, state=None,
        controls=("pressure", "flow"), parallel="ranks", resume=True,
        inits=("rest", "theory", "perturbation", "harmonic-balance"), xdmf=True,
        extras=("cycles_completed", "stopped_early", "cycle_change_P", "loop_time_s",
                "resumed_from_step", "checkpoints_written", "recoveries", "min_det_F",
                "corner_opening", "corner_end",
                "wall_per_step_s", "iterations", "scheme", "newton", "factorizations",
                "residual_scale", "residual_roundoff_floor", "control", "inlet_pressure"),
        cost=("step", {
            "fast": (0.15, "0.10-0.17 s/step at 10 240 cells (docs/simulation.md, Fast path)"),
            "coarse": (0.88, "354 s for 400 steps (docs/simulation.md, Measurements)"),
            "quick": (0.18, "~27 s for 150 steps (docs/simulation.md, Measurements)"),
            "tiny": (0.055, "17.6 s cold of which 15 s setup, 48 steps (docs/simulation.md)"),
            "paper": (4.8, "4.8 s/step serial at 187 911 cells (bench/results/published.md)"),
            "paper-text": (54.0, "54 s/step at 187 884 cells (docs/simulation.md, Measurements)"),
        })),
    "perturbation": MethodSpec(
        name="perturbation",
        summary="the O(beta) perturbation FEM: periodic primary state and streaming mean, no steps",
        entry="alefsi.perturbation.run:simulate_perturbation", problem=_MONOLITHIC,
        state="alefsi.perturbation.run:periodic_state",
        controls=("pressure", "flow"), parallel="serial", resume=False, inits=(), xdmf=True,
        extras=("timings", "phases_of_the_mean", "amplitude_s", "tau_M_dt", "control",
                "inlet_pressure", "P1_spatial_sim", "backflow_part", "note"),
        cost=("case", (1.1, "perturbation-FEM cases (periodic state; bench/results/perturbation.md: "
                            "96 in 104 s)"))),
    "harmonic-balance": MethodSpec(
        name="harmonic-balance",
        summary="the periodic state at finite amplitude by harmonic balance (--harmonics K)",
        entry="alefsi.harmonic.run:simulate_harmonic_balance", problem=_MONOLITHIC,
        state="alefsi.harmonic.run:periodic_state",
        controls=("pressure", "flow"), parallel="serial", resume=False, inits=(), xdmf=True,
        extras=("harmonics", "phases", "tau_M_dt", "control", "inlet_pressure", "reduce_time_s",
                "convergence", "corner_opening", "corner_end",
                "P_harmonics_re", "P_harmonics_im", "note"),
        cost=("case", (4.7, "harmonic-balance cases (finite amplitude; bench/results/"
                            "harmonic_balance.md: 72 in 168 s on 2 processes)"))),
}
NAMES = tuple(METHODS)
FREQUENCY = tuple(n for n, m in METHODS.items() if m.problem is not None)


def spec(method: str) -> MethodSpec:
    """The registry entry of `method` (ValueError naming the choices)."""
    try:
        return METHODS[method]
    except KeyError:
        raise ValueError(f"method must be one of {list(METHODS)} (got {method!r})") from None
