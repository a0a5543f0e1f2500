"""`alefsi simulate` argument parsing. dolfin is imported only inside the command handler.

The numerics flags are built from the fields of alefsi.case.Numerics that carry CLI metadata (one
table: the dataclass), so a new Numerics field is a new flag without touching this module.
"""
from __future__ import annotations

import dataclasses
import typing

from .errors import CLIError


def numerics_flags():
    """(argparse dest, Numerics field, its CLI metadata) for every numerics flag."""
    from .case import Numerics
    out = []
    for f in dataclasses.fields(Numerics):
        meta = f.metadata.get("cli")
        if meta is None:
            continue
        flag = meta["flag"] or "--" + f.name.replace("_", "-")
        out.append((flag[2:].replace("-", "_"), f, meta))
    return out


def _arg_type(f, meta):
    if meta["parse"] is not None:
        return meta["parse"]
    from .case import Numerics
    t = typing.get_type_hints(Numerics)[f.name]
    args = [a for a in typing.get_args(t) if a is not type(None)]
    return args[0] if args else t


def add_simulate_parser(sub):
    p = sub.add_parser("simulate", help="ALE-FSI finite-element simulation (needs dolfin; default preset fast)",
                       description="Run the ALE-FSI model (paper Sec. IV) for one (Wo, gamma) case and "
                                   "write summary.json, series.npz and run.log to --out.")
    p.add_argument("--Wo", type=float, default=None, help="Womersley number (required unless --resume)")
    p.add_argument("--gamma", type=float, default=None,
                   help="elastoviscous number (required unless --resume)")
    p.add_argument("--beta", type=float, default=None,
                   help="compliance number (default: the paper's dimensional case, beta ~ 0.0034)")
    p.add_argument("--nu", type=float, default=None, help="Poisson ratio (default 0.45)")
    p.add_argument("--eps", type=float, default=None,
                   help="aspect ratio eps_f = eps_s (default: the paper's h0/l at this gamma)")
    p.add_argument("--method", choices=["time", "perturbation"], default="time",
                   help="time (default: time stepping) or perturbation (the O(beta) FEM: the periodic "
                        "primary state and the streaming mean from two linear solves, no time steps)")
    p.add_argument("--preset", default="fast",
                   help="numerics preset: fast (default: BDF2, kept LU factors, ~1e4 cells, stops on "
                        "cycle convergence), paper (the published, faithful setting), coarse, quick, tiny")
    for dest, f, meta in numerics_flags():
        p.add_argument("--" + dest.replace("_", "-") if meta["flag"] is None else meta["flag"],
                       dest=dest, type=_arg_type(f, meta), choices=meta["choices"], default=None,
                       help=meta["help"])
    p.add_argument("--out", default=None, help="run directory (required unless --resume)")
    p.add_argument("--resume", metavar="DIR", default=None,
                   help="continue the killed (or failed) run in DIR from its checkpoint, with the "
                        "inputs of its run.json; only --max-retries and --progress-every may change")
    p.add_argument("--no-compare", action="store_true", help="skip the theory comparison")
    p.add_argument("--quiet", action="store_true")
    p.set_defaults(func=_cmd_simulate)
    return p


def _numerics(args):
    from .case import PRESETS, preset
    if args.preset not in PRESETS:
        raise CLIError(f"--preset must be one of {', '.join(sorted(PRESETS))} (got {args.preset!r})")
    kw = {f.name: getattr(args, dest) for dest, f, _ in numerics_flags()
          if getattr(args, dest) is not None}
    if args.resolution is not None and args.mesh is None:
        kw["mesh"] = "mshr"
    return preset(args.preset, **kw)        # Numerics validates (ValueError names the field)


def _case(args):
    from .case import Case
    if args.beta is None and args.nu is None and args.eps is None:
        return Case.paper(args.Wo, args.gamma)
    kw = {}
    if args.beta is not None:
        kw["beta"] = args.beta
    if args.nu is not None:
        kw["nu"] = args.nu
    if args.eps is not None:
        kw["eps_f"] = args.eps
    return Case.from_dimensionless(args.Wo, args.gamma, label=f"Wo={args.Wo:g} gamma={args.gamma:g}",
                                   **kw)


def _resumed(args):
    """(case, numerics, run dir) of --resume DIR, or None when DIR holds a complete run."""
    from pathlib import Path
    from .checkpoint import NON_ARITHMETIC, read_run_input
    from .errors import CheckpointError
    flags = {dest: f.name for dest, f, _ in numerics_flags()}
    given = [f"--{k.replace('_', '-')}" for k in ("Wo", "gamma", "beta", "nu", "eps", "out", *flags)
             if flags.get(k) not in NON_ARITHMETIC and getattr(args, k) is not None]
    if given or args.preset != "fast":
        raise CLIError(f"--resume takes the case and numerics from DIR/run.json; drop "
                       f"{' '.join(given) or '--preset'}")
    d = Path(args.resume)
    if (d / "summary.json").is_file():
        return None
    try:
        case, numerics = read_run_input(d)
    except CheckpointError as exc:
        raise CLIError(str(exc))
    # settings that do not change the arithmetic may be changed on resume
    over = {flags[k]: getattr(args, k) for k in flags
            if flags[k] in NON_ARITHMETIC and getattr(args, k) is not None}
    return case, (numerics.with_(**over) if over else numerics), d


# numerics flags the perturbation method has no use for (time stepping and its solvers)
TIME_ONLY = ("cycles", "stop_tol", "scheme", "newton", "lu_method", "inner_rtol", "init",
             "checkpoint_every", "max_retries", "progress_every", "mesh_predictor", "coupling_test",
             "newton_atol_si", "solid_target")


def _perturbation(args, case, numerics, out, resume):
    import json
    import sys
    if resume:
        raise CLIError("--resume is for time-domain runs (the perturbation method has no steps)")
    if numerics.xdmf_phases or numerics.write_published_layout:
        raise CLIError("--method perturbation writes summary.json, series.npz and snapshot_T0.npz "
                       "only: drop --xdmf-phases / --write-published-layout (or use --preset fast)")
    ignored = [dest for dest, f, _ in numerics_flags()
               if f.name in TIME_ONLY and getattr(args, dest) is not None]
    for dest in ignored:
        print(f"alefsi: warning: --{dest.replace('_', '-')} does nothing with --method perturbation "
              f"(no time steps; --steps-per-cycle still sets the stabilisation's dt)", file=sys.stderr)
    from .perturbation import simulate_perturbation
    res = simulate_perturbation(case, numerics, out=out, quiet=args.quiet, compare=not args.no_compare)
    s = res.summary
    rm = {k: v for k, v in s.get("rmse", {}).items() if k.startswith("rmse") and isinstance(v, float)}
    print(json.dumps({"run_dir": str(res.run_dir), "method": "perturbation", "cells": s["mesh"]["cells"],
                      "wall_time_s": round(s["wall_time_s"], 2), "Q1_sim": s["Q1_in_sim"], "rmse": rm},
                     indent=1))
    return 0


def _cmd_simulate(args):
    import json
    from .errors import CheckpointError, SolverError
    if args.resume is not None:
        r = _resumed(args)
        if r is None:
            print(f"alefsi: {args.resume} holds a complete run (summary.json); nothing to resume")
            return 0
        (case, numerics, out), resume = r, True
    else:
        missing = [f"--{k}" for k in ("Wo", "gamma", "out") if getattr(args, k) is None]
        if missing:
            raise CLIError(f"the following arguments are required: {', '.join(missing)} (or --resume DIR)")
        case, numerics, out, resume = _case(args), _numerics(args), args.out, False
    if args.method == "perturbation":
        return _perturbation(args, case, numerics, out, resume)
    from .timeloop import simulate        # imports dolfin lazily
    try:
        res = simulate(case, numerics, out=out, quiet=args.quiet, compare=not args.no_compare,
                       resume=resume)
    except CheckpointError as exc:
        raise CLIError(str(exc))
    except SolverError as exc:
        import dolfin
        if dolfin.MPI.rank(dolfin.MPI.comm_world) == 0:
            print(f"alefsi: simulation failed: {exc}")
        return 1
    if res.run_dir is None and out is not None:       # an MPI rank other than 0: rank 0 reports
        return 0
    s = res.summary
    rm = {k: v for k, v in s.get("rmse", {}).items() if k.startswith("rmse") and isinstance(v, float)}
    print(json.dumps({"run_dir": str(res.run_dir), "steps": s["steps"], "cells": s["mesh"]["cells"],
                      "wall_time_s": round(s["wall_time_s"], 2), "rmse": rm}, indent=1))
    return 0
