"""Case/Numerics/reductions/CLI of the simulation half (no dolfin needed)."""
import subprocess
import sys

import numpy as np
import pytest

from alefsi.case import Case, Numerics, preset
from alefsi.config.case import PAPER_RHO_S_SCALED
from alefsi.output.results import cycle_mean, first_harmonic
from theory.params import paper_physical


def test_paper_case_reproduces_published_groups():
    pc = paper_physical(2.0, 1.0)
    c = Case.paper(2.0, 1.0)
    d = pc.dimensionless()
    for name in ("Wo", "gamma", "beta", "nu", "eps_f", "eps_s", "theta", "vartheta"):
        assert getattr(c.groups, name) == pytest.approx(getattr(d, name), rel=1e-12)
    # scaled units: h0 = mu_f = omega = 1
    assert c.rho_f == pytest.approx(pc.rho_f * pc.h0 ** 2 * pc.omega / pc.mu_f)
    assert c.p0 == pytest.approx(7584.3 / (0.12 * 17951.94))
    assert c.mu_s == pytest.approx(0.59e6 / 2.9 / (0.12 * 17951.94))
    assert c.length == pytest.approx(1.4504e-3 / 45e-6)
    assert c.rho_s == pytest.approx(PAPER_RHO_S_SCALED)


def test_from_dimensionless_roundtrip():
    c = Case.from_dimensionless(1.5, 0.7, beta=0.002, nu=0.4, eps_f=0.05, eps_s=0.04)
    g = c.groups
    assert (g.Wo, g.gamma, g.beta, g.nu, g.eps_f, g.eps_s) == pytest.approx((1.5, 0.7, 0.002, 0.4, 0.05, 0.04))
    # independent check of G: C_W = (1-2nu)/(2(1-nu)) b0/G = gamma eps_f^2 h0 (scaled units)
    C_W = (1 - 0.8) / (2 * 0.6) * c.b0 / c.mu_s
    assert C_W == pytest.approx(0.7 * 0.05 ** 2)
    assert c.p0 == pytest.approx(0.002 / C_W)


@pytest.mark.parametrize("kw", [dict(mesh="gmsh"), dict(steps_per_cycle=2), dict(cycles=0),
                                dict(inlet="velocity"), dict(solid="mooney"), dict(stop_tol=-1.0),
                                dict(xdmf_phases=(7.0,)), dict(nz=3.5)])
def test_numerics_validation(kw):
    with pytest.raises(ValueError):
        Numerics(**kw)


def test_preset_unknown():
    with pytest.raises(ValueError, match="preset"):
        preset("bogus")
    assert preset("paper").steps_per_cycle == 350 and preset("paper").cycles == 7


def test_case_rejects_bad_inputs():
    with pytest.raises(ValueError):
        Case.from_dimensionless(-1.0, 1.0)
    with pytest.raises(ValueError):
        Case.from_dimensionless(1.0, 1.0, nu=0.5)


def test_cycle_reductions_on_synthetic_series():
    spc, ncyc = 40, 3
    t = 2 * np.pi / spc * np.arange(1, spc * ncyc + 1)
    A = np.array([0.3 - 0.2j, 1.0 + 0.5j])
    s = 0.25 + np.real(A[None, :] * np.exp(1j * t)[:, None]) + 0.1 * np.cos(2 * t)[:, None]
    assert np.allclose(cycle_mean(s, spc), 0.25)
    assert np.allclose(first_harmonic(s, t, spc), A)


def test_cli_usage_error_without_dolfin(tmp_path):
    code = ("import sys; from alefsi.cli import main; "
            f"rc = main(['simulate', '--Wo', '2', '--gamma', '1', '--preset', 'bogus', '--out', r'{tmp_path}']); "
            "assert 'dolfin' not in sys.modules; sys.exit(rc)")
    r = subprocess.run([sys.executable, "-c", code], capture_output=True, text=True)
    assert r.returncode == 2, r.stderr
    assert "--preset" in r.stderr
