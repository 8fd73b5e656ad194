"""Interfaces of the environment: compliant contacts and rigid constraints.

Sign convention (Siciliano & Villani 2000): a contact returns the wrench ``h = [f; μ]`` that
the ROBOT EXERTS ON THE ENVIRONMENT at the contact frame's origin, expressed in the world
frame W. The plant applies ``−Jᵀ h`` to the robot.
"""

from __future__ import annotations

from abc import ABC, abstractmethod
from dataclasses import dataclass, field
from functools import cached_property
from typing import Any, Callable

import numpy as np

from .._validation import positive
from ..errors import ConfigError
from ..robots.state import FrameState
from .friction import FrictionLaw
from .normal_laws import NormalLaw


@dataclass(frozen=True, init=False)
class FrictionLinearisation:
    """What an implicit physics step needs of a contact's friction at one state, in W.

    P_t: (3, 3) the projector on the tangent plane; v_t: (3,) the sliding velocity [m/s];
    F: (3,) the friction force the robot exerts at this state [N]; G: (3, 3) ∂F/∂ṗ
    [N s/m], given, or None with ``jacobian``, the function (no argument) that gives it on
    first read; band_slope: β [N s/m] and band_edge: v_reg [m/s], with F = β P_t ṗ exactly
    while |v_t| < v_reg (the regularising chord).
    """

    P_t: np.ndarray
    v_t: np.ndarray
    F: np.ndarray
    band_slope: float
    band_edge: float
    _jacobian: Callable[[], np.ndarray] | None = field(default=None, repr=False, compare=False)

    def __init__(self, P_t: np.ndarray, v_t: np.ndarray, F: np.ndarray, G: np.ndarray | None = None,
                 band_slope: float | None = None, band_edge: float | None = None, *,
                 jacobian: Callable[[], np.ndarray] | None = None) -> None:
        if band_slope is None or band_edge is None:
            raise ConfigError("FrictionLinearisation: expected band_slope [N s/m] and band_edge [m/s], "
                              f"got {band_slope!r} and {band_edge!r}")
        if G is None and not callable(jacobian):
            raise ConfigError("FrictionLinearisation.G: expected a (3, 3) matrix [N s/m] or a jacobian "
                              f"function () -> G, got neither (jacobian={jacobian!r})")
        for name, value in (("P_t", P_t), ("v_t", v_t), ("F", F), ("band_slope", band_slope), ("band_edge", band_edge)):
            object.__setattr__(self, name, value)
        object.__setattr__(self, "_jacobian", jacobian)
        if G is not None:
            self.__dict__["G"] = G  # given: what G reads

    @classmethod
    def of_law(cls, P_t: np.ndarray, v_t: np.ndarray, F: np.ndarray, band_slope: float, band_edge: float,
               jacobian: Callable[[], np.ndarray]) -> "FrictionLinearisation":
        """One made by a contact from its friction law, every physics step in contact
        (:meth:`SurfaceContact._tangent_linearisation`): the fields as __init__ keeps them,
        G by ``jacobian`` on first read, without __init__'s checks of what a caller may
        omit; a law whose band (a user's override) gives None goes through them (the
        ConfigError naming the fields)."""
        if band_slope is None or band_edge is None:
            return cls(P_t, v_t, F, None, band_slope, band_edge, jacobian=jacobian)
        lin = cls.__new__(cls)
        lin.__dict__.update(P_t=P_t, v_t=v_t, F=F, band_slope=band_slope, band_edge=band_edge, _jacobian=jacobian)
        return lin

    @cached_property
    def G(self) -> np.ndarray:
        """(3, 3) ∂F/∂ṗ at this state [N s/m]: given, or computed on first read by the
        jacobian function: a step reads it only for a contact that starts it sliding
        (|v_t| ≥ v_reg); in the band F = β P_t ṗ stands in for it (about half the steps of a
        contact held in place)."""
        jacobian = self._jacobian
        assert jacobian is not None  # __init__: G given, or the function
        return jacobian()


class Contact(ABC):
    """A compliant contact acting at one frame of the robot.

    Attributes
    ----------
    name: label used in results (``h_true_<name>``).
    frame: the robot frame at which the contact acts (any frame on any link).
    """

    name: str
    frame: str

    @abstractmethod
    def wrench(self, fs: FrameState, t: float) -> np.ndarray:
        """(6,) wrench h = [f; μ] the robot exerts on the environment [N, N m], in W."""

    def friction_linearisation(self, fs: FrameState, t: float) -> FrictionLinearisation | None:
        """The friction's linearisation at this state, for contacts whose friction the plant
        takes implicitly; None (the default) for none, or out of contact."""
        return None

    @property
    def origin_only(self) -> bool:
        """Whether :meth:`wrench` and :meth:`friction_linearisation` read the frame only
        through its origin's position p and velocity ṗ, and :meth:`evaluate` gives both from
        them: the plant then steps without the frame's rotation and J̇q̇. False (the
        default): the plant calls the two methods on the whole :class:`FrameState`."""
        return False

    def evaluate(self, p: np.ndarray, pd: np.ndarray, t: float,
                 linearise: bool = False) -> tuple[np.ndarray | None, FrictionLinearisation | None]:
        """(h, linearisation) at the frame origin's position p (3,) [m] and velocity ṗ (3,)
        [m/s], both in W, at time t [s], for a contact that is :attr:`origin_only`: h the
        (6,) wrench of :meth:`wrench` [N, N m] (None where it is zero: out of contact), and,
        when ``linearise``, :meth:`friction_linearisation`'s value (None otherwise)."""
        raise NotImplementedError(f"{type(self).__name__} reads its whole frame state: call wrench(fs, t)")

    def normal_damping_bound(self) -> float:
        """The damping [N s/m] the contact presents without its friction (what bounds an
        explicit step when the friction is taken implicitly); default the whole
        :meth:`damping_bound`."""
        return self.damping_bound()

    def stiffness_bound(self) -> float:
        """Largest translational stiffness the contact can present [N/m] (for step choice)."""
        return 0.0

    def damping_bound(self) -> float:
        """Largest translational damping the contact can present [N s/m] (for step choice)."""
        return 0.0

    def rotational_stiffness_bound(self) -> float:
        """Largest rotational stiffness the contact can present [N m/rad] (for step choice)."""
        return 0.0

    def reset(self) -> None:
        """Forget internal contact state."""


class SurfaceContact(Contact):
    """A contact of a surface with a normal law and an optional friction law (PlaneContact,
    BoxContact): their step bounds and the friction's linearisation on a tangent plane.

    Attributes (set by the subclass): law (a NormalLaw), friction (a FrictionLaw or None),
    max_normal_force [N] (bounds the friction law's slope for the step choice).
    """

    law: Any
    friction: Any
    max_normal_force: float

    def _set_laws(self, name: str, law: Any, friction: Any, max_normal_force: float | None) -> None:
        """Check and keep the normal law, the friction law and the largest expected normal
        force (default the law's stiffness bound times 1 cm of penetration) [N]; ConfigError
        naming the field otherwise."""
        cls = type(self)
        if cls.evaluate is SurfaceContact.evaluate and cls.wrench is SurfaceContact.wrench:
            raise TypeError(f"{cls.__name__}: a SurfaceContact defines evaluate(p, pd, t, linearise) or wrench(fs, t)")
        if not isinstance(law, NormalLaw):
            raise ConfigError(f"{name}.law: expected a NormalLaw, got {type(law).__name__}")
        if friction is not None and not isinstance(friction, FrictionLaw):
            raise ConfigError(f"{name}.friction: expected a FrictionLaw or None, got {type(friction).__name__}")
        self.law = law
        self.friction = friction
        self.max_normal_force = (law.stiffness_bound() * 0.01 if max_normal_force is None
                                 else positive(max_normal_force, f"{name}.max_normal_force"))

    @property
    def origin_only(self) -> bool:
        """True where the subclass defines :meth:`evaluate` and keeps this class's
        :meth:`wrench` and :meth:`friction_linearisation`, both read from it (a subclass
        that redefines either reads its whole frame, as a :class:`Contact` does)."""
        cls = type(self)
        return (cls.evaluate is not SurfaceContact.evaluate and cls.wrench is SurfaceContact.wrench
                and cls.friction_linearisation is SurfaceContact.friction_linearisation)

    def evaluate(self, p: np.ndarray, pd: np.ndarray, t: float,
                 linearise: bool = False) -> tuple[np.ndarray | None, FrictionLinearisation | None]:
        """(h, linearisation) at the frame origin's p [m] and ṗ [m/s] in W (:meth:`Contact.evaluate`),
        the penetration and the normal force computed once for both. A subclass defines it
        (PlaneContact, BoxContact), or else its own :meth:`wrench` (and, with friction,
        :meth:`friction_linearisation`), as a :class:`Contact` does."""
        raise NotImplementedError(f"{type(self).__name__} defines neither evaluate(p, pd, t, linearise) "
                                  "nor wrench(fs, t)")

    def wrench(self, fs: FrameState, t: float) -> np.ndarray:
        """(6,) h the robot exerts on the environment [N, N m] in W: :meth:`evaluate`'s at
        the frame origin (zero out of contact)."""
        h = self.evaluate(fs.p, fs.v[:3], t)[0]
        return np.zeros(6) if h is None else h

    def friction_linearisation(self, fs: FrameState, t: float) -> FrictionLinearisation | None:
        """:meth:`evaluate`'s linearisation at the frame origin; None without friction or out
        of contact."""
        if self.friction is None or type(self).evaluate is SurfaceContact.evaluate:
            return None  # a subclass of its own wrench and no evaluate: none, as a Contact's default
        return self.evaluate(fs.p, fs.v[:3], t, True)[1]

    def _tangent_linearisation(self, P: np.ndarray, pd: np.ndarray, f_n: float) -> FrictionLinearisation:
        """The friction's linearisation at the frame velocity ṗ (3,) [m/s] in W, on the tangent
        plane of the projector P (3, 3), at the normal force f_n > 0 [N]: ``G = P G_law P``
        (G_law the law's Jacobian at v_t = P ṗ, formed on first read) and the law's linear band."""
        v_t = P.dot(pd)  # ndarray.dot: the BLAS product (gemv) of @ on a whole P, with less overhead
        law = self.friction
        return FrictionLinearisation.of_law(P, v_t, law.force(v_t, f_n), law.band_slope(f_n), law.band_edge,
                                            lambda: P @ law.jacobian(v_t, f_n) @ P)

    def stiffness_bound(self) -> float:
        return self.law.stiffness_bound()

    def normal_damping_bound(self) -> float:
        return self.law.damping_bound()

    def damping_bound(self) -> float:
        """The normal law's damping and, tangentially, the friction law's steepest slope."""
        d = self.law.damping_bound()
        if self.friction is not None:
            d = max(d, self.friction.slope_bound(self.max_normal_force))
        return d


class RigidConstraint(ABC):
    """A bilateral holonomic constraint Φ(p, t) = 0 (m rows) on a frame's origin p.

    The plant solves it with Lagrange multipliers λ: the force on the robot at the frame is
    ``Dᵀ λ`` with ``D = ∂Φ/∂p`` (Ohkami et al. 1996, eq. 11–13: ``M q̈ + H = τ + Jᵀ F_c``,
    ``F_c = Dᵀ λ``), so the wrench the robot exerts is ``h = [−Dᵀ λ; 0]``.
    """

    name: str
    frame: str

    @property
    @abstractmethod
    def rows(self) -> int:
        """Number m of scalar constraints."""

    @abstractmethod
    def phi(self, p: np.ndarray, t: float) -> np.ndarray:
        """(m,) constraint value Φ(p, t) [m]."""

    @abstractmethod
    def D(self, p: np.ndarray, t: float) -> np.ndarray:
        """(m, 3) constraint gradient ∂Φ/∂p."""

    @abstractmethod
    def phi_t(self, p: np.ndarray, t: float) -> np.ndarray:
        """(m,) partial time derivative ∂Φ/∂t [m/s]."""

    @abstractmethod
    def gamma(self, p: np.ndarray, pd: np.ndarray, t: float) -> np.ndarray:
        """(m,) the part of Φ̈ that does not multiply p̈: Φ̈ = D p̈ + γ(p, ṗ, t) [m/s²]."""

    def evaluate(self, p: np.ndarray, pd: np.ndarray, t: float) -> tuple[np.ndarray, np.ndarray, np.ndarray, np.ndarray]:
        """(D, Φ, ∂Φ/∂t, γ) at the frame origin's position p [m] and velocity ṗ [m/s] in W and
        time t [s], the values of :meth:`D`, :meth:`phi`, :meth:`phi_t` and :meth:`gamma`
        (what the plant reads every physics step; a subclass may evaluate them together)."""
        return self.D(p, t), self.phi(p, t), self.phi_t(p, t), self.gamma(p, pd, t)
