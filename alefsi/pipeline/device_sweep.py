"""A sweep of one device in SI units (issue 25 item 4): the drive frequency f [Hz] and the inlet
amplitude (p0 [Pa], or q0 [m^2/s per unit width] under flow control) over lists, the rest of the
device fixed.  Every case has the device's geometry, so one mesh (the method's reusable problem)
serves all of them; `jobs` processes share the cases.

A device sweep folder DIR holds
    sweep.json          the inputs (kind "device": the device, f_Hz, the load, method, numerics,
                        control), written first
    sweep_rows.npz      every finished case at full precision (`values`, one row per case, the
                        columns `columns`; the verdicts), rewritten atomically as cases finish
    sweep.csv           the same rows for people (10 digits), written after the .npz each time
    frequency_response.png/.pdf/.csv   when complete: net flow and extreme mean pressure against
                        f, the theory's line and the FEM's symbols (alefsi.figures.frequency)
and is locked while a process writes it.  Complete when every (f, load) of the plan has its row (a
case that failed has a row saying so); `resume` computes only the missing ones.  Each row holds
the case's groups (Wo, gamma, beta), the FEM's and the theory's net flow <q> in uL/min per mm and
extreme mean pressure <p> [Pa] (signed: the largest in magnitude) and the validity verdict.
"""
from __future__ import annotations

import csv
import io
import json
import math
import time
from pathlib import Path

import numpy as np

from alefsi.config.case import Case
from alefsi.config.validate import check_run
from alefsi.data.response import theory_response
from alefsi.errors import InputError, RunExistsError
from alefsi.output.lock import FolderLock
from alefsi.output.provenance import provenance
from alefsi.output.rundir import json_default, write_bytes_atomic, write_json_atomic, write_npz_atomic
from theory.params import PhysicalCase

from . import executors, methods
from .sweep import SWEEP_CSV, SWEEP_INPUT, Group

__all__ = ["device_sweep", "device_columns", "device_of", "plan", "read_done", "DEVICE_ROWS"]

DEVICE_ROWS = "sweep_rows.npz"
WRITE_EVERY_S = 2.0


def device_columns(control: str) -> tuple:
    """The numeric columns of a device sweep's rows (the load's column by the control)."""
    load = "p0_Pa" if control == "pressure" else "q0_m2_s"
    return ("f_Hz", load, "Wo", "gamma", "beta", "cells", "wall_s", "Q_mean_uL_min_per_mm",
            "Q_mean_theory_uL_min_per_mm", "P_mean_max_Pa", "P_mean_max_theory_Pa", "rmse_P1",
            "rmse_P0")


def plan(inputs: dict) -> list:
    """The (f_Hz, load) cases of a device sweep, load outer and frequency inner."""
    return [(float(f), float(a)) for a in inputs["load"] for f in inputs["f_Hz"]]


def _physical(device: dict, control: str, f_Hz: float, load: float) -> PhysicalCase:
    key = "p0" if control == "pressure" else "q0"
    return PhysicalCase(**device, omega=2 * math.pi * f_Hz, **{key: load})


def device_of(pc: PhysicalCase) -> dict:
    """The device's fields of a PhysicalCase (all but omega and the load)."""
    return {k: v for k, v in pc.as_dict().items() if k not in ("omega", "p0", "q0") and v is not None}


def _row(pc, case, result, wall, key, control) -> dict:
    """A finished case's row (device_columns); the FEM's numbers from its summary's si block."""
    s, si = result.summary, result.summary["si"]
    P = np.asarray(si["P_mean_Pa"], dtype=float)
    (q_th,), (p_th,) = theory_response(device_of(pc), control, key[1], [key[0]])
    v, rm = s.get("validity", {}), s.get("rmse", {})
    cols = device_columns(control)
    return dict(zip(cols, (key[0], key[1], case.groups.Wo, case.groups.gamma, case.beta,
                           float(s["mesh"]["cells"]), wall, float(si["Q_in_mean_uL_min_per_mm"]), q_th,
                           float(P[int(np.argmax(np.abs(P)))]), p_th,
                           float(rm.get("rmse_P1", math.nan)), float(rm.get("rmse_P0a_harmonic",
                                                                                 math.nan)))),
                validity=v.get("verdict", ""), validity_reasons="; ".join(v.get("codes", [])))


def run_device_group(group: Group, on_row) -> None:
    """Cases of the device (one mesh: the method's problem reused); a case that fails gives a row
    that says so.  A top-level function: pool workers run it."""
    from alefsi.config.numerics import Numerics
    sp = group.spec
    num, control, problem = Numerics.from_dict(sp["numerics"]), sp["control"], None
    for index, f, load in group.cases:
        t0 = time.perf_counter()
        try:
            pc = _physical(sp["device"], control, f, load)
            case = Case.from_physical(pc, label=f"f = {f:g} Hz")
            problem = methods.reusable(sp["method"], case, num, problem)
            kw = {"problem": problem} if problem is not None else {}
            res = methods.run(sp["method"], case, num, quiet=True, **kw)
            row = _row(pc, case, res, time.perf_counter() - t0, (f, load), control)
        except Exception as exc:                   # this case only: the others go on
            problem = None
            row = {c: math.nan for c in device_columns(control)}
            row.update(f_Hz=f, **{device_columns(control)[1]: load}, validity="failed",
                       validity_reasons=f"{type(exc).__name__}: {exc}"[:500])
        on_row(index, row)


def _write(rows: list, out: Path, control: str) -> None:
    """sweep_rows.npz (full precision), then sweep.csv, each atomically."""
    cols = device_columns(control)
    if rows:
        write_npz_atomic(out / DEVICE_ROWS, columns=np.array(cols),
                         values=np.array([[float(r[c]) for c in cols] for r in rows]),
                         validity=np.array([r["validity"] for r in rows]),
                         validity_reasons=np.array([r["validity_reasons"] for r in rows]))
    buf = io.StringIO(newline="")
    w = csv.DictWriter(buf, fieldnames=(*cols, "validity", "validity_reasons"))
    w.writeheader()
    for r in rows:
        w.writerow({k: (f"{v:.10g}" if isinstance(v, float) else v) for k, v in r.items()})
    write_bytes_atomic(out / SWEEP_CSV, buf.getvalue().encode())


def read_done(out: Path, inputs: dict) -> dict:
    """index in the plan -> row of the cases the folder holds (sweep_rows.npz)."""
    where, cols = {c: i for i, c in enumerate(plan(inputs))}, device_columns(inputs["control"])
    try:
        with np.load(out / DEVICE_ROWS, allow_pickle=False) as z:
            if [str(c) for c in z["columns"]] != list(cols):
                return {}
            values, validity, reasons = z["values"], z["validity"], z["validity_reasons"]
    except (OSError, ValueError, KeyError):
        return {}
    done = {}
    for k in range(values.shape[0]):
        row = dict(zip(cols, map(float, values[k])))
        i = where.get((row["f_Hz"], row[cols[1]]))
        if i is not None:
            done[i] = {**row, "validity": str(validity[k]), "validity_reasons": str(reasons[k])}
    return done


def device_sweep(device: dict, f_Hz, loads, *, method="perturbation", numerics, control="pressure",
                 out=None, log=print, jobs: int = 1, resume: bool = False,
                 overwrite: bool = False) -> list:
    """Every (f, load) of the device (module docstring) -> rows in the plan's order.  device:
    PhysicalCase's fields but omega and the load (h0, b0, l, E or G, nu, rho_f, mu_f, rho_s)."""
    inputs = {"format": 1, "kind": "device", "device": dict(device), "f_Hz": [float(f) for f in f_Hz],
              "load": [float(a) for a in loads], "method": method, "numerics": numerics.as_dict(),
              "control": control}
    cases = plan(inputs)
    if len(set(cases)) != len(cases):
        raise InputError("the sweep repeats a (frequency, amplitude) case: give each value once")
    check_run(Case.from_physical(_physical(device, control, *cases[0])), numerics, method)
    if out is None:
        return _compute(inputs, {}, None, jobs, log)
    out = Path(out)
    with FolderLock(out, "sweep folder"):
        done = _prepare(out, inputs, resume, overwrite)
        rows = _compute(inputs, done, out, jobs, log)
        from alefsi.figures.frequency import plot_frequency_response  # matplotlib: only now
        plot_frequency_response(rows, inputs, out / "frequency_response")
    return rows


def _prepare(out: Path, inputs: dict, resume: bool, overwrite: bool) -> dict:
    if resume:
        old = json.loads((out / SWEEP_INPUT).read_text())
        if {k: v for k, v in old.items() if k != "provenance"} != \
                json.loads(json.dumps(inputs, default=json_default)):
            raise InputError(f"{out}: resume with other inputs than its {SWEEP_INPUT}")
        return read_done(out, inputs)
    if (out / SWEEP_INPUT).exists() and not overwrite:
        raise RunExistsError(f"{out} holds a sweep: continue it with `alefsi sweep --resume {out}`, "
                             f"choose another --out, or give --overwrite to replace it")
    for name in (SWEEP_CSV, DEVICE_ROWS, *(f"frequency_response.{e}" for e in ("png", "pdf", "csv"))):
        (out / name).unlink(missing_ok=True)
    write_json_atomic(out / SWEEP_INPUT, {**inputs, "provenance": provenance()})
    return {}


def _compute(inputs: dict, done: dict, out, jobs: int, log) -> list:
    cases = plan(inputs)
    rows, todo = dict(done), [i for i in range(len(cases)) if i not in done]
    t0, last = time.perf_counter(), [time.monotonic()]
    spec = {k: inputs[k] for k in ("device", "method", "numerics", "control")}
    chunks = [todo[k::max(1, jobs)] for k in range(max(1, min(jobs, len(todo))))]
    groups = [Group(cases=[(i, *cases[i]) for i in c], spec=spec) for c in chunks if c]

    def on_row(index, row):
        rows[index] = row
        k = len(rows) - len(done)
        log(f"[sweep] {k}/{len(todo)} f = {row['f_Hz']:g} Hz: <q> {row['Q_mean_uL_min_per_mm']:.4g} "
            f"uL/min per mm (theory {row['Q_mean_theory_uL_min_per_mm']:.4g}); {row['validity']}; "
            f"elapsed {time.perf_counter() - t0:.0f} s")
        if out is not None and time.monotonic() - last[0] >= WRITE_EVERY_S:
            _write([rows[i] for i in sorted(rows)], out, inputs["control"])
            last[0] = time.monotonic()
    try:
        if jobs > 1 and len(groups) > 1:
            executors.run_pool(groups, run_device_group, on_row, jobs)
        else:
            executors.run_local(groups, run_device_group, on_row)
    finally:
        if out is not None:
            _write([rows[i] for i in sorted(rows)], out, inputs["control"])
    return [rows[i] for i in sorted(rows)]
