"""One look for every figure, and one way to save it (PNG + PDF + CSV of every plotted series).

Legends go outside the axes (`legend_outside`), so they never cover data; every file is written to
a temp file and renamed (alefsi.output.rundir), so a failed save leaves nothing half-written.
"""
from __future__ import annotations

import csv
import io
from pathlib import Path

import matplotlib

matplotlib.use("Agg")
import matplotlib.pyplot as plt  # noqa: E402

from alefsi.output.rundir import write_bytes_atomic  # noqa: E402

RC = {
    "figure.dpi": 110, "savefig.dpi": 200, "font.size": 9, "axes.labelsize": 10, "axes.titlesize": 10,
    "legend.fontsize": 7.5, "legend.frameon": False, "lines.linewidth": 1.4, "lines.markersize": 4,
    "axes.grid": False,
}
COLORS = plt.rcParams["axes.prop_cycle"].by_key()["color"]


def subplots(nrows=1, ncols=1, width=3.3, height=2.7, **kw):
    with plt.rc_context(RC):
        fig, axes = plt.subplots(nrows, ncols, figsize=(width * ncols, height * nrows), squeeze=False,
                                 layout="constrained", **kw)
    for ax in axes.flat:
        ax.tick_params(direction="in", top=True, right=True)
    return fig, axes


class SeriesLog:
    """Collects every plotted series so that the CSV holds exactly what the figure shows."""

    def __init__(self):
        self.rows = []

    def add(self, panel: str, label: str, x, y, kind: str = "theory"):
        for a, b in zip(x, y):
            self.rows.append((panel, label, kind, float(a), float(b)))

    def write(self, path: Path):
        buf = io.StringIO(newline="")
        w = csv.writer(buf)
        w.writerow(["panel", "series", "kind", "x", "y"])
        for r in self.rows:
            w.writerow([r[0], r[1], r[2], f"{r[3]:.10g}", f"{r[4]:.10g}"])
        write_bytes_atomic(path, buf.getvalue().encode())


def legend_outside(ax, **kw):
    """The legend of `ax` to the right of it, off the data (the constrained layout makes room)."""
    opts = {"loc": "upper left", "bbox_to_anchor": (1.02, 1.0), "borderaxespad": 0.0}
    opts.update(kw)
    return ax.legend(**opts)


def save_figure(fig, path) -> Path:
    """fig as one file (format from the suffix), atomically."""
    path = Path(path)
    buf = io.BytesIO()
    with plt.rc_context(RC):
        fig.savefig(buf, format=path.suffix.lstrip(".") or "png")
    write_bytes_atomic(path, buf.getvalue())
    plt.close(fig)
    return path


def save(fig, out_dir, name: str, log: SeriesLog) -> list:
    out = Path(out_dir)
    out.mkdir(parents=True, exist_ok=True)
    files = []
    for ext in ("png", "pdf"):
        p = out / f"{name}.{ext}"
        buf = io.BytesIO()
        with plt.rc_context(RC):
            fig.savefig(buf, format=ext)
        write_bytes_atomic(p, buf.getvalue())
        files.append(p)
    p = out / f"{name}.csv"
    log.write(p)
    files.append(p)
    plt.close(fig)
    return files
