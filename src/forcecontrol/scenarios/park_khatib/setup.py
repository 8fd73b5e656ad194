"""Set-up of the scenarios of Park & Khatib 2005, "Multi-link multi-contact force control for
manipulators": the experiments of §IV on the PUMA 560 (Figs 5–10) and the dynamic consistency of §II-B.

The set-up (§IV-A): 500 Hz servo rate, an input delay of three samples, Q = P_0 = 1e-3 I_6,
the measurement-noise variance R_k estimated on line from the last 50 force samples. Three
contacts, each closed by a Kalman active observer (AOB, eqs 16–31) on its decoupled unit-mass
contact coordinate (eqs 13–15):

- ``link``: a pad on link 3 pressing, normal to the forearm (its x₃ axis), on a fixed frame;
  control point at the contact, force read by a sensor at the pad;
- ``table``: a tool point on the end effector pressing down on a horizontal table;
- ``board``: a second tool point pressing sideways on a vertical board;
  control point of both at the wrist centre (frame ``link6``: the wrist frame of the model is
  fixed on link 3, so its Jacobian would ignore joints 4–6), forces read by one wrist sensor.

Stiffness estimates 6000, 6000 and 3000 N/m (§IV-A). The orientation of the end effector (two
axes: about W's x and z) goes through the null space; the position of the link-3 contact along
the link is held by the joint posture, which acts in the one direction the contacts and the
orientation task leave (the controller's frame task serves one frame, and it serves the end
effector's orientation here; §IV-A holds the link-3 control point along Z₃).

Chosen here (the paper gives no pose or geometry): the forearm hangs vertically
(q = (0, −0.3, 0.3, 0, 0.5, 0) rad), so that joint 4 turns about the vertical and its rotation
slides the tool points along the table and the board (§IV-C); the pad sits 0.2 m down the
forearm, 6 cm in front of its axis; the tool points are 0.1 m beyond the flange and, for the
board, 6 cm to the side and 5 cm beyond it. The contacts start pressed at 5 N. Force sensors:
white noise of 0.05 N and 0.005 N m (a JR3-like sensor), which the on-line R_k sees. K_2 = 20
1/s (the paper gives no value). The designed settling time is the 2 % settling time of 0.23 s
(``control.observers``); measured here with the same definition: the time after the step
after which the true contact force stays within 2 % of the step size of its new set point.

"The paper's mismatches" (§IV-A: near-rigid contacts, an imperfect model): every contact
``stiffness_factor`` = 1.5 times stiffer than its estimate (inside the loop's gain margin of
1.93 k̂), the controller's model 10 % heavier (``RobotModel.scaled_inertia``, its gravity too).
R_k: the paper's sample variance of the last 50 forces, or the first differences of the window
(σ² for white noise). docs/scenarios/park-khatib-*.md give the reading of the paper, the
margins and the measured numbers.
"""

from __future__ import annotations

import math
from dataclasses import dataclass, field, replace
from typing import Any, Callable, ClassVar

import numpy as np

from ..._validation import as_vector, positive
from ...analysis.linear_models import force_loop_open_loop, state_feedback_open_loop
from ...control import (
    ActiveObserver,
    ActiveObserverDesign,
    ContactSpace,
    FrameTask,
    MultiContactForceControl,
    Reference,
    StateFeedbackLoop,
)
from ...control.observers import NOISE_VARIANCE_SOURCES
from ...control.operational import contact_jacobian
from ...environments import LinearSpring, PlaneContact, Stiction
from ...errors import ConfigError
from ...profiles import Hold, Profile, Quintic, Step
from ...robots import puma560
from ...sim import ActuatorSpec, ForceSensorSpec, Plant, SimulationSetup
from ...sim.result import Result
from ...spatial import axis_angle_to_matrix
from ..base import Scenario, SimSettings, register
from ._names import CONTACTS, SOURCE
from .claims import MOVING_WINDOW_S, MovingClaims, NullSpaceClaims, StaticClaims
from .figures import MovingFigures, NullSpaceFigures, StaticFigures, plot_forces

_FRAMES = {"link": "link3_pad", "table": "tool_table", "board": "tool_board"}
_LOOPS = ("aob", "state-feedback")
_PROJECTORS = ("dynamic", "kinematic")

@dataclass(frozen=True)
class _ParkKhatibTask(Scenario):
    """The common set-up of §IV (see the module docstring); subclasses add the set points
    and the orientation motion."""

    sim: SimSettings = field(default_factory=lambda: SimSettings(duration=1.5, control_rate_hz=500.0))
    q0: tuple = (0.0, -0.3, 0.3, 0.0, 0.5, 0.0)  # [rad] the forearm vertical
    pad_on_link3_m: tuple = (0.06, 0.2, 0.0)  # the link-3 contact point, in the link-3 frame
    link_normal_in_link3: tuple = (1.0, 0.0, 0.0)  # x₃: normal to the forearm
    tool_table_on_ee_m: tuple = (0.0, 0.0, 0.1)  # the table's tool point, in the flange frame
    tool_board_on_ee_m: tuple = (0.0, 0.06, 0.05)  # the board's tool point, in the flange frame
    table_normal: tuple = (0.0, 0.0, -1.0)  # into the table (down), in W
    board_normal: tuple = (0.0, -1.0, 0.0)  # into the board, in W
    stiffness_estimates_N_per_m: tuple = (6000.0, 6000.0, 3000.0)  # k_s,1..3 (§IV-A)
    stiffness_factor: tuple = (1.0, 1.0, 1.0)  # true stiffness / estimate, per contact
    model_inertia_scale: float = 1.0  # the controller model's mass and inertia / the robot's
    initial_force_N: float = 5.0
    delay_samples: int = 3  # T_d (§IV-A)
    K_2: float = 20.0  # [1/s] the inner damping of eq. 18 (not given in the paper)
    settling_time_s: float = 0.23  # the designed 2 % settling time (§IV-B)
    damping_ratio: float = 1.0  # ζ of the placed force pair (designed here: the paper states only the settling time)
    Q: float = 1e-3  # Q_k = Q I_6 (§IV-A)
    P0: float = 1e-3  # P_0 = P0 I_6 (§IV-A)
    noise_window: int = 50  # R_k from the last 50 samples (§IV-A)
    noise_variance_min: float = 1e-6  # [N²] R_k's floor until two samples are in (designed here: far below the sensors' σ²)
    noise_variance_from: str = "samples"
    loop: str = "aob"  # "aob" or "state-feedback" (the same estimator and poles without p)
    projector: str = "dynamic"
    force_noise_std_N: float = 0.05
    moment_noise_std_Nm: float = 0.005
    # the null-space tasks (the paper gives no gains; designed here): critically damped at 10 rad/s
    orientation_K_P: float = 100.0  # [1/s²]
    orientation_K_D: float = 20.0  # [1/s]
    posture_K_q: float = 100.0  # [1/s²] holds the link-3 contact along the link; D_q = 2 √K_q (critical)
    friction_mu_s: float = 0.0  # static friction coefficient at every contact
    friction_mu_d: float = 0.0  # sliding friction coefficient
    friction_v_stribeck: float = 0.005  # [m/s]
    friction_v_reg: float = 1e-3  # [m/s] regularisation of the set-valued law
    max_normal_force_N: float = 60.0  # bounds the friction law's slope for the physics step

    def __post_init__(self) -> None:
        super().__post_init__()
        as_vector(self.q0, 6, "q0")
        for name in ("pad_on_link3_m", "link_normal_in_link3", "tool_table_on_ee_m", "tool_board_on_ee_m",
                     "table_normal", "board_normal"):
            v = as_vector(getattr(self, name), 3, name)
            if name.endswith(("normal", "link3")) and np.linalg.norm(v) < 1e-9:
                raise ConfigError(f"{name}: expected a non-zero direction, got {list(v)}")
        for name in ("stiffness_estimates_N_per_m", "stiffness_factor"):
            v = as_vector(getattr(self, name), 3, name)
            if np.any(v <= 0.0):
                raise ConfigError(f"{name}: expected three positive numbers (link, table, board), got {list(v)}")
        for name in ("model_inertia_scale", "initial_force_N", "settling_time_s", "damping_ratio", "noise_variance_min",
                     "friction_v_stribeck", "friction_v_reg", "max_normal_force_N"):
            positive(getattr(self, name), name)
        for name in ("K_2", "Q", "P0", "force_noise_std_N", "moment_noise_std_Nm", "orientation_K_P",
                     "orientation_K_D", "posture_K_q", "friction_mu_s", "friction_mu_d"):
            positive(getattr(self, name), name, allow_zero=True)
        if self.friction_mu_s < self.friction_mu_d:
            raise ConfigError(f"friction_mu_s: expected ≥ friction_mu_d = {self.friction_mu_d}, got {self.friction_mu_s}")
        if isinstance(self.delay_samples, bool) or not isinstance(self.delay_samples, int) or self.delay_samples < 0:
            raise ConfigError(f"delay_samples: expected an integer ≥ 0, got {self.delay_samples!r}")
        if self.loop not in _LOOPS:
            raise ConfigError(f"loop: expected one of {list(_LOOPS)}, got {self.loop!r}")
        if self.projector not in _PROJECTORS:
            raise ConfigError(f"projector: expected one of {list(_PROJECTORS)}, got {self.projector!r}")
        if self.noise_variance_from not in NOISE_VARIANCE_SOURCES:
            raise ConfigError(f"noise_variance_from: expected one of {list(NOISE_VARIANCE_SOURCES)}, "
                              f"got {self.noise_variance_from!r}")
        # bounds the design needs, checked before it allocates (a delay line of delay_samples
        # states) or solves (a settling time of 1e300 s leaves its pole placement singular)
        if not self.settling_time_s < self.sim.duration:
            raise ConfigError(f"settling_time_s: expected less than sim.duration = {self.sim.duration:g} s, "
                              f"got {self.settling_time_s!r}")
        if (self.delay_samples + 5) * self.dt >= self.settling_time_s:
            raise ConfigError(f"delay_samples: expected the delay plus 5 periods ((delay_samples + 5)/control_rate_hz) "
                              f"shorter than settling_time_s = {self.settling_time_s:g} s, got {self.delay_samples:.6g} samples "
                              f"at {self.sim.control_rate_hz:g} Hz")
        # builds the loop design: raises ConfigError naming the field for a bad K_2, settling time…
        self.design("link")

    # -- the pieces --------------------------------------------------------------------
    @property
    def dt(self) -> float:
        return 1.0 / self.sim.control_rate_hz

    def robot(self):
        """The PUMA 560 with the contact frames (translations only: the frames keep their
        link's axes)."""
        return puma560(extra_frames={"link3_pad": ("link3", tuple(self.pad_on_link3_m)),
                                     "tool_table": ("ee", tuple(self.tool_table_on_ee_m)),
                                     "tool_board": ("ee", tuple(self.tool_board_on_ee_m))})

    def estimate(self, contact: str) -> float:
        """k̂_s of a contact [N/m], the stiffness the loop is designed for."""
        return float(self.stiffness_estimates_N_per_m[CONTACTS.index(contact)])

    def true_stiffness(self, contact: str) -> float:
        """The plant's contact stiffness [N/m]."""
        return self.estimate(contact) * float(self.stiffness_factor[CONTACTS.index(contact)])

    def design(self, contact: str, delay_samples: int | None = None) -> ActiveObserverDesign:
        """The AOB design of one contact (eqs 18–31) at the paper's numbers; for a delay of
        ``delay_samples`` periods (default the field's: the design knows the delay it meets)."""
        d = self.delay_samples if delay_samples is None else delay_samples
        return ActiveObserverDesign(self.estimate(contact), self.K_2, self.dt, d, self.settling_time_s,
                                    damping_ratio=self.damping_ratio, Q=self.Q, P0=self.P0,
                                    noise_window=self.noise_window, noise_variance_min=self.noise_variance_min,
                                    noise_variance_from=self.noise_variance_from)

    def linear_models(self) -> dict[str, Any]:
        """Per contact, two open loops broken at the plant input f*, in discrete time:

        - the scenario's force loop (``loop``: the AOB or plain state feedback) with its
          Kalman estimator at the limit gain for a constant R = σ² (``force_noise_std_N``²)
          on the contact's true stiffness
          (:func:`~forcecontrol.analysis.linear_models.force_loop_open_loop`). The runs
          estimate R_k on-line; the margins hold while R_k stays near σ² (R_k from
          differences does; the sample variance rises in transients, and the margins shrink
          as R grows: on the link contact, gain margin 1.05 at R = 0.1 N², unstable at 1 N²);
        - full-state feedback L_r on the design model, ``L(z) = L_r (zI − Φ_r)⁻¹ Γ_r``
          (:func:`~forcecontrol.analysis.linear_models.state_feedback_open_loop`), whose
          closed loop has the poles placed by Ackermann's formula: the design's own loop,
          with far larger margins than the loop with its estimator.

        The force loop's plant is the contact coordinate as the robot realises it: with the
        controller's model ``model_inertia_scale`` heavy, ϑ̈_i = a_i f*_i with a_i the
        diagonal of Λ_c⁻¹ Λ̂_c at q0 (:meth:`acceleration_gains`; the off-diagonal coupling
        between the contacts, below 2 % of the diagonal here, is left out). The design model
        of the second loop is the controller's own, a = 1."""
        out = {}
        gains = self.acceleration_gains()
        R = self.force_noise_std_N ** 2 if self.force_noise_std_N > 0.0 else None
        cls, what = (ActiveObserver, "AOB") if self.loop == "aob" else (StateFeedbackLoop, "plain state feedback")
        for c in CONTACTS:
            d = self.design(c)
            k_true = self.true_stiffness(c)
            R_c = R if R else d.noise_variance_min
            try:
                with np.errstate(all="ignore"):
                    loop = force_loop_open_loop(cls(d), k_true, R_c, gains[c])
            except np.linalg.LinAlgError as exc:  # the limit Kalman gain's Riccati equation: Q = 1e200 or 1e-300
                raise ConfigError(f"Q, force_noise_std_N: the {c} loop's Kalman estimator has no limit gain (its "
                                  f"discrete Riccati equation) for Q = {self.Q!r} and R = {R_c:g} N² "
                                  f"({type(exc).__name__}: {exc})") from None
            mass = (f", model inertia x{self.model_inertia_scale:g}: contact acceleration x{gains[c]:.4g}"
                    if self.model_inertia_scale != 1.0 else "")
            out[f"{c}: {what} force loop with its Kalman estimator (R = {R_c:g} N², true k = {k_true:g} N/m, "
                f"{d.delay_steps} delay samples{mass})"] = loop
            out[f"{c}: full-state feedback L_r on the design model (k_s = {d.k_s:g} N/m, no estimator)"] = \
                state_feedback_open_loop(d.Phi_r, d.Gamma_r, d.L_r, d.dt)
        return out

    def force_loop(self, contact: str, k_true: float, *, delay_samples: int | None = None,
                   acceleration_gain: float | None = None) -> Any:
        """L(z) of one contact's force loop (``loop``: the AOB or plain state feedback, with its
        Kalman estimator at the limit gain for R = σ², ``force_noise_std_N``², or
        ``noise_variance_min`` without noise), broken at the plant input f*, on a contact of
        stiffness k_true [N/m] (:func:`~forcecontrol.analysis.linear_models.force_loop_open_loop`),
        designed for and meeting a delay of ``delay_samples`` periods (default the field's);
        acceleration_gain a [1] default :meth:`acceleration_gains`' for the contact. The first
        loop of :meth:`linear_models`. L is proportional to k_true a (the plant's force is
        k_true times the contact coordinate it accelerates at a f*)."""
        d = self.design(contact, delay_samples)
        R = self.force_noise_std_N ** 2 if self.force_noise_std_N > 0.0 else d.noise_variance_min
        a = self.acceleration_gains()[contact] if acceleration_gain is None else acceleration_gain
        cls = ActiveObserver if self.loop == "aob" else StateFeedbackLoop
        with np.errstate(all="ignore"):
            return force_loop_open_loop(cls(d), k_true, R, a)

    def acceleration_gains(self) -> dict[str, float]:
        """Per contact, the diagonal entry a_i [1] of Λ_c⁻¹ Λ̂_c at q0: the contact
        acceleration the robot realises per unit of commanded f*_i under eq. 13's
        ``F_c = Λ̂_c f* + μ̂_c + p̂_c + f`` with the controller's model (``model_inertia_scale``
        times the links' masses and inertias; the rotors' reflected inertia, M's armature, is
        not scaled, so a_i lies between 1 and the scale), Λ_c = (J_c M⁻¹ J_cᵀ)⁻¹. All 1 with
        an exact model."""
        if self.model_inertia_scale == 1.0:
            return dict.fromkeys(CONTACTS, 1.0)
        g = self.geometry()
        J_c, _ = contact_jacobian(g["spaces"], g["state"])
        frames = ("link3_pad", "link6", "tool_table", "tool_board")
        M_hat = self.robot().scaled_inertia(self.model_inertia_scale).state(g["q0"], np.zeros(6), frames).M
        inverse_inertia = J_c @ np.linalg.solve(g["state"].M, J_c.T)  # Λ_c⁻¹
        model_inertia = np.linalg.inv(J_c @ np.linalg.solve(M_hat, J_c.T))  # Λ̂_c
        a = np.diag(inverse_inertia @ model_inertia)
        return {c: float(a[i]) for i, c in enumerate(CONTACTS)}

    def geometry(self) -> dict[str, Any]:
        """The initial pose: robot, q0, its state, the plane normals n_W per contact, the
        contact spaces of the controller."""
        robot = self.robot()
        q0 = np.asarray(self.q0, dtype=float)
        st = robot.state(q0, np.zeros(6), ("link3_pad", "link6", "tool_table", "tool_board"))
        n_link_local = np.asarray(self.link_normal_in_link3, dtype=float)
        n_link_local = n_link_local / np.linalg.norm(n_link_local)
        normals = {
            "link": st.frame("link3_pad").R @ n_link_local,
            "table": np.asarray(self.table_normal, dtype=float) / np.linalg.norm(self.table_normal),
            "board": np.asarray(self.board_normal, dtype=float) / np.linalg.norm(self.board_normal),
        }
        R6, p6 = st.frame("link6").R, st.frame("link6").p
        offsets = tuple(tuple(R6.T @ (st.frame(f).p - p6)) for f in ("tool_table", "tool_board"))
        spaces = [ContactSpace("link3_pad", ("link",), (tuple(normals["link"]),)),  # the plane's n_W (fixed in W)
                  ContactSpace("link6", ("table", "board"), (tuple(normals["table"]), tuple(normals["board"])),
                               offsets=offsets)]
        return {"robot": robot, "q0": q0, "state": st, "normals": normals, "spaces": spaces}

    @staticmethod
    def joint4_axis(robot, q0: np.ndarray) -> np.ndarray:
        """(3,) joint 4's axis in W at q0: the forearm's axis, link 3's y axis (the model's
        joint 4 frame is link 3's turned by −π/2 about x)."""
        return robot.state(q0, np.zeros(6), ("link3",)).frame("link3").R @ np.array([0.0, 1.0, 0.0])

    def desired_forces(self) -> dict[str, Profile]:  # pragma: no cover - abstract
        raise NotImplementedError

    def turn(self) -> Profile:
        """The angle [rad] of the end effector's turn about joint 4's axis; default none."""
        return Hold()

    def _friction(self):
        if self.friction_mu_s == 0.0 and self.friction_mu_d == 0.0:
            return None
        return Stiction(mu_s=self.friction_mu_s, mu_d=self.friction_mu_d, v_stribeck=self.friction_v_stribeck,
                        v_reg=self.friction_v_reg)

    def build(self) -> SimulationSetup:
        g = self.geometry()
        robot, q0, st, normals = g["robot"], g["q0"], g["state"], g["normals"]
        f0 = self.initial_force_N
        friction = self._friction()
        plant_contacts = [
            PlaneContact(c, _FRAMES[c], normal=normals[c],
                         point=st.frame(_FRAMES[c]).p - normals[c] * f0 / self.true_stiffness(c),
                         law=LinearSpring(self.true_stiffness(c)), friction=friction,
                         max_normal_force=self.max_normal_force_N)
            for c in CONTACTS
        ]
        # the actuators hold the rest torque Γ = g + J_cᵀ f_0 (eq. 5 at rest) until the first
        # command has gone through the delay
        J_c, _ = contact_jacobian(g["spaces"], st)
        tau0 = st.tau_bias + J_c.T @ np.full(3, f0)

        cls = ActiveObserver if self.loop == "aob" else StateFeedbackLoop
        loops = {c: cls(self.design(c)) for c in CONTACTS}
        model = self.robot() if self.model_inertia_scale == 1.0 else self.robot().scaled_inertia(self.model_inertia_scale)
        task = FrameTask("link6", orientation_axes=((1.0, 0.0, 0.0), (0.0, 0.0, 1.0)), K_P=self.orientation_K_P,
                         K_D=self.orientation_K_D, target="reference")
        desired = self.desired_forces()
        ctrl = MultiContactForceControl(model, g["spaces"], loops, desired_forces=desired,
                                        sensors={"link3_pad": "ft_link3", "link6": "ft_wrist"}, frame_task=task,
                                        K_q=self.posture_K_q, projector=self.projector)
        noise = (self.force_noise_std_N,) * 3 + (self.moment_noise_std_Nm,) * 3
        R0 = st.frame("link6").R
        axis = self.joint4_axis(robot, q0)
        turn = self.turn()
        primary = CONTACTS[0]
        n_primary = normals[primary]
        f_primary = desired[primary]

        # the set points change only while the turn moves and at the force steps: each array
        # is kept (read only) and reused while the number it is made from is the same float,
        # its sign included (a −0 and a +0 may make arrays that differ in the signs of zeros)
        kept: dict[str, tuple[float, np.ndarray]] = {}

        def made(key: str, x: float, make: Callable[[float], np.ndarray]) -> np.ndarray:
            entry = kept.get(key)
            if entry is not None and entry[0] == x and math.copysign(1.0, entry[0]) == math.copysign(1.0, x):
                return entry[1]
            value = make(x)
            value.setflags(write=False)
            kept[key] = (x, value)
            return value

        def reference(t: float) -> Reference:
            th, thd, thdd = turn(t)
            fd = f_primary(t)[0]
            return Reference(R_d=made("R_d", th, lambda th: axis_angle_to_matrix(axis, th) @ R0),
                             w_d=made("w_d", thd, lambda thd: axis * thd),
                             wd_d=made("wd_d", thdd, lambda thdd: axis * thdd),
                             h_d=made("h_d", fd, lambda fd: np.concatenate([fd * n_primary, np.zeros(3)])))

        return SimulationSetup(
            plant=Plant(robot, plant_contacts), controller=ctrl, reference=reference, q0=q0, tau0=tau0,
            duration=self.sim.duration, control_rate_hz=self.sim.control_rate_hz, integrator=self.sim.integrator,
            substeps=self.sim.substeps, actuators=ActuatorSpec(delay_samples=self.delay_samples),
            force_sensors=[ForceSensorSpec("ft_link3", "link3_pad", contacts=("link",), noise_std=noise),
                           ForceSensorSpec("ft_wrist", "link6", contacts=("table", "board"), noise_std=noise)],
            seed=self.seed, log_frames=("link6",),
            metadata={"primary": {"contact": primary, "normal": n_primary.tolist(), "frame": _FRAMES[primary],
                                  "t_step": 0.0},
                      "normals": {c: normals[c].tolist() for c in CONTACTS}, "turn_axis": axis.tolist()},
        )

    # -- reading a result --------------------------------------------------------------
    @staticmethod
    def forces(result: Result) -> dict[str, np.ndarray]:
        """contact → (T,) true normal force [N] (along the plane's normal)."""
        normals = result.metadata["normals"]
        return {c: result[f"h_true_{c}"][:, :3] @ np.asarray(normals[c]) for c in CONTACTS}

    def set_points(self, t: np.ndarray) -> dict[str, np.ndarray]:
        desired = self.desired_forces()
        return {c: np.array([desired[c](ti)[0] for ti in t]) for c in CONTACTS}

    def plot_forces(self, runs: dict[str, Result], title: str):
        """The three contact forces against their set points (see :func:`.figures.plot_forces`)."""
        return plot_forces(self, runs, title)


@register
@dataclass(frozen=True)
class ParkKhatibStatic(StaticClaims, StaticFigures, _ParkKhatibTask):
    """Static contact (§IV-B, Figs 5–7): the configuration is held while each desired force
    in turn steps from ``initial_force_N`` to ``step_force_N`` and the other two are held.

    The main run has the paper's mismatches (every contact ``stiffness_factor`` = 1.5 times
    stiffer than estimated, the model ``model_inertia_scale`` = 1.1 heavy) and its R_k, the
    sample variance of the last 50 forces. Companions, each step in a ``companion_spacing_s``
    window: ``exact, R_k from differences`` (no mismatch; R_k from the first differences, σ²
    for white noise), and, stepping the first contact only, ``stiffness mismatch alone``,
    ``model-mass mismatch alone`` (both with the paper's R_k) and ``both mismatches, R_k from
    differences``.

    Claims (:mod:`.claims`): with the exact model each step settles at the designed 0.23 s
    (±10 %) and the held contacts move less than 2 % of the step; with the mismatches the
    steps settle later than designed, the held contacts are disturbed beyond 2 % and recover;
    the lateness comes from the stiffness mismatch meeting the sample-variance R_k (the
    companions tell the causes apart); the force loops are stable on near-rigid contacts
    (a deviation: beyond 1.93 k̂ the loop is unstable). docs/scenarios/park-khatib-static.md
    has the reading and the measured numbers.
    """

    name = "park-khatib-static"
    summary = "PUMA 560, three contacts on two links: each force steps 5 → 15 N in turn; settling and cross-coupling (Figs 5-7)"
    source = f"{SOURCE}, §IV-B, Figs 5-7"

    # the last step's window runs to the run's end: 2 s for the board (with the mismatches its
    # settling time spreads over the sensor noise's seeds: 0.86-1.51 s over seeds 0-99)
    sim: SimSettings = field(default_factory=lambda: SimSettings(duration=4.1, control_rate_hz=500.0))
    stiffness_factor: tuple = (1.5, 1.5, 1.5)
    model_inertia_scale: float = 1.1
    step_force_N: float = 15.0
    first_step_s: float = 0.1
    step_spacing_s: float = 1.0  # [s] from one contact's step to the next (the last one's window: to the run's end)
    companion_spacing_s: float = 0.6  # [s] the companions' windows
    stepped: tuple = CONTACTS  # the contacts whose force steps, one after the other in this order

    def __post_init__(self) -> None:
        super().__post_init__()
        positive(self.step_force_N, "step_force_N")
        if self.step_force_N == self.initial_force_N:
            raise ConfigError("step_force_N: expected a step, got the initial force")
        positive(self.first_step_s, "first_step_s", allow_zero=True)
        for name in ("step_spacing_s", "companion_spacing_s"):
            if positive(getattr(self, name), name) <= self.settling_time_s:
                raise ConfigError(f"{name}: expected more than the designed settling time {self.settling_time_s} s, "
                                  f"got {getattr(self, name)}")
        stepped = tuple(self.stepped) if isinstance(self.stepped, (list, tuple)) else ()
        if not stepped or len(set(stepped)) != len(stepped) or not set(stepped) <= set(CONTACTS):
            raise ConfigError(f"stepped: expected some of {list(CONTACTS)}, each once, got {self.stepped!r}")
        last = self.first_step_s + len(stepped) * self.step_spacing_s
        if self.sim.duration < last - 1e-9:
            raise ConfigError(f"sim.duration: expected at least the {len(stepped)} step windows ({last:g} s), "
                              f"got {self.sim.duration}")

    def step_times(self) -> dict[str, float]:
        """The stepped contacts' step times [s]."""
        return {c: self.first_step_s + k * self.step_spacing_s for k, c in enumerate(self.stepped)}

    def step_windows(self) -> dict[str, tuple[float, float]]:
        """Each stepped contact's window (from, to) [s]: from its step to the next contact's
        step, the last one's to the run's end (``sim.duration``)."""
        times = list(self.step_times().items())
        ends = [t for _, t in times[1:]] + [self.sim.duration]
        return {c: (ts, te) for (c, ts), te in zip(times, ends)}

    def desired_forces(self) -> dict[str, Profile]:
        times = self.step_times()
        return {c: Step(after=self.step_force_N, at=times[c], before=self.initial_force_N) if c in times
                else Hold(self.initial_force_N) for c in CONTACTS}

    def companions(self) -> dict[str, Scenario]:
        """The variants that tell the causes apart, in ``companion_spacing_s`` windows: the
        exact model steps every contact; the three cause variants step the first contact
        only (one window each). None for a run that is itself laid out in companion windows."""
        if self.step_spacing_s == self.companion_spacing_s:
            return {}
        w = self.companion_spacing_s

        def short(stepped: tuple) -> ParkKhatibStatic:
            return replace(self, step_spacing_s=w, stepped=stepped,
                           sim=replace(self.sim, duration=round(self.first_step_s + len(stepped) * w, 9)))

        every, first = tuple(self.stepped), tuple(self.stepped[:1])
        exact_k: dict[str, Any] = {"stiffness_factor": (1.0, 1.0, 1.0)}  # ** into fields of several types
        return {"exact, R_k from differences": replace(short(every), noise_variance_from="differences",
                                                       model_inertia_scale=1.0, **exact_k),
                "stiffness mismatch alone": replace(short(first), model_inertia_scale=1.0),
                "model-mass mismatch alone": replace(short(first), **exact_k),
                "both mismatches, R_k from differences": replace(short(first), noise_variance_from="differences")}


@register
@dataclass(frozen=True)
class ParkKhatibMoving(MovingClaims, MovingFigures, _ParkKhatibTask):
    """Moving contact (§IV-C, Figs 8–10): the three desired forces step from 5 to 15 N, then
    the end effector turns about joint 4's axis (the forearm, vertical here) by
    ``turn_angle_rad`` along a quintic, so that the tool points slide on the table and the
    board and the link-3 contact moves too; every contact has stiction and Coulomb friction
    (Stribeck law, μ_s = 0.3, μ_d = 0.2, wood and aluminium). The paper's mismatches and R_k
    as in ``park-khatib-static``.

    Claims (:mod:`.claims`): the forces are maintained within 10 % of f_d through the motion
    (a deviation: the sliding's start exceeds it); the motion's start disturbs them more than
    the level before it and the rest of the motion; after the motion they are back at their
    level before it; the end effector makes the commanded turn. docs/scenarios/park-khatib-moving.md has the reading
    and the measured numbers.
    """

    name = "park-khatib-moving"
    summary = "PUMA 560: forces step 5 → 15 N, then joint 4 turns and the contacts slide with stiction; forces held (Figs 8-10)"
    source = f"{SOURCE}, §IV-C, Figs 8-10"

    sim: SimSettings = field(default_factory=lambda: SimSettings(duration=2.3, control_rate_hz=500.0))
    stiffness_factor: tuple = (1.5, 1.5, 1.5)
    model_inertia_scale: float = 1.1
    friction_mu_s: float = 0.3
    friction_mu_d: float = 0.2
    step_force_N: float = 15.0
    step_at_s: float = 0.1
    turn_start_s: float = 0.8
    turn_duration_s: float = 1.0
    turn_angle_rad: float = 0.3

    #: the motion's window runs to this long after the turn's end [s]: about one designed
    #: settling time (0.23 s), rounded up
    rejected_after_s: ClassVar[float] = 0.3

    def __post_init__(self) -> None:
        super().__post_init__()
        for name in ("step_force_N", "turn_start_s", "turn_duration_s", "turn_angle_rad"):
            positive(getattr(self, name), name)
        positive(self.step_at_s, "step_at_s", allow_zero=True)
        if self.turn_start_s <= self.step_at_s + self.settling_time_s:
            raise ConfigError(f"turn_start_s: expected after the force step has settled "
                              f"(> {self.step_at_s + self.settling_time_s:g} s), got {self.turn_start_s}")
        end = self.turn_start_s + self.turn_duration_s + self.rejected_after_s + MOVING_WINDOW_S
        if self.sim.duration < end - 1e-9:
            raise ConfigError(f"sim.duration: expected at least the turn plus {self.rejected_after_s:g} s plus the "
                              f"last {MOVING_WINDOW_S * 1e3:g} ms ({end:g} s), got {self.sim.duration}")

    def desired_forces(self) -> dict[str, Profile]:
        return {c: Step(after=self.step_force_N, at=self.step_at_s, before=self.initial_force_N) for c in CONTACTS}

    def turn(self) -> Profile:
        return Quintic(self.turn_angle_rad, self.turn_duration_s, self.turn_start_s)

    def companions(self) -> dict[str, Scenario]:
        """The same run without stiction (μ_s = μ_d), for the stiction's part of the start's
        disturbance (:mod:`.claims`); none where the contacts have no stiction."""
        if self.friction_mu_s > self.friction_mu_d:
            return {"without stiction": replace(self, friction_mu_s=self.friction_mu_d)}
        return {}


#: [rad] the turn of park-khatib-nullspace's companion "without the turn" (a positive angle
#: the Quintic takes; its motion torques are 3e8 times the scenario's smaller)
STILL_TURN_RAD = 1e-9


@register
@dataclass(frozen=True)
class ParkKhatibNullSpace(NullSpaceClaims, NullSpaceFigures, _ParkKhatibTask):
    """Dynamic consistency (§II-B, eq. 10): with an exact model and frictionless contacts,
    the end effector turns about joint 4's axis through the null space while the three forces
    are held at ``initial_force_N``. Claims (:mod:`.claims`): with N_0ᵀ the forces stay
    within 1 % of the same run's without the turn (companion ``without the turn``: the
    motion's effect alone) and the end effector makes the turn; the companion
    ``kinematic projector`` (N = I − J_c⁺ J_c for the motion torque, same everything else)
    disturbs them by more than 10 %."""

    name = "park-khatib-nullspace"
    summary = "PUMA 560: null-space turn leaves the three forces within 1 % with N_0ᵀ; the kinematic projector disturbs them"
    source = f"{SOURCE}, §II-B, eq. 10"

    sim: SimSettings = field(default_factory=lambda: SimSettings(duration=1.2, control_rate_hz=500.0))
    initial_force_N: float = 15.0
    turn_start_s: float = 0.1
    turn_duration_s: float = 0.8
    turn_angle_rad: float = 0.3

    def __post_init__(self) -> None:
        super().__post_init__()
        for name in ("turn_duration_s", "turn_angle_rad"):
            positive(getattr(self, name), name)
        positive(self.turn_start_s, "turn_start_s", allow_zero=True)

    def desired_forces(self) -> dict[str, Profile]:
        return {c: Hold(self.initial_force_N) for c in CONTACTS}

    def turn(self) -> Profile:
        return Quintic(self.turn_angle_rad, self.turn_duration_s, self.turn_start_s)

    def companions(self) -> dict[str, Scenario]:
        """The same run with the kinematic projector, and without the turn (a turn of 1 nrad:
        what the forces do without the motion, against which the motion's effect is read)."""
        out: dict[str, Scenario] = {}
        if self.projector == "dynamic":
            out["kinematic projector"] = replace(self, projector="kinematic")
        out["without the turn"] = replace(self, turn_angle_rad=STILL_TURN_RAD)
        return out
