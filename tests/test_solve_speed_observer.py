"""The Kalman force loop's measurement update (``ActiveObserver.command``, eq. 31) with
np.outer's product written out: the same estimate and covariance, bit for bit, as the
update written with np.outer (the replaced code), step after step."""

from __future__ import annotations

import numpy as np

from forcecontrol.control.observers import ActiveObserver, ActiveObserverDesign


def _same(a, b) -> bool:
    """Equal bit for bit, the signs of zeros included."""
    a, b = np.asarray(a), np.asarray(b)
    return a.shape == b.shape and bool(np.array_equal(a, b) and np.array_equal(np.signbit(a), np.signbit(b)))


def _update_as_before(loop, x, P, r_prev, y, R):
    """Eqs 25-31 as written before (np.outer in eq. 31), from the loop's matrices."""
    x_pred = loop._Phi_closed @ x + loop._Gamma * r_prev
    P1 = loop._Phi @ P @ loop._Phi.T + loop._Q
    PCt = P1 @ loop._C
    K = PCt / (float(loop._C @ PCt) + R)
    x = x_pred + K * (y - float(loop._C @ x_pred))
    P = P1 - np.outer(K, loop._C @ P1)
    return x, 0.5 * (P + P.T)


def test_the_measurement_update_is_the_one_of_np_outer():
    rng = np.random.default_rng(14)
    design = ActiveObserverDesign(k_s=6000.0, K_2=20.0, dt=1.0 / 500.0, delay_steps=3, settling_time=0.23)
    loop = ActiveObserver(design)
    loop.reset(5.0)
    for _ in range(200):
        x, P, r_prev = loop._x.copy(), loop._P.copy(), loop._r_prev
        y = 5.0 + float(rng.normal(0, 0.5))
        loop.command(y, 10.0)
        x_ref, P_ref = _update_as_before(loop, x, P, r_prev, y, loop._R)
        assert _same(loop._x, x_ref) and _same(loop._P, P_ref)
