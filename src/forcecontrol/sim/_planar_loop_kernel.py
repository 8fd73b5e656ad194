"""The compiled loop of :mod:`forcecontrol.sim.planar_loop` (numba, the optional extra
``forcecontrol[fast]``; imported only when it is used).

:func:`run_planar` is :func:`~forcecontrol.sim.simulate` for the structure that module
carries — a 2-link planar arm on a fixed spring plane, an elastic environment or a moving
rigid plane, under parallel or hybrid force/position control on the task-space decoupled arm
(Chiaverini & Sciavicco 1988) or the constrained LQR of Ohkami et al. 1996 — written in
scalar floats: the arm's closed forms of :mod:`forcecontrol.sim._batched_kernel`
(``_tool``, ``_dynamics``; the same as :meth:`PlanarArm.state
<forcecontrol.robots.PlanarArm.state>`), the contact, the force sensor, the sensor guard,
the law, the safety layer's fast path, the actuators' clip and semi-implicit Euler, in the
reference loop's order. Its 2×2 solves are Cramer's rule where the reference loop calls
LAPACK (Cholesky factorisations for Â⁻¹ and the plant's q̈ and λ, an LU for J⁻¹): the two agree
to round-off (tests: every column to 1e-9 of its scale). Where the run would leave the
structure (a rejected sample, a clipped command, a stop, a divergence, more substeps) it
stops, and the step and the reason's code (:data:`REASONS`) are returned: the caller then
runs the reference loop.
"""

from __future__ import annotations

import math

import numpy as np
from numba import njit

from ._batched_kernel import _dynamics, _guard, _solve2, _tool

#: the reasons a run leaves the compiled loop, by code (1-based; 0: it ran to the end)
REASONS = (
    "a joint this fast raises the 'auto' substeps",
    "a contact force non-finite or beyond sim.force_limit",
    "a contact force beyond sim.contact_force_stop",
    "the sensor guard rejects a force sample",
    "the measured force reaches the safety layer's force limit (safety stop)",
    "the command leaves the safety layer's fast path (a clip, a hard limit or a non-finite torque)",
    "a joint reaches its stop",
    "the state diverges",
)


@njit(cache=True, error_model="numpy")
def _wrench(elastic, K, xo0, xo1, xo2, k_c, d_c, n0, n1, n2, pnt0, pnt1, pz, px, py, vx,
            vy):  # pragma: no cover - compiled
    """The contact's force (x, y, z) [N] in W on the tool at (p_x, p_y, 0) moving at (v_x, v_y):
    the spring plane's f_n n, f_n = max(0, k δ + d δ̇) for δ = nᵀ(p − point) > 0
    (``PlaneContact``), or the elastic environment's K (p − x_o) (``LinearElasticContact``)."""
    if elastic:
        dx, dy, dz = px - xo0, py - xo1, 0.0 - xo2
        return (K[0, 0] * dx + K[0, 1] * dy + K[0, 2] * dz, K[1, 0] * dx + K[1, 1] * dy + K[1, 2] * dz,
                K[2, 0] * dx + K[2, 1] * dy + K[2, 2] * dz)
    delta = n0 * (px - pnt0) + n1 * (py - pnt1) + n2 * pz
    f_n = max(k_c * delta + d_c * (n0 * vx + n1 * vy), 0.0) if delta > 0.0 else 0.0
    return f_n * n0, f_n * n1, f_n * n2


@njit(cache=True, error_model="numpy")
def _rigid(n0, n1, n2, pt0, pt1, pt2, wb, s, sd, sdd, px, py, vx, vy, J00, J01, J10, J11, Jdx, Jdy,
           M11, M12, M22, hb1, hb2, tau0, tau1):  # pragma: no cover - compiled
    """(q̈_1, q̈_2, λ, Φ) on the rigid plane Φ = nᵀ(p − point) − s(t) = 0 under τ (``Plant.terms``'
    ``_constraint_rows`` and ``Plant._solve``): A = nᵀJ_v, b = −nᵀJ̇q̇ + s̈ − 2 ω_b Φ̇ − ω_b² Φ with
    Φ̇ = nᵀṗ − ṡ; M q̈ = τ − τ_bias + Aᵀλ with A q̈ = b."""
    phi = (0.0 + n0 * (px - pt0) + n1 * (py - pt1) + n2 * (0.0 - pt2)) - s
    phid = (0.0 + n0 * vx + n1 * vy) + -sd
    A0, A1 = 0.0 + n0 * J00 + n1 * J10, 0.0 + n0 * J01 + n1 * J11
    b = -(0.0 + n0 * Jdx + n1 * Jdy) - -sdd - 2.0 * wb * phid - wb * wb * phi
    r0, r1 = _solve2(M11, M12, M12, M22, tau0 - hb1, tau1 - hb2)
    a0, a1 = _solve2(M11, M12, M12, M22, A0, A1)
    lam = (b - (A0 * r0 + A1 * r1)) / (A0 * a0 + A1 * a1)
    return r0 + a0 * lam, r1 + a1 * lam, lam, phi


@njit(cache=True, error_model="numpy")
def _decoupled(hybrid, switch, t, step_dt, gains, f0, f1, pd0, pd1, vd0, vd1, ad0, ad1, hd0, hd1, i0, i1,
               px, py, vx, vy, J00, J01, J10, J11, Jdx, Jdy, N11, N12, N22, nb1, nb2):  # pragma: no cover - compiled
    """(τ_1, τ_2, ∫e_f (2), the position axes (2)) of parallel (eq. 13) or hybrid control on the
    decoupled arm (control.parallel_hybrid) at time t, a step of ``step_dt`` [s] after the last,
    with the measured force (f0, f1) and the model's M̂ (N) and b̂ (nb): Λ̂⁻¹ = J M̂⁻¹ Jᵀ,
    e = p_d − p, ė = v_d − v on the rows x, y; τ = M̂ J⁻¹ (M_d⁻¹ u − J̇q̇) + b̂ (eq. 9)."""
    Md, Mdi, Kp, Kv, G1, G2, G3, S1 = gains[0], gains[1], gains[2], gains[3], gains[4], gains[5], gains[6], gains[7]
    w00, w10 = _solve2(N11, N12, N12, N22, J00, J01)  # M̂⁻¹ Jᵀ, column by column
    w01, w11 = _solve2(N11, N12, N12, N22, J10, J11)
    L00 = J00 * w00 + J01 * w10
    L01 = J00 * w01 + J01 * w11
    L10 = J10 * w00 + J11 * w10
    L11 = J10 * w01 + J11 * w11
    e0, e1 = pd0 - px, pd1 - py
    ed0, ed1 = vd0 - vx, vd1 - vy
    ef0, ef1 = hd0 - f0, hd1 - f1
    lf0 = L00 * f0 + L01 * f1  # Λ̂⁻¹ f_e
    lf1 = L10 * f0 + L11 * f1
    comp0 = Md[0, 0] * lf0 + Md[0, 1] * lf1  # M_d Λ̂⁻¹ f_e
    comp1 = Md[1, 0] * lf0 + Md[1, 1] * lf1
    up0 = (Md[0, 0] * ad0 + Md[0, 1] * ad1) + (Kv[0, 0] * ed0 + Kv[0, 1] * ed1) + (Kp[0, 0] * e0 + Kp[0, 1] * e1)
    up1 = (Md[1, 0] * ad0 + Md[1, 1] * ad1) + (Kv[1, 0] * ed0 + Kv[1, 1] * ed1) + (Kp[1, 0] * e0 + Kp[1, 1] * e1)
    ax_0 = ax_1 = 1.0
    if not hybrid:  # eq. 13: u = M_d ẍ_d + K_v ė + K_p e + M_d Λ̂⁻¹ f_e + K_f e_f + K_i ∫e_f
        i0, i1 = i0 + step_dt * ef0, i1 + step_dt * ef1
        u0 = up0 + comp0 + (G1[0, 0] * ef0 + G1[0, 1] * ef1) + (G2[0, 0] * i0 + G2[0, 1] * i1)
        u1 = up1 + comp1 + (G1[1, 0] * ef0 + G1[1, 1] * ef1) + (G2[1, 0] * i0 + G2[1, 1] * i1)
    else:  # u = S u_position + (I − S)(M_d Λ̂⁻¹ f_e + K_fh e_f + K_ih ∫e_F − K_vh ẋ)
        after = t >= switch
        s00, s01, s10, s11 = (S1[0, 0], S1[0, 1], S1[1, 0], S1[1, 1]) if after else (1.0, 0.0, 0.0, 1.0)
        F00, F01, F10, F11 = 1.0 - s00, 0.0 - s01, 0.0 - s10, 1.0 - s11
        if after:
            eF0 = F00 * ef0 + F01 * ef1
            eF1 = F10 * ef0 + F11 * ef1
            i0, i1 = i0 + step_dt * eF0, i1 + step_dt * eF1
        uf0 = (G1[0, 0] * ef0 + G1[0, 1] * ef1) + (G2[0, 0] * i0 + G2[0, 1] * i1) - (G3[0, 0] * vx + G3[0, 1] * vy)
        uf1 = (G1[1, 0] * ef0 + G1[1, 1] * ef1) + (G2[1, 0] * i0 + G2[1, 1] * i1) - (G3[1, 0] * vx + G3[1, 1] * vy)
        g0, g1 = comp0 + uf0, comp1 + uf1
        u0 = (s00 * up0 + s01 * up1) + (F00 * g0 + F01 * g1)
        u1 = (s10 * up0 + s11 * up1) + (F10 * g0 + F11 * g1)
        ax_0, ax_1 = s00, s11
    y0 = (Mdi[0, 0] * u0 + Mdi[0, 1] * u1) - Jdx
    y1 = (Mdi[1, 0] * u0 + Mdi[1, 1] * u1) - Jdy
    al0, al1 = _solve2(J00, J01, J10, J11, y0, y1)
    return (N11 * al0 + N12 * al1) + nb1, (N12 * al0 + N22 * al1) + nb2, i0, i1, ax_0, ax_1


@njit(cache=True, error_model="numpy")
def run_planar(arm, masses, model_masses, contact, law, gains, lqr, sensor, Z, S, CM, p_d, v_d, a_d, h_d, safety,
               limits, sim, q0, qd0, tau0, Q, QD, TC, TA, P, CS, HT, PHI, HM, INT, AX,
               out):  # pragma: no cover - compiled
    """Run the loop for ``Q.shape[0]`` control steps, writing the logs; where it leaves the
    structure, ``out = (step, code)`` (:data:`REASONS`) and nothing after that step is read.

    arm: (L1, c1, c2, d1, d2, gx, gy, rx, ry); masses, model_masses: (m1, m2, I1, I2) of the
    plant and of the controller's model; contact: the spring plane's (k, d, n (3), the point's
    x, y and −z), then the kind (0 that plane, 1 an elastic environment, 2 a rigid plane),
    the elastic K (9, row-major) and x_o (3) (:func:`_wrench`), or for the rigid plane its n
    (entries 2–4) and point (entries 18–20) (:func:`_rigid`), moving by S (T, n, 3), its
    (s, ṡ, s̈) at each physics step's start; law: (kind 0 parallel / 1 hybrid / 2 constrained
    LQR, the hybrid's switch time [s]); gains (8, 2, 2): M_d, M_d⁻¹, K_p, K_v, then parallel's
    K_f, K_i or hybrid's K_fh, K_ih, K_vh, S after the switch, on the rows x, y (:func:`_decoupled`);
    lqr (2, 12): the LQR's K (2, 7), then row 0: q0 (2), τ0 (2), λ0; row 1: its normal n
    (entries 7–9); CM (T, 3) the LQR's exosystem (s, ṡ, s̈) at the control instants; sensor:
    (delay, noisy, bias (6), noise (6)); Z (T, 6) the sensor's standard normals; p_d, v_d,
    a_d (T, 3), h_d (T, 6) the reference; safety: (f_r², m_r², f_l², jump floor, force-rate
    limit, B_1, B_2, τ̇_max,1, τ̇_max,2, rate on); limits: (|τ_1|, |τ_2| actuator limits, q_lo
    (2), q_hi (2), v_max, f_max, f_stop); sim: (dt, dt_phys, substeps, joint-speed cap of
    "auto"); q0, qd0, tau0 (2,); the logs Q, QD, TC, TA, P, CS, INT, AX (T, 2), HT (T, 3) the
    contact's force, PHI (T,) the rigid plane's Φ, HM (T, 6)."""
    L1, cc1, cc2, d1, d2, gx, gy, rx, ry = arm[0], arm[1], arm[2], arm[3], arm[4], arm[5], arm[6], arm[7], arm[8]
    m1, m2, I1, I2 = masses[0], masses[1], masses[2], masses[3]
    mh1, mh2, Ih1, Ih2 = model_masses[0], model_masses[1], model_masses[2], model_masses[3]
    k_c, d_c, n0, n1, n2, pnt0, pnt1, pz = (contact[0], contact[1], contact[2], contact[3], contact[4], contact[5],
                                            contact[6], contact[7])
    elastic, rigid = contact[8] == 1.0, contact[8] == 2.0
    K = contact[9:18].reshape((3, 3))
    xo0, xo1, xo2 = contact[18], contact[19], contact[20]
    hybrid, lqr_law, switch = law[0] == 1.0, law[0] == 2.0, law[1]
    delay, noisy = int(sensor[0]), sensor[1] != 0.0
    fr2, mr2, fl2, jump_floor, force_rate = safety[0], safety[1], safety[2], safety[3], safety[4]
    B1, B2, R1, R2, rate_on = safety[5], safety[6], safety[7], safety[8], safety[9] != 0.0
    lim1, lim2, qlo1, qlo2, qhi1, qhi2 = limits[0], limits[1], limits[2], limits[3], limits[4], limits[5]
    vmax, fmax, fstop = limits[6], limits[7], limits[8]
    dt, dtp, nsub, speed_cap = sim[0], sim[1], int(sim[2]), sim[3]
    wb = 0.2 / dtp  # Baumgarte's rate (Plant.set_step)
    steps = Q.shape[0]
    raw = np.zeros((steps, 6))
    r = np.zeros(6)
    h = np.zeros(6)
    good = np.zeros(6)
    q_0, q_1 = q0[0], q0[1]
    qd_0, qd_1 = qd0[0], qd0[1]
    ap0, ap1 = tau0[0], tau0[1]
    have_good = False
    good_n = 0.0
    t_good = 0.0
    t_prev = 0.0
    i0 = i1 = 0.0  # the force integral (the LQR's z in i0)
    for k in range(steps):
        t = k * dt
        if max(abs(qd_0), abs(qd_1)) > speed_cap:
            out[0], out[1] = k, 1
            return
        (c1, s1, c2, s2, td1, td2, ox2, oy2, px, py, J00, J01, J10, J11,
         Jdx, Jdy, vx, vy, ax2, ay2) = _tool(L1, rx, ry, q_0, q_1, qd_0, qd_1)
        M11, M12, M22, hb1, hb2 = _dynamics(c1, s1, c2, s2, td1, td2, ox2, oy2, ax2, ay2, qd_0, qd_1,
                                            cc1, cc2, d1, d2, gx, gy, m1, m2, I1, I2)
        phi = 0.0
        if rigid:  # the constraint's wrench [−n λ; 0], λ under the torque being applied (simulate's _accelerations)
            _, _, lam, phi = _rigid(n0, n1, n2, xo0, xo1, xo2, wb, S[k, 0, 0], S[k, 0, 1], S[k, 0, 2], px, py, vx, vy,
                                    J00, J01, J10, J11, Jdx, Jdy, M11, M12, M22, hb1, hb2, ap0, ap1)
            hx, hy, hz = 0.0 + -n0 * lam, 0.0 + -n1 * lam, 0.0 + -n2 * lam
        else:
            hx, hy, hz = _wrench(elastic, K, xo0, xo1, xo2, k_c, d_c, n0, n1, n2, pnt0, pnt1, pz, px, py, vx, vy)
        worst = max(abs(hx), abs(hy), abs(hz)) * (math.sqrt(3.0) * (1.0 + 1e-12))  # simulate's _force_bound
        if not worst < fmax:
            out[0], out[1] = k, 2
            return
        if fstop < math.inf and not worst < fstop:
            out[0], out[1] = k, 3
            return
        # the force sensor: r = −Rᵀ h + bias + noise in S, delayed, back to h = −R r in W
        r[0] = -(c2 * hx + s2 * hy)
        r[1] = -(-s2 * hx + c2 * hy)
        r[2] = -hz
        r[3] = -0.0
        r[4] = -0.0
        r[5] = -0.0
        for i in range(6):
            r[i] += sensor[2 + i]
        if noisy:
            for i in range(6):
                r[i] += Z[k, i] * sensor[8 + i]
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
        # the sensor guard (SafetyLayer.screen)
        ok, f2, hn = _guard(h, good, have_good, good_n, t, t_good, fr2, mr2, jump_floor, force_rate)
        if not ok:
            out[0], out[1] = k, 4
            return
        if f2 >= fl2:
            out[0], out[1] = k, 5
            return
        for i in range(6):
            good[i] = h[i]
        good_n, t_good, have_good = hn, t, True
        # the law (the integrals' step 0 on the first step)
        step_dt = 0.0 if k == 0 else t - t_prev
        t_prev = t
        ax_0 = ax_1 = 1.0
        if lqr_law:  # control.constrained.ConstrainedLQR: τ = τ0 − K [q − q0; q̇; z; s; ṡ], z = ∫(λ − λ0) dt
            lam_m = -(0.0 + lqr[1, 7] * h[0] + lqr[1, 8] * h[1] + lqr[1, 9] * h[2])  # λ = −nᵀf
            i0 = i0 + step_dt * (lam_m - lqr[0, 11])
            X0, X1, X2, X3, X4, X5, X6 = q_0 - lqr[0, 7], q_1 - lqr[0, 8], qd_0, qd_1, i0, CM[k, 0], CM[k, 1]
            T0 = lqr[0, 9] - (lqr[0, 0] * X0 + lqr[0, 1] * X1 + lqr[0, 2] * X2 + lqr[0, 3] * X3 + lqr[0, 4] * X4
                              + lqr[0, 5] * X5 + lqr[0, 6] * X6)
            T1 = lqr[0, 10] - (lqr[1, 0] * X0 + lqr[1, 1] * X1 + lqr[1, 2] * X2 + lqr[1, 3] * X3 + lqr[1, 4] * X4
                               + lqr[1, 5] * X5 + lqr[1, 6] * X6)
        else:
            N11, N12, N22, nb1, nb2 = _dynamics(c1, s1, c2, s2, td1, td2, ox2, oy2, ax2, ay2, qd_0, qd_1,
                                                cc1, cc2, d1, d2, gx, gy, mh1, mh2, Ih1, Ih2)
            T0, T1, i0, i1, ax_0, ax_1 = _decoupled(hybrid, switch, t, step_dt, gains, h[0], h[1], p_d[k, 0],
                                                    p_d[k, 1], v_d[k, 0], v_d[k, 1], a_d[k, 0], a_d[k, 1],
                                                    h_d[k, 0], h_d[k, 1], i0, i1, px, py, vx, vy, J00, J01, J10,
                                                    J11, Jdx, Jdy, N11, N12, N22, nb1, nb2)
        # the safety layer's fast path (SafetyLayer.limit): else the reference loop clips
        within = abs(T0) <= B1 and abs(T1) <= B2
        if within and k > 0 and rate_on:
            bound = t - (k - 1) * dt
            within = abs(T0 - TC[k - 1, 0]) <= R1 * bound and abs(T1 - TC[k - 1, 1]) <= R2 * bound
        if not within:
            out[0], out[1] = k, 6
            return
        # the log row, then the actuators and the physics
        Q[k, 0], Q[k, 1] = q_0, q_1
        QD[k, 0], QD[k, 1] = qd_0, qd_1
        TA[k, 0], TA[k, 1] = ap0, ap1
        TC[k, 0], TC[k, 1] = T0, T1
        P[k, 0], P[k, 1] = px, py
        CS[k, 0], CS[k, 1] = c2, s2
        HT[k, 0], HT[k, 1], HT[k, 2] = hx, hy, hz
        PHI[k] = phi
        for i in range(6):
            HM[k, i] = h[i]
        INT[k, 0], INT[k, 1] = i0, i1
        AX[k, 0], AX[k, 1] = ax_0, ax_1
        ap0 = min(max(T0, -lim1), lim1)
        ap1 = min(max(T1, -lim2), lim2)
        for j in range(nsub):
            if j:
                (c1, s1, c2, s2, td1, td2, ox2, oy2, px, py, J00, J01, J10, J11,
                 Jdx, Jdy, vx, vy, ax2, ay2) = _tool(L1, rx, ry, q_0, q_1, qd_0, qd_1)
                M11, M12, M22, hb1, hb2 = _dynamics(c1, s1, c2, s2, td1, td2, ox2, oy2, ax2, ay2, qd_0, qd_1,
                                                    cc1, cc2, d1, d2, gx, gy, m1, m2, I1, I2)
                if not rigid:
                    hx, hy, hz = _wrench(elastic, K, xo0, xo1, xo2, k_c, d_c, n0, n1, n2, pnt0, pnt1, pz, px, py,
                                         vx, vy)
            if rigid:
                qdd0, qdd1, _, _ = _rigid(n0, n1, n2, xo0, xo1, xo2, wb, S[k, j, 0], S[k, j, 1], S[k, j, 2], px,
                                          py, vx, vy, J00, J01, J10, J11, Jdx, Jdy, M11, M12, M22, hb1, hb2, ap0, ap1)
            else:  # q̈ = M⁻¹ (τ − Jᵀ f − τ_bias)
                qdd0, qdd1 = _solve2(M11, M12, M12, M22, (ap0 - (J00 * hx + J10 * hy)) - hb1,
                                     (ap1 - (J01 * hx + J11 * hy)) - hb2)
            qd_0 = qd_0 + dtp * qdd0
            qd_1 = qd_1 + dtp * qdd1
            q_0 = q_0 + dtp * qd_0
            q_1 = q_1 + dtp * qd_1
            if q_0 < qlo1 or q_0 > qhi1 or q_1 < qlo2 or q_1 > qhi2:
                out[0], out[1] = k, 7
                return
        if not (math.isfinite(q_0) and math.isfinite(q_1) and abs(qd_0) <= vmax and abs(qd_1) <= vmax):
            out[0], out[1] = k, 8
            return
    out[0], out[1] = steps, 0
