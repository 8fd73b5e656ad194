"""A guarded approach: move toward the surface slowly, stop at first contact, then load.

This is how a practitioner brings a tool into contact: the reference does not run into
the surface on a timetable (whose impact then depends on where the surface really is), it
approaches along the expected normal n at a set speed until the measured force says
"contact", and only then moves on to the task's target.

:class:`GuardedApproach` wraps any task-space controller and rewrites, along n only, the
reference it passes on; the tangential motion and orientation of the task's reference are
kept as given. With s the reference's coordinate along n (s = nᵀ p_d):

* approach: ``s(t) = s_0 + v t`` (v = ``speed_m_per_s``, at most ``max_travel_m``), h_d = 0;
* contact, the first sample with ``f_c = nᵀ h_meas ≥ contact_force_N`` at t_c: the
  surface is placed where the tool is, less the penetration the force implies,
  ``ŝ = nᵀ p(t_c) − f_c / k̂`` (p the tool frame's measured position, k̂ the contact
  stiffness estimate ``stiffness_estimate_N_per_m``; without one, ``ŝ = nᵀ p(t_c)``), and
  ``s(t) = s_c + (ŝ + d − s_c) · q((t − t_c)/T)``, ``h_d(t) = q((t − t_c)/T) · h_d,task``,
  with s_c = s(t_c), q the quintic 0 → 1 over the ramp time T (``ramp_time_s``) and d the
  depth beyond the surface that the wrapped law needs for its force (``depth_m``: an
  indirect scheme such as impedance control, whose force at rest is its stiffness K in
  series with the contact's, times that depth; 0 for a direct force loop, which holds the
  surface point and regulates h_d).

The surface estimate errs by what the reading holds besides the spring: a sensor delay of
D samples of T_s reads the force of D samples earlier, which places ŝ up to v D T_s too
deep, and the contact's damping c_n adds up to c_n v to the force read at impact, which
places it up to c_n v / k̂ too shallow. The rest force is the target's within the series
stiffness times those, ``|f − f_d| ≤ K k/(K + k) · v (D T_s + c_n / k̂)``, whatever the
threshold.

The reference's velocity along n is v during the approach and zero in contact: there the
depth is a force set point in disguise, reached as a position set point, so that a damping
term such as impedance control's K_D (v_d − v) does not turn the ramp's velocity into force
against a surface the tool cannot move into (a quintic ramp of depth d over T peaks at
v_d = 1.875 d/T: 15 mm in 0.5 s at K_Dp = 200 N s/m would add up to 11 N to a 15 N task).
The approach speed must be one at which the impact is harmless; the contact threshold must
lie above the sensor's noise (a few standard deviations) and below the task force.
"""

from __future__ import annotations

import math

import numpy as np

from .._validation import positive, unit_vector
from ..errors import ConfigError
from .base import Controller
from .signals import Observation, Reference


def _quintic(x: float) -> tuple[float, float, float]:
    """(q, q', q'') of the quintic 10x³ − 15x⁴ + 6x⁵ on [0, 1], held outside."""
    if x <= 0.0:
        return 0.0, 0.0, 0.0
    if x >= 1.0:
        return 1.0, 0.0, 0.0
    return (x**3 * (10.0 - 15.0 * x + 6.0 * x * x), 30.0 * x * x * (1.0 - x) ** 2, 60.0 * x * (1.0 - x) * (1.0 - 2.0 * x))


class GuardedApproach(Controller):
    """Wraps ``inner``; see the module docstring for the law.

    Parameters
    ----------
    inner: the task-space controller that does the work (its model and frames are used). It
        runs under this controller's safety layer (``safety``): the readings are screened and
        the command limited once, here, and its integrators hold on the samples this layer
        rejects and while its command saturates; its own layer is not used.
    normal: (3,) the expected surface normal n in W, pointing into the surface [1].
    speed_m_per_s: approach speed v > 0 along n [m/s].
    contact_force_N: the measured force along n that counts as contact [N] > 0.
    ramp_time_s: T > 0, the time over which the target depth and force are reached [s].
    depth_m: d ≥ 0, how far beyond the surface the reference goes at rest [m].
    stiffness_estimate_N_per_m: k̂ > 0, the contact's stiffness as known, to place the
        surface from the force read at contact (None: the penetration is neglected).
    max_travel_m: the approach stops (and holds) after this distance without contact [m].
    sensor: the force sensor to read (None: the only one).

    Internals: ``guard_phase`` (0 approach, 1 in contact), ``guard_contact_time`` [s] (−1
    before contact), ``guard_s`` [m] (the reference's coordinate along n).
    """

    summary = "guarded approach: slow move to first contact, then the task's depth and force"

    def __init__(self, inner: Controller, normal, *, speed_m_per_s: float = 0.02, contact_force_N: float = 1.0,
                 ramp_time_s: float = 0.5, depth_m: float = 0.0, stiffness_estimate_N_per_m: float | None = None,
                 max_travel_m: float = 0.2, sensor: str | None = None) -> None:
        if not isinstance(inner, Controller):
            raise ConfigError(f"inner: expected a Controller, got {type(inner).__name__}")
        super().__init__(inner.model, inner.frames)
        self.inner = inner
        self.n = unit_vector(normal, "normal")
        self.speed = positive(speed_m_per_s, "speed_m_per_s")
        self.contact_force = positive(contact_force_N, "contact_force_N")
        self.ramp = positive(ramp_time_s, "ramp_time_s")
        self.depth = positive(depth_m, "depth_m", allow_zero=True)
        self.k_hat = None if stiffness_estimate_N_per_m is None else positive(stiffness_estimate_N_per_m,
                                                                               "stiffness_estimate_N_per_m")
        frame = getattr(inner, "frame", None)
        if not isinstance(frame, str):
            raise ConfigError(f"inner: expected a task-space controller with a tool frame, got {type(inner).__name__}")
        self.frame: str = frame
        self.max_travel = positive(max_travel_m, "max_travel_m")
        self.sensor = sensor
        self._reset(None)

    def _reset(self, obs: Observation | None) -> None:
        self._t0: float | None = None
        self._s0 = 0.0
        self._t_contact = math.nan
        self._s_contact = 0.0
        self._s_target = 0.0

    def reset(self, obs: Observation) -> None:
        super().reset(obs)  # the layer reset, the observation sanitised
        self.inner._safety = self._safety
        self.inner.reset(obs)

    def compute(self, t: float, obs: Observation, ref: Reference) -> np.ndarray:
        n = self.n
        if self._t0 is None:
            self._t0, self._s0 = t, float(n @ ref.p_d)
        f_n = float(n @ obs.wrench(self.sensor)[:3])
        if math.isnan(self._t_contact) and f_n >= self.contact_force:
            self._t_contact = t
            self._s_contact = self._s0 + min(self.speed * (t - self._t0), self.max_travel)
            p = self.model.frame_state(obs.q, obs.qd, self.frame).p
            surface = float(n @ p) - (f_n / self.k_hat if self.k_hat is not None else 0.0)
            self._s_target = surface + self.depth
        if math.isnan(self._t_contact):
            travel = self.speed * (t - self._t0)
            s, sd, sdd = self._s0 + min(travel, self.max_travel), (self.speed if travel < self.max_travel else 0.0), 0.0
            scale = scale_d = 0.0
        else:
            q, qd, qdd = _quintic((t - self._t_contact) / self.ramp)
            s = self._s_contact + (self._s_target - self._s_contact) * q
            sd = sdd = 0.0  # in contact the depth is a force set point in disguise, not a motion
            scale, scale_d = q, qd / self.ramp
        guided = Reference(
            p_d=ref.p_d + (s - n @ ref.p_d) * n, v_d=ref.v_d + (sd - n @ ref.v_d) * n,
            a_d=ref.a_d + (sdd - n @ ref.a_d) * n, R_d=ref.R_d, w_d=ref.w_d, wd_d=ref.wd_d,
            h_d=scale * ref.h_d, hd_d=scale * ref.hd_d + scale_d * ref.h_d, q_d=ref.q_d, qd_d=ref.qd_d, qdd_d=ref.qdd_d)
        # the inner law runs under this controller's one safety layer: the sample it is handed
        # was screened here (a rejected one held, and its integrators told so by sample_ok),
        # its command is limited here, and every clip and hold is counted once, here
        inner = self.inner
        inner._safety, inner.sample_ok, inner.saturated = self._safety, self.sample_ok, self.saturated
        tau = inner.compute(t, obs, guided)
        self.internals = {**self.inner.internals, "guard_phase": np.array([0.0 if math.isnan(self._t_contact) else 1.0]),
                          "guard_contact_time": np.array([-1.0 if math.isnan(self._t_contact) else self._t_contact]), "guard_s": np.array([s])}
        return tau


__all__ = ["GuardedApproach"]
