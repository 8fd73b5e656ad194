"""The guarded approach: the reference along n moves at v until contact, then goes to its
depth as a position set point while the desired wrench ramps in."""

from __future__ import annotations

import math

import numpy as np
import pytest

from forcecontrol.control import Controller, Observation, Reference
from forcecontrol.control.guarded import GuardedApproach
from forcecontrol.errors import ConfigError
from forcecontrol.robots import chiaverini_2link


class _Recorder(Controller):
    """Returns zero torque and keeps every reference it was given."""

    frame = "tip"

    def __init__(self) -> None:
        super().__init__(chiaverini_2link(), ("tip",))
        self.refs: list[Reference] = []

    def compute(self, t: float, obs: Observation, ref: Reference) -> np.ndarray:
        self.refs.append(ref)
        return np.zeros(2)


def _obs(t: float, f_n: float) -> Observation:
    h = np.zeros(6)
    h[0] = f_n  # n = +x
    return Observation(t=t, q=np.zeros(2), qd=np.zeros(2), wrenches={"ft": h})


def test_the_reference_approaches_at_v_then_ramps_to_its_depth_and_force() -> None:
    inner = _Recorder()
    v, depth, T, dt = 0.02, 0.004, 0.2, 1e-3
    g = GuardedApproach(inner, (1.0, 0.0, 0.0), speed_m_per_s=v, contact_force_N=1.0, ramp_time_s=T, depth_m=depth)
    p0 = np.array([0.5, 0.1, 0.0])
    h_task = np.array([8.0, 0, 0, 0, 0, 0])
    ref = Reference(p_d=p0, h_d=h_task)
    t_contact = 0.3
    times = np.arange(0.0, 0.8, dt)
    g.reset(_obs(0.0, 0.0))
    for t in times:
        g.step(float(t), _obs(float(t), 0.0 if t < t_contact - 1e-12 else 2.0), ref)
    x = np.array([r.p_d[0] for r in inner.refs])
    before = times < t_contact - 1e-12
    np.testing.assert_allclose(x[before], p0[0] + v * times[before], atol=1e-12)  # s = s_0 + v t
    assert all(r.v_d[0] == v and not r.h_d.any() for r, b in zip(inner.refs, before) if b)
    s_c = p0[0] + v * t_contact
    # the surface is where the tool is at contact (no stiffness estimate: no penetration
    # allowed for): the tip of the arm at q = 0, l_1 + l_2 along x
    tip = inner.model.frame_state(np.zeros(2), np.zeros(2), "tip").p[0]
    after = times >= t_contact + T
    np.testing.assert_allclose(x[after], tip + depth, atol=1e-12)  # the depth beyond the surface
    assert all(np.allclose(r.h_d, h_task) and r.v_d[0] == 0.0 for r, a in zip(inner.refs, after) if a)
    mid = int(np.searchsorted(times, t_contact + T / 2))  # the quintic is half way at T/2
    assert x[mid] == pytest.approx(s_c + (tip + depth - s_c) / 2, abs=1e-9)
    assert inner.refs[mid].h_d[0] == pytest.approx(4.0, abs=1e-9)
    assert inner.refs[mid].hd_d[0] == pytest.approx(1.875 / T * 8.0, rel=1e-9)  # q'(1/2) = 15/8, over T
    np.testing.assert_array_equal([r.p_d[1] for r in inner.refs], p0[1])  # the tangential reference is kept
    assert g.internals["guard_contact_time"][0] == pytest.approx(t_contact)


def test_a_stiffness_estimate_places_the_surface_behind_the_tool_by_the_force_read() -> None:
    inner = _Recorder()
    g = GuardedApproach(inner, (1.0, 0.0, 0.0), speed_m_per_s=0.02, contact_force_N=1.0, ramp_time_s=0.1,
                        depth_m=0.003, stiffness_estimate_N_per_m=1e4)
    g.reset(_obs(0.0, 0.0))
    for t in np.arange(0.0, 0.5, 1e-3):
        g.step(float(t), _obs(float(t), 0.0 if t < 0.2 else 2.0), Reference(p_d=np.zeros(3)))
    tip = inner.model.frame_state(np.zeros(2), np.zeros(2), "tip").p[0]
    assert inner.refs[-1].p_d[0] == pytest.approx(tip - 2.0 / 1e4 + 0.003, abs=1e-12)  # ŝ = nᵀp − f_c/k̂


def test_without_contact_the_approach_stops_after_its_travel() -> None:
    inner = _Recorder()
    g = GuardedApproach(inner, (1.0, 0.0, 0.0), speed_m_per_s=0.1, max_travel_m=0.05)
    g.reset(_obs(0.0, 0.0))
    for t in np.arange(0.0, 1.0, 0.01):
        g.step(float(t), _obs(float(t), 0.0), Reference(p_d=np.zeros(3)))
    assert inner.refs[-1].p_d[0] == pytest.approx(0.05) and inner.refs[-1].v_d[0] == 0.0
    assert g.internals["guard_phase"][0] == 0.0 and g.internals["guard_contact_time"][0] == -1.0


@pytest.mark.parametrize("kw, field", [({"speed_m_per_s": 0.0}, "speed_m_per_s"), ({"depth_m": -1.0}, "depth_m"),
                                       ({"ramp_time_s": math.nan}, "ramp_time_s")])
def test_bad_parameters_name_their_field(kw: dict, field: str) -> None:
    with pytest.raises(ConfigError, match=field):
        GuardedApproach(_Recorder(), (1.0, 0.0, 0.0), **kw)


def test_the_wrapped_law_runs_under_the_guards_one_safety_layer():
    """The inner law's integrator skips the samples the guard's layer rejects (19 NaN
    readings: its ∫e is 19 increments of dt · e behind the clean run's), and the rejections,
    holds and clips are counted once, in the guard's report (the inner law's own layer, which
    saw the held readings as good, integrated them and counted nothing)."""
    from forcecontrol.control import ExplicitForceControl
    from forcecontrol.robots import PlanarArm

    arm = PlanarArm([0.5, 0.5], [1.0, 1.0], com=[0.25, 0.25], inertias=[1 / 48, 1 / 48], tau_limits=[100.0, 100.0])
    q0, dt = np.array([-0.6, 1.6]), 1e-3
    e = 1.0  # f_d − f: 5 N asked, 4 N read

    def run(bad: bool):
        inner = ExplicitForceControl(arm, "tip", normal=[1, 0, 0], K_f=0.5, K_i=5.0)
        guard = GuardedApproach(inner, [1, 0, 0], contact_force_N=1.0, ramp_time_s=0.01)
        h = np.array([4.0, 0, 0, 0, 0, 0])
        guard.reset(Observation(0.0, q0, np.zeros(2), {"ft": h}))
        ref = Reference(h_d=np.array([5.0, 0, 0, 0, 0, 0]))
        for k in range(300):
            reading = np.array([math.nan, 0, 0, 0, 0, 0]) if (bad and 100 <= k < 119) else h
            guard.step(k * dt, Observation(k * dt, q0, np.zeros(2), {"ft": reading}), ref)
        return inner.internals["force_integral"][0], guard

    clean, _ = run(False)
    faulty, guard = run(True)
    assert faulty == pytest.approx(clean - 19 * dt * e, abs=1e-12)
    report = guard.safety.report()
    assert report["rejected_total"] == 19 and report["integrator_holds"] == 19
    assert guard.internals["safety.rejected"][0] == 19
