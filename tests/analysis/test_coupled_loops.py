"""The coupled (n, t) loop on a sliding contact (analysis.coupled_loops) of impedance control:
against the simulator (a 2-link arm sliding along a Coulomb wall), against the decoupled
impedance of eq. 44 in the limit of an ideal sensor, against its scalar equivalent (the
effective normal mass, eq. C), and against the friction law it linearises; of the other
schemes with u = Λ a + f_m: eq. C for each, and parallel control against the simulator on
the same slide.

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
    sliding_linearisation,
)
from forcecontrol.analysis.force_loops import ContactAxis, LoopTiming, apparent_mass_along, force_loop_model
from forcecontrol.control import (
    DecoupledParallelControl,
    ForceRegulation,
    HybridControl,
    ImpedanceControl,
    InnerLoopImpedance,
    ParallelForcePosition,
    PDGravity,
    Reference,
)
from forcecontrol.environments import KelvinVoigt, PlaneContact
from forcecontrol.environments.friction import Coulomb
from forcecontrol.errors import ConfigError
from forcecontrol.robots.builtin import chiaverini_2link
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


def test_a_scheme_not_covered_is_named_with_the_covered_ones():
    robot = chiaverini_2link()
    contact = SlidingContact(np.eye(2), 1e4)
    with pytest.raises(ConfigError, match="PDGravity.*covered: .*ParallelForcePosition"):
        coupled_force_loop_model(PDGravity(robot, "tip", K_Pp=100.0, K_D=5.0), contact, normal=[1, 0, 0],
                                 tangent=[0, 1, 0])
    static = ForceRegulation(robot, "tip", K_Pp=2000.0, K_Fp=0.0, K_Ip=10.0, K_D=10.0)
    with pytest.raises(ConfigError, match="ForceRegulation .* does not command u = Λ a \\+ f_m"):
        coupled_force_loop_model(static, contact, normal=[1, 0, 0], tangent=[0, 1, 0])
    hybrid = HybridControl(robot, "tip", M_d=1.0, K_p=100.0, K_v=20.0, K_ih=1.0, selection=(0, 1, 1),
                          switch_time=0.0)
    with pytest.raises(ConfigError, match="tangent: .* not a force-controlled axis"):
        coupled_force_loop_model(hybrid, contact, normal=[1, 0, 0], tangent=[0, 1, 0])
