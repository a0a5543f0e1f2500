"""Resolution warnings are issued before any mesh is built, with the numbers that triggered them."""

import pytest

from alefsi.case import Case, preset
from alefsi.config.validate import resolution_warnings


def test_presets_on_paper_cases_are_quiet():
    for Wo, g in [(1.0, 0.5), (2.0, 1.0), (3.0, 1.5)]:
        for name in ("coarse", "paper"):
            assert resolution_warnings(Case.paper(Wo, g), preset(name)) == [], (Wo, g, name)
    assert resolution_warnings(Case.paper(2.0, 1.0), preset("quick")) == []
    # quick has 4 fluid rows: 1.9 cells across the Stokes layer at Wo = 3 -> a warning, with numbers
    (msg,) = resolution_warnings(Case.paper(3.0, 1.5), preset("quick"))
    assert "1.9 fluid cells" in msg and "dy = 0.25 h0" in msg


def test_under_resolved_settings_warn_with_numbers():
    msgs = resolution_warnings(Case.paper(10.0, 1.0), preset("quick"))
    assert any("Stokes layer" in m and "0.141 h0" in m for m in msgs)
    msgs = resolution_warnings(Case.paper(2.0, 1.0), preset("quick", nz=8, steps_per_cycle=12))
    assert any("axial pressure length" in m for m in msgs)
    assert any("--steps-per-cycle 12 < 20" in m for m in msgs)
    big = Case.from_dimensionless(2.0, 1.0, beta=0.08)
    assert any("beta = 0.08" in m for m in resolution_warnings(big, preset("quick")))


def test_the_verdict_separates_the_paper_cases_from_a_water_microchannel():
    """Issue 21: the mean pressure of the model's end conditions, in units of beta p_c, scales with
    N = (Wo^2/gamma)|Q0a|^2 (0.07-0.69 for the paper's 12 cases, 22.5 for the water device).  The
    traction end layer's estimate stays below 2.4 % of the theory's max |<P1>| on the paper's cases
    and is 187 % on the device; the backflow term's fires only at (Wo, gamma) = (3, 0.5)."""
    from alefsi.config.validate import dynamic_pressure_numbers, pre_run_checks, verdict
    from theory.params import PhysicalCase
    for Wo in (1.0, 2.0, 3.0):
        for g in (0.5, 0.75, 1.0, 1.5):
            nb = verdict(pre_run_checks(Case.paper(Wo, g), preset("fast", backflow=False)))
            assert not {"end_layer", "backflow", "supg"} & set(nb["codes"]), (Wo, g, nb)
            bf = verdict(pre_run_checks(Case.paper(Wo, g), preset("fast")))
            assert ("backflow" in bf["codes"]) == ((Wo, g) == (3.0, 0.5)), (Wo, g, bf)
    dev = Case.from_physical(PhysicalCase(h0=60e-6, b0=120e-6, l=3e-3, E=1.2e6, nu=0.45,
                                          rho_f=1000.0, mu_f=1e-3, omega=314.159, p0=2000.0))
    n_in, n_out = dynamic_pressure_numbers(dev.groups)
    assert n_in == pytest.approx(22.46, abs=0.01) and n_out == pytest.approx(22.46, abs=0.05)
    v = verdict(pre_run_checks(dev, preset("fast", backflow=False)))
    assert v["verdict"] == "outside" and {"end_layer", "supg"} <= set(v["codes"])
    assert any("--end-bc do-nothing" in c["message"] and "-0.344" in c["message"] for c in v["checks"])
    v = verdict(pre_run_checks(dev, preset("fast")))
    assert any(c["code"] == "backflow" and "-8.09" in c["message"] for c in v["checks"])
    fixed = verdict(pre_run_checks(dev, preset("fast", backflow=False, end_bc="do-nothing", ny_fluid=48)))
    assert fixed["verdict"] == "ok", fixed
