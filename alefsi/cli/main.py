"""Command-line front end: `alefsi theory ...`, `alefsi simulate ...`.

Heavy imports (dolfin) happen only inside the commands that need them; `alefsi theory ...` never
imports dolfin.
"""
from __future__ import annotations

import argparse
import json
import sys

from alefsi.errors import CLIError
from .inputs import parse_range
from alefsi.output.rundir import json_default


# --------------------------------------------------------------------------- helpers
# --------------------------------------------------------------------------- theory commands
def _add_theory(sub):
    p = sub.add_parser("theory", help="lubrication + perturbation theory (no dolfin)")
    tsub = p.add_subparsers(dest="theory_cmd", metavar="{streaming,primary,params}")
    tsub.required = True

    def common(q):
        q.add_argument("--Wo", required=True, help="Womersley number: value, list a,b or range a:b:n")
        q.add_argument("--gamma", required=True, help="elastoviscous number: value, list or range")
        q.add_argument("--theta", type=float, default=None,
                       help="foundation parameter theta = eps_s^2 C_I/C_W (default: the paper's geometry at this gamma)")
        q.add_argument("--vartheta", type=float, default=None,
                       help="foundation parameter vartheta = eps_f eps_s C_H/C_W (default: paper's geometry)")
        q.add_argument("--control", choices=["pressure", "flow"], default="pressure")
        q.add_argument("--tension", type=float, default=0.0,
                       help="tension coefficient of Appendix C (0 = plain combined foundation)")
        q.add_argument("--nz", type=int, default=None,
                       help="number of output stations in Z (default 201; 50 with --quadrature published)")
        q.add_argument("--variant", "--theory", dest="variant", choices=["paper", "published-script"],
                       default="paper", help="the paper's equations (default) or the published "
                       "script's (no vartheta term in kappa and in U_Y; docs/theory-variants.md)")
        q.add_argument("--json", action="store_true", help="print one JSON object (single case only)")
        q.add_argument("--out", default=None, help="CSV file for a sweep (default: standard output)")

    s = tsub.add_parser("streaming", help="streaming flux <Q1> and pressure <P1>(Z)")
    common(s)
    s.add_argument("--method", choices=["exact", "bvp", "approx"], default="exact")
    s.add_argument("--quadrature", choices=["exact", "published"], default="exact",
                   help="Z integrals to round-off (default) or as the published script: trapz/cumtrapz "
                        "on the stations (50 by default); the published script's theory is "
                        "--variant published-script --method bvp --quadrature published")
    s.set_defaults(func=_cmd_theory_streaming)

    pr = tsub.add_parser("primary", help="primary phasors P0a, UY0a, UZ0a and kappa")
    common(pr)
    pr.add_argument("--nu", type=float, default=0.45, help="Poisson ratio (for U_Z; default 0.45)")
    pr.add_argument("--eps", type=float, default=None,
                    help="aspect ratio eps_f = eps_s (for U_Z; default the paper's at this gamma)")
    pr.set_defaults(func=_cmd_theory_primary)

    pa = tsub.add_parser("params", help="dimensionless groups of a dimensional case")
    pa.add_argument("--paper", nargs=2, type=float, metavar=("WO", "GAMMA"),
                    help="the paper's dimensional case for (Wo, gamma)")
    from .dimensional import add_dimensional_flags
    add_dimensional_flags(pa, flow=True, title="the device (SI)")
    pa.set_defaults(func=_cmd_theory_params)


def _foundation(args, gamma):
    """theta, vartheta from the flags or (default) from the paper's geometry at each gamma."""
    import numpy as np
    from theory.params import paper_foundation
    th, vth = paper_foundation(gamma)
    theta = np.full_like(gamma, args.theta) if args.theta is not None else th
    vartheta = np.full_like(gamma, args.vartheta) if args.vartheta is not None else vth
    return theta, vartheta


def _grid(args):
    """(Wo, gamma) of the sweep, every flag of the theory commands checked before any work."""
    import numpy as np
    from . import inputs
    Wo = parse_range(args.Wo, "--Wo")
    gamma = parse_range(args.gamma, "--gamma")
    inputs.finite_positive("--Wo", Wo)
    inputs.finite_positive("--gamma", gamma)
    for flag in ("theta", "vartheta", "tension"):
        if getattr(args, flag) is not None:
            inputs.nonnegative("--" + flag, getattr(args, flag))
    if args.nz is None:
        args.nz = 50 if getattr(args, "quadrature", "exact") == "published" else 201
    if args.nz < 2:
        raise CLIError(f"--nz must be >= 2 (got {args.nz})")
    if args.out:
        inputs.output_file(args.out, "--out")
    W, G = np.meshgrid(Wo, gamma, indexing="ij")
    return W.ravel(), G.ravel()


def _theory_warnings(args, Wo, gamma, theta, vartheta, n_stations=None):
    """Where the theory leaves its range (alefsi.config.validate), on stderr; eps_f is known only for the
    paper's geometry (no --theta/--vartheta)."""
    from theory.params import paper_eps
    from alefsi.config.validate import theory_range_warnings
    eps = paper_eps(gamma) if args.theta is None and args.vartheta is None else None
    for msg in theory_range_warnings(Wo, gamma, theta, vartheta, eps_f=eps, n_stations=n_stations,
                                     stations_flag="--nz"):
        print(f"alefsi: warning: {msg}", file=sys.stderr)


def _write_csv(args, header, rows):
    import csv
    import io
    buf = io.StringIO()
    w = csv.writer(buf)
    w.writerow(header)
    for r in rows:
        w.writerow([f"{x:.12g}" for x in r])
    if not args.out:
        sys.stdout.write(buf.getvalue())
        return
    from alefsi.output.rundir import write_bytes_atomic
    write_bytes_atomic(args.out, buf.getvalue().encode())     # temp file + rename
    print(f"wrote {len(rows)} rows to {args.out}", file=sys.stderr)


def _cmd_theory_streaming(args):
    import numpy as np
    import theory
    Wo, gamma = _grid(args)
    theta, vartheta = _foundation(args, gamma)
    single = Wo.size == 1
    if args.json and not single:
        raise CLIError("--json takes a single case; use --out FILE.csv for a sweep")
    _theory_warnings(args, Wo, gamma, theta, vartheta, n_stations=args.nz if single else None)
    if single:
        r = theory.streaming(Wo[0], gamma[0], theta[0], vartheta[0], control=args.control,
                             method=args.method, nz=args.nz, tension=args.tension,
                             variant=args.variant, quadrature=args.quadrature)
        out = {"Wo": Wo[0], "gamma": gamma[0], "theta": theta[0], "vartheta": vartheta[0],
               "control": args.control, "method": args.method, "variant": args.variant,
               "quadrature": args.quadrature,
               "kappa_re": float(np.real(r.kappa)), "kappa_im": float(np.imag(r.kappa)),
               "Q1": float(r.Q1), "Q1_slip": float(r.Q1_slip), "Q1_inertia": float(r.Q1_inertia),
               "Z": r.Z, "P1": r.P1}
        if args.json:
            print(json.dumps(out, default=json_default))
        else:
            print(f"Wo={Wo[0]:g} gamma={gamma[0]:g} theta={theta[0]:.5g} vartheta={vartheta[0]:.5g} "
                  f"control={args.control} method={args.method}")
            print(f"kappa = {out['kappa_re']:.8g} {out['kappa_im']:+.8g}i")
            print(f"<Q1> = {out['Q1']:.10g}  (slip {out['Q1_slip']:.10g}, inertia {out['Q1_inertia']:.10g})")
            print(f"max|<P1>| = {np.max(np.abs(r.P1)):.10g} at Z = {r.Z[np.argmax(np.abs(r.P1))]:.4g}")
        return 0
    if args.quadrature == "published":
        raise CLIError("--quadrature published needs the stations of one case: give one --Wo and "
                       "one --gamma (a sweep reports <Q1> only)")
    r = theory.streaming(Wo, gamma, theta, vartheta, control=args.control, method=args.method,
                         Z=np.array([0.0, 1.0]), tension=args.tension, variant=args.variant)
    rows = np.column_stack([Wo, gamma, theta, vartheta, np.real(r.kappa), np.imag(r.kappa),
                            r.Q1, r.Q1_slip, r.Q1_inertia])
    _write_csv(args, ["Wo", "gamma", "theta", "vartheta", "kappa_re", "kappa_im", "Q1", "Q1_slip",
                      "Q1_inertia"], rows)
    return 0


def _cmd_theory_primary(args):
    import numpy as np
    import theory
    from theory.params import Dimensionless, paper_eps
    Wo, gamma = _grid(args)
    if Wo.size != 1:
        raise CLIError("primary takes a single (Wo, gamma); use 'theory streaming' for sweeps")
    from . import inputs
    if args.eps is not None:
        inputs.open_unit("--eps", args.eps, "the aspect ratio eps_f = eps_s")
    inputs.poisson("--nu", args.nu)
    eps = args.eps if args.eps is not None else float(paper_eps(gamma[0]))
    d = Dimensionless(Wo=Wo[0], gamma=gamma[0], beta=1e-3, nu=args.nu, eps_f=eps, eps_s=eps,
                      control=args.control)
    theta = args.theta if args.theta is not None else d.theta
    vartheta = args.vartheta if args.vartheta is not None else d.vartheta
    _theory_warnings(args, Wo, gamma, theta, vartheta, n_stations=args.nz)
    r = theory.primary(Wo[0], gamma[0], theta, vartheta, control=args.control, nz=args.nz,
                       uz_shear=d.uz_shear, uz_grad=d.uz_grad, tension=args.tension,
                       variant=args.variant)
    out = {"Wo": Wo[0], "gamma": gamma[0], "theta": theta, "vartheta": vartheta,
           "variant": args.variant,
           "kappa_re": float(np.real(r.kappa)), "kappa_im": float(np.imag(r.kappa)),
           "f0": [r.f0.real, r.f0.imag], "f1": [r.f1.real, r.f1.imag], "Z": r.Z,
           "P0a_re": r.P0a.real, "P0a_im": r.P0a.imag, "UY0a_re": r.UY0a.real, "UY0a_im": r.UY0a.imag,
           "UZ0a_re": r.UZ0a.real, "UZ0a_im": r.UZ0a.imag}
    if args.json:
        print(json.dumps(out, default=json_default))
    else:
        _write_csv(args, ["Z", "P0a_re", "P0a_im", "UY0a_re", "UY0a_im", "UZ0a_re", "UZ0a_im"],
                   np.column_stack([r.Z, r.P0a.real, r.P0a.imag, r.UY0a.real, r.UY0a.imag,
                                    r.UZ0a.real, r.UZ0a.imag]))
    return 0


def _cmd_theory_params(args):
    from theory.params import paper_physical
    from .dimensional import given_dimensional, physical_case
    given = given_dimensional(args) + (["--nu"] if args.nu is not None else [])
    if args.paper is not None:
        if given:
            raise CLIError(f"--paper takes the paper's dimensional values: drop {' '.join(given)}")
        from . import inputs
        inputs.finite_positive("--paper WO", args.paper[0])
        inputs.finite_positive("--paper GAMMA", args.paper[1])
        pc = paper_physical(*args.paper)
    else:
        pc = physical_case(args, flow=True) if given else None
        if pc is None:
            raise CLIError("give the device (--h0 --b0 --l --E|--G --nu --rho-f --mu-f --omega "
                           "--p0|--q0) or --paper WO GAMMA")
    print(json.dumps({"physical": pc.as_dict(), "dimensionless": pc.dimensionless().as_dict()},
                     indent=2, default=json_default))
    return 0


# --------------------------------------------------------------------------- simulation commands
def _add_simulate(sub):
    """`alefsi simulate ...` and `alefsi sweep ...` (import dolfin lazily)."""
    from .simulate import add_simulate_parser
    from .sweep import add_sweep_parser
    add_simulate_parser(sub)
    add_sweep_parser(sub)


# --------------------------------------------------------------------------- figures
def _add_figures(sub):
    f = sub.add_parser("figure", help="render one figure of the paper (PNG, PDF, CSV)")
    f.add_argument("n", type=int, help="figure number")
    r = sub.add_parser("reproduce", help="render the paper's figures; simulations are cached and "
                                         "reused; writes report.html")
    g = r.add_mutually_exclusive_group()
    g.add_argument("--all", action="store_true", help="every figure (default)")
    g.add_argument("--quick", action="store_true",
                   help="theory figures + one simulation (Wo=2, gamma=1) with its RMSE table")
    r.add_argument("--check", action="store_true",
                   help="exit 1 when an RMSE is outside the bound justified for the preset")
    for q in (f, r):
        q.add_argument("--jobs", type=int, default=1,
                       help="processes: simulations and perturbation-FEM grids run in parallel")
        q.add_argument("--preset", default="fast",
                       help="numerics preset of the simulations (default: fast)")
        q.add_argument("--out", default="out", help="output folder (default ./out)")
        q.add_argument("--cache", default=None, help="run cache folder (default OUT/runs)")
        q.add_argument("--dry-run", action="store_true",
                       help="list the simulations it would compute (and the cached ones) with a time "
                            "estimate, then stop")
        q.add_argument("--theory", choices=["paper", "published-script"], default=None,
                       help="theory curves: the paper's equations or the published script's (no "
                            "vartheta term); default: each figure's, as the paper shows it "
                            "(runs/figNN.toml [variant])")
        q.add_argument("--solid", choices=["neohookean", "svk"], default=None,
                       help="solid law of the simulations (default: the figures' own, neohookean)")
    f.set_defaults(func=_cmd_figure)
    r.set_defaults(func=_cmd_reproduce)


def _cmd_figure(args):
    from alefsi.pipeline.reproduce import cmd_figure
    return cmd_figure(args)


def _cmd_reproduce(args):
    from alefsi.pipeline.reproduce import cmd_reproduce
    return cmd_reproduce(args)


# --------------------------------------------------------------------------- archives
def _add_archive(sub):
    c = sub.add_parser("compare", help="compare an archive (published layout, our run folder or bundle) "
                                       "with the theory and, optionally, another run")
    c.add_argument("archive", help="published-layout folder, our run folder, or a bundle .zip")
    c.add_argument("--case", nargs=2, type=float, metavar=("WO", "GAMMA"), default=None,
                   help="the paper's case of a published-layout folder (sets p0, beta, h0, l); or "
                        "give the device with the dimensional flags below")
    c.add_argument("--steps-per-cycle", type=int, default=None,
                   help="published layout: steps per cycle (default 350, the published Dt = T/350)")
    c.add_argument("--against", default=None, help="another run folder or bundle to compare with")
    c.add_argument("--plot", default=None, help="write a PNG comparing the reductions")
    from .dimensional import add_dimensional_flags
    add_dimensional_flags(c, title="the device of a published-layout folder (SI; instead of --case)")
    c.set_defaults(func=_cmd_compare)
    a = sub.add_parser("archive", help="write a compact checksummed bundle of a run folder")
    a.add_argument("run_dir")
    a.add_argument("--out", default=None, help="bundle file (default RUN_DIR/bundle.zip)")
    a.add_argument("--overwrite", action="store_true", help="replace an existing bundle file")
    a.set_defaults(func=_cmd_archive)


def _cmd_compare(args):
    from .compare import cmd_compare
    return cmd_compare(args)


def _cmd_archive(args):
    from .compare import cmd_archive
    return cmd_archive(args)


# --------------------------------------------------------------------------- entry point
def build_parser() -> argparse.ArgumentParser:
    from .exitcodes import OneLineParser
    from alefsi.output.provenance import add_version_flag
    p = OneLineParser(prog="alefsi", description=__doc__.splitlines()[0])
    add_version_flag(p)
    sub = p.add_subparsers(dest="cmd", metavar="COMMAND")
    sub.required = True
    _add_theory(sub)
    _add_simulate(sub)
    _add_figures(sub)
    _add_archive(sub)
    return p


def _writable_home() -> None:
    """The form compiler caches under $HOME/.cache; under `docker run --user UID` HOME may be read-only."""
    import os
    import tempfile
    home = os.environ.get("HOME", "")
    if not home or not os.access(home, os.W_OK):
        new = os.path.join(tempfile.gettempdir(), f"alefsi-home-{os.getuid()}")
        os.makedirs(new, exist_ok=True)
        os.environ["HOME"] = new


def _mpi_ranks() -> int:
    """Ranks of the MPI job this process was started in (1 outside mpirun), from the launcher's
    environment (Open MPI, MPICH/Hydra), without initialising MPI."""
    import os
    for k in ("OMPI_COMM_WORLD_SIZE", "PMI_SIZE"):
        try:
            return max(1, int(os.environ[k]))
        except (KeyError, ValueError):
            pass
    return 1


def main(argv=None) -> int:
    if _mpi_ranks() > 1:
        return _main_mpi(argv)
    return _main(argv)


def _main_mpi(argv) -> int:
    """Under mpirun a rank that stops while the others wait in a collective would hang the job:
    any failure (an exception or a non-zero exit code on any rank) aborts every rank."""
    import traceback
    try:
        code = _main(argv)
    except SystemExit as exc:                  # argparse errors: the same on every rank
        code = exc.code if isinstance(exc.code, int) else 2
    except BaseException:
        traceback.print_exc()
        code = 1
    if code:
        from mpi4py import MPI
        sys.stderr.flush()
        sys.stdout.flush()
        MPI.COMM_WORLD.Abort(int(code))
    return 0


def _main(argv=None) -> int:
    _writable_home()
    parser = build_parser()
    args = parser.parse_args(argv)
    try:
        return int(args.func(args) or 0)
    except Exception as exc:           # one line and an exit code (alefsi.cli.exitcodes), no traceback
        from .exitcodes import report
        return report(exc)
    except KeyboardInterrupt as exc:
        from .exitcodes import report
        return report(exc)


if __name__ == "__main__":
    sys.exit(main())
