"""Plots (issue 13, item 9): no legend covers data, every reference line is labelled, the pressure
contours are drawn on the fluid only.  Every figure is rendered (no dolfin) from runs faked with
the theory's fields and a synthetic mesh snapshot, and the figures are inspected before they are
closed."""
import matplotlib
import numpy as np
import pytest

import theory
from alefsi import figures
from alefsi.figures import style
from theory.params import paper_physical

matplotlib.use("Agg")
SPC = 20


def _snapshot(l, nz=24, ny=8):
    """A structured triangulation of [0, l] x [0, 2]: fluid below y = 1, solid above."""
    z, y = np.meshgrid(np.linspace(0, l, nz + 1), np.linspace(0, 2, ny + 1))
    xy = np.column_stack([z.ravel(), y.ravel()])
    idx = np.arange((nz + 1) * (ny + 1)).reshape(ny + 1, nz + 1)
    a, b, c, d = idx[:-1, :-1].ravel(), idx[:-1, 1:].ravel(), idx[1:, :-1].ravel(), idx[1:, 1:].ravel()
    tri = np.concatenate([np.column_stack([a, b, d]), np.column_stack([a, d, c])])
    dom = np.where(xy[tri].mean(axis=1)[:, 1] < 1.0, 1, 2)
    fluid = xy[:, 1] <= 1.0 + 1e-12
    zz, yy = xy[:, 0] / l, xy[:, 1]
    return {"coordinates": xy, "triangles": tri, "cell_domain": dom,
            "p": np.where(fluid, 1 - zz, 0.0),                     # 0 in the solid, as the solver pins
            "vz": np.where(fluid, yy * (1 - yy), 0.0), "vy": np.zeros(len(xy)),
            "uz": np.sin(np.pi * zz) * yy, "uy": np.sin(np.pi * zz) * (2 - yy)}


class FakeRuns:
    """What RunCache.get and RunCache.grid return, built from the theory of the paper's
    case (Wo, gamma)."""

    def grid(self, Wos, gammas, **kw):
        return fake_grid(self, Wos, gammas, **kw)

    def get(self, Wo, g):
        pc = paper_physical(Wo, g)
        d = pc.dimensionless()
        Z = np.linspace(0, 1, 101)
        th = theory.for_case(d, Z=Z)
        t = 2 * np.pi / SPC * np.arange(1, SPC + 1)
        e = np.exp(1j * t)[:, None]
        series = {k: np.real(th[f"{k}0a"][None, :] * e) + d.beta * th[f"{k}1"][None, :]
                  for k in ("UY", "UZ")}
        series["P"] = np.real(th["P0a"][None, :] * e) + d.beta * th["P1"][None, :]
        l = pc.l / pc.h0
        return {"Z": Z, "P1_sim": th["P1"], "UY1_sim": th["UY1"], "UZ1_sim": th["UZ1"],
                "series_times": t, "series_P": series["P"], "series_UY": series["UY"],
                "series_UZ": series["UZ"], "numerics": {"steps_per_cycle": SPC},
                "case": {"scaled": {"p0": 1.0, "l": l}, "dimensionless": d.as_dict()},
                "snapshot": _snapshot(l)}


def fake_grid(runs, Wos, gammas, method="perturbation", beta=0.0034, eps=None, profiles=False,
              **overrides):
    """What RunCache.grid returns (sweep rows), the flux and profile from the theory and RMSEs that
    grow with Wo^2/gamma as the FEM's do (and with beta, as harmonic balance's)."""
    rows = []
    Z = np.linspace(0, 1, 101)
    grow = 1.0 + (beta / 0.02) ** 2
    for g in gammas:
        for w in Wos:
            d = paper_physical(w, g).dimensionless()
            th = theory.for_case(d, Z=Z)
            q, top = float(th["Q1"]), float(np.max(th["P1"]))
            rows.append({"Wo": float(w), "gamma": float(g), "beta": float(beta),
                         "Q1_sim": q * grow, "Q1_theory": q, "max_P1_sim": top * grow,
                         "max_P1_theory": top, "rmse_P1": 0.01 * (1 + w * w / g) * grow,
                         "rmse_P0": 0.005 * (1 + w) * grow, "max_deflection_h0": 1.2 * beta * grow})
            if profiles:
                rows[-1].update(Z_profile=Z, P1_profile=np.asarray(th["P1"]))
    return rows


@pytest.fixture(scope="module")
def rendered(tmp_path_factory):
    """Every figure rendered once; {n: figure} captured before save() closes it."""
    out = tmp_path_factory.mktemp("figs")
    kept, close = [], style.plt.close
    style.plt.close = kept.append
    try:
        figs = {}
        for n in sorted(figures.FIGURES):
            mod = figures.module(n)
            mod.render(figures.load_spec(n), FakeRuns() if mod.NEEDS_SIMULATION else None, out)
            figs[n] = kept[-1]
    finally:
        style.plt.close = close
    yield figs
    for f in figs.values():
        close(f)


def _dense(xy, k=8):
    """Points along every segment of a polyline (display coordinates)."""
    if len(xy) < 2:
        return xy
    s = np.linspace(0, 1, k, endpoint=False)[None, :, None]
    seg = xy[:-1, None, :] + s * (xy[1:, None, :] - xy[:-1, None, :])
    return np.concatenate([seg.reshape(-1, 2), xy[-1:]])


def _covered(fig):
    """(legend, axes, line label) for every drawn data point that lies under a legend."""
    fig.canvas.draw()
    r = fig.canvas.get_renderer()
    legends = [a.get_legend() for a in fig.axes if a.get_legend() is not None] + list(fig.legends)
    hits = []
    for leg in legends:
        box = leg.get_window_extent(r)
        for a in fig.axes:
            clip = a.get_window_extent(r)
            for ln in a.get_lines():
                xy = np.asarray(ln.get_xydata(), dtype=float)
                if xy.size == 0:
                    continue
                pts = _dense(ln.get_transform().transform(xy))
                pts = pts[np.isfinite(pts).all(axis=1)]
                vis = (pts[:, 0] >= clip.x0) & (pts[:, 0] <= clip.x1) & (pts[:, 1] >= clip.y0) & \
                      (pts[:, 1] <= clip.y1)
                inside = vis & (pts[:, 0] > box.x0) & (pts[:, 0] < box.x1) & (pts[:, 1] > box.y0) & \
                    (pts[:, 1] < box.y1)
                if np.any(inside):
                    hits.append((a.get_title(), ln.get_label()))
    return hits


def _reference_lines(ax):
    """axhline/axvline lines of ax: (kind, value, label)."""
    out = []
    for ln in ax.get_lines():
        x, y = np.asarray(ln.get_xdata(), float), np.asarray(ln.get_ydata(), float)
        if x.size != 2:
            continue
        if np.allclose(x, [0, 1]) and y[0] == y[1]:
            out.append(("h", y[0], ln.get_label()))
        elif np.allclose(y, [0, 1]) and x[0] == x[1]:
            out.append(("v", x[0], ln.get_label()))
    return out


@pytest.mark.parametrize("n", sorted(figures.FIGURES))
def test_no_legend_covers_data(rendered, n):
    assert _covered(rendered[n]) == []


def test_the_overlap_check_catches_a_legend_on_the_data():
    fig, ax = style.subplots()
    x = np.linspace(0, 1, 50)
    ax[0, 0].plot(x, np.ones_like(x), label="flat")            # data right through the middle
    ax[0, 0].legend(loc="center")
    assert _covered(fig) != []
    style.plt.close(fig)


@pytest.mark.parametrize("n", sorted(figures.FIGURES))
def test_every_reference_line_is_labelled_in_a_legend(rendered, n):
    fig = rendered[n]
    shown = {t.get_text() for a in fig.axes if a.get_legend() for t in a.get_legend().get_texts()}
    for a in fig.axes:
        for kind, value, label in _reference_lines(a):
            if value == 0.0:                                   # a guide at zero, drawn grey
                continue
            assert not label.startswith("_") and label in shown, (n, a.get_title(), kind, value)


def test_fig02_and_fig03_reference_lines_exist(rendered):
    labels = [lab for a in rendered[2].axes for _, _, lab in _reference_lines(a)]
    assert r"$1/\sqrt{\theta}$" in labels and sum("Wo}_c" in s for s in labels) == len(figures.load_spec(2)["theory"]["gammas"])
    labels = [lab for a in rendered[3].axes for _, _, lab in _reference_lines(a)]
    assert any(s.startswith("$1/16$") for s in labels)


def test_pressure_contours_are_drawn_on_the_fluid_only(rendered):
    fig = rendered[6]
    n_drawn = 0
    for a in fig.axes:
        if not a.get_title():                                  # colour bars
            continue
        for coll in a.collections:
            for path in coll.get_paths():
                v = path.vertices
                if v.size:
                    n_drawn += 1
                    assert v[:, 1].max() <= 1.0 + 1e-9 and v[:, 1].min() >= -1e-9, a.get_title()
        assert a.get_ylim() == (0.0, 1.0)
    assert n_drawn > 0
    # the solid figures still show the solid only, the velocity the whole domain
    for a in rendered[10].axes:
        if a.get_title():
            assert a.get_ylim()[0] == 1.0
