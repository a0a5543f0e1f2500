"""`alefsi compare` and `alefsi archive`: the command handlers (parsers in alefsi.cli).

compare: an archive (published-layout folder, our run folder or a bundle) against the theory and,
optionally, another run; the case of a published-layout folder comes from `--case WO GAMMA` (the
paper's dimensional case) or from the dimensional flags (any device).  Every path is checked
before any work.  archive: a checksummed bundle of a finished run; an existing bundle is replaced
only with --overwrite.  No dolfin import.
"""
from __future__ import annotations

import re
import sys
from pathlib import Path

from alefsi.cli import inputs
from alefsi.cli.dimensional import add_dimensional_flags, given_dimensional, physical_case
from alefsi.data import archive, compare
from alefsi.errors import CLIError
from theory.params import Dimensionless, paper_physical

__all__ = ["add_archive_parsers", "cmd_compare", "cmd_archive"]


def _physical(args):
    """The PhysicalCase of --case or of the dimensional flags (None if neither)."""
    dims = given_dimensional(args) + (["--nu"] if getattr(args, "nu", None) is not None else [])
    if args.case is not None:
        if dims:
            raise CLIError(f"--case takes the paper's dimensional case: drop {' '.join(dims)}")
        inputs.finite_positive("--case WO", args.case[0])
        inputs.finite_positive("--case GAMMA", args.case[1])
        return paper_physical(*args.case)
    if dims and not given_dimensional(args):
        raise CLIError("--nu alone is not a device: give the dimensional flags (--h0 --b0 --l ...) "
                       "or --case WO GAMMA")
    return physical_case(args)


def _groups(red, pc):
    if pc is not None:
        return pc.dimensionless()
    meta = (red.meta.get("case") or {}).get("dimensionless")
    if not meta:
        raise CLIError("this archive carries no case: give --case WO GAMMA or the dimensional flags")
    return Dimensionless(**{k: meta[k] for k in ("Wo", "gamma", "beta", "nu", "eps_f", "eps_s",
                                                 "control")})


def _case_text(d) -> str:
    return f"Wo={d.Wo:.4g} gamma={d.gamma:.4g} beta={d.beta:.4g} eps={d.eps_f:.4g}"


def _same_case(a, b, rtol: float = 1e-3) -> bool:
    return all(abs(getattr(a, k) - getattr(b, k)) <= rtol * max(abs(getattr(a, k)), abs(getattr(b, k)))
               for k in ("Wo", "gamma", "beta", "eps_f", "eps_s"))


_PUBLISHED_NAME = re.compile(r"FSIGm(\d+)pt(\d+)Wo([0-9.]+)$")


def _name_case(path):
    """(Wo, gamma) a published-layout folder's name states (FSIGm1pt0Wo2: gamma = 1, Wo = 2), or None."""
    m = _PUBLISHED_NAME.search(Path(path).name)
    if not m:
        return None
    return float(m.group(3).rstrip(".")), float(f"{m.group(1)}.{m.group(2)}")


def _notes(src, d, against, d_against, case_flag, against_flag) -> list:
    """What a reader of the table must know: runs of different cases, a folder named for another
    case than --case (or --against-case)."""
    out = []
    for path, given in ((src, case_flag), (against, against_flag or case_flag)):
        named = _name_case(path) if path is not None else None
        if named and given is not None and (abs(named[0] - given[0]) > 1e-3 * given[0]
                                             or abs(named[1] - given[1]) > 1e-3 * given[1]):
            out.append(f"{_label(path)}'s name says Wo={named[0]:g} gamma={named[1]:g} but the case "
                       f"given is Wo={given[0]:g} gamma={given[1]:g}: check --case")
    if d_against is not None and not _same_case(d, d_against):
        out.append(f"the two runs are of different cases ({_label(src)}: {_case_text(d)}; "
                   f"{_label(against)}: {_case_text(d_against)}): their differences include the "
                   f"change of case, not only numerics")
    return out


def _label(path) -> str:
    """A short name for a table column or a legend: the folder or file name, not the whole path."""
    p = Path(path)
    return p.name or str(p)


def _table(src, red, d, others) -> None:
    print(f"archive {src} ({red.meta.get('layout')}): {red.Z.size} stations; "
          f"Wo={d.Wo:.4g} gamma={d.gamma:.4g} beta={d.beta:.4g}")
    cols = [name for name, _ in others]
    diffs = [compare.differences(red, o) for _, o in others]
    print("| RMS difference | " + " | ".join(f"vs {c}" for c in cols) + " |")
    print("|---|" + "---|" * len(cols))
    for key in diffs[0]:
        vals = [dd[key] for dd in diffs]
        if all(v is None for v in vals):
            continue                                  # a quantity neither side has
        print(f"| {key} | " + " | ".join("-" if v is None else f"{v:.4g}" for v in vals) + " |")


def cmd_compare(args) -> int:
    src = inputs.input_path(args.archive, "archive")
    if args.against is not None:
        args.against = inputs.input_path(args.against, "--against")
    if args.plot is not None:
        if Path(args.plot).suffix.lower() not in (".png", ".pdf", ".svg"):
            raise CLIError(f"--plot {args.plot}: give a .png, .pdf or .svg file")
        args.plot = inputs.output_file(args.plot, "--plot")
    pc = _physical(args)
    published = src.is_dir() and not (src / "summary.json").exists() and not (src / "run.json").exists()
    if args.steps_per_cycle is not None and not published:
        raise CLIError("--steps-per-cycle is for a published-layout folder only (a run folder or a "
                       "bundle knows its own)")
    red = archive.load_any(src, pc=pc, steps_per_cycle=args.steps_per_cycle)
    d = _groups(red, pc)
    others, d_against = [("theory", compare.theory_reduced(d, red.Z, Y=red.Y))], None
    if args.against is not None:
        pc_against = _against_case(args, pc)
        other = archive.load_any(args.against, pc=pc_against, steps_per_cycle=args.steps_per_cycle)
        d_against = _groups(other, pc_against)
        others.append((_label(args.against), other))
    for note in _notes(src, d, args.against, d_against, args.case, args.against_case):
        print(f"alefsi: note: {note}", file=sys.stderr)
    _table(src, red, d, others)
    if args.plot:
        _plot(args.plot, red, _label(src), others, d, d_against)
        print(f"wrote {args.plot}")
    return 0


def _against_case(args, pc):
    """The case of --against when it is a published-layout folder: --against-case, else the
    archive's own (--case or the dimensional flags)."""
    if args.against_case is None:
        return pc
    inputs.finite_positive("--against-case WO", args.against_case[0])
    inputs.finite_positive("--against-case GAMMA", args.against_case[1])
    return paper_physical(*args.against_case)


def _plot(path, red, name, others, d, d_against) -> None:
    from alefsi.figures.style import legend_outside, save_figure, subplots
    fig, ax = subplots(1, 3, width=3.0)
    title = f"{name}: {_case_text(d)}"
    if d_against is not None and not _same_case(d, d_against):
        title += f"\n{others[-1][0]}: {_case_text(d_against)} (another case)"
    fig.suptitle(title, fontsize=8)
    panels = [("P1", r"$\langle P\rangle/\beta$"), ("UY1", r"$\langle U_Y\rangle/\beta$"),
              ("UZ1", r"$\langle U_Z\rangle/\beta$")]
    for a, (key, lab) in zip(ax[0], panels):
        a.plot(red.Z, getattr(red, key), "k.", ms=2, label=name)
        for other, o in others:
            a.plot(o.Z, getattr(o, key), label=other if other != "theory" else f"theory ({_case_text(d)})")
        a.set_xlabel("$Z$")
        a.set_ylabel(lab)
    legend_outside(ax[0, -1])
    save_figure(fig, path)


def cmd_archive(args) -> int:
    d = inputs.input_path(args.run_dir, "run folder", kind="dir")
    if not (d / "summary.json").exists():
        how = " (it has a checkpoint: finish it with `alefsi simulate --resume`)" \
            if (d / "checkpoint.npz").exists() else ""
        raise CLIError(f"{d} is not a finished run folder (no summary.json){how}")
    out = inputs.output_file(args.out if args.out is not None else d / "bundle.zip", "--out",
                             overwrite=args.overwrite)
    print(archive.write_bundle(d, out))
    return 0


def add_archive_parsers(sub):
    c = sub.add_parser("compare", help="compare an archive (published layout, our run folder or bundle) "
                                       "with the theory and, optionally, another run")
    c.add_argument("archive", help="published-layout folder, our run folder, or a bundle .zip")
    c.add_argument("--case", nargs=2, type=float, metavar=("WO", "GAMMA"), default=None,
                   help="the paper's case of a published-layout folder (sets p0, beta, h0, l); or "
                        "give the device with the dimensional flags below")
    c.add_argument("--steps-per-cycle", type=int, default=None,
                   help="published layout: steps per cycle (default 350, the published Dt = T/350)")
    c.add_argument("--against", default=None, help="another run folder, bundle or published-layout "
                   "folder to compare with (a published-layout one: of the same case, or --against-case)")
    c.add_argument("--against-case", nargs=2, type=float, metavar=("WO", "GAMMA"), default=None,
                   help="the paper's case of a published-layout --against folder (default: the case of "
                        "the archive)")
    c.add_argument("--plot", default=None, help="write a PNG comparing the reductions")
    add_dimensional_flags(c, title="the device of a published-layout folder (SI; instead of --case)")
    c.set_defaults(func=cmd_compare)
    a = sub.add_parser("archive", help="write a compact checksummed bundle of a run folder")
    a.add_argument("run_dir")
    a.add_argument("--out", default=None, help="bundle file (default RUN_DIR/bundle.zip)")
    a.add_argument("--overwrite", action="store_true", help="replace an existing bundle file")
    a.set_defaults(func=cmd_archive)
