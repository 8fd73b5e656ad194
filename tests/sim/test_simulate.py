"""The simulation loop end to end: several contacts on several links, sensors inside the
loop, controller internals, actuator timing, Result files."""

from __future__ import annotations

import csv

import numpy as np
import pytest

from forcecontrol.control import Controller, PDGravity
from forcecontrol.environments import KelvinVoigt, LinearSpring, PlaneContact
from forcecontrol.errors import ConfigError
from forcecontrol.profiles import Sine
from forcecontrol.robots import PlanarArm, puma560
from forcecontrol.sim.result import Column
from forcecontrol.sim import (
    AccelerometerSpec,
    ActuatorSpec,
    ForceSensorSpec,
    Plant,
    ReferenceGenerator,
    ReferencePlan,
    Result,
    SimulationSetup,
    simulate,
)


class SineTorque(Controller):
    """τ = a sin(2π f t), with an integrator of the time as its one internal state."""

    def __init__(self, model, a, f):
        super().__init__(model)
        self.a, self.f = np.asarray(a, dtype=float), f

    def _reset(self, obs):
        self.internals["clock"] = np.zeros(1)

    def compute(self, t, obs, ref):
        self.internals["clock"] = np.array([t])
        return self.a * np.sin(2 * np.pi * self.f * t)


def _puma_two_contacts(table_normal=(0.0, 0.0, -1.0)):
    robot = puma560(extra_frames={"elbow": ("link3", (0.0, 0.0, 0.2))})
    q0 = robot.q_home
    st = robot.state(q0, np.zeros(6), ["elbow", "ee"])
    elbow, ee = st.frame("elbow").p, st.frame("ee").p
    contacts = [
        PlaneContact("elbow_pad", "elbow", normal=[1, 0, 0], point=elbow - [0.002, 0, 0], law=KelvinVoigt(6000, 50)),
        PlaneContact("table", "ee", normal=table_normal, point=ee - 0.003 * np.asarray(table_normal), law=KelvinVoigt(6000, 50)),
    ]
    return robot, q0, contacts


def test_several_contacts_on_several_links_balance_the_joint_torques():
    """Near rest, τ_applied = M q̈ + h(q, q̇) + Σ J_iᵀ h_i, checked from the logged
    quantities (q̈ by central differences of the logged q̇)."""
    robot, q0, contacts = _puma_two_contacts()
    ee0 = robot.frame_state(q0, np.zeros(6), "ee").p
    ctrl = PDGravity(puma560(), "ee", K_Pp=3000.0, K_Po=100.0, K_D=20.0)
    plan = ReferencePlan(position_origin=tuple(ee0 - [0, 0, 0.01]), R0=tuple(map(tuple, robot.frame_state(q0, np.zeros(6), "ee").R)))
    r = simulate(
        SimulationSetup(
            plant=Plant(robot, contacts), controller=ctrl, reference=ReferenceGenerator(plan), q0=q0,
            duration=3.0, log_frames=("ee", "elbow"),
        )
    )
    k = -2
    h1, h2 = r["h_true_elbow_pad"][k], r["h_true_table"][k]
    assert h1[0] > 0.5 and h2[2] < -0.5, "both contacts are loaded"
    q, qd = r["q"][k], r["qd"][k]
    qdd = (r["qd"][k + 1] - r["qd"][k - 1]) / (2 * r.dt)
    st = robot.state(q, qd, ["elbow", "ee"])
    balance = st.M @ qdd + st.tau_bias + st.frame("elbow").J.T @ h1 + st.frame("ee").J.T @ h2
    # the applied torque is held over [t_k, t_k+1): compare with the command logged at k
    np.testing.assert_allclose(r["tau_cmd"][k], balance, atol=2e-3)


def test_force_sensor_carries_moments_of_distal_contacts_to_its_origin():
    robot, q0, contacts = _puma_two_contacts(table_normal=(0.6, 0.0, -0.8))
    ctrl = PDGravity(puma560(), "ee", K_Pp=1.0, K_Po=1.0, K_D=20.0)
    r = simulate(
        SimulationSetup(
            plant=Plant(robot, contacts), controller=ctrl, reference=ReferenceGenerator(ReferencePlan()),
            q0=q0, duration=0.05, log_frames=("ee", "wrist"),
            force_sensors=[ForceSensorSpec("wrist_ft", "wrist", contacts=("table",))],
        )
    )
    h, r_vec = r["h_true_table"], r["p_ee"] - r["p_wrist"]
    expected = np.hstack([h[:, :3], h[:, 3:] + np.cross(r_vec, h[:, :3])])
    np.testing.assert_allclose(r["h_meas_wrist_ft"], expected, atol=1e-9)
    assert np.max(np.abs(expected[:, 3:])) > 0.1 * np.max(np.abs(expected[:, :3])) * np.linalg.norm(r_vec[0])


def test_accelerometer_reads_the_frame_acceleration_and_internals_are_logged():
    arm = PlanarArm([0.5, 0.4], [1.0, 0.8], com=[0.25, 0.2], inertias=[0.02, 0.01])
    ctrl = SineTorque(arm, [1.0, 0.5], 2.0)
    r = simulate(
        SimulationSetup(
            plant=Plant(arm), controller=ctrl, reference=ReferenceGenerator(ReferencePlan()), q0=[0.2, 0.9],
            duration=0.5, control_rate_hz=2000.0, integrator="rk4", substeps=2,
            accelerometers=[AccelerometerSpec("acc", "tip")], log_frames=("tip",),
        )
    )
    dt = r.dt
    a_fd = (r["p_tip"][2:] - 2 * r["p_tip"][1:-1] + r["p_tip"][:-2]) / dt**2
    a_meas = r["a_meas_acc"][1:-1]
    # the torque steps at each sample (zero-order hold): compare away from the steps' O(dt) kink
    np.testing.assert_allclose(a_meas, a_fd, atol=2e-2 * np.max(np.abs(a_fd)))
    np.testing.assert_allclose(r["ctrl.clock"][:, 0], r.t)


def test_actuator_delay_and_limits_in_the_loop():
    arm = PlanarArm([0.5, 0.4], [1.0, 0.8])
    ctrl = SineTorque(arm, [3.0, 3.0], 5.0)
    ctrl.compute = lambda t, obs, ref: 3.0 * np.cos(2 * np.pi * 5.0 * t) * np.ones(2)  # non-zero at t = 0
    r = simulate(
        SimulationSetup(
            plant=Plant(arm), controller=ctrl, reference=ReferenceGenerator(ReferencePlan()), q0=[0.2, 0.9],
            duration=0.2, actuators=ActuatorSpec(tau_limits=2.0, delay_samples=3),
        )
    )
    # logged at t_k: the torque applied over [t_{k−1}, t_k), i.e. the command of k−1−3, clipped;
    # before the first command has gone through the delay, the actuators hold their initial zero
    expected = np.clip(np.vstack([np.zeros((4, 2)), r["tau_cmd"][:-4]]), -2.0, 2.0)
    assert np.all(r["tau_cmd"][0] == 3.0)
    np.testing.assert_allclose(r["tau_applied"], expected, atol=1e-12)


def test_moving_surface_disturbs_the_contact_force():
    arm = PlanarArm([0.5, 0.5], [1.0, 1.0])
    q0 = np.array([-0.6, 1.6])
    p = arm.frame_state(q0, np.zeros(2), "tip").p
    wall = PlaneContact("wall", "tip", [1, 0, 0], p - [0.005, 0, 0], LinearSpring(2000.0), motion=Sine(0.002, 3.0))
    ctrl = PDGravity(arm, "tip", K_Pp=200.0, K_D=2.0)
    r = simulate(
        SimulationSetup(
            plant=Plant(arm, [wall]), controller=ctrl, reference=ReferenceGenerator(ReferencePlan(position_origin=tuple(p))),
            q0=q0, duration=2.0,
        )
    )
    f = r["h_true_wall"][r.t > 1.0, 0]
    assert np.ptp(f) > 1.0, "the surface motion shows in the force"


def test_result_files_round_trip_and_are_never_overwritten(tmp_path):
    arm = PlanarArm([0.5, 0.4], [1.0, 0.8])
    r = simulate(
        SimulationSetup(
            plant=Plant(arm), controller=SineTorque(arm, [1.0, 0.5], 2.0), reference=ReferenceGenerator(ReferencePlan()),
            q0=[0.2, 0.9], duration=0.05, log_frames=("tip",), metadata={"note": "x"},
        )
    )
    back = Result.from_npz(r.to_npz(tmp_path / "r.npz"))
    np.testing.assert_array_equal(back["q"], r["q"])
    assert back.unit("tau_cmd") == "N m" and back.metadata["note"] == "x"
    with open(r.to_csv(tmp_path / "r.csv")) as fh:
        rows = list(csv.reader(fh))
    assert rows[0][:3] == ["t [s]", "q[q1] [rad]", "q[q2] [rad]"]  # one header row, units in it
    assert len(rows) == 1 + len(r.t)
    pd = pytest.importorskip("pandas")
    frame = pd.read_csv(tmp_path / "r.csv")
    assert all(dtype.kind == "f" for dtype in frame.dtypes), "pandas reads every column as numbers"
    np.testing.assert_array_equal(frame["q[q1] [rad]"].to_numpy(), r["q"][:, 0])
    pq = pytest.importorskip("pyarrow.parquet")
    table = pq.read_table(r.to_parquet(tmp_path / "r.parquet"))
    np.testing.assert_array_equal(table.column("q[q1]").to_numpy(), r["q"][:, 0])
    with pytest.raises(ConfigError, match="already exists"):
        r.to_npz(tmp_path / "r.npz")
    with pytest.raises(ConfigError, match="already exists"):
        r.plot(tmp_path / "r.csv")


def test_parquet_file_is_that_of_a_table_made_from_the_columns_and_needs_no_pandas(tmp_path):
    """result.parquet is the file pyarrow writes for pa.table({name: column}), byte for byte
    (NaN and ±inf kept as values, not nulls); writing it does not import pandas."""
    import subprocess
    import sys

    pa = pytest.importorskip("pyarrow")
    pq = pytest.importorskip("pyarrow.parquet")
    values = np.array([[1.0, -0.0], [np.nan, 2.5], [np.inf, -np.inf], [1e-300, 3.0], [4.0, 5.0]])
    r = Result(t=np.arange(5) * 0.1, columns={"x": Column(values, "m", ("a", "b"))}, metadata={"k": 1})
    ours = pq.read_table(r.to_parquet(tmp_path / "ours.parquet"))
    assert ours.column_names == ["t", "x[a]", "x[b]"] and all(str(f.type) == "double" for f in ours.schema)
    assert ours.column("x[a]").null_count == 0
    table = pa.table({"t": r.t, "x[a]": values[:, 0], "x[b]": values[:, 1]})
    pq.write_table(table.replace_schema_metadata(ours.schema.metadata), tmp_path / "theirs.parquet")
    assert (tmp_path / "ours.parquet").read_bytes() == (tmp_path / "theirs.parquet").read_bytes()
    code = ("import sys, numpy as np; from forcecontrol.sim.result import Result, Column; "
            "Result(t=np.zeros(2), columns={'x': Column(np.ones((2, 1)), 'm', ('a',))}, metadata={})"
            f".to_parquet({str(tmp_path / 'sub.parquet')!r}); print('pandas' in sys.modules)")
    out = subprocess.run([sys.executable, "-c", code], capture_output=True, text=True, check=True)
    assert out.stdout.strip() == "False"


class LateInternal(SineTorque):
    """Adds an internal ``late`` only from t = 0.1 s on."""

    def compute(self, t, obs, ref):
        if t >= 0.1:
            self.internals["late"] = np.array([1.0, 2.0])
        return super().compute(t, obs, ref)


def test_internal_first_logged_late_is_zero_before_and_noise_does_not_depend_on_what_is_logged():
    arm = PlanarArm([0.5, 0.4], [1.0, 0.8], com=[0.25, 0.2], inertias=[0.02, 0.01])

    def run(log_frames):
        return simulate(SimulationSetup(
            plant=Plant(arm), controller=LateInternal(arm, [1.0, 0.5], 2.0),
            reference=ReferenceGenerator(ReferencePlan()), q0=[0.2, 0.9], duration=0.2, control_rate_hz=1000.0,
            integrator="rk4", substeps=1, seed=3, log_frames=log_frames,
            accelerometers=[AccelerometerSpec("acc", "tip", noise_std=0.1)],
        ))

    r = run(())
    late = r["ctrl.late"]
    before = r.t < 0.1 - 1e-12
    assert np.all(late[before] == 0.0) and np.all(late[~before] == [1.0, 2.0])
    # one noise stream per sensor, spawned from the seed: logging a frame changes no reading
    np.testing.assert_array_equal(run(("tip", "link1"))["a_meas_acc"], r["a_meas_acc"])


def test_a_fixed_substeps_below_what_the_contact_needs_is_recorded_and_noted():
    """sim.substeps = 1 on a 1e8 N/m wall (auto takes 245): the run is made as asked, its
    metadata records the 245 "auto" would take beside the 1 taken, and the CLI's summary says
    the forces are not to be trusted; at the automatic count no note."""
    from click.testing import CliRunner

    from forcecontrol.cli import main
    from forcecontrol.scenarios import apply_overrides, get_scenario

    sc = apply_overrides(get_scenario("demo-impedance-planar"),
                         {"sim.substeps": 1, "surface.stiffness": 1e8, "surface.damping": 0.0, "sim.duration": 0.6})
    meta = sc.simulate().metadata
    assert (meta["substeps"], meta["substeps_needed"]) == (1, 245)
    default = get_scenario("demo-impedance-planar").simulate().metadata
    assert default["substeps_needed"] == default["substeps"]
    out = CliRunner().invoke(main, ["run", "demo-impedance-planar", "--set", "sim.substeps=1", "--set",
                                    "surface.stiffness=1e8", "--set", "surface.damping=0", "--set", "sim.duration=0.6"])
    assert "note: sim.substeps = 1 is below the 245 physics steps per control period" in out.output
    auto = CliRunner().invoke(main, ["run", "demo-impedance-planar", "--set", "sim.duration=0.6"])
    assert "note: sim.substeps" not in auto.output
