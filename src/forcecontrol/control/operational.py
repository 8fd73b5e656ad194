"""Operational-space machinery for several contacts on several links (Park & Khatib 2005, §II).

Per link l with r contacts, at the link's control point (a named frame of the robot):

    ϑ_c.p.^l = T_t^l β_t^l                  (1)  free-motion twists, T_t^l is 6 × (6 − r)
    f_c.p.^l = N_c^l f_c^l                  (2)  contact wrench at the control point, N_c^l is 6 × r
    N_c^lᵀ T_t^l = 0                             the two spaces are reciprocal (no power)

The operational coordinates are the displacements along the contact normals; their
velocity ϑ_c^l = J_c^l q̇ with

    J_c^l = N_c^lᵀ J^l                      (3)  J^l the (6, n) Jacobian of the control point
    J_c   = [J_c^1; J_c^2; …]               (4)  stacked over the links in contact

With the joint-space dynamics ``A q̈ + b + g + J_cᵀ f_c = Γ`` (5) (A the inertia, b the
Coriolis, centrifugal and joint-friction torques, g gravity, f_c the forces the robot
exerts along the normals), the contact-space quantities are

    Λ_c⁻¹ = J_c A⁻¹ J_cᵀ                    (8)
    J̄_cᵀ  = Λ_c J_c A⁻¹                     (9)   (J̄_c: dynamically consistent inverse, J_c J̄_c = I)
    N_0ᵀ  = I − J_cᵀ J̄_cᵀ                   (10)  (null-space projector, N_0ᵀ J_cᵀ = 0)
    μ_c   = J̄_cᵀ b − Λ_c J̇_c q̇               (11)
    p_c   = J̄_cᵀ g                          (12)

and ``Λ_c ϑ̇_c + μ_c + p_c + f_c = F_c`` (7) for ``Γ = J_cᵀ F_c + N_0ᵀ Γ_0`` (6). The paper's
eq. 11 writes J̇ q̇; it is the drift of the stacked contact coordinates, ``J̇_c q̇``, which for
normals fixed in a moving link frame also carries the rotation of the normals (see
:func:`contact_jacobian`).

Every solve with A and with Λ_c⁻¹ is a Cholesky factorisation; no matrix is inverted
explicitly. A stack whose rows are (nearly) dependent at the current configuration raises
:class:`DependentContactsError` naming the first contact that depends on the ones before it.

Frames: everything is expressed in the world frame W, at each control point's origin;
wrench and twist columns are ordered linear first, ``[f; μ]`` and ``[ṗ; ω]``.
"""

from __future__ import annotations

import functools
from dataclasses import dataclass, field
from typing import TYPE_CHECKING, NamedTuple, Sequence

import numpy as np
from scipy.linalg import lapack, null_space

from .._linalg import SingularMatrixError
from ..errors import ConfigError, ShapeError
from ..robots.state import RobotState
from ..spatial.skew import cross

#: tolerance of the reciprocity check N_cᵀ T_t = 0 (columns normalised)
ORTHOGONALITY_TOL = 1e-9
#: smallest admissible sin² of the angle (in the A⁻¹ metric) between a contact row of J_c and
#: the span of the rows before it; below it the stack is declared dependent
DEPENDENCE_TOL = 1e-10

_FRAMES_OF_NORMALS = ("world", "frame")


class DependentContactsError(ConfigError, SingularMatrixError):
    """The stacked contact Jacobian J_c has dependent rows at this configuration: Λ_c⁻¹ is
    singular. A :class:`~forcecontrol.errors.ConfigError` (the contact set is ill-posed); a
    controller's ``step`` reports it as a ``ControllerError`` with the time."""


def point_contact_column(normal: Sequence[float] | np.ndarray, offset: Sequence[float] = (0.0, 0.0, 0.0)) -> np.ndarray:
    """(6,) column of N_c for a point contact away from the control point.

    A force of unit magnitude along the unit normal n [-], acting at the point r [m] from the
    control point (both in the same frame), is the wrench ``[n; r × n]`` at the control point;
    the contact point's velocity along n is ``[n; r × n]ᵀ [ṗ; ω]``.
    """
    n = np.asarray(normal, dtype=float)
    r = np.asarray(offset, dtype=float)
    if n.shape != (3,) or r.shape != (3,):
        raise ShapeError(f"normal, offset: expected two (3,) vectors, got shapes {n.shape} and {r.shape}")
    norm = np.linalg.norm(n)
    if not np.isfinite(norm) or norm < 1e-12 or not np.all(np.isfinite(r)):
        raise ConfigError(f"normal: expected a finite non-zero direction, got {n.tolist()}")
    n = n / norm
    return np.concatenate([n, np.cross(r, n)])


@dataclass(frozen=True)
class ContactSpace:
    """The contacts on one link: contact normal space N_c^l and free-motion space T_t^l at the
    link's control point (Park & Khatib 2005, eqs 1–2).

    Parameters
    ----------
    frame: the control point, a frame of the robot (its origin is where J^l is taken).
    names: r names, one per contact force f_c,i (labels of set points, loops and logs).
    normals: r directions, one per contact. A (3,) entry is a force direction through the
        control point, normalised here (f_c,i [N] is then the force along it and ϑ_c,i [m/s]
        the velocity along it); a (6,) entry ``[f; μ]`` is a wrench column used as given
        (e.g. :func:`point_contact_column` for a contact away from the control point).
        Positive along a normal is the robot pushing INTO the environment.
    expressed_in: ``"world"``: the normals are fixed in W (a table, a wall); ``"frame"``: they
        are fixed in the control point's own frame and turn with the link (a normal to the
        link).
    free_motion: optional 6 − r columns of T_t^l (same frame as the normals); default the
        orthogonal complement of N_c^l. Validated reciprocal: N_c^lᵀ T_t^l = 0.
    offsets: optional r points r_i [m], fixed on the link and given in the control point's
        frame, where each (3,) normal acts (a tool point touching a table while the control
        point is the wrist); the column is then ``[n_W; (R_WF r_i) × n_W]``
        (:func:`point_contact_column`) and ϑ_c,i is the velocity of that point along n_W.
        Default: every contact acts at the control point.

    Raises ConfigError, naming the contacts, when the normals are dependent, when T_t^l is
    not orthogonal to N_c^l or when [N_c^l T_t^l] does not span the six dimensions.
    """

    frame: str
    names: tuple[str, ...]
    normals: tuple[tuple[float, ...], ...]
    expressed_in: str = "world"
    free_motion: tuple[tuple[float, ...], ...] | None = None
    offsets: tuple[tuple[float, float, float], ...] | None = None

    # set by __post_init__ (object.__setattr__); declared for mypy only, so that they are not
    # dataclass fields at run time (no __init__ argument, not in repr, eq or fields())
    if TYPE_CHECKING:
        _N_local: np.ndarray = field(init=False)
        _T_local: np.ndarray = field(init=False)
        _r_local: np.ndarray | None = field(init=False)
        _label: str = field(init=False)

    def __post_init__(self) -> None:
        names = (self.names,) if isinstance(self.names, str) else tuple(self.names)
        object.__setattr__(self, "names", names)
        label = f"contact space at {self.frame!r} ({', '.join(map(repr, names))})"
        if not isinstance(self.frame, str) or not self.frame:
            raise ConfigError(f"ContactSpace.frame: expected a frame name, got {self.frame!r}")
        if not names or len(set(names)) != len(names) or not all(isinstance(n, str) and n for n in names):
            raise ConfigError(f"{label}.names: expected distinct non-empty names, got {names!r}")
        if self.expressed_in not in _FRAMES_OF_NORMALS:
            raise ConfigError(f"{label}.expressed_in: expected one of {list(_FRAMES_OF_NORMALS)}, got {self.expressed_in!r}")
        raw = [np.asarray(v, dtype=float) for v in self.normals]
        if len(raw) != len(names):
            raise ShapeError(f"{label}.normals: expected {len(names)} directions (one per name), got {len(raw)}")
        if len(raw) > 6:
            raise ConfigError(f"{label}.normals: expected at most 6 contacts on one control point, got {len(raw)}")
        cols = []
        for name, v in zip(names, raw):
            if v.shape == (3,):
                col = point_contact_column(v) if np.all(np.isfinite(v)) and np.linalg.norm(v) > 1e-12 else None
            elif v.shape == (6,):
                col = v if np.all(np.isfinite(v)) and np.linalg.norm(v) > 1e-12 else None
            else:
                raise ShapeError(f"{label}.normals[{name!r}]: expected a (3,) or (6,) direction, got shape {v.shape}")
            if col is None:
                raise ConfigError(f"{label}.normals[{name!r}]: expected a finite non-zero direction, got {v.tolist()}")
            cols.append(col)
        if self.offsets is None:
            r_local = np.zeros((len(names), 3))
        else:
            r_local = np.asarray(self.offsets, dtype=float)
            if r_local.shape != (len(names), 3) or not np.all(np.isfinite(r_local)):
                raise ShapeError(f"{label}.offsets: expected {len(names)} finite (3,) points, got shape {r_local.shape}")
            six = [name for name, v in zip(names, raw) if v.shape == (6,)]
            if six:
                raise ConfigError(f"{label}.offsets: only (3,) normals take an offset; {six} are (6,) wrench columns")
            if self.free_motion is not None:
                raise ConfigError(f"{label}.free_motion: with offsets T_t depends on the configuration; give no free_motion")
        N = np.column_stack(cols)
        has_offsets = bool(np.any(r_local))
        # independence and reciprocity are checked where the offsets are zero (rotations keep
        # them); with offsets, at the identity orientation and at every call of normal_space
        N_check = _with_offsets(N, r_local, np.eye(3)) if has_offsets else N
        _check_independent(N_check, names, label)
        if self.free_motion is None:
            T = null_space(N_check.T)
        else:
            T = np.asarray(self.free_motion, dtype=float)
            if T.ndim != 2 or T.shape[1] != 6 or T.shape[0] != 6 - len(names) or not np.all(np.isfinite(T)):
                raise ShapeError(
                    f"{label}.free_motion: expected {6 - len(names)} finite (6,) columns, got shape {T.shape}"
                )
            T = T.T
            _check_reciprocal(N, T, label)
            if np.linalg.matrix_rank(np.column_stack([N, T])) < 6:
                raise ConfigError(f"{label}.free_motion: [N_c T_t] must span the six dimensions; the columns are dependent")
        for a in (N, T, r_local):
            a.setflags(write=False)
        object.__setattr__(self, "_N_local", N)
        object.__setattr__(self, "_T_local", T)
        object.__setattr__(self, "_r_local", r_local if has_offsets else None)
        object.__setattr__(self, "_label", label)

    @property
    def size(self) -> int:
        """r, the number of contacts on this control point."""
        return len(self.names)

    def offsets_in_world(self, R_WF: np.ndarray) -> np.ndarray:
        """(r, 3) the contact points relative to the control point, in W [m] (zeros without
        offsets)."""
        if self._r_local is None:
            return np.zeros((self.size, 3))
        return self._r_local @ R_WF.T

    def normal_space(self, R_WF: np.ndarray) -> np.ndarray:
        """(6, r) N_c^l in W, given the control point's orientation R_WF (eq. 2)."""
        return self.normal_space_and_offsets(R_WF)[0]

    def normal_space_and_offsets(self, R_WF: np.ndarray) -> tuple[np.ndarray, np.ndarray | None]:
        """(N_c^l (6, r) in W, the contact points r_W (r, 3) relative to the control point in
        W [m], or None without offsets): :meth:`normal_space` and :meth:`offsets_in_world`
        at one orientation R_WF, the offsets rotated once for both."""
        N = self._N_local if self.expressed_in == "world" else _rotate_columns(R_WF, self._N_local)
        if self._r_local is None:
            return N, None
        r_W = self._r_local @ R_WF.T
        return _with_offsets_in_world(N, r_W), r_W

    def free_motion_space(self, R_WF: np.ndarray) -> np.ndarray:
        """(6, 6 − r) T_t^l in W, given the control point's orientation R_WF (eq. 1)."""
        if self._r_local is not None:
            return null_space(self.normal_space(R_WF).T)
        return self._T_local if self.expressed_in == "world" else _rotate_columns(R_WF, self._T_local)


def _with_offsets(N: np.ndarray, r_local: np.ndarray, R_WF: np.ndarray) -> np.ndarray:
    """Columns [n; (R r_i) × n] from force columns [n; 0] and link-fixed points r_i."""
    return _with_offsets_in_world(N, r_local @ R_WF.T)


def _with_offsets_in_world(N: np.ndarray, r_W: np.ndarray) -> np.ndarray:
    """Columns [n; r_W,i × n] from force columns [n; 0] and the points r_W,i in W."""
    out = N.copy()
    out[3:] = cross(r_W, N[:3].T).T
    return out


def _rotate_columns(R: np.ndarray, X: np.ndarray) -> np.ndarray:
    """blockdiag(R, R) X: wrench or twist columns taken from a frame to W."""
    return np.concatenate([R @ X[:3], R @ X[3:]])  # np.vstack of two (3, k) blocks, without its atleast_2d


def _check_independent(N: np.ndarray, names: Sequence[str], label: str) -> None:
    for k in range(1, N.shape[1] + 1):
        if np.linalg.matrix_rank(N[:, :k], tol=1e-9 * max(1.0, np.abs(N).max())) < k:
            raise ConfigError(
                f"{label}.normals: the direction of contact {names[k - 1]!r} depends on the ones before it; "
                "expected independent contact normals"
            )


def _check_reciprocal(N: np.ndarray, T: np.ndarray, label: str) -> None:
    Nn = N / np.linalg.norm(N, axis=0)
    Tn = T / np.maximum(np.linalg.norm(T, axis=0), 1e-300)
    worst = float(np.max(np.abs(Nn.T @ Tn)))
    if worst > ORTHOGONALITY_TOL:
        raise ConfigError(
            f"{label}.free_motion: expected T_t orthogonal to N_c (N_cᵀ T_t = 0), "
            f"got a largest normalised |N_cᵀ T_t| of {worst:.3g}"
        )


def check_contact_spaces(spaces: Sequence[ContactSpace]) -> tuple[ContactSpace, ...]:
    """The contact spaces as a tuple, checked: ContactSpace instances, one per control point,
    contact names unique across the stack."""
    spaces = tuple(spaces)
    if not spaces:
        raise ConfigError("contacts: expected at least one ContactSpace, got none")
    seen: set[str] = set()
    frames: set[str] = set()
    for s in spaces:
        if not isinstance(s, ContactSpace):
            raise ConfigError(f"contacts: expected ContactSpace entries, got {type(s).__name__}")
        if s.frame in frames:
            raise ConfigError(f"contacts: control point {s.frame!r} appears twice; put its contacts in one ContactSpace")
        frames.add(s.frame)
        dup = seen.intersection(s.names)
        if dup:
            raise ConfigError(f"contacts: contact names must be unique across links, {sorted(dup)} repeated")
        seen.update(s.names)
    return spaces


def contact_names(spaces: Sequence[ContactSpace]) -> tuple[str, ...]:
    """The names of the rows of J_c, in stacking order (eq. 4)."""
    return tuple(name for s in spaces for name in s.names)


def contact_jacobian(spaces: Sequence[ContactSpace], state: RobotState) -> tuple[np.ndarray, np.ndarray]:
    """The stacked contact Jacobian J_c (eqs 3–4) and its drift J̇_c q̇.

    Returns
    -------
    J_c: (m, n) with ``ϑ_c = J_c q̇`` [m/s] (m = Σ r_l), rows in the order of
        :func:`contact_names`.
    Jdqd_c: (m,) ``J̇_c q̇`` [m/s²], so that ``ϑ̇_c = J_c q̈ + J̇_c q̇``. Per contact,
        ϑ_c,i = n_Wᵀ v_P with v_P = ṗ + ω × r_W the velocity of its point, so
        ``ϑ̇_c,i = N_c,iᵀ (J q̈ + J̇ q̇) + n_Wᵀ (ω × (ω × r_W)) + ṅ_Wᵀ v_P``, with ṅ_W = ω × n_W
        for normals fixed in the link frame and 0 for normals fixed in W. (For (6,) wrench
        columns fixed in the frame, Ṅ_cᵀ v = −N_cᵀ [ω × ṗ; ω × ω], the same linear term.)

    ``state`` must hold every control point's frame.
    """
    return stacked_contact_jacobian(spaces, state, [s.normal_space_and_offsets(state.frame(s.frame).R) for s in spaces])


def stacked_contact_jacobian(spaces: Sequence[ContactSpace], state: RobotState,
                             normals: Sequence[tuple[np.ndarray, np.ndarray | None]]) -> tuple[np.ndarray, np.ndarray]:
    """:func:`contact_jacobian` from each space's ``normal_space_and_offsets`` at the state's
    orientation of its control point (``normals``, in the order of ``spaces``): for a caller
    that needs N_c^l for more than J_c in the same step (the measured forces)."""
    rows, drifts = [], []
    for s, (N, r_W) in zip(spaces, normals):
        fs = state.frame(s.frame)
        rows.append(N.T @ fs.J)
        drift = N.T @ fs.Jdqd
        v, w = fs.v[:3], fs.v[3:]
        if r_W is not None:  # n_Wᵀ (ω × (ω × r_W)): the centripetal part at the points
            drift = drift + np.einsum("ij,ij->i", N[:3].T, cross(w, cross(w, r_W)))
        if s.expressed_in == "frame":  # ṅ_W = ω × n_W: (ω × n_W)ᵀ v_P, v_P = v + ω × r_W
            # without offsets every point is the control point's origin: v_P = v on each row
            # (a (1, 3) view that einsum broadcasts over the rows, as np.broadcast_to would)
            v_P = v[None, :] if r_W is None else v + cross(w, r_W)
            drift = drift + np.einsum("ij,ij->i", cross(w, N[:3].T), v_P)
        drifts.append(drift)
    return np.concatenate(rows), np.concatenate(drifts)  # the (r, n) row blocks stacked (np.vstack)


class ContactSpaceDynamics(NamedTuple):
    """The contact-space quantities of Park & Khatib 2005, eqs 8–12, at one state.

    J_c: (m, n) stacked contact Jacobian (eq. 4).
    Jdqd_c: (m,) its drift J̇_c q̇ [m/s²].
    Lambda_c: (m, m) contact-space inertia Λ_c [kg] (eq. 8), symmetric positive definite.
    Jbar_c: (n, m) dynamically consistent generalised inverse J̄_c = A⁻¹ J_cᵀ Λ_c (eq. 9).
    N0T: (n, n) null-space projector N_0ᵀ = I − J_cᵀ J̄_cᵀ (eq. 10).
    mu_c: (m,) Coriolis, centrifugal and joint friction forces μ_c [N] (eq. 11).
    p_c: (m,) gravity forces p_c [N] (eq. 12).
    """

    J_c: np.ndarray
    Jdqd_c: np.ndarray
    Lambda_c: np.ndarray
    Jbar_c: np.ndarray
    N0T: np.ndarray
    mu_c: np.ndarray
    p_c: np.ndarray


def contact_space_dynamics(
    state: RobotState, J_c: np.ndarray, Jdqd_c: np.ndarray, names: Sequence[str] | None = None
) -> ContactSpaceDynamics:
    """Λ_c, J̄_c, N_0ᵀ, μ_c, p_c (Park & Khatib 2005, eqs 8–12) by Cholesky factorisations.

    With A = L_A L_Aᵀ: X = A⁻¹ J_cᵀ by two triangular solves; Λ_c⁻¹ = J_c X (eq. 8) is
    factored in turn, Λ_c = (Λ_c⁻¹)⁻¹ by solves against I; J̄_c = X Λ_c (eq. 9);
    N_0ᵀ = I − J_cᵀ J̄_cᵀ (eq. 10); with b = h − g (Coriolis, centrifugal and joint friction
    torques of the state) μ_c = J̄_cᵀ b − Λ_c J̇_c q̇ (eq. 11) and p_c = J̄_cᵀ g (eq. 12).

    Parameters
    ----------
    state: the robot state (A = state.M [kg m²], b, g [N m]).
    J_c: (m, n) stacked contact Jacobian, and Jdqd_c: (m,) its drift [m/s²]
        (:func:`contact_jacobian`).
    names: m contact names for the error message; default ``contact 0`` …

    Raises DependentContactsError naming the first contact whose row depends on the rows
    before it (the Cholesky pivot of Λ_c⁻¹, relative to its diagonal entry, is the sin² of
    the angle between that row and the span of the earlier ones in the A⁻¹ metric; it must
    exceed DEPENDENCE_TOL).
    """
    J_c = np.asarray(J_c, dtype=float)
    m, n = J_c.shape
    if state.M.shape != (n, n) or np.shape(Jdqd_c) != (m,):
        raise ShapeError(
            f"J_c, Jdqd_c: expected ({m}, {state.M.shape[0]}) and ({m},), got {J_c.shape} and {np.shape(Jdqd_c)}"
        )
    names = tuple(names) if names is not None else tuple(f"contact {i}" for i in range(m))
    c_A, info = lapack.dpotrf(state.M, lower=1)
    if info != 0:
        raise SingularMatrixError(f"inertia matrix A: expected symmetric positive definite (Cholesky failed, info = {info})")
    X, _ = lapack.dpotrs(c_A, J_c.T, lower=1)  # A⁻¹ J_cᵀ, (n, m); LAPACK directly (cho_solve's checks cost more at n ≤ 7)
    Lambda_inv = J_c @ X  # eq. 8
    Lambda_inv = 0.5 * (Lambda_inv + Lambda_inv.T)
    c_L, info = lapack.dpotrf(Lambda_inv, lower=1)
    if info == 0:  # the first relative pivot below the tolerance (m ≤ a few: plain floats)
        diag = Lambda_inv.diagonal().tolist()
        k = next((i for i, c in enumerate(c_L.diagonal().tolist()) if c * c / max(diag[i], 1e-300) < DEPENDENCE_TOL),
                 -1)
    else:
        k = info - 1
    if k >= 0:
        if k == 0 or not np.any(J_c[k]):
            why = "its Jacobian row vanishes (the control point cannot move along its normal)"
        else:
            why = f"its row of J_c depends on those of {list(names[:k])}"
        raise DependentContactsError(
            f"contact {names[k]!r}: the stacked contact Jacobian J_c is rank deficient at this configuration; {why}"
        )
    Lambda_c, _ = lapack.dpotrs(c_L, _identity(m), lower=1)  # eq. 8 (dpotrs solves on a copy of I)
    Lambda_c = 0.5 * (Lambda_c + Lambda_c.T)
    Jbar_c = X @ Lambda_c  # eq. 9
    N0T = _identity(n) - J_c.T @ Jbar_c.T  # eq. 10
    b = state.tau_bias - state.g
    mu_c = Jbar_c.T @ b - Lambda_c @ Jdqd_c  # eq. 11
    p_c = Jbar_c.T @ state.g  # eq. 12
    return ContactSpaceDynamics(J_c, np.asarray(Jdqd_c, dtype=float), Lambda_c, Jbar_c, N0T, mu_c, p_c)


@functools.lru_cache(maxsize=16)
def _identity(n: int) -> np.ndarray:
    """The (n, n) identity, one read-only array per size (a control step needs two)."""
    eye = np.eye(n)
    eye.setflags(write=False)
    return eye


def kinematic_null_space_projector(J_c: np.ndarray) -> np.ndarray:
    """(n, n) N = I − J_c⁺ J_c with J_c⁺ the Moore–Penrose inverse: the projector onto the
    null space of J_c that ignores the inertia (symmetric, so Nᵀ = N). A torque Nᵀ Γ_0 does
    not act along the contact rows kinematically, but it does accelerate them through A⁻¹:
    it is the non-dynamically-consistent projector the paper's N_0ᵀ improves on."""
    J_c = np.asarray(J_c, dtype=float)
    return np.eye(J_c.shape[1]) - np.linalg.pinv(J_c) @ J_c


__all__ = [
    "ContactSpace",
    "ContactSpaceDynamics",
    "DependentContactsError",
    "check_contact_spaces",
    "contact_jacobian",
    "contact_names",
    "contact_space_dynamics",
    "kinematic_null_space_projector",
    "point_contact_column",
    "stacked_contact_jacobian",
]
