"""Checks of a (Case, Numerics) pair before any mesh is built: the model's range and the resolution,
each a `Check` (code, severity, message with the numbers); `verdict` folds them (and the checks of a
finished run, alefsi.output.validity) into one word: ok < caution < outside < failed.  The rules and
the measurements behind their thresholds: docs/validity.md.

Hard errors (bad physical ranges) are raised by the dataclasses themselves (theory.params,
alefsi.config.case).  Here: warnings where the run would still work but the answer may not mean what the
user thinks:
  - beta > 0.05: the O(beta) theory the simulation is compared with no longer applies;
  - the Stokes layer (thickness sqrt(2 nu_f/omega) = sqrt(2) h0/Wo) resolved by fewer than MIN_CELLS_STOKES fluid cells;
  - the pressure's axial decay/oscillation length (~ l/|kappa|) resolved by fewer than
    MIN_CELLS_WAVE cells along Z;
  - fewer than MIN_STEPS_PER_CYCLE time steps per cycle;
  - the displacement-only solid forced above NU_MIXED (`locking`: its P1 elements lock);
and, for the simulation and for `alefsi theory` alike (theory_range_warnings):
  - the reduced Reynolds number eps_f Wo^2 > EPS_WO2_MAX: the lubrication theory assumes it small
    (stress grid, bench/results/stress.md: rmse(<P>/beta) 0.016 at eps_f Wo^2 = 0.28, 0.059 at 0.56,
    0.07-0.5 beyond 1);
  - output stations too coarse for the pressure's axial length 1/|kappa| (large gamma).
No dolfin import.
"""
from __future__ import annotations

from dataclasses import asdict, dataclass

import numpy as np

import theory
from alefsi.config.numerics import NU_MIXED
from alefsi.errors import InputError
from theory.params import INCOMPRESSIBLE_NOTE

from . import methods as registry
from .numerics import options

__all__ = ["Check", "check_run", "verdict", "model_checks", "locking_checks", "theory_P1_max",
           "dynamic_pressure_numbers", "resolution_checks", "pre_run_checks", "resolution_warnings", "theory_range_warnings", "SEVERITIES",
           "BETA_MAX_THEORY", "MIN_CELLS_STOKES", "MIN_CELLS_WAVE", "MIN_STEPS_PER_CYCLE",
           "EPS_WO2_MAX", "MIN_STATIONS_WAVE"]

SEVERITIES = ("ok", "caution", "outside", "failed")
BETA_MAX_THEORY = 0.05
MIN_CELLS_STOKES = 2.0
MIN_CELLS_WAVE = 8.0
MIN_STEPS_PER_CYCLE = 20
EPS_WO2_MAX = 0.3
MIN_STATIONS_WAVE = 4.0
# the model's range (docs/validity.md: every threshold with the measurements behind it)
CORNER_SPAN = 0.1            # h0: the interface point whose distance from a clamped end plane is the
                             # corner's opening (alefsi.fem.health.corner_opening)
CORNER_NEAR_CLOSED = 0.5     # a failure's message names the corner's opening below this
BETA_CLOSED = 1.0            # beta = C_W p0/h0 >= 1: the foundation model closes the channel
EPS_WO2_OUTSIDE = 1.0        # stress grid: rmse(<P>/beta) 0.07-0.5 beyond eps_f Wo^2 = 1
# the mean pressures the model's end conditions make, in <P>/beta, against the theory's max|<P1>|;
# N = (Wo^2/gamma)|Q0a|^2: the primary flow's dynamic pressure rho q^2/h0^2 in units of beta p_c
END_LAYER_K = 0.0153         # traction end layer: -K N (Taylor-Hood Stokes end problem: 0.01520-0.01525)
BACKFLOW_K = 0.36            # outlet backflow term: a mean outlet pressure -K N_out (measured 0.32-0.38)
SUPG_K = 0.8 / 144           # P1 SUPG without its viscous residual: -K (Wo^2/gamma)(dy/h0)^2 max|P0a'|^2
TERM_CAUTION, TERM_OUTSIDE = 0.1, 0.5                # |estimate| / max|<P1>|
SLENDER_CAUTION, SLENDER_OUTSIDE = 0.05, 0.1       # eps_f = h0/l, eps_s = b0/l
NU_CAUTION, NU_OUTSIDE = 0.47, 0.49                # the foundation model's U_Z ~ 1/(1 - 2 nu)
# rmse(<P>/beta) in % of the theory's max|<P1>| at nu = 0.48, 0.49 (Wo = gamma = 1, no backflow term;
# the same with either solid: bench/results/locking.md)
POISSON_RMSE = (20, 51)
# at nu = 0.499, (gamma, Wo) = (1, 2): max|U_Y(T=0)| change from 8 to 16 solid rows (locking.md)
LOCKING_0499_PERCENT, MIXED_0499_PERCENT = 4.5, 0.2


@dataclass(frozen=True)
class Check:
    """One finding: `code` names the rule (docs/validity.md), severity one of SEVERITIES[1:]."""
    code: str
    severity: str
    message: str


def verdict(checks) -> dict:
    """{"verdict": the worst severity ("ok" without findings), "codes": the rules that fired,
    "checks": [{code, severity, message}]} (summary.json's "validity")."""
    checks = list(checks)
    worst = max((SEVERITIES.index(c.severity) for c in checks), default=0)
    return {"verdict": SEVERITIES[worst], "codes": list(dict.fromkeys(c.code for c in checks)),
            "checks": [asdict(c) for c in checks]}


def theory_P1_max(d) -> float:
    """max |<P1>| of the theory for the groups d: the scale of the streaming signal."""
    return float(np.max(np.abs(theory.streaming(d.Wo, d.gamma, d.theta, d.vartheta, control=d.control,
                                                nz=101).P1)))


def dynamic_pressure_numbers(d) -> tuple:
    """(N_in, N_out) = (Wo^2/gamma) |Q0a|^2 at Z = 0 and Z = 1: the primary flow's dynamic pressure
    rho q^2/h0^2 at the ends in units of beta p_c (rho v_c^2/(beta p_c) = Wo^2/gamma)."""
    pr = theory.primary_profile(d.Wo, d.gamma, d.theta, d.vartheta, d.control)
    f0 = complex(np.asarray(pr.f0))
    q = np.abs(-f0 * np.asarray(pr.dP(np.array([0.0, 1.0]))).ravel())     # Q0a = -f0 P0a'
    w2g = d.Wo ** 2 / d.gamma
    return float(w2g * q[0] ** 2), float(w2g * q[1] ** 2)


def _term_check(code, estimate, P1_max, text, fix) -> list:
    """A term of the model the theory lacks, estimated in <P>/beta: caution above TERM_CAUTION of
    the theory's max|<P1>|, outside above TERM_OUTSIDE."""
    r = abs(estimate) / max(P1_max, 1e-300)
    if r <= TERM_CAUTION:
        return []
    sev = "outside" if r > TERM_OUTSIDE else "caution"
    return [Check(code, sev, f"{text}: {100 * r:.0f} % of the theory's max |<P1>| = {P1_max:.3g}, "
                             f"so the comparison with the theory is "
                             f"{'meaningless' if sev == 'outside' else 'affected'}; {fix}")]


def _incompressible_checks(d) -> list:
    """nu = 0.5 (a device; the groups on the compliance scale b0/G, theory.params): no theory to
    compare with, so none of the theory's estimates; the strain scale and the slenderness."""
    out = []
    if d.beta >= BETA_CLOSED:
        out.append(Check("beta", "failed", f"beta = b0 p0/(G h0) = {d.beta:.3g} >= 1 (nu = 0.5: the "
                         f"shear compliance b0/G as the scale): strains of order one, beyond the "
                         f"model (check the units of E or G and p0: E in Pa, p0 in Pa)"))
    out.append(Check("poisson", "outside", f"nu = 0.5: {INCOMPRESSIBLE_NOTE}; no comparison with "
                     f"the theory (the scaled outputs use b0 p0/G as the displacement scale)"))
    return out


def _poisson_check(d, solid_form) -> list:
    """The theory's foundation model degrades as 1/(1 - 2 nu) (docs/validity.md); which solid the FEM
    uses decides the rest of the message (None: the theory alone)."""
    if d.nu <= NU_CAUTION:
        return []
    sev = "outside" if d.nu > NU_OUTSIDE else "caution"
    msg = (f"nu = {d.nu:.4g} > {NU_CAUTION:g}: the theory's combined foundation model degrades as "
           f"1/(1 - 2 nu) (its U_Z grows so), so the FEM departs from it (at Wo = gamma = 1, "
           f"rmse(<P>/beta) {POISSON_RMSE[0]} % of the theory's max|<P1>| at 0.48, "
           f"{POISSON_RMSE[1]} % at 0.49, with either solid)")
    if solid_form == "mixed":
        msg += "; the FEM's mixed solid does not lock there: the difference is the theory's"
    elif solid_form == "displacement":
        msg += ("; and the FEM's displacement-only solid locks there (the `locking` check; "
                "--solid-form mixed)")
    return [Check("poisson", sev, msg)]


def locking_checks(nu: float, solid_form: str) -> list:
    """The displacement-only solid above NU_MIXED (solid_form given as "displacement"): volumetric
    locking of the P1 solid, measured by the locking study (docs/solid.md)."""
    if solid_form != "displacement" or nu <= NU_MIXED:
        return []
    return [Check("locking", "caution", f"nu = {nu:.4g} > {NU_MIXED:g} with the displacement-only "
                  f"solid: its P1 elements lock (at nu = 0.499 doubling the solid's rows moves "
                  f"max|U_Y(T=0)| by {LOCKING_0499_PERCENT} % on the fast mesh, the mixed solid's by "
                  f"{MIXED_0499_PERCENT} %): --solid-form mixed or auto (docs/solid.md)")]


def model_checks(d, backflow: bool = True, P1_max: float = None, end_bc: str = "traction",
                 solid_form: str = None) -> list:
    """Where the model (the FEM and the lubrication theory it is compared with) leaves the range in
    which the theory describes it, for the Dimensionless groups d (docs/validity.md).  backflow,
    end_bc, solid_form: the FEM's outlet backflow term, end condition and solid form (None for the
    theory alone); P1_max: max|<P1>| of the theory (computed when None).  [Check], empty inside the
    range.  nu = 0.5: no theory (_incompressible_checks)."""
    if d.incompressible:
        return _incompressible_checks(d)
    out = []
    if d.beta >= BETA_CLOSED:
        out.append(Check("beta", "failed", f"beta = C_W p0/h0 = {d.beta:.3g} >= 1: the wall would "
                         f"deflect by more than the channel height (check the units of E or G and "
                         f"p0: E in Pa, p0 in Pa)"))
    elif d.beta > BETA_MAX_THEORY:
        out.append(Check("beta", "outside", f"beta = {d.beta:.3g} > {BETA_MAX_THEORY}: the O(beta) "
                         f"theory used for the comparison no longer applies (O(beta^2) effects)"))
    re = d.eps_f * d.Wo ** 2
    if re > EPS_WO2_MAX:
        sev = "outside" if re > EPS_WO2_OUTSIDE else "caution"
        out.append(Check("inertia", sev, f"reduced Reynolds number eps_f Wo^2 = {re:.3g} > "
                         f"{EPS_WO2_MAX:g}: the lubrication theory assumes it small (the stress grid "
                         f"measured rmse(<P>/beta) 0.016 at 0.28, 0.059 at 0.56)"))
    if P1_max is None:
        P1_max = theory_P1_max(d)
    n_in, n_out = dynamic_pressure_numbers(d)
    w2g = d.Wo ** 2 / d.gamma
    terms = []
    if end_bc == "traction":
        terms.append(("end_layer", -END_LAYER_K * max(n_in, n_out), max(n_in, n_out),
                      "the traction end condition's end layer (zero shear traction on inlet and outlet, "
                      "which developed flow does not satisfy)", "--end-bc do-nothing removes it"))
    if backflow:
        terms.append(("backflow", -BACKFLOW_K * n_out, n_out,
                      "the outlet backflow term's mean outlet pressure ~ rho <v^2>, which the theory "
                      "does not have", "--no-backflow removes it"))
    for code, est, n, what, fix in terms:
        out += _term_check(code, est, P1_max, f"{what} shifts <P>/beta by ~{est:+.3g} (N = "
                           f"(Wo^2/gamma)|Q0a|^2 = {n:.3g}, Wo^2/gamma = {w2g:.3g})", fix)
    for name, e, what in (("eps_f", d.eps_f, "h0/l"), ("eps_s", d.eps_s, "b0/l")):
        if e > SLENDER_CAUTION:
            sev = "outside" if e > SLENDER_OUTSIDE else "caution"
            out.append(Check("slender", sev, f"{name} = {what} = {e:.3g} > {SLENDER_CAUTION:g}: the "
                             f"lubrication theory and the foundation model drop O({name}^2) terms (at "
                             f"Wo = gamma = 1 the FEM's <P>/beta departs from the theory by 11 % of "
                             f"its size at 0.05, 57 % at 0.1)"))
    return out + _poisson_check(d, solid_form)


def _cell_sizes(case, numerics):
    """(dz, dy_fluid): axial and vertical fluid cell sizes the numerics will produce (scaled units)."""
    if numerics.mesh == "structured":          # graded: the largest cells (middle), 1 + a times uniform
        return ((1 + numerics.grade_z) * case.length / numerics.nz,
                (1 + numerics.grade_y) * case.h0 / numerics.ny_fluid)
    # mshr: `resolution` cells across the longest side of the rectangle (mshr's definition)
    h = max(case.length, case.h0 + case.b0) / numerics.resolution
    return h, h


def _where(bad, Wo, gamma) -> str:
    """' (k of n cases, e.g. Wo=.., gamma=..)' for sweeps, '' for one case."""
    if bad.size <= 1:
        return ""
    i = int(np.flatnonzero(bad)[0])
    return f" ({int(bad.sum())} of {bad.size} cases, e.g. Wo={Wo[i]:g}, gamma={gamma[i]:g})"


def theory_range_warnings(Wo, gamma, theta, vartheta, eps_f=None, n_stations=None,
                          stations_flag: str = "the number of stations") -> list:
    """Where the lubrication theory leaves its range or its output stations cannot show it.

    Arrays broadcast (a sweep gives one message per kind); eps_f None skips the inertia check
    (unknown geometry); n_stations None skips the station check."""
    Wo, gamma = (np.atleast_1d(np.asarray(x, dtype=float)) for x in (Wo, gamma))
    Wo, gamma, theta, vartheta = np.broadcast_arrays(Wo, gamma, theta, vartheta)
    out = []
    if eps_f is not None:
        re = np.broadcast_to(eps_f, Wo.shape) * Wo ** 2
        bad = re > EPS_WO2_MAX
        if np.any(bad):
            out.append(f"reduced Reynolds number eps_f Wo^2 = {np.max(re[bad]):.3g} > {EPS_WO2_MAX:g}"
                       f"{_where(bad, Wo, gamma)}: the lubrication theory assumes it small (the "
                       f"stress grid measured rmse(<P>/beta) 0.016 at 0.28, 0.059 at 0.56)")
    if n_stations is not None:
        k = np.abs(theory.kappa(Wo, gamma, theta, vartheta))
        per = (1.0 / np.maximum(k, 1e-300)) * (n_stations - 1)      # stations per 1/|kappa|
        bad = per < MIN_STATIONS_WAVE
        if np.any(bad):
            out.append(f"the pressure varies over Z ~ 1/|kappa| = {1 / np.max(k[bad]):.3g} "
                       f"(|kappa| = {np.max(k[bad]):.3g}){_where(bad, Wo, gamma)}: {np.min(per):.2g} "
                       f"output stations per that length (want >= {MIN_STATIONS_WAVE:g}): raise "
                       f"{stations_flag}")
    return out


def resolution_checks(case, numerics) -> list:
    """Where the mesh or the time step may not resolve the physics ([Check], severity caution)."""
    g = case.groups
    out = []
    dz, dy = _cell_sizes(case, numerics)
    # Stokes layer thickness sqrt(2 nu_f/omega) = sqrt(2) h0/Wo (capped at the gap for small Wo)
    stokes = min(np.sqrt(2.0) * case.h0 / g.Wo, case.h0)
    if stokes / dy < MIN_CELLS_STOKES:
        out.append(Check("resolution", "caution", f"Stokes layer sqrt(2) h0/Wo = {stokes:.3g} h0 is "
                         f"resolved by {stokes / dy:.2g} fluid cells (dy = {dy:.3g} h0; want >= "
                         f"{MIN_CELLS_STOKES:g}): increase --ny-fluid (mshr: --resolution)"))
    # nu = 0.5: the theory's limit is the rigid channel (kappa -> 0), its estimates below are not made
    k = 0.0 if g.incompressible else abs(complex(theory.kappa(g.Wo, g.gamma, g.theta, g.vartheta)))
    wave = case.length / max(k, 1.0)                # decay/oscillation length of P0a along z
    if wave / dz < MIN_CELLS_WAVE:
        out.append(Check("resolution", "caution", f"axial pressure length l/|kappa| = {wave:.3g} h0 "
                         f"(|kappa| = {k:.3g}) is resolved by {wave / dz:.2g} cells (dz = {dz:.3g} h0; "
                         f"want >= {MIN_CELLS_WAVE:g}): increase --nz (mshr: --resolution)"))
    if numerics.steps_per_cycle < MIN_STEPS_PER_CYCLE:
        steps = [Check("resolution", "caution", f"--steps-per-cycle {numerics.steps_per_cycle} < "
                       f"{MIN_STEPS_PER_CYCLE}: the cycle is under-resolved in time")]
    else:
        steps = []
    if g.incompressible:
        return out + steps
    pr = theory.primary_profile(g.Wo, g.gamma, g.theta, g.vartheta, g.control)
    dP2 = float(np.max(np.abs(np.asarray(pr.dP(np.array([0.0, 1.0])))))) ** 2
    est = -SUPG_K * g.Wo ** 2 / g.gamma * (dy / case.h0) ** 2 * dP2
    out += _term_check("supg", est, theory_P1_max(g), f"the P1 SUPG/PSPG residual without its viscous "
                       f"term shifts <P>/beta by ~{est:+.3g} (dy = {dy:.3g} h0, Wo^2/gamma = "
                       f"{g.Wo ** 2 / g.gamma:.3g}; a bound: measured 29-43 % of it)",
                       "a finer --ny-fluid reduces it (it falls as dy^2)")
    return out + steps


def pre_run_checks(case, numerics) -> list:
    """Every check a run can make before its mesh is built: the model's range, the solid's form
    (InputError for a pair it cannot take: Numerics.solid_form_for) and the resolution."""
    form = numerics.solid_form_for(case.nu)
    locking = locking_checks(case.nu, form) if numerics.solid_form == "displacement" else []
    return (model_checks(case.groups, backflow=numerics.backflow, end_bc=numerics.end_bc,
                         solid_form=form) + locking + resolution_checks(case, numerics))


def resolution_warnings(case, numerics) -> list:
    """The messages of pre_run_checks (empty when the setting is in range and resolves the physics)."""
    return [c.message for c in pre_run_checks(case, numerics)]


# --------------------------------------------------------------------------- what a method can honour
SERIAL_LU = ("umfpack", "superlu", "petsc", "default")


def check_run(case, numerics, method: str, ranks: int = 1, resume: bool = False) -> None:
    """Refuse (InputError, before anything is written) a run that `method` cannot honour: a control it
    does not solve, a setting it cannot use (a Numerics field whose Opt.methods leaves it out with
    elsewhere="refuse", at a value other than the default), a setting the chosen options ignore
    (Opt.needs), a time-domain start from a method that cannot solve the case, a resume of a method
    without checkpoints, and what a method cannot do on `ranks` MPI ranks.  The CLI and the Python
    API (alefsi.pipeline.methods.run) refuse the same; the messages name the Numerics fields (the CLI
    names its flags)."""
    try:
        m = registry.spec(method)
    except ValueError as exc:
        raise InputError(str(exc)) from None
    if not m.solves(case.control):
        who = [n for n, s in registry.METHODS.items() if s.solves(case.control)]
        raise InputError(f"control {case.control!r}: method {method!r} solves "
                         f"{' and '.join(m.controls)} control only (methods that solve "
                         f"{case.control} control: {', '.join(who)})")
    if method == "time" and case.control == "flow":
        if numerics.newton != "reuse-lu":
            raise InputError("control 'flow' in the time domain: the inlet pressure is an unknown of "
                             "the kept-LU Newton (newton='reuse-lu'; the fast preset's)")
        if numerics.inlet != "neumann":
            raise InputError("control 'flow' in the time domain takes the inlet traction (inlet="
                             "'neumann'), not a Dirichlet inlet pressure")
    opts, defaults = options(), type(numerics)()
    for name, opt in opts.items():
        value = getattr(numerics, name)
        if method not in opt.methods and opt.elsewhere == "refuse" and value != getattr(defaults, name):
            raise InputError(f"{name} is for method {' or '.join(opt.methods)}: method {method!r} cannot "
                             f"honour it (got {value!r})")
        if method in opt.methods and opt.needs is not None and value != getattr(defaults, name):
            dep, values, instead = opt.needs
            if getattr(numerics, dep) not in values:
                raise InputError(f"{name} is ignored with {dep} {getattr(numerics, dep)!r}: {instead}")
    if numerics.init in registry.METHODS and method in ("time",):
        start = registry.spec(numerics.init)
        if not start.solves(case.control):
            raise InputError(f"init {numerics.init!r}: that method solves {' and '.join(start.controls)}"
                             f" control only, not this case's {case.control} control")
    if resume and not m.resume:
        raise InputError(f"method {method!r} has no time steps to resume (run it again)")
    if ranks > 1:
        if m.parallel == "serial":
            raise InputError(f"method {method!r} is serial: run it without mpirun, or many cases at "
                             f"once with `mpiexec -n N alefsi sweep --engine mpi`")
        if numerics.newton == "reuse-lu" and numerics.lu_method in SERIAL_LU:
            raise InputError(f"lu_method {numerics.lu_method!r} is a serial LU package: under MPI use "
                             f"lu_method='mumps'")
        if numerics.xdmf_phases:
            raise InputError("xdmf_phases (full-field XDMF output) is serial only: drop it under MPI")
        if method == "time" and numerics.mesh_motion == "algebraic":
            raise InputError("mesh_motion 'algebraic' is serial only: use --mesh-motion elastic or "
                             "auto under MPI")
