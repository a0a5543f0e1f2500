"""`alefsi sweep`: a grid of (Wo, gamma) cases (alefsi.pipeline.sweep), or one device in SI units over
drive frequencies and amplitudes (alefsi.pipeline.device_sweep); resumable.  dolfin is imported by
the runs only."""
from __future__ import annotations

import argparse
import json
import math
import sys
from pathlib import Path

from alefsi.config.methods import METHODS, spec
from alefsi.config.numerics import Numerics
from alefsi.config.presets import PRESETS, preset
from alefsi.errors import CLIError
from alefsi.pipeline import device_sweep as devices
from alefsi.pipeline.executors import ENGINES
from alefsi.pipeline.sweep import SWEEP_INPUT, progress, read_inputs, sweep

from .dimensional import DIMENSIONAL_FLAGS, add_dimensional_flags, physical_case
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
    add_dimensional_flags(p, skip=DEVICE_LISTS, title="one device in physical units (SI) over drive "
                          "frequencies and amplitudes, instead of --Wo --gamma --beta --eps")
    p.add_argument("--freq-hz", default=None, help=f"drive frequencies f [Hz] of the device: {RANGE_HELP}")
    p.add_argument("--p0", default=None, help=f"inlet pressure amplitudes [Pa] of the device: {RANGE_HELP}")
    p.add_argument("--q0", default=None,
                   help=f"flow-rate amplitudes [m^2/s per unit width] of the device (flow control): "
                        f"{RANGE_HELP}")
    p.add_argument("--omega", default=None, help="(a device sweep takes --freq-hz in Hz)")
    p.set_defaults(func=_cmd_sweep)
    return p


DEVICE_LISTS = ("omega", "p0", "q0")          # the device flags a device sweep takes as lists


def _device_given(args) -> list:
    return [f"--{f}" for f in DIMENSIONAL_FLAGS if f not in DEVICE_LISTS
            and getattr(args, f.replace("-", "_"), None) is not None]


def _new_device(args) -> dict:
    """The inputs of a device sweep: the device flags, --freq-hz and --p0 (or --q0) lists."""
    if args.omega is not None:
        raise CLIError("a device sweep takes the drive frequencies as --freq-hz (Hz): drop --omega")
    clash = [f"--{k}" for k in ("Wo", "gamma", "beta", "eps") if getattr(args, k) is not None]
    if clash:
        raise CLIError(f"a device sweep is given in SI units: drop {' '.join(clash)}")
    if args.freq_hz is None:
        raise CLIError("a device sweep needs --freq-hz (drive frequencies in Hz)")
    if (args.p0 is None) == (args.q0 is None):
        raise CLIError("a device sweep needs exactly one of --p0 (Pa, pressure control) and --q0 "
                       "(m^2/s per unit width, flow control)")
    control = "pressure" if args.p0 is not None else "flow"
    if args.control is not None and args.control != control:
        raise CLIError(f"--control {args.control} does not go with --{'p0' if control == 'pressure' else 'q0'}"
                       f" (--control flow takes --q0, pressure --p0)")
    f_Hz = parse_range(args.freq_hz, "--freq-hz")
    loads = parse_range(args.p0 if args.p0 is not None else args.q0, "--p0" if args.p0 else "--q0")
    finite_positive("--freq-hz", f_Hz)
    finite_positive("--p0" if args.p0 is not None else "--q0", loads)
    first = _device_case(args, float(f_Hz[0]), float(loads[0]), control)
    device = devices.device_of(first)
    name = args.preset or "device"
    if name not in PRESETS:
        raise CLIError(f"--preset must be one of {', '.join(sorted(PRESETS))} (got {name!r})")
    method = args.method or "perturbation"
    return dict(device=device, f_Hz=f_Hz, loads=loads, method=method, numerics=preset(name),
                control=control, out=output_dir(args.out, "--out", args.new_folders))


def _device_case(args, f_Hz: float, load: float, control: str):
    """The PhysicalCase of the device flags at one (f, load), validated with the flags' names."""
    values = {f.replace("-", "_"): getattr(args, f.replace("-", "_"), None) for f in DIMENSIONAL_FLAGS}
    values.update(omega=2 * math.pi * f_Hz, p0=load if control == "pressure" else None,
                  q0=load if control == "flow" else None)
    return physical_case(argparse.Namespace(**values, control=control), flow=True)


def _cmd_device_sweep(args, kw) -> int:
    out = kw.pop("out")
    try:
        rows = devices.device_sweep(**kw, out=out, log=(lambda m: None) if args.quiet else print,
                                    jobs=args.jobs, resume=args.resume is not None,
                                    overwrite=args.overwrite)
    except KeyboardInterrupt as exc:
        print(f"alefsi: sweep interrupted: its finished cases are in {out}/sweep.csv; continue with "
              f"`alefsi sweep --resume {out}`", file=sys.stderr)
        return interrupted_code(exc)
    return _report(rows, out, lambda r: f"f = {r['f_Hz']:g} Hz", "frequency_response.png")


def _report(rows, out, name, figure: str) -> int:
    """The failed cases (name(row) says which) and the verdicts on stderr, the files on stdout;
    exit 1 when a case failed."""
    failed = [r for r in rows if r.get("validity") == "failed"]
    for r in failed:
        print(f"alefsi: case {name(r)} failed: {r['validity_reasons']}", file=sys.stderr)
    said = verdict_counts(rows)
    if said:
        print(f"alefsi: warning: of {len(rows)} cases, {said} (column 'validity' of {out}/sweep.csv; "
              f"docs/validity.md)", file=sys.stderr)
    print(f"sweep: {len(rows)} cases -> {out}/sweep.csv, {out}/{figure}"
          + (f" ({len(failed)} failed: their rows say why)" if failed else ""))
    return 1 if failed else 0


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


def _resumed_kind(args) -> str:
    try:
        return json.loads((Path(args.resume) / SWEEP_INPUT).read_text()).get("kind", "grid")
    except (OSError, ValueError):
        return "grid"                              # _resumed says what is wrong


def _resumed_device(args) -> dict:
    given = _device_given(args) + [f"--{k.replace('_', '-')}" for k in
                                   ("Wo", "gamma", "beta", "eps", "freq_hz", "p0", "q0", "method",
                                    "preset", "control") if getattr(args, k) is not None]
    if given or args.overwrite:
        raise CLIError(f"--resume takes the device and inputs from DIR/{SWEEP_INPUT}; drop "
                       f"{' '.join(given or ['--overwrite'])}")
    d = resume_folder(args.resume, "sweep folder")
    old = json.loads((d / SWEEP_INPUT).read_text())
    return dict(device=old["device"], f_Hz=old["f_Hz"], loads=old["load"], method=old["method"],
                numerics=Numerics.from_dict(old["numerics"]), control=old["control"], out=d)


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
    if args.resume is None and (_device_given(args) or args.freq_hz is not None):
        jobs_count(args.jobs)
        return _cmd_device_sweep(args, _new_device(args))
    if args.resume is None and any(getattr(args, k) is not None for k in ("freq_hz", "p0", "q0", "omega")):
        raise CLIError("--freq-hz, --p0, --q0 are for a device sweep: give the device (--h0 --b0 --l "
                       "--E --nu --rho-f --mu-f)")
    if args.resume is not None and _resumed_kind(args) == "device":
        return _cmd_device_sweep(args, _resumed_device(args))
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
    return _report(rows, out, lambda r: f"Wo={r['Wo']:g} gamma={r['gamma']:g}", "sweep_map.png")


