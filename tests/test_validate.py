"""Resolution warnings are issued before any mesh is built, with the numbers that triggered them."""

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
