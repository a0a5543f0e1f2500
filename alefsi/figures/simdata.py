"""Reductions of cached runs that several figures share (phases of the last cycle, theory at a run's Z)."""
from __future__ import annotations

import numpy as np

import theory
from theory.params import paper_physical

from .style import SeriesLog, subplots

PHASES = tuple(2 * np.pi * k / 5 for k in range(5))      # T = 0, 2pi/5, ..., 8pi/5 (Fig. 5, 8)
PHASE_LABELS = ("0", r"2\pi/5", r"4\pi/5", r"6\pi/5", r"8\pi/5")


def phase_index(run: dict, T: float) -> int:
    """Index (into the series) of the last-cycle step whose phase t mod 2pi is nearest to T."""
    t = np.asarray(run["series_times"])
    spc = int(run["numerics"]["steps_per_cycle"])
    last = np.arange(t.size - spc, t.size)
    ph = np.mod(t[last], 2 * np.pi)
    d = np.abs(np.angle(np.exp(1j * (ph - T))))
    return int(last[np.argmin(d)])


def theory_for(Wo: float, gamma: float, Z, variant: str = "paper") -> dict:
    """Every theory curve at stations Z for the paper's case (Wo, gamma) (theory.variants)."""
    return theory.for_case(paper_physical(Wo, gamma).dimensionless(), Z=np.asarray(Z, dtype=float),
                           variant=variant)


def variant(spec: dict) -> str:
    """The theory variant a figure is drawn with (set by alefsi.figures.render from the spec's
    [variant] table and the command's --theory)."""
    return spec.get("theory_variant", "paper")


def every(Z, n: int = 25):
    """A stride that leaves ~n symbols along Z."""
    return max(1, len(Z) // n)


def cases_from_spec(spec: dict) -> list:
    """The [[Wo, gamma], ...] list of a spec's [simulation] table, as tuples."""
    return [tuple(c) for c in spec["simulation"]["cases"]]


def case_panels(spec: dict, runs, width: float = 2.9):
    """One panel per simulated case of the spec: (fig, log, [(axis, j, Wo, gamma, run, Z, theory), ...])."""
    cases = cases_from_spec(spec)
    fig, ax = subplots(1, len(cases), width=width)
    panels = []
    for j, (Wo, g) in enumerate(cases):
        run = runs.get(Wo, g)
        Z = np.asarray(run["Z"])
        panels.append((ax[0, j], j, Wo, g, run, Z, theory_for(Wo, g, Z, variant(spec))))
    return fig, SeriesLog(), panels
