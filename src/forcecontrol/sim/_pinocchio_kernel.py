"""The compiled control instant of :mod:`forcecontrol.sim.pinocchio_loop` (numba, the
optional extra ``forcecontrol[fast]``; imported only when it is used).

:func:`control_instant` is what :func:`~forcecontrol.sim.simulate` does at one control
instant between the plant's kinematics and its physics steps, for the structure that module
carries, written in loops: the contact forces' checks, the force sensor (bias, noise,
low-pass, delay), the sensor guard, impedance control with force measurement (the law of
``ImpedanceControl``'s compiled path, :func:`forcecontrol.control.impedance._law_kernel`,
eqs 41, 42, 10), the safety layer's effort and rate limits (their clips counted as
``SafetyLayer.limit`` counts them), the actuators' effort limit and the log's row. The
Pinocchio calls (the plant's frames, the controller's model, the articulated-body
algorithm) stay in Python, around it; the physics steps' arithmetic is the plant's compiled
step's (:mod:`._plane_kernel`).

Its sums run in another order than the reference loop's BLAS products (the sensor's
rotations, the law): the two agree to round-off. Where the run would leave the structure (a
rejected sample, a safety stop, a hard limit, a non-finite torque, a singular task
Jacobian, a contact force beyond a bound) it returns the reason's code (:data:`REASONS`):
the caller then runs the reference loop.
"""

from __future__ import annotations

import math
import types

import numpy as np
from numba import njit

from ..control.impedance import _law_kernel
from ._batched_kernel import _guard
from ._plane_kernel import net_torque

#: the reasons a run leaves the compiled loop, by code (1-based; 0: the instant ran)
REASONS = (
    "a contact force non-finite or beyond sim.force_limit",
    "a contact force beyond sim.contact_force_stop",
    "the sensor guard rejects a force sample",
    "the measured force reaches the safety layer's force limit (safety stop)",
    "the task Jacobian is singular, or J Jᵀ + λ² I not positive definite",
    "the command is not finite or beyond the safety layer's hard limit",
)


def _renamed(function, name: str):
    """``function`` under another name: numba's cache keys a compiled function by its file,
    name and argument types, not by its compilation options, so a second compilation of
    one function with other options takes a name of its own."""
    copy = types.FunctionType(function.__code__, function.__globals__, name, function.__defaults__,
                              function.__closure__)
    copy.__qualname__ = name
    return copy


# the law, compiled here with numpy's error model: a division by zero gives inf or NaN (a
# non-finite torque, which leaves the loop), not Python's ZeroDivisionError
_law = njit(cache=True, error_model="numpy")(_renamed(_law_kernel, "_law_kernel_numpy_errors"))


@njit(cache=True, error_model="numpy")
def control_instant(k, t, q, qd, W, feel, H_S, M, nle, F, H, J, Jdqd, P_D, V_D, A_D, R_D, W_D, WD_D, G, rows,
                    q_null, law_params, sensor, Z, FILT, guard, safety, prev, clips, tau_applied, TC, TA, Q, QD,
                    HM, HT, CE, CR, limits, R_c, reacting, plant_damping, tau_net):  # pragma: no cover - compiled
    """Control instant ``k`` at t [s] (t_k = k Δt): 0, with the command in ``TC[k]`` and
    ``tau_applied`` set to what the actuators apply over the physics steps that follow; or
    the code of the reason the run leaves the loop (:data:`REASONS`), nothing past the
    instant's start then to be read.

    q [rad], q̇ [rad/s] (n,) the state (the ideal encoders' readings); W (m, 6) [N, N m] the
    contacts' wrenches at t_k in W (the plant's), ``feel`` (m,) how many times the force
    sensor feels each (0, or 1 per time its spec names it; all at its frame), H_S (4, 4) the sensor frame's placement in W; M, nle, F, H, J,
    J̇q̇: the controller's model at (q, q̇) (``PinocchioRobot.law_arrays``); P_D … WD_D the
    reference at every instant; G, rows, q_null, law_params: the law's gains
    (:func:`~forcecontrol.control.impedance._law_kernel`); sensor: (low-pass α, delay in
    samples, noisy, bias (6), noise (6)), Z (T, 6) its standard normals, FILT (T, 6) the
    filtered readings so far (the delay line's memory); guard: (has a good reading, its norm,
    its time, the reading (6)); safety: (f_r², m_r², f_l², jump floor, force-rate limit,
    rate limited), then per joint the fast bound B, the effort limit L, the hard limit H and
    the rate limit R̊ (4 n); prev: (has a previous command, its time, the command (n)); clips
    (2, n) the effort and rate clips so far; limits: (f_max, f_stop, the actuators' |τ| (n)).
    The log's rows written: TC, TA, Q, QD (T, n), HM (T, 6), HT (T, m, 6), CE, CR (T, n).
    Last, the net torque of the first physics step, ``tau_net`` (n,) [N m]: the applied
    torque less the contacts' reaction R_c = Σ J_iᵀ h_i at t_k where ``reacting``
    (``_plane_kernel.contact_reaction``) and the plant's joint damping F q̇
    (``_plane_kernel.net_torque``)."""
    n = q.shape[0]
    m = W.shape[0]
    fmax, fstop = limits[0], limits[1]
    # the contacts' forces against the divergence bound and the plant's hard bound
    # (simulate's _check_forces: |f| ≤ √3 max_j |f_j|, with room for the norm's rounding)
    worst = 0.0
    for i in range(m):
        s6 = W[i, 0] + W[i, 1] + W[i, 2] + W[i, 3] + W[i, 4] + W[i, 5]
        if not math.isfinite(s6):
            return 1
        worst = max(worst, abs(W[i, 0]), abs(W[i, 1]), abs(W[i, 2]))
        for c in range(6):
            HT[k, i, c] = W[i, c]
    worst *= math.sqrt(3.0) * (1.0 + 1e-12)
    if not worst < fmax:
        return 1
    if fstop < math.inf and not worst < fstop:
        return 2
    # the force sensor: the wrench it feels (0 + Σ h_i), read in S as r = −Rᵀ h + bias + noise,
    # low-passed and delayed, then back to h = −R r in W (ForceSensor.measure)
    h = np.zeros(6)
    for i in range(m):
        if feel[i] != 0.0:
            for c in range(6):
                h[c] += feel[i] * W[i, c]
    r = np.empty(6)
    for half in range(2):
        o = 3 * half
        for a in range(3):
            r[o + a] = -(H_S[0, a] * h[o] + H_S[1, a] * h[o + 1] + H_S[2, a] * h[o + 2]) + sensor[3 + o + a]
    if sensor[2] != 0.0:
        for c in range(6):
            r[c] = r[c] + Z[k, c] * sensor[9 + c]
    alpha, delay = sensor[0], int(sensor[1])
    if alpha != 1.0:  # y_k = y_{k−1} + α (x_k − y_{k−1}), from y_0 = x_0
        if k > 0:
            for c in range(6):
                r[c] = FILT[k - 1, c] + alpha * (r[c] - FILT[k - 1, c])
    for c in range(6):
        FILT[k, c] = r[c]
    kd = k - delay if k >= delay else 0
    hm = np.empty(6)
    for half in range(2):
        o = 3 * half
        for a in range(3):
            hm[o + a] = -(H_S[a, 0] * FILT[kd, o] + H_S[a, 1] * FILT[kd, o + 1] + H_S[a, 2] * FILT[kd, o + 2])
    # the sensor guard (SafetyLayer.screen): in range, and within the jump allowed since the last good reading
    ok, f2, hn = _guard(hm, guard[3:9], guard[0] != 0.0, guard[1], t, guard[2], safety[0], safety[1], safety[3],
                        safety[4])
    if not ok:
        return 3
    if f2 >= safety[2]:
        return 4
    guard[0], guard[1], guard[2] = 1.0, hn, t
    for c in range(6):
        guard[3 + c] = hm[c]
        HM[k, c] = hm[c]
    # the law (eqs 41, 42, 10)
    tau, status = _law(q, qd, M, nle, F, H, J, Jdqd, hm, P_D[k], V_D[k], A_D[k], R_D[k], W_D[k], WD_D[k], G, rows,
                       q_null, law_params)
    if status != 0:
        return 5
    # the safety layer (SafetyLayer.limit): the fast test, else the hard limit, the effort clip and the rate limit
    first = prev[0] == 0.0
    dt = t - prev[1]
    rated = safety[5] != 0.0
    total = 0.0
    within = True
    for i in range(n):
        x = tau[i]
        total += x
        if not abs(x) <= safety[6 + i]:
            within = False
        elif rated and not first and not abs(x - prev[2 + i]) <= safety[6 + 3 * n + i] * dt:
            within = False
    if not within:
        if not math.isfinite(total):
            return 6
        for i in range(n):
            x = tau[i]
            L, R = safety[6 + n + i], safety[6 + 3 * n + i]
            if abs(x) > safety[6 + 2 * n + i]:
                return 6
            if x > L or x < -L:
                x = L if x > 0 else -L
                clips[0, i] += 1.0
            if not first:
                p = prev[2 + i]
                d = R * dt
                if x > p + d or x < p - d:
                    x = p + d if x > p else p - d
                    clips[1, i] += 1.0
            tau[i] = x
    prev[0], prev[1] = 1.0, t
    # the log's row, then the actuators: the command clipped at their effort limit
    for i in range(n):
        prev[2 + i] = tau[i]
        TC[k, i] = tau[i]
        TA[k, i] = tau_applied[i]
        Q[k, i] = q[i]
        QD[k, i] = qd[i]
        CE[k, i] = clips[0, i]
        CR[k, i] = clips[1, i]
        lim = limits[2 + i]
        tau_applied[i] = min(max(tau[i], -lim), lim)
    net_torque(tau_applied, R_c, reacting, plant_damping, qd, tau_net)
    return 0
