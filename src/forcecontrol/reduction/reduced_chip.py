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
"""

from __future__ import annotations

import math
from dataclasses import dataclass
from typing import Callable

import numpy as np

from .._validation import as_vector, positive
from ..errors import ConfigError, SimulationDiverged
from .actuator_array import ActuatorArray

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
    mu_d, mu_s: sliding and static coefficients; F_v: viscous coefficient [N s/m].
    """

    def __init__(self, array: ActuatorArray, normal_forces: Callable[[np.ndarray], np.ndarray], mu_d: float,
                 mu_s: float | None = None, F_v: float = 0.0) -> None:
        if not isinstance(array, ActuatorArray) or array.n != 4:
            raise ConfigError("reduced.array: expected the 2 x 2 ActuatorArray of four actuators")
        self.array = array
        self.normal_forces = normal_forces
        self.mu_d = positive(mu_d, "reduced.mu_d")
        self.mu_s = self.mu_d if mu_s is None else positive(mu_s, "reduced.mu_s")
        if self.mu_s < self.mu_d:
            raise ConfigError(f"reduced.mu_s: expected >= mu_d = {self.mu_d}, got {self.mu_s}")
        self.F_v = positive(F_v, "reduced.F_v", allow_zero=True)
        self._g = (array.groups.index(0), array.groups.index(1))

    def velocity_line(self, q, u_bar):
        """(q̇_p (3,), d (3,), a (4,), b (4,)): the line of velocities the actuators allow at
        pose q under commands ū (2,) [m/s], and the slips s = a + ω b along it."""
        A, B = self.array.jacobians(as_vector(q, 3, "q"))
        Ag = A[list(self._g)]
        rhs = SQRT2 * as_vector(u_bar, 2, "u_bar")
        d = np.cross(Ag[0], Ag[1])
        d = d / np.linalg.norm(d)
        qd_p = np.linalg.lstsq(Ag, rhs, rcond=None)[0]
        return qd_p, d, B @ qd_p, B @ d

    def _potential(self, s, N):
        return float(np.sum(self.mu_d * N * np.abs(s) + 0.5 * self.F_v * s * s))

    def velocity(self, q, u_bar, stuck: int = 0):
        """(q̇ (3,), σ, s (4,)) at pose q under commands ū (2,); ``stuck`` is the contact
        state of the previous instant (1..4 or 0), used only for the static hysteresis."""
        qd_p, d, a, b = self.velocity_line(q, u_bar)
        N = np.asarray(self.normal_forces(q), dtype=float)[:4]
        tol = 1e-12 * (1.0 + float(np.max(np.abs(a))))
        if stuck in (1, 2, 3, 4) and self.mu_s > self.mu_d:
            i = stuck - 1
            if abs(b[i]) > 1e-12:
                om = -a[i] / b[i]
                s = a + om * b
                others = [j for j in range(4) if j != i]
                g = sum((self.mu_d * N[j] * math.copysign(1.0, s[j]) + self.F_v * s[j]) * b[j] for j in others if abs(s[j]) > tol)
                if abs(g) <= self.mu_s * N[i] * abs(b[i]):
                    s[i] = 0.0
                    return qd_p + om * d, stuck, s
        cands = [-a[i] / b[i] for i in range(4) if abs(b[i]) > 1e-12]
        if self.F_v > 0.0:
            pts = sorted(cands)
            edges = [-math.inf] + pts + [math.inf]
            for lo, hi in zip(edges[:-1], edges[1:]):
                if not math.isfinite(lo) and not math.isfinite(hi):
                    mid = 0.0
                elif not math.isfinite(lo):
                    mid = hi - 1.0
                elif not math.isfinite(hi):
                    mid = lo + 1.0
                else:
                    mid = 0.5 * (lo + hi)
                sgn = np.sign(a + mid * b)
                om = -(float(np.sum(self.mu_d * N * sgn * b)) + self.F_v * float(a @ b)) / (self.F_v * float(b @ b))
                if lo < om < hi:
                    cands.append(om)
        if not cands:  # pragma: no cover - b = 0 for every contact is impossible on this array
            cands = [0.0]
        phis = [self._potential(a + om * b, N) for om in cands]
        om = cands[int(np.argmin(phis))]
        s = a + om * b
        zero = np.flatnonzero(np.abs(s) <= 1e-9 * (1.0 + float(np.max(np.abs(s)))))
        sigma = int(zero[0]) + 1 if zero.size == 1 else 0
        if zero.size == 1:
            s[zero[0]] = 0.0
        return qd_p + om * d, sigma, s

    def simulate(self, q0, duration: float, command: Callable[[float, np.ndarray], np.ndarray], *,
                 dt: float = 1e-3, control_period: float = 0.01, log_every: int = 10) -> ReducedTrajectory:
        """Integrate q̇ = q̇(q, ū) (explicit midpoint, step dt [s]) under ``command(t_k, q) -> ū``
        (2,) [m/s], called every ``control_period`` [s] and held in between."""
        q = as_vector(q0, 3, "q0")
        duration, dt = positive(duration, "duration"), positive(dt, "dt")
        per = int(round(positive(control_period, "control_period") / dt))
        if per < 1 or abs(per * dt - control_period) > 1e-9 * control_period:
            raise ConfigError(f"control_period: expected a whole number of steps dt = {dt}, got {control_period}")
        steps = int(round(duration / dt))
        A0, _ = self.array.jacobians(q)
        u = np.zeros(2)
        sigma = 0
        rows = []
        qd, sigma, s = self.velocity(q, u, sigma)
        rows.append((0.0, q.copy(), qd, A0 @ qd, s, sigma))
        for k in range(steps):
            t = k * dt
            if k % per == 0:
                u = as_vector(command(t, q.copy()), 2, "command")
            qd1, sig1, _ = self.velocity(q, u, sigma)
            qd2, _, _ = self.velocity(q + 0.5 * dt * qd1, u, sig1)
            q = q + dt * qd2
            if not np.all(np.isfinite(q)):
                raise SimulationDiverged(t + dt, "chip state", "non-finite pose")
            qd, sigma, s = self.velocity(q, u, sig1)
            if (k + 1) % log_every == 0:
                A, _ = self.array.jacobians(q)
                rows.append((t + dt, q.copy(), qd, A @ qd, s, sigma))
        return ReducedTrajectory(
            t=np.array([r[0] for r in rows]), q=np.array([r[1] for r in rows]), qd=np.array([r[2] for r in rows]),
            v=np.array([r[3] for r in rows]), w=np.array([r[4] for r in rows]), sigma=np.array([r[5] for r in rows]),
        )


__all__ = ["ReducedChip", "ReducedTrajectory"]
