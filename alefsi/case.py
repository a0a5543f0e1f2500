"""The public names of a run's inputs (the README's `from alefsi.case import Case, preset`); they
live in alefsi.config."""
from alefsi.config.case import Case
from alefsi.config.numerics import Numerics
from alefsi.config.presets import PRESETS, preset

__all__ = ["Case", "Numerics", "PRESETS", "preset"]
