"""alefsi: ALE fluid-structure-interaction simulations of elastoinertial rectification (legacy FEniCS).

    alefsi.simulate(case, numerics, method="time", out=DIR)   one run by any method -> RunResult
    alefsi.load(DIR)                                           a finished run folder -> RunResult
    alefsi.resume(DIR)                                         a killed time-domain run, continued

Importing this package does not import dolfin; the simulation entry points import it lazily.
"""
__version__ = "0.1.0"


def simulate(case, numerics=None, method: str = "time", **kwargs):
    """One run of `case` by `method` ("time", "perturbation", "harmonic-balance": the registry
    alefsi.config.methods) -> alefsi.output.results.RunResult (imports dolfin).  numerics: a
    Numerics (default: preset "fast"); kwargs: out (the run folder; None writes nothing), quiet,
    compare, theory, overwrite, resume, comm.  A combination the method cannot honour raises
    alefsi.errors.InputError before anything is written (the CLI's rules: config.validate.check_run)."""
    from alefsi.config.presets import preset
    from alefsi.pipeline.methods import run
    return run(method, case, preset("fast") if numerics is None else numerics, **kwargs)


def load(run_dir):
    """The RunResult of a finished run folder of any method (its summary.json and series.npz)."""
    from alefsi.output.results import load_result
    return load_result(run_dir)


def resume(run_dir, **kwargs):
    """Continue a killed time-domain run from its checkpoint: `alefsi.resume(run_dir) -> RunResult`."""
    from alefsi.pipeline.methods import resume as _resume
    return _resume(run_dir, **kwargs)
