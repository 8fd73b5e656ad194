"""The frames and the forward dynamics a physics step reads without a state
(``RobotModel.step_frames``, ``RobotModel.forward_dynamics_at``): the same numbers, bit for
bit, as the state's frames and ``forward_dynamics`` on a state."""

from __future__ import annotations

import numpy as np
import pytest

from forcecontrol.robots import chiaverini_2link, panda


def _cases():
    rng = np.random.default_rng(21)
    robot = panda()
    yield "panda", robot, ("panda_hand_tcp", "panda_link4"), robot.q_home + rng.normal(0, 0.1, 7), rng.normal(0, 0.5, 7)
    yield "planar", chiaverini_2link(), ("tip",), np.array([-0.6, 1.6]), np.array([0.4, -0.7])


@pytest.mark.parametrize("case", list(_cases()), ids=lambda c: c[0])
def test_the_step_frames_and_dynamics_are_the_states(case):
    _, robot, frames, q, qd = case
    st = robot.state(q, qd, frames, dynamics=False)
    lean = robot.step_frames(q, qd, frames)
    assert list(lean) == list(frames)
    for name in frames:
        for a, b in zip(lean[name], st.frames[name]):
            assert np.array_equal(a, b)
    tau = np.linspace(-2.0, 3.0, robot.nq)
    assert np.array_equal(robot.forward_dynamics_at(q, qd, tau), robot.forward_dynamics(st, tau))
    # and the dynamics themselves: M q̈ + τ_bias = τ (an independent check of the value)
    np.testing.assert_allclose(st.M @ robot.forward_dynamics_at(q, qd, tau) + st.tau_bias, tau, rtol=0, atol=1e-9)
