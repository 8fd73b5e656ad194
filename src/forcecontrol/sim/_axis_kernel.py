"""The compiled loop of :mod:`forcecontrol.sim.axis_loop` (numba, the optional extra
``forcecontrol[fast]``; imported only when it is used).

:func:`run_axis` is :func:`~forcecontrol.sim.simulate` for the one structure that module
carries — a linear axis or one planar link on a moving spring plane or rigid plane, under
explicit or disturbance-feedback force control — written in scalar floats: the same closed forms, in the
order the reference loop evaluates them (its modules named at each step below), so that the
two agree to round-off (tests: every column to 1e-9 of its scale). Where the run would leave
that structure (an event the reference loop handles: a rejected sample, a clipped command,
a stop, a divergence, more substeps) it stops, and the step and the reason's code
(:data:`REASONS`) are returned: the caller then runs the reference loop.
"""

from __future__ import annotations

import math

import numpy as np
from numba import njit

from ._batched_kernel import _guard

#: the reasons a run leaves the compiled loop, by code (1-based; 0: it ran to the end)
REASONS = (
    "a joint this fast raises the 'auto' substeps",
    "a contact force non-finite or beyond sim.force_limit",
    "a contact force beyond sim.contact_force_stop",
    "the sensor guard rejects a force sample",
    "the measured force reaches the safety layer's force limit (safety stop)",
    "the sensor guard rejects an acceleration sample",
    "the command leaves the safety layer's fast path (a clip, a hard limit or a non-finite torque)",
    "the link cannot press along the normal (nᵀ J = 0)",
    "a joint reaches its stop",
    "the state diverges",
)


@njit(cache=True, error_model="numpy")
def _kin(robot, q, qd):  # pragma: no cover - compiled
    """The one-joint robot at (q, q̇): the tip frame's p (3), J_v (3), J̇q̇ (3) and v = J_v q̇
    (3) in W, M, 1/√M, τ_bias and g, and the frame's rotation about z (cos, sin), as one
    tuple of floats.

    robot[0] = 0, a linear axis (``robots.linear_axis``): (0, 1/√m, b, g, axis (3), origin
    (3), q_lo, q_hi, m): p = origin + q axis, J_v = axis, J̇q̇ = 0, M = m, τ_bias = b q̇ + g,
    R = I. robot[0] = 1, one planar link (``robots.planar``, ``PlanarArm._closed_forms`` for
    n = 1): (1, L, m, c, I, damping, g_x, g_y, r_x, r_y, q_lo, q_hi, 0), the frame at the
    offset r on the link."""
    if robot[0] == 0.0:
        a0, a1, a2 = robot[4], robot[5], robot[6]
        return (robot[7] + q * a0, robot[8] + q * a1, robot[9] + q * a2, a0, a1, a2, 0.0, 0.0, 0.0,
                a0 * qd, a1 * qd, a2 * qd, robot[12], robot[1], robot[2] * qd + robot[3], robot[3], 1.0, 0.0)
    m, c_com, inertia, damping = robot[2], robot[3], robot[4], robot[5]
    gx, gy, rx, ry = robot[6], robot[7], robot[8], robot[9]
    th = 0.0 + q
    td = 0.0 + qd
    c, s = math.cos(th), math.sin(th)
    pcx = 0.0 + c_com * c
    pcy = 0.0 + c_com * s
    w2 = c_com * td * td
    acx = 0.0 - w2 * c - gx
    acy = 0.0 - w2 * s - gy
    jx, jy = 0.0 - pcy, pcx - 0.0
    bias = 0.0 + m * (jx * acx + jy * acy)
    g = 0.0 - m * (jx * gx + jy * gy)
    M = 0.0 + (m * (jx * jx + jy * jy) + inertia)
    bias += damping * qd
    wx, wy = c * rx - s * ry, s * rx + c * ry
    px, py = 0.0 + wx, 0.0 + wy
    J0, J1 = 0.0 - py, px - 0.0
    w2 = td * td
    return (px, py, 0.0, J0, J1, 0.0, 0.0 - w2 * wx, 0.0 - w2 * wy, 0.0,
            0.0 + J0 * qd, 0.0 + J1 * qd, 0.0, M, 1.0 / math.sqrt(M), bias, g, c, s)


@njit(cache=True, error_model="numpy")
def _qdd(robot, contact, q, qd, tau, s, sd, sdd, wb):  # pragma: no cover - compiled
    """(q̈ [m/s² or rad/s²], f [N], Φ [m]) of the robot at (q, q̇) under the applied τ [N or
    N m] with the plane at (s, ṡ, s̈) [m, m/s, m/s²]; f is the spring's normal force (0 out
    of contact) or the constraint's multiplier λ, wb Baumgarte's rate ω_b [1/s].

    Spring (``PlaneContact`` with ``LinearSpring``): δ = nᵀ(p − c) − s, f = k δ for δ > 0,
    q̈ = ((τ − J_vᵀ(f n)) − τ_bias) / M (``Plant._qdd_at_origins``, ``forward_dynamics_at``).
    Rigid plane (``PlaneConstraint``, one row, ``sim.plant._plane_row_one_joint``):
    Φ = nᵀ(p − c) − s, Φ̇ = nᵀṗ − ṡ, A = nᵀJ_v, b_r = −nᵀJ̇q̇ + s̈ − 2 ω_b Φ̇ − ω_b² Φ, then
    ``_solve_one_joint``: with r = 1/√M, λ = (b_r − A M⁻¹(τ − τ_bias)) / (A M⁻¹ A),
    q̈ = M⁻¹(τ − τ_bias) + M⁻¹A λ."""
    p0, p1, p2, J0, J1, J2, jd0, jd1, jd2, v0, v1, v2, _, m_r, bias, _, _, _ = _kin(robot, q, qd)
    n0, n1, n2, c0, c1, c2, k = contact[1], contact[2], contact[3], contact[4], contact[5], contact[6], contact[7]
    dist = (0.0 + n0 * (p0 - c0) + n1 * (p1 - c1) + n2 * (p2 - c2)) - s
    if contact[0] == 0.0:  # the spring plane
        if dist > 0.0:
            f = k * dist
            reaction = 0.0 + J0 * (f * n0) + J1 * (f * n1) + J2 * (f * n2)
            return ((tau - reaction) - bias) * m_r * m_r, f, dist
        return (tau - bias) * m_r * m_r, 0.0, dist
    phid = (0.0 + n0 * v0 + n1 * v1 + n2 * v2) + -sd
    A = 0.0 + n0 * J0 + n1 * J1 + n2 * J2
    b_row = (0.0 + -n0 * jd0 + -n1 * jd1 + -n2 * jd2) - -sdd - 2.0 * wb * phid - wb * wb * dist
    minv_rhs = (tau - bias) * m_r * m_r
    minv_at = A * m_r * m_r
    r2 = 1.0 / math.sqrt(A * minv_at)
    lam = (b_row - A * minv_rhs) * r2 * r2
    return minv_rhs + minv_at * lam, lam, dist


@njit(cache=True, error_model="numpy")
def run_axis(robot, model, contact, ctrl, sensor, Z, S, h_d, safety, act, sim, q0, qd0, tau0,
             Q, QD, TC, TA, P, CS, HT, PHI, HM, AM, INT, XI, out):  # pragma: no cover - compiled
    """Run the loop for ``Q.shape[0]`` control steps, writing the logs; where it leaves the
    structure, ``out = (step, code)`` (:data:`REASONS`) and nothing after that step is read.

    robot, model: the plant's and the controller's one-joint robots (:func:`_kin`); contact:
    (kind 0 spring / 1 rigid, n (3), point (3), k); ctrl: (kind 0 explicit / 1 disturbance
    feedback, n (3), K_f or K_p, K_i, K_d, nonlinear); sensor: (α_f, d_f, noisy, bias (6),
    noise (6), has an accelerometer, α_a, d_a); Z (T, 6) the force sensor's standard
    normals; S (T, n, stages, 3) the plane's (s, ṡ, s̈) at each physics step's stages; h_d
    (T, 6) the desired wrenches; safety: (f_r², m_r², f_l², jump floor, force-rate limit,
    a_r², B, τ̇_max, rate on); act: (|τ| limit, lagged, γ, β, delay); sim: (dt, dt_phys,
    substeps, rk4, v_max, f_max, f_stop, ω·dt target, base substeps, auto); q0, qd0, tau0
    floats; the logs Q, QD, TC, TA, PHI, INT, XI (T,), P, AM (T, 3), CS (T, 2) the tip's
    (cos, sin), HT, HM (T, 6)."""
    steps = Q.shape[0]
    q_lo, q_hi = robot[10], robot[11]
    n0, n1, n2 = contact[1], contact[2], contact[3]
    rigid = contact[0] == 1.0
    kind = ctrl[0]
    cn0, cn1, cn2 = ctrl[1], ctrl[2], ctrl[3]
    K_p, K_i, K_d, nonlinear = ctrl[4], ctrl[5], ctrl[6], ctrl[7] != 0.0
    alpha_f, d_f, noisy = sensor[0], int(sensor[1]), sensor[2] != 0.0
    has_acc, alpha_a, d_a = sensor[15] != 0.0, sensor[16], int(sensor[17])
    fr2, mr2, fl2, jump_floor, force_rate, ar2 = safety[0], safety[1], safety[2], safety[3], safety[4], safety[5]
    B_fast, rate_max, rate_on = safety[6], safety[7], safety[8] != 0.0
    lim, lagged, gamma, beta, d_u = act[0], act[1] != 0.0, act[2], act[3], int(act[4])
    dt, dtp, nsub, rk4 = sim[0], sim[1], int(sim[2]), sim[3] != 0.0
    vmax, fmax, fstop, omega_dt, base, auto = sim[4], sim[5], sim[6], sim[7], sim[8], sim[9] != 0.0
    wb = 0.2 / dtp
    half = 0.5 * dtp
    sixth = dtp / 6.0
    ring_f = np.zeros((d_f + 1, 6))  # the delay lines' samples (k mod (d + 1))
    ring_a = np.zeros((d_a + 1, 3))
    ring_u = np.full(d_u + 1, tau0)  # the actuators' delay line starts full of τ0 (Actuators.reset)
    y_f = np.zeros(6)  # the low-pass filters' states
    y_a = np.zeros(3)
    r = np.zeros(6)
    good = np.zeros(6)
    hm = np.zeros(6)  # the measured wrench, for the guard
    q, qd = q0, qd0
    held = lag = tau0  # the torque applied over the last physics step, and the lag's state
    speed = abs(qd)
    t_good = 0.0
    good_n = 0.0
    have_good = False
    t_prev = 0.0
    e_prev = 0.0
    integral = 0.0
    tau_prev = 0.0
    for k in range(steps):
        t = k * dt
        if auto and math.ceil(speed * dt / omega_dt - 1e-9) > base:
            out[0], out[1] = k, 1
            return
        # the plant's terms at t_k and, for the accelerometer and the rigid plane, q̈ under
        # the torque being applied (simulate: plant.terms, _accelerations)
        s, sd, sdd = S[k, 0, 0, 0], S[k, 0, 0, 1], S[k, 0, 0, 2]
        p0, p1, p2, J0, J1, J2, jd0, jd1, jd2, _, _, _, _, _, _, _, cth, sth = _kin(robot, q, qd)
        qdd, f, dist = _qdd(robot, contact, q, qd, held, s, sd, sdd, wb)
        if rigid:  # the constraint's wrench [−n λ; 0]
            h0, h1, h2 = 0.0 + -n0 * f, 0.0 + -n1 * f, 0.0 + -n2 * f
        else:  # the spring's f n
            h0, h1, h2 = f * n0, f * n1, f * n2
        worst = max(abs(h0), abs(h1), abs(h2)) * (math.sqrt(3.0) * (1.0 + 1e-12))
        if not worst < fmax:
            out[0], out[1] = k, 2
            return
        if fstop < math.inf and not worst < fstop:
            out[0], out[1] = k, 3
            return
        # the force sensor (sensors.ForceSensor): the reaction in S, r = −Rᵀ h + bias
        # (+ noise), low-pass, delay, then h = −R r with the present R
        if robot[0] == 0.0:  # R = I: −(h + 0)
            r[0], r[1], r[2], r[3], r[4], r[5] = -(h0 + 0.0), -(h1 + 0.0), -(h2 + 0.0), -0.0, -0.0, -0.0
        else:
            r[0], r[1], r[2] = -(cth * h0 + sth * h1 + 0.0 * h2), -(-sth * h0 + cth * h1 + 0.0 * h2), \
                -(0.0 * h0 + 0.0 * h1 + 1.0 * h2)
            r[3], r[4], r[5] = -0.0, -0.0, -0.0
        for i in range(6):
            r[i] += sensor[3 + i]
        if noisy:
            for i in range(6):
                r[i] = r[i] + Z[k, i] * sensor[9 + i]
        if alpha_f != 1.0:
            if k == 0:
                y_f[:] = r
            else:
                for i in range(6):
                    y_f[i] = y_f[i] + alpha_f * (r[i] - y_f[i])
            r[:] = y_f
        if d_f > 0:
            if k == 0:
                for j in range(d_f + 1):
                    ring_f[j] = r
            else:
                ring_f[k % (d_f + 1)] = r
            r[:] = ring_f[(k + 1) % (d_f + 1)] if k >= d_f else ring_f[0]
        if robot[0] == 0.0:
            hm0, hm1, hm2, hm3, hm4, hm5 = -(r[0] + 0.0), -(r[1] + 0.0), -(r[2] + 0.0), -(r[3] + 0.0), \
                -(r[4] + 0.0), -(r[5] + 0.0)
        else:
            hm0, hm1, hm2 = -(cth * r[0] - sth * r[1] + 0.0 * r[2]), -(sth * r[0] + cth * r[1] + 0.0 * r[2]), \
                -(0.0 * r[0] + 0.0 * r[1] + 1.0 * r[2])
            hm3, hm4, hm5 = -(cth * r[3] - sth * r[4] + 0.0 * r[5]), -(sth * r[3] + cth * r[4] + 0.0 * r[5]), \
                -(0.0 * r[3] + 0.0 * r[4] + 1.0 * r[5])
        # the accelerometer: p̈ = J_v q̈ + J̇q̇, low-pass, delay
        am0 = am1 = am2 = 0.0
        if has_acc:
            x0, x1, x2 = J0 * qdd + jd0, J1 * qdd + jd1, J2 * qdd + jd2
            if alpha_a != 1.0:
                if k == 0:
                    y_a[0], y_a[1], y_a[2] = x0, x1, x2
                else:
                    y_a[0] = y_a[0] + alpha_a * (x0 - y_a[0])
                    y_a[1] = y_a[1] + alpha_a * (x1 - y_a[1])
                    y_a[2] = y_a[2] + alpha_a * (x2 - y_a[2])
                x0, x1, x2 = y_a[0], y_a[1], y_a[2]
            if d_a > 0:
                if k == 0:
                    for j in range(d_a + 1):
                        ring_a[j, 0], ring_a[j, 1], ring_a[j, 2] = x0, x1, x2
                else:
                    j = k % (d_a + 1)
                    ring_a[j, 0], ring_a[j, 1], ring_a[j, 2] = x0, x1, x2
                j = (k + 1) % (d_a + 1) if k >= d_a else 0
                x0, x1, x2 = ring_a[j, 0], ring_a[j, 1], ring_a[j, 2]
            am0, am1, am2 = x0, x1, x2
        # the sensor guard (control.safety.SafetyLayer.screen): range, then the jump test
        hm[0], hm[1], hm[2], hm[3], hm[4], hm[5] = hm0, hm1, hm2, hm3, hm4, hm5
        ok, f2, hn = _guard(hm, good, have_good, good_n, t, t_good, fr2, mr2, jump_floor, force_rate)
        if not ok:
            out[0], out[1] = k, 4
            return
        if f2 >= fl2:
            out[0], out[1] = k, 5
            return
        good[:] = hm
        good_n, t_good, have_good = hn, t, True
        if has_acc and not (am0 * am0 + am1 * am1 + am2 * am2 <= ar2):
            out[0], out[1] = k, 6
            return
        # the law on the normal component F = nᵀh of the readings (control.explicit,
        # control.constrained_link), on the model's state at the readings (ideal encoders);
        # ė and the integral's step 0 on the first step
        F = 0.0 + cn0 * hm0 + cn1 * hm1 + cn2 * hm2
        F_d = 0.0 + cn0 * h_d[k, 0] + cn1 * h_d[k, 1] + cn2 * h_d[k, 2]
        e = F_d - F
        if k == 0:
            step_dt, de = 0.0, 0.0
        else:
            step_dt = t - t_prev
            de = (e - e_prev) / step_dt if step_dt > 0.0 else 0.0
        t_prev, e_prev = t, e
        integral += step_dt * e
        _, _, _, mJ0, mJ1, mJ2, mjd0, mjd1, mjd2, _, _, _, mM, _, mbias, mg, _, _ = _kin(model, q, qd)
        xi = 0.0
        if kind == 0.0:  # ExplicitForceControl: τ = J_vᵀ (u n) + g, u = K_f e + K_i ∫e + K_d ė
            u = K_p * e + K_i * integral + K_d * de
            tau = (0.0 + mJ0 * (u * cn0) + mJ1 * (u * cn1) + mJ2 * (u * cn2)) + mg
        else:  # DisturbanceFeedbackForceControl, eq. 9
            J_n = 0.0 + cn0 * mJ0 + cn1 * mJ1 + cn2 * mJ2
            if abs(J_n) < 1e-9:
                out[0], out[1] = k, 8
                return
            b_tau = 1.0 / J_n
            if nonlinear:
                s_dd = 0.0 + cn0 * am0 + cn1 * am1 + cn2 * am2
                acc = (s_dd - (0.0 + cn0 * mjd0 + cn1 * mjd1 + cn2 * mjd2)) / J_n
                xi = -(mbias + mM * acc) / J_n
            tau = (F_d + K_p * e + K_i * integral + K_d * de - xi) / b_tau
        # the safety layer's fast path (SafetyLayer.limit): else the reference loop clips
        within = abs(tau) <= B_fast
        if within and k > 0 and rate_on:
            within = abs(tau - tau_prev) <= rate_max * (t - (k - 1) * dt)
        if not within:
            out[0], out[1] = k, 7
            return
        tau_prev = tau
        # the log row
        Q[k], QD[k], TC[k], TA[k] = q, qd, tau, held
        P[k, 0], P[k, 1], P[k, 2] = p0, p1, p2
        CS[k, 0], CS[k, 1] = cth, sth
        HT[k, 0], HT[k, 1], HT[k, 2] = h0, h1, h2
        PHI[k] = dist
        HM[k, 0], HM[k, 1], HM[k, 2], HM[k, 3], HM[k, 4], HM[k, 5] = hm0, hm1, hm2, hm3, hm4, hm5
        AM[k, 0], AM[k, 1], AM[k, 2] = am0, am1, am2
        INT[k], XI[k] = integral, xi
        # the actuators (sim.actuators.Actuators: the delay, the clip, then the lag, whose
        # exact mean over each physics step is the torque held over it, simulate's tau_applied)
        if d_u > 0:
            ring_u[k % (d_u + 1)] = tau
            tau = ring_u[(k + 1) % (d_u + 1)]
        target = min(max(tau, -lim), lim)
        if not lagged:
            lag = target
        for j in range(nsub):
            if lagged:
                held = lag + beta * (target - lag)
                lag = lag + gamma * (target - lag)
            else:
                held = lag
            k1, _, _ = _qdd(robot, contact, q, qd, held, S[k, j, 0, 0], S[k, j, 0, 1], S[k, j, 0, 2], wb)
            if not rk4:  # semi-implicit Euler (Plant.step)
                qd_new = qd + dtp * k1
                q_new = q + dtp * qd_new
            else:  # classical Runge–Kutta 4 (Plant._rk4_one_joint)
                qd2 = qd + half * k1
                k2, _, _ = _qdd(robot, contact, q + half * qd, qd2, held, S[k, j, 1, 0], S[k, j, 1, 1],
                                S[k, j, 1, 2], wb)
                qd3 = qd + half * k2
                k3, _, _ = _qdd(robot, contact, q + half * qd2, qd3, held, S[k, j, 1, 0], S[k, j, 1, 1],
                                S[k, j, 1, 2], wb)
                qd4 = qd + dtp * k3
                k4, _, _ = _qdd(robot, contact, q + dtp * qd3, qd4, held, S[k, j, 2, 0], S[k, j, 2, 1],
                                S[k, j, 2, 2], wb)
                q_new = q + sixth * (qd + 2.0 * qd2 + 2.0 * qd3 + qd4)
                qd_new = qd + sixth * (k1 + 2.0 * k2 + 2.0 * k3 + k4)
            if q_new < q_lo or q_new > q_hi:  # a hard stop: the reference loop's Plant._joint_stops
                out[0], out[1] = k, 9
                return
            q, qd = q_new, qd_new
        speed = abs(qd)
        if not (math.isfinite(q) and math.isfinite(qd) and speed <= vmax):
            out[0], out[1] = k, 10
            return
    out[0], out[1] = steps, 0
