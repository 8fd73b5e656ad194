"""The reduced model of the chip (Murphey 2006, Theorem 5.2): Table I at the origin, the σ of
least dissipation, and agreement with the dynamic chip as m, J → 0 with K large."""

from __future__ import annotations

import math

import numpy as np
import pytest

from forcecontrol.environments.friction import coulomb
from forcecontrol.reduction.actuator_array import ActuatorArray, SupportedChip, true_sigma
from forcecontrol.reduction.array_control import derived_fields, kinematic_fields
from forcecontrol.reduction.reduced_chip import ReducedChip


def _chip(mass=1e-3, inertia=5e-3, K=1000.0):
    return SupportedChip(ActuatorArray.murphey_2x2(), mass, inertia, coulomb(1.0), K=K, clamp_to_supports=True, load=9.81)


def test_each_vertex_is_table_I_at_the_origin_and_the_heaviest_contact_sticks():
    """At q = 0 the velocity with contact σ stuck is X^σ ū (Table I). Off centre the bilinear
    loads are unequal and the least-dissipation vertex is the weighted median: for a
    command along one input the heavier contact of the group across it sticks."""
    arr = ActuatorArray.murphey_2x2()
    red = ReducedChip(arr, lambda q: np.full(4, 2.45), 1.0)
    u = np.array([0.4, -0.7])
    qd_p, d, a, b = red.velocity_line(np.zeros(3), u)
    for sigma in (1, 2, 3, 4):
        i = sigma - 1
        np.testing.assert_allclose(qd_p - a[i] / b[i] * d, kinematic_fields(sigma) @ u, atol=1e-12)
    q = np.array([0.3, 0.2, 0.1])
    chip = _chip()
    red = ReducedChip(arr, chip.normal_forces, 1.0)
    qd, sigma, s = red.velocity(q, u)
    assert sigma in (1, 2, 3, 4) and s[sigma - 1] == 0.0
    np.testing.assert_allclose(qd, derived_fields(arr, sigma, q) @ u, atol=1e-10)
    N = chip.normal_forces(q)
    phi = lambda om: float(np.sum(N * np.abs(a + om * b)))  # noqa: E731
    qd_p, d, a, b = red.velocity_line(q, u)
    best = min(phi(-a[i] / b[i]) for i in range(4))
    assert phi(-a[sigma - 1] / b[sigma - 1]) == pytest.approx(best)


@pytest.mark.parametrize("u", [(0.5, 0.2), (-0.3, 0.6)])
def test_agrees_with_the_dynamic_chip_as_m_J_vanish_and_K_grows(u):
    """Open loop, constant commands from an off-centre pose, 0.5 s: the dynamic chip's pose
    tends to the reduced model's as (m, J) → 0 and K → ∞, and its sticking contact is the
    reduced model's σ. Bound: eq. 9's velocity error is at most the whole friction over the
    gain, μ W / K, so the pose error after T is at most μ W T / K; and it is first order
    in 1/K (ten times K, a tenth of the error, within a factor 2)."""
    q0 = np.array([0.3, -0.2, 0.4])
    u = np.asarray(u, float)
    arr = ActuatorArray.murphey_2x2()
    S = np.zeros((4, 2))
    S[np.arange(4), arr.groups] = math.sqrt(2.0)
    red = ReducedChip(arr, _chip().normal_forces, 1.0).simulate(q0, 0.5, lambda t, q: u, dt=1e-3)
    errs = []
    for K in (100.0, 1000.0):
        tr = _chip(K=K).simulate(q0, np.zeros(3), 0.5, lambda t, q, qd: S @ u, dt=1e-3)
        err = float(np.max(np.linalg.norm(tr.q - red.q, axis=1)))
        assert err <= 1.0 * 9.81 * 0.5 / K
        errs.append(err)
        late = tr.t > 0.05
        agree = np.mean(true_sigma(tr.modes)[late] == red.sigma[late])
        assert agree >= 0.9
    assert errs[1] <= 0.2 * errs[0]


@pytest.mark.parametrize("F_v", [0.0, 1.0, 50.0])
def test_the_chosen_velocity_minimises_the_dissipation_potential_on_the_line(F_v):
    """Against a brute-force scan of Σ μ N_i |s_i| + ½ F_v s_i² along the line of velocities
    the actuators allow: the chosen point is the minimiser, and every actuator moves at its
    command. Without a viscous part it is a vertex (one contact sticks); with a large one
    it can lie between vertices (no contact sticks, σ = 0)."""
    arr = ActuatorArray.murphey_2x2()
    chip = _chip()
    red = ReducedChip(arr, chip.normal_forces, 1.0, F_v=F_v)
    rng = np.random.default_rng(3)
    zero_seen = False
    for _ in range(20):
        q = np.array([*rng.uniform(-0.9, 0.9, 2), rng.uniform(-1, 1)])
        u = rng.uniform(-2, 2, 2)
        qd, sigma, s = red.velocity(q, u)
        qd_p, d, a, b = red.velocity_line(q, u)
        N = chip.normal_forces(q)
        def pot(om):
            sl = a[None, :] + np.atleast_1d(om)[:, None] * b[None, :]
            return np.sum(N * np.abs(sl) + 0.5 * F_v * sl**2, axis=1)

        om = float((qd - qd_p) @ d)
        grid = np.linspace(om - 5.0, om + 5.0, 20001)
        assert pot(om)[0] <= pot(grid).min() + 1e-9
        np.testing.assert_allclose(arr.jacobians(q)[0] @ qd, np.repeat(math.sqrt(2) * u, 2)[[0, 2, 1, 3]], atol=1e-12)
        zero_seen |= sigma == 0
    if F_v == 0.0:
        assert not zero_seen  # a weighted median: always a vertex
    if F_v == 50.0:
        assert zero_seen


def test_stiction_keeps_the_stuck_contact_while_its_reaction_is_within_mu_s_N():
    """With μ_s > μ_d a contact that sticks stays stuck while |λ| ≤ μ_s N, although the
    least-dissipation vertex (computed with μ_d) is another contact; with μ_s = μ_d it moves."""
    arr = ActuatorArray.murphey_2x2()
    N = np.array([2.4, 2.5, 2.5, 2.5])  # contact 1 slightly lighter: not the μ_d minimiser
    q = np.array([0.05, 0.02, 0.1])
    u = np.array([0.3, -0.4])
    free = ReducedChip(arr, lambda q: N, 1.0).velocity(q, u)[1]
    assert free != 0
    other = 1 + (free % 4)  # a neighbour of the minimiser
    sticky = ReducedChip(arr, lambda q: N, 1.0, mu_s=5.0).velocity(q, u, stuck=other)
    assert sticky[1] == other and sticky[2][other - 1] == 0.0
    assert ReducedChip(arr, lambda q: N, 1.0, mu_s=1.0).velocity(q, u, stuck=other)[1] == free


def test_the_velocity_line_is_the_least_norm_solution_of_the_axial_constraints():
    """At random poses and commands (lattice spacing 0.7 m): q̇_p is the least-norm solution
    of A_g q̇ = √2 ū (numpy's lstsq on the array's own Jacobian), d a unit vector of its null
    space, and a, b the slips B q̇_p, B d: the plain-float kinematics against the matrices."""
    arr = ActuatorArray.murphey_2x2(0.7)
    red = ReducedChip(arr, lambda q: np.full(4, 2.45), 1.0)
    rng = np.random.default_rng(3)
    for _ in range(20):
        q, u = rng.uniform(-2.0, 2.0, 3), rng.uniform(-5.0, 5.0, 2)
        A, B = arr.jacobians(q)
        Ag = A[[arr.groups.index(0), arr.groups.index(1)]]
        qd_p, d, a, b = red.velocity_line(q, u)
        np.testing.assert_allclose(qd_p, np.linalg.lstsq(Ag, math.sqrt(2.0) * u, rcond=None)[0], rtol=1e-12, atol=1e-12)
        np.testing.assert_allclose(Ag @ d, 0.0, atol=1e-12)
        assert np.linalg.norm(d) == pytest.approx(1.0, abs=1e-12)
        np.testing.assert_allclose(a, B @ qd_p, atol=1e-12)
        np.testing.assert_allclose(b, B @ d, atol=1e-12)


def test_the_numeric_modules_load_without_sympy():
    """``forcecontrol.reduction``'s SymPy modules load on first use: the scenario's numeric
    modules do not import SymPy (a fresh interpreter), and the package's names still resolve."""
    import subprocess
    import sys

    import forcecontrol.reduction as reduction

    code = ("import sys; import forcecontrol.reduction.array_control, forcecontrol.reduction.reduced_chip, "
            "forcecontrol.reduction.sigma_estimator; assert 'sympy' not in sys.modules, 'sympy imported'")
    subprocess.run([sys.executable, "-c", code], check=True, timeout=120)
    assert all(getattr(reduction, name) is not None for name in reduction.__all__)
    with pytest.raises(AttributeError):
        reduction.not_a_name  # noqa: B018
