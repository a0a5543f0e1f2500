"""`--preset paper` is the published pipeline (issue 11): its settings, its mesh, its files.

The numbers these tests expect come from the published scripts (src/FSIGm*.py of the paper's public
repository), read and run outside this repository: the settings table below, the mesh size of the
published mesh construction at mshr resolution 200 (15,140 cells, 7,872 vertices, counted on the mesh
the published script builds), the file layout and the time convention (file c holds t = (c+1) Dt).
The side-by-side equivalence with the published script itself is a benchmark (bench/published.py,
docs/published-pipeline.md): it needs the published script, which this repository does not contain.
"""
import json

import numpy as np
import pytest

dolfin = pytest.importorskip("dolfin")

import alefsi  # noqa: E402
from alefsi.case import Case, preset  # noqa: E402

pytestmark = pytest.mark.dolfin
CASE = Case.paper(2.0, 1.0)
TINY = {"resolution": 30, "steps_per_cycle": 24, "cycles": 2}

# the published scripts' settings (REL_TOL_FSM, REL_TOL_FS/M, MAX_ITERS_*, Cinv, Dt, 2450 steps, ...)
PUBLISHED = {"mesh": "mshr", "resolution": 700, "mshr_units": "si", "scheme": "be",
             "steps_per_cycle": 350, "cycles": 7, "stop_tol": None, "solid": "svk",
             "inlet": "dirichlet-p", "C_I": 1.0, "quadrature_degree": 2, "coupling_rtol": 1e-5,
             "coupling_max_iter": 100, "newton_rtol": 1e-6, "newton_max_iter": 100,
             "newton_atol_si": 1e-10, "coupling_test": "published", "mesh_bc": "slip",
             "mesh_predictor": "none", "init": "rest", "write_published_layout": True}


def test_paper_preset_has_the_published_settings():
    num = preset("paper")
    for k, v in PUBLISHED.items():
        assert getattr(num, k) == v, k
    text = preset("paper-text")
    assert (text.solid, text.inlet, text.C_I, text.coupling_rtol) == ("neohookean", "neumann", 36.0, 1e-6)


def test_mshr_in_metres_reproduces_the_published_mesh():
    from alefsi.fem.mesh import build_mesh
    cm = build_mesh(CASE, preset("paper", resolution=200))
    assert (cm.mesh.num_cells(), cm.mesh.num_vertices()) == (15140, 7872)
    scaled = build_mesh(CASE, preset("paper", resolution=200, mshr_units="scaled"))
    assert scaled.mesh.num_cells() != 15140            # mshr is not scale-invariant


@pytest.fixture(scope="module")
def tiny_run(tmp_path_factory):
    out = tmp_path_factory.mktemp("paper") / "run"
    res = alefsi.simulate(CASE, preset("paper", **TINY), out=out, quiet=True, compare=False)
    return out, res


def test_published_layout_files_and_time_convention(tiny_run):
    out, res = tiny_run
    d = out / "FSIGm1pt0Wo2"
    spc, N = TINY["steps_per_cycle"], TINY["steps_per_cycle"] * TINY["cycles"]
    counts = sorted(int(f.stem[5:]) for f in d.glob("pmean*.csv"))
    assert counts == list(range(N - spc - 1, N))       # steps N - spc .. N, one cycle with both ends
    shapes = {"pmean": (500,), "dispdata": (500, 2), "qin": (4,), "vDataIn": (351, 2),
              "vDataMid": (351, 2), "vDataOut": (351, 2)}
    for name, shape in shapes.items():
        assert len(list(d.glob(f"{name}*.csv"))) == spc + 1, name
        assert np.loadtxt(d / f"{name}{N - 1:06d}.csv", delimiter=",").shape == shape, name
    p0 = CASE.physical.p0
    # file c holds t = (c+1) dt; the inlet pressure is Dirichlet: p_in = p0 cos t at z = 0
    for c in (N - spc - 1, N - spc // 2 - 1):
        p_inlet = np.loadtxt(d / f"pmean{c:06d}.csv", delimiter=",")[0]
        assert p_inlet == pytest.approx(p0 * np.cos((c + 1) * 2 * np.pi / spc), rel=1e-9, abs=1e-9 * p0)
    # the outlet flux of qin (reference normal) is our Q_out series in SI units
    pc = CASE.physical
    q_si = pc.p0 * pc.h0 ** 3 / (pc.l * pc.mu_f)
    q_out = np.loadtxt(d / f"qin{N - 1:06d}.csv", delimiter=",")[2]
    assert q_out == pytest.approx(res.Q_out[-1] * q_si, rel=1e-6)
    meta = json.loads((d / "alefsi_layout.json").read_text())
    assert meta["units_assumed"] is False and meta["units_SI"]["length_m"] == pc.h0


def test_projection_of_the_solid_target_changes_nothing():
    """The published scripts pass u_s to the mesh problem by an L2 projection onto the P1 space it
    already lies in: identical up to the projection's round-off (measured 1e-10 at resolution 200)."""
    base = preset("paper", **{**TINY, "cycles": 1}, write_published_layout=False)
    a = alefsi.simulate(CASE, base, quiet=True, compare=False)
    b = alefsi.simulate(CASE, base.with_(solid_target="project"), quiet=True, compare=False)
    assert np.abs(a.P - b.P).max() < 1e-9 and np.abs(a.UY - b.UY).max() < 1e-8
    assert a.summary["iterations"] == b.summary["iterations"]


def test_slip_mesh_conditions_and_the_published_coupling_norm():
    from alefsi.fem.mesh import Ids
    from alefsi.timedomain.solver import FSISolver
    num = preset("paper", **TINY)
    s = FSISolver(CASE, num)
    s.apply_initial_conditions()
    for n in (1, 2, 3):
        s.step(n, n * num.dt)
    u = s.uhat.vector().get_local()

    def dofs(sub, facet_id):
        bc = dolfin.DirichletBC(sub, dolfin.Constant(0.0), s.cm.facets, facet_id)
        return np.array(list(bc.get_boundary_values()), dtype=int)
    z_in, y_in = dofs(s.Vm.sub(0), Ids.INLET), dofs(s.Vm.sub(1), Ids.INLET)
    z_bot, y_bot = dofs(s.Vm.sub(0), Ids.BOTTOM), dofs(s.Vm.sub(1), Ids.BOTTOM)
    assert np.all(u[z_in] == 0) and np.all(u[y_bot] == 0)          # the normal components
    assert np.abs(u[y_in]).max() > 0 and np.abs(u[z_bot]).max() > 0  # slide along the boundary
    # the published norm: Dirichlet rows hold x - g, pressure rows weighted 1/h0[m] (Pa vs N/m)
    r_free = s.fs_newton.residual()
    x = s.vp.vector()
    inlet = dolfin.DirichletBC(s.W.sub(1), dolfin.Constant(0.0), s.cm.facets, Ids.INLET)
    rows = np.array(list(inlet.get_boundary_values()), dtype=int)
    s.p_in.assign(0.7 * CASE.p0)
    mismatch = x.get_local()[rows] - 0.7 * CASE.p0
    expect = np.hypot(r_free, np.linalg.norm(mismatch) / CASE.physical.h0)
    assert s.coupling_norm() == pytest.approx(expect, rel=1e-10)
    assert s.fs_newton.atol == pytest.approx(1e-10 / (CASE.physical.mu_f * CASE.physical.omega
                                                       * CASE.physical.h0), rel=1e-12)
    assert s.mesh_newton.atol == pytest.approx(1e-10 / CASE.physical.h0, rel=1e-12)


def test_our_published_layout_reads_back_as_our_run(tiny_run):
    """`alefsi compare` reads our published-layout files like the published data set: its cycle
    (the first spc of the spc + 1 files, as the published plotting script: steps N - spc .. N - 1)
    reduced from the files agrees with the same steps of our own series (500 stations and plain
    means over 500 heights vs 201 stations and exact height averages)."""
    from alefsi.data import archive
    from alefsi.output.results import first_harmonic
    out, res = tiny_run
    spc = TINY["steps_per_cycle"]
    red = archive.reduce_published(out / "FSIGm1pt0Wo2", CASE.physical, steps_per_cycle=spc)
    cyc = slice(res.P.shape[0] - spc - 1, res.P.shape[0] - 1)
    P1 = res.P[cyc].mean(axis=0) / CASE.beta
    P0 = first_harmonic(res.P[cyc], res.times[cyc], spc)
    on = lambda y: np.interp(res.Z, red.Z, y)
    assert np.abs(on(red.P0.real) + 1j * on(red.P0.imag) - P0).max() < 1e-3
    assert np.abs(on(red.P1) - P1).max() < 0.01 * np.abs(P1).max()
