"""The linear force loops of analysis.force_loops against the simulator running the same
controller: the step response of the model's closed loop, at the control instants, against
the simulated contact force, on a linear axis (mass known exactly) and on a planar 2-link
arm, with a sensor delay, a filter, a control period and an actuator lag.

Tolerance: the max error over the run is within 2 % of the response's peak. Its origin is
the simulator's plant integration, not the model: semi-implicit Euler with the actuator's
lag read at the end of each physics step is first order in the physics step; the error
falls as 1/substeps (0.8 %, 0.2 % at 8 and 32 substeps on these loops, measured when the
test set was written: ``test_the_residual_is_the_integrators``), and the runs here take 8.
The contact is the bilateral elastic plane of Chiaverini & Sciavicco (LinearElasticContact,
K = k n nᵀ), starting at rest at zero force: the run is exactly linear, so the model must
agree to the integrator's error, whatever the response does.
"""

from __future__ import annotations

import control as ct
import numpy as np
import pytest

from forcecontrol.analysis.force_loops import (
    ContactAxis,
    LoopTiming,
    apparent_mass_along,
    force_loop_model,
    supported_schemes,
)
from forcecontrol.analysis.linear_models import explicit_force_open_loop, loop_margins, parallel_force_open_loop
from forcecontrol.control import (
    AdmittanceControl,
    ComplianceControl,
    DecoupledParallelControl,
    DisturbanceFeedbackForceControl,
    ExplicitForceControl,
    ForceRegulation,
    HybridControl,
    ImpedanceControl,
    ImpedanceWithoutForce,
    InnerLoopImpedance,
    ParallelForcePosition,
    PDGravity,
    Reference,
)
from forcecontrol.environments import KelvinVoigt, LinearElasticContact, PlaneContact
from forcecontrol.errors import ConfigError
from forcecontrol.robots import LinearAxis
from forcecontrol.robots.planar import PlanarArm
from forcecontrol.sim import ActuatorSpec, ForceSensorSpec, Plant, SimulationSetup, simulate

MASS, DAMPING, K = 2.0, 80.0, 2e4  # the axis [kg, N s/m] and the plane [N/m]
DT, DELAY, CUTOFF, LAG = 1e-3, 2, 100.0, 2e-3  # 1 kHz, 2 periods, 100 Hz, 2 ms
SUBSTEPS = 8
T_STEP, DURATION = 0.01, 0.2
TOL = 0.02
TIMING = LoopTiming(DT, DELAY * DT, CUTOFF, LAG)


def axis_model():
    return LinearAxis(MASS, DAMPING)


#: name → (controller factory on a model, the input "x" (x_d step) or "f" (f_d step), step)
SCHEMES = {
    "impedance": (lambda m: ImpedanceControl(m, "tip", K_Mp=4.0, K_Pp=1000.0, damping_ratio_p=1.0), "x", 1e-3),
    "impedance without force": (lambda m: ImpedanceWithoutForce(m, "tip", K_Pp=400.0, damping_ratio_p=1.0), "x", 1e-3),
    "compliance": (lambda m: ComplianceControl(m, "tip", K_Pp=2000.0, K_D=60.0), "x", 1e-3),
    "PD + gravity": (lambda m: PDGravity(m, "tip", K_Pp=1000.0, K_D=20.0), "x", 1e-3),
    "inner-loop impedance": (lambda m: InnerLoopImpedance(m, "tip", M_p=4.0, K_p=500.0, damping_ratio_p=1.0,
                                                          K_Pp=2500.0, K_Dp=100.0), "x", 1e-3),
    "admittance, position servo": (lambda m: AdmittanceControl(m, "tip", M_p=4.0, K_p=500.0, damping_ratio_p=1.0,
                                                               K_Pj=3000.0, K_Dj=60.0, K_ik=50.0), "x", 1e-3),
    "admittance, velocity servo": (lambda m: AdmittanceControl(m, "tip", M_p=4.0, K_p=500.0, damping_ratio_p=1.0,
                                                               K_Dj=100.0, K_ik=30.0, servo="velocity"), "x", 1e-3),
    "force regulation, static": (lambda m: ForceRegulation(m, "tip", compensation="static", K_Pp=2000.0, K_D=40.0,
                                                           K_Fp=0.2, K_Ip=20.0), "f", 1.0),
    "force regulation, dynamic": (lambda m: ForceRegulation(m, "tip", compensation="dynamic", K_Pp=2500.0, K_Dp=100.0,
                                                            K_Fp=0.0, force_crossover=20.0, stiffness_estimate=K),
                                  "f", 1.0),
    "parallel, static": (lambda m: ParallelForcePosition(m, "tip", compensation="static", K_Pp=2000.0, K_D=40.0,
                                                         K_Fp=0.2, K_Ip=20.0), "f", 1.0),
    "parallel, dynamic": (lambda m: ParallelForcePosition(m, "tip", K_Pp=2500.0, K_Dp=100.0, force_bandwidth=30.0,
                                                          stiffness_estimate=K), "f", 1.0),
    "decoupled parallel": (lambda m: DecoupledParallelControl(m, "tip", M_d=2.0, K_p=400.0, damping_ratio=1.0,
                                                              K_f=0.0, K_i=0.3), "f", 1.0),
    "hybrid, force subspace": (lambda m: HybridControl(m, "tip", M_d=2.0, K_p=400.0, damping_ratio=1.0, K_fh=0.3,
                                                       K_ih=3.0, K_vh=120.0, selection=[0, 0, 0], switch_time=0.0),
                               "f", 1.0),
    "explicit P": (lambda m: ExplicitForceControl(m, "tip", normal=[1, 0, 0], K_f=0.2), "f", 1.0),
    "explicit PI": (lambda m: ExplicitForceControl(m, "tip", normal=[1, 0, 0], K_f=0.2, K_i=20.0), "f", 1.0),
    "explicit PD": (lambda m: ExplicitForceControl(m, "tip", normal=[1, 0, 0], K_f=0.1, K_d=2e-4), "f", 1.0),
    "disturbance feedback off (PI + F_d)": (lambda m: DisturbanceFeedbackForceControl(
        m, "tip", normal=[1, 0, 0], K_p=0.0, K_i=10.0, nonlinear=False), "f", 1.0),
}


def reference(kind: str, step: float, direction=(1.0, 0.0, 0.0), p0=(0.0, 0.0, 0.0)):
    n, p0 = np.asarray(direction, dtype=float), np.asarray(p0, dtype=float)

    def ref(t: float) -> Reference:
        a = step if t >= T_STEP - 1e-12 else 0.0
        if kind == "x":
            return Reference(p_d=p0 + a * n)
        return Reference(p_d=p0, h_d=np.concatenate([a * n, np.zeros(3)]))

    return ref


def run(robot, controller, ref, q0, contact, substeps=SUBSTEPS, duration=DURATION):
    setup = SimulationSetup(plant=Plant(robot, [contact]), controller=controller, reference=ref, q0=q0,
                            duration=duration, control_rate_hz=1.0 / DT, substeps=substeps,
                            force_sensors=[ForceSensorSpec("ft", "tip", delay_samples=DELAY, cutoff_hz=CUTOFF)],
                            actuators=ActuatorSpec(lag_time_constant=LAG))
    return simulate(setup)


def model_response(model, step: float, n: int) -> np.ndarray:
    return step * ct.step_response(model.closed_loop, T=np.arange(n) * DT).outputs.ravel()


def simulated_step(name: str, substeps: int = SUBSTEPS):
    make, kind, step = SCHEMES[name]
    wall = LinearElasticContact("wall", "tip", np.diag([K, 0.0, 0.0]), [0.0, 0.0, 0.0])
    result = run(axis_model(), make(axis_model()), reference(kind, step), [0.0], wall, substeps)
    k0 = int(round(T_STEP / DT))
    return result["h_true_wall"][k0:, 0], step


@pytest.mark.parametrize("name", list(SCHEMES))
def test_closed_loop_is_the_simulated_step_response(name):
    make, kind, _ = SCHEMES[name]
    model = force_loop_model(make(axis_model()), ContactAxis(MASS, K, 0.0, DAMPING), TIMING)
    assert model.input == ("x_d [m]" if kind == "x" else "f_d [N]")
    f, step = simulated_step(name)
    y = model_response(model, step, len(f))
    peak = np.max(np.abs(y))
    assert peak > 0.0
    assert np.max(np.abs(f - y)) <= TOL * peak, name
    # the loop's verdict: every gain set above was chosen stable on this loop
    assert model.margins().stable
    # the open loop has the closed loop's characteristic polynomial (poles of 1 + L)
    cl = np.sort_complex(ct.poles(ct.feedback(model.open_loop, 1)))
    assert np.max(np.abs(cl)) < 1.0


def test_the_residual_is_the_integrators():
    """The tolerance's origin: the model-to-simulation error falls as the physics step
    (first order: about 4x from 8 to 32 substeps), so it is the simulator's integration."""
    name = "parallel, static"
    make, _, _ = SCHEMES[name]
    model = force_loop_model(make(axis_model()), ContactAxis(MASS, K, 0.0, DAMPING), TIMING)
    errors = []
    for n in (8, 32):
        f, step = simulated_step(name, n)
        errors.append(np.max(np.abs(f - model_response(model, step, len(f)))))
    assert 3.0 <= errors[0] / errors[1] <= 5.0


@pytest.mark.parametrize("disturbance_feedback", [False, True], ids=["without xi", "with xi"])
def test_contact_damping_and_a_preloaded_unilateral_plane(disturbance_feedback):
    """f = k δ + c δ̇ on a unilateral Kelvin–Voigt plane, preloaded at F0 = 20 N, under Ohkami's
    eq. 9: the PI law with the feedforward F_d starts at rest there (τ0 = F0), and the step
    of f_d is the difference of two runs, with and without it. With the disturbance feedback
    ξ̂ the law reads an accelerometer (200 Hz filter) and its own model of the axis, 80 % of
    the true mass: on the undamped plane this positive acceleration feedback, which also
    cancels the axis's damping, is unstable (model and simulation agree), hence the
    contact's damping here. That case runs without the actuator lag: the acceleration
    feedback amplifies the simulator's first-order error in the lag (the torque of each
    physics step is the lag's value at the step's end), 8 % of the peak at 8 substeps and
    2.2 % at 32 with a 2 ms lag when this test was written, against 1.4 % without it."""
    from forcecontrol.sim import AccelerometerSpec

    c_env, F0 = 100.0, 20.0
    scale, K_p, K_i = (0.8, 0.0, 5.0) if disturbance_feedback else (1.0, 0.1, 10.0)
    lag = 0.0 if disturbance_feedback else LAG

    def make():
        return DisturbanceFeedbackForceControl(LinearAxis(scale * MASS, DAMPING), "tip", normal=[1, 0, 0], K_p=K_p,
                                               K_i=K_i, nonlinear=disturbance_feedback)

    def ref(step):
        def r(t):
            return Reference(h_d=np.array([F0 + (step if t >= T_STEP - 1e-12 else 0.0), 0, 0, 0, 0, 0]))
        return r

    accelerometers = [AccelerometerSpec("acc", "tip", cutoff_hz=200.0)] if disturbance_feedback else []
    runs = []
    for step in (0.0, 1.0):
        wall = PlaneContact("wall", "tip", [1, 0, 0], [-F0 / K, 0, 0], KelvinVoigt(K, c_env))
        setup = SimulationSetup(plant=Plant(axis_model(), [wall]), controller=make(), reference=ref(step), q0=[0.0],
                                tau0=[F0], duration=DURATION, control_rate_hz=1.0 / DT, substeps=SUBSTEPS,
                                force_sensors=[ForceSensorSpec("ft", "tip", delay_samples=DELAY, cutoff_hz=CUTOFF)],
                                accelerometers=accelerometers, actuators=ActuatorSpec(lag_time_constant=lag))
        runs.append(simulate(setup)["h_true_wall"][:, 0])
    assert min(r.min() for r in runs) > 0.0  # the contact stayed closed: the linear model applies
    k0 = int(round(T_STEP / DT))
    assert np.max(np.abs(runs[0] - F0)) < 1e-9 * F0  # at rest at the preload
    f = runs[1][k0:] - runs[0][k0:]
    timing = LoopTiming(DT, DELAY * DT, CUTOFF, lag, accelerometer_cutoff_hz=200.0)
    model = force_loop_model(make(), ContactAxis(MASS, K, c_env, DAMPING), timing)
    assert model.margins().stable
    y = model_response(model, 1.0, len(f))
    assert np.max(np.abs(f - y)) <= TOL * np.max(np.abs(y))


ARM_Q0 = np.array([0.4, 1.2])


def arm():
    return PlanarArm([0.5, 0.4], [3.0, 2.0])


@pytest.mark.parametrize("name, normal", [("impedance", (0.0, 1.0, 0.0)), ("parallel", (0.6, 0.8, 0.0))])
def test_planar_arm_along_a_normal(name, normal):
    """A 2-link arm (closed form) against a plane through its tip: the model's Λ_n from
    apparent_mass_along; a step of 0.1 mm (impedance) or 0.5 N (parallel), small enough for
    the arm's configuration to stay where Λ_n was computed."""
    robot = arm()
    n = np.asarray(normal)
    p0 = robot.state(ARM_Q0, np.zeros(2), ("tip",)).frames["tip"].p
    K_plane = 5e3 * np.outer(n, n)
    wall = LinearElasticContact("wall", "tip", K_plane, p0)
    if name == "impedance":
        make = lambda: ImpedanceControl(robot, "tip", K_Mp=3.0, K_Pp=800.0, damping_ratio_p=1.0)  # noqa: E731
        kind, step = "x", 1e-4
    else:
        make = lambda: ParallelForcePosition(robot, "tip", K_Pp=2500.0, K_Dp=100.0, force_bandwidth=25.0,  # noqa: E731
                                             stiffness_estimate=5e3)
        kind, step = "f", 0.5
    result = run(robot, make(), reference(kind, step, n, p0), ARM_Q0, wall)
    k0 = int(round(T_STEP / DT))
    f = result["h_true_wall"][k0:, :3] @ n
    lam = apparent_mass_along(robot, ARM_Q0, n, "tip")
    model = force_loop_model(make(), ContactAxis(lam, 5e3), TIMING, direction=n)
    y = model_response(model, step, len(f))
    assert np.max(np.abs(f - y)) <= TOL * np.max(np.abs(y))


def test_apparent_mass_of_the_linear_axis_and_of_the_arm():
    """Λ_n of a 1-DOF axis is its mass along the axis, and ∞ across it (ConfigError); for the
    arm, 1/(nᵀ J M⁻¹ Jᵀ n) against the closed-form J and M, and the inverse of the operational
    inertia's quadratic form for n along x, y."""
    assert apparent_mass_along(axis_model(), [0.0], [1, 0, 0], "tip") == pytest.approx(MASS, rel=1e-12)
    assert apparent_mass_along(axis_model(), [0.0], [2, 0, 0], "tip") == pytest.approx(MASS, rel=1e-12)
    with pytest.raises(ConfigError, match="cannot move"):
        apparent_mass_along(axis_model(), [0.0], [0, 1, 0], "tip")
    robot = arm()
    st = robot.state(ARM_Q0, np.zeros(2), ("tip",))
    J = st.frames["tip"].J[:2]
    Lambda = np.linalg.inv(J @ np.linalg.solve(st.M, J.T))  # square J: Λ = J⁻ᵀ M J⁻¹
    for n in ([1.0, 0.0], [0.0, 1.0]):
        inv_row = np.linalg.inv(Lambda)[n.index(1.0), n.index(1.0)]
        assert apparent_mass_along(robot, ARM_Q0, n + [0.0], "tip") == pytest.approx(1.0 / inv_row, rel=1e-10)


def test_continuous_loops_against_the_papers_closed_forms():
    """Continuous time, no sensor dynamics: explicit P is Ohkami's explicit_force_open_loop
    itself; decoupled parallel control has the closed-loop poles of Chiaverini & Sciavicco's
    eq. 15 (parallel_force_open_loop, broken at e_f where this model breaks at f_m)."""
    axis = ContactAxis(MASS, K, 0.0, DAMPING)
    m = force_loop_model(ExplicitForceControl(axis_model(), "tip", normal=[1, 0, 0], K_f=0.3), axis)
    ref = explicit_force_open_loop("P", J=MASS, b=DAMPING, k_e=K, K_f=0.3)
    w = np.logspace(0, 4, 9)
    assert np.allclose(ct.tf(m.open_loop)(1j * w), ref(1j * w), rtol=1e-9)
    assert np.allclose(m.closed_loop(1j * w), (ref / (1 + ref))(1j * w), rtol=1e-9)
    ctrl = DecoupledParallelControl(axis_model(), "tip", M_d=2.0, K_p=400.0, K_v=80.0, K_f=0.1, K_i=0.3)
    m = force_loop_model(ctrl, ContactAxis(MASS, K))
    chiaverini = parallel_force_open_loop(M_d=2.0, K_p=400.0, K_v=80.0, K_f=0.1, K_i=0.3, k=K)
    ours = np.poly(ct.poles(ct.feedback(m.open_loop, 1)))
    theirs = np.poly(ct.poles(ct.feedback(chiaverini, 1)))
    assert np.allclose(ours, theirs, rtol=1e-8)
    assert m.closed_loop.dcgain() == pytest.approx(1.0, rel=1e-9)  # the integral: f → f_d


def test_gains_not_along_the_normal_and_unsupported_controllers():
    robot = arm()
    ctrl = ImpedanceControl(robot, "tip", K_Mp=np.array([[3.0, 0.5, 0.0], [0.5, 3.0, 0.0], [0.0, 0.0, 3.0]]),
                            K_Pp=800.0, damping_ratio_p=1.0)
    with pytest.raises(ConfigError, match="K_M"):
        force_loop_model(ctrl, ContactAxis(3.0, 5e3), TIMING, direction=[1, 0, 0])
    from forcecontrol.control import JointInverseDynamics

    with pytest.raises(ConfigError, match="JointInverseDynamics.*supported: .*ImpedanceControl"):
        force_loop_model(JointInverseDynamics(robot, K_P=1.0, K_D=1.0), ContactAxis(3.0, 5e3))
    assert "ActiveObserver" in supported_schemes()
    with pytest.raises(ConfigError, match="sensor_delay_s"):
        LoopTiming(1e-3, 1.5e-3)
    with pytest.raises(ConfigError, match="not within the controller's task rows"):
        force_loop_model(ImpedanceControl(axis_model(), "tip", K_Mp=1.0, K_Pp=1.0, K_Dp=1.0), ContactAxis(2.0, 1e3),
                         direction=[0, 0, 1])


def test_demo_verdict_agrees_with_simulation():
    """demo-impedance-planar with a 10 ms sensor delay: the model says stable on a 30 kN/m
    wall and unstable on a 100 kN/m one; the simulated force settles on the first (its
    oscillation gone by 0.5 s) and keeps oscillating by more than 10 % of the 10 N force on
    the second (the unilateral wall bounds the growth the linear loop predicts)."""
    from forcecontrol.analysis.force_loops import setup_force_loop_model
    from forcecontrol.scenarios.base import get_scenario
    from forcecontrol.scenarios.overrides import apply_overrides

    base = get_scenario("demo-impedance-planar")
    for k, stable in ((3e4, True), (1e5, False)):
        sc = apply_overrides(base, {"surface.stiffness": k, "ft_delay_s": 0.01, "approach_time_s": 0.2,
                                    "sim.duration": 0.6, "ft_noise_std_N": 0.0})
        setup = sc.build()
        assert setup_force_loop_model(setup).margins().stable is stable
        (L,) = sc.linear_models().values()
        assert loop_margins(L).stable is stable
        r = simulate(setup)
        late = r["h_true_surface"][r.t > 0.5, 0]
        assert (late.std() < 1e-3) if stable else (late.std() > 1.0), (k, late.std())


def test_task_models_at_the_ends_of_its_stiffness_range():
    """A task with a stiffness range gets a model at each end and at its estimate, each with
    the task's sensor delay and control period."""
    from pathlib import Path

    from forcecontrol.task import load_task

    task = load_task(Path(__file__).parents[2] / "examples" / "insertion.yaml")
    models = task.force_loop_models()
    ks = task.contact.stiffness_range
    assert len(models) == 3 and all(f"{k / 1e3:g} kN/m" in " ".join(models) for k in ks)
    for m in models.values():
        assert f"T_s = {1.0 / task.sim.control_rate_hz:g} s" in m.description
        assert f"sensor delay {round(task.sensor.delay_s * task.sim.control_rate_hz) / task.sim.control_rate_hz:g} s" \
            in m.description
    assert set(task.linear_models()) and len(task.linear_models()) == 3


def _aob_design():
    from forcecontrol.control import ActiveObserverDesign

    # R_k from the differences of a noise-free force stays at its floor (1 N²), so the Kalman
    # gain is the limit the model takes once P has converged (the step comes at 0.3 s)
    return ActiveObserverDesign(6000.0, 0.0, DT, 2, 0.1, noise_variance_min=1.0, noise_variance_from="differences")


def test_active_observer_against_simulation():
    """The AOB (Park & Khatib 2005) in MultiContactForceControl on the linear axis, with the
    design's 2-period input delay as an actuator delay: the simulated step of f_d against
    the model's closed loop, within 2 % of the peak; and f → f_d at rest (eq. 24's input
    error p cancels any constant input error)."""
    from forcecontrol.control import ActiveObserver, ContactSpace, MultiContactForceControl

    design, t_step = _aob_design(), 0.3
    model = force_loop_model(ActiveObserver(design), ContactAxis(MASS, 6000.0),
                             LoopTiming(DT, actuator_delay_s=2 * DT))
    assert model.margins().stable and model.closed_loop.dcgain() == pytest.approx(1.0, rel=1e-9)
    robot = LinearAxis(MASS)
    ctrl = MultiContactForceControl(robot, [ContactSpace("tip", ("c",), ((1.0, 0.0, 0.0),))],
                                    {"c": ActiveObserver(design)})
    wall = LinearElasticContact("wall", "tip", np.diag([6000.0, 0.0, 0.0]), [0.0, 0.0, 0.0])

    def ref(t):
        return Reference(h_d=np.array([1.0 if t >= t_step - 1e-12 else 0.0, 0, 0, 0, 0, 0]))

    r = simulate(SimulationSetup(plant=Plant(robot, [wall]), controller=ctrl, reference=ref, q0=[0.0], duration=0.5,
                                 control_rate_hz=1.0 / DT, substeps=SUBSTEPS, force_sensors=[ForceSensorSpec("ft", "tip")],
                                 actuators=ActuatorSpec(delay_samples=2)))
    f = r["h_true_wall"][int(round(t_step / DT)):, 0]
    y = model_response(model, 1.0, len(f))
    assert np.max(np.abs(f - y)) <= TOL * np.max(np.abs(y))


def test_active_observer_tends_to_the_designs_loop_as_the_mass_grows():
    """Eq. 13's compensation of the measured force, delayed with the command, acts through
    (f_{m,k−d} − f)/Λ_n: as Λ_n grows the loop becomes the design's own
    (linear_models.force_loop_open_loop, ϑ̈ = f* delayed): the same closed-loop poles."""
    from forcecontrol.analysis.linear_models import force_loop_open_loop
    from forcecontrol.control import ActiveObserver

    design = _aob_design()
    theirs = ct.poles(ct.feedback(force_loop_open_loop(ActiveObserver(design), 6000.0, design.noise_variance_min), 1))

    def distance(mass: float) -> float:
        """The largest distance from a pole of the design's loop to the nearest of ours."""
        ours = force_loop_model(ActiveObserver(design), ContactAxis(mass, 6000.0), LoopTiming(DT, actuator_delay_s=2 * DT))
        p = ct.poles(ct.feedback(ours.open_loop, 1))
        return max(float(np.min(np.abs(p - q))) for q in theirs)

    # at 1e9 kg, to the rounding of the design's triple and quadruple poles (spread ~ ε^(1/3));
    # at the axis's 2 kg the delayed compensation moves the poles by more than 1e-3
    assert distance(1e9) < 1e-4 < 1e-3 < distance(MASS)


CONTINUOUS = [name for name in SCHEMES if name != "disturbance feedback off (PI + F_d)"]


@pytest.mark.parametrize("name", CONTINUOUS)
def test_continuous_model_is_the_limit_of_the_discrete_one(name):
    """The continuous-time law of each scheme (filter and lag, no delay) is the limit of its
    discrete law as the period shrinks: at T_s = 20 µs their step responses over 0.1 s agree
    to 1 % of the peak (the discrete laws' integration and the ZOH are first order in T_s;
    every mode here is below 2e3 rad/s, ω T_s < 0.04), and the continuous loop is stable
    as the discrete one at 1 kHz is (test above)."""
    make, _, step = SCHEMES[name]
    axis = ContactAxis(MASS, K, 0.0, DAMPING)
    continuous = force_loop_model(make(axis_model()), axis, LoopTiming(None, 0.0, CUTOFF, LAG))
    discrete = force_loop_model(make(axis_model()), axis, LoopTiming(2e-5, 0.0, CUTOFF, LAG))
    t = np.arange(0.0, 0.1, 2e-5)
    y_c = ct.step_response(continuous.closed_loop, T=t).outputs.ravel()
    y_d = ct.step_response(discrete.closed_loop, T=t).outputs.ravel()
    assert np.max(np.abs(y_c - y_d)) <= 1e-2 * np.max(np.abs(y_c))
    assert continuous.margins().stable


def test_a_box_face_gives_the_model_of_its_plane():
    """A BoxContact whose face is demo-impedance-planar's wall (the box beyond it, large
    enough that the tool at q0 faces the face's interior) gives the wall's normal, stiffness
    and model; a box whose nearest feature at q0 is an edge gives the edge's normal."""
    from forcecontrol.analysis.force_loops import setup_force_loop, setup_force_loop_model
    from forcecontrol.environments import BoxContact
    from forcecontrol.scenarios.base import get_scenario
    from forcecontrol.sim import Plant

    setup = get_scenario("demo-impedance-planar").build()
    setup.metadata["primary"].pop("normal")  # the normal read off the contact, not the scenario's statement
    wall = setup.plant.contacts[0]
    plane_model = setup_force_loop_model(setup)
    h = 0.5
    setup.plant = Plant(setup.plant.robot, [BoxContact(wall.name, wall.frame, center=wall.point + h * wall.normal,
                                                       half_extents=(h, 1.0, 1.0), law=wall.law)])
    _, axis, _, n, _ = setup_force_loop(setup)
    np.testing.assert_allclose(n, wall.normal, atol=1e-15)
    assert (axis.stiffness_N_per_m, axis.damping_N_s_per_m) == (wall.law.k, wall.law.d)
    box_model = setup_force_loop_model(setup)
    assert box_model.margins().gain_margin == pytest.approx(plane_model.margins().gain_margin, rel=1e-12)
    # the box moved down so that its +x face ends below the tool: the nearest feature is the edge
    p0 = robot_tip(setup)
    setup.plant = Plant(setup.plant.robot, [BoxContact(wall.name, wall.frame,
                                                       center=(p0[0] + 0.1 + h, p0[1] - 0.1 - 1.0, 0.0),
                                                       half_extents=(h, 1.0, 1.0), law=wall.law)])
    _, _, _, n_edge, _ = setup_force_loop(setup)
    np.testing.assert_allclose(n_edge, np.array([1.0, -1.0, 0.0]) / np.sqrt(2.0), atol=1e-12)


def robot_tip(setup):
    robot = setup.plant.robot
    return robot.state(np.asarray(setup.q0, dtype=float), np.zeros(robot.nq), ("tip",), dynamics=False).frames["tip"].p
