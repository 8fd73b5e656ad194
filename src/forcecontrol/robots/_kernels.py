"""The numba kernels of :mod:`.compiled` (imported only when a model uses them).

Each kernel is compiled for one signature, given here: its inputs read-only arrays of any
layout (a read-only state's q, a strided view, a fresh vector: one compiled function, not
one each, and no copy made to fit a signature), the result written into a fresh C array
the caller makes (no array is returned, hence none boxed). Every model constant comes in
one array (``params``): numba's dispatch costs about 0.07 µs an argument.
"""

from __future__ import annotations

import math

import numpy as np
from numba import njit, types

_VECTOR = types.Array(types.float64, 1, "A", readonly=True)
_MATRIX = types.Array(types.float64, 2, "A", readonly=True)
_INDICES = types.Array(types.int64, 1, "A", readonly=True)
_OUT = types.float64[::1]

#: planar_state(params, links, offsets, q, q̇, buf)
PLANAR_SIGNATURE = types.void(_VECTOR, _INDICES, _MATRIX, _VECTOR, _VECTOR, _OUT)
#: axis_state(params, q, q̇, buf)
AXIS_SIGNATURE = types.void(_VECTOR, types.float64, types.float64, _OUT)


@njit(PLANAR_SIGNATURE, cache=True)
def planar_state(params, links, offsets, q, qd, buf):  # pragma: no cover - compiled
    """The planar arm's q, q̇, M, τ_bias, g and, for each requested frame f (link ``links[f]``,
    local offset ``offsets[f]``), p, R, J, J̇q̇ and v = J q̇: the closed forms of
    :mod:`forcecontrol.robots.planar`, operation for operation as
    :meth:`PlanarArm.state` evaluates them.

    ``params`` holds the n links' L, m, c, I, joint damping (n each), then gx, gy.
    Written into the one flat array ``buf`` of 4n + n² + n_f (24 + 6n) entries: q (n),
    q̇ (n), M (n², row-major), h (n), g (n), then per frame p (3), R (9, row-major),
    J (6n, row-major), J̇q̇ (6), v (6).
    """
    n = q.shape[0]
    L = params[0:n]
    m = params[n : 2 * n]
    c_com = params[2 * n : 3 * n]
    I = params[3 * n : 4 * n]
    damping = params[4 * n : 5 * n]
    gx = params[5 * n]
    gy = params[5 * n + 1]
    # one scratch array for the link terms below (one allocation, not nine)
    work = np.empty(9 * n + 4)
    cs = work[0:n]
    ss = work[n : 2 * n]
    tds = work[2 * n : 3 * n]
    colx = work[3 * n : 4 * n]
    coly = work[4 * n : 5 * n]
    ox = work[5 * n : 6 * n + 1]
    oy = work[6 * n + 1 : 7 * n + 2]
    ax = work[7 * n + 2 : 8 * n + 3]
    ay = work[8 * n + 3 : 9 * n + 4]
    ox[0] = 0.0
    oy[0] = 0.0
    ax[0] = 0.0
    ay[0] = 0.0
    th = 0.0
    td = 0.0
    for i in range(n):
        th += q[i]
        td += qd[i]
        c = math.cos(th)
        s = math.sin(th)
        cs[i] = c
        ss[i] = s
        tds[i] = td
        ox[i + 1] = ox[i] + L[i] * c
        oy[i + 1] = oy[i] + L[i] * s
        w2 = L[i] * td * td
        ax[i + 1] = ax[i] - w2 * c
        ay[i + 1] = ay[i] - w2 * s
    nf = links.shape[0]
    buf[:] = 0.0
    for j in range(n):
        buf[j] = q[j]
        buf[n + j] = qd[j]
    o = 2 * n
    M = buf[o : o + n * n].reshape((n, n))
    h = buf[o + n * n : o + n * n + n]
    g = buf[o + n * n + n : o + n * n + 2 * n]
    for i in range(n):
        px = ox[i] + c_com[i] * cs[i]
        py = oy[i] + c_com[i] * ss[i]
        w2 = c_com[i] * tds[i] * tds[i]
        acx = ax[i] - w2 * cs[i] - gx
        acy = ay[i] - w2 * ss[i] - gy
        for j in range(i + 1):
            colx[j] = oy[j] - py
            coly[j] = px - ox[j]
        mi = m[i]
        Ii = I[i]
        for j in range(i + 1):
            jx = colx[j]
            jy = coly[j]
            h[j] += mi * (jx * acx + jy * acy)
            g[j] -= mi * (jx * gx + jy * gy)
            for k in range(j, i + 1):
                M[j, k] += mi * (jx * colx[k] + jy * coly[k]) + Ii
    for j in range(n):
        h[j] += damping[j] * qd[j]
        for k in range(j + 1, n):
            M[k, j] = M[j, k]
    stride = 3 + 9 + 6 * n + 6 + 6
    for f in range(nf):
        o = 2 * n + n * n + 2 * n + f * stride
        P = buf[o : o + 3]
        R = buf[o + 3 : o + 12].reshape((3, 3))
        J = buf[o + 12 : o + 12 + 6 * n].reshape((6, n))
        Jdqd = buf[o + 12 + 6 * n : o + 18 + 6 * n]
        V = buf[o + 18 + 6 * n : o + 24 + 6 * n]
        link = links[f]
        rx = offsets[f, 0]
        ry = offsets[f, 1]
        c = cs[link]
        s = ss[link]
        wx = c * rx - s * ry
        wy = s * rx + c * ry
        px = ox[link] + wx
        py = oy[link] + wy
        for j in range(link + 1):
            J[0, j] = oy[j] - py
            J[1, j] = px - ox[j]
            J[5, j] = 1.0
        w2 = tds[link] * tds[link]
        Jdqd[0] = ax[link] - w2 * wx
        Jdqd[1] = ay[link] - w2 * wy
        P[0] = px
        P[1] = py
        R[0, 0] = c
        R[0, 1] = -s
        R[1, 0] = s
        R[1, 1] = c
        R[2, 2] = 1.0
        for r in (0, 1, 5):  # the rows a planar Jacobian fills
            acc = 0.0
            for j in range(n):
                acc += J[r, j] * qd[j]
            V[r] = acc


@njit(AXIS_SIGNATURE, cache=True)
def axis_state(params, q, qd, buf):  # pragma: no cover - compiled
    """The linear axis's entries that vary with the displacement q [m] and its rate q̇ [m/s]
    (floats): p = origin + q axis, v = J q̇ = [q̇ axis; 0], h = damping q̇ + g, q and q̇,
    written into the flat array ``buf`` of 12 entries: p (3), v (6), h (1), q (1), q̇ (1).
    ``params``: damping [N s/m], g [N], axis (3), origin (3) [m]. Its J, M and g do not
    vary."""
    damping = params[0]
    g = params[1]
    for r in range(3):
        buf[r] = params[5 + r] + q * params[2 + r]
        buf[3 + r] = params[2 + r] * qd
        buf[6 + r] = 0.0
    buf[9] = damping * qd + g
    buf[10] = q
    buf[11] = qd


__all__ = ["PLANAR_SIGNATURE", "AXIS_SIGNATURE", "planar_state", "axis_state"]
