"""A box the robot presses on: a rigidly placed cuboid, its faces, edges and corners.

Geometry. The box has its centre c and orientation R_WB in W and half extents h = (h_x, h_y,
h_z) along its own axes. The robot touches it with the origin p of a frame, taken as the
centre of a sphere of radius ρ ≥ 0 (ρ = 0: the point contact of
:class:`~forcecontrol.environments.PlaneContact`). With p_B = R_WBᵀ (p − c) the point in the
box's frame and q_B = clip(p_B, −h, h) the closest point of the box,

- outside the box (p_B ≠ q_B), at the distance d = |p_B − q_B| > 0 with the outward unit
  u_B = (p_B − q_B)/d,

      δ = ρ − d,        n = −R_WB u_B;                                            (1)

  the sphere touches a face, an edge or a corner (q_B on a face, an edge or a corner), and
  (1) is exact for all three: the sphere–box distance less ρ, the normal along the shortest
  segment. This is what MuJoCo's sphere–box collision computes
  (:class:`~forcecontrol.sim.mujoco_model.MujocoBox`; tests/sim/test_mujoco_box.py);
- inside the box (|p_B,i| ≤ h_i for every i), the face of least penetration: with
  i* = argmin_i (h_i − |p_B,i|) and σ = sign(p_B,i*) (+1 at p_B,i* = 0),

      δ = ρ + h_i* − |p_B,i*|,        n = −σ R_WB e_i*.                           (2)

The normal n points INTO the box, the way the robot pushes, as PlaneContact's. Over a face's
interior (1) and (2) are PlaneContact's law for the plane of that face moved ρ outwards:
δ = nᵀ(p − p_face) + ρ.

Continuity. δ is continuous everywhere (it is ρ minus the signed distance to the box). Its
gradient ∂δ/∂p = n is continuous outside the box (the distance to a convex set is C¹ there)
and across a face's interior, but not everywhere inside: n jumps on the medial planes where
two faces are equally deep (|p_B,i| − h_i = |p_B,j| − h_j), and at the box's surface on an
edge or a corner, where the outward normals of the edge's quarter circle meet the two faces'
(2). A sphere whose centre stays outside the box (δ < ρ) never meets the jump; a centre
pushed into the box near an edge flips to the other face where its depth below one face
exceeds its distance to the other (the medial plane, running from the edge into the box at
45°). The choice of (2) is MuJoCo's, so that both plants agree.

Law. The penetration rate is δ̇ = nᵀ ṗ in both regions (the box is at rest; outside, the
closest point moves only along the edge or face, perpendicular to u). The wrench the robot
exerts is that of PlaneContact with n the box's local normal,

    h = [f_n(δ, δ̇) n + F_t; 0],   F_t = friction.force(v_t, f_n),   v_t = (I − n nᵀ) ṗ,   (3)

so that, for a LinearSpring, f = k δ n = ∂U/∂p with U = ½ k δ² (∂δ/∂p = n wherever δ is
differentiable). The moment is zero about the frame origin (a point contact, as PlaneContact).
"""

from __future__ import annotations

import numpy as np

from .._validation import as_vector, positive
from ..errors import ConfigError
from ..spatial import check_rotation
from .base import FrictionLinearisation, SurfaceContact
from .friction import FrictionLaw
from .normal_laws import NormalLaw


class BoxContact(SurfaceContact):
    """A point (or sphere) contact between the origin of a robot frame and a box at rest
    (module docstring: eq. 1 outside, eq. 2 inside, eq. 3 the wrench).

    Parameters
    ----------
    name: label in results.
    frame: robot frame whose origin touches the box.
    center: (3,) the box's centre c, in W [m].
    half_extents: (3,) the half lengths h of its sides along its axes x_B, y_B, z_B [m], > 0.
    law: the normal force law (LinearSpring, KelvinVoigt, HuntCrossley) of the penetration δ.
    R_WB: (3, 3) the box's orientation in W (its axes are the columns); default the identity.
    radius: ρ [m] ≥ 0, the radius of the tool's sphere centred at the frame origin (0: a point,
        as PlaneContact; MuJoCo's tool sphere has ρ > 0).
    friction: tangential friction law; default frictionless.
    max_normal_force: the largest normal force expected [N] (bounds the friction law's slope
        for the step choice, as PlaneContact's); default the normal law's stiffness bound times
        1 cm of penetration.
    """

    def __init__(
        self,
        name: str,
        frame: str,
        center,
        half_extents,
        law: NormalLaw,
        R_WB=None,
        radius: float = 0.0,
        friction: FrictionLaw | None = None,
        max_normal_force: float | None = None,
    ) -> None:
        self._set_laws(name, law, friction, max_normal_force)
        self.name = name
        self.frame = frame
        self.center = as_vector(center, 3, f"{name}.center")
        h = as_vector(half_extents, 3, f"{name}.half_extents")
        if not np.all(h > 0.0):
            raise ConfigError(f"{name}.half_extents: expected three positive half lengths [m], got {h.tolist()}")
        self.half_extents = h
        self.R_WB = np.eye(3) if R_WB is None else check_rotation(R_WB, f"{name}.R_WB")
        self.radius = positive(radius, f"{name}.radius", allow_zero=True)

    # -- geometry -------------------------------------------------------------------------
    def depth_and_normal(self, p: np.ndarray) -> tuple[float, np.ndarray]:
        """(δ [m], n (3,) in W) of a point p (3,) in W [m]: eq. 1 outside the box, eq. 2
        inside (module docstring); δ ≤ 0 means no contact, n is defined anyway."""
        return box_depth_and_normal(p, self.center, self.R_WB, self.half_extents, self.radius)

    def penetration(self, p: np.ndarray, pd: np.ndarray, t: float) -> tuple[float, float]:
        """(δ [m], δ̇ = nᵀ ṗ [m/s]) of a point p [m] with velocity ṗ [m/s], both in W (the
        same signature as PlaneContact's; the box is at rest, so t [s] does not enter)."""
        delta, n = self.depth_and_normal(p)
        return delta, float(n @ pd)

    def closest_point(self, p: np.ndarray) -> np.ndarray:
        """(3,) the point of the box's surface nearest to p, in W [m]: q_B of eq. 1 outside,
        the projection on the face of eq. 2 inside."""
        R, h = self.R_WB, self.half_extents
        p_B = R.T @ (np.asarray(p, dtype=float) - self.center)
        q_B = np.clip(p_B, -h, h)
        if np.array_equal(q_B, p_B):
            i = int(np.argmin(h - np.abs(p_B)))
            q_B[i] = h[i] if p_B[i] >= 0.0 else -h[i]
        return self.center + R @ q_B

    # -- the contact ----------------------------------------------------------------------
    def evaluate(self, p: np.ndarray, pd: np.ndarray, t: float,
                 linearise: bool = False) -> tuple[np.ndarray | None, FrictionLinearisation | None]:
        """(h, linearisation) at the frame origin's position p [m] and velocity ṗ [m/s] in W
        (the box is at rest: t [s] does not enter), the depth, the normal n (eq. 1 or 2) and
        the normal force computed once:

        - h = [f_n n + F_t; 0] [N, N m] (eq. 3) with F_t = friction.force(ṗ − (nᵀṗ) n, f_n);
          None where f_n = 0 (out of contact, or a law that does not push);
        - when ``linearise``, with friction and f_n > 0, as PlaneContact's on the tangent
          plane of the local normal: ``G = P_t G_law P_t`` with P_t = I − n nᵀ; else None."""
        delta, n = self.depth_and_normal(p)
        if delta <= 0.0:
            return None, None
        f_n = self.law(delta, float(n @ pd))
        if f_n <= 0.0:
            return None, None
        h = np.zeros(6)
        h[:3] = f_n * n
        lin = None
        if self.friction is not None:
            h[:3] += self.friction.force(pd - (n @ pd) * n, f_n)
            if linearise:
                lin = self._tangent_linearisation(np.eye(3) - np.outer(n, n), pd, f_n)
        return h, lin


def box_depth_and_normal(p: np.ndarray, center: np.ndarray, R_WB: np.ndarray, half_extents: np.ndarray,
                         radius: float) -> tuple[float, np.ndarray]:
    """(δ [m], n (3,) in W) of a sphere of radius ρ = ``radius`` [m] centred at p (3,) [m, W]
    against the box of centre ``center`` [m, W], orientation ``R_WB`` and ``half_extents`` h
    [m]: eq. 1 outside the box, eq. 2 inside (module docstring); n points into the box, and
    δ ≤ 0 means no contact (n is defined anyway)."""
    R, h = R_WB, half_extents
    p_B = R.T @ (np.asarray(p, dtype=float) - center)
    q_B = np.clip(p_B, -h, h)
    gap = p_B - q_B
    d = float(np.linalg.norm(gap))
    if d > 0.0:
        return radius - d, -(R @ (gap / d))
    depths = h - np.abs(p_B)
    i = int(np.argmin(depths))
    sigma = 1.0 if p_B[i] >= 0.0 else -1.0
    return radius + float(depths[i]), -sigma * R[:, i]


__all__ = ["BoxContact", "box_depth_and_normal"]
