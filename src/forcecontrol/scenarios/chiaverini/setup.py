"""Scenarios of Chiaverini & Sciavicco 1988, "Force/position control of manipulators in
task space with dominance in force control": the set-up (fields and build) of the parallel
scheme's rest point on an elastic plane (eqs 20, 21), its drift when the desired force leaves
the range of the stiffness (eqs 22–24), with and without Coulomb friction, and the case
study's three events and impact study (Figs 7–10), parallel against hybrid control.

The paper gives no numbers for the arm or the wall. Chosen here: the 2-link planar arm of
``robots.chiaverini_2link`` (links 0.5 m, 1 kg uniform rods, horizontal plane), a wall of
stiffness 5 kN/m, and gains M_d = 1 kg, K_p = 2500 N/m, K_v = 100 N s/m (ζ = 1 in free
motion), K_f = 3, K_i = 50 1/s, inside the Routh bound K_v (K_p + K_f k) > M_d K_i k for
every k. K_f = 3 is the smallest whole gain above the arm's own (M_d Λ⁻¹)_nn = 2.06–2.13
along the approach: below it the force loop resists an impact less than the hybrid arm's
inertia does, against the paper's "the force control loop ... reduces the contact force"
(docs/scenarios/chiaverini-impact.md). The claims, thresholds and witnesses are in
:mod:`.claims`, the figures in :mod:`.figures`.
"""

from __future__ import annotations

from dataclasses import dataclass, field, replace
from typing import TYPE_CHECKING, Any

import numpy as np

from ..._validation import as_vector, positive
from ...analysis.linear_models import hybrid_force_open_loop, parallel_force_open_loop
from ...analysis.parallel import parallel_is_stable
from ...control import Controller, DecoupledParallelControl, HybridControl
from ...environments import Coulomb, LinearElasticContact, LinearSpring, PlaneContact
from ...errors import ConfigError
from ...profiles import Quintic, Trapezoidal
from ...robots import chiaverini_2link
from ...sim import ForceSensorSpec, Plant, ReferenceGenerator, ReferencePlan, SimulationSetup
from ...sim.result import Result
from ..base import Claim, Scenario, SimSettings, register
from . import claims as claims_mod
from . import figures as figures_mod

if TYPE_CHECKING:  # pragma: no cover - python-control is imported where a function needs it
    import control as ct

SOURCE = "Chiaverini & Sciavicco 1988"


@dataclass(frozen=True)
class _WallTask(Scenario):
    sim: SimSettings = field(default_factory=lambda: SimSettings(duration=4.0))
    q0: tuple = (-0.6, 1.6)
    wall_angle_rad: float = 0.5  # the normal's angle from the base x axis
    wall_stiffness: float = 5000.0
    wall_offset: tuple = (0.013, -0.017, 0.0)  # x_o − p(q0) [m], with a part along the wall
    # the parallel law's gains (eqs 13-15); the paper gives none, designed here (module docstring):
    M_d: float = 1.0  # [kg] the desired mass
    K_p: float = 2500.0  # [N/m] position stiffness: with M_d and K_v, ζ = K_v / (2 √(K_p M_d)) = 1 in free motion
    K_v: float = 100.0  # [N s/m] damping
    K_f: float = 3.0  # [1] proportional force gain: the smallest whole gain above the arm's own (M_d Λ⁻¹)_nn ≈ 2.1
    K_i: float = 50.0  # [1/s] integral force gain, inside the Routh bound K_v (K_p + K_f k) > M_d K_i k for every k
    # the hybrid companion's gains are not fields: designed from these by the paper's rule (hybrid_K_f)
    x_d_offset: tuple = (0.03, 0.04, 0.0)  # x_d − p(q0) [m]
    desired_normal_force_N: float = 10.0
    desired_tangential_force_N: float = 0.0
    sensor_bias_N: float = 0.0  # a constant force-sensor bias [N] along the wall normal (as mounted at q0)

    def __post_init__(self) -> None:
        super().__post_init__()
        for name in ("wall_stiffness", "M_d", "K_p", "K_v", "K_i"):
            positive(getattr(self, name), name)
        positive(self.K_f, "K_f", allow_zero=True)
        as_vector(self.wall_offset, 3, "wall_offset")
        as_vector(self.x_d_offset, 3, "x_d_offset")
        as_vector(self.q0, 2, "q0")
        for name in ("sensor_bias_N", "desired_normal_force_N", "desired_tangential_force_N"):
            v = getattr(self, name)
            if isinstance(v, bool) or not isinstance(v, (int, float)) or not np.isfinite(v):
                raise ConfigError(f"{name}: expected a finite number [N], got {v!r}")
        _finite(self, "wall_angle_rad", "wall_shift_m")

    def normal(self) -> np.ndarray:
        a = self.wall_angle_rad
        return np.array([np.cos(a), np.sin(a), 0.0])

    def sensor(self) -> ForceSensorSpec:
        """The wrist force sensor, with ``sensor_bias_N`` along the wall normal, expressed
        in the sensor frame as mounted at q0."""
        if not self.sensor_bias_N:
            return ForceSensorSpec("ft", "tip")
        R = chiaverini_2link().frame_state(np.asarray(self.q0, dtype=float), np.zeros(2), "tip").R
        return ForceSensorSpec("ft", "tip", bias=tuple(np.concatenate([R.T @ (self.sensor_bias_N * self.normal()),
                                                                       np.zeros(3)])))

    @property
    def hybrid_K_f(self) -> float:
        """The hybrid scheme's proportional force gain, designed "allowing for an analogous
        impact behaviour" (the paper's words; its numbers are not given): on the wall, the
        parallel loop along the normal (eq. 18) has the characteristic polynomial
        M_d s³ + K_v s² + (K_p + K_f k) s + K_i k, and the hybrid force loop
        M_d s³ + K_vh s² + K_fh k s + K_ih k. Equal polynomials need K_vh = K_v, K_ih = K_i and
        K_fh = K_f + K_p / k: the hybrid loop in contact then has the parallel loop's poles."""
        return self.K_f + self.K_p / self.wall_stiffness

    def geometry(self):
        """(arm, q0, n, t, x_o, x_d, f_d, K) of the task, all in W."""
        arm = chiaverini_2link()
        q0 = np.asarray(self.q0, dtype=float)
        p0 = arm.frame_state(q0, np.zeros(2), "tip").p
        a = self.wall_angle_rad
        n, t = np.array([np.cos(a), np.sin(a), 0.0]), np.array([-np.sin(a), np.cos(a), 0.0])
        x_o = p0 + np.asarray(self.wall_offset, dtype=float)
        x_d = p0 + np.asarray(self.x_d_offset, dtype=float)
        f_d = self.desired_normal_force_N * n + self.desired_tangential_force_N * t
        return arm, q0, n, t, x_o, x_d, f_d, self.wall_stiffness * np.outer(n, n)

    def contact(self, n, x_o, K):
        return LinearElasticContact("wall", "tip", K=K, x_o=x_o)

    def build(self) -> SimulationSetup:
        arm, q0, n, t, x_o, x_d, f_d, K = self.geometry()
        ctrl = DecoupledParallelControl(chiaverini_2link(), "tip", M_d=self.M_d, K_p=self.K_p, K_v=self.K_v,
                                        K_f=self.K_f, K_i=self.K_i, task_rows=(0, 1))
        plan = ReferencePlan(position_origin=tuple(x_d), wrench_origin=tuple(np.concatenate([f_d, np.zeros(3)])))
        return SimulationSetup(
            plant=Plant(arm, [self.contact(n, x_o, K)]), controller=ctrl, reference=ReferenceGenerator(plan), q0=q0,
            duration=self.sim.duration, control_rate_hz=self.sim.control_rate_hz, integrator=self.sim.integrator,
            substeps=self.sim.substeps, force_sensors=[self.sensor()], seed=self.seed,
            log_frames=("tip",), metadata={"primary": {"contact": "wall", "normal": n.tolist(), "frame": "tip", "t_step": 0.0}},
        )

    def linear_models(self) -> dict:
        """The parallel scheme's force loop along the wall normal, broken at the force error
        (eq. 15, continuous time; :func:`~forcecontrol.analysis.linear_models.parallel_force_open_loop`):
        its unity-feedback closed loop is F/F_d of :mod:`forcecontrol.analysis.parallel`."""
        L = parallel_force_open_loop(M_d=self.M_d, K_p=self.K_p, K_v=self.K_v, K_f=self.K_f, K_i=self.K_i,
                                     k=self.wall_stiffness)
        return {"parallel force loop along the wall normal (eq. 15)": L}

    def arm_mobility(self) -> float:
        """(M_d Λ⁻¹)_nn = M_d nᵀ J A⁻¹ Jᵀ n [1] at q0: the arm's own acceleration along the
        wall normal per unit of contact force, in the units of K_f (eq. 12's M_d Λ⁻¹ f_e,
        which eq. 13's compensation M_d Λ̂⁻¹ f_e cancels with the measured force)."""
        arm, q0 = chiaverini_2link(), np.asarray(self.q0, dtype=float)
        A = arm.state(q0, np.zeros(2)).M
        J = arm.frame_state(q0, np.zeros(2), "tip").J[:3]
        n = self.normal()
        return float(self.M_d * n @ J @ np.linalg.solve(A, J.T) @ n)

    def force_loop_for_delay(self, k: float, *, K_i: float | None = None, mobility: float | None = None
                             ) -> ct.TransferFunction:
        """The parallel force loop along the normal broken at the measured force f_m, the form
        that takes a sensor delay (continuous time, k the wall stiffness [N/m], K_i [1/s] the
        integral gain, default the field's; mobility m [1], default :meth:`arm_mobility`): with eq. 13's compensation M_d Λ̂⁻¹ f_e computed
        from the measured force and the arm giving way by M_d Λ⁻¹ f to the true one
        (m = :meth:`arm_mobility`), eq. 15 along the normal reads
        ``M_d ÿ + K_v ẏ + (K_p + m k) y = −(K_f − m) f_m − K_i ∫f_m`` (deviations, f = k y), so

            L(s) = k ((K_f − m) s + K_i) / (s (M_d s² + K_v s + K_p + m k)).

        With f_m = f its 1 + L has eq. 18's characteristic polynomial M_d s³ + K_v s² +
        (K_p + K_f k) s + K_i k, the same as :meth:`linear_models`' loop; a delay of the force
        reading multiplies this L by z⁻ᵈ (:func:`~forcecontrol.analysis.stability_map.with_sensor_delay`)
        and leaves the arm's own term undelayed."""
        import control as ct

        m = self.arm_mobility() if mobility is None else positive(mobility, "mobility", allow_zero=True)
        K_i = self.K_i if K_i is None else K_i
        k = positive(k, "k")
        return ct.tf([k * (self.K_f - m), k * K_i], [self.M_d, self.K_v, self.K_p + m * k, 0.0])

    def _stable(self) -> bool:
        return parallel_is_stable(M_d=self.M_d, K_p=self.K_p, K_v=self.K_v, K_f=self.K_f, K_i=self.K_i, k=self.wall_stiffness)



def _finite(obj, *names: str) -> None:
    """Each of the fields ``names`` that ``obj`` has must be a finite number (an angle of
    nan would otherwise surface as a non-finite wall normal, named after the wall)."""
    for name in names:
        if hasattr(obj, name):
            v = getattr(obj, name)
            if isinstance(v, bool) or not isinstance(v, (int, float)) or not np.isfinite(v):
                raise ConfigError(f"{name}: expected a finite number, got {v!r}")


@register
@dataclass(frozen=True)
class ChiaveriniEquilibrium(_WallTask):
    """With f_d ∈ R(K) the end effector settles at x_∞ = K⁺ f_d + (I − K⁺K) x_d + K⁺K x_o
    and f_∞ = f_d (eqs 20, 21): the set points are projected on two complementary subspaces.
    The wall (rank-1 K = k n nᵀ, frictionless, bilateral) is tilted 0.5 rad, with x_o
    offset along it. Eq. 20 as printed adds the whole x_o; re-derived from eq. 15 at rest,
    only its part in R(K) belongs there, which is what is checked."""

    name = "chiaverini-equilibrium"
    summary = "parallel control on a tilted elastic wall settles at x_∞ = K⁺f_d + (I − K⁺K)x_d + K⁺K x_o with f_∞ = f_d"
    source = f"{SOURCE}, eqs 20-21"
    witnesses = claims_mod.EQUILIBRIUM_WITNESSES
    witness_base = {"sim.duration": 1.5}

    def claims(self, result: Result, companions: dict[str, Result]) -> list[Claim]:
        return claims_mod.equilibrium_claims(self, result, companions)

    def figures(self, result: Result, companions: dict[str, Result]) -> dict:
        return figures_mod.equilibrium_figures(self, result, companions)


@register
@dataclass(frozen=True)
class ChiaveriniDrift(_WallTask):
    """With f_d ∉ R(K) there is no rest point but a drift x(t) = ξ + v t along N(K)
    (eqs 22–24): re-derived from eq. 15, ``v = (K_i/K_p) P_N f_d`` and
    ξ = x_o + K⁺ f_d + N(K), so the normal force stays f_d,n. Companions with Coulomb
    friction μ = ``cone_friction_mu`` on the wall: a tangential load inside the cone
    (``inside_tangential_N`` < μ f_d,n) does not drift, it only creeps as the regularised
    law allows, ``v = f_t / (μ f_n / v_reg + K_p/K_i)``; one outside
    (``outside_tangential_N``) drifts at ``(K_i/K_p)(f_t − μ f_d,n)``. A companion whose
    load is 0 is not run. ``wall_tangential_stiffness`` (0: the paper's wall) adds a
    stiffness along the wall, ``friction_mu`` friction on the main run's wall."""

    name = "chiaverini-drift"
    summary = "with f_d outside R(K) parallel control drifts along the wall at v = (K_i/K_p) P_N f_d; with friction, only outside the cone"
    source = f"{SOURCE}, eqs 22-24"
    witnesses = claims_mod.DRIFT_WITNESSES
    witness_base = {"sim.duration": 0.6}

    sim: SimSettings = field(default_factory=lambda: SimSettings(duration=1.5))
    desired_tangential_force_N: float = 2.0
    wall_tangential_stiffness: float = 0.0  # [N/m] along the wall's in-plane tangent (0: the paper's rank-1 wall)
    friction_mu: float = 0.0  # Coulomb coefficient of the main run's wall
    friction_v_reg: float = 1e-3  # [m/s] regularisation band of the Coulomb law
    cone_friction_mu: float = 0.5  # Coulomb coefficient of the companions' wall (0: no companions)
    inside_tangential_N: float = 2.0  # tangential load of the inside-the-cone companion (0.4 μ f_d,n)
    outside_tangential_N: float = 8.0  # tangential load of the outside-the-cone companion (1.6 μ f_d,n)

    def __post_init__(self) -> None:
        super().__post_init__()
        for name in ("wall_tangential_stiffness", "friction_mu", "cone_friction_mu", "inside_tangential_N",
                     "outside_tangential_N"):
            positive(getattr(self, name), name, allow_zero=True)
        positive(self.friction_v_reg, "friction_v_reg")

    def companions(self) -> dict[str, Scenario]:
        if self.friction_mu or not self.cone_friction_mu:
            return {}
        out: dict[str, Scenario] = {}
        for label, load in (("friction, inside the cone", self.inside_tangential_N),
                            ("friction, outside the cone", self.outside_tangential_N)):
            if load:
                out[label] = replace(self, friction_mu=self.cone_friction_mu, desired_tangential_force_N=load)
        return out

    def contact(self, n, x_o, K):
        if self.wall_tangential_stiffness:
            t = np.array([-n[1], n[0], 0.0])
            K = K + self.wall_tangential_stiffness * np.outer(t, t)
        if not self.friction_mu:
            return super().contact(n, x_o, K)
        if self.wall_tangential_stiffness:
            raise ConfigError("wall_tangential_stiffness: expected 0 on a wall with friction (friction_mu > 0), "
                              f"got {self.wall_tangential_stiffness}")
        return PlaneContact("wall", "tip", n, x_o, LinearSpring(self.wall_stiffness),
                            friction=Coulomb(self.friction_mu, v_reg=self.friction_v_reg),
                            max_normal_force=3 * self.desired_normal_force_N)

    def claims(self, result: Result, companions: dict[str, Result]) -> list[Claim]:
        return claims_mod.drift_claims(self, result, companions)


@dataclass(frozen=True)
class _EventTask(_WallTask):
    """The case study (Figs 4–10): a straight line normal to the wall with a trapezoidal
    velocity profile, then the desired force. The planned contact is the end of the line; the
    hybrid scheme switches S there (Raibert & Craig 1981), with the parallel scheme's
    position gains and the same force gains. Main run: parallel; companion: hybrid.

    The wall (elastic, unilateral: rank-1 K = k n nᵀ) is along the base x axis here,
    ``wall_shift_m`` beyond (+) or short of (−) the planned contact point."""

    sim: SimSettings = field(default_factory=lambda: SimSettings(duration=3.0))
    wall_angle_rad: float = 0.0
    line_m: float = 0.1  # the approach, along the normal
    line_time_s: float = 1.0
    force_rise_s: float = 0.3  # the desired force rises (quintic) from the planned contact
    wall_shift_m: float = 0.0
    hybrid_switch_delay_s: float = 0.0  # the hybrid switches S this late after the planned contact [s]
    scheme: str = "parallel"

    def __post_init__(self) -> None:
        super().__post_init__()
        if self.scheme not in ("parallel", "hybrid"):
            raise ConfigError(f"scheme: expected 'parallel' or 'hybrid', got {self.scheme!r}")
        for name in ("line_m", "line_time_s", "force_rise_s"):
            positive(getattr(self, name), name)
        positive(self.hybrid_switch_delay_s, "hybrid_switch_delay_s", allow_zero=True)
        _finite(self, "wall_angle_rad", "wall_shift_m")

    def companions(self) -> dict[str, Scenario]:
        return {"hybrid": replace(self, scheme="hybrid")} if self.scheme == "parallel" else {}

    def build(self) -> SimulationSetup:
        arm = chiaverini_2link()
        q0 = np.asarray(self.q0, dtype=float)
        p0 = arm.frame_state(q0, np.zeros(2), "tip").p
        a = self.wall_angle_rad
        n = np.array([np.cos(a), np.sin(a), 0.0])
        wall = PlaneContact("wall", "tip", n, p0 + (self.line_m + self.wall_shift_m) * n, LinearSpring(self.wall_stiffness))
        T = self.line_time_s
        plan = ReferencePlan(position_origin=tuple(p0), position_terms=((tuple(self.line_m * n), Trapezoidal(1.0, T)),),
                             wrench_terms=((tuple(np.concatenate([self.desired_normal_force_N * n, np.zeros(3)])),
                                            Quintic(1.0, self.force_rise_s, start=T)),))
        # keyword arguments of several types, shared by both schemes' controllers
        gains: dict[str, Any] = dict(M_d=self.M_d, K_p=self.K_p, K_v=self.K_v, task_rows=(0, 1))
        ctrl: Controller
        if self.scheme == "parallel":
            ctrl = DecoupledParallelControl(chiaverini_2link(), "tip", K_f=self.K_f, K_i=self.K_i, **gains)
        else:
            t_frame = np.column_stack([n, [-n[1], n[0], 0.0], [0.0, 0.0, 1.0]])
            ctrl = HybridControl(chiaverini_2link(), "tip", K_fh=self.hybrid_K_f, K_ih=self.K_i, K_vh=self.K_v,
                                 selection=(0, 1, 1), switch_time=T + self.hybrid_switch_delay_s, task_frame=t_frame, **gains)
        return SimulationSetup(
            plant=Plant(arm, [wall]), controller=ctrl, reference=ReferenceGenerator(plan), q0=q0,
            duration=self.sim.duration, control_rate_hz=self.sim.control_rate_hz, integrator=self.sim.integrator,
            substeps=self.sim.substeps, force_sensors=[self.sensor()], seed=self.seed,
            log_frames=("tip",), metadata={"primary": {"contact": "wall", "normal": n.tolist(), "frame": "tip", "t_step": 0.0}},
        )

    def linear_models(self) -> dict:
        """Both schemes' force loops along the normal once in contact, broken at the force
        error (continuous time): the parallel one (eq. 15) and the hybrid one after the
        switch with K_fh = :attr:`hybrid_K_f`, K_ih = K_i, K_vh = K_v
        (:func:`~forcecontrol.analysis.linear_models.hybrid_force_open_loop`), which has the
        parallel loop's closed-loop poles by that design."""
        hybrid = hybrid_force_open_loop(M_d=self.M_d, K_fh=self.hybrid_K_f, K_ih=self.K_i, K_vh=self.K_v,
                                        k=self.wall_stiffness)
        return {**super().linear_models(), "hybrid force loop along the wall normal, after the switch": hybrid}

    def _histories(self, r: Result):
        """(f, v): the true contact force [N] and the tip's velocity [m/s] along the normal."""
        n = self.normal()
        f = r["h_true_wall"][:, :3] @ n
        v = np.gradient(r["p_tip"], r.t, axis=0) @ n
        return f, v

    def arm_mobility_at_impact(self, r: Result) -> float:
        """(M_d Λ⁻¹)_nn = M_d nᵀ J A⁻¹ Jᵀ n at first contact (nan without contact): how
        strongly the arm itself, without the f_e compensation, gives way to a contact force,
        in the units of the force gain K_f."""
        f, _ = self._histories(r)
        on = np.flatnonzero(f > 0.0)
        if not on.size:
            return float("nan")
        arm, q = chiaverini_2link(), r["q"][on[0]]
        A = arm.state(q, np.zeros(2)).M
        J = arm.frame_state(q, np.zeros(2), "tip").J[:3]
        n = self.normal()
        return float(self.M_d * n @ J @ np.linalg.solve(A, J.T) @ n)

    def figures(self, result: Result, companions: dict[str, Result]) -> dict:
        return figures_mod.event_figures(self, result, companions)


@register
@dataclass(frozen=True)
class ChiaveriniEventI(_EventTask):
    """Event (i), perfectly planned: the wall stands exactly at the end of the line and the
    hybrid scheme switches there. Parallel and hybrid give the same velocities and forces
    while the force rise is slow against the integral: in contact the two laws differ only
    by the feed-forward (K_p/k) f_d(t), whose effect on the force is about
    K_p ḟ_d/(K_i k) (0.63 N for the 0.3 s rise of 10 N)."""

    name = "chiaverini-event-i"
    summary = "perfectly planned contact: parallel and hybrid give the same velocities and forces"
    source = f"{SOURCE}, case study, event (i)"
    witnesses = claims_mod.EVENT_I_WITNESSES
    witness_base = {"sim.duration": 2.0}

    def claims(self, result: Result, companions: dict[str, Result]) -> list[Claim]:
        return claims_mod.event_i_claims(self, result, companions)


@register
@dataclass(frozen=True)
class ChiaveriniEventII(_EventTask):
    """Event (ii): the wall is ``wall_shift_m`` = d farther than planned. Claims: both
    schemes settle at f_d; their largest force difference grows with d at the rate K_p (the
    parallel scheme's position loop, still active beyond the planned end, resists the
    approach and pulls back by K_p d in contact; companions at 2d); the paper's "again
    identical" is a registered deviation (docs/scenarios/chiaverini-event-ii.md)."""

    name = "chiaverini-event-ii"
    summary = "wall farther than planned: both settle at f_d; they differ by the parallel position loop's pull K_p d"
    source = f"{SOURCE}, case study, event (ii)"
    witnesses = claims_mod.EVENT_II_WITNESSES
    witness_base = {"sim.duration": 2.0}
    wall_shift_m: float = 0.002

    def __post_init__(self) -> None:
        super().__post_init__()
        if not self.wall_shift_m > 0.0:
            raise ConfigError(f"wall_shift_m: expected the wall farther than planned (> 0 m), got {self.wall_shift_m}")

    def companions(self) -> dict[str, Scenario]:
        if self.scheme != "parallel":
            return {}
        far = replace(self, wall_shift_m=2.0 * self.wall_shift_m)
        return {"hybrid": replace(self, scheme="hybrid"), "parallel 2d": far, "hybrid 2d": replace(far, scheme="hybrid")}

    def claims(self, result: Result, companions: dict[str, Result]) -> list[Claim]:
        return claims_mod.event_ii_claims(self, result, companions)


@register
@dataclass(frozen=True)
class ChiaveriniEventIII(_EventTask):
    """Event (iii): the wall is 2 cm nearer than planned (the planned contact lies beyond
    it). Before the switch the hybrid scheme is position controlled and its stiff position
    loop pushes into the wall; the parallel scheme's force loop (f_d = 0 before the planned
    contact) is active during the impact. Claims, before the switch: hybrid reaches a much
    higher force, and the parallel impact peak is lower than the hybrid's."""

    name = "chiaverini-event-iii"
    summary = "wall nearer than planned: before the switch hybrid reaches a much higher contact force than parallel"
    source = f"{SOURCE}, case study, event (iii)"
    witnesses = claims_mod.EVENT_III_WITNESSES
    witness_base = {"sim.duration": 1.3}
    wall_shift_m: float = -0.02

    def claims(self, result: Result, companions: dict[str, Result]) -> list[Claim]:
        return claims_mod.event_iii_claims(self, result, companions)


@register
@dataclass(frozen=True)
class ChiaveriniImpact(_EventTask):
    """Event (iii) at impact velocities that are not negligible (Fig. 10): the wall 2 cm
    nearer than planned, the line run in each of ``line_times_s`` (1, 0.5, 0.2 s: impact at
    0.13, 0.27, 0.67 m/s), parallel and hybrid for each, and the same plans with the wall met
    in the plan's cruise (``cruise_wall_shift_m``); the impact peak is the largest force over
    the impact's compression. Claims: at the fastest plan (Fig. 10) the parallel impact peak is
    below the hybrid's; the paper's "emphasised" read as that reduction growing, the
    hybrid/parallel ratio of the peaks at least 1 at the fastest plan and growing with the
    impact velocity (a deviation: it falls; the gap in N grows for any two linear schemes and
    is not claimed); its companion, the ratio the same on every plan with the wall met in the
    cruise. The main run is the fastest plan's parallel run (Fig. 10)."""

    name = "chiaverini-impact"
    summary = "event iii at growing impact velocity: parallel below hybrid at 0.67 m/s; their ratio does not grow"
    source = f"{SOURCE}, case study, event (iii) and Fig. 10"
    witnesses = claims_mod.IMPACT_WITNESSES
    witness_base = {"sim.duration": 0.3, "after_switch_s": 0.05}
    sim: SimSettings = field(default_factory=lambda: SimSettings(duration=0.7))
    wall_shift_m: float = -0.02
    line_time_s: float = 0.2
    line_times_s: tuple = (1.0, 0.5, 0.2)  # approach times [s], one parallel and one hybrid run each
    after_switch_s: float = 0.5  # each companion runs to T + this [s]
    # the companion claim's wall [m]: 6 cm short of the planned end, met in the plan's cruise (43 mm
    # before the deceleration, the line's last sixth; 23 mm past the acceleration, its first sixth)
    cruise_wall_shift_m: float = -0.06

    def __post_init__(self) -> None:
        super().__post_init__()
        times = np.atleast_1d(np.asarray(self.line_times_s, dtype=float)) if np.ndim(self.line_times_s) <= 1 else None
        if times is None or len(times) < 3 or np.any(~np.isfinite(times)) or np.any(times <= 0.0) \
                or len(set(times.tolist())) != len(times):
            raise ConfigError(f"line_times_s: expected at least three distinct positive approach times [s], "
                              f"got {self.line_times_s!r}")
        positive(self.after_switch_s, "after_switch_s")
        for name in ("wall_shift_m", "cruise_wall_shift_m"):
            shift = getattr(self, name)
            if not (np.isfinite(shift) and -self.line_m < shift < 0.0):
                raise ConfigError(f"{name}: expected the wall nearer than planned and past the line's start "
                                  f"(in (−{self.line_m:g}, 0) m), got {shift}")

    @staticmethod
    def companion_key(scheme: str, T: float, cruise: bool = False) -> str:
        return f"{scheme}, {'cruise wall, ' if cruise else ''}T = {T:g} s"

    def companions(self, *, cruise: bool = True) -> dict[str, Scenario]:
        """Both schemes on each plan, with the scenario's wall and (``cruise``) with the
        companion claim's wall met in the plan's cruise."""
        if self.scheme != "parallel":
            return {}
        out: dict[str, Scenario] = {}
        for T in self.line_times_s:
            run = replace(self, line_time_s=float(T), sim=replace(self.sim, duration=float(T) + self.after_switch_s))
            for scheme in ("parallel", "hybrid"):
                out[self.companion_key(scheme, T)] = replace(run, scheme=scheme)
                if cruise:
                    out[self.companion_key(scheme, T, True)] = replace(run, scheme=scheme,
                                                                         wall_shift_m=self.cruise_wall_shift_m)
        return out

    def claims(self, result: Result, companions: dict[str, Result]) -> list[Claim]:
        return claims_mod.impact_claims(self, result, companions)

    def figures(self, result: Result, companions: dict[str, Result]) -> dict:
        return figures_mod.impact_figures(self, result, companions)
