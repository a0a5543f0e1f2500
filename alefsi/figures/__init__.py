"""The paper's figures, one module each, driven by the declarative specs in runs/figNN.toml.

A figure module exposes `render(spec, runs, out_dir) -> [files]`, `NEEDS_SIMULATION` and, when it needs
simulations, `simulation_cases(spec) -> [(Wo, gamma), ...]`.  `runs` is a RunCache: simulations are
looked up by a hash of case + numerics and computed only when missing.  Theory-only figures never
import dolfin (the RunCache imports the solver lazily, on the first missing run).
"""
from __future__ import annotations

import hashlib
import importlib
import json
import sys
import tomllib
from pathlib import Path

FIGURES = {2: "fig02", 3: "fig03", 5: "fig05", 6: "fig06", 7: "fig07", 8: "fig08", 9: "fig09", 10: "fig10",
           11: "fig11", 12: "fig12", 13: "fig13"}
def runs_dir() -> Path:
    """Folder of the figure specs: $ALEFSI_RUNS, else the checkout's runs/ (editable install)."""
    import os
    env = os.environ.get("ALEFSI_RUNS")
    d = Path(env) if env else Path(__file__).resolve().parents[2] / "runs"
    if not (d / "fig02.toml").exists():
        raise FileNotFoundError(f"figure specs not found in {d}: set ALEFSI_RUNS to the repository's runs/")
    return d


def spec_path(n: int) -> Path:
    return runs_dir() / f"fig{n:02d}.toml"


def load_spec(n: int) -> dict:
    if n not in FIGURES:
        raise ValueError(f"figure must be one of {sorted(FIGURES)} (got {n})")
    with open(spec_path(n), "rb") as fh:
        return tomllib.load(fh)


def module(n: int):
    return importlib.import_module(f".{FIGURES[n]}", __name__)


class RunCache:
    """Simulation results keyed by a hash of (case metadata, numerics); computed on demand."""

    def __init__(self, root, preset: str = "fast", progress=True):
        self.root = Path(root)
        self.preset = preset
        self.progress = progress
        self._mem = {}
        self.computed, self.reused = [], []

    def key(self, Wo: float, gamma: float):
        from ..case import Case, preset
        case = Case.paper(Wo, gamma)
        num = preset(self.preset)
        blob = json.dumps({"case": case.metadata(), "numerics": num.as_dict()}, sort_keys=True,
                          default=str)
        return case, num, hashlib.sha256(blob.encode()).hexdigest()[:16]

    def get(self, Wo: float, gamma: float) -> dict:
        """The reduced arrays of the run (summary.json arrays + series.npz), computing it if missing."""
        if (Wo, gamma) in self._mem:
            return self._mem[(Wo, gamma)]
        case, num, h = self.key(Wo, gamma)
        d = self.root / f"Wo{Wo:g}_gamma{gamma:g}_{self.preset}_{h}"
        summary = d / "summary.json"
        if summary.exists():
            self.reused.append(d)
        else:
            if self.progress:
                print(f"[reproduce] simulating Wo={Wo:g} gamma={gamma:g} (preset {self.preset}) -> {d}",
                      file=sys.stderr, flush=True)
            from ..solver import simulate            # dolfin only now
            simulate(case, num, out=d, quiet=not self.progress)
            self.computed.append(d)
        data = load_run(d)
        self._mem[(Wo, gamma)] = data
        return data


def load_run(d) -> dict:
    """summary.json (with its arrays as numpy) merged with series.npz of one run directory."""
    import numpy as np
    d = Path(d)
    with open(d / "summary.json") as fh:
        s = json.load(fh)
    out = {k: (np.asarray(v) if isinstance(v, list) else v) for k, v in s.items()}
    with np.load(d / "series.npz") as z:
        out.update({f"series_{k}": z[k] for k in z.files})
    snap = d / "snapshot_T0.npz"
    if snap.exists():
        with np.load(snap) as z:
            out["snapshot"] = {k: z[k] for k in z.files}
    out["run_dir"] = str(d)
    return out


def render(n: int, out_dir, runs: RunCache | None) -> list:
    spec = load_spec(n)
    mod = module(n)
    return mod.render(spec, runs if mod.NEEDS_SIMULATION else None, out_dir)
