"""The compiled arithmetic of a physics step on frictionless plane contacts (numba, the
optional extra ``forcecontrol[fast]``; imported only when it is used): the contacts'
wrenches and their reaction on the joints, the net joint torque for the articulated-body
algorithm, the semi-implicit Euler update with the hard stops' test. The operations are
those of ``PlaneContact.evaluate`` and of the plant's lean Euler step
(``Plant._euler_at_origins``), written in loops; Pinocchio's calls (the frames, the
articulated-body algorithm) stay with the caller (:mod:`._compiled_plane_step`, and the
fused loop of :mod:`.pinocchio_loop`)."""

from __future__ import annotations

import math

from numba import njit


@njit(cache=True, error_model="numpy")
def normal_force(code, a, b, e, delta, delta_dot):  # pragma: no cover - compiled
    """f_n(δ, δ̇) [N] at a penetration δ [m] not ≤ 0 (> 0, or NaN) of the normal law of ``code`` (the index in
    :data:`~forcecontrol.sim._compiled_plane_step.NORMAL_LAWS`) with its parameters (a, b, e):
    0 LinearSpring k δ (k, -, -); 1 KelvinVoigt max(0, k δ + d δ̇) (k, d, -); 2 HuntCrossley
    max(0, k δⁿ + λ δⁿ δ̇) (k, λ, n); each law's ``__call__``'s operations."""
    if code == 0:
        return a * delta if delta > 0.0 else 0.0  # a NaN δ gives no force, as LinearSpring's test
    if code == 1:
        f = a * delta + b * delta_dot
    else:
        dn = delta**e
        f = a * dn + b * dn * delta_dot
    return f if f > 0.0 else 0.0


@njit(cache=True, error_model="numpy")
def contact_reaction(P, JS, qd, planes, S, W, R):  # pragma: no cover - compiled
    """The wrenches of frictionless plane contacts at their frames' origins and their
    reaction on the joints: True if any contact is in contact (δ > 0), with W[i] [N, N m] =
    [f_n n; 0] in W (zero out of contact) and R (n,) [N m] = Σ J_iᵀ h_i over those in
    contact; False, R untouched.

    P (o, 3) [m] and JS (o, 6, n) the frames' origins and Jacobians in W (LOCAL_WORLD_ALIGNED)
    at q, with q̇ [rad/s] (n,); planes (m, 11): the unit normal n, the point c [m], the
    normal law's code and parameters (a, b, e) (:func:`normal_force`), the index of the
    contact's frame in P; S (m, 2) the plane's offset along n, s [m], and its rate ṡ [m/s]
    now (0 for a fixed plane). δ = n·(p − c) − s and δ̇ = n·v − ṡ with v = J_v q̇, as
    ``PlaneContact.penetration`` forms them."""
    n = qd.shape[0]
    reacting = False
    for i in range(planes.shape[0]):
        o = int(planes[i, 10])
        v0 = 0.0
        v1 = 0.0
        v2 = 0.0
        for j in range(n):
            v0 += JS[o, 0, j] * qd[j]
            v1 += JS[o, 1, j] * qd[j]
            v2 += JS[o, 2, j] * qd[j]
        n0, n1, n2 = planes[i, 0], planes[i, 1], planes[i, 2]
        delta = n0 * (P[o, 0] - planes[i, 3]) + n1 * (P[o, 1] - planes[i, 4]) + n2 * (P[o, 2] - planes[i, 5]) - S[i, 0]
        for c in range(6):
            W[i, c] = 0.0
        if delta <= 0.0:
            continue
        f = normal_force(int(planes[i, 6]), planes[i, 7], planes[i, 8], planes[i, 9], delta,
                         n0 * v0 + n1 * v1 + n2 * v2 - S[i, 1])
        W[i, 0], W[i, 1], W[i, 2] = f * n0, f * n1, f * n2
        if not reacting:
            for j in range(n):
                R[j] = 0.0
            reacting = True
        for j in range(n):
            R[j] += JS[o, 0, j] * W[i, 0] + JS[o, 1, j] * W[i, 1] + JS[o, 2, j] * W[i, 2]
    return reacting


@njit(cache=True, error_model="numpy")
def net_torque(tau, R, reacting, damping, qd, out):  # pragma: no cover - compiled
    """out (n,) [N m] = τ − R (τ alone where not ``reacting``), less F q̇ where the joint
    damping F [N m s/rad] is not all zero (``RobotModel.forward_dynamics_at``'s argument)."""
    damped = False
    for j in range(tau.shape[0]):
        if damping[j] != 0.0:
            damped = True
    for j in range(tau.shape[0]):
        x = tau[j] - R[j] if reacting else tau[j]
        out[j] = x - damping[j] * qd[j] if damped else x


@njit(cache=True, error_model="numpy")
def step_torque(P, JS, qd, planes, S, W, R, tau, damping, out):  # pragma: no cover - compiled
    """:func:`contact_reaction`, then :func:`net_torque` on it into ``out``: a physics step's
    joint torque for the articulated-body algorithm."""
    net_torque(tau, R, contact_reaction(P, JS, qd, planes, S, W, R), damping, qd, out)


@njit(cache=True, error_model="numpy")
def euler_update(q, qd, qdd, dt, lo, hi, stops, vmax):  # pragma: no cover - compiled
    """The semi-implicit Euler step ``q̇ ← q̇ + Δt q̈``, ``q ← q + Δt q̇`` in place (q [rad],
    q̇ [rad/s], q̈ [rad/s²] (n,), Δt [s]; the plant's operations), then: −1 where the hard
    stops are on (``stops``) and some q_i lies outside [lo_i, hi_i] (the caller applies
    them; a NaN passes, as in the plant); else the fastest |q̇_i| [rad/s] where every entry
    is finite and within ``vmax`` [rad/s]; else −2 (the caller checks the state, which
    names the quantity)."""
    hit = False
    ok = True
    speed = 0.0
    for j in range(q.shape[0]):
        v = qd[j] + dt * qdd[j]
        x = q[j] + dt * v
        qd[j] = v
        q[j] = x
        if stops and (x < lo[j] or x > hi[j]):
            hit = True
        a = abs(v)
        if not (math.isfinite(x) and a <= vmax):
            ok = False
        elif a > speed:
            speed = a
    if hit:
        return -1.0
    return speed if ok else -2.0
