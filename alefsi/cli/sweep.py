"""`alefsi sweep`: a grid of (Wo, gamma) cases (alefsi.pipeline.sweep), resumable.  dolfin is imported
by the runs only."""
from __future__ import annotations

import sys

from alefsi.config.numerics import Numerics
from alefsi.config.presets import PRESETS, preset
from alefsi.errors import CLIError
from alefsi.pipeline.executors import ENGINES
from alefsi.config.methods import METHODS, spec
from alefsi.pipeline.sweep import SWEEP_INPUT, progress, read_inputs, sweep

from .exitcodes import interrupted_code
from .inputs import (
    RANGE_HELP,
    finite_positive,
    jobs_count,
    open_unit,
    output_dir,
    parse_range,
    resume_folder,
)

__all__ = ["add_sweep_parser"]

_GRID_FLAGS = ("Wo", "gamma", "out")
_DEFAULTS = {"method": "perturbation", "beta": 0.0034, "eps": None, "preset": "fast", "control": "pressure"}


def add_sweep_parser(sub):
    p = sub.add_parser("sweep", help="a grid of (Wo, gamma) cases -> sweep.csv + map (resumable)",
                       description="Run every (Wo, gamma) of the grid with one method, reusing meshes "
                                   "and compiled forms; write OUT/sweep.csv (rows as cases finish), "
                                   "OUT/sweep_profiles.npz and OUT/sweep_map.png/.pdf (RMSE of theory "
                                   "vs FEM over the grid, the paper's cases marked).")
    p.add_argument("--method", choices=list(METHODS), default=None,
                   help="; ".join(f"{k}: {m.summary}" for k, m in METHODS.items())
                   + " (default perturbation)")
    p.add_argument("--Wo", default=None, help=f"Womersley numbers: {RANGE_HELP}")
    p.add_argument("--gamma", default=None, help=f"elastoviscous numbers: {RANGE_HELP}")
    p.add_argument("--beta", type=float, default=None, help="compliance number (default 0.0034)")
    p.add_argument("--eps", type=float, default=None,
                   help="aspect ratio eps_f = eps_s (default: the paper's h0/l at each gamma)")
    p.add_argument("--preset", default=None, help="numerics preset (default fast)")
    p.add_argument("--control", choices=["pressure", "flow"], default=None,
                   help="inlet condition (flow: Appendix B; methods: " + ", ".join(
                       k for k, m in METHODS.items() if m.solves("flow")) + ")")
    p.add_argument("--out", default=None, help="output folder (required unless --resume)")
    p.add_argument("--resume", metavar="DIR", default=None,
                   help="continue the interrupted sweep in DIR: only the cases its sweep.csv lacks "
                        "are computed, with the inputs of its sweep.json")
    p.add_argument("--overwrite", action="store_true",
                   help="replace the sweep in --out (never done without this flag)")
    p.add_argument("--jobs", type=int, default=1,
                   help="processes: the gamma values (one mesh each) are shared among them")
    p.add_argument("--engine", choices=list(ENGINES), default="local",
                   help="local (default: this process, or --jobs spawned processes) or mpi (under "
                        "`mpiexec -n N`: rank 0 schedules, N-1 ranks compute, on one machine or across "
                        "nodes; docs/cluster.md)")
    p.add_argument("--quiet", action="store_true")
    p.set_defaults(func=_cmd_sweep)
    return p


def _new(args) -> dict:
    missing = [f"--{k}" for k in _GRID_FLAGS if getattr(args, k) is None]
    if missing:
        raise CLIError(f"the following arguments are required: {', '.join(missing)} (or --resume DIR)")
    v = {k: (getattr(args, k) if getattr(args, k) is not None else d) for k, d in _DEFAULTS.items()}
    if v["preset"] not in PRESETS:
        raise CLIError(f"--preset must be one of {', '.join(sorted(PRESETS))} (got {v['preset']!r})")
    Wos, gammas = parse_range(args.Wo, "--Wo"), parse_range(args.gamma, "--gamma")
    finite_positive("--Wo", Wos)
    finite_positive("--gamma", gammas)
    open_unit("--beta", v["beta"])
    if v["eps"] is not None:
        open_unit("--eps", v["eps"])
    m = spec(v["method"])
    if not m.solves(v["control"]):
        raise CLIError(f"--control {v['control']}: --method {v['method']} solves "
                       f"{' and '.join(m.controls)} control only")
    if args.jobs > 1 and m.problem is None:
        raise CLIError("--jobs needs a frequency-domain method (time-domain sweeps run one case at a "
                       "time)")
    return dict(Wos=Wos, gammas=gammas, method=v["method"], numerics=preset(v["preset"]),
                beta=v["beta"], eps=v["eps"], control=v["control"], out=output_dir(args.out, "--out", args.new_folders))


def _resumed(args) -> dict:
    given = [f"--{k}" for k in (*_GRID_FLAGS, *_DEFAULTS) if getattr(args, k) is not None]
    if given or args.overwrite:
        raise CLIError(f"--resume takes the grid and inputs from DIR/{SWEEP_INPUT}; drop "
                       f"{' '.join(given or ['--overwrite'])}")
    d = resume_folder(args.resume, "sweep folder")
    old = read_inputs(d)
    return dict(Wos=old["Wo"], gammas=old["gamma"], method=old["method"],
                numerics=Numerics.from_dict(old["numerics"]), beta=old["beta"], eps=old["eps"],
                control=old["control"], out=d)


def verdict_counts(rows) -> str:
    """'15 are outside the model's range, 45 need caution' (each verdict counted apart; '' when
    every case is ok; failed cases are reported one by one)."""
    words = {"outside": "{} outside the model's range", "caution": "{} to be read with caution"}
    n = {v: sum(r.get("validity") == v for r in rows) for v in words}
    other = sum(r.get("validity") not in ("", "ok", "failed", *words) for r in rows)
    parts = [words[v].format(k) for v, k in n.items() if k]
    parts += [f"{other} with another verdict"] if other else []
    return ", ".join(parts)


def _cmd_sweep(args):
    kw = _resumed(args) if args.resume is not None else _new(args)
    jobs_count(args.jobs)
    if args.engine == "mpi" and args.jobs > 1:
        raise CLIError("--jobs is for --engine local: under --engine mpi the ranks of mpiexec -n N compute")
    out = kw["out"]
    n = len(kw["Wos"]) * len(dict.fromkeys(float(g) for g in kw["gammas"]))
    try:
        rows = sweep(**kw, log=(lambda m: None) if args.quiet else print, jobs=args.jobs,
                     resume=args.resume is not None, overwrite=args.overwrite, engine=args.engine)
    except KeyboardInterrupt as exc:
        done = progress(out)[0]
        print(f"alefsi: sweep interrupted: {done} of {n} cases are in {out}/sweep.csv; continue "
              f"with `alefsi sweep --resume {out}`", file=sys.stderr)
        return interrupted_code(exc)
    if rows is None:                               # an MPI worker rank: rank 0 reports
        return 0
    failed = [r for r in rows if r.get("validity") == "failed"]
    for r in failed:
        print(f"alefsi: case Wo={r['Wo']:g} gamma={r['gamma']:g} failed: {r['validity_reasons']}",
              file=sys.stderr)
    said = verdict_counts(rows)
    if said:
        print(f"alefsi: warning: of {len(rows)} cases, {said} (column 'validity' of {out}/sweep.csv; "
              f"docs/validity.md)", file=sys.stderr)
    print(f"sweep: {len(rows)} cases -> {out}/sweep.csv, {out}/sweep_map.png"
          + (f" ({len(failed)} failed: their rows say why)" if failed else ""))
    return 1 if failed else 0


