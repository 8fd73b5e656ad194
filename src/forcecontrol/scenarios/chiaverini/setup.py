"""Scenarios of Chiaverini & Sciavicco 1988, "Force/position control of manipulators in
task space with dominance in force control": the parallel scheme's rest point on an elastic
plane (eqs 20, 21) and its drift when the desired force leaves the range of the stiffness
(eqs 22–24), with and without Coulomb friction.

The paper gives no numbers for the arm or the wall. Chosen here: the 2-link planar arm of
``robots.chiaverini_2link`` (links 0.5 m, 1 kg uniform rods, horizontal plane), a wall of
stiffness 5 kN/m whose normal is turned 0.5 rad from the base x axis, and gains
M_d = 1 kg, K_p = 2500 N/m, K_v = 100 N s/m (ζ = 1 in free motion), K_f = 1, K_i = 50 1/s,
inside the Routh bound K_v (K_p + K_f k) > M_d K_i k for every k (analysis.parallel).

Event (ii) of the case study (the wall farther than planned: "again identical") is not
reproduced, because these laws do not give it (``chiaverini-event-ii`` claims what they give). After the planned end both schemes are in
force control along the normal, but the parallel one keeps its position loop: with the wall
d beyond the planned point it adds the constant pull −K_p d once in contact (and resists the
approach before it), which the force integral must work off; the hybrid loop has no such
term. Measured with the event-(i) comparison (force histories within 10 % of f_d, speeds
within 5 % of the peak approach speed): d = 0.5 mm gives 1.5 N, 1 mm 2.9 N, 2 mm 5.9 N and
5 mm 13 N of largest force difference (about 1.2 K_p d), and the hybrid scheme meets the wall
earlier and faster; the final forces are equal (f_d). The schemes coincide only when
K_p d ≪ f_d, a condition the paper does not state.
"""

from __future__ import annotations

from dataclasses import dataclass, field, replace
import numpy as np

from ..._validation import as_vector, positive
from ...analysis.linear_models import hybrid_force_open_loop, parallel_force_open_loop
from ...analysis.parallel import parallel_is_stable
from ...control import DecoupledParallelControl, HybridControl
from ...environments import Coulomb, LinearElasticContact, LinearSpring, PlaneContact
from ...errors import ConfigError
from ...profiles import Quintic, Trapezoidal
from ...robots import chiaverini_2link
from ...sim import ForceSensorSpec, Plant, ReferenceGenerator, ReferencePlan, SimulationSetup
from ...sim.result import Result
from ..base import Claim, Scenario, SimSettings, register
from . import claims as claims_mod
from . import figures as figures_mod

SOURCE = "Chiaverini & Sciavicco 1988"


@dataclass(frozen=True)
class _WallTask(Scenario):
    sim: SimSettings = field(default_factory=lambda: SimSettings(duration=4.0))
    q0: tuple = (-0.6, 1.6)
    wall_angle_rad: float = 0.5  # the normal's angle from the base x axis
    wall_stiffness: float = 5000.0
    wall_offset: tuple = (0.013, -0.017, 0.0)  # x_o − p(q0) [m], with a part along the wall
    M_d: float = 1.0
    K_p: float = 2500.0
    K_v: float = 100.0
    K_f: float = 1.0
    K_i: float = 50.0
    x_d_offset: tuple = (0.03, 0.04, 0.0)  # x_d − p(q0) [m]
    desired_normal_force_N: float = 10.0
    desired_tangential_force_N: float = 0.0
    window_s: float = 0.5

    def __post_init__(self) -> None:
        super().__post_init__()
        for name in ("wall_stiffness", "M_d", "K_p", "K_v", "K_i"):
            positive(getattr(self, name), name)
        positive(self.K_f, "K_f", allow_zero=True)
        as_vector(self.wall_offset, 3, "wall_offset")
        as_vector(self.x_d_offset, 3, "x_d_offset")
        as_vector(self.q0, 2, "q0")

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
            substeps=self.sim.substeps, force_sensors=[ForceSensorSpec("ft", "tip")], seed=self.seed,
            log_frames=("tip",), metadata={"primary": {"contact": "wall", "normal": n.tolist(), "frame": "tip", "t_step": 0.0}},
        )

    def linear_models(self) -> dict:
        """The parallel scheme's force loop along the wall normal, broken at the force error
        (eq. 15, continuous time; :func:`~forcecontrol.analysis.linear_models.parallel_force_open_loop`):
        its unity-feedback closed loop is F/F_d of :mod:`forcecontrol.analysis.parallel`."""
        L = parallel_force_open_loop(M_d=self.M_d, K_p=self.K_p, K_v=self.K_v, K_f=self.K_f, K_i=self.K_i,
                                     k=self.wall_stiffness)
        return {"parallel force loop along the wall normal (eq. 15)": L}

    def _stable(self) -> bool:
        return parallel_is_stable(M_d=self.M_d, K_p=self.K_p, K_v=self.K_v, K_f=self.K_f, K_i=self.K_i, k=self.wall_stiffness)

    def _tail_velocity(self, r: Result) -> np.ndarray:
        sel = r.t >= r.t[-1] - self.window_s
        v = np.gradient(r["p_tip"], r.t, axis=0)
        return v[sel].mean(axis=0)


@register
@dataclass(frozen=True)
class ChiaveriniEquilibrium(_WallTask):
    """With f_d ∈ R(K) the end effector settles at x_∞ = K⁺ f_d + (I − K⁺K) x_d + K⁺K x_o
    and f_∞ = f_d (eqs 20, 21): the set points are projected on two complementary subspaces.
    Eq. 20 as printed adds the whole x_o; re-derived from eq. 15 at rest, only its part in
    R(K) belongs there (the wall may be anywhere along itself), which is what is checked."""

    def figures(self, result: Result, companions: dict[str, Result]) -> dict:
        return figures_mod.equilibrium_figures(self, result, companions)

    name = "chiaverini-equilibrium"
    summary = "parallel control on a tilted elastic wall settles at x_∞ = K⁺f_d + (I − K⁺K)x_d + K⁺K x_o with f_∞ = f_d"
    source = f"{SOURCE}, eqs 20-21"

    def claims(self, result: Result, companions: dict[str, Result]) -> list[Claim]:
        return claims_mod.equilibrium_claims(self, result, companions)


@register
@dataclass(frozen=True)
class ChiaveriniDrift(_WallTask):
    """With f_d ∉ R(K) there is no rest point but a drift x(t) = ξ + v t along N(K)
    (eqs 22–24). Re-derived from eq. 15: a steady drift needs K v = 0 and
    K_p v = K_i (f_d − K(ξ − x_o)), so with scalar gains ``v = (K_i/K_p) P_N f_d``, P_N the
    projector on N(K). Companions, with Coulomb friction μ on the wall: while the tangential
    desired force stays inside the friction cone (|f_d,t| < μ f_d,n) there is no drift, only
    the creep of the regularised friction law, ``v = f_d,t / (μ f_n / v_reg + K_p/K_i)``;
    outside it drifts at ``v = (K_i/K_p)(|f_d,t| − μ f_d,n)``.
    """

    name = "chiaverini-drift"
    summary = "with f_d outside R(K) parallel control drifts along the wall at v = (K_i/K_p) P_N f_d; with friction, only outside the cone"
    source = f"{SOURCE}, eqs 22-24"

    sim: SimSettings = field(default_factory=lambda: SimSettings(duration=3.0))
    desired_tangential_force_N: float = 2.0
    friction_mu: float = 0.0
    friction_v_reg: float = 1e-3

    def companions(self) -> dict[str, Scenario]:
        if self.friction_mu:
            return {}
        mu = 0.5
        inside = 0.4 * mu * self.desired_normal_force_N
        outside = 1.6 * mu * self.desired_normal_force_N
        return {"friction, inside the cone": replace(self, friction_mu=mu, desired_tangential_force_N=inside),
                "friction, outside the cone": replace(self, friction_mu=mu, desired_tangential_force_N=outside)}

    def contact(self, n, x_o, K):
        if not self.friction_mu:
            return super().contact(n, x_o, K)
        return PlaneContact("wall", "tip", n, x_o, LinearSpring(self.wall_stiffness),
                            friction=Coulomb(self.friction_mu, v_reg=self.friction_v_reg), max_normal_force=3 * self.desired_normal_force_N)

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
    scheme: str = "parallel"

    def __post_init__(self) -> None:
        super().__post_init__()
        if self.scheme not in ("parallel", "hybrid"):
            raise ConfigError(f"scheme: expected 'parallel' or 'hybrid', got {self.scheme!r}")
        for name in ("line_m", "line_time_s", "force_rise_s"):
            positive(getattr(self, name), name)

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
        gains = dict(M_d=self.M_d, K_p=self.K_p, K_v=self.K_v, task_rows=(0, 1))
        if self.scheme == "parallel":
            ctrl = DecoupledParallelControl(chiaverini_2link(), "tip", K_f=self.K_f, K_i=self.K_i, **gains)
        else:
            t_frame = np.column_stack([n, [-n[1], n[0], 0.0], [0.0, 0.0, 1.0]])
            ctrl = HybridControl(chiaverini_2link(), "tip", K_fh=self.hybrid_K_f, K_ih=self.K_i, K_vh=self.K_v,
                                 selection=(0, 1, 1), switch_time=T, task_frame=t_frame, **gains)
        return SimulationSetup(
            plant=Plant(arm, [wall]), controller=ctrl, reference=ReferenceGenerator(plan), q0=q0,
            duration=self.sim.duration, control_rate_hz=self.sim.control_rate_hz, integrator=self.sim.integrator,
            substeps=self.sim.substeps, force_sensors=[ForceSensorSpec("ft", "tip")], seed=self.seed,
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
        a = self.wall_angle_rad
        n = np.array([np.cos(a), np.sin(a), 0.0])
        f = r["h_true_wall"][:, :3] @ n
        v = np.gradient(r["p_tip"], r.t, axis=0) @ n
        return f, v


@register
@dataclass(frozen=True)
class ChiaveriniEventI(_EventTask):
    """Event (i), perfectly planned: the wall stands exactly at the end of the line and the
    hybrid scheme switches there. Parallel and hybrid give the same velocities and forces."""

    name = "chiaverini-event-i"
    summary = "perfectly planned contact: parallel and hybrid give the same velocities and forces"
    source = f"{SOURCE}, case study, event (i)"
    same_force_fraction: float = 0.1  # "the same": force histories within 10 % of f_d ...
    same_speed_fraction: float = 0.05  # ... and speeds within 5 % of the peak approach speed

    def claims(self, result: Result, companions: dict[str, Result]) -> list[Claim]:
        return claims_mod.eventi_claims(self, result, companions)


@register
@dataclass(frozen=True)
class ChiaveriniEventII(ChiaveriniEventI):
    """Event (ii): the wall is ``wall_shift_m`` farther than planned. The paper reports the
    parallel and hybrid schemes "again identical"; these laws do not give that (module
    docstring). After the planned end both are in force control along the normal, but the
    parallel scheme keeps its position loop, which pulls back by K_p d once the wall is
    reached (and resists the approach before it); the force integral works it off, and both
    settle at f_d. The hybrid scheme meets the wall earlier and faster.

    Claims: both settle at f_d (the steady part of "identical"); the difference between the
    schemes is the position loop's pull: it is linear in d, so doubling d (the companions at
    2d) doubles the largest force difference. The paper's "identical", measured with event
    (i)'s tolerances, is reported in the second claim's value; it does not hold here."""

    name = "chiaverini-event-ii"
    summary = "wall farther than planned: both settle at f_d; they differ transiently by the parallel position loop's pull K_p d"
    source = f"{SOURCE}, case study, event (ii)"
    wall_shift_m: float = 0.002
    final_force_fraction: float = 0.01  # "settle at f_d": within 1 % over the last 0.2 s
    linearity_tolerance: float = 0.1  # doubling d doubles the difference to within 10 %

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
        return claims_mod.eventii_claims(self, result, companions)


@register
@dataclass(frozen=True)
class ChiaveriniEventIII(_EventTask):
    """Event (iii): the wall is nearer than planned (the planned contact lies beyond it).
    The hybrid scheme is still under position control at impact and pushes into the wall;
    the parallel scheme's force loop (f_d = 0 before the planned contact) is active during
    the impact. Hybrid reaches a much higher contact force."""

    name = "chiaverini-event-iii"
    summary = "wall nearer than planned: hybrid reaches a much higher contact force than parallel"
    source = f"{SOURCE}, case study, event (iii)"
    wall_shift_m: float = -0.02
    much_higher_ratio: float = 2.0  # "much higher": at least twice the parallel peak

    def claims(self, result: Result, companions: dict[str, Result]) -> list[Claim]:
        return claims_mod.eventiii_claims(self, result, companions)


@register
@dataclass(frozen=True)
class ChiaveriniImpact(_EventTask):
    """Event (iii) with an impact velocity that is not negligible (Fig. 10): the same plan,
    with the wall standing nearer and nearer, so that the end effector meets it earlier on
    the trapezoidal profile, at a higher speed, and the planned contact lies farther beyond
    it. For each wall position (``wall_nearer_m``) the parallel and the hybrid schemes run;
    the gap between their peak contact forces grows with the impact velocity.

    What grows: the hybrid scheme's stiff position loop keeps driving toward the planned end,
    so its force rises with the planned overshoot, while the parallel scheme's force loop
    (f_d = 0 until the planned contact) holds its force near the set point. At a fixed
    overshoot and a faster plan instead (the wall 2 cm nearer, the line run in 2 s down to
    0.2 s: impact at 0.07 to 0.67 m/s), the gap measured here shrinks, from 15.8 N to −7.8 N:
    the parallel scheme's impact peak grows with speed, because its force loop with K_f = 1
    resists penetration less than the arm's own inertia does under the hybrid position loop
    (M_d Λ⁻¹ ≈ 2.1 along the normal for this arm). The paper's Fig. 10 is read here as the
    former: one plan, the wall met at speed."""

    name = "chiaverini-impact"
    summary = "event iii at growing impact velocity: the hybrid-parallel gap in peak contact force grows"
    source = f"{SOURCE}, case study, event (iii) and Fig. 10"
    sim: SimSettings = field(default_factory=lambda: SimSettings(duration=2.0))
    wall_nearer_m: tuple = (0.002, 0.005, 0.01, 0.02)  # how much nearer than planned [m], one run each

    def __post_init__(self) -> None:
        super().__post_init__()
        shifts = as_vector(self.wall_nearer_m, len(np.atleast_1d(self.wall_nearer_m)), "wall_nearer_m")
        if len(shifts) < 3 or np.any(shifts <= 0.0) or np.any(np.diff(shifts) <= 0.0):
            raise ConfigError(f"wall_nearer_m: expected at least three increasing positive distances [m], "
                              f"got {list(self.wall_nearer_m)}")
        if shifts[-1] >= self.line_m:
            raise ConfigError(f"wall_nearer_m: expected distances shorter than the line ({self.line_m} m), "
                              f"got {shifts[-1]}")

    def companions(self) -> dict[str, Scenario]:
        if self.wall_shift_m != 0.0 or self.scheme != "parallel":
            return {}
        return {f"{scheme} {d * 1e3:g} mm": replace(self, wall_shift_m=-d, scheme=scheme)
                for d in self.wall_nearer_m for scheme in ("parallel", "hybrid")}

    def claims(self, result: Result, companions: dict[str, Result]) -> list[Claim]:
        return claims_mod.impact_claims(self, result, companions)
