"""The continuum end-layer constant K of the symmetric-stress traction condition (docs/validity.md,
alefsi.config.validate.END_LAYER_K), by Taylor-Hood
(P2/P1) on a fine graded mesh, no stabilisation: independent of alefsi's discretisation.

Quasi-steady Stokes in a rigid channel 0<y<1, 0<z<Lz (h0 = mu = 1), no-slip at y = 0, 1:
  first order   Stokes; at z = 0 the natural condition of the weak form (traction sigma.n = -p_in n,
                sigma = -p I + 2 mu sym grad v: 'traction', alefsi's; or -p n + mu grad v n = -p_in n:
                'do-nothing'); at z = Lz Poiseuille v = 6 y (1-y) (flux 1).
  mean (2nd)    Stokes with the cycle mean of -rho (v.grad) v of v(t) = v1 cos t: -(rho/2)(v1.grad)v1, rho = 1;
                zero traction at z = 0 (the mean inlet pressure is zero), v = 0 at z = Lz (the end layer
                drives no mean flux).
K = the height-averaged mean pressure far from the end (z = Lz/2 .. Lz): the offset of the interior
mean pressure per rho q^2/h0^2, q the flux amplitude.  eta = 1 - int v_z(0,y)^2 dy / (6/5).
"""
import sys

import dolfin as df
import numpy as np

df.set_log_level(df.LogLevel.WARNING)


def solve(end, nz=240, ny=96, Lz=4.0, p1=False):
    """p1=True: equal-order P1/P1 with PSPG (tau = 1/(6 mu sqrt(G:G)), alefsi's viscous limit) on a
    uniform 'right' mesh (nz cells over Lz): how alefsi's discretisation sees the same problem."""
    if p1:
        mesh = df.RectangleMesh(df.Point(0, 0), df.Point(Lz, 1), nz, ny, "right")
    else:
        mesh = df.RectangleMesh(df.Point(0, 0), df.Point(1, 1), nz, ny, "crossed")
        x = mesh.coordinates()
        s = x[:, 0]
        x[:, 0] = Lz * s ** 2.5                      # graded toward the end z = 0
        t = x[:, 1]
        x[:, 1] = 0.5 * (1 - np.cos(np.pi * t))      # graded toward the walls
    W = df.FunctionSpace(mesh, df.MixedElement([df.VectorElement("CG", mesh.ufl_cell(), 1 if p1 else 2),
                                                df.FiniteElement("CG", mesh.ufl_cell(), 1)]))
    (u, p), (w, q) = df.TrialFunctions(W), df.TestFunctions(W)
    walls = df.CompiledSubDomain("on_boundary && (near(x[1], 0) || near(x[1], 1))")
    far = df.CompiledSubDomain("on_boundary && near(x[0], L)", L=Lz)
    marks = df.MeshFunction("size_t", mesh, 1, 0)
    df.CompiledSubDomain("on_boundary && near(x[0], 0)").mark(marks, 1)
    ds = df.Measure("ds", domain=mesh, subdomain_data=marks)
    n = df.FacetNormal(mesh)

    if p1:
        import ufl
        Jinv = df.inv(ufl.Jacobian(mesh))
        G = Jinv.T * Jinv
        tau = 1.0 / (6.0 * df.sqrt(df.inner(G, G)))

    def a_form(u, p, w, q):
        a = (df.inner(2 * df.sym(df.grad(u)), df.grad(w)) - p * df.div(w) - q * df.div(u)) * df.dx
        if p1:
            a -= tau * df.dot(df.grad(p), df.grad(q)) * df.dx
        if end == "do-nothing":
            a -= df.dot(df.dot(df.grad(u).T, n), w) * ds(1)
        return a

    pois = df.Expression(("6*x[1]*(1-x[1])", "0"), degree=2)
    zero = df.Constant((0.0, 0.0))
    # first order: p_in chosen so that... the flux is fixed by the far Poiseuille data; p_in = 0 is
    # a gauge (the traction condition fixes p relative to the face)
    bcs = [df.DirichletBC(W.sub(0), zero, walls), df.DirichletBC(W.sub(0), pois, far)]
    w1 = df.Function(W)
    df.solve(df.lhs(a_form(u, p, w, q)) == df.Constant(0.0) * w[0] * ds(1), w1, bcs)
    v1, p1 = w1.split(deepcopy=True)
    ys = np.linspace(0, 1, 401)
    vz0 = np.array([v1(df.Point(1e-12, y))[0] for y in ys])
    eta = 1 - np.trapz(vz0 ** 2, ys) / 1.2
    vy_max = max(abs(v1(df.Point(1e-12, y))[1]) for y in ys)
    # mean problem
    f = -0.5 * df.dot(df.grad(v1), v1)
    bcs2 = [df.DirichletBC(W.sub(0), zero, walls), df.DirichletBC(W.sub(0), zero, far)]
    w2 = df.Function(W)
    L2 = df.dot(f, w) * df.dx
    if p1:
        L2 -= tau * df.dot(f, df.grad(q)) * df.dx
    df.solve(a_form(u, p, w, q) == L2, w2, bcs2)
    _, p2 = w2.split(deepcopy=True)
    prof = []
    for z in (0.0, 0.1, 0.25, 0.5, 1.0, 2.0, 3.0):
        prof.append(np.trapz([p2(df.Point(max(z, 1e-12), y)) for y in ys], ys))
    K = np.mean(prof[-3:])
    return eta, vy_max, K, prof, mesh.num_cells()


if __name__ == "__main__":
    # usage: stokes_end.py END:NZ:NY[:p1] ...   (default: traction:120:48 do-nothing:120:48 traction:240:96)
    specs = sys.argv[1:] or ["traction:120:48", "do-nothing:120:48", "traction:240:96"]
    for sp in specs:
        end, nz, ny = sp.split(":")[:3]
        p1 = sp.endswith(":p1")
        nz, ny = int(nz), int(ny)
        if True:
            eta, vy, K, prof, cells = solve(end, nz, ny, p1=p1)
            print(f"{end:10s} {'P1/P1+PSPG' if p1 else 'P2/P1'} nz={nz} ny={ny} cells={cells}: eta={eta:+.5f}  max|vy(0,y)|/(q/h0)={vy:.4f}  "
                  f"K={K:+.5f}  mean p(z) at z=0,.1,.25,.5,1,2,3: " + " ".join(f"{v:+.5f}" for v in prof),
                  flush=True)
