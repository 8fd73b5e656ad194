"""Any URDF as a :class:`RobotModel`, with Pinocchio's rigid-body algorithms."""

from __future__ import annotations

import contextlib
import math
import os
import tempfile
import xml.etree.ElementTree as ET
from pathlib import Path
from typing import Any, Iterable, Mapping, Sequence

import numpy as np
import pinocchio as pin

from .._validation import as_vector, positive
from ..errors import ConfigError, ModelError
from .base import RobotModel, limit_vector
from .state import FrameState, RobotState

_LWA = pin.ReferenceFrame.LOCAL_WORLD_ALIGNED
# Pinocchio's functions of the physics step, bound once (step_origins_by_id, forward_dynamics_at)
_joint_jacobians = pin.computeJointJacobians
_frame_placement = pin.updateFramePlacement
_frame_jacobian = pin.getFrameJacobian
_articulated_body = pin.aba

#: a URDF ``effort`` [N m] at or above this (or 0) is a placeholder for "unknown": URDF
#: demands the attribute, and files without data write 1e6 or more (the PUMA 560's does)
EFFORT_PLACEHOLDER = 1e6
#: a URDF ``velocity`` [rad/s] at or above this (or 0) is a placeholder for "unknown"
VELOCITY_PLACEHOLDER = 1e3
#: default torque-rate limit when none is given: the full effort limit in this time [s]
#: (no rate limit within one 1 kHz control period; URDF has no field for it)
DEFAULT_TAU_RISE_TIME_S = 1e-3


class PinocchioRobot(RobotModel):
    """A fixed-base robot from a URDF, dynamics by Pinocchio.

    Jacobians are geometric and expressed in W at the frame origin (Pinocchio's
    ``LOCAL_WORLD_ALIGNED``); ``J̇q̇`` is the frame's classical acceleration at q̈ = 0.

    Parameters
    ----------
    urdf: a path to a URDF file, or the URDF text itself (starting with ``<``).
    name: a label; default the URDF's robot name.
    joint_damping: (n,) joint viscous friction [N m s/rad]; default the URDF's
        ``<dynamics damping>`` values. Part of the bias torques h.
    coulomb_friction: (n,) joint Coulomb friction magnitudes f_c [N m]; default the URDF's
        ``<dynamics friction>`` values. Not part of h: the plant applies it only with
        ``Plant(..., joint_friction=True)`` (:attr:`joint_coulomb_friction`).
    armature: (n,) rotor inertias reflected to the joints [kg m²], added to M's diagonal;
        default 0.
    gravity: (3,) gravity in W [m/s²]; default (0, 0, −9.81).
    extra_frames: name → (parent frame name, (3,) translation [m] in the parent frame,
        optionally (3,) roll-pitch-yaw [rad]): control points anywhere on any link.
    q_home: (n,) a neutral configuration [rad]; default zeros, clipped to the limits.
    tau_limits: (n,) joint torque limits [N m]; default the URDF's ``effort``.
    qd_limits: (n,) joint velocity limits [rad/s]; default the URDF's ``velocity``.
    tau_rate_limits: (n,) torque-rate limits [N m/s]; default ``tau_limits / 1 ms``
        (:data:`DEFAULT_TAU_RISE_TIME_S`; URDF has no such field).

    Limits are never infinite. The position limits are the URDF's ``lower``/``upper``, which
    must be finite with lower < upper. An ``effort`` or ``velocity`` that is 0 or a
    placeholder (≥ :data:`EFFORT_PLACEHOLDER` N m, ≥ :data:`VELOCITY_PLACEHOLDER` rad/s)
    means "unknown": then ``tau_limits`` / ``qd_limits`` must be given, else a ModelError
    names the joint.

    The URDF's physics is checked at load time (:func:`check_urdf_physics`): a link mass
    that is not finite and positive, an inertia tensor with a negative principal moment or
    breaking the triangle inequality, a joint with lower > upper or non-finite limits is a
    ModelError naming the link or the joint and the value.
    """

    lean_step = True

    def __init__(
        self,
        urdf: str | Path,
        *,
        name: str | None = None,
        joint_damping: Sequence[float] | float | None = None,
        coulomb_friction: Sequence[float] | float | None = None,
        armature: Sequence[float] | float | None = None,
        gravity: Sequence[float] = (0.0, 0.0, -9.81),
        extra_frames: Mapping[str, tuple] | None = None,
        q_home: Sequence[float] | None = None,
        tau_limits: Sequence[float] | float | None = None,
        qd_limits: Sequence[float] | float | None = None,
        tau_rate_limits: Sequence[float] | float | None = None,
    ) -> None:
        # the constructor's keyword arguments, of their several types (scaled_inertia passes them on)
        self._init_args: dict[str, Any] = dict(
            urdf=urdf, name=name, joint_damping=joint_damping, coulomb_friction=coulomb_friction, armature=armature,
            gravity=gravity,
            extra_frames=extra_frames, q_home=q_home, tau_limits=tau_limits, qd_limits=qd_limits,
            tau_rate_limits=tau_rate_limits,
        )
        self.model = _load_urdf(urdf)
        model = self.model
        if model.nv == 0:
            raise ModelError(f"urdf: expected a robot with at least one joint, got none in {model.name!r}")
        if model.nq != model.nv:
            raise ModelError(
                f"urdf: expected only revolute/prismatic joints (nq == nv), got nq = {model.nq}, "
                f"nv = {model.nv} (continuous or floating joints are not supported)"
            )
        self.nq = model.nv
        self.name = name or model.name
        model.gravity.linear = as_vector(gravity, 3, "gravity")
        if joint_damping is None:
            self._damping = np.array(model.damping, dtype=float).copy()
        else:
            self._damping = as_vector(joint_damping, self.nq, "joint_damping")
        if np.any(self._damping < 0):
            raise ConfigError(f"joint_damping: expected non-negative values, got {self._damping.tolist()}")
        self._damped = bool(np.any(self._damping > 0))  # else F q̇ = 0 exactly: the ABA skips it
        if coulomb_friction is None:
            self._coulomb = np.array(model.friction, dtype=float).copy()
        else:
            self._coulomb = as_vector(coulomb_friction, self.nq, "coulomb_friction")
        if np.any(self._coulomb < 0):
            raise ConfigError(f"coulomb_friction: expected non-negative values [N m], got {self._coulomb.tolist()}")
        if armature is not None:
            arm = as_vector(armature, self.nq, "armature")
            if np.any(arm < 0):
                raise ConfigError(f"armature: expected non-negative values, got {arm.tolist()}")
            model.armature = arm
        for fname, spec in (extra_frames or {}).items():
            self._add_frame(fname, spec)
        self.data = model.createData()
        self._frame_ids = {f.name: i for i, f in enumerate(model.frames)}
        self._zeros = np.zeros(self.nq)
        self._last_frames: object = None  # the frames tuple last checked by state()
        # the terms a state computes on first read (RobotState), from the state's own q, q̇
        # (a plain dict, not a mapping proxy: a robot is pickled to worker processes)
        self._terms = {"M": self._inertia_at, "tau_bias": self._bias_at, "g": self._gravity_at}
        lo, hi = np.array(model.lowerPositionLimit), np.array(model.upperPositionLimit)
        joints = [model.names[i] for i in range(1, model.njoints)]
        for j, name_j in enumerate(joints):  # the URDF's text was checked; this is Pinocchio's reading
            if not (math.isfinite(lo[j]) and math.isfinite(hi[j]) and lo[j] < hi[j]):
                raise ModelError(f"urdf: joint {name_j!r}: expected finite position limits with lower < upper, "
                                 f"got lower = {lo[j]:g}, upper = {hi[j]:g}")
        self._q_limits = (lo, hi)
        self._tau_limits = self._urdf_limit(tau_limits, np.array(model.effortLimit, dtype=float), EFFORT_PLACEHOLDER,
                                            "tau_limits", "effort", "N m", joints)
        self._qd_limits = self._urdf_limit(qd_limits, np.array(model.velocityLimit, dtype=float), VELOCITY_PLACEHOLDER,
                                           "qd_limits", "velocity", "rad/s", joints)
        if tau_rate_limits is None:
            self._tau_rate_limits = self._tau_limits / DEFAULT_TAU_RISE_TIME_S
        else:
            self._tau_rate_limits = limit_vector(tau_rate_limits, self.nq, "tau_rate_limits", "N m/s")
        if q_home is None:
            self._q_home = np.clip(np.zeros(self.nq), lo, hi)
        else:
            self._q_home = as_vector(q_home, self.nq, "q_home")
            outside = np.flatnonzero((self._q_home < lo) | (self._q_home > hi))
            if outside.size:
                j = int(outside[0])
                raise ConfigError(f"q_home: expected each joint within its limits, got q_home[{j}] = "
                                  f"{self._q_home[j]:.6g} outside [{lo[j]:.6g}, {hi[j]:.6g}]")

    def _urdf_limit(self, given, urdf_values: np.ndarray, placeholder: float, field: str, attribute: str, unit: str,
                    joints: list[str]) -> np.ndarray:
        """``given`` checked, or the URDF's values where each is known (else a ModelError)."""
        if given is not None:
            return limit_vector(given, self.nq, field, unit)
        unknown = np.flatnonzero(~np.isfinite(urdf_values) | (urdf_values <= 0.0) | (urdf_values >= placeholder))
        if unknown.size:
            j = int(unknown[0])
            raise ModelError(
                f"urdf: joint {joints[j]!r}: {attribute} = {urdf_values[j]:g} {unit} is not a known limit (0 or a "
                f"placeholder >= {placeholder:g}); give PinocchioRobot({field}=...) with the robot's {self.nq} values, one per joint"
            )
        return urdf_values.copy()

    def _add_frame(self, fname: str, spec: tuple) -> None:
        model = self.model
        try:
            parent, translation, *rest = spec
        except (TypeError, ValueError):
            raise ConfigError(
                f"extra_frames[{fname!r}]: expected (parent frame, (x, y, z)[, (roll, pitch, yaw)]), got {spec!r}"
            ) from None
        if not model.existFrame(parent):
            raise ConfigError(
                f"extra_frames[{fname!r}]: parent frame {parent!r} is not in the model; "
                f"known frames are {[f.name for f in model.frames]}"
            )
        if model.existFrame(fname):
            raise ConfigError(f"extra_frames[{fname!r}]: a frame of that name already exists")
        pid = model.getFrameId(parent)
        pf = model.frames[pid]
        t = as_vector(translation, 3, f"extra_frames[{fname!r}] translation")
        rpy = as_vector(rest[0], 3, f"extra_frames[{fname!r}] rpy") if rest else np.zeros(3)
        local = pin.SE3(pin.rpy.rpyToMatrix(rpy), t)
        placement = pf.placement * local
        frame = pin.Frame(fname, pf.parentJoint, pid, placement, pin.FrameType.OP_FRAME)
        model.addFrame(frame)

    # -- RobotModel interface ----------------------------------------------------------
    @property
    def frame_names(self) -> tuple[str, ...]:
        return tuple(self._frame_ids)

    @property
    def joint_damping(self) -> np.ndarray:
        return self._damping.copy()

    @property
    def joint_coulomb_friction(self) -> np.ndarray:
        return self._coulomb.copy()

    @property
    def gravity(self) -> np.ndarray:
        return np.array(self.model.gravity.linear)

    @property
    def q_limits(self) -> tuple[np.ndarray, np.ndarray]:
        return self._q_limits[0].copy(), self._q_limits[1].copy()

    @property
    def tau_limits(self) -> np.ndarray:
        return self._tau_limits.copy()

    @property
    def qd_limits(self) -> np.ndarray:
        return self._qd_limits.copy()

    @property
    def tau_rate_limits(self) -> np.ndarray:
        return self._tau_rate_limits.copy()

    @property
    def q_home(self) -> np.ndarray:
        return self._q_home.copy()

    def frame_id(self, name: str) -> int:
        self.check_frames((name,))
        return self._frame_ids[name]

    def state(self, q: np.ndarray, qd: np.ndarray, frames: Iterable[str] = (), *, dynamics: bool = True) -> RobotState:
        """M, τ_bias, g at (q, q̇) and the kinematics of each frame in ``frames``.

        ``dynamics=True``: M, τ_bias and g now, with the frames, from one ``computeAllTerms``
        (one pass for everything a dynamics controller reads). ``dynamics=False``: only the
        frames now (forward kinematics and the joint Jacobians); M (``crba``), τ_bias
        (``nonLinearEffects`` + F q̇) and g (``computeGeneralizedGravity``) each on first read.
        Every array is a read-only copy: the state can be kept (:meth:`control_state` is
        the same numbers for a law's immediate use, without the copies).
        M is Pinocchio's whole symmetric matrix: its ``crba`` and ``computeAllTerms`` fill
        both triangles (the version floor in pyproject.toml).
        """
        n = self.nq
        # the state's own q, q̇ as floats (one copy each: the caller may change its arrays later)
        q, qd = np.array(q, dtype=float), np.array(qd, dtype=float)
        if q.shape != (n,) or qd.shape != (n,):
            self.check_q_qd(q, qd)  # the ShapeError naming both shapes
        names = frames if frames is self._last_frames else self._remember_frames(frames)
        model, data = self.model, self.data
        M = h = g = None
        if dynamics:
            # M, C q̇ + g, g, the joint placements and Jacobians, and each joint's
            # acceleration at q̈ = 0 (what the frames' J̇q̇ below is read from)
            pin.computeAllTerms(model, data, q, qd)
            # data.M, data.nle and data.g are views of Pinocchio's own buffers, which the next
            # call on this model overwrites in place: the state keeps copies
            M = data.M.copy()
            # C q̇ + g + F q̇; without joint damping F q̇ is exactly zero (for a finite q̇)
            h = data.nle + self._damping * qd if self._damped else data.nle.copy()
            g = data.g.copy()
            M.setflags(write=False)
            h.setflags(write=False)
            g.setflags(write=False)
        elif names:
            pin.forwardKinematics(model, data, q, qd, self._zeros)
            pin.computeJointJacobians(model, data)
        q.setflags(write=False)
        qd.setflags(write=False)
        out: dict[str, FrameState] = {}
        for fname in names:
            fid = self._frame_ids[fname]
            # the placement's homogeneous matrix and the frame Jacobian are fresh arrays that
            # own their memory (returned by value): kept without a copy, made read-only. The
            # classical acceleration's ``.vector`` is a view of a temporary Motion: copied.
            H, J, Jdqd = self._frame_arrays(model, data, fid)
            for a in (H, J, Jdqd):  # H: p and R below are read-only views of it
                a.setflags(write=False)
            v = J.dot(qd)  # np.dot(J, qd), the same function, without its dispatch
            v.setflags(write=False)
            out[fname] = FrameState(H[:3, 3], H[:3, :3], J, Jdqd, v)
        return RobotState.own(q, qd, M, h, g, out, self._terms)

    def control_state(self, q: np.ndarray, qd: np.ndarray, frames: Iterable[str] = ()) -> RobotState:
        """:meth:`state` at (q, q̇) (``dynamics=True``), the same numbers, for a control law's
        own use within one control step (the control laws' ``compute``): nothing is copied
        or made read-only. M, g (and τ_bias without joint damping) are views of Pinocchio's
        buffers, which the next call on this model overwrites in place; q and q̇ are the
        caller's arrays (when they are float vectors). Read it at once and keep nothing of
        it; :meth:`state` makes a state that can be kept. A subclass that redefines
        :meth:`state` gets its :meth:`state`.
        """
        if type(self).state is not PinocchioRobot.state:  # a subclass's model error or fault
            return self.state(q, qd, frames)
        n = self.nq
        q, qd = np.asarray(q, dtype=float), np.asarray(qd, dtype=float)
        if q.shape != (n,) or qd.shape != (n,):
            self.check_q_qd(q, qd)  # the ShapeError naming both shapes
        names = frames if frames is self._last_frames else self._remember_frames(frames)
        model, data = self.model, self.data
        pin.computeAllTerms(model, data, q, qd)
        # data.M is Eigen's column-major M; M is exactly symmetric (computeAllTerms copies
        # one triangle onto the other, tests/test_panda_speed_state.py), so its transpose
        # view is M with the row-major layout of state()'s copy: the same bytes and strides,
        # hence the same BLAS kernel and bits in M @ x
        M = data.M.T
        h = data.nle + self._damping * qd if self._damped else data.nle
        out: dict[str, FrameState] = {}
        for fname in names:
            out[fname] = self._frame_now(model, data, self._frame_ids[fname], qd)
        return RobotState.own(q, qd, M, h, data.g, out, self._terms)

    def law_arrays(self, q: np.ndarray, qd: np.ndarray, frame: str) -> tuple[np.ndarray, ...] | None:
        """Pinocchio's arrays at (q [rad], q̇ [rad/s]) (float vectors of n entries) for a
        compiled law's immediate use (``ImpedanceControl.compiled``): (M [kg m²], C q̇ + g
        [N m], F (n,) the joint damping [N m s/rad] (τ_bias = C q̇ + g + F q̇), H (4, 4) the
        placement of ``frame`` (a checked name) in W [m], J (6, n), J̇q̇ (6,) [m/s², rad/s²]),
        the numbers of :meth:`state`'s M, τ_bias and frame. M and C q̇ + g are views of
        Pinocchio's buffers, which the next call on this model overwrites, F the model's own
        (not to be written); nothing else is computed. None for a subclass that redefines
        :meth:`state` (the law reads its state)."""
        if type(self).state is not PinocchioRobot.state:  # a subclass's model error or fault
            return None
        model, data = self.model, self.data
        pin.computeAllTerms(model, data, q, qd)
        H, J, Jdqd = self._frame_arrays(model, data, self._frame_ids[frame])
        return data.M, data.nle, self._damping, H, J, Jdqd

    def _frame_now(self, model, data, fid: int, qd: np.ndarray) -> FrameState:
        """The kinematics of frame ``fid`` from ``data`` (joint placements, Jacobians and
        accelerations computed), of :meth:`_frame_arrays`."""
        H, J, Jdqd = self._frame_arrays(model, data, fid)
        return FrameState(H[:3, 3], H[:3, :3], J, Jdqd, J.dot(qd))  # np.dot(J, qd) without its dispatch

    def _frame_arrays(self, model, data, fid: int) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
        """(H (4, 4), J (6, n), J̇q̇ (6,)) of frame ``fid`` in W from ``data``: the placement's
        matrix and the Jacobian are fresh arrays (returned by value), the classical
        acceleration a copy of a temporary's view."""
        H = pin.updateFramePlacement(model, data, fid).homogeneous
        J = pin.getFrameJacobian(model, data, fid, _LWA)
        if self.nq == 1:
            J = J.reshape(6, 1)  # (6,) for one joint
        Jdqd = pin.getFrameClassicalAcceleration(model, data, fid, _LWA).vector.copy()
        return H, J, Jdqd

    def step_frames(self, q: np.ndarray, qd: np.ndarray, frames: tuple[str, ...]) -> dict[str, FrameState]:
        """The kinematics of ``frames`` (checked names) at (q, q̇), the same numbers as
        :meth:`state`'s frames, for the plant's own use within one physics step: nothing is
        copied or made read-only, and nothing else is computed (no M, τ_bias, g, no state)."""
        model, data = self.model, self.data
        pin.forwardKinematics(model, data, q, qd, self._zeros)
        pin.computeJointJacobians(model, data)
        return {fname: self._frame_now(model, data, self._frame_ids[fname], qd) for fname in frames}

    def step_origins(self, q: np.ndarray, qd: np.ndarray,
                     frames: tuple[str, ...]) -> dict[str, tuple[np.ndarray, np.ndarray, np.ndarray]]:
        """name → (p, J, v = J q̇) of ``frames`` (checked names) at (q, q̇), :meth:`step_frames`'
        numbers, for the plant's own use within one physics step: the joint placements and
        Jacobians alone (``computeJointJacobians`` at q: neither the joint velocities nor
        their accelerations, which only J̇q̇ reads; its placements are forward kinematics'
        own, the same operations), then each frame's placement and Jacobian; nothing for no
        frames (a robot in free motion: the articulated-body algorithm computes its own)."""
        out: dict[str, tuple[np.ndarray, np.ndarray, np.ndarray]] = {}
        if not frames:
            return out
        model, data = self.model, self.data
        pin.computeJointJacobians(model, data, q)
        for fname in frames:
            fid = self._frame_ids[fname]
            p = pin.updateFramePlacement(model, data, fid).translation  # a fresh array (a copy of the placement's)
            J = pin.getFrameJacobian(model, data, fid, _LWA)
            if self.nq == 1:
                J = J.reshape(6, 1)  # (6,) for one joint
            out[fname] = (p, J, J.dot(qd))  # np.dot's product without its dispatch
        return out

    def lean_origin_ids(self, frames: tuple[str, ...]) -> tuple[int, ...] | None:
        """The model's frame ids of ``frames`` (checked names), for :meth:`step_origins_by_id`;
        None where a subclass redefines :meth:`step_origins` (its numbers are its own: the
        plant then steps on them)."""
        if type(self).step_origins is not PinocchioRobot.step_origins:
            return None
        return tuple(self._frame_ids[fname] for fname in frames)

    def step_origins_by_id(self, q: np.ndarray, qd: np.ndarray,
                           frame_ids: tuple[int, ...]) -> list[tuple[np.ndarray, np.ndarray, np.ndarray]]:
        """:meth:`step_origins` of the frames of ``frame_ids`` (:meth:`lean_origin_ids`) at
        (q [rad], q̇ [rad/s]), float vectors of n entries: (p [m], J (6, n), v = J q̇ [m/s,
        rad/s]) of each frame, in W, listed in the order of the ids. The same Pinocchio calls
        and products in the same order (the joint Jacobians at q, then each frame's placement
        and Jacobian), hence the same numbers, without the names and their dict: the plant's
        lean Euler step (``Plant._euler_at_origins``), every physics step. No ids: nothing
        computed, an empty list."""
        out: list[tuple[np.ndarray, np.ndarray, np.ndarray]] = []
        if not frame_ids:
            return out
        model, data = self.model, self.data
        _joint_jacobians(model, data, q)
        for fid in frame_ids:
            p = _frame_placement(model, data, fid).translation  # a fresh array (a copy of the placement's)
            J = _frame_jacobian(model, data, fid, _LWA)
            if self.nq == 1:
                J = J.reshape(6, 1)  # (6,) for one joint
            out.append((p, J, J.dot(qd)))  # np.dot's product without its dispatch
        return out

    def forward_dynamics_at(self, q: np.ndarray, qd: np.ndarray, tau: np.ndarray) -> np.ndarray:
        """:meth:`forward_dynamics` at (q [rad], q̇ [rad/s]) without a state: q̈ [rad/s²] of
        the net joint torque τ [N m] (float vectors of n entries) by the articulated-body
        algorithm on τ − F q̇."""
        if self._damped:
            tau = tau - self._damping * qd
        return _articulated_body(self.model, self.data, q, qd, tau)

    def _remember_frames(self, frames: Iterable[str]) -> tuple[str, ...]:
        """``frames`` checked (:meth:`check_frames`); the tuple is remembered, so that the
        same tuple asked again (a controller's ``frames``, every step) is not checked again."""
        names = self.check_frames(frames)
        self._last_frames = names
        return names

    def _inertia_at(self, q: np.ndarray, qd: np.ndarray) -> np.ndarray:
        """M(q) [kg m²] (CRBA; both triangles filled)."""
        return pin.crba(self.model, self.data, q).copy()

    def _bias_at(self, q: np.ndarray, qd: np.ndarray) -> np.ndarray:
        """τ_bias(q, q̇) = C(q, q̇) q̇ + g(q) + F q̇ [N m]."""
        return pin.nonLinearEffects(self.model, self.data, q, qd) + self._damping * qd

    def _gravity_at(self, q: np.ndarray, qd: np.ndarray) -> np.ndarray:
        """g(q) [N m]."""
        return pin.computeGeneralizedGravity(self.model, self.data, q).copy()

    def forward_dynamics(self, state: RobotState, tau: np.ndarray) -> np.ndarray:
        """q̈ = M⁻¹ (τ − h) [rad/s²] by Featherstone's articulated-body algorithm
        (Pinocchio's ``aba`` on τ − F q̇: O(n), neither M nor h formed)."""
        tau = np.asarray(tau, dtype=float)
        if self._damped:
            tau = tau - self._damping * state.qd
        return pin.aba(self.model, self.data, state.q, state.qd, tau)

    def scaled_inertia(self, factor: float) -> "PinocchioRobot":
        f = positive(factor, "mass scale")
        args = dict(self._init_args)
        urdf = args.pop("urdf")
        args["name"] = f"{self.name} (inertia x{f:g})"
        copy = PinocchioRobot(urdf, **args)
        for i in range(1, copy.model.njoints):
            I = copy.model.inertias[i]
            copy.model.inertias[i] = pin.Inertia(I.mass * f, I.lever, I.inertia * f)
        copy.data = copy.model.createData()
        return copy

    def potential_energy(self, q: np.ndarray) -> float:
        q, _ = self.check_q_qd(q, self._zeros)
        return float(pin.computePotentialEnergy(self.model, self.data, q))


def _floats(element, names: Sequence[str], default: str | None, where: str) -> list[float]:
    out = []
    for a in names:
        raw = element.get(a, default)
        if raw is None:
            raise ModelError(f"urdf: {where}: the attribute {a!r} is missing")
        try:
            out.append(float(raw))
        except ValueError:
            raise ModelError(f"urdf: {where}: {a} = {raw!r} is not a number") from None
    return out


def check_urdf_physics(text: str) -> None:
    """Check the physics of a URDF's text; a ModelError names the link or joint and value.

    - every ``<inertial>``: a finite mass > 0 [kg]; a finite inertia tensor about the centre
      of mass [kg m²] whose principal moments are ≥ 0 (positive semi-definite: the zero
      tensor of a point mass is allowed) and obey the triangle inequality I₁ + I₂ ≥ I₃ (a
      rigid body's density cannot give anything else; tolerance 1e-9 of the trace);
    - every revolute or prismatic joint: finite ``lower``, ``upper`` (URDF's default 0),
      ``effort`` and ``velocity`` ≥ 0, and lower < upper.

    Pinocchio's parser reads a mass of ``nan`` as 0 (it drops the whole inertial) and takes
    lower > upper as it comes; hence these checks on the text itself. Text that is not XML
    is left to the parser, which names its own error.
    """
    try:
        root = ET.fromstring(text)
    except ET.ParseError:
        return
    for link in root.iter("link"):
        lname = link.get("name", "?")
        inertial = link.find("inertial")
        if inertial is None:
            continue  # a massless frame
        mass_el = inertial.find("mass")
        if mass_el is None:
            raise ModelError(f"urdf: link {lname!r}: an <inertial> without <mass>")
        (m,) = _floats(mass_el, ("value",), None, f"link {lname!r} mass")
        if not (math.isfinite(m) and m > 0.0):
            raise ModelError(f"urdf: link {lname!r}: mass = {m:g} kg; expected a finite mass > 0")
        inertia_el = inertial.find("inertia")
        if inertia_el is None:
            raise ModelError(f"urdf: link {lname!r}: an <inertial> without <inertia>")
        ixx, ixy, ixz, iyy, iyz, izz = _floats(inertia_el, ("ixx", "ixy", "ixz", "iyy", "iyz", "izz"), "0",
                                               f"link {lname!r} inertia")
        I = np.array([[ixx, ixy, ixz], [ixy, iyy, iyz], [ixz, iyz, izz]])
        if not np.all(np.isfinite(I)):
            raise ModelError(f"urdf: link {lname!r}: inertia {I.tolist()} kg m² has non-finite entries")
        e = np.linalg.eigvalsh(I)
        tol = 1e-9 * max(float(np.sum(np.abs(e))), 1e-300)
        if e[0] < -tol:
            raise ModelError(f"urdf: link {lname!r}: inertia (ixx {ixx:g}, iyy {iyy:g}, izz {izz:g}, ixy {ixy:g}, "
                             f"ixz {ixz:g}, iyz {iyz:g}) kg m² is not positive semi-definite: principal moments "
                             f"{[float(f'{x:.6g}') for x in e]}")
        if e[0] + e[1] < e[2] - tol:
            raise ModelError(f"urdf: link {lname!r}: principal moments {[float(f'{x:.6g}') for x in e]} kg m² break "
                             f"the triangle inequality I1 + I2 >= I3 (no rigid body has this inertia)")
    for joint in root.iter("joint"):
        jname, kind = joint.get("name", "?"), joint.get("type", "")
        if kind not in ("revolute", "prismatic"):
            continue
        limit = joint.find("limit")
        if limit is None:
            continue  # the parser refuses it, naming the joint
        lower, upper = _floats(limit, ("lower", "upper"), "0", f"joint {jname!r} limit")
        effort, velocity = _floats(limit, ("effort", "velocity"), "0", f"joint {jname!r} limit")
        for label, v in (("lower", lower), ("upper", upper), ("effort", effort), ("velocity", velocity)):
            if not math.isfinite(v):
                raise ModelError(f"urdf: joint {jname!r}: {label} = {v:g} is not finite; expected a finite limit")
        if lower > upper:
            raise ModelError(f"urdf: joint {jname!r}: lower = {lower:g} > upper = {upper:g}; expected lower < upper")
        if lower == upper:
            raise ModelError(f"urdf: joint {jname!r}: lower = upper = {lower:g} leaves the joint no range (URDF's "
                             "default when <limit> gives no lower and upper); expected lower < upper")
        for label, v in (("effort", effort), ("velocity", velocity)):
            if v < 0.0:
                raise ModelError(f"urdf: joint {jname!r}: {label} = {v:g} is negative; expected a limit >= 0")


def _load_urdf(urdf: str | Path) -> "pin.Model":
    text = str(urdf)
    is_xml = text.lstrip().startswith("<")
    if not is_xml and not Path(text).is_file():
        raise ModelError(f"urdf: expected a URDF file or URDF text, got {text!r} (no such file)")
    try:
        check_urdf_physics(text if is_xml else Path(text).read_text(encoding="utf-8"))
    except UnicodeDecodeError:
        raise ModelError(f"urdf: {text!r} is not UTF-8 text") from None
    with _captured_stderr() as captured:
        try:
            model = pin.buildModelFromXML(text) if is_xml else pin.buildModelFromUrdf(text)
            error = None
        except Exception as exc:  # the URDF parser raises with a generic message
            error = str(exc).strip() or type(exc).__name__
    if error is not None:
        detail = [ln.strip() for ln in captured() if ln.strip().startswith("Error:")]
        reason = detail[0][len("Error:"):].strip() if detail else error.splitlines()[0]
        raise ModelError(f"urdf: could not parse the robot description: {reason}")
    return model


@contextlib.contextmanager
def _captured_stderr():
    """Capture what C++ code writes to file descriptor 2 (the URDF parser's diagnostics)."""
    lines: list[str] = []
    try:
        saved = os.dup(2)
    except OSError:  # no usable stderr: nothing to capture
        yield lambda: lines
        return
    with tempfile.TemporaryFile(mode="w+b") as tmp:
        os.dup2(tmp.fileno(), 2)
        try:
            yield lambda: lines
        finally:
            os.dup2(saved, 2)
            os.close(saved)
            tmp.seek(0)
            lines.extend(tmp.read().decode(errors="replace").splitlines())


__all__ = ["PinocchioRobot", "check_urdf_physics"]
