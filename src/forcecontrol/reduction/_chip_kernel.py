"""The numba kernels of the chip models: :meth:`ReducedChip.simulate
<.reduced_chip.ReducedChip.simulate>`'s loop (:func:`advance`) and the friction LCP of
:class:`SupportedChip <.actuator_array.SupportedChip>`'s step (:func:`box_friction`),
imported only when a model takes the compiled path.

:func:`advance` integrates the reduced chip between two command samples: the explicit
midpoint steps of the Python loop, each velocity the least-dissipation contact state of
:meth:`ReducedChip._velocity <.reduced_chip.ReducedChip._velocity>` with the normal forces
of :meth:`SupportedChip.normal_force_list <.actuator_array.SupportedChip.normal_force_list>`.
Every expression is the Python path's, operand for operand and in the same order (numba
without fastmath neither reorders nor fuses floating-point operations), so the trajectory
is the same to the last bit. Where Python's builtins have a defined order of their own it
is spelled out: ``max(a, b)`` is ``b if b > a else a``, ``sorted`` is a stable sort, the
argmin keeps the first least value.

The constants come in three arrays made by the caller:

- ``geometry`` (6, 4): rows 0, 1 the axial (e_x, e_y, p_x, p_y) of one actuator per group,
  rows 2..5 the lateral (n_x, n_y, p_x, p_y) of every contact;
- ``friction`` (3,): μ_d, μ_s, F_v [N s/m];
- ``support`` (17,): a fixed normal force flag and value [N], the clamp flag, the supports'
  bounding box (x_0, y_0, x_1, y_1) [m], 2 h [m], the load W [N], then the four contacts'
  support points (p_x, p_y) [m].

The memo (3, 6) holds the last evaluation, as the Python loop's cache does: row 0 its key
(x, y, θ, ū_0, ū_1, stuck), row 1 its value (q̇ (3), σ), row 2 its slips s (4); a key with
stuck = −1 matches nothing.
"""

from __future__ import annotations

import math

import numpy as np
from numba import njit

_INF = math.inf


@njit(cache=True)
def _line(geometry, x, y, r0, r1, a, b):  # pragma: no cover - compiled
    """ReducedChip._line: (q̇_p, d) as six floats; the slips' a, b written into a, b (4,)."""
    e0x, e0y, p0x, p0y = geometry[0, 0], geometry[0, 1], geometry[0, 2], geometry[0, 3]
    e1x, e1y, p1x, p1y = geometry[1, 0], geometry[1, 1], geometry[1, 2], geometry[1, 3]
    c0 = e0x * (-(p0y - y)) + e0y * (p0x - x)
    c1 = e1x * (-(p1y - y)) + e1y * (p1x - x)
    dx = e0y * c1 - c0 * e1y
    dy = c0 * e1x - e0x * c1
    dz = e0x * e1y - e0y * e1x
    nd = math.sqrt(dx * dx + dy * dy + dz * dz)
    dx, dy, dz = dx / nd, dy / nd, dz / nd
    g00 = e0x * e0x + e0y * e0y + c0 * c0
    g01 = e0x * e1x + e0y * e1y + c0 * c1
    g11 = e1x * e1x + e1y * e1y + c1 * c1
    det = g00 * g11 - g01 * g01
    m0 = (g11 * r0 - g01 * r1) / det
    m1 = (g00 * r1 - g01 * r0) / det
    px, py, pz = m0 * e0x + m1 * e1x, m0 * e0y + m1 * e1y, m0 * c0 + m1 * c1
    for i in range(4):
        nx, ny, cx, cy = geometry[2 + i, 0], geometry[2 + i, 1], geometry[2 + i, 2], geometry[2 + i, 3]
        bz = nx * (-(cy - y)) + ny * (cx - x)
        a[i] = nx * px + ny * py + bz * pz
        b[i] = nx * dx + ny * dy + bz * dz
    return px, py, pz, dx, dy, dz


@njit(cache=True)
def _normal_forces(support, x, y, N):  # pragma: no cover - compiled
    """SupportedChip.normal_force_list at (x, y), its first four entries, into N (4,)."""
    if support[0] != 0.0:
        for i in range(4):
            N[i] = support[1]
        return
    if support[2] != 0.0:  # min(max(x, x0), x1), in Python's order of comparisons
        x = support[3] if support[3] > x else x
        x = support[5] if support[5] < x else x
        y = support[4] if support[4] > y else y
        y = support[6] if support[6] < y else y
    two_h, load = support[7], support[8]
    for i in range(4):
        wx = 1.0 - abs(support[9 + 2 * i] - x) / two_h
        wy = 1.0 - abs(support[10 + 2 * i] - y) / two_h
        wx = 0.0 if 0.0 > wx else wx  # max(w, 0.0)
        wy = 0.0 if 0.0 > wy else wy
        N[i] = load * (wx * wy)


@njit(cache=True)
def _max_abs(v):  # pragma: no cover - compiled
    """max(map(abs, v)) over the four entries of v."""
    m = abs(v[0])
    for j in range(1, 4):
        if abs(v[j]) > m:
            m = abs(v[j])
    return m


@njit(cache=True)
def _velocity(geometry, friction, support, x, y, u0, u1, stuck, s, work):  # pragma: no cover - compiled
    """ReducedChip._velocity at (x, y): (q̇_x, q̇_y, q̇_θ, σ), the slips into s (4,).
    ``work`` (6, 9) is scratch, a row each: a, b, N, μ_d N (4 entries each), the candidates
    (up to 9), the sorted vertices (up to 4)."""
    a, b, N, mN, cands, pts = work[0], work[1], work[2], work[3], work[4], work[5]
    sq2 = math.sqrt(2.0)
    px, py, pz, dx, dy, dz = _line(geometry, x, y, sq2 * u0, sq2 * u1, a, b)
    _normal_forces(support, x, y, N)
    mu_d, mu_s, F_v = friction[0], friction[1], friction[2]
    for j in range(4):
        mN[j] = mu_d * N[j]
    half_F_v = 0.5 * F_v
    tol = 1e-12 * (1.0 + _max_abs(a))
    if 1 <= stuck <= 4 and mu_s > mu_d:
        i = stuck - 1
        if abs(b[i]) > 1e-12:
            om = -a[i] / b[i]
            for j in range(4):
                s[j] = a[j] + om * b[j]
            g = 0.0  # left to right, as the Python path's loop
            for j in range(4):
                if j != i and abs(s[j]) > tol:
                    g += (mN[j] * math.copysign(1.0, s[j]) + F_v * s[j]) * b[j]
            if abs(g) <= mu_s * N[i] * abs(b[i]):
                s[i] = 0.0
                return px + om * dx, py + om * dy, pz + om * dz, stuck
    n = 0
    for i in range(4):
        if abs(b[i]) > 1e-12:
            cands[n] = -a[i] / b[i]
            n += 1
    if F_v > 0.0:
        for i in range(n):  # sorted(cands): a stable insertion sort
            v = cands[i]
            j = i
            while j > 0 and v < pts[j - 1]:
                pts[j] = pts[j - 1]
                j -= 1
            pts[j] = v
        ab = a[0] * b[0] + a[1] * b[1] + a[2] * b[2] + a[3] * b[3]
        bb = b[0] * b[0] + b[1] * b[1] + b[2] * b[2] + b[3] * b[3]
        n_vertices = n
        for e in range(n_vertices + 1):
            lo = -_INF if e == 0 else pts[e - 1]
            hi = _INF if e == n_vertices else pts[e]
            if not math.isfinite(lo) and not math.isfinite(hi):
                mid = 0.0
            elif not math.isfinite(lo):
                mid = hi - 1.0
            elif not math.isfinite(hi):
                mid = lo + 1.0
            else:
                mid = 0.5 * (lo + hi)
            pull = 0.0
            for j in range(4):
                sj = a[j] + mid * b[j]
                pull += mN[j] * (1.0 if sj > 0.0 else (-1.0 if sj < 0.0 else 0.0)) * b[j]
            om = -(pull + F_v * ab) / (F_v * bb)
            if lo < om < hi:
                cands[n] = om
                n += 1
    if n == 0:
        cands[0] = 0.0
        n = 1
    best, best_phi = 0, _INF
    for k in range(n):  # the first least potential (np.argmin)
        phi = 0.0
        for j in range(4):
            sj = a[j] + cands[k] * b[j]
            phi += mN[j] * abs(sj) + half_F_v * sj * sj
        if phi < best_phi or k == 0:
            best, best_phi = k, phi
    om = cands[best]
    for j in range(4):
        s[j] = a[j] + om * b[j]
    floor = 1e-9 * (1.0 + _max_abs(s))
    n_zero, first_zero = 0, -1
    for j in range(4):
        if abs(s[j]) <= floor:
            if n_zero == 0:
                first_zero = j
            n_zero += 1
    sigma = first_zero + 1 if n_zero == 1 else 0
    if n_zero == 1:
        s[first_zero] = 0.0
    return px + om * dx, py + om * dy, pz + om * dz, sigma


@njit(cache=True)
def _memo_velocity(geometry, friction, support, x, y, th, u0, u1, stuck, memo, work):  # pragma: no cover - compiled
    """The loop's cached velocity: (q̇, σ) of memo[1] (its slips in memo[2]) at the key
    memo[0] = (x, y, θ, ū, stuck), evaluated anew unless the key is the last one's."""
    key, value = memo[0], memo[1]
    if not (key[0] == x and key[1] == y and key[2] == th and key[3] == u0 and key[4] == u1 and key[5] == stuck):
        qx, qy, qt, sigma = _velocity(geometry, friction, support, x, y, u0, u1, stuck, memo[2], work)
        key[0], key[1], key[2], key[3], key[4], key[5] = x, y, th, u0, u1, stuck
        value[0], value[1], value[2], value[3] = qx, qy, qt, sigma
    return value[0], value[1], value[2], int(value[3])


@njit(cache=True)
def advance(geometry, friction, support, q, sigma, u0, u1, k0, k1, dt, log_every, memo,
            T, Q, QD, S, SIG):  # pragma: no cover - compiled
    """Steps k0..k1−1 of ReducedChip.simulate under the held commands (ū_0, ū_1) [m/s]
    from the pose q (3,) (updated in place) in contact state σ; row (k + 1) / log_every
    of T, Q, QD, S, SIG is written where (k + 1) % log_every == 0. The first call (k0 = 0)
    first makes the loop's first evaluation, at ū = 0 and the σ = 0 it is given (a variable,
    not a literal 0: numba would compile the velocity a second time for a literal), and
    logs it as row 0. Returns (σ, the step whose pose came out non-finite, or −1)."""
    work = np.empty((6, 9))
    h = 0.5 * dt
    x, y, th = q[0], q[1], q[2]
    if k0 == 0:
        qx, qy, qt, sigma = _memo_velocity(geometry, friction, support, x, y, th, 0.0, 0.0, sigma, memo, work)
        T[0], Q[0, 0], Q[0, 1], Q[0, 2], SIG[0] = 0.0, x, y, th, sigma
        QD[0, 0], QD[0, 1], QD[0, 2] = qx, qy, qt
        for j in range(4):
            S[0, j] = memo[2, j]
    for k in range(k0, k1):
        t = k * dt
        q1x, q1y, q1t, sig1 = _memo_velocity(geometry, friction, support, x, y, th, u0, u1, sigma, memo, work)
        q2x, q2y, q2t, _ = _memo_velocity(geometry, friction, support, x + h * q1x, y + h * q1y, th + h * q1t,
                                          u0, u1, sig1, memo, work)
        x, y, th = x + dt * q2x, y + dt * q2y, th + dt * q2t
        q[0], q[1], q[2] = x, y, th
        if not (math.isfinite(x) and math.isfinite(y) and math.isfinite(th)):
            return sigma, k
        qx, qy, qt, sigma = _memo_velocity(geometry, friction, support, x, y, th, u0, u1, sig1, memo, work)
        if (k + 1) % log_every == 0:
            r = (k + 1) // log_every
            T[r], Q[r, 0], Q[r, 1], Q[r, 2], SIG[r] = t + dt, x, y, th, sigma
            QD[r, 0], QD[r, 1], QD[r, 2] = qx, qy, qt
            for j in range(4):
                S[r, j] = memo[2, j]
    return sigma, -1


@njit(cache=True)
def box_friction(W, w_free, bound, lam, scale, max_iter):  # pragma: no cover - compiled
    """solve_box_friction's projected Gauss–Seidel sweeps on λ (k,), in place, from the
    clipped start λ and the stopping level ``scale`` its caller computed: the Python
    loop's operations in its order (Σ_j W_ij λ_j left to right; max(c, d) is d if d > c)."""
    k = w_free.shape[0]
    for _ in range(max_iter):
        change = 0.0
        for i in range(k):
            acc = 0.0
            for j in range(k):
                acc += W[i, j] * lam[j]
            wi = w_free[i] - acc
            new = lam[i] + wi / W[i, i]
            new = bound[i] if new > bound[i] else (-bound[i] if new < -bound[i] else new)
            d = abs(new - lam[i]) * W[i, i]
            change = d if d > change else change
            lam[i] = new
        if change <= scale:
            break
