"""The reduced (kinematic) model of the chip on the 2 × 2 actuator array (Murphey 2006,
Theorem 5.2, §VII): the chip's velocity is the kinematic reduction of the actuator
velocities in a contact state σ, and σ is chosen by the physics, never by the controller.

Kinematics
----------
The two actuators of a group lie on one line through the origin with one axis e_g
(``ActuatorArray.murphey_2x2``), so their axial rows A_i = (e_g, e_g · r_i^⊥) are equal at
every pose (e_g · r_i^⊥ = −e_g × (x, y) as e_g × p_i = 0): the axial constraints
"actuator i moves at its command", A_g q̇ = √2 ū_g, are two independent equations at every
pose. Their solutions form a line q̇(ω) = q̇_p + ω d in velocity space, along which the
lateral slips are affine, s_i(ω) = B_i q̇(ω) = a_i + ω b_i. In contact state σ (contact σ
sticks, s_σ = 0) this is q̇ = X^σ(q) ū, Table I at q = 0 (``array_control.derived_fields``).

Which σ: least dissipation
--------------------------
The quasi-static chip (m, J → 0) with eq. 9's actuators, u = −K (A q̇ − v̄), balances
Aᵀu = Bᵀf with f_i ∈ ∂φ_i(s_i), φ_i(s) = μ_d N_i |s| + ½ F_v s² the friction's dissipation
potential (for Coulomb friction, the dissipated power). That balance is the stationarity of
½ K |A q̇ − v̄|² + Σ φ_i(B_i q̇), a convex function; as K → ∞ its minimiser tends to the
minimiser of Σ φ_i(s_i(ω)) on the line above (the maximum-dissipation principle: of the
motions the actuators allow, the one the friction dissipates least in). Without a viscous
part this is a weighted median: a vertex ω = −a_σ / b_σ, so one contact sticks, the one
whose normal force dominates; with equal normal forces the minimiser is not unique. With a
viscous part (F_v > 0) the minimiser may lie between vertices (every contact slips, σ = 0).
Stiction (μ_s > μ_d): a sticking contact stays stuck while its reaction |λ_σ| =
|Σ_{i≠σ} φ_i'(s_i) b_i| / |b_σ| is within μ_s N_σ (the hysteresis of the static
coefficient); otherwise the least-dissipation vertex is taken with the sliding level μ_d.

Compiled path
-------------
:meth:`ReducedChip.simulate` integrates in plain Python floats, or, where numba is
installed (the optional extra ``forcecontrol[fast]``, :mod:`forcecontrol.robots.compiled`)
and the normal forces are a :class:`SupportedChip`'s in plain floats, in the kernel of
:mod:`._chip_kernel`: the same operations in the same order, so the same trajectory bit for
bit, run between two command samples (the command stays a Python callable).
"""

from __future__ import annotations

import importlib
import math
from dataclasses import dataclass
from typing import Callable

import numpy as np

from .._validation import as_vector, positive
from ..errors import ConfigError, SimulationDiverged
from ..robots.compiled import use_compiled
from .actuator_array import ActuatorArray, SupportedChip

SQRT2 = math.sqrt(2.0)


@dataclass
class ReducedTrajectory:
    """t (T,) [s]; q (T, 3) pose; qd (T, 3) velocity; v (T, 4) actuator velocities [m/s]
    (equal to their commands by construction); w (T, 4) lateral slips [m/s]; sigma (T,) the
    physics' contact state (1..4: that contact sticks alone; 0: none or several)."""

    t: np.ndarray
    q: np.ndarray
    qd: np.ndarray
    v: np.ndarray
    w: np.ndarray
    sigma: np.ndarray


class ReducedChip:
    """The reduced model (module docstring) on :meth:`ActuatorArray.murphey_2x2`.

    normal_forces: callable q -> (4,) N_i [N] (e.g. ``SupportedChip.normal_forces``).
    mu_d, mu_s: sliding and static coefficients; F_v: viscous coefficient [N s/m];
    compiled: :meth:`simulate` by the compiled kernel (module docstring; None: when numba is
    installed, False: the Python path), taken only where the normal forces are a
    :class:`SupportedChip`'s in plain floats (``has_float_normal_forces``), elsewhere the
    Python path.
    """

    def __init__(self, array: ActuatorArray, normal_forces: Callable[[np.ndarray], np.ndarray], mu_d: float,
                 mu_s: float | None = None, F_v: float = 0.0, compiled: bool | None = None) -> None:
        if not isinstance(array, ActuatorArray) or array.n != 4:
            raise ConfigError("reduced.array: expected the 2 x 2 ActuatorArray of four actuators")
        self.array = array
        self.normal_forces = normal_forces
        # a SupportedChip's own normal forces are read in plain floats at every evaluation of
        # the velocity (the same numbers as its normal_forces, without two array round trips)
        chip = getattr(normal_forces, "__self__", None)
        self._float_chip = (chip if isinstance(chip, SupportedChip)
                            and getattr(normal_forces, "__func__", None) is SupportedChip.normal_forces
                            and chip.has_float_normal_forces else None)
        self._normal_force_list = None if self._float_chip is None else self._float_chip.normal_force_list
        self.mu_d = positive(mu_d, "reduced.mu_d")
        self.mu_s = self.mu_d if mu_s is None else positive(mu_s, "reduced.mu_s")
        if self.mu_s < self.mu_d:
            raise ConfigError(f"reduced.mu_s: expected >= mu_d = {self.mu_d}, got {self.mu_s}")
        self.F_v = positive(F_v, "reduced.F_v", allow_zero=True)
        self._compiled = (use_compiled(compiled, "reduced.compiled") and self._float_chip is not None
                          and self._float_chip.array.n >= 4)
        self._g = (array.groups.index(0), array.groups.index(1))
        # plain-float geometry for the per-step kinematics (:meth:`_line`): (e_x, e_y, p_x, p_y)
        # of one actuator per group, and (n_x, n_y, p_x, p_y) of every contact
        e, nrm, p = array.axes.tolist(), array.laterals.tolist(), array.positions.tolist()
        self._axial = tuple((e[i][0], e[i][1], p[i][0], p[i][1]) for i in self._g)
        self._lateral = tuple((nrm[i][0], nrm[i][1], p[i][0], p[i][1]) for i in range(4))

    def velocity_line(self, q, u_bar):
        """(q̇_p (3,), d (3,), a (4,), b (4,)): the line of velocities the actuators allow at
        pose q under commands ū (2,) [m/s], and the slips s = a + ω b along it."""
        q = as_vector(q, 3, "q")
        u_bar = as_vector(u_bar, 2, "u_bar")
        qd_p, d, a, b = self._line(float(q[0]), float(q[1]), SQRT2 * float(u_bar[0]), SQRT2 * float(u_bar[1]))
        return np.array(qd_p), np.array(d), np.array(a), np.array(b)

    def _line(self, x: float, y: float, r0: float, r1: float):
        """:meth:`velocity_line` in plain floats at (x, y) with the axial speeds r = √2 ū.

        The axial row of actuator i is A_i = (e_x, e_y, e · r_i^⊥), r_i = p_i − (x, y); the
        line's direction is d = A_g0 × A_g1 / |A_g0 × A_g1| and its point q̇_p the least-norm
        solution of A_g q̇ = r, q̇_p = A_gᵀ (A_g A_gᵀ)⁻¹ r."""
        (e0x, e0y, p0x, p0y), (e1x, e1y, p1x, p1y) = self._axial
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
        a = []
        b = []
        for nx, ny, cx, cy in self._lateral:
            bz = nx * (-(cy - y)) + ny * (cx - x)
            a.append(nx * px + ny * py + bz * pz)
            b.append(nx * dx + ny * dy + bz * dz)
        return (px, py, pz), (dx, dy, dz), a, b

    def velocity(self, q, u_bar, stuck: int = 0):
        """(q̇ (3,), σ, s (4,)) at pose q under commands ū (2,); ``stuck`` is the contact
        state of the previous instant (1..4 or 0), used only for the static hysteresis."""
        q = as_vector(q, 3, "q")
        u_bar = as_vector(u_bar, 2, "u_bar")
        qd, sigma, s = self._velocity(q, float(u_bar[0]), float(u_bar[1]), stuck)
        return np.array(qd), sigma, np.array(s)

    def _velocity(self, q, u0: float, u1: float, stuck: int):
        """:meth:`velocity` in plain floats: (q̇ (3-tuple), σ, s (4-list)) at the pose q (3,)."""
        x, y = float(q[0]), float(q[1])
        (px, py, pz), (dx, dy, dz), a, b = self._line(x, y, SQRT2 * u0, SQRT2 * u1)
        if self._normal_force_list is not None:
            N = self._normal_force_list(x, y)[:4]
        else:
            N = np.asarray(self.normal_forces(np.array(q, dtype=float)), dtype=float)[:4].tolist()
        mu_d, F_v = self.mu_d, self.F_v
        mN = [mu_d * n for n in N]  # μ_d N_j, the leading product of every term below
        half_F_v = 0.5 * F_v
        tol = 1e-12 * (1.0 + max(map(abs, a)))
        if stuck in (1, 2, 3, 4) and self.mu_s > mu_d:
            i = stuck - 1
            if abs(b[i]) > 1e-12:
                om = -a[i] / b[i]
                s = [a[j] + om * b[j] for j in range(4)]
                # the reaction's sum, left to right (an explicit loop, not sum(): Python 3.12's
                # sum() of floats is compensated, and the compiled path adds as this loop does)
                g = 0.0
                for j in range(4):
                    if j != i and abs(s[j]) > tol:
                        g += (mN[j] * math.copysign(1.0, s[j]) + F_v * s[j]) * b[j]
                if abs(g) <= self.mu_s * N[i] * abs(b[i]):
                    s[i] = 0.0
                    return (px + om * dx, py + om * dy, pz + om * dz), stuck, s
        cands = [-a[i] / b[i] for i in range(4) if abs(b[i]) > 1e-12]
        if F_v > 0.0:
            pts = sorted(cands)
            edges = [-math.inf] + pts + [math.inf]
            ab = a[0] * b[0] + a[1] * b[1] + a[2] * b[2] + a[3] * b[3]
            bb = b[0] * b[0] + b[1] * b[1] + b[2] * b[2] + b[3] * b[3]
            for lo, hi in zip(edges[:-1], edges[1:]):
                if not math.isfinite(lo) and not math.isfinite(hi):
                    mid = 0.0
                elif not math.isfinite(lo):
                    mid = hi - 1.0
                elif not math.isfinite(hi):
                    mid = lo + 1.0
                else:
                    mid = 0.5 * (lo + hi)
                pull = 0.0
                for aj, bj, mj in zip(a, b, mN):
                    sj = aj + mid * bj
                    pull += mj * (1.0 if sj > 0.0 else (-1.0 if sj < 0.0 else 0.0)) * bj
                om = -(pull + F_v * ab) / (F_v * bb)
                if lo < om < hi:
                    cands.append(om)
        if not cands:  # pragma: no cover - b = 0 for every contact is impossible on this array
            cands = [0.0]
        best, best_phi = 0, math.inf
        for k, om in enumerate(cands):  # the first least potential (np.argmin)
            phi = 0.0
            for aj, bj, mj in zip(a, b, mN):
                sj = aj + om * bj
                phi += mj * abs(sj) + half_F_v * sj * sj
            if phi < best_phi or k == 0:
                best, best_phi = k, phi
        om = cands[best]
        s = [a[j] + om * b[j] for j in range(4)]
        floor = 1e-9 * (1.0 + max(map(abs, s)))
        zero = [j for j in range(4) if abs(s[j]) <= floor]
        sigma = zero[0] + 1 if len(zero) == 1 else 0
        if len(zero) == 1:
            s[zero[0]] = 0.0
        return (px + om * dx, py + om * dy, pz + om * dz), sigma, s

    def simulate(self, q0, duration: float, command: Callable[[float, np.ndarray], np.ndarray], *,
                 dt: float = 1e-3, control_period: float = 0.01, log_every: int = 10) -> ReducedTrajectory:
        """Integrate q̇ = q̇(q, ū) (explicit midpoint, step dt [s]) under ``command(t_k, q) -> ū``
        (2,) [m/s], called every ``control_period`` [s] and held in between; logged every
        ``log_every`` steps (a whole number >= 1)."""
        q = as_vector(q0, 3, "q0")
        duration, dt = positive(duration, "duration"), positive(dt, "dt")
        per = int(round(positive(control_period, "control_period") / dt))
        if per < 1 or abs(per * dt - control_period) > 1e-9 * control_period:
            raise ConfigError(f"control_period: expected a whole number of steps dt = {dt}, got {control_period}")
        if isinstance(log_every, bool) or not isinstance(log_every, (int, np.integer)) or log_every < 1:
            raise ConfigError(f"log_every: expected a whole number of steps >= 1, got {log_every!r}")
        steps = int(round(duration / dt))
        run = self._run_compiled if self._compiled else self._run_python
        t, Q, QD, W, sigma = run(q, steps, command, dt, per, log_every)
        V = np.array([self.array.jacobians(qq)[0] @ qdd for qq, qdd in zip(Q, QD)])  # A(q) q̇ at the logged poses
        return ReducedTrajectory(t=t, q=Q, qd=QD, v=V, w=W, sigma=sigma)

    def _run_python(self, q: np.ndarray, steps: int, command, dt: float, per: int, log_every: int):
        """:meth:`simulate`'s loop in plain floats (the reference): the logged (t, q, q̇, s, σ)."""
        u0 = u1 = 0.0
        last: list = [None, None]  # the previous call's (q, ū, stuck) and its value

        def velocity(qq, stuck):
            # a step's first evaluation is the previous step's last at the same pose, commands
            # and state (between samples, unless σ changed): the value is reused, not recomputed
            key = (qq, u0, u1, stuck)
            if key != last[0]:
                last[0], last[1] = key, self._velocity(qq, u0, u1, stuck)
            return last[1]

        h = 0.5 * dt
        qt = tuple(float(v) for v in q)
        qd, sigma, s = velocity(qt, 0)
        rows = [(0.0, qt, qd, s, sigma)]
        for k in range(steps):
            t = k * dt
            if k % per == 0:
                u0, u1 = (float(v) for v in as_vector(command(t, np.array(qt)), 2, "command"))
            qd1, sig1, _ = velocity(qt, sigma)
            qd2, _, _ = velocity((qt[0] + h * qd1[0], qt[1] + h * qd1[1], qt[2] + h * qd1[2]), sig1)
            qt = (qt[0] + dt * qd2[0], qt[1] + dt * qd2[1], qt[2] + dt * qd2[2])
            if not all(math.isfinite(v) for v in qt):
                raise SimulationDiverged(t + dt, "chip state", "non-finite pose")
            qd, sigma, s = velocity(qt, sig1)
            if (k + 1) % log_every == 0:
                rows.append((t + dt, qt, qd, s, sigma))
        return (np.array([r[0] for r in rows]), np.array([r[1] for r in rows]), np.array([r[2] for r in rows]),
                np.array([r[3] for r in rows]), np.array([r[4] for r in rows]))

    def _run_compiled(self, q: np.ndarray, steps: int, command, dt: float, per: int, log_every: int):
        """:meth:`_run_python` by :func:`._chip_kernel.advance`, one control period per call."""
        kernel = importlib.import_module("._chip_kernel", __package__)
        args = self._kernel_constants()
        n_rows = 1 + steps // log_every
        T, Q, QD, S = np.empty(n_rows), np.empty((n_rows, 3)), np.empty((n_rows, 3)), np.empty((n_rows, 4))
        SIG = np.empty(n_rows, dtype=np.int64)
        pose = np.array(q, dtype=float)
        memo = np.zeros((3, 6))
        memo[0, 5] = -1.0  # a key that matches no call
        sigma, u0, u1 = 0, 0.0, 0.0
        for k0 in range(0, max(steps, 1), per):  # the first call also logs the initial row, even for no step
            if k0 < steps:
                u0, u1 = (float(v) for v in as_vector(command(k0 * dt, pose.copy()), 2, "command"))
            sigma, bad = kernel.advance(*args, pose, sigma, u0, u1, k0, min(k0 + per, steps), dt, log_every, memo,
                                        T, Q, QD, S, SIG)
            if bad >= 0:
                raise SimulationDiverged(bad * dt + dt, "chip state", "non-finite pose")
        return T, Q, QD, S, SIG

    def _kernel_constants(self) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
        """(geometry (6, 4), friction (3,), support (17,)): the kernel's constants
        (:mod:`._chip_kernel`), read from this model and its SupportedChip now."""
        chip = self._float_chip
        assert chip is not None  # the compiled path is taken only with a SupportedChip's normal forces
        geometry = np.array(self._axial + self._lateral, dtype=float)
        friction = np.array([self.mu_d, self.mu_s, self.F_v])
        lo, hi = chip.array.positions.min(axis=0).tolist(), chip.array.positions.max(axis=0).tolist()
        fixed = chip.normal_force is not None
        support = np.array([float(fixed), chip.normal_force if fixed else 0.0, float(chip.clamp_to_supports),
                            lo[0], lo[1], hi[0], hi[1], 2.0 * chip.half_pitch, chip.load,
                            *chip.array.positions[:4].ravel().tolist()])
        return geometry, friction, support


__all__ = ["ReducedChip", "ReducedTrajectory"]
