"""The channel problem of one case on one mesh, shared by every method: the markers (alefsi.fem.mesh),
the P1 spaces of a space layout, the named Dirichlet conditions, the kinematic rows of the monolithic
layout and the sampling operators.  A method builds its forms and solvers on it and writes no
boundary condition, space or sampling operator of its own.

Space layouts (`Layout` names the sub-spaces of v, p and uhat in them):
    quasi-direct  (v, p) in W = P1^2 x P1 and uhat in Vm = P1^2: the time domain's fluid-structure
                  and mesh-motion blocks, solved in turn;
    monolithic    (v, p, uhat) in M = P1^2 x P1 x P1^2: the frequency-domain methods (perturbation,
                  harmonic balance: one such space per phase).
The mixed solid (Numerics.solid_form, alefsi.fem.forms.solid_residual) adds its pressure p_s, a P1
scalar, as the LAST sub-space of either layout: (v, p, p_s) in W = P1^2 x P1 x P1, (v, p, uhat, p_s)
in M (the sub-spaces of v, p, uhat keep their numbers); `Layout.p_s` is None for the displacement
solid.
Boundary conditions (paper Sec. "Computational model"; alefsi.fem.mesh.Ids for the boundaries):
    walls          v = 0 on the rigid bottom and the clamped solid sides and top
    pressure_pin   p = 0 at solid vertices off the interface (the pressure has no equation there)
    solid_pressure_pin
                   p_s = 0 at fluid vertices off the interface (mixed solid only: p_s has no
                   equation there); p_s on the interface and in the solid is free
    inlet_pressure p = p_in on the inlet (inlet="dirichlet-p", the published scripts'), else None
    mesh_fixed     uhat = 0 on the bottom, inlet and outlet (mesh_bc="fixed"), or only the normal
                   component (mesh_bc="slip", the published scripts': the mesh slides along them)
    mesh_solid     quasi-direct: uhat = u_s at every solid vertex, interface included
                   (eq:ale_fsi_coupling_u), u_s the time scheme's solid displacement
    mesh_clamped   monolithic: uhat = 0 on the clamped solid sides and top; the other solid vertices
                   get the kinematic rows v = duhat/dt instead (`kinematic_pairs`)
"""
from __future__ import annotations

import math
from dataclasses import dataclass
from typing import Optional

import numpy as np

from .mesh import Ids, build_mesh
from .parallel import Par
from .sampling import Sampler

__all__ = ["ChannelProblem", "Layout", "BoundaryConditions"]


@dataclass(frozen=True)
class Layout:
    """Where v, p and uhat live: the sub-spaces, and the spaces whose local dof vectors the sampling
    operators act on (vp_space for v and p, u_space for uhat); p_s: the mixed solid's pressure
    (in vp_space's space, the last sub-space), None for the displacement solid."""
    name: str
    v: object
    p: object
    uhat: object
    vp_space: object
    u_space: object
    p_s: object = None


@dataclass
class BoundaryConditions:
    """The Dirichlet conditions by name (module docstring)."""
    walls: list
    pressure_pin: object
    inlet_pressure: Optional[object]
    mesh_fixed: list
    mesh_solid: Optional[object] = None
    mesh_clamped: tuple = ()
    solid_pressure_pin: Optional[object] = None

    @property
    def pins(self) -> list:
        """The pressure pins: p, and p_s of the mixed solid."""
        pin_s = self.solid_pressure_pin
        return [self.pressure_pin] + ([pin_s] if pin_s is not None else [])

    @property
    def fs(self) -> list:
        """The fluid-structure block's conditions (quasi-direct)."""
        inlet = [self.inlet_pressure] if self.inlet_pressure is not None else []
        return [*self.walls, *self.pins, *inlet]

    @property
    def mesh(self) -> list:
        """The mesh-motion block's conditions (quasi-direct)."""
        return [*self.mesh_fixed, self.mesh_solid]

    def homogeneous(self) -> list:
        """Every condition of value zero (monolithic: the rows set to the identity)."""
        return [*self.walls, *self.pins, *self.mesh_clamped, *self.mesh_fixed]

    def fs_weights(self, units) -> list:
        """(bc, weight) of the published scripts' SI norm, relative to the momentum rows (N/m):
        pressure rows in Pa (weight 1/h0[m]), velocity rows in m/s (weight 1/mu_f[Pa s])."""
        inlet = [self.inlet_pressure] if self.inlet_pressure is not None else []
        w_v, w_p = units.velocity / units.residual, units.stress / units.residual
        return [(bc, w_v) for bc in self.walls] + [(bc, w_p) for bc in (*self.pins, *inlet)]


class ChannelProblem:
    """Mesh, markers, spaces, boundary conditions and sampling of one case (module docstring), on
    the communicator `comm` (default every rank of the job; MPI.comm_self for a case of its own)."""

    def __init__(self, case, numerics, cm=None, comm=None):
        self.case, self.num = case, numerics
        self.cm = build_mesh(case, numerics, comm) if cm is None else cm
        self.par = Par(self.cm.mesh.mpi_comm())
        self.tol = 1e-8 * (case.h0 + case.b0)       # vertex tolerance of the sub-domains
        self.solid_form = numerics.solid_form_for(case.nu)   # "displacement" | "mixed"

    # ------------------------------------------------------------------ spaces
    def _elements(self):
        import dolfin
        cell = self.cm.mesh.ufl_cell()
        return dolfin.VectorElement("CG", cell, 1), dolfin.FiniteElement("CG", cell, 1)

    @property
    def mixed_solid(self) -> bool:
        return self.solid_form == "mixed"

    def quasi_direct(self):
        """(W, Vm, Layout): (v, p) in W (mixed solid: (v, p, p_s)), uhat in Vm."""
        import dolfin
        V_el, Q_el = self._elements()
        W = dolfin.FunctionSpace(self.cm.mesh, dolfin.MixedElement(
            [V_el, Q_el, Q_el] if self.mixed_solid else [V_el, Q_el]))
        Vm = dolfin.VectorFunctionSpace(self.cm.mesh, "CG", 1)
        return W, Vm, Layout("quasi-direct", v=W.sub(0), p=W.sub(1), uhat=Vm, vp_space=W, u_space=Vm,
                             p_s=W.sub(2) if self.mixed_solid else None)

    def monolithic(self):
        """(M, Layout): (v, p, uhat) in one mixed space M (mixed solid: (v, p, uhat, p_s)); built once
        per channel problem: every monolithic state of this mesh lives in the same space."""
        import dolfin
        if not hasattr(self, "_monolithic"):
            V_el, Q_el = self._elements()
            M = dolfin.FunctionSpace(self.cm.mesh, dolfin.MixedElement(
                [V_el, Q_el, V_el, Q_el] if self.mixed_solid else [V_el, Q_el, V_el]))
            self._monolithic = M, Layout("monolithic", v=M.sub(0), p=M.sub(1), uhat=M.sub(2),
                                         vp_space=M, u_space=M,
                                         p_s=M.sub(3) if self.mixed_solid else None)
        return self._monolithic

    @staticmethod
    def fields(function, layout: Layout) -> dict:
        """Deep copies of the sub-functions of a state of `layout`'s mixed space, by name (v, p and,
        monolithic, uhat; p_s for the mixed solid)."""
        names = ["v", "p"] + (["uhat"] if layout.name == "monolithic" else [])
        names += ["p_s"] if layout.p_s is not None else []
        return dict(zip(names, function.split(deepcopy=True)))

    def monolithic_fields(self, x) -> dict:
        """The fields (by name, `fields`) of a dof vector x of the monolithic space."""
        import dolfin
        M, layout = self.monolithic()
        f = dolfin.Function(M)
        f.vector().set_local(np.asarray(x, dtype=float))
        f.vector().apply("insert")
        return self.fields(f, layout)

    # ------------------------------------------------------------------ sub-domains
    def solid_interior(self):
        """Solid vertices off the interface (y > h0)."""
        import dolfin
        return dolfin.CompiledSubDomain("x[1] > h0 + tol", h0=self.case.h0, tol=self.tol,
                                        mpi_comm=self.cm.mesh.mpi_comm())   # its JIT is collective

    def fluid_interior(self):
        """Fluid vertices off the interface (y < h0)."""
        import dolfin
        return dolfin.CompiledSubDomain("x[1] < h0 - tol", h0=self.case.h0, tol=self.tol,
                                        mpi_comm=self.cm.mesh.mpi_comm())

    def solid_closure(self):
        """Solid vertices, interface included (y >= h0)."""
        import dolfin
        return dolfin.CompiledSubDomain("x[1] > h0 - tol", h0=self.case.h0, tol=self.tol,
                                        mpi_comm=self.cm.mesh.mpi_comm())

    # ------------------------------------------------------------------ boundary conditions
    def conditions(self, layout: Layout, p_in, us_target=None) -> BoundaryConditions:
        """The named conditions of `layout` (module docstring); us_target: the mesh's Dirichlet data
        u_s on the solid (quasi-direct), None for the monolithic layout (kinematic rows instead)."""
        import dolfin
        facets, num = self.cm.facets, self.num
        zero, zero2 = dolfin.Constant(0.0), dolfin.Constant((0.0, 0.0))
        walls = [dolfin.DirichletBC(layout.v, zero2, facets, i)
                 for i in (Ids.BOTTOM, Ids.SOLID_LEFT, Ids.SOLID_RIGHT, Ids.SOLID_TOP)]
        pin = dolfin.DirichletBC(layout.p, zero, self.solid_interior(), "pointwise")
        pin_s = (dolfin.DirichletBC(layout.p_s, zero, self.fluid_interior(), "pointwise")
                 if layout.p_s is not None else None)
        inlet = (dolfin.DirichletBC(layout.p, p_in, facets, Ids.INLET)
                 if num.inlet == "dirichlet-p" else None)
        U = layout.uhat
        fixed = self._mesh_fixed(U)
        if us_target is not None:
            return BoundaryConditions(walls=walls, pressure_pin=pin, inlet_pressure=inlet,
                                      mesh_fixed=fixed,
                                      mesh_solid=dolfin.DirichletBC(U, us_target, self.solid_closure(),
                                                                    "pointwise"),
                                      solid_pressure_pin=pin_s)
        return BoundaryConditions(walls=walls, pressure_pin=pin, inlet_pressure=inlet, mesh_fixed=fixed,
                                  mesh_clamped=self._clamped(U), solid_pressure_pin=pin_s)

    def _mesh_fixed(self, U) -> list:
        """uhat = 0 on the bottom, inlet and outlet (mesh_bc="fixed"), or its normal component only
        (mesh_bc="slip": y on the bottom, z at the ends)."""
        import dolfin
        facets, zero, zero2 = self.cm.facets, dolfin.Constant(0.0), dolfin.Constant((0.0, 0.0))
        if self.num.mesh_bc == "slip":
            return [dolfin.DirichletBC(U.sub(1), zero, facets, Ids.BOTTOM)] + [
                dolfin.DirichletBC(U.sub(0), zero, facets, i) for i in (Ids.INLET, Ids.OUTLET)]
        return [dolfin.DirichletBC(U, zero2, facets, i) for i in (Ids.BOTTOM, Ids.INLET, Ids.OUTLET)]

    def _clamped(self, U) -> tuple:
        """uhat = 0 on the clamped solid sides and top."""
        import dolfin
        zero2 = dolfin.Constant((0.0, 0.0))
        return tuple(dolfin.DirichletBC(U, zero2, self.cm.facets, i)
                     for i in (Ids.SOLID_LEFT, Ids.SOLID_RIGHT, Ids.SOLID_TOP))

    def mesh_at_rest(self, layout: Layout) -> list:
        """The conditions that hold uhat = 0 in any state (mesh_fixed and the clamped solid sides),
        for a state set by hand (an initial state)."""
        return [*self._mesh_fixed(layout.uhat), *self._clamped(layout.uhat)]

    def check_conditions(self, bcs: BoundaryConditions) -> None:
        """The pointwise conditions found their vertices (collective)."""
        pinned = self.par.isum(len(bcs.pressure_pin.get_boundary_values()))
        solid = self.par.isum(len(bcs.mesh_solid.get_boundary_values())) if bcs.mesh_solid else 1
        pinned_s = (self.par.isum(len(bcs.solid_pressure_pin.get_boundary_values()))
                    if bcs.solid_pressure_pin is not None else 1)
        if pinned == 0 or solid == 0 or pinned_s == 0:
            raise RuntimeError(f"boundary conditions found no dofs (pressure pin {pinned}, solid "
                               f"mesh dofs {solid}, solid pressure pin {pinned_s})")

    def kinematic_pairs(self, layout: Layout, dirichlet_rows) -> tuple:
        """(kin_u, kin_v): for every solid vertex (interface included) not held by a Dirichlet row,
        the uhat dof of each component and the velocity dof of that component at the same vertex;
        the monolithic layout replaces those uhat rows by v = duhat/dt (eq:ale_fsi_coupling_v)."""
        X = layout.vp_space.tabulate_dof_coordinates().reshape(-1, 2)
        held = np.asarray(sorted(dirichlet_rows), dtype=np.int64)
        kin_u, kin_v = [], []
        for c in (0, 1):
            u_dofs = np.asarray(layout.uhat.sub(c).dofmap().dofs())
            v_dofs = np.asarray(layout.v.sub(c).dofmap().dofs())
            solid = u_dofs[X[u_dofs, 1] > self.case.h0 - self.tol]
            solid = solid[~np.isin(solid, held)]             # clamped sides: Dirichlet instead
            by_xy = {tuple(X[d]): d for d in v_dofs}
            kin_u += list(solid)
            kin_v += [by_xy[tuple(X[d])] for d in solid]
        return np.array(kin_u, dtype=np.int64), np.array(kin_v, dtype=np.int64)

    # ------------------------------------------------------------------ sampling
    def sampler(self, layout: Layout, n_stations: int) -> Sampler:
        """The station operators of the reduced outputs on `layout`'s dof vectors."""
        return Sampler(self.cm, layout, n_stations)

    def sizes(self, *blocks) -> dict:
        """summary["mesh"], the same keys for every method: cells (fluid, solid), vertices, the dofs
        of the method's unknowns (in all, and by block: `blocks` are (name, space) pairs), the layout,
        h, ranks (collective)."""
        mesh, par, cells = self.cm.mesh, self.par, self.cm.cells.array()
        by_block = {name: V.dim() for name, V in blocks}
        return {"cells": par.isum(mesh.num_cells()),
                "cells_fluid": par.isum(np.sum(cells == Ids.FLUID)),
                "cells_solid": par.isum(np.sum(cells == Ids.SOLID)),
                "vertices": mesh.num_entities_global(0),
                "dofs": sum(by_block.values()), "dofs_by_block": by_block,
                "hmin": par.min(mesh.hmin()), "hmax": -par.min(-mesh.hmax()),
                "mpi_ranks": par.size}

    def load_scale(self, inlet_load, p_in, fcp) -> float:
        """The scale of every residual tolerance: the l2 norm of the inlet load vector at p_in = p0."""
        import dolfin
        p_in.assign(self.case.p0)
        b = dolfin.assemble(inlet_load, form_compiler_parameters=fcp)
        p_in.assign(0.0)
        scale = float(b.norm("l2"))
        if not (math.isfinite(scale) and scale > 0):
            raise RuntimeError("inlet load vector is zero: inlet facets not found")
        return scale
