"""`alefsi sweep`: many (Wo, gamma) cases in one process (alefsi.pipeline.sweep). dolfin is imported by the
command only."""
from __future__ import annotations

from alefsi.cli.inputs import finite_positive, jobs_count, open_unit, output_dir, parse_range
from alefsi.config.presets import PRESETS, preset
from alefsi.errors import CLIError
from alefsi.pipeline.sweep import sweep


def add_sweep_parser(sub):
    p = sub.add_parser("sweep", help="a grid of (Wo, gamma) cases in one process -> sweep.csv + map",
                       description="Run every (Wo, gamma) of the grid with one method, reusing meshes "
                                   "and compiled forms; write OUT/sweep.csv and OUT/sweep_map.png/.pdf "
                                   "(RMSE of theory vs FEM over the grid, the paper's cases marked).")
    p.add_argument("--method", choices=["perturbation", "time"], default="perturbation",
                   help="perturbation (default: the O(beta) FEM, ~1 s per case) or time (time domain)")
    p.add_argument("--Wo", required=True, help="values: a, a,b,c or start:stop:count")
    p.add_argument("--gamma", required=True, help="values: a, a,b,c or start:stop:count")
    p.add_argument("--beta", type=float, default=0.0034, help="compliance number (default 0.0034)")
    p.add_argument("--eps", type=float, default=None,
                   help="aspect ratio eps_f = eps_s (default: the paper's h0/l at each gamma)")
    p.add_argument("--preset", default="fast", help="numerics preset (default fast)")
    p.add_argument("--control", choices=["pressure", "flow"], default="pressure",
                   help="inlet condition (flow: Appendix B, perturbation method only)")
    p.add_argument("--out", required=True, help="output folder")
    p.add_argument("--jobs", type=int, default=1,
                   help="processes (perturbation method): the gamma values are shared among them")
    p.add_argument("--quiet", action="store_true")
    p.set_defaults(func=_cmd_sweep)
    return p


def _cmd_sweep(args):
    if args.preset not in PRESETS:
        raise CLIError(f"--preset must be one of {', '.join(sorted(PRESETS))} (got {args.preset!r})")
    Wos, gammas = parse_range(args.Wo, "--Wo"), parse_range(args.gamma, "--gamma")
    finite_positive("--Wo", Wos)
    finite_positive("--gamma", gammas)
    open_unit("--beta", args.beta)
    if args.eps is not None:
        open_unit("--eps", args.eps)
    output_dir(args.out, "--out")
    if args.control == "flow" and args.method != "perturbation":
        raise CLIError("--control flow needs --method perturbation")
    jobs_count(args.jobs)
    if args.jobs > 1 and args.method != "perturbation":
        raise CLIError("--jobs needs --method perturbation (time-domain sweeps run one case at a time)")
    rows = sweep(Wos, gammas, method=args.method, numerics=preset(args.preset), beta=args.beta,
                 eps=args.eps, out=args.out, log=(lambda m: None) if args.quiet else print,
                 control=args.control, jobs=args.jobs)
    print(f"sweep: {len(rows)} cases -> {args.out}/sweep.csv, {args.out}/sweep_map.png")
    return 0
