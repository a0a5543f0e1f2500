"""Archives: the published data set's per-step CSV layout, and our own checksummed bundles.

Published layout (one folder per run; `np.savetxt` default format "%.18e", delimiter ",", no header;
all coordinates are reference coordinates in metres; see PUBLISHED_FILES):
    pmeanCCCCCC.csv     500 x 1  height average of p at z_j = linspace(0, l, 500)[j]        [Pa]
    dispdataCCCCCC.csv  500 x 2  mesh displacement (u_z, u_y) at (z_j, y = h0)              [m]
    qinCCCCCC.csv         1 x 4  Qin (reference normal), Qin (Nanson: spatial flux), Qout
                                 (reference), Qout (Nanson); inlet values < 0 for flow in +z  [m^2/s]
    vData{In,Mid,Out}CCCCCC.csv  351 x 2  (v_z, v_y) at z = 0, l/2, l, y_k = linspace(0, h0, 351) [m/s]
Time convention (the published scripts): the loop starts at t = Dt with counter 0, so file CCCCCC holds
the state at t = (CCCCCC + 1) Dt, Dt = period/steps_per_cycle, phase T = 2 pi (CCCCCC + 1)/spc
(`published_phase`).  The published set has spc = 350 and counts 2099..2449 (phases 0..2 pi
inclusive); like the published plotting script, the reductions use the last run of spc consecutive
files that starts at phase 0 (2099..2448), else the last spc consecutive files.

`reduce_published` turns such a folder into the reductions our runs get (alefsi.fem.sampling): P/p0,
U/(beta h0) and Q (flow rates in the scale p0 h0^3/(mu_f l), the Nanson/spatial ones), their first
harmonics and cycle means, and the first harmonic of the velocity profiles V_Z(Y) = v_z/v_c.  Every
file is checked: numbers only, the expected columns, the same rows at every step, no NaN/Inf; each
error names the file (and the line).  A z column (accepted as an extra first column) must be in
metres; a z that looks scaled (Z = z/l or z/h0) is refused with that hint.
`write_bundle` / `read_bundle`: our compact archive (reduced arrays + metadata, sha256-checked).
No dolfin here.
"""
from __future__ import annotations

import hashlib
import io
import json
import re
import zipfile
from dataclasses import dataclass, field
from pathlib import Path
from typing import Optional

import numpy as np

from alefsi.errors import InputError
from alefsi.output.provenance import provenance
from alefsi.output.results import cycle_mean, first_harmonic
from alefsi.output.rundir import CHECKPOINT, SUMMARY, read_json, write_bytes_atomic

__all__ = ["Reduced", "reduce_published", "write_bundle", "read_bundle", "reduce_run_dir", "load_any",
           "BUNDLE_VERSION", "PUBLISHED_FILES", "PUBLISHED_STEPS_PER_CYCLE", "PROFILE_STATIONS",
           "published_phase", "read_csv"]

BUNDLE_VERSION = 2               # 2: flow rates, velocity profiles, provenance (1 is still read)
PUBLISHED_STEPS_PER_CYCLE = 350
# file kind -> (allowed column counts: plain and with a leading z column, rows: None = any)
PUBLISHED_FILES = {"pmean": ((1, 2), None), "dispdata": ((2, 3), None), "qin": ((4,), 1),
                   "vDataIn": ((2,), None), "vDataMid": ((2,), None), "vDataOut": ((2,), None)}
REQUIRED = ("pmean", "dispdata")
# velocity-profile file -> (station name, Z of the station)
PROFILE_STATIONS = {"vDataIn": ("in", 0.0), "vDataMid": ("mid", 0.5), "vDataOut": ("out", 1.0)}
_STEP = re.compile(r"^(" + "|".join(PUBLISHED_FILES) + r")(\d+)\.csv$")


def published_phase(count, steps_per_cycle: int):
    """Phase T = omega t of published file number `count`: t = (count + 1) Dt."""
    return 2 * np.pi * (np.asarray(count) + 1) / steps_per_cycle


@dataclass
class Reduced:
    """Reductions of one run, in the paper's scalings, at stations Z (last axis).

    The flow-rate and profile fields are None where the source has none (bundles of version 1)."""
    Z: np.ndarray
    P0: np.ndarray          # complex first harmonic of P/p0, P ~ Re[P0 e^{iT}]
    P1: np.ndarray          # <P>/(beta p0)
    UY1: np.ndarray         # <U_Y>/beta
    UZ1: np.ndarray         # <U_Z>/beta
    UY_T0: np.ndarray       # U_Y at T = 0 (phase 0 of the cycle)
    UZ_T0: np.ndarray
    meta: dict
    Q0_in: Optional[complex] = None     # first harmonic of Q at the inlet (flow in +z positive)
    Q0_out: Optional[complex] = None
    Q1_in: Optional[float] = None       # <Q>/beta at the inlet (theory: <Q1>)
    Q1_out: Optional[float] = None
    Y: Optional[np.ndarray] = None      # points of the velocity profiles, Y = y/h0
    VZ0: dict = field(default_factory=dict)   # station ("in", "mid", "out") -> harmonic of V_Z(Y)


# --------------------------------------------------------------------------- reading CSV files
def _is_header(tokens) -> bool:
    """A header line names columns: no token is a number (note float('nan') is a number)."""
    def num(t):
        try:
            float(t)
            return True
        except ValueError:
            return False
    return bool(tokens) and not any(num(t) for t in tokens)


def read_csv(path: Path, cols=None, rows=None) -> np.ndarray:
    """A numeric CSV as a 2-D array; any problem is a ValueError naming the file (and the line).

    One header line of column names is allowed; cols: allowed column counts; rows: required rows."""
    path = Path(path)
    try:
        lines = path.read_text().splitlines()
    except (OSError, UnicodeDecodeError) as exc:
        raise InputError(f"{path}: cannot read ({getattr(exc, 'strerror', None) or exc})") from None
    data, first = [], True
    for i, ln in enumerate(lines, 1):
        tokens = [t for t in re.split(r"[,;\s]+", ln.strip()) if t]
        if not tokens:
            continue
        try:
            data.append((i, [float(t) for t in tokens]))
        except ValueError:
            if not (first and _is_header(tokens)):
                raise InputError(f"{path}, line {i}: not a row of numbers: {ln.strip()[:60]!r}") from None
        first = False
    if not data:
        raise InputError(f"{path}: no data (empty file)")
    widths = sorted({len(v) for _, v in data})
    if len(widths) != 1:
        raise InputError(f"{path}: rows of {' and '.join(map(str, widths))} columns (malformed)")
    a = np.array([v for _, v in data], dtype=float)
    bad = ~np.all(np.isfinite(a), axis=1)
    if np.any(bad):
        raise InputError(f"{path}, line {data[int(np.argmax(bad))][0]}: NaN or Inf (a diverged run or "
                         f"a damaged file)")
    if cols is not None and a.shape[1] not in cols:
        raise InputError(f"{path}: {a.shape[1]} columns, expected {' or '.join(map(str, cols))}")
    if rows is not None and a.shape[0] != rows:
        raise InputError(f"{path}: {a.shape[0]} rows, expected {rows}")
    return a


# --------------------------------------------------------------------------- the published layout
def _index(folder: Path) -> dict:
    """count -> {kind: path} of the published files in `folder`."""
    steps = {}
    for f in folder.iterdir():
        m = _STEP.match(f.name)
        if m:
            steps.setdefault(int(m.group(2)), {})[m.group(1)] = f
    return steps


def _window(folder: Path, counts, spc: int) -> list:
    """The counts reduced: the last run of spc consecutive counts starting at phase 0, else the last
    spc consecutive ones (module docstring)."""
    counts = sorted(counts)
    runs, start = [], 0
    for i in range(1, len(counts) + 1):
        if i == len(counts) or counts[i] != counts[i - 1] + 1:
            runs.append(counts[start:i])
            start = i
    full = [r for r in runs if len(r) >= spc]
    if not full:
        longest = max(runs, key=len) if runs else []
        raise InputError(f"{folder}: {len(longest)} consecutive steps (of {len(counts)} with pmean and "
                         f"dispdata files), need one cycle of {spc} (--steps-per-cycle)")
    r = full[-1]
    at_zero = [i for i in range(len(r) - spc + 1) if (r[i] + 1) % spc == 0]
    i0 = at_zero[-1] if at_zero else len(r) - spc
    return r[i0:i0 + spc]


def _check_z(path: Path, z: np.ndarray, length: float, h0: float) -> np.ndarray:
    """Z = z/l of a z column in metres; a z that looks scaled is refused with a hint."""
    zmax = float(np.max(z))
    if abs(zmax - length) <= 1e-6 * length:
        return z / length
    hint = ""
    if abs(zmax - 1.0) < 1e-6:
        hint = ": z looks scaled as Z = z/l (0..1) rather than in metres"
    elif abs(zmax - length / h0) <= 1e-6 * length / h0:
        hint = ": z looks scaled by h0 (0..l/h0) rather than in metres"
    raise InputError(f"{path}: its z column ends at {zmax:.6g} but the channel is l = {length:.6g} m "
                     f"long{hint} (give the case's --l, or write z in metres)")


def _read_step(paths: dict, pc) -> dict:
    """One step's files as scaled arrays (P/p0, U/(beta h0), Q, V_Z) with their stations."""
    beta_h0, l, h0 = pc.displacement_scale, pc.l, pc.h0
    out = {}
    a = read_csv(paths["pmean"], *PUBLISHED_FILES["pmean"])
    out["P"] = a[:, -1] / pc.pressure_scale
    out["Zp"] = _check_z(paths["pmean"], a[:, 0], l, h0) if a.shape[1] == 2 else None
    b = read_csv(paths["dispdata"], *PUBLISHED_FILES["dispdata"])
    out["UZ"], out["UY"] = b[:, -2] / beta_h0, b[:, -1] / beta_h0
    out["Zu"] = _check_z(paths["dispdata"], b[:, 0], l, h0) if b.shape[1] == 3 else None
    if "qin" in paths:
        q = read_csv(paths["qin"], *PUBLISHED_FILES["qin"])[0] / pc.flux_scale
        out["Q_in"], out["Q_out"] = -q[1], q[3]               # Nanson (spatial) fluxes, +z positive
        out["Q_in_ref"], out["Q_out_ref"] = -q[0], q[2]
    for kind in PROFILE_STATIONS:
        if kind in paths:
            out[kind] = read_csv(paths[kind], *PUBLISHED_FILES[kind])[:, 0] / pc.velocity_scale
    return out


def _kind_of(key: str) -> str:
    """The file kind a reduced array of _read_step comes from."""
    if key in ("P", "Zp"):
        return "pmean"
    if key in ("UZ", "UY", "Zu"):
        return "dispdata"
    return "qin" if key.startswith("Q") else key


def _stack(folder, steps, idx, optional, pc) -> dict:
    """Every step of the window read and stacked; a kind present at some steps only is an error,
    and so are steps whose files differ in length."""
    present = {k for k in optional if any(k in steps[n] for n in idx)}
    for k in present:
        miss = [n for n in idx if k not in steps[n]]
        if miss:
            raise InputError(f"{folder}: {k}{miss[0]:06d}.csv is missing ({len(miss)} of the cycle's "
                             f"{len(idx)} {k} files)")
    per = []
    for n in idx:
        paths = {k: p for k, p in steps[n].items() if k in REQUIRED or k in present}
        s = _read_step(paths, pc)
        for k, v in (s.items() if per else ()):
            if v is not None and np.shape(v) != np.shape(per[0][k]):
                raise InputError(f"{paths[_kind_of(k)]}: {np.size(v)} values, {np.size(per[0][k])} in "
                                 f"the cycle's first step ({idx[0]:06d})")
        per.append(s)
    return {k: (np.array([s[k] for s in per]) if per[0][k] is not None else None) for k in per[0]}


def reduce_published(folder, pc, *, steps_per_cycle: int | None = None) -> Reduced:
    """Reduce a published-layout folder as our runs are reduced.

    pc: the theory.params.PhysicalCase of the run (p0, h0, l, mu_f, C_W: the scales);
    steps_per_cycle: default PUBLISHED_STEPS_PER_CYCLE (350)."""
    folder = Path(folder)
    spc = PUBLISHED_STEPS_PER_CYCLE if steps_per_cycle is None else int(steps_per_cycle)
    if spc < 4:
        raise InputError(f"--steps-per-cycle must be >= 4 (got {spc})")
    steps = _index(folder)
    counts = [n for n, d in steps.items() if all(k in d for k in REQUIRED)]
    if not counts:
        raise InputError(f"{folder}: no pmeanCCCCCC.csv with dispdataCCCCCC.csv (not a published-"
                         f"layout folder)")
    idx = _window(folder, counts, spc)
    s = _stack(folder, steps, idx, [k for k in PUBLISHED_FILES if k not in REQUIRED], pc)
    return _reduce(s, idx, spc, pc, folder)


def _reduce(s: dict, idx, spc: int, pc, folder) -> Reduced:
    beta = pc.dimensionless().beta
    phases = published_phase(idx, spc)
    i_T0 = int(np.argmin(np.abs(np.angle(np.exp(1j * phases)))))      # the step at phase T = 0
    P, UY, UZ = s["P"], s["UY"], s["UZ"]
    Z = s["Zp"][0] if s["Zp"] is not None else np.linspace(0.0, 1.0, P.shape[1])
    Zu = s["Zu"][0] if s["Zu"] is not None else np.linspace(0.0, 1.0, UY.shape[1])
    same = Zu.size == Z.size and np.allclose(Zu, Z)
    on_Z = (lambda y: y) if same else (lambda y: np.interp(Z, Zu, y))
    harm = lambda x: first_harmonic(x, phases, spc)                      # noqa: E731
    red = Reduced(Z=Z, P0=harm(P), P1=cycle_mean(P, spc) / beta,
                  UY1=on_Z(cycle_mean(UY, spc)) / beta, UZ1=on_Z(cycle_mean(UZ, spc)) / beta,
                  UY_T0=on_Z(UY[i_T0]), UZ_T0=on_Z(UZ[i_T0]),
                  meta={"source": str(folder), "layout": "published", "steps_per_cycle": spc,
                        "steps": [idx[0], idx[-1]], "phase_of_first_step": float(phases[0]),
                        "time_convention": "file C holds t = (C + 1) Dt",
                        "case": {"physical": pc.as_dict(), "dimensionless": pc.dimensionless().as_dict()}})
    if s.get("Q_in") is not None:
        red.Q0_in, red.Q0_out = complex(harm(s["Q_in"])), complex(harm(s["Q_out"]))
        red.Q1_in, red.Q1_out = (float(cycle_mean(s[k], spc)) / beta for k in ("Q_in", "Q_out"))
        red.meta["Q1_reference_normal"] = {k: float(cycle_mean(s[k + "_ref"], spc)) / beta
                                           for k in ("Q_in", "Q_out")}
    for kind, (name, _) in PROFILE_STATIONS.items():
        if s.get(kind) is not None:
            red.VZ0[name] = harm(s[kind])
            red.Y = np.linspace(0.0, 1.0, s[kind].shape[1])
    return red


# --------------------------------------------------------------------------- our runs and bundles
def _need(d: dict, keys, path) -> None:
    missing = [k for k in keys if k not in d]
    if missing:
        raise InputError(f"{path} lacks {', '.join(missing)} (not written by `alefsi simulate`, or "
                         f"by another version?)")


def reduce_run_dir(run_dir) -> Reduced:
    """The reductions stored in one of our run folders (summary.json)."""
    d = Path(run_dir)
    path = d / SUMMARY
    s = read_json(path, "a finished run folder of `alefsi simulate`")
    _need(s, ("Z", "P0_sim_re", "P0_sim_im", "P1_sim", "UY1_sim", "UZ1_sim", "UY_T0_sim", "UZ_T0_sim"),
          path)
    arr = lambda k: np.asarray(s[k], dtype=float)                       # noqa: E731
    red = Reduced(Z=arr("Z"), P0=arr("P0_sim_re") + 1j * arr("P0_sim_im"), P1=arr("P1_sim"),
                  UY1=arr("UY1_sim"), UZ1=arr("UZ1_sim"), UY_T0=arr("UY_T0_sim"),
                  UZ_T0=arr("UZ_T0_sim"),
                  meta={"source": str(d), "layout": "alefsi-run", "method": s.get("method", "time"),
                        "case": s.get("case"),
                        "numerics": s.get("numerics"), "mesh": s.get("mesh"), "steps": s.get("steps"),
                        "provenance": s.get("provenance")})
    if "Q_in_harmonic" in s and "Q1_in_sim" in s:
        red.Q0_in, red.Q0_out = (complex(*s[k]) for k in ("Q_in_harmonic", "Q_out_harmonic"))
        red.Q1_in, red.Q1_out = float(s["Q1_in_sim"]), float(s["Q1_out_sim"])
    return red


def _arrays(r: Reduced) -> dict:
    a = dict(Z=r.Z, P0_re=r.P0.real, P0_im=r.P0.imag, P1=r.P1, UY1=r.UY1, UZ1=r.UZ1, UY_T0=r.UY_T0,
             UZ_T0=r.UZ_T0)
    if r.Q0_in is not None:
        a["Q"] = np.array([r.Q0_in.real, r.Q0_in.imag, r.Q0_out.real, r.Q0_out.imag, r.Q1_in, r.Q1_out])
    if r.Y is not None:
        a["Y"] = r.Y
        for name, v in r.VZ0.items():
            a[f"VZ0_{name}_re"], a[f"VZ0_{name}_im"] = v.real, v.imag
    return a


def write_bundle(run_dir, out_file) -> Path:
    """A compact archive of a run: reduced arrays (npz) + metadata (json) + their sha256, in one zip,
    written to a temp file in the target folder and renamed (nothing is left on failure)."""
    r = reduce_run_dir(run_dir)
    buf = io.BytesIO()
    np.savez_compressed(buf, **_arrays(r))
    arrays = buf.getvalue()
    meta = json.dumps({"bundle_version": BUNDLE_VERSION, **r.meta, "written_by": provenance()},
                      indent=1, default=str).encode()
    sums = {"arrays.npz": hashlib.sha256(arrays).hexdigest(), "meta.json": hashlib.sha256(meta).hexdigest()}

    data = io.BytesIO()                  # in memory: a full disk fails the one write, naming the file
    with zipfile.ZipFile(data, "w", zipfile.ZIP_DEFLATED) as z:
        z.writestr("arrays.npz", arrays)
        z.writestr("meta.json", meta)
        z.writestr("SHA256SUMS", "".join(f"{h}  {n}\n" for n, h in sums.items()))
    out = Path(out_file)
    write_bytes_atomic(out, data.getvalue())
    return out


def _open_bundle(path) -> tuple:
    """(arrays bytes, meta bytes, sums) of a bundle; anything else is a ValueError naming the file."""
    try:
        with zipfile.ZipFile(path) as z:
            names = set(z.namelist())
            need = {"arrays.npz", "meta.json", "SHA256SUMS"}
            if not need <= names:
                raise InputError(f"{path} is a zip file but not a bundle of `alefsi archive` (it lacks "
                                 f"{', '.join(sorted(need - names))})")
            arrays, meta, sums_text = z.read("arrays.npz"), z.read("meta.json"), z.read("SHA256SUMS")
    except zipfile.BadZipFile:
        raise InputError(f"{path} is not a bundle of `alefsi archive` (not a zip file)") from None
    except OSError as exc:
        raise InputError(f"cannot read {path}: {exc.strerror or exc}") from None
    sums = {}
    for ln in sums_text.decode(errors="replace").splitlines():
        parts = ln.split("  ")
        if len(parts) != 2:
            raise InputError(f"{path}: SHA256SUMS is malformed (the bundle is corrupt or was edited)")
        sums[parts[1]] = parts[0]
    return arrays, meta, sums


def read_bundle(path) -> Reduced:
    """Read and verify a bundle written by write_bundle (a checksum mismatch is an error)."""
    arrays, meta, sums = _open_bundle(path)
    for name, blob in (("arrays.npz", arrays), ("meta.json", meta)):
        if hashlib.sha256(blob).hexdigest() != sums.get(name):
            raise InputError(f"{path}: checksum mismatch in {name} (the bundle is corrupt or was edited)")
    with np.load(io.BytesIO(arrays)) as a:
        d = {k: a[k] for k in a.files}
    m = json.loads(meta)
    if m.get("bundle_version") not in (1, BUNDLE_VERSION):
        raise InputError(f"{path}: bundle_version {m.get('bundle_version')} (this code reads 1 and "
                         f"{BUNDLE_VERSION})")
    r = Reduced(Z=d["Z"], P0=d["P0_re"] + 1j * d["P0_im"], P1=d["P1"], UY1=d["UY1"], UZ1=d["UZ1"],
                UY_T0=d["UY_T0"], UZ_T0=d["UZ_T0"], meta=m)
    if "Q" in d:
        q = d["Q"]
        r.Q0_in, r.Q0_out, r.Q1_in, r.Q1_out = complex(q[0], q[1]), complex(q[2], q[3]), q[4], q[5]
    if "Y" in d:
        r.Y = d["Y"]
        r.VZ0 = {k[4:-3]: d[k] + 1j * d[k[:-3] + "_im"] for k in d if k.startswith("VZ0_") and
                 k.endswith("_re")}
    return r


def load_any(path, pc=None, steps_per_cycle=None) -> Reduced:
    """A run folder, a bundle (.zip) or a published-layout folder (which needs the PhysicalCase pc)."""
    p = Path(path)
    if p.is_file():
        return read_bundle(p)
    if (p / SUMMARY).exists():
        return reduce_run_dir(p)
    if (p / "run.json").exists():
        how = (f"resume it with `alefsi simulate --resume {p}`" if (p / CHECKPOINT).exists()
               else "it holds no results")
        raise InputError(f"{p} is a run folder of `alefsi simulate` that did not finish (no "
                         f"{SUMMARY}): {how}")
    if pc is None:
        raise InputError(f"{p} is not a run folder (no {SUMMARY}): a published-layout folder needs the "
                         f"case (--case WO GAMMA or the dimensional flags)")
    return reduce_published(p, pc, steps_per_cycle=steps_per_cycle)
