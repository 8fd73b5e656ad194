"""Normal force laws f_n(δ, δ̇) of a compliant contact; δ is the penetration [m] (> 0 in
contact) and δ̇ its rate [m/s]. Every law is unilateral: it never pulls (f_n ≥ 0) and is zero
out of contact (δ ≤ 0)."""

from __future__ import annotations

from dataclasses import dataclass

from .._validation import positive


class NormalLaw:
    """Base class: ``law(δ, δ̇) -> f_n`` [N]."""

    def __call__(self, delta: float, delta_dot: float) -> float:  # pragma: no cover
        raise NotImplementedError

    def stiffness_bound(self) -> float:
        """Largest local stiffness ∂f_n/∂δ expected [N/m]."""
        raise NotImplementedError  # pragma: no cover

    def damping_bound(self) -> float:
        """Largest local damping ∂f_n/∂δ̇ expected [N s/m]."""
        return 0.0

    def _checked(self, field: str, allow_zero: bool = False) -> None:
        """The parameter ``field`` checked finite and positive (or non-negative) and kept as a
        Python float (a numpy float32 would compute the force in single precision)."""
        object.__setattr__(self, field, positive(getattr(self, field), f"{type(self).__name__}.{field}",
                                                 allow_zero=allow_zero))


@dataclass(frozen=True)
class LinearSpring(NormalLaw):
    """f_n = k δ: the elastic plane f = K (x − x_o), K = k n nᵀ of rank 1 (Chiaverini &
    Sciavicco 1988, eq. 16), made unilateral. k [N/m]."""

    k: float

    def __post_init__(self) -> None:
        self._checked("k")

    def __call__(self, delta: float, delta_dot: float) -> float:
        return self.k * delta if delta > 0.0 else 0.0

    def stiffness_bound(self) -> float:
        return self.k


@dataclass(frozen=True)
class KelvinVoigt(NormalLaw):
    """f_n = max(0, k δ + d δ̇) in contact: spring k [N/m] and damper d [N s/m] in parallel."""

    k: float
    d: float = 0.0

    def __post_init__(self) -> None:
        self._checked("k")
        self._checked("d", allow_zero=True)

    def __call__(self, delta: float, delta_dot: float) -> float:
        if delta <= 0.0:
            return 0.0
        f = self.k * delta + self.d * delta_dot
        return f if f > 0.0 else 0.0

    def stiffness_bound(self) -> float:
        return self.k

    def damping_bound(self) -> float:
        return self.d


@dataclass(frozen=True)
class HuntCrossley(NormalLaw):
    """f_n = max(0, k δⁿ + λ δⁿ δ̇) (Hunt & Crossley 1975): the damping vanishes with the
    penetration, so the force is continuous at impact. k [N/mⁿ], λ [N s/mⁿ⁺¹], n ≥ 1.

    ``max_penetration`` [m] bounds the local stiffness k n δⁿ⁻¹ used to pick the
    integration step.
    """

    k: float
    lam: float = 0.0
    n: float = 1.5
    max_penetration: float = 0.01

    def __post_init__(self) -> None:
        self._checked("k")
        self._checked("lam", allow_zero=True)
        self._checked("max_penetration")
        self._checked("n")
        if not self.n >= 1.0:
            from ..errors import ConfigError

            raise ConfigError(f"HuntCrossley.n: expected an exponent >= 1, got {self.n!r}")

    def __call__(self, delta: float, delta_dot: float) -> float:
        if delta <= 0.0:
            return 0.0
        dn = delta**self.n
        f = self.k * dn + self.lam * dn * delta_dot
        return f if f > 0.0 else 0.0

    def stiffness_bound(self) -> float:
        return self.k * self.n * self.max_penetration ** (self.n - 1.0)

    def damping_bound(self) -> float:
        return self.lam * self.max_penetration**self.n


__all__ = ["NormalLaw", "LinearSpring", "KelvinVoigt", "HuntCrossley"]
