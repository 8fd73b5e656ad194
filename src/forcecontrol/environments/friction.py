"""Friction laws: the scalar set-valued laws of Murphey 2006 (Fig. 2), the standing assumption
they must meet (eq. 2) and its sector strengthening (Fig. 4), their regularisation, and the
tangential laws of contacts built on them.

Scalar laws
-----------
A scalar law maps a slip velocity v [m/s] and a normal force f_n ≥ 0 [N] to the friction
force τ [N] that opposes the slip (the force on the slipping body is −τ). Every law of
Murphey 2006, Fig. 2 is one :class:`SetValuedFriction`,

    τ(v) = F_v |v|^δ sign(v) + μ f_n sign(v)       for v ≠ 0,
    τ(0) ∈ [−μ_s f_n, μ_s f_n]                      (stick: any force the contact can hold),

with c = μ f_n the paper's Coulomb level: (a) Coulomb F_c sign(v) (F_v = 0); (b) Coulomb +
viscous F_v v ± c (δ = 1); (c) Coulomb/viscous stiction, whose stick set (−c − δc, c + δc)
is wider than the sliding level (μ_s > μ); (d) nonlinear smoothing F_v |v|^δ sign(v) ± c.
:class:`TabulatedFriction` is any measured piecewise-linear curve with a stick set.

The standing assumption (Murphey 2006, eq. 2) is dissipativity: v > 0 ⇒ τ > 0, v < 0 ⇒ τ < 0,
any τ at v = 0. The stability argument of §V-B asks more (Fig. 4): the curve lies in a sector
of margin α > 0, ``τ(v) v ≥ α v²`` for 0 < |v| ≤ v_max. :func:`check_dissipative` and
:func:`check_sector` raise :class:`~forcecontrol.errors.ConfigError` naming the violation
and a velocity where it occurs. Coulomb friction meets the sector only on a bounded range
(τ/v = μ f_n/|v| → 0 as |v| → ∞), hence ``v_max``.

Regularisation
--------------
``regularised(v, f_n, v_reg)`` replaces the set at v = 0 by the chord from the origin to the
top of the stick set, on the side of v:

    τ_reg(v) = (v / v_reg) c        for |v| < v_reg,     c = max(μ_s f_n, |τ(±v_reg)|),
    τ_reg(v) = τ(v)                 for |v| ≥ v_reg,

so that the static limit μ_s f_n, not the sliding level, decides between stick and slip:

- a tangential load F_t < c on a contact at rest is held by a creep, the slip velocity at
  which the chord balances it, ``v_creep = v_reg F_t / c ≤ v_reg F_t / (μ_s f_n)``: below
  v_reg (1 mm/s at the default v_reg = 1e-3 m/s) and approaching it at breakaway. This is
  the error the regularisation admits: a "stuck" contact drifts at v_creep instead of
  sticking;
- a load F_t > c finds no balance in the band: the contact breaks away and slides with the
  kinetic law τ(v) (a mass m under a constant load on a Coulomb law with sliding
  coefficient μ accelerates at (F_t − μ f_n)/m);
- where μ_s f_n > τ(v_reg) (stiction, Fig. 2(c)) τ_reg drops from μ_s f_n to τ(v_reg) at
  |v| = v_reg: the drop from static to kinetic friction, at the edge of the band. Where the
  sliding branch already exceeds μ_s f_n at v_reg (a steep viscous term), c = |τ(v_reg)|
  and the chord joins it continuously.

Its error is confined to the band |v| < v_reg: there |τ_reg(v) − τ(v)| ≤ c, and every point
(v, τ_reg(v)) lies within v_reg, in velocity, of a point of the set-valued graph (for
|τ_reg| ≤ μ_s f_n the stick point (0, τ_reg) itself; above it, the sliding point with the
same force, whose speed is at most v_reg). The slope of the chord, c / v_reg, is the
damping the law presents near stick (``RegularisedFriction.slope_bound``).
The actuator-array simulation (``forcecontrol.reduction.actuator_array``) does not
regularise: it switches between stick and slip at events.

Contact laws
------------
:class:`FrictionLaw` subclasses act at a point contact in 3D: they map the sliding velocity
v_t (3,) [m/s] in the tangent plane and f_n [N] to the tangential force [N] the robot exerts
on the environment, along v_t (the environment resists the motion). They use the regularised
scalar laws above (:class:`RegularisedFriction` wraps any :class:`SetValuedFriction`), and are
dissipative: ``F · v_t ≥ 0``.
"""

from __future__ import annotations

import math
from dataclasses import dataclass, field
from typing import Any, cast

import numpy as np

from .._validation import positive
from ..errors import ConfigError, ShapeError

SOURCE = "Murphey 2006"


# -- the scalar set-valued laws (Murphey 2006, Fig. 2) ------------------------------------
def _finite(value: Any, field_name: str) -> float:
    try:
        x = float(value)
    except (TypeError, ValueError):
        raise ConfigError(f"{field_name}: expected a number, got {value!r}") from None
    if not math.isfinite(x):
        raise ConfigError(f"{field_name}: expected a finite number, got {value!r}")
    return x


def _branch(speed: float, f_n: float, mu: float, F_v: float, delta: float) -> float:
    """The sliding magnitude τ(|v|) = F_v |v|^δ + μ f_n at a speed |v| ≥ 0 [N]."""
    return F_v * speed**delta + mu * f_n


class ScalarFriction:
    """Base of the scalar set-valued laws: ``sliding(v, f_n)`` for v ≠ 0 and the stick set
    ``[−static_limit(f_n), static_limit(f_n)]`` at v = 0."""

    name: str = "friction"

    def sliding(self, v: float, f_n: float) -> float:  # pragma: no cover - abstract
        """τ(v) [N] for a slip velocity v ≠ 0 [m/s] at normal force f_n ≥ 0 [N]."""
        raise NotImplementedError

    def static_limit(self, f_n: float) -> float:  # pragma: no cover - abstract
        """The largest |τ| [N] a sticking contact holds at normal force f_n [N]."""
        raise NotImplementedError

    def sector_margin(self, f_n: float, v_max: float = math.inf) -> float:  # pragma: no cover - abstract
        """inf of τ(v)/v over 0 < |v| ≤ v_max [N s/m]: the largest α of Fig. 4's sector."""
        raise NotImplementedError

    def slope_max(self, f_n: float, v_lo: float, v_hi: float) -> float:  # pragma: no cover - abstract
        """The largest |dτ/dv| [N s/m] over sliding speeds v_lo ≤ |v| ≤ v_hi [m/s]."""
        raise NotImplementedError

    def value_set(self, v: float, f_n: float) -> tuple[float, float]:
        """The set τ(v) as an interval (lo, hi) [N]: a point for v ≠ 0, the stick set at 0."""
        if v == 0.0:
            s = self.static_limit(f_n)
            return -s, s
        tau = self.sliding(v, f_n)
        return tau, tau

    def chord_level(self, f_n: float, v_reg: float, side: float = 1.0) -> float:
        """c = max(μ_s f_n, |τ(±v_reg)|) [N], the force the regularising chord reaches at
        |v| = v_reg on the side ``side`` (+1 or −1) of v = 0: the breakaway force of the
        regularised law at normal force f_n [N] (module docstring)."""
        edge = abs(self.sliding(math.copysign(v_reg, side), f_n))
        return max(self.static_limit(f_n), edge)

    def regularised(self, v: float, f_n: float, v_reg: float) -> float:
        """The single-valued approximation [N] at slip velocity v [m/s]: the chord
        ``(v / v_reg) c``, c = max(μ_s f_n, |τ(±v_reg)|), inside |v| < v_reg, τ(v) outside.
        A load F_t < c is held by a creep at ``v = v_reg F_t / c`` (≤ v_reg F_t / (μ_s f_n)),
        a larger one breaks away (module docstring: the error bound)."""
        if abs(v) >= v_reg:
            return self.sliding(v, f_n)
        if v == 0.0:
            return 0.0
        return v / v_reg * self.chord_level(f_n, v_reg, v)


@dataclass(frozen=True)
class SetValuedFriction(ScalarFriction):
    """Murphey 2006, Fig. 2 (a)–(d) in one family:

        τ(v) = F_v |v|^δ sign(v) + μ f_n sign(v)   (v ≠ 0),     τ(0) ∈ [−μ_s f_n, μ_s f_n].

    Parameters
    ----------
    mu: sliding (Coulomb) coefficient μ ≥ 0 [1]; c = μ f_n is the paper's Coulomb level [N].
    F_v: viscous coefficient F_v ≥ 0 [N (s/m)^δ].
    delta: exponent δ > 0 of the viscous term [1]; δ = 1 is linear viscous friction, δ ≠ 1
        the nonlinear smoothing of Fig. 2(d).
    mu_s: static coefficient μ_s ≥ μ [1] (stiction, Fig. 2(c): δc = (μ_s − μ) f_n); default μ.
    name: label used in error messages.

    The constructor checks eq. 2 (:func:`check_dissipative`): a law with μ < 0 or F_v < 0, or
    with both zero, is not dissipative and raises ConfigError.
    """

    mu: float = 1.0
    F_v: float = 0.0
    delta: float = 1.0
    mu_s: float | None = None
    name: str = "friction"

    def __post_init__(self) -> None:
        for f in ("mu", "F_v", "delta"):
            object.__setattr__(self, f, _finite(getattr(self, f), f"{self.name}.{f}"))
        if not self.delta > 0.0:
            raise ConfigError(f"{self.name}.delta: expected an exponent δ > 0, got {self.delta!r}")
        mu_s = self.mu if self.mu_s is None else _finite(self.mu_s, f"{self.name}.mu_s")
        object.__setattr__(self, "mu_s", mu_s)
        check_dissipative(self)
        if not mu_s >= self.mu:
            raise ConfigError(
                f"{self.name}.mu_s: expected the static coefficient μ_s >= the sliding μ = {self.mu} "
                f"(the stick set must join the two sliding branches), got {mu_s}"
            )

    def sliding(self, v: float, f_n: float) -> float:
        if v == 0.0:
            raise ConfigError(f"{self.name}: sliding(v) is the branch for v != 0; at v = 0 use value_set")
        tau = _branch(abs(v), max(f_n, 0.0), self.mu, self.F_v, self.delta)
        return tau if v > 0.0 else -tau

    def static_limit(self, f_n: float) -> float:
        return cast(float, self.mu_s) * max(f_n, 0.0)  # a float after __post_init__

    def slope_max(self, f_n: float, v_lo: float, v_hi: float) -> float:
        """dτ/dv = F_v δ v^(δ−1) (the Coulomb term is flat off v = 0): largest at v_hi for
        δ ≥ 1, at v_lo for δ < 1."""
        if self.F_v == 0.0:
            return 0.0
        v = v_hi if self.delta >= 1.0 else v_lo
        return self.F_v * self.delta * v ** (self.delta - 1.0)

    def sector_margin(self, f_n: float, v_max: float = math.inf) -> float:
        """inf over 0 < v ≤ v_max of g(v) = τ(v)/v = F_v v^(δ−1) + μ f_n / v (the law is odd).

        For δ ≤ 1 both terms fall with v: the infimum is g(v_max) (F_v if δ = 1 and v_max = ∞).
        For δ > 1 with μ f_n, F_v > 0, g has its minimum where g′ = 0:
        v* = (μ f_n / ((δ − 1) F_v))^(1/δ); the infimum is g(min(v*, v_max)). With δ > 1 and
        μ f_n = 0, g(v) → 0 as v → 0.
        """
        c = self.mu * max(f_n, 0.0)
        F_v, d = self.F_v, self.delta

        def g(v: float) -> float:
            if math.isinf(v):
                return F_v if d == 1.0 else (0.0 if d < 1.0 else math.inf)
            return F_v * v ** (d - 1.0) + c / v

        if d <= 1.0:
            return g(v_max)
        if c == 0.0:
            return 0.0
        if F_v == 0.0:
            return g(v_max)
        v_star = (c / ((d - 1.0) * F_v)) ** (1.0 / d)
        return g(min(v_star, v_max))


def coulomb(mu: float, name: str = "friction") -> SetValuedFriction:
    """Fig. 2(a): τ = F_c sign(v) with F_c = μ f_n."""
    return SetValuedFriction(mu=mu, name=name)


def coulomb_viscous(mu: float, F_v: float, name: str = "friction") -> SetValuedFriction:
    """Fig. 2(b): τ = F_v v ± c, c = μ f_n."""
    return SetValuedFriction(mu=mu, F_v=F_v, name=name)


def stiction(mu_d: float, mu_s: float, F_v: float = 0.0, name: str = "friction") -> SetValuedFriction:
    """Fig. 2(c): τ = F_v v ± μ_d f_n sliding, stick set ±μ_s f_n (δc = (μ_s − μ_d) f_n)."""
    return SetValuedFriction(mu=mu_d, F_v=F_v, mu_s=mu_s, name=name)


def nonlinear_smoothing(F_v: float, delta: float, mu: float, name: str = "friction") -> SetValuedFriction:
    """Fig. 2(d): τ = F_v |v|^δ sign(v) ± c, c = μ f_n."""
    return SetValuedFriction(mu=mu, F_v=F_v, delta=delta, name=name)


@dataclass(frozen=True)
class TabulatedFriction(ScalarFriction):
    """A measured friction curve: τ(v) = f_n · (linear interpolation of ``coefficients`` at
    ``velocities``) for v ≠ 0, flat beyond the last points, and the stick set
    [−μ_s f_n, μ_s f_n] at v = 0. Any absolutely continuous curve in the grey regions of
    Murphey 2006, Fig. 3 can be approximated so.

    velocities: (k,) strictly increasing slip velocities [m/s], none of them 0.
    coefficients: (k,) τ/f_n at those velocities [1].
    mu_s: static coefficient [1]; at least |τ/f_n| on the innermost point of either side.

    Being piecewise linear, the checks are exact: eq. 2 holds iff every coefficient has its
    velocity's sign and the curve does not reach 0 between 0 and the innermost points (the
    inner segments are extended to v = 0 as constants); τ/v on a segment a + b v is monotone
    in v, so its infimum lies at a breakpoint or at v_max.
    """

    velocities: tuple = (-1.0, 1.0)
    coefficients: tuple = (-1.0, 1.0)
    mu_s: float = 1.0
    name: str = "friction"

    def __post_init__(self) -> None:
        v = np.asarray(self.velocities, dtype=float)
        c = np.asarray(self.coefficients, dtype=float)
        if v.ndim != 1 or v.size < 2 or c.shape != v.shape:
            raise ShapeError(
                f"{self.name}.coefficients: expected as many coefficients as velocities (at least 2), "
                f"got shapes {c.shape} and {v.shape}"
            )
        if not (np.all(np.isfinite(v)) and np.all(np.isfinite(c))):
            raise ConfigError(f"{self.name}.velocities: expected finite values")
        if np.any(np.diff(v) <= 0.0) or np.any(v == 0.0):
            raise ConfigError(f"{self.name}.velocities: expected strictly increasing non-zero values, got {v.tolist()}")
        if not (v[0] < 0.0 < v[-1]):
            raise ConfigError(f"{self.name}.velocities: expected points on both sides of v = 0, got {v.tolist()}")
        object.__setattr__(self, "velocities", tuple(v.tolist()))
        object.__setattr__(self, "coefficients", tuple(c.tolist()))
        object.__setattr__(self, "mu_s", _finite(self.mu_s, f"{self.name}.mu_s"))
        check_dissipative(self)
        inner = max(abs(c[v < 0][-1]), abs(c[v > 0][0]))
        if not self.mu_s >= inner:
            raise ConfigError(
                f"{self.name}.mu_s: expected the static coefficient >= the innermost sliding level {inner} "
                f"(the stick set must join the two branches), got {self.mu_s}"
            )

    def sliding(self, v: float, f_n: float) -> float:
        if v == 0.0:
            raise ConfigError(f"{self.name}: sliding(v) is the branch for v != 0; at v = 0 use value_set")
        vs, cs = np.asarray(self.velocities), np.asarray(self.coefficients)
        side = vs > 0.0 if v > 0.0 else vs < 0.0
        return float(np.interp(v, vs[side], cs[side])) * max(f_n, 0.0)

    def static_limit(self, f_n: float) -> float:
        return cast(float, self.mu_s) * max(f_n, 0.0)  # a float after __post_init__

    def slope_max(self, f_n: float, v_lo: float, v_hi: float) -> float:
        """The steepest table segment (either side) that meets v_lo ≤ |v| ≤ v_hi, times f_n;
        the curve is flat beyond its last points."""
        vs, cs = np.asarray(self.velocities), np.asarray(self.coefficients)
        worst = 0.0
        for side in (vs > 0.0, vs < 0.0):
            a, c = np.abs(vs[side]), cs[side]
            order = np.argsort(a)
            a, c = a[order], c[order]
            for k in range(a.size - 1):
                if a[k + 1] >= v_lo and a[k] <= v_hi:
                    worst = max(worst, abs(c[k + 1] - c[k]) / (a[k + 1] - a[k]))
        return worst * max(f_n, 0.0)

    def sector_margin(self, f_n: float, v_max: float = math.inf) -> float:
        if f_n <= 0.0:
            return 0.0
        vs = np.asarray(self.velocities)
        cands = [x for x in vs if abs(x) <= v_max]
        for s in (-1.0, 1.0):  # the flat ends: τ/v falls to the value at v_max
            cands.append(s * v_max if math.isfinite(v_max) else s * math.inf)
        out = math.inf
        for x in cands:
            if math.isinf(x):
                out = min(out, 0.0)
            else:
                out = min(out, self.sliding(x, f_n) / x)
        return out


def check_dissipative(law: ScalarFriction) -> None:
    """Raise ConfigError unless the law meets Murphey 2006, eq. 2 for every f_n > 0:
    v > 0 ⇒ τ(v) > 0 and v < 0 ⇒ τ(v) < 0 (v = 0: any value). The message names the violated
    implication, a velocity where it fails and the force there."""
    name = law.name
    where: tuple[float, float] | None = None  # (v, f_n) of a violation
    if isinstance(law, SetValuedFriction):
        mu, F_v, d = law.mu, law.F_v, law.delta
        if mu < 0.0:  # at small speeds the Coulomb level dominates
            v = 1e-3 if F_v <= 0.0 else min(1e-3, (abs(mu) / (2.0 * F_v)) ** (1.0 / d))
            where = (v, 1.0)
        elif F_v < 0.0:  # at large speeds the viscous term dominates
            where = ((2.0 * max(mu, 1e-12) / -F_v) ** (1.0 / d) + 1.0, 1.0)
        elif mu == 0.0 and F_v == 0.0:
            where = (1.0, 1.0)
    elif isinstance(law, TabulatedFriction):
        for v, c in zip(law.velocities, law.coefficients):
            if not c * v > 0.0:
                where = (v, 1.0)
                break
    else:  # pragma: no cover - every law of the module is handled above
        raise TypeError(f"check_dissipative: unknown law {type(law).__name__}")
    if where is None:
        return
    v, f_n = where
    tau = law.sliding(v, f_n)
    rule = "v > 0 ⇒ τ > 0" if v > 0 else "v < 0 ⇒ τ < 0"
    raise ConfigError(
        f"{name}: violates the dissipativity of {SOURCE}, eq. 2 ({rule}): "
        f"τ(v = {v:.6g} m/s) = {tau:.6g} N at f_n = {f_n:g} N"
    )


def check_sector(law: ScalarFriction, alpha: float, f_n: float, v_max: float = math.inf) -> float:
    """Raise ConfigError unless the law lies in the sector of Murphey 2006, Fig. 4 with margin
    α > 0 [N s/m]: ``τ(v) v ≥ α v²`` for 0 < |v| ≤ v_max [m/s] at normal force f_n [N].
    Returns the law's margin inf τ(v)/v over that range."""
    alpha = positive(alpha, f"{law.name}.sector.alpha")
    margin = law.sector_margin(f_n, v_max)
    if not margin >= alpha:
        raise ConfigError(
            f"{law.name}: violates the sector condition of {SOURCE}, Fig. 4 (τ(v) v ≥ α v² with "
            f"α = {alpha:g} N s/m for 0 < |v| <= {v_max:g} m/s, f_n = {f_n:g} N): inf τ(v)/v = {margin:.6g} N s/m"
        )
    return margin


# -- contact laws (3D, regularised) ---------------------------------------------------------
class FrictionLaw:
    """Base class of tangential contact friction: ``law.force(v_t, f_n) -> (3,)``."""

    def coefficient(self, speed: float, f_n: float) -> float:  # pragma: no cover - abstract
        """Force magnitude |F| [N] at sliding speed ``speed`` ≥ 0 [m/s] and f_n ≥ 0 [N]."""
        raise NotImplementedError

    def slope_bound(self, f_n: float) -> float:  # pragma: no cover - abstract
        """Largest ∂|F|/∂|v| at normal force f_n [N s/m]: the damping the law presents (its
        regularised part is steepest below v_reg)."""
        raise NotImplementedError

    def force(self, v_t: np.ndarray, f_n: float) -> np.ndarray:
        speed = math.sqrt(float(v_t.dot(v_t)))  # ndarray.dot: @'s BLAS dot, with less overhead
        if speed == 0.0:
            return np.zeros(3)
        return (self.coefficient(speed, max(f_n, 0.0)) / speed) * v_t

    @property
    def band_edge(self) -> float:
        """v_reg [m/s]: below this sliding speed the law is linear, F = β v_t (the
        regularising chord); inf for a law linear everywhere."""
        return float(getattr(self, "v_reg", math.inf))

    def band_slope(self, f_n: float) -> float:
        """β [N s/m], the law's slope in its band: F = β v_t for |v_t| < :attr:`band_edge`."""
        edge = self.band_edge
        v = 0.5 * edge if math.isfinite(edge) else 1.0
        return self.coefficient(v, max(f_n, 0.0)) / v

    def jacobian(self, v_t: np.ndarray, f_n: float) -> np.ndarray:
        """(3, 3) ∂F/∂v_t at the sliding velocity v_t [m/s] and normal force f_n [N]: the
        damping [N s/m] the law presents to a change of v_t, for a linearly implicit step.

        With s = |v_t|, φ(s) = :meth:`coefficient` and v̂ = v_t / s,
        ``G = (φ/s)(I − v̂ v̂ᵀ) + φ'(s) v̂ v̂ᵀ``; at s = 0 the band's slope ``lim φ(s)/s · I``
        (the regularising chord, linear in the band: exact there). A falling branch
        (φ' < 0, Stribeck) enters as 0, so that G stays positive semi-definite: its negative
        damping is left to the explicit force."""
        f_n = max(f_n, 0.0)
        speed = math.sqrt(float(v_t.dot(v_t)))
        if speed == 0.0:
            eps = 1e-12
            return (self.coefficient(eps, f_n) / eps) * np.eye(3)
        phi = self.coefficient(speed, f_n)
        h = 1e-7 * speed
        slope = max((self.coefficient(speed + h, f_n) - self.coefficient(max(speed - h, 0.0), f_n)) / (2.0 * h), 0.0)
        u = v_t / speed
        uu = u[:, None] * u  # np.outer(u, u): its very product, without its call
        return (phi / speed) * (_I3 - uu) + slope * uu


_I3 = np.eye(3)  # read-only: the identity of the Jacobians above (every sliding physics step)
_I3.setflags(write=False)


def _reg(speed: float, v_reg: float) -> float:
    """Regularised |sign(v)|: linear below v_reg, 1 above."""
    return speed / v_reg if speed < v_reg else 1.0


@dataclass(frozen=True)
class RegularisedFriction(FrictionLaw):
    """Any scalar set-valued law at a contact, regularised below ``v_reg`` [m/s]:
    |F| = law.regularised(|v_t|, f_n, v_reg), along v_t (module docstring: error bound).

    Below v_reg the force is the chord ``(|v_t| / v_reg) c``, c = max(μ_s f_n, τ(v_reg)):
    a tangential load F_t < c (in particular any load below the static limit μ_s f_n) is
    held by a creep at ``|v_t| = v_reg F_t / c ≤ v_reg F_t / (μ_s f_n)`` [m/s], below v_reg
    (1 mm/s at the default v_reg), instead of sticking (:meth:`creep_speed`); a load above
    c breaks away and slides with the kinetic law τ.

    law: the scalar law (:class:`SetValuedFriction` or :class:`TabulatedFriction`).
    v_reg: regularisation band [m/s].
    v_max: the largest sliding speed expected [m/s], which bounds the slope of laws that
        steepen with speed (δ > 1).
    """

    law: ScalarFriction = field(default_factory=lambda: SetValuedFriction(mu=0.3))
    v_reg: float = 1e-3
    v_max: float = 10.0

    def __post_init__(self) -> None:
        if not isinstance(self.law, ScalarFriction):
            raise ConfigError(f"friction.law: expected a scalar friction law, got {type(self.law).__name__}")
        positive(self.v_reg, "friction.v_reg")
        positive(self.v_max, "friction.v_max")

    def coefficient(self, speed: float, f_n: float) -> float:
        return self.law.regularised(speed, f_n, self.v_reg)

    def creep_speed(self, load: float, f_n: float) -> float:
        """The slip speed [m/s] at which a tangential load ``load`` [N] below breakaway is
        held at normal force f_n [N]: ``v_reg load / c`` with c the chord level
        max(μ_s f_n, τ(v_reg)) (≤ v_reg load / (μ_s f_n)); inf at or above breakaway."""
        c = self.law.chord_level(max(f_n, 0.0), self.v_reg)
        return self.v_reg * abs(load) / c if abs(load) < c else math.inf

    def slope_bound(self, f_n: float) -> float:
        """The steeper of the regularising chord c/v_reg, c = max(μ_s f_n, |τ(±v_reg)|), and
        the law's own largest slope between v_reg and v_max (either direction)."""
        chord = max(self.law.chord_level(f_n, self.v_reg, 1.0), self.law.chord_level(f_n, self.v_reg, -1.0)) / self.v_reg
        return float(max(chord, self.law.slope_max(f_n, self.v_reg, max(self.v_max, self.v_reg))))


@dataclass(frozen=True)
class Viscous(FrictionLaw):
    """F = b v_t; b [N s/m] (b = 0: frictionless)."""

    b: float = 0.0

    def __post_init__(self) -> None:
        positive(self.b, "friction.b", allow_zero=True)

    def coefficient(self, speed: float, f_n: float) -> float:
        return _branch(speed, f_n, 0.0, self.b, 1.0)

    def slope_bound(self, f_n: float) -> float:
        return self.b


@dataclass(frozen=True)
class Coulomb(FrictionLaw):
    """F = μ f_n v_t / |v_t| (Fig. 2(a)), regularised below ``v_reg`` [m/s]."""

    mu: float = 0.3
    v_reg: float = 1e-3

    def __post_init__(self) -> None:
        positive(self.mu, "friction.mu", allow_zero=True)
        positive(self.v_reg, "friction.v_reg")

    def coefficient(self, speed: float, f_n: float) -> float:
        return _branch(speed, f_n, self.mu, 0.0, 1.0) * _reg(speed, self.v_reg)

    def slope_bound(self, f_n: float) -> float:
        return self.mu * f_n / self.v_reg


@dataclass(frozen=True)
class CoulombViscous(FrictionLaw):
    """F = (μ f_n sign + b |v_t|) along v_t (Fig. 2(b)); the Coulomb part regularised."""

    mu: float = 0.3
    b: float = 0.0
    v_reg: float = 1e-3

    def __post_init__(self) -> None:
        positive(self.mu, "friction.mu", allow_zero=True)
        positive(self.b, "friction.b", allow_zero=True)
        positive(self.v_reg, "friction.v_reg")

    def coefficient(self, speed: float, f_n: float) -> float:
        return _branch(speed, f_n, self.mu, 0.0, 1.0) * _reg(speed, self.v_reg) + self.b * speed

    def slope_bound(self, f_n: float) -> float:
        return self.mu * f_n / self.v_reg + self.b


@dataclass(frozen=True)
class Stiction(FrictionLaw):
    """Static/dynamic (Stribeck) friction with viscous term,

        |F| = [μ_d + (μ_s − μ_d) exp(−(|v|/v_s)²)] f_n + b |v|          for |v| ≥ v_reg,
        |F| = (|v| / v_reg) c,   c = max(μ_s f_n, |F|(v_reg))           for |v| < v_reg,

    along v_t: a curve through the stick set of Fig. 2(c), regularised as the set-valued
    laws are (module docstring). A load below c (at least μ_s f_n) is held by a creep at
    ``|v| = v_reg F_t / c ≤ v_reg F_t / (μ_s f_n)``; a larger one breaks away and slides on
    the Stribeck curve (|F| → μ_d f_n + b |v| for |v| ≫ v_s). For v_reg ≪ v_s the curve
    drops from μ_s f_n at v_reg by only (μ_s − μ_d) f_n (v_reg / v_s)².
    """

    mu_s: float = 0.5
    mu_d: float = 0.3
    v_stribeck: float = 0.01
    b: float = 0.0
    v_reg: float = 1e-3

    def __post_init__(self) -> None:
        positive(self.mu_s, "friction.mu_s", allow_zero=True)
        positive(self.mu_d, "friction.mu_d", allow_zero=True)
        positive(self.v_stribeck, "friction.v_stribeck")
        positive(self.b, "friction.b", allow_zero=True)
        positive(self.v_reg, "friction.v_reg")
        if not self.mu_s >= self.mu_d:
            raise ConfigError(
                f"friction.mu_s: expected the static coefficient >= mu_d = {self.mu_d}, got {self.mu_s}"
            )

    def _sliding(self, speed: float, f_n: float) -> float:
        mu = self.mu_d + (self.mu_s - self.mu_d) * math.exp(-((speed / self.v_stribeck) ** 2))
        return _branch(speed, f_n, mu, self.b, 1.0)

    def coefficient(self, speed: float, f_n: float) -> float:
        if speed >= self.v_reg:
            return self._sliding(speed, f_n)
        c = max(self.mu_s * f_n, self._sliding(self.v_reg, f_n))
        return speed / self.v_reg * c

    def slope_bound(self, f_n: float) -> float:
        return self.mu_s * f_n / self.v_reg + self.b


__all__ = [
    "ScalarFriction",
    "SetValuedFriction",
    "TabulatedFriction",
    "coulomb",
    "coulomb_viscous",
    "stiction",
    "nonlinear_smoothing",
    "check_dissipative",
    "check_sector",
    "FrictionLaw",
    "RegularisedFriction",
    "Viscous",
    "Coulomb",
    "CoulombViscous",
    "Stiction",
]
