"""`alefsi simulate`: one case by any method.  dolfin is imported only by the run itself.

The numerics flags are built from the fields of alefsi.config.numerics.Numerics whose Opt has a help
text (one table: the dataclass), so a new Numerics field is a new flag without touching this module;
which flags a method ignores, which an option ignores and which may change on --resume come from the
same table.
"""
from __future__ import annotations

import argparse
import contextlib
import json
import sys
import typing
from dataclasses import fields

import numpy as np

from alefsi.config import launcher
from alefsi.config.case import Case
from alefsi.config.methods import METHODS, spec
from alefsi.config.numerics import Numerics, options
from alefsi.config.presets import PRESETS, preset
from alefsi.config.validate import check_run, model_checks, resolution_warnings
from alefsi.errors import CLIError, InputError, NewtonError, SolverError
from alefsi.output.rundir import (
    FULL,
    SUMMARY,
    checkpoint_step,
    non_arithmetic,
    read_run_input,
    refuse_to_overwrite,
)
from alefsi.output.si import si_digest, si_text
from alefsi.pipeline import methods

from . import inputs
from .dimensional import add_dimensional_flags, given_dimensional, physical_case
from .exitcodes import USER_ERRORS

__all__ = ["add_simulate_parser", "numerics_flags", "flag_of", "method_flags"]


def numerics_flags():
    """(argparse dest, Numerics field, its Opt) for every numerics flag."""
    out = []
    for f in fields(Numerics):
        opt = f.metadata["opt"]
        if not opt.is_flag:
            continue
        flag = opt.flag or "--" + f.name.replace("_", "-")
        out.append((flag[2:].replace("-", "_"), f, opt))
    return out


def flag_of() -> dict:
    """Numerics field -> its `alefsi simulate` flag (for messages)."""
    return {f.name: opt.flag or "--" + f.name.replace("_", "-") for _, f, opt in numerics_flags()}


def _arg_type(f, opt):
    if opt.parse is not None:
        parse = opt.parse

        def typed(text):                     # argparse shows an ArgumentTypeError's own message
            try:
                return parse(text)
            except ValueError as exc:
                raise argparse.ArgumentTypeError(str(exc)) from None
        typed.__name__ = f.name
        return typed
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
    p.add_argument("--method", choices=list(METHODS), default="time",
                   help="; ".join(f"{k}: {m.summary}" for k, m in METHODS.items()) + " (default time)")
    p.add_argument("--control", choices=["pressure", "flow"], default=None,
                   help="inlet condition: pressure amplitude p0 (the paper's; a device: --p0) or "
                        "flow-rate amplitude q0 (Appendix B; a device: --q0 [m^2/s per unit width]; "
                        "methods: " + ", ".join(k for k, m in METHODS.items() if m.solves("flow"))
                        + "; --beta is then C_W mu_f q0/(eps h0^3))")
    p.add_argument("--theory", choices=["paper", "published-script"], default="paper",
                   help="the RMSEs against the paper's equations (default) or the published script's "
                        "theory (no vartheta term)")
    p.add_argument("--preset", default=None,
                   help="numerics preset: device (the default for a device in SI units: fast with "
                        "the model's ends, no backflow term, do-nothing end condition), "
                        "fast (the default otherwise: BDF2, kept LU factors, ~1e4 cells, stops on "
                        "cycle convergence), paper (the published, faithful setting), coarse, quick, tiny")
    for dest, f, opt in numerics_flags():
        flag = "--" + dest.replace("_", "-") if opt.flag is None else opt.flag
        if _arg_type(f, opt) is bool:           # --name / --no-name
            p.add_argument(flag, dest=dest, action=argparse.BooleanOptionalAction, default=None,
                           help=opt.help)
            continue
        p.add_argument(flag, dest=dest, type=_arg_type(f, opt), choices=opt.choices or None,
                       default=None, help=opt.help)
    p.add_argument("--out", default=None, help="run directory (required unless --resume)")
    p.add_argument("--resume", metavar="DIR", default=None,
                   help="continue the killed (or failed) run in DIR from its checkpoint, with the "
                        "inputs of its run.json; only " + ", ".join(
                            flag_of()[k] for k in non_arithmetic()) + " may change")
    p.add_argument("--overwrite", action="store_true",
                   help="replace a finished run or a resumable checkpoint in --out (never done "
                        "without this flag)")
    p.add_argument("--no-compare", action="store_true", help="skip the theory comparison")
    p.add_argument("--json", action="store_true",
                   help="print the result as one JSON object alone on stdout (progress on stderr)")
    p.add_argument("--quiet", action="store_true",
                   help="no progress on the terminal (the warnings known before the run, and errors, "
                        "still go to stderr)")
    add_dimensional_flags(p, skip=("nu",), flow=True, title="a device in physical units (SI; instead of --Wo "
                          "--gamma --beta --eps; --nu is the layer's Poisson ratio)")
    p.set_defaults(func=_cmd_simulate)
    return p


def _numerics(args):
    if args.preset is None:              # a device in SI units: the model's ends (presets.py)
        args.preset = "device" if given_dimensional(args) else "fast"
    if args.preset not in PRESETS:
        raise CLIError(f"--preset must be one of {', '.join(sorted(PRESETS))} (got {args.preset!r})")
    given = {f.name: getattr(args, dest) for dest, f, _ in numerics_flags()
             if getattr(args, dest) is not None}
    kw = dict(given)
    if args.resolution is not None and args.mesh is None:
        kw["mesh"] = "mshr"
    try:
        num = preset(args.preset, **kw)     # Numerics validates (InputError names the field)
    except InputError as exc:
        raise CLIError(inputs.flag_message(str(exc), flag_of())) from None
    implied = {"mesh": "--resolution"} if "mesh" in kw and "mesh" not in given else {}
    inputs.ignored_flags(given, num, flag_of(), implied=implied)
    return num


def _case(args):
    pc = physical_case(args, flow=True)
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
    flags = {dest: f.name for dest, f, _ in numerics_flags()}
    free = non_arithmetic()
    given = [f"--{k.replace('_', '-')}" for k in ("Wo", "gamma", "beta", "nu", "eps", "out", *flags)
             if flags.get(k) not in free and getattr(args, k) is not None]
    given += given_dimensional(args) + (["--overwrite"] if args.overwrite else [])
    given += [f"--method {args.method}"] if args.method != "time" else []
    if given or args.preset is not None:
        raise CLIError(f"--resume takes the case and numerics from DIR/run.json; drop "
                       f"{' '.join(given) or '--preset'}")
    d = inputs.resume_folder(args.resume, "run folder")
    if (d / SUMMARY).is_file():
        return None
    refuse_to_overwrite(d, overwrite=True)              # only the lock: a live writer refuses
    case, numerics, method = read_run_input(d)          # CheckpointError (exit 2) names the file
    if not spec(method).resume:
        raise CLIError(f"--resume {d}: a {method} run has no time steps to resume; run it again")
    # settings that do not change the arithmetic may be changed on resume
    over = {flags[k]: getattr(args, k) for k in flags
            if flags[k] in free and getattr(args, k) is not None}
    return case, (numerics.with_(**over) if over else numerics), d


def method_flags(given: dict, method: str) -> list:
    """The messages for the flags given that `method` does not use (Opt.methods; the command refuses
    them; what a method cannot honour is refused by alefsi.config.validate.check_run)."""
    warn, flag = [], flag_of()
    for name, opt in options().items():
        if method in opt.methods or name not in given or not opt.is_flag:
            continue
        warn.append(f"{flag[name]} is ignored by --method {method} (it is for --method "
                    f"{', '.join(opt.methods)}): drop it")
    return warn


def _checked(case, numerics, method: str, resume: bool = False) -> None:
    """alefsi.config.validate.check_run (the library's rules) with the flags in the message."""
    try:
        check_run(case, numerics, method, ranks=launcher.ranks(), resume=resume)
    except InputError as exc:
        raise CLIError(inputs.flag_message(str(exc), {**flag_of(), "control": "--control",
                                                      "method": "--method"})) from None


def _new_run(args):
    """(case, numerics, out) of a new run, every input checked before dolfin is imported."""
    need = ("out",) if given_dimensional(args) else ("Wo", "gamma", "out")
    missing = [f"--{k}" for k in need if getattr(args, k) is None]
    if missing:
        raise CLIError(f"the following arguments are required: {', '.join(missing)} (or --resume "
                       f"DIR; or a device in physical units: --h0 --b0 --l ...)")
    case, numerics = _case(args), _numerics(args)
    failed = [c for c in model_checks(case.groups, numerics.backflow) if c.severity == "failed"]
    if failed:
        raise CLIError(failed[0].message)
    _checked(case, numerics, args.method)
    out = inputs.output_dir(args.out, "--out", args.new_folders)
    refuse_to_overwrite(out, args.overwrite)          # RunExistsError: exit 2, nothing touched
    return case, numerics, out


def _warn_up_front(case, numerics, quiet: bool) -> list:
    """With --quiet the run prints nothing: its pre-run warnings go to stderr here, the others after
    the run (_report); they are in run.log and summary.json either way."""
    if not quiet:
        return []                              # the run warns on stderr as it goes
    msgs = resolution_warnings(case, numerics)
    for msg in msgs:
        print(f"alefsi: warning: {msg}", file=sys.stderr)
    return msgs


def _rank0() -> bool:
    import dolfin
    return dolfin.MPI.rank(dolfin.MPI.comm_world) == 0


def _device_lines(res, case) -> tuple:
    """(the JSON block, the terminal lines) of a device's numbers in SI units (alefsi.output.si):
    the model's answer, and where the outlet backflow stabilisation was on, what it says about it
    (the perturbation method splits its part off exactly; the others cannot)."""
    s, pc = res.summary, case.physical
    d = si_digest(pc, case.beta, res.Z, res.P1_sim, s["Q1_in_sim"], res.UY1_sim, res.UY_T0, res.P0_sim)
    block = {"model": {k: (float(f"{v:.6g}") if isinstance(v, float) else v) for k, v in d.items()}}
    where = f"device (beta = {case.beta:.4g})"
    part = s.get("backflow_part")
    if not s["numerics"]["backflow"]:
        return block, [f"{where}: {si_text(d)}"]
    if part is None:
        return block, [f"{where}, computed with the outlet backflow stabilisation (a numerical term the "
                       f"model does not have; the verdict says how much it may carry): {si_text(d)}; "
                       f"the model's answer: run without it (--no-backflow)"]
    model = si_digest(pc, case.beta, res.Z, res.P1_sim - np.asarray(part["P1_sim"]),
                      s["Q1_in_sim"] - part["Q1_in_sim"], res.UY1_sim, res.UY_T0, res.P0_sim)
    block = {"model": {k: (float(f"{v:.6g}") if isinstance(v, float) else v) for k, v in model.items()},
             "with_backflow_term": block["model"]}
    return block, [f"{where}, the model's answer (the outlet backflow term's part removed): "
                   f"{si_text(model)}",
                   f"{where}, with the backflow term's part (what this run's weak form computes): "
                   f"{si_text(d)}"]


def _report(res, method: str, case, printed: list, as_json: bool) -> None:
    """The run on stdout: folder, method, sizes, <Q>/beta, RMSEs, the verdict and, for a device in
    physical units, its numbers in SI units (_device_lines); as lines, or as one JSON object alone
    (--json).  The warnings --quiet kept back go to stderr."""
    s = res.summary
    rm = {k: v for k, v in s.get("rmse", {}).items() if k.startswith("rmse") and isinstance(v, float)}
    out = {"run_dir": str(res.run_dir), "method": method, "steps": s["steps"],
           "cells": s["mesh"]["cells"], "wall_time_s": round(s["wall_time_s"], 2),
           "Q1_sim": s["Q1_in_sim"], "rmse": rm, "validity": s["validity"]["verdict"]}
    lines = [f"run: {res.run_dir} ({method}, {out['cells']} cells, {out['wall_time_s']:g} s); "
             f"validity: {out['validity']}",
             f"<Q>/beta = {s['Q1_in_sim']:.6g}" + "".join(
                 f"; {k} {rm[k]:.4g}" for k in ("rmse_P1", "rmse_P0a_harmonic", "rmse_P") if k in rm)
             + (" (against the theory; all RMSEs: --json or summary.json)" if rm else "")]
    if case.physical is not None:
        out["si"], more = _device_lines(res, case)
        lines += more
    for msg in s["warnings"]:
        if printed is not None and msg not in printed:
            print(f"alefsi: warning: {msg}", file=sys.stderr)
    print(json.dumps(out, indent=1) if as_json else "\n".join(lines))


def _kept(exc: OSError, out, method: str) -> None:
    """Add to a full disk's note what the run folder keeps (its checkpoint: resumable)."""
    if exc.errno not in FULL:
        return
    step = checkpoint_step(out) if out is not None and method == "time" else None
    more = (f"the checkpoint at step {step} is kept: free space, then `alefsi simulate --resume "
            f"{out}`" if step is not None else "the run is incomplete: free space and run it again")
    exc.kept = f"{getattr(exc, 'kept', None) or 'not written'}; {more}"


def _cmd_simulate(args):
    if args.resume is not None:
        r = _resumed(args)
        if r is None:
            print(f"alefsi: {args.resume} holds a complete run (summary.json); nothing to resume")
            return 0
        (case, numerics, out), resume = r, True
    else:
        (case, numerics, out), resume = _new_run(args), False
    method = read_run_input(out)[2] if resume else args.method
    given = {f.name for dest, f, _ in numerics_flags() if getattr(args, dest) is not None}
    for msg in method_flags(given, method):     # a flag the method ignores: refused
        raise CLIError(msg)
    if resume:
        _checked(case, numerics, method, resume=True)
    printed = _warn_up_front(case, numerics, args.quiet) if args.quiet else None
    try:
        # --json: stdout holds the JSON alone, the run's progress lines go to stderr
        with contextlib.redirect_stdout(sys.stderr) if args.json else contextlib.nullcontext():
            res = methods.run(method, case, numerics, out=out, quiet=args.quiet,   # imports dolfin
                              compare=not args.no_compare, theory=args.theory, resume=resume,
                              overwrite=args.overwrite)
    except OSError as exc:                    # e.g. a full disk: exit 2, one line saying what is kept
        _kept(exc, out, method)
        raise
    except USER_ERRORS:                       # the user's: exit 2, one line (exitcodes)
        raise
    except (SolverError, NewtonError) as exc:     # the run failed (time domain, harmonic balance)
        if _rank0():
            print(f"alefsi: simulation failed: {exc}", file=sys.stderr)
        return 1
    except Exception as exc:                  # a bug: one line, the traceback in run.log
        if _rank0():
            print(f"alefsi: internal error (a bug, please report it with the output of `alefsi "
                  f"--version`): {type(exc).__name__}: {exc} (traceback in {out}/run.log)",
                  file=sys.stderr)
        return 1
    if res.run_dir is None and out is not None:       # an MPI rank other than 0: rank 0 reports
        return 0
    _report(res, method, case, printed, args.json)
    return 0
