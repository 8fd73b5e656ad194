"""Closed-form planar arms with revolute joints: the papers' 1- and 2-link cases.

The arm moves in the x–y plane of the world frame W; every joint turns about z_W. Link i
(1-based) has length l_i, mass m_i, centre of mass at distance c_i from its proximal joint
along the link, and inertia I_i about its centre of mass (about z). A point mass at the
distal end is ``c_i = l_i, I_i = 0``; a uniform rod is ``c_i = l_i / 2, I_i = m_i l_i² / 12``.

With absolute link angles θ_i = q_1 + … + q_i, the proximal joint of link i at o_i and a
point P fixed on link i at local offset r (in the link's frame, x along the link):

    p_P   = o_i + R_z(θ_i) r
    J_P   = [ẑ × (p_P − o_1), …, ẑ × (p_P − o_i), 0, …]        (linear rows)
    J̇q̇_P = −Σ_{k<i} l_k θ̇_k² e(θ_k) − θ̇_i² R_z(θ_i) r,    e(θ) = (cos θ, sin θ)

The Lagrangian dynamics are, with J_ci the linear Jacobian of the centre of mass of link i,

    M(q)   = Σ_i m_i J_ciᵀ J_ci + I_i j_i j_iᵀ,    j_i = (1, …, 1, 0, …) (i ones)
    C q̇    = Σ_i m_i J_ciᵀ (J̇_ci q̇)               (the angular part of a planar chain has J̇ = 0)
    g(q)   = −Σ_i m_i J_ciᵀ g_W

(C q̇ = Ṁq̇ − ½ ∂(q̇ᵀMq̇)/∂q reduces to Σ m J_cᵀ J̇_c q̇ because ∂(J_c q̇)/∂q = J̇_c.) These
formulas are independent of Pinocchio, which the tests compare them against.
"""

from __future__ import annotations

import math
from typing import Any, Iterable, Mapping, Sequence

import numpy as np

from .._validation import as_vector, positive
from ..errors import ConfigError
from .base import RobotModel, limit_vector, position_limits
from .compiled import NO_TERMS, KernelByName, kernels, use_compiled
from .state import FrameState, RobotState

#: documented default limits of a planar arm (no paper gives its arm's limits). The joint
#: range ±π: a link folded back onto its predecessor is where a real planar arm's links
#: collide; the base joint gets the same symmetric range.
PLANAR_Q_RANGE = math.pi
#: [N m]: the size of the direct-drive motors of the papers' 0.5–1 m laboratory arms
#: (the largest command of a paper scenario, 121 N m at the start of chiaverini-drift, is
#: a quarter of it)
PLANAR_TAU_LIMIT = 500.0
#: [rad/s]: a tip speed of 5–10 m/s on the papers' links (the fastest paper scenario
#: turns a joint at 2.3 rad/s)
PLANAR_QD_LIMIT = 10.0
#: [N m/s]: the full torque in 5 ms (the fastest paper command changes at 1.3e4 N m/s)
PLANAR_TAU_RATE_LIMIT = 1e5


class PlanarArm(KernelByName, RobotModel):
    """An n-link planar arm in closed form.

    Parameters
    ----------
    lengths: (n,) link lengths l_i [m].
    masses: (n,) link masses m_i [kg].
    com: (n,) distances c_i of each centre of mass from its proximal joint [m]; default
        ``lengths`` (point masses at the distal ends).
    inertias: (n,) inertias I_i about each centre of mass, about z [kg m²]; default 0.
    joint_damping: (n,) joint viscous friction [N m s/rad]; default 0.
    gravity: (3,) gravity in W [m/s²]; its z component is ignored (it acts on the base).
        Default zero: the arm moves in a horizontal plane.
    extra_frames: name → (link index 1..n, (x, y) offset in the link frame [m]).
    q_limits: (lower, upper), each (n,) or a scalar, joint position limits [rad]; default
        ±π (:data:`PLANAR_Q_RANGE`).
    tau_limits: (n,) joint torque limits [N m]; default 500 N m (:data:`PLANAR_TAU_LIMIT`).
    qd_limits: (n,) joint velocity limits [rad/s]; default 10 rad/s (:data:`PLANAR_QD_LIMIT`).
    tau_rate_limits: (n,) torque-rate limits [N m/s]; default 1e5 N m/s
        (:data:`PLANAR_TAU_RATE_LIMIT`).
    name: a label.
    compiled: evaluate the state with the compiled kernel (:mod:`.compiled`, numba, the
        extra ``forcecontrol[fast]``): None (default) when numba is installed, True to
        demand it, False for the Python floats. Both give the same values to round-off.

    The default limits are documented defaults, not data of any paper's arm: physically
    plausible for the papers' 0.2–1 m laboratory arms and above everything a paper scenario
    commands or reaches (the figures beside each constant). Every limit is finite.

    Frames: ``link1`` … ``linkn`` at the distal end of each link, ``tip`` (= ``linkn``),
    and the ``extra_frames``. Frame axes: x along the link, z = z_W.
    """

    _KERNEL_NAME = "planar_state"

    def __init__(
        self,
        lengths: Sequence[float],
        masses: Sequence[float],
        com: Sequence[float] | None = None,
        inertias: Sequence[float] | None = None,
        joint_damping: Sequence[float] | float = 0.0,
        gravity: Sequence[float] = (0.0, 0.0, 0.0),
        extra_frames: Mapping[str, tuple[int, Sequence[float]]] | None = None,
        tau_limits: Sequence[float] | float = PLANAR_TAU_LIMIT,
        name: str = "planar arm",
        *,
        q_limits: tuple | None = None,
        qd_limits: Sequence[float] | float = PLANAR_QD_LIMIT,
        tau_rate_limits: Sequence[float] | float = PLANAR_TAU_RATE_LIMIT,
        compiled: bool | None = None,
    ) -> None:
        # the constructor's keyword arguments, of their several types (scaled_inertia passes them on)
        self._init_args: dict[str, Any] = dict(
            lengths=lengths, masses=masses, com=com, inertias=inertias, joint_damping=joint_damping,
            gravity=gravity, extra_frames=extra_frames, tau_limits=tau_limits, name=name,
            q_limits=q_limits, qd_limits=qd_limits, tau_rate_limits=tau_rate_limits, compiled=compiled,
        )
        lengths_arr = np.atleast_1d(np.asarray(lengths, dtype=float))
        n = lengths_arr.size
        if n < 1:
            raise ConfigError("lengths: expected at least one link, got none")
        self.nq = n
        self.name = name
        self.lengths = as_vector(lengths_arr, n, "lengths")
        if np.any(self.lengths <= 0):
            raise ConfigError(f"lengths: expected positive lengths [m], got {self.lengths.tolist()}")
        self.masses = as_vector(masses, n, "masses")
        if np.any(self.masses < 0):
            raise ConfigError(f"masses: expected non-negative masses [kg], got {self.masses.tolist()}")
        self.com = self.lengths.copy() if com is None else as_vector(com, n, "com")
        self.inertias = np.zeros(n) if inertias is None else as_vector(inertias, n, "inertias")
        if np.any(self.inertias < 0):
            raise ConfigError(f"inertias: expected non-negative values [kg m²], got {self.inertias.tolist()}")
        if not np.any(self.masses > 0) and not np.any(self.inertias > 0):
            raise ConfigError("masses, inertias: the arm has no inertia at all")
        last = len(self.masses) - 1  # M_nn = m_n c_n² + I_n at every pose: M is singular if it is 0
        if not self.masses[last] * self.com[last] ** 2 + self.inertias[last] > 0.0:
            raise ConfigError(f"masses[{last}], com[{last}], inertias[{last}]: expected the last link to have an inertia "
                              f"about its joint, m c² + I > 0 (else M(q) is singular at every pose), got m = "
                              f"{self.masses[last]:g} kg, c = {self.com[last]:g} m, I = {self.inertias[last]:g} kg m²")
        self._damping = as_vector(joint_damping, n, "joint_damping")
        if np.any(self._damping < 0):
            raise ConfigError(f"joint_damping: expected non-negative values, got {self._damping.tolist()}")
        g = as_vector(gravity, 3, "gravity")
        self._gravity = np.array([g[0], g[1], 0.0])
        self._tau_limits = limit_vector(tau_limits, n, "tau_limits", "N m")
        self._qd_limits = limit_vector(qd_limits, n, "qd_limits", "rad/s")
        self._tau_rate_limits = limit_vector(tau_rate_limits, n, "tau_rate_limits", "N m/s")
        if q_limits is None:
            q_limits = (-PLANAR_Q_RANGE, PLANAR_Q_RANGE)
        try:
            lower, upper = q_limits
        except (TypeError, ValueError):
            raise ConfigError(f"q_limits: expected (lower, upper) [rad], got {q_limits!r}") from None
        self._q_limits = position_limits(lower, upper, n)

        # Frames: link index (0-based) and local (x, y) offset.
        frames: dict[str, tuple[int, np.ndarray]] = {}
        for i in range(n):
            frames[f"link{i + 1}"] = (i, np.array([self.lengths[i], 0.0]))
        frames["tip"] = (n - 1, np.array([self.lengths[-1], 0.0]))
        for fname, spec in (extra_frames or {}).items():
            try:
                link, offset = spec
                link = int(link)
            except (TypeError, ValueError):
                raise ConfigError(
                    f"extra_frames[{fname!r}]: expected (link index, (x, y)), got {spec!r}"
                ) from None
            if not 1 <= link <= n:
                raise ConfigError(f"extra_frames[{fname!r}]: link index must be in 1..{n}, got {link}")
            frames[fname] = (link - 1, as_vector(offset, 2, f"extra_frames[{fname!r}] offset"))
        self._frames = frames
        # plain floats for the state computation
        self._lengths = self.lengths.tolist()
        self._masses = self.masses.tolist()
        self._com = self.com.tolist()
        self._inertias = self.inertias.tolist()
        self._damping_list = self._damping.tolist()
        self._gx, self._gy = float(self._gravity[0]), float(self._gravity[1])
        self._frames_list = {k: (i, tuple(r.tolist())) for k, (i, r) in frames.items()}
        self._plans: dict[tuple[str, ...], tuple] = {}  # the state's layout per tuple of frames (_plan)
        self._compiled = use_compiled(compiled)
        if self._compiled:
            self._kernel = getattr(kernels(), self._KERNEL_NAME)
            # the kernel's one array of constants: L, m, c, I, joint damping, gx, gy
            self._kernel_params = np.concatenate((self.lengths, self.masses, self.com, self.inertias, self._damping,
                                                  (self._gx, self._gy)))
            self._kernel_params.setflags(write=False)

    # -- RobotModel interface ----------------------------------------------------------
    @property
    def frame_names(self) -> tuple[str, ...]:
        return tuple(self._frames)

    @property
    def joint_damping(self) -> np.ndarray:
        return self._damping.copy()

    @property
    def gravity(self) -> np.ndarray:
        return self._gravity.copy()

    @property
    def q_limits(self) -> tuple[np.ndarray, np.ndarray]:
        return self._q_limits[0].copy(), self._q_limits[1].copy()

    @property
    def tau_limits(self) -> np.ndarray:
        return self._tau_limits.copy()

    @property
    def qd_limits(self) -> np.ndarray:
        return self._qd_limits.copy()

    @property
    def tau_rate_limits(self) -> np.ndarray:
        return self._tau_rate_limits.copy()

    @property
    def default_task_rows(self) -> tuple[int, ...]:
        """The planar task: x and y (two links or more), plus the rotation about z (three
        or more); a single link moves its tip along y at q = 0."""
        return {1: (1,), 2: (0, 1)}.get(self.nq, (0, 1, 5))

    def state(self, q: np.ndarray, qd: np.ndarray, frames: Iterable[str] = (), *, dynamics: bool = True) -> RobotState:
        """The closed forms of the module docstring, by the compiled kernel or in Python
        floats (:meth:`_closed_forms`: for the few links of a planar arm several times faster
        than small numpy arrays), the same operations in the same order. M, τ_bias and g come out
        of the frames' loop at little cost: ``dynamics`` is ignored.

        Every array of the state is a read-only view of one fresh flat array, cut by the
        frames' plan (:meth:`_plan`: made once per tuple of frames, after their names are
        checked; a tuple with a plan is one checked before)."""
        q, qd = self.check_q_qd(q, qd)
        plan = self._plans.get(frames) if type(frames) is tuple else None
        if plan is None:
            names = self.check_frames(frames)
            plan = self._plans.get(names) or self._plan(names)
        names, links, offsets, size, (cq, cqd, cM, sq, ch, cg), frame_cuts = plan
        if self._compiled:
            buf = np.empty(size)
            self._kernel(self._kernel_params, links, offsets, q, qd, buf)
        else:
            buf = np.array(self._closed_forms(q.tolist(), qd.tolist(), names))
        buf.setflags(write=False)  # and with it every view below: the state owns them
        out: dict[str, FrameState] = {}
        for f, (cp, cR, s3, cJ, sJ, cJdqd, cv) in zip(names, frame_cuts):
            out[f] = FrameState(buf[cp], buf[cR].reshape(s3), buf[cJ].reshape(sJ), buf[cJdqd], buf[cv])
        return RobotState.own(buf[cq], buf[cqd], buf[cM].reshape(sq), buf[ch], buf[cg], out, NO_TERMS)

    def _closed_forms(self, qs: list[float], qds: list[float], names: tuple[str, ...]) -> list[float]:
        """The state at (q, q̇) = (``qs``, ``qds``) [rad, rad/s] with the frames ``names``,
        in Python floats, laid out as :func:`._kernels.planar_state` writes it (q, q̇, M, τ_bias,
        g, then per frame p, R, J, J̇q̇, v), operation for operation as it computes it."""
        n = self.nq
        L, m, c_com, I = self._lengths, self._masses, self._com, self._inertias
        gx, gy = self._gx, self._gy
        # absolute angles, rates, link directions, joint origins and their q̈ = 0 accelerations
        th = td = 0.0
        cs, ss, tds = [], [], []
        ox, oy, ax, ay = [0.0], [0.0], [0.0], [0.0]
        for i in range(n):
            th += qs[i]
            td += qds[i]
            c, s = math.cos(th), math.sin(th)
            cs.append(c)
            ss.append(s)
            tds.append(td)
            ox.append(ox[i] + L[i] * c)
            oy.append(oy[i] + L[i] * s)
            w2 = L[i] * td * td
            ax.append(ax[i] - w2 * c)
            ay.append(ay[i] - w2 * s)
        M = [[0.0] * n for _ in range(n)]
        h = [0.0] * n
        g = [0.0] * n
        for i in range(n):
            # centre of mass of link i, its acceleration at q̈ = 0, and its Jacobian columns
            px = ox[i] + c_com[i] * cs[i]
            py = oy[i] + c_com[i] * ss[i]
            w2 = c_com[i] * tds[i] * tds[i]
            acx = ax[i] - w2 * cs[i] - gx
            acy = ay[i] - w2 * ss[i] - gy
            cols = [(oy[j] - py, px - ox[j]) for j in range(i + 1)]
            mi, Ii = m[i], I[i]
            for j in range(i + 1):
                jx, jy = cols[j]
                h[j] += mi * (jx * acx + jy * acy)
                g[j] -= mi * (jx * gx + jy * gy)
                Mj = M[j]
                for k in range(j, i + 1):
                    kx, ky = cols[k]
                    Mj[k] += mi * (jx * kx + jy * ky) + Ii
        for j in range(n):
            h[j] += self._damping_list[j] * qds[j]
            for k in range(j + 1, n):
                M[k][j] = M[j][k]
        values = qs + qds
        for row in M:
            values += row
        values += h
        values += g
        zeros = [0.0] * (3 * n)  # J's rows 2-4 (z, ωx, ωy): a planar chain moves none of them
        for fname in names:
            link, (rx, ry) = self._frames_list[fname]
            c, s = cs[link], ss[link]
            wx, wy = c * rx - s * ry, s * rx + c * ry
            px, py = ox[link] + wx, oy[link] + wy
            rest = [0.0] * (n - link - 1)  # the joints beyond the frame's link do not move it
            Jx = [oy[j] - py for j in range(link + 1)] + rest
            Jy = [px - ox[j] for j in range(link + 1)] + rest
            Jw = [1.0] * (link + 1) + rest
            w2 = tds[link] * tds[link]
            v = []
            for row in (Jx, Jy, Jw):  # v = J q̇ on the rows a planar Jacobian fills, summed as the kernel sums
                acc = 0.0
                for j in range(n):
                    acc += row[j] * qds[j]
                v.append(acc)
            values += (px, py, 0.0, c, -s, 0.0, s, c, 0.0, 0.0, 0.0, 1.0)
            values += Jx
            values += Jy
            values += zeros
            values += Jw
            values += (ax[link] - w2 * wx, ay[link] - w2 * wy, 0.0, 0.0, 0.0, 0.0, v[0], v[1], 0.0, 0.0, 0.0, v[2])
        return values

    def _plan(self, names: tuple[str, ...]) -> tuple:
        """The layout of a state with the frames ``names`` (checked), kept for the tuple:
        the names, the kernel's links (int64) and offsets (n_f, 2), the size of the flat
        result, and where each array lies in it: (q's slice, q̇'s, M's, (n, n), h's, g's)
        and per frame (p's slice, R's, (3, 3), J's, (6, n), J̇q̇'s, v's), in the order of
        :func:`._kernels.planar_state`. The slices and shapes are made here once: cutting a
        view by them costs about half of forming them at each state."""
        n = self.nq
        links = np.array([self._frames[f][0] for f in names], dtype=np.int64)
        offsets = np.array([self._frames[f][1] for f in names], dtype=float).reshape(len(names), 2)
        for a in (links, offsets):
            a.setflags(write=False)
        o = 2 * n + n * n + 2 * n
        frame_cuts = []
        for _ in names:
            frame_cuts.append((slice(o, o + 3), slice(o + 3, o + 12), (3, 3), slice(o + 12, o + 12 + 6 * n), (6, n),
                               slice(o + 12 + 6 * n, o + 18 + 6 * n), slice(o + 18 + 6 * n, o + 24 + 6 * n)))
            o += 24 + 6 * n
        m = 2 * n + n * n  # where h begins, after q, q̇ and M
        head = (slice(0, n), slice(n, 2 * n), slice(2 * n, m), (n, n), slice(m, m + n), slice(m + n, m + 2 * n))
        plan = self._plans[names] = (names, links, offsets, o, head, tuple(frame_cuts))
        return plan

    def scaled_inertia(self, factor: float) -> "PlanarArm":
        f = positive(factor, "mass scale")
        args = dict(self._init_args)
        args.update(masses=self.masses * f, inertias=self.inertias * f, name=f"{self.name} (inertia x{f:g})")
        return PlanarArm(**args)

    def potential_energy(self, q: np.ndarray) -> float:
        """−Σ m_i g_Wᵀ p_ci [J]."""
        q, _ = self.check_q_qd(q, np.zeros(self.nq))
        th = x = y = 0.0
        V = 0.0
        for i, qi in enumerate(q.tolist()):
            th += qi
            c, s = math.cos(th), math.sin(th)
            V -= self._masses[i] * (self._gx * (x + self._com[i] * c) + self._gy * (y + self._com[i] * s))
            x += self._lengths[i] * c
            y += self._lengths[i] * s
        return V

    # -- equivalence with URDF models ----------------------------------------------------
    def to_urdf(self) -> str:
        """An equivalent URDF (revolute joints about z), e.g. to load in Pinocchio.

        Each link's mass sits at (c_i, 0, 0) in the link frame with inertia I_i about z;
        the small x/y inertias a URDF parser demands are irrelevant for planar motion about z
        and set to I_i as well (a zero tensor, a point mass, is accepted). The joints carry
        this arm's position, effort and velocity limits.
        """
        lines = [f'<robot name="{_xml_name(self.name)}">', '  <link name="base"/>']
        parent = "base"
        for i in range(self.nq):
            link = f"link{i + 1}_body"
            origin_x = 0.0 if i == 0 else self.lengths[i - 1]
            I = self.inertias[i]
            lines += [
                f'  <link name="{link}">',
                "    <inertial>",
                f'      <origin xyz="{_num(self.com[i])} 0 0" rpy="0 0 0"/>',
                f'      <mass value="{_num(self.masses[i])}"/>',
                f'      <inertia ixx="{_num(I)}" ixy="0" ixz="0" iyy="{_num(I)}" iyz="0" izz="{_num(I)}"/>',
                "    </inertial>",
                "  </link>",
                f'  <joint name="joint{i + 1}" type="revolute">',
                f'    <parent link="{parent}"/>',
                f'    <child link="{link}"/>',
                f'    <origin xyz="{_num(origin_x)} 0 0" rpy="0 0 0"/>',
                '    <axis xyz="0 0 1"/>',
                f'    <limit lower="{_num(self._q_limits[0][i])}" upper="{_num(self._q_limits[1][i])}" '
                f'effort="{_num(self._tau_limits[i])}" velocity="{_num(self._qd_limits[i])}"/>',
                f'    <dynamics damping="{_num(self._damping[i])}" friction="0"/>',
                "  </joint>",
            ]
            parent = link
        for fname, (link_index, r) in self._frames.items():
            lines += [
                f'  <link name="{fname}"/>',
                f'  <joint name="{fname}_fixed" type="fixed">',
                f'    <parent link="link{link_index + 1}_body"/>',
                f'    <child link="{fname}"/>',
                f'    <origin xyz="{_num(r[0])} {_num(r[1])} 0" rpy="0 0 0"/>',
                "  </joint>",
            ]
        lines.append("</robot>")
        return "\n".join(lines) + "\n"


def _num(x: float) -> str:
    return repr(float(x))


def _xml_name(name: str) -> str:
    return "".join(ch if ch.isalnum() or ch in "_-" else "_" for ch in name) or "arm"


__all__ = ["PlanarArm"]
