"""Scenarios of Chiaverini & Sciavicco 1988, "Force/position control of manipulators in task
space with dominance in force control" (see :mod:`.setup`): importing this package registers
them all."""

from . import claims, figures  # noqa: F401
from .setup import (  # noqa: F401
    SOURCE,
    ChiaveriniDrift,
    ChiaveriniEquilibrium,
    ChiaveriniEventI,
    ChiaveriniEventII,
    ChiaveriniEventIII,
    ChiaveriniImpact,
)
