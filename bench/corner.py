"""The clamped inlet corner at large beta (issue 26): how the wall next to it turns and how far the
fluid's corner closes, against beta and the mesh, by harmonic balance at (gamma, Wo) = (1, 2).

    python bench/corner.py [--betas 0.1,0.2,0.25] [--meshes fast,graded,graded-fine]
                           [--max-time 900] [--out bench/results/corner.md]

Meshes (all the fast preset's numerics; only the axial cells change): `fast` (nz 256, grade_z 0.5:
end cells 0.063 h0), `graded` (grade_z 0.8: 0.025 h0), `graded-fine` (nz 512, grade_z 0.8:
0.0126 h0).  Per (mesh, beta), one solve (its own continuation) on one problem per mesh: converged
or not, wall seconds, min det F of the mesh map over the phases, and at the phase where the corner
is most closed: the corner's opening (alefsi.fem.health.corner_opening: the axial distance from
the inlet plane of the interface point 0.1 h0 from it, over its distance at rest; 1 at rest, 0 when
it reaches the plane), the same for the first interface vertex alone, the interface's stretch along
its arc over the first 0.1 h0 (> 1: stretched, not compressed) and the angle of its first segment
below the horizontal.  The table's last lines: the change of the opening from mesh to mesh (is it
converged?) and, on the finest mesh, the beta at which a quadratic in beta through s(0) = 1 and the
measured points reaches 0 (the wall vertical at the clamp, the fluid's corner shut: the model has no
state beyond).
"""
from __future__ import annotations

import argparse
import datetime
import sys
import time
from pathlib import Path

import numpy as np

ROOT = Path(__file__).resolve().parents[1]
sys.path.insert(0, str(ROOT))
WO, GAMMA = 2.0, 1.0
MESHES = {"fast": {}, "graded": {"grade_z": 0.8}, "graded-fine": {"grade_z": 0.8, "nz": 512}}


def corner_geometry(pb, W) -> dict:
    """At the phase of W where the inlet corner is most closed: the opening of the first interface
    vertex alone, the arc-length stretch of the interface's first 0.1 h0, its first segment's angle
    below the horizontal (degrees)."""
    mesh, h0 = pb.cm.mesh, pb.case.h0
    y = mesh.coordinates()
    on = np.where(np.abs(y[:, 1] - h0) < 1e-8 * h0)[0]
    on = on[np.argsort(y[on, 0])]
    dz, dy = (np.asarray(pb.layout.uhat.sub(c).dofmap().entity_dofs(mesh, 0))[on] for c in (0, 1))
    z0 = y[on, 0]
    w = min(W, key=lambda x: pb.corner_opening(x)[0] if pb.corner_opening(x)[1] == "inlet" else 9.0)
    zd, yd = z0 + w[dz], h0 + w[dy]
    k = int(np.searchsorted(z0, 0.1 * h0))
    arc = float(np.sum(np.hypot(np.diff(zd[:k + 1]), np.diff(yd[:k + 1]))) / z0[k])
    return {"first_cell": float(zd[1] / z0[1]), "arc_stretch": arc,
            "angle_deg": float(np.degrees(np.arctan2(yd[0] - yd[1], zd[1] - zd[0])))}


def solve(mesh: str, betas, max_time: float, say) -> list:
    from alefsi.case import Case, preset
    from alefsi.fem.monolithic import MonolithicProblem
    from alefsi.harmonic.balance import HarmonicBalanceError, solve_periodic
    num = preset("fast", hb_max_time=max_time, **MESHES[mesh])
    pb = MonolithicProblem(Case.from_dimensionless(WO, GAMMA, beta=betas[0]), num)
    rows = []
    for beta in betas:
        case = Case.from_dimensionless(WO, GAMMA, beta=beta)
        pb = pb.for_case(case)
        t0 = time.perf_counter()
        row = {"mesh": mesh, "beta": beta}
        try:
            st, _ = solve_periodic(case, num, problem=pb, progress=say, **num.hb_options())
            W, row["converged"] = st.W, True
        except HarmonicBalanceError as exc:
            W, row["converged"] = (exc.state.W if exc.state is not None else None), False
            row["error"] = exc.reason[:120]
        row["wall_s"] = time.perf_counter() - t0
        if W is not None:
            row["opening"], row["end"] = min(pb.corner_opening(w) for w in W)
            row.update(corner_geometry(pb, W))
            row["min_det_F"] = min(pb.min_det_F(w) for w in W)
        y = pb.cm.mesh.coordinates()
        z = np.sort(y[np.abs(y[:, 1] - case.h0) < 1e-8 * case.h0, 0])
        row["end_cell_h0"] = float(z[1] / case.h0)
        say(f"[bench] {row}")
        rows.append(row)
    return rows


def beta_at(betas, openings, target: float):
    """The beta at which s(beta) = target, s the least-squares quadratic 1 + a beta + b beta^2
    through the points (s(0) = 1 exactly); None when it does not reach it below 1."""
    b, s = np.asarray(betas, dtype=float), np.asarray(openings, dtype=float)
    A = np.stack([b, b * b], axis=1)
    a, c = np.linalg.lstsq(A, s - 1.0, rcond=None)[0]
    grid = np.linspace(0.0, 1.0, 100001)
    hit = np.where(1.0 + a * grid + c * grid * grid <= target)[0]
    return None if hit.size == 0 else float(grid[hit[0]])


def table(rows) -> str:
    lines = ["| mesh | end cell / h0 | beta | converged | wall s | corner opening (0.1 h0) | "
             "first vertex's opening | arc stretch (first 0.1 h0) | first segment below horizontal "
             "| min det F |", "|---|---|---|---|---|---|---|---|---|---|"]
    f = lambda r, k, fmt="{:.3f}": fmt.format(r[k]) if k in r else "-"       # noqa: E731
    for r in rows:
        lines.append(f"| {r['mesh']} | {r['end_cell_h0']:.4f} | {r['beta']:g} | "
                     f"{'yes' if r['converged'] else 'no'} | {r['wall_s']:.0f} | {f(r, 'opening')} | "
                     f"{f(r, 'first_cell')} | {f(r, 'arc_stretch')} | {f(r, 'angle_deg', '{:.0f} deg')} | "
                     f"{f(r, 'min_det_F')} |")
    meshes = list(dict.fromkeys(r["mesh"] for r in rows))
    by = {(r["mesh"], r["beta"]): r.get("opening") for r in rows if r["converged"]}
    betas = sorted({r["beta"] for r in rows})
    lines.append("")
    for beta in betas:
        s = [by.get((m, beta)) for m in meshes]
        if all(x is not None for x in s):
            lines.append(f"- beta {beta:g}: opening " + " -> ".join(f"{x:.3f}" for x in s)
                         + f" ({' -> '.join(meshes)}); changes "
                         + ", ".join(f"{b - a:+.3f}" for a, b in zip(s, s[1:])))
    fine = meshes[-1]
    pts = [(b, by[(fine, b)]) for b in betas if by.get((fine, b)) is not None]
    if len(pts) >= 2:
        bs, ss = zip(*pts)
        z = beta_at(bs, ss, 0.0)
        lines.append(f"- on {fine}, the quadratic through s(0) = 1 and the points reaches 0 (the wall "
                     f"vertical at the clamp, the fluid's corner shut) at beta ~ "
                     f"{z if z is None else round(z, 3)}")
    return "\n".join(lines)


def main(argv=None) -> int:
    ap = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    ap.add_argument("--betas", default="0.1,0.2,0.25")
    ap.add_argument("--meshes", default=",".join(MESHES))
    ap.add_argument("--max-time", type=float, default=900.0, help="each solve's budget, seconds")
    ap.add_argument("--out", default=str(ROOT / "bench" / "results" / "corner.md"))
    a = ap.parse_args(argv)
    betas = [float(x) for x in a.betas.split(",")]
    meshes = a.meshes.split(",")
    bad = [m for m in meshes if m not in MESHES]
    if bad:
        print(f"corner.py: --meshes: unknown {bad[0]!r} (known: {', '.join(MESHES)})", file=sys.stderr)
        return 2
    say = lambda line: print(line, file=sys.stderr, flush=True)
    t0 = time.time()
    rows = [r for m in meshes for r in solve(m, betas, a.max_time, say)]
    load = " / ".join(open("/proc/loadavg").read().split()[:3])
    when = datetime.datetime.now(datetime.timezone.utc).strftime("%Y-%m-%d %H:%M UTC")
    text = (f"# The clamped inlet corner at large beta (issue 26)\n\n"
            f"(gamma, Wo) = ({GAMMA:g}, {WO:g}), harmonic balance, the fast preset's numerics; "
            f"`python bench/corner.py` (its docstring says what each column is)."
            f" Made on {when} in {time.time() - t0:.0f} s; load average at the end "
            f"{load} (2 cores; wall times are indicative).\n\n" + table(rows) + "\n")
    print(text)
    from alefsi.output.rundir import write_bytes_atomic
    write_bytes_atomic(Path(a.out), text.encode())
    return 0


if __name__ == "__main__":
    sys.exit(main())
