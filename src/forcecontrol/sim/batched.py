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

The substeps are each variant's own (:func:`~forcecontrol.sim.simulate.choose_substeps`):
variants that need different numbers go in different batches. What the batched model does
not carry — a sensor sample rejected by the guard, a safety stop, a joint reaching its stop,
a joint so fast that ``"auto"`` substeps would rise, a divergence — ends the variant's batched
run: :func:`simulate_batched` reports it (:attr:`BatchOutcome.escaped`, with the time and the
reason) and the caller runs that variant on the scalar path, which is the reference.

Which variants batch together is decided from the built set-ups (:func:`plan_batches`):
only the parameters of :data:`VARIABLE_FIELDS` may differ within a batch; a point that
differs from the others elsewhere, or a scenario without the batched structure, is refused
with the reason (:class:`NotBatchable`) and runs on the scalar path.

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
import scipy.linalg

from ..claims import Claim
from ..errors import ForceControlError
from .result import Column, Result

if TYPE_CHECKING:  # pragma: no cover
    from ..robots.planar import PlanarArm
    from .simulate import SimulationSetup

#: the dotted fields of the demo that may differ between the variants of one batch: the
#: gains, the surface, the force set point, the approach, the sensor's noise and bias, the
#: controller model's mass error and the seed. Anything else (the robot, its start, the
#: frames, the task rows, durations, rates, integrator, substeps, delay) is structure.
VARIABLE_FIELDS = ("seed", "desired_force_N", "approach_time_s", "surface", "controller", "ft_noise_std_N",
                   "ft_bias_N", "model_mass_scale")
#: the most variants stepped in one array (memory: about 0.2 MB per variant of a 3 s run)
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


def planar_impedance_variant(scenario: Any, reference_cache: dict | None = None) -> Variant:
    """``scenario`` (a demo-impedance-planar) as a :class:`Variant`; :class:`NotBatchable`
    naming what the batched structure lacks."""
    from ..control.impedance import ImpedanceControl
    from ..environments.normal_laws import KelvinVoigt
    from ..environments.plane import PlaneContact
    from ..profiles import Hold
    from ..robots.planar import PlanarArm
    from .actuators import ActuatorSpec
    from .plant import Plant
    from .sensors import EncoderSpec
    from .simulate import _check_run, _SubstepSchedule
    from .trajectories import ReferenceGenerator

    if scenario.companions():
        raise NotBatchable("the scenario has companion runs")
    setup = prepared_setup(scenario)
    plant, ctrl = setup.plant, setup.controller

    def need(ok: bool, what: str) -> None:
        if not ok:
            raise NotBatchable(what)

    need(type(plant) is Plant and isinstance(plant.robot, PlanarArm), "the plant is not a closed-form planar arm")
    robot: PlanarArm = plant.robot  # type: ignore[assignment]
    need(len(plant.contacts) == 1 and not plant.constraints, "the plant has not exactly one contact and no constraint")
    contact = plant.contacts[0]
    need(type(contact) is PlaneContact and type(contact.law) is KelvinVoigt and contact.friction is None
         and type(contact.motion) is Hold and contact.motion.value == 0.0,
         "the contact is not a fixed frictionless Kelvin–Voigt plane")
    need(type(ctrl) is ImpedanceControl and isinstance(ctrl.model, PlanarArm), "the controller is not ImpedanceControl "
         "on a planar model")
    model: PlanarArm = ctrl.model  # type: ignore[assignment]
    rows = tuple(ctrl.rows)
    need(set(rows) <= {0, 1} and len(rows) == robot.nq and ctrl.damping == 0.0,
         f"the task rows {list(rows)} are not the arm's translations, one per joint, undamped")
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
         and np.all(np.asarray(act.torque_scale, dtype=float) == 1.0),
         "the actuators have a rate limit, delay, lag or torque scale")
    need(setup.qd0 is None or not np.any(np.asarray(setup.qd0, dtype=float)), "the robot does not start at rest")
    integrator, dt, steps = _check_run(setup)
    need(integrator == "semi-implicit-euler", f"sim.integrator: {integrator}, the batched plant steps semi-implicit Euler")
    q0 = np.asarray(setup.q0, dtype=float)
    schedule = _SubstepSchedule(plant, q0, dt, integrator, setup.substeps)
    from .sensors import ForceSensor

    sensor = ForceSensor(fspec, dt, np.random.default_rng(0))  # validates the spec; its noise and bias
    tau0 = np.zeros(robot.nq) if setup.tau0 is None else np.asarray(setup.tau0, dtype=float)
    if act.tau_limits == "model":
        act_limits = robot.tau_limits
    elif act.tau_limits is None:
        act_limits = np.full(robot.nq, np.inf)
    else:
        act_limits = np.broadcast_to(np.asarray(act.tau_limits, dtype=float), (robot.nq,))
    s = ctrl.safety
    kin = lambda arm: (arm.lengths.tolist(), arm.com.tolist(), arm.joint_damping.tolist(),  # noqa: E731
                       arm.gravity.tolist(), arm._frames_list[ctrl.frame])
    need(kin(model) == kin(robot), "the controller's model differs from the plant's in more than its masses")
    key = (
        kin(robot), robot.masses.tolist(), robot.inertias.tolist(), [x.tolist() for x in robot.q_limits],
        ctrl.frame, rows, q0.tolist(), tau0.tolist(), dt, steps, integrator, schedule.base, fspec.name,
        fspec.delay_samples, contact.name, np.asarray(act_limits).tolist(), s.effort_limits.tolist(),
        s.rate_limits.tolist(), s.hard_factor, s.sensor_range, s.force_limit, s.force_rate_limit, s.jump_floor,
        setup.velocity_limit, setup.force_limit, setup.contact_force_stop,
    )
    reference = _reference_arrays(plan, steps, dt, reference_cache)
    return Variant(
        scenario=scenario, setup=setup, key=_hashable(key), substeps=schedule.base,
        K_M_inv=np.array(ctrl.K_M_inv), K_D=np.array(ctrl.K_D), K_P=np.array(ctrl.K_P),
        model_masses=model.masses.copy(), model_inertias=model.inertias.copy(),
        contact_k=float(contact.law.k), contact_d=float(contact.law.d), normal=contact.normal.copy(),
        point=contact.point.copy(), noise=sensor.noise.copy(), bias=sensor.bias.copy(), seed=int(setup.seed),
        reference=reference, schedule=schedule, integrator=integrator,
    )


def _hashable(x: Any) -> Any:
    if isinstance(x, (list, tuple)):
        return tuple(_hashable(v) for v in x)
    return x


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
    :data:`VARIABLE_FIELDS`; points whose derived structure still differs (the substeps a
    stiffer surface needs) go in separate batches."""
    if not scenarios:
        return BatchPlan(reason="no points")
    hook = getattr(type(scenarios[0]), "batched_variant", None)
    if hook is None:
        return BatchPlan(reason=f"{type(scenarios[0]).name} has no batched simulator")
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


def _arm_kinematics(q: list[np.ndarray], qd: list[np.ndarray], L: list[float], com: list[float]):
    """The planar closed forms over B: per link i, cos θ_i, sin θ_i, θ̇_i, and the joint
    origins o and their q̈ = 0 accelerations a (lists of n + 1 arrays (B,))."""
    n = len(L)
    cs, ss, tds = [], [], []
    ox, oy, ax, ay = [0.0], [0.0], [0.0], [0.0]
    th: Any = 0.0
    td: Any = 0.0
    for i in range(n):
        th = th + q[i]
        td = td + qd[i]
        c, s = np.cos(th), np.sin(th)
        cs.append(c)
        ss.append(s)
        tds.append(td)
        ox.append(ox[i] + L[i] * c)
        oy.append(oy[i] + L[i] * s)
        w2 = L[i] * td * td
        ax.append(ax[i] - w2 * c)
        ay.append(ay[i] - w2 * s)
    return cs, ss, tds, ox, oy, ax, ay


def _arm_dynamics(kin, qd, com, masses, inertias, damping, gx, gy):
    """M (n × n lists of (B,)) and τ_bias (n of (B,)) of the planar closed forms;
    ``masses``, ``inertias``: per link, a float or (B,)."""
    cs, ss, tds, ox, oy, ax, ay = kin
    n = len(com)
    M: list[list[Any]] = [[0.0] * n for _ in range(n)]
    h: list[Any] = [0.0] * n
    for i in range(n):
        px = ox[i] + com[i] * cs[i]
        py = oy[i] + com[i] * ss[i]
        w2 = com[i] * tds[i] * tds[i]
        acx = ax[i] - w2 * cs[i] - gx
        acy = ay[i] - w2 * ss[i] - gy
        cols = [(oy[j] - py, px - ox[j]) for j in range(i + 1)]
        mi, Ii = masses[i], inertias[i]
        for j in range(i + 1):
            jx, jy = cols[j]
            h[j] = h[j] + mi * (jx * acx + jy * acy)
            for k in range(j, i + 1):
                kx, ky = cols[k]
                M[j][k] = M[j][k] + (mi * (jx * kx + jy * ky) + Ii)
    for j in range(n):
        h[j] = h[j] + damping[j] * qd[j]
        for k in range(j + 1, n):
            M[k][j] = M[j][k]
    return M, h


def _tool(kin, link: int, r: tuple[float, float], qd: list[np.ndarray]):
    """The tool frame's p (x, y), J's rows x, y (n each), J̇q̇ (x, y) and v (x, y) over B."""
    cs, ss, tds, ox, oy, ax, ay = kin
    rx, ry = r
    c, s = cs[link], ss[link]
    wx, wy = c * rx - s * ry, s * rx + c * ry
    px, py = ox[link] + wx, oy[link] + wy
    n = len(qd)
    zero = np.zeros_like(px)
    Jx = [oy[j] - py if j <= link else zero for j in range(n)]
    Jy = [px - ox[j] if j <= link else zero for j in range(n)]
    w2 = tds[link] * tds[link]
    Jdx, Jdy = ax[link] - w2 * wx, ay[link] - w2 * wy
    vx, vy = 0.0, 0.0
    for j in range(n):
        vx = vx + Jx[j] * qd[j]
        vy = vy + Jy[j] * qd[j]
    return c, s, px, py, Jx, Jy, Jdx, Jdy, vx, vy


def _solve(A: list[list[Any]], b: list[Any]) -> list[Any]:
    """x with A x = b for a (1 × 1) or (2 × 2) A of (B,) entries (Cramer's rule)."""
    if len(b) == 1:
        return [b[0] / A[0][0]]
    det = A[0][0] * A[1][1] - A[0][1] * A[1][0]
    return [(b[0] * A[1][1] - A[0][1] * b[1]) / det, (A[0][0] * b[1] - A[1][0] * b[0]) / det]


class _Escapes:
    """The first time and reason each variant leaves the batched model."""

    def __init__(self, size: int) -> None:
        self.out = np.zeros(size, dtype=bool)
        self.log: dict[int, tuple[float, str]] = {}

    def mark(self, mask: np.ndarray, t: float, reason: str) -> None:
        new = np.flatnonzero(mask & ~self.out)
        for i in new.tolist():
            self.log[i] = (t, reason)
        self.out |= mask


def simulate_batched(variants: Sequence[Variant], progress: Callable[[float], None] | None = None) -> BatchOutcome:
    """Run the variants (one structure: equal ``key``) together; each Result as
    :func:`~forcecontrol.sim.simulate` returns it for the variant's set-up (module
    docstring), or an escape where the batched model ends."""
    if not variants:
        return BatchOutcome([], {})
    if len({v.key for v in variants}) != 1:
        raise NotBatchable("simulate_batched: the variants are not of one structure")
    v0 = variants[0]
    setup0 = v0.setup
    robot = setup0.plant.robot
    ctrl0 = setup0.controller
    n, B = robot.nq, len(variants)
    rows = list(ctrl0.rows)
    k_rows = len(rows)
    dt = 1.0 / float(setup0.control_rate_hz)
    steps = int(round(float(setup0.duration) * float(setup0.control_rate_hz)))
    sub = v0.substeps
    dt_phys = dt / sub
    L, com = robot._lengths, robot._com
    damping, gx, gy = robot._damping_list, robot._gx, robot._gy
    link, r_tool = robot._frames_list[ctrl0.frame]
    masses, inertias = robot._masses, robot._inertias
    m_hat = [np.array([v.model_masses[i] for v in variants]) for i in range(n)]
    I_hat = [np.array([v.model_inertias[i] for v in variants]) for i in range(n)]
    col = lambda f: np.array([f(v) for v in variants])  # noqa: E731
    KMi, KD, KP = col(lambda v: v.K_M_inv), col(lambda v: v.K_D), col(lambda v: v.K_P)
    k_c, d_c = col(lambda v: v.contact_k), col(lambda v: v.contact_d)
    nrm, pnt = col(lambda v: v.normal), col(lambda v: v.point)
    noise, bias = col(lambda v: v.noise), col(lambda v: v.bias)
    p_d, v_d, a_d = (np.stack([v.reference[j] for v in variants], axis=1) for j in range(3))  # (T, B, 3)
    # the force sensor's noise: six standard normals a control step from the sensor's own stream
    Z = np.zeros((steps, B, 6))
    for b, v in enumerate(variants):
        if np.any(v.noise > 0):
            seeds = np.random.SeedSequence(v.seed).spawn(2)
            Z[:, b, :] = np.random.default_rng(seeds[1]).normal(0.0, 1.0, (steps, 6))
    delay = setup0.force_sensors[0].delay_samples
    safety = ctrl0.safety
    L_eff, R_eff = safety.effort_limits, safety.rate_limits
    invL = np.array(safety._invL)
    invR = np.array(safety._invR)
    H = np.array(safety._H)
    rate_on = bool(safety._rate)
    fr2, mr2, fl2 = safety._fr2, safety._mr2, safety._fl2
    act = setup0.actuators
    if act.tau_limits == "model":
        act_lim = robot.tau_limits
    elif act.tau_limits is None:
        act_lim = np.full(n, np.inf)
    else:
        act_lim = np.broadcast_to(np.asarray(act.tau_limits, dtype=float), (n,)).copy()
    q_lo, q_hi = (np.asarray(x, dtype=float) for x in robot.q_limits)
    vmax, fmax = float(setup0.velocity_limit), float(setup0.force_limit)
    fstop = math.inf if setup0.contact_force_stop is None else float(setup0.contact_force_stop)
    auto = setup0.substeps == "auto"
    from .simulate import _OMEGA_DT, _MAX_SUBSTEPS

    omega_dt = _OMEGA_DT["semi-implicit-euler"]

    q = [np.full(B, float(x)) for x in np.asarray(setup0.q0, dtype=float)]
    qd = [np.zeros(B) for _ in range(n)]
    tau0 = np.zeros(n) if setup0.tau0 is None else np.asarray(setup0.tau0, dtype=float)
    applied = [np.full(B, float(x)) for x in tau0]
    # the logs, (T, B, ·)
    Q, QD = np.zeros((steps, B, n)), np.zeros((steps, B, n))
    TC, TA = np.zeros((steps, B, n)), np.zeros((steps, B, n))
    P, CS = np.zeros((steps, B, 2)), np.zeros((steps, B, 2))
    FN, HM = np.zeros((steps, B)), np.zeros((steps, B, 6))
    CE, CR = np.zeros((steps, B, n), dtype=bool), np.zeros((steps, B, n), dtype=bool)
    R_hist = np.zeros((steps, B, 6))  # the sensor's raw readings in S, for its delay line
    esc = _Escapes(B)
    prev: list[np.ndarray] | None = None
    good: np.ndarray | None = None  # the last good reading (B, 6) and its norm
    good_n = np.zeros(B)
    t_prev = -math.inf
    report_every = max(1, steps // 100)
    with np.errstate(all="ignore"):  # an escaped variant may run to non-finite values, unread
        for k in range(steps):
            t = k * dt
            if auto:
                speed = np.max(np.abs(np.stack(qd)), axis=0)
                need = np.minimum(np.ceil(speed * dt / omega_dt - 1e-9), _MAX_SUBSTEPS)
                esc.mark(need > sub, t, "a joint this fast raises the 'auto' substeps")
            kin = _arm_kinematics(q, qd, L, com)
            c, s, px, py, Jx, Jy, Jdx, Jdy, vx, vy = _tool(kin, link, r_tool, qd)
            # the contact: δ = nᵀ(p − point), δ̇ = nᵀ ṗ; f_n = max(0, k δ + d δ̇) for δ > 0
            delta = nrm[:, 0] * (px - pnt[:, 0]) + nrm[:, 1] * (py - pnt[:, 1]) + nrm[:, 2] * (0.0 - pnt[:, 2])
            delta_dot = nrm[:, 0] * vx + nrm[:, 1] * vy + nrm[:, 2] * 0.0
            f_n = np.where(delta > 0.0, np.maximum(k_c * delta + d_c * delta_dot, 0.0), 0.0)
            bad_f = ~np.isfinite(f_n) | (np.abs(f_n) > fmax)
            esc.mark(bad_f, t, "a contact force non-finite or beyond sim.force_limit")
            esc.mark(np.abs(f_n) > fstop, t, "a contact force beyond sim.contact_force_stop")
            hx, hy, hz = f_n * nrm[:, 0], f_n * nrm[:, 1], f_n * nrm[:, 2]
            # the force sensor: reading r = −Rᵀ h + bias + noise in S, delayed, back to h = −R r in W
            r = np.empty((B, 6))
            r[:, 0] = -(c * hx + s * hy) + bias[:, 0]
            r[:, 1] = -(-s * hx + c * hy) + bias[:, 1]
            r[:, 2] = -hz + bias[:, 2]
            r[:, 3:] = -0.0 + bias[:, 3:]
            r = r + Z[k] * noise
            R_hist[k] = r
            rd = R_hist[max(k - delay, 0)]
            h = np.empty((B, 6))
            h[:, 0] = -(c * rd[:, 0] - s * rd[:, 1])
            h[:, 1] = -(s * rd[:, 0] + c * rd[:, 1])
            h[:, 2] = -rd[:, 2]
            h[:, 3] = -(c * rd[:, 3] - s * rd[:, 4])
            h[:, 4] = -(s * rd[:, 3] + c * rd[:, 4])
            h[:, 5] = -rd[:, 5]
            # the sensor guard (a rejected sample, or a force at the limit, leaves the batch)
            f2 = h[:, 0] * h[:, 0] + h[:, 1] * h[:, 1] + h[:, 2] * h[:, 2]
            m2 = h[:, 3] * h[:, 3] + h[:, 4] * h[:, 4] + h[:, 5] * h[:, 5]
            ok = (f2 <= fr2) & (m2 <= mr2)
            hn = np.sqrt(f2 + m2)
            if good is not None:
                allow = safety.jump_floor + safety.force_rate_limit * (t - t_prev)
                d2 = np.sum((h - good) ** 2, axis=1)
                ok &= (hn + good_n <= allow) | (d2 <= allow * allow)
            esc.mark(~ok, t, "the sensor guard rejects a force sample")
            esc.mark(ok & (f2 >= fl2), t, "the measured force reaches the safety layer's force limit (safety stop)")
            good, good_n = h, hn
            # the impedance law, eqs 42, 10, 41 on the task rows
            pos, vel = (px, py), (vx, vy)
            e = [p_d[k, :, r_] - pos[r_] for r_ in rows]
            ed = [v_d[k, :, r_] - vel[r_] for r_ in rows]
            drive = []
            for i in range(k_rows):
                kd = KD[:, i, 0] * ed[0]
                kp = KP[:, i, 0] * e[0]
                for j in range(1, k_rows):
                    kd = kd + KD[:, i, j] * ed[j]
                    kp = kp + KP[:, i, j] * e[j]
                drive.append(kd + kp - h[:, rows[i]])
            Jdqd = (Jdx, Jdy)
            rhs = []
            for i in range(k_rows):
                y = KMi[:, i, 0] * drive[0]
                for j in range(1, k_rows):
                    y = y + KMi[:, i, j] * drive[j]
                rhs.append((a_d[k, :, rows[i]] + y) - Jdqd[rows[i]])
            Jrows = [(Jx, Jy)[r_] for r_ in rows]
            alpha = _solve([[Jrows[i][j] for j in range(n)] for i in range(k_rows)], rhs)
            M_hat, h_hat = _arm_dynamics(kin, qd, com, m_hat, I_hat, damping, gx, gy)
            tau = []
            for j in range(n):
                Ma = M_hat[j][0] * alpha[0]
                for i in range(1, n):
                    Ma = Ma + M_hat[j][i] * alpha[i]
                Jth = Jx[j] * h[:, 0] + Jy[j] * h[:, 1] + (h[:, 5] if j <= link else 0.0)
                tau.append(Ma + h_hat[j] + Jth)
            T = np.stack(tau, axis=1)  # (B, n)
            # the safety layer's command limits
            finite = np.all(np.isfinite(T), axis=1)
            esc.mark(~finite, t, "a non-finite torque command")
            esc.mark(np.any(np.abs(T) > H, axis=1), t, "a torque command beyond the hard limit (safety stop)")
            clean = np.max(np.abs(T) * invL, axis=1) <= 1.0
            dtk = t - t_prev
            if rate_on and prev is not None:
                P_prev = np.stack(prev, axis=1)
                clean &= np.max(np.abs(T - P_prev) * invR, axis=1) <= dtk
            if not np.all(clean):
                X = np.clip(T, -L_eff, L_eff)
                ce = (T > L_eff) | (T < -L_eff)
                cr = np.zeros_like(ce)
                if prev is not None:
                    P_prev = np.stack(prev, axis=1)
                    d = R_eff * dtk
                    cr = (X > P_prev + d) | (X < P_prev - d)
                    X = np.where(X > P_prev + d, P_prev + d, np.where(X < P_prev - d, P_prev - d, X))
                T = np.where(clean[:, None], T, X)
                CE[k] = ce & ~clean[:, None]
                CR[k] = cr & ~clean[:, None]
            t_prev = t
            prev = [T[:, j] for j in range(n)]
            # the log row, then the actuators and the physics
            for j in range(n):
                Q[k, :, j], QD[k, :, j], TA[k, :, j] = q[j], qd[j], applied[j]
            TC[k] = T
            P[k, :, 0], P[k, :, 1], CS[k, :, 0], CS[k, :, 1] = px, py, c, s
            FN[k], HM[k] = f_n, h
            applied = [np.clip(T[:, j], -act_lim[j], act_lim[j]) for j in range(n)]
            for jstep in range(sub):
                if jstep > 0:
                    kin = _arm_kinematics(q, qd, L, com)
                    c, s, px, py, Jx, Jy, Jdx, Jdy, vx, vy = _tool(kin, link, r_tool, qd)
                    delta = nrm[:, 0] * (px - pnt[:, 0]) + nrm[:, 1] * (py - pnt[:, 1]) + nrm[:, 2] * (0.0 - pnt[:, 2])
                    delta_dot = nrm[:, 0] * vx + nrm[:, 1] * vy + nrm[:, 2] * 0.0
                    f_n = np.where(delta > 0.0, np.maximum(k_c * delta + d_c * delta_dot, 0.0), 0.0)
                    hx, hy = f_n * nrm[:, 0], f_n * nrm[:, 1]
                M, hb = _arm_dynamics(kin, qd, com, masses, inertias, damping, gx, gy)
                net = [(applied[j] - (Jx[j] * hx + Jy[j] * hy)) - hb[j] for j in range(n)]
                qdd = _solve(M, net) if n <= 2 else None
                assert qdd is not None  # n ≤ 2: the task rows are the arm's translations
                qd = [qd[j] + dt_phys * qdd[j] for j in range(n)]
                q = [q[j] + dt_phys * qd[j] for j in range(n)]
                out_of_range = np.zeros(B, dtype=bool)
                for j in range(n):
                    out_of_range |= (q[j] < q_lo[j]) | (q[j] > q_hi[j])
                esc.mark(out_of_range, t, "a joint reaches its stop")
            qd_arr = np.stack(qd)
            bad = ~np.all(np.isfinite(np.stack(q)), axis=0) | ~np.all(np.isfinite(qd_arr), axis=0) \
                | np.any(np.abs(qd_arr) > vmax, axis=0)
            esc.mark(bad, t + dt, "the state diverges")
            if progress is not None and (k % report_every == 0 or k == steps - 1):
                progress((k + 1) / steps)
    results: list[Result | None] = []
    for b, v in enumerate(variants):
        if esc.out[b]:
            results.append(None)
            continue
        results.append(_result(v, b, dt, steps, Q, QD, TC, TA, P, CS, FN, HM, CE, CR))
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
    plant, ctrl = setup.plant, setup.controller
    n = plant.robot.nq
    frame = ctrl.frame
    contact = plant.contacts[0]
    p = np.zeros((steps, 3))
    p[:, :2] = P[:, b]
    h_true = np.zeros((steps, 6))
    h_true[:, :3] = FN[:, b, None] * v.normal[None, :]
    p_d, _, _, h_d = v.reference
    log = {
        "q": np.ascontiguousarray(Q[:, b]), "qd": np.ascontiguousarray(QD[:, b]),
        "tau_cmd": np.ascontiguousarray(TC[:, b]), "tau_applied": np.ascontiguousarray(TA[:, b]),
        "p_d": np.array(p_d), "h_d": np.array(h_d),
        f"p_{frame}": p, f"quat_{frame}": _quat_planar(CS[:, b, 0], CS[:, b, 1]),
        f"h_true_{contact.name}": h_true, f"h_meas_{setup.force_sensors[0].name}": np.ascontiguousarray(HM[:, b]),
    }
    cols = _columns(log, n)
    ce = np.cumsum(CE[:, b], axis=0).astype(float)
    cr = np.cumsum(CR[:, b], axis=0).astype(float)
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
    meta["safety"] = safety.report()
    return Result(t=np.arange(steps) * dt, columns=cols, metadata=meta, stop=None)


# -- the claims -----------------------------------------------------------------------------
def linear_responses(t: np.ndarray, K_M: np.ndarray, K_D: np.ndarray, K_P: np.ndarray, U: np.ndarray,
                     e0: np.ndarray) -> np.ndarray:
    """(B, T) outputs e of ``K_M ë + K_D ė + K_P e = u`` from (e0, 0), for B variants at
    once: ``control.forced_response``'s discretisation (the exact exponential of the system
    with u linear between samples, ``scipy.linalg.expm`` of the augmented matrix) and its
    recurrence ``x_{i+1} = A_d x_i + B_d0 u_i + B_d1 u_{i+1}``.

    t: (T,) equally spaced times [s]; K_M, K_D, K_P: (B,) scalars along n [kg, N s/m, N/m];
    U: (B, T) the input [N]; e0: (B,) the initial error [m]."""
    steps = t.shape[0]
    dt = (t[-1] - t[0]) / (steps - 1)
    Bn = U.shape[0]
    Ad = np.zeros((Bn, 2, 2))
    Bd0 = np.zeros((Bn, 2))
    Bd1 = np.zeros((Bn, 2))
    cache: dict[tuple, tuple] = {}
    for b in range(Bn):
        key = (float(K_M[b]), float(K_D[b]), float(K_P[b]))
        if key not in cache:
            A = np.array([[0.0, 1.0], [-key[2] / key[0], -key[1] / key[0]]])
            Bm = np.array([[0.0], [1.0 / key[0]]])
            M = np.block([[A * dt, Bm * dt, np.zeros((2, 1))], [np.zeros((1, 3)), np.identity(1)], [np.zeros((1, 4))]])
            E = scipy.linalg.expm(M)
            cache[key] = (E[:2, :2], E[:2, 2] - E[:2, 3], E[:2, 3])
        Ad[b], Bd0[b], Bd1[b] = cache[key]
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
    "impedance_claims",
    "is_variable",
    "linear_responses",
    "plan_batches",
    "planar_impedance_variant",
    "prepared_setup",
    "simulate_batched",
]
