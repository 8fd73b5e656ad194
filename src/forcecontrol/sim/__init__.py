"""Simulation: plant, sensors, actuators, trajectories, the loop and its Result."""

from .actuators import ActuatorSpec
from .plant import Plant, PlantInterface
from .result import Column, Result
from .sensors import AccelerometerSpec, EncoderSpec, ForceSensorSpec
from .simulate import SimulationSetup, simulate
from .trajectories import ReferenceGenerator, ReferencePlan

__all__ = [
    "Plant",
    "PlantInterface",
    "SimulationSetup",
    "simulate",
    "Result",
    "Column",
    "EncoderSpec",
    "ForceSensorSpec",
    "AccelerometerSpec",
    "ActuatorSpec",
    "ReferencePlan",
    "ReferenceGenerator",
]
