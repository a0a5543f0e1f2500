"""Sweeps over (Wo, gamma): `alefsi sweep` (issue 12), resumable (issue 21).

With a frequency-domain method (perturbation) one solver per mesh (a mesh per gamma at fixed eps
rule and beta: l = 1/eps_f(gamma)) is built and its compiled forms, factorisation structure and
sampling operators are reused for every Wo; method="time" runs the time-domain model case by case.

A sweep folder DIR holds
    sweep.json           the inputs (grid, method, numerics, beta, eps, control), written first
    sweep_profiles.npz   every finished case at full precision, in the grid's order: arrays Wo,
                         gamma, Z and P1 (the streaming pressure profile <P>/beta(Z) at the stations,
                         one row per case), `values` (one row per case, the columns `columns`) and
                         the strings validity, validity_reasons; rewritten atomically as cases finish
    sweep.csv            the same rows for people and spreadsheets (10 digits), written after the
                         .npz each time, so it never holds a row the .npz lacks
    sweep_map.png/.pdf   when complete: the RMS difference between the lubrication theory and the
                         FEM of <P1> and of the first harmonic P0 over (Wo, gamma), the paper's 12
                         simulated cases marked (the grid's cells from sweep.json's plan)
and is locked while a process writes it (alefsi.output.lock).  A sweep is complete when every case
of its plan (sweep.json) has its row (`progress`: rows counted against the plan; a case that failed
has a row saying so); an interrupted one keeps its rows.  A folder that holds a sweep is replaced
only with overwrite=True; resume=True computes only the cases it lacks, and a resumed sweep writes
the files an uninterrupted one writes (its earlier rows are read back at full precision).
"""
from __future__ import annotations

import csv
import io
import json
import time
from dataclasses import dataclass
from pathlib import Path

import numpy as np

from alefsi.config.case import Case
from alefsi.config.numerics import Numerics
from alefsi.config.presets import preset
from alefsi.config.validate import check_run
from alefsi.errors import InputError, RunExistsError
from alefsi.output.lock import FolderLock
from alefsi.output.provenance import provenance
from alefsi.output.rundir import FULL, json_default, write_bytes_atomic, write_json_atomic, write_npz_atomic

from . import executors, methods

__all__ = ["sweep", "write", "read_inputs", "read_rows", "progress", "count_rows", "plan_grid", "COLUMNS",
           "NUMERIC_COLUMNS", "SWEEP_INPUT", "SWEEP_CSV", "SWEEP_ROWS"]

NUMERIC_COLUMNS = ("Wo", "gamma", "beta", "eps", "cells", "wall_s", "rmse_P0", "rmse_P1",
                   "max_P1_sim", "max_P1_theory", "Q1_sim", "Q1_theory", "max_deflection_h0",
                   "corner_opening")
ADDED_COLUMNS = ("max_deflection_h0",)   # not in older folders: their rows are computed again
OPTIONAL_COLUMNS = ("corner_opening",)   # not in older folders: NaN there (a diagnostic)
COLUMNS = NUMERIC_COLUMNS + ("validity", "validity_reasons")
SWEEP_INPUT = "sweep.json"
SWEEP_CSV = "sweep.csv"
SWEEP_ROWS = "sweep_profiles.npz"        # every row at full precision (and the profiles)
MAPS = ("sweep_map.png", "sweep_map.pdf")
WRITE_EVERY_S = 2.0          # rewrite the partial files at most this often (and at the end)


@dataclass
class Group:
    """The cases of one mesh: [(index in the grid, Wo, gamma)]."""
    cases: list
    spec: dict               # method, numerics (dict), beta, eps, control


def _case(Wo, gamma, beta, eps, control="pressure"):
    kw = {} if eps is None else {"eps_f": eps}
    return Case.from_dimensionless(float(Wo), float(gamma), beta=beta, label=f"Wo={Wo:g} gamma={gamma:g}",
                                   control=control, **kw)


def _row(case, result, wall, cells, Wo, gamma) -> dict:
    """A finished case's row; (Wo, gamma) the plan's values (the case's groups may differ from
    them in the last bit: a resumed sweep reads the plan's back, and the two must be one grid)."""
    s, g = result.summary, case.groups
    th = s["rmse"]["theory"]
    v = s.get("validity", {})
    return {"Wo": float(Wo), "gamma": float(gamma), "beta": g.beta, "eps": g.eps_f, "cells": cells,
            "wall_s": wall, "rmse_P0": s["rmse"]["rmse_P0a_harmonic"], "rmse_P1": s["rmse"]["rmse_P1"],
            "max_P1_sim": float(np.max(result.P1_sim)), "max_P1_theory": float(np.max(th["P1"])),
            "Q1_sim": float(s["Q1_in_sim"]), "Q1_theory": float(th["Q1"]),
            "max_deflection_h0": max_deflection(result, g.beta),
            "corner_opening": float(s.get("corner_opening", float("nan"))),   # finite amplitude only
            "validity": v.get("verdict", ""), "validity_reasons": "; ".join(v.get("codes", [])),
            "Z_profile": np.asarray(result.Z, dtype=float), "P1_profile": np.asarray(result.P1_sim, dtype=float)}


def max_deflection(result, beta: float) -> float:
    """The wall's largest deflection over the last cycle, max |u_y| over Z and the sampled phases,
    in units of h0 (the series hold U_Y = u_y/(beta h0))."""
    spc = result.steps_per_cycle or len(result.UY)
    return float(beta * np.abs(np.asarray(result.UY)[-spc:]).max())


def _failed_row(Wo, gamma, spec, num, exc) -> dict:
    """The row of a case that failed: NaN numbers, validity "failed" and the reason."""
    row = {k: float("nan") for k in NUMERIC_COLUMNS}
    row.update(Wo=float(Wo), gamma=float(gamma), beta=spec["beta"], validity="failed",
               validity_reasons=f"{type(exc).__name__}: {exc}"[:500],
               Z_profile=np.linspace(0.0, 1.0, num.n_stations),
               P1_profile=np.full(num.n_stations, np.nan))
    return row


def run_group(group: Group, on_row) -> None:
    """The cases of one mesh in this process (a frequency-domain method builds one solver and
    reuses it); on_row(index, row) after each.  A case that fails gives a row that says so and the
    others go on.  A top-level function: pool and MPI workers run it (spec["comm"] == "self": every
    dolfin object on this rank's MPI.comm_self)."""
    sp = group.spec
    num = Numerics.from_dict(sp["numerics"])
    comm = None
    if sp.get("comm") == "self":
        import dolfin
        comm = dolfin.MPI.comm_self
    solver = None
    for index, Wo, g in group.cases:
        t = time.perf_counter()
        try:
            case = _case(Wo, g, sp["beta"], sp["eps"], sp["control"])
            solver = methods.reusable(sp["method"], case, num, solver, comm=comm)
            kw = {"problem": solver} if solver is not None else {}
            result = methods.run(sp["method"], case, num, quiet=True, comm=comm, **kw)
            row = _row(case, result, time.perf_counter() - t, result.summary["mesh"]["cells"], Wo, g)
        except Exception as exc:                 # this case only: the others go on
            solver = None                        # its state may be spoiled
            row = _failed_row(Wo, g, sp, num, exc)
        on_row(index, row)


def _progress(k, n, row, t0) -> str:
    elapsed = time.perf_counter() - t0
    left = elapsed / k * (n - k)
    verdict = f"; {row['validity']}" if row.get("validity") and row["validity"] != "ok" else ""
    return (f"[sweep] {k}/{n} ({100 * k // n}%) Wo={row['Wo']:g} gamma={row['gamma']:g}: "
            f"rmse_P1 {row['rmse_P1']:.4f} rmse_P0 {row['rmse_P0']:.4f} ({row['wall_s']:.1f} s){verdict}; "
            f"elapsed {elapsed:.0f} s, about {left:.0f} s left")


def _grid(Wos, gammas) -> list:
    return [(float(w), float(g)) for g in dict.fromkeys(float(g) for g in gammas) for w in Wos]


def _inputs(Wos, gammas, method, num, beta, eps, control) -> dict:
    return {"format": 1, "Wo": [float(w) for w in Wos], "gamma": list(dict.fromkeys(float(g) for g in gammas)),
            "method": method, "numerics": num.as_dict(), "beta": beta, "eps": eps, "control": control}


def read_inputs(folder) -> dict:
    """The inputs of the sweep in `folder` (its sweep.json); InputError when there is none."""
    path = Path(folder) / SWEEP_INPUT
    try:
        d = json.loads(path.read_text())
        Numerics.from_dict(d["numerics"])
        for k in ("Wo", "gamma", "method", "beta", "eps", "control"):
            d[k]
    except FileNotFoundError:
        raise InputError(f"{path} not found: not a sweep folder written by `alefsi sweep` (or written "
                         f"before sweeps could be resumed)") from None
    except (OSError, ValueError, KeyError, TypeError) as exc:
        raise InputError(f"{path} is unreadable: {exc}") from None
    return d


def plan_grid(inputs: dict) -> list:
    """The (Wo, gamma) cases of a sweep's inputs (sweep.json), in the grid's order."""
    return _grid(inputs["Wo"], inputs["gamma"])


def _index(grid) -> dict:
    return {c: i for i, c in enumerate(grid)}


def _nearest(where: dict, Wo: float, gamma: float):
    """The plan's case a row read from a file belongs to (to 1e-9: the CSV has 10 digits), or None."""
    key = min(where, key=lambda c: abs(c[0] - Wo) + abs(c[1] - gamma))
    if abs(key[0] - Wo) > 1e-9 * abs(key[0]) or abs(key[1] - gamma) > 1e-9 * abs(key[1]):
        return None
    return key


def _rows_npz(path: Path, where: dict):
    """index -> row of sweep_profiles.npz (full precision); None when the file is missing, damaged
    or of the older layout without `values`."""
    try:
        with np.load(path, allow_pickle=False) as z:
            if "values" not in z.files:
                return None
            cols = [str(c) for c in z["columns"]]
            Z, P1, values = z["Z"], z["P1"], z["values"]
            validity, reasons = z["validity"], z["validity_reasons"]
    except (OSError, ValueError, KeyError):
        return None
    done = {}
    for k in range(values.shape[0]):
        row = {c: float(values[k, j]) for j, c in enumerate(cols) if c in NUMERIC_COLUMNS}
        row = {**{c: float("nan") for c in OPTIONAL_COLUMNS}, **row}
        key = _nearest(where, row["Wo"], row["gamma"])
        if key is None or set(row) != set(NUMERIC_COLUMNS):
            continue
        row.update(Wo=key[0], gamma=key[1], validity=str(validity[k]),
                   validity_reasons=str(reasons[k]), Z_profile=Z, P1_profile=P1[k])
        done[where[key]] = row
    return done


def _rows_csv(folder: Path, where: dict) -> dict:
    """index -> row of an older sweep folder (sweep.csv, profiles matched by (Wo, gamma)); a row
    whose profile is missing is left out (computed again)."""
    path = folder / SWEEP_CSV
    if not path.exists():
        return {}
    with open(path) as fh:
        rows = list(csv.DictReader(fh))
    prof, Z = {}, None
    try:
        with np.load(folder / SWEEP_ROWS) as z:
            prof = {(float(w), float(g)): p for w, g, p in zip(z["Wo"], z["gamma"], z["P1"])}
            Z = z["Z"]
    except (OSError, ValueError, KeyError):
        pass
    done = {}
    for r in rows:
        if any(k not in r for k in ADDED_COLUMNS):
            continue                                   # an older layout's row: computed again
        try:
            row = {k: float(r.get(k, "nan") if k in OPTIONAL_COLUMNS else r[k])
                   for k in NUMERIC_COLUMNS}
        except (KeyError, ValueError):
            raise InputError(f"{path} is damaged: start the sweep again with --overwrite") from None
        row["validity"], row["validity_reasons"] = r.get("validity", ""), r.get("validity_reasons", "")
        key = _nearest(where, row["Wo"], row["gamma"])
        p = None if key is None else next((v for c, v in prof.items()
                                           if _nearest({key: 0}, *c) is not None), None)
        if key is None or p is None or Z is None:
            continue
        row.update(Wo=key[0], gamma=key[1], Z_profile=Z, P1_profile=p)
        done[where[key]] = row
    return done


def _check_method(grid, method, num, beta, eps, control) -> None:
    """What the method cannot honour (alefsi.config.validate.check_run) is refused before any case
    runs, on the first case of the grid that can be built (a case that cannot gets its row)."""
    for Wo, g in grid:
        try:
            case = _case(Wo, g, beta, eps, control)
        except ValueError:
            continue
        check_run(case, num, method)
        return


def read_rows(folder, grid) -> dict:
    """index in `grid` -> row of the cases the sweep folder holds (every column at full precision,
    the profiles), from sweep_profiles.npz, or for a folder of an older layout from sweep.csv."""
    folder, where = Path(folder), _index(grid)
    rows = _rows_npz(folder / SWEEP_ROWS, where)
    return rows if rows is not None else _rows_csv(folder, where)


def progress(folder) -> tuple:
    """(cases done, cases planned) of the sweep folder, the rows counted against the plan in its
    sweep.json; (0, None) when it holds no readable sweep.json."""
    try:
        grid = plan_grid(read_inputs(folder))
    except InputError:
        return 0, None
    return len(read_rows(folder, grid)), len(grid)


def sweep(Wos, gammas, *, method="perturbation", numerics=None, beta=0.0034, eps=None, out=None,
          log=print, control="pressure", jobs: int = 1, resume: bool = False,
          overwrite: bool = False, engine: str = "local", comm_self: bool = False) -> list:
    """Every (Wo, gamma) of the grid, gamma outer and Wo inner; rows as dicts (COLUMNS + the profile
    arrays Z_profile, P1_profile).  log(msg) receives one progress line per case (count, percentage,
    elapsed, estimated time left).  jobs > 1: the gamma values (one mesh each) are shared among
    `jobs` processes; the rows are the serial sweep's, in its order.  engine="mpi": under mpiexec,
    rank 0 schedules the meshes' groups on the other ranks (every rank calls sweep; the workers get
    None).  comm_self: this process is an MPI worker with a sweep of its own (every dolfin object on
    MPI.comm_self).  out: the sweep folder (module docstring; resume / overwrite)."""
    if engine == "mpi":
        return executors.mpi_root(lambda pool: _sweep(Wos, gammas, method, numerics, beta, eps, out,
                                                       log, control, jobs, resume, overwrite, pool))
    if engine != "local":
        raise InputError(f"engine must be one of {executors.ENGINES} (got {engine!r})")
    return _sweep(Wos, gammas, method, numerics, beta, eps, out, log, control, jobs, resume, overwrite,
                  comm="self" if comm_self else None)


def _sweep(Wos, gammas, method, numerics, beta, eps, out, log, control, jobs, resume, overwrite,
           pool=None, comm=None) -> list:
    num = preset("fast") if numerics is None else numerics
    if jobs < 1:
        raise InputError(f"jobs must be >= 1 (got {jobs})")
    grid = _grid(Wos, gammas)
    if len(set(grid)) != len(grid):
        raise InputError("the sweep's grid repeats a (Wo, gamma) case: give each value once")
    _check_method(grid, method, num, beta, eps, control)
    inputs = _inputs(Wos, gammas, method, num, beta, eps, control)
    if out is None:
        return _compute(grid, inputs, {}, None, jobs, log, pool, comm)
    out = Path(out)
    with FolderLock(out, "sweep folder"):
        done = _prepare(out, inputs, grid, resume, overwrite)
        if done:
            log(f"[sweep] {len(done)} of {len(grid)} cases done before; computing the other "
                f"{len(grid) - len(done)}")
        try:
            rows = _compute(grid, inputs, done, out, jobs, log, pool, comm)
            write(rows, out, inputs["Wo"], inputs["gamma"])
        except OSError as exc:                  # a full disk: the message says what is kept
            if exc.errno not in FULL:
                raise
            k, n = progress(out)
            exc.kept = (f"{getattr(exc, 'kept', None) or 'not written'}; {k} of {n} cases are kept in "
                        f"{out / SWEEP_ROWS} and {SWEEP_CSV}: free space, then `alefsi sweep --resume "
                        f"{out}`")
            raise
    return rows


def _prepare(out: Path, inputs: dict, grid, resume: bool, overwrite: bool) -> dict:
    """Check the folder and write sweep.json; the rows done before (resume)."""
    has = (out / SWEEP_INPUT).exists() or (out / SWEEP_CSV).exists()
    if resume:
        old = read_inputs(out)
        if {k: v for k, v in old.items() if k != "provenance"} != \
                json.loads(json.dumps(inputs, default=json_default)):
            raise InputError(f"{out}: resume=True with other inputs than its {SWEEP_INPUT}")
        return read_rows(out, grid)
    if has and not overwrite:
        n = count_rows(out)
        what = f" ({n} cases done)" if n is not None else ""
        raise RunExistsError(f"{out} holds a sweep{what}: continue it with `alefsi sweep --resume "
                             f"{out}`, choose another --out, or give --overwrite to replace it")
    for name in (SWEEP_CSV, SWEEP_ROWS, *MAPS):
        (out / name).unlink(missing_ok=True)
    write_json_atomic(out / SWEEP_INPUT, {**inputs, "provenance": provenance()})
    return {}


def count_rows(out: Path):
    """The rows of DIR/sweep.csv (None without one), read as lines: a message must not fail on a
    damaged file."""
    try:
        return max(0, len((out / SWEEP_CSV).read_text().splitlines()) - 1)
    except OSError:
        return None


def _groups(grid, todo, inputs, comm=None) -> list:
    spec = {k: inputs[k] for k in ("method", "numerics", "beta", "eps", "control")}
    spec["comm"] = comm
    by_gamma = {}
    for i in todo:
        by_gamma.setdefault(grid[i][1], []).append((i, *grid[i]))
    return [Group(cases=c, spec=spec) for c in by_gamma.values()]


def _compute(grid, inputs, done: dict, out, jobs: int, log, pool=None, comm=None) -> list:
    """The missing rows (one group per mesh), the partial files rewritten as they arrive; on an
    interruption (Ctrl-C, a failure) the finished rows are written before the error goes on."""
    rows = dict(done)
    todo = [i for i in range(len(grid)) if i not in rows]
    t0, n, k = time.perf_counter(), len(todo), [0]
    last = [time.monotonic()]

    def on_row(index, row):
        rows[index] = row
        k[0] += 1
        log(_progress(k[0], n, row, t0))
        if out is not None and time.monotonic() - last[0] >= WRITE_EVERY_S:
            _write_rows([rows[i] for i in sorted(rows)], out)
            last[0] = time.monotonic()

    groups = _groups(grid, todo, inputs, comm="self" if pool is not None else comm)
    try:
        if pool is not None:
            executors.run_mpi(groups, run_group, on_row, pool)
        elif jobs > 1 and len(groups) > 1:
            executors.run_pool(groups, run_group, on_row, jobs)
        else:
            executors.run_local(groups, run_group, on_row)
    finally:
        if out is not None and len(rows) > len(done):
            _write_rows([rows[i] for i in sorted(rows)], out)
    return [rows[i] for i in sorted(rows)]


def _write_rows(rows, out: Path) -> list:
    """sweep_profiles.npz (every row at full precision), then sweep.csv, each atomically: the CSV
    never holds a row the .npz lacks."""
    paths = [out / SWEEP_ROWS, out / SWEEP_CSV]
    if rows:
        write_npz_atomic(paths[0], Wo=[r["Wo"] for r in rows], gamma=[r["gamma"] for r in rows],
                         Z=rows[0]["Z_profile"], P1=np.vstack([r["P1_profile"] for r in rows]),
                         columns=np.array(NUMERIC_COLUMNS),
                         values=np.array([[float(r[k]) for k in NUMERIC_COLUMNS] for r in rows]),
                         validity=np.array([str(r.get("validity", "")) for r in rows]),
                         validity_reasons=np.array([str(r.get("validity_reasons", "")) for r in rows]))
    buf = io.StringIO(newline="")
    w = csv.DictWriter(buf, fieldnames=COLUMNS)
    w.writeheader()
    for r in rows:
        w.writerow({k: (f"{r[k]:.10g}" if isinstance(r.get(k), float) else r.get(k, "")) for k in COLUMNS})
    write_bytes_atomic(paths[1], buf.getvalue().encode())
    return paths if rows else paths[1:]


def write(rows, out, Wos=None, gammas=None) -> list:
    """DIR/sweep_profiles.npz, DIR/sweep.csv and the map DIR/sweep_map.png, .pdf (its cells from
    the plan's Wos x gammas when given); returns the paths."""
    out = Path(out)
    out.mkdir(parents=True, exist_ok=True)
    paths = _write_rows(rows, out)
    from alefsi.figures.sweep_map import plot_map  # matplotlib: only when drawn
    return [*paths, *plot_map(rows, out / "sweep_map", Wos=Wos, gammas=gammas)]
