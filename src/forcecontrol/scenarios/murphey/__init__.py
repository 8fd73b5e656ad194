"""Scenario of Murphey 2006, §VII, Fig. 6 (see :mod:`.setup`): importing this package
registers it."""

from . import claims, figures  # noqa: F401
from .claims import ALIKE, CONVERGE, FALL, REACH, SIGMA, TRACK  # noqa: F401
from .setup import FRICTIONS, MODELS, NORMAL_LOADS, SOURCE, SUPPORTS, MurpheyActuatorArray  # noqa: F401

__all__ = ["MurpheyActuatorArray", "FRICTIONS", "SUPPORTS", "NORMAL_LOADS", "MODELS"]
