"""summary.json of every method (one builder): the same core keys for the time domain, the
perturbation method and harmonic balance, plus each method's own extras (listed in EXTRAS).

Core: method, case, numerics, key, mesh, provenance, steps, warnings, wall_time_s, setup_time_s,
the reduced arrays (alefsi.output.results.reduced_arrays: Z, P1_sim, P0_sim_re/_im, UY1_sim, UZ1_sim,
UY_T0_sim, UZ_T0_sim, Q_in/out_harmonic, Q1_in_sim, Q1_out_sim, scalings, si) and rmse (against the
theory, alefsi.output.rmse; absent with compare=False) and validity (the verdict of the run's checks,
alefsi.output.validity; its messages are the warnings).  No dolfin import.
"""
from __future__ import annotations

import numpy as np

from alefsi.config.methods import METHODS
from theory.params import ParameterError

from .provenance import provenance
from .results import cycle_mean, first_harmonic, reduced_arrays
from .rmse import compare_with_theory

__all__ = ["build_summary", "CORE_KEYS", "EXTRAS", "time_extras", "inlet_pressure"]

CORE_KEYS = ("method", "case", "numerics", "key", "mesh", "provenance", "steps", "warnings",
             "wall_time_s", "setup_time_s", "scalings", "Z", "P1_sim", "P0_sim_re", "P0_sim_im",
             "UY1_sim", "UZ1_sim", "UY_T0_sim", "UZ_T0_sim", "Q_in_harmonic", "Q_out_harmonic",
             "Q1_in_sim", "Q1_out_sim", "si", "rmse", "validity")
# the keys each method adds to the core: the method registry's (tests/test_run_writer.py checks them)
EXTRAS = {name: m.extras for name, m in METHODS.items()}


def inlet_pressure(case, amplitude, mean) -> dict:
    """summary["inlet_pressure"] of every method: the inlet pressure p_in ~ Re[A e^{iT}] + <p_in>
    (scaled units) as A/p_c (1 under pressure control; under flow control the pressure the inflow
    q0 cos T needs) and <p_in>/(beta p_c) (theory: <P1>(0))."""
    a = complex(amplitude)
    return {"amplitude_over_p_c": [a.real / case.p0, a.imag / case.p0],
            "mean_over_beta_p_c": float(mean) / (case.p0 * case.beta)}


def time_extras(run: dict, series: dict, numerics, solver: dict, case) -> dict:
    """The time domain's extras: loop bookkeeping (run), iteration counts of the sampled series,
    the scheme, the Newton and its factorizations, the residual scale and round-off floor, the
    control and the inlet pressure of the last cycle."""
    its, spc = series["coupling_its"], numerics.steps_per_cycle
    times = numerics.dt * np.arange(1, len(its) + 1)
    p_in = series["P_in"]
    return {**run, "wall_per_step_s": run["loop_time_s"] / len(its),
            "control": case.control,
            "inlet_pressure": inlet_pressure(case, case.p0 * first_harmonic(p_in, times, spc),
                                             case.p0 * cycle_mean(p_in, spc)),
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
