"""The MuJoCo model of a robot and its contact surfaces, the contact's k and c mapped exactly.

MuJoCo (Todorov et al. 2012) is an independent plant for the project's controllers. This
module builds the model only: the robot from its URDF, a sphere geom and a site at the tool
frame, plane contact surfaces whose solver parameters reproduce a Kelvin–Voigt law
``f_n = k δ + c δ̇``, and the contact wrench read back in the project's convention. The plant
that steps it behind ``simulate``, :class:`~forcecontrol.sim.mujoco_plant.MujocoPlant`, is built on
top of it (docs/mujoco.md).

The mapping (verified in MuJoCo 4.1.0 by experiment: efc_R, efc_KBIP and the inverse-dynamics
force; tests/sim/test_mujoco_model.py)
-------------------------------------------------------------------------------------------
For a contact row with signed distance r (negative in penetration, r = −δ) and normal
velocity v = ṙ = −δ̇, MuJoCo's soft constraint (Todorov 2014; MuJoCo documentation,
"Computation / Soft constraints") is

    aref = −B v − K·imp·r,                 (1) the reference acceleration
    f    = R⁻¹ (aref − a),  a = J q̈,       (2) the force wherever the row is active (no J̇q̇ term)
    R    = (1 − imp)/imp · A,               (3) the regulariser

with ``imp = d(r)`` the impedance from solimp = (d_min, d_max, width, mid, power) and ``A`` the
row's "diagApprox": for a contact, the sum of the two bodies' translational
``body_invweight0`` [1/kg], computed once when the model is compiled at ``qpos0`` (here the
zero pose), not at the current pose (``efc_R`` equals (3) with that A at every pose; test).
In the direct form solref = (−S, −D) MuJoCo sets ``K = S/d_max²`` and ``B = D/d_max``
(``efc_KBIP`` shows them). With solimp = (d, d, …), imp ≡ d ≡ d_max, and (1)–(3) give

    aref = (D δ̇ + S δ)/d,   f = (S δ + D δ̇)/((1 − d) A) + m_R δ̈,   m_R = d/((1 − d) A)  [kg]

where δ̈ stands for −a = −J q̈: the normal acceleration without its J̇ q̇ part, which MuJoCo's
constraint rows leave out (zero at rest).

So S and D are not N/m and N s/m: they are scaled by ``(1 − d) A``. Choosing

    solref = (−k (1 − d) A, −c (1 − d) A),  solimp = (d, d, width, 0.5, 2)      (4)

gives ``f = k δ + c δ̇ + m_R δ̈``: exactly the Kelvin–Voigt law
whenever the contact point does not accelerate along the normal (a static press, a press at
constant rate), for any robot and any pose, because A is read from the compiled model
(:meth:`MujocoModel.contact_diag_approx`) and is a constant of it. The last term is MuJoCo's
softness: along the normal the tool moves as if its apparent mass 1/(J M⁻¹ Jᵀ) had m_R added,
(1/(J M⁻¹ Jᵀ) + m_R) δ̈ = F − k δ − c δ̇ (test), so transients are slower than the Kelvin–Voigt
contact's unless d ≪ 1 (DEFAULT_IMPEDANCE; docs/mujoco.md).

A moving plane (``MujocoPlane.motion`` s(t)) is a plane geom on a mocap body, which has no
degree of freedom: its velocity does not enter ṙ, so the body is put at s(t) + (c/k) ṡ(t)
(:meth:`MujocoModel.surface_shift`, eq. 5), which restores f = k δ + c δ̇ with δ̇ = nᵀṗ − ṡ.

A wrist force/torque sensor (``ft_mount``): MuJoCo ``force``/``torque`` sensors on a site at the
sensor frame on the tool beyond the mount, fixed links left unfused so that the cut exists;
:meth:`MujocoModel.ft_reading` returns them in the project's sign convention.

The penetration δ is that of the tool frame's ORIGIN, as in :class:`~forcecontrol.environments.PlaneContact`:
the sphere of radius ρ centred at the tool frame touches a MuJoCo plane that lies ρ deeper
into the environment than the project's plane (r_sphere = r_origin exactly).

Friction: with a Coulomb μ the contact has condim 3 and the model uses an ELLIPTIC cone, in
which, inside the cone, the normal row still obeys (2) with its own A (a pyramidal cone mixes
the normal force into its edges and would not), and the friction is a viscous stick c_t v_t.
Beyond the cone the rows couple: MuJoCo projects (k δ, c_t v_t) onto the cone,
f_n = (k δ + (μ/ι) c_t |v_t|)/(1 + μ²/ι) in inverse dynamics with ι = impratio (test), a normal
force that grows with the sliding speed, less the larger ι (:data:`FRICTION_IMPRATIO`).
Torsional and rolling friction are off.
"""

from __future__ import annotations

from dataclasses import dataclass
from typing import TYPE_CHECKING, Any, Callable, Sequence

import numpy as np

from .._validation import as_vector, positive, unit_vector
from ..errors import ConfigError, ModelError

if TYPE_CHECKING:  # pragma: no cover
    from ..environments.box import BoxContact
    from ..environments.plane import PlaneContact
    from ..robots.pinocchio_robot import PinocchioRobot

#: the impedance d = d_min = d_max of every contact built here [1]. Small, so that MuJoCo's
#: added mass m_R = d/((1 − d) A) is about 1e-4 of the tool's apparent mass 1/(J M⁻¹ Jᵀ) ≈ 1/A
#: (0.4 g on the Panda): d = 0.9 (the issue's tuning) adds 39 kg to the Panda's 4 kg along the
#: normal; d = 0.01 adds 1 %, which moved ohkami-bode's resonance enough to fail its
#: 600 rad/s point by 13 % (docs/mujoco.md)
DEFAULT_IMPEDANCE = 1e-4
#: MuJoCo's impratio (friction rows' R_t = R/impratio) of a model with friction. Sliding, the
#: soft elliptic cone projects the unconstrained (k δ, c_t v_t) onto the cone, which gives
#: f_n = (k δ + (μ/ι) c_t |v_t|)/(1 + μ²/ι) (tested): the normal force's excess over k δ falls as
#: 1/ι. The friction rows' own added mass, ι d/((1 − d) A), grows as ι (0.044 kg on the Panda at
#: ι = 100, d = 1e-4): 100 keeps both near 1 % (docs/mujoco.md)
FRICTION_IMPRATIO = 100.0
#: radius of the tool's contact sphere [m]; its value does not change δ (the plane is offset)
DEFAULT_TOOL_RADIUS = 0.002


def _import_mujoco() -> Any:
    try:
        import mujoco
    except ImportError as exc:  # pragma: no cover - exercised only without the extra
        raise ImportError(
            "MuJoCo is not installed: pip install 'forcecontrol[mujoco]' (needs Python >= 3.11)"
        ) from exc
    return mujoco


# -- the mapping --------------------------------------------------------------------------
def solref_solimp(k: float, c: float, diag_approx: float, *, d: float = DEFAULT_IMPEDANCE,
                  width: float = 1e-3) -> tuple[np.ndarray, np.ndarray]:
    """MuJoCo's (solref, solimp) for which a contact row gives ``f = k δ + c δ̇`` (eq. 4 of the
    module docstring).

    Parameters
    ----------
    k: normal stiffness [N/m], > 0.
    c: normal damping [N s/m], ≥ 0.
    diag_approx: the contact row's A [1/kg]: :func:`contact_diag_approx`.
    d: the constant impedance d_min = d_max, in (0, 1).
    width: solimp's width [m]; irrelevant when d_min = d_max, kept positive for MuJoCo.

    Returns
    -------
    solref: (2,) (−k (1 − d) A, −c (1 − d) A), the direct form.
    solimp: (5,) (d, d, width, 0.5, 2).
    """
    k = positive(k, "k")
    c = positive(c, "c", allow_zero=True)
    A = positive(diag_approx, "diag_approx")
    d = float(d)
    if not 0.0 < d < 1.0:
        raise ConfigError(f"d: expected an impedance in (0, 1), got {d}")
    width = positive(width, "width")
    scale = (1.0 - d) * A
    return np.array([-k * scale, -c * scale]), np.array([d, d, width, 0.5, 2.0])


def kelvin_voigt_from_solref(solref: Sequence[float], solimp: Sequence[float], diag_approx: float) -> tuple[float, float]:
    """The inverse of :func:`solref_solimp`: (k [N/m], c [N s/m]) of a direct-form solref with a
    constant impedance (solimp d_min = d_max). Raises ConfigError for the time-constant form
    or a varying impedance, for which no constant k exists."""
    S, D = float(solref[0]), float(solref[1])
    dmin, dmax = float(solimp[0]), float(solimp[1])
    if S > 0 or D > 0:
        raise ConfigError(f"solref: expected the direct form (−stiffness, −damping), got {list(solref)}")
    if dmin != dmax:
        raise ConfigError(f"solimp: expected d_min = d_max (a constant impedance), got {dmin} and {dmax}")
    scale = (1.0 - dmax) * positive(diag_approx, "diag_approx")
    return -S / scale, -D / scale


# -- the surfaces -------------------------------------------------------------------------
def _check_surface_law(surface: Any) -> None:
    """Validate (and normalise in place) the contact-law fields a MujocoPlane and a MujocoBox
    share: k > 0, c ≥ 0, μ > 0 or None, the stick damping c_t (default c), v_reg > 0 or
    None; with friction and no v_reg, c_t must be positive (with v_reg the plant sets
    c_t = μ f_n / v_reg each step)."""
    name = surface.name
    object.__setattr__(surface, "k", positive(surface.k, f"{name}.k"))
    object.__setattr__(surface, "c", positive(surface.c, f"{name}.c", allow_zero=True))
    if surface.mu is not None:
        object.__setattr__(surface, "mu", positive(surface.mu, f"{name}.mu"))
    c_t = surface.c if surface.stick_damping is None else positive(surface.stick_damping, f"{name}.stick_damping")
    object.__setattr__(surface, "stick_damping", c_t)
    if surface.v_reg is not None:
        object.__setattr__(surface, "v_reg", positive(surface.v_reg, f"{name}.v_reg"))
    if surface.mu is not None and surface.v_reg is None and not c_t > 0:
        raise ConfigError(f"{name}.stick_damping: expected a positive tangential damping [N s/m] with friction "
                          f"(MuJoCo's friction rows have no other reference), got {c_t}")


@dataclass(frozen=True)
class MujocoPlane:
    """A plane contact surface for MuJoCo, in the convention of :class:`PlaneContact`.

    name: label; the MuJoCo geom is named ``name``.
    normal: (3,) plane normal in W pointing INTO the environment (normalised).
    point: (3,) a point of the plane in W [m].
    k: normal stiffness [N/m]; c: normal damping [N s/m] (f_n = k δ + c δ̇).
    mu: Coulomb coefficient [1]; None for a frictionless contact (condim 1).
    stick_damping: c_t [N s/m], the tangential force per sliding speed inside the friction
        cone, F_t = c_t v_t while |F_t| < μ f_n (MuJoCo's stick is this viscous
        regularisation); default c. Needed with friction unless ``v_reg`` is given: c_t = 0 gives
        no friction at all.
    v_reg: the friction law's regularisation speed [m/s] (``Coulomb.v_reg``), below which the
        project's Coulomb force is the chord μ f_n |v_t|/v_reg: the plant then sets c_t =
        μ f_n/v_reg each step from the current normal force (:class:`MujocoPlant`). None: c_t
        fixed.
    motion: the plane's displacement s(t) along ``normal`` [m] (a :class:`~forcecontrol.profiles.Profile`,
        as :class:`PlaneContact`'s): the plane passes through ``point + s(t) normal``. None
        (default) for a plane at rest; a moving plane is a mocap body (:class:`MujocoModel`).
        A :class:`~forcecontrol.profiles.Hold` does not move: it becomes ``point + value
        normal`` and None.
    """

    name: str
    normal: Any
    point: Any
    k: float
    c: float = 0.0
    mu: float | None = None
    stick_damping: float | None = None
    motion: Any = None
    v_reg: float | None = None

    def __post_init__(self) -> None:
        object.__setattr__(self, "normal", unit_vector(self.normal, f"{self.name}.normal"))
        object.__setattr__(self, "point", as_vector(self.point, 3, f"{self.name}.point"))
        _check_surface_law(self)
        if self.motion is not None:
            from ..profiles import Hold, Profile

            if not isinstance(self.motion, Profile):
                raise ConfigError(f"{self.name}.motion: expected a Profile s(t) [m] or None, got "
                                  f"{type(self.motion).__name__}")
            if isinstance(self.motion, Hold):  # at rest, at its value: the plane through point + s n
                object.__setattr__(self, "point", self.point + float(self.motion.value) * self.normal)
                object.__setattr__(self, "motion", None)

    @classmethod
    def from_contact(cls, contact: "PlaneContact", stick_damping: float | None = None) -> "MujocoPlane":
        """From a :class:`PlaneContact` with a LinearSpring or KelvinVoigt law, at rest or
        moving (its ``motion`` s(t)), frictionless or with a pure Coulomb friction law
        (``Coulomb``, or ``CoulombViscous`` with b = 0): its μ; ``stick_damping`` c_t [N s/m]
        as in the class (default c). Any other law raises ConfigError naming it."""
        k, c, mu, v_reg = _normal_law_and_coulomb(contact)
        motion = contact.motion  # a Hold (at rest, at any value) is folded into the point (__post_init__)
        return cls(contact.name, contact.normal, contact.point, k, c, mu, stick_damping if mu is not None else None,
                   motion, v_reg)


@dataclass(frozen=True)
class MujocoBox:
    """A box contact surface for MuJoCo, in the convention of :class:`~forcecontrol.environments.BoxContact`:
    a box geom at rest paired with the tool sphere of radius ρ, whose sphere–box collision
    (the distance to the box less ρ outside it, the face of least penetration inside) is
    BoxContact's law with that ρ (tests/sim/test_mujoco_box.py); solref/solimp from eq. (4)
    with A read from the compiled model, friction as :class:`MujocoPlane`'s.

    name: label; the MuJoCo geom is named ``name``.
    center: (3,) the box's centre in W [m]. half_extents: (3,) its half lengths [m], > 0.
    R_WB: (3, 3) its orientation in W (default the identity).
    radius: ρ [m], the tool sphere's radius BoxContact's law assumes; it must be the model's
        ``tool_radius`` (:class:`MujocoModel` refuses another).
    k, c, mu, stick_damping, v_reg: as :class:`MujocoPlane`'s.
    """

    name: str
    center: Any
    half_extents: Any
    k: float
    c: float = 0.0
    R_WB: Any = None
    radius: float = DEFAULT_TOOL_RADIUS
    mu: float | None = None
    stick_damping: float | None = None
    v_reg: float | None = None

    def __post_init__(self) -> None:
        from ..spatial import check_rotation

        object.__setattr__(self, "center", as_vector(self.center, 3, f"{self.name}.center"))
        h = as_vector(self.half_extents, 3, f"{self.name}.half_extents")
        if not np.all(h > 0.0):
            raise ConfigError(f"{self.name}.half_extents: expected three positive half lengths [m], got {h.tolist()}")
        object.__setattr__(self, "half_extents", h)
        object.__setattr__(self, "R_WB", np.eye(3) if self.R_WB is None else check_rotation(self.R_WB, f"{self.name}.R_WB"))
        object.__setattr__(self, "radius", positive(self.radius, f"{self.name}.radius"))
        _check_surface_law(self)

    @property
    def motion(self) -> None:
        """None: a box is at rest."""
        return None

    def penetration(self, p: np.ndarray) -> float:
        """δ [m] of the sphere of radius ρ centred at p (3,) [m, W] into the box (positive
        inside): BoxContact's eq. 1 and 2."""
        from ..environments.box import box_depth_and_normal

        return box_depth_and_normal(p, self.center, self.R_WB, self.half_extents, self.radius)[0]

    @classmethod
    def from_contact(cls, contact: "BoxContact", stick_damping: float | None = None) -> "MujocoBox":
        """From a :class:`~forcecontrol.environments.BoxContact` with a sphere (radius ρ > 0),
        a LinearSpring or KelvinVoigt law, frictionless or with a pure Coulomb μ (as
        :meth:`MujocoPlane.from_contact`); ConfigError naming what it cannot express."""
        if not contact.radius > 0.0:
            raise ConfigError(f"{contact.name}.radius: MuJoCo's tool is a sphere; expected the BoxContact's radius "
                              f"ρ > 0 [m] (its law is then MuJoCo's sphere-box contact), got {contact.radius}")
        k, c, mu, v_reg = _normal_law_and_coulomb(contact)
        return cls(contact.name, contact.center, contact.half_extents, k, c, contact.R_WB, contact.radius, mu,
                   stick_damping if mu is not None else None, v_reg)


def _normal_law_and_coulomb(contact: Any) -> tuple[float, float, float | None, float | None]:
    """(k [N/m], c [N s/m], μ or None, v_reg [m/s] or None) of a contact's LinearSpring or
    KelvinVoigt law and pure Coulomb friction (``Coulomb``, or ``CoulombViscous`` with b = 0);
    ConfigError naming any other law."""
    from ..environments.friction import Coulomb, CoulombViscous
    from ..environments.normal_laws import KelvinVoigt, LinearSpring

    law = contact.law
    if isinstance(law, KelvinVoigt):
        k, c = law.k, law.d
    elif isinstance(law, LinearSpring):
        k, c = law.k, 0.0
    else:
        raise ConfigError(f"{contact.name}.law: MuJoCo expresses LinearSpring or KelvinVoigt, got {type(law).__name__}")
    fr = contact.friction
    mu = None
    if fr is not None:
        if not (type(fr) is Coulomb or (type(fr) is CoulombViscous and fr.b == 0.0)):
            raise ConfigError(f"{contact.name}.friction: MuJoCo expresses a pure Coulomb μ only (Coulomb, or "
                              f"CoulombViscous with b = 0), got {fr!r}")
        mu = fr.mu if fr.mu > 0.0 else None
    v_reg = float(fr.v_reg) if mu is not None and fr is not None else None
    return float(k), float(c), mu, v_reg


def _add_box(spec: Any, mj: Any, box: "MujocoBox", sphere: str, impedance: float, tool_radius: float) -> None:
    """A box geom for ``box`` in the world body and its contact pair with the geom ``sphere``
    (solref/solimp placeholders, set by :meth:`MujocoModel.set_plane_law`)."""
    if not isinstance(box, MujocoBox):
        raise ConfigError(f"boxes: expected MujocoBox items, got {type(box).__name__}")
    if box.radius != tool_radius:
        raise ConfigError(f"{box.name}.radius: expected the tool sphere's radius {tool_radius} m (the law it "
                          f"expresses is that sphere's), got {box.radius}")
    quat = np.empty(4)
    mj.mju_mat2Quat(quat, np.asarray(box.R_WB, dtype=float).reshape(-1))
    spec.worldbody.add_geom(name=box.name, type=mj.mjtGeom.mjGEOM_BOX, size=np.asarray(box.half_extents, dtype=float),
                            pos=np.asarray(box.center, dtype=float), quat=quat, contype=0, conaffinity=0)
    spec.add_pair(name=box.name, geomname1=sphere, geomname2=box.name, condim=1 if box.mu is None else 3,
                  friction=[box.mu or 0.0, box.mu or 0.0, 0.0, 0.0, 0.0],
                  solref=[-1.0, -1.0], solimp=[impedance, impedance, 1e-3, 0.5, 2.0])


def _quat_z_to(axis: np.ndarray) -> np.ndarray:
    """(4,) the scalar-first unit quaternion of the shortest rotation taking +z to ``axis``."""
    z = np.array([0.0, 0.0, 1.0])
    v, cos = np.cross(z, axis), float(z @ axis)
    if np.linalg.norm(v) < 1e-12:
        return np.array([1.0, 0.0, 0.0, 0.0]) if cos > 0 else np.array([0.0, 1.0, 0.0, 0.0])
    q = np.r_[1.0 + cos, v]
    return q / np.linalg.norm(q)


def _zero(value: Any) -> Any:
    """0 in the shape of a spec attribute (joint damping is a (3,) array in MuJoCo 4)."""
    return 0.0 if np.ndim(value) == 0 else np.zeros(np.size(value))


# -- the model ------------------------------------------------------------------------------
class MujocoModel:
    """A robot from its URDF and plane surfaces, compiled into a MuJoCo model.

    The joints of MuJoCo and of ``robot`` are the same, in the same order; dynamics match
    Pinocchio's (M and the bias forces to ~1e-12, tests) when the robot's URDF is the only
    source: armature and gravity are copied from ``robot``; joint limits, joint viscous
    damping and joint Coulomb friction (``frictionloss``) are off unless asked.

    The tool frame (any Pinocchio frame, e.g. a fixed URDF link MuJoCo fuses into its
    parent) is placed on the MuJoCo body of its parent JOINT with the frame's placement in
    that joint's frame, so it is right whether or not MuJoCo fuses fixed links: a site named
    ``tool_frame`` and a sphere geom ``f"{tool_frame}_sphere"`` of radius ``tool_radius``
    (massless, colliding only through the explicit contact pairs) are put there.

    Parameters
    ----------
    robot: the PinocchioRobot whose URDF is loaded.
    tool_frame: the frame that touches the surfaces.
    planes: the contact surfaces, each paired with the tool sphere.
    impedance: the constant solimp d of every contact, in (0, 1).
    tool_radius: the sphere's radius [m].
    timestep: MuJoCo's step [s].
    integrator: "euler", "implicitfast", "implicit" or "rk4".
    joint_limits, joint_damping, joint_friction: keep the URDF's limits, the robot's viscous
        joint damping [N m s/rad] and its Coulomb joint friction [N m] (MuJoCo frictionloss).
    ft_mount: a wrist force/torque sensor between this link and the one link fixed beyond it
        (the tool's root): MuJoCo's fixed links are then not fused, and the tool frame must
        lie on the tool (the sensor feels only its contacts). None: no sensor.
    ft_frame: the sensor frame S, on the tool (default ``tool_frame``).
    plane_frames: plane name → the robot frame that touches it (default every plane
        ``tool_frame``): each frame gets its own site and sphere, placed as the tool frame's,
        and each plane is paired with its frame's sphere (contacts on several links; the
        mapping of each contact reads A of its own pair); boxes are named here too.
    boxes: box surfaces (:class:`MujocoBox`, at rest), each a box geom paired with its
        frame's sphere like a plane (the methods that take a plane's name take a box's:
        its law, A, m_R, contact wrench, penetration); their ``radius`` must be
        ``tool_radius``.
    site_frames: more robot frames that get a site (and an idle sphere) placed as the tool
        frame's: where a wrench computed outside MuJoCo acts (:mod:`~forcecontrol.sim.mujoco_elastic`).
    extend: called with the MjSpec before it is compiled, the sites placed, to add elements
        (:mod:`~forcecontrol.sim.mujoco_constraint`'s tendons and equalities).

    Attributes
    ----------
    model, data: the MjModel and an MjData. spec: the MjSpec it was compiled from.
    site_id, geom_id, body_id: the tool site, sphere and the body carrying them.
    pair_ids: plane name → MuJoCo contact-pair id. plane_geom_ids: plane name → its geom id.
    mocap_ids: moving plane name → its mocap index. time: the time [s] the moving planes are at.
    """

    def __init__(
        self,
        robot: "PinocchioRobot",
        tool_frame: str = "ee",
        planes: Sequence[MujocoPlane] = (),
        *,
        impedance: float = DEFAULT_IMPEDANCE,
        tool_radius: float = DEFAULT_TOOL_RADIUS,
        timestep: float = 1e-3,
        integrator: str = "euler",
        joint_limits: bool = False,
        joint_damping: bool = False,
        joint_friction: bool = False,
        impratio: float | None = None,
        ft_mount: str | None = None,
        ft_frame: str | None = None,
        plane_frames: "dict[str, str] | None" = None,
        boxes: Sequence[MujocoBox] = (),
        site_frames: Sequence[str] = (),
        extend: "Callable[[Any], None] | None" = None,
    ) -> None:
        mujoco = _import_mujoco()
        self._mj = mujoco
        urdf = robot._init_args["urdf"]  # the description PinocchioRobot was built from
        text = str(urdf)
        spec = mujoco.MjSpec.from_string(text) if text.lstrip().startswith("<") else mujoco.MjSpec.from_file(text)
        # a URDF turns discardvisual on, which drops geoms with contype = conaffinity = 0 unless
        # a pair names them: the tool sphere must stay
        spec.compiler.discardvisual = False
        pmodel = robot.model
        self.robot = robot
        self.tool_frame = tool_frame
        self.impedance = float(impedance)
        if not 0.0 < self.impedance < 1.0:
            raise ConfigError(f"impedance: expected a value in (0, 1), got {impedance}")
        self.tool_radius = positive(tool_radius, "tool_radius")
        self.joint_names = tuple(pmodel.names[i] for i in range(1, pmodel.njoints))
        armature = dict(zip(self.joint_names, np.array(pmodel.armature, dtype=float)))
        for j in spec.joints:
            if j.name in armature:  # in the spec, so that body_invweight0 includes it
                j.armature = float(armature[j.name])
            if not joint_limits:
                j.limited = mujoco.mjtLimited.mjLIMITED_FALSE
            j.damping = _zero(j.damping)
            j.frictionloss = 0.0
        self.ft_mount = ft_mount
        self.ft_frame: str | None = None if ft_mount is None else (tool_frame if ft_frame is None else ft_frame)
        self.ft_root = None  # the tool's root body beyond ft_mount
        if ft_mount is not None:
            # the sensor's cut is a body of its own: the tool beyond the mount stays unfused
            spec.compiler.fusestatic = False
            tool_root = self._add_ft_sensor(spec, ft_mount, tool_frame if ft_frame is None else ft_frame)
            self.ft_root = tool_root
            body, _, _ = self._frame_on_its_link(spec, tool_frame)
            b = body
            while b is not None and b.name != tool_root and b.name != "world":
                b = b.parent
            if b is None or b.name != tool_root:
                raise ConfigError(f"tool_frame: expected a frame on the tool beyond ft_mount {ft_mount!r} (the "
                                  f"sensor feels only the contacts there), got {tool_frame!r}")
        self.planes = tuple(planes)
        self.boxes = tuple(boxes)  # paired like planes: pair_ids, plane_frames and the laws hold both
        self.plane_frames = {p.name: tool_frame for p in self.surfaces}
        if plane_frames is not None:
            for name, f in plane_frames.items():
                if name not in self.plane_frames:
                    raise ConfigError(f"plane_frames: {name!r} is not a plane; have {sorted(self.plane_frames)}")
                self.plane_frames[name] = f
        #: the frames that touch the surfaces (the tool frame first), each a site and a sphere
        self.contact_frames = tuple(dict.fromkeys([tool_frame, *self.plane_frames.values(), *site_frames]))
        for f in self.contact_frames:
            body, pos, quat = (self._frame_on_its_link(spec, f) if ft_mount is not None
                               else self._frame_on_its_joint_body(spec, f))
            body.add_site(name=f, pos=pos, quat=quat)
            body.add_geom(name=f"{f}_sphere", type=mujoco.mjtGeom.mjGEOM_SPHERE, size=[self.tool_radius, 0, 0],
                          pos=pos, quat=quat, contype=0, conaffinity=0, mass=0.0)
        names = [p.name for p in self.surfaces]
        if len(set(names)) != len(names):
            raise ConfigError(f"planes: expected distinct names, got {names}")
        for p in self.planes:
            if not isinstance(p, MujocoPlane):
                raise ConfigError(f"planes: expected MujocoPlane items, got {type(p).__name__}")
            # MuJoCo's plane normal (+z of the geom) points out of the environment: −n; the
            # plane lies ρ deeper so the sphere's penetration equals its centre's (module doc)
            pose = dict(pos=p.point + self.tool_radius * p.normal, quat=_quat_z_to(-p.normal))
            if p.motion is None:
                spec.worldbody.add_geom(name=p.name, type=mujoco.mjtGeom.mjGEOM_PLANE, size=[0, 0, 1],
                                        contype=0, conaffinity=0, **pose)
            else:  # a mocap body carries it; set_time moves it
                surface = spec.worldbody.add_body(name=f"{p.name}_surface", mocap=True, **pose)
                surface.add_geom(name=p.name, type=mujoco.mjtGeom.mjGEOM_PLANE, size=[0, 0, 1],
                                 contype=0, conaffinity=0)
            condim = 1 if p.mu is None else 3
            spec.add_pair(name=p.name, geomname1=f"{self.plane_frames[p.name]}_sphere", geomname2=p.name, condim=condim,
                          friction=[p.mu or 0.0, p.mu or 0.0, 0.0, 0.0, 0.0],
                          solref=[-1.0, -1.0], solimp=[self.impedance, self.impedance, 1e-3, 0.5, 2.0])
        for b in self.boxes:
            _add_box(spec, mujoco, b, f"{self.plane_frames[b.name]}_sphere", self.impedance, self.tool_radius)
        spec.option.timestep = positive(timestep, "timestep")
        integrators = {"euler": mujoco.mjtIntegrator.mjINT_EULER, "implicitfast": mujoco.mjtIntegrator.mjINT_IMPLICITFAST,
                       "implicit": mujoco.mjtIntegrator.mjINT_IMPLICIT, "rk4": mujoco.mjtIntegrator.mjINT_RK4}
        if integrator not in integrators:
            raise ConfigError(f"integrator: expected one of {sorted(integrators)}, got {integrator!r}")
        spec.option.integrator = integrators[integrator]
        spec.option.cone = mujoco.mjtCone.mjCONE_ELLIPTIC
        if impratio is None:
            impratio = FRICTION_IMPRATIO if any(p.mu is not None for p in self.surfaces) else 1.0
        spec.option.impratio = positive(impratio, "impratio")
        spec.option.gravity = robot.gravity
        if extend is not None:  # more elements built by the caller (mujoco_constraint), sites in place
            extend(spec)
        self.spec = spec
        model = spec.compile()
        self.model = model
        if model.nv != robot.nq or model.nq != robot.nq:
            raise ConfigError(f"robot: MuJoCo loaded nq = {model.nq}, nv = {model.nv}; Pinocchio has {robot.nq}")
        mj_names = tuple(model.joint(i).name for i in range(model.njnt))
        if mj_names != self.joint_names:
            raise ConfigError(f"robot: MuJoCo's joints {mj_names} differ from Pinocchio's {self.joint_names}")
        if joint_damping:
            model.dof_damping[:] = robot.joint_damping
        if joint_friction:
            model.dof_frictionloss[:] = robot.joint_coulomb_friction
        self.site_id = mujoco.mj_name2id(model, mujoco.mjtObj.mjOBJ_SITE, tool_frame)
        self.geom_id = mujoco.mj_name2id(model, mujoco.mjtObj.mjOBJ_GEOM, f"{tool_frame}_sphere")
        self.body_id = int(model.geom_bodyid[self.geom_id])
        self._frame_ids = {f: (mujoco.mj_name2id(model, mujoco.mjtObj.mjOBJ_SITE, f),
                               mujoco.mj_name2id(model, mujoco.mjtObj.mjOBJ_GEOM, f"{f}_sphere"))
                           for f in self.contact_frames}
        self.pair_ids = {p.name: mujoco.mj_name2id(model, mujoco.mjtObj.mjOBJ_PAIR, p.name) for p in self.surfaces}
        self.plane_geom_ids = {p.name: mujoco.mj_name2id(model, mujoco.mjtObj.mjOBJ_GEOM, p.name) for p in self.surfaces}
        self.mocap_ids = {p.name: int(model.body_mocapid[mujoco.mj_name2id(model, mujoco.mjtObj.mjOBJ_BODY,
                                                                            f"{p.name}_surface")])
                          for p in self.planes if p.motion is not None}
        self.time = 0.0
        self.data = mujoco.MjData(model)
        for surface in self.surfaces:
            self.set_plane_law(surface.name, surface.k, surface.c, surface.stick_damping)
        self._check_dynamics()

    @property
    def surfaces(self) -> "tuple[MujocoPlane | MujocoBox, ...]":
        """The planes, then the boxes: every surface paired with a sphere."""
        return (*self.planes, *self.boxes)

    def _frame_on_its_joint_body(self, spec: Any, frame_name: str) -> tuple[Any, np.ndarray, np.ndarray]:
        """(the MjSpec body of the link that is the child of ``frame_name``'s parent joint
        (which MuJoCo's fusing of fixed links never removes), the frame's position and
        quaternion in that joint's frame, Pinocchio's placement)."""
        pmodel = self.robot.model
        frame = pmodel.frames[self.robot.frame_id(frame_name)]  # an unknown frame: ConfigError listing them
        child = [f for f in pmodel.frames if f.parentJoint == frame.parentJoint and f.type == _pin_body_type()
                 and pmodel.frames[f.parentFrame].type == _pin_joint_type()]
        if not child:
            raise ConfigError(f"tool_frame: no link found for the parent joint of {frame_name!r}")
        quat = np.empty(4)
        self._mj.mju_mat2Quat(quat, np.array(frame.placement.rotation).reshape(-1))
        return spec.body(child[0].name), np.array(frame.placement.translation), quat

    # -- the wrist force/torque sensor ----------------------------------------------------
    def _frame_on_its_link(self, spec: Any, frame_name: str) -> tuple[Any, np.ndarray, np.ndarray]:
        """(the MjSpec body of the URDF link carrying Pinocchio frame ``frame_name``, the
        frame's position and quaternion in that link's frame). Pinocchio places every frame
        in its parent joint's frame: the pose in the link is placement_link⁻¹ placement_frame."""
        pmodel = self.robot.model
        if frame_name not in [f.name for f in pmodel.frames]:
            raise ConfigError(f"frame: expected a frame of robot {self.robot.name!r}, got {frame_name!r}")
        frame = pmodel.frames[self.robot.frame_id(frame_name)]
        link = frame
        while link.type != _pin_body_type():
            link = pmodel.frames[link.parentFrame]
        rel = link.placement.actInv(frame.placement)
        quat = np.empty(4)
        self._mj.mju_mat2Quat(quat, np.array(rel.rotation).reshape(-1))
        return spec.body(link.name), np.array(rel.translation), quat

    def _add_ft_sensor(self, spec: Any, mount: str, frame: str) -> str:
        """A site ``ft_sensor`` at the sensor frame S on the tool's root body (the one link
        fixed beyond ``mount``) and MuJoCo ``force`` and ``torque`` sensors on it; returns the
        root body's name. S must lie on the tool (the rigid body beyond the mount)."""
        mj = self._mj
        mount_body = spec.body(mount)
        if mount_body is None:
            raise ConfigError(f"ft_mount: expected a link of robot {self.robot.name!r}, got {mount!r}")
        children = list(mount_body.bodies)
        if len(children) != 1 or list(children[0].joints):
            raise ConfigError(f"ft_mount: expected one link fixed beyond {mount!r} (the tool), got "
                              f"{[c.name for c in children]}")
        root = children[0]
        if frame not in [f.name for f in self.robot.model.frames]:
            raise ConfigError(f"ft_frame: expected a frame of robot {self.robot.name!r}, got {frame!r}")
        # S's pose in the root body's frame: both lie on one rigid tool (same parent joint)
        pin = self.robot.model
        if pin.frames[self.robot.frame_id(frame)].parentJoint != pin.frames[self.robot.frame_id(root.name)].parentJoint:
            raise ConfigError(f"ft_frame: expected a frame on the tool beyond {mount!r}, got {frame!r}")
        root_pl = pin.frames[self.robot.frame_id(root.name)].placement
        rel = root_pl.actInv(pin.frames[self.robot.frame_id(frame)].placement)
        quat = np.empty(4)
        mj.mju_mat2Quat(quat, np.array(rel.rotation).reshape(-1))
        root.add_site(name="ft_sensor", pos=np.array(rel.translation), quat=quat)
        spec.add_sensor(name="ft_force", type=mj.mjtSensor.mjSENS_FORCE, objtype=mj.mjtObj.mjOBJ_SITE,
                        objname="ft_sensor")
        spec.add_sensor(name="ft_torque", type=mj.mjtSensor.mjSENS_TORQUE, objtype=mj.mjtObj.mjOBJ_SITE,
                        objname="ft_sensor")
        return str(root.name)

    def ft_reading(self) -> np.ndarray:
        """(6,) r_S = [f; μ] the wrist sensor reads, in the project's convention
        (:mod:`forcecontrol.sim.sensors`): the wrench that the tool beyond ``ft_mount`` (its
        weight, its inertial load and the contacts on it) exerts on the sensor, in the sensor
        frame S, the moment about S's origin [N, N m]; from MuJoCo's ``force`` and ``torque``
        site sensors at the last mj_forward / mj_step, which report the opposite (the
        interaction wrench on the tool's side of the cut): r_S = −(MuJoCo's reading)."""
        if self.ft_mount is None:
            raise ConfigError("ft_mount: this model has no force/torque sensor (build it with ft_mount=)")
        m, d = self.model, self.data
        out = np.empty(6)
        for i, name in enumerate(("ft_force", "ft_torque")):
            sid = self._mj.mj_name2id(m, self._mj.mjtObj.mjOBJ_SENSOR, name)
            adr = int(m.sensor_adr[sid])
            out[3 * i:3 * i + 3] = -np.array(d.sensordata[adr:adr + 3])
        return out

    def ft_felt_planes(self) -> tuple[str, ...]:
        """The planes whose contacts the wrist sensor feels: those paired with a sphere on the
        tool (the subtree of the body beyond ``ft_mount``); empty without a sensor."""
        if self.ft_root is None:
            return ()
        m, mj = self.model, self._mj
        root = mj.mj_name2id(m, mj.mjtObj.mjOBJ_BODY, self.ft_root)
        felt = []
        for p in self.surfaces:
            b = int(m.geom_bodyid[self._frame_ids[self.plane_frames[p.name]][1]])
            while b not in (0, root):
                b = int(m.body_parentid[b])
            if b == root:
                felt.append(p.name)
        return tuple(felt)

    def ft_pose(self) -> tuple[np.ndarray, np.ndarray]:
        """(p_WS (3,) [m], R_WS (3, 3)) of the sensor frame S at the current state."""
        sid = self._mj.mj_name2id(self.model, self._mj.mjtObj.mjOBJ_SITE, "ft_sensor")
        return np.array(self.data.site_xpos[sid]), np.array(self.data.site_xmat[sid]).reshape(3, 3)

    def _check_dynamics(self) -> None:
        """Refuse a model whose M or h (less the joint damping left out) differ from the
        robot's at its home pose (a robot whose
        inertias were changed after loading, e.g. ``scaled_inertia``, has a URDF that no longer
        describes it)."""
        r = self.robot
        q, qd = r.q_home, np.linspace(0.3, -0.3, r.nq)
        self.set_state(q, qd)
        s = r.state(q, qd)
        h = s.tau_bias - (r.joint_damping - self.model.dof_damping) * qd  # the joint damping MuJoCo was given
        for name, mj, pin_value in (("M", self.mass_matrix(), s.M), ("tau_bias", self.bias(), h)):
            err = float(np.abs(mj - pin_value).max())
            if not err <= 1e-9 * max(1.0, float(np.abs(pin_value).max())):
                raise ModelError(
                    f"robot: MuJoCo's {name} at q_home differs from Pinocchio's by {err:.3g} (a robot changed "
                    f"after loading its URDF, e.g. scaled_inertia, cannot be loaded from the URDF)"
                )
        self.data = self._mj.MjData(self.model)
        self.set_time(0.0)

    # -- moving planes -------------------------------------------------------------------
    def surface_shift(self, plane: str, t: float) -> float:
        """s_M(t) [m]: where the MuJoCo plane of ``plane`` lies along its normal at t,

            s_M = s(t) + (c/k) ṡ(t),                                               (5)

        for the plane s(t) (``MujocoPlane.motion``; 0 at rest). A mocap body has no degree of
        freedom, so MuJoCo's contact velocity is the robot's alone, ṙ = −nᵀṗ: its law gives
        f = k δ_M + c nᵀṗ with δ_M = nᵀ(p − point) − s_M. With (5), k δ_M + c nᵀṗ =
        k (nᵀ(p − point) − s) + c (nᵀṗ − ṡ) = k δ + c δ̇: the project's law with the plane's
        velocity in δ̇, exactly, wherever the contact is active (MuJoCo switches it on at
        δ_M > 0, i.e. at δ > (c/k) ṡ instead of δ > 0: a band of (c/k)|ṡ|, 3 µm at
        c/k = 3 ms and 1 mm/s). The added mass m_R acts on the robot's normal acceleration
        nᵀ J q̈, not on the plane's (module docstring)."""
        p = next((pl for pl in self.planes if pl.name == plane), None)
        if p is None:
            raise ConfigError(f"plane: expected one of {sorted(self.pair_ids)}, got {plane!r}")
        if p.motion is None:
            return 0.0
        s, sd, _ = p.motion(float(t))
        return float(s) + p.c / p.k * float(sd)

    def set_time(self, t: float) -> None:
        """Put each moving plane's mocap body at time t [s] (eq. 5 of :meth:`surface_shift`),
        for the coming mj_forward or mj_step; it stays there during a step."""
        self.time = float(t)
        for p in self.planes:
            if p.motion is not None:
                self.data.mocap_pos[self.mocap_ids[p.name]] = (p.point + self.tool_radius * p.normal
                                                               + self.surface_shift(p.name, t) * p.normal)

    def added_mass(self, plane: str) -> float:
        """m_R = d/((1 − d) A) [kg]: the mass MuJoCo's soft contact adds to the tool's apparent
        mass along the normal of ``plane`` (module docstring)."""
        return self.impedance / ((1.0 - self.impedance) * self.contact_diag_approx(plane))

    # -- contact parameters -----------------------------------------------------------
    def contact_diag_approx(self, plane: str) -> float:
        """A [1/kg] of the normal row of the tool–``plane`` contact: MuJoCo's
        ``body_invweight0`` (translation) of the two bodies, a constant of the model (computed
        at qpos0), read from it."""
        pid = self._pair(plane)
        m = self.model
        b1, b2 = m.geom_bodyid[m.pair_geom1[pid]], m.geom_bodyid[m.pair_geom2[pid]]
        return float(m.body_invweight0[b1, 0] + m.body_invweight0[b2, 0])

    def set_plane_law(self, plane: str, k: float, c: float, stick_damping: float | None = None) -> None:
        """Give the tool–``plane`` contact the normal law f = k δ + c δ̇ (k [N/m], c [N s/m]),
        through eq. (4), and the tangential slope c_t [N s/m] inside the cone (default c).

        The friction rows of an elliptic cone have R_t = R/impratio and B_t = D_t/d from
        solreffriction (MuJoCo 4.1, efc_R and efc_KBIP), no position term, so inside the cone
        F_t = B_t v_t/R_t = D_t impratio v_t/((1 − d) A): D_t = c_t (1 − d) A / impratio."""
        pid = self._pair(plane)
        A = self.contact_diag_approx(plane)
        solref, solimp = solref_solimp(k, c, A, d=self.impedance)
        self.model.pair_solref[pid] = solref
        self.model.pair_solimp[pid] = solimp
        c_t = c if stick_damping is None else positive(stick_damping, "stick_damping", allow_zero=True)
        if c_t > 0:
            self.model.pair_solreffriction[pid] = [solref[0], -c_t * (1.0 - self.impedance) * A / self.model.opt.impratio]

    def set_stick_damping(self, plane: str, stick_damping: float) -> None:
        """The tangential slope c_t [N s/m] inside the friction cone of the tool–``plane``
        contact (:meth:`set_plane_law`'s solreffriction), the normal law unchanged; c_t = 0
        gives no friction."""
        pid = self._pair(plane)
        c_t = positive(stick_damping, "stick_damping", allow_zero=True)
        A = self.contact_diag_approx(plane)
        self.model.pair_solreffriction[pid, 1] = -c_t * (1.0 - self.impedance) * A / self.model.opt.impratio

    def plane_law(self, plane: str) -> tuple[float, float]:
        """(k [N/m], c [N s/m]) that the contact's current solref/solimp express."""
        pid = self._pair(plane)
        return kelvin_voigt_from_solref(self.model.pair_solref[pid], self.model.pair_solimp[pid],
                                        self.contact_diag_approx(plane))

    def _pair(self, plane: str) -> int:
        if plane not in self.pair_ids:
            raise ConfigError(f"plane: expected one of {sorted(self.pair_ids)}, got {plane!r}")
        return self.pair_ids[plane]

    # -- state and dynamics -------------------------------------------------------------
    def set_state(self, q: np.ndarray, qd: np.ndarray) -> None:
        """Set q [rad] and q̇ [rad/s] (Pinocchio's joint order) and run mj_forward."""
        q = as_vector(q, self.robot.nq, "q")
        qd = as_vector(qd, self.robot.nq, "qd")
        self.data.qpos[:] = q
        self.data.qvel[:] = qd
        self._mj.mj_forward(self.model, self.data)

    def mass_matrix(self) -> np.ndarray:
        """(n, n) M(q) [kg m²] at the current state (armature included)."""
        M = np.zeros((self.model.nv, self.model.nv))
        try:  # MuJoCo >= 4: mj_fullM(m, d, dst)
            self._mj.mj_fullM(self.model, self.data, M)
        except TypeError:  # MuJoCo 3: mj_fullM(m, dst, qM)
            self._mj.mj_fullM(self.model, M, self.data.qM)
        return M

    def bias(self) -> np.ndarray:
        """(n,) h = C(q, q̇) q̇ + g(q) + F q̇ [N m]: MuJoCo's qfrc_bias minus its passive joint
        damping force, the same as PinocchioRobot's ``state(q, q̇).tau_bias``."""
        return np.array(self.data.qfrc_bias) - np.array(self.data.qfrc_damper)

    def tool_pose(self) -> tuple[np.ndarray, np.ndarray]:
        """(p_WE (3,) [m], R_WE (3, 3)) of the tool site at the current state."""
        return np.array(self.data.site_xpos[self.site_id]), np.array(self.data.site_xmat[self.site_id]).reshape(3, 3)

    # -- contact wrench ------------------------------------------------------------------
    def contact_wrench(self, plane: str | None = None) -> np.ndarray:
        """(6,) h = [f; μ]: the wrench the robot exerts on the environment through the tool
        sphere's contacts, in W, the moment about the tool frame origin [N, N m]; with
        ``plane``, through that plane's contact only, at the sphere of its frame
        (``plane_frames``), the moment about that frame's origin.

        From ``mj_contactForce`` of each active contact involving the tool sphere: the force
        in the contact frame (rows of ``contact.frame``, the first the normal, which points
        from geom1 to geom2), rotated to W, and signed so that it acts on the other geom;
        its moment arm is contact.pos − p_WE. The constraint forces are those of the last
        mj_forward / mj_step / mj_inverse. A site force/torque sensor would measure the
        wrench transmitted through the body, inertial and gravity loads of the tool
        included: that is the F/T pipeline's input, not the contact's truth."""
        mj, m, d = self._mj, self.model, self.data
        other = None
        site_id, geom_id = self.site_id, self.geom_id
        if plane is not None:
            self._pair(plane)  # a known plane, or ConfigError
            other = self.plane_geom_ids[plane]
            site_id, geom_id = self._frame_ids[self.plane_frames[plane]]
        p_E = d.site_xpos[site_id]
        h = np.zeros(6)
        c6 = np.zeros(6)
        for i in range(d.ncon):
            con = d.contact[i]
            if con.efc_address < 0:
                continue
            if con.geom1 == geom_id:
                sign = 1.0  # MuJoCo's force acts on geom2 along the normal (geom1 → geom2)
                partner = con.geom2
            elif con.geom2 == geom_id:
                sign = -1.0
                partner = con.geom1
            else:
                continue
            if other is not None and partner != other:
                continue
            mj.mj_contactForce(m, d, i, c6)
            frame = np.array(con.frame).reshape(3, 3)
            f_W = sign * frame.T @ c6[:3]
            t_W = sign * frame.T @ c6[3:]
            h[:3] += f_W
            h[3:] += t_W + np.cross(np.array(con.pos) - p_E, f_W)
        return h

    def penetration(self, plane: str) -> float:
        """δ [m] of the origin of ``plane``'s frame into it (positive inside), from MuJoCo's pose,
        at the model's time (:meth:`set_time`): δ = nᵀ(p − point) − s(t)."""
        self._pair(plane)
        box = next((b for b in self.boxes if b.name == plane), None)
        if box is not None:  # the sphere's penetration into the box (BoxContact's δ)
            return box.penetration(np.array(self.data.site_xpos[self._frame_ids[self.plane_frames[plane]][0]]))
        p = next(pl for pl in self.planes if pl.name == plane)
        s = 0.0 if p.motion is None else float(p.motion(self.time)[0])
        return float(p.normal @ (np.array(self.data.site_xpos[self._frame_ids[self.plane_frames[plane]][0]])
                                 - p.point)) - s


def _pin_body_type() -> Any:
    import pinocchio as pin

    return pin.FrameType.BODY


def _pin_joint_type() -> Any:
    import pinocchio as pin

    return pin.FrameType.JOINT


__all__ = [
    "DEFAULT_IMPEDANCE",
    "DEFAULT_TOOL_RADIUS",
    "FRICTION_IMPRATIO",
    "MujocoBox",
    "MujocoModel",
    "MujocoPlane",
    "kelvin_voigt_from_solref",
    "solref_solimp",
]
