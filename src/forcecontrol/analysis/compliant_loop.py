"""The compliant testbed of Ohkami, Matsunaga & Lakhani 1996 (§§3–5) under force control
with eq. 9's disturbance feedback fed by the link's own sensors: the plate-motion-to-force
transfer function F/X_e, as a python-control transfer function."""

from __future__ import annotations

import numpy as np

from .disturbance import ContactTestbed


def compliant_disturbance_loop(
    testbed: ContactTestbed,
    *,
    K_f: float,
    K_i: float = 0.0,
    force_cutoff_hz: float | None = None,
    model_mass: float = 0.0,
    model_damping: float = 0.0,
    accelerometer_cutoff_hz: float | None = None,
):
    """F/X_e, plate motion away from the link [m] to contact force [N], of the compliant
    testbed under ``τ = F_d + K_f e + K_i ∫e − ξ̂`` with ξ̂ from the link's OWN sensors,
    ``ξ̂ = −(b̂ ẋ + Ĵ a_m)``, as a python-control transfer function.

    Derivation (§3's model with eq. 9 added): ``P x = G_a τ − F`` with ``P = J s² + b s``,
    ``F = k_e (x − x_e)``, the actuator ``G_a = a/(s + a)``, the filtered force
    ``F_m = L_f F`` and the filtered tip acceleration ``a_m = L_a s² x``
    (``L = 1/(1 + s/2πf_c)``). With C = K_f + K_i/s and, in deviations, e = −F_m,
    ``τ = −C L_f F + N x`` where ``N = b̂ s + Ĵ L_a s²``; eliminating x,

        F/X_e = −k_e (P − G_a N) / (P − G_a N + k_e (1 + G_a C L_f)).

    Without the feedback (N = 0) and with G_a = L_f = 1 this is Table 1. The feedback
    subtracts G_a N from the link's own dynamics P in the numerator — the disturbance
    rejection §3 asks for — but also in the denominator: fed by the tip's own
    accelerometer and encoder, eq. 9 is positive feedback of the link's inertia and
    damping, which removes the damping of the contact mode.
    """
    import control as ct

    tb = testbed
    s = ct.tf("s")
    P = tb.J * s * s + tb.b * s
    G_a = tb.actuator_pole / (s + tb.actuator_pole)
    C = K_f + (K_i / s if K_i > 0.0 else 0.0)

    def low_pass(fc):
        return 1.0 if fc is None else 1.0 / (1.0 + s / (2.0 * np.pi * fc))

    N = model_damping * s + model_mass * low_pass(accelerometer_cutoff_hz) * s * s
    inner = P - G_a * N
    return ct.minreal(-tb.k_e * inner / (inner + tb.k_e * (1.0 + G_a * C * low_pass(force_cutoff_hz))), verbose=False)
