"""A plane the robot presses on: normal law, optional surface motion, optional friction."""

from __future__ import annotations

import numpy as np

from .._validation import as_vector, unit_vector
from ..profiles import Hold, Profile
from .base import FrictionLinearisation, SurfaceContact
from .friction import FrictionLaw
from .normal_laws import NormalLaw

_zeros = np.zeros  # bound once: evaluate() makes a wrench with it every physics step in contact


class PlaneContact(SurfaceContact):
    """A point contact between the origin of a robot frame and a plane.

    The plane passes through ``point`` + ``normal`` · s(t), where s is the ``motion`` profile
    (a moving surface: the contact-point disturbance x_e(t) of Ohkami et al. 1996), and
    ``normal`` n points INTO the environment, the way the robot pushes. With p the frame
    origin, the penetration and its rate are

        δ = nᵀ (p − point) − s(t),     δ̇ = nᵀ ṗ − ṡ(t),

    and the wrench the robot exerts on the environment is ``h = [f_n(δ, δ̇) n + F_t; 0]``
    with ``F_t = friction.force(v_t, f_n)``, ``v_t = (I − n nᵀ) ṗ`` the sliding velocity.

    Parameters
    ----------
    name: label in results.
    frame: robot frame whose origin touches the plane.
    normal: (3,) plane normal in W pointing into the environment (normalised here).
    point: (3,) a point of the plane at rest, in W [m].
    law: the normal force law (LinearSpring, KelvinVoigt, HuntCrossley).
    motion: surface displacement s(t) along ``normal`` [m]; default none.
    friction: tangential friction law; default frictionless.
    max_normal_force: the largest normal force expected [N], which bounds the friction
        law's steepness ∂|F_t|/∂|v| for the choice of the physics step; default the normal
        law's stiffness bound times 1 cm of penetration.
    """

    def __init__(
        self,
        name: str,
        frame: str,
        normal,
        point,
        law: NormalLaw,
        motion: Profile | None = None,
        friction: FrictionLaw | None = None,
        max_normal_force: float | None = None,
    ) -> None:
        self._set_laws(name, law, friction, max_normal_force)
        self.name = name
        self.frame = frame
        # read-only, each with its floats for penetration() and the tangent projector P_t,
        # remade when a new one is assigned (the properties' setters)
        self.normal = normal
        self.point = point
        self.motion = motion if motion is not None else Hold()

    def __init_subclass__(cls, **kwargs) -> None:
        super().__init_subclass__(**kwargs)
        # evaluate() computes (δ, δ̇) in its own body where penetration() is this class's
        cls._own_penetration = cls.penetration is PlaneContact.penetration

    #: whether :meth:`penetration` is PlaneContact's (a subclass may redefine it): then
    #: :meth:`evaluate` forms (δ, δ̇) itself, the same operations, without the call
    _own_penetration = True

    @property
    def motion(self) -> Profile:
        """s(t), the surface's displacement along the normal [m]: assign a new profile to change it."""
        return self._motion

    @motion.setter
    def motion(self, value: Profile) -> None:
        self._motion = value
        # a plane at rest: Hold's s = float(value) (its value is frozen), read without the call
        # (every physics step); None: the profile is called
        self._rest = float(value.value) if type(value) is Hold else None

    @property
    def normal(self) -> np.ndarray:
        """(3,) the unit normal in W, read-only: assign a new one to change it."""
        return self._normal

    @normal.setter
    def normal(self, value) -> None:
        n = unit_vector(value, f"{self.name}.normal")
        n.setflags(write=False)
        self._normal, self._n = n, tuple(n.tolist())
        self._P_t = np.eye(3) - np.outer(n, n)

    @property
    def point(self) -> np.ndarray:
        """(3,) a point of the plane at rest [m] in W, read-only: assign a new one to change it."""
        return self._point

    @point.setter
    def point(self, value) -> None:
        c = as_vector(value, 3, f"{self.name}.point")
        c.setflags(write=False)
        self._point, self._c = c, tuple(c.tolist())

    def penetration(self, p: np.ndarray, pd: np.ndarray, t: float) -> tuple[float, float]:
        """(δ [m], δ̇ [m/s]) of a point p with velocity ṗ, both in W."""
        s = self._rest
        if s is None:
            s, sd, _ = self._motion(t)
        else:  # a plane at rest: Hold's (value, 0, 0) without the call (every physics step)
            sd = 0.0
        # nᵀ (p − point) and nᵀ ṗ in Python floats, summed in the order of numpy's 3-vector dot
        n0, n1, n2 = self._n
        c0, c1, c2 = self._c
        try:  # arrays (every caller in the loop); any 3-sequence below
            p0, p1, p2 = p.tolist()
            v0, v1, v2 = pd.tolist()
        except AttributeError:
            p0, p1, p2 = (float(x) for x in as_vector(p, 3, f"{self.name}.penetration: p"))
            v0, v1, v2 = (float(x) for x in as_vector(pd, 3, f"{self.name}.penetration: pd"))
        return n0 * (p0 - c0) + n1 * (p1 - c1) + n2 * (p2 - c2) - s, n0 * v0 + n1 * v1 + n2 * v2 - sd

    def surface_point(self, t: float) -> np.ndarray:
        """(3,) the plane's reference point at time t, in W [m]."""
        return self.point + self.normal * self.motion(t)[0]

    def evaluate(self, p: np.ndarray, pd: np.ndarray, t: float,
                 linearise: bool = False) -> tuple[np.ndarray | None, FrictionLinearisation | None]:
        """(h, linearisation) at the frame origin's position p [m] and velocity ṗ [m/s] in W
        and time t [s], the penetration δ and the normal force f_n(δ, δ̇) computed once:

        - h = [f_n n + F_t; 0] [N, N m] (class docstring), the friction's F_t where f_n > 0;
          None out of contact (δ ≤ 0), where the wrench is zero;
        - when ``linearise`` and the friction acts (in contact, f_n > 0): how the friction
          force changes with ṗ, ``G = P_t G_law P_t`` (G_law: :meth:`FrictionLaw.jacobian` at
          v_t = P_t ṗ and f_n), and the law's linear band, with which the plant takes the
          friction implicitly (:class:`~forcecontrol.sim.Plant`); None otherwise. Its F is
          the F_t of h (one evaluation of the law for both).

        (δ, δ̇) are :meth:`penetration`'s, formed here by its very operations where it is
        this class's (a subclass's own is called)."""
        n0, n1, n2 = self._n
        if self._own_penetration:  # penetration(p, pd, t), inline
            s = self._rest
            if s is None:
                s, sd, _ = self._motion(t)
            else:
                sd = 0.0
            c0, c1, c2 = self._c
            try:
                p0, p1, p2 = p.tolist()
                v0, v1, v2 = pd.tolist()
            except AttributeError:
                p0, p1, p2 = (float(x) for x in as_vector(p, 3, f"{self.name}.penetration: p"))
                v0, v1, v2 = (float(x) for x in as_vector(pd, 3, f"{self.name}.penetration: pd"))
            delta = n0 * (p0 - c0) + n1 * (p1 - c1) + n2 * (p2 - c2) - s
            if delta <= 0.0:
                return None, None
            f_n = self.law(delta, n0 * v0 + n1 * v1 + n2 * v2 - sd)
        else:
            delta, delta_dot = self.penetration(p, pd, t)
            if delta <= 0.0:
                return None, None
            f_n = self.law(delta, delta_dot)
        h = _zeros(6)  # [f_n n; 0], filled (a fresh array, cheaper than np.array of a 6-tuple)
        h[0], h[1], h[2] = f_n * n0, f_n * n1, f_n * n2
        if self.friction is None:  # frictionless: no F_t, no linearisation
            return h, None
        lin = None
        if linearise and not f_n <= 0.0:
            lin = self._tangent_linearisation(self._P_t, pd, f_n)
        if f_n > 0.0:
            h[:3] += lin.F if lin is not None else self.friction.force(self._P_t.dot(pd), f_n)
        return h, lin


__all__ = ["PlaneContact"]
