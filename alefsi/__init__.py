"""alefsi: ALE fluid-structure-interaction simulations of elastoinertial rectification (legacy FEniCS).

Importing this package does not import dolfin; the simulation entry points import it lazily.
"""
__version__ = "0.1.0"


def simulate(case, numerics=None, **kwargs):
    """Run one simulation: `alefsi.simulate(case, numerics) -> RunResult` (imports dolfin)."""
    from .solver import simulate as _simulate
    return _simulate(case, numerics, **kwargs)
