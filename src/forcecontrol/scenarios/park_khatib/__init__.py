"""Scenarios of Park & Khatib 2005, "Multi-link multi-contact force control for manipulators"
(the PUMA 560 experiments of §IV, Figs 5–10, and the dynamic consistency of §II-B):
``park-khatib-static``, ``park-khatib-moving``, ``park-khatib-nullspace``.

:mod:`.setup` holds the fields and the build, :mod:`.claims` the claims, their thresholds
and witnesses, :mod:`.figures` the figures; importing this package registers the scenarios.
"""

from ...analysis.step_metrics import step_settling_time
from ._names import CONTACTS, SOURCE
from .setup import ParkKhatibMoving, ParkKhatibNullSpace, ParkKhatibStatic

__all__ = ["CONTACTS", "SOURCE", "ParkKhatibMoving", "ParkKhatibNullSpace", "ParkKhatibStatic", "step_settling_time"]
