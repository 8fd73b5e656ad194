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
    dt: float = 1e-3,
    exosystem_damping: float = 1e-4,
) -> dict[str, np.ndarray]:
    """LQR for a manipulator on a plane that moves along its normal as s(t), a sine of ω
    (Ohkami et al. 1996, §6, eqs 27–51).

    Linearisation (eqs 27–39) about the rest point (q0, λ0) of the plant's constrained
    dynamics (with the plant's Baumgarte terms for a control period dt), by central
    differences, with state x = [δq, δq̇], input δτ and outputs δλ and the tip's position
    along ``output_axis``; the exosystem d = [s, ṡ], ḋ = A_d d with A_d = [[0, 1], [−ω², 0]]
    (eqs 40–42); the augmented state X = [x, z, d] with z = ∫ δλ (eqs 43–47). The cost weighs
    the outputs (tip position error, δλ, z) by ``weights`` and δτ by R (eq. 48), not the
    disturbance states; since those are uncontrollable and undamped, the ARE on X has no
    stabilising solution as it stands, so A_d is damped by ``exosystem_damping`` (a
    vanishing discount that leaves the gains' limit) before solving (eqs 49–51),
    K = R⁻¹ (Bᵀ L + Nᵀ) with the cross term N of δλ's feedthrough.

    Returns K (m × 7), tau0 (the rest torque), the matrices and the closed-loop poles.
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

    def f(x, u, d):
        plant = Plant(robot, constraints=[PlaneConstraint("c", frame, n_axis, motion=_Held(d))])
        plant.set_step(dt)
        ev = plant.evaluate(x[:n], x[n:], 0.0, u)
        return np.concatenate([x[n:], ev.qdd]), ev.lam[:1], np.array([y_axis @ ev.state.frame(frame).p])

    x0, d0 = np.concatenate([q0, np.zeros(n)]), np.zeros(2)
    eps = 1e-6

    def jac(which, arg, size):
        cols = []
        for i in range(size):
            e = np.zeros(size)
            e[i] = eps
            a, b = [x0, tau0, d0], [x0, tau0, d0]
            a[arg], b[arg] = a[arg] + e, b[arg] - e
            cols.append((f(*a)[which] - f(*b)[which]) / (2 * eps))
        return np.column_stack(cols)

    A, B, E = jac(0, 0, 2 * n), jac(0, 1, n), jac(0, 2, 2)
    Cl, Dl, El = jac(1, 0, 2 * n), jac(1, 1, n), jac(1, 2, 2)
    Cy = jac(2, 0, 2 * n)
    nx = 2 * n + 1 + 2
    AA = np.zeros((nx, nx))
    AA[: 2 * n, : 2 * n], AA[: 2 * n, 2 * n + 1:] = A, E
    AA[2 * n, : 2 * n], AA[2 * n, 2 * n + 1:] = Cl[0], El[0]
    AA[2 * n + 1:, 2 * n + 1:] = np.array([[0.0, 1.0], [-omega * omega, 0.0]]) - exosystem_damping * np.eye(2)
    BB = np.zeros((nx, n))
    BB[: 2 * n], BB[2 * n] = B, Dl[0]
    Co = np.zeros((3, nx))
    Co[0, : 2 * n] = Cy[0]
    Co[1, : 2 * n], Co[1, 2 * n + 1:] = Cl[0], El[0]
    Co[2, 2 * n] = 1.0
    Do = np.zeros((3, n))
    Do[1] = Dl[0]
    W = np.diag(np.asarray(weights, dtype=float))
    Q, N, Rr = Co.T @ W @ Co, Co.T @ W @ Do, R * np.eye(n) + Do.T @ W @ Do
    L = sla.solve_continuous_are(AA, BB, Q, Rr, s=N)
    K = np.linalg.solve(Rr, BB.T @ L + N.T)
    return {"K": K, "tau0": tau0, "A": AA, "B": BB, "poles": np.linalg.eigvals(AA - BB @ K)}
