"""The frequency response of one device (a device sweep, alefsi.pipeline.device_sweep): (a) the net
flow <q> [uL/min per mm of width] and (b) the extreme mean pressure <p> [Pa] against the drive
frequency f [Hz] on a log axis: the lubrication theory as lines (dense in f), the FEM as symbols,
one colour per inlet amplitude.  Drawing only: the rows come from the sweep; the theory's lines are
evaluated here (theory/, no dolfin).  Sized for a talk slide (two panels, 14 cm wide)."""
from __future__ import annotations

from pathlib import Path

import numpy as np

from alefsi.data.response import theory_response

from .style import COLORS, SeriesLog, legend_outside, save, subplots

__all__ = ["plot_frequency_response"]

TALK = {"width": 3.2, "height": 2.6}


def plot_frequency_response(rows, inputs: dict, stem) -> list:
    """stem.png/.pdf/.csv (module docstring); rows: the sweep's (f_Hz, the load's column,
    Q_mean_uL_min_per_mm, P_mean_max_Pa, validity)."""
    control = inputs["control"]
    load_col = "p0_Pa" if control == "pressure" else "q0_m2_s"
    unit = "Pa" if control == "pressure" else "m$^2$/s"
    fs = np.array(inputs["f_Hz"], dtype=float)
    dense = np.geomspace(fs.min() / 1.5, fs.max() * 1.5, 120) if fs.size > 1 else fs
    fig, ax = subplots(1, 2, **TALK)
    log = SeriesLog()
    for k, load in enumerate(inputs["load"]):
        c = COLORS[k % len(COLORS)]
        name = f"{load_col.split('_')[0]} = {load:g} {unit}"
        q_th, p_th = theory_response(inputs["device"], control, load, dense)
        mine = [r for r in rows if r[load_col] == load]
        f = np.array([r["f_Hz"] for r in mine])
        for a, panel, th, col in ((ax[0, 0], "a", q_th, "Q_mean_uL_min_per_mm"),
                                  (ax[0, 1], "b", p_th, "P_mean_max_Pa")):
            y = np.array([r[col] for r in mine])
            a.plot(dense, th, "-", color=c, label=f"theory, {name}")
            a.plot(f, y, "o", color=c, mfc="none", label=f"FEM, {name}")
            log.add(panel, f"theory, {name}", dense, th)
            log.add(panel, f"FEM, {name}", f, y, kind="simulation")
    for a, ylab, title in ((ax[0, 0], r"net flow $\langle q\rangle$ [uL/min per mm]", "(a)"),
                           (ax[0, 1], r"extreme mean pressure $\langle p\rangle$ [Pa]", "(b)")):
        a.set_xscale("log")
        a.set_xlabel("drive frequency f [Hz]")
        a.set_ylabel(ylab)
        a.set_title(title, loc="left")
    legend_outside(ax[0, 1])
    return save(fig, Path(stem).parent, Path(stem).name, log)
