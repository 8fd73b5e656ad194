"""The claims of the Siciliano & Villani 2000 scenarios, their thresholds and witnesses."""

from __future__ import annotations

from dataclasses import dataclass, replace
from typing import Any

import numpy as np
from scipy.optimize import least_squares

from ...analysis.metrics import normal_force, overshoot, settling_time
from ...claims import Witness
from ...control.task_space import wrap_angle
from ...errors import ConfigError
from ...profiles import Quintic
from ...robots import puma560
from ...sim.result import Result
from ...spatial import (
    axis_angle_to_matrix,
    euler_rate_matrix,
    exp_so3,
    log_so3,
    matrix_from_quat,
    matrix_to_euler,
    quaternion_error_full,
    quaternion_error_world,
    skew,
)
from ..base import Claim, register
from .setup import (
    SOURCE,
    TCP,
    ComparisonSetup,
    ComplianceSetup,
    EulerVsQuaternionSetup,
    ForceRegulationSetup,
    ImpedanceSetup,
    ParallelSetup,
    _unit,
    gain_matrix,
)

#: eqs 35, 36 are exact at rest; the run's last sample is within 1 % of the rest point
#: (the slowest closed-loop mode, ~0.3 s, has decayed by e⁻⁸ after 3 s; 1 % allows the
#: semi-implicit Euler step's bias on the stiff contact)
REST_RTOL = 0.01
#: "configuration dependent": the rest moment changes by at least 10 % between the two
#: pitches (10x the rest tolerance, so it cannot be the residue of an unsettled run)
CONFIG_CHANGE_MIN = 0.10


def compliance_rest(K_Pp, K_Po, k: float, n, k_o: float, a, p_d, x_o, R_d, R_o, orientation: str = "ZYX"):
    """The rest point of compliance control against the elastic environment
    ``f = k n nᵀ (p − x_o)``, ``μ = k_o a aᵀ log(R_e R_oᵀ)``: springs in series.

    Translation (eq. 35): ``K_Pp (p_d − p) = k n nᵀ (p − x_o)``, solved for p.
    Rotation (eq. 36, Euler ZYX): ``K_Po (φ_d − φ_e) = Tᵀ(φ_e) μ(R_e)``; with the quaternion
    error (eq. 28) ``K_Po R_e ε_de = μ(R_e)``; both solved for R_e from R_o.
    Returns (p [m], f [N], R_e, μ [N m]), in W."""
    K_Pp, K_Po = gain_matrix(K_Pp, 3, "K_Pp"), gain_matrix(K_Po, 3, "K_Po")
    N = k * np.outer(n, n)
    p = np.linalg.solve(K_Pp + N, K_Pp @ p_d + N @ x_o)
    f = N @ (p - x_o)
    Ko = k_o * np.outer(a, a)

    def residual(r):
        R_e = exp_so3(r) @ R_o
        mu = Ko @ log_so3(R_e @ R_o.T)
        if orientation == "quaternion":
            return K_Po @ quaternion_error_world(R_e, R_d) - mu
        phi_e = matrix_to_euler(R_e, "ZYX")
        return K_Po @ wrap_angle(matrix_to_euler(R_d, "ZYX") - phi_e) - euler_rate_matrix(phi_e, "ZYX").T @ mu

    sol = least_squares(residual, np.zeros(3), xtol=1e-15, ftol=1e-15, gtol=1e-15)
    if np.linalg.norm(sol.fun) > 1e-9:
        raise RuntimeError(f"compliance_rest: no rest state found (residual {np.linalg.norm(sol.fun):.3g})")
    R_e = exp_so3(sol.x) @ R_o
    return p, f, R_e, Ko @ log_so3(R_e @ R_o.T)


@register
@dataclass(frozen=True)
class SicilianoCompliance(ComplianceSetup):
    __doc__ = ComplianceSetup.__doc__

    name = "siciliano-compliance"
    summary = "compliance control: the rest point is K_P⁻¹Hᵀ(φ_e) in series with the environment (eqs 34-36), configuration dependent"
    source = f"{SOURCE}, eqs 30-36"

    witness_base = {"sim.duration": 2.0}
    witnesses = (
        Witness("translational rest point: K_Pp in series with the environment (eq. 35)", {"model_mass_scale": 1.2},
                "eq. 34 holds with exact gravity compensation; a model 20 % heavier adds a gravity force at the tool"),
        Witness("rotational rest point: K_Po φ_de = Tᵀ(φ_e) μ (eq. 36)", {"orientation": "quaternion"},
                "the quaternion law (eq. 28) rests at K_Po R_e ε_de = μ, a different spring than eq. 36"),
        Witness("the rotational compliance depends on the configuration (Tᵀ(φ_e) in eq. 36)", {"orientation": "quaternion"},
                "with the quaternion error in W the rest state is the same at every start orientation"),
    )

    def _rest(self, r: Result, pitch: float):
        sc = replace(self, pitch_rad=pitch)
        _, _, p0, R_start, R_d = sc._geometry
        n, a = _unit(self.surface_normal), _unit(self.twist_axis)
        return compliance_rest(self.K_Pp, self.K_Po, self.surface_stiffness, n, self.twist_stiffness, a,
                               p0 + self.push_m * n, p0, R_d, R_start)

    def claims(self, result: Result, companions: dict[str, Result]) -> list[Claim]:
        _, f_pred, _, mu_pred = self._rest(result, self.pitch_rad)
        h = result["h_true_environment"][-1]
        a = _unit(self.twist_axis)
        claims = [
            Claim.within("translational rest point: K_Pp in series with the environment (eq. 35)", h[:3], f_pred,
                         rtol=REST_RTOL, unit="N", of="f of K_Pp (p_d − p) = k n nᵀ (p − x_o)", source=f"{SOURCE}, eq. 35"),
            Claim.within("rotational rest point: K_Po φ_de = Tᵀ(φ_e) μ (eq. 36)", h[3:], mu_pred, rtol=REST_RTOL,
                         unit="N m", of="μ of K_Po (φ_d − φ_e) = Tᵀ(φ_e) μ(R_e), ZYX", source=f"{SOURCE}, eq. 36"),
        ]
        other = companions.get("pitched")
        if other is not None:
            _, _, _, mu_pitched = self._rest(other, self.companion_pitch_rad)
            m0, m1 = float(h[3:] @ a), float(other["h_true_environment"][-1, 3:] @ a)
            change = abs(m1 - m0) / abs(m0)
            claims.append(Claim.all_of("the rotational compliance depends on the configuration (Tᵀ(φ_e) in eq. 36)", [
                Claim.within(f"pitched {self.companion_pitch_rad:g} rad: eq. 36 there", other["h_true_environment"][-1, 3:],
                             mu_pitched, rtol=REST_RTOL, unit="N m", source=f"{SOURCE}, eq. 36"),
                Claim.at_least("relative change of the rest moment about the twist axis", change, CONFIG_CHANGE_MIN,
                               source=f"{SOURCE}, eq. 36",
                               details={"moment_Nm": m0, "moment_pitched_Nm": m1,
                                        "predicted_Nm": float(mu_pred @ a), "predicted_pitched_Nm": float(mu_pitched @ a)}),
            ], source=f"{SOURCE}, eq. 36"))
        return claims


#: zero-order-hold allowance: the law is computed every T = 1 ms on a loop whose fastest
#: mode is ω ≈ √(K_P/K_M) ≈ 32 rad/s, ω T ≈ 0.03: a few per cent of the error's range
LINEAR_DEV_MAX = 0.05
#: "coupled": the decoupled model with the right diagonal masses misses the response by at
#: least twice what the coupled model of eq. 40 misses
COUPLING_RATIO = 2.0
#: eqs 46, 47: the inner loop's gain K_P,inner = 2500 1/s² against eq. 44's K_M⁻¹K_P ≤ 1000 1/s²
#: weights the disturbance 2.5x less at low frequency: at least 2x less deviation
REJECTION_RATIO = 2.0


def _linear_deviation(t, e, u, K_M, K_D, K_P) -> np.ndarray:
    """Per axis, max |e − e_lin| over the range of e, where e_lin is the response of
    ``K_M ë + K_D ė + K_P e = u`` (diagonal gains) from the initial error at rest."""
    import control as ct

    K_M, K_D, K_P = (np.diag(gain_matrix(g, 3, "gain")) for g in (K_M, K_D, K_P))
    out = np.zeros(3)
    for i in range(3):
        sys = ct.ss([[0.0, 1.0], [-K_P[i] / K_M[i], -K_D[i] / K_M[i]]], [[0.0], [1.0 / K_M[i]]], [[1.0, 0.0]], 0.0)
        e_lin = ct.forced_response(sys, T=t, U=u[:, i], X0=[e[0, i], 0.0]).outputs
        out[i] = np.max(np.abs(e[:, i] - e_lin)) / max(np.ptp(e[:, i]), 1e-12)
    return out


def _euler_error(r: Result, R_d_of_t):
    """(φ_d − φ_e, Tᵀ(φ_e) μ) per sample, ZYX; ``R_d_of_t(t)`` the desired orientation."""
    e, u = np.zeros((len(r.t), 3)), np.zeros((len(r.t), 3))
    for k, (t, qt, mu) in enumerate(zip(r.t, r["quat_ee"], r["h_meas_ft"][:, 3:])):
        phi_e = matrix_to_euler(matrix_from_quat(qt), "ZYX")
        e[k] = wrap_angle(matrix_to_euler(R_d_of_t(t), "ZYX") - phi_e)
        u[k] = euler_rate_matrix(phi_e, "ZYX").T @ mu
    return e, u


@register
@dataclass(frozen=True)
class SicilianoImpedance(ImpedanceSetup):
    __doc__ = ImpedanceSetup.__doc__

    name = "siciliano-impedance"
    summary = "impedance with force measurement is the linear impedance of eqs 44, 45; without it the apparent mass couples the axes (eq. 40)"
    source = f"{SOURCE}, eqs 37-45"

    witness_base = {"sim.duration": 0.6}
    witnesses = (
        Witness("with force measurement the translational error is the linear impedance of eq. 44",
                {"model_mass_scale": 1.5}, "eq. 44 needs B̂ = B: a 50 % mass error leaves part of the inertia in the loop"),
        Witness("with force measurement the rotational error is the Euler impedance of eq. 45",
                {"model_mass_scale": 1.5}, "eq. 45 needs B̂ = B: a 50 % mass error leaves part of the inertia in the loop"),
        Witness("with an inner motion loop p_d − p_e follows the compliant frame's impedance, eq. 49 (tracked by eqs 50, 51)",
                {"inner_stiffness": 25.0, "inner_damping": 10.0, "model_mass_scale": 1.5},
                "with a 50 % model error only the inner loop's feedback keeps e on c; at 5 rad/s it cannot"),
        Witness("a stiff inner motion loop rejects a model error that eq. 44 passes (eqs 46, 47)",
                {"inner_stiffness": 25.0, "inner_damping": 10.0},
                "an inner loop of 5 rad/s is softer than the impedance itself: it rejects nothing"),
        Witness("without force measurement the response follows the coupled apparent mass of eq. 40, not decoupled masses",
                {"stiffness": 1.0, "twist_stiffness": 0.01},
                "with no contact force there is nothing for the apparent mass to couple: both models give the motion alone"),
    )

    def _R_d(self, r: Result):
        """R_d(t) = exp(rotation_rad s(t)) R_e(0), s the quintic of the set-up."""
        R0, a, s = matrix_from_quat(r["quat_ee"][0]), np.asarray(self.rotation_rad, dtype=float), Quintic(1.0, self.move_time_s)
        return lambda t: exp_so3(a * s(t)[0]) @ R0

    def claims(self, result: Result, companions: dict[str, Result]) -> list[Claim]:
        e = result["p_d"] - result["p_ee"]
        dev = _linear_deviation(result.t, e, result["h_meas_ft"][:, :3], self.K_M, self.K_D, self.K_P)
        eo, uo = _euler_error(result, self._R_d(result))
        dev_o = _linear_deviation(result.t, eo, uo, self.K_Mo, self.K_Do, self.K_Po)
        claims = [
            Claim.at_most("with force measurement the translational error is the linear impedance of eq. 44", float(dev.max()),
                          LINEAR_DEV_MAX, what="max |e − e_eq44| over the error's range, worst of x, y, z",
                          details={"per_axis": dev}, source=f"{SOURCE}, eq. 44"),
            Claim.at_most("with force measurement the rotational error is the Euler impedance of eq. 45", float(dev_o.max()),
                          LINEAR_DEV_MAX, what="max |φ_de − φ_eq45| over its range, worst of the three ZYX angles",
                          details={"per_angle": dev_o}, source=f"{SOURCE}, eq. 45"),
        ]
        other = companions.get("without force measurement")
        if other is not None:
            claims.append(self._coupling_claim(other))
        inner = companions.get("inner motion loop")
        if inner is not None:
            e_i = inner["p_d"] - inner["p_ee"]
            dev_i = _linear_deviation(inner.t, e_i, inner["h_meas_ft"][:, :3], self.K_M, self.K_D, self.K_P)
            p_ce = float(np.max(np.linalg.norm(inner["ctrl.p_c"] - inner["p_ee"], axis=1)))
            claims.append(Claim.at_most(
                "with an inner motion loop p_d − p_e follows the compliant frame's impedance, eq. 49 (tracked by eqs 50, 51)",
                float(dev_i.max()), LINEAR_DEV_MAX, what="max |e − e_eq49| over the error's range, worst of x, y, z",
                details={"per_axis": dev_i, "max_p_ce_m": p_ce}, source=f"{SOURCE}, eqs 49-51"))
        w, wi = companions.get("model error"), companions.get("model error, inner motion loop")
        if w is not None and wi is not None:
            d_w = _linear_deviation(w.t, w["p_d"] - w["p_ee"], w["h_meas_ft"][:, :3], self.K_M, self.K_D, self.K_P)
            d_wi = _linear_deviation(wi.t, wi["p_d"] - wi["p_ee"], wi["h_meas_ft"][:, :3], self.K_M, self.K_D, self.K_P)
            claims.append(Claim.ratio_at_least(
                "a stiff inner motion loop rejects a model error that eq. 44 passes (eqs 46, 47)",
                float(d_w.max()), float(d_wi.max()), ratio=REJECTION_RATIO,
                labels=("deviation from eq. 44, model error", "deviation from eq. 49, model error, inner loop"),
                details={"model_mass_scale": self.disturbance_mass_scale}, source=f"{SOURCE}, eqs 46, 47"))
        return claims

    def _coupling_claim(self, r: Result) -> Claim:
        """eq. 38 on the translational rows: ẍ_de + K_D' ẋ_de + K_P' x_de = [J B⁻¹ Jᵀ h]_p (coupled, with
        the rotational rows of h too), against the same with f_i / Λ_ii (Λ = (J B⁻¹ Jᵀ)⁻¹, its diagonal)."""
        robot = puma560()
        K_M = gain_matrix(self.K_M, 3, "K_M")
        K_Dn, K_Pn = np.linalg.solve(K_M, gain_matrix(self.K_D, 3, "K_D")), np.linalg.solve(K_M, gain_matrix(self.K_P, 3, "K_P"))
        h = r["h_true_environment"]
        u_c, u_d = np.zeros((len(r.t), 3)), np.zeros((len(r.t), 3))
        for k, q in enumerate(r["q"]):
            st = robot.state(q, np.zeros(6), ["ee"])
            J = st.frames["ee"].J
            Linv = J @ np.linalg.solve(st.M, J.T)
            u_c[k] = (Linv @ h[k])[:3]
            u_d[k] = h[k, :3] / np.diag(np.linalg.inv(Linv))[:3]
        e = r["p_d"] - r["p_ee"]
        one = np.ones(3)
        dev_c = _linear_deviation(r.t, e, u_c, one, np.diag(K_Dn), np.diag(K_Pn))
        dev_d = _linear_deviation(r.t, e, u_d, one, np.diag(K_Dn), np.diag(K_Pn))
        lam0 = np.linalg.inv(Linv)[:3, :3]  # at the last sample
        return Claim.ratio_at_least(
            "without force measurement the response follows the coupled apparent mass of eq. 40, not decoupled masses",
            float(dev_d.max()), float(dev_c.max()), ratio=COUPLING_RATIO,
            labels=("deviation from the decoupled model (diagonal masses Λ_ii)", "deviation from the coupled model (eq. 38)"),
            details={"per_axis_decoupled": dev_d, "per_axis_coupled": dev_c, "apparent_mass_at_rest_kg": lam0},
            source=f"{SOURCE}, eqs 38-40")


#: "a possible build-up of large values of contact moment": the Euler moment reaches at
#: least 90 % of what the environment alone (c not yielding at all) would press, k θ
BUILDUP_FRACTION_MIN = 0.9
#: the quaternion rest state, solved from eqs 56-58 in series with the environment: exact at
#: rest up to the stiff inner loop's lag (c ≈ e) and the 3 s run's residue
SERIES_RTOL = 0.005
#: the plain 2 K_o ε law must predict a rest moment at least twice that tolerance away, or
#: the set-up cannot tell eq. 57 from it
DISCRIMINATION_MIN = 2 * SERIES_RTOL


def quaternion_series_rest(K_o_c: np.ndarray, k: float, R_d: np.ndarray, R_o: np.ndarray, *, with_E: bool = True):
    """The rest moment μ [N m] in W of the quaternion impedance (eq. 56) in series with the
    isotropic rotational spring ``μ = k log(R_c R_oᵀ)``: solves
    ``2 Eᵀ(η_dc, ε_dc) K_o ε_dc = R_cᵀ μ(R_c)`` (eqs 57, 58) for R_c, or with ``with_E=False``
    the plain ``2 K_o ε_dc = R_cᵀ μ`` (the law without E)."""

    def moment(R_c):
        return k * log_so3(R_c @ R_o.T)

    def residual(r):
        R_c = exp_so3(r) @ R_d
        eta, eps = quaternion_error_full(R_c, R_d)
        E_T = eta * np.eye(3) + skew(eps) if with_E else np.eye(3)
        return 2.0 * E_T @ K_o_c @ eps - R_c.T @ moment(R_c)

    sol = least_squares(residual, np.zeros(3), xtol=1e-15, ftol=1e-15, gtol=1e-15)
    if np.linalg.norm(sol.fun) > 1e-9:
        raise RuntimeError(f"quaternion_series_rest: no rest state found (residual {np.linalg.norm(sol.fun):.3g} N m)")
    return moment(exp_so3(sol.x) @ R_d)


@register
@dataclass(frozen=True)
class SicilianoEulerVsQuaternion(EulerVsQuaternionSetup):
    __doc__ = EulerVsQuaternionSetup.__doc__

    name = "siciliano-euler-vs-quaternion"
    summary = "near an Euler singularity the Euler rotational impedance lets a contact moment build up; the quaternion one yields as eq. 57 says"
    source = f"{SOURCE}, eqs 52-59"

    witness_base = {}
    witnesses = (
        Witness("the Euler impedance lets the contact moment build up", {"tilt_rad": 0.6},
                "0.6 rad from the singularity Tᵀ(φ_c) passes the moment about a, so c yields"),
        Witness("the quaternion impedance yields as 2Eᵀ K_o ε in series with the environment (eqs 56-58)",
                {"command_rad": 0.05},
                "at a small rotation E ≈ I: 2Eᵀ K_o ε and 2 K_o ε agree to within the tolerance, the set-up cannot tell them"),
    )

    def claims(self, result: Result, companions: dict[str, Result]) -> list[Claim]:
        q = companions.get("quaternion")
        if q is None:
            return []
        k, th = self.environment_stiffness, self.command_rad
        mu_e = float(np.linalg.norm(result["h_true_environment"][-1, 3:]))
        mu_q = q["h_true_environment"][-1, 3:]
        _, _, _, R_start, a = self._geometry
        R_o = axis_angle_to_matrix(a, th) @ R_start
        K_o_c = self._K_o_c()
        mu_57 = quaternion_series_rest(K_o_c, k, R_start, R_o)
        mu_plain = quaternion_series_rest(K_o_c, k, R_start, R_o, with_E=False)
        scale = float(np.linalg.norm(mu_57))
        return [
            Claim.at_least("the Euler impedance lets the contact moment build up", mu_e / (k * th), BUILDUP_FRACTION_MIN,
                           what="|μ| over the environment's k θ (c not yielding)",
                           details={"moment_euler_Nm": mu_e, "environment_alone_Nm": k * th,
                                    "moment_quaternion_Nm": float(np.linalg.norm(mu_q))},
                           source=f"{SOURCE}, eq. 52 and §3.2"),
            Claim.all_of("the quaternion impedance yields as 2Eᵀ K_o ε in series with the environment (eqs 56-58)", [
                Claim.within("rest moment against eq. 57", mu_q, mu_57, rtol=SERIES_RTOL, unit="N m",
                             source=f"{SOURCE}, eqs 56-58"),
                Claim.at_least("distance of the plain 2 K_o ε prediction from the measured moment, over |μ|",
                               float(np.linalg.norm(mu_plain - mu_q)) / scale, DISCRIMINATION_MIN,
                               details={"plain_law_Nm": mu_plain}, source=f"{SOURCE}, eq. 57"),
            ], source=f"{SOURCE}, eqs 56-58 and task-geometric consistency"),
        ]


#: eqs 66, 67 are exact at steady state (integral action); 1 % over the last 0.5 s allows the
#: residue of the slowest loop (rate ≥ 6.7 1/s: e⁻⁶ by the window of a 1.5 s run)
REGULATION_RTOL = 0.01
#: the window at the end of the run over which the steady state is averaged [s]
WINDOW_S = 0.5
#: "enhance the performance ... during the transient": the dynamic scheme's integral of the
#: force error, ∫|Δf| dt / f_d, at least 20 % smaller than the static one's (a smaller gain is
#: within what a 10 % change of any gain moves it)
ENHANCEMENT_RATIO = 1.2


def force_error_integral(t: np.ndarray, f: np.ndarray, target: float) -> float:
    """∫|f − target| dt / |target| [s] over the whole record (trapezoidal): the transient's
    error area in units of time, 1/r for a first-order rise at rate r [1/s]. No band: it
    moves continuously with the gains, where a settling time jumps when an overshoot grazes
    its band."""
    if target == 0.0:
        raise ConfigError("target: the error integral is relative; expected a non-zero target")
    t, f = np.asarray(t, dtype=float), np.asarray(f, dtype=float)
    return float(np.trapezoid(np.abs(f - target), t) / abs(target))


@register
@dataclass(frozen=True)
class SicilianoForceRegulation(ForceRegulationSetup):
    __doc__ = ForceRegulationSetup.__doc__

    name = "siciliano-force-regulation"
    summary = "force and moment regulation, static and dynamic compensation: f → f_d, μ → μ_d (eqs 60-69)"
    source = f"{SOURCE}, eqs 60-69"

    witness_base = {"sim.duration": 1.5}
    witnesses = (
        Witness("static compensation: f → f_d and μ → μ_d (eqs 66, 67)", {"desired_tangential_force_N": 2.0},
                "eqs 66, 67 need f_d along the constrained directions only: a force asked along the free x axis is never met"),
        Witness("dynamic compensation: f → f_d and μ → μ_d (eqs 66, 67)", {"desired_tangential_force_N": 2.0},
                "eqs 66, 67 need f_d along the constrained directions only: a force asked along the free x axis is never met"),
        Witness("dynamic compensation enhances the force transient (§4.1, after eq. 67)",
                {"loop_rate": 30.0, "inner_stiffness": 2500.0, "inner_damping": 100.0, "proportional_time_s": 0.0},
                "a pure integral force loop pushed to 30 1/s meets the arm's own contact dynamics under static "
                "compensation and rings, while dynamic compensation's 50 rad/s inner loop keeps it: the enhancement the "
                "documented reason says appears where the static loop's dynamics, not its feedforward, set the transient",
                expect="reproduced"),
        Witness("static compensation's feedforward f_d gives the shorter force transient (eq. 60; the deviation's companion)",
                {"static_K_Pp": 50_000.0},
                "the static law's K_Pp at 50 000 N/m: its feedforward presses only k/(K_Pp + k) = 9 % of f_d at once, "
                "so the static transient, like the dynamic one, is set by the integral, (1 − 0.09)/r against 1/r "
                "quasi-statically: a ratio near 1.1, below the companion's 1.2 (the cause it names removed)"),
    )

    def _transient(self, r: Result) -> dict[str, float]:
        f, mu = -r["h_true_environment"][:, 2], r["h_true_environment"][:, 5]
        return {
            "force_error_integral_s": force_error_integral(r.t, f, self.desired_force_N),
            "force_settling_s": settling_time(r.t, f, self.desired_force_N),
            "moment_settling_s": settling_time(r.t, mu, self.desired_moment_Nm),
            "force_overshoot": overshoot(f, self.desired_force_N),
        }

    def _regulation(self, name: str, r: Result) -> Claim:
        sel = r.t >= r.t[-1] - WINDOW_S
        h = r["h_true_environment"][sel].mean(axis=0)
        f_d = np.array([self.desired_tangential_force_N, 0.0, -self.desired_force_N])
        return Claim.all_of(f"{name} compensation: f → f_d and μ → μ_d (eqs 66, 67)", [
            Claim.within("force", h[:3], f_d, rtol=REGULATION_RTOL, unit="N", source=f"{SOURCE}, eq. 66"),
            Claim.within("moment about z", h[5], self.desired_moment_Nm, rtol=REGULATION_RTOL, unit="N m",
                         source=f"{SOURCE}, eq. 67"),
        ], source=f"{SOURCE}, eqs 66, 67")

    def claims(self, result: Result, companions: dict[str, Result]) -> list[Claim]:
        runs = {self.compensation: result, **companions}
        claims = [self._regulation(name, r) for name, r in runs.items()]
        if len(runs) == 2:
            st, dy = self._transient(runs["static"]), self._transient(runs["dynamic"])
            paper = Claim.ratio_at_least(
                "dynamic compensation enhances the force transient (§4.1, after eq. 67)",
                st["force_error_integral_s"], dy["force_error_integral_s"], ratio=ENHANCEMENT_RATIO,
                labels=("static error integral ∫|Δf| dt over f_d [s]", "dynamic error integral ∫|Δf| dt over f_d [s]"),
                details={"static": st, "dynamic": dy}, source=f"{SOURCE}, §4.1")
            claims.append(Claim.deviation(
                paper,
                reason=("the paper: dynamic model-based compensation enhances the transient (no response is shown). "
                        "Measured as the force error's integral ∫|Δf| dt / f_d at the same integral rate (10 1/s): the "
                        "static law's transient is the shorter, about half the dynamic one's, under every 10 % gain "
                        "change. Its feedforward f_d (eq. 60) presses k/(K_Pp + k) = 71 % of f_d at once, through the "
                        "arm's fast mode on K_Pp + k; the dynamic law (eqs 68, 41) has no feedforward and compensates "
                        "Jᵀh, so its force builds only through the integral and the 20 rad/s inner loop. With a "
                        "quasi-static inner loop the integrals are (1 − k/(K_Pp + k))/r against 1/r. The enhancement "
                        "appears where the static loop's own arm dynamics limit it: a pure integral loop at 30 1/s "
                        "rings under static compensation (the deviation's witness; study "
                        "siciliano-force-regulation-designs)."),
                evidence="docs/scenarios/siciliano-force-regulation.md#transient"))
            claims.append(Claim.ratio_at_least(
                "static compensation's feedforward f_d gives the shorter force transient (eq. 60; the deviation's companion)",
                dy["force_error_integral_s"], st["force_error_integral_s"], ratio=ENHANCEMENT_RATIO,
                labels=("dynamic error integral ∫|Δf| dt over f_d [s]", "static error integral ∫|Δf| dt over f_d [s]"),
                details={"feedforward_share": self.stiffness / (self.static_K_Pp + self.stiffness),
                         "quasi_static_static_s": (1.0 - self.stiffness / (self.static_K_Pp + self.stiffness)) / self.loop_rate,
                         "quasi_static_dynamic_s": 1.0 / self.loop_rate},
                source=f"{SOURCE}, eqs 60, 68"))
        return claims


#: force regulation of eq. 76's integral action: within 2 % of f_d over the last 0.5 s
#: (the loop rate 10 1/s leaves e⁻¹⁰ of the end-of-slide disturbance after 1 s). The paper's
#: "regulation of the contact force to the desired value" is the integral action's steady
#: state: the claims read it once the motion is over, not during it (where the slide and the
#: tilt move the force and the moment by about 3 % at the default speeds)
PARALLEL_FORCE_RTOL = 0.02
#: the static law's integral gain on the force error, K_Pp⁻¹ K_Ip = rate (K_Pp + k)/(K_Pp k),
#: is 6x the dynamic one's K_Vp⁻¹ = rate / k here: its friction offset at least 2x larger (the
#: static PD lag and the slide's end make the exact ratio run dependent)
STATIC_OFFSET_RATIO = 2.0
#: "tracking" along the plane: 1 mm; an offset at least this large is the friction's
POSITION_TOL_M = 1e-3
#: the same 1 mm seen at the tool's 0.1 m lever arm: 0.5°
TILT_TOL_DEG = 0.5


@register
@dataclass(frozen=True)
class SicilianoParallel(ParallelSetup):
    __doc__ = ParallelSetup.__doc__

    name = "siciliano-parallel"
    summary = "parallel force/position control with friction: force along the normal, friction along the plane costs the position tracking; moment/orientation parallel control"
    source = f"{SOURCE}, eqs 70-76 and Fig. 6"

    witness_base = {"sim.duration": 1.6, "slide_time_s": 0.8}
    witnesses = (
        Witness("force regulated along the normal and the moment about z, the tool tilted about x, once the motion is over (eqs 73-76, Fig. 6)",
                {"loop_rate": 1.0}, "force and moment loops 10x slower leave e⁻¹ of the error 1 s after the motion"),
        Witness("friction along the plane costs the position tracking: an offset of at least 1 mm, larger under the static law (eqs 64, 70-76)",
                {"friction_mu": 0.0}, "without friction the force error has no tangential part: no offset, the position is tracked"),
    )

    def claims(self, result: Result, companions: dict[str, Result]) -> list[Claim]:
        runs = {self.compensation if self.task == "slide" else self.task: result, **companions}
        regulation, offsets = [], []
        r = runs.get("dynamic")
        if r is not None:
            regulation.append(self._force("dynamic: force along the normal (eqs 73-76)", r))
            offsets.append(self._offset("dynamic (eqs 73-76): the offset along the plane [m]", r,
                                        self.loop_rate / self.stiffness, f"{SOURCE}, eqs 73-76"))
        r = runs.get("static")
        if r is not None:
            K_Pp = self.static_K_Pp
            gain = self.loop_rate * (K_Pp + self.stiffness) / (K_Pp * self.stiffness)  # K_Pp⁻¹ K_Ip, as built
            d = runs.get("dynamic")
            if d is not None:
                e_s = float(np.linalg.norm((r["p_d"] - r[f"p_{TCP}"])[-1, :2]))
                e_d = float(np.linalg.norm((d["p_d"] - d[f"p_{TCP}"])[-1, :2]))
                offsets.append(Claim.ratio_at_least(
                    "static (eqs 64, 70-72): larger, its integral gain K_Pp⁻¹ K_Ip exceeding K_Vp⁻¹", e_s, e_d,
                    ratio=STATIC_OFFSET_RATIO, labels=("static offset [m]", "dynamic offset [m]"),
                    details={"K_Pp_inv_K_Ip_m_per_Ns": gain, "K_Vp_inv_m_per_Ns": self.loop_rate / self.stiffness},
                    source=f"{SOURCE}, eqs 64, 70-72"))
        r = runs.get("moment")
        if r is not None:
            sel = r.t >= r.t[-1] - WINDOW_S
            mu = r["h_true_twist"][sel, 5].mean()
            R0 = matrix_from_quat(r[f"quat_{TCP}"][0])
            R_d = axis_angle_to_matrix([1.0, 0.0, 0.0], self.tilt_rad) @ R0  # after the motion
            tilt = max(float(np.degrees(np.arccos(np.clip(matrix_from_quat(qt)[:, 2] @ R_d[:, 2], -1.0, 1.0))))
                       for qt in r[f"quat_{TCP}"][sel])
            regulation.append(Claim.within("moment: moment about z (Fig. 6)", mu, self.desired_moment_Nm,
                                           rtol=PARALLEL_FORCE_RTOL, unit="N m", source=f"{SOURCE}, Fig. 6"))
            regulation.append(Claim.at_most("moment: tool axis from the desired one, after the tilt (Fig. 6)", tilt,
                                            TILT_TOL_DEG, unit="deg", source=f"{SOURCE}, Fig. 6"))
        claims = []
        if regulation:
            claims.append(Claim.all_of(
                "force regulated along the normal and the moment about z, the tool tilted about x, once the motion is over (eqs 73-76, Fig. 6)",
                regulation, source=f"{SOURCE}, eqs 73-76, Fig. 6"))
        if offsets:
            claims.append(Claim.all_of(
                "friction along the plane costs the position tracking: an offset of at least 1 mm, larger under the static law (eqs 64, 70-76)",
                offsets, source=f"{SOURCE}, eqs 64, 70-76"))
        return claims

    def _force(self, name: str, r: Result) -> Claim:
        sel = r.t >= r.t[-1] - WINDOW_S
        f = -r["h_true_table"][sel, 2]
        return Claim.within(name, float(f.mean()), self.desired_force_N, rtol=PARALLEL_FORCE_RTOL, unit="N",
                            details={"max_deviation_N": float(np.max(np.abs(f - self.desired_force_N)))},
                            source=f"{SOURCE}, eqs 70-76")

    def _offset(self, name: str, r: Result, gain: float, source: str) -> Claim:
        """The position error along the plane at the end: at least POSITION_TOL_M (the
        paper's tracking needs Δf along the constrained directions only; friction puts a
        tangential part in it). Its agreement with ``gain`` × ∫ h_t dt (the friction force the
        tool exerts on the table, integrated by eq. 76) is reported, not claimed: with the
        exact model the inner loop tracks p_r at rest, so p_d − p_e = −p_c, which is eq. 76
        integrated, an identity of the law."""
        e = (r["p_d"] - r[f"p_{TCP}"])[-1, :2]
        impulse = np.trapezoid(r["h_true_table"][:, :2], r.t, axis=0)
        identity = float(np.linalg.norm(e - gain * impulse) / max(np.linalg.norm(gain * impulse), 1e-300))
        return Claim.at_least(name, float(np.linalg.norm(e)), POSITION_TOL_M, unit="m", source=source,
                              details={"tangential_error_m": e, "friction_impulse_Ns": impulse,
                                       "K_Vp_inv_integral_relative_error": identity})


#: the direct schemes' integral action: within 1 % of f_d over the last 0.5 s
DIRECT_RTOL = 0.01
#: the indirect schemes' rest force, K_P k/(K_P + k) × depth, exact at rest: 1 %
INDIRECT_RTOL = 0.01


@register
@dataclass(frozen=True)
class SicilianoComparison(ComparisonSetup):
    __doc__ = ComparisonSetup.__doc__

    name = "siciliano-comparison"
    summary = "compliance, impedance, force regulation and parallel control on one contact task, tabulated"
    source = f"{SOURCE}, §§3-4"

    witness_base = {"sim.duration": 1.5}
    witnesses = (
        Witness("parallel: the force reaches f_d with gains tuned from the stiffness estimate", {"stiffness": 800.0},
                "a table 10x softer than the estimate slows the force loop 10x (1 1/s): f_d is not reached in the run"),
        Witness("force-regulation: the force reaches f_d with gains tuned from the stiffness estimate", {"stiffness": 100_000.0},
                "a table 12x stiffer than the estimate raises the force-loop gain 12x, beyond what the 20 rad/s inner loop allows"),
        Witness("impedance: the force is what its stiffness and the true surface give", {"model_mass_scale": 1.2},
                "eq. 44's rest needs exact gravity compensation: a model 20 % heavier adds a gravity force"),
        Witness("compliance: the force is what its stiffness and the true surface give", {"model_mass_scale": 1.2},
                "eq. 35's rest needs exact gravity compensation: a model 20 % heavier adds a gravity force"),
    )

    def figures(self, result: Result, companions: dict[str, Result]) -> dict[str, Any]:
        from .figures import comparison_figure

        return {"comparison": comparison_figure({self.scheme: result, **companions}, self.desired_force_N)}

    def _row(self, r: Result) -> dict[str, float]:
        n = np.array([0.0, 0.0, -1.0])
        f = normal_force(r["h_true_table"], n)
        sel = r.t >= r.t[-1] - WINDOW_S
        e_t = np.linalg.norm((r["p_d"] - r[f"p_{TCP}"])[:, :2], axis=1)
        return {
            "force_N": float(np.mean(f[sel])),
            "force_settling_s": settling_time(r.t, f, self.desired_force_N),
            "force_overshoot": overshoot(f, self.desired_force_N),
            "max_position_error_along_table_m": float(e_t.max()),
        }

    def claims(self, result: Result, companions: dict[str, Result]) -> list[Claim]:
        runs = {self.scheme: result, **companions}
        claims = []
        k, K_P = self.stiffness, self.K_P
        predicted_indirect = K_P * k / (K_P + k) * self._depth()
        for name, r in runs.items():
            row = self._row(r)
            if name in ("parallel", "force-regulation"):
                claims.append(Claim.within(f"{name}: the force reaches f_d with gains tuned from the stiffness estimate",
                                           row["force_N"], self.desired_force_N, rtol=DIRECT_RTOL, unit="N",
                                           details=row, source=f"{SOURCE}, eqs 66 and 70-76"))
            else:
                claims.append(Claim.within(f"{name}: the force is what its stiffness and the true surface give",
                                           row["force_N"], predicted_indirect, rtol=INDIRECT_RTOL, unit="N",
                                           of="K_P k/(K_P + k) × the depth placed from the estimate (off f_d by the estimate's error)",
                                           details=row, source=f"{SOURCE}, eqs 35, 44"))
        return claims
