"""The named numerics presets: the published scripts' settings, the paper's text, the fast path and
the small ones of tests and smoke runs.  `preset(name, **overrides)`."""
from __future__ import annotations

from dataclasses import replace

from alefsi.errors import InputError

from .numerics import Numerics

__all__ = ["PRESETS", "preset"]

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

# A device given in SI units (the CLI's default for one, issue 25): the fast path with the
# model's ends, so that no numerical term carries the answer: no outlet backflow stabilisation
# (on the glycerol-PDMS device of docs/validity.md it carried 59 % of <q>: 1.153 instead of the
# theory's 0.4774 uL/min per mm) and the do-nothing end condition (developed flow satisfies it;
# the traction condition's end layer shifts <P>/beta by -0.0153 N).  The time domain runs stably
# without the backflow term at the measured devices (docs/validity.md); --backflow puts it back.
PRESETS["device"] = replace(PRESETS["fast"], backflow=False, end_bc="do-nothing")


def preset(name: str, **overrides) -> Numerics:
    """A named Numerics preset, optionally with fields replaced."""
    if name not in PRESETS:
        raise InputError(f"preset must be one of {sorted(PRESETS)} (got {name!r})")
    return replace(PRESETS[name], **overrides)
