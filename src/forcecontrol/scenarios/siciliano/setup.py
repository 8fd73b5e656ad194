"""The set-ups (fields and build) of the scenarios of Siciliano & Villani 2000, "Robot force control": each steady-state equation
and each qualitative result of the catalogue, on the Panda (and the PUMA 560 where a square
Jacobian is needed), checked on the simulated closed loop.

The paper reports no numbers for these tasks; every number below is chosen here, and the
claims follow from the paper's equations, not from tuning: each threshold states where it
comes from.
"""

from __future__ import annotations

from dataclasses import dataclass, field, replace
from functools import cached_property
from typing import Any

import numpy as np

from ..._validation import as_vector, gain_matrix, positive, unit_vector
from ...control import (
    ComplianceControl,
    Controller,
    ForceRegulation,
    ImpedanceControl,
    ImpedanceWithoutForce,
    InnerLoopImpedance,
    ParallelForcePosition,
)
from ...environments import Contact, Coulomb, KelvinVoigt, LinearElasticContact, PlaneContact
from ...errors import ConfigError
from ...profiles import Quintic
from ...robots import panda, puma560
from ...robots.ik import solve_pose
from ...sim.trajectories import Term
from ...sim import (
    ForceSensorSpec,
    Plant,
    ReferenceGenerator,
    ReferencePlan,
    SimulationSetup,
)
from ...spatial import (
    axis_angle_to_matrix,
    matrix_to_euler,
)
from ..base import Scenario, SimSettings

SOURCE = "Siciliano & Villani 2000"
TCP = "panda_hand_tcp"


def _unit(v) -> np.ndarray:
    v = np.asarray(v, dtype=float)
    return v / np.linalg.norm(v)


def _own_force_loop(scenario: Scenario) -> dict:
    """The linear force loop of ``scenario``'s own run, named by its controller:
    :func:`~forcecontrol.analysis.force_loops.setup_force_loop_model` of the set-up (Λ_n along
    the contact normal at q0, the contact's stiffness and damping, the control period; an
    exact model)."""
    from ...analysis.force_loops import setup_force_loop_model

    setup = scenario.build()
    model = setup_force_loop_model(setup)
    return {f"{setup.controller.name} force loop along the contact normal (Λ_n at q0), "
            f"{model.description.rsplit('; ', 1)[-1]}": model.open_loop}


def _home():
    """The Panda, its home configuration and the tool's pose there."""
    robot = panda()
    fs = robot.frame_state(robot.q_home, np.zeros(7), TCP)
    return robot, robot.q_home, fs.p.copy(), fs.R.copy()


def _setup(sc: Scenario, robot, q0, contacts, controller, plan: ReferencePlan, primary: dict | None = None,
           frame: str = TCP) -> SimulationSetup:
    return SimulationSetup(
        plant=Plant(robot, contacts),
        controller=controller,
        reference=ReferenceGenerator(plan),
        q0=q0,
        duration=sc.sim.duration,
        control_rate_hz=sc.sim.control_rate_hz,
        integrator=sc.sim.integrator,
        substeps=sc.sim.substeps,
        force_sensors=[ForceSensorSpec("ft", frame)],
        seed=sc.seed,
        log_frames=(frame,),
        metadata={"primary": primary} if primary else {},
    )


def _static_integral_gain(name: str, K_P: float, k: float, r: float, T_F: float = 0.0) -> float:
    """The static law's integral force gain K_I = r K_P (K_P + k) / (K_P k) (eq. 64 with the
    force loop at the rate r [1/s] through K_P in series with the environment's k), K_P held
    by the field ``name``: a ConfigError naming it unless K_P is positive and K_I (and the
    proportional gain T_F K_I, T_F [s]) finite (K_P = 1e300 overflows)."""
    K_P = positive(K_P, name)
    K_I = r * K_P * (K_P + k) / (K_P * k)
    if not (np.isfinite(K_I) and np.isfinite(T_F * K_I)):
        raise ConfigError(f"{name}: expected a stiffness for which the static force loop's integral gain "
                          f"rate K_P (K_P + k) / (K_P k) is finite (rate = {r:g} 1/s, k = {k:g}), got {K_P!r}")
    return K_I


def _finite(obj, *names: str) -> None:
    """Each field of ``names`` must be a finite number (a nan angle or offset would surface
    later, named after a derived quantity such as the reference)."""
    for name in names:
        v = getattr(obj, name)
        if isinstance(v, bool) or not isinstance(v, (int, float)) or not np.isfinite(v):
            raise ConfigError(f"{name}: expected a finite number, got {v!r}")


# ---------------------------------------------------------------------------------------
@dataclass(frozen=True)
class ComplianceSetup(Scenario):
    """Compliance control (PD + gravity, eqs 24-27, Euler ZYX) on the Panda against an
    elastic environment of rank-1 translational and rotational stiffness. At rest the law is
    the generalised spring of eq. 34 in series with the environment's: the rest point is
    predicted from both stiffnesses, with Tᵀ(φ_e) for the rotation (eqs 35, 36). The
    companion starts with the tool pitched by ``pitch_rad``: the same twist against the same
    environment meets another Tᵀ(φ_e), so the rotational compliance differs."""

    sim: SimSettings = field(default_factory=lambda: SimSettings(duration=3.0))
    K_Pp: Any = (800.0, 900.0, 1000.0)  # [N/m]
    K_Po: Any = (4.0, 5.0, 6.0)  # [N m/rad], on the ZYX angles (z, y, x)
    K_D: float = 5.0  # [N m s/rad] joint damping
    orientation: str = "ZYX"  # the orientation error of the law: "ZYX" (eq. 27) or "quaternion" (eq. 28)
    surface_normal: tuple = (0.3, 0.0, -1.0)  # the environment pushes only along it (rank K = 1)
    surface_stiffness: float = 5000.0  # [N/m]
    twist_axis: tuple = (0.0, 0.0, 1.0)  # rotational stiffness only about it (rank K_o = 1), in W
    twist_stiffness: float = 20.0  # [N m/rad]
    push_m: float = 0.02  # desired point beyond the rest point, along the normal
    twist_rad: float = 0.2  # desired rotation against the environment, about twist_axis
    pitch_rad: float = 0.0  # the tool's start orientation turned by this about the base y axis
    companion_pitch_rad: float = 0.6  # the companion run's pitch (no companion when equal to pitch_rad)
    model_mass_scale: float = 1.0  # the controller's model has every link inertia times this

    def __post_init__(self) -> None:
        super().__post_init__()
        _finite(self, "push_m", "twist_rad", "pitch_rad", "companion_pitch_rad")
        if self.orientation not in ("ZYX", "quaternion"):
            raise ConfigError(f"orientation: expected 'ZYX' or 'quaternion', got {self.orientation!r}")
        unit_vector(self.surface_normal, "surface_normal")
        unit_vector(self.twist_axis, "twist_axis")
        gain_matrix(self.K_Pp, 3, "K_Pp")
        gain_matrix(self.K_Po, 3, "K_Po")
        for name in ("K_D", "surface_stiffness", "twist_stiffness", "model_mass_scale"):
            positive(getattr(self, name), name)

    def companions(self) -> dict[str, Scenario]:
        if self.companion_pitch_rad == self.pitch_rad:
            return {}
        return {"pitched": replace(self, pitch_rad=self.companion_pitch_rad, companion_pitch_rad=self.companion_pitch_rad)}

    @cached_property
    def _geometry(self):
        """(robot, q_start, p0, R_start, R_d): the start pose (home, pitched) and the desired
        orientation (the start turned by twist_rad about twist_axis)."""
        robot, q0, p0, R0 = _home()
        R_start = axis_angle_to_matrix([0.0, 1.0, 0.0], self.pitch_rad) @ R0
        q_start = solve_pose(robot, q0, TCP, p0, R_start) if self.pitch_rad else q0
        R_d = axis_angle_to_matrix(_unit(self.twist_axis), self.twist_rad) @ R_start
        return robot, q_start, p0, R_start, R_d

    def build(self) -> SimulationSetup:
        robot, q_start, p0, R_start, R_d = self._geometry
        n, a = _unit(self.surface_normal), _unit(self.twist_axis)
        env = LinearElasticContact(
            "environment", TCP, K=self.surface_stiffness * np.outer(n, n), x_o=p0,
            K_o=self.twist_stiffness * np.outer(a, a), R_o=R_start,
        )
        ctrl = ComplianceControl(panda().scaled_inertia(self.model_mass_scale), TCP, K_Pp=self.K_Pp, K_Po=self.K_Po,
                                 K_D=self.K_D, orientation=self.orientation)
        plan = ReferencePlan(position_origin=tuple(p0 + self.push_m * n), R0=tuple(map(tuple, R_d)))
        return _setup(self, robot, q_start, [env], ctrl, plan,
                      {"contact": "environment", "normal": n.tolist(), "frame": TCP, "t_step": 0.0})


# ---------------------------------------------------------------------------------------
@dataclass(frozen=True)
class ImpedanceSetup(Scenario):
    """Impedance control on the PUMA 560 (square Jacobian) against an elastic environment,
    anisotropic in translation and rotation.

    With force measurement (eqs 41-45, Euler ZYX on the rotation) the error follows the
    linear, decoupled impedance ``K_M ë + K_D ė + K_P e = f`` (eq. 44) and
    ``K_Mo φ̈_de + K_Do φ̇_de + K_Po φ_de = Tᵀ(φ_e) μ`` (eq. 45) on every axis. Without force
    measurement (eqs 37-40, the companion run: inverse dynamics with K_M⁻¹K_D, K_M⁻¹K_P) the
    apparent mass ``J⁻ᵀ B J⁻¹`` (eq. 40) couples the axes: the response follows the coupled
    model ``Λ(q)(ẍ + K_M⁻¹K_D ẋ + K_M⁻¹K_P x) = f``, not the decoupled one with Λ's own
    diagonal masses. With an inner motion loop (eqs 49-51, the second companion) the compliant
    frame c integrates eq. 49 from the measured force and a stiff loop tracks it: p_d − p_e
    follows eq. 49. Eqs 46, 47: a model error acts as an acceleration disturbance d,
    weighted by K_P⁻¹ K_M in eq. 44; the stiff inner loop rejects it better (the last two
    companions, with the model's inertia × ``disturbance_mass_scale``).
    """

    sim: SimSettings = field(default_factory=lambda: SimSettings(duration=1.5))
    K_M: Any = (2.0, 2.0, 2.0)  # [kg]
    K_D: Any = (120.0, 140.0, 160.0)  # [N s/m]
    K_P: Any = (1000.0, 1500.0, 2000.0)  # [N/m]
    K_Mo: Any = (0.1, 0.1, 0.1)  # [kg m²], on the ZYX angles
    K_Do: Any = (6.0, 7.0, 8.0)  # [N m s/rad]
    K_Po: Any = (40.0, 50.0, 60.0)  # [N m/rad]
    stiffness: Any = (3000.0, 4000.0, 5000.0)  # [N/m] the environment (a scalar: isotropic)
    twist_stiffness: Any = (20.0, 30.0, 40.0)  # [N m/rad] the environment's rotational stiffness (a scalar: isotropic)
    displacement_m: tuple = (0.02, -0.015, -0.02)  # the desired point's step from the start
    rotation_rad: tuple = (0.1, -0.08, 0.06)  # the desired orientation's step, a rotation vector in W
    move_time_s: float = 0.3  # the desired pose's quintic from the start
    force_measurement: bool = True
    inner_loop: bool = False  # impedance with an inner motion loop (eqs 49-51, 56, 59) instead of eqs 41-45
    inner_stiffness: float = 2500.0  # [1/s²] the inner motion loop's K_Pp = K_Po (eqs 50, 59)
    inner_damping: float = 100.0  # [1/s] its K_Dp = K_Do
    model_mass_scale: float = 1.0  # the controller's model has every link inertia times this
    disturbance_mass_scale: float = 1.5  # the model error of the disturbance-rejection companions (eqs 46, 47)

    def __post_init__(self) -> None:
        super().__post_init__()
        positive(self.disturbance_mass_scale, "disturbance_mass_scale")
        positive(self.inner_stiffness, "inner_stiffness")
        positive(self.move_time_s, "move_time_s")
        positive(self.inner_damping, "inner_damping")
        as_vector(self.displacement_m, 3, "displacement_m")
        as_vector(self.rotation_rad, 3, "rotation_rad")
        for name in ("K_M", "K_D", "K_P", "K_Mo", "K_Do", "K_Po", "stiffness", "twist_stiffness"):
            gain_matrix(getattr(self, name), 3, name)
        positive(self.model_mass_scale, "model_mass_scale")

    def companions(self) -> dict[str, Scenario]:
        if not self.force_measurement or self.inner_loop:
            return {}
        wrong = replace(self, model_mass_scale=self.disturbance_mass_scale)
        return {"without force measurement": replace(self, force_measurement=False),
                "inner motion loop": replace(self, inner_loop=True),
                "model error": wrong,
                "model error, inner motion loop": replace(wrong, inner_loop=True)}

    def linear_models(self) -> dict:
        """The force loop of the impedance law along z: :func:`~forcecontrol.analysis.force_loops.setup_force_loop_model` of the run
        (Λ_n along the contact normal at q0, the contact's stiffness and damping, the control
        period; an exact model)."""
        return _own_force_loop(self)

    def build(self) -> SimulationSetup:
        robot = puma560()
        q0 = robot.q_home
        fs = robot.frame_state(q0, np.zeros(6), "ee")
        env = LinearElasticContact("environment", "ee", K=gain_matrix(self.stiffness, 3, "stiffness"), x_o=fs.p,
                                   K_o=gain_matrix(self.twist_stiffness, 3, "twist_stiffness"), R_o=fs.R)
        model = puma560().scaled_inertia(self.model_mass_scale)
        ctrl: Controller
        if self.inner_loop:  # the compliant frame of eq. 49 (translation) and eq. 56 (rotation), tracked by eqs 50, 59
            ctrl = InnerLoopImpedance(model, "ee", M_p=self.K_M, D_p=self.K_D, K_p=self.K_P, M_o=self.K_Mo, D_o=self.K_Do,
                                      K_o=self.K_Po, K_Pp=self.inner_stiffness, K_Dp=self.inner_damping,
                                      K_Po=self.inner_stiffness, K_Do=self.inner_damping)
        elif self.force_measurement:
            ctrl = ImpedanceControl(model, "ee", K_Mp=self.K_M, K_Dp=self.K_D, K_Pp=self.K_P, K_Mo=self.K_Mo,
                                    K_Do=self.K_Do, K_Po=self.K_Po, orientation="ZYX")
        else:  # eq. 38 with the same ẍ_de + K_M⁻¹ K_D ẋ_de + K_M⁻¹ K_P x_de
            K_M, K_Mo = gain_matrix(self.K_M, 3, "K_M"), gain_matrix(self.K_Mo, 3, "K_Mo")
            ctrl = ImpedanceWithoutForce(model, "ee", K_Pp=np.linalg.solve(K_M, gain_matrix(self.K_P, 3, "K_P")),
                                         K_Dp=np.linalg.solve(K_M, gain_matrix(self.K_D, 3, "K_D")),
                                         K_Po=np.linalg.solve(K_Mo, gain_matrix(self.K_Po, 3, "K_Po")),
                                         K_Do=np.linalg.solve(K_Mo, gain_matrix(self.K_Do, 3, "K_Do")), orientation="ZYX")
        # the desired pose moves from the start by displacement_m and rotation_rad along a quintic
        # (c starts at d = e, eq. 49 from rest)
        s = Quintic(1.0, self.move_time_s)
        plan = ReferencePlan(position_origin=tuple(fs.p), position_terms=((tuple(self.displacement_m), s),),
                             R0=tuple(map(tuple, fs.R)), orientation_terms=((tuple(self.rotation_rad), s),))
        return _setup(self, robot, q0, [env], ctrl, plan, frame="ee")


# ---------------------------------------------------------------------------------------
@dataclass(frozen=True)
class EulerVsQuaternionSetup(Scenario):
    """Rotational impedance with an inner motion loop (eqs 48-59) near a representation
    singularity of ZYZ Euler angles (the Panda's tool pointing almost straight down, ϑ ≈ π).

    The desired frame stays at the start; an isotropic rotational spring (the environment)
    rests turned by θ about a horizontal axis a that lies (nearly) in the null space of
    Tᵀ(φ_c), so it presses a moment about a. With the Euler impedance (eq. 52) that moment
    hardly enters the compliant frame's dynamics and builds up to the environment's k θ. With
    the quaternion impedance (eqs 56-58, the companion) c yields: K'_o = 2Eᵀ K_o in series
    with the environment. K_o is anisotropic with its principal axes turned by
    ``principal_offset_rad`` off a, where 2Eᵀ(η, ε) K_o ε differs from a plain 2 K_o ε.

    Run with ideal actuators (``sim.ideal_actuators``): the stiff inner motion loop the laws
    presume (K_P = 2500 1/s²) cannot run through the Panda's 1000 N m/s torque-rate limit;
    with it the quaternion run's commands escalate until the hard limit stops it (its effort
    limits alone it meets, clipped for a few steps at the start).
    """

    sim: SimSettings = field(default_factory=lambda: SimSettings(duration=3.0, ideal_actuators=True))
    orientation: str = "ZYZ"
    tilt_rad: float = 0.02  # distance of the start from the singularity ϑ = π
    environment_stiffness: float = 20.0  # [N m/rad], isotropic rotational spring at the start pose
    K_o: float = 2.0  # [N m/rad], the rotational impedance's stiffness about the moment's axis
    K_o_ratios: tuple = (1.0, 2.0, 3.0)  # principal stiffnesses K_o × these
    principal_offset_rad: float = 0.7  # the first principal axis turned by this off a (0: along a)
    command_rad: float = 0.4  # the environment's rest orientation, turned about the horizontal axis a
    # the compliant frame's impedance (eqs 49, 52, 56) and the inner motion loop (eqs 50, 59): the
    # paper gives no numbers; designed here. M_p, D_p, K_p: a stiff, overdamped translation
    # (ζ = D_p / (2 √(K_p M_p)) ≈ 1.6), which the claims do not measure; M_o, D_o: the rotation
    # near critical damping along the first principal axis (ζ = D_o / (2 √(K_o M_o)) ≈ 0.95 at
    # K_o = 2 N m/rad) and fast (√(K_o/M_o) ≈ 6 rad/s) against the 3 s run
    M_p: float = 2.0  # [kg]
    D_p: float = 200.0  # [N s/m]
    K_p: float = 2000.0  # [N/m]
    M_o: float = 0.05  # [kg m²]
    D_o: float = 0.6  # [N m s/rad]
    inner_stiffness: float = 2500.0  # [1/s²] the inner loop's K_Pp = K_Po: the stiff loop the laws presume (class docstring)
    inner_damping: float = 100.0  # [1/s] its K_Dp = K_Do (critical damping at 2500 1/s²)
    null_stiffness: float = 10.0  # [1/s²] the Panda's null-space posture (designed here: holds the redundant joint)
    null_damping: float = 5.0  # [1/s]

    def __post_init__(self) -> None:
        super().__post_init__()
        _finite(self, "principal_offset_rad")
        for name in ("M_p", "D_p", "K_p", "M_o", "D_o", "inner_stiffness", "inner_damping"):
            positive(getattr(self, name), name)
        positive(self.null_stiffness, "null_stiffness", allow_zero=True)
        positive(self.null_damping, "null_damping", allow_zero=True)
        if self.orientation not in ("quaternion", "ZYZ", "ZYX"):
            raise ConfigError(f"orientation: expected 'quaternion', 'ZYZ' or 'ZYX', got {self.orientation!r}")
        for name in ("tilt_rad", "environment_stiffness", "K_o", "command_rad"):
            positive(getattr(self, name), name)
        ratios = as_vector(self.K_o_ratios, 3, "K_o_ratios")
        if np.any(ratios <= 0):
            raise ConfigError(f"K_o_ratios: expected three positive ratios, got {ratios.tolist()}")

    def companions(self) -> dict[str, Scenario]:
        if self.orientation == "quaternion":
            return {}
        return {"quaternion": replace(self, orientation="quaternion")}

    @cached_property
    def _geometry(self):
        robot, q0, p0, R0 = _home()
        # start a little off the singularity: tilt the tool about the base x axis
        R_start = axis_angle_to_matrix([1.0, 0.0, 0.0], self.tilt_rad) @ R0
        phi = matrix_to_euler(R_start, "ZYZ")
        a = np.array([np.cos(phi[0]), np.sin(phi[0]), 0.0])  # the near-null direction of Tᵀ(φ)
        return robot, q0, p0, R_start, a

    def _K_o_c(self) -> np.ndarray:
        """The rotational stiffness in frame c: anisotropic, with its first principal axis
        ``principal_offset_rad`` off the moment's axis ^c a (c starts at d = R_start)."""
        _, _, _, R_start, a = self._geometry
        ca = R_start.T @ a
        w = np.cross(ca, [0.0, 0.0, 1.0] if abs(ca[2]) < 0.9 else [1.0, 0.0, 0.0])
        w /= np.linalg.norm(w)
        u1 = axis_angle_to_matrix(w, self.principal_offset_rad) @ ca
        u2 = np.cross(u1, w)
        u2 /= np.linalg.norm(u2)
        U = np.column_stack([u1, u2, np.cross(u1, u2)])
        return U @ np.diag(self.K_o * np.asarray(self.K_o_ratios, dtype=float)) @ U.T

    def build(self) -> SimulationSetup:
        robot, q0, p0, R_start, a = self._geometry
        # the spring rests turned by command_rad about a: it presses a moment about a from t = 0
        R_o = axis_angle_to_matrix(a, self.command_rad) @ R_start
        env = LinearElasticContact("environment", TCP, K=0.0, x_o=p0, K_o=self.environment_stiffness, R_o=R_o)
        ctrl = InnerLoopImpedance(panda(), TCP, M_p=self.M_p, D_p=self.D_p, K_p=self.K_p, M_o=self.M_o, D_o=self.D_o,
                                  K_o=self._K_o_c(), K_Pp=self.inner_stiffness, K_Dp=self.inner_damping,
                                  K_Po=self.inner_stiffness, K_Do=self.inner_damping, orientation=self.orientation,
                                  null_stiffness=self.null_stiffness, null_damping=self.null_damping)
        plan = ReferencePlan(position_origin=tuple(p0), R0=tuple(map(tuple, R_start)))
        q_start = solve_pose(robot, q0, TCP, p0, R_start)
        return _setup(self, robot, q_start, [env], ctrl, plan)


@dataclass(frozen=True)
class ForceRegulationSetup(Scenario):
    """Force and moment regulation (eqs 60–69) on the Panda against an environment that
    constrains the translation along the base z axis and the rotation about it (rank-1 K and
    K_o); the desired force and moment act only along those constrained directions, so at
    steady state f = f_d and μ = μ_d (eqs 66, 67). Static model-based compensation is the
    main run; dynamic compensation (eqs 68, 69) is the companion, with the same force-loop
    rate (K_I / K_P times the stiffness the loop sees, 10 1/s), and their transients are
    compared. The tool starts on the surface: a force loop has no approach motion. The PI
    force law has its proportional part (K_F = K_I × ``proportional_time_s``)."""


    sim: SimSettings = field(default_factory=lambda: SimSettings(duration=3.0))
    compensation: str = "static"
    desired_force_N: float = 10.0
    desired_moment_Nm: float = 0.5
    desired_tangential_force_N: float = 0.0  # [N] also asked along base x, a direction the environment leaves free
    stiffness: float = 5000.0  # [N/m] along z
    twist_stiffness: float = 20.0  # [N m/rad] about z
    loop_rate: float = 10.0  # [1/s] the force loops' rate, sets K_Ip and K_Io
    proportional_time_s: float = 0.05  # K_F = K_I × this: the PI zero at 1/this [1/s] (0: pure integral)
    inner_stiffness: float = 400.0  # [1/s²] dynamic compensation: the inner motion loop's K_Pp = K_Po
    inner_damping: float = 40.0  # [1/s] and its K_Dp = K_Do
    # static compensation (eqs 60-65): the paper gives no numbers; designed here. The force loop
    # sees each in series with the environment: K_Pp k / (K_Pp + k) = k / 3.5 at k = 5 kN/m,
    # K_Po k_o / (K_Po + k_o) = k_o / 2 at k_o = 20 N m/rad (K_Ip, K_Io follow from loop_rate)
    static_K_Pp: float = 2000.0  # [N/m]
    static_K_Po: float = 20.0  # [N m/rad]
    static_K_D: tuple = (30.0,) * 4 + (3.0,) * 3  # [N m s/rad] joint damping: 30 on joints 1-4, 3 on the wrist's 5-7
    null_stiffness: float = 10.0  # [1/s²] dynamic compensation: the null-space posture (designed here)
    null_damping: float = 5.0  # [1/s]

    def __post_init__(self) -> None:
        super().__post_init__()
        _finite(self, "desired_tangential_force_N")
        if self.compensation not in ("static", "dynamic"):
            raise ConfigError(f"compensation: expected 'static' or 'dynamic', got {self.compensation!r}")
        for name in ("desired_force_N", "desired_moment_Nm", "stiffness", "twist_stiffness", "loop_rate",
                     "inner_stiffness", "inner_damping"):
            positive(getattr(self, name), name)
        positive(self.proportional_time_s, "proportional_time_s", allow_zero=True)
        for name, K_P, k in (("static_K_Pp", self.static_K_Pp, self.stiffness),
                             ("static_K_Po", self.static_K_Po, self.twist_stiffness)):
            _static_integral_gain(name, K_P, k, self.loop_rate, self.proportional_time_s)
        gain_matrix(self.static_K_D, 7, "static_K_D")
        positive(self.null_stiffness, "null_stiffness", allow_zero=True)
        positive(self.null_damping, "null_damping", allow_zero=True)

    def companions(self) -> dict[str, Scenario]:
        return {"dynamic": replace(self, compensation="dynamic")} if self.compensation == "static" else {}

    def linear_models(self) -> dict:
        """The force-regulation loop along z: :func:`~forcecontrol.analysis.force_loops.setup_force_loop_model` of the run
        (Λ_n along the contact normal at q0, the contact's stiffness and damping, the control
        period; an exact model)."""
        return _own_force_loop(self)

    def build(self) -> SimulationSetup:
        robot, q0, p0, R0 = _home()
        z = np.array([0.0, 0.0, 1.0])
        env = LinearElasticContact("environment", TCP, K=self.stiffness * np.outer(z, z), x_o=p0,
                                   K_o=self.twist_stiffness * np.outer(z, z), R_o=R0)
        k, ko, r = self.stiffness, self.twist_stiffness, self.loop_rate
        gains: dict[str, Any]  # keyword arguments of ForceRegulation, of several types
        if self.compensation == "static":
            K_Pp, K_Po = self.static_K_Pp, self.static_K_Po  # the loop sees them in series with the environment
            gains = dict(K_Pp=K_Pp, K_Po=K_Po, K_D=self.static_K_D, K_Ip=r * K_Pp * (K_Pp + k) / (K_Pp * k),
                         K_Io=r * K_Po * (K_Po + ko) / (K_Po * ko))
        else:
            K_Pp = K_Po = self.inner_stiffness  # [1/s²]: with Jᵀh compensated the loop sees the environment alone
            gains = dict(K_Pp=K_Pp, K_Dp=self.inner_damping, K_Po=K_Po, K_Do=self.inner_damping, K_Ip=r * K_Pp / k,
                         K_Io=r * K_Po / ko, null_stiffness=self.null_stiffness, null_damping=self.null_damping)
        T_F = self.proportional_time_s
        ctrl = ForceRegulation(panda(), TCP, compensation=self.compensation, K_Fp=T_F * gains["K_Ip"],
                               K_Fo=T_F * gains["K_Io"], **gains)
        wrench = (self.desired_tangential_force_N, 0.0, -self.desired_force_N, 0.0, 0.0, self.desired_moment_Nm)
        plan = ReferencePlan(position_origin=tuple(p0), R0=tuple(map(tuple, R0)), wrench_origin=wrench)
        return _setup(self, robot, q0, [env], ctrl, plan,
                      {"contact": "environment", "normal": [0.0, 0.0, -1.0], "frame": TCP, "t_step": 0.0})


@dataclass(frozen=True)
class ParallelSetup(Scenario):
    """Parallel force/position control (eqs 70-76) on the Panda sliding along a table with
    Coulomb friction ``friction_mu``: the force is regulated along the normal while the
    position is tracked along the plane (dynamic law, eqs 73-76). Companions: the static law
    (eqs 70-72, PD + gravity with the PI force loop of eq. 64), and a task with a contact
    moment about z where moment/orientation parallel control (Fig. 6) regulates the moment
    while the tool is tilted about x (an unconstrained rotation)."""

    sim: SimSettings = field(default_factory=lambda: SimSettings(duration=3.0))
    task: str = "slide"  # "slide" or "moment"
    compensation: str = "dynamic"  # "dynamic" (eqs 73-76) or "static" (eqs 70-72)
    desired_force_N: float = 10.0
    desired_moment_Nm: float = 0.3
    slide_m: tuple = (0.10, 0.05, 0.0)
    slide_time_s: float = 2.0
    tilt_rad: float = 0.2  # moment task: the desired tilt about base x, over slide_time_s
    stiffness: float = 10_000.0
    twist_stiffness: float = 20.0
    friction_mu: float = 0.3  # Coulomb friction coefficient of the table
    friction_v_reg: float = 0.02  # [m/s] below this sliding speed the Coulomb law is regularised (linear)
    loop_rate: float = 10.0  # [1/s]: K_Vp = k / rate, K_Vo = k_o / rate
    # the dynamic law (eqs 73-76): the paper gives no numbers; designed here. The inner motion
    # loop critically damped at 20 rad/s (K_Dp² = 4 K_Pp), twice the force loop's rate
    K_Pp: float = 400.0  # [1/s²]
    K_Dp: float = 40.0  # [1/s]
    K_Po: float = 400.0  # [1/s²]
    K_Do: float = 40.0  # [1/s]
    compliant_pole: float = 50.0  # [1/s] K_Ap⁻¹ K_Vp of eq. 76 (K_Ap = K_Vp / this, K_Ao = K_Vo / this): 5 × loop_rate
    null_stiffness: float = 10.0  # [1/s²] the dynamic law's null-space posture (designed here)
    null_damping: float = 5.0  # [1/s]
    # the static law (eqs 70-72, PD + gravity, eq. 64's PI force loop at loop_rate): designed here
    static_K_Pp: float = 2000.0  # [N/m]
    static_K_Po: float = 40.0  # [N m/rad] the static law's orientation stiffness (eq. 28)
    static_K_D: tuple = (30.0,) * 4 + (3.0,) * 3  # [N m s/rad] joint damping: 30 on joints 1-4, 3 on the wrist's 5-7

    def __post_init__(self) -> None:
        super().__post_init__()
        if self.task not in ("slide", "moment"):
            raise ConfigError(f"task: expected 'slide' or 'moment', got {self.task!r}")
        if self.compensation not in ("static", "dynamic"):
            raise ConfigError(f"compensation: expected 'static' or 'dynamic', got {self.compensation!r}")
        as_vector(self.slide_m, 3, "slide_m")
        for name in ("desired_force_N", "desired_moment_Nm", "slide_time_s", "stiffness", "twist_stiffness", "loop_rate",
                     "K_Pp", "K_Dp", "K_Po", "K_Do", "compliant_pole", "static_K_Pp", "static_K_Po"):
            positive(getattr(self, name), name)
        positive(self.null_stiffness, "null_stiffness", allow_zero=True)
        positive(self.null_damping, "null_damping", allow_zero=True)
        gain_matrix(self.static_K_D, 7, "static_K_D")
        _static_integral_gain("static_K_Pp", self.static_K_Pp, self.stiffness, self.loop_rate)
        positive(self.friction_mu, "friction_mu", allow_zero=True)
        positive(self.friction_v_reg, "friction_v_reg")

    def companions(self) -> dict[str, Scenario]:
        if self.task != "slide" or self.compensation != "dynamic":
            return {}
        return {"static": replace(self, compensation="static"), "moment": replace(self, task="moment")}

    def linear_models(self) -> dict:
        """The parallel force loop along the table's normal: :func:`~forcecontrol.analysis.force_loops.setup_force_loop_model` of the run
        (Λ_n along the contact normal at q0, the contact's stiffness and damping, the control
        period; an exact model)."""
        return _own_force_loop(self)

    def build(self) -> SimulationSetup:
        robot, q0, p0, R0 = _home()
        n = np.array([0.0, 0.0, -1.0])
        contacts: list[Contact] = [PlaneContact("table", TCP, normal=n, point=p0, law=KelvinVoigt(self.stiffness, 50.0),
                                 friction=Coulomb(mu=self.friction_mu, v_reg=self.friction_v_reg) if self.friction_mu else None)]
        K_Vp = self.stiffness / self.loop_rate
        null: dict[str, Any] = dict(null_stiffness=self.null_stiffness, null_damping=self.null_damping)
        gains: dict[str, Any]  # keyword arguments of ParallelForcePosition, of several types
        if self.compensation == "dynamic":
            gains = dict(K_Pp=self.K_Pp, K_Dp=self.K_Dp, K_Po=self.K_Po, K_Do=self.K_Do, K_Ap=K_Vp / self.compliant_pole,
                         K_Vp=K_Vp, **null)
        else:  # eq. 64 with the force loop at the same rate: K_Pp⁻¹ K_Ip k' = rate, k' = K_Pp k / (K_Pp + k)
            K_Pp = self.static_K_Pp
            gains = dict(K_Pp=K_Pp, K_Po=self.static_K_Po, K_D=self.static_K_D,
                         K_Ip=self.loop_rate * K_Pp * (K_Pp + self.stiffness) / (K_Pp * self.stiffness))
        wrench = np.concatenate([self.desired_force_N * n, np.zeros(3)])
        terms: tuple[Term, ...] = ((tuple(self.slide_m), Quintic(1.0, self.slide_time_s)),)
        o_terms: tuple[Term, ...] = ()
        if self.task == "moment":
            z = np.array([0.0, 0.0, 1.0])
            contacts.append(LinearElasticContact("twist", TCP, K=0.0, x_o=p0, K_o=self.twist_stiffness * np.outer(z, z), R_o=R0))
            K_Vo = self.twist_stiffness / self.loop_rate
            gains.update(K_Ao=K_Vo / self.compliant_pole, K_Vo=K_Vo)
            wrench[5] = self.desired_moment_Nm
            terms = ()
            o_terms = (((self.tilt_rad, 0.0, 0.0), Quintic(1.0, self.slide_time_s)),)
        ctrl = ParallelForcePosition(panda(), TCP, compensation=self.compensation, **gains)
        plan = ReferencePlan(position_origin=tuple(p0), position_terms=terms, R0=tuple(map(tuple, R0)),
                             orientation_terms=o_terms, wrench_origin=tuple(wrench))
        return _setup(self, robot, q0, contacts, ctrl, plan,
                      {"contact": "table", "normal": n.tolist(), "frame": TCP, "t_step": 0.0})


@dataclass(frozen=True)
class ComparisonSetup(Scenario):
    """Compliance, impedance (with force measurement), force regulation and parallel control
    on one contact task: the Panda, resting on a Kelvin–Voigt table, must press 10 N. The
    indirect schemes place their desired point from an estimate of the table's stiffness
    (``stiffness_estimate``, off by 20 % by default), as a user would; the direct schemes
    regulate the measured force with gains tuned from the same estimate (force-loop rate
    10 1/s at the estimate). The table lists force settling time (2 %), overshoot,
    steady-state force error and the position error along the table for each scheme."""


    sim: SimSettings = field(default_factory=lambda: SimSettings(duration=3.0))
    scheme: str = "parallel"  # "parallel", "force-regulation", "impedance", "compliance"
    desired_force_N: float = 10.0
    stiffness: float = 10_000.0
    stiffness_estimate: float = 8_000.0
    K_P: float = 1000.0  # [N/m] the indirect schemes' stiffness
    model_mass_scale: float = 1.0  # every controller's model has every link inertia times this
    # every gain below: the paper gives none; designed here, the same as the single-scheme
    # scenarios' (siciliano-parallel's dynamic law, the demo's impedance) so that the table
    # compares the schemes, not their tuning
    loop_rate: float = 10.0  # [1/s] the direct schemes' force-loop rate at the estimate: K_Vp = k̂ / rate, K_Ip = rate K_Pp / k̂
    inner_stiffness: float = 400.0  # [1/s²] the direct schemes' inner motion loop: K_Pp = K_Po
    inner_damping: float = 40.0  # [1/s] its K_Dp = K_Do (critical damping at 400 1/s²)
    compliant_pole: float = 50.0  # [1/s] parallel: K_Ap⁻¹ K_Vp of eq. 76 (K_Ap = K_Vp / this)
    proportional_time_s: float = 0.0  # force regulation: K_F = K_I × this (0: the pure integral of eq. 64)
    force_regulation_K_Io: float = 1.0  # [rad/(N m s³)] force regulation's φ_c = K_Po⁻¹ K_Io ∫Δμ dt (eq. 65; no moment is asked or met)
    impedance_K_Mp: float = 2.0  # [kg] impedance (eqs 41-45): the demo's
    impedance_K_Dp: float = 200.0  # [N s/m]
    impedance_K_Mo: float = 0.2  # [kg m²]
    impedance_K_Do: float = 8.0  # [N m s/rad]
    K_Po: float = 40.0  # [N m/rad] the indirect schemes' orientation stiffness
    compliance_K_D: tuple = (30.0,) * 4 + (3.0,) * 3  # [N m s/rad] compliance: joint damping (eq. 24)
    null_stiffness: float = 10.0  # [1/s²] the null-space posture of every scheme but compliance
    null_damping: float = 5.0  # [1/s]

    def __post_init__(self) -> None:
        super().__post_init__()
        if self.scheme not in ("parallel", "force-regulation", "impedance", "compliance"):
            raise ConfigError(f"scheme: expected parallel, force-regulation, impedance or compliance, got {self.scheme!r}")
        for name in ("stiffness_estimate", "stiffness", "K_P", "desired_force_N", "model_mass_scale", "loop_rate",
                     "inner_stiffness", "inner_damping", "compliant_pole", "force_regulation_K_Io", "impedance_K_Mp",
                     "impedance_K_Dp", "impedance_K_Mo", "impedance_K_Do", "K_Po"):
            positive(getattr(self, name), name)
        for name in ("proportional_time_s", "null_stiffness", "null_damping"):
            positive(getattr(self, name), name, allow_zero=True)
        gain_matrix(self.compliance_K_D, 7, "compliance_K_D")

    def companions(self) -> dict[str, Scenario]:
        if self.scheme != "parallel":
            return {}
        return {s: replace(self, scheme=s) for s in ("force-regulation", "impedance", "compliance")}

    def _depth(self) -> float:
        """Where the indirect schemes put p_d beyond the surface, from the estimate."""
        k = self.stiffness_estimate
        return self.desired_force_N * (self.K_P + k) / (self.K_P * k)

    def linear_models(self) -> dict:
        """The force loop of the scheme compared, along the table's normal: :func:`~forcecontrol.analysis.force_loops.setup_force_loop_model` of the run
        (Λ_n along the contact normal at q0, the contact's stiffness and damping, the control
        period; an exact model)."""
        return _own_force_loop(self)

    def build(self) -> SimulationSetup:
        robot, q0, p0, R0 = _home()
        n = np.array([0.0, 0.0, -1.0])
        table = PlaneContact("table", TCP, normal=n, point=p0, law=KelvinVoigt(self.stiffness, 50.0))
        p_d = p0
        null: dict[str, Any] = dict(null_stiffness=self.null_stiffness, null_damping=self.null_damping)
        model = panda().scaled_inertia(self.model_mass_scale)
        K_in, D_in = self.inner_stiffness, self.inner_damping
        ctrl: Controller
        if self.scheme == "parallel":
            K_Vp = self.stiffness_estimate / self.loop_rate  # the force loop's rate, from the estimate
            ctrl = ParallelForcePosition(model, TCP, K_Pp=K_in, K_Dp=D_in, K_Po=K_in, K_Do=D_in,
                                         K_Ap=K_Vp / self.compliant_pole, K_Vp=K_Vp, **null)
        elif self.scheme == "force-regulation":
            K_Ip = self.loop_rate * K_in / self.stiffness_estimate
            T_F = self.proportional_time_s
            ctrl = ForceRegulation(model, TCP, compensation="dynamic", K_Pp=K_in, K_Dp=D_in, K_Fp=T_F * K_Ip,
                                   K_Ip=K_Ip, K_Po=K_in, K_Do=D_in, K_Fo=T_F * self.force_regulation_K_Io,
                                   K_Io=self.force_regulation_K_Io, **null)
        elif self.scheme == "impedance":
            p_d = p0 + self._depth() * n
            ctrl = ImpedanceControl(model, TCP, K_Mp=self.impedance_K_Mp, K_Dp=self.impedance_K_Dp, K_Pp=self.K_P,
                                    K_Mo=self.impedance_K_Mo, K_Do=self.impedance_K_Do, K_Po=self.K_Po, **null)
        else:
            p_d = p0 + self._depth() * n
            ctrl = ComplianceControl(model, TCP, K_Pp=self.K_P, K_Po=self.K_Po, K_D=self.compliance_K_D,
                                     orientation="quaternion")
        plan = ReferencePlan(position_origin=tuple(p_d), R0=tuple(map(tuple, R0)),
                             wrench_origin=tuple(np.concatenate([self.desired_force_N * n, np.zeros(3)])))
        return _setup(self, robot, q0, [table], ctrl, plan,
                      {"contact": "table", "normal": n.tolist(), "frame": TCP, "t_step": 0.0})

