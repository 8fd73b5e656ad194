"""Structurally identical variants simulated together: arrays of shape (B, …) stepped at once.

One structure is batched: a closed-form planar arm (:class:`~forcecontrol.robots.PlanarArm`)
pressing on a Kelvin–Voigt plane (:class:`~forcecontrol.environments.PlaneContact`) under
impedance control with force measurement (:class:`~forcecontrol.control.ImpedanceControl`,
Siciliano & Villani 2000, eqs 41–44) with its safety layer, a force sensor with bias, noise
and delay, and a reference of position terms — ``demo-impedance-planar``. Each variant's
Result is the scalar :func:`~forcecontrol.sim.simulate` of the same scenario, step for step:

- per physics step (semi-implicit Euler, ``q̇⁺ = q̇ + Δt q̈``, ``q⁺ = q + Δt q̇⁺``), the arm's
  closed forms of :mod:`forcecontrol.robots.planar` (absolute angles θ_i, joint origins,
  ``M = Σ m_i J_ciᵀ J_ci + I_i j_i j_iᵀ``, ``τ_bias = Σ m_i J_ciᵀ (J̇_ci q̇ − g_W) + D q̇``,
  the tool frame's p, J, J̇q̇), evaluated operation for operation as the scalar model does,
  over B; the contact ``f_n = max(0, k δ + d δ̇)`` for δ > 0; ``q̈ = M⁻¹ (τ − Jᵀ h − τ_bias)``;
- per control step, the force sensor (reaction in S, bias, noise, delay, back to h in W),
  the sensor guard, the impedance law ``a = p̈_d + K_M⁻¹ (K_D ė + K_P e − f)`` (eq. 42),
  ``α = J⁻¹ (a − J̇q̇)`` (eq. 10), ``τ = B̂ α + ĥ + Jᵀ h`` (eq. 41), the effort and rate
  clipping of :class:`~forcecontrol.control.safety.SafetyLayer` and the actuators' clip;
- the noise of each variant drawn from its own seed as :class:`~.sensor_bank.SensorBank`
  draws it: ``SeedSequence(seed).spawn(2)[1]`` for the force sensor, six standard normals a
  control step.

The substeps are each variant's own (:func:`~forcecontrol.sim.simulate.choose_substeps`,
from its surface's stiffness and damping): variants that need different numbers share a
batch, each taking its own number of physics steps of its own length dt / n, the batch
iterating to the largest n with the state of the variants already done held (masked), so
that each still equals its scalar run (not the largest n for all, which would not). What the batched model does
not carry — a sensor sample rejected by the guard, a safety stop, a joint reaching its stop,
a joint so fast that ``"auto"`` substeps would rise, a divergence — ends the variant's batched
run: :func:`simulate_batched` reports it (:attr:`BatchOutcome.escaped`, with the time and the
reason) and the caller runs that variant on the scalar path, which is the reference.

Which variants batch together is decided from the built set-ups (:func:`plan_batches`):
only the parameters of :data:`VARIABLE_FIELDS` may differ within a batch; a point that
differs from the others elsewhere, or a scenario without the batched structure, is refused
with the reason (:class:`NotBatchable`) and runs on the scalar path.

The loop runs compiled where numba is installed (:mod:`._batched_kernel`: per variant, in
scalar floats, the same operations in the same order; equal to the array loop below to
round-off, tested to 1e-12) and as arrays otherwise (``simulate_batched(compiled=)``). A
scenario's own run takes the compiled loop too where its set-up has this structure
(:func:`compiled_run`, called by :meth:`Scenario.simulate
<forcecontrol.scenarios.base.Scenario.simulate>`): one variant, its Result the reference
loop's to round-off and ``metadata["simulator"]`` saying which loop ran.

The claims are the scenario's own, measured on each variant's Result; the linear-impedance
response that :meth:`~forcecontrol.scenarios.demos.DemoImpedancePlanar.claims` computes with
``control.forced_response`` is computed here for the whole batch at once with the same
discretisation (:func:`linear_responses`), and the first variant of every batch is checked
against the scenario's own ``claims()`` (:func:`batch_claims`).
"""

from __future__ import annotations

import dataclasses
import math
from dataclasses import dataclass, field
from typing import TYPE_CHECKING, Any, Callable, Sequence

import numpy as np

from ..claims import Claim
from ..errors import ForceControlError
from .result import Column, Result
from .run_log import joint_speed_record

if TYPE_CHECKING:  # pragma: no cover
    from ..robots.planar import PlanarArm
    from .simulate import SimulationSetup

#: the dotted fields of the demo that may differ between the variants of one batch: the
#: gains, the surface, the force set point, the approach, the sensor's noise and bias, the
#: controller model's mass error and the seed. Anything else (the robot, its start, the
#: frames, the task rows, durations, rates, integrator, substeps, delay) is structure.
VARIABLE_FIELDS = ("seed", "desired_force_N", "approach_time_s", "surface", "controller", "ft_noise_std_N",
                   "ft_bias_N", "model_mass_scale")
#: the most variants stepped in one array (memory: about 2 MB per variant of a 3 s run at 1 kHz,
#: its logs and its Result)
MAX_BATCH = 512
#: the agreement of the first variant's batched claims with the scenario's own claims():
#: relative, on every number a claim reports (each already rounded to 4 digits)
CLAIM_CHECK_RTOL = 1e-9


class NotBatchable(ForceControlError):
    """A scenario or a set of points the batched simulator does not carry; the message says
    why (the caller runs them on the scalar path)."""


def is_variable(path: str) -> bool:
    """Whether the dotted override ``path`` is one of :data:`VARIABLE_FIELDS` (or inside one)."""
    return any(path == f or path.startswith(f + ".") for f in VARIABLE_FIELDS)


# -- one variant ----------------------------------------------------------------------------
@dataclass
class Variant:
    """One scenario as the batched simulator sees it: its prepared set-up, the structure it
    shares with the variants it batches with (``key``), and its own parameters.

    K_M_inv, K_D, K_P: (k, k) gains on the task rows; model_masses, model_inertias: (n,)
    of the controller's model [kg, kg m²]; contact_k [N/m], contact_d [N s/m],
    normal (3,) into the surface, point (3,) on it [m], in W; noise, bias: (6,) of the force
    sensor in S [N, N m]; reference: (p_d, v_d, a_d, h_d), each (T, ·) in W."""

    scenario: Any
    setup: "SimulationSetup"
    key: tuple
    substeps: int
    K_M_inv: np.ndarray
    K_D: np.ndarray
    K_P: np.ndarray
    model_masses: np.ndarray
    model_inertias: np.ndarray
    contact_k: float
    contact_d: float
    normal: np.ndarray
    point: np.ndarray
    noise: np.ndarray
    bias: np.ndarray
    seed: int
    reference: tuple[np.ndarray, np.ndarray, np.ndarray, np.ndarray]
    schedule: Any = None
    integrator: str = "semi-implicit-euler"


def prepared_setup(scenario: Any) -> "SimulationSetup":
    """The set-up :meth:`Scenario.simulate <forcecontrol.scenarios.base.Scenario.simulate>`
    hands to :func:`~forcecontrol.sim.simulate` (joint friction, ideal actuators and the
    metadata applied as it applies them), for the project's own plant."""
    if scenario.sim.plant != "forcecontrol":
        raise NotBatchable(f"sim.plant={scenario.sim.plant!r}: the batched simulator is the project's plant only")
    setup = scenario.build()
    if scenario.sim.joint_friction:
        raise NotBatchable("sim.joint_friction: the batched plant has no joint friction")
    if scenario.sim.ideal_actuators:
        from ..control.safety import SafetyLayer

        setup.actuators = dataclasses.replace(setup.actuators, tau_limits=None)
        setup.controller.safety = SafetyLayer(effort_limits=None, rate_limits=None)
    setup.metadata["ideal_actuators"] = scenario.sim.ideal_actuators
    setup.metadata.setdefault("scenario_name", scenario.name)
    setup.metadata["scenario"] = scenario.as_data()
    return setup


def planar_impedance_variant(scenario: Any, cache: dict | None = None) -> Variant:
    """``scenario`` (a demo-impedance-planar) as a :class:`Variant`; :class:`NotBatchable`
    naming what the batched structure lacks.

    ``cache`` (a dict kept across the calls of one batch plan) holds the sampled references
    and the variants already made: a scenario that differs from one of them in its seed
    alone shares its set-up's models (the seed and the metadata its own), not built again."""
    if cache is not None:
        twin_key = ("variant", repr(dataclasses.replace(scenario, seed=0).as_data()))
        twin = cache.get(twin_key)
        if twin is not None:
            setup = dataclasses.replace(twin.setup, seed=scenario.seed, metadata=dict(twin.setup.metadata))
            setup.metadata["scenario"] = scenario.as_data()
            return dataclasses.replace(twin, scenario=scenario, setup=setup, seed=int(scenario.seed))
        variant = _planar_impedance_variant(scenario, cache)
        cache[twin_key] = variant
        return variant
    return _planar_impedance_variant(scenario, None)


def compiled_run(scenario: Any, setup: "SimulationSetup") -> Result | None:
    """``scenario``'s own run through the compiled closed loop, when numba is installed and
    its built, prepared ``setup`` has the batched structure (module docstring); None
    otherwise, and where the run leaves the batched model (a rejected sensor sample, a
    safety stop, a divergence, …): the caller then runs :func:`~forcecontrol.sim.simulate`,
    the reference, which reports those events as it always does. The Result equals the
    reference loop's (tests: every column to 1e-9 of its scale, the metadata equal) and
    says which loop ran (``metadata["simulator"]``)."""
    from ..robots.compiled import AVAILABLE

    if not AVAILABLE:
        return None
    try:
        variant = _planar_impedance_variant(scenario, None, setup)
    except NotBatchable:
        return None
    out = simulate_batched([variant], compiled=True)
    result = out.results[0]
    if result is not None:
        result.metadata["simulator"] = COMPILED_LOOP
    return result


#: ``metadata["simulator"]`` of a Result that :func:`compiled_run` produced
COMPILED_LOOP = "the compiled closed loop of forcecontrol.sim.batched (equal to simulate's to round-off)"


def _planar_impedance_variant(scenario: Any, reference_cache: dict | None,
                              setup: "SimulationSetup | None" = None) -> Variant:
    from ..control.impedance import ImpedanceControl
    from ..environments.normal_laws import KelvinVoigt
    from ..environments.plane import PlaneContact
    from ..profiles import Hold
    from ..robots.planar import PlanarArm
    from .plant import Plant
    from .sensors import EncoderSpec
    from .simulate import _check_run, _SubstepSchedule
    from .trajectories import ReferenceGenerator

    if setup is None:
        if scenario.companions():
            raise NotBatchable("the scenario has companion runs")
        setup = prepared_setup(scenario)
    plant = setup.plant
    ctrl: Any = setup.controller

    def need(ok: bool, what: str) -> None:
        if not ok:
            raise NotBatchable(what)

    need(type(plant) is Plant and isinstance(plant.robot, PlanarArm), "the plant is not a closed-form planar arm")
    robot: PlanarArm = plant.robot  # type: ignore[assignment]
    need(len(plant.contacts) == 1 and not plant.constraints, "the plant has not exactly one contact and no constraint")
    contact: Any = plant.contacts[0]
    need(type(contact) is PlaneContact and type(contact.law) is KelvinVoigt and contact.friction is None
         and type(contact.motion) is Hold and contact.motion.value == 0.0,
         "the contact is not a fixed frictionless Kelvin–Voigt plane")
    need(type(ctrl) is ImpedanceControl and isinstance(ctrl.model, PlanarArm), "the controller is not ImpedanceControl "
         "on a planar model")
    model: PlanarArm = ctrl.model  # type: ignore[assignment]
    rows = tuple(ctrl.rows)
    need(rows == (0, 1) and robot.nq == 2 and ctrl.damping == 0.0,
         f"the task rows {list(rows)} of a {robot.nq}-joint arm are not x, y of a 2-link arm, undamped")
    _Arm(robot, ctrl.frame)  # a 2-link arm with its tool on link 2
    need(contact.frame == ctrl.frame and tuple(setup.log_frames) == (ctrl.frame,),
         "the contact, the controller and the log are not at one frame")
    need(ctrl.safety.enabled, "the controller's safety layer is disabled")
    need(type(setup.reference) is ReferenceGenerator, "the reference is not a ReferenceGenerator")
    plan = setup.reference.plan  # type: ignore[attr-defined]
    need(not plan.orientation_terms and plan.joint_origin is None, "the reference has orientation or joint terms")
    need(setup.encoders == EncoderSpec() and not setup.accelerometers and len(setup.force_sensors) == 1,
         "the sensors are not ideal encoders and one force sensor")
    fspec = setup.force_sensors[0]
    need(fspec.frame == ctrl.frame and fspec.contacts in (None, (contact.name,)) and fspec.cutoff_hz is None
         and fspec.saturation is None and ctrl.sensor in (None, fspec.name),
         "the force sensor is not an unfiltered, unsaturated sensor at the contact")
    act = setup.actuators
    need(act.rate_limit is None and act.delay_samples == 0 and act.lag_time_constant == 0.0
         and bool(np.all(np.asarray(act.torque_scale, dtype=float) == 1.0)),
         "the actuators have a rate limit, delay, lag or torque scale")
    need(setup.qd0 is None or not np.any(np.asarray(setup.qd0, dtype=float)), "the robot does not start at rest")
    integrator, dt, steps = _check_run(setup)
    need(integrator == "semi-implicit-euler", f"sim.integrator: {integrator}, the batched plant steps semi-implicit Euler")
    q0 = np.asarray(setup.q0, dtype=float)
    schedule = _SubstepSchedule(plant, q0, dt, integrator, setup.substeps)
    from .sensors import ForceSensor

    sensor = ForceSensor(fspec, dt, np.random.default_rng(0))  # validates the spec; its noise and bias
    tau0 = np.zeros(robot.nq) if setup.tau0 is None else np.asarray(setup.tau0, dtype=float)
    act_limits = _limits(act.tau_limits, robot.nq, robot.tau_limits)
    s = ctrl.safety
    kin = lambda arm: (arm.lengths.tolist(), arm.com.tolist(), arm.joint_damping.tolist(),  # noqa: E731
                       arm.gravity.tolist(), arm._frames_list[ctrl.frame])
    need(kin(model) == kin(robot), "the controller's model differs from the plant's in more than its masses")
    key = repr((
        kin(robot), robot.masses.tolist(), robot.inertias.tolist(), [x.tolist() for x in robot.q_limits],
        ctrl.frame, rows, q0.tolist(), tau0.tolist(), dt, steps, integrator, setup.substeps == "auto", fspec.name,
        fspec.delay_samples, contact.name, np.asarray(act_limits).tolist(), s.effort_limits.tolist(),
        s.rate_limits.tolist(), s.hard_factor, s.sensor_range, s.force_limit, s.force_rate_limit, s.jump_floor,
        setup.velocity_limit, setup.force_limit, setup.contact_force_stop,
    ))
    reference = _reference_arrays(plan, steps, dt, reference_cache)
    return Variant(
        scenario=scenario, setup=setup, key=(key,), substeps=schedule.base,
        K_M_inv=np.array(ctrl.K_M_inv), K_D=np.array(ctrl.K_D), K_P=np.array(ctrl.K_P),
        model_masses=model.masses.copy(), model_inertias=model.inertias.copy(),
        contact_k=float(contact.law.k), contact_d=float(contact.law.d), normal=contact.normal.copy(),
        point=contact.point.copy(), noise=sensor.noise.copy(), bias=sensor.bias.copy(), seed=int(setup.seed),
        reference=reference, schedule=schedule, integrator=integrator,
    )


def _profile_samples(profile: Any, steps: int, dt: float, cache: dict) -> np.ndarray:
    """(T, 3) the profile's (s, ṡ, s̈) at t_k = k dt, each sampled as the scalar run samples it."""
    key = (profile, steps, dt)
    out = cache.get(key)
    if out is None:
        out = np.array([profile(k * dt) for k in range(steps)], dtype=float)
        cache[key] = out
    return out


def _reference_arrays(plan: Any, steps: int, dt: float, cache: dict | None):
    """(p_d, v_d, a_d, h_d) at the control instants, each (T, 3) or (T, 6), summed term by
    term as :class:`~.trajectories.ReferenceGenerator` sums them."""
    cache = {} if cache is None else cache

    def total(origin, terms, size):
        x = np.tile(np.asarray(origin, dtype=float), (steps, 1))
        xd = np.zeros((steps, size))
        xdd = np.zeros((steps, size))
        for d, prof in terms:
            s = _profile_samples(prof, steps, dt, cache)
            d = np.asarray(d, dtype=float)
            x += d[None, :] * s[:, 0:1]
            xd += d[None, :] * s[:, 1:2]
            xdd += d[None, :] * s[:, 2:3]
        return x, xd, xdd

    p, v, a = total(plan.position_origin, plan.position_terms, 3)
    h, _, _ = total(plan.wrench_origin, plan.wrench_terms, 6)
    for arr in (p, v, a, h):
        arr.flags.writeable = False
    return p, v, a, h


# -- the batch plan -------------------------------------------------------------------------
@dataclass
class BatchPlan:
    """How a sweep's points run: ``batches`` of point indices (each a list, all of one
    structure), or ``reason`` why they all run on the scalar path (``batches`` empty)."""

    batches: list[list[int]] = field(default_factory=list)
    variants: dict[int, Variant] = field(default_factory=dict)
    reason: str | None = None

    @property
    def batched(self) -> bool:
        return self.reason is None

    def describe(self) -> str:
        """``"batched"`` or ``"scalar (reason)"``."""
        return "batched" if self.batched else f"scalar ({self.reason})"


def plan_batches(scenarios: Sequence[Any], points: Sequence[dict] | None = None) -> BatchPlan:
    """Test the points (``scenarios[i]`` is point i's scenario, ``points[i]`` its overrides)
    and group them into batches of one structure; a :class:`BatchPlan` with the reason when
    any point cannot be batched (then every point runs on the scalar path).

    Every point's scenario must have the batched structure (its class's
    ``batched_variant()`` hook); the overridden paths that differ between points must be of
    :data:`VARIABLE_FIELDS`; points whose derived structure still differs go in separate
    batches (the substeps a stiffer surface needs do not: :func:`simulate_batched`)."""
    if not scenarios:
        return BatchPlan(reason="no points")
    hook = getattr(type(scenarios[0]), "batched_variant", None)
    if hook is None:
        name = getattr(scenarios[0], "name", None)
        label = name if isinstance(name, str) and name else type(scenarios[0]).__name__  # a task's: its own
        return BatchPlan(reason=f"{label} has no batched simulator")
    if points:
        paths = {p for pt in points for p in pt}
        varying = sorted(p for p in paths if any(p not in q for q in points)
                         or len({_freeze(q[p]) for q in points}) > 1)
        fixed = [p for p in varying if not is_variable(p)]
        if fixed:
            return BatchPlan(reason=f"{', '.join(fixed)} varies between points and is structure; batched variants may "
                                    f"differ only in {', '.join(VARIABLE_FIELDS)}")
    cache: dict = {}
    variants: dict[int, Variant] = {}
    groups: dict[tuple, list[int]] = {}
    for i, sc in enumerate(scenarios):
        if type(sc) is not type(scenarios[0]):
            return BatchPlan(reason="the points are not all of one scenario class")
        try:
            v = sc.batched_variant(cache)
        except NotBatchable as exc:
            return BatchPlan(reason=f"point {i}: {exc}")
        variants[i] = v
        groups.setdefault(v.key, []).append(i)
    batches = []
    for members in groups.values():
        for start in range(0, len(members), MAX_BATCH):
            batches.append(members[start:start + MAX_BATCH])
    return BatchPlan(batches=batches, variants=variants)


def _freeze(v: Any) -> Any:
    if isinstance(v, (list, tuple)):
        return tuple(_freeze(x) for x in v)
    if isinstance(v, dict):
        return tuple(sorted((k, _freeze(x)) for k, x in v.items()))
    return v


# -- the batched simulation -----------------------------------------------------------------
@dataclass
class BatchOutcome:
    """The results of one batch: ``results[i]`` the Result of variant i (None where it
    escaped), ``escaped[i]`` (time [s], reason) where it left the batched model."""

    results: list[Result | None]
    escaped: dict[int, tuple[float, str]]


class _Arm:
    """The 2-link closed forms of :mod:`forcecontrol.robots.planar` over B variants, operation
    for operation as :meth:`PlanarArm.state <forcecontrol.robots.PlanarArm.state>` evaluates
    them (the terms that vanish exactly, a zero gravity or joint damping, left out).

    With θ_1 = q_1, θ_2 = q_1 + q_2, e_i = (cos θ_i, sin θ_i), the joint origins o_1 = 0,
    o_2 = l_1 e_1, their accelerations at q̈ = 0 a_2 = −l_1 θ̇_1² e_1, and the tool at offset r
    on link 2: p = o_2 + R(θ_2) r, J = [ẑ × (p − o_1), ẑ × (p − o_2)],
    J̇q̇ = a_2 − θ̇_2² R(θ_2) r."""

    def __init__(self, robot: "PlanarArm", frame: str) -> None:
        link, (rx, ry) = robot._frames_list[frame]
        if robot.nq != 2 or link != 1:
            raise NotBatchable("the batched arm is a 2-link arm with its tool on link 2")
        self.L1, self.L2 = robot._lengths
        self.c1, self.c2 = robot._com
        self.d1, self.d2 = robot._damping_list
        self.gx, self.gy = robot._gx, robot._gy
        self.rx, self.ry = rx, ry

    def kinematics(self, q: np.ndarray, qd: np.ndarray) -> tuple:
        """(c_1, s_1, c_2, s_2, θ̇_1, θ̇_2, o_2, a_2) of q, q̇ (2, B)."""
        th2 = q[0] + q[1]
        td1, td2 = qd[0], qd[0] + qd[1]
        c1, s1, c2, s2 = np.cos(q[0]), np.sin(q[0]), np.cos(th2), np.sin(th2)
        w2 = self.L1 * td1 * td1
        return c1, s1, c2, s2, td1, td2, self.L1 * c1, self.L1 * s1, -(w2 * c1), -(w2 * s1)

    def tool(self, kin: tuple, qd: np.ndarray) -> tuple:
        """The tool's p (x, y), J's rows x, y, J̇q̇ (x, y) and v = J q̇ (x, y)."""
        c1, s1, c2, s2, td1, td2, ox2, oy2, ax2, ay2 = kin
        wx, wy = c2 * self.rx - s2 * self.ry, s2 * self.rx + c2 * self.ry
        px, py = ox2 + wx, oy2 + wy
        J = ((-py, oy2 - py), (px, px - ox2))
        w2 = td2 * td2
        vx = J[0][0] * qd[0] + J[0][1] * qd[1]
        vy = J[1][0] * qd[0] + J[1][1] * qd[1]
        return px, py, J, ax2 - w2 * wx, ay2 - w2 * wy, vx, vy

    def dynamics(self, kin: tuple, qd: np.ndarray, m1: Any, m2: Any, I1: Any, I2: Any) -> tuple:
        """(M_11, M_12, M_22, τ_bias,1, τ_bias,2) for link masses m [kg] and inertias I
        [kg m²] (floats or (B,))."""
        c1, s1, c2, s2, td1, td2, ox2, oy2, ax2, ay2 = kin
        gx, gy = self.gx, self.gy
        # link 1: centre of mass c_1 e_1, Jacobian column (−p_y, p_x)
        px, py = self.c1 * c1, self.c1 * s1
        w2 = self.c1 * td1 * td1
        acx, acy = -(w2 * c1), -(w2 * s1)
        if gx or gy:
            acx, acy = acx - gx, acy - gy
        jx, jy = -py, px
        h1 = m1 * (jx * acx + jy * acy)
        M11 = m1 * (jx * jx + jy * jy) + I1
        # link 2: centre of mass o_2 + c_2 e_2, columns (−p_y, p_x) and (o_2y − p_y, p_x − o_2x)
        px, py = ox2 + self.c2 * c2, oy2 + self.c2 * s2
        w2 = self.c2 * td2 * td2
        acx, acy = ax2 - w2 * c2, ay2 - w2 * s2
        if gx or gy:
            acx, acy = acx - gx, acy - gy
        jx, jy = -py, px
        kx, ky = oy2 - py, px - ox2
        h1 = h1 + m2 * (jx * acx + jy * acy)
        M11 = M11 + (m2 * (jx * jx + jy * jy) + I2)
        M12 = m2 * (jx * kx + jy * ky) + I2
        h2 = m2 * (kx * acx + ky * acy)
        M22 = m2 * (kx * kx + ky * ky) + I2
        if self.d1:
            h1 = h1 + self.d1 * qd[0]
        if self.d2:
            h2 = h2 + self.d2 * qd[1]
        return M11, M12, M22, h1, h2


def _solve2(a11: Any, a12: Any, a21: Any, a22: Any, b1: Any, b2: Any) -> tuple:
    """x with [[a11, a12], [a21, a22]] x = (b1, b2), entries (B,) (Cramer's rule)."""
    det = a11 * a22 - a12 * a21
    return (b1 * a22 - a12 * b2) / det, (a11 * b2 - a21 * b1) / det


class _Escapes:
    """The first time and reason each variant leaves the batched model."""

    def __init__(self, size: int) -> None:
        self.out = np.zeros(size, dtype=bool)
        self.log: dict[int, tuple[float, str]] = {}

    def mark(self, mask: np.ndarray, t: float, reason: str) -> None:
        if not mask.any():
            return
        new = np.flatnonzero(mask & ~self.out)
        for i in new.tolist():
            self.log[i] = (t, reason)
        self.out |= mask


def _limits(spec: Any, n: int, model_limits: np.ndarray) -> np.ndarray:
    """The actuators' |τ| limits [N m] of an ActuatorSpec's ``tau_limits``."""
    if spec == "model":
        return np.asarray(model_limits, dtype=float).copy()
    if spec is None:
        return np.full(n, np.inf)
    return np.broadcast_to(np.asarray(spec, dtype=float), (n,)).copy()


def simulate_batched(variants: Sequence[Variant], progress: Callable[[float], None] | None = None,
                     compiled: bool | None = None) -> BatchOutcome:
    """Run the variants (one structure: equal ``key``) together; each Result as
    :func:`~forcecontrol.sim.simulate` returns it for the variant's set-up (module
    docstring), or an escape where the batched model ends.

    ``compiled``: run the loop compiled (:mod:`._batched_kernel`, numba: the same
    operations per variant in scalar floats, equal to the array path to round-off), the
    array path (False), or the compiled one when numba is installed (None). ``progress``
    is called with the fraction done (by control step on the array path, by variant on
    the compiled one)."""
    from ..robots.compiled import use_compiled
    from .simulate import _OMEGA_DT

    if not variants:
        return BatchOutcome([], {})
    if len({v.key for v in variants}) != 1:
        raise NotBatchable("simulate_batched: the variants are not of one structure")
    setup0 = variants[0].setup
    robot: Any = setup0.plant.robot
    ctrl0: Any = setup0.controller
    arm = _Arm(robot, ctrl0.frame)
    B = len(variants)
    dt = 1.0 / float(setup0.control_rate_hz)
    steps = int(round(float(setup0.duration) * float(setup0.control_rate_hz)))
    # each variant its own physics steps, as many as its scalar run takes (choose_substeps),
    # of its own length: the batch iterates to the largest number, the others' state held
    sub = np.array([v.substeps for v in variants])
    most = int(sub.max())
    dt_phys = dt / sub
    m1, m2 = robot._masses
    I1, I2 = robot._inertias

    def col(f: Callable[[Variant], Any]) -> np.ndarray:
        return np.array([f(v) for v in variants])

    mh1, mh2 = col(lambda v: v.model_masses[0]), col(lambda v: v.model_masses[1])
    Ih1, Ih2 = col(lambda v: v.model_inertias[0]), col(lambda v: v.model_inertias[1])
    same_model = bool(np.all(mh1 == m1) and np.all(mh2 == m2) and np.all(Ih1 == I1) and np.all(Ih2 == I2))
    KMi, KD, KP = col(lambda v: v.K_M_inv), col(lambda v: v.K_D), col(lambda v: v.K_P)
    k_c, d_c = col(lambda v: v.contact_k), col(lambda v: v.contact_d)
    nrm, pnt = col(lambda v: v.normal), col(lambda v: v.point)
    n0, n1, n2 = nrm[:, 0], nrm[:, 1], nrm[:, 2]
    pz = 0.0 - pnt[:, 2]
    noise, bias = col(lambda v: v.noise), col(lambda v: v.bias)
    p_d, v_d, a_d = (np.stack([v.reference[j] for v in variants], axis=1) for j in range(3))  # (T, B, 3)
    # the force sensor's noise: six standard normals a control step from the sensor's own stream
    noisy = [b for b, v in enumerate(variants) if np.any(v.noise > 0)]
    Z = np.zeros((steps, B, 6) if noisy else (0, B, 6))
    for b in noisy:
        v = variants[b]
        Z[:, b, :] = np.random.default_rng(np.random.SeedSequence(v.seed).spawn(2)[1]).normal(0.0, 1.0, (steps, 6))
    delay = setup0.force_sensors[0].delay_samples
    safety = ctrl0.safety
    L_eff, R_eff = safety.effort_limits[:, None], safety.rate_limits[:, None]
    H = np.array(safety._H)[:, None]  # the hard limits H_i [N m]
    B_fast = np.minimum(L_eff, H)  # the fast path's bound min(τ_max,i, H_i)
    rate_on = bool(safety._rate)
    fr2, mr2, fl2 = safety._fr2, safety._mr2, safety._fl2
    act_lim = _limits(setup0.actuators.tau_limits, 2, robot.tau_limits)[:, None]
    q_lo, q_hi = (np.asarray(x, dtype=float)[:, None] for x in robot.q_limits)
    vmax, fmax = float(setup0.velocity_limit), float(setup0.force_limit)
    fstop = math.inf if setup0.contact_force_stop is None else float(setup0.contact_force_stop)
    speed_cap = (sub + 1e-9) * _OMEGA_DT["semi-implicit-euler"] / dt if setup0.substeps == "auto" \
        else np.full(B, math.inf)

    q = np.repeat(np.asarray(setup0.q0, dtype=float)[:, None], B, axis=1)  # (2, B)
    qd = np.zeros((2, B))
    tau0 = np.zeros(2) if setup0.tau0 is None else np.asarray(setup0.tau0, dtype=float)
    applied = np.repeat(tau0[:, None], B, axis=1)
    # the logs, (T, ·, B)
    Q, QD, TC, TA = (np.zeros((steps, 2, B)) for _ in range(4))
    P, CS = np.zeros((steps, 2, B)), np.zeros((steps, 2, B))
    FN, HM = np.zeros((steps, B)), np.zeros((steps, 6, B))
    CE, CR = np.zeros((steps, 2, B), dtype=bool), np.zeros((steps, 2, B), dtype=bool)
    ring = [np.zeros((6, B))] * (delay + 1)  # the sensor's raw readings in S, for its delay line
    esc = _Escapes(B)
    prev: np.ndarray | None = None
    good: np.ndarray | None = None  # the last good reading (6, B), and its norm
    good_n = np.zeros(B)
    t_prev = -math.inf
    report_every = max(1, steps // 100)
    if use_compiled(compiled, "simulate_batched.compiled"):
        from . import _batched_kernel as kern

        arm_params = np.array([arm.L1, arm.c1, arm.c2, arm.d1, arm.d2, arm.gx, arm.gy, arm.rx, arm.ry], dtype=float)
        contact = np.column_stack((k_c, d_c, n0, n1, n2, pnt[:, 0], pnt[:, 1], pz, speed_cap)).astype(float)
        model = np.column_stack((mh1, mh2, Ih1, Ih2)).astype(float)
        Qb, QDb, TCb, TAb, Pb, CSb = (np.zeros((B, steps, 2)) for _ in range(6))
        FNb, HMb = np.zeros((B, steps)), np.zeros((B, steps, 6))
        CEb, CRb = np.zeros((B, steps, 2), dtype=bool), np.zeros((B, steps, 2), dtype=bool)
        esc_step, esc_code = np.zeros(B, dtype=np.int64), np.zeros(B, dtype=np.int64)
        flags = np.array([b in noisy for b in range(B)])
        safety_params = np.array([1.0 if rate_on else 0.0, fr2, mr2, fl2, safety.jump_floor,
                                  safety.force_rate_limit], dtype=float)
        run: Any = kern.run_variants
        with np.errstate(all="ignore"):
            run(arm_params, np.array([m1, m2, I1, I2], dtype=float), model, KMi.astype(float), KD.astype(float),
                KP.astype(float), contact, noise.astype(float), bias.astype(float), Z, flags,
                np.ascontiguousarray(p_d), np.ascontiguousarray(v_d), np.ascontiguousarray(a_d),
                sub.astype(np.int64), dt, int(delay), safety_params, L_eff[:, 0].copy(), R_eff[:, 0].copy(),
                H[:, 0].copy(), B_fast[:, 0].copy(), act_lim[:, 0].copy(), q_lo[:, 0].copy(), q_hi[:, 0].copy(),
                np.array([vmax, fmax, fstop]), q[:, 0].copy(), tau0.astype(float).copy(),
                Qb, QDb, TCb, TAb, Pb, CSb, FNb, HMb, CEb, CRb, esc_step, esc_code)
        escaped: dict[int, tuple[float, str]] = {}
        results_c: list[Result | None] = []
        for b, v in enumerate(variants):
            code = int(esc_code[b])
            if code:
                k = int(esc_step[b])
                escaped[b] = (k * dt + dt if code in kern.ESCAPE_AFTER_STEP else k * dt, kern.REASONS[code - 1])
                results_c.append(None)
            else:
                results_c.append(_result(v, b, dt, steps, Qb, QDb, TCb, TAb, Pb, CSb, FNb, HMb, CEb, CRb))
            if progress is not None:
                progress((b + 1) / B)
        return BatchOutcome(results_c, escaped)
    biasT, noiseT = bias.T.copy(), noise.T.copy()
    with np.errstate(all="ignore"):  # an escaped variant may run to non-finite values, unread
        for k in range(steps):
            t = k * dt
            # 'auto' substeps rise for a joint turning more than ω·dt a physics step
            esc.mark(np.max(np.abs(qd), axis=0) > speed_cap, t, "a joint this fast raises the 'auto' substeps")
            kin = arm.kinematics(q, qd)
            c2, s2 = kin[2], kin[3]
            px, py, J, Jdx, Jdy, vx, vy = arm.tool(kin, qd)
            # the contact: δ = nᵀ(p − point), δ̇ = nᵀ ṗ; f_n = max(0, k δ + d δ̇) for δ > 0
            delta = n0 * (px - pnt[:, 0]) + n1 * (py - pnt[:, 1]) + n2 * pz
            f_n = np.where(delta > 0.0, np.maximum(k_c * delta + d_c * (n0 * vx + n1 * vy), 0.0), 0.0)
            esc.mark(~(np.abs(f_n) <= fmax), t, "a contact force non-finite or beyond sim.force_limit")
            esc.mark(f_n > fstop, t, "a contact force beyond sim.contact_force_stop")
            hx, hy, hz = f_n * n0, f_n * n1, f_n * n2
            # the force sensor: reading r = −Rᵀ h + bias + noise in S, delayed, back to h = −R r in W
            r = np.empty((6, B))
            r[0] = -(c2 * hx + s2 * hy)
            r[1] = -(-s2 * hx + c2 * hy)
            r[2] = -hz
            r[3:] = -0.0
            r += biasT
            if noisy:
                r += Z[k].T * noiseT
            ring = ring[1:] + [r] if delay else [r]
            rd = ring[0] if k >= delay else ring[delay - k]
            h = np.empty((6, B))
            h[0] = -(c2 * rd[0] - s2 * rd[1])
            h[1] = -(s2 * rd[0] + c2 * rd[1])
            h[2] = -rd[2]
            h[3] = -(c2 * rd[3] - s2 * rd[4])
            h[4] = -(s2 * rd[3] + c2 * rd[4])
            h[5] = -rd[5]
            # the sensor guard (a rejected sample, or a force at the limit, leaves the batch)
            hh = h * h
            f2 = hh[0] + hh[1] + hh[2]
            m2s = hh[3] + hh[4] + hh[5]
            ok = (f2 <= fr2) & (m2s <= mr2)
            hn = np.sqrt(f2 + m2s)
            if good is not None:
                allow = safety.jump_floor + safety.force_rate_limit * (t - t_prev)
                near = hn + good_n <= allow
                if not near.all():
                    ok &= near | (np.sum((h - good) ** 2, axis=0) <= allow * allow)
            esc.mark(~ok, t, "the sensor guard rejects a force sample")
            esc.mark(f2 >= fl2, t, "the measured force reaches the safety layer's force limit (safety stop)")
            good, good_n = h, hn
            # the impedance law on the rows x, y: a = p̈_d + K_M⁻¹ (K_D ė + K_P e − f) (eq. 42)
            e0, e1 = p_d[k, :, 0] - px, p_d[k, :, 1] - py
            ed0, ed1 = v_d[k, :, 0] - vx, v_d[k, :, 1] - vy
            dr0 = (KD[:, 0, 0] * ed0 + KD[:, 0, 1] * ed1) + (KP[:, 0, 0] * e0 + KP[:, 0, 1] * e1) - h[0]
            dr1 = (KD[:, 1, 0] * ed0 + KD[:, 1, 1] * ed1) + (KP[:, 1, 0] * e0 + KP[:, 1, 1] * e1) - h[1]
            y0 = a_d[k, :, 0] + (KMi[:, 0, 0] * dr0 + KMi[:, 0, 1] * dr1)
            y1 = a_d[k, :, 1] + (KMi[:, 1, 0] * dr0 + KMi[:, 1, 1] * dr1)
            # α = J⁻¹ (a − J̇q̇) (eq. 10), τ = B̂ α + ĥ + Jᵀ h (eq. 41)
            al0, al1 = _solve2(J[0][0], J[0][1], J[1][0], J[1][1], y0 - Jdx, y1 - Jdy)
            dyn = arm.dynamics(kin, qd, m1, m2, I1, I2)
            M11, M12, M22, hb1, hb2 = dyn if same_model else arm.dynamics(kin, qd, mh1, mh2, Ih1, Ih2)
            T = np.empty((2, B))
            T[0] = (M11 * al0 + M12 * al1) + hb1 + (J[0][0] * h[0] + J[1][0] * h[1] + h[5])
            T[1] = (M12 * al0 + M22 * al1) + hb2 + (J[0][1] * h[0] + J[1][1] * h[1] + h[5])
            # the safety layer's command limits: hard limit, effort clip, rate limit
            esc.mark(~np.all(np.isfinite(T), axis=0), t, "a non-finite torque command")
            esc.mark(np.any(np.abs(T) > H, axis=0), t, "a torque command beyond the hard limit (safety stop)")
            # the layer's fast path returns τ as it is: |τ_i| ≤ min(τ_max,i, H_i) and
            # |τ_i − τ_prev,i| ≤ τ̇_max,i dt (inf where unlimited); else it clips joint by joint
            clean = np.all(np.abs(T) <= B_fast, axis=0)
            dtk = t - t_prev
            if rate_on and prev is not None:
                clean &= np.all(np.abs(T - prev) <= np.where(R_eff < math.inf, R_eff * dtk, math.inf), axis=0)
            if not clean.all():
                X = np.clip(T, -L_eff, L_eff)
                ce = (T > L_eff) | (T < -L_eff)
                cr = np.zeros_like(ce)
                if prev is not None:
                    d = R_eff * dtk
                    cr = (X > prev + d) | (X < prev - d)
                    X = np.where(X > prev + d, prev + d, np.where(X < prev - d, prev - d, X))
                T = np.where(clean, T, X)
                CE[k], CR[k] = ce & ~clean, cr & ~clean
            t_prev, prev = t, T
            # the log row, then the actuators and the physics
            Q[k], QD[k], TA[k], TC[k] = q, qd, applied, T
            P[k, 0], P[k, 1], CS[k, 0], CS[k, 1] = px, py, c2, s2
            FN[k], HM[k] = f_n, h
            applied = np.clip(T, -act_lim, act_lim)
            for j in range(most):
                if j:
                    kin = arm.kinematics(q, qd)
                    px, py, J, Jdx, Jdy, vx, vy = arm.tool(kin, qd)
                    delta = n0 * (px - pnt[:, 0]) + n1 * (py - pnt[:, 1]) + n2 * pz
                    f_n = np.where(delta > 0.0, np.maximum(k_c * delta + d_c * (n0 * vx + n1 * vy), 0.0), 0.0)
                    hx, hy = f_n * n0, f_n * n1
                    dyn = arm.dynamics(kin, qd, m1, m2, I1, I2)
                M11, M12, M22, hb1, hb2 = dyn
                # q̈ = M⁻¹ (τ − Jᵀ h − τ_bias), then semi-implicit Euler
                b1 = (applied[0] - (J[0][0] * hx + J[1][0] * hy)) - hb1
                b2 = (applied[1] - (J[0][1] * hx + J[1][1] * hy)) - hb2
                qdd0, qdd1 = _solve2(M11, M12, M12, M22, b1, b2)
                qd_new = np.stack((qd[0] + dt_phys * qdd0, qd[1] + dt_phys * qdd1))
                q_new = q + dt_phys * qd_new
                if j >= sub.min():  # the variants whose physics steps are done hold their state
                    active = j < sub
                    qd_new, q_new = np.where(active, qd_new, qd), np.where(active, q_new, q)
                q, qd = q_new, qd_new
                esc.mark(np.any((q < q_lo) | (q > q_hi), axis=0), t, "a joint reaches its stop")
            esc.mark(~(np.all(np.isfinite(q), axis=0) & np.all(np.abs(qd) <= vmax, axis=0)), t + dt,
                     "the state diverges")
            if progress is not None and (k % report_every == 0 or k == steps - 1):
                progress((k + 1) / steps)
    # each variant's logs contiguous: (B, T, ·)
    Q, QD, TC, TA, P, CS, HM, CE, CR = (np.ascontiguousarray(np.moveaxis(x, 2, 0))
                                        for x in (Q, QD, TC, TA, P, CS, HM, CE, CR))
    FN = np.ascontiguousarray(FN.T)
    results: list[Result | None] = []
    for b, v in enumerate(variants):
        results.append(None if esc.out[b] else _result(v, b, dt, steps, Q, QD, TC, TA, P, CS, FN, HM, CE, CR))
    return BatchOutcome(results, esc.log)


def _quat_planar(c: np.ndarray, s: np.ndarray) -> np.ndarray:
    """(T, 4) the quaternions of R = [[c, −s, 0], [s, c, 0], [0, 0, 1]] by Shepperd's method,
    branch for branch as :func:`~forcecontrol.spatial.quat_from_matrix` computes them."""
    tr = c + c + 1.0
    w_branch = (tr >= c) & (tr >= 1.0)
    out = np.zeros((c.size, 4))
    w = 0.5 * np.sqrt(np.maximum(1.0 + tr, 0.0))
    fw = 0.25 / w
    zw = (s - -s) * fw
    z = 0.5 * np.sqrt(np.maximum(1.0 - c - c + 1.0, 0.0))
    fz = 0.25 / z
    wz = (s - -s) * fz
    W = np.where(w_branch, w, wz)
    Zc = np.where(w_branch, zw, z)
    nrm = np.sqrt(W * W + 0.0 * 0.0 + 0.0 * 0.0 + Zc * Zc)
    nrm = np.where(W < 0.0, -nrm, nrm)
    out[:, 0] = W / nrm
    out[:, 3] = Zc / nrm
    out[:, 1] = 0.0 / nrm
    out[:, 2] = 0.0 / nrm
    return out


def _result(v: Variant, b: int, dt: float, steps: int, Q, QD, TC, TA, P, CS, FN, HM, CE, CR) -> Result:
    """Variant b's Result, with the columns, units and metadata :class:`~.run_log.RunLog` gives."""
    from .run_log import _columns
    from .simulate import _metadata

    setup = v.setup
    plant = setup.plant
    ctrl: Any = setup.controller
    n = plant.robot.nq
    frame = ctrl.frame
    contact = plant.contacts[0]
    p = np.zeros((steps, 3))
    p[:, :2] = P[b]
    h_true = np.zeros((steps, 6))
    h_true[:, :3] = FN[b][:, None] * v.normal[None, :]
    p_d, _, _, h_d = v.reference
    log = {
        "q": Q[b], "qd": QD[b], "tau_cmd": TC[b], "tau_applied": TA[b],
        "p_d": np.array(p_d), "h_d": np.array(h_d),
        f"p_{frame}": p, f"quat_{frame}": _quat_planar(CS[b, :, 0], CS[b, :, 1]),
        f"h_true_{contact.name}": h_true, f"h_meas_{setup.force_sensors[0].name}": HM[b],
    }
    cols = _columns(log, n)
    ce = np.cumsum(CE[b], axis=0).astype(float)
    cr = np.cumsum(CR[b], axis=0).astype(float)
    labels = tuple(str(i) for i in range(n))
    cols["ctrl.safety.clipped_effort"] = Column(ce, "", labels)
    cols["ctrl.safety.clipped_rate"] = Column(cr, "", labels)
    cols["ctrl.safety.rejected"] = Column(np.zeros((steps, 1)), "", ("0",))
    safety = ctrl.safety
    safety.steps = steps
    safety.clipped_effort[:] = ce[-1]
    safety.clipped_rate[:] = cr[-1]
    meta = _metadata(setup, v.schedule, v.integrator)
    meta["joint_limits"] = plant.joint_limit_metadata(log["q"])
    meta["joint_speeds"] = joint_speed_record(plant.robot.qd_limits, log["qd"])
    meta["safety"] = safety.report()
    return Result(t=np.arange(steps) * dt, columns=cols, metadata=meta, stop=None)


# -- the claims -----------------------------------------------------------------------------
def expm_stack(A: np.ndarray) -> np.ndarray:
    """exp(A) of a stack (B, m, m) of small matrices: the Taylor series to 24 terms of
    A / 2ˢ with ‖A / 2ˢ‖₁ ≤ 1/2, squared s times (truncation below 1e-30 relative before
    the squarings, which ``scipy.linalg.expm``'s Padé approximant matches to round-off;
    tests/sim/test_batched.py)."""
    norm = np.max(np.sum(np.abs(A), axis=-2), axis=-1)
    s = np.maximum(0, np.ceil(np.log2(np.maximum(norm, 1e-300) / 0.5))).astype(int)
    X = A / (2.0 ** s)[:, None, None]
    m = A.shape[-1]
    term = np.broadcast_to(np.eye(m), A.shape).copy()
    total = term.copy()
    for i in range(1, 25):
        term = term @ X / i
        total += term
    for b in range(A.shape[0]):
        for _ in range(int(s[b])):
            total[b] = total[b] @ total[b]
    return total


def linear_responses(t: np.ndarray, K_M: np.ndarray, K_D: np.ndarray, K_P: np.ndarray, U: np.ndarray,
                     e0: np.ndarray) -> np.ndarray:
    """(B, T) outputs e of ``K_M ë + K_D ė + K_P e = u`` from (e0, 0), for B variants at
    once: ``control.forced_response``'s discretisation (the exact exponential of the system
    with u linear between samples: the exponential of the augmented matrix, here by
    :func:`expm_stack`) and its recurrence ``x_{i+1} = A_d x_i + B_d0 u_i + B_d1 u_{i+1}``.

    t: (T,) equally spaced times [s]; K_M, K_D, K_P: (B,) scalars along n [kg, N s/m, N/m];
    U: (B, T) the input [N]; e0: (B,) the initial error [m]."""
    steps = t.shape[0]
    dt = (t[-1] - t[0]) / (steps - 1)
    Bn = U.shape[0]
    # [A dt, B dt, 0; 0, 0, I; 0, 0, 0] with A = [0, 1; −K_P/K_M, −K_D/K_M], B = [0; 1/K_M]
    Maug = np.zeros((Bn, 4, 4))
    Maug[:, 0, 1] = 1.0 * dt
    Maug[:, 1, 0] = (-K_P / K_M) * dt
    Maug[:, 1, 1] = (-K_D / K_M) * dt
    Maug[:, 1, 2] = (1.0 / K_M) * dt
    Maug[:, 2, 3] = 1.0
    E = expm_stack(Maug)
    Ad, Bd1 = E[:, :2, :2], E[:, :2, 3]
    Bd0 = E[:, :2, 2] - Bd1
    x0 = np.array(e0, dtype=float)
    x1 = np.zeros(Bn)
    out = np.zeros((Bn, steps))
    out[:, 0] = x0
    for i in range(1, steps):
        u0, u1 = U[:, i - 1], U[:, i]
        x0, x1 = (Ad[:, 0, 0] * x0 + Ad[:, 0, 1] * x1 + Bd0[:, 0] * u0 + Bd1[:, 0] * u1,
                  Ad[:, 1, 0] * x0 + Ad[:, 1, 1] * x1 + Bd0[:, 1] * u0 + Bd1[:, 1] * u1)
        out[:, i] = x0
    return out


def impedance_claims(scenario: Any, result: Result, e_lin: np.ndarray) -> list[Claim]:
    """The claims of :meth:`_ImpedanceContactTask.claims
    <forcecontrol.scenarios.demos.DemoImpedancePlanar.claims>` on ``result``, given the
    linear-impedance response ``e_lin`` (T,) [m] (:func:`linear_responses`) in place of the
    one ``control.forced_response`` computes there: the same measures, thresholds and texts."""
    from ..scenarios import demos

    _, _, _, _, n, x_s, p_target = scenario.geometry()
    f_pred = demos.predicted_contact_force(scenario.controller.K_Pp, scenario.surface.stiffness, n, p_target, x_s)
    sel = result.t >= result.t[-1] - demos.SETTLE_WINDOW_S
    f = result["h_true_surface"][sel, :3] @ n
    f_ss = float(np.mean(f))
    p = result[f"p_{scenario.frame}"][sel]
    d = p - p_target
    tangential = d - np.outer(d @ n, n)
    e_t = float(np.max(np.linalg.norm(tangential, axis=1)))
    e = (result["p_d"] - result[f"p_{scenario.frame}"]) @ n
    deviation = float(np.max(np.abs(e - e_lin)) / np.ptp(e))
    source = demos.SOURCE
    return [
        Claim.at_most("the contact transient is the linear impedance of eq. 44", deviation, demos.LINEAR_DEV_MAX,
                      what="max |e − e_eq44| along n over the error's range", source=source),
        Claim.within("steady-state force matches the impedance prediction", f_ss, f_pred, rtol=demos.FORCE_RTOL,
                     unit="N", of="the normal force of K_P (p_d − p) = k n nᵀ (p − x_s) at rest (eq. 44)", source=source),
        Claim.at_most("the tool holds its place along the surface", e_t, demos.TANGENTIAL_TOL_M, unit="m",
                      what="max distance along the surface from the commanded point over the settle window",
                      source=source),
    ]


def batch_claims(variants: Sequence[Variant], results: Sequence[Result]) -> tuple[list[list[Claim]], str | None]:
    """Each variant's claims (:func:`impedance_claims`, the linear responses of the whole
    batch at once), and None; or, when the first variant's claims differ from its
    scenario's own ``claims()`` (names, statuses, texts, or a number by more than
    :data:`CLAIM_CHECK_RTOL`), every variant's claims by its scenario's own ``claims()`` and
    the reason."""
    from .._validation import gain_matrix

    if not results:
        return [], None
    t = results[0].t
    Km, Kd, Kp, U, e0 = [], [], [], [], []
    for v, res in zip(variants, results):
        sc = v.scenario
        n = np.asarray(sc.geometry()[4])
        Km.append(n @ gain_matrix(sc.controller.K_Mp, 3, "K_Mp") @ n)
        Kd.append(n @ gain_matrix(sc.controller.K_Dp, 3, "K_Dp") @ n)
        Kp.append(n @ gain_matrix(sc.controller.K_Pp, 3, "K_Pp") @ n)
        U.append(res["h_meas_ft"][:, :3] @ n)
        e0.append(((res["p_d"][0] - res[f"p_{sc.frame}"][0]) @ n))
    e_lin = linear_responses(t, np.array(Km), np.array(Kd), np.array(Kp), np.array(U), np.array(e0))
    claims = [impedance_claims(v.scenario, res, e_lin[b]) for b, (v, res) in enumerate(zip(variants, results))]
    own = variants[0].scenario.claims(results[0], {})
    mismatch = _claims_mismatch(claims[0], own)
    if mismatch is None:
        return claims, None
    return [v.scenario.claims(res, {}) for v, res in zip(variants, results)], \
        f"the batched claims differ from the scenario's ({mismatch}); its own claims() were used"


def _claims_mismatch(a: Sequence[Claim], b: Sequence[Claim]) -> str | None:
    if [(c.name, c.status, c.expected, c.source) for c in a] != [(c.name, c.status, c.expected, c.source) for c in b]:
        return "names, statuses or texts"
    for x, y in zip(a, b):
        if not _close(x.value, y.value):
            return f"{x.name}: {x.value} against {y.value}"
    return None


def _close(x: Any, y: Any) -> bool:
    if isinstance(x, dict) and isinstance(y, dict):
        return x.keys() == y.keys() and all(_close(x[k], y[k]) for k in x)
    if isinstance(x, (list, tuple)) and isinstance(y, (list, tuple)):
        return len(x) == len(y) and all(_close(a, b) for a, b in zip(x, y))
    if isinstance(x, (int, float)) and isinstance(y, (int, float)) and not isinstance(x, bool):
        return x == y or abs(x - y) <= CLAIM_CHECK_RTOL * max(abs(x), abs(y))
    return x == y


__all__ = [
    "BatchOutcome",
    "BatchPlan",
    "MAX_BATCH",
    "NotBatchable",
    "VARIABLE_FIELDS",
    "Variant",
    "batch_claims",
    "expm_stack",
    "impedance_claims",
    "is_variable",
    "linear_responses",
    "plan_batches",
    "planar_impedance_variant",
    "prepared_setup",
    "simulate_batched",
]
