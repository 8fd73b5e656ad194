"""Scenarios of Siciliano & Villani 2000, "Robot force control": each steady-state equation
and each qualitative result of the catalogue, on the Panda (and the PUMA 560 where a square
Jacobian is needed), checked on the simulated closed loop.

``setup`` holds the fields and the builds, ``claims`` the claims with their thresholds and
witnesses, ``figures`` the figures. Importing this package registers every scenario.
"""

from .claims import (
    SicilianoComparison,
    SicilianoCompliance,
    SicilianoEulerVsQuaternion,
    SicilianoForceRegulation,
    SicilianoImpedance,
    SicilianoParallel,
)
from .setup import SOURCE, TCP

__all__ = [
    "SOURCE",
    "TCP",
    "SicilianoComparison",
    "SicilianoCompliance",
    "SicilianoEulerVsQuaternion",
    "SicilianoForceRegulation",
    "SicilianoImpedance",
    "SicilianoParallel",
]
