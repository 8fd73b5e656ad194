"""The plant's lean Euler step (``Plant._euler_at_origins``, on
``PinocchioRobot.step_origins_by_id``): the same numbers, bit for bit, as the general step it
stands in for (the same step with the lean step switched off, and the step on whole frame
states), in contact and out of it, at a joint stop, with several contacts, with friction,
on a moving plane; and the pieces it is made of against the ones they replace. The Python
step throughout: its compiled arithmetic (numba, frictionless planes) is tested against it,
to round-off, in tests/sim/test_compiled_plane_step.py."""

from __future__ import annotations

import pickle

import numpy as np
import pytest

from forcecontrol.environments import BoxContact, Coulomb, HuntCrossley, KelvinVoigt, LinearSpring, PlaneContact
from forcecontrol.environments.friction import RegularisedFriction, SetValuedFriction
from forcecontrol.profiles import Hold, Sine
from forcecontrol.robots import PinocchioRobot, panda, puma560
from forcecontrol.sim import Plant

DT = 1e-4
FRAME = "panda_hand_tcp"
EULER = "semi-implicit-euler"


@pytest.fixture(scope="module")
def robot():
    return panda()


@pytest.fixture(autouse=True)
def _python_step(monkeypatch):
    """Every plant here without its compiled step (the Python step, bit for bit the general one)."""
    monkeypatch.setattr(Plant, "plane_step", lambda self: None)


def _same(a, b) -> bool:
    """Equal bit for bit, the signs of zeros included (NaN equal to NaN)."""
    a, b = np.asarray(a), np.asarray(b)
    return a.shape == b.shape and bool(np.array_equal(a, b, equal_nan=True)
                                       and np.array_equal(np.signbit(a), np.signbit(b)))


def _same_steps(a, b) -> bool:
    return _same(a[0], b[0]) and _same(a[1], b[1])


def _pressing(robot, q, qd, normal, depth, frame=FRAME, name="table", **contact):
    """A Kelvin–Voigt plane of normal ``normal`` that the frame's origin at (q, q̇) enters by ``depth`` [m]."""
    n = np.asarray(normal, dtype=float)
    n = n / np.linalg.norm(n)
    p = robot.frame_state(q, qd, frame).p
    return PlaneContact(name, frame, normal=n, point=p - depth * n, law=contact.pop("law", KelvinVoigt(1e4, 50.0)),
                        **contact)


def _general(plant: Plant, fn):
    """fn(plant) with the lean Euler step switched off: the general step (its _qdd)."""
    ids = plant._origin_ids
    plant._origin_ids = None
    try:
        return fn(plant)
    finally:
        plant._origin_ids = ids


def _on_frames(plant: Plant, fn):
    """fn(plant) on whole frame states (no origins path at all: step_frames, wrench)."""
    plant._origins_only = False
    try:
        return fn(plant)
    finally:
        plant._origins_only = True


class _Counting:
    """Counts the plant's calls of _qdd (the general step's q̈) and _qdd_of_terms (the solve)."""

    def __init__(self, plant: Plant) -> None:
        self.plant, self.qdd, self.terms = plant, 0, 0
        qdd, of_terms = plant._qdd, plant._qdd_of_terms

        def counted_qdd(*args):
            self.qdd += 1
            return qdd(*args)

        def counted_terms(*args):
            self.terms += 1
            return of_terms(*args)

        plant._qdd, plant._qdd_of_terms = counted_qdd, counted_terms  # type: ignore[method-assign]

    def undo(self) -> None:
        del self.plant._qdd, self.plant._qdd_of_terms


def _state(robot, seed, spread=0.05):
    rng = np.random.default_rng(seed)
    q = robot.q_home + rng.normal(0, spread, robot.nq)
    qd = rng.normal(0, 0.3, robot.nq)
    tau = rng.normal(0, 2.0, robot.nq)
    return q, qd, tau


@pytest.mark.parametrize("where", ["in contact", "out of contact", "pulling"])
@pytest.mark.parametrize("normal", [(0.0, 0.0, -1.0), (0.2, 0.1, -0.97)], ids=["axis", "tilted"])
def test_the_lean_step_is_the_general_step(robot, where, normal):
    """One step from many states: the lean step's (q', q̇') against the general step's and
    the step on frames, and the lean step is the one taken (no _qdd)."""
    for seed in range(20):
        q, qd, tau = _state(robot, seed)
        qd[[1, 2]] = -0.2
        tau[[1, 2]] = -0.0  # signed zeros: τ − Σ Jᵀh must treat them as the general step does
        depth = {"in contact": 2e-3, "out of contact": -2e-3, "pulling": 1e-5}[where]
        plant = Plant(robot, [_pressing(robot, q, qd, normal, depth)])
        plant.set_step(DT)
        if where == "pulling":  # in the plane, leaving it fast: the Kelvin–Voigt force is 0 (h of zeros)
            n = plant.contacts[0].normal
            qd = qd - 50.0 * np.linalg.pinv(robot.frame_state(q, qd, FRAME).J[:3]) @ n
        assert plant._origin_ids is not None
        count = _Counting(plant)
        lean = plant.step(EULER, q, qd, 0.0, DT, tau)
        assert count.qdd == 0 and count.terms == 0  # the lean step, in one pass
        count.undo()
        assert _same_steps(lean, _general(plant, lambda p: p.step(EULER, q, qd, 0.0, DT, tau)))
        assert _same_steps(lean, _on_frames(plant, lambda p: p.step(EULER, q, qd, 0.0, DT, tau)))


def test_the_lean_step_at_a_joint_stop_is_the_general_step(robot):
    """Joint 4 at its upper limit (−0.0698 rad) moving out, joint 6 past its lower one: the
    stops act (q projected, the outward velocity removed through M) in both steps alike,
    and the stops' counters are the same."""
    lo, hi = robot.q_limits
    q, qd, tau = _state(robot, 3)
    q[3], qd[3] = hi[3] - 1e-7, 0.5
    q[5], qd[5] = lo[5] + 1e-7, -0.4
    contact = _pressing(robot, q, qd, (0.0, 0.0, -1.0), 2e-3)
    metadata = []
    results = []

    def step(p):
        return p.step(EULER, q, qd, 0.0, DT, tau)

    for how in ("lean", "general"):
        plant = Plant(robot, [contact])
        plant.set_step(DT)
        results.append(step(plant) if how == "lean" else _general(plant, step))
        metadata.append(plant.joint_limit_metadata(results[-1][0][None, :]))
    assert _same_steps(*results)
    assert results[0][0][3] == hi[3] and results[0][0][5] == lo[5] and results[0][1][3] == 0.0
    assert metadata[0] == metadata[1] and metadata[0]["stop_engagements"][3] == 1
    # without the stops: past the limit, as the general step goes
    plant = Plant(robot, [contact], joint_stops=False)
    plant.set_step(DT)
    lean = plant.step(EULER, q, qd, 0.0, DT, tau)
    assert lean[0][3] > hi[3]
    assert _same_steps(lean, _general(plant, lambda p: p.step(EULER, q, qd, 0.0, DT, tau)))


def test_several_contacts_are_summed_as_the_general_step_sums_them(robot):
    """Two planes on the tool point (one frame, two contacts), a box on the flange and a plane
    on link 4, each in or out of contact by turns: the reactions summed in the same order."""
    for seed in range(12):
        q, qd, tau = _state(robot, 100 + seed)
        rng = np.random.default_rng(seed)
        depths = rng.choice([-1e-3, 2e-3], 3)
        contacts = [
            _pressing(robot, q, qd, (0.0, 0.0, -1.0), depths[0], name="table"),
            _pressing(robot, q, qd, (0.3, -0.9, 0.1), depths[1], name="wall"),
            _pressing(robot, q, qd, (1.0, 0.2, 0.0), depths[2], frame="panda_link4", name="elbow",
                      law=HuntCrossley(1e5, 0.3)),
            BoxContact("box", "panda_link8", center=robot.frame_state(q, qd, "panda_link8").p + [0.0, 0.0, 0.05],
                       half_extents=(0.1, 0.1, 0.05), law=LinearSpring(1e4), radius=0.01),
        ]
        plant = Plant(robot, contacts)
        plant.set_step(DT)
        assert plant._origin_ids is not None and len(plant._origin_ids) == 3  # three frames, four contacts
        lean = plant.step(EULER, q, qd, 0.0, DT, tau)
        assert _same_steps(lean, _general(plant, lambda p: p.step(EULER, q, qd, 0.0, DT, tau)))
        assert _same_steps(lean, _on_frames(plant, lambda p: p.step(EULER, q, qd, 0.0, DT, tau)))


FRICTIONS = [Coulomb(0.4), RegularisedFriction(SetValuedFriction(mu=0.3), v_reg=1e-3)]


@pytest.mark.parametrize("friction", FRICTIONS, ids=["coulomb", "regularised"])
def test_a_run_with_friction_is_the_general_run(robot, friction):
    """300 Euler steps against a tilted plane with friction that moves in and out (1 mm at
    50 Hz, the tool 0.1 mm in at rest): the steps in contact go through the solve (friction
    implicit) and the one after each through the general step, the others take the lean
    step; the same trajectory bit for bit, and the solve's flag the same after each step."""
    rng = np.random.default_rng(21)
    q0, qd0 = robot.q_home + rng.normal(0, 0.05, 7), rng.normal(0, 0.05, 7)
    tau0 = rng.normal(0, 1.0, 7)
    contact = _pressing(robot, q0, qd0, (0.2, 0.1, -0.97), 1e-4, friction=friction,
                        motion=Sine(amplitude=1e-3, freq_hz=50.0))
    plant = Plant(robot, [contact])
    plant.set_step(DT)

    def run(p):
        q, qd, out, flags = q0, qd0, [], []
        p.reset()
        for k in range(300):
            tau = tau0 * np.cos(2e-2 * k)  # pushing in and pulling out
            q, qd = p.step(EULER, q, qd, k * DT, DT, tau)
            out.append(np.concatenate((q, qd)))
            flags.append(p._friction_last_step)
        return np.array(out), flags

    lean, lean_flags = run(plant)
    general, general_flags = _general(plant, run)
    assert _same(lean, general) and lean_flags == general_flags
    assert any(lean_flags) and not all(lean_flags)  # some steps had the friction in the solve, some not


def test_friction_taken_explicitly_is_in_the_lean_step(robot):
    """Friction present but explicit (the step chosen for RK4, then an Euler step asked): the
    friction force is in the contact's wrench, and the lean step takes it as the general
    step does."""
    q, qd, tau = _state(robot, 7)
    plant = Plant(robot, [_pressing(robot, q, qd, (0.2, 0.1, -0.97), 2e-3, friction=Coulomb(0.4))])
    plant.set_step(DT, "rk4")
    count = _Counting(plant)
    lean = plant.step(EULER, q, qd, 0.0, DT, tau)
    assert count.qdd == 0 and count.terms == 0
    count.undo()
    assert _same_steps(lean, _general(plant, lambda p: p.step(EULER, q, qd, 0.0, DT, tau)))


def test_a_moving_plane_and_a_damped_robot_step_as_the_general_step():
    """A plane moving by a sine (the profile called at t) under a robot with joint damping
    (the ABA on τ − F q̇): the same steps at many times."""
    damped = panda(joint_damping=[0.5, 0.4, 0.3, 0.3, 0.1, 0.1, 0.05])
    q, qd, tau = _state(damped, 8)
    contact = _pressing(damped, q, qd, (0.0, 0.3, -0.95), 1e-3, motion=Sine(amplitude=2e-3, freq_hz=3.0))
    plant = Plant(damped, [contact])
    plant.set_step(DT)
    for t in np.linspace(0.0, 0.5, 40):
        lean = plant.step(EULER, q, qd, float(t), DT, tau)
        assert _same_steps(lean, _general(plant, lambda p: p.step(EULER, q, qd, float(t), DT, tau)))


def test_free_motion_and_another_robot_step_as_the_general_step(robot):
    """No contact (no frame: nothing computed before the ABA), and the PUMA 560 in contact."""
    q, qd, tau = _state(robot, 9)
    plant = Plant(robot)
    plant.set_step(DT)
    assert plant._origin_ids == ()
    lean = plant.step(EULER, q, qd, 0.0, DT, tau)
    assert _same_steps(lean, _general(plant, lambda p: p.step(EULER, q, qd, 0.0, DT, tau)))
    puma = puma560()
    q, qd, tau = _state(puma, 10)
    plant = Plant(puma, [_pressing(puma, q, qd, (0.0, 0.0, -1.0), 2e-3, frame="ee")])
    plant.set_step(DT)
    lean = plant.step(EULER, q, qd, 0.0, DT, tau)
    assert _same_steps(lean, _general(plant, lambda p: p.step(EULER, q, qd, 0.0, DT, tau)))


def test_the_general_cases_do_not_take_the_lean_step(robot):
    """Joint friction, RK4, given terms, arrays that are not float vectors, a robot subclass
    with its own step_origins: the general step (its _qdd or solve) each time."""
    q, qd, tau = _state(robot, 11)
    contact = _pressing(robot, q, qd, (0.0, 0.0, -1.0), 2e-3)
    plant = Plant(robot, [contact], joint_friction=True)
    plant.set_step(DT)
    count = _Counting(plant)
    plant.step(EULER, q, qd, 0.0, DT, tau)
    assert count.qdd == 1
    count.undo()
    plant = Plant(robot, [contact])
    plant.set_step(DT)
    count = _Counting(plant)
    plant.step("rk4", q, qd, 0.0, DT, tau)
    plant.step(EULER, list(q), qd, 0.0, DT, tau)
    plant.step(EULER, q.astype(np.float32), qd, 0.0, DT, tau)
    assert count.qdd == 4 + 1 + 1
    first = plant.terms(q, qd, 0.0)
    assert _same_steps(plant.step(EULER, q, qd, 0.0, DT, tau, first), plant.step(EULER, q, qd, 0.0, DT, tau))
    assert count.qdd == 6
    count.undo()

    class OwnOrigins(PinocchioRobot):
        lean_step = True  # its own step_origins, kept equal to state's (a user's choice)

        def step_origins(self, q, qd, frames):
            return super().step_origins(q, qd, frames)

    own = OwnOrigins(robot._init_args["urdf"], q_home=robot.q_home)
    assert own.lean_origin_ids((FRAME,)) is None
    plant = Plant(own, [contact])
    assert plant._origins_only and plant._origin_ids is None


def test_the_origins_by_id_are_the_step_origins(robot):
    """PinocchioRobot.step_origins_by_id against step_origins, frame by frame, in the order of
    the ids (a frame twice included)."""
    frames = (FRAME, "panda_link4", "panda_link8")
    ids = robot.lean_origin_ids(frames)
    assert ids == tuple(robot.frame_id(f) for f in frames)
    assert robot.step_origins_by_id(robot.q_home, np.zeros(7), ()) == []
    for seed in range(20):
        q, qd, _ = _state(robot, 200 + seed, spread=0.5)
        by_id = robot.step_origins_by_id(q, qd, ids + ids[:1])
        named = robot.step_origins(q, qd, frames)
        for (p, J, v), name in zip(by_id, frames + frames[:1]):
            p0, J0, v0 = named[name]
            assert _same(p, p0) and _same(J, J0) and _same(v, v0)


def test_the_reaction_as_h_dot_J_is_J_transposed_dot_h():
    """``h.dot(J)`` (the lean step's product) against ``J.T.dot(h)`` (the general step's),
    signed zeros included, on random Jacobians of 2 to 7 columns (some −0 entries) and
    wrenches (some with one nonzero entry, some with a moment)."""
    rng = np.random.default_rng(14)
    for k in range(3000):
        J = rng.normal(0, 1, (6, int(rng.integers(2, 8)))) * 10.0 ** rng.integers(-3, 3, (6, 1))
        J[rng.integers(0, 6), rng.integers(0, J.shape[1])] = -0.0
        h = np.zeros(6)
        if k % 3 == 0:
            h[2] = -rng.uniform(1, 9)
        elif k % 3 == 1:
            h[:3] = rng.normal(0, 50, 3)
        else:
            h[:] = rng.normal(0, 50, 6)
        assert _same(h.dot(J), J.T.dot(h))


def test_a_planes_inline_penetration_is_its_penetration():
    """evaluate's (δ, δ̇) formed in its body against penetration(), through a subclass that
    calls penetration() (its own, here PlaneContact's): the same wrenches, for a plane at
    rest at several values, a moving one, and a motion assigned after construction."""

    class Called(PlaneContact):
        def penetration(self, p, pd, t):
            return PlaneContact.penetration(self, p, pd, t)

    assert PlaneContact._own_penetration and not Called._own_penetration
    rng = np.random.default_rng(15)
    n, c = (0.3, -0.2, -0.9), (0.1, 0.2, 0.3)
    for motion in (Hold(0.0), Hold(-0.0), Hold(3e-3), Sine(amplitude=1e-3, freq_hz=2.0)):
        fast = PlaneContact("a", "tip", n, c, KelvinVoigt(2e4, 80.0), motion=Hold(1.0), friction=Coulomb(0.3))
        fast.motion = motion  # assigned: what the step reads follows
        called = Called("b", "tip", n, c, KelvinVoigt(2e4, 80.0), motion=motion, friction=Coulomb(0.3))
        assert fast.motion is motion
        hits = 0
        for _ in range(200):
            t = float(rng.uniform(0.0, 1.0))
            p = fast.surface_point(t) + float(rng.uniform(-2e-3, 4e-3)) * fast.normal + rng.normal(0, 0.05, 3)
            v = rng.normal(0, 0.5, 3)
            (h1, lin1), (h2, lin2) = fast.evaluate(p, v, t, True), called.evaluate(p, v, t, True)
            assert (h1 is None and h2 is None) or _same(h1, h2)
            assert (lin1 is None and lin2 is None) or (_same(lin1.F, lin2.F) and _same(lin1.G, lin2.G))
            hits += h1 is not None
            # and a 3-sequence that is not an array, read as penetration() reads it
            h3, _ = fast.evaluate(tuple(p), list(v), t)
            assert (h1 is None and h3 is None) or _same(h1, h3)
        assert 20 < hits < 180


def test_a_pickled_plant_steps_the_same(robot):
    """A plant sent to a worker process (pickled with its robot and contacts) takes the same
    lean step."""
    q, qd, tau = _state(robot, 12)
    plant = Plant(robot, [_pressing(robot, q, qd, (0.0, 0.0, -1.0), 2e-3, motion=Hold(1e-4))])
    plant.set_step(DT)
    copy = pickle.loads(pickle.dumps(plant))
    assert copy._origin_ids == plant._origin_ids
    assert _same_steps(copy.step(EULER, q, qd, 0.0, DT, tau), plant.step(EULER, q, qd, 0.0, DT, tau))
