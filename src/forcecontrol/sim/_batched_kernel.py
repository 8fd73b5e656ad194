"""The compiled path of :func:`~forcecontrol.sim.batched.simulate_batched` (numba, the
optional extra ``forcecontrol[fast]``; imported only when it is used).

:func:`run_variants` is the batched simulator's loop written per variant in scalar floats:
the same closed forms of the 2-link arm, the same Kelvin–Voigt contact, force sensor (bias,
noise, delay), sensor guard, impedance law (Siciliano & Villani 2000, eqs 41, 42, 10),
safety-layer clipping, actuator clip and semi-implicit Euler substeps, each operation in the
order the array path of :mod:`forcecontrol.sim.batched` evaluates it (whose docstring states
the model), so that the two agree to round-off (tests: 1e-12). A variant that leaves the
batched model stops there: its escape step and reason code are returned (the reasons of
:data:`REASONS`, checked in the array path's order).
"""

from __future__ import annotations

import math

import numpy as np
from numba import njit

#: the escape reasons, by code (1-based; 0: the variant ran to the end), as the array path
#: words them; ``ESCAPE_AFTER_STEP`` marks those timed at the end of the control step
REASONS = (
    "a joint this fast raises the 'auto' substeps",
    "a contact force non-finite or beyond sim.force_limit",
    "a contact force beyond sim.contact_force_stop",
    "the sensor guard rejects a force sample",
    "the measured force reaches the safety layer's force limit (safety stop)",
    "a non-finite torque command",
    "a torque command beyond the hard limit (safety stop)",
    "a joint reaches its stop",
    "the state diverges",
)
ESCAPE_AFTER_STEP = (9,)


@njit(cache=True)
def _tool(L1, rx, ry, q0, q1, qd0, qd1):  # pragma: no cover - compiled
    """The arm's kinematics and the tool's (``_Arm.kinematics`` then ``_Arm.tool``)."""
    th2 = q0 + q1
    td1 = qd0
    td2 = qd0 + qd1
    c1 = math.cos(q0)
    s1 = math.sin(q0)
    c2 = math.cos(th2)
    s2 = math.sin(th2)
    w2 = L1 * td1 * td1
    ox2 = L1 * c1
    oy2 = L1 * s1
    ax2 = -(w2 * c1)
    ay2 = -(w2 * s1)
    wx = c2 * rx - s2 * ry
    wy = s2 * rx + c2 * ry
    px = ox2 + wx
    py = oy2 + wy
    J00 = -py
    J01 = oy2 - py
    J10 = px
    J11 = px - ox2
    w2t = td2 * td2
    vx = J00 * qd0 + J01 * qd1
    vy = J10 * qd0 + J11 * qd1
    return (c1, s1, c2, s2, td1, td2, ox2, oy2, px, py, J00, J01, J10, J11,
            ax2 - w2t * wx, ay2 - w2t * wy, vx, vy, ax2, ay2)


@njit(cache=True)
def _dynamics(c1, s1, c2, s2, td1, td2, ox2, oy2, ax2, ay2, qd0, qd1,
              cc1, cc2, d1, d2, gx, gy, m1, m2, I1, I2):  # pragma: no cover - compiled
    """(M_11, M_12, M_22, τ_bias,1, τ_bias,2) as ``_Arm.dynamics``."""
    px = cc1 * c1
    py = cc1 * s1
    w2 = cc1 * td1 * td1
    acx = -(w2 * c1)
    acy = -(w2 * s1)
    grav = gx != 0.0 or gy != 0.0
    if grav:
        acx = acx - gx
        acy = acy - gy
    jx = -py
    jy = px
    h1 = m1 * (jx * acx + jy * acy)
    M11 = m1 * (jx * jx + jy * jy) + I1
    px = ox2 + cc2 * c2
    py = oy2 + cc2 * s2
    w2 = cc2 * td2 * td2
    acx = ax2 - w2 * c2
    acy = ay2 - w2 * s2
    if grav:
        acx = acx - gx
        acy = acy - gy
    jx = -py
    jy = px
    kx = oy2 - py
    ky = px - ox2
    h1 = h1 + m2 * (jx * acx + jy * acy)
    M11 = M11 + (m2 * (jx * jx + jy * jy) + I2)
    M12 = m2 * (jx * kx + jy * ky) + I2
    h2 = m2 * (kx * acx + ky * acy)
    M22 = m2 * (kx * kx + ky * ky) + I2
    if d1 != 0.0:
        h1 = h1 + d1 * qd0
    if d2 != 0.0:
        h2 = h2 + d2 * qd1
    return M11, M12, M22, h1, h2


@njit(cache=True)
def _guard(h, good, have_good, good_n, t, t_good, fr2, mr2, jump_floor, force_rate):  # pragma: no cover - compiled
    """(accepted, f², ‖h‖) of the sensor guard's screen of a wrench reading h (6,) [N, N m]
    at t [s] (``SafetyLayer.screen``): within the range (f² ≤ f_r², m² ≤ m_r²) and, after a
    good reading ``good`` (6,) of norm ``good_n`` at ``t_good``, within the jump allowed
    since, ``‖h − good‖ ≤ jump_floor + force_rate (t − t_good)`` (tested exactly only where
    ‖h‖ + ‖good‖ exceeds it)."""
    f2 = h[0] * h[0] + h[1] * h[1] + h[2] * h[2]
    m2 = h[3] * h[3] + h[4] * h[4] + h[5] * h[5]
    ok = (f2 <= fr2) and (m2 <= mr2)
    hn = math.sqrt(f2 + m2)
    if ok and have_good:
        allow = jump_floor + force_rate * (t - t_good)
        if not hn + good_n <= allow:
            dist2 = 0.0
            for i in range(6):
                dist2 += (h[i] - good[i]) ** 2
            ok = dist2 <= allow * allow
    return ok, f2, hn


@njit(cache=True, error_model="numpy")
def _solve2(a11, a12, a21, a22, b1, b2):  # pragma: no cover - compiled
    # numpy's division (a singular matrix gives inf or nan, as on the array path, whose
    # non-finite torque then leaves the batch), not Python's ZeroDivisionError
    det = a11 * a22 - a12 * a21
    return (b1 * a22 - a12 * b2) / det, (a11 * b2 - a21 * b1) / det


@njit(cache=True)
def run_variants(arm, masses, model_masses, KMi, KD, KP, contact, noise, bias, Z, noisy, p_d, v_d, a_d,
                 sub, dt, delay, safety, L_eff, R_eff, H, B_fast, act_lim, q_lo, q_hi, limits, q0, tau0,
                 Q, QD, TC, TA, P, CS, FN, HM, CE, CR, esc_step, esc_code):  # pragma: no cover - compiled
    """Run each variant b of the batch for ``steps`` control steps, writing its logs (B, T, ·)
    and, where it leaves the model, ``esc_step[b]`` and ``esc_code[b]`` (:data:`REASONS`).

    arm: (L1, c1, c2, d1, d2, gx, gy, rx, ry); masses: (m1, m2, I1, I2) of the plant;
    model_masses (B, 4) of each controller's model (m1, m2, I1, I2); KMi, KD, KP (B, 2, 2);
    contact (B, 9): k, d, n_x, n_y, n_z, the plane's point as the array path takes it
    (p_x, p_y, −p_z), and the 'auto' substeps' joint-speed cap [rad/s]; noise, bias (B, 6);
    Z (T, B, 6) the standard normals, noisy (B,) whether Z is added; p_d, v_d, a_d (T, B, 3);
    sub (B,) physics steps per control step; dt the control period [s]; delay the sensor's
    delay [samples]; safety: (rate_on, f_r², m_r², f_l², jump_floor, force_rate_limit);
    L_eff, R_eff, H, B_fast, act_lim, q_lo, q_hi (2,); limits: (v_max, f_max, f_stop);
    q0, tau0 (2,); the logs Q, QD, TC, TA, P, CS (B, T, 2), FN (B, T), HM (B, T, 6), CE,
    CR (B, T, 2) bool (zero on entry); esc_step, esc_code (B,) int."""
    L1, cc1, cc2, d1, d2, gx, gy, rx, ry = arm[0], arm[1], arm[2], arm[3], arm[4], arm[5], arm[6], arm[7], arm[8]
    m1, m2, I1, I2 = masses[0], masses[1], masses[2], masses[3]
    rate_on = safety[0] != 0.0
    fr2, mr2, fl2, jump_floor, force_rate = safety[1], safety[2], safety[3], safety[4], safety[5]
    vmax, fmax, fstop = limits[0], limits[1], limits[2]
    nB = Q.shape[0]
    steps = Q.shape[1]
    raw = np.zeros((steps, 6))
    r = np.zeros(6)
    h = np.zeros(6)
    good = np.zeros(6)
    T = np.zeros(2)
    X = np.zeros(2)
    prev = np.zeros(2)
    for b in range(nB):
        k_c, d_c = contact[b, 0], contact[b, 1]
        n0, n1, n2 = contact[b, 2], contact[b, 3], contact[b, 4]
        pnt0, pnt1, pz = contact[b, 5], contact[b, 6], contact[b, 7]
        speed_cap = contact[b, 8]
        mh1, mh2, Ih1, Ih2 = model_masses[b, 0], model_masses[b, 1], model_masses[b, 2], model_masses[b, 3]
        dtp = dt / sub[b]
        q_0, q_1 = q0[0], q0[1]
        qd_0, qd_1 = 0.0, 0.0
        ap0, ap1 = tau0[0], tau0[1]
        have_prev = False
        have_good = False
        good_n = 0.0
        t_prev = -math.inf
        code = 0
        for k in range(steps):
            t = k * dt
            if max(abs(qd_0), abs(qd_1)) > speed_cap:
                code = 1
                break
            (c1, s1, c2, s2, td1, td2, ox2, oy2, px, py, J00, J01, J10, J11,
             Jdx, Jdy, vx, vy, ax2, ay2) = _tool(L1, rx, ry, q_0, q_1, qd_0, qd_1)
            delta = n0 * (px - pnt0) + n1 * (py - pnt1) + n2 * pz
            f_n = max(k_c * delta + d_c * (n0 * vx + n1 * vy), 0.0) if delta > 0.0 else 0.0
            if not abs(f_n) <= fmax:
                code = 2
                break
            if f_n > fstop:
                code = 3
                break
            hx, hy, hz = f_n * n0, f_n * n1, f_n * n2
            # the force sensor: r = −Rᵀ h + bias + noise in S, delayed, back to h = −R r in W
            r[0] = -(c2 * hx + s2 * hy)
            r[1] = -(-s2 * hx + c2 * hy)
            r[2] = -hz
            r[3] = -0.0
            r[4] = -0.0
            r[5] = -0.0
            for i in range(6):
                r[i] += bias[b, i]
            if noisy[b]:
                for i in range(6):
                    r[i] += Z[k, b, i] * noise[b, i]
            for i in range(6):
                raw[k, i] = r[i]
            kd = k - delay if k >= delay else 0
            rd0, rd1, rd2, rd3, rd4, rd5 = raw[kd, 0], raw[kd, 1], raw[kd, 2], raw[kd, 3], raw[kd, 4], raw[kd, 5]
            h[0] = -(c2 * rd0 - s2 * rd1)
            h[1] = -(s2 * rd0 + c2 * rd1)
            h[2] = -rd2
            h[3] = -(c2 * rd3 - s2 * rd4)
            h[4] = -(s2 * rd3 + c2 * rd4)
            h[5] = -rd5
            # the sensor guard
            ok, f2, hn = _guard(h, good, have_good, good_n, t, t_prev, fr2, mr2, jump_floor, force_rate)
            if not ok:
                code = 4
                break
            if f2 >= fl2:
                code = 5
                break
            for i in range(6):
                good[i] = h[i]
            good_n = hn
            have_good = True
            # the impedance law on x, y (eq. 42), α = J⁻¹ (a − J̇q̇) (eq. 10), τ (eq. 41)
            e0 = p_d[k, b, 0] - px
            e1 = p_d[k, b, 1] - py
            ed0 = v_d[k, b, 0] - vx
            ed1 = v_d[k, b, 1] - vy
            dr0 = (KD[b, 0, 0] * ed0 + KD[b, 0, 1] * ed1) + (KP[b, 0, 0] * e0 + KP[b, 0, 1] * e1) - h[0]
            dr1 = (KD[b, 1, 0] * ed0 + KD[b, 1, 1] * ed1) + (KP[b, 1, 0] * e0 + KP[b, 1, 1] * e1) - h[1]
            y0 = a_d[k, b, 0] + (KMi[b, 0, 0] * dr0 + KMi[b, 0, 1] * dr1)
            y1 = a_d[k, b, 1] + (KMi[b, 1, 0] * dr0 + KMi[b, 1, 1] * dr1)
            al0, al1 = _solve2(J00, J01, J10, J11, y0 - Jdx, y1 - Jdy)
            M11, M12, M22, hb1, hb2 = _dynamics(c1, s1, c2, s2, td1, td2, ox2, oy2, ax2, ay2, qd_0, qd_1,
                                                cc1, cc2, d1, d2, gx, gy, m1, m2, I1, I2)
            N11, N12, N22, nb1, nb2 = _dynamics(c1, s1, c2, s2, td1, td2, ox2, oy2, ax2, ay2, qd_0, qd_1,
                                                cc1, cc2, d1, d2, gx, gy, mh1, mh2, Ih1, Ih2)
            T[0] = (N11 * al0 + N12 * al1) + nb1 + (J00 * h[0] + J10 * h[1] + h[5])
            T[1] = (N12 * al0 + N22 * al1) + nb2 + (J01 * h[0] + J11 * h[1] + h[5])
            if not (math.isfinite(T[0]) and math.isfinite(T[1])):
                code = 6
                break
            if abs(T[0]) > H[0] or abs(T[1]) > H[1]:
                code = 7
                break
            # the safety layer's fast path, else its clipping joint by joint
            clean = abs(T[0]) <= B_fast[0] and abs(T[1]) <= B_fast[1]
            dtk = t - t_prev
            if rate_on and have_prev:
                for i in range(2):
                    lim = R_eff[i] * dtk if R_eff[i] < math.inf else math.inf
                    clean = clean and abs(T[i] - prev[i]) <= lim
            if not clean:
                for i in range(2):
                    x = min(max(T[i], -L_eff[i]), L_eff[i])
                    CE[b, k, i] = T[i] > L_eff[i] or T[i] < -L_eff[i]
                    if have_prev:
                        d = R_eff[i] * dtk
                        CR[b, k, i] = x > prev[i] + d or x < prev[i] - d
                        if x > prev[i] + d:
                            x = prev[i] + d
                        elif x < prev[i] - d:
                            x = prev[i] - d
                    X[i] = x
                T[0], T[1] = X[0], X[1]
            t_prev = t
            prev[0], prev[1] = T[0], T[1]
            have_prev = True
            # the log row, then the actuators and the physics
            Q[b, k, 0], Q[b, k, 1] = q_0, q_1
            QD[b, k, 0], QD[b, k, 1] = qd_0, qd_1
            TA[b, k, 0], TA[b, k, 1] = ap0, ap1
            TC[b, k, 0], TC[b, k, 1] = T[0], T[1]
            P[b, k, 0], P[b, k, 1] = px, py
            CS[b, k, 0], CS[b, k, 1] = c2, s2
            FN[b, k] = f_n
            for i in range(6):
                HM[b, k, i] = h[i]
            ap0 = min(max(T[0], -act_lim[0]), act_lim[0])
            ap1 = min(max(T[1], -act_lim[1]), act_lim[1])
            for j in range(sub[b]):
                if j:
                    (c1, s1, c2, s2, td1, td2, ox2, oy2, px, py, J00, J01, J10, J11,
                     Jdx, Jdy, vx, vy, ax2, ay2) = _tool(L1, rx, ry, q_0, q_1, qd_0, qd_1)
                    delta = n0 * (px - pnt0) + n1 * (py - pnt1) + n2 * pz
                    f_n = max(k_c * delta + d_c * (n0 * vx + n1 * vy), 0.0) if delta > 0.0 else 0.0
                    hx, hy = f_n * n0, f_n * n1
                    M11, M12, M22, hb1, hb2 = _dynamics(c1, s1, c2, s2, td1, td2, ox2, oy2, ax2, ay2, qd_0, qd_1,
                                                        cc1, cc2, d1, d2, gx, gy, m1, m2, I1, I2)
                b1 = (ap0 - (J00 * hx + J10 * hy)) - hb1
                b2 = (ap1 - (J01 * hx + J11 * hy)) - hb2
                qdd0, qdd1 = _solve2(M11, M12, M12, M22, b1, b2)
                qd_0 = qd_0 + dtp * qdd0
                qd_1 = qd_1 + dtp * qdd1
                q_0 = q_0 + dtp * qd_0
                q_1 = q_1 + dtp * qd_1
                if q_0 < q_lo[0] or q_0 > q_hi[0] or q_1 < q_lo[1] or q_1 > q_hi[1]:
                    code = 8
                    break
            if code:
                break
            if not (math.isfinite(q_0) and math.isfinite(q_1) and abs(qd_0) <= vmax and abs(qd_1) <= vmax):
                code = 9
                break
        esc_step[b] = k
        esc_code[b] = code
