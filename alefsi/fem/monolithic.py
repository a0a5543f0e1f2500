"""The monolithic problem of one case on one mesh: the unknowns w = (v, p, uhat) in one mixed P1
space M (ChannelProblem.monolithic), the residual R(w, wdot; p_in) of the same forms as the time
domain with d/dt an argument, its row treatment, its Jacobians, its reductions.  The frequency-domain
methods (the O(beta) perturbation FEM, harmonic balance) and the time domain's initial states from
them are built on it; it writes no boundary condition, space or sampling operator of its own
(alefsi.fem.channel).

Rows of R (every row assembled; the treatment below says which rows a method keeps):
  v rows      fluid momentum (forms.fluid_residual: ALE Navier-Stokes, SUPG/PSPG, LSIC, outlet
              backflow, inlet traction) on the fluid + solid momentum (forms.solid_residual with
              u_s = uhat) on the solid;
  p rows      continuity (+ PSPG) on the fluid; p = 0 at solid vertices off the interface;
  uhat rows   mesh motion (forms.mesh_residual) at fluid vertices; at every solid vertex (interface
              included) the kinematic relation v = duhat/dt, node by node (ChannelProblem.
              kinematic_pairs): what the time domain imposes as the Dirichlet data u_s of its mesh;
  Dirichlet   the channel problem's conditions of the monolithic layout; p = p_in on the inlet for
              inlet="dirichlet-p" (rows `inlet_rows`, value p_in).
Row treatment (one place): the treated residual of a state is
    keep R(w, wdot; p_in) + K_A w + K_B wdot + I_bc w - g,
keep a 0/1 vector (0 on Dirichlet and kinematic rows), K_A w + K_B wdot = v - duhat/dt on the
kinematic rows, I_bc the identity on the Dirichlet rows, g = p_in on the inlet rows, else 0; its
Jacobians are (keep A + K_A + I_bc, keep B + K_B) with A = dR/dw, B = dR/dwdot (`treated`).
The time step enters only the stabilisation parameter tau_M (numerics.stab_dt).  Serial (one case
per process; many cases: `sweep --engine mpi`).
"""
from __future__ import annotations

import math

import numpy as np
import scipy.sparse as sp

from .channel import ChannelProblem
from .forms import Material, Measures, fluid_structure, mesh_residual
from .sampling import line_average_operator
from .snapshot import vertex_fields

__all__ = ["MonolithicProblem", "FlowControlled", "N_PHASES", "AMPLITUDE", "csr", "local"]

N_PHASES = 8          # phases of the cycle mean of the quadratic part (mean_forcing)
AMPLITUDE = 1e-2      # s: the state at which the quadratic part is sampled, relative to w1


def csr(A) -> sp.csr_matrix:
    """A dolfin/PETSc matrix as scipy CSR."""
    import dolfin
    m = dolfin.as_backend_type(A).mat()
    indptr, indices, data = m.getValuesCSR()
    return sp.csr_matrix((data, indices, indptr), shape=m.getSize())


def local(b) -> np.ndarray:
    """A dolfin vector's values as a new ndarray."""
    return b.get_local().copy()


class MonolithicProblem:
    """Mesh, space, forms, rows and reductions of the monolithic problem of one case (module
    docstring); `set_case` changes the material constants and the load without recompiling (a
    sweep over Wo at fixed gamma and eps: `same_mesh`).  parts: what `R_parts` splits R into,
    "blocks" (fluid, solid, mesh) or "pieces" (every named piece of the fluid residual, split
    further: forms.fluid_residual(split=True), and the solid and mesh blocks; bench/split_mean.py)."""

    def __init__(self, case, numerics, channel: ChannelProblem = None, comm=None,
                 parts: str = "blocks"):
        if parts not in ("blocks", "pieces"):
            raise ValueError(f"parts must be 'blocks' or 'pieces' (got {parts!r})")
        self.parts = parts
        import dolfin
        comm = dolfin.MPI.comm_world if comm is None else comm
        if dolfin.MPI.size(comm) > 1:
            raise ValueError("the monolithic problem is serial: give comm=MPI.comm_self (one case "
                             "per process; many cases: `mpiexec -n N alefsi sweep --engine mpi`)")
        dolfin.set_log_level(dolfin.LogLevel.WARNING)
        self.num = numerics
        self.fcp = {"quadrature_degree": numerics.quadrature_degree, "optimize": True}
        self.channel = ChannelProblem(case, numerics, comm=comm) if channel is None else channel
        self.cm, self.par = self.channel.cm, self.channel.par
        self.M, self.layout = self.channel.monolithic()
        self.dim = self.M.dim()
        self.w, self.wdot = dolfin.Function(self.M), dolfin.Function(self.M)
        self.p_in = dolfin.Constant(0.0)
        self._forms(case)
        self._rows()
        self.set_case(case)
        self.sampler = self.channel.sampler(self.layout, numerics.n_stations)

    # ------------------------------------------------------------------ set-up
    def _forms(self, case) -> None:
        import dolfin
        import ufl
        self.mat, dm = Material.of(case, self.num), Measures.of(self.cm)
        v, p, uhat, *p_s = ufl.split(self.w)             # (the mixed solid's p_s last)
        dvdt, _, vhat = ufl.split(self.wdot)[:3]
        w, q, w_m, *q_s = dolfin.TestFunctions(self.M)
        dt_stab = dolfin.Constant(self.num.stab_dt)
        fl, fluid, solid = fluid_structure(self.mat, dm, self.num, v, p, uhat, dvdt, vhat, uhat, w, q,
                                           self.p_in, dt_stab, split=self.parts == "pieces",
                                           p_s=p_s[0] if p_s else None, q_s=q_s[0] if q_s else None)
        mesh = mesh_residual(dm, uhat, w_m)
        R = fluid + solid + mesh
        self.R = dolfin.Form(R, form_compiler_parameters=self.fcp)
        # the inflow rate int_inlet v.(-n) as a linear functional of w (flow control)
        self._inflow_form = dolfin.derivative(dolfin.dot(v, -dm.n_y) * dm.ds_in, self.w)
        # R split into blocks or pieces, for the decomposition of the mean forcing (mean_parts)
        split = ([(k, f) for k, f in fl.items() if self.num.backflow or k != "backflow"]
                 if self.parts == "pieces" else [("fluid", fluid)])
        self.R_parts = {name: dolfin.Form(f, form_compiler_parameters=self.fcp)
                        for name, f in (*split, ("solid", solid), ("mesh", mesh))}
        # the outlet backflow piece alone (its share of the mean: alefsi.output.validity)
        self.backflow_form = dolfin.Form(fl["backflow"], form_compiler_parameters=self.fcp)
        # dR/dp_in: the inlet traction per unit inlet pressure at the state's mesh (flow control)
        self.unit_load_form = dolfin.Form(ufl.replace(fl["inlet_traction"], {self.p_in: dolfin.Constant(1.0)}),
                                          form_compiler_parameters=self.fcp)
        self.A_form = dolfin.Form(dolfin.derivative(R, self.w), form_compiler_parameters=self.fcp)
        self.B_form = dolfin.Form(dolfin.derivative(R, self.wdot), form_compiler_parameters=self.fcp)

    def _rows(self) -> None:
        """Dirichlet rows (the channel problem's conditions of the monolithic layout; the inlet rows
        p = p_in per unit p_in) and the kinematic rows of the solid (ChannelProblem.kinematic_pairs)."""
        import dolfin
        bcs = self.channel.conditions(self.layout, dolfin.Constant(1.0))
        rows = set()
        for bc in bcs.homogeneous():
            rows.update(bc.get_boundary_values())
        self.inlet_rows = np.zeros(0, dtype=np.int64)       # p = p_in rows (per unit p_in: value 1)
        if bcs.inlet_pressure is not None:
            self.inlet_rows = np.array(sorted(bcs.inlet_pressure.get_boundary_values()), dtype=np.int64)
            rows.update(self.inlet_rows.tolist())
        self.kin_u, self.kin_v = self.channel.kinematic_pairs(self.layout, rows)
        self.bc_rows = np.array(sorted(rows), dtype=np.int64)
        n = self.dim
        keep = np.ones(n)
        keep[self.bc_rows] = 0.0
        keep[self.kin_u] = 0.0
        self.keep = keep
        self.Keep = sp.diags(keep)
        self.K_A = sp.csr_matrix((np.ones(len(self.kin_u)), (self.kin_u, self.kin_v)), shape=(n, n))
        self.K_B = sp.csr_matrix((-np.ones(len(self.kin_u)), (self.kin_u, self.kin_u)), shape=(n, n))
        self.I_bc = sp.csr_matrix((np.ones(len(self.bc_rows)), (self.bc_rows, self.bc_rows)), shape=(n, n))

    def same_mesh(self, case) -> bool:
        """Whether `case` has this problem's geometry (l, b0; h0 = 1) and solid form: set_case can
        take it."""
        return (abs(self.cm.length - case.length) < 1e-12 * case.length
                and abs(self.cm.b0 - case.b0) < 1e-12 * case.b0
                and self.num.solid_form_for(case.nu) == self.mat.form)

    def set_case(self, case) -> None:
        """Material constants and load of `case` (same mesh: same l, h0, b0, and the same solid form;
        ValueError otherwise)."""
        for name, c in (("length", self.cm.length), ("b0", self.cm.b0)):
            if abs(getattr(case, name) - c) > 1e-12 * max(c, 1.0):
                raise ValueError(f"set_case: {name} {getattr(case, name)!r} differs from the mesh's {c!r}")
        form = self.num.solid_form_for(case.nu)
        if form != self.mat.form:
            raise ValueError(f"set_case: nu = {case.nu:g} takes the {form} solid, this problem's "
                             f"forms are for the {self.mat.form} solid")
        self.case = case
        self._rest = None
        self.mat.assign(case)

    def for_case(self, case) -> "MonolithicProblem":
        """This problem set to another case of its mesh (a sweep reuses the compiled forms, the
        spaces and the sampling operators)."""
        self.set_case(case)
        return self

    @property
    def p0(self) -> float:
        return self.case.p0

    # ------------------------------------------------------------------ residual and Jacobians
    def _set_state(self, w, wdot, p_in: float) -> None:
        for f, x in ((self.w, w), (self.wdot, wdot)):
            f.vector().set_local(x)
            f.vector().apply("insert")
        self.p_in.assign(p_in)

    def residual(self, w, wdot, p_in: float, form=None) -> np.ndarray:
        """R(w, wdot; p_in) (or another form of the state, e.g. one block of R), every row (no row
        treatment)."""
        import dolfin
        self._set_state(w, wdot, p_in)
        return local(dolfin.assemble(self.R if form is None else form))

    def jacobians(self, w, wdot, p_in: float) -> tuple:
        """(dR/dw, dR/dwdot) as scipy CSR at (w, wdot; p_in)."""
        self._set_state(w, wdot, p_in)
        return self._jacobians()

    def _jacobians(self) -> tuple:
        import dolfin
        if not hasattr(self, "_tensors"):
            # assembled into the same two matrices every time: a matrix read by getValuesCSR is
            # never freed (petsc4py 3.18), so fresh ones grew a sweep by ~11 MB each
            comm = self.cm.mesh.mpi_comm()     # PETSc's default is the whole job (a collective)
            self._tensors = (dolfin.PETScMatrix(comm), dolfin.PETScMatrix(comm))
        A = csr(dolfin.assemble(self.A_form, tensor=self._tensors[0]))
        B = csr(dolfin.assemble(self.B_form, tensor=self._tensors[1]))
        return A, B

    def operators(self) -> tuple:
        """(A, B, b): the Jacobians at rest (no load) and the inlet load vector at p_in = p0;
        also the inflow functional (`inflow`).  Assembled on every call."""
        import dolfin
        n = self.dim
        self.inflow = local(dolfin.assemble(self._inflow_form))
        self.w.vector().zero()
        self.wdot.vector().zero()
        self.p_in.assign(0.0)
        A, B = self._jacobians()
        b = self.residual(np.zeros(n), np.zeros(n), self.case.p0)
        return A, B, b

    def rest_operators(self) -> tuple:
        """operators(), kept until the case changes."""
        if self._rest is None:
            self._rest = self.operators()
        return self._rest

    @property
    def load_norm(self) -> float:
        """|b|_2, the inlet load at p0: the scale of every residual tolerance."""
        return float(np.linalg.norm(self.rest_operators()[2]))

    def treated(self, A, B) -> tuple:
        """The Jacobians of the treated residual (module docstring): (keep A + K_A + I_bc,
        keep B + K_B)."""
        return self.Keep @ A + self.K_A + self.I_bc, self.Keep @ B + self.K_B

    def unit_load(self, b) -> np.ndarray:
        """The right-hand side of the treated rows per unit inlet pressure: -(keep b)/p0 on the kept
        rows, 1 on the inlet rows (p = p_in)."""
        unit = -(self.Keep @ b) / self.case.p0
        unit[self.inlet_rows] = 1.0
        return unit

    def mean_forcing(self, w1, form=None, p_hat=None) -> np.ndarray:
        """<R2>: the cycle mean of the quadratic part of R (or of one block of it, `form`) at the
        first-order state w1 (w(T) = Re[w1 e^{iT}]) with the inlet pressure Re[p_hat e^{iT}]
        (default p0), as (1/M) sum_j R(s w1(T_j), s wdot1(T_j); s p(T_j)) / s^2, T_j = 2 pi j/M,
        M = N_PHASES, s = AMPLITUDE: the linear part averages to zero exactly, so does the cubic
        part, and the quartic part leaves O(s^2) (~1e-9 relative)."""
        s, n = AMPLITUDE, self.dim
        p_hat = complex(self.case.p0) if p_hat is None else p_hat
        R2 = np.zeros(n)
        for j in range(N_PHASES):
            T = 2 * math.pi * j / N_PHASES
            e = np.exp(1j * T)
            R2 += self.residual(s * np.real(w1 * e), s * np.real(1j * w1 * e),
                                s * float(np.real(p_hat * e)), form)
        return R2 / (N_PHASES * s ** 2)

    # ------------------------------------------------------------------ reductions
    @property
    def Z(self):
        return self.sampler.Z

    def sample(self, x) -> dict:
        """The reduced samples (P, UY, UZ, Q_in, Q_out) of one state, scaled as every method's."""
        return self.sampler.reduced(x, x, self.case)

    def fields(self, x) -> tuple:
        """(v, p, uhat) of one state as deep-copied dolfin Functions (XDMF, snapshots; the mixed
        solid's p_s: `channel.monolithic_fields`)."""
        f = self.channel.monolithic_fields(x)
        return f["v"], f["p"], f["uhat"]

    def deformed_fields(self, x) -> tuple:
        """(v, p, uhat) of one state on a copy of the mesh moved by its uhat (the spatial
        configuration x = y + uhat; XDMF for ParaView), named velocity, pressure, displacement."""
        import dolfin
        v, p, u = self.fields(x)
        mesh = dolfin.Mesh(self.cm.mesh)
        moved = []
        for f, name in ((v, "velocity"), (p, "pressure"), (u, "displacement")):
            g = dolfin.Function(dolfin.FunctionSpace(mesh, f.function_space().ufl_element()), name=name)
            g.vector().set_local(f.vector().get_local())        # same element, same dof numbering
            g.vector().apply("insert")
            moved.append(g)
        dolfin.ALE.move(mesh, moved[2])
        return tuple(moved)

    def snapshot(self, x, t) -> dict:
        """Vertex fields of one state (snapshot_T0.npz)."""
        v, p, u = self.fields(x)
        snap = vertex_fields(self.cm, v, u, self.par, p=p)
        snap["t"] = np.array(t)
        return snap

    def spatial_correction(self, w1) -> np.ndarray:
        """The line averages at the stations of <uhat . grad p> for the primary state w1 (w(T) =
        Re[w1 e^{iT}]): the mean at fixed spatial points is the reference-point mean minus it."""
        import dolfin
        if not hasattr(self, "_dg"):
            # the L2 projection onto DG1 is cell-local: one LocalSolver, built once per mesh
            # (dolfin.project assembled and factorised a global system every call, and its PETSc
            # LU kept ~20 MB each time)
            DG = dolfin.FunctionSpace(self.cm.mesh, "DG", 1)
            w1r, w1i = dolfin.Function(self.M), dolfin.Function(self.M)
            _, p_r, u_r = dolfin.split(w1r)[:3]         # (the mixed solid's p_s last)
            _, p_i, u_i = dolfin.split(w1i)[:3]
            # <Re[u e^{iT}] . Re[grad p e^{iT}]> = (u_r . grad p_r + u_i . grad p_i) / 2
            expr = 0.5 * (dolfin.dot(u_r, dolfin.grad(p_r)) + dolfin.dot(u_i, dolfin.grad(p_i)))
            q, r = dolfin.TrialFunction(DG), dolfin.TestFunction(DG)
            solver = dolfin.LocalSolver(q * r * dolfin.dx, expr * r * dolfin.dx)
            solver.factorize()
            tol = 1e-9 * self.case.length
            zs = np.clip(self.Z * self.case.length, tol, self.case.length - tol)
            average = line_average_operator(DG, DG.dim(), zs, 0.0, self.case.h0)
            self._dg = (DG, w1r, w1i, solver, average)
        DG, w1r, w1i, solver, average = self._dg
        for f, x in ((w1r, w1.real), (w1i, w1.imag)):
            f.vector().set_local(x)
            f.vector().apply("insert")
        out = dolfin.Function(DG)
        solver.solve_local_rhs(out)
        return average @ out.vector().get_local()

    def min_det_F(self, x) -> float:
        """min over the cells of det(I + grad uhat) of one state (P1: constant per cell): the
        mesh map (fluid) and the solid deformation gradient (solid); <= 0 is an inverted cell."""
        if not hasattr(self, "_cells"):
            mesh = self.cm.mesh
            xy, cv = mesh.coordinates(), mesh.cells()
            dz = [np.asarray(self.layout.uhat.sub(c).dofmap().entity_dofs(mesh, 0), dtype=np.int64)[cv]
                  for c in (0, 1)]                      # (cells, 3): the dof at each vertex
            X = xy[cv]                                          # (cells, 3, 2)
            E = np.stack([X[:, 1] - X[:, 0], X[:, 2] - X[:, 0]], axis=1)   # rows: edge vectors
            self._cells = (dz, np.linalg.inv(E))
        dz, Einv = self._cells
        # u at the vertices -> du along the edges -> grad u = Einv @ du (per component)
        G = np.stack([Einv @ np.stack([x[d[:, 1]] - x[d[:, 0]], x[d[:, 2]] - x[d[:, 0]]],
                                       axis=1)[:, :, None] for d in dz], axis=1)[..., 0]
        F = np.eye(2)[None] + G                                 # F[c, i, j] = delta + du_i/dy_j
        return float(np.min(np.linalg.det(F)))

    def corner_opening(self, x) -> tuple:
        """(opening, end) of the fluid's corners at the clamped ends in one state (Sampler)."""
        return self.sampler.corner_opening(x)

    def sizes(self) -> dict:
        """summary["mesh"]: cells, dofs, h, ranks (ChannelProblem.sizes, as every method)."""
        return self.channel.sizes(("monolithic", self.M))


class FlowControlled:
    """Flow-rate control (paper Appendix B) of a MonolithicProblem for a method that solves for the
    state as a whole (harmonic balance): the inlet pressure p_in is one more unknown, appended to
    the state, x = (w, p_in), and the inflow its equation,
        R_q(x; q) = lam (c . w - q),   c . w = int_inlet v.(-n_y),   q = q0 cos T the target,
    lam = |b|/q0 (b the inlet load at p_c) so that the row weighs like the momentum rows.  The
    problem's interface with `p_in` replaced by the target q: residual(x, xdot, q), jacobians
    (dR/dx = [[A, dR/dp_in], [lam c', 0]], dR/dxdot = [[B, 0], [0, 0]]), rest_operators, the row
    treatment, mean_forcing; its reductions act on w (x[:n]); p0 is q0 (the amplitude a method
    scales and continues in).  One scalar per phase: per harmonic in the frequency domain."""

    def __init__(self, problem: MonolithicProblem):
        if problem.case.control != "flow":
            raise ValueError("FlowControlled needs a case with control='flow'")
        if len(problem.inlet_rows):
            raise ValueError("flow control takes the inlet traction, not a Dirichlet inlet pressure")
        self.inner = pb = problem
        self.case, self.num, self.n = pb.case, pb.num, pb.dim
        self.dim = pb.dim + 1
        self.p0 = float(pb.case.q0)
        _, _, b0 = pb.rest_operators()                # (also sets the inflow functional)
        self.c = pb.inflow.copy()
        self.lam = float(np.linalg.norm(b0)) / abs(self.p0)
        self.keep = np.append(pb.keep, 1.0)
        pad = lambda M: sp.bmat([[M, None], [None, sp.csr_matrix((1, 1))]], format="csr")
        self.Keep = sp.diags(self.keep)
        self.K_A, self.K_B, self.I_bc = pad(pb.K_A), pad(pb.K_B), pad(pb.I_bc)
        self.bc_rows, self.inlet_rows = pb.bc_rows, np.zeros(0, dtype=np.int64)
        self.sampler, self.Z, self.channel = pb.sampler, pb.Z, pb.channel
        self._rest = None

    # ---- residual and Jacobians
    def residual(self, x, xdot, q: float) -> np.ndarray:
        w, wdot, p = x[:self.n], xdot[:self.n], float(x[self.n])
        return np.append(self.inner.residual(w, wdot, p), self.lam * (self.c @ w - q))

    def jacobians(self, x, xdot, q: float) -> tuple:
        import dolfin
        w, wdot, p = x[:self.n], xdot[:self.n], float(x[self.n])
        A, B = self.inner.jacobians(w, wdot, p)
        g = local(dolfin.assemble(self.inner.unit_load_form))        # at the state just set
        col = sp.csr_matrix(g.reshape(-1, 1))
        row = sp.csr_matrix(self.lam * self.c.reshape(1, -1))
        A_x = sp.bmat([[A, col], [row, None]], format="csr")
        B_x = sp.bmat([[B, None], [None, sp.csr_matrix((1, 1))]], format="csr")
        return A_x, B_x

    def rest_operators(self) -> tuple:
        """(A, B, b) at rest: b the residual of the rest state at the target q0 (its inflow row)."""
        if self._rest is None:
            x0 = np.zeros(self.dim)
            A, B = self.jacobians(x0, x0, 0.0)
            self._rest = (A, B, self.residual(x0, x0, self.p0))
        return self._rest

    @property
    def load_norm(self) -> float:
        return float(np.linalg.norm(self.rest_operators()[2]))

    def treated(self, A, B) -> tuple:
        return self.Keep @ A + self.K_A + self.I_bc, self.Keep @ B + self.K_B

    def mean_forcing(self, x1, form=None, p_hat=None) -> np.ndarray:
        """<R2> of the state's rows at the first-order x1 (its inlet pressure x1[n]); the inflow row
        is linear: no mean forcing."""
        return np.append(self.inner.mean_forcing(x1[:self.n], form, p_hat=complex(x1[self.n])), 0.0)

    def for_case(self, case) -> "FlowControlled":
        return FlowControlled(self.inner.for_case(case))

    def same_mesh(self, case) -> bool:
        return self.inner.same_mesh(case)

    # ---- reductions of the state part
    def sample(self, x) -> dict:
        return self.inner.sample(x[:self.n])

    def inlet_pressure(self, x) -> float:
        return float(x[self.n])

    def min_det_F(self, x) -> float:
        return self.inner.min_det_F(x[:self.n])

    def corner_opening(self, x) -> tuple:
        return self.inner.corner_opening(x[:self.n])

    def snapshot(self, x, t) -> dict:
        return self.inner.snapshot(x[:self.n], t)

    def deformed_fields(self, x) -> tuple:
        return self.inner.deformed_fields(x[:self.n])

    def sizes(self) -> dict:
        return self.inner.sizes()
