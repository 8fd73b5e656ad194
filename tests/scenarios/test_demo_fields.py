"""The demos' fields for a user's own set-up: a URDF of any number of joints (its home pose or
q0, its task rows), the force sensor's delay, and the one-line summary read from the fields."""

from __future__ import annotations

from pathlib import Path

import numpy as np
import pytest

from forcecontrol.errors import ConfigError
from forcecontrol.scenarios.base import get_scenario
from forcecontrol.scenarios.demos import demo_summary, predicted_contact_force
from forcecontrol.scenarios.overrides import apply_overrides

ARM3 = str(Path(__file__).resolve().parents[2] / "examples" / "robots" / "arm3.urdf")
#: the 3-joint arm of examples/robots/arm3.urdf (every joint about y), bent at a pose away
#: from its singularities (its zero pose stands straight up: no motion along z there)
ARM3_FIELDS = {"urdf": ARM3, "frame": "tool", "q0": [0.6, 1.2, 0.6]}


def _arm3(**more):
    return apply_overrides(get_scenario("demo-impedance-panda"), {**ARM3_FIELDS, **more})


def test_a_three_joint_urdf_presses_on_the_table_and_settles_at_eq_44():
    sc = _arm3(**{"sim.duration": 1.2, "approach_time_s": 0.4, "surface.offset_m": 0.02})
    # its joints all turn about y: the tool moves along x and z and turns about y, nothing else
    assert sc.rows() == (0, 2, 4)
    run = sc.run()
    assert run.stop is None
    _, _, _, _, n, x_s, p_target = sc.geometry()
    f = run.result["h_true_surface"][:, :3] @ n
    assert np.any(f > 0.0), "it reaches the table"
    rest = f[run.result.t >= run.result.t[-1] - 0.3]
    f_eq44 = predicted_contact_force(sc.controller.K_Pp, sc.surface.stiffness, n, p_target, x_s)
    assert abs(f_eq44 - 10.0) < 0.2  # 1000 N/m in series with 10 kN/m, placed for 10 N
    assert np.mean(rest) == pytest.approx(f_eq44, rel=0.02)


def test_a_urdf_starts_at_its_zero_pose_or_at_q0_checked_against_the_robot():
    # the URDF's home pose (zero, inside every limit) stands the arm straight up: singular for z
    with pytest.raises(ConfigError, match=r"^q0: .*home pose \[0\.0, 0\.0, 0\.0\].*singular"):
        apply_overrides(get_scenario("demo-impedance-panda"), {"urdf": ARM3, "frame": "tool"}).build()
    with pytest.raises(ConfigError, match=r"^q0: expected a vector of 3 entries, got shape \(7,\)"):
        _arm3(q0=[0.0, -0.785, 0.0, -2.356, 0.0, 1.571, 0.785]).build()
    with pytest.raises(ConfigError, match=r"^q0: .*q0\[2\] = 3\.5 rad outside \[-2\.9, 2\.9\]"):
        _arm3(q0=[0.6, 1.2, 3.5]).build()
    assert np.allclose(_arm3().geometry()[1], [0.6, 1.2, 0.6])


def test_task_rows_are_checked_against_the_joints_and_the_surface():
    with pytest.raises(ConfigError, match=r"^task_rows: expected at most 3 rows for the 3 joints of robot 'arm3'"):
        _arm3(task_rows=[0, 1, 2, 3]).build()
    with pytest.raises(ConfigError, match=r"^task_rows: expected a list of distinct rows"):
        apply_overrides(get_scenario("demo-impedance-panda"), {"task_rows": [2, 2]})
    # pressing along y, a direction the arm cannot move
    with pytest.raises(ConfigError, match=r"^surface.normal: expected a direction within the controlled translations"):
        _arm3(**{"surface.normal": [0.0, -1.0, 0.0]}).build()
    assert _arm3(task_rows=[0, 2]).build().controller.rows == (0, 2)
    assert get_scenario("demo-impedance-panda").rows() == (0, 1, 2, 3, 4, 5)
    assert get_scenario("demo-impedance-planar").rows() == (0, 1)


def test_the_force_sensor_reads_the_contact_force_ft_delay_s_late():
    sc = apply_overrides(get_scenario("demo-impedance-planar"),
                         {"ft_delay_s": 0.003, "ft_noise_std_N": 0.0, "sim.duration": 1.2})
    assert sc.delay_samples == 3
    r = sc.simulate()
    measured, true = r["h_meas_ft"][:, :3], r["h_true_surface"][:, :3]
    assert np.max(np.abs(true)) > 5.0, "in contact"
    assert not np.any(measured[:3]), "nothing read before the first sample is through"
    # the delayed reading is expressed through the tool's present rotation: compare magnitudes
    np.testing.assert_allclose(np.linalg.norm(measured[3:], axis=1), np.linalg.norm(true[:-3], axis=1),
                               rtol=1e-9, atol=1e-9)
    for value, message in ((0.0015, r"whole number of control periods .*\(1\.5 periods\)"), (-0.001, "non-negative"),
                           (5.0, "shorter than sim.duration")):
        with pytest.raises(ConfigError, match=f"^ft_delay_s: expected .*{message}"):
            apply_overrides(get_scenario("demo-impedance-panda"), {"ft_delay_s": value})
    assert get_scenario("demo-impedance-panda").delay_samples == 0


def test_the_summary_follows_the_fields():
    panda = get_scenario("demo-impedance-panda")
    assert type(panda).summary == demo_summary(panda) == \
        "Panda presses 10 N on a 10 kN/m table under impedance control with force measurement"
    assert type(get_scenario("demo-impedance-planar")).summary == \
        "2-link planar arm presses 10 N on a 10 kN/m wall under impedance control"
    stiff = apply_overrides(panda, {"surface.stiffness": 5e4, "desired_force_N": 15, "ft_delay_s": 0.002})
    assert demo_summary(stiff) == ("Panda presses 15 N on a 50 kN/m table under impedance control with force "
                                   "measurement; force sensor with 2 ms delay")
    assert demo_summary(_arm3(**{"surface.stiffness": 800.0})).startswith("robot arm3.urdf presses 10 N on a 800 N/m table")
