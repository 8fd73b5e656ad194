"""analysis.compliant_loop: F/X_e of Ohkami et al.'s compliant testbed with eq. 9's feedback."""

from __future__ import annotations

import numpy as np

from forcecontrol.analysis.compliant_loop import compliant_disturbance_loop
from forcecontrol.analysis.disturbance import (
    ContactTestbed,
    disturbance_transfer_function,
)


def test_the_compliant_loop_without_feedback_is_table_1():
    """With no actuator lag, filter or eq. 9 feedback it is Table 1's P and PI (written as
    polynomials in analysis.disturbance), up to the sign of the disturbance (X_e away from
    the link, D toward it)."""
    tb = ContactTestbed(actuator_pole=1e12)  # G_a = 1 to within 1e-9 below 1e3 rad/s
    w = np.logspace(-1, 3, 40)
    for kind, gains in (("P", {"K_f": 0.2}), ("PI", {"K_f": 0.2, "K_i": 50.0})):
        ours = compliant_disturbance_loop(tb, **gains)(1j * w)
        table1 = disturbance_transfer_function(kind, J=tb.J, b=tb.b, k_e=tb.k_e, **gains)(1j * w)
        assert np.allclose(ours, -table1, rtol=1e-6), kind
