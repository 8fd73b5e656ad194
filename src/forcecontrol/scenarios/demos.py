"""Demonstration scenarios: impedance control with force measurement on a contact task
(Siciliano & Villani 2000, eqs 41–45), on the Panda (or a robot of one's own, ``urdf``) and
on a planar arm.

The robot starts at rest at ``q0`` (default: its home pose; for a URDF, its zero pose clipped
to the joint limits, which :class:`~forcecontrol.robots.PinocchioRobot` gives), comes down onto
a surface and presses. The controller serves ``task_rows`` of ``[p; orientation]``: by
default the robot model's own rows when it has joints enough for them, else the rows its
joints move (a 3-joint arm in the x-z plane: x, z and the rotation about y).
:func:`demo_summary` says in one line what a demo does, from its fields."""

from __future__ import annotations

from dataclasses import dataclass, field
from functools import cached_property
from pathlib import Path
from typing import Any, ClassVar

import numpy as np

from .._format import si_text
from .._validation import as_vector, gain_matrix, positive, unit_vector
from ..claims import Witness
from ..control import ImpedanceControl
from ..environments import KelvinVoigt, PlaneContact
from ..errors import ConfigError
from ..profiles import Quintic
from ..robots import PinocchioRobot, chiaverini_2link, panda
from ..robots.base import RobotModel
from ..robots.task_rows import ROW_NAMES, default_task_rows
from ..sensing import FTProcessing, ToolLoad, tool_from_model
from ..sim import (
    ForceSensorSpec,
    Plant,
    ReferenceGenerator,
    ReferencePlan,
    SimulationSetup,
)
from ..sim.result import Result
from .base import Claim, Scenario, SimSettings, register

SOURCE = "Siciliano & Villani 2000, eqs 41-45"

#: the window at the end of the run over which the rest state is measured [s]
SETTLE_WINDOW_S = 0.5
#: zero-order-hold allowance of the transient against eq. 44: a few per cent where ω T ≈ 0.07
LINEAR_DEV_MAX = 0.05
#: the rest force of eq. 44 against the surface: 2 % (the sensor noise averages out over the
#: window; the residue of the transient after 1.5 s of rest is far below)
FORCE_RTOL = 0.02
#: "holds its place along the surface": 1 mm
TANGENTIAL_TOL_M = 1e-3
#: the farthest the commanded point may lie beyond the surface (a force the stiffnesses
#: turn into more than this is out of any arm's reach; 1e-300 N/m would ask for 1e301 m)
MAX_TARGET_DEPTH_M = 1.0
#: the bound on a start angle of a joint without limits [rad]
MAX_FREE_ANGLE_RAD = 1e3
#: the start pose is singular where the task rows' Jacobian has a singular value below this
#: fraction of its largest
SINGULAR_RTOL = 1e-9


@dataclass(frozen=True)
class ImpedanceGains:
    """Translational K_Mp [kg], K_Dp [N s/m], K_Pp [N/m]; rotational K_Mo [kg m²],
    K_Do [N m s/rad], K_Po [N m/rad]; null-space posture gains [1/s², 1/s]."""

    K_Mp: Any = 2.0
    K_Dp: Any = 200.0
    K_Pp: Any = 1000.0
    K_Mo: Any = 0.2
    K_Do: Any = 8.0
    K_Po: Any = 40.0
    null_stiffness: float = 25.0
    null_damping: float = 10.0

    def __post_init__(self) -> None:
        for name in ("K_Mp", "K_Dp", "K_Pp", "K_Mo", "K_Do", "K_Po"):
            gain_matrix(getattr(self, name), 3, name)
        positive(self.null_stiffness, "null_stiffness", allow_zero=True)
        positive(self.null_damping, "null_damping", allow_zero=True)


@dataclass(frozen=True)
class Surface:
    """A Kelvin–Voigt surface ``offset_m`` ahead of the tool's start point along ``normal``
    (which points into the surface): stiffness [N/m], damping [N s/m]."""

    normal: tuple = (0.0, 0.0, -1.0)
    offset_m: float = 0.05
    stiffness: float = 10_000.0
    damping: float = 30.0

    def __post_init__(self) -> None:
        unit_vector(self.normal, "normal")
        positive(self.offset_m, "offset_m", allow_zero=True)
        positive(self.stiffness, "stiffness")
        positive(self.damping, "damping", allow_zero=True)


def _within_limits(robot: RobotModel, q0: np.ndarray) -> None:
    """q0 inside the robot's joint limits, and (where a joint has none) |q0| at most
    :data:`MAX_FREE_ANGLE_RAD`: 1e308 rad would leave cos and sin undefined."""
    lower, upper = (np.asarray(b, dtype=float) for b in robot.q_limits)
    lower = np.where(np.isfinite(lower), lower, -MAX_FREE_ANGLE_RAD)
    upper = np.where(np.isfinite(upper), upper, MAX_FREE_ANGLE_RAD)
    bad = np.flatnonzero((q0 < lower) | (q0 > upper))
    if bad.size:
        j = int(bad[0])
        raise ConfigError(f"q0: expected joint positions within the robot's limits, got q0[{j}] = {q0[j]:g} rad "
                          f"outside [{lower[j]:g}, {upper[j]:g}]")


def predicted_contact_force(K_Pp: Any, stiffness: float, normal: np.ndarray, p_d: np.ndarray, x_s: np.ndarray) -> float:
    """Steady state of eq. 44 against an elastic plane: at rest ``K_P (p_d − p) = f`` with
    ``f = k n nᵀ (p − x_s)``, so ``(K_P + k n nᵀ) p = K_P p_d + k n nᵀ x_s`` and the normal
    force is ``k nᵀ (p − x_s)`` [N]."""
    K_P = gain_matrix(K_Pp, 3, "K_Pp")
    N = stiffness * np.outer(normal, normal)
    p = np.linalg.solve(K_P + N, K_P @ p_d + N @ x_s)
    return float(stiffness * normal @ (p - x_s))


def desired_penetration(K_Pp: Any, stiffness: float, normal: np.ndarray, force: float) -> float:
    """How far beyond the surface, along n, to place p_d so that eq. 44 settles at ``force``
    [N] (diagonal-free: the force is linear in that distance, scaled by
    :func:`predicted_contact_force` at 1 m)."""
    unit = predicted_contact_force(K_Pp, stiffness, normal, normal, np.zeros(3))
    return force / unit


@dataclass(frozen=True)
class _ImpedanceContactTask(Scenario):
    """The tool starts at rest at the robot's home pose, comes down onto a surface with a
    quintic approach, and presses with the force the impedance parameters give."""

    sim: SimSettings = field(default_factory=lambda: SimSettings(duration=3.0))
    desired_force_N: float = 10.0
    approach_time_s: float = 1.0
    surface: Surface = field(default_factory=Surface)
    controller: ImpedanceGains = field(default_factory=ImpedanceGains)
    ft_noise_std_N: float = 0.05
    ft_bias_N: float = 0.0  # constant offset of the force sensor on each force axis, in its frame [N]
    ft_delay_s: float = 0.0  # transport delay of the force sensor [s]: a whole number of control periods
    q0: Any = None  # initial joint positions [rad], one per joint, within the limits; None: the robot's home pose
    # the rows of [p; orientation] controlled (0..5 = x, y, z, rx, ry, rz), at most one per joint;
    # None: the robot model's default rows, or the rows its joints move when it has fewer joints
    task_rows: Any = None
    model_mass_scale: float = 1.0  # the controller's model has every link inertia times this
    # the link the force sensor is fixed to (the Panda's flange: "panda_link8"): it then feels the
    # weight of the links beyond it (the hand, 0.73 kg), read from the robot model, which carries
    # that mass; its reading is still expressed at `frame`. "": no tool weight felt (off by default)
    ft_mount: str = ""
    # the sensor's software in the loop (off by default): the bias tared over this many first
    # samples, in free space (0: no tare) ...
    ft_tare_samples: int = 0
    # ... and the tool's weight removed, with its model from the robot model (needs ft_mount)
    ft_compensate_tool: bool = False

    frame: str = ""

    #: what the robot is called in :func:`demo_summary`
    robot_label: ClassVar[str] = "robot"
    #: the control law as :func:`demo_summary` names it
    law_label: ClassVar[str] = "impedance control"

    def field_description(self) -> tuple[str, list[str]]:
        """:func:`demo_summary` of this instance, and the fields it reads."""
        return demo_summary(self), ["urdf", "desired_force_N", "surface.normal", "surface.stiffness", "ft_delay_s",
                                    "ft_bias_N", "ft_mount", "ft_tare_samples", "ft_compensate_tool"]

    def __post_init__(self) -> None:
        super().__post_init__()
        positive(self.desired_force_N, "desired_force_N")
        positive(self.approach_time_s, "approach_time_s")
        positive(self.ft_noise_std_N, "ft_noise_std_N", allow_zero=True)
        if not np.isfinite(self.ft_bias_N):
            raise ConfigError(f"ft_bias_N: expected a finite number, got {self.ft_bias_N!r}")
        positive(self.model_mass_scale, "model_mass_scale")
        self.delay_samples  # validates ft_delay_s
        if not isinstance(self.ft_mount, str):
            raise ConfigError(f"ft_mount: expected the name of a link of the robot, or \"\", got {self.ft_mount!r}")
        n = self.ft_tare_samples
        steps = self.sim.duration * self.sim.control_rate_hz
        if isinstance(n, bool) or not isinstance(n, int) or not 0 <= n < steps:
            raise ConfigError(f"ft_tare_samples: expected a whole number of samples >= 0, fewer than the run's "
                              f"{steps:g} control steps, got {n!r}")
        if not isinstance(self.ft_compensate_tool, bool):
            raise ConfigError(f"ft_compensate_tool: expected true or false, got {self.ft_compensate_tool!r}")
        if self.ft_compensate_tool and not self.ft_mount:
            raise ConfigError("ft_compensate_tool: expected a tool to compensate: set ft_mount (the link the sensor "
                              "is fixed to, e.g. panda_link8), got ft_mount = \"\"")
        rows = self.task_rows
        if rows is not None and (
                not isinstance(rows, (list, tuple)) or not rows or len(set(rows)) != len(rows)
                or not all(isinstance(r, int) and not isinstance(r, bool) and 0 <= r < 6 for r in rows)):
            raise ConfigError(f"task_rows: expected a list of distinct rows 0..5 (x, y, z, rx, ry, rz), got {rows!r}")
        if SETTLE_WINDOW_S >= self.sim.duration:
            raise ConfigError(
                f"sim.duration: expected more than the {SETTLE_WINDOW_S} s settle window, got {self.sim.duration}"
            )

    def robot(self) -> RobotModel:  # pragma: no cover - abstract
        raise NotImplementedError

    @property
    def delay_samples(self) -> int:
        """``ft_delay_s`` in control periods (a ConfigError unless a whole number of them,
        shorter than the run)."""
        positive(self.ft_delay_s, "ft_delay_s", allow_zero=True)
        periods = self.ft_delay_s * self.sim.control_rate_hz
        k = int(round(periods))
        if abs(periods - k) > 1e-6 * max(1.0, periods):
            raise ConfigError(f"ft_delay_s: expected a whole number of control periods (1/sim.control_rate_hz = "
                              f"{1.0 / self.sim.control_rate_hz:g} s), got {self.ft_delay_s:g} s ({periods:.6g} periods)")
        if not self.ft_delay_s < self.sim.duration:
            raise ConfigError(f"ft_delay_s: expected a delay shorter than sim.duration = {self.sim.duration:g} s, "
                              f"got {self.ft_delay_s:g} s")
        return k

    def rows(self) -> tuple[int, ...]:
        """The task rows the controller serves: ``task_rows``, or by default the robot
        model's own (``default_task_rows``) when it has a joint for each, else the rows its
        joints move (:func:`~forcecontrol.robots.task_rows.default_task_rows`)."""
        return self._geometry[7]

    def _task_rows(self, robot: RobotModel, q0: np.ndarray) -> tuple[int, ...]:
        if self.task_rows is not None:
            rows = tuple(int(r) for r in self.task_rows)
            if len(rows) > robot.nq:
                raise ConfigError(f"task_rows: expected at most {robot.nq} rows for the {robot.nq} joints of robot "
                                  f"{robot.name!r}, got {len(rows)}: {list(rows)}")
            return rows
        return default_task_rows(robot, self.frame, q0)

    @cached_property
    def _geometry(self):
        """(robot, q0, p0, R0, n, x_s, p_target, rows) of the task."""
        robot = self.robot()
        q0 = robot.q_home if self.q0 is None else as_vector(self.q0, robot.nq, "q0")
        _within_limits(robot, q0)
        fs = robot.frame_state(q0, np.zeros(robot.nq), self.frame)
        rows = self._task_rows(robot, q0)
        sv = np.linalg.svd(fs.J[list(rows)], compute_uv=False)
        if not sv[-1] > SINGULAR_RTOL * sv[0]:
            where = "the robot's home pose" if self.q0 is None else "q0"
            raise ConfigError(
                f"q0: expected a start pose where the joints move every task row "
                f"({', '.join(ROW_NAMES[r] for r in rows)}), got {where} {np.round(q0, 6).tolist()} rad, singular "
                f"there (smallest singular value {sv[-1]:.2g} of the Jacobian's rows): give q0 away from the singularity")
        n = unit_vector(self.surface.normal, "surface.normal")
        free = [i for i in range(3) if i not in rows]
        if free and np.linalg.norm(n[free]) > 1e-9:
            raise ConfigError(f"surface.normal: expected a direction within the controlled translations "
                              f"({', '.join(ROW_NAMES[r] for r in rows if r < 3)}; task_rows {list(rows)}), "
                              f"got {list(self.surface.normal)}")
        x_s = fs.p + self.surface.offset_m * n
        depth = desired_penetration(self.controller.K_Pp, self.surface.stiffness, n, self.desired_force_N)
        if not (np.isfinite(depth) and abs(depth) <= MAX_TARGET_DEPTH_M):
            raise ConfigError(
                f"desired_force_N, surface.stiffness, controller.K_Pp: {self.desired_force_N:g} N on "
                f"{self.surface.stiffness:g} N/m with K_Pp = {self.controller.K_Pp!r} asks for a commanded point "
                f"{depth:.3g} m beyond the surface (eq. 44); expected at most {MAX_TARGET_DEPTH_M:g} m")
        p_target = x_s + depth * n
        return robot, q0, fs.p, fs.R, n, x_s, p_target, rows

    def tool(self) -> ToolLoad | None:
        """The tool the force sensor feels: the links beyond ``ft_mount``, mass and centre of
        mass in ``frame`` from the robot model (:func:`~forcecontrol.sensing.tool_from_model`);
        None without ``ft_mount``."""
        return tool_from_model(self._geometry[0], self.ft_mount, self.frame, "ft_mount") if self.ft_mount else None

    def processing(self) -> FTProcessing | None:
        """The sensor's software in the loop (tare, tool compensation), or None when off."""
        if not (self.ft_tare_samples or self.ft_compensate_tool):
            return None
        return FTProcessing(tare_samples=self.ft_tare_samples, tool=self.tool() if self.ft_compensate_tool else None)

    def geometry(self):
        """(robot, q0, p0, R0, n, x_s, p_target): the plant robot, its start, the tool's start
        pose, the surface normal and point, and the desired rest point."""
        return self._geometry[:7]

    def build(self) -> SimulationSetup:
        robot, q0, p0, R0, n, x_s, p_target = self.geometry()
        contact = PlaneContact(
            "surface", self.frame, normal=n, point=x_s, law=KelvinVoigt(self.surface.stiffness, self.surface.damping)
        )
        g = self.controller
        ctrl = ImpedanceControl(
            self.robot().scaled_inertia(self.model_mass_scale),  # the controller's own model
            self.frame,
            K_Mp=g.K_Mp,
            K_Dp=g.K_Dp,
            K_Pp=g.K_Pp,
            K_Mo=g.K_Mo,
            K_Do=g.K_Do,
            K_Po=g.K_Po,
            task_rows=self.rows(),
            null_stiffness=g.null_stiffness,
            null_damping=g.null_damping,
        )
        plan = ReferencePlan(
            position_origin=tuple(p0),
            position_terms=((tuple(p_target - p0), Quintic(1.0, self.approach_time_s)),),
            R0=tuple(map(tuple, R0)),
            wrench_origin=tuple(np.concatenate([self.desired_force_N * n, np.zeros(3)])),
        )
        return SimulationSetup(
            plant=Plant(robot, [contact]),
            controller=ctrl,
            reference=ReferenceGenerator(plan),
            q0=q0,
            duration=self.sim.duration,
            control_rate_hz=self.sim.control_rate_hz,
            integrator=self.sim.integrator,
            substeps=self.sim.substeps,
            force_sensors=[ForceSensorSpec("ft", self.frame, noise_std=(self.ft_noise_std_N,) * 3 + (0.0,) * 3,
                                           bias=(self.ft_bias_N,) * 3 + (0.0,) * 3, delay_samples=self.delay_samples,
                                           tool=self.tool(), processing=self.processing())],
            seed=self.seed,
            log_frames=(self.frame,),
            metadata={"primary": {"contact": "surface", "normal": n.tolist(), "frame": self.frame, "t_step": 0.0,
                                  "desired_force_N": self.desired_force_N}},
        )

    def linear_models(self) -> dict:
        """The impedance force loop along the surface normal (S&V 2000, eqs 41–44), as
        :func:`~forcecontrol.analysis.force_loops.setup_force_loop_model` reads it off the
        run: the robot's apparent mass Λ_n along n at q0, the surface's stiffness and
        damping, the control period, the sensor's delay; broken at the measured force. The
        controller's model is taken exact (``model_mass_scale`` is not in it)."""
        from ..analysis.force_loops import setup_force_loop_model

        model = setup_force_loop_model(self.build())
        return {f"impedance force loop along the surface normal (Λ_n at q0), {model.description.rsplit('; ', 1)[-1]}":
                model.open_loop}

    def claims(self, result: Result, companions: dict[str, Result]) -> list[Claim]:
        import control as ct

        _, _, _, _, n, x_s, p_target = self.geometry()
        f_pred = predicted_contact_force(self.controller.K_Pp, self.surface.stiffness, n, p_target, x_s)
        sel = result.t >= result.t[-1] - SETTLE_WINDOW_S
        f = result["h_true_surface"][sel, :3] @ n
        f_ss = float(np.mean(f))
        p = result[f"p_{self.frame}"][sel]
        d = p - p_target  # along the surface the target is where the tool is commanded to stay
        tangential = d - np.outer(d @ n, n)
        e_t = float(np.max(np.linalg.norm(tangential, axis=1)))
        # the whole run against the linear impedance of eq. 44 along n, driven by the measured
        # force: K_M ë + K_D ė + K_P e = f from the initial error at rest
        K_M, K_D, K_Pn = (n @ gain_matrix(getattr(self.controller, k), 3, k) @ n for k in ("K_Mp", "K_Dp", "K_Pp"))
        e = (result["p_d"] - result[f"p_{self.frame}"]) @ n
        f_meas = result["h_meas_ft"][:, :3] @ n
        linear = ct.ss([[0.0, 1.0], [-K_Pn / K_M, -K_D / K_M]], [[0.0], [1.0 / K_M]], [[1.0, 0.0]], 0.0)
        e_lin = ct.forced_response(linear, T=result.t, U=f_meas, X0=[e[0], 0.0]).outputs
        deviation = float(np.max(np.abs(e - e_lin)) / np.ptp(e))
        return [
            Claim.at_most("the contact transient is the linear impedance of eq. 44", deviation, LINEAR_DEV_MAX,
                          what="max |e − e_eq44| along n over the error's range", source=SOURCE),
            Claim.within("steady-state force matches the impedance prediction", f_ss, f_pred, rtol=FORCE_RTOL, unit="N",
                         of="the normal force of K_P (p_d − p) = k n nᵀ (p − x_s) at rest (eq. 44)", source=SOURCE),
            Claim.at_most("the tool holds its place along the surface", e_t, TANGENTIAL_TOL_M, unit="m",
                          what="max distance along the surface from the commanded point over the settle window",
                          source=SOURCE),
        ]


@register
@dataclass(frozen=True)
class DemoImpedancePanda(_ImpedanceContactTask):
    """The Panda comes down onto a table (Kelvin–Voigt, 10 kN/m) and holds 10 N under
    impedance control with force measurement."""

    name = "demo-impedance-panda"
    robot_label = "Panda"
    law_label = "impedance control with force measurement"
    source = SOURCE
    witness_base = {"sim.duration": 2.0}
    witnesses = (
        Witness("the contact transient is the linear impedance of eq. 44", {"model_mass_scale": 1.5},
                "eq. 44 needs the controller's B̂ = B: a 50 % mass (and gravity) error leaves part of the inertia in the loop"),
        Witness("steady-state force matches the impedance prediction", {"ft_bias_N": 1.0},
                "eq. 44 assumes error-free measurement: a 1 N sensor bias shifts the rest force by about that much"),
        Witness("the tool holds its place along the surface",
                {"controller.K_Pp": [[1000.0, 0.0, 300.0], [0.0, 1000.0, 0.0], [300.0, 0.0, 1000.0]]},
                "a stiffness coupling the normal to x turns the pressing force into a displacement along the table"),
    )
    frame: str = "panda_hand_tcp"
    # a URDF file to use instead of the built-in Panda, of any number of joints: it needs `frame`
    # (its tool frame), and takes q0 (default its zero pose clipped to its limits) and task_rows
    urdf: str = ""

    def robot(self) -> RobotModel:
        if self.urdf:
            return PinocchioRobot(self.urdf)
        return panda()


@register
@dataclass(frozen=True)
class DemoImpedancePlanar(_ImpedanceContactTask):
    """A 2-link planar arm presses on a wall ahead of its tip."""

    name = "demo-impedance-planar"
    robot_label = "2-link planar arm"
    source = SOURCE
    witness_base = {"sim.duration": 2.0}
    witnesses = (
        Witness("the contact transient is the linear impedance of eq. 44",
                {"controller.K_Pp": [[1000.0, 300.0, 0.0], [300.0, 1000.0, 0.0], [0.0, 0.0, 1000.0]]},
                "a stiffness coupling x and y moves the tip along the wall as it presses: no longer the 1-D law along n"),
        Witness("steady-state force matches the impedance prediction", {"ft_bias_N": 1.0},
                "eq. 44 assumes error-free measurement: a 1 N sensor bias shifts the rest force by about that much"),
        Witness("the tool holds its place along the surface",
                {"controller.K_Pp": [[1000.0, 300.0, 0.0], [300.0, 1000.0, 0.0], [0.0, 0.0, 1000.0]]},
                "a stiffness coupling the normal to y turns the pressing force into a displacement along the wall"),
    )
    surface: Surface = field(default_factory=lambda: Surface(normal=(1.0, 0.0, 0.0), offset_m=0.05))
    controller: ImpedanceGains = field(
        default_factory=lambda: ImpedanceGains(K_Mp=1.0, K_Dp=150.0, K_Pp=1000.0, null_stiffness=0.0, null_damping=0.0)
    )
    frame: str = "tip"
    q0: Any = (-0.6, 1.6)
    task_rows: Any = (0, 1)

    def robot(self) -> RobotModel:
        return chiaverini_2link()

    def batched_variant(self, cache: dict | None = None):
        """This demo as a variant of the batched simulator, whose variants (of
        :data:`~forcecontrol.sim.batched.VARIABLE_FIELDS`) step together
        (:func:`~forcecontrol.sim.batched.planar_impedance_variant`); raises
        :class:`~forcecontrol.sim.batched.NotBatchable` with the reason where it cannot."""
        from ..sim.batched import planar_impedance_variant

        return planar_impedance_variant(self, cache)


def demo_summary(scenario: _ImpedanceContactTask) -> str:
    """What the demo ``scenario`` does, in one line, every number read from its fields: the
    robot (its label, or the URDF's file name), the desired force [N], the surface (a table,
    a wall or a surface by its normal) and its stiffness, the law, and the force sensor's
    delay, bias, tool and software when it has them. The registered summaries are this line
    at the defaults."""
    urdf = getattr(scenario, "urdf", "")
    robot = f"robot {Path(urdf).name}" if urdf else scenario.robot_label
    n = np.asarray(scenario.surface.normal, dtype=float)
    n = n / np.linalg.norm(n)
    where = "table" if n[2] <= -0.9 else "wall" if abs(n[2]) <= 0.1 else "surface"
    line = (f"{robot} presses {scenario.desired_force_N:g} N on a {si_text(scenario.surface.stiffness, 'N/m', 3)} "
            f"{where} under {scenario.law_label}")
    sensor = [f"{scenario.ft_delay_s * 1e3:g} ms delay"] if scenario.ft_delay_s else []
    sensor += [f"{scenario.ft_bias_N:g} N bias"] if scenario.ft_bias_N else []
    sensor += [f"the weight of the links beyond {scenario.ft_mount} felt"] if scenario.ft_mount else []
    sensor += [f"tared over {scenario.ft_tare_samples} samples"] if scenario.ft_tare_samples else []
    sensor += ["the tool's weight compensated"] if scenario.ft_compensate_tool else []
    return line + (f"; force sensor with {', '.join(sensor)}" if sensor else "")


DemoImpedancePanda.summary = demo_summary(DemoImpedancePanda())
DemoImpedancePlanar.summary = demo_summary(DemoImpedancePlanar())
