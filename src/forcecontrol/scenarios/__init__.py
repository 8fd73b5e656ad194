"""Scenarios: registered, frozen, seeded experiments with claims."""

from ..claims import Witness
from .base import Claim, Run, Scenario, SimSettings, get_scenario, register, scenario_names
from .overrides import apply_overrides, load_yaml, parse_assignment

__all__ = [
    "Claim",
    "Witness",
    "Run",
    "Scenario",
    "SimSettings",
    "get_scenario",
    "register",
    "scenario_names",
    "apply_overrides",
    "load_yaml",
    "parse_assignment",
]
