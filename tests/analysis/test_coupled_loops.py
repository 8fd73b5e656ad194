"""The coupled (n, t) loop on a sliding contact (analysis.coupled_loops) of impedance control:
against the simulator (a 2-link arm sliding along a Coulomb wall), against the decoupled
impedance of eq. 44 in the limit of an ideal sensor, against its scalar equivalent (the
effective normal mass, eq. C), and against the friction law it linearises; of the other
schemes with u = Λ a + f_m: eq. C for each, and parallel control against the simulator on
the same slide; of the schemes of the general structure (U) (compliance/PD + gravity,
impedance without force, admittance, static compensations, hybrid with a position tangent):
their 2 × 2 matrix closed forms, eq. C where it applies, and five of them on the slide of an
arm with joint damping (one shared fixture, :class:`Slide`); the refused schemes by name.

The simulated check: the chiaverini-2link arm at q0 = (0.3, 1.6) rad, its tip pressed with
F = 10 N on a Kelvin-Voigt plane (k = 2e4 N/m) with Coulomb friction μ = 0.5, sliding along
the plane at V = 5 cm/s (50 v_reg) from t = 0 (q̇0 and the reference set at the steady slide),
sensor delayed 2 periods and filtered at 100 Hz, 1 kHz. The normal n is chosen where the arm
couples most, [Λ⁻¹]_nt/[Λ⁻¹]_nn = 0.75 along the sliding direction, so κ [Λ⁻¹]_nt/[Λ⁻¹]_nn =
0.375: the residual the normal loop sees is 37.5 % larger than the normal-only model's. The
response to a step of 0.1 mm of x_d,n is the difference of two runs (with and without it).
Tolerance: 2 % of the peak (measured 0.82 % when the test was written; the normal-only model
misses by 13 %). Its origin, measured then: the simulator's first-order integration, as in
tests/analysis/test_force_loops.py (0.32 % at 32 substeps), and the configuration's drift
along the 7.5 mm slide, Λ_nt being taken at q0 (0.19 % at 32 substeps and V = 1 cm/s, 0.50 %
at 10 cm/s).
"""

from __future__ import annotations

import control as ct
import numpy as np
import pytest

from forcecontrol.analysis.coupled_loops import (
    SlidingContact,
    apparent_mass_in_plane,
    coupled_force_loop_model,
    coupled_impedance_model,
    coupled_schemes,
    robot_damping_in_plane,
    sliding_linearisation,
)
from forcecontrol.analysis.force_loops import (
    ContactAxis,
    LoopTiming,
    apparent_mass_along,
    force_loop_model,
    robot_damping_along,
    supported_schemes,
)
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
from forcecontrol.environments import KelvinVoigt, PlaneContact
from forcecontrol.environments.friction import Coulomb
from forcecontrol.errors import ConfigError
from forcecontrol.robots.builtin import chiaverini_2link
from forcecontrol.robots.planar import PlanarArm
from forcecontrol.sim import ForceSensorSpec, Plant, SimulationSetup, simulate

DT, DELAY, CUTOFF, SUBSTEPS = 1e-3, 2, 100.0, 8
K_ENV, F0, V, MU, V_REG = 2e4, 10.0, 0.05, 0.5, 1e-3
#: a model's largest error against the simulated step, a fraction of its peak: the simulator's
#: first-order integration error at these substeps with the arm's drift along the slide (the
#: residual falls with the substeps and the slide speed; docs/linear-models.md)
AGREEMENT = 0.02
K_M, K_P = 3.0, 800.0
Q0 = np.array([0.3, 1.6])
T_STEP, DURATION, STEP = 0.01, 0.15, 1e-4
TIMING = LoopTiming(DT, DELAY * DT, CUTOFF)


def controller(robot):
    return ImpedanceControl(robot, "tip", K_Mp=K_M, K_Pp=K_P, damping_ratio_p=1.0)


def most_coupled_plane(robot, q):
    """(n, t): the in-plane normal, and the tangent along it, that maximise
    [Λ⁻¹]_nt/[Λ⁻¹]_nn at q (a scan over the normal's angle, 1° apart)."""
    st = robot.state(q, np.zeros(2), ("tip",))
    J = st.frames["tip"].J[:2]
    W = J @ np.linalg.solve(st.M, J.T)
    best = None
    for th in np.radians(np.arange(0.0, 180.0, 1.0)):
        n = np.array([np.cos(th), np.sin(th)])
        for t in (np.array([-n[1], n[0]]), np.array([n[1], -n[0]])):
            ratio = (n @ W @ t) / (n @ W @ n)
            if best is None or ratio > best[0]:
                best = (ratio, n, t)
    assert best is not None
    _, n, t = best
    return np.append(n, 0.0), np.append(t, 0.0)


def test_the_slide_is_the_coupled_models_and_not_the_normal_only_ones():
    robot = chiaverini_2link()
    n, t = most_coupled_plane(robot, Q0)
    st = robot.state(Q0, np.zeros(2), ("tip",))
    p0, J = st.frames["tip"].p, st.frames["tip"].J[:2]
    qd0 = np.linalg.solve(J, (V * t)[:2])

    def ref(step):
        def r(time):
            a = step if time >= T_STEP - 1e-12 else 0.0
            # at rest along n, K_P (x_d − x) = F0; along t the steady lag μ F0 / K_P (eq. 44)
            return Reference(p_d=p0 + n * (F0 / K_P + a) + t * (MU * F0 / K_P + V * time), v_d=V * t)
        return r

    runs = []
    for step in (0.0, STEP):
        wall = PlaneContact("wall", "tip", n, p0 - n * F0 / K_ENV, KelvinVoigt(K_ENV, 0.0),
                            friction=Coulomb(mu=MU, v_reg=V_REG))
        setup = SimulationSetup(plant=Plant(robot, [wall]), controller=controller(robot), reference=ref(step), q0=Q0,
                                qd0=qd0, duration=DURATION, control_rate_hz=1.0 / DT, substeps=SUBSTEPS,
                                force_sensors=[ForceSensorSpec("ft", "tip", delay_samples=DELAY, cutoff_hz=CUTOFF)])
        runs.append(simulate(setup))
    for res in runs:  # closed contact, sliding on the Coulomb branch throughout: the linearisation holds
        h = res["h_true_wall"][:, :3]
        assert np.min(h @ n) > 0.9 * F0
        np.testing.assert_allclose(h @ t, MU * (h @ n), rtol=1e-9)
    k0 = int(round(T_STEP / DT))
    df = (runs[1]["h_true_wall"][k0:, :3] - runs[0]["h_true_wall"][k0:, :3]) @ n
    time = np.arange(len(df)) * DT

    kappa, g = sliding_linearisation(Coulomb(mu=MU, v_reg=V_REG), F0, V)
    contact = SlidingContact(apparent_mass_in_plane(robot, Q0, n, t, "tip"), K_ENV, 0.0, kappa, g)
    coupled = coupled_impedance_model(controller(robot), contact, TIMING, normal=n, tangent=t)
    y = STEP * ct.step_response(coupled.normal.closed_loop, T=time).outputs.ravel()
    normal_only = force_loop_model(controller(robot), ContactAxis(apparent_mass_along(robot, Q0, n, "tip"), K_ENV),
                                   TIMING, direction=n)
    y0 = STEP * ct.step_response(normal_only.closed_loop, T=time).outputs.ravel()
    peak = np.max(np.abs(y))
    err, err0 = np.max(np.abs(df - y)) / peak, np.max(np.abs(df - y0)) / peak
    assert err <= AGREEMENT
    # the coupling is real: on the same record the normal-only model fails the check the coupled
    # one meets, with its error a clear multiple of the coupled model's
    assert err0 > AGREEMENT and err0 >= 5.0 * err
    assert coupled.normal.margins().stable


def test_with_an_ideal_sensor_the_loop_is_the_decoupled_impedance():
    """Continuous time, f_m = f: eq. 44 on each axis, whatever Λ_nt's off-diagonal term:
    f_n/x_d,n = K_P (k + c s)/(K_M s² + (K_D + c) s + K_P + k), and the tangential impedance
    driven by friction, K_M ẍ_t + (K_D + g) ẋ_t + K_P x_t = −κ f_n."""
    robot = chiaverini_2link()
    c = controller(robot)
    K_D = float(c.K_D[0, 0])
    k, c_env, kappa, g = 2e4, 30.0, 0.5, 40.0
    lam = np.array([[1.2, -0.7], [-0.7, 0.9]])
    model = coupled_impedance_model(c, SlidingContact(lam, k, c_env, kappa, g), LoopTiming(), normal=[0.6, 0.8, 0],
                                    tangent=[0.8, -0.6, 0])
    s = 1j * np.logspace(0, 3, 7)
    T_n = K_P * (k + c_env * s) / (K_M * s**2 + (K_D + c_env) * s + K_P + k)
    x_t = -kappa * T_n / (K_M * s**2 + (K_D + g) * s + K_P)
    plane = model.plane
    fr = np.array([plane(si) for si in s])  # (freq, outputs [f_n, f_t, x_n, x_t], inputs [x_d,n, x_d,t])
    np.testing.assert_allclose(fr[:, 0, 0], T_n, rtol=1e-8)
    np.testing.assert_allclose(fr[:, 3, 0], x_t, rtol=1e-8)
    np.testing.assert_allclose(fr[:, 0, 1], 0.0, atol=1e-8 * np.max(np.abs(T_n)))  # x_d,t does not reach f_n
    np.testing.assert_allclose(np.array([model.normal.closed_loop(si) for si in s]).ravel(), T_n, rtol=1e-8)


@pytest.mark.parametrize("timing", [TIMING, LoopTiming(DT, DELAY * DT, CUTOFF, 2e-3, actuator_delay_s=DT),
                                    LoopTiming(None, 2e-3, CUTOFF, 2e-3)],
                         ids=["sensor", "sensor and actuators", "continuous"])
def test_sliding_the_normal_loop_is_the_scalar_loop_with_the_effective_mass(timing):
    """Eq. C: at g = 0 the coupled closed loop f_n/x_d,n is force_loops' scalar loop with
    1/Λ_eff = [Λ⁻¹]_nn + κ [Λ⁻¹]_nt, not with the normal apparent mass 1/[Λ⁻¹]_nn. (The open
    loops differ: broken at f_m,n, the tangential compensation still reads the true f_m,t.)"""
    robot = chiaverini_2link()
    n, t = np.array([0.6, 0.8, 0.0]), np.array([0.8, -0.6, 0.0])
    lam = apparent_mass_in_plane(robot, Q0, n, t, "tip")
    W = np.linalg.inv(lam)
    contact = SlidingContact(lam, K_ENV, 50.0, MU, 0.0)
    lam_eff = 1.0 / (W[0, 0] + MU * W[0, 1])
    assert contact.effective_normal_mass() == pytest.approx(lam_eff, rel=1e-12)
    assert abs(lam_eff * W[0, 0] - 1.0) > 0.05  # this plane couples
    coupled = coupled_impedance_model(controller(robot), contact, timing, normal=n, tangent=t)
    scalar = force_loop_model(controller(robot), ContactAxis(lam_eff, K_ENV, 50.0), timing, direction=n)
    plain = force_loop_model(controller(robot), ContactAxis(1.0 / W[0, 0], K_ENV, 50.0), timing, direction=n)
    w = np.logspace(-1, np.log10(np.pi * 0.99), 9)
    z = np.exp(1j * w) if timing.period_s else 1j * w / DT
    def response(sys):
        return np.array([sys(zi) for zi in z]).ravel()

    np.testing.assert_allclose(response(coupled.normal.closed_loop), response(scalar.closed_loop), rtol=1e-7)
    gap = np.max(np.abs(response(coupled.normal.closed_loop) - response(plain.closed_loop)))
    assert gap > 0.05 * np.max(np.abs(response(plain.closed_loop)))
    # and the apparent mass in the plane is the normal one's generalisation
    assert 1.0 / W[0, 0] == pytest.approx(apparent_mass_along(robot, Q0, n, "tip"), rel=1e-10)


@pytest.mark.parametrize("speed", [5e-2, 4e-4])
def test_the_linearisation_is_the_friction_laws_derivative(speed):
    """κ and g against central differences of Coulomb.force (the force the robot exerts, along
    v_t), on the sliding branch and in the regularised band."""
    law, f_n, h = Coulomb(mu=0.4, v_reg=1e-3), 12.0, 1e-7
    kappa, g = sliding_linearisation(law, f_n, speed)

    def f_t(v, fn):
        return float(law.force(np.array([v, 0.0, 0.0]), fn)[0])

    assert kappa == pytest.approx((f_t(speed, f_n + 1e-3) - f_t(speed, f_n - 1e-3)) / 2e-3, rel=1e-6)
    assert g == pytest.approx((f_t(speed + h, f_n) - f_t(speed - h, f_n)) / (2 * h), rel=1e-5, abs=1e-6)


def test_bad_input_names_the_field():
    robot = chiaverini_2link()
    lam = np.eye(2)
    with pytest.raises(ConfigError, match="tangent"):
        coupled_impedance_model(controller(robot), SlidingContact(lam, 1e4), normal=[1, 0, 0], tangent=[1, 1, 0])
    with pytest.raises(ConfigError, match="apparent_mass_kg"):
        SlidingContact(np.array([[1.0, 2.0], [2.0, 1.0]]), 1e4)
    with pytest.raises(ConfigError, match="tangent: .* not within the controller's task rows"):
        coupled_impedance_model(controller(robot), SlidingContact(lam, 1e4), normal=[1, 0, 0], tangent=[0, 0, 1])
    with pytest.raises(ConfigError, match="controller"):
        coupled_impedance_model(object(), SlidingContact(lam, 1e4), normal=[1, 0, 0], tangent=[0, 1, 0])
    with pytest.raises(ConfigError, match="friction"):
        sliding_linearisation(object(), 1.0, 1.0)
    with pytest.raises(ConfigError, match="friction_gain"):
        SlidingContact(np.array([[1.0, 0.9], [0.9, 1.0]]), 1e4, friction_gain=3.0).effective_normal_mass()


# -- the other schemes whose law is u = Λ a + f_m ------------------------------------------------
K_AP, K_VP = 3.0, 490.0  # the parallel force loop K_Ap p̈_c + K_Vp ṗ_c + k p_c = f_d: ζ ≈ 1 at k = 2e4 N/m

SCHEMES = {
    "ParallelForcePosition": lambda r: ParallelForcePosition(r, "tip", K_Pp=400.0, K_Dp=40.0, K_Ap=K_AP, K_Vp=K_VP),
    "ForceRegulation": lambda r: ForceRegulation(r, "tip", compensation="dynamic", K_Pp=400.0, K_Dp=40.0,
                                                 K_Fp=0.01, K_Ip=0.8),
    "HybridControl": lambda r: HybridControl(r, "tip", M_d=2.0, K_p=100.0, K_v=20.0, K_fh=0.5, K_ih=5.0, K_vh=30.0,
                                             selection=(0, 0, 1), switch_time=0.0),
    "DecoupledParallelControl": lambda r: DecoupledParallelControl(r, "tip", M_d=2.0, K_p=100.0, K_v=60.0, K_f=0.5,
                                                                   K_i=5.0),
    "InnerLoopImpedance": lambda r: InnerLoopImpedance(r, "tip", M_p=2.0, D_p=120.0, K_p=500.0),
}


@pytest.mark.parametrize("scheme", sorted(SCHEMES))
def test_each_schemes_normal_loop_is_its_scalar_loop_with_the_effective_mass(scheme):
    """Eq. C for every covered scheme: built from the same per-axis law as force_loops, sliding
    at g = 0 the coupled f_n/r_n is the scalar loop with 1/Λ_eff = [Λ⁻¹]_nn + κ [Λ⁻¹]_nt (a
    discrete sensor, delayed and filtered), and it is not the normal-only loop."""
    robot = chiaverini_2link()
    n, t = np.array([0.6, 0.8, 0.0]), np.array([0.8, -0.6, 0.0])
    lam = apparent_mass_in_plane(robot, Q0, n, t, "tip")
    W = np.linalg.inv(lam)
    contact = SlidingContact(lam, K_ENV, 50.0, MU, 0.0)
    lam_eff = 1.0 / (W[0, 0] + MU * W[0, 1])
    coupled = coupled_force_loop_model(SCHEMES[scheme](robot), contact, TIMING, normal=n, tangent=t)
    scalar = force_loop_model(SCHEMES[scheme](robot), ContactAxis(lam_eff, K_ENV, 50.0), TIMING, direction=n)
    plain = force_loop_model(SCHEMES[scheme](robot), ContactAxis(1.0 / W[0, 0], K_ENV, 50.0), TIMING, direction=n)
    assert coupled.normal.input == scalar.input
    z = np.exp(1j * np.logspace(-1, np.log10(np.pi * 0.99), 9))

    def response(sys):
        return np.array([sys(zi) for zi in z]).ravel()

    np.testing.assert_allclose(response(coupled.normal.closed_loop), response(scalar.closed_loop), rtol=1e-7)
    gap = np.max(np.abs(response(coupled.normal.closed_loop) - response(plain.closed_loop)))
    assert gap > 0.05 * np.max(np.abs(response(plain.closed_loop)))  # as for impedance control: this plane couples


def test_the_parallel_slide_is_the_coupled_models_and_not_the_normal_only_ones():
    """ParallelForcePosition (dynamic) on the slide of the impedance check above (the same arm,
    plane, friction, sensor and rate), x_d at the contact point moving at V along t and
    h_d = F n + μ F t (the friction's share along t, so that the tangential force error is zero
    while sliding); the response of f_n to a step of 0.1 N of f_d,n, the difference of two
    runs. Same tolerance as the impedance check, 2 % of the peak (measured 0.64 % when the test
    was written; the normal-only model misses by 7.1 %: the residual's share of this loop,
    whose force term is K_Ap p̈_c + K_Vp ṗ_c = e, is smaller than in the impedance loop's)."""
    robot = chiaverini_2link()
    n, t = most_coupled_plane(robot, Q0)
    st = robot.state(Q0, np.zeros(2), ("tip",))
    p0, J = st.frames["tip"].p, st.frames["tip"].J[:2]
    qd0 = np.linalg.solve(J, (V * t)[:2])
    step_f = 0.1

    def ref(step):
        def r(time):
            f_n = F0 + (step if time >= T_STEP - 1e-12 else 0.0)
            return Reference(p_d=p0 + t * V * time, v_d=V * t,
                             h_d=np.concatenate([n * f_n + t * MU * F0, np.zeros(3)]))
        return r

    runs = []
    for step in (0.0, step_f):
        wall = PlaneContact("wall", "tip", n, p0 - n * F0 / K_ENV, KelvinVoigt(K_ENV, 0.0),
                            friction=Coulomb(mu=MU, v_reg=V_REG))
        setup = SimulationSetup(plant=Plant(robot, [wall]), controller=SCHEMES["ParallelForcePosition"](robot),
                                reference=ref(step), q0=Q0, qd0=qd0, duration=DURATION, control_rate_hz=1.0 / DT,
                                substeps=SUBSTEPS,
                                force_sensors=[ForceSensorSpec("ft", "tip", delay_samples=DELAY, cutoff_hz=CUTOFF)])
        runs.append(simulate(setup))
    for res in runs:  # closed contact, sliding on the Coulomb branch throughout
        h = res["h_true_wall"][:, :3]
        assert np.min(h @ n) > 0.9 * F0
        np.testing.assert_allclose(h @ t, MU * (h @ n), rtol=1e-9)
    k0 = int(round(T_STEP / DT))
    df = (runs[1]["h_true_wall"][k0:, :3] - runs[0]["h_true_wall"][k0:, :3]) @ n
    time = np.arange(len(df)) * DT

    kappa, g = sliding_linearisation(Coulomb(mu=MU, v_reg=V_REG), F0, V)
    contact = SlidingContact(apparent_mass_in_plane(robot, Q0, n, t, "tip"), K_ENV, 0.0, kappa, g)
    coupled = coupled_force_loop_model(SCHEMES["ParallelForcePosition"](robot), contact, TIMING, normal=n, tangent=t)
    y = step_f * ct.step_response(coupled.normal.closed_loop, T=time).outputs.ravel()
    normal_only = force_loop_model(SCHEMES["ParallelForcePosition"](robot),
                                   ContactAxis(apparent_mass_along(robot, Q0, n, "tip"), K_ENV), TIMING, direction=n)
    y0 = step_f * ct.step_response(normal_only.closed_loop, T=time).outputs.ravel()
    peak = np.max(np.abs(y))
    err, err0 = np.max(np.abs(df - y)) / peak, np.max(np.abs(df - y0)) / peak
    assert err <= AGREEMENT
    assert err0 > AGREEMENT and err0 >= 5.0 * err  # as for impedance control: the coupling is real


def test_a_scheme_not_covered_is_named_with_the_reason():
    robot = chiaverini_2link()
    contact = SlidingContact(np.eye(2), 1e4)
    explicit = ExplicitForceControl(robot, "tip", normal=[1, 0, 0], K_f=0.5)
    with pytest.raises(ConfigError, match="ExplicitForceControl: .*nothing drives or holds the tangent"):
        coupled_force_loop_model(explicit, contact, normal=[1, 0, 0], tangent=[0, 1, 0])
    link = DisturbanceFeedbackForceControl(one_link(), "tip", normal=[0, 1, 0], K_p=1.0, K_i=1.0)
    with pytest.raises(ConfigError, match="DisturbanceFeedbackForceControl: .*one-joint link"):
        coupled_force_loop_model(link, contact, normal=[1, 0, 0], tangent=[0, 1, 0])
    with pytest.raises(ConfigError, match="controller: no coupled .* for object; covered: .*PDGravity"):
        coupled_force_loop_model(object(), contact, normal=[1, 0, 0], tangent=[0, 1, 0])
    hybrid = HybridControl(robot, "tip", M_d=1.0, K_p=100.0, K_v=20.0, K_ih=1.0, selection=(1, 0, 1),
                           switch_time=0.0)
    with pytest.raises(ConfigError, match="normal: .* not a force-controlled axis"):
        coupled_force_loop_model(hybrid, contact, normal=[1, 0, 0], tangent=[0, 1, 0])
    with pytest.raises(ConfigError, match="robot_damping_N_s_per_m"):
        SlidingContact(np.eye(2), 1e4, robot_damping_N_s_per_m=-np.eye(2))


def one_link():
    from forcecontrol.robots.builtin import ohkami_testbed

    return ohkami_testbed()


# -- the schemes without u = Λ a + f_m: the structure (U) --------------------------------------------
def test_every_scheme_force_loops_covers_is_modelled_or_refused_by_name():
    """coupled_schemes() with the refused ones (named with their reason above) and the active
    observer loop is force_loops' list."""
    refused = {"ExplicitForceControl", "DisturbanceFeedbackForceControl", "ActiveObserver", "StateFeedbackLoop"}
    assert set(coupled_schemes()) | refused == set(supported_schemes())
    assert not set(coupled_schemes()) & refused


def damped_arm():
    """chiaverini_2link with joint viscous damping 0.5 N m s/rad: the robot's own damping D_nt
    in the loop of the laws that do not compensate it."""
    l, m = 0.5, 1.0
    return PlanarArm([l, l], [m, m], com=[l / 2, l / 2], inertias=[m * l * l / 12] * 2, joint_damping=[0.5, 0.5])


def plane_matrices(robot, n, t, K_joint=None):
    """(Λ_nt, D_nt, K_x) computed here from J_nt = P J_p (square on the planar arm):
    Λ = J_nt⁻ᵀ M J_nt⁻¹, D = J_nt⁻ᵀ F J_nt⁻¹, K_x = J_nt⁻ᵀ K J_nt⁻¹."""
    st = robot.state(Q0, np.zeros(2), ("tip",))
    Jnt = np.vstack([n, t]) @ st.frames["tip"].J[:3]
    Ji = np.linalg.inv(Jnt)
    lam = Ji.T @ st.M @ Ji
    D = Ji.T @ np.diag(robot.joint_damping) @ Ji
    K = None if K_joint is None else Ji.T @ (K_joint * np.eye(2)) @ Ji
    return lam, D, K


N_CF, T_CF = np.array([0.6, 0.8, 0.0]), np.array([0.8, -0.6, 0.0])
K_CF, C_CF, KAPPA_CF, G_CF = 2e4, 30.0, 0.5, 40.0
S_CF = 1j * np.logspace(0, 3, 7)


def contact_matrix(s):
    """f = F(s) [x_n; x_t]: f_n = (k + c s) x_n, f_t = κ f_n + g s x_t."""
    kn = K_CF + C_CF * s
    return np.array([[kn, 0.0], [KAPPA_CF * kn, G_CF * s]])


def frequency_response(sys, s):
    """(len(s), outputs, inputs) of ``sys`` at the points s."""
    return np.array([sys(si) for si in s])


def closed_form_setup():
    robot = damped_arm()
    lam, D, _ = plane_matrices(robot, N_CF, T_CF)
    np.testing.assert_allclose(apparent_mass_in_plane(robot, Q0, N_CF, T_CF, "tip"), lam, rtol=1e-10)
    np.testing.assert_allclose(robot_damping_in_plane(robot, Q0, N_CF, T_CF, "tip"), D, rtol=1e-10)
    assert abs(D[0, 1]) > 0.05 * D[0, 0]  # the robot's damping couples the axes here
    return robot, lam, D, SlidingContact(lam, K_CF, C_CF, KAPPA_CF, G_CF, D)


def test_compliance_in_the_plane_is_its_matrix_closed_form():
    """PD + gravity / compliance control (S&V 2000, eqs 24-35), continuous time, in (n, t):
    the robot's own Λ_nt and damping D_nt and the joint damping K_D seen as J_nt⁻ᵀ K_D J_nt⁻¹
    (its off-diagonal coupling the axes) stay in the loop:
    (Λ s² + (K_Dx + D) s + K_P + F(s)) x = K_P x_d, f = F(s) x."""
    robot, lam, D, contact = closed_form_setup()
    K_P, K_Dj = 800.0, 3.0
    _, _, K_Dx = plane_matrices(robot, N_CF, T_CF, K_Dj)
    for cls in (PDGravity, ComplianceControl):
        model = coupled_force_loop_model(cls(robot, "tip", K_Pp=K_P, K_D=K_Dj), contact, LoopTiming(), normal=N_CF,
                                         tangent=T_CF, q=Q0)
        for s, H in zip(S_CF, frequency_response(model.plane, S_CF)):
            X = np.linalg.solve(lam * s**2 + (K_Dx + D) * s + K_P * np.eye(2) + contact_matrix(s), K_P * np.eye(2))
            np.testing.assert_allclose(H[2:4], X, rtol=1e-8, atol=1e-12)
            np.testing.assert_allclose(H[0:2], contact_matrix(s) @ X, rtol=1e-8, atol=1e-9)


def test_impedance_without_force_in_the_plane_is_its_matrix_closed_form():
    """ImpedanceWithoutForce (S&V 2000, eqs 37-40), continuous: u = Λ a + D v cancels the
    robot's damping and leaves eq. 38 with the coupled apparent mass,
    (s² + K_D s + K_P) x = K_P x_d − Λ⁻¹ F(s) x."""
    robot, lam, D, contact = closed_form_setup()
    K_P, K_D = 400.0, 40.0
    model = coupled_force_loop_model(ImpedanceWithoutForce(robot, "tip", K_Pp=K_P, K_Dp=K_D), contact, LoopTiming(),
                                     normal=N_CF, tangent=T_CF, q=Q0)
    W = np.linalg.inv(lam)
    for s, H in zip(S_CF, frequency_response(model.plane, S_CF)):
        X = np.linalg.solve((s**2 + K_D * s + K_P) * np.eye(2) + W @ contact_matrix(s), K_P * np.eye(2))
        np.testing.assert_allclose(H[2:4], X, rtol=1e-8, atol=1e-14)


def test_admittance_in_the_plane_is_its_matrix_closed_form():
    """AdmittanceControl, position servo, continuous time: the closed-loop inverse kinematics
    gives x_r = p_c, so u = (K_Px + s K_Dx)(p_c − x) with the joint gains seen in (n, t), the
    compliant frame per axis (eq. 49, x_d's derivatives held as in force_loops)
    p_c = (M_p s² + D_p s + K_p)⁻¹ (K_p x_d − f_m), and Λ s² x + D s x = u − f; here with the
    force sensor's filter, f_m = f/(1 + s/ω_c)."""
    robot, lam, D, contact = closed_form_setup()
    M_p, K_p, D_p, K_Pj, K_Dj = 2.0, 2000.0, 90.0, 1000.0, 20.0
    _, _, K_Px = plane_matrices(robot, N_CF, T_CF, K_Pj)
    _, _, K_Dx = plane_matrices(robot, N_CF, T_CF, K_Dj)
    ctrl = AdmittanceControl(robot, "tip", M_p=M_p, D_p=D_p, K_p=K_p, K_ik=50.0, K_Pj=K_Pj, K_Dj=K_Dj)
    model = coupled_force_loop_model(ctrl, contact, LoopTiming(filter_cutoff_hz=CUTOFF), normal=N_CF, tangent=T_CF,
                                     q=Q0)
    for s, H in zip(S_CF, frequency_response(model.plane, S_CF)):
        servo = K_Px + s * K_Dx
        frame = 1.0 / (M_p * s**2 + D_p * s + K_p)
        sensor = 1.0 / (1.0 + s / (2 * np.pi * CUTOFF))
        A = lam * s**2 + D * s + servo + (np.eye(2) + servo * frame * sensor) @ contact_matrix(s)
        np.testing.assert_allclose(H[2:4], np.linalg.solve(A, servo * frame * K_p), rtol=1e-7, atol=1e-12)


def test_static_force_regulation_in_the_plane_is_its_matrix_closed_form():
    """ForceRegulation, static compensation (S&V 2000, eqs 60, 64 with 24), continuous time,
    f_m = f: u = K_Fp e + K_Ip/s e − K_Pp x + f_d − K_Dx s x with e = f_d − f, so
    (Λ s² + (K_Dx + D) s + K_Pp + (1 + K_Fp + K_Ip/s) F(s)) x = (1 + K_Fp + K_Ip/s) f_d."""
    robot, lam, D, contact = closed_form_setup()
    K_Pp, K_Fp, K_Ip, K_Dj = 500.0, 0.2, 80.0, 3.0
    _, _, K_Dx = plane_matrices(robot, N_CF, T_CF, K_Dj)
    ctrl = ForceRegulation(robot, "tip", K_Pp=K_Pp, K_Fp=K_Fp, K_Ip=K_Ip, K_D=K_Dj)
    model = coupled_force_loop_model(ctrl, contact, LoopTiming(), normal=N_CF, tangent=T_CF, q=Q0)
    for s, H in zip(S_CF, frequency_response(model.plane, S_CF)):
        pi = 1.0 + K_Fp + K_Ip / s
        X = np.linalg.solve(lam * s**2 + (K_Dx + D) * s + K_Pp * np.eye(2) + pi * contact_matrix(s), pi * np.eye(2))
        np.testing.assert_allclose(H[2:4], X, rtol=1e-7, atol=1e-14)


def hybrid_position_tangent(robot, n, t):
    R_t = np.column_stack([n, t, np.cross(n, t)])
    return HybridControl(robot, "tip", M_d=2.0, K_p=400.0, K_v=60.0, K_fh=0.5, K_ih=5.0, K_vh=30.0,
                         selection=(0, 1, 1), task_frame=R_t, switch_time=0.0)


def test_hybrid_with_a_position_tangent_is_decoupled_along_n_with_an_ideal_sensor():
    """HybridControl, n force- and t position-controlled, continuous, f_m = f: its eq. 9 with
    the compensation (I − S) M_d Λ⁻¹ f_m gives v̇ = M_d⁻¹ u − S Λ⁻¹ f. The normal row is the
    force subspace's scalar loop, M_d s² x_n + K_vh s x_n = (K_fh + K_ih/s)(f_d − f_n), whatever
    Λ; the tangent (M_d s² + K_v s + K_p) x_t = −M_d [Λ⁻¹]_t· f."""
    robot, lam, D, contact = closed_form_setup()
    M_d, K_p, K_v, K_fh, K_ih, K_vh = 2.0, 400.0, 60.0, 0.5, 5.0, 30.0
    model = coupled_force_loop_model(hybrid_position_tangent(robot, N_CF, T_CF), contact, LoopTiming(), normal=N_CF,
                                     tangent=T_CF, q=Q0)
    assert model.plane.input_labels == ["f_d,n", "x_d,t"]
    W = np.linalg.inv(lam)
    for s, H in zip(S_CF, frequency_response(model.plane, S_CF)):
        kn = K_CF + C_CF * s
        pi = K_fh + K_ih / s
        T_n = pi * kn / (M_d * s**2 + K_vh * s + pi * kn)
        # f_t = κ f_n + g s x_t: (M_d s² + K_v s + K_p + M_d W_tt g s) x_t = −M_d (W_tn + κ W_tt) f_n
        x_t = -M_d * (W[1, 0] + KAPPA_CF * W[1, 1]) * T_n / (M_d * s**2 + K_v * s + K_p + M_d * W[1, 1] * G_CF * s)
        np.testing.assert_allclose(H[0, 0], T_n, rtol=1e-8)
        np.testing.assert_allclose(H[3, 0], x_t, rtol=1e-8)
        np.testing.assert_allclose(H[0, 1], 0.0, atol=1e-9 * abs(T_n))  # x_d,t does not reach f_n


@pytest.mark.parametrize("scheme", ["ImpedanceWithoutForce", "HybridControl (position tangent)"])
def test_eq_C_holds_for_the_schemes_whose_law_carries_the_apparent_mass(scheme):
    """Eq. C where it applies beyond u = Λ a + f_m: ImpedanceWithoutForce (u = Λ a + D v, so
    v̇ = a − Λ⁻¹ f and f_t = κ f_n at g = 0) and HybridControl with a position tangent (normal
    row v̇_n = u_c,n/M_d + [Λ⁻¹]_n· (f_m − f)): the coupled f_n/r_n is the scalar loop with
    Λ_eff, in discrete time with the delayed, filtered sensor, and not the normal-only one."""
    robot = chiaverini_2link()
    n, t = N_CF, T_CF
    lam = apparent_mass_in_plane(robot, Q0, n, t, "tip")
    W = np.linalg.inv(lam)
    contact = SlidingContact(lam, K_ENV, 50.0, MU, 0.0)
    lam_eff = 1.0 / (W[0, 0] + MU * W[0, 1])

    def make():
        if scheme == "ImpedanceWithoutForce":
            return ImpedanceWithoutForce(robot, "tip", K_Pp=400.0, K_Dp=40.0)
        return hybrid_position_tangent(robot, n, t)

    coupled = coupled_force_loop_model(make(), contact, TIMING, normal=n, tangent=t)
    scalar = force_loop_model(make(), ContactAxis(lam_eff, K_ENV, 50.0), TIMING, direction=n)
    plain = force_loop_model(make(), ContactAxis(1.0 / W[0, 0], K_ENV, 50.0), TIMING, direction=n)
    z = np.exp(1j * np.logspace(-1, np.log10(np.pi * 0.99), 9))
    got, want = frequency_response(coupled.normal.closed_loop, z).ravel(), frequency_response(scalar.closed_loop, z).ravel()
    np.testing.assert_allclose(got, want, rtol=1e-7)
    gap = np.max(np.abs(got - frequency_response(plain.closed_loop, z).ravel()))
    assert gap > 0.05 * np.max(np.abs(want))


# -- the new schemes on the slide ------------------------------------------------------------------
class Slide:
    """The slide of the impedance check on the damped arm (its joint damping 0.5 N m s/rad makes
    D_nt couple the axes for the laws that leave it in the loop), on the plane where
    [Λ⁻¹]_nt/[Λ⁻¹]_nn is largest: the geometry every scheme's reference is built from."""

    def __init__(self, preload: float = F0):
        self.robot = damped_arm()
        self.n, self.t = most_coupled_plane(self.robot, Q0)
        st = self.robot.state(Q0, np.zeros(2), ("tip",))
        fs = st.frames["tip"]
        self.p0, self.Jp = fs.p, fs.J[:3]
        self.qd0 = np.linalg.solve(fs.J[:2], (V * self.t)[:2])
        self.F = preload
        self.f0 = preload * self.n + MU * preload * self.t  # the force the robot exerts while sliding
        self.Pinv = np.linalg.pinv(self.Jp)
        self.W = self.Jp @ np.linalg.solve(st.M, self.Jp.T)  # Λ⁻¹ in W
        self.D = self.cartesian(self.robot.joint_damping)

    def cartesian(self, K_joint) -> np.ndarray:
        """A joint gain seen in W's translation, J_p⁺ᵀ K J_p⁺."""
        return self.Pinv.T @ np.diag(np.broadcast_to(K_joint, (2,))) @ self.Pinv

    def response(self, make, reference, t_step: float, duration: float) -> tuple[np.ndarray, np.ndarray]:
        """The true normal force's response to the step (the difference of the runs with and
        without it) from t_step on, and its time [s]; checks the contact closed and sliding on
        the Coulomb branch from the step on (where the linearisation must hold)."""
        runs = []
        for on in (False, True):
            wall = PlaneContact("wall", "tip", self.n, self.p0 - self.n * self.F / K_ENV, KelvinVoigt(K_ENV, 0.0),
                                friction=Coulomb(mu=MU, v_reg=V_REG))
            setup = SimulationSetup(plant=Plant(self.robot, [wall]), controller=make(self), reference=reference(self, on),
                                    q0=Q0, qd0=self.qd0, duration=duration, control_rate_hz=1.0 / DT, substeps=SUBSTEPS,
                                    force_sensors=[ForceSensorSpec("ft", "tip", delay_samples=DELAY, cutoff_hz=CUTOFF)])
            runs.append(simulate(setup))
        k0 = int(round(t_step / DT))
        for res in runs:
            h = res["h_true_wall"][k0:, :3]
            assert np.min(h @ self.n) > 0.3 * self.F
            np.testing.assert_allclose(h @ self.t, MU * (h @ self.n), rtol=1e-9)
        df = (runs[1]["h_true_wall"][k0:, :3] - runs[0]["h_true_wall"][k0:, :3]) @ self.n
        return df, np.arange(len(df)) * DT

    def models(self, make):
        """(coupled, normal-only) models of the scheme at q0."""
        kappa, g = sliding_linearisation(Coulomb(mu=MU, v_reg=V_REG), self.F, V)
        contact = SlidingContact(apparent_mass_in_plane(self.robot, Q0, self.n, self.t, "tip"), K_ENV, 0.0, kappa, g,
                                 robot_damping_in_plane(self.robot, Q0, self.n, self.t, "tip"))
        coupled = coupled_force_loop_model(make(self), contact, TIMING, normal=self.n, tangent=self.t, q=Q0)
        axis = ContactAxis(apparent_mass_along(self.robot, Q0, self.n, "tip"), K_ENV, 0.0,
                           robot_damping_along(self.robot, Q0, self.n, "tip"))
        return coupled, force_loop_model(make(self), axis, TIMING, direction=self.n, q=Q0)


def stepped(on: bool, time: float, t_step: float, size: float) -> float:
    return size if on and time >= t_step - 1e-12 else 0.0


X_STEP, F_STEP = 1e-4, 0.1  # 0.1 mm of x_d,n or 0.1 N of f_d,n
ADM = dict(M_p=2.0, K_p=2000.0, damping_ratio_p=1.0, K_Pj=1000.0, K_Dj=20.0)  # GM ≈ 3.5 on this contact (the coupled model)


def pd_reference(sl, on):
    # at rest K_P (p_d − p) = f + (K_Dx + D) v (eq. 24 with the joint dampings seen in W)
    off = (sl.f0 + (sl.cartesian(3.0) + sl.D) @ (V * sl.t)) / 800.0
    return lambda time: Reference(p_d=sl.p0 + sl.t * V * time + off + sl.n * stepped(on, time, 0.01, X_STEP),
                                  v_d=V * sl.t)


def iwf_reference(sl, on):
    off = sl.W @ sl.f0 / 400.0  # at rest K_P (p_d − p) = Λ⁻¹ f (eq. 38)
    return lambda time: Reference(p_d=sl.p0 + sl.t * V * time + off + sl.n * stepped(on, time, 0.01, X_STEP),
                                  v_d=V * sl.t)


def admittance_velocity_reference(sl, on):
    # K_Dx K_ik (p_c − x) = f + D v (velocity servo), p_d − p_c = K_p⁻¹ f (eq. 49)
    K = 20.0 * sl.cartesian(20.0)[:2, :2]
    off = sl.f0 / 2000.0 + np.append(np.linalg.solve(K, (sl.f0 + sl.D @ (V * sl.t))[:2]), 0.0)
    return lambda time: Reference(p_d=sl.p0 + sl.t * V * time + off + sl.n * stepped(on, time, 0.06, X_STEP),
                                  v_d=V * sl.t)


def admittance_position_reference(sl, on):
    """The position servo's q_r starts at q and the compliant frame at d: d moves from the
    servo's rest point by the frame's own critically damped response to f (so c stays there)."""
    w = np.sqrt(2000.0 / 2.0)
    servo = sl.Jp @ np.linalg.solve(1000.0 * np.eye(2), sl.Jp.T @ sl.f0 + sl.robot.joint_damping * sl.qd0)

    def r(time):
        e = np.exp(-w * time)
        c, cd, cdd = 1.0 - (1.0 + w * time) * e, w * w * time * e, w * w * (1.0 - w * time) * e
        return Reference(p_d=sl.p0 + sl.t * V * time + servo + c * sl.f0 / 2000.0 + sl.n * stepped(on, time, 0.06, X_STEP),
                         v_d=V * sl.t + cd * sl.f0 / 2000.0, a_d=cdd * sl.f0 / 2000.0)
    return r


def hybrid_reference(sl, on):
    # the tangent's position lag M_d [Λ⁻¹ f]_t / K_p (v̇ = M_d⁻¹ u − S Λ⁻¹ f at rest)
    off = sl.t * 2.0 * (sl.t @ sl.W @ sl.f0) / 400.0
    return lambda time: Reference(p_d=sl.p0 + sl.t * V * time + off, v_d=V * sl.t,
                                  h_d=np.concatenate([sl.n * (sl.F + stepped(on, time, 0.01, F_STEP)), np.zeros(3)]))


#: scheme → (controller, reference, step size, t_step [s], duration [s], preload [N])
SLIDES = {
    "PDGravity": (lambda sl: PDGravity(sl.robot, "tip", K_Pp=800.0, K_D=3.0), pd_reference, X_STEP, 0.01, 0.15, F0),
    # at 2 N (module docstring: the preload's configuration term; 5 % at 10 N)
    "ImpedanceWithoutForce": (lambda sl: ImpedanceWithoutForce(sl.robot, "tip", K_Pp=400.0, K_Dp=40.0), iwf_reference,
                              X_STEP, 0.01, 0.15, 2.0),
    "AdmittanceControl (velocity servo)": (lambda sl: AdmittanceControl(sl.robot, "tip", servo="velocity", K_ik=20.0,
                                                                        **ADM),
                                           admittance_velocity_reference, X_STEP, 0.06, 0.2, F0),
    "AdmittanceControl (position servo)": (lambda sl: AdmittanceControl(sl.robot, "tip", K_ik=200.0, **ADM),
                                           admittance_position_reference, X_STEP, 0.06, 0.2, F0),
    "HybridControl (position tangent)": (lambda sl: hybrid_position_tangent(sl.robot, sl.n, sl.t), hybrid_reference,
                                         F_STEP, 0.01, 0.15, F0),
}


@pytest.mark.parametrize("scheme", list(SLIDES))
def test_each_new_schemes_slide_is_the_coupled_models_and_not_the_normal_only_ones(scheme):
    """The slide of the impedance check (5 cm/s on a Coulomb wall, μ = 0.5, 2e4 N/m, 2-period
    delay, 100 Hz filter, 1 kHz) on the damped arm, each scheme's reference set at its rest
    point while sliding; the response of f_n to a step of x_d,n (0.1 mm) or f_d,n (0.1 N).
    Same tolerance as the impedance check, 2 % of the peak. Measured when the test was
    written (coupled, normal-only): PDGravity 0.80 %, 42 %; ImpedanceWithoutForce at 2 N
    0.62 %, 53 %; admittance, velocity servo 0.72 %, 19 %; position servo 0.72 %, 20 %; hybrid
    with a position tangent 0.89 %, 14 %."""
    make, reference, size, t_step, duration, preload = SLIDES[scheme]
    sl = Slide(preload)
    df, time = sl.response(make, reference, t_step, duration)
    coupled, normal_only = sl.models(make)
    y = size * ct.step_response(coupled.normal.closed_loop, T=time).outputs.ravel()
    y0 = size * ct.step_response(normal_only.closed_loop, T=time).outputs.ravel()
    peak = np.max(np.abs(y))
    err, err0 = np.max(np.abs(df - y)) / peak, np.max(np.abs(df - y0)) / peak
    assert err <= AGREEMENT
    assert err0 > AGREEMENT and err0 >= 5.0 * err  # the coupling is real
    assert coupled.normal.margins().stable


def test_a_law_of_another_form_is_refused():
    """_axis_law refuses a law not affine in its parameters: an output quadratic in the
    apparent mass, and state dynamics that depend on it however weakly (its signals would
    be wrong)."""
    from forcecontrol.analysis import coupled_loops as cl
    from forcecontrol.analysis.force_loops import _Law

    contact = cl.SlidingContact(np.eye(2) * 2.0, 1e4)
    e6 = np.array([1.0, 0.0, 0.0, 0.0, 0.0, 0.0])

    def quadratic(controller, e, axis, dt, q):
        lam = axis.apparent_mass_kg
        return _Law(ct.ss(np.zeros((0, 0)), np.zeros((0, 4)), np.zeros((1, 0)), [[lam ** 2, 0.0, 0.0, 0.0]]),
                    "x_d [m]", False, "quadratic")

    def weak_state(controller, e, axis, dt, q):
        lam = axis.apparent_mass_kg
        return _Law(ct.ss([[-1.0 - 1e-9 * lam]], [[1.0, 0.0, 0.0, 0.0]], [[lam]], [[0.0, 0.0, 0.0, 0.0]]),
                    "x_d [m]", False, "weak state")

    def affine(controller, e, axis, dt, q):  # the accepted form: λ only in the output
        lam = axis.apparent_mass_kg
        return _Law(ct.ss([[-1.0]], [[1.0, 0.0, 0.0, 0.0]], [[lam]], [[0.0, 0.0, 0.0, 0.0]]), "x_d [m]", False, "affine")

    for builder in (quadratic, weak_state):
        with pytest.raises(ConfigError, match="is not affine"):
            cl._axis_law(builder, None, e6, "normal", contact, None, None)
    assert cl._axis_law(affine, None, e6, "normal", contact, None, None).parameters
