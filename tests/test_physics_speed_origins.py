"""The physics step on the contact frames' origins (``RobotModel.step_origins``,
``Contact.evaluate``, ``Plant._qdd_at_origins``): the same numbers, bit for bit, as the paths
they replace — the frames of ``step_frames``, the contact's ``wrench`` and
``friction_linearisation`` as two evaluations, and the plant's step on whole frame states."""

from __future__ import annotations

import numpy as np
import pytest

from forcecontrol.environments import BoxContact, Coulomb, KelvinVoigt, LinearSpring, PlaneContact
from forcecontrol.environments.friction import RegularisedFriction, SetValuedFriction
from forcecontrol.profiles import Sine
from forcecontrol.robots import LinearAxis, chiaverini_2link, panda
from forcecontrol.robots.state import FrameState
from forcecontrol.sim import Plant

DT = 1e-4
FRAME = "panda_hand_tcp"


@pytest.fixture(scope="module")
def robot():
    return panda()


def _same(a, b) -> bool:
    """Equal bit for bit, the signs of zeros included."""
    a, b = np.asarray(a), np.asarray(b)
    return a.shape == b.shape and bool(np.array_equal(a, b) and np.array_equal(np.signbit(a), np.signbit(b)))


def test_the_origins_are_the_step_frames(robot):
    rng = np.random.default_rng(3)
    arm = chiaverini_2link()  # the default step_origins, from step_frames
    axis = LinearAxis(0.3, 2.0, axis=(0.6, 0.0, -0.8), origin=(0.1, 0.2, 0.3))  # its own step_origins
    cases = [(robot, (FRAME, "panda_link4")), (arm, ("tip",)), (axis, ("tip",))]
    for model, frames in cases:
        for _ in range(20):
            q = model.q_home + rng.normal(0, 0.5, model.nq)
            qd = rng.normal(0, 1.0, model.nq)
            origins, fr = model.step_origins(q, qd, frames), model.step_frames(q, qd, frames)
            assert list(origins) == list(frames)
            for name in frames:
                p, J, v = origins[name]
                assert _same(p, fr[name].p) and _same(J, fr[name].J) and _same(v, fr[name].v)


def _frame(p, v) -> FrameState:
    return FrameState(np.asarray(p, dtype=float), np.eye(3), np.zeros((6, 2)), np.zeros(6),
                      np.concatenate((v, np.zeros(3))))


def _plane_wrench_as_before(c: PlaneContact, fs: FrameState, t: float) -> np.ndarray:
    """PlaneContact.wrench as it was written before evaluate (the replaced code)."""
    pd = fs.v[:3]
    delta, delta_dot = c.penetration(fs.p, pd, t)
    if delta <= 0.0:
        return np.zeros(6)
    f_n = c.law(delta, delta_dot)
    n0, n1, n2 = c.normal.tolist()
    h = np.array((f_n * n0, f_n * n1, f_n * n2, 0.0, 0.0, 0.0))
    if c.friction is not None and f_n > 0.0:
        h[:3] += c.friction.force((np.eye(3) - np.outer(c.normal, c.normal)) @ pd, f_n)
    return h


def _plane_linearisation_as_before(c: PlaneContact, fs: FrameState, t: float):
    if c.friction is None:
        return None
    pd = fs.v[:3]
    delta, delta_dot = c.penetration(fs.p, pd, t)
    if delta <= 0.0:
        return None
    f_n = c.law(delta, delta_dot)
    if f_n <= 0.0:
        return None
    return c._tangent_linearisation(np.eye(3) - np.outer(c.normal, c.normal), pd, f_n)


def _same_lin(a, b) -> bool:
    if a is None or b is None:
        return a is b
    return all(_same(x, y) for x, y in zip((a.P_t, a.v_t, a.F, a.G, a.band_slope, a.band_edge),
                                           (b.P_t, b.v_t, b.F, b.G, b.band_slope, b.band_edge)))


FRICTIONS = [None, Coulomb(0.4), RegularisedFriction(SetValuedFriction(mu=0.3), v_reg=1e-3)]


@pytest.mark.parametrize("friction", FRICTIONS, ids=["frictionless", "coulomb", "regularised"])
def test_a_planes_evaluation_is_its_wrench_and_linearisation(friction):
    rng = np.random.default_rng(5)
    n = np.array([0.3, -0.2, -0.9])
    c = PlaneContact("plane", "tip", normal=n, point=(0.1, 0.2, 0.3), law=KelvinVoigt(2e4, 80.0), friction=friction,
                     motion=Sine(amplitude=1e-3, freq_hz=2.0))
    n = c.normal
    hits = {"out": 0, "pulling": 0, "pushing": 0}
    for _ in range(300):
        t = float(rng.uniform(0.0, 1.0))
        # depths from -2 mm to 4 mm; fast outward rates make the Kelvin–Voigt law pull (f_n = 0)
        p = c.surface_point(t) + float(rng.uniform(-2e-3, 4e-3)) * n + rng.normal(0, 0.05, 3)
        v = rng.normal(0, 0.5, 3) - float(rng.choice([0.0, 5.0])) * n
        fs = _frame(p, v)
        h, lin = c.evaluate(fs.p, fs.v[:3], t, True)
        before = _plane_wrench_as_before(c, fs, t)
        assert _same(c.wrench(fs, t), before)
        assert (h is None and not before.any()) or _same(h, before)
        assert _same_lin(lin, _plane_linearisation_as_before(c, fs, t))
        assert _same_lin(c.friction_linearisation(fs, t), lin)
        assert c.evaluate(fs.p, fs.v[:3], t)[1] is None  # no linearisation unless asked
        delta, rate = c.penetration(fs.p, fs.v[:3], t)
        hits["out" if delta <= 0.0 else "pulling" if c.law(delta, rate) == 0.0 else "pushing"] += 1
    assert min(hits.values()) > 10, hits  # every branch was met


def _box_wrench_as_before(c: BoxContact, fs: FrameState) -> np.ndarray:
    pd = fs.v[:3]
    delta, n = c.depth_and_normal(fs.p)
    h = np.zeros(6)
    if delta <= 0.0:
        return h
    f_n = c.law(delta, float(n @ pd))
    if f_n <= 0.0:
        return h
    h[:3] = f_n * n
    if c.friction is not None:
        h[:3] += c.friction.force(pd - (n @ pd) * n, f_n)
    return h


@pytest.mark.parametrize("friction", FRICTIONS[:2], ids=["frictionless", "coulomb"])
def test_a_boxs_evaluation_is_its_wrench_and_linearisation(friction):
    rng = np.random.default_rng(6)
    c = BoxContact("box", "tip", center=(0.0, 0.0, 0.0), half_extents=(0.1, 0.2, 0.05), law=LinearSpring(1e4),
                   radius=0.01, friction=friction)
    touching = 0
    for _ in range(300):
        fs = _frame(rng.uniform(-0.13, 0.13, 3) * np.array([1.0, 1.5, 0.7]), rng.normal(0, 0.5, 3))
        h, lin = c.evaluate(fs.p, fs.v[:3], 0.0, True)
        before = _box_wrench_as_before(c, fs)
        assert _same(c.wrench(fs, 0.0), before)
        assert (h is None and not before.any()) or _same(h, before)
        if friction is None or h is None:
            assert lin is None
        else:
            delta, n = c.depth_and_normal(fs.p)
            f_n = c.law(delta, float(n @ fs.v[:3]))
            assert _same_lin(lin, c._tangent_linearisation(np.eye(3) - np.outer(n, n), fs.v[:3], f_n))
        touching += h is not None
    assert 30 < touching < 270


def _pressing(robot, q, qd, normal, depth, **contact):
    n = np.asarray(normal, dtype=float)
    p = robot.frame_state(q, qd, FRAME).p
    return PlaneContact("table", FRAME, normal=n, point=p - depth * n, law=KelvinVoigt(1e4, 50.0), **contact)


def _both_paths(plant: Plant, fn):
    """fn(plant) on the step of the frame origins and on the frame-state step it replaces."""
    assert plant._origins_only
    fast = fn(plant)
    plant._origins_only = False  # the step on whole frame states (step_frames, wrench)
    try:
        slow = fn(plant)
    finally:
        plant._origins_only = True
    return fast, slow


@pytest.mark.parametrize("integrator", ["semi-implicit-euler", "rk4"])
@pytest.mark.parametrize("where", ["in contact", "out of contact"])
def test_the_plant_step_on_origins_is_the_step_on_frames(robot, integrator, where):
    rng = np.random.default_rng(8)
    q = robot.q_home + rng.normal(0, 0.05, 7)
    qd = rng.normal(0, 0.3, 7)
    qd[[1, 2]] = -0.2
    tau = rng.normal(0, 2.0, 7)
    tau[[1, 2]] = -0.0  # signed zeros: the reaction torques must leave them as the frames path does
    depth = 2e-3 if where == "in contact" else -2e-3
    # joint friction on joints 0 and 3 only: the explicit (RK4) friction torque f_c reg(q̇) is −0
    # on joints 1 and 2 (f_c = 0, q̇ < 0)
    some_friction = panda(coulomb_friction=[0.5, 0.0, 0.0, 0.5, 0.0, 0.0, 0.0])
    for joint_friction in (False, True):
        arm = some_friction if joint_friction else robot
        contact = _pressing(arm, q, qd, (0.0, 0.0, -1.0), depth)
        plant = Plant(arm, [contact], joint_friction=joint_friction)
        plant.set_step(DT, integrator)
        fast, slow = _both_paths(plant, lambda p: p._qdd(q, qd, 0.0, tau))
        assert _same(fast, slow)
        fast, slow = _both_paths(plant, lambda p: p.step(integrator, q, qd, 0.0, DT, tau))
        assert _same(fast[0], slow[0]) and _same(fast[1], slow[1])


def test_a_short_run_on_origins_is_the_run_on_frames(robot):
    """200 Euler steps pressing into a tilted plane, with friction (its steps go through the
    solve) and without: the same trajectory bit for bit."""
    rng = np.random.default_rng(9)
    q0, qd0 = robot.q_home + rng.normal(0, 0.05, 7), rng.normal(0, 0.05, 7)
    tau = rng.normal(0, 1.0, 7)
    for friction in (None, RegularisedFriction(SetValuedFriction(mu=0.3), v_reg=1e-3)):
        contact = _pressing(robot, q0, qd0, (0.2, 0.1, -0.97), 1e-4, friction=friction)
        plant = Plant(robot, [contact])
        plant.set_step(DT)

        def run(p):
            q, qd, out = q0, qd0, []
            p.reset()
            for k in range(200):
                q, qd = p.step("semi-implicit-euler", q, qd, k * DT, DT, tau)
                out.append(np.concatenate((q, qd)))
            return np.array(out)

        fast, slow = _both_paths(plant, run)
        assert _same(fast, slow)
        assert np.ptp(fast[:, :7], axis=0).max() > 1e-6  # the arm moved


def test_the_terms_evaluate_each_contact_once_with_the_same_numbers(robot):
    """Plant.terms with evaluate (the contacts at their origins) against wrench and
    friction_linearisation called apart: the same wrenches, reaction torques and
    linearisations."""
    rng = np.random.default_rng(10)
    q, qd = robot.q_home + rng.normal(0, 0.05, 7), rng.normal(0, 0.3, 7)
    contact = _pressing(robot, q, qd, (0.0, 0.0, -1.0), 2e-3, friction=Coulomb(0.4))
    plant = Plant(robot, [contact])
    plant.set_step(DT)
    fast = plant.terms(q, qd, 0.0)
    plant._at_origin = (False,)
    slow = plant.terms(q, qd, 0.0)
    assert _same(fast.wrenches, slow.wrenches) and _same(fast.external, slow.external)
    assert len(fast.friction) == len(slow.friction) == 1
    assert _same(fast.friction[0][0], slow.friction[0][0]) and _same_lin(fast.friction[0][1], slow.friction[0][1])


def test_a_contact_that_redefines_its_wrench_is_stepped_on_its_frames(robot):
    class Doubled(PlaneContact):
        def wrench(self, fs, t):
            return 2.0 * super().wrench(fs, t)

    q, qd, tau = robot.q_home, np.zeros(7), np.zeros(7)
    n = (0.0, 0.0, -1.0)
    plain = _pressing(robot, q, qd, n, 2e-3)
    doubled = Doubled(plain.name, FRAME, normal=n, point=plain.point, law=plain.law)
    assert plain.origin_only and not doubled.origin_only
    plant = Plant(robot, [doubled])
    assert not plant._origins_only
    fs = robot.frame_state(q, qd, FRAME)
    expected = robot.forward_dynamics_at(q, qd, tau - fs.J.T @ (2.0 * plain.wrench(fs, 0.0)))
    assert _same(plant._qdd(q, qd, 0.0, tau), expected)


def test_a_free_step_computes_no_frames_and_is_the_step_on_frames(robot):
    rng = np.random.default_rng(12)
    q, qd, tau = robot.q_home + rng.normal(0, 0.05, 7), rng.normal(0, 0.3, 7), rng.normal(0, 2.0, 7)
    assert robot.step_origins(q, qd, ()) == {}
    plant = Plant(robot)
    plant.set_step(DT)
    fast, slow = _both_paths(plant, lambda p: p.step("semi-implicit-euler", q, qd, 0.0, DT, tau))
    assert _same(fast[0], slow[0]) and _same(fast[1], slow[1])


def test_a_plane_at_rest_penetrates_as_through_its_profile():
    """Hold's (value, 0, 0) read without the profile's call: the same (δ, δ̇) as the call
    gives (a subclass of Hold takes the call)."""
    from forcecontrol.profiles import Hold

    class CalledHold(Hold):
        pass

    rng = np.random.default_rng(13)
    for value in (0.0, -0.0, 3e-3, -1.7e-2):
        fast = PlaneContact("a", "tip", (0.3, -0.2, -0.9), (0.1, 0.2, 0.3), LinearSpring(1e4), motion=Hold(value))
        called = PlaneContact("b", "tip", (0.3, -0.2, -0.9), (0.1, 0.2, 0.3), LinearSpring(1e4), motion=CalledHold(value))
        for _ in range(50):
            p, v, t = rng.normal(0, 0.5, 3), rng.normal(0, 0.5, 3), float(rng.uniform(0, 5))
            assert all(_same(a, b) for a, b in zip(fast.penetration(p, v, t), called.penetration(p, v, t)))


def test_the_reaction_and_twist_products_are_the_matmuls():
    """``J.T.dot(h)`` and ``J.dot(q̇)`` (the step's products) against ``J.T @ h`` and
    ``J @ q̇``, signed zeros included, on random Jacobians (some with −0 entries) and wrenches
    (some with one nonzero entry, a frictionless plane on a coordinate axis)."""
    rng = np.random.default_rng(14)
    for k in range(2000):
        J = rng.normal(0, 1, (6, 7))
        J[rng.integers(0, 6), rng.integers(0, 7)] = -0.0
        h = np.zeros(6)
        if k % 2:
            h[2] = -rng.uniform(1, 9)
        else:
            h[:3] = rng.normal(0, 50, 3)
        qd = rng.normal(0, 1, 7)
        assert _same(J.T.dot(h), J.T @ h) and _same(J.dot(qd), J @ qd)


def test_a_surface_contact_of_its_own_wrench_alone_is_made_and_stepped_on_its_frames(robot):
    """A SurfaceContact subclass written as a Contact is (its own wrench, no evaluate) is made
    and stepped through its wrench; one that defines neither says so when its wrench is read."""
    from forcecontrol.environments import SurfaceContact

    class Pushing(SurfaceContact):  # a constant push along -z at the frame, as a user may write it
        def __init__(self):
            self.name, self.frame = "push", FRAME
            self._set_laws("push", LinearSpring(1e3), None, None)

        def wrench(self, fs, t):
            return np.array([0.0, 0.0, -3.0, 0.0, 0.0, 0.0])

    class Bare(SurfaceContact):
        def __init__(self):
            self.name, self.frame = "bare", FRAME
            self._set_laws("bare", LinearSpring(1e3), None, None)

    q, qd, tau = robot.q_home, np.zeros(7), np.zeros(7)
    push = Pushing()
    assert not push.origin_only
    plant = Plant(robot, [push])
    assert not plant._origins_only
    fs = robot.frame_state(q, qd, FRAME)
    expected = robot.forward_dynamics_at(q, qd, tau - fs.J.T @ push.wrench(fs, 0.0))
    assert _same(plant._qdd(q, qd, 0.0, tau), expected)
    with pytest.raises(TypeError, match="Bare: a SurfaceContact defines evaluate"):
        Bare()


def test_a_surface_contact_of_its_own_wrench_and_a_friction_law_steps_with_no_linearisation(robot):
    """Its friction is in its own wrench (explicit), as for a Contact: no linearisation,
    whatever the integrator (before: friction_linearisation read a missing evaluate)."""
    from forcecontrol.environments import SurfaceContact

    class Floor(SurfaceContact):
        def __init__(self):
            self.name, self.frame = "floor", FRAME
            self._set_laws("floor", LinearSpring(1e4), Coulomb(0.3), None)

        def wrench(self, fs, t):
            return np.array([0.0, 0.0, -3.0, 0.0, 0.0, 0.0])

    q, qd, tau = robot.q_home, np.zeros(7), np.zeros(7)
    floor = Floor()
    plant = Plant(robot, [floor])
    plant.set_step(1e-3, "semi-implicit-euler")
    fs = robot.frame_state(q, qd, FRAME)
    assert floor.friction_linearisation(fs, 0.0) is None
    terms = plant.terms(q, qd, 0.0)
    assert terms.friction == ()
    expected = robot.forward_dynamics_at(q, qd, tau - fs.J.T @ floor.wrench(fs, 0.0))
    assert _same(plant._qdd(q, qd, 0.0, tau), expected)


def test_a_robot_subclass_that_redefines_its_state_is_stepped_on_it():
    """The lean step (step_frames, step_origins, forward_dynamics_at) stands in for state and
    forward_dynamics only where the class that says lean_step redefines none of them: a
    subclass of the linear axis with its own state (here, shifted by 5 mm into the wall) is
    stepped on that state (before: the lean step bypassed it)."""
    from forcecontrol.robots import LinearAxis
    from forcecontrol.robots.base import takes_lean_step

    class Shifted(LinearAxis):
        def state(self, q, qd, frames=(), *, dynamics=True):
            return super().state(np.asarray(q) + 0.005, qd, frames, dynamics=dynamics)

    class Lean(LinearAxis):  # redefines nothing: lean
        pass

    wall = PlaneContact("wall", "tip", (1.0, 0.0, 0.0), (0.0, 0.0, 0.0), LinearSpring(1e4))
    assert takes_lean_step(LinearAxis(1.0)) and takes_lean_step(Lean(1.0)) and not takes_lean_step(Shifted(1.0))
    plant = Plant(Shifted(1.0), [wall], joint_stops=False)
    z = np.zeros(1)
    assert plant._qdd(z, z, 0.0, z)[0] == -50.0  # k δ / m = 1e4 · 0.005 / 1, away from the wall
    assert plant.solve(plant.terms(z, z, 0.0), z)[0][0] == -50.0
