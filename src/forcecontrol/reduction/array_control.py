"""Control of the actuator array in the derived information space (Murphey 2006, §VII, Table I,
eq. 9).

Kinematic states (Table I)
--------------------------
Near (x, y) = (0, 0) the chip on the 2 × 2 alternately orthogonal array moves, in each contact
state σ, as the kinematic system ``q̇ = X^σ ū`` (eq. 4) with two inputs, ū = (ū(1,1), ū(−1,1))
[m/s], one per actuator orientation:

    σ = 1:  q̇ = (−1, −1, 0) ū(1,1) + (1, −1, 1) ū(−1,1)      contact (1, 1) sticks
    σ = 2:  q̇ = (−1, −1, −1) ū(1,1) + (1, −1, 0) ū(−1,1)     contact (−1, 1) sticks
    σ = 3:  q̇ = (−1, −1, 0) ū(1,1) + (1, −1, −1) ū(−1,1)     contact (−1, −1) sticks
    σ = 4:  q̇ = (−1, −1, 1) ū(1,1) + (1, −1, 0) ū(−1,1)      contact (1, −1) sticks

(θ in rad, x, y in units of the array's half pitch, 1 m here). :func:`derived_fields`
recomputes them from the array's geometry: every actuator moves at its commanded speed
v_i = √2 ū_g (no slip along the axes; both actuators of a group share e_g, and at the origin
the rotation does not move a contact along its own axis, r_i ∥ e_i), and the one sticking
contact has no lateral slip, n_σ · ċ_σ = 0, which fixes θ̇. The other three slip sideways.

Control laws (Table I, derived)
-------------------------------
With V = c (x² + y² + θ²), c > 0, V̇ = 2c qᵀ X^σ ū, and V̇ = −λV reads

    qᵀ X^σ_1 ū_1 + qᵀ X^σ_2 ū_2 = −(λ/2) (x² + y² + θ²).

In each state exactly one input moves θ (the field whose third entry X_θ = ±1); set it so
that θ̇ = −kθ, ū_θ = −kθ / X_θ, with k = λ/2, and solve the equation above for the other,
ū_o = −[k (x² + y² + θ²) + (qᵀ X_θ-field) ū_θ] / (qᵀ X_o-field). This gives Table I:

    σ = 1:  ū(1,1) = [−kθ(θ + x − y) + k(θ² + x² + y²)] / (x + y),    ū(−1,1) = −kθ
    σ = 2:  ū(1,1) = kθ,    ū(−1,1) = [kθ(θ + x + y) − k(θ² + x² + y²)] / (x − y)
    σ = 3:  ū(1,1) = [−kθ(θ − x + y) + k(θ² + x² + y²)] / (x + y),    ū(−1,1) = kθ
    σ = 4:  ū(1,1) = −kθ,   ū(−1,1) = [−kθ(−θ + x + y) − k(θ² + x² + y²)] / (x − y)

The scan's signs are partly illegible; these are the ones V̇ = −λV requires, and they agree
with every legible sign of the table. The paper's "V̇ = −V" is λ = 1 (k = 1/2). The laws are
singular on x + y = 0 (σ = 1, 3) and x − y = 0 (σ = 2, 4); the commands are clipped to
|ū| ≤ ū_max there (V̇ = −λV then no longer holds exactly).

Backstepping (eq. 9)
--------------------
The velocity commands are implemented on the dynamic system by ``u_i = −K (v_i − v̄_i) + d_i``
with v_i the actuator's velocity and v̄_i = √2 ū_g its command (the √2 is a reading: Table I's
fields are per unit input ū, and an actuator's axis is a diagonal, so a unit ū moves the chip's
point along it at √2). d_i = 0 is the paper's reading, not a simplification: d is the force
that cannot be controlled. §IV writes the dynamics as u^a Y_a + d^b V_b "so that a
distinction between external forces that can be controlled and those that cannot can be
made", and §VII: "The d^b represent reaction forces due to slipping along the insulating
layer"; eq. 9 is justified by the sector condition on friction (Fig. 4), not by cancelling it.
The friction at the contacts is therefore not compensated: with Coulomb friction μN the loop
settles μN/K below its command.
"""

from __future__ import annotations

import math

import numpy as np

from .._validation import as_vector, positive
from ..errors import ConfigError
from .actuator_array import ActuatorArray

SIGMAS = (1, 2, 3, 4)

#: Table I of Murphey 2006 as printed: σ → (X_(1,1), X_(−1,1)), each (ẋ, ẏ, θ̇) per unit input.
TABLE_I_FIELDS: dict[int, tuple[tuple[float, float, float], tuple[float, float, float]]] = {
    1: ((-1.0, -1.0, 0.0), (1.0, -1.0, 1.0)),
    2: ((-1.0, -1.0, -1.0), (1.0, -1.0, 0.0)),
    3: ((-1.0, -1.0, 0.0), (1.0, -1.0, -1.0)),
    4: ((-1.0, -1.0, 1.0), (1.0, -1.0, 0.0)),
}


def _check_sigma(sigma: int) -> int:
    if sigma not in SIGMAS:
        raise ConfigError(f"sigma: expected a contact state in {list(SIGMAS)}, got {sigma!r}")
    return int(sigma)


def kinematic_fields(sigma: int) -> np.ndarray:
    """(3, 2) X^σ of Table I: columns X_(1,1) and X_(−1,1) [m/s, m/s, rad/s per m/s]."""
    return np.array(TABLE_I_FIELDS[_check_sigma(sigma)], dtype=float).T


def speed_scale(array: ActuatorArray) -> np.ndarray:
    """(n, 2) S with v = S ū at the origin: actuator speeds [m/s] per unit kinematic input,
    the same in every σ (the θ row of X^σ meets A's rotation column, which is 0 at the
    origin). For the 2 × 2 array, √2 for an actuator's own group and 0 for the other."""
    A, _ = array.jacobians(np.zeros(3))
    return A @ kinematic_fields(1)


def group_speed_scale(array: ActuatorArray) -> np.ndarray:
    """(n, 2) S with v̄_i = (S ū)_i = √2 ū_(group of i): every actuator of a group gets its
    group's command ("the rest are kinematically constrained to match the speeds of ū(1,1)
    and ū(−1,1)", Murphey 2006, §VII). Equals :func:`speed_scale` on the 2 × 2 array."""
    S = np.zeros((array.n, 2))
    S[np.arange(array.n), np.asarray(array.groups)] = math.sqrt(2.0)
    return S


def derived_fields(array: ActuatorArray, sigma: int, q=(0.0, 0.0, 0.0)) -> np.ndarray:
    """(3, 2) kinematic fields of contact state σ derived from the geometry at pose q: the
    columns solve, for ū = unit vectors, ``A_g q̇ = √2 ū_g`` for one actuator of each group
    and ``B_σ q̇ = 0`` for the sticking contact σ (its index σ − 1 in
    :meth:`ActuatorArray.murphey_2x2`). At q = 0 this is Table I."""
    sigma = _check_sigma(sigma)
    if array.n != 4:
        raise ConfigError(f"array: expected the 2 x 2 array of four actuators, got {array.n}")
    q = as_vector(q, 3, "q")
    A, B = array.jacobians(q)
    rows = [A[array.groups.index(0)], A[array.groups.index(1)], B[sigma - 1]]
    rhs = np.array([[math.sqrt(2.0), 0.0], [0.0, math.sqrt(2.0)], [0.0, 0.0]])
    return np.linalg.solve(np.array(rows), rhs)


def lyapunov_control(q, sigma: int, rate: float = 1.0, max_speed: float = math.inf) -> np.ndarray:
    """(2,) ū = (ū(1,1), ū(−1,1)) [m/s] solving V̇ = −λV for V = c(x² + y² + θ²) in state σ,
    built from the fields (module docstring); λ = ``rate`` [1/s]. Clipped to ±max_speed."""
    q = as_vector(q, 3, "q")
    rate = positive(rate, "rate")
    X = kinematic_fields(sigma)
    k = 0.5 * rate
    j = int(np.flatnonzero(X[2] != 0.0)[0])  # the input that turns the chip
    o = 1 - j
    u = np.zeros(2)
    u[j] = -k * q[2] / X[2, j]
    den = float(q @ X[:, o])
    num = -k * float(q @ q) - float(q @ X[:, j]) * u[j]
    u[o] = _safe_divide(num, den, max_speed)
    return np.clip(u, -max_speed, max_speed)


def table_one_control(q, sigma: int, k: float = 0.5, max_speed: float = math.inf) -> np.ndarray:
    """(2,) the control laws of Table I written out (module docstring), gain k [1/s]; they
    give V̇ = −2kV. Clipped to ±max_speed."""
    x, y, th = as_vector(q, 3, "q")
    sigma = _check_sigma(sigma)
    k = positive(k, "k")
    r2 = th * th + x * x + y * y
    if sigma == 1:
        u = (_safe_divide(-k * th * (th + x - y) + k * r2, x + y, max_speed), -k * th)
    elif sigma == 2:
        u = (k * th, _safe_divide(k * th * (th + x + y) - k * r2, x - y, max_speed))
    elif sigma == 3:
        u = (_safe_divide(-k * th * (th - x + y) + k * r2, x + y, max_speed), k * th)
    else:
        u = (-k * th, _safe_divide(-k * th * (-th + x + y) - k * r2, x - y, max_speed))
    return np.clip(np.array(u, dtype=float), -max_speed, max_speed)


def _safe_divide(num: float, den: float, limit: float) -> float:
    """num / den, or ±limit where the quotient would exceed it (the singular lines); 0 where
    both vanish (at the goal q = 0 the command is zero, not a saturated one)."""
    num, den = float(num), float(den)
    if num == 0.0:
        return 0.0
    if den == 0.0 or abs(num) >= limit * abs(den):
        if math.isinf(limit):
            raise ConfigError(
                f"control law: singular (denominator {den:.3g}) and no max_speed to clip the command to"
            )
        return math.copysign(limit, num) * (1.0 if den >= 0.0 else -1.0)
    return num / den


def lyapunov_rate(q, u, sigma: int) -> float:
    """V̇ / c = 2 qᵀ X^σ ū [1/s · m²] of V = c(x² + y² + θ²) under the kinematic system σ."""
    q = as_vector(q, 3, "q")
    return 2.0 * float(q @ kinematic_fields(sigma) @ as_vector(u, 2, "u"))


def backstepping_force(v, v_bar, K: float, d=0.0) -> np.ndarray:
    """Murphey 2006, eq. 9: u_i = −K (v_i − v̄_i) + d_i [N].

    v: (n,) actuator velocities [m/s]; v_bar: (n,) their commands [m/s]; K: gain [N s/m];
    d: (n,) or scalar additive force [N] (module docstring)."""
    v = np.asarray(v, dtype=float)
    K = positive(K, "K")
    u = -K * (v - as_vector(v_bar, v.size, "v_bar")) + as_vector(d, v.size, "d")
    return u


class ArrayController:
    """Table I control with eq. 9 backstepping on the 2 × 2 array.

    array: the actuators (:meth:`ActuatorArray.murphey_2x2`).
    K: backstepping gain [N s/m] (eq. 9).
    rate: λ of V̇ = −λV [1/s] (1: the paper's V̇ = −V).
    max_speed: clip of the kinematic commands |ū| [m/s].
    sigma: the contact state the law assumes, set by the estimator (``sigma_estimator``).

    ``commands(q)`` gives ū (2,); ``forces(q, v)`` the actuator forces (n,) [N] from the pose
    q (x, y, θ) and the actuators' own velocities v (n,) [m/s].
    """

    def __init__(self, array: ActuatorArray, K: float = 10.0, rate: float = 1.0, max_speed: float = 5.0, sigma: int = 1) -> None:
        if not isinstance(array, ActuatorArray) or array.n != 4:
            raise ConfigError("controller.array: expected the 2 x 2 ActuatorArray of four actuators")
        self.array = array
        self.K = positive(K, "controller.K")
        self.rate = positive(rate, "controller.rate")
        self.max_speed = positive(max_speed, "controller.max_speed")
        self.sigma = _check_sigma(sigma)
        self._S = speed_scale(array)

    def commands(self, q) -> np.ndarray:
        return lyapunov_control(q, self.sigma, self.rate, self.max_speed)

    def velocity_commands(self, q) -> np.ndarray:
        """(n,) v̄ = S ū [m/s]."""
        return self._S @ self.commands(q)

    def forces(self, q, v) -> np.ndarray:
        u = backstepping_force(v, self.velocity_commands(q), self.K)
        if not np.all(np.isfinite(u)):  # pragma: no cover - the commands are clipped and finite
            raise ConfigError(f"controller: non-finite actuator force {u}")
        return u


__all__ = [
    "SIGMAS",
    "TABLE_I_FIELDS",
    "kinematic_fields",
    "speed_scale",
    "derived_fields",
    "group_speed_scale",
    "lyapunov_control",
    "table_one_control",
    "lyapunov_rate",
    "backstepping_force",
    "ArrayController",
]
