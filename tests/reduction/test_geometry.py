"""Christoffel symbols, constrained connection and symmetric product (Murphey 2006, eqs 6,
12–17) against hand-derived closed forms, the closed-form planar arm, Lagrange-multiplier
dynamics integrated independently, and input validation."""

from __future__ import annotations

import functools
import numpy as np
import pytest
import sympy as sp
from scipy.integrate import solve_ivp

from forcecontrol.errors import ConfigError, ShapeError, UnknownNameError
from forcecontrol.reduction import (
    ContactState,
    SimpleMechanicalSystem,
    StickSlipSystem,
    actuator_array_system,
    christoffel_symbols,
    constrained_christoffel_symbols,
    covariant_derivative,
    planar_rigid_body,
    symmetric_product,
)
from forcecontrol.reduction.geometry import expression_is_zero
from forcecontrol.robots import PlanarArm

r, phi, th = sp.symbols("r phi theta", positive=True)
q1, q2 = sp.symbols("q1 q2", real=True)

# 2-link arm, exact parameters: lengths, masses, centres of mass, inertias
L1, L2, M1, M2, C1, C2, I1, I2 = (sp.Rational(v) for v in ("1", "4/5", "6/5", "7/10", "1/2", "2/5", "1/10", "1/20"))


def two_link_metric() -> sp.Matrix:
    """Joint-space inertia of the planar 2-link arm, written out by hand."""
    c = sp.cos(q2)
    m11 = M1 * C1**2 + I1 + I2 + M2 * (L1**2 + C2**2 + 2 * L1 * C2 * c)
    m12 = I2 + M2 * (C2**2 + L1 * C2 * c)
    m22 = I2 + M2 * C2**2
    return sp.Matrix([[m11, m12], [m12, m22]])


def planar_arm() -> PlanarArm:
    return PlanarArm(
        lengths=[float(L1), float(L2)], masses=[float(M1), float(M2)], com=[float(C1), float(C2)],
        inertias=[float(I1), float(I2)],
    )


def tip_x_one_form() -> list:
    """d(p_x) of the tip, p_x = l1 cos q1 + l2 cos(q1 + q2): the constraint 'tip x fixed'."""
    return [[-L1 * sp.sin(q1) - L2 * sp.sin(q1 + q2), -L2 * sp.sin(q1 + q2)]]


@functools.lru_cache(maxsize=None)
def arm_system(constrained: bool) -> SimpleMechanicalSystem:
    G = two_link_metric()
    tau = sp.Matrix([sp.Rational(1, 2), -sp.Rational(3, 10)])  # a constant joint torque [N m]
    return SimpleMechanicalSystem(
        (q1, q2), G, inputs=[G.inv() * tau], constraints=tip_x_one_form() if constrained else (),
        domain={q1: (-1.0, 1.0), q2: (0.3, 2.5)}, name="2-link arm",
    )


# --------------------------------------------------------------------------- Christoffel symbols


def test_christoffel_symbols_of_polar_coordinates():
    # G = dr² + r² dθ²: Γ^r_θθ = −r, Γ^θ_rθ = Γ^θ_θr = 1/r, all others 0 (by hand)
    Gam = christoffel_symbols(sp.diag(1, r**2), (r, th))
    expected = {(0, 1, 1): -r, (1, 0, 1): 1 / r, (1, 1, 0): 1 / r}
    for idx in np.ndindex(2, 2, 2):
        assert sp.simplify(Gam[idx] - expected.get(idx, 0)) == 0, idx


def test_christoffel_symbols_of_spherical_coordinates():
    # G = dr² + r² dφ² + r² sin²φ dθ² (φ polar angle), closed forms by hand
    Gam = christoffel_symbols(sp.diag(1, r**2, r**2 * sp.sin(phi) ** 2), (r, phi, th))
    expected = {
        (0, 1, 1): -r,
        (0, 2, 2): -r * sp.sin(phi) ** 2,
        (1, 0, 1): 1 / r, (1, 1, 0): 1 / r,
        (1, 2, 2): -sp.sin(phi) * sp.cos(phi),
        (2, 0, 2): 1 / r, (2, 2, 0): 1 / r,
        (2, 1, 2): sp.cos(phi) / sp.sin(phi), (2, 2, 1): sp.cos(phi) / sp.sin(phi),
    }
    for idx in np.ndindex(3, 3, 3):
        assert expression_is_zero(Gam[idx] - expected.get(idx, 0)), idx


def test_christoffel_symbols_give_the_planar_arm_coriolis_torques():
    # G Γ(q̇, q̇) is the Coriolis/centrifugal torque C(q, q̇) q̇ of the closed-form arm
    G = two_link_metric()
    Gam = christoffel_symbols(G, (q1, q2))
    qd1, qd2 = sp.symbols("qd1 qd2")
    qd = (qd1, qd2)
    coriolis = G * sp.Matrix([sum(Gam[i, j, k] * qd[j] * qd[k] for j in range(2) for k in range(2)) for i in range(2)])
    f_c = sp.lambdify((q1, q2, qd1, qd2), coriolis)
    f_G = sp.lambdify((q1, q2), G)
    arm = planar_arm()
    rng = np.random.default_rng(7)
    for _ in range(6):
        q, v = rng.uniform(-np.pi, np.pi, 2), rng.uniform(-3.0, 3.0, 2)
        st = arm.state(q, v)
        np.testing.assert_allclose(np.asarray(f_G(*q), float), st.M, rtol=1e-13, atol=1e-14)
        np.testing.assert_allclose(np.asarray(f_c(*q, *v), float).ravel(), st.tau_bias, rtol=1e-12, atol=1e-13)


def test_constant_metric_has_no_christoffel_symbols():
    body = planar_rigid_body()
    assert all(v == 0 for v in sp.flatten(body.christoffel.tolist()))


# --------------------------------------------------------------------------- constrained connection


def test_constrained_connection_keeps_the_distribution_invariant_actuator_array():
    # X, Y in D: ω(∇^D_X Y) = 0 identically, and ∇^D_X Y = P(∇_X Y) (the identity of the
    # geometry module's docstring), while the Levi-Civita derivative leaves D
    S = actuator_array_system().state(1)
    x, y, t = S.coordinates
    nx, ny, c = S.constraints
    X = sp.Matrix([c, 0, -nx])  # ω X = nx c − c nx = 0
    Y = (1 + x * t) * sp.Matrix([0, c, -ny])
    assert all(expression_is_zero(e) for e in S.constraints * sp.Matrix.hstack(X, Y))
    nabla_D = S.covariant_derivative(X, Y)
    assert all(expression_is_zero(e) for e in S.constraints * nabla_D)
    P_nabla = S.project(S.covariant_derivative(X, Y, constrained=False))
    assert all(expression_is_zero(a - b) for a, b in zip(nabla_D, P_nabla))
    assert not all(expression_is_zero(e) for e in S.constraints * S.covariant_derivative(X, Y, constrained=False))


def test_constrained_connection_keeps_the_distribution_invariant_arm():
    # non-constant metric, trigonometric constraint: checked at random points
    S = arm_system(constrained=True)
    a, b = S.constraints
    X = sp.Matrix([b, -a])  # spans D = ker ω
    Y = sp.cos(q2) * X
    nabla_D = S.covariant_derivative(X, Y)
    omega_nabla = S.lambdify(S.constraints * nabla_D)
    scale = S.lambdify(sp.Matrix.hstack(S.constraints.T, nabla_D))
    nabla_LC = S.lambdify(S.constraints * S.covariant_derivative(X, Y, constrained=False))
    for q in S.sample_configurations(8, seed=3):
        size = np.prod(np.linalg.norm(scale(q), axis=0))
        assert abs(omega_nabla(q).item()) <= 1e-12 * max(size, 1.0)
        assert abs(nabla_LC(q).item()) > 1e-3  # the unconstrained derivative does leave D


def test_constrained_connection_without_constraints_is_levi_civita():
    G = two_link_metric()
    assert constrained_christoffel_symbols(G, (), (q1, q2)) == christoffel_symbols(G, (q1, q2))
    S = arm_system(constrained=False)
    assert S.connection == S.christoffel


def _integrate(f, z0, T=1.0):
    sol = solve_ivp(f, (0.0, T), z0, method="DOP853", rtol=1e-11, atol=1e-12, dense_output=True)
    assert sol.success
    return sol


def _connection_ode(S, u):
    """q̈ⁱ = −Γ̃ⁱ_jk q̇ʲ q̇ᵏ + u^a (P Y_a)ⁱ (Murphey 2006, eq. 17)."""
    n = S.n
    Gam = S.lambdify(sp.Matrix(np.array(S.connection.tolist(), dtype=object).reshape(n, n * n)))
    PY = S.lambdify(sp.Matrix.hstack(*S.constrained_inputs))

    def f(t, z):
        q, v = z[:n], z[n:]
        a = -Gam(q).reshape(n, n, n) @ v @ v + PY(q) @ u
        return np.concatenate([v, a])

    return f


def test_constrained_geodesics_match_lagrange_multiplier_dynamics_arm():
    # reference: M q̈ + h = τ + ωᵀλ, ω q̈ + ω̇ q̇ = 0 with M, h, ω = J_tip,x, ω̇q̇ = (J̇q̇)_x all
    # from the closed-form PlanarArm, none from the symbolic connection
    S = arm_system(constrained=True)
    arm = planar_arm()
    tau = np.array([0.5, -0.3])

    def lagrange(t, z):
        q, v = z[:2], z[2:]
        st = arm.state(q, v, frames=("tip",))
        w = st.frames["tip"].J[0]
        K = np.block([[st.M, -w[:, None]], [w[None, :], np.zeros((1, 1))]])
        rhs = np.concatenate([tau - st.tau_bias, [-st.frames["tip"].Jdqd[0]]])
        return np.concatenate([v, np.linalg.solve(K, rhs)[:2]])

    q0 = np.array([0.4, 1.2])
    w0 = arm.state(q0, np.zeros(2), frames=("tip",)).frames["tip"].J[0]
    v0 = 1.5 * np.array([w0[1], -w0[0]]) / np.linalg.norm(w0)  # in D: ω q̇ = 0
    z0 = np.concatenate([q0, v0])
    a = _integrate(_connection_ode(S, np.array([1.0])), z0)
    b = _integrate(lagrange, z0)
    np.testing.assert_allclose(a.y[:, -1], b.y[:, -1], rtol=0, atol=1e-8)
    omega = S.lambdify(S.constraints)
    drift = max(abs(float(omega(z[:2]).ravel() @ z[2:])) for z in a.sol(np.linspace(0, 1, 41)).T)
    assert drift < 1e-8


def test_constrained_geodesics_match_lagrange_multiplier_dynamics_actuator_array():
    # nonholonomic lateral no-slip constraint of actuator (1, 1) in state σ = 1. Reference:
    # G q̈ = F u + ωᵀλ, ω q̈ + ω̇ q̇ = 0, with ω = (n_x, n_y, (r − p) × n) so that by hand
    # ω̇ q̇ = −(ẋ n_y − ẏ n_x) θ̇
    S = actuator_array_system().state(1)
    G, omega = S.lambdify(S.metric), S.lambdify(S.constraints)
    Y_raw = S.lambdify(sp.Matrix.hstack(*S.inputs))
    u = np.array([0.3, -0.2])

    def lagrange(t, z):
        q, v = z[:3], z[3:]
        w = omega(q).ravel()
        K = np.block([[G(q), -w[:, None]], [w[None, :], np.zeros((1, 1))]])
        wdot_v = -(v[0] * w[1] - v[1] * w[0]) * v[2]
        rhs = np.concatenate([G(q) @ Y_raw(q) @ u, [-wdot_v]])
        return np.concatenate([v, np.linalg.solve(K, rhs)[:3]])

    q0 = np.array([0.1, -0.2, 0.5])
    w0 = omega(q0).ravel()
    v0 = np.array([0.2, 0.1, -0.3])
    v0 = v0 - w0 * (w0 @ v0) / (w0 @ w0)  # in D
    z0 = np.concatenate([q0, v0])
    a = _integrate(_connection_ode(S, u), z0)
    b = _integrate(lagrange, z0)
    np.testing.assert_allclose(a.y[:, -1], b.y[:, -1], rtol=0, atol=1e-8)
    drift = max(abs(float(omega(z[:3]).ravel() @ z[3:])) for z in a.sol(np.linspace(0, 1, 41)).T)
    assert drift < 1e-8


# --------------------------------------------------------------------------- symmetric product


def test_symmetric_product_is_symmetric_and_the_sum_of_covariant_derivatives():
    S = arm_system(constrained=False)
    X, Y = sp.Matrix([sp.sin(q1), q2]), sp.Matrix([1, sp.cos(q1 + q2)])
    XY, YX = S.symmetric_product(X, Y), S.symmetric_product(Y, X)
    total = S.covariant_derivative(X, Y) + S.covariant_derivative(Y, X)
    assert all(expression_is_zero(a - b) for a, b in zip(XY, YX))
    assert all(expression_is_zero(a - b) for a, b in zip(XY, total))
    # the free functions agree with the methods
    assert symmetric_product(S.christoffel, X, Y, S.coordinates) == XY
    assert covariant_derivative(S.christoffel, X, Y, S.coordinates) == S.covariant_derivative(X, Y)


def test_covariant_derivative_against_finite_differences():
    # (∇_X Y)ⁱ = ∂Yⁱ/∂qʲ Xʲ + Γⁱ_jk Xʲ Yᵏ with ∂Y and Γ (from ∂G) by central differences
    S = arm_system(constrained=False)
    X, Y = sp.Matrix([sp.sin(q1), q2]), sp.Matrix([1 + q1**2, sp.cos(q1 + q2)])
    f_sym = S.lambdify(S.covariant_derivative(X, Y))
    fX, fY, fG = S.lambdify(X), S.lambdify(Y), S.lambdify(S.metric)
    h = 1e-6

    def d(f, q):
        return np.stack([(f(q + h * e) - f(q - h * e)) / (2 * h) for e in np.eye(2)], axis=-1)

    for q in S.sample_configurations(5, seed=11):
        dG = d(fG, q)  # dG[l, j, k] = ∂G_lj/∂qᵏ
        first = 0.5 * (dG + dG.transpose(0, 2, 1) - dG.transpose(2, 0, 1))
        Gam = np.linalg.solve(fG(q), first.reshape(2, 4)).reshape(2, 2, 2)
        Xq, Yq = fX(q).ravel(), fY(q).ravel()
        expected = d(fY, q).reshape(2, 2) @ Xq + np.einsum("ijk,j,k->i", Gam, Xq, Yq)
        np.testing.assert_allclose(f_sym(q).ravel(), expected, rtol=1e-8, atol=1e-9)


def test_planar_body_symmetric_products_match_hand_derivation():
    body = planar_rigid_body()
    x, y, t = body.coordinates
    m, J, h = (sp.Symbol(n, positive=True) for n in ("m", "J", "h"))
    Y1, Y2 = body.constrained_inputs
    hand = {
        (0, 0): sp.zeros(3, 1),
        (1, 1): 2 * h / (m * J) * sp.Matrix([sp.cos(t), sp.sin(t), 0]),
        (0, 1): h / (m * J) * sp.Matrix([sp.sin(t), -sp.cos(t), 0]),
    }
    fields = (Y1, Y2)
    for (i, j), expected in hand.items():
        got = body.symmetric_product(fields[i], fields[j])
        assert all(expression_is_zero(a - b) for a, b in zip(got, expected)), (i, j)


# --------------------------------------------------------------------------- validation


x_, y_ = sp.symbols("x y")


@pytest.mark.parametrize(
    "kwargs, error, words",
    [
        (dict(coordinates=(x_, y_), metric=[[1, 0, 0], [0, 1, 0]]), ShapeError, ["metric", "(2, 2)", "(2, 3)"]),
        (dict(coordinates=(x_, y_), metric=[[1, x_], [0, 1]]), ConfigError, ["metric", "symmetric", "metric[0, 1]"]),
        (dict(coordinates=("x", "y"), metric=sp.eye(2)), ConfigError, ["coordinates[0]", "Symbol"]),
        (dict(coordinates=(x_, x_), metric=sp.eye(2)), ConfigError, ["coordinates", "distinct"]),
        (dict(coordinates=(), metric=sp.eye(2)), ConfigError, ["coordinates", "at least one"]),
        (dict(coordinates=(x_, y_), metric=sp.eye(2), inputs=[[1, 0], [1, 0, 0]]), ShapeError, ["inputs[1]", "2 components", "got 3"]),
        (dict(coordinates=(x_, y_), metric=sp.eye(2), disturbances=[[1]]), ShapeError, ["disturbances[0]", "got 1"]),
        (dict(coordinates=(x_, y_), metric=sp.eye(2), constraints=[[1, 0, 0]]), ShapeError, ["constraints[0]", "got 3"]),
        (dict(coordinates=(x_, y_), metric=sp.eye(2), constraints=[[1, 0], [0, 1]]), ConfigError, ["constraints", "fewer than 2"]),
        (dict(coordinates=(x_, y_), metric=sp.diag(sp.Symbol("k"), 1)), ConfigError, ["metric", "['k']", "parameters"]),
        (dict(coordinates=(x_, y_), metric=sp.eye(2), inputs=[["a", 1]]), ConfigError, ["inputs[0][0]"]),
        (dict(coordinates=(x_, y_), metric=sp.eye(2), domain={x_: (1.0, -1.0)}), ConfigError, ["domain[x]", "low < high"]),
        (dict(coordinates=(x_, y_), metric=sp.eye(2), parameters={"k": 1.0}), ConfigError, ["parameters", "Symbols"]),
    ],
)
def test_system_validation_names_the_field(kwargs, error, words):
    kwargs = dict(kwargs)
    coords, metric = kwargs.pop("coordinates"), kwargs.pop("metric")
    with pytest.raises(error) as info:
        SimpleMechanicalSystem(coords, metric, **kwargs)
    for w in words:
        assert w in str(info.value), (w, str(info.value))


def test_dependent_constraints_are_rejected():
    z_ = sp.Symbol("z")
    S = SimpleMechanicalSystem((x_, y_, z_), sp.eye(3), constraints=[[1, 0, 0], [2, 0, 0]])
    with pytest.raises(ConfigError, match="constraints: expected linearly independent"):
        S.projectors


def test_stick_slip_validation_names_the_state():
    z_ = sp.Symbol("z")
    good = ContactState(constraints=([1, 0, 0],))
    bad = ContactState(constraints=([1, 0],))
    with pytest.raises(ShapeError, match=r"states\['b'\]\.constraints\[0\]"):
        StickSlipSystem((x_, y_, z_), sp.eye(3), [], {"a": good, "b": bad})
    with pytest.raises(ConfigError, match="states: expected a non-empty mapping"):
        StickSlipSystem((x_, y_, z_), sp.eye(3), [], {})
    with pytest.raises(ConfigError, match=r"states\['a'\]: expected a ContactState"):
        StickSlipSystem((x_, y_, z_), sp.eye(3), [], {"a": ([1, 0, 0],)})
    system = StickSlipSystem((x_, y_, z_), sp.eye(3), [], {"a": good})
    with pytest.raises(UnknownNameError, match="sigma: expected one of"):
        system.state("c")


def test_christoffel_symbols_validate_their_arguments():
    with pytest.raises(ShapeError, match="metric"):
        christoffel_symbols(sp.eye(3), (x_, y_))
    with pytest.raises(ConfigError, match=r"coordinates\[1\]"):
        christoffel_symbols(sp.eye(2), (x_, 2))
    with pytest.raises(ShapeError, match="X: expected a vector field of 2"):
        covariant_derivative(christoffel_symbols(sp.eye(2), (x_, y_)), [1, 2, 3], [1, 2], (x_, y_))
