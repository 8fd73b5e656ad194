"""The laws that read the model's ``control_state`` (views of Pinocchio's buffers, read at
once) give, bit for bit, the torques and internals they give on ``state`` (kept copies),
over a few steps of a moving arm and a changing wrench; and the admittance law, whose
second state call on the model would overwrite a control state's g, still does."""

from __future__ import annotations

import numpy as np
import pytest

from forcecontrol.control import (
    AdmittanceControl,
    ComplianceControl,
    ContactSpace,
    DecoupledParallelControl,
    ExplicitForceControl,
    ForcePDLoop,
    ForceRegulation,
    HybridControl,
    InnerLoopImpedance,
    JointInverseDynamics,
    MultiContactForceControl,
    ParallelForcePosition,
    PDGravity,
    Reference,
    ResolvedAcceleration,
)
from forcecontrol.control.signals import Observation
from forcecontrol.robots import panda

TCP = "panda_hand_tcp"
PERIOD = 1e-3  # [s]

FACTORIES = {
    "JointInverseDynamics": lambda m: JointInverseDynamics(m, K_P=100.0, K_D=20.0),
    "ResolvedAcceleration": lambda m: ResolvedAcceleration(m, TCP, K_Pp=100.0, K_Dp=20.0, K_Po=50.0, K_Do=10.0,
                                                           null_stiffness=10.0, null_damping=5.0),
    "PDGravity": lambda m: PDGravity(m, TCP, K_Pp=500.0, K_Po=20.0, K_D=5.0),
    "ComplianceControl": lambda m: ComplianceControl(m, TCP, K_Pp=500.0, K_D=5.0),
    "InnerLoopImpedance": lambda m: InnerLoopImpedance(m, TCP, M_p=1.0, D_p=100.0, K_p=500.0),
    "AdmittanceControl": lambda m: AdmittanceControl(m, TCP, M_p=1.0, D_p=100.0, K_p=500.0, K_Pj=300.0, K_Dj=10.0),
    "ForceRegulation static": lambda m: ForceRegulation(m, TCP, K_Pp=2000.0, K_Fp=0.0, K_Ip=10.0, K_D=10.0),
    "ForceRegulation dynamic": lambda m: ForceRegulation(m, TCP, compensation="dynamic", K_Pp=400.0, K_Dp=40.0,
                                                         K_Fp=0.0, K_Ip=0.1),
    "ParallelForcePosition static": lambda m: ParallelForcePosition(m, TCP, compensation="static", K_Pp=2000.0,
                                                                    K_D=10.0, K_Ip=10.0),
    "ParallelForcePosition dynamic": lambda m: ParallelForcePosition(m, TCP, K_Pp=400.0, K_Dp=40.0, K_Ap=1.0,
                                                                     K_Vp=20.0),
    "DecoupledParallelControl": lambda m: DecoupledParallelControl(m, TCP, M_d=1.0, K_p=2500.0, K_v=100.0, K_f=1.0,
                                                                   K_i=50.0, task_rows=(0, 1, 2)),
    "ExplicitForceControl": lambda m: ExplicitForceControl(m, TCP, normal=[0, 0, 1], K_f=0.5, K_i=5.0),
    "HybridControl": lambda m: HybridControl(m, TCP, M_d=1.0, K_p=2500.0, K_v=100.0, K_fh=0.5, K_ih=10.0,
                                             K_vh=100.0, selection=(1, 1, 0), switch_time=2 * PERIOD, task_rows=(0, 1, 2)),
    "MultiContactForceControl": lambda m: MultiContactForceControl(
        m, [ContactSpace(TCP, ("table",), ((0.0, 0.0, 1.0),))],
        {"table": ForcePDLoop(400.0, 40.0, 2e4, PERIOD)}, K_q=50.0),
}


def _run(factory, robot, steps: int = 6):
    """(torques, internals) of ``steps`` control steps on a moving arm pressing a surface."""
    rng = np.random.default_rng(24)
    q0 = robot.q_home
    fs0 = robot.frame_state(q0, np.zeros(7), TCP)
    ref = Reference(p_d=fs0.p + [0.002, -0.001, -0.002], R_d=fs0.R, v_d=np.array([0.01, 0.0, -0.005]),
                    h_d=np.array([0.0, 0.0, 5.0, 0.0, 0.0, 0.0]), q_d=q0 + 0.05)
    ctrl = factory(robot)
    torques, internals = [], []
    for k in range(steps):
        q = q0 + rng.normal(0.0, 0.002, 7)
        qd = rng.normal(0.0, 0.05, 7)
        h = np.concatenate([rng.normal(0.0, 1.0, 2), [4.0 + rng.normal()], rng.normal(0.0, 0.05, 3)])
        obs = Observation(k * PERIOD, q, qd, {"ft": h})
        if k == 0:
            ctrl.reset(obs)
        torques.append(ctrl.step(k * PERIOD, obs, ref))
        internals.append({name: np.array(v) for name, v in ctrl.internals.items()})
    return torques, internals


@pytest.mark.parametrize("name", list(FACTORIES))
def test_the_law_on_the_control_state_is_the_law_on_kept_states(name):
    on_views = panda()
    on_copies = panda()
    on_copies.control_state = on_copies.state  # every state a kept, read-only snapshot
    tau_views, int_views = _run(FACTORIES[name], on_views)
    tau_copies, int_copies = _run(FACTORIES[name], on_copies)
    for k, (a, b) in enumerate(zip(tau_views, tau_copies)):
        # below the effort limits: the law's own torque, not the safety layer's clipped one
        assert np.all(np.abs(a) < on_views.tau_limits), (name, k)
        assert np.array_equal(a, b), (name, k, a - b)
    for k, (a, b) in enumerate(zip(int_views, int_copies)):
        assert a.keys() == b.keys(), (name, k)
        for key in a:
            assert np.array_equal(a[key], b[key]), (name, k, key)


def test_a_second_state_call_overwrites_a_control_states_buffers():
    # why a law that calls the model again before its last read of M, g or τ_bias keeps
    # state(): the control state's g is Pinocchio's buffer, the second call rewrites it
    robot = panda()
    q, qd = robot.q_home, np.full(7, 0.1)
    now = robot.control_state(q, qd, (TCP,))
    g_then = np.array(now.g)
    kept = robot.state(q, qd, (TCP,))
    robot.state(q + 0.3, qd, (TCP,))
    assert not np.array_equal(now.g, g_then)
    assert np.array_equal(kept.g, g_then)
