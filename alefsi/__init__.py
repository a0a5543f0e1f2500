"""alefsi: ALE fluid-structure-interaction simulations of elastoinertial rectification (legacy FEniCS).

Importing this package does not import dolfin; the simulation entry points import it lazily.
"""
__version__ = "0.1.0"


def simulate(case, numerics=None, **kwargs):
    """Run one simulation: `alefsi.simulate(case, numerics) -> RunResult` (imports dolfin)."""
    from alefsi.timedomain.loop import simulate as _simulate
    return _simulate(case, numerics, **kwargs)


def resume(run_dir, **kwargs):
    """Continue a killed run from its checkpoint: `alefsi.resume(run_dir) -> RunResult`."""
    from alefsi.timedomain.loop import resume as _resume
    return _resume(run_dir, **kwargs)
