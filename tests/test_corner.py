"""The interface's stretch next to the clamped ends (issue 26; alefsi.fem.health.corner_stretch):
the measure, the crease check of the verdict, Fig. 15's table and grids, and the two places a
state is measured (a time-domain uhat, a monolithic dof vector) agreeing on one field."""
from types import SimpleNamespace

import numpy as np
import pytest

from alefsi.case import Case
from alefsi.config.validate import CORNER_SPAN, CREASE_STRETCH
from alefsi.data.amplitude import amplitude_table, markdown
from alefsi.fem.health import corner_stretch
from alefsi.figures import fig15, load_spec
from alefsi.output.validity import result_checks


def test_the_stretch_of_known_fields():
    """At rest 1; u_z = -c z (a uniform axial compression) gives 1 - c at both ends; a compression
    only near the outlet is found there; the vertices' order does not matter; the interpolation is
    linear between vertices (the first at 0.2 h0 carrying -0.1 h0: -0.05 h0 at 0.1 h0, stretch 0.5)."""
    h0, length = 1.0, 10.0
    z = np.linspace(0.0, length, 201)
    assert corner_stretch(z, 0 * z, h0, length) == (1.0, "inlet")
    s, _ = corner_stretch(z, -0.3 * z, h0, length)
    assert s == pytest.approx(0.7, abs=1e-12)
    u = np.where(z > length - 0.5, 0.4 * (length - z), 0.2)    # moved toward the clamped outlet
    s, end = corner_stretch(z, u, h0, length)
    assert end == "outlet" and s == pytest.approx(0.6, abs=1e-12)
    perm = np.random.default_rng(1).permutation(z.size)
    assert corner_stretch(z[perm], u[perm], h0, length) == (s, end)
    zc = np.array([0.0, 0.2, 5.0, 10.0])                    # one vertex beyond the span
    s, _ = corner_stretch(zc, np.array([0.0, -0.1, -0.1, -0.1]), h0, length)
    assert s == pytest.approx((CORNER_SPAN - 0.05) / CORNER_SPAN)


def _checks(corner):
    case = Case.from_dimensionless(2.0, 1.0, beta=0.2)
    result = SimpleNamespace(steps_per_cycle=4, Q_in=np.full(4, 0.1 * case.beta),
                             Q_out=np.full(4, 0.1 * case.beta))
    return result_checks("harmonic-balance", case, result, {}, None, corner)


def test_a_compressed_corner_is_a_caution_naming_the_end_and_the_stretch():
    got = _checks((0.42, "inlet"))
    assert [(c.code, c.severity) for c in got] == [("crease", "caution")]
    assert "inlet corner" in got[0].message and "0.42" in got[0].message
    assert _checks((CREASE_STRETCH + 0.01, "inlet")) == []
    assert _checks((None, None)) == [] and _checks(None) == []


def test_the_amplitude_table_says_the_stretch_where_it_converged():
    rows = [{"Wo": 2.0, "gamma": 1.0, "beta": b, "rmse_P1": e, "max_deflection_h0": d,
             "corner_stretch": c}
            for b, e, d, c in ((0.001, 0.01, 0.0013, 0.999), (0.1, 0.011, 0.13, 0.86),
                               (0.25, 0.012, 0.34, 0.395), (0.3, float("nan"), float("nan"),
                                                           float("nan")))]
    t = amplitude_table(rows)
    assert t[0]["beta_ok"] == 0.25 and t[0]["stretch_ok"] == pytest.approx(0.395)
    text = markdown(t)
    assert "| 0.25 (0.34; 0.395) |" in text and "corner stretch" in text
    # rows without the column (the perturbation method, older folders): the deflection alone
    for r in rows:
        r.pop("corner_stretch")
    assert "| 0.25 (0.34) |" in markdown(amplitude_table(rows))


def test_fig15_grids_carry_its_numerics_and_reach_beta_025():
    spec = load_spec(15)
    g = fig15.grids(spec)
    assert max(x["beta"] for x in g) == 0.25
    assert all(x["grade_z"] == spec["amplitude"]["numerics"]["grade_z"] for x in g)


@pytest.mark.dolfin
def test_the_time_domain_and_the_monolithic_layout_measure_one_field_alike():
    """One field, u_z = -0.3 z (1 - z/l) + a random part on the interior, written into a
    time-domain mesh displacement and into a monolithic dof vector: the same stretch (both read
    only the interface vertices), and for the interior part alone 1."""
    pytest.importorskip("dolfin")
    import dolfin

    from alefsi.case import preset
    from alefsi.fem.health import MeshHealth
    from alefsi.fem.monolithic import MonolithicProblem
    from alefsi.fem.parallel import Par
    case, num = Case.from_dimensionless(2.0, 1.0, beta=0.2), preset("tiny")
    pb = MonolithicProblem(case, num)
    cm = pb.cm
    Vm = dolfin.VectorFunctionSpace(cm.mesh, "CG", 1)
    y = cm.mesh.coordinates()
    on = np.abs(y[:, 1] - case.h0) < 1e-9 * case.h0
    rng = np.random.default_rng(3)
    u = np.zeros_like(y)
    u[:, 0] = np.where(on, -0.3 * y[:, 0] * (1 - y[:, 0] / cm.length), 0.05 * rng.standard_normal(len(y)))
    f = dolfin.Function(Vm)
    v2d = dolfin.vertex_to_dof_map(Vm).reshape(-1, 2)
    vec = np.zeros(Vm.dim())
    vec[v2d] = u
    f.vector().set_local(vec)
    td = MeshHealth(cm, Vm, Par(cm.mesh.mpi_comm())).corner_stretch(f, case.h0, cm.length)
    x = np.zeros(pb.M.dim())
    for c in (0, 1):
        x[np.asarray(pb.layout.uhat.sub(c).dofmap().entity_dofs(cm.mesh, 0))] = u[:, c]
    mono = pb.corner_stretch(x)
    assert td[1] == mono[1] and td[0] == pytest.approx(mono[0], rel=1e-12)
    assert 0.5 < td[0] < 1.0
    u[on, 0] = 0.0
    vec[v2d] = u
    f.vector().set_local(vec)
    assert MeshHealth(cm, Vm, Par(cm.mesh.mpi_comm())).corner_stretch(f, case.h0, cm.length)[0] == 1.0


def test_one_column_per_grid_beta_when_rows_differ_in_the_last_bits():
    rows = [{"Wo": w, "gamma": 1.0, "beta": b * (1 + 1e-15 * (w - 1)), "rmse_P1": 0.01}
            for w in (1.0, 2.0) for b in (0.001, 0.1)]
    text = markdown(amplitude_table(rows))
    assert text.count("beta=0.001 ") == 1 and text.count("beta=0.1 ") == 1


def test_a_failed_harmonic_balance_names_a_compressed_corner_within_800_characters(tmp_path):
    """The failure's message (alefsi.harmonic.run._failed) says the stretch of the state reached
    when it is below the crease stretch, and stays within SHORT characters with a long reason."""
    pytest.importorskip("dolfin")
    from alefsi.case import preset
    from alefsi.harmonic.balance import HarmonicBalanceError
    from alefsi.harmonic.run import SHORT, _failed
    notes = []
    writer = SimpleNamespace(note=notes.append, path=tmp_path, out=tmp_path, staged=False)
    case, num = Case.from_dimensionless(2.0, 1.0, beta=0.5), preset("fast")
    for corner, said in (((0.31, "inlet"), True), ((0.9, "inlet"), False), (None, False)):
        exc = HarmonicBalanceError("continuation reached beta = 0.25 (0.5 of beta = 0.5); " + "x" * 900,
                                   [1.0, 0.5], {"K": 4})
        _failed(exc, case, num, writer, tmp_path / "periodic_state.npz", corner)
        msg = "alefsi: simulation failed: " + str(exc)
        assert len(msg) <= SHORT and "beta = 0.5" in msg
        assert ("clamped inlet corner to 0.31 of its length" in msg) == said
