"""The paper's figures, one module each, driven by the declarative specs in runs/figNN.toml: drawing
only.

A figure module exposes `render(spec, runs, out_dir) -> [files]`, `NEEDS_SIMULATION` and, when it needs
simulations, `simulation_cases(spec) -> [(Wo, gamma), ...]` (time-domain runs) and, optionally,
`grids(spec) -> [dict]` (the grids of frequency-domain cases it asks for: RunCache.grid's
arguments, "method" the perturbation FEM unless it says harmonic-balance).  `runs` is the
pipeline's run cache (alefsi.pipeline.runcache.RunCache), passed in: a figure asks it for data
(`runs.get(Wo, gamma)`, `runs.grid(...)`) and never runs a solver itself.  Theory-only
figures get runs=None and never import dolfin.
"""
from __future__ import annotations

import importlib
import tomllib
from pathlib import Path

from alefsi.errors import InputError

# 14 and 15 are not in the paper: the model-validity map of the perturbation FEM (issue 12) and its
# amplitude axis by harmonic balance (issue 19)
FIGURES = {2: "fig02", 3: "fig03", 5: "fig05", 6: "fig06", 7: "fig07", 8: "fig08", 9: "fig09", 10: "fig10",
           11: "fig11", 12: "fig12", 13: "fig13", 14: "fig14", 15: "fig15"}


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
        raise InputError(f"figure must be one of {sorted(FIGURES)} (got {n})")
    with open(spec_path(n), "rb") as fh:
        return tomllib.load(fh)


def grids(n: int) -> list:
    """The grids of frequency-domain cases figure n asks the run cache for (RunCache.grid's
    arguments; [] for most figures)."""
    mod = module(n)
    declared = getattr(mod, "grids", None)
    return list(declared(load_spec(n))) if declared else []


def grid_cases(n: int) -> dict:
    """{method: number of cases} of the grids of figure n ({} for most figures)."""
    count = {}
    for g in grids(n):
        m = g.get("method", "perturbation")
        count[m] = count.get(m, 0) + len(g["Wos"]) * len(g["gammas"])
    return count


def module(n: int):
    return importlib.import_module(f".{FIGURES[n]}", __name__)


THEORY_VARIANTS = ("paper", "published-script")


def figure_variant(spec: dict, theory: str = None, solid: str = None) -> tuple:
    """(theory variant, solid law) a figure is drawn with: its spec's [variant] table (what matches
    what the paper reports; runs/figNN.toml says why), unless the command asks for another."""
    declared = spec.get("variant", {})
    v = theory or declared.get("theory", "paper")
    s = solid or declared.get("solid", "neohookean")
    if v not in THEORY_VARIANTS:
        raise InputError(f"--theory must be one of {', '.join(THEORY_VARIANTS)} (got {v!r})")
    return v, s


def render(n: int, out_dir, runs=None, theory: str = None, solid: str = None, only=None) -> list:
    """Figure n as PNG, PDF and CSV; the CSV's last two columns say which theory variant and solid
    law it was drawn with.  only=(Wo, gamma): a figure whose [simulation] table lists gammas and
    Wos drawn for that one case (`reproduce --quick`)."""
    spec = load_spec(n)
    if only is not None:
        sim = spec.get("simulation", {})
        if "gammas" not in sim or "Wos" not in sim:
            raise InputError(f"figure {n} cannot be drawn for one case")
        spec["simulation"] = {**sim, "Wos": [only[0]], "gammas": [only[1]]}
        spec["title"] = f"{spec.get('title', '')} (one case: Wo = {only[0]:g}, gamma = {only[1]:g})"
    mod = module(n)
    spec["theory_variant"], spec["solid_law"] = figure_variant(spec, theory, solid)
    if mod.NEEDS_SIMULATION and runs is not None and runs.solid != spec["solid_law"]:
        raise InputError(f"figure {n} is drawn with the {spec['solid_law']} solid but the run cache "
                         f"holds {runs.solid} runs (--solid)")
    files = mod.render(spec, runs if mod.NEEDS_SIMULATION else None, out_dir)
    for f in files:
        if f.suffix == ".csv":
            _tag_csv(f, spec["theory_variant"], spec["solid_law"] if mod.NEEDS_SIMULATION else "")
    return files


def _tag_csv(path: Path, variant: str, solid: str) -> None:
    """Append the columns theory_variant, solid_law to a figure's CSV (atomic rewrite)."""
    from alefsi.output.rundir import write_bytes_atomic
    lines = path.read_text().splitlines()
    out = [lines[0] + ",theory_variant,solid_law"] + [ln + f",{variant},{solid}" for ln in lines[1:]]
    write_bytes_atomic(path, ("\n".join(out) + "\n").encode())
