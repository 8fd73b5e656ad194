"""The wrist sensor in the loop: it feels the weight of the tool beyond its mount (the mass the
plant already carries), and its software (tare, tool gravity compensation) gives the
controller the contact wrench. Against closed forms: the URDF's hand, the plant's gravity
torques, the steady state of eq. 41 under a constant measurement error."""

from __future__ import annotations

import re

import numpy as np
import pytest

from forcecontrol.errors import ConfigError
from forcecontrol.robots import PinocchioRobot, chiaverini_2link, panda
from forcecontrol.robots.builtin import urdf_path
from forcecontrol.scenarios.base import get_scenario
from forcecontrol.scenarios.demos import predicted_contact_force
from forcecontrol.scenarios.overrides import apply_overrides
from forcecontrol.sensing import FTProcessing, ToolLoad, tool_from_model
from forcecontrol.sim.sensors import ForceSensor, ForceSensorSpec
from forcecontrol.spatial import skew
from forcecontrol.task import SensorSection

G_W = np.array([0.0, 0.0, -9.81])
#: the Panda hand of models/panda.urdf: 0.73 kg, its centre of mass at (-0.00707, -0.00707,
#: 0.03) m in panda_hand, whose TCP lies 0.1034 m along its z axis
HAND_KG = 0.73
HAND_COM_TCP = (-0.007071067811865476, -0.007071067811865476, 0.03 - 0.1034)
MG = HAND_KG * 9.81
#: the stated error of the compensated force: 1 % of the tool's weight
COMPENSATED_TOL_N = 0.01 * MG


def _random_rotation(rng: np.random.Generator) -> np.ndarray:
    Q, R = np.linalg.qr(rng.normal(size=(3, 3)))
    Q = Q @ np.diag(np.sign(np.diag(R)))
    return Q if np.linalg.det(Q) > 0 else -Q


def test_the_tool_beyond_the_flange_is_the_urdf_hand_in_the_tcp_frame():
    tool = tool_from_model(panda(), "panda_link8", "panda_hand_tcp")
    assert tool.mass_kg == pytest.approx(HAND_KG, abs=1e-12)
    np.testing.assert_allclose(tool.com_S, HAND_COM_TCP, atol=1e-12)
    # in the flange frame, the hand's -45° about z turns its centre of mass to (-0.01, 0, 0.03)
    np.testing.assert_allclose(tool_from_model(panda(), "panda_link8", "panda_link8").com_S, (-0.01, 0.0, 0.03),
                               atol=1e-12)


def test_the_tool_is_the_mass_the_plant_carries(tmp_path):
    """The gravity torques of the Panda less those of the same URDF without the hand's mass
    are the hand's weight at its centre of mass: −J_cᵀ m g_W, J_c from the tool's model."""
    text = urdf_path("panda").read_text(encoding="utf-8")
    hand = re.search(r'<link name="panda_hand">\s*(<inertial>.*?</inertial>)', text, flags=re.S)
    assert hand is not None and '<mass value="0.73"/>' in hand.group(1)
    light = tmp_path / "panda_no_hand.urdf"
    light.write_text(text.replace(hand.group(1), ""), encoding="utf-8")
    full, bare = panda(), PinocchioRobot(light)
    tool = tool_from_model(full, "panda_link8", "panda_hand_tcp")
    rng = np.random.default_rng(3)
    lower, upper = full.q_limits
    for _ in range(5):
        q = rng.uniform(lower, upper)
        fs = full.state(q, np.zeros(7), ["panda_hand_tcp"]).frames["panda_hand_tcp"]
        r_c = fs.R @ np.asarray(tool.com_S)
        J_c = fs.J[:3] - skew(r_c) @ fs.J[3:]
        dg = full.state(q, np.zeros(7)).g - bare.state(q, np.zeros(7)).g
        np.testing.assert_allclose(dg, -J_c.T @ (tool.mass_kg * G_W), atol=1e-10)


def test_a_tool_from_a_model_is_refused_where_it_is_not_rigid_or_not_known():
    with pytest.raises(ConfigError, match=r"^ft_mount: the robot model 'chiaverini-2link' does not give"):
        tool_from_model(chiaverini_2link(), "tip", "tip", "ft_mount")
    with pytest.raises(ConfigError, match=r"^mount: expected a link of robot 'panda' .*got 'flange'"):
        tool_from_model(panda(), "flange", "panda_hand_tcp")
    with pytest.raises(ConfigError, match=r"^mount: expected only fixed links beyond 'panda_link6'.*panda_joint7"):
        tool_from_model(panda(), "panda_link6", "panda_hand_tcp")


def _sensor(processing: FTProcessing | None, tool: ToolLoad, seed: int = 0) -> ForceSensor:
    spec = ForceSensorSpec("ft", "tcp", noise_std=(0.05,) * 3 + (0.005,) * 3, bias=(1.5, -0.8, 2.0, 0.1, -0.05, 0.02),
                           tool=tool, processing=processing)
    return ForceSensor(spec, 1e-3, np.random.default_rng(seed), G_W)


def test_the_raw_sensor_reads_the_tools_weight_and_its_bias():
    tool = ToolLoad(HAND_KG, HAND_COM_TCP)
    spec = ForceSensorSpec("ft", "tcp", bias=(1.5, -0.8, 2.0, 0.1, -0.05, 0.02), tool=tool)
    sensor = ForceSensor(spec, 1e-3, np.random.default_rng(0), G_W)
    R = _random_rotation(np.random.default_rng(1))
    h = sensor.measure(np.zeros(6), R)
    # h = −R (b + [m g_S; c × m g_S]): the weight reads as the robot pulling up by m g
    g_S = R.T @ G_W
    expected = -np.concatenate([R @ (np.array([1.5, -0.8, 2.0]) + HAND_KG * g_S),
                                R @ (np.array([0.1, -0.05, 0.02]) + np.cross(HAND_COM_TCP, HAND_KG * g_S))])
    np.testing.assert_allclose(h, expected, atol=1e-12)
    assert h[2] == pytest.approx(MG + (-(R @ [1.5, -0.8, 2.0]))[2], abs=1e-12)


def test_tared_and_compensated_the_sensor_gives_the_contact_wrench_over_orientations():
    """Tared over 200 samples at one orientation, then at 40 random orientations each holding
    a contact wrench for 50 samples: the mean compensated force within 1 % of m g and the
    moment within 0.005 N m of the truth (the tare's and the mean's noise: 0.008 N and
    0.0008 N m std); tared without the tool's model, off by the closed form
    ``−m (g_W − R R0ᵀ g_W)`` (the weight absorbed at R0 only)."""
    rng = np.random.default_rng(11)
    tool = ToolLoad(HAND_KG, HAND_COM_TCP)
    with_tool = _sensor(FTProcessing(tare_samples=200, tool=tool), tool, seed=5)
    tare_only = _sensor(FTProcessing(tare_samples=200), tool, seed=5)
    R0 = _random_rotation(rng)
    for _ in range(200):
        out = [s.measure(np.zeros(6), R0) for s in (with_tool, tare_only)]
        assert not np.any(out[0]) and not np.any(out[1]), "the controller sees nothing while the sensor tares"
    worst_f = worst_m = 0.0
    for _ in range(40):
        R = _random_rotation(rng)
        h = np.concatenate([rng.normal(0.0, 10.0, 3), rng.normal(0.0, 1.0, 3)])
        a = np.mean([with_tool.measure(h, R) for _ in range(50)], axis=0)
        b = np.mean([tare_only.measure(h, R) for _ in range(50)], axis=0)
        worst_f = max(worst_f, float(np.max(np.abs(a[:3] - h[:3]))))
        worst_m = max(worst_m, float(np.max(np.abs(a[3:] - h[3:]))))
        np.testing.assert_allclose(b[:3] - h[:3], -HAND_KG * (G_W - R @ R0.T @ G_W), atol=COMPENSATED_TOL_N)
    assert worst_f < COMPENSATED_TOL_N
    assert worst_m < 0.005
    assert with_tool.pipeline is not None
    np.testing.assert_allclose(with_tool.pipeline.bias[:3], [1.5, -0.8, 2.0], atol=0.02)  # 4 × 0.05/√200


def test_the_in_loop_settings_are_checked():
    with pytest.raises(ConfigError, match=r"^tare_samples: expected a whole number of samples >= 0, got -1"):
        FTProcessing(tare_samples=-1)
    with pytest.raises(ConfigError, match=r"^tool: expected a ToolLoad or None, got float"):
        FTProcessing(tool=0.73)  # type: ignore[arg-type]
    with pytest.raises(ConfigError, match=r"^sensors\.ft\.tool: expected a ToolLoad"):
        ForceSensor(ForceSensorSpec("ft", "tcp", tool=0.73), 1e-3, np.random.default_rng(0))  # type: ignore[arg-type]
    with pytest.raises(ConfigError, match=r"^sensors\.ft\.processing\.cutoff_hz"):
        ForceSensor(ForceSensorSpec("ft", "tcp", processing=FTProcessing(cutoff_hz=-5.0)), 1e-3,
                    np.random.default_rng(0))
    with pytest.raises(ConfigError, match=r"^sensor\.compensate_tool: expected a tool to compensate"):
        SensorSection(compensate_tool=True)
    with pytest.raises(ConfigError, match=r"^sensor\.tare_samples: expected a whole number"):
        SensorSection(tare_samples=2.5)  # type: ignore[arg-type]
    demo = get_scenario("demo-impedance-panda")
    with pytest.raises(ConfigError, match=r"^ft_compensate_tool: expected a tool to compensate: set ft_mount"):
        apply_overrides(demo, {"ft_compensate_tool": True})
    with pytest.raises(ConfigError, match=r"^ft_tare_samples: expected .* fewer than the run's 3000 control steps"):
        apply_overrides(demo, {"ft_tare_samples": 3000})
    with pytest.raises(ConfigError, match=r"^ft_mount: expected a link of robot 'panda'"):
        apply_overrides(demo, {"ft_mount": "panda_flange"}).build()


SHORT = {"sim.duration": 1.5, "approach_time_s": 0.6, "ft_mount": "panda_link8"}


def _rest(result, n):
    sel = result.t >= result.t[-1] - 0.3
    return (float(np.mean(result["h_true_surface"][sel, :3] @ n)),
            float(np.mean((result["h_meas_ft"][sel, :3] - result["h_true_surface"][sel, :3]) @ n)))


def test_the_demo_fooled_by_the_hands_weight_settles_where_eq_41_says():
    """Uncompensated, the sensor reads the contact less the hand's weight, Δh = −[m g_W;
    (R c) × m g_W] in W. At rest eq. 41 gives B(q̈ − α) = Jᵀ Δh, so a = −Λ⁻¹ Δh
    (Λ⁻¹ = J B⁻¹ Jᵀ) and, along n, K_P (D − u) = k u + Δh_n − K_M [Λ⁻¹ Δh]_n for the depth
    u = nᵀ (p − x_s), D = nᵀ (p_d − x_s): 13.0 N for 10 N, not 10 + m g = 17.2 N, since the
    feedforward Jᵀ h of eq. 41 pushes with the false wrench as well."""
    sc = apply_overrides(get_scenario("demo-impedance-panda"), SHORT)
    r = sc.simulate()
    robot, _, _, _, n, x_s, p_target = sc.geometry()
    f, reading_error = _rest(r, n)
    assert reading_error == pytest.approx(-MG, abs=0.01)  # the measured force is the true less m g (n = −z)
    q = r["q"][-1]
    st = robot.state(q, np.zeros(7), [sc.frame])
    fs = st.frames[sc.frame]
    Lambda_inv = fs.J @ np.linalg.solve(st.M, fs.J.T)
    dh = -np.concatenate([HAND_KG * G_W, np.cross(fs.R @ np.asarray(HAND_COM_TCP), HAND_KG * G_W)])
    K_P, K_M, k = 1000.0, 2.0, sc.surface.stiffness  # the demo's isotropic K_Pp, K_Mp
    D = float((p_target - x_s) @ n)
    u = (K_P * D - dh[:3] @ n + K_M * (Lambda_inv @ dh)[:3] @ n) / (K_P + k)
    assert f == pytest.approx(k * u, abs=COMPENSATED_TOL_N)
    assert f - sc.desired_force_N > 0.3 * MG, "the weight fools the controller"


def test_the_demo_tared_and_compensated_presses_the_eq_44_force():
    sc = apply_overrides(get_scenario("demo-impedance-panda"),
                         {**SHORT, "ft_tare_samples": 100, "ft_compensate_tool": True})
    assert "tared over 100 samples, the tool's weight compensated" in sc.describe()
    r = sc.simulate()
    _, _, _, _, n, x_s, p_target = sc.geometry()
    f, reading_error = _rest(r, n)
    assert f == pytest.approx(predicted_contact_force(1000.0, sc.surface.stiffness, n, p_target, x_s),
                              abs=COMPENSATED_TOL_N)
    assert abs(reading_error) < COMPENSATED_TOL_N
    # the raw reading still holds the weight: the sensor feels the hand, its software removes it
    felt = sc.build().force_sensors[0].tool
    assert felt is not None and felt.mass_kg == pytest.approx(HAND_KG)
