"""The reduced results of a run, the same for every method: the cycle reductions and the reduced
arrays of summary.json (one place).

Scalings: P = p/p0 (height-averaged over the reference line), U = u/(beta h0) at y = h0,
Q = q l mu_f/(p0 h0^3); P1_sim = <P>/beta over the last cycle, P0_sim the complex first harmonic
of P (P ~ Re[P0 e^{iT}]), UY1_sim = <U_Y>/beta = <u_y>/(beta^2 h0).  No dolfin import here.
"""
from __future__ import annotations

from dataclasses import dataclass, field
from pathlib import Path
from typing import Optional

import numpy as np

from .si import si_summary

__all__ = ["RunResult", "reduce_series", "reduced_arrays", "SCALINGS", "cycle_mean", "first_harmonic",
           "ARRAY_NAMES", "load_result"]

SCALINGS = {"P": "p/p0 (height-averaged over the reference line)",
            "U": "u/(beta h0) at y = h0", "Q": "q l mu_f/(p0 h0^3)",
            "P1_sim": "<P>/(beta p0), last cycle", "UY1_sim": "<u_y>/(beta^2 h0)",
            "Q1_in_sim": "<q>/(beta p0 h0^3/(l mu_f)) at the inlet, last cycle (theory: <Q1>)",
            "si": "the same arrays in Pa, m, m^2/s per unit width; <q> also in uL/min per mm of "
                  "width (cases given in physical units)"}


# One quantity, its three names: RunResult attribute, summary.json key(s), alefsi.data.archive.Reduced
# field (the published layout and bundles are read into Reduced; figures and compare use it)
ARRAY_NAMES = (
    # RunResult   summary.json                  Reduced    meaning
    ("Z",        ("Z",),                        "Z",       "stations z/l"),
    ("P1_sim",   ("P1_sim",),                   "P1",      "<P>/beta, last cycle"),
    ("P0_sim",   ("P0_sim_re", "P0_sim_im"),    "P0",      "complex first harmonic of P/p0"),
    ("UY1_sim",  ("UY1_sim",),                  "UY1",     "<U_Y>/beta"),
    ("UZ1_sim",  ("UZ1_sim",),                  "UZ1",     "<U_Z>/beta"),
    ("UY_T0",    ("UY_T0_sim",),                "UY_T0",   "U_Y at T = 0"),
    ("UZ_T0",    ("UZ_T0_sim",),                "UZ_T0",   "U_Z at T = 0"),
    (None,       ("Q_in_harmonic",),            "Q0_in",   "first harmonic of Q at the inlet"),
    (None,       ("Q1_in_sim",),                "Q1_in",   "<Q>/beta at the inlet"),
)
SERIES = ("P", "UY", "UZ", "Q_in", "Q_out")      # RunResult = series.npz names: the sampled series


def cycle_mean(series: np.ndarray, steps_per_cycle: int, cycle: int = -1) -> np.ndarray:
    """Mean over one cycle of samples taken at t_n = n dt, n = 1..N (rectangle rule on the period)."""
    n = series.shape[0] // steps_per_cycle
    c = n + cycle if cycle < 0 else cycle
    if not 0 <= c < n:
        raise ValueError(f"cycle {cycle} not available ({n} complete cycles)")
    return series[c * steps_per_cycle:(c + 1) * steps_per_cycle].mean(axis=0)


def first_harmonic(series: np.ndarray, times: np.ndarray, steps_per_cycle: int) -> np.ndarray:
    """Complex amplitude A over the last cycle with series ~ Re[A e^{iT}]: A = (1/pi) int f e^{-iT} dT."""
    s = series[-steps_per_cycle:]
    T = times[-steps_per_cycle:]
    e = np.exp(-1j * T)
    return 2.0 * np.tensordot(e, s, axes=(0, 0)) / steps_per_cycle


@dataclass
class RunResult:
    """Reduced results of one run (scalings: SCALINGS)."""
    run_dir: Optional[Path]
    summary: dict
    Z: np.ndarray
    times: np.ndarray            # t_n = n dt (scaled time = phase T)
    P: np.ndarray                # (n_steps, n_stations) height-averaged pressure / p0
    UY: np.ndarray               # (n_steps, n_stations) interface u_y / (beta h0)
    UZ: np.ndarray
    Q_in: np.ndarray             # (n_steps,)
    Q_out: np.ndarray
    P1_sim: np.ndarray = field(default=None)     # <P>/(beta p0) over the last cycle
    P0_sim: np.ndarray = field(default=None)     # complex first harmonic of P/p0 (P ~ Re[P0 e^{iT}])
    UY1_sim: np.ndarray = field(default=None)    # <u_y>/(beta^2 h0) = <U_Y>/beta
    UZ1_sim: np.ndarray = field(default=None)
    UY_T0: np.ndarray = field(default=None)      # U_Y at T = 0 (end of the last cycle)
    UZ_T0: np.ndarray = field(default=None)
    steps_per_cycle: int = 0


def reduce_series(series: dict, times, Z, steps_per_cycle: int, beta: float, run_dir=None) -> RunResult:
    """Cycle means and first harmonics of the last cycle of the sampled series."""
    spc = steps_per_cycle
    r = RunResult(run_dir=run_dir, summary={}, Z=Z, times=times, P=series["P"], UY=series["UY"],
                  UZ=series["UZ"], Q_in=series["Q_in"], Q_out=series["Q_out"], steps_per_cycle=spc)
    r.P1_sim = cycle_mean(r.P, spc) / beta
    r.P0_sim = first_harmonic(r.P, times, spc)
    r.UY1_sim = cycle_mean(r.UY, spc) / beta
    r.UZ1_sim = cycle_mean(r.UZ, spc) / beta
    r.UY_T0, r.UZ_T0 = r.UY[-1].copy(), r.UZ[-1].copy()
    return r


def _harmonic_pair(x, times, spc) -> list:
    return list(np.array([first_harmonic(x, times, spc)]).view(float))


def reduced_arrays(result: RunResult, case) -> dict:
    """The reduced arrays of summary.json, the same for every method (figures, compare, archive)."""
    spc, times = result.steps_per_cycle, result.times
    q_in_h, q_out_h = (_harmonic_pair(q, times, spc) for q in (result.Q_in, result.Q_out))
    # the rectified flux <Q>/beta (compare the theory's <Q1>) through the clamped, fixed inlet and
    # outlet cross-sections (the mesh does not move there: reference = spatial section)
    q1_in, q1_out = (float(cycle_mean(q, spc)) / case.beta for q in (result.Q_in, result.Q_out))
    return {
        "scalings": SCALINGS,
        "Z": result.Z, "P1_sim": result.P1_sim, "P0_sim_re": result.P0_sim.real,
        "P0_sim_im": result.P0_sim.imag, "UY1_sim": result.UY1_sim, "UZ1_sim": result.UZ1_sim,
        "UY_T0_sim": result.UY_T0, "UZ_T0_sim": result.UZ_T0,
        "Q_in_harmonic": q_in_h, "Q_out_harmonic": q_out_h, "Q1_in_sim": q1_in, "Q1_out_sim": q1_out,
        # the same in SI units (a case given in physical units only; else None)
        "si": si_summary(case, result, q_in_h, q_out_h, q1_in, q1_out),
    }


def load_result(run_dir) -> "RunResult":
    """The RunResult of a finished run folder (any method): the arrays of its summary.json
    (ARRAY_NAMES) and series.npz, exactly as the run returned them; the summary itself as
    `summary`.  InputError naming the file when the folder holds no finished run."""
    from .rundir import load_run
    d = load_run(run_dir)
    s = {k: v for k, v in d.items() if not k.startswith("series_") and k not in ("snapshot", "run_dir")}
    r = RunResult(run_dir=Path(run_dir), summary=s, Z=np.asarray(d["Z"], dtype=float),
                  times=d["series_times"], steps_per_cycle=int(d["numerics"]["steps_per_cycle"]),
                  **{k: d[f"series_{k}"] for k in SERIES})
    for attr, keys, _, _ in ARRAY_NAMES:
        if attr is None or attr == "Z":
            continue
        v = [np.asarray(d[k], dtype=float) for k in keys]
        setattr(r, attr, v[0] if len(v) == 1 else v[0] + 1j * v[1])
    return r
