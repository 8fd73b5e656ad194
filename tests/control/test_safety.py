"""Unit tests of the safety layer: effort clip, rate limit, hard stop, counts, the explicit
off switch, and anti-windup against a closed form."""

from __future__ import annotations

import math

import numpy as np
import pytest

from forcecontrol.control import ExplicitForceControl, Reference
from forcecontrol.control.base import Controller
from forcecontrol.control.safety import ABSOLUTE_HARD_LIMIT, HARD_FACTOR, SafetyLayer, check_rotation
from forcecontrol.control.signals import Observation
from forcecontrol.errors import ConfigError, ControllerError, NonFiniteCommand, SafetyStop
from forcecontrol.robots import PlanarArm

LIMITS = [10.0, 5.0]
ARM = PlanarArm([0.5, 0.5], [1.0, 1.0], tau_limits=LIMITS, gravity=[0.0, 0.0, 0.0], name="limited arm")
Q0 = np.array([-0.6, 1.6])


class Constant(Controller):
    """τ = the value of ``self.tau``, whatever the inputs."""

    def __init__(self, model, tau) -> None:
        super().__init__(model)
        self.tau = np.asarray(tau, dtype=float)

    def compute(self, t, obs, ref):
        return self.tau.copy()


def _obs(t=0.0, h=None):
    return Observation(t, Q0, np.zeros(2), {"ft": np.zeros(6) if h is None else np.asarray(h, dtype=float)})


def test_commands_are_clipped_to_the_effort_limit_and_counted_per_joint():
    c = Constant(ARM, [12.0, -4.0])
    c.reset(_obs())
    for k in range(3):
        tau = c.step(k * 1e-3, _obs(k * 1e-3), Reference())
        assert tau.tolist() == [10.0, -4.0]
    assert c.safety.report()["clipped_effort"] == [3, 0]
    assert c.internals["safety.clipped_effort"].tolist() == [3.0, 0.0]
    c.tau = np.array([1.0, -6.0])
    assert c.step(3e-3, _obs(3e-3), Reference()).tolist() == [1.0, -5.0]
    assert c.safety.report()["clipped_effort"] == [3, 1]


def test_the_rate_limit_bounds_the_change_per_period():
    c = Constant(ARM, [0.0, 0.0])
    c.safety = SafetyLayer(rate_limits=[1000.0, 1000.0])
    c.reset(_obs())
    assert c.step(0.0, _obs(), Reference()).tolist() == [0.0, 0.0]
    c.tau = np.array([8.0, -3.0])
    tau = c.step(1e-3, _obs(1e-3), Reference())  # 1000 N m/s × 1 ms = 1 N m per step
    assert tau == pytest.approx([1.0, -1.0])
    tau = c.step(2e-3, _obs(2e-3), Reference())
    assert tau == pytest.approx([2.0, -2.0])
    assert c.safety.report()["clipped_rate"] == [2, 2]
    for k in range(3, 12):
        tau = c.step(k * 1e-3, _obs(k * 1e-3), Reference())
    assert tau == pytest.approx([8.0, -3.0])  # reached, both limits respected on the way


def test_a_command_beyond_the_hard_limit_is_a_safe_stop_naming_the_joint_and_the_limit():
    c = Constant(ARM, [1.0, HARD_FACTOR * LIMITS[1] * 1.01])
    c.reset(_obs())
    value, hard = HARD_FACTOR * LIMITS[1] * 1.01, HARD_FACTOR * LIMITS[1]
    with pytest.raises(SafetyStop, match=rf"joint 1 torque {value:.6g} N m beyond the hard limit {hard:.6g} N m") as info:
        c.step(0.25, _obs(0.25), Reference())
    assert info.value.time == 0.25


def test_a_joint_without_an_effort_limit_still_has_the_absolute_hard_limit():
    # an effort limit so large that 100 × it exceeds the absolute hard limit
    strong = PlanarArm([0.5, 0.5], [1.0, 1.0], name="strong arm", tau_limits=2.0 * ABSOLUTE_HARD_LIMIT)
    c = Constant(strong, [1e9, 0.0])
    c.reset(_obs())
    with pytest.raises(SafetyStop, match="joint 0 torque 1e\\+09 N m beyond the hard limit 100000 N m"):
        c.step(0.0, _obs(), Reference())
    c.tau = np.array([0.5 * ABSOLUTE_HARD_LIMIT, 0.0])  # not clipped: within the effort limit
    assert c.step(1e-3, _obs(1e-3), Reference())[0] == 0.5 * ABSOLUTE_HARD_LIMIT


def test_an_effort_limit_above_the_absolute_hard_limit_still_stops_beyond_it():
    strong = PlanarArm([0.5, 0.5], [1.0, 1.0], name="strong arm", tau_limits=2.0 * ABSOLUTE_HARD_LIMIT)
    c = Constant(strong, [1.5 * ABSOLUTE_HARD_LIMIT, 0.0])  # within the effort limit, beyond the hard one
    c.reset(_obs())
    with pytest.raises(SafetyStop, match="joint 0 torque 150000 N m beyond the hard limit 100000 N m"):
        c.step(0.0, _obs(), Reference())


def test_commands_exactly_at_the_limits_pass_unclipped_and_one_ulp_beyond_are_clipped():
    c = Constant(ARM, [LIMITS[0], -LIMITS[1]])
    c.safety = SafetyLayer(rate_limits=[1000.0, 1000.0])
    c.reset(_obs())
    assert c.step(0.0, _obs(), Reference()).tolist() == [10.0, -5.0]
    assert c.safety.report()["clipped_effort"] == [0, 0] and not c.saturated
    c.tau = np.array([np.nextafter(LIMITS[0], 20.0), -LIMITS[1]])
    assert c.step(1e-3, _obs(1e-3), Reference()).tolist() == [10.0, -5.0]
    assert c.safety.report()["clipped_effort"] == [1, 0]
    # a change of exactly τ̇_max dt = 1 N m passes the rate limit; a larger one is clipped to it
    c.tau = np.array([9.0, -4.0])
    assert c.step(2e-3, _obs(2e-3), Reference()).tolist() == [9.0, -4.0]
    c.tau = np.array([6.0, -4.0])
    assert c.step(3e-3, _obs(3e-3), Reference()) == pytest.approx([8.0, -4.0])
    assert c.safety.report()["clipped_rate"] == [1, 0]


@pytest.mark.parametrize("bad", [math.nan, math.inf, -math.inf])
def test_a_non_finite_torque_is_refused_on_a_joint_without_an_effort_limit(bad):
    free = PlanarArm([0.5, 0.5], [1.0, 1.0], name="free arm", gravity=[0.0, 0.0, 0.0])
    c = Constant(free, [0.0, bad])
    c.reset(_obs())
    with pytest.raises(NonFiniteCommand, match=r"on joints \[1\]"):
        c.step(0.0, _obs(), Reference())
    assert c.safety.report()["steps"] == 0


def test_a_non_finite_torque_is_a_safe_stop_and_a_controller_error():
    c = Constant(ARM, [math.nan, 0.0])
    c.reset(_obs())
    with pytest.raises(NonFiniteCommand, match=r"non-finite torque at t = 0 s on joints \[0\]") as info:
        c.step(0.0, _obs(), Reference())
    assert isinstance(info.value, SafetyStop) and isinstance(info.value, ControllerError)


def test_the_layer_is_disabled_only_explicitly_and_says_so():
    c = Constant(ARM, [100.0, 0.0])
    c.safety = SafetyLayer.disabled()
    c.reset(_obs())
    assert c.step(0.0, _obs(), Reference())[0] == 100.0
    assert c.safety.report()["enabled"] is False
    c.tau = np.array([math.inf, 0.0])
    with pytest.raises(ControllerError, match="non-finite torque"):  # never a non-finite torque
        c.step(1e-3, _obs(1e-3), Reference())
    with pytest.raises(ConfigError, match="safety: expected a SafetyLayer"):
        c.safety = None  # type: ignore[assignment]


@pytest.mark.parametrize(
    "kwargs, field",
    [({"hard_factor": 1.0}, "safety.hard_factor"), ({"max_bad_samples": 0}, "safety.max_bad_samples"),
     ({"effort_limits": [1.0, -1.0]}, "safety.effort_limits"), ({"force_limit": -5.0}, "safety.force_limit"),
     ({"sensor_range": (1.0,)}, "safety.sensor_range")],
)
def test_bad_settings_name_the_field(kwargs, field):
    with pytest.raises(ConfigError, match=field):
        Constant(ARM, [0.0, 0.0]).safety = SafetyLayer(**kwargs)


def test_the_report_counts_rejected_samples_per_sensor():
    c = Constant(ARM, [0.0, 0.0])
    c.reset(_obs())
    c.step(0.0, _obs(), Reference())
    c.step(1e-3, _obs(1e-3, [math.nan, 0, 0, 0, 0, 0]), Reference())
    c.step(2e-3, _obs(2e-3, [0, 0, 1e4, 0, 0, 0]), Reference())
    r = c.safety.report()
    assert r["rejected_samples"] == {"ft": 2} and r["rejected_total"] == 2
    assert c.internals["safety.rejected"].tolist() == [2.0]


def test_rotation_check_tolerance():
    check_rotation(np.eye(3))
    with pytest.raises(ConfigError, match=r"reference.R_d: expected a rotation matrix .* det = -1"):
        check_rotation(np.diag([1.0, 1.0, -1.0]))
    with pytest.raises(ConfigError, match="reference.R_d"):
        check_rotation(np.eye(3) * (1 + 1e-5))
    check_rotation(np.eye(3) * (1 + 1e-7))  # within the stated 1e-6


def test_anti_windup_holds_the_integral_while_the_command_saturates():
    """ExplicitForceControl on a contact that gives no force (f = 0) with f_d = 20 N: the
    integral would grow as I_k = 20 k dt. With u = K_i I applied as J_pᵀ (u n), joint i's
    torque is K_i I J_xi: the command is first clipped at the first k with K_i I_k r > 1,
    r = max_i |J_xi| / τ_max,i, i.e. k* = floor(1 / (K_i 20 dt r)) + 1; from then on,
    conditional integration holds I = 20 k* dt."""
    dt, K_i, f_d = 1e-3, 50.0, 20.0
    c = ExplicitForceControl(ARM, "tip", normal=[1, 0, 0], K_f=0.0, K_i=K_i)
    c.reset(_obs())
    r = float(np.max(np.abs(ARM.frame_state(Q0, np.zeros(2), "tip").J[0, :2]) / LIMITS))
    ref = Reference(h_d=np.array([f_d, 0, 0, 0, 0, 0]))
    for k in range(300):
        c.step(k * dt, _obs(k * dt), ref)
    k_star = math.floor(1.0 / (K_i * f_d * dt * r)) + 1
    assert c.internals["force_integral"][0] == pytest.approx(f_d * dt * k_star, rel=1e-9)
    assert c.safety.report()["integrator_holds"] == 300 - 1 - k_star


def test_the_counters_in_internals_are_the_current_layers_after_a_reset_or_a_new_layer():
    """step enters the layer's counter arrays in ``internals`` once (they are updated in
    place): after a reset, a new layer, or a law that rebuilds its internals, the entries
    must be the live counters again, not those of a layer that is gone."""
    c = Constant(ARM, [12.0, -4.0])
    c.reset(_obs())
    c.step(0.0, _obs(), Reference())
    c.step(1e-3, _obs(1e-3), Reference())
    assert c.internals["safety.clipped_effort"].tolist() == [2.0, 0.0]
    c.reset(_obs())  # new counters
    c.step(2e-3, _obs(2e-3), Reference())
    assert c.internals["safety.clipped_effort"].tolist() == [1.0, 0.0]
    c.safety = SafetyLayer(effort_limits=[11.0, 5.0])
    c.reset(_obs())
    c.step(0.0, _obs(), Reference())
    assert c.internals["safety.clipped_effort"].tolist() == [1.0, 0.0]
    assert c.internals["safety.clipped_effort"] is c.safety.clipped_effort
    c.internals = {"law": np.zeros(1)}  # a law that replaces its internals each step
    c.step(1e-3, _obs(1e-3), Reference())
    assert sorted(c.internals) == ["law", "safety.clipped_effort", "safety.clipped_rate", "safety.rejected"]
    assert c.internals["safety.clipped_effort"].tolist() == [2.0, 0.0]


@pytest.mark.parametrize("tau", [[10.0, -5.0], [-10.0, 5.0], [0.0, -0.0]])
def test_a_command_at_the_effort_limit_passes_unclipped(tau):
    c = Constant(ARM, tau)
    c.reset(_obs())
    out = c.step(0.0, _obs(), Reference())
    assert out.tolist() == tau and c.safety.report()["clipped_effort"] == [0, 0] and not c.safety.saturated
