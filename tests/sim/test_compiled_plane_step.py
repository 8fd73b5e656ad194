"""The plant's compiled physics step on frictionless planes (sim._compiled_plane_step, numba)
against its Python step (Plant.compiled_step = False, itself the general step bit for bit:
tests/test_plant_step_lean.py): one step to round-off over drawn states and the structure's
features (tilted and moving planes, the three normal laws, several contacts and frames,
damped joints, a hard stop, out of contact), a run of many steps, the contacts' changes it
follows, what it does not carry, and a plant sent to another process."""

from __future__ import annotations

import pickle

import numpy as np
import pytest

from forcecontrol.environments import BoxContact, Coulomb, HuntCrossley, KelvinVoigt, LinearSpring, PlaneContact
from forcecontrol.environments.normal_laws import NormalLaw
from forcecontrol.profiles import Sine
from forcecontrol.robots import panda
from forcecontrol.robots.compiled import AVAILABLE
from forcecontrol.sim import Plant
from forcecontrol.sim._compiled_plane_step import CompiledPlaneStep, why_not

pytestmark = pytest.mark.skipif(not AVAILABLE, reason="numba (forcecontrol[fast]) is not installed")

DT = 1e-4  # [s]
EULER = "semi-implicit-euler"
TCP, HAND = "panda_hand_tcp", "panda_hand"
# one step's round-off: q and q̇ are O(1); q̈ Δt carries the contact's and the ABA's round-off
# (forces to 1e3 N at these depths: q̈ ≲ 1e4 rad/s², 1e-16 relative of it, times Δt)
TOL = 1e-13


@pytest.fixture(scope="module")
def robot():
    return panda()


@pytest.fixture(scope="module")
def damped():
    return panda(joint_damping=[0.8, 0.8, 0.6, 0.6, 0.3, 0.3, 0.2])


def _state(robot, seed):
    rng = np.random.default_rng(seed)
    return robot.q_home + rng.normal(0, 0.1, 7), rng.normal(0, 0.3, 7), rng.normal(0, 3.0, 7)


def _plane(robot, q, qd, normal, depth, frame=TCP, name="table", law=None, **kw):
    """A plane of normal ``normal`` that the frame's origin at (q, q̇) enters by ``depth`` [m]."""
    n = np.asarray(normal, dtype=float) / np.linalg.norm(normal)
    p = robot.frame_state(q, qd, frame).p
    return PlaneContact(name, frame, normal=n, point=p - depth * n, law=law or KelvinVoigt(1e4, 50.0), **kw)


def _both(plant, q, qd, t, tau):
    """(the compiled step, the Python step) of ``plant`` from (q, q̇, t) under τ, the first
    checked to have run on the compiled step."""
    compiled = plant.plane_step()
    assert compiled is not None
    calls = []
    step = compiled.step
    compiled.step = lambda *args: calls.append(args) or step(*args)  # counted, on this instance
    try:
        fast = plant.step(EULER, q, qd, t, DT, tau)
    finally:
        del compiled.step
    assert len(calls) == 1
    plant.compiled_step = False
    try:
        slow = plant.step(EULER, q, qd, t, DT, tau)
    finally:
        plant.compiled_step = True
    return fast, slow


def _gap(a, b) -> float:
    return max(float(np.max(np.abs(x - y))) for x, y in zip(a, b))


CASES = {
    "in contact, tilted": lambda r, q, qd: [_plane(r, q, qd, (0.2, -0.3, -0.9), 2e-3)],
    "out of contact": lambda r, q, qd: [_plane(r, q, qd, (0.0, 0.0, -1.0), -1e-3)],
    "a plain spring": lambda r, q, qd: [_plane(r, q, qd, (0.0, 0.1, -1.0), 3e-3, law=LinearSpring(2e4))],
    "Hunt-Crossley": lambda r, q, qd: [_plane(r, q, qd, (0.1, 0.0, -1.0), 4e-3, law=HuntCrossley(3e5, 2e4, 1.5))],
    "a moving plane": lambda r, q, qd: [_plane(r, q, qd, (0.0, 0.3, -0.95), 1e-3, motion=Sine(2e-3, 3.0))],
    "three contacts on two frames, one out": lambda r, q, qd: [
        _plane(r, q, qd, (0.0, 0.0, -1.0), 2e-3),
        _plane(r, q, qd, (-1.0, 0.0, 0.0), 1e-3, frame=HAND, name="wall", law=LinearSpring(5e3)),
        _plane(r, q, qd, (0.0, 1.0, 0.0), -2e-3, name="side", law=HuntCrossley(1e5, 1e3, 1.2))],
}


@pytest.mark.parametrize("case", list(CASES))
@pytest.mark.parametrize("seed", range(4))
def test_one_step_is_the_python_steps(robot, damped, case, seed):
    """From drawn states, on the plain and on a damped Panda: the compiled step is the Python
    step to round-off, at several times (the moving plane moves)."""
    for arm in (robot, damped):
        q, qd, tau = _state(arm, seed)
        plant = Plant(arm, CASES[case](arm, q, qd))
        plant.set_step(DT)
        for t in (0.0, 0.07, 0.31):
            fast, slow = _both(plant, q, qd, t, tau)
            assert _gap(fast, slow) <= TOL, (case, seed, t)


def test_a_hard_stop_is_the_plants(robot):
    """A joint driven past its limit: the compiled step hands it to the plant's stops, as the
    Python step does (on the limit, its outward speed removed; counted once)."""
    q, qd, tau = _state(robot, 7)
    hi = robot.q_limits[1]
    q[3], qd[3] = hi[3] - 1e-7, 0.5
    plant = Plant(robot, [_plane(robot, q, qd, (0.0, 0.0, -1.0), 2e-3)])
    plant.set_step(DT)
    fast, slow = _both(plant, q, qd, 0.0, tau)
    assert fast[0][3] == hi[3] and fast[1][3] == 0.0
    assert _gap(fast, slow) <= TOL
    assert plant._stop_steps[3] == 2  # one engagement each, the stop the plant's own


def test_a_run_is_the_python_runs(robot):
    """2000 physics steps from rest, gravity held and the tool pushed with 20 N into a tilted
    plane that moves (1 mm at 5 Hz), the hand near a wall, both ways: the same trajectory to
    1e-10, the tool in contact throughout."""
    q0 = robot.q_home.copy()
    qd0 = np.zeros(7)
    n = np.array([0.1, 0.0, -1.0]) / np.linalg.norm([0.1, 0.0, -1.0])
    contacts = [_plane(robot, q0, qd0, n, 1e-3, motion=Sine(1e-3, 5.0)),
                _plane(robot, q0, qd0, (0.0, -1.0, 0.0), -5e-4, frame=HAND, name="wall", law=LinearSpring(3e3))]
    st = robot.state(q0, qd0, (TCP,))
    tau = st.g + st.frames[TCP].J[:3].T @ (20.0 * n)  # gravity held, 20 N along n
    runs = []
    for compiled in (True, False):
        plant = Plant(robot, contacts)
        plant.set_step(DT)
        plant.compiled_step = compiled
        q, qd, touching = q0.copy(), qd0.copy(), 0
        for k in range(2000):
            q, qd = plant.step(EULER, q, qd, k * DT, DT, tau)
            touching += bool(compiled and plant.plane_step().W[0, 2] != 0.0)
        runs.append((q, qd, touching))
    assert _gap(runs[0][:2], runs[1][:2]) <= 1e-10
    assert runs[0][2] == 2000


class _Cubic(NormalLaw):
    """A user's law, f_n = k δ³, which the step does not compile."""

    def __call__(self, delta: float, delta_dot: float) -> float:
        return 1e9 * delta**3 if delta > 0.0 else 0.0

    def stiffness_bound(self) -> float:
        return 3e5


def test_it_follows_the_contacts_changes(robot):
    """A contact's law, normal, point or motion changed after the step was made: it steps on
    the new ones (the Python step's numbers); a law it does not compile sends the plant to
    its Python step, bit for bit."""
    q, qd, tau = _state(robot, 11)
    table = _plane(robot, q, qd, (0.0, 0.0, -1.0), 2e-3)
    plant = Plant(robot, [table])
    plant.set_step(DT)
    before = plant.step(EULER, q, qd, 0.0, DT, tau)
    table.law = KelvinVoigt(3e4, 10.0)
    fast, slow = _both(plant, q, qd, 0.0, tau)
    assert _gap(fast, slow) <= TOL and _gap(fast, before) > 1e-9
    for change in (lambda: setattr(table, "normal", (0.1, 0.0, -1.0)),
                   lambda: setattr(table, "point", table.point + (0.0, 0.0, 5e-4)),
                   lambda: setattr(table, "motion", Sine(1e-3, 2.0))):
        last = fast
        change()
        fast, slow = _both(plant, q, qd, 0.05, tau)
        assert _gap(fast, slow) <= TOL and _gap(fast, last) > 1e-12
    table.law = _Cubic()
    assert not plant.plane_step().ready()
    got = plant.step(EULER, q, qd, 0.05, DT, tau)
    plant.compiled_step = False
    assert all(np.array_equal(a, b) for a, b in zip(got, plant.step(EULER, q, qd, 0.05, DT, tau)))


def test_what_it_does_not_carry_is_named(robot):
    q, qd, _ = _state(robot, 1)
    rough = Plant(robot, [_plane(robot, q, qd, (0.0, 0.0, -1.0), 1e-3, friction=Coulomb(0.3))])
    assert why_not(rough) == "the contacts are not frictionless planes" and rough.plane_step() is None
    box = Plant(robot, [BoxContact("box", TCP, center=robot.frame_state(q, qd, TCP).p, half_extents=(0.1, 0.1, 0.1),
                                   law=KelvinVoigt(1e4))])
    assert why_not(box) == "the contacts are not frictionless planes"
    own = Plant(robot, [_plane(robot, q, qd, (0.0, 0.0, -1.0), 1e-3, law=_Cubic())])
    assert why_not(own) == "a contact's normal law is not one of LinearSpring, KelvinVoigt, HuntCrossley"
    assert own.plane_step() is None
    own.contacts[0].law = LinearSpring(1e4)  # asked again, it looks again
    assert isinstance(own.plane_step(), CompiledPlaneStep)
    assert isinstance(Plant(robot, [_plane(robot, q, qd, (0.0, 0.0, -1.0), 1e-3)]).plane_step(), CompiledPlaneStep)


def test_other_arguments_take_the_python_step(robot):
    """τ as a list, or of the wrong size, is the Python step's to handle: the same numbers, or
    the same error."""
    q, qd, tau = _state(robot, 5)
    plant = Plant(robot, [_plane(robot, q, qd, (0.0, 0.0, -1.0), 2e-3)])
    plant.set_step(DT)
    fast = plant.step(EULER, q, qd, 0.0, DT, tau)
    assert _gap(plant.step(EULER, q, qd, 0.0, DT, tau.tolist()), fast) <= TOL
    errors = []
    for compiled in (True, False):
        plant.compiled_step = compiled
        with pytest.raises(Exception) as caught:
            plant.step(EULER, q, qd, 0.0, DT, tau[:6])
        errors.append((type(caught.value), str(caught.value)))
    assert errors[0] == errors[1]


@pytest.mark.parametrize("law", [LinearSpring(2e4), KelvinVoigt(1e4, 50.0), HuntCrossley(3e5, 2e4, 1.5)],
                         ids=lambda law: type(law).__name__)
def test_the_compiled_laws_are_the_laws(law):
    """Each law's compiled force is its __call__'s, bit for bit, over penetrations and rates
    that are positive, huge, infinite or NaN (δ ≤ 0 never reaches it: out of contact)."""
    from forcecontrol.sim import _plane_kernel as kern
    from forcecontrol.sim._compiled_plane_step import NORMAL_LAWS

    code = NORMAL_LAWS.index(type(law))
    a, b, e = law.k, getattr(law, ("", "d", "lam")[code], 0.0), getattr(law, "n", 1.0)
    for delta in (1e-3, 2.5e-2, 1e3, np.inf, np.nan):
        for delta_dot in (0.0, 0.3, -0.3, -1e4, np.inf, -np.inf, np.nan):
            want, got = law(delta, delta_dot), kern.normal_force(code, a, b, e, delta, delta_dot)
            assert want == got or (np.isnan(want) and np.isnan(got)), (delta, delta_dot, want, got)


def test_a_pickled_plant_steps_the_same(robot):
    """A plant whose compiled step was made, sent to a worker process: the copy takes the same step."""
    q, qd, tau = _state(robot, 12)
    plant = Plant(robot, [_plane(robot, q, qd, (0.0, 0.0, -1.0), 2e-3, motion=Sine(1e-3, 1.0))])
    plant.set_step(DT)
    first = plant.step(EULER, q, qd, 0.1, DT, tau)
    copy = pickle.loads(pickle.dumps(plant))
    assert copy._plane_step is None  # made again on first use, the copy's own
    assert all(np.array_equal(a, b) for a, b in zip(copy.step(EULER, q, qd, 0.1, DT, tau), first))
    assert copy.plane_step() is not None and copy.plane_step()._plant is copy


def test_a_stepped_plant_unpickles_without_numba(robot, tmp_path):
    """A plant that has taken compiled steps, sent to a process without numba: it unpickles
    and takes its Python step there, the same step to round-off."""
    import subprocess
    import sys

    q, qd, tau = _state(robot, 13)
    plant = Plant(robot, [_plane(robot, q, qd, (0.0, 0.0, -1.0), 2e-3)])
    plant.set_step(DT)
    first = plant.step(EULER, q, qd, 0.0, DT, tau)
    assert plant._plane_step
    (tmp_path / "plant.pkl").write_bytes(pickle.dumps((plant, q, qd, tau)))
    child = (
        "import sys, pickle, numpy as np\n"
        "sys.modules['numba'] = None  # numba absent\n"
        f"plant, q, qd, tau = pickle.loads(open({str(tmp_path / 'plant.pkl')!r}, 'rb').read())\n"
        f"q1, qd1 = plant.step('{EULER}', q, qd, 0.0, {DT!r}, tau)\n"
        "assert plant.plane_step() is None\n"
        f"np.save({str(tmp_path / 'out.npy')!r}, np.stack([q1, qd1]))\n"
    )
    done = subprocess.run([sys.executable, "-c", child], capture_output=True, text=True, timeout=300)
    assert done.returncode == 0, done.stderr
    assert _gap(np.load(tmp_path / "out.npy"), first) <= TOL
