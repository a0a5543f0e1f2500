"""`alefsi simulate` argument parsing. dolfin is imported only inside the command handler.

The numerics flags are built from the fields of alefsi.config.case.Numerics that carry CLI metadata (one
table: the dataclass), so a new Numerics field is a new flag without touching this module.
"""
from __future__ import annotations

import dataclasses
import typing

from alefsi.errors import CLIError


def numerics_flags():
    """(argparse dest, Numerics field, its CLI metadata) for every numerics flag."""
    from alefsi.config.case import Numerics
    out = []
    for f in dataclasses.fields(Numerics):
        meta = f.metadata.get("cli")
        if meta is None:
            continue
        flag = meta["flag"] or "--" + f.name.replace("_", "-")
        out.append((flag[2:].replace("-", "_"), f, meta))
    return out


def flag_of() -> dict:
    """Numerics field -> its `alefsi simulate` flag (for messages)."""
    return {f.name: meta["flag"] or "--" + f.name.replace("_", "-") for _, f, meta in numerics_flags()}


def _arg_type(f, meta):
    if meta["parse"] is not None:
        parse = meta["parse"]

        def typed(text):                     # argparse shows an ArgumentTypeError's own message
            try:
                return parse(text)
            except ValueError as exc:
                import argparse
                raise argparse.ArgumentTypeError(str(exc)) from None
        typed.__name__ = f.name
        return typed
    from alefsi.config.case import Numerics
    t = typing.get_type_hints(Numerics)[f.name]
    args = [a for a in typing.get_args(t) if a is not type(None)]
    return args[0] if args else t


def add_simulate_parser(sub):
    p = sub.add_parser("simulate", help="ALE-FSI finite-element simulation (needs dolfin; default preset fast)",
                       description="Run the ALE-FSI model (paper Sec. IV) for one (Wo, gamma) case and "
                                   "write summary.json, series.npz and run.log to --out.")
    p.add_argument("--Wo", type=float, default=None,
                   help="Womersley number (required unless --resume or a device in physical units)")
    p.add_argument("--gamma", type=float, default=None,
                   help="elastoviscous number (required unless --resume or physical units)")
    p.add_argument("--beta", type=float, default=None,
                   help="compliance number (default: the paper's dimensional case, beta ~ 0.0034)")
    p.add_argument("--nu", type=float, default=None, help="Poisson ratio (default 0.45)")
    p.add_argument("--eps", type=float, default=None,
                   help="aspect ratio eps_f = eps_s (default: the paper's h0/l at this gamma)")
    p.add_argument("--method", choices=["time", "perturbation"], default="time",
                   help="time (default: time stepping) or perturbation (the O(beta) FEM: the periodic "
                        "primary state and the streaming mean from two linear solves, no time steps)")
    p.add_argument("--control", choices=["pressure", "flow"], default="pressure",
                   help="inlet condition: pressure amplitude p0 (the paper's) or flow-rate amplitude "
                        "q0 (Appendix B; --method perturbation only; --beta is then C_W mu_f q0/(eps "
                        "h0^3))")
    p.add_argument("--theory", choices=["paper", "published-script"], default="paper",
                   help="the RMSEs against the paper's equations (default) or the published script's "
                        "theory (no vartheta term)")
    p.add_argument("--preset", default="fast",
                   help="numerics preset: fast (default: BDF2, kept LU factors, ~1e4 cells, stops on "
                        "cycle convergence), paper (the published, faithful setting), coarse, quick, tiny")
    import argparse
    for dest, f, meta in numerics_flags():
        flag = "--" + dest.replace("_", "-") if meta["flag"] is None else meta["flag"]
        if _arg_type(f, meta) is bool:           # --name / --no-name
            p.add_argument(flag, dest=dest, action=argparse.BooleanOptionalAction, default=None,
                           help=meta["help"])
            continue
        p.add_argument(flag, dest=dest, type=_arg_type(f, meta), choices=meta["choices"],
                       default=None, help=meta["help"])
    p.add_argument("--out", default=None, help="run directory (required unless --resume)")
    p.add_argument("--resume", metavar="DIR", default=None,
                   help="continue the killed (or failed) run in DIR from its checkpoint, with the "
                        "inputs of its run.json; only --max-retries and --progress-every may change")
    p.add_argument("--overwrite", action="store_true",
                   help="replace a finished run or a resumable checkpoint in --out (never done "
                        "without this flag)")
    p.add_argument("--no-compare", action="store_true", help="skip the theory comparison")
    p.add_argument("--quiet", action="store_true",
                   help="no progress on the terminal (the warnings known before the run, and errors, "
                        "still go to stderr)")
    from .dimensional import add_dimensional_flags
    add_dimensional_flags(p, skip=("nu",), title="a device in physical units (SI; instead of --Wo "
                          "--gamma --beta --eps; --nu is the layer's Poisson ratio)")
    p.set_defaults(func=_cmd_simulate)
    return p


def _numerics(args):
    from alefsi.config.case import PRESETS, preset
    if args.preset not in PRESETS:
        raise CLIError(f"--preset must be one of {', '.join(sorted(PRESETS))} (got {args.preset!r})")
    from .inputs import flag_message, ignored_flags
    given = {f.name: getattr(args, dest) for dest, f, _ in numerics_flags()
             if getattr(args, dest) is not None}
    kw = dict(given)
    if args.resolution is not None and args.mesh is None:
        kw["mesh"] = "mshr"
    try:
        num = preset(args.preset, **kw)     # Numerics validates (ValueError names the field)
    except ValueError as exc:
        raise CLIError(flag_message(str(exc), flag_of())) from None
    implied = {"mesh": "--resolution"} if "mesh" in kw and "mesh" not in given else {}
    ignored_flags(given, num, flag_of(), implied=implied)
    return num


def _case(args):
    from . import inputs
    from alefsi.config.case import Case
    from .dimensional import given_dimensional, physical_case
    pc = physical_case(args)
    if pc is not None:
        clash = [f"--{k}" for k in ("Wo", "gamma", "beta", "eps") if getattr(args, k) is not None]
        if clash:
            raise CLIError(f"give the device either by its groups (--Wo --gamma [--beta --eps --nu]) "
                           f"or in physical units ({' '.join(given_dimensional(args))} ...), not "
                           f"both: drop {' '.join(clash)}")
        d = pc.dimensionless()
        return Case.from_physical(pc, label=f"Wo={d.Wo:.4g} gamma={d.gamma:.4g} (physical units)")
    inputs.finite_positive("--Wo", args.Wo)
    inputs.finite_positive("--gamma", args.gamma)
    if args.beta is not None:
        inputs.open_unit("--beta", args.beta, "the compliance number beta = C_W p0/h0")
    if args.eps is not None:
        inputs.open_unit("--eps", args.eps, "the aspect ratio h0/l")
    if args.nu is not None:
        inputs.poisson("--nu", args.nu)
    flow = getattr(args, "control", "pressure") == "flow"
    if args.beta is None and args.nu is None and args.eps is None and not flow:
        return Case.paper(args.Wo, args.gamma)
    kw = {"control": "flow"} if flow else {}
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
    from alefsi.timedomain.checkpoint import NON_ARITHMETIC, read_run_input
    from alefsi.errors import CheckpointError
    from .dimensional import given_dimensional
    flags = {dest: f.name for dest, f, _ in numerics_flags()}
    given = [f"--{k.replace('_', '-')}" for k in ("Wo", "gamma", "beta", "nu", "eps", "out", *flags)
             if flags.get(k) not in NON_ARITHMETIC and getattr(args, k) is not None]
    given += given_dimensional(args) + (["--overwrite"] if args.overwrite else [])
    if given or args.preset != "fast":
        raise CLIError(f"--resume takes the case and numerics from DIR/run.json; drop "
                       f"{' '.join(given) or '--preset'}")
    d = Path(args.resume)
    if not d.is_dir():
        raise CLIError(f"--resume {d}: no such folder" if not d.exists() else
                       f"--resume {d} is a file, not a run folder")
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
    from alefsi.perturbation.solver import simulate_perturbation
    res = simulate_perturbation(case, numerics, out=out, quiet=args.quiet, compare=not args.no_compare,
                                theory=args.theory)
    s = res.summary
    rm = {k: v for k, v in s.get("rmse", {}).items() if k.startswith("rmse") and isinstance(v, float)}
    print(json.dumps({"run_dir": str(res.run_dir), "method": "perturbation", "cells": s["mesh"]["cells"],
                      "wall_time_s": round(s["wall_time_s"], 2), "Q1_sim": s["Q1_in_sim"], "rmse": rm},
                     indent=1))
    return 0


def _new_run(args):
    """(case, numerics, out) of a new run, every input checked before dolfin is imported."""
    from alefsi.timedomain.checkpoint import refuse_to_overwrite
    from .inputs import output_dir
    from .dimensional import given_dimensional
    need = ("out",) if given_dimensional(args) else ("Wo", "gamma", "out")
    missing = [f"--{k}" for k in need if getattr(args, k) is None]
    if missing:
        raise CLIError(f"the following arguments are required: {', '.join(missing)} (or --resume "
                       f"DIR; or a device in physical units: --h0 --b0 --l ...)")
    case, numerics = _case(args), _numerics(args)
    out = output_dir(args.out, "--out")
    refuse_to_overwrite(out, args.overwrite)          # RunExistsError: exit 2, nothing touched
    return case, numerics, out


def _warn_up_front(case, numerics, quiet: bool) -> None:
    """With --quiet the run prints nothing: its warnings go to stderr here (they are in run.log and
    summary.json either way)."""
    if not quiet:
        return                                 # the run logs them on the terminal as it starts
    import sys
    from alefsi.config.validate import resolution_warnings
    for msg in resolution_warnings(case, numerics):
        print(f"alefsi: warning: {msg}", file=sys.stderr)


def _rank0() -> bool:
    import dolfin
    return dolfin.MPI.rank(dolfin.MPI.comm_world) == 0


def _cmd_simulate(args):
    import json
    import sys
    from alefsi.errors import CheckpointError, RunExistsError, SolverError
    if args.resume is not None:
        r = _resumed(args)
        if r is None:
            print(f"alefsi: {args.resume} holds a complete run (summary.json); nothing to resume")
            return 0
        (case, numerics, out), resume = r, True
    else:
        (case, numerics, out), resume = _new_run(args), False
    _warn_up_front(case, numerics, args.quiet)
    if args.method == "perturbation":
        return _perturbation(args, case, numerics, out, resume)
    from alefsi.timedomain.loop import simulate        # imports dolfin lazily
    try:
        res = simulate(case, numerics, out=out, quiet=args.quiet, compare=not args.no_compare,
                       resume=resume, overwrite=args.overwrite, theory=args.theory)
    except (CheckpointError, RunExistsError, ValueError) as exc:   # inputs (e.g. MPI limits): 2
        raise CLIError(str(exc)) from None
    except OSError:                        # a file of the run cannot be written: exit 2, named
        raise
    except SolverError as exc:
        if _rank0():
            print(f"alefsi: simulation failed: {exc}", file=sys.stderr)
        return 1
    except Exception as exc:                  # any other failure of the run: run.log has the story
        if _rank0():
            print(f"alefsi: simulation failed: {type(exc).__name__}: {exc} (traceback in "
                  f"{out}/run.log)", file=sys.stderr)
        return 1
    if res.run_dir is None and out is not None:       # an MPI rank other than 0: rank 0 reports
        return 0
    s = res.summary
    rm = {k: v for k, v in s.get("rmse", {}).items() if k.startswith("rmse") and isinstance(v, float)}
    print(json.dumps({"run_dir": str(res.run_dir), "steps": s["steps"], "cells": s["mesh"]["cells"],
                      "wall_time_s": round(s["wall_time_s"], 2), "rmse": rm}, indent=1))
    return 0
