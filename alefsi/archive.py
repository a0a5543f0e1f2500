"""Archives: the published data set's per-step CSV layout, and our own checksummed bundles.

Published layout (one folder per run, one file per time step NNNNNN of the last cycle):
    pmeanNNNNNN.csv     height-averaged pressure at equally spaced stations along the channel [Pa]
    dispdataNNNNNN.csv  mesh displacement (u_z, u_y) at the interface stations [m]
    qinNNNNNN.csv       inlet/outlet flow rates (optional here)
    vData{In,Mid,Out}NNNNNN.csv  velocity across the channel at three stations (optional here)
File NNNNNN holds the state at time t = NNNNNN dt (dt = period/steps_per_cycle, t = 0 at the start),
so its phase is T = 2 pi NNNNNN/steps_per_cycle.  Each CSV may have a header line; a leading coordinate column is recognised when there is one more
column than values (pmean: 2 columns = z, p; dispdata: 3 columns = z, u_z, u_y).

`reduce_published` turns such a folder into exactly the reductions our runs get (alefsi.sampling):
P/p0, U/(beta h0), first harmonic and cycle average over the cycle the files span.
`write_bundle` / `read_bundle`: our compact archive (reduced arrays + metadata, sha256-checked).
No dolfin here.
"""
from __future__ import annotations

import hashlib
import io
import json
import re
import zipfile
from dataclasses import dataclass
from pathlib import Path

import numpy as np

from .sampling import cycle_mean, first_harmonic

__all__ = ["Reduced", "reduce_published", "write_bundle", "read_bundle", "reduce_run_dir", "load_any",
           "BUNDLE_VERSION"]

BUNDLE_VERSION = 1
_STEP = re.compile(r"^(pmean|dispdata|qin)(\d+)\.csv$")


@dataclass
class Reduced:
    """Reductions of one run, in the paper's scalings, at stations Z (last axis)."""
    Z: np.ndarray
    P0: np.ndarray          # complex first harmonic of P/p0, P ~ Re[P0 e^{iT}]
    P1: np.ndarray          # <P>/(beta p0)
    UY1: np.ndarray         # <U_Y>/beta
    UZ1: np.ndarray         # <U_Z>/beta
    UY_T0: np.ndarray       # U_Y at T = 0 (phase 0 of the cycle)
    UZ_T0: np.ndarray
    meta: dict


# --------------------------------------------------------------------------- readers
def _read_csv(path: Path) -> np.ndarray:
    text = path.read_text().strip().splitlines()
    if text and re.search(r"[A-Za-z]", text[0].replace("e-", "").replace("e+", "").replace("E", "")):
        text = text[1:]                                     # header
    rows = [[float(x) for x in re.split(r"[,\s;]+", ln.strip()) if x] for ln in text if ln.strip()]
    return np.asarray(rows, dtype=float)


def reduce_published(folder, *, p0: float, beta: float, h0: float, length: float,
                     steps_per_cycle: int | None = None) -> Reduced:
    """Reduce a published-layout folder (files of one cycle) as our runs are reduced."""
    folder = Path(folder)
    steps = {}
    for f in folder.iterdir():
        m = _STEP.match(f.name)
        if m:
            steps.setdefault(int(m.group(2)), {})[m.group(1)] = f
    idx = sorted(n for n, d in steps.items() if "pmean" in d and "dispdata" in d)
    if len(idx) < 4:
        raise ValueError(f"{folder}: need pmeanNNNNNN.csv and dispdataNNNNNN.csv for >= 4 steps "
                         f"(found {len(idx)})")
    spc = steps_per_cycle or len(idx)
    if len(idx) < spc:
        raise ValueError(f"{folder}: {len(idx)} steps but steps_per_cycle = {spc}")
    idx = idx[-spc:]                                          # the last full cycle
    if idx[-1] - idx[0] != spc - 1:
        raise ValueError(f"{folder}: steps {idx[0]}..{idx[-1]} are not one contiguous cycle of {spc}")
    P, UZ, UY = [], [], []
    z_p = z_u = None
    for n in idx:
        a = _read_csv(steps[n]["pmean"])
        if a.ndim == 2 and a.shape[1] >= 2:
            z_p, p = a[:, 0], a[:, 1]
        else:
            p = a.ravel()
        P.append(p / p0)
        b = _read_csv(steps[n]["dispdata"])
        if b.shape[1] == 3:
            z_u, uz, uy = b[:, 0], b[:, 1], b[:, 2]
        elif b.shape[1] == 2:
            uz, uy = b[:, 0], b[:, 1]
        else:
            raise ValueError(f"{steps[n]['dispdata']}: expected 2 (u_z, u_y) or 3 (z, u_z, u_y) columns")
        UZ.append(uz / (beta * h0))
        UY.append(uy / (beta * h0))
    P, UZ, UY = np.array(P), np.array(UZ), np.array(UY)
    Z = (z_p / length) if z_p is not None else np.linspace(0.0, 1.0, P.shape[1])
    Zu = (z_u / length) if z_u is not None else np.linspace(0.0, 1.0, UY.shape[1])
    # file NNNNNN holds the state at t = NNNNNN dt, dt = 2 pi/(omega spc): phase T = 2 pi NNNNNN/spc
    phases = 2 * np.pi * np.asarray(idx) / spc
    i_T0 = int(np.argmin(np.abs(np.angle(np.exp(1j * phases)))))      # the step at phase T = 0
    P0 = first_harmonic(P, phases, spc)                 # the same reductions as our runs
    Pm, UYm, UZm = (cycle_mean(x, spc) for x in (P, UY, UZ))
    interp = (lambda y: np.interp(Z, Zu, y)) if (Zu.size != Z.size or not np.allclose(Zu, Z)) else (lambda y: y)
    return Reduced(Z=Z, P0=P0, P1=Pm / beta, UY1=interp(UYm) / beta, UZ1=interp(UZm) / beta,
                   UY_T0=interp(UY[i_T0]), UZ_T0=interp(UZ[i_T0]),
                   meta={"source": str(folder), "layout": "published", "steps_per_cycle": spc,
                         "steps": [idx[0], idx[-1]], "p0": p0, "beta": beta, "h0": h0, "length": length})


# --------------------------------------------------------------------------- our runs and bundles
def reduce_run_dir(run_dir) -> Reduced:
    """The reductions stored in one of our run folders (summary.json)."""
    d = Path(run_dir)
    s = json.loads((d / "summary.json").read_text())
    arr = lambda k: np.asarray(s[k], dtype=float)
    return Reduced(Z=arr("Z"), P0=arr("P0_sim_re") + 1j * arr("P0_sim_im"), P1=arr("P1_sim"),
                   UY1=arr("UY1_sim"), UZ1=arr("UZ1_sim"), UY_T0=arr("UY_T0_sim"), UZ_T0=arr("UZ_T0_sim"),
                   meta={"source": str(d), "layout": "alefsi-run", "case": s.get("case"),
                         "numerics": s.get("numerics"), "mesh": s.get("mesh"), "steps": s.get("steps")})


def write_bundle(run_dir, out_file) -> Path:
    """A compact archive of a run: reduced arrays (npz) + metadata (json) + their sha256, in one zip."""
    r = reduce_run_dir(run_dir)
    buf = io.BytesIO()
    np.savez_compressed(buf, Z=r.Z, P0_re=r.P0.real, P0_im=r.P0.imag, P1=r.P1, UY1=r.UY1, UZ1=r.UZ1,
                        UY_T0=r.UY_T0, UZ_T0=r.UZ_T0)
    arrays = buf.getvalue()
    meta = json.dumps({"bundle_version": BUNDLE_VERSION, **r.meta}, indent=1, default=str).encode()
    sums = {"arrays.npz": hashlib.sha256(arrays).hexdigest(), "meta.json": hashlib.sha256(meta).hexdigest()}
    out = Path(out_file)
    out.parent.mkdir(parents=True, exist_ok=True)
    tmp = out.with_name(out.name + ".tmp")
    with zipfile.ZipFile(tmp, "w", zipfile.ZIP_DEFLATED) as z:
        z.writestr("arrays.npz", arrays)
        z.writestr("meta.json", meta)
        z.writestr("SHA256SUMS", "".join(f"{h}  {n}\n" for n, h in sums.items()))
    tmp.replace(out)
    return out


def read_bundle(path) -> Reduced:
    """Read and verify a bundle written by write_bundle (a checksum mismatch is an error)."""
    with zipfile.ZipFile(path) as z:
        arrays, meta = z.read("arrays.npz"), z.read("meta.json")
        sums = dict(reversed(ln.split("  ")) for ln in z.read("SHA256SUMS").decode().splitlines())
    for name, blob in (("arrays.npz", arrays), ("meta.json", meta)):
        if hashlib.sha256(blob).hexdigest() != sums.get(name):
            raise ValueError(f"{path}: checksum mismatch in {name} (the bundle is corrupt or was edited)")
    with np.load(io.BytesIO(arrays)) as a:
        d = {k: a[k] for k in a.files}
    m = json.loads(meta)
    if m.get("bundle_version") != BUNDLE_VERSION:
        raise ValueError(f"{path}: bundle_version {m.get('bundle_version')} (this code reads {BUNDLE_VERSION})")
    return Reduced(Z=d["Z"], P0=d["P0_re"] + 1j * d["P0_im"], P1=d["P1"], UY1=d["UY1"], UZ1=d["UZ1"],
                   UY_T0=d["UY_T0"], UZ_T0=d["UZ_T0"], meta=m)


def load_any(path, **published_kw) -> Reduced:
    """A run folder, a bundle (.zip) or a published-layout folder."""
    p = Path(path)
    if p.is_file():
        return read_bundle(p)
    if (p / "summary.json").exists():
        return reduce_run_dir(p)
    return reduce_published(p, **published_kw)
