"""The opening of the fluid's corners at the clamped ends (issue 26; alefsi.fem.health.
corner_opening): the measure, Fig. 15's table and grids, a failure's message, a sweep folder
without the column, and the two places a state is measured (a time-domain uhat, a monolithic dof
vector) agreeing on one field."""
from types import SimpleNamespace

import numpy as np
import pytest

from alefsi.case import Case
from alefsi.config.validate import CORNER_SPAN
from alefsi.data.amplitude import amplitude_table, markdown
from alefsi.fem.health import corner_opening
from alefsi.figures import fig15, load_spec


def test_the_opening_of_known_fields():
    """At rest 1; u_z = -0.3 z moves the point 0.1 h0 from the inlet plane to 0.07 h0 of it: 0.7; a
    field moving points toward the outlet plane near it is found there; the vertices' order does
    not matter; u_z is linear between vertices (the first at 0.2 h0 carrying -0.1 h0: -0.05 h0 at
    0.1 h0, an opening of 0.5)."""
    h0, length = 1.0, 10.0
    z = np.linspace(0.0, length, 201)
    assert corner_opening(z, 0 * z, h0, length) == (1.0, "inlet")
    s, end = corner_opening(z, -0.3 * z, h0, length)
    assert end == "inlet" and s == pytest.approx(0.7, abs=1e-12)
    u = np.where(z > length - 0.5, 0.4 * (length - z), 0.2)    # moved toward the clamped outlet
    s, end = corner_opening(z, u, h0, length)
    assert end == "outlet" and s == pytest.approx(0.6, abs=1e-12)
    perm = np.random.default_rng(1).permutation(z.size)
    assert corner_opening(z[perm], u[perm], h0, length) == (s, end)
    zc = np.array([0.0, 0.2, 5.0, 10.0])                    # one vertex beyond the span
    s, _ = corner_opening(zc, np.array([0.0, -0.1, -0.1, -0.1]), h0, length)
    assert s == pytest.approx((CORNER_SPAN - 0.05) / CORNER_SPAN)


def test_the_amplitude_table_says_the_opening_where_it_converged():
    rows = [{"Wo": 2.0, "gamma": 1.0, "beta": b, "rmse_P1": e, "max_deflection_h0": d,
             "corner_opening": c}
            for b, e, d, c in ((0.001, 0.01, 0.0013, 0.999), (0.1, 0.011, 0.13, 0.86),
                               (0.25, 0.012, 0.34, 0.395), (0.3, float("nan"), float("nan"),
                                                           float("nan")))]
    t = amplitude_table(rows)
    assert t[0]["beta_ok"] == 0.25 and t[0]["opening_ok"] == pytest.approx(0.395)
    text = markdown(t)
    assert "| 0.25 (0.34; 0.395) |" in text and "corner opening" in text
    # rows without the column (the perturbation method, older folders): the deflection alone
    for r in rows:
        r.pop("corner_opening")
    assert "| 0.25 (0.34) |" in markdown(amplitude_table(rows))


def test_fig15_grids_carry_its_numerics_and_reach_beta_025():
    spec = load_spec(15)
    g = fig15.grids(spec)
    assert max(x["beta"] for x in g) == 0.25
    assert all(x["grade_z"] == spec["amplitude"]["numerics"]["grade_z"] for x in g)


@pytest.mark.dolfin
def test_the_time_domain_and_the_monolithic_layout_measure_one_field_alike():
    """One field, u_z = -0.3 z (1 - z/l) + a random part on the interior, written into a
    time-domain mesh displacement (the quasi-direct layout's Sampler) and into a monolithic dof
    vector: the same opening (both sample only the interface), equal to the interpolation between
    the interface vertices (alefsi.fem.health.corner_opening), and for the interior part alone 1."""
    pytest.importorskip("dolfin")
    import dolfin

    from alefsi.case import preset
    from alefsi.fem.monolithic import MonolithicProblem
    case, num = Case.from_dimensionless(2.0, 1.0, beta=0.2), preset("tiny")
    pb = MonolithicProblem(case, num)
    cm = pb.cm
    _, Vm, layout = pb.channel.quasi_direct()
    smp = pb.channel.sampler(layout, num.n_stations)
    y = cm.mesh.coordinates()
    on = np.abs(y[:, 1] - case.h0) < 1e-9 * case.h0
    rng = np.random.default_rng(3)
    u = np.zeros_like(y)
    u[:, 0] = np.where(on, -0.3 * y[:, 0] * (1 - y[:, 0] / cm.length), 0.05 * rng.standard_normal(len(y)))
    v2d = dolfin.vertex_to_dof_map(Vm).reshape(-1, 2)
    vec = np.zeros(Vm.dim())
    vec[v2d] = u
    td = smp.corner_opening(vec)
    x = np.zeros(pb.M.dim())
    for c in (0, 1):
        x[np.asarray(pb.layout.uhat.sub(c).dofmap().entity_dofs(cm.mesh, 0))] = u[:, c]
    mono = pb.corner_opening(x)
    assert td[1] == mono[1] and td[0] == pytest.approx(mono[0], rel=1e-12)
    ref = corner_opening(y[on, 0], u[on, 0], case.h0, cm.length)
    assert td[1] == ref[1] and td[0] == pytest.approx(ref[0], rel=1e-12)
    assert 0.5 < td[0] < 1.0
    u[on, 0] = 0.0
    vec[v2d] = u
    assert smp.corner_opening(vec)[0] == 1.0


def test_one_column_per_grid_beta_when_rows_differ_in_the_last_bits():
    rows = [{"Wo": w, "gamma": 1.0, "beta": b * (1 + 1e-15 * (w - 1)), "rmse_P1": 0.01}
            for w in (1.0, 2.0) for b in (0.001, 0.1)]
    text = markdown(amplitude_table(rows))
    assert text.count("beta=0.001 ") == 1 and text.count("beta=0.1 ") == 1


def test_a_failed_harmonic_balance_names_a_nearly_shut_corner_within_800_characters(tmp_path):
    """The failure's message (alefsi.harmonic.run._failed) says the corner's opening in the state
    reached when it is below CORNER_NEAR_CLOSED, and stays within SHORT characters with a long
    reason and a long run folder (its path said once)."""
    pytest.importorskip("dolfin")
    from alefsi.case import preset
    from alefsi.config.validate import CORNER_NEAR_CLOSED
    from alefsi.harmonic.balance import HarmonicBalanceError
    from alefsi.harmonic.run import SHORT, _failed
    run = tmp_path / ("a-long-folder-name-" * 10)
    notes = []
    writer = SimpleNamespace(note=notes.append, path=run, out=run, staged=False)
    case, num = Case.from_dimensionless(2.0, 1.0, beta=0.5), preset("fast")
    for corner, said in (((0.31, "inlet"), True), ((CORNER_NEAR_CLOSED + 0.1, "inlet"), False),
                         (None, False)):
        exc = HarmonicBalanceError("continuation reached beta = 0.25 (0.5 of beta = 0.5); " + "x" * 900,
                                   [1.0, 0.5], {"K": 4})
        _failed(exc, case, num, writer, run / "periodic_state.npz", corner)
        msg = "alefsi: simulation failed: " + str(exc)
        assert len(msg) <= SHORT and "beta = 0.5" in msg and str(run / "periodic_state.npz") in msg
        assert ("inlet corner is 0.31 open" in msg) == said


@pytest.mark.dolfin
def test_a_sweep_folder_without_the_corner_column_is_read_whole(tmp_path):
    """A folder written before corner_opening existed (its rows npz without that column) keeps its
    rows (NaN there) instead of being computed again; a missing max_deflection_h0 still is."""
    pytest.importorskip("dolfin")
    from alefsi.case import preset
    from alefsi.pipeline import sweep as sweeps
    out = tmp_path / "sw"
    sweeps.sweep([1.0], [1.0], numerics=preset("tiny"), log=lambda m: None, out=out)
    path = out / sweeps.SWEEP_ROWS
    with np.load(path, allow_pickle=False) as z:
        data = {k: z[k] for k in z.files}
    cols = [str(c) for c in data["columns"]]
    for drop, kept in (("corner_opening", 1), ("max_deflection_h0", 0)):
        keep = [i for i, c in enumerate(cols) if c != drop]
        np.savez(path, **{**data, "columns": np.array([cols[i] for i in keep]),
                          "values": data["values"][:, keep]})
        rows = sweeps.read_rows(out, sweeps._grid([1.0], [1.0]))
        assert len(rows) == kept
        if kept:
            assert np.isnan(rows[0]["corner_opening"]) and rows[0]["rmse_P1"] > 0


def test_a_resumed_run_keeps_the_corner_minimum_of_its_checkpoint():
    """Bookkeeping's info (what checkpoint.npz stores) carries the corner's smallest opening and its
    end; from_info restores them, and an older checkpoint without them starts from none (inf)."""
    pytest.importorskip("dolfin")
    from alefsi.timedomain.loop import Bookkeeping
    book = Bookkeeping(corner_opening=0.42, corner_end="outlet")
    info = book.info(1.0, {}, 1)
    back = Bookkeeping.from_info(info, 10)
    assert (back.corner_opening, back.corner_end) == (0.42, "outlet")
    old = {k: v for k, v in info.items() if not k.startswith("corner_")}
    assert Bookkeeping.from_info(old, 10).corner_opening == float("inf")
