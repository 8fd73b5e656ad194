"""Scenarios of Ohkami, Matsunaga & Lakhani 1996, "Force control of kinematically
constrained manipulators in the presence of contact-point disturbances": §3, disturbance
rejection in the frequency domain (Table 1, Figs 1 and 4–6), on the testbed of Table 3;
§4, the kinematically constrained link and its disturbance feedback (eqs 8–10, Fig. 8);
§5, the experiment (Fig. 10); §6.4, the 2-link arm on a moving wall (Figs 12–13).
"""

from __future__ import annotations

import math
from dataclasses import dataclass, field, fields, replace
from functools import cached_property
from typing import TYPE_CHECKING, ClassVar, TypedDict

import numpy as np

from ..._validation import positive
from ...analysis.compliant_loop import compliant_disturbance_loop  # noqa: F401 (public name)
from ...analysis.constrained import design_plane_constraint_lqr, planar_two_link_ik
from ...analysis.disturbance import (
    KGF,
    ContactTestbed,
    disturbance_transfer_function,
    sampled_disturbance_response,
    sampled_loop_poles,
)
from ...analysis.linear_models import explicit_force_open_loop, testbed_force_open_loop
from ...control import ConstrainedLQR, ExplicitForceControl
from ...control.constrained_link import DisturbanceFeedbackForceControl
from ...environments import LinearSpring, PlaneConstraint, PlaneContact
from ...errors import ConfigError
from ...profiles import Hold, Profile, RoundedTriangle, Sine
from ...robots import LinearAxis, ohkami_2link, ohkami_testbed
from ...sim import (
    AccelerometerSpec,
    ActuatorSpec,
    ForceSensorSpec,
    Plant,
    ReferenceGenerator,
    ReferencePlan,
    SimulationSetup,
)
from ...sim.result import Result
from ..base import Claim, Scenario, SimSettings, register
from . import claims as _claims
from . import figures as _figures

if TYPE_CHECKING:  # pragma: no cover - python-control is imported where a function needs it
    import control as ct

SOURCE = "Ohkami, Matsunaga & Lakhani 1996"


class _LoopGainsBase(TypedDict):
    K_f: float


class _LoopGains(_LoopGainsBase, total=False):
    """The gains of one simulated loop (:meth:`OhkamiBode.gains`): K_f, and K_i or K_d."""

    K_i: float
    K_d: float


@dataclass(frozen=True)
class MultiSine(Profile):
    """s(t) = amplitude · Σ_k sin(ω_k t) [m]: the surface motion of the frequency-response runs,
    several frequencies at once (one run per controller)."""

    amplitude: float = 0.0
    omegas_rad_per_s: tuple = ()

    def __call__(self, t: float) -> tuple[float, float, float]:
        s = sd = sdd = 0.0
        for w in self.omegas_rad_per_s:  # in Python floats: four times a physics step under RK4
            x = float(w) * float(t)
            sn, cs = math.sin(x), math.cos(x)
            s, sd, sdd = s + sn, sd + w * cs, sdd - w * w * sn
        a = self.amplitude
        return (a * s, a * sd, a * sdd)


def _check_testbed(omega_n: float, zeta: float, k_e_kgf_per_m: float) -> None:
    """The testbed's J = k_e/ω_n² and b = 2ζω_nJ must be finite and J > 0 (ω_n = 1e-300
    or 1e300 overflows them): a ConfigError naming omega_n, zeta and k_e_kgf_per_m."""
    try:
        tb = ContactTestbed(omega_n, zeta, k_e_kgf_per_m * KGF)
        J, b = tb.J, tb.b
    except (ZeroDivisionError, OverflowError):
        J = b = math.nan
    if not (math.isfinite(J) and J > 0.0 and math.isfinite(b)):
        raise ConfigError(f"omega_n: expected a value for which the testbed's mass J = k_e/omega_n² and damping "
                          f"b = 2 zeta omega_n J are finite and J > 0, got omega_n = {omega_n!r} with zeta = {zeta!r}, "
                          f"k_e_kgf_per_m = {k_e_kgf_per_m!r} (J = {J!r}, b = {b!r})")


@register
@dataclass(frozen=True)
class OhkamiBode(Scenario):
    """Disturbance rejection of P, PI and PD force control (Table 1) on the 1-link testbed
    (Table 3: ω_n = 340.8 rad/s, ζ = 0.1604, k_e = 1818 kgf/m; J = k_e/ω_n², b = 2ζω_nJ).

    The simulated loop (the link J ẍ + b ẋ = u − F on the spring k_e, ``u = K_f e``,
    ``+ K_i ∫e`` or ``+ K_d ė`` sampled at 10 kHz, an ideal actuator as in Table 1) under a
    surface motion D(t) = amplitude · Σ sin(ω_k t) toward the link: the amplitude and
    phase of the contact force at each ω_k (a least-squares fit) against Table 1's F/D
    with the controller sampled and held as the loop runs it (:meth:`sampled_table1`), for P (the main run), PI and PD (companions; PI minus its run with the surface at
    rest, which removes the slow preload transient of its integral). Figures: the Bode
    magnitudes of Figs 4–6 with the simulated points, and the tip-to-surface transfer of
    Fig. 1. See docs/scenarios/ohkami-bode.md.
    """

    name = "ohkami-bode"
    summary = "the simulated P, PI, PD force loops' response to surface motion against Table 1's F/D (Figs 4-6)"
    source = f"{SOURCE}, §3, Table 1, Figs 1 and 4-6"
    witnesses = _claims.BODE_WITNESSES

    # RK4: the contact never separates, and the response at the resonance needs the plant
    # integrated to convergence (semi-implicit Euler at one step a sample leads its phase by
    # about the hold's lag, the claims' witness)
    sim: SimSettings = field(default_factory=lambda: SimSettings(duration=0.5, control_rate_hz=10_000.0,
                                                                 integrator="rk4"))
    omega_n: float = 340.8
    zeta: float = 0.1604
    k_e_kgf_per_m: float = 1818.0
    actuator_pole: float = 1320.0  # [rad/s] Table 3's actuator pole (used only with actuator_lag)
    actuator_lag: bool = False  # the simulated actuator: ideal (Table 1) or the identified lag
    K_f_values: tuple = (0.5, 1.0, 2.0, 5.0)  # [1] Fig. 4
    K_i_values: tuple = (1.0, 5.0, 20.0)  # Fig. 5, with K_f = 2.0
    K_d_values: tuple = (0.0, 2e-4, 5e-4, 1e-3)  # Fig. 6, with K_f = 2.0
    K_f: float = 2.0  # [1] the simulated loops' proportional gain (the PI and PD plots' K_f, Figs 5, 6)
    K_i: float = 20.0  # [1/s] the simulated PI's integral gain (Fig. 5's largest)
    K_d: float = 5e-4  # [s] the simulated PD's derivative gain (Fig. 6)
    preload_N: float = 20.0  # F_d
    amplitude_m: float = 5e-5  # of each sine of D
    # below, at and above the K_f = 2 resonance (590 rad/s), and Figs 4-6's top; the P loop's
    # resonance is added when none is near it (frequencies_rad_per_s)
    omegas_rad_per_s: tuple = (20.0, 200.0, 600.0, 2000.0, 10000.0)
    control: str = "P"  # this run: "P" (main), "PI" or "PD"
    surface_moves: bool = True  # False: the PI reference run with the surface at rest

    def __post_init__(self) -> None:
        super().__post_init__()
        for name in ("omega_n", "zeta", "k_e_kgf_per_m", "actuator_pole", "K_f", "K_i", "K_d", "preload_N",
                     "amplitude_m"):
            positive(getattr(self, name), name)
        _check_testbed(self.omega_n, self.zeta, self.k_e_kgf_per_m)
        for name in ("K_f_values", "K_i_values", "K_d_values"):
            values = getattr(self, name)
            if not values or any(isinstance(v, bool) or not isinstance(v, (int, float)) or not np.isfinite(v) or v < 0
                                 for v in values) or (name == "K_i_values" and 0 in values):
                kind = "positive" if name == "K_i_values" else "non-negative"
                raise ConfigError(f"{name}: expected a list of finite {kind} gains, got {list(values)!r}")
        if self.control not in ("P", "PI", "PD"):
            raise ConfigError(f"control: expected 'P', 'PI' or 'PD', got {self.control!r}")
        if len(self.K_d_values) < 2 or any(b <= a for a, b in zip(self.K_d_values, self.K_d_values[1:])):
            raise ConfigError(f"K_d_values: expected at least two increasing gains, got {list(self.K_d_values)}")
        if not self.omegas_rad_per_s or any(not w > 0 for w in self.omegas_rad_per_s):
            raise ConfigError(f"omegas_rad_per_s: expected positive frequencies, got {list(self.omegas_rad_per_s)}")
        if self.sim.duration <= _claims.BODE_FIT_FROM_S:
            raise ConfigError(f"sim.duration: expected more than the fit's start {_claims.BODE_FIT_FROM_S} s, "
                              f"got {self.sim.duration}")

    @property
    def testbed(self) -> ContactTestbed:
        return ContactTestbed(self.omega_n, self.zeta, self.k_e_kgf_per_m * KGF, self.actuator_pole)

    @property
    def p_resonance_rad_per_s(self) -> float:
        """The P loop's resonance √(k_e (1 + K_f)/J) [rad/s], where Figs 4-6 peak."""
        tb = self.testbed
        return float(np.sqrt(tb.k_e * (1.0 + self.K_f) / tb.J))

    @property
    def frequencies_rad_per_s(self) -> tuple[float, ...]:
        """The surface motion's frequencies [rad/s]: ``omegas_rad_per_s``, and the P loop's
        resonance (:attr:`p_resonance_rad_per_s`) unless one of them lies within the fit's
        resolution 2π/(duration − BODE_FIT_FROM_S) of it (there |F/D| is within a few per cent
        of its peak, whose half-power width is 2ζ_cl ω ≈ 95 rad/s at K_f = 2); sorted. So the
        peak is simulated whatever the gains and the testbed."""
        ws = sorted(float(w) for w in self.omegas_rad_per_s)
        w_r = self.p_resonance_rad_per_s
        resolution = 2.0 * np.pi / (self.sim.duration - _claims.BODE_FIT_FROM_S)
        if all(abs(w - w_r) > resolution for w in ws):
            ws = sorted(ws + [w_r])
        return tuple(ws)

    def gains(self, kind: str) -> _LoopGains:
        """The simulated loop's gains for ``kind`` ("P", "PI", "PD")."""
        table: dict[str, _LoopGains] = {"P": {"K_f": self.K_f}, "PI": {"K_f": self.K_f, "K_i": self.K_i},
                                       "PD": {"K_f": self.K_f, "K_d": self.K_d}}
        return table[kind]

    def _tf(self, kind: str, **gains):
        tb = self.testbed
        return disturbance_transfer_function(kind, J=tb.J, b=tb.b, k_e=tb.k_e, **gains)

    def table1(self, kind: str):
        """Table 1's F/D [N/m] at the simulated loop's gains (ideal actuator)."""
        return self._tf(kind, **self.gains(kind))

    def sampled_table1(self, kind: str) -> np.ndarray:
        """Table 1's F/D [N/m, complex] at :attr:`frequencies_rad_per_s` with the controller sampled
        and held at ``sim.control_rate_hz``, as the simulated loop runs it
        (:func:`~forcecontrol.analysis.disturbance.sampled_disturbance_response`)."""
        tb = self.testbed
        return sampled_disturbance_response(kind, self.frequencies_rad_per_s, J=tb.J, b=tb.b, k_e=tb.k_e,
                                            sample_time=1.0 / self.sim.control_rate_hz, **self.gains(kind))

    def sampled_poles(self, kind: str) -> np.ndarray:
        """The poles [rad/s] of ``kind``'s loop sampled at ``sim.control_rate_hz``, as the simulated
        loop runs it (:func:`~forcecontrol.analysis.disturbance.sampled_loop_poles`): the modes of
        its transients, which the fit of the response takes out (:func:`.claims.bode_response`)."""
        tb = self.testbed
        return sampled_loop_poles(kind, J=tb.J, b=tb.b, k_e=tb.k_e, sample_time=1.0 / self.sim.control_rate_hz,
                                  **self.gains(kind))

    @property
    def surface_motion(self) -> MultiSine:
        """D(t), the surface's motion toward the link [m]."""
        return MultiSine(self.amplitude_m, self.frequencies_rad_per_s)

    def companions(self) -> dict[str, Scenario]:
        if not self.surface_moves:
            return {}
        rest: dict[str, Scenario] = {"PI, surface at rest": replace(self, control="PI", surface_moves=False)}
        if self.control == "PI":
            return rest
        if self.control == "PD":
            return {}
        return {"PI": replace(self, control="PI"), **rest, "PD": replace(self, control="PD")}

    def build(self) -> SimulationSetup:
        tb = self.testbed
        D = self.surface_motion
        # the surface's rest position F_d/k_e behind the link; the plane coordinate s = −D
        motion = replace(D, amplitude=-D.amplitude) if self.surface_moves else Hold()
        wall = PlaneContact("surface", "tip", [1, 0, 0], [-self.preload_N / tb.k_e, 0, 0], LinearSpring(tb.k_e),
                            motion=motion)
        ctrl = ExplicitForceControl(LinearAxis(tb.J, tb.b), "tip", normal=[1, 0, 0], **self.gains(self.control))
        plan = ReferencePlan(wrench_origin=(self.preload_N, 0, 0, 0, 0, 0))
        actuators = ActuatorSpec(tau_limits=None, lag_time_constant=1.0 / tb.actuator_pole) if self.actuator_lag else ActuatorSpec()
        return SimulationSetup(
            plant=Plant(LinearAxis(tb.J, tb.b), [wall]), controller=ctrl, reference=ReferenceGenerator(plan), q0=[0.0],
            duration=self.sim.duration, control_rate_hz=self.sim.control_rate_hz, integrator=self.sim.integrator,
            substeps=self.sim.substeps, force_sensors=[ForceSensorSpec("ft", "tip")], seed=self.seed,
            log_frames=("tip",), actuators=actuators,
            metadata={"primary": {"contact": "surface", "normal": [1.0, 0.0, 0.0], "frame": "tip", "t_step": 0.0}},
        )

    def _all(self):
        """(label, kind, gains, transfer function) of every plotted case."""
        out = [(f"P, K_f = {k:g}", "P", {"K_f": k}) for k in self.K_f_values]
        out += [(f"PI, K_i = {k:g}", "PI", {"K_f": self.K_f, "K_i": k}) for k in self.K_i_values]
        out += [(f"PD, K_d = {k:g}", "PD", {"K_f": self.K_f, "K_d": k}) for k in self.K_d_values]
        return [(label, kind, g, self._tf(kind, **g)) for label, kind, g in out]

    def linear_models(self) -> dict[str, ct.LTI]:
        """The force loops of every plotted case (Figs 4–6), broken at the force error:
        ``L = k_e C / (J s² + b s + k_e)`` (:func:`~forcecontrol.analysis.linear_models.explicit_force_open_loop`),
        with the ideal actuator of Table 1 as in the claims and the simulated runs; 1 + L = 0
        is the characteristic equation of each F/D."""
        tb = self.testbed
        return {f"force loop at the force error, {label}": explicit_force_open_loop(kind, J=tb.J, b=tb.b, k_e=tb.k_e, **g)
                for label, kind, g, _ in self._all()}

    def p_force_loop(self, k_e: float, K_f: float, *, actuator_lag: bool) -> ct.TransferFunction:
        """The P loop of Table 1 broken at the force error on a contact of stiffness k_e [N/m],
        the link's J and b held (the testbed's), K_f [1]; with ``actuator_lag`` Table 3's
        actuator G_a = a/(s + a) (a = ``actuator_pole``):

            L(s) = K_f k_e G_a(s) / (J s² + b s + k_e),

        :func:`~forcecontrol.analysis.linear_models.explicit_force_open_loop` ("P") built from
        its polynomials (no cancellation to do), so that a stability map can afford one per
        grid point."""
        import control as ct

        tb = self.testbed
        k_e, K_f = positive(k_e, "k_e"), positive(K_f, "K_f", allow_zero=True)
        den = np.array([tb.J, tb.b, k_e])
        if not actuator_lag:
            return ct.tf([K_f * k_e], den)
        a = tb.actuator_pole
        return ct.tf([K_f * k_e * a], np.polymul([1.0, a], den))

    def stiffness_overrides(self, k_e: float) -> dict[str, float]:
        """The overrides that put the link on a contact of stiffness k_e [N/m] and keep its J
        and b: ``k_e_kgf_per_m``, ``omega_n`` = √(k_e/J) and ``zeta`` = b / (2 √(k_e J))."""
        tb = self.testbed
        k_e = positive(k_e, "k_e")
        return {"k_e_kgf_per_m": k_e / KGF, "omega_n": float(np.sqrt(k_e / tb.J)),
                "zeta": float(tb.b / (2.0 * np.sqrt(k_e * tb.J)))}

    def claims(self, result: Result, companions: dict[str, Result]) -> list[Claim]:
        return _claims.bode_claims(self, result, companions)

    def figures(self, result: Result, companions: dict[str, Result]) -> dict:
        return _figures.bode_figures(self, result, companions)


@register
@dataclass(frozen=True)
class OhkamiTwoLinkLQR(Scenario):
    """§6.4 (Figs 12–13): a 2-link planar arm (1 m links, 1 kg point masses at the distal
    ends) keeps its tip on the wall Φ = x − s(t) = 0 while regulating the normal force λ and
    the tip's height y, by LQR on the linearised constrained dynamics augmented with
    z = ∫δλ and the wall's exosystem (eqs 27–51). Linearised at (x, y, λ) = (0, 1.3, 6);
    start at (0, 1.25, 5.5). Main run without wall motion; companion with
    Φ = x − 0.05 sin(πt) (0.05 m, 0.5 Hz). The weights Q (on y, δλ, z) and R are fields
    (the paper gives none). Claims (Fig. 13): still wall, the force regulated in under
    0.1 s and every error settled within 3 s; moving wall, a steady fluctuation after 3 s
    with y within 5 cm and no appreciable force error. See docs/scenarios/ohkami-2link-lqr.md.
    """

    name = "ohkami-2link-lqr"
    summary = "2-link arm on a moving wall: LQR with force integral and exosystem regulates y and λ (Figs 12-13)"
    source = f"{SOURCE}, §6.4, Figs 12-13"
    witnesses = _claims.LQR_WITNESSES
    witness_base: ClassVar[dict] = {"sim.control_rate_hz": 500.0}  # half the cost; every claim holds there too

    sim: SimSettings = field(default_factory=lambda: SimSettings(duration=7.0))
    y0: float = 1.3  # [m] the linearisation point's height
    lam0: float = 6.0  # [N] its multiplier
    y_start: float = 1.25
    lam_start: float = 5.5
    wall_amplitude_m: float = 0.05
    wall_freq_hz: float = 0.5
    disturbance: bool = False
    # the LQR's design inputs, weights of a dimensionless cost (eq. 48; the paper gives none): chosen for
    # Fig. 13's picture (the errors settled in 2-3 s, y within 5 cm on the moving wall); the gain K follows
    # from them by the continuous Riccati equation on the motion along the wall (analysis.constrained)
    Q_y: float = 10.0  # [1/m²] on the height error y
    Q_lambda: float = 1.0  # [1/N²] on the force error δλ
    Q_z: float = 1e4  # [1/(N s)²] on its integral z = ∫δλ dt
    R: float = 1.0  # [1/(N m)²] on the joint torques
    exosystem_feedforward: bool = True  # the controller knows the wall's motion (the exosystem states)

    def __post_init__(self) -> None:
        super().__post_init__()
        for name in ("y0", "lam0", "y_start", "wall_amplitude_m", "wall_freq_hz", "Q_y", "Q_lambda", "Q_z", "R"):
            positive(getattr(self, name), name)
        need = _claims.LQR_SETTLE_S + 2.0 / self.wall_freq_hz
        if self.sim.duration < need:
            raise ConfigError(f"sim.duration: expected at least {need:g} s (the paper's 3 s and two wall periods), "
                              f"got {self.sim.duration}")

    def companions(self) -> dict[str, Scenario]:
        return {} if self.disturbance else {"with the wall moving": replace(self, disturbance=True)}

    def _motion(self):
        return Sine(self.wall_amplitude_m, self.wall_freq_hz) if self.disturbance else Hold()

    @cached_property
    def _design(self):
        try:
            q0 = planar_two_link_ik(1.0, 1.0, 0.0, self.y0)
        except ConfigError as exc:
            raise ConfigError(f"y0: expected a height the arm's tip reaches on the wall x = 0, got {self.y0!r} m ({exc})") from None
        omega = 2 * np.pi * self.wall_freq_hz
        try:
            with np.errstate(all="ignore"):  # an overflow here ends as the ConfigError below, not as noise
                design = design_plane_constraint_lqr(ohkami_2link(), "tip", q0, self.lam0, omega,
                                                     weights=(self.Q_y, self.Q_lambda, self.Q_z), R=self.R)
        except ConfigError:
            raise
        except (np.linalg.LinAlgError, ValueError, ZeroDivisionError, OverflowError) as exc:
            design = {"K": np.array([np.nan]), "error": f"{type(exc).__name__}: {str(exc).splitlines()[0]}"}
        if not np.all(np.isfinite(design["K"])):
            inputs = ("y0", "lam0", "wall_freq_hz", "Q_y", "Q_lambda", "Q_z", "R")
            defaults = {f.name: f.default for f in fields(self) if f.name in inputs}
            changed = [n for n in inputs if getattr(self, n) != defaults[n]] or list(inputs[3:])
            raise ConfigError(
                f"{', '.join(changed)}: the LQR design (its continuous Riccati equation, linearised at y0 = {self.y0!r} m, "
                f"lam0 = {self.lam0!r} N, wall_freq_hz = {self.wall_freq_hz!r}) has no finite solution for Q = "
                f"({self.Q_y!r}, {self.Q_lambda!r}, {self.Q_z!r}), R = {self.R!r}"
                + (f" ({design['error']})" if "error" in design else ""))
        return q0, design

    def build(self) -> SimulationSetup:
        arm = ohkami_2link()
        motion = self._motion()
        q0, design = self._design
        s, sd, _ = motion(0.0)
        try:
            q_start = planar_two_link_ik(1.0, 1.0, s, self.y_start)
        except ConfigError as exc:
            raise ConfigError(f"y_start: expected a height the arm's tip reaches on the wall, got {self.y_start!r} m ({exc})") from None
        qd_start = np.linalg.solve(arm.frame_state(q_start, np.zeros(2), "tip").J[:2], [sd, 0.0])
        # the start's force: the actuators hold the rest torque of λ_start at the start pose
        st = arm.state(q_start, qd_start, ["tip"])
        tau_start = st.tau_bias - st.frame("tip").J[:1].T @ np.array([self.lam_start])
        ctrl = ConstrainedLQR(ohkami_2link(), "tip", q0=q0, tau0=design["tau0"], lam0=self.lam0, K=design["K"],
                              motion=motion if self.exosystem_feedforward else Hold())
        wall = PlaneConstraint("wall", "tip", [1.0, 0.0, 0.0], motion=motion)
        return SimulationSetup(
            plant=Plant(arm, constraints=[wall]), controller=ctrl, reference=ReferenceGenerator(
                ReferencePlan(position_origin=(0.0, self.y0, 0.0), wrench_origin=(-self.lam0, 0, 0, 0, 0, 0))),
            q0=q_start, qd0=qd_start, tau0=tau_start, duration=self.sim.duration, control_rate_hz=self.sim.control_rate_hz,
            integrator=self.sim.integrator, substeps=self.sim.substeps, force_sensors=[ForceSensorSpec("ft", "tip")],
            seed=self.seed, log_frames=("tip",),
            metadata={"primary": {"contact": "wall", "normal": [-1.0, 0.0, 0.0], "frame": "tip", "t_step": 0.0}},
        )

    def claims(self, result: Result, companions: dict[str, Result]) -> list[Claim]:
        return _claims.lqr_claims(self, result, companions)


@register
@dataclass(frozen=True)
class OhkamiNonlinearFeedback(Scenario):
    """§4, Fig. 8: the 1-link testbed (link 0.23 m, 0.0036 kg m² about the pivot) presses on
    a plate that moves its tip by a 1 Hz sine of 0.05 m. Pure PI force control
    (K_p = 0.3, K_i = 2.0; the companion run) against the same PI with the disturbance
    feedback linearisation of eq. 9, which needs the tip acceleration (an accelerometer):
    the latter removes the disturbance-induced force error (eq. 10). Figure: Fig. 8's force
    and torque of both laws. See docs/scenarios/ohkami-nonlinear-feedback.md."""

    name = "ohkami-nonlinear-feedback"
    summary = "a plate moves the link's tip: disturbance feedback linearisation cuts the force error of pure PI (Fig. 8)"
    source = f"{SOURCE}, §4, eqs 8-10, Fig. 8"
    witnesses = _claims.NONLINEAR_FEEDBACK_WITNESSES
    witness_base: ClassVar[dict] = {"sim.duration": 2.5}  # half a plate period measured: both claims hold there

    sim: SimSettings = field(default_factory=lambda: SimSettings(duration=4.0))
    amplitude_m: float = 0.05
    freq_hz: float = 1.0
    K_p: float = 0.3  # [1] the PI's proportional gain (§4, Fig. 8)
    K_i: float = 2.0  # [1/s] its integral gain (§4, Fig. 8)
    desired_force_N: float = 5.0
    nonlinear: bool = True  # this run: PI + eq. 9 (main) or pure PI (the companion)
    disturbance_feedback: bool = True  # the eq. 9 run feeds back ξ̂ (False: it is PI as well)
    accelerometer_cutoff_hz: float | None = None  # the tip accelerometer's low-pass (None: none)

    def __post_init__(self) -> None:
        super().__post_init__()
        for name in ("amplitude_m", "freq_hz", "K_i", "desired_force_N"):
            positive(getattr(self, name), name)
        positive(self.K_p, "K_p", allow_zero=True)
        if self.accelerometer_cutoff_hz is not None:
            positive(self.accelerometer_cutoff_hz, "accelerometer_cutoff_hz")
        if not _claims.NF_WINDOW_FROM_S < self.sim.duration:
            raise ConfigError(f"sim.duration: expected more than the measurement window's start "
                              f"{_claims.NF_WINDOW_FROM_S} s, got {self.sim.duration}")

    def companions(self) -> dict[str, Scenario]:
        return {"pure PI": replace(self, nonlinear=False)} if self.nonlinear else {}

    def build(self) -> SimulationSetup:
        arm = ohkami_testbed()
        n = np.array([0.0, 1.0, 0.0])
        motion = Sine(self.amplitude_m, self.freq_hz)
        s, sd, _ = motion(0.0)
        l = float(arm.lengths[0])
        q0 = np.array([np.arcsin(s / l)])
        qd0 = np.array([sd / (l * np.cos(q0[0]))])
        ctrl = DisturbanceFeedbackForceControl(ohkami_testbed(), "tip", normal=n, K_p=self.K_p, K_i=self.K_i,
                                               nonlinear=self.nonlinear and self.disturbance_feedback)
        return SimulationSetup(
            plant=Plant(arm, constraints=[PlaneConstraint("plate", "tip", n, motion=motion)]), controller=ctrl,
            reference=ReferenceGenerator(ReferencePlan(wrench_origin=tuple(np.concatenate([self.desired_force_N * n, np.zeros(3)])))),
            q0=q0, qd0=qd0, duration=self.sim.duration, control_rate_hz=self.sim.control_rate_hz,
            integrator=self.sim.integrator, substeps=self.sim.substeps, seed=self.seed,
            force_sensors=[ForceSensorSpec("ft", "tip")],
            accelerometers=[AccelerometerSpec("acc", "tip", cutoff_hz=self.accelerometer_cutoff_hz)], log_frames=("tip",),
            metadata={"primary": {"contact": "plate", "normal": n.tolist(), "frame": "tip", "t_step": 0.0}},
        )

    def _rms_error(self, r: Result) -> float:
        """RMS [N] of F_d − F, F the true contact force along the plate normal, from NF_WINDOW_FROM_S on."""
        late = r.t >= _claims.NF_WINDOW_FROM_S
        return float(np.sqrt(np.mean((r["h_true_plate"][late, 1] - self.desired_force_N) ** 2)))

    def claims(self, result: Result, companions: dict[str, Result]) -> list[Claim]:
        return _claims.nonlinear_feedback_claims(self, result, companions)

    def figures(self, result: Result, companions: dict[str, Result]) -> dict:
        return _figures.nonlinear_feedback_figures(self, result, companions)


@register
@dataclass(frozen=True)
class OhkamiFeedbackRobustness(OhkamiNonlinearFeedback):
    """§4, Fig. 10's lesson: the disturbance feedback needs exact parameters and fresh
    signals. Sweeps a delay of the force sensor, the accelerometer and the actuator together
    (``delays_ms``) and an inertia error of the controller's model (``inertia_scales``), each
    against pure PI under the same delay. Claims: the advantage shrinks as the delay grows,
    is lost by the largest swept delay, and a ±20 % inertia error degrades the feedback.
    See docs/scenarios/ohkami-feedback-robustness.md."""

    name = "ohkami-feedback-robustness"
    summary = "the disturbance feedback's advantage shrinks with sensor/actuator delay and model error; where it is lost"
    source = f"{SOURCE}, §4 and Fig. 10"
    witnesses = _claims.ROBUSTNESS_WITNESSES
    # a third of the cost (half a plate period measured at 500 Hz): every claim holds there
    witness_base: ClassVar[dict] = {"sim.control_rate_hz": 500.0, "sim.duration": 2.5}

    delays_ms: tuple = (0.0, 10.0, 80.0)
    inertia_scales: tuple = (0.8, 1.2)
    delay_ms: float = 0.0  # this run's delay
    inertia_scale: float = 1.0  # this run's model inertia factor

    def __post_init__(self) -> None:
        super().__post_init__()
        if 0.0 not in self.delays_ms or any(not d >= 0.0 for d in self.delays_ms):
            raise ConfigError(f"delays_ms: expected delays >= 0 [ms] including 0 (the reference), got {list(self.delays_ms)}")
        if any(not k > 0.0 for k in self.inertia_scales):
            raise ConfigError(f"inertia_scales: expected positive factors, got {list(self.inertia_scales)}")
        positive(self.delay_ms, "delay_ms", allow_zero=True)
        positive(self.inertia_scale, "inertia_scale")

    def figures(self, result: Result, companions: dict[str, Result]) -> dict:
        return {}

    def companions(self) -> dict[str, Scenario]:
        if self.delay_ms or self.inertia_scale != 1.0 or not self.nonlinear:
            return {}
        runs: dict[str, Scenario] = {}
        for d in self.delays_ms:
            for nl in (True, False):
                if d == 0.0 and nl:
                    continue
                runs[f"{'nonlinear' if nl else 'PI'} {d:g} ms"] = replace(self, delay_ms=d, nonlinear=nl)
        for k in self.inertia_scales:
            runs[f"nonlinear, inertia x{k:g}"] = replace(self, inertia_scale=k)
        return runs

    def build(self) -> SimulationSetup:
        setup = super().build()
        d = int(round(self.delay_ms * 1e-3 * self.sim.control_rate_hz))
        setup.force_sensors = [ForceSensorSpec("ft", "tip", delay_samples=d)]
        setup.accelerometers = [AccelerometerSpec("acc", "tip", cutoff_hz=self.accelerometer_cutoff_hz, delay_samples=d)]
        setup.actuators = ActuatorSpec(delay_samples=d)
        if self.inertia_scale != 1.0:
            setup.controller.model = setup.controller.model.scaled_inertia(self.inertia_scale)
        return setup

    def claims(self, result: Result, companions: dict[str, Result]) -> list[Claim]:
        return _claims.robustness_claims(self, result, companions)


#: the companions of ohkami-experiment's main run (P on the kinematic contact)
EXPERIMENT_RUNS = ("PI", "PI, K_i per second", "nonlinear", "nonlinear, filtered accelerometer",
                   "nonlinear, parameter error", "P, compliant", "PI, compliant")


@register
@dataclass(frozen=True)
class OhkamiExperiment(Scenario):
    """§5, Fig. 10: the testbed's link holds F_d = 10 N while the plate moves in a ramp-like
    way (a :class:`RoundedTriangle`, ±1 cm, period 2 s, 0.2 s turnarounds), under P
    (K_f = 0.2, the main run), PI (K_f = 0.2, K_i = 0.05, read per sample at 1 kHz, and
    literally per second) and PI with eq. 9's disturbance feedback (ξ̂ = −(b̂ ẋ + Ĵ a_m)).
    The testbed of Table 3 at the tip (J = k_e/ω_n², b = 2ζω_nJ, actuator pole 1320 rad/s,
    force sensor at 50 Hz, a :class:`LinearAxis`), held on the plate (``contact =
    "kinematic"``, §4's assumption) or pressed on it through k_e (``"compliant"``, §3).
    Claims: P's ramp error b v/(1 + K_f); PI's type II; the literal K_i; the spikes cut by
    eq. 9 and given back by a filtered accelerometer or a parameter error; the compliant
    testbed as the kinematic link below its resonance; eq. 9 on the compliant contact,
    stable or not by the reading of Ĵ, b̂ and the accelerometer filter. See
    docs/scenarios/ohkami-experiment.md.
    """

    name = "ohkami-experiment"
    summary = "Fig. 10: P, PI and disturbance feedback on the testbed under ramp-like plate motion, filtered sensors"
    source = f"{SOURCE}, §5, Fig. 10 (with §3, Table 1 and §4, eq. 9)"
    witnesses = _claims.EXPERIMENT_WITNESSES
    witness_base: ClassVar[dict] = {"plate_start_s": 0.2, "sim.duration": 1.4}  # one ramp and one turnaround after the start

    sim: SimSettings = field(default_factory=lambda: SimSettings(duration=3.5, control_rate_hz=1000.0))
    omega_n: float = 340.8
    zeta: float = 0.1604
    k_e_kgf_per_m: float = 1818.0
    actuator_pole: float = 1320.0
    desired_force_N: float = 10.0
    plate_amplitude_m: float = 0.01
    plate_period_s: float = 2.0
    plate_blend_s: float = 0.2
    plate_start_s: float = 0.5
    K_f: float = 0.2  # [1] P and PI's proportional gain (§5, Fig. 10)
    K_i: float = 0.05  # the PI's integral gain (§5, Fig. 10), per sample or per second by K_i_per_sample
    K_i_per_sample: bool = True  # K_i multiplies Σ e_k sampled at K_i_sample_rate_hz: K_i · that rate per second
    K_i_sample_rate_hz: float = 1000.0  # [Hz] the loop rate K_i's Σ e_k is read at (ours: the paper gives none)
    force_cutoff_hz: float = 50.0
    control: str = "P"  # this run: "P", "PI" or "nonlinear" (PI + eq. 9)
    contact: str = "kinematic"  # or "compliant"
    disturbance_feedback: bool = True  # the "nonlinear" runs feed back ξ̂ (False: they are PI)
    accelerometer_cutoff_hz: float | None = None  # the nonlinear runs' accelerometer filter (None: none)
    model_error: float = 0.0  # the nonlinear runs' relative error of Ĵ and b̂
    model_mass_kg: float | None = None  # Ĵ [kg]: None, the identified J; e.g. the link's own 0.068
    cancel_damping: bool = True  # b̂ = b (True) or 0
    filtered_accelerometer_cutoff_hz: float = 10.0  # the filtered companion's
    parameter_error: float = 0.1  # the parameter-error companion's
    runs: tuple = EXPERIMENT_RUNS  # the companions to simulate (a claim is made when its runs are there)

    def __post_init__(self) -> None:
        super().__post_init__()
        for name in ("omega_n", "zeta", "k_e_kgf_per_m", "actuator_pole", "desired_force_N", "plate_amplitude_m",
                     "plate_period_s", "plate_blend_s", "K_f", "force_cutoff_hz", "filtered_accelerometer_cutoff_hz",
                     "parameter_error", "K_i_sample_rate_hz"):
            positive(getattr(self, name), name)
        _check_testbed(self.omega_n, self.zeta, self.k_e_kgf_per_m)
        if self.model_mass_kg is not None:
            positive(self.model_mass_kg, "model_mass_kg")
        unknown = [r for r in self.runs if r not in EXPERIMENT_RUNS]
        if unknown:
            raise ConfigError(f"runs: expected names among {list(EXPERIMENT_RUNS)}, got {unknown}")
        positive(self.K_i, "K_i", allow_zero=True)
        positive(self.plate_start_s, "plate_start_s", allow_zero=True)
        if self.control not in ("P", "PI", "nonlinear"):
            raise ConfigError(f"control: expected 'P', 'PI' or 'nonlinear', got {self.control!r}")
        if self.contact not in ("kinematic", "compliant"):
            raise ConfigError(f"contact: expected 'kinematic' or 'compliant', got {self.contact!r}")
        if self.accelerometer_cutoff_hz is not None:
            positive(self.accelerometer_cutoff_hz, "accelerometer_cutoff_hz")
        if not (-1.0 < self.model_error and np.isfinite(self.model_error)):
            raise ConfigError(f"model_error: expected a finite relative error > -1, got {self.model_error!r}")
        self.plate_motion  # validates plate_period_s against plate_blend_s
        if len(self._turnarounds()) < 1:
            raise ConfigError(f"sim.duration: expected at least one full turnaround after the start, got {self.sim.duration} s")

    @property
    def testbed(self) -> ContactTestbed:
        return ContactTestbed(self.omega_n, self.zeta, self.k_e_kgf_per_m * KGF, self.actuator_pole)

    @property
    def plate_motion(self) -> RoundedTriangle:
        """x_e(t): the plate's displacement away from the link [m]."""
        try:
            return RoundedTriangle(self.plate_amplitude_m, self.plate_period_s, self.plate_blend_s, start=self.plate_start_s)
        except ConfigError as exc:
            raise ConfigError(f"plate_blend_s: {exc}") from None

    @property
    def K_i_per_second(self) -> float:
        """The integral gain of ∫e dt [1/s]: K_i, or, when it multiplies Σ e_k, K_i times the
        rate those samples are taken at, ``K_i_sample_rate_hz`` (the default loop's 1 kHz).

        That rate is the reading's, not the simulation's: the controller integrates e dt at
        every rate, so a run at another ``sim.control_rate_hz`` is the same continuous PI
        sampled otherwise (K_i · control rate would make the integral gain grow with the
        rate, and the run another controller)."""
        return self.K_i * (self.K_i_sample_rate_hz if self.K_i_per_sample else 1.0)

    def companions(self) -> dict[str, Scenario]:
        if (self.control, self.contact) != ("P", "kinematic"):
            return {}
        nl = replace(self, control="nonlinear")
        every = {
            "PI": replace(self, control="PI"),
            "PI, K_i per second": replace(self, control="PI", K_i_per_sample=False),
            "nonlinear": nl,
            "nonlinear, filtered accelerometer": replace(nl, accelerometer_cutoff_hz=self.filtered_accelerometer_cutoff_hz),
            "nonlinear, parameter error": replace(nl, model_error=self.parameter_error),
            "P, compliant": replace(self, contact="compliant"),
            "PI, compliant": replace(self, control="PI", contact="compliant"),
        }
        return {k: v for k, v in every.items() if k in self.runs}

    def build(self) -> SimulationSetup:
        tb = self.testbed
        n = np.array([1.0, 0.0, 0.0])
        motion = self.plate_motion
        if self.contact == "kinematic":
            plant = Plant(LinearAxis(tb.J, tb.b, axis=n), constraints=[PlaneConstraint("plate", "tip", n, motion=motion)])
        else:  # the plate's rest surface F_d/k_e behind the tip's rest position
            plate = PlaneContact("plate", "tip", n, -self.desired_force_N / tb.k_e * n, LinearSpring(tb.k_e), motion=motion)
            plant = Plant(LinearAxis(tb.J, tb.b, axis=n), [plate])
        J_hat, b_hat = self.model
        ctrl = DisturbanceFeedbackForceControl(
            LinearAxis(J_hat, b_hat, axis=n), "tip", normal=n, K_p=self.K_f,
            K_i=self.K_i_per_second if self.control != "P" else 0.0,
            nonlinear=self.control == "nonlinear" and self.disturbance_feedback)
        F_d = self.desired_force_N
        return SimulationSetup(
            plant=plant, controller=ctrl, reference=ReferenceGenerator(ReferencePlan(wrench_origin=(F_d, 0, 0, 0, 0, 0))),
            q0=[motion(0.0)[0]], tau0=[F_d], duration=self.sim.duration, control_rate_hz=self.sim.control_rate_hz,
            integrator=self.sim.integrator, substeps=self.sim.substeps, seed=self.seed,
            force_sensors=[ForceSensorSpec("ft", "tip", cutoff_hz=self.force_cutoff_hz)],
            accelerometers=[AccelerometerSpec("acc", "tip", cutoff_hz=self.accelerometer_cutoff_hz
                                              if self.control == "nonlinear" else None)],
            actuators=ActuatorSpec(tau_limits=None, lag_time_constant=1.0 / tb.actuator_pole), log_frames=("tip",),
            metadata={"primary": {"contact": "plate", "normal": n.tolist(), "frame": "tip", "t_step": 0.0}},
        )

    @property
    def model(self) -> tuple[float, float]:
        """(Ĵ [kg], b̂ [N s/m]) of the controller's model: the identified J (or ``model_mass_kg``)
        and b (or 0 without ``cancel_damping``), times 1 + ``model_error``."""
        tb = self.testbed
        k = 1.0 + self.model_error
        J = tb.J if self.model_mass_kg is None else self.model_mass_kg
        return J * k, (tb.b if self.cancel_damping else 0.0) * k

    def linear_models(self) -> dict[str, ct.LTI]:
        """This run's force loop, broken at the measured force error (actuator lag, force
        filter and, for ``control = "nonlinear"`` on the compliant contact, eq. 9's feedback
        from the tip's own sensors: :func:`~forcecontrol.analysis.linear_models.testbed_force_open_loop`).
        On the compliant contact 1 + L = 0 is the denominator of :func:`compliant_disturbance_loop`."""
        tb = self.testbed
        J_hat, b_hat = self.model
        nonlinear = self.control == "nonlinear" and self.disturbance_feedback
        K_i = self.K_i_per_second if self.control != "P" else 0.0
        L = testbed_force_open_loop(
            J=tb.J, b=tb.b, k_e=tb.k_e if self.contact == "compliant" else None, actuator_pole=tb.actuator_pole,
            K_f=self.K_f, K_i=K_i, force_cutoff_hz=self.force_cutoff_hz,
            model_mass=J_hat if nonlinear else 0.0, model_damping=b_hat if nonlinear else 0.0,
            accelerometer_cutoff_hz=self.accelerometer_cutoff_hz)
        return {f"{self.control} force loop at the force error, {self.contact} contact": L}

    # -- measurements --------------------------------------------------------------------

    def _turnarounds(self) -> list[float]:
        """Centres of the turnarounds after the start whose spike window lies in the run [s]."""
        half, w = 0.5 * self.plate_period_s, 0.5 * self.plate_blend_s + _claims.TURNAROUND_MARGIN_S
        out, c = [], self.plate_start_s + half
        while c + w < self.sim.duration:
            out.append(c)
            c += half
        return out

    def _steady_ramps(self) -> list[tuple[float, float]]:
        """The second half of every ramp that ends inside the run [s]: (from, to)."""
        half, tb = 0.5 * self.plate_period_s, self.plate_blend_s
        out, c = [], self.plate_start_s
        while c + half - 0.5 * tb <= self.sim.duration:
            a, b = c + 0.5 * tb, c + half - 0.5 * tb
            out.append((0.5 * (a + b), b))
            c += half
        return out

    def force_error(self, r: Result) -> np.ndarray:
        """e = F_d − F [N], F the true contact force along the plate normal."""
        return self.desired_force_N - r["h_true_plate"][:, 0]

    def ramp_error(self, r: Result) -> float:
        """Mean |e| [N] over the steady halves of the ramps."""
        sel = np.zeros(r.t.size, dtype=bool)
        for a, b in self._steady_ramps():
            sel |= (r.t >= a) & (r.t < b)
        return float(np.mean(np.abs(self.force_error(r)[sel])))

    def spike(self, r: Result) -> float:
        """Peak |e| [N] within the turnarounds (± turnaround_margin_s), where |ẍ_e| is largest."""
        w = 0.5 * self.plate_blend_s + _claims.TURNAROUND_MARGIN_S
        sel = np.zeros(r.t.size, dtype=bool)
        for c in self._turnarounds():
            sel |= np.abs(r.t - c) <= w
        return float(np.max(np.abs(self.force_error(r)[sel])))

    def rms_error(self, r: Result) -> float:
        """RMS of e [N] from the first turnaround on."""
        late = r.t >= self._turnarounds()[0] - 0.5 * self.plate_period_s
        return float(np.sqrt(np.mean(self.force_error(r)[late] ** 2)))

    def claims(self, result: Result, companions: dict[str, Result]) -> list[Claim]:
        return _claims.experiment_claims(self, result, companions)

    def figures(self, result: Result, companions: dict[str, Result]) -> dict:
        return _figures.experiment_figures(self, result, companions)
