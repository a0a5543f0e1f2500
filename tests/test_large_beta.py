"""The time domain at large beta (issue 26 item 2): a start from rest without a load jump, and a
round-off floor measured where Newton reaches round-off instead of a fixed limit.  Tiny meshes."""
import math

import numpy as np
import pytest

pytest.importorskip("dolfin")

import alefsi  # noqa: E402
from alefsi.case import Case, preset  # noqa: E402
from alefsi.timedomain.solver import PROBE_SMALL_LOAD, FSISolver  # noqa: E402

pytestmark = pytest.mark.dolfin


@pytest.mark.parametrize("beta, probe_load", [(0.0034, 1.0), (0.3, PROBE_SMALL_LOAD)])
def test_the_roundoff_floor_is_a_roundoff_level(beta, probe_load):
    """At the paper's beta 3 Newton iterations at the full load reach round-off (that level is the
    floor, as before); at beta = 0.3 they do not (the full-load residual after 3 iterations is far
    above round-off: with it as the floor every step would stop unconverged), and the floor is the
    linear regime's level scaled by the load: round-off, ~1e-11 of the load."""
    s = FSISolver(Case.from_dimensionless(2.0, 1.0, beta=beta), preset("tiny"))
    assert s.probe_load == probe_load
    assert s.r_floor < 1e-10 * s.r_scale
    if probe_load != 1.0:
        assert s._probe(1.0) > 100 * s.r_floor        # what the fixed limit accepted before


def test_a_start_from_rest_at_large_beta_ramps_the_inlet_amplitude(tmp_path):
    """beta > 0.05 from rest: p_in = r(t) p0 cos t over the first cycle, r = (1 - cos(t/2))/2, then
    p0 cos t (series.npz: P_in = p_in/p0 of every step); at the paper's beta, and with
    ramp_cycles = 0, no ramp."""
    num = preset("tiny", cycles=2, steps_per_cycle=24)
    t = num.dt * np.arange(1, 49)
    r = np.where(t < 2 * math.pi, 0.5 * (1 - np.cos(t / 2)), 1.0)
    big = Case.from_dimensionless(2.0, 1.0, beta=0.1)
    for k, (case, n, want) in enumerate(((big, num, r * np.cos(t)),
                                         (Case.paper(2.0, 1.0), num, np.cos(t)),
                                         (big, num.with_(ramp_cycles=0.0), np.cos(t)))):
        alefsi.simulate(case, n, quiet=True, compare=False, out=tmp_path / str(k))
        with np.load(tmp_path / str(k) / "series.npz") as z:
            assert np.allclose(z["P_in"], want, atol=1e-13), k
