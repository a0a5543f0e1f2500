"""Regression: a new `tiny` run of the paper case (gamma = 1, Wo = 2) against the archived bundle
tests/data/tiny_paper_Wo2_gamma1.zip (written by `alefsi archive` from the same configuration).

Tolerance: the run is deterministic up to round-off and the coupling/Newton tolerances (relative
1e-6 of the fluid-structure residual), which move the reduced outputs by ~1e-6 of their size; 1e-4
absolute (on quantities of size ~0.5-1) leaves room for a different BLAS/LU ordering on another
machine while any change of the model, the forms or the reductions (>= 1e-3 in these fields) fails.
Regenerate the bundle deliberately (and say why in the commit) when the numerics change on purpose.
"""
from pathlib import Path

import numpy as np
import pytest

dolfin = pytest.importorskip("dolfin")

import alefsi  # noqa: E402
from alefsi.case import Case, preset  # noqa: E402
from alefsi.data import archive  # noqa: E402

pytestmark = [pytest.mark.dolfin]
BUNDLE = Path(__file__).parent / "data" / "tiny_paper_Wo2_gamma1.zip"
TOL = 1e-4
# Numerics fields added after the bundle was written, with no effect on this (faithful, BE) run:
# checkpoints only renew kept LU factors (the faithful Newton keeps none), retries act on failures,
# grade_z = grade_y = 0 is the uniform mesh the bundle was made with; the published-pipeline fields
# (issue 11) at their defaults are the behaviour the bundle was made with (extrapolated mesh
# predictor, fixed mesh conditions, interior coupling norm, relative Newton tolerances, dof-wise
# solid target, no published layout; mshr_units only acts on mshr meshes); end_bc "traction" is the
# outlet condition the bundle was made with; stab_steps_per_cycle None is tau_M with the step's own
# dt (as then); harmonics acts on harmonic balance only; solid_form "auto" is the displacement
# solid at the paper's nu = 0.45 (the mixed one only above 0.47); ramp_cycles None is no ramp at the
# paper's beta (a ramp only from rest above beta = 0.05); mesh_motion and coupling_relax "auto" are
# the elastic mesh and the plain coupling at the paper's beta (the algebraic mesh and Aitken
# relaxation only above beta = 0.05).
ADDED_LATER = {"checkpoint_every", "max_retries", "grade_z", "grade_y", "mshr_units", "mesh_bc",
               "mesh_predictor", "coupling_test", "newton_atol_si", "solid_target",
               "write_published_layout", "backflow", "end_bc", "stab_steps_per_cycle", "harmonics",
               "solid_form", "ramp_cycles", "mesh_motion", "coupling_relax",
               # harmonic balance's solver options: they do not touch the time domain's arithmetic
               *(k for k in preset("tiny").as_dict() if k.startswith("hb_"))}


def test_tiny_run_matches_archived_bundle(tmp_path):
    ref = archive.read_bundle(BUNDLE)
    now, then = preset("tiny").as_dict(), ref.meta["numerics"]
    assert set(now) - set(then) <= ADDED_LATER, "new numerics fields: decide if they matter here"
    assert {k: now[k] for k in then} == then, "the tiny preset changed: regenerate"
    alefsi.simulate(Case.paper(2.0, 1.0), preset("tiny"), out=tmp_path / "run", quiet=True)
    new = archive.reduce_run_dir(tmp_path / "run")
    np.testing.assert_allclose(new.Z, ref.Z)
    for key in ("P0", "P1", "UY1", "UZ1", "UY_T0", "UZ_T0"):
        np.testing.assert_allclose(getattr(new, key), getattr(ref, key), rtol=0, atol=TOL, err_msg=key)
