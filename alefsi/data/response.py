"""The lubrication theory's answer for one device over drive frequencies (a device sweep's lines:
alefsi.pipeline.device_sweep, alefsi.figures.frequency): net flow and extreme mean pressure in SI
units.  No dolfin, no matplotlib."""
from __future__ import annotations

import math

import numpy as np

import theory
from theory.params import ParameterError, PhysicalCase, flux_uL_per_min_per_mm

__all__ = ["theory_response"]


def theory_response(device: dict, control: str, load: float, f_Hz) -> tuple:
    """(<q> [uL/min per mm], extreme <p> [Pa]) of the lubrication theory at the frequencies f_Hz
    (NaN where the theory has no answer, e.g. nu = 0.5)."""
    key = "p0" if control == "pressure" else "q0"
    q, p = [], []
    for f in f_Hz:
        pc = PhysicalCase(**device, omega=2 * math.pi * f, **{key: load})
        try:
            d = pc.dimensionless()
            r = theory.streaming(d.Wo, d.gamma, d.theta, d.vartheta, control=d.control, nz=201)
        except ParameterError:
            q.append(math.nan)
            p.append(math.nan)
            continue
        i = int(np.argmax(np.abs(r.P1)))
        q.append(float(flux_uL_per_min_per_mm(float(r.Q1) * d.beta * pc.flux_scale)))
        p.append(float(r.P1[i]) * d.beta * pc.pressure_scale)
    return np.array(q), np.array(p)
