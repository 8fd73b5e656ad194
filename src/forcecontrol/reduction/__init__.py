"""Kinematic reduction of stick/slip contact (Murphey 2006).

A mechanical system in multi-point contact switches among contact states σ: each contact
either sticks (a constraint one-form ω, so the motion stays on a distribution D^σ) or slips
(a reaction force V_b^σ whose magnitude is only known to be dissipative). Its dynamics is
``∇^σ_ċ ċ = u^a Y_a^σ + d^b V_b^σ`` (eq. 3). When the symmetric products of the input
fields and the reaction fields stay in span{Y_a^σ} for every σ (eqs 6–7, Lemma 5.1,
Theorem 5.2), the system is kinematically reducible: it can be planned and controlled as
``q̇ = ū^a X_a^σ`` and the friction law matters only through which σ is active.

Modules:

- :mod:`~forcecontrol.reduction.geometry`: simple mechanical systems and their contact
  states, in SymPy; Christoffel symbols (eq. 12), the constrained affine connection
  (Appendix, eqs 15–17), covariant derivative and symmetric product (eqs 6, 13).
- :mod:`~forcecontrol.reduction.reducibility`: the reducibility verdict with its witness,
  and an independent numeric check at random configurations.
- :mod:`~forcecontrol.reduction.examples`: the actuator-array chip of §VII in its four
  contact states (Table I), and the planar rigid body with a thruster, which is not
  reducible.
- :mod:`~forcecontrol.reduction.actuator_array`: the chip on the array as a dynamic system,
  with stick/slip at each actuator contact switched at located events.
- :mod:`~forcecontrol.reduction.array_control`: the Table I laws from V = k(x² + y² + θ²)
  and the backstepping of eq. 9.
- :mod:`~forcecontrol.reduction.sigma_estimator`: the estimate of σ from sampled outputs
  with its switching guard (eqs 10–11).
"""

from __future__ import annotations

import importlib
from typing import TYPE_CHECKING, Any

if TYPE_CHECKING:
    from .examples import ACTUATOR_POSITIONS, TABLE_I_STICKING, actuator_array_system, planar_force_one_form, planar_rigid_body
    from .geometry import (
        ContactState,
        SimpleMechanicalSystem,
        StickSlipSystem,
        christoffel_symbols,
        constrained_christoffel_symbols,
        covariant_derivative,
        orthogonal_projectors,
        symmetric_product,
    )
    from .reducibility import (
        NumericCheck,
        NumericReducibility,
        ReducibilityVerdict,
        SpanCheck,
        StateVerdict,
        is_kinematically_reducible,
        numeric_reducibility_check,
    )

#: where each name of ``__all__`` is defined: the SymPy modules (geometry, reducibility,
#: examples) are imported on first use, so that the numeric modules (the actuator array, its
#: control, the σ estimator) load without SymPy
_HOME = {
    **dict.fromkeys(("ACTUATOR_POSITIONS", "TABLE_I_STICKING", "actuator_array_system", "planar_force_one_form",
                     "planar_rigid_body"), "examples"),
    **dict.fromkeys(("ContactState", "SimpleMechanicalSystem", "StickSlipSystem", "christoffel_symbols",
                     "constrained_christoffel_symbols", "covariant_derivative", "orthogonal_projectors",
                     "symmetric_product"), "geometry"),
    **dict.fromkeys(("NumericCheck", "NumericReducibility", "ReducibilityVerdict", "SpanCheck", "StateVerdict",
                     "is_kinematically_reducible", "numeric_reducibility_check"), "reducibility"),
}


def __getattr__(name: str) -> Any:
    home = _HOME.get(name)
    if home is None:
        raise AttributeError(f"module {__name__!r} has no attribute {name!r}")
    value = getattr(importlib.import_module(f"{__name__}.{home}"), name)
    globals()[name] = value
    return value


def __dir__() -> list[str]:
    return sorted(set(globals()) | set(__all__))


__all__ = [
    "ACTUATOR_POSITIONS",
    "TABLE_I_STICKING",
    "ContactState",
    "NumericCheck",
    "NumericReducibility",
    "ReducibilityVerdict",
    "SimpleMechanicalSystem",
    "SpanCheck",
    "StateVerdict",
    "StickSlipSystem",
    "actuator_array_system",
    "christoffel_symbols",
    "constrained_christoffel_symbols",
    "covariant_derivative",
    "is_kinematically_reducible",
    "numeric_reducibility_check",
    "orthogonal_projectors",
    "planar_force_one_form",
    "planar_rigid_body",
    "symmetric_product",
]
