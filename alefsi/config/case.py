"""Case (physics) and Numerics (discretisation) definitions for the ALE-FSI solver.

The solver works in SCALED units h0 = 1, mu_f = 1, omega = 1 (so rho_f = Wo^2, the period is 2 pi and
pressures are in units of mu_f omega).  All conversions between physical quantities and the
dimensionless groups (C_W, theta, vartheta, ...) live in `theory.params`; this module only builds a
scaled `PhysicalCase` and checks that it reproduces the requested groups.

No dolfin import here.
"""
from __future__ import annotations

import math
from dataclasses import asdict, dataclass, field, replace
from typing import Optional, Tuple

from theory.params import (PAPER, Dimensionless, PhysicalCase, check_poisson, check_positive,
                           compliances, paper_eps, paper_physical)

__all__ = ["Case", "SIUnits", "Numerics", "PRESETS", "preset", "PAPER_RHO_S_SCALED", "MESH_KINDS", "INLET_MODES",
           "SOLID_LAWS", "SCHEMES", "NEWTONS", "LU_METHODS", "INITS", "MESH_BCS", "PREDICTORS",
           "COUPLING_TESTS", "SOLID_TARGETS", "MSHR_UNITS"]

# The paper's solid density 1000 kg/m^3 in scaled units rho_s h0^2 omega / mu_f.
PAPER_RHO_S_SCALED = PAPER.rho_s * PAPER.h0 ** 2 * PAPER.omega / PAPER.mu_f


def _scale_physical(pc: PhysicalCase) -> PhysicalCase:
    """The same case in units h0 = 1, mu_f = 1, omega = 1 (dynamic similarity)."""
    L, P = pc.h0, pc.mu_f * pc.omega            # length unit, pressure (stress) unit
    rho_unit = pc.mu_f / (pc.h0 ** 2 * pc.omega)  # density unit
    load = {"p0": pc.p0 / P} if pc.p0 is not None else {"q0": pc.q0 / (L ** 2 * pc.omega)}
    return PhysicalCase(h0=1.0, b0=pc.b0 / L, l=pc.l / L, nu=pc.nu, rho_f=pc.rho_f / rho_unit,
                        mu_f=1.0, omega=1.0, rho_s=pc.rho_s / rho_unit, G=pc.shear_modulus / P,
                        **load)


@dataclass(frozen=True)
class Case:
    """One physical case, held as its scaled PhysicalCase (h0 = mu_f = omega = 1).

    Build it with `Case.from_dimensionless(...)`, `Case.from_physical(pc)` or `Case.paper(Wo, gamma)`.
    `physical` keeps the dimensional input when there was one (metadata only).
    """
    scaled: PhysicalCase
    physical: Optional[PhysicalCase] = None
    label: str = ""
    groups: Dimensionless = field(init=False)

    def __post_init__(self):
        s = self.scaled
        for name, want in (("h0", 1.0), ("mu_f", 1.0), ("omega", 1.0)):
            if abs(getattr(s, name) - want) > 1e-12:
                raise ValueError(f"Case.scaled must have {name} = 1 (got {getattr(s, name)!r})")
        object.__setattr__(self, "groups", s.dimensionless())
        if self.physical is not None:
            _check_same_groups(self.physical.dimensionless(), self.groups)

    # ------------------------------------------------------------------ constructors
    @classmethod
    def from_physical(cls, pc: PhysicalCase, label: str = "") -> "Case":
        return cls(scaled=_scale_physical(pc), physical=pc, label=label)

    @classmethod
    def paper(cls, Wo: float, gamma: float) -> "Case":
        """The published dimensional case for (Wo, gamma) (theory.params.paper_physical)."""
        return cls.from_physical(paper_physical(Wo, gamma), label=f"paper Wo={Wo:g} gamma={gamma:g}")

    @classmethod
    def from_dimensionless(cls, Wo: float, gamma: float, beta: float = 0.0034, nu: float = PAPER.nu,
                           eps_f: Optional[float] = None, eps_s: Optional[float] = None,
                           rho_s: float = PAPER_RHO_S_SCALED, label: str = "",
                           control: str = "pressure") -> "Case":
        """Scaled case with the requested groups.

        eps_f defaults to the paper's h0/l at this gamma, eps_s to eps_f (b0 = h0); rho_s is the
        scaled solid density rho_s h0^2 omega/mu_f (default: the paper's 1000 kg/m^3, ~0.3037).
        control="flow": the inlet flow-rate amplitude q0 is imposed (Appendix B); beta is then based
        on the pressure scale p_c = mu_f q0/(eps_f h0^2) (perturbation method only).
        """
        if control not in ("pressure", "flow"):
            raise ValueError(f"control must be 'pressure' or 'flow' (got {control!r})")
        for name, v in (("Wo", Wo), ("gamma", gamma), ("beta", beta), ("rho_s", rho_s)):
            check_positive(name, v)
        check_poisson(nu)
        if eps_f is None:
            eps_f = float(paper_eps(gamma))
        if eps_s is None:
            eps_s = eps_f
        l = 1.0 / eps_f
        b0 = eps_s * l
        # gamma = C_W l^2 mu omega / h0^3 fixes the target compliance C_W; C_W is proportional to 1/G.
        C_W_target = gamma / l ** 2
        C_W_unit_G = compliances(nu, b0, 1.0)[0]
        G = C_W_unit_G / C_W_target
        p0 = beta / C_W_target                      # beta = C_W p_c / h0
        load = {"p0": p0} if control == "pressure" else {"q0": p0 * eps_f}   # q0 = p_c eps_f h0^2/mu_f
        scaled = PhysicalCase(h0=1.0, b0=b0, l=l, nu=nu, rho_f=Wo ** 2, mu_f=1.0, omega=1.0,
                              rho_s=rho_s, G=G, **load)
        case = cls(scaled=scaled, label=label)
        want = Dimensionless(Wo=Wo, gamma=gamma, beta=beta, nu=nu, eps_f=eps_f, eps_s=eps_s,
                             control=control)
        _check_same_groups(want, case.groups)
        return case

    @classmethod
    def from_metadata(cls, meta: dict) -> "Case":
        """Inverse of `metadata()` (run.json of a run directory, for --resume)."""
        try:
            scaled = PhysicalCase(**meta["scaled"])
            physical = PhysicalCase(**meta["physical"]) if meta.get("physical") else None
        except (KeyError, TypeError) as exc:
            raise ValueError(f"case metadata is incomplete or malformed ({exc})") from None
        return cls(scaled=scaled, physical=physical, label=meta.get("label", ""))

    # ------------------------------------------------------------------ derived quantities
    @property
    def rho_f(self) -> float:
        return self.scaled.rho_f

    @property
    def rho_s(self) -> float:
        return self.scaled.rho_s

    @property
    def mu_f(self) -> float:
        return 1.0

    @property
    def h0(self) -> float:
        return 1.0

    @property
    def b0(self) -> float:
        return self.scaled.b0

    @property
    def length(self) -> float:
        return self.scaled.l

    @property
    def p0(self) -> float:
        """The pressure scale p_c: p0 under pressure control, mu_f q0/(eps_f h0^2) under flow control."""
        return self.scaled.pressure_scale

    @property
    def control(self) -> str:
        return self.groups.control

    @property
    def q0(self):
        """The imposed inlet flow-rate amplitude (flow control; None under pressure control)."""
        return self.scaled.q0

    @property
    def mu_s(self) -> float:
        return self.scaled.shear_modulus

    @property
    def lambda_s(self) -> float:
        return self.scaled.lame_lambda

    @property
    def K_s(self) -> float:
        return self.scaled.bulk_modulus

    @property
    def beta(self) -> float:
        return self.groups.beta

    @property
    def period(self) -> float:
        return 2 * math.pi

    @property
    def si_units(self) -> "SIUnits":
        """SI values of the scaled units: of the dimensional case when there is one, else of the
        paper's (h0 = 45 um, mu_f = 0.12 Pa s, omega = 17951.94 rad/s; `assumed` is then True).
        Used where the published scripts work in SI: mshr meshes in metres, absolute tolerances."""
        pc = self.physical
        if pc is None:
            return SIUnits(length=PAPER.h0, stress=PAPER.mu_f * PAPER.omega,
                           velocity=PAPER.h0 * PAPER.omega, viscosity=PAPER.mu_f, assumed=True)
        return SIUnits(length=pc.h0, stress=pc.mu_f * pc.omega, velocity=pc.h0 * pc.omega,
                       viscosity=pc.mu_f, assumed=False)

    def metadata(self) -> dict:
        out = {"label": self.label, "scaled": self.scaled.as_dict(),
               "dimensionless": self.groups.as_dict(),
               "uz_shear": self.groups.uz_shear, "uz_grad": self.groups.uz_grad,
               "lambda_s": self.lambda_s, "K_s": self.K_s,
               "density_ratio_rho_s_over_rho_f": self.rho_s / self.rho_f}
        if self.physical is not None:
            out["physical"] = self.physical.as_dict()
        return out


@dataclass(frozen=True)
class SIUnits:
    """The scaled units in SI: length [m], stress [Pa], velocity [m/s], viscosity [Pa s]."""
    length: float
    stress: float
    velocity: float
    viscosity: float
    assumed: bool = False       # True: the paper's units stand in for a case given by its groups

    @property
    def residual(self) -> float:
        """SI value [N/m, per unit width] of one unit of a momentum residual entry (stress x length)."""
        return self.stress * self.length


def _check_same_groups(a: Dimensionless, b: Dimensionless, rtol: float = 1e-9) -> None:
    for name in ("Wo", "gamma", "beta", "nu", "eps_f", "eps_s"):
        x, y = getattr(a, name), getattr(b, name)
        if abs(x - y) > rtol * max(abs(x), abs(y), 1e-300):
            raise ValueError(f"scaled case does not reproduce {name}: wanted {x!r}, got {y!r}")


# --------------------------------------------------------------------------- numerics
MESH_KINDS = ("structured", "mshr")
INLET_MODES = ("neumann", "dirichlet-p")
SOLID_LAWS = ("neohookean", "svk")
SCHEMES = ("be", "bdf2")
NEWTONS = ("faithful", "reuse-lu")
LU_METHODS = ("mumps", "umfpack", "superlu", "petsc", "default")
INITS = ("rest", "theory")
MESH_BCS = ("fixed", "slip")
PREDICTORS = ("extrapolate", "none")
COUPLING_TESTS = ("interior", "published")
SOLID_TARGETS = ("interpolate", "project")
MSHR_UNITS = ("scaled", "si")


def _phases(text: str) -> tuple:
    """'0,1.2566' -> (0.0, 1.2566) (the --xdmf-phases flag)."""
    try:
        return tuple(float(x) for x in text.split(","))
    except ValueError:
        raise ValueError(f"cannot read {text!r}: use comma-separated phases, e.g. 0,1.2566") from None


def _cli(help: str, flag: str = None, choices=None, parse=None) -> dict:
    """Field metadata: the field is a flag of `alefsi simulate` (alefsi.cli.simulate builds the
    options from it; flag defaults to --field-name)."""
    return {"cli": {"help": help, "flag": flag, "choices": choices, "parse": parse}}


def _f(default, *args, **kw):
    return field(default=default, metadata=_cli(*args, **kw))


@dataclass(frozen=True)
class Numerics:
    """Discretisation and solver settings (validated).  Fields with CLI metadata are flags of
    `alefsi simulate` (adding a field here adds the flag).

    mesh: "structured" (RectangleMesh mapped so that ny_fluid rows fill the fluid, ny_solid the solid)
          or "mshr" (unstructured, solid as a fitted subdomain; `resolution` = mshr resolution).
    stop_tol: stop early when max_Z |<P>_c - <P>_{c-1}| / p0 < stop_tol (None: run all cycles).
    newton_atol / coupling_atol are relative to the norm of the inlet load vector at p_in = p0.
    xdmf_phases: phases T in [0, 2 pi) at which full fields are written (every cycle).
    scheme: time discretisation of every time derivative, "be" (backward Euler, the paper's) or
            "bdf2" (second order, one BE start-up step); see alefsi.timedomain.schemes.
    newton: "faithful" (dolfin's Newton, a new LU factorisation every iteration) or "reuse-lu"
            (alefsi.timedomain.newton.ReusedLUNewton: modified Newton with the exact residual, LU factors kept
            across iterations, coupling iterations and steps; refactorised when the residual
            contraction ratio exceeds refactor_ratio).  lu_method: PETSc LU package for "reuse-lu".
    checkpoint_every: steps between checkpoints of every time level (None: once per cycle, 0: never).
            Kept LU factors are also renewed there, so a run resumed from a checkpoint repeats the
            uninterrupted run's arithmetic exactly.
    max_retries: on a failed step (Newton/coupling failure, NaN/Inf, an inverted element), redo the
            step as 2^k backward-Euler sub-steps, k = 1..max_retries, then fail (0: fail at once).
    init: "rest" (the paper's start) or "theory" (the theory's periodic primary state at t = 0:
            height-averaged pressure, Womersley velocity profile, interface displacement of the
            foundation model extended linearly into the fluid mesh and the solid, zero at the clamps).
    inner_rtol: if set, each Newton solve inside a coupling iteration stops at this residual reduction
            (inexact block Gauss-Seidel); the step still ends only on the coupling test, so the
            converged state satisfies the same criterion.  None keeps newton_rtol for every solve.
    """
    mesh: str = _f("structured", "mesh kind: structured (anisotropic rows) or mshr (unstructured)",
                   choices=MESH_KINDS)
    resolution: int = _f(100, "mshr resolution (implies --mesh mshr unless --mesh is given)")
    nz: int = _f(320, "structured mesh: cells along Z")
    ny_fluid: int = _f(8, "structured mesh: rows in the fluid")
    ny_solid: int = _f(8, "structured mesh: rows in the solid")
    steps_per_cycle: int = _f(100, "time steps per oscillation cycle")
    cycles: int = _f(4, "cycles to run (at most, with --stop-tol)")
    stop_tol: Optional[float] = _f(None, "stop when max_Z |<P>_c - <P>_(c-1)|/p0 < tol")
    inlet: str = _f("neumann", "inlet condition: traction p_in n (the paper's text) or, in addition, "
                    "Dirichlet p = p_in (the published scripts')", choices=INLET_MODES)
    solid: str = _f("neohookean", "solid law", choices=SOLID_LAWS)
    coupling_rtol: float = 1e-6
    coupling_atol: float = 1e-10
    coupling_max_iter: int = 30
    newton_rtol: float = 1e-8
    newton_atol: float = 1e-10
    newton_max_iter: int = 20
    n_stations: int = _f(201, "sampling stations along Z", flag="--stations")
    xdmf_phases: Tuple[float, ...] = _f((), "comma-separated phases T in [0, 2pi) for full XDMF "
                                        "fields (every cycle)", parse=_phases)
    progress_every: int = _f(0, "progress line every N steps (0: one line per cycle)")
    linear_solver: str = "default"
    C_I: float = 36.0                # inverse-estimate constant of the stabilisation (linear triangles)
    quadrature_degree: int = 2       # exact for the P1 mass terms; nonlinear laws would otherwise get ~8
    scheme: str = _f("be", "time scheme (be: the paper's backward Euler)", choices=SCHEMES)
    newton: str = _f("faithful", "Newton: faithful (new LU every iteration) or reuse-lu (kept LU "
                     "factors)", choices=NEWTONS)
    lu_method: str = _f("mumps", "LU package for --newton reuse-lu", choices=LU_METHODS)
    refactor_ratio: float = 0.3
    inner_rtol: Optional[float] = _f(None, "residual reduction of each Newton solve inside a "
                                     "coupling iteration")
    init: str = _f("rest", "start from rest (the paper's) or from the theory's periodic primary "
                   "state", choices=INITS)
    grade_z: float = _f(0.0, "structured mesh: axial grading toward inlet/outlet, a in [0, 1) (end "
                        "cells (1-a)/(1+a) of the middle ones)")
    grade_y: float = _f(0.0, "structured mesh: fluid rows graded toward the walls, a in [0, 1)")
    checkpoint_every: Optional[int] = _f(None, "steps between checkpoints (default: once per cycle; "
                                         "0: none)")
    max_retries: int = _f(3, "time-step halvings tried on a failed step before giving up")
    # ---- the published scripts' settings (preset paper; docs/published-pipeline.md)
    mshr_units: str = _f("scaled", "mshr meshes generated in scaled units or in metres (si, the "
                         "published scripts': mshr is not scale-invariant), then scaled", choices=MSHR_UNITS)
    mesh_bc: str = _f("fixed", "mesh motion on bottom, inlet, outlet: fixed (uhat = 0) or slip (the "
                      "published scripts': uhat_y = 0 on the bottom, uhat_z = 0 on inlet and outlet)",
                      choices=MESH_BCS)
    mesh_predictor: str = _f("extrapolate", "initial mesh of a step: extrapolated from the last two "
                             "(ours) or none (the last one, the published scripts')", choices=PREDICTORS)
    coupling_test: str = _f("interior", "coupling residual: interior (Dirichlet rows removed) or "
                            "published (the published scripts' norm in SI units, Dirichlet rows "
                            "holding the mismatch g - x)", choices=COUPLING_TESTS)
    newton_atol_si: Optional[float] = _f(None, "absolute Newton tolerance in SI units of each "
                                         "residual (the published scripts': dolfin's 1e-10); default: "
                                         "newton_atol relative to the inlet load")
    solid_target: str = _f("interpolate", "mesh Dirichlet data u_s: dof-wise (exact for P1) or by L2 "
                           "projection (the published scripts')", choices=SOLID_TARGETS)
    write_published_layout: bool = _f(False, "write the last cycle's per-step CSV files as the "
                                      "published scripts name and fill them (RUN_DIR/FSIGm..Wo..)")
    backflow: bool = _f(True, "the outlet backflow stabilisation of eq:weak fluid (the paper's); "
                        "without it the FEM's mean outlet pressure loses an O(rho <v^2>) term the "
                        "theory does not have (docs/perturbation.md)")

    def __post_init__(self):
        if self.mesh not in MESH_KINDS:
            raise ValueError(f"mesh must be one of {MESH_KINDS} (got {self.mesh!r})")
        if self.inlet not in INLET_MODES:
            raise ValueError(f"inlet must be one of {INLET_MODES} (got {self.inlet!r})")
        if self.solid not in SOLID_LAWS:
            raise ValueError(f"solid must be one of {SOLID_LAWS} (got {self.solid!r})")
        if self.scheme not in SCHEMES:
            raise ValueError(f"scheme must be one of {SCHEMES} (got {self.scheme!r})")
        if self.newton not in NEWTONS:
            raise ValueError(f"newton must be one of {NEWTONS} (got {self.newton!r})")
        if self.init not in INITS:
            raise ValueError(f"init must be one of {INITS} (got {self.init!r})")
        if self.lu_method not in LU_METHODS:
            raise ValueError(f"lu_method must be one of {LU_METHODS} (got {self.lu_method!r})")
        for name, allowed in (("mshr_units", MSHR_UNITS), ("mesh_bc", MESH_BCS),
                              ("mesh_predictor", PREDICTORS), ("coupling_test", COUPLING_TESTS),
                              ("solid_target", SOLID_TARGETS)):
            if getattr(self, name) not in allowed:
                raise ValueError(f"{name} must be one of {allowed} (got {getattr(self, name)!r})")
        for name in ("write_published_layout", "backflow"):
            if not isinstance(getattr(self, name), bool):
                raise ValueError(f"{name} must be True or False (got {getattr(self, name)!r})")
        if self.newton_atol_si is not None:
            check_positive("newton_atol_si", self.newton_atol_si)
        if not (0.0 < self.refactor_ratio < 1.0):
            raise ValueError(f"refactor_ratio must lie in (0, 1) (got {self.refactor_ratio!r})")
        for name, lo in (("resolution", 4), ("nz", 2), ("ny_fluid", 1), ("ny_solid", 1),
                         ("steps_per_cycle", 4), ("cycles", 1), ("coupling_max_iter", 1),
                         ("newton_max_iter", 1), ("n_stations", 2), ("progress_every", 0),
                         ("quadrature_degree", 1), ("max_retries", 0)):
            v = getattr(self, name)
            if not isinstance(v, int) or isinstance(v, bool) or v < lo:
                raise ValueError(f"{name} must be an integer >= {lo} (got {v!r})")
        for name in ("coupling_rtol", "coupling_atol", "newton_rtol", "newton_atol", "C_I"):
            check_positive(name, getattr(self, name))
        if self.stop_tol is not None:
            check_positive("stop_tol", self.stop_tol)
        for name in ("grade_z", "grade_y"):
            v = getattr(self, name)
            if not (isinstance(v, (int, float)) and not isinstance(v, bool) and 0.0 <= v < 1.0):
                raise ValueError(f"{name} must lie in [0, 1) (got {v!r}): 0 = uniform, end cells "
                                 f"(1 - a)/(1 + a) of the middle ones")
        ce = self.checkpoint_every
        if ce is not None and (not isinstance(ce, int) or isinstance(ce, bool) or ce < 0):
            raise ValueError(f"checkpoint_every must be None (once per cycle), 0 (never) or an integer "
                             f">= 1 (got {ce!r})")
        if self.inner_rtol is not None and not (0.0 < self.inner_rtol < 1.0):
            raise ValueError(f"inner_rtol must lie in (0, 1) or be None (got {self.inner_rtol!r})")
        for ph in self.xdmf_phases:
            if not (0.0 <= float(ph) < 2 * math.pi):
                raise ValueError(f"xdmf_phases entries must lie in [0, 2 pi) (got {ph!r})")

    @property
    def dt(self) -> float:
        return 2 * math.pi / self.steps_per_cycle

    @property
    def checkpoint_interval(self) -> int:
        """Steps between checkpoints (0: never)."""
        return self.steps_per_cycle if self.checkpoint_every is None else self.checkpoint_every

    @property
    def n_steps(self) -> int:
        return self.steps_per_cycle * self.cycles

    def with_(self, **kw) -> "Numerics":
        return replace(self, **kw)

    def as_dict(self) -> dict:
        d = asdict(self)
        d["xdmf_phases"] = list(self.xdmf_phases)
        return d

    @classmethod
    def from_dict(cls, d: dict) -> "Numerics":
        """Inverse of `as_dict()`; unknown keys are an error (a run written by another version)."""
        known = set(cls.__dataclass_fields__)
        unknown = sorted(set(d) - known)
        if unknown:
            raise ValueError(f"unknown numerics fields {unknown} (written by another alefsi version?)")
        kw = dict(d)
        if "xdmf_phases" in kw:
            kw["xdmf_phases"] = tuple(kw["xdmf_phases"])
        return cls(**kw)


PRESETS = {
    # The published scripts (src/FSIGm*.py of the paper's repository), setting for setting: mshr
    # resolution 700 generated in metres, backward Euler at T/350 for 7 cycles (no early stop),
    # Saint Venant-Kirchhoff solid, Dirichlet inlet pressure plus the traction term, C_I = 1, sliding
    # mesh conditions, no mesh predictor, coupling to 1e-5 of the first residual of the step in the
    # scripts' SI norm, Newton to 1e-6 relative / 1e-10 absolute (SI), at most 100 iterations each,
    # the last cycle written in the published layout.  Differences that remain, each measured:
    # docs/published-pipeline.md.
    "paper": Numerics(mesh="mshr", resolution=700, mshr_units="si", steps_per_cycle=350, cycles=7,
                      stop_tol=None, inlet="dirichlet-p", solid="svk", C_I=1.0, coupling_rtol=1e-5,
                      coupling_max_iter=100, newton_rtol=1e-6, newton_max_iter=100,
                      newton_atol_si=1e-10, coupling_test="published", mesh_bc="slip",
                      mesh_predictor="none", newton="reuse-lu", lu_method="mumps",
                      write_published_layout=True),
    # The paper's text: neo-Hookean solid, traction-only inlet, the same mesh and time steps,
    # coupling to 1e-6, the cycle-convergence test 1e-6 (in p0) after cycle 6.
    "paper-text": Numerics(mesh="mshr", resolution=700, steps_per_cycle=350, cycles=7, stop_tol=1e-6),
    # Minutes on 2 cores: structured, 0.1 h0 along Z, 8 + 8 rows.
    "coarse": Numerics(mesh="structured", nz=320, ny_fluid=8, ny_solid=8, steps_per_cycle=100,
                       cycles=4),
    # The fast path (issue 4): structured ~1e4 cells (12 fluid rows: the fluid rows are the second
    # error source after nz, and cheaper to refine; axial cells graded toward inlet and outlet,
    # ends 1/3 of the middle: <P>/beta error down by 1.25-2.3x at no cost), BDF2, kept LU factors,
    # coupling to 1e-4 with inexact inner solves (moves <P>/beta by < 6e-5), stop on cycle
    # convergence.  Chosen from the error budget (docs/simulation.md, bench/results/simulation.md).
    "fast": Numerics(mesh="structured", nz=256, ny_fluid=12, ny_solid=8, grade_z=0.5,
                     steps_per_cycle=50, cycles=4, stop_tol=1e-4, scheme="bdf2", newton="reuse-lu",
                     lu_method="superlu", inner_rtol=0.1, coupling_rtol=1e-4, init="theory"),
    # About a minute: smoke runs.
    "quick": Numerics(mesh="structured", nz=128, ny_fluid=4, ny_solid=4, steps_per_cycle=50,
                      cycles=3),
    # Seconds: unit tests.
    "tiny": Numerics(mesh="structured", nz=32, ny_fluid=4, ny_solid=3, steps_per_cycle=24, cycles=2,
                     n_stations=33),
}


def preset(name: str, **overrides) -> Numerics:
    """A named Numerics preset, optionally with fields replaced."""
    if name not in PRESETS:
        raise ValueError(f"preset must be one of {sorted(PRESETS)} (got {name!r})")
    return replace(PRESETS[name], **overrides)
