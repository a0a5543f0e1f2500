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


# no creation date in a PDF: the same figure drawn twice is the same file (a resumed sweep's map
# equals an uninterrupted one's); PNG's metadata holds no date
_METADATA = {"pdf": {"CreationDate": None}}


def savefig_atomic(fig, path) -> Path:
    """fig as one file (format from the suffix): drawn into memory, then written to a temp file in
    the same folder and renamed (alefsi.output.rundir.write_bytes_atomic), so a full disk or an
    interruption leaves the old file or none, never half of one.  The one way every figure is
    saved."""
    path = Path(path)
    fmt = path.suffix.lstrip(".") or "png"
    buf = io.BytesIO()
    with plt.rc_context(RC):
        fig.savefig(buf, format=fmt, metadata=_METADATA.get(fmt))
    write_bytes_atomic(path, buf.getbuffer())
    return path


def save_figure(fig, path) -> Path:
    """fig as one file (format from the suffix), atomically; the figure is closed."""
    try:
        return savefig_atomic(fig, path)
    finally:
        plt.close(fig)


def save(fig, out_dir, name: str, log: SeriesLog) -> list:
    """fig as out_dir/name.png, .pdf and the CSV of its series, each atomically; closed."""
    out = Path(out_dir)
    out.mkdir(parents=True, exist_ok=True)
    try:
        files = [savefig_atomic(fig, out / f"{name}.{ext}") for ext in ("png", "pdf")]
    finally:
        plt.close(fig)
    p = out / f"{name}.csv"
    log.write(p)
    return files + [p]
