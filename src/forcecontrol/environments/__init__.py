"""Environments that push back: compliant contacts, friction and rigid constraints."""

from .base import Contact, RigidConstraint, SurfaceContact
from .box import BoxContact
from .constraint import PlaneConstraint
from .elastic import LinearElasticContact
from .friction import Coulomb, CoulombViscous, FrictionLaw, Stiction, Viscous
from .normal_laws import HuntCrossley, KelvinVoigt, LinearSpring, NormalLaw
from .plane import PlaneContact

__all__ = [
    "Contact",
    "RigidConstraint",
    "SurfaceContact",
    "PlaneContact",
    "BoxContact",
    "LinearElasticContact",
    "PlaneConstraint",
    "NormalLaw",
    "LinearSpring",
    "KelvinVoigt",
    "HuntCrossley",
    "FrictionLaw",
    "Viscous",
    "Coulomb",
    "CoulombViscous",
    "Stiction",
]
