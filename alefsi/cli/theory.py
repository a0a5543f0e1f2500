"""`alefsi theory ...`: the lubrication + perturbation theory from the command line (streaming flux
and pressure, primary phasors, the groups of a device).  Never imports dolfin.
"""
from __future__ import annotations

import csv
import io
import json
import sys

import numpy as np

import theory
from alefsi.config.validate import model_checks, theory_range_warnings
from alefsi.errors import CLIError
from alefsi.output.rundir import json_default, write_bytes_atomic
from alefsi.output.si import si_digest, si_text
from theory.params import Dimensionless, paper_eps, paper_foundation, paper_physical

from . import inputs
from .exitcodes import given
from .dimensional import add_dimensional_flags, given_dimensional, physical_case
from .inputs import RANGE_HELP, parse_range

__all__ = ["add_theory_parser"]

SWEEP_HEADER = ["Wo", "gamma", "theta", "vartheta", "kappa_re", "kappa_im", "Q1", "Q1_slip", "Q1_inertia"]


def add_theory_parser(sub):
    p = sub.add_parser("theory", help="lubrication + perturbation theory (no dolfin)")
    tsub = p.add_subparsers(dest="theory_cmd", metavar="{streaming,primary,params}")
    tsub.required = True

    def common(q):
        q.add_argument("--Wo", default=None, help=f"Womersley number: {RANGE_HELP} (required unless a "
                       f"device in physical units is given, streaming only)")
        q.add_argument("--gamma", default=None, help=f"elastoviscous number: {RANGE_HELP}")
        q.add_argument("--theta", type=float, default=None,
                       help="foundation parameter theta = eps_s^2 C_I/C_W (default: the paper's geometry at this gamma)")
        q.add_argument("--vartheta", type=float, default=None,
                       help="foundation parameter vartheta = eps_f eps_s C_H/C_W (default: paper's geometry)")
        q.add_argument("--control", choices=["pressure", "flow"], default=None,
                       help="inlet condition: pressure (default; a device: --p0) or flow rate (Appendix "
                            "B; a device: --q0)")
        q.add_argument("--tension", type=float, default=0.0,
                       help="tension coefficient of Appendix C (0 = plain combined foundation)")
        q.add_argument("--nz", type=int, default=None,
                       help="number of output stations in Z (default 201; 50 with --quadrature published)")
        q.add_argument("--variant", "--theory", dest="variant", choices=["paper", "published-script"],
                       default="paper", help="the paper's equations (default) or the published "
                       "script's (no vartheta term in kappa and in U_Y; docs/theory-variants.md)")
        q.add_argument("--json", action="store_true",
                       help="one JSON object (single case only; on standard output, or into --out)")
        q.add_argument("--out", default=None,
                       help="file for the result: the CSV of a sweep (one row for a single case), or "
                            "the JSON object with --json (default: standard output)")
        q.add_argument("--overwrite", action="store_true", help="replace an existing --out file")

    s = tsub.add_parser("streaming", help="streaming flux <Q1> and pressure <P1>(Z) (also of a device "
                                          "in SI units)")
    common(s)
    add_dimensional_flags(s, flow=True, title="a device in physical units (SI; instead of --Wo "
                          "--gamma --theta --vartheta: prints the results in Pa, uL/min per mm, um too)")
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
    add_dimensional_flags(pa, flow=True, title="the device (SI)")
    pa.set_defaults(func=_cmd_theory_params)


def _foundation(args, gamma):
    """theta, vartheta from the flags or (default) from the paper's geometry at each gamma."""
    th, vth = paper_foundation(gamma)
    theta = np.full_like(gamma, args.theta) if args.theta is not None else th
    vartheta = np.full_like(gamma, args.vartheta) if args.vartheta is not None else vth
    return theta, vartheta


def _grid(args):
    """(Wo, gamma) of the sweep, every flag of the theory commands checked before any work."""
    missing = [f for f in ("--Wo", "--gamma") if getattr(args, f[2:]) is None]
    if missing:
        raise CLIError(f"the following arguments are required: {', '.join(missing)}"
                       + (" (or a device in physical units: --h0 --b0 --l ...)"
                          if hasattr(args, "h0") else ""))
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
    if args.overwrite and args.out is None:
        raise CLIError("--overwrite replaces the --out file: give --out FILE, or drop --overwrite")
    if args.out is not None:
        args.out = inputs.output_file(args.out, "--out", overwrite=args.overwrite)
    W, G = np.meshgrid(Wo, gamma, indexing="ij")
    return W.ravel(), G.ravel()


def _theory_warnings(args, Wo, gamma, theta, vartheta, n_stations=None):
    """Where the theory leaves its range (alefsi.config.validate), on stderr; eps_f is known only for the
    paper's geometry (no --theta/--vartheta)."""
    eps = paper_eps(gamma) if args.theta is None and args.vartheta is None else None
    for msg in theory_range_warnings(Wo, gamma, theta, vartheta, eps_f=eps, n_stations=n_stations,
                                     stations_flag="--nz"):
        print(f"alefsi: warning: {msg}", file=sys.stderr)


def _device_warnings(pc) -> None:
    """The model's range for a device (alefsi.config.validate.model_checks), on stderr."""
    for c in model_checks(pc.dimensionless(), backflow=False, end_bc=None):   # the theory alone
        print(f"alefsi: warning: {c.message}", file=sys.stderr)


def _print_json(args, obj) -> None:
    """One JSON object on stdout, or into the --out file (atomically)."""
    text = json.dumps(obj, default=json_default)
    if args.out is None:
        print(text)
        return
    write_bytes_atomic(args.out, (text + "\n").encode())
    print(f"wrote the JSON object to {args.out}", file=sys.stderr)


def _write_csv(args, header, rows):
    buf = io.StringIO()
    w = csv.writer(buf)
    w.writerow(header)
    for r in rows:
        w.writerow([f"{x:.12g}" for x in r])
    if args.out is None:
        sys.stdout.write(buf.getvalue())
        return
    write_bytes_atomic(args.out, buf.getvalue().encode())     # temp file + rename
    print(f"wrote {len(rows)} row{'s' * (len(rows) != 1)} to {args.out}", file=sys.stderr)


def _device(args):
    """The PhysicalCase of the dimensional flags of `theory streaming` (None when none is given),
    refusing the flags a device already sets."""
    if not given_dimensional(args):
        return None
    clash = [f"--{k}" for k in ("Wo", "gamma", "theta", "vartheta") if getattr(args, k) is not None]
    if clash:
        raise CLIError(f"give the case either by its groups or as a device in physical units, not "
                       f"both: drop {' '.join(clash)}")
    pc = physical_case(args, flow=True)
    d = pc.dimensionless()
    args.Wo, args.gamma, args.theta, args.vartheta = f"{d.Wo!r}", f"{d.gamma!r}", d.theta, d.vartheta
    args.control = d.control
    return pc


def _control(args) -> None:
    """--control's default (pressure) once the device, if any, has set it."""
    if args.control is None:
        args.control = "pressure"


def _cmd_theory_streaming(args):
    pc = _device(args)
    _control(args)
    Wo, gamma = _grid(args)
    theta, vartheta = _foundation(args, gamma)
    single = Wo.size == 1
    if args.json and not single:
        raise CLIError("--json takes a single case; use --out FILE.csv for a sweep")
    if not single and given(args).get("nz"):
        raise CLIError(f"{given(args)['nz']} sets the stations of one case's profile; a sweep "
                       f"reports <Q1> only: drop it")
    if pc is not None:
        _device_warnings(pc)
    else:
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
        if pc is not None:
            d = pc.dimensionless()
            out["dimensionless"] = d.as_dict()
            out["si"] = si_digest(pc, d.beta, r.Z, r.P1, float(r.Q1))
        if args.json:
            _print_json(args, out)
        else:
            if args.out is not None:                   # a sweep of one case: its CSV row
                _write_csv(args, SWEEP_HEADER, [[Wo[0], gamma[0], theta[0], vartheta[0], out["kappa_re"],
                                                 out["kappa_im"], out["Q1"], out["Q1_slip"],
                                                 out["Q1_inertia"]]])
            print(f"Wo={Wo[0]:g} gamma={gamma[0]:g} theta={theta[0]:.5g} vartheta={vartheta[0]:.5g} "
                  f"control={args.control} method={args.method}")
            print(f"kappa = {out['kappa_re']:.8g} {out['kappa_im']:+.8g}i")
            print(f"<Q1> = {out['Q1']:.10g}  (slip {out['Q1_slip']:.10g}, inertia {out['Q1_inertia']:.10g})")
            print(f"max|<P1>| = {np.max(np.abs(r.P1)):.10g} at Z = {r.Z[np.argmax(np.abs(r.P1))]:.4g}")
            if pc is not None:
                print(f"device (beta = {out['dimensionless']['beta']:.4g}): {si_text(out['si'])}")
        return 0
    if args.quadrature == "published":
        raise CLIError("--quadrature published needs the stations of one case: give one --Wo and "
                       "one --gamma (a sweep reports <Q1> only)")
    r = theory.streaming(Wo, gamma, theta, vartheta, control=args.control, method=args.method,
                         Z=np.array([0.0, 1.0]), tension=args.tension, variant=args.variant)
    rows = np.column_stack([Wo, gamma, theta, vartheta, np.real(r.kappa), np.imag(r.kappa),
                            r.Q1, r.Q1_slip, r.Q1_inertia])
    _write_csv(args, SWEEP_HEADER, rows)
    return 0


def _cmd_theory_primary(args):
    _control(args)
    Wo, gamma = _grid(args)
    if Wo.size != 1:
        raise CLIError("primary takes a single (Wo, gamma); use 'theory streaming' for sweeps")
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
        _print_json(args, out)
    else:
        _write_csv(args, ["Z", "P0a_re", "P0a_im", "UY0a_re", "UY0a_im", "UZ0a_re", "UZ0a_im"],
                   np.column_stack([r.Z, r.P0a.real, r.P0a.imag, r.UY0a.real, r.UY0a.imag,
                                    r.UZ0a.real, r.UZ0a.imag]))
    return 0


def _cmd_theory_params(args):
    given = given_dimensional(args) + (["--nu"] if args.nu is not None else [])
    if args.paper is not None:
        if given:
            raise CLIError(f"--paper takes the paper's dimensional values: drop {' '.join(given)}")
        inputs.finite_positive("--paper WO", args.paper[0])
        inputs.finite_positive("--paper GAMMA", args.paper[1])
        pc = paper_physical(*args.paper)
    else:
        pc = physical_case(args, flow=True) if given else None
        if pc is None:
            raise CLIError("give the device (--h0 --b0 --l --E|--G --nu --rho-f --mu-f --omega "
                           "--p0|--q0) or --paper WO GAMMA")
    _device_warnings(pc)
    print(json.dumps({"physical": pc.as_dict(), "dimensionless": pc.dimensionless().as_dict()},
                     indent=2, default=json_default))
    return 0
