"""`alefsi simulate` argument parsing. dolfin is imported only inside the command handler."""
from __future__ import annotations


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
    p.add_argument("--preset", default="fast",
                   help="numerics preset: fast (default: BDF2, kept LU factors, ~8e3 cells, stops on "
                        "cycle convergence), paper (the published, faithful setting), coarse, quick, tiny")
    p.add_argument("--mesh", choices=["structured", "mshr"], default=None)
    p.add_argument("--resolution", type=int, default=None,
                   help="mshr resolution (implies --mesh mshr unless --mesh is given)")
    p.add_argument("--nz", type=int, default=None, help="structured mesh: cells along Z")
    p.add_argument("--ny-fluid", type=int, default=None, help="structured mesh: rows in the fluid")
    p.add_argument("--ny-solid", type=int, default=None, help="structured mesh: rows in the solid")
    p.add_argument("--grade-z", type=float, default=None,
                   help="structured mesh: axial grading toward inlet/outlet, a in [0, 1) (end cells "
                        "(1-a)/(1+a) of the middle ones)")
    p.add_argument("--grade-y", type=float, default=None,
                   help="structured mesh: fluid rows graded toward the walls, a in [0, 1)")
    p.add_argument("--steps-per-cycle", type=int, default=None)
    p.add_argument("--cycles", type=int, default=None)
    p.add_argument("--stop-tol", type=float, default=None,
                   help="stop when max_Z |<P>_c - <P>_(c-1)|/p0 < tol")
    p.add_argument("--scheme", choices=["be", "bdf2"], default=None,
                   help="time scheme (be: the paper's backward Euler)")
    p.add_argument("--newton", choices=["faithful", "reuse-lu"], default=None,
                   help="Newton: faithful (new LU every iteration) or reuse-lu (kept LU factors)")
    p.add_argument("--lu-method", choices=["mumps", "umfpack", "superlu", "petsc", "default"],
                   default=None, help="LU package for --newton reuse-lu")
    p.add_argument("--inner-rtol", type=float, default=None,
                   help="residual reduction of each Newton solve inside a coupling iteration")
    p.add_argument("--init", choices=["rest", "theory"], default=None,
                   help="start from rest (the paper's) or from the theory's periodic primary state")
    p.add_argument("--inlet", choices=["neumann", "dirichlet-p"], default=None)
    p.add_argument("--solid", choices=["neohookean", "svk"], default=None)
    p.add_argument("--stations", type=int, default=None, help="sampling stations along Z (default 201)")
    p.add_argument("--xdmf-phases", default=None,
                   help="comma-separated phases T in [0, 2pi) for full XDMF fields (every cycle)")
    p.add_argument("--progress-every", type=int, default=None, help="progress line every N steps")
    p.add_argument("--checkpoint-every", type=int, default=None,
                   help="steps between checkpoints (default: once per cycle; 0: none)")
    p.add_argument("--max-retries", type=int, default=None,
                   help="time-step halvings tried on a failed step before giving up (default 3)")
    p.add_argument("--out", default=None, help="run directory (required unless --resume)")
    p.add_argument("--resume", metavar="DIR", default=None,
                   help="continue the killed (or failed) run in DIR from its checkpoint, with the "
                        "inputs of its run.json; only --max-retries and --progress-every may change")
    p.add_argument("--no-compare", action="store_true", help="skip the theory comparison")
    p.add_argument("--quiet", action="store_true")
    p.set_defaults(func=_cmd_simulate)
    return p


# argparse dest -> Numerics field, for every numerics option (xdmf_phases is parsed separately)
_NUMERICS_FLAGS = (("mesh", "mesh"), ("resolution", "resolution"), ("nz", "nz"),
                   ("ny_fluid", "ny_fluid"), ("ny_solid", "ny_solid"), ("grade_z", "grade_z"),
                   ("grade_y", "grade_y"), ("steps_per_cycle", "steps_per_cycle"),
                   ("cycles", "cycles"), ("stop_tol", "stop_tol"), ("inlet", "inlet"),
                   ("solid", "solid"), ("stations", "n_stations"),
                   ("progress_every", "progress_every"), ("scheme", "scheme"), ("newton", "newton"),
                   ("lu_method", "lu_method"), ("inner_rtol", "inner_rtol"),
                   ("checkpoint_every", "checkpoint_every"), ("max_retries", "max_retries"),
                   ("init", "init"))


def _numerics(args):
    from .case import PRESETS, preset
    from .cli import CLIError
    if args.preset not in PRESETS:
        raise CLIError(f"--preset must be one of {', '.join(sorted(PRESETS))} (got {args.preset!r})")
    kw = {}
    for flag, field in _NUMERICS_FLAGS:
        v = getattr(args, flag)
        if v is not None:
            kw[field] = v
    if args.resolution is not None and args.mesh is None:
        kw["mesh"] = "mshr"
    if args.xdmf_phases:
        try:
            kw["xdmf_phases"] = tuple(float(x) for x in args.xdmf_phases.split(","))
        except ValueError:
            raise CLIError(f"--xdmf-phases: cannot read {args.xdmf_phases!r} (use e.g. 0,1.2566)")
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


_CASE_AND_NUMERICS = ("Wo", "gamma", "beta", "nu", "eps", "xdmf_phases", "out",
                      *(flag for flag, _ in _NUMERICS_FLAGS))


# Numerics fields that may differ on --resume (alefsi.checkpoint.NON_ARITHMETIC)
RESUME_OVERRIDES = ("max_retries", "progress_every")


def _cmd_simulate(args):
    import json
    from pathlib import Path
    from .cli import CLIError
    if args.resume is not None:
        given = [f"--{k.replace('_', '-')}" for k in _CASE_AND_NUMERICS
                 if k not in RESUME_OVERRIDES and getattr(args, k) is not None]
        if given or args.preset != "fast":
            raise CLIError(f"--resume takes the case and numerics from DIR/run.json; drop {' '.join(given) or '--preset'}")
        from .checkpoint import CheckpointError, read_run_input
        d = Path(args.resume)
        if (d / "summary.json").is_file():
            print(f"alefsi: {d} holds a complete run (summary.json); nothing to resume")
            return 0
        try:
            case, numerics = read_run_input(d)
        except CheckpointError as exc:
            raise CLIError(str(exc))
        # settings that do not change the arithmetic may be changed on resume
        over = {k: getattr(args, k) for k in RESUME_OVERRIDES if getattr(args, k) is not None}
        if over:
            numerics = numerics.with_(**over)
        out, resume = d, True
    else:
        missing = [f"--{k}" for k in ("Wo", "gamma", "out") if getattr(args, k) is None]
        if missing:
            raise CLIError(f"the following arguments are required: {', '.join(missing)} (or --resume DIR)")
        case, numerics, out, resume = _case(args), _numerics(args), args.out, False
    from .checkpoint import CheckpointError
    from .solver import SolverError, simulate        # imports dolfin lazily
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
