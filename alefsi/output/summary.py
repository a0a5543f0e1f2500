"""summary.json of every method (one builder): the same core keys for the time domain, the
perturbation method and harmonic balance, plus each method's own extras (listed in EXTRAS).

Core: method, case, numerics, key, mesh, provenance, steps, warnings, wall_time_s, setup_time_s,
the reduced arrays (alefsi.output.results.reduced_arrays: Z, P1_sim, P0_sim_re/_im, UY1_sim, UZ1_sim,
UY_T0_sim, UZ_T0_sim, Q_in/out_harmonic, Q1_in_sim, Q1_out_sim, scalings, si) and rmse (against the
theory, alefsi.output.rmse; absent with compare=False) and validity (the verdict of the run's checks,
alefsi.output.validity; its messages are the warnings).  No dolfin import.
"""
from __future__ import annotations

from theory.params import ParameterError

from .provenance import provenance
from .results import reduced_arrays
from .rmse import compare_with_theory

__all__ = ["build_summary", "CORE_KEYS", "EXTRAS", "time_extras"]

CORE_KEYS = ("method", "case", "numerics", "key", "mesh", "provenance", "steps", "warnings",
             "wall_time_s", "setup_time_s", "scalings", "Z", "P1_sim", "P0_sim_re", "P0_sim_im",
             "UY1_sim", "UZ1_sim", "UY_T0_sim", "UZ_T0_sim", "Q_in_harmonic", "Q_out_harmonic",
             "Q1_in_sim", "Q1_out_sim", "si", "rmse", "validity")
# the keys each method adds to the core (tests/test_run_writer.py checks both lists)
EXTRAS = {
    "time": ("cycles_completed", "stopped_early", "cycle_change_P", "loop_time_s", "resumed_from_step",
             "checkpoints_written", "recoveries", "min_det_F", "wall_per_step_s", "iterations",
             "scheme", "newton", "factorizations", "residual_scale", "residual_roundoff_floor"),
    "perturbation": ("timings", "phases_of_the_mean", "amplitude_s", "tau_M_dt", "control",
                     "inlet_pressure", "P1_spatial_sim", "note"),
    "harmonic-balance": ("harmonics", "phases", "tau_M_dt", "control", "reduce_time_s", "convergence",
                         "P_harmonics_re", "P_harmonics_im", "note"),
}


def time_extras(run: dict, series: dict, numerics, solver: dict) -> dict:
    """The time domain's extras: loop bookkeeping (run), iteration counts of the sampled series,
    the scheme, the Newton and its factorizations, the residual scale and round-off floor."""
    its = series["coupling_its"]
    return {**run, "wall_per_step_s": run["loop_time_s"] / len(its),
            "iterations": {"coupling_total": int(its.sum()), "coupling_max": int(its.max()),
                           "coupling_mean": float(its.mean()),
                           "newton_fs_total": int(series["newton_fs"].sum()),
                           "newton_mesh_total": int(series["newton_mesh"].sum())},
            "scheme": numerics.scheme, "newton": numerics.newton, **solver}


def build_summary(result, *, method: str, case, numerics, key: str, mesh: dict, steps: int,
                  warnings: list, wall_time_s: float, setup_time_s: float, extras: dict,
                  compare: bool = True, theory: str = "paper", log=None) -> dict:
    """summary.json of a run of `method` (module docstring); log(msg) receives a warning when the
    theory cannot be evaluated (the summary then says why in rmse.error)."""
    out = {"method": method, "case": case.metadata(), "numerics": numerics.as_dict(), "key": key,
           "mesh": mesh, "provenance": provenance(), "steps": steps, "warnings": list(warnings),
           "wall_time_s": wall_time_s, "setup_time_s": setup_time_s, **extras,
           **reduced_arrays(result, case)}
    if compare:
        try:
            out["rmse"] = compare_with_theory(case, result, theory)
        except (ImportError, ParameterError) as exc:   # no theory here (e.g. nu = 0.5): say so
            if log is not None:
                log(f"  warning: no theory comparison ({exc})")
            out["rmse"] = {"error": f"theory unavailable: {exc}"}
    return out
