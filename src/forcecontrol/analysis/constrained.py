"""Manipulators under a rigid, time-varying holonomic constraint (Ohkami, Matsunaga &
Lakhani 1996, §6, eqs 11–26), in the paper's form and sign.

``M(q) q̈ + H(q, q̇) = τ + Jᵀ F_c`` (eq. 11), with the constraint Φ(p, t) = 0 on the
end-effector position p, D = ∂Φ/∂p and the contact force ``F_c = Dᵀ λ``. With V = D J_v,
differentiating Φ twice, ``V q̈ + V̇ q̇ + Φ_tt = 0`` (V̇ q̇ = D J̇_v q̇ for a constant D, the
plane), and eliminating q̈ = M⁻¹(τ + Vᵀ λ − H):

    λ = P⁻¹ [V M⁻¹ (H − τ) − V̇ q̇ − Φ_tt],       P = V M⁻¹ Vᵀ.

This is the multiplier :class:`~forcecontrol.sim.Plant` solves (there with Baumgarte terms,
which vanish on the constraint), written out independently here.
"""

from __future__ import annotations

import numpy as np

from ..errors import ConfigError
from ..robots.state import RobotState


def constraint_multiplier(state: RobotState, frame: str, D: np.ndarray, tau: np.ndarray, phi_tt: np.ndarray) -> np.ndarray:
    """λ [N] of eqs 15–26 at a state on the constraint (Φ = 0, Φ̇ = 0).

    state: the robot state with ``frame`` computed; D: (m, 3) constraint gradient;
    tau: (n,) joint torques [N m]; phi_tt: (m,) ∂²Φ/∂t² [m/s²].
    """
    fs = state.frame(frame)
    V = np.atleast_2d(D) @ fs.J[:3]
    Minv = np.linalg.inv(state.M)
    P = V @ Minv @ V.T
    Vdqd = np.atleast_2d(D) @ fs.Jdqd[:3]
    return np.linalg.solve(P, V @ Minv @ (state.tau_bias - tau) - Vdqd - np.atleast_1d(phi_tt))


def planar_two_link_ik(l1: float, l2: float, x: float, y: float, elbow: int = 1) -> np.ndarray:
    """Joint angles [rad] of a planar 2-link arm placing its tip at (x, y) [m]; elbow = +1
    or −1 picks the solution (law of cosines)."""
    c2 = (x * x + y * y - l1 * l1 - l2 * l2) / (2.0 * l1 * l2)
    if not -1.0 <= c2 <= 1.0:
        raise ConfigError(f"x, y: the point ({x}, {y}) is out of reach of links {l1}, {l2}")
    q2 = elbow * np.arccos(c2)
    q1 = np.arctan2(y, x) - np.arctan2(l2 * np.sin(q2), l1 + l2 * np.cos(q2))
    return np.array([q1, q2])


def design_plane_constraint_lqr(
    robot,
    frame: str,
    q0: np.ndarray,
    lam0: float,
    omega: float,
    *,
    normal=(1.0, 0.0, 0.0),
    output_axis=(0.0, 1.0, 0.0),
    weights=(1e4, 1.0, 100.0),
    R: float = 1e-3,
    exosystem_damping: float = 1e-4,
) -> dict[str, np.ndarray]:
    """LQR for a manipulator on a plane that moves along its normal as s(t), a sine of ω
    (Ohkami et al. 1996, §6, eqs 27–51).

    Linearisation (eqs 27–39) about the rest point (q0, λ0) of the constrained dynamics
    (the plant's multiplier, without stabilisation: on the constraint its Baumgarte terms
    vanish), by central differences, with input δτ, outputs δλ and the tip's position along
    ``output_axis``, and the exosystem d = [s, ṡ], ḋ = A_d d with A_d = [[0, 1], [−ω², 0]]
    (eqs 40–42).

    The state is the motion on the constraint. Linearised, the plane is ``C δq = s`` with
    C = nᵀ J_p(q0) (1, n): δq = T ξ + P s and δq̇ = T ξ̇ + P ṡ, with T (n, n − 1) an
    orthonormal basis of C's null space and P = Cᵀ/(C Cᵀ) (TᵀP = 0, so ξ = Tᵀ δq and
    ξ̇ = Tᵀ δq̇ exactly). Every derivative is taken along such a motion (ξ, ξ̇, and s or ṡ
    with its own δq or δq̇ = P), where Φ and Φ̇ vanish to first order; ξ̈ = Tᵀ δq̈. The
    constraint's own direction is not a state: in [δq, δq̇] it would add modes that only
    a stabilisation of the constraint's drift gives (its ω_b, tied to a step), on which
    the gains would then depend. The augmented state is X = [ξ, ξ̇, z, d] with z = ∫ δλ
    (eqs 43–47). The cost weighs the outputs (tip position error, δλ, z) by ``weights``
    and δτ by R (eq. 48), not the disturbance states; since those are uncontrollable and
    undamped, the ARE on X has no stabilising solution as it stands, so A_d is damped by
    ``exosystem_damping`` (a vanishing discount that leaves the gains' limit) before
    solving (eqs 49–51), K_X = R⁻¹ (Bᵀ L + Nᵀ) with the cross term N of δλ's feedthrough.

    Returns K (n, 2n + 3) on [δq, δq̇, z, d] (K_X with ξ = Tᵀ δq and ξ̇ = Tᵀ δq̇:
    ``[K_ξ Tᵀ, K_ξ̇ Tᵀ, K_z, K_d]``, what :class:`~forcecontrol.control.constrained.
    ConstrainedLQR` takes), tau0 (the rest torque), the matrices A, B of X, T and the
    closed-loop poles (2n + 1 of them: the motion's 2(n − 1), z's and the exosystem's two).
    """
    import scipy.linalg as sla

    from ..environments.constraint import PlaneConstraint
    from ..profiles import Profile
    from ..sim.plant import Plant

    class _Held(Profile):
        def __init__(self, d):
            self.d = d

        def __call__(self, t):
            return (self.d[0], self.d[1], -omega * omega * self.d[0])

    n_axis = np.asarray(normal, dtype=float)
    y_axis = np.asarray(output_axis, dtype=float)
    n = robot.nq
    st = robot.state(q0, np.zeros(n), [frame])
    D = n_axis[None, :]
    tau0 = st.tau_bias - (D @ st.frame(frame).J[:3]).T @ np.array([lam0])
    C = D @ st.frame(frame).J[:3]  # (1, n): the plane's linearisation, C δq = s
    P = C[0] / float(C[0] @ C[0])
    T = sla.null_space(C)  # (n, n − 1), orthonormal
    if T.shape[1] != n - 1:
        raise ConfigError(f"q0: the plane's normal meets no motion of frame {frame!r} at q0 (C = nᵀ J_p = {C[0]})")

    def f(q, qd, u, d):
        plant = Plant(robot, constraints=[PlaneConstraint("c", frame, n_axis, motion=_Held(d))])
        ev = plant.evaluate(q, qd, 0.0, u)
        return T.T @ ev.qdd, ev.lam[:1], np.array([y_axis @ ev.state.frame(frame).p])

    eps = 1e-6
    zero_n, zero_d = np.zeros(n), np.zeros(2)
    # the directions of the motion on the constraint: (δq, δq̇, δτ, d) per column of X's ξ, ξ̇, s, ṡ, then δτ
    directions = ([(T[:, i], zero_n, zero_n, zero_d) for i in range(n - 1)]
                  + [(zero_n, T[:, i], zero_n, zero_d) for i in range(n - 1)]
                  + [(P, zero_n, zero_n, np.array([1.0, 0.0])), (zero_n, P, zero_n, np.array([0.0, 1.0]))]
                  + [(zero_n, zero_n, np.eye(n)[i], zero_d) for i in range(n)])

    def derivative(direction):
        dq, dqd, du, dd = direction
        plus = f(q0 + eps * dq, eps * dqd, tau0 + eps * du, eps * dd)
        minus = f(q0 - eps * dq, -eps * dqd, tau0 - eps * du, -eps * dd)
        return [(a - b) / (2 * eps) for a, b in zip(plus, minus)]

    cols = [derivative(dirn) for dirn in directions]  # each: (ξ̈ (n − 1), δλ (1), y (1))
    m = n - 1
    x_cols, d_cols, u_cols = cols[: 2 * m], cols[2 * m: 2 * m + 2], cols[2 * m + 2:]
    Axi = np.column_stack([c[0] for c in x_cols])  # ξ̈ of [ξ, ξ̇]
    Exi = np.column_stack([c[0] for c in d_cols])  # ξ̈ of d
    Bxi = np.column_stack([c[0] for c in u_cols])  # ξ̈ of δτ
    Cl, El, Dl = (np.array([c[1][0] for c in g]) for g in (x_cols, d_cols, u_cols))
    Cy, Ey = np.array([c[2][0] for c in x_cols]), np.array([c[2][0] for c in d_cols])
    nx = 2 * m + 1 + 2
    AA = np.zeros((nx, nx))
    AA[:m, m: 2 * m] = np.eye(m)
    AA[m: 2 * m, : 2 * m], AA[m: 2 * m, 2 * m + 1:] = Axi, Exi
    AA[2 * m, : 2 * m], AA[2 * m, 2 * m + 1:] = Cl, El
    AA[2 * m + 1:, 2 * m + 1:] = np.array([[0.0, 1.0], [-omega * omega, 0.0]]) - exosystem_damping * np.eye(2)
    BB = np.zeros((nx, n))
    BB[m: 2 * m], BB[2 * m] = Bxi, Dl
    Co = np.zeros((3, nx))
    Co[0, : 2 * m], Co[0, 2 * m + 1:] = Cy, Ey
    Co[1, : 2 * m], Co[1, 2 * m + 1:] = Cl, El
    Co[2, 2 * m] = 1.0
    Do = np.zeros((3, n))
    Do[1] = Dl
    W = np.diag(np.asarray(weights, dtype=float))
    Q, N, Rr = Co.T @ W @ Co, Co.T @ W @ Do, R * np.eye(n) + Do.T @ W @ Do
    L = sla.solve_continuous_are(AA, BB, Q, Rr, s=N)
    KX = np.linalg.solve(Rr, BB.T @ L + N.T)
    K = np.hstack([KX[:, :m] @ T.T, KX[:, m: 2 * m] @ T.T, KX[:, 2 * m:]])
    return {"K": K, "tau0": tau0, "A": AA, "B": BB, "T": T, "poles": np.linalg.eigvals(AA - BB @ KX)}
