"""Numerics: the discretisation and solver settings of a run, validated, in ONE table.

Each field carries an `Opt` in its metadata: its CLI flag and help (a field with help is a flag of
`alefsi simulate`), its kind and range (checked by one generic loop in `Numerics.__post_init__`), the
field and values it depends on (`needs`: a flag the chosen options ignore is refused), whether it
changes the arithmetic of a successful step (`arithmetic`: the run key, what `--resume` may change)
and which methods use it (`methods`: a time-domain flag does nothing for the perturbation method).
No dolfin import.
"""
from __future__ import annotations

import math
from dataclasses import asdict, dataclass, field, fields, replace
from typing import Callable, Optional, Tuple

from alefsi.errors import InputError

from .methods import NAMES as METHODS

__all__ = ["Numerics", "Opt", "METHODS", "options", "choices", "HB_OPTIONS", "NU_MIXED"]

TIME = ("time",)
RAMP_BETA = 0.05          # above it a start from rest ramps the load by default (Numerics.ramp), and
                          # the structured mesh moves algebraically (Numerics.mesh_motion_for)
HB = ("harmonic-balance",)


@dataclass(frozen=True)
class Opt:
    """What the package knows about one Numerics field.

    kind:   "choice" (one of `choices`), "int" (an integer >= lo), "positive" (finite > 0),
            "nonneg" (finite >= 0),
            "unit" (in the open interval (0, 1)), "grade" (in [0, 1)), "bool", "phases" (a tuple
            of phases in [0, 2 pi)), "checkpoints" (None, 0 or an integer >= 1), "str";
            optional=True also allows None.
    help:   the flag's help text ("" = not a flag of `alefsi simulate`); flag: its name when it is
            not --field-name; parse: how the flag's text becomes the value.
    needs:  (field, values, instead): the field is used only when `field` has one of `values`
            (`instead` says what decides then).
    arithmetic: False for fields that cannot change the numbers of a successful step (the run key
            leaves them out; a resumed run may change them).
    methods: the methods that use the field; elsewhere="warn" (a warning when given to another
            method) or "refuse" (an error).
    """
    kind: str
    help: str = ""
    choices: Tuple[str, ...] = ()
    lo: int = 0
    optional: bool = False
    flag: Optional[str] = None
    parse: Optional[Callable] = None
    needs: Optional[tuple] = None
    arithmetic: bool = True
    methods: Tuple[str, ...] = METHODS
    elsewhere: str = "warn"

    @property
    def is_flag(self) -> bool:
        return bool(self.help)


def _phases(text: str) -> tuple:
    """'0,1.2566' -> (0.0, 1.2566) (the --xdmf-phases flag)."""
    try:
        return tuple(float(x) for x in text.split(","))
    except ValueError:
        raise InputError(f"cannot read {text!r}: use comma-separated phases, e.g. 0,1.2566") from None


def _f(default, kind: str, help: str = "", **kw):
    return field(default=default, metadata={"opt": Opt(kind=kind, help=help, **kw)})


# solid_form="auto": the mixed (u, p_s) solid above this Poisson ratio, the displacement solid at or
# below it (the paper's nu = 0.45 keeps the paper's solid; the locking study, docs/solid.md)
NU_MIXED = 0.47

_STRUCTURED = ("mesh", ("structured",), "the mshr mesh is set by --resolution")
_MSHR = ("mesh", ("mshr",), "the structured mesh is set by --nz, --ny-fluid, --ny-solid")
_GRADED = ("mesh", ("structured",), "mshr meshes are not graded")


@dataclass(frozen=True)
class Numerics:
    """Discretisation and solver settings (validated).  Fields with a help text are flags of
    `alefsi simulate` (adding a field here adds the flag).

    mesh: "structured" (RectangleMesh mapped so that ny_fluid rows fill the fluid, ny_solid the solid)
          or "mshr" (unstructured, solid as a fitted subdomain; `resolution` = mshr resolution).
    stop_tol: stop early when max_Z |<P>_c - <P>_{c-1}| / p0 < stop_tol (None: run all cycles).
    newton_atol / coupling_atol are relative to the norm of the inlet load vector at p_in = p0.
    xdmf_phases: phases T in [0, 2 pi) at which full fields are written (the time domain: every cycle;
            the frequency-domain methods: the periodic state at each phase and its cycle mean).
    scheme: time discretisation of every time derivative, "be" (backward Euler, the paper's) or
            "bdf2" (second order, one BE start-up step); see alefsi.timedomain.schemes.
    newton: "faithful" (dolfin's Newton, a new LU factorisation every iteration) or "reuse-lu"
            (alefsi.timedomain.newton.ReusedLUNewton: modified Newton with the exact residual, LU
            factors kept across iterations, coupling iterations and steps; refactorised when the
            residual contraction ratio exceeds refactor_ratio).  lu_method: PETSc LU package for
            "reuse-lu".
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
    steps_per_cycle: the time step T/steps_per_cycle; the frequency-domain methods have no steps but
            use it as the time step of the stabilisation parameter tau_M (as the run they compare
            with) and for the phases of their reconstructed series.
    """
    mesh: str = _f("structured", "choice", "mesh kind: structured (anisotropic rows) or mshr "
                   "(unstructured)", choices=("structured", "mshr"))
    resolution: int = _f(100, "int", "mshr resolution (implies --mesh mshr unless --mesh is given)",
                         lo=4, needs=_MSHR)
    nz: int = _f(320, "int", "structured mesh: cells along Z", lo=2, needs=_STRUCTURED)
    ny_fluid: int = _f(8, "int", "structured mesh: rows in the fluid", lo=1, needs=_STRUCTURED)
    ny_solid: int = _f(8, "int", "structured mesh: rows in the solid", lo=1, needs=_STRUCTURED)
    steps_per_cycle: int = _f(100, "int", "time steps per oscillation cycle", lo=4)
    cycles: int = _f(4, "int", "cycles to run (at most, with --stop-tol)", lo=1, methods=TIME)
    stop_tol: Optional[float] = _f(None, "positive", "stop when max_Z |<P>_c - <P>_(c-1)|/p0 < tol",
                                   optional=True, methods=TIME)
    inlet: str = _f("neumann", "choice", "inlet condition: traction p_in n (the paper's text) or, in "
                    "addition, Dirichlet p = p_in (the published scripts')",
                    choices=("neumann", "dirichlet-p"))
    solid: str = _f("neohookean", "choice", "solid law", choices=("neohookean", "svk"))
    solid_form: str = _f("auto", "choice", "the solid's unknowns: displacement (the paper's), mixed "
                         "(displacement and solid pressure, for a nearly incompressible or "
                         "incompressible layer) or auto (mixed for nu > 0.47; docs/solid.md)",
                         choices=("auto", "displacement", "mixed"))
    coupling_rtol: float = _f(1e-6, "positive", methods=TIME)
    coupling_atol: float = _f(1e-10, "positive", methods=TIME)
    coupling_max_iter: int = _f(30, "int", lo=1, methods=TIME)
    newton_rtol: float = _f(1e-8, "positive", methods=TIME)
    newton_atol: float = _f(1e-10, "positive", methods=TIME)
    newton_max_iter: int = _f(20, "int", lo=1, methods=TIME)
    n_stations: int = _f(201, "int", "sampling stations along Z", lo=2, flag="--stations")
    xdmf_phases: Tuple[float, ...] = _f((), "phases", "comma-separated phases T in [0, 2pi) for "
                                        "full XDMF fields (time domain: every cycle; perturbation, "
                                        "harmonic balance: the periodic state at each phase and its "
                                        "cycle mean, on the deformed mesh)", parse=_phases)
    progress_every: int = _f(0, "int", "progress line every N steps (0: one line per cycle)",
                             arithmetic=False, methods=TIME)
    linear_solver: str = _f("default", "str", methods=TIME)
    # inverse-estimate constant of the stabilisation (linear triangles)
    C_I: float = _f(36.0, "positive")
    # exact for the P1 mass terms; nonlinear laws would otherwise get ~8
    quadrature_degree: int = _f(2, "int", lo=1)
    scheme: str = _f("be", "choice", "time scheme (be: the paper's backward Euler)",
                     choices=("be", "bdf2"), methods=TIME)
    newton: str = _f("faithful", "choice", "Newton: faithful (new LU every iteration) or reuse-lu "
                     "(kept LU factors)", choices=("faithful", "reuse-lu"), methods=TIME)
    lu_method: str = _f("mumps", "choice", "LU package for --newton reuse-lu",
                        choices=("mumps", "umfpack", "superlu", "petsc", "default"),
                        needs=("newton", ("reuse-lu",), "the faithful Newton uses dolfin's default "
                               "LU"), methods=TIME)
    refactor_ratio: float = _f(0.3, "unit", methods=TIME)
    inner_rtol: Optional[float] = _f(None, "unit", "residual reduction of each Newton solve inside a "
                                     "coupling iteration", optional=True, methods=TIME)
    init: str = _f("rest", "choice", "start from rest (the paper's), from the theory's periodic "
                   "primary state, from the perturbation FEM's state at T = 0 (first harmonic + mean) "
                   "or from the periodic state by harmonic balance (a finite-beta check then needs "
                   "one or two cycles; theory at beta > 0.05 starts from rest)",
                   choices=("rest", "theory", "perturbation", "harmonic-balance"),
                   methods=TIME)
    grade_z: float = _f(0.0, "grade", "structured mesh: axial grading toward inlet/outlet, a in "
                        "[0, 1) (end cells (1-a)/(1+a) of the middle ones)", needs=_GRADED)
    grade_y: float = _f(0.0, "grade", "structured mesh: fluid rows graded toward the walls, a in "
                        "[0, 1)", needs=_GRADED)
    checkpoint_every: Optional[int] = _f(None, "checkpoints", "steps between checkpoints (default: "
                                         "once per cycle; 0: none)", optional=True, methods=TIME)
    max_retries: int = _f(3, "int", "time-step halvings tried on a failed step before giving up",
                          arithmetic=False, methods=TIME)
    ramp_cycles: Optional[float] = _f(None, "nonneg", "cycles over which the inlet amplitude ramps up "
                                      "from 0 (a start without a load jump; default: 1 when a run "
                                      "starts from rest at beta > 0.05, else 0)", optional=True,
                                      methods=TIME)
    # ---- the published scripts' settings (preset paper; docs/published-pipeline.md)
    mshr_units: str = _f("scaled", "choice", "mshr meshes generated in scaled units or in metres "
                         "(si, the published scripts': mshr is not scale-invariant), then scaled",
                         choices=("scaled", "si"))
    mesh_bc: str = _f("fixed", "choice", "mesh motion on bottom, inlet, outlet: fixed (uhat = 0) or "
                      "slip (the published scripts': uhat_y = 0 on the bottom, uhat_z = 0 on inlet "
                      "and outlet)", choices=("fixed", "slip"))
    mesh_predictor: str = _f("extrapolate", "choice", "initial mesh of a step: extrapolated from the "
                             "last two (ours) or none (the last one, the published scripts')",
                             choices=("extrapolate", "none"), methods=TIME)
    mesh_motion: str = _f("auto", "choice", "the fluid mesh's motion: elastic (the paper's "
                          "Jacobian-stiffened fictitious elasticity, a Newton solve per coupling "
                          "iteration), algebraic (the interface displacement carried down vertical "
                          "lines, scaled by y/h0: linear, no Newton; serial) or auto (algebraic on "
                          "the structured mesh at beta > 0.05 in serial, else elastic)",
                          choices=("auto", "elastic", "algebraic"), methods=TIME)
    coupling_relax: str = _f("auto", "choice", "relaxation of the coupling iteration's mesh data: "
                             "none (plain block Gauss-Seidel, the paper's), aitken (dynamic "
                             "relaxation: converges where the fluid load depends strongly on the "
                             "geometry) or auto (aitken at beta > 0.05, else none)",
                             choices=("auto", "none", "aitken"), methods=TIME)
    coupling_test: str = _f("interior", "choice", "coupling residual: interior (Dirichlet rows "
                            "removed) or published (the published scripts' norm in SI units, "
                            "Dirichlet rows holding the mismatch g - x)",
                            choices=("interior", "published"), methods=TIME)
    newton_atol_si: Optional[float] = _f(None, "positive", "absolute Newton tolerance in SI units of "
                                         "each residual (the published scripts': dolfin's 1e-10); "
                                         "default: newton_atol relative to the inlet load",
                                         optional=True, methods=TIME)
    solid_target: str = _f("interpolate", "choice", "mesh Dirichlet data u_s: dof-wise (exact for "
                           "P1) or by L2 projection (the published scripts')",
                           choices=("interpolate", "project"), methods=TIME)
    write_published_layout: bool = _f(False, "bool", "write the last cycle's per-step CSV files as "
                                      "the published scripts name and fill them "
                                      "(RUN_DIR/FSIGm..Wo..)", methods=TIME, elsewhere="refuse")
    backflow: bool = _f(True, "bool", "the outlet backflow stabilisation of eq:weak fluid (the "
                        "paper's); without it the FEM's mean outlet pressure loses an O(rho <v^2>) "
                        "term the theory does not have (docs/perturbation.md)")
    end_bc: str = _f("traction", "choice", "natural condition on inlet and outlet: traction (the "
                     "paper's, symmetric viscous stress: its end layer shifts <P>/beta by ~ -0.0153 "
                     "(Wo^2/gamma)|Q0a|^2) or do-nothing (-p n + mu grad v n, which developed flow "
                     "satisfies; docs/validity.md)", choices=("traction", "do-nothing"))
    stab_steps_per_cycle: Optional[int] = _f(None, "int", "the time step of the stabilisation "
                                             "parameter tau_M as T/N (default: the run's own step; "
                                             "fixed, a time-refinement study changes only the "
                                             "scheme's error)", lo=4, optional=True)
    harmonics: Optional[int] = _f(None, "int", "harmonic balance: the harmonics K of the periodic "
                                  "state (N = 2K+1 phases; default chosen by beta, "
                                  "docs/harmonic-balance.md)", lo=1, optional=True, methods=HB)
    # ---- harmonic balance's solver (alefsi.harmonic.balance.HarmonicBalance: the same names
    # without hb_; docs/harmonic-balance.md)
    hb_tol: float = _f(1e-10, "positive", methods=HB)
    hb_max_newton: int = _f(15, "int", lo=1, methods=HB)
    hb_restart: int = _f(40, "int", lo=1, methods=HB)
    hb_max_krylov: int = _f(400, "int", lo=1, methods=HB)
    hb_eta_max: float = _f(1e-2, "unit", methods=HB)
    hb_precond: str = _f("rest", "choice", choices=("rest", "mean"), methods=HB)
    hb_jacobian: str = _f("auto", "choice", choices=("auto", "chord", "frozen", "newton"), methods=HB)
    hb_chord_ratio: float = _f(0.2, "unit", methods=HB)
    hb_anderson: int = _f(5, "int", lo=0, methods=HB)
    hb_oversample: int = _f(2, "int", lo=1, methods=HB)
    hb_max_continuation: int = _f(12, "int", "harmonic balance: continuation steps in the load "
                                  "amplitude tried when Newton fails from the perturbation guess",
                                  lo=0, methods=HB)
    hb_raise_k: bool = _f(False, "bool", "harmonic balance above beta 0.15 with the default K: "
                          "raise K while the last harmonic of P or of the wall displacement exceeds "
                          "1e-3 of the first (each K solved from the last state; costly: "
                          "docs/harmonic-balance.md)", methods=HB)
    hb_init_state: Optional[str] = _f(None, "str", "harmonic balance: start from this periodic "
                                      "state (a run's periodic_state.npz, the same mesh; rescaled "
                                      "to this beta, or continued from its own)", optional=True,
                                      methods=HB)
    hb_max_time: float = _f(0.0, "nonneg", "harmonic balance: stop with a failure after this many "
                            "seconds of the solve (0: no limit; the last converged state is kept)",
                            methods=HB)

    def __post_init__(self):
        for f in fields(self):
            _check(f.name, getattr(self, f.name), f.metadata["opt"])

    def solid_form_for(self, nu: float) -> str:
        """The solid's form at Poisson ratio nu: "displacement" or "mixed" (solid_form "auto": mixed
        for nu > NU_MIXED).  InputError for a pair the form cannot take: the displacement solid at
        nu = 0.5 (lambda = K = inf), the mixed SVK solid at nu = 0 (lambda = 0: its constraint
        tr E + p_s/lambda = 0 holds p_s = 0)."""
        form = self.solid_form
        if form == "auto":
            form = "mixed" if nu > NU_MIXED else "displacement"
        if form == "displacement" and nu >= 0.5:
            raise InputError(f"solid_form displacement cannot take nu = {nu:g} (lambda and K are "
                             f"infinite): use solid_form mixed or auto (--solid-form)")
        if form == "mixed" and self.solid == "svk" and nu <= 0.0:
            raise InputError("solid_form mixed with solid svk needs nu > 0 (its constraint "
                             "tr E + p_s/lambda = 0 has lambda = 0 at nu = 0): use solid_form "
                             "displacement or solid neohookean")
        return form

    @property
    def dt(self) -> float:
        return 2 * math.pi / self.steps_per_cycle

    @property
    def stab_dt(self) -> float:
        """The time step inside tau_M (the frequency-domain methods' only time step)."""
        return self.dt if self.stab_steps_per_cycle is None else 2 * math.pi / self.stab_steps_per_cycle

    @property
    def checkpoint_interval(self) -> int:
        """Steps between checkpoints (0: never)."""
        return self.steps_per_cycle if self.checkpoint_every is None else self.checkpoint_every

    def start_for(self, beta: float) -> str:
        """The time domain's start: init, except "theory" at beta > 0.05, which starts from rest (and
        so with the ramp): the theory's O(beta) state, its wall displacement zeroed at the clamped
        ends over one cell, is far from a state of the model there (fast mesh, (gamma, Wo) = (1, 2):
        the first step from it failed at beta = 0.1, 0.25 and 0.5; from rest 0.1 and 0.25 ran)."""
        return "rest" if self.init == "theory" and beta > RAMP_BETA else self.init

    def ramp(self, beta: float) -> float:
        """The cycles of the inlet ramp (ramp_cycles; None: 1 from rest at beta > 0.05, else 0)."""
        if self.ramp_cycles is not None:
            return float(self.ramp_cycles)
        return 1.0 if self.start_for(beta) == "rest" and beta > RAMP_BETA else 0.0

    def mesh_motion_for(self, beta: float, serial: bool = True) -> str:
        """The fluid mesh's motion: mesh_motion, or for "auto" algebraic on the structured mesh at
        beta > 0.05 in serial (alefsi.fem.meshmap), else elastic (the paper's)."""
        if self.mesh_motion != "auto":
            return self.mesh_motion
        big = beta > RAMP_BETA and self.mesh == "structured" and serial
        return "algebraic" if big else "elastic"

    def coupling_relax_for(self, beta: float) -> str:
        """coupling_relax, or for "auto" aitken at beta > 0.05 (alefsi.timedomain.relax), else none."""
        if self.coupling_relax != "auto":
            return self.coupling_relax
        return "aitken" if beta > RAMP_BETA else "none"

    @property
    def n_steps(self) -> int:
        return self.steps_per_cycle * self.cycles

    def hb_options(self) -> dict:
        """The harmonic-balance solver's options (HarmonicBalance's keyword names; hb_init_state,
        a file, is the run's: alefsi.harmonic.run reads it)."""
        return {name[3:]: getattr(self, name) for name in HB_OPTIONS if name != "hb_init_state"}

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
            raise InputError(f"unknown numerics fields {unknown} (written by another alefsi version?)")
        kw = dict(d)
        if "xdmf_phases" in kw:
            kw["xdmf_phases"] = tuple(kw["xdmf_phases"])
        return cls(**kw)


HB_OPTIONS = tuple(f.name for f in fields(Numerics) if f.name.startswith("hb_"))


def options() -> dict:
    """Field name -> its Opt, in the dataclass's order."""
    return {f.name: f.metadata["opt"] for f in fields(Numerics)}


def choices(name: str) -> tuple:
    """The allowed values of a choice field (e.g. choices("scheme") == ("be", "bdf2"))."""
    return options()[name].choices


def _is_int(v) -> bool:
    return isinstance(v, int) and not isinstance(v, bool)


def _is_real(v) -> bool:
    return isinstance(v, (int, float)) and not isinstance(v, bool)


def _check(name: str, v, opt: Opt) -> None:
    """The one validation of a field by its Opt (InputError naming the field)."""
    if v is None and opt.optional:
        return
    kind = opt.kind
    if kind == "choice" and v not in opt.choices:
        raise InputError(f"{name} must be one of {opt.choices} (got {v!r})")
    if kind == "int" and (not _is_int(v) or v < opt.lo):
        raise InputError(f"{name} must be an integer >= {opt.lo} (got {v!r})")
    if kind == "positive" and not (_is_real(v) and math.isfinite(v) and v > 0):
        raise InputError(f"{name} must be finite and > 0 (got {v!r})")
    if kind == "nonneg" and not (_is_real(v) and math.isfinite(v) and v >= 0):
        raise InputError(f"{name} must be finite and >= 0 (got {v!r})")
    if kind == "unit" and not (_is_real(v) and 0.0 < v < 1.0):
        raise InputError(f"{name} must lie in (0, 1){' or be None' if opt.optional else ''} "
                         f"(got {v!r})")
    if kind == "grade" and not (_is_real(v) and 0.0 <= v < 1.0):
        raise InputError(f"{name} must lie in [0, 1) (got {v!r}): 0 = uniform, end cells "
                         f"(1 - a)/(1 + a) of the middle ones")
    if kind == "bool" and not isinstance(v, bool):
        raise InputError(f"{name} must be True or False (got {v!r})")
    if kind == "checkpoints" and (not _is_int(v) or v < 0):
        raise InputError(f"{name} must be None (once per cycle), 0 (never) or an integer >= 1 "
                         f"(got {v!r})")
    if kind == "phases":
        for ph in v:
            if not (_is_real(ph) and 0.0 <= float(ph) < 2 * math.pi):
                raise InputError(f"{name} entries must lie in [0, 2 pi) (got {ph!r})")
    if kind == "str" and not isinstance(v, str):
        raise InputError(f"{name} must be a string (got {v!r})")
