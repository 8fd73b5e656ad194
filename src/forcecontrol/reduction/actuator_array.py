"""A chip on an array of actuators with stick/slip at every actuator contact (Murphey 2006, §VII).

Model
-----
The chip is a rigid plate of mass m [kg] and inertia J [kg m²] about its centre of mass, with
pose q = (x, y, θ) [m, m, rad] in the world W and velocity q̇ = (ẋ, ẏ, ω). The actuators are
fixed in W at points p_i with unit axes e_i (Table I's fields do not depend on θ, so the
array is fixed and the chip rides over it; a chip carrying its own actuators would have
θ-dependent fields). The chip's material point above actuator i moves at

    ċ_i = (ẋ, ẏ) + ω r_i^⊥,   r_i = p_i − (x, y),   r^⊥ = (−r_y, r_x).

Actuator i is massless, does not slip along its axis and pushes with force u_i [N] along e_i:
its velocity is ``v_i = e_i · ċ_i = A_i q̇``. Sideways it is a frictional contact: the slip
velocity is ``w_i = n_i · ċ_i = B_i q̇`` (n_i = e_i rotated by +π/2) and the chip feels −f_i n_i,
with f_i ∈ τ(w_i; N_i) from a scalar set-valued law (``environments.friction``) at the
contact's normal force N_i [N]. The equations of motion (Murphey 2006, eq. 3 in coordinates,
∇^σ_ċ ċ = u^a Y_a + d^b V_b) are

    M q̈ = Aᵀ u − Bᵀ f,    M = diag(m, m, J),

with f_i = τ(w_i) while contact i slips and f_i = λ_i, the multiplier of the constraint
``B_i q̈ + Ḃ_i q̇ = 0``, while it sticks (|λ_i| ≤ μ_s N_i). Ḃ_i q̇ = (n_x ẏ − n_y ẋ) ω.

Stick/slip without chattering
-----------------------------
Nothing is regularised. Each contact is in a mode: stick (0) or slip along ±n_i (±1). Between
events the dynamics are smooth and integrated by ``scipy.integrate.solve_ivp`` (RK45); the
events are "a slipping contact's w_i reaches 0" and "a sticking contact's |λ_i| reaches its
static limit". At an event (and after any change of the actuator commands at a sample) the
new modes are chosen among the contacts at w = 0 by enumeration, preferring stick: a stick
set is consistent if every |λ_i| ≤ μ_s N_i, a slip direction s_i if s_i ẇ_i > 0 under the
sliding force at 0^±. Entering stick, q̇ is projected M-orthogonally onto w_i = 0 (a change
of kinetic energy of the order of the event tolerance). The actuator work and the friction
dissipation are integrated alongside, so that the energy balance can be checked.
"""

from __future__ import annotations

import importlib
import math
from dataclasses import dataclass, field
from itertools import combinations, product
from typing import Callable

import numpy as np
from scipy.integrate import solve_ivp

from .._validation import as_vector, positive
from ..environments.friction import ScalarFriction
from .._linalg import spd_solve
from ..errors import ConfigError, ShapeError, SimulationDiverged
from ..robots.compiled import use_compiled

STICK = 0


def _rot90(v: np.ndarray) -> np.ndarray:
    return np.stack([-v[..., 1], v[..., 0]], axis=-1)


@dataclass(frozen=True)
class ActuatorArray:
    """Actuators fixed in W.

    positions: (n, 2) contact points p_i in W [m].
    axis_angles: (n,) angles of the axes e_i from the x axis of W [rad].
    groups: (n,) command group of each actuator: actuators of one orientation share one
        velocity command (Murphey 2006, §VII).
    """

    positions: np.ndarray
    axis_angles: np.ndarray
    groups: tuple
    _e: np.ndarray = field(init=False, repr=False, compare=False)  # the axes e_i (n, 2), set once
    _n: np.ndarray = field(init=False, repr=False, compare=False)  # the laterals n_i (n, 2), set once

    def __post_init__(self) -> None:
        p = np.asarray(self.positions, dtype=float)
        if p.ndim != 2 or p.shape[1] != 2 or p.shape[0] < 1:
            raise ShapeError(f"array.positions: expected an (n, 2) array, got shape {p.shape}")
        n = p.shape[0]
        a = as_vector(self.axis_angles, n, "array.axis_angles")
        if len(self.groups) != n:
            raise ShapeError(f"array.groups: expected {n} entries, got {len(self.groups)}")
        object.__setattr__(self, "positions", p)
        object.__setattr__(self, "axis_angles", a)
        object.__setattr__(self, "groups", tuple(int(g) for g in self.groups))
        # e_i and n_i, read by jacobians() at every step: computed once
        object.__setattr__(self, "_e", np.stack([np.cos(a), np.sin(a)], axis=1))
        object.__setattr__(self, "_n", _rot90(self._e))

    @classmethod
    def murphey_2x2(cls, half_pitch: float = 1.0) -> "ActuatorArray":
        """The four actuators next to the origin of the alternately orthogonal array of
        Murphey 2006, §VII, at (±h, ±h) [m], ordered as the contact states σ = 1..4 of
        Table I: (h, h), (−h, h), (−h, −h), (h, −h).

        Group 0 (command ū(1,1)) are (h, h) and (−h, −h) with axis e = −(1, 1)/√2 (angle
        −3π/4); group 1 (command ū(−1,1)) are (−h, h) and (h, −h) with e = (1, −1)/√2 (angle
        −π/4). The axes are chosen so that the array's kinematics reproduce Table I
        (``array_control.derived_fields``): ū(1,1) moves the chip along (−1, −1), ū(−1,1)
        along (1, −1).
        """
        h = positive(half_pitch, "array.half_pitch")
        pos = np.array([[h, h], [-h, h], [-h, -h], [h, -h]])
        angles = np.array([-0.75 * math.pi, -0.25 * math.pi, -0.75 * math.pi, -0.25 * math.pi])
        return cls(pos, angles, (0, 1, 0, 1))

    @classmethod
    def alternating_lattice(cls, cells: int = 2, half_pitch: float = 1.0) -> "ActuatorArray":
        """The periodic alternately orthogonal array of Murphey 2006, §VII-1: actuators at
        ((2i+1)h, (2j+1)h) [m] for −cells ≤ i, j < cells, with the orientation of
        :meth:`murphey_2x2` alternating like a chessboard: i + j even → group 0 (axis
        e = −(1, 1)/√2, command ū(1,1)), i + j odd → group 1 (e = (1, −1)/√2, ū(−1,1)).
        The four actuators of :meth:`murphey_2x2` come first, in its order (so that contact
        index σ − 1 is Table I's sticking contact), then the others row by row."""
        cells = int(cells)
        if cells < 1:
            raise ConfigError(f"array.cells: expected a whole number >= 1, got {cells}")
        h = positive(half_pitch, "array.half_pitch")
        centre = [(0, 0), (-1, 0), (-1, -1), (0, -1)]
        others = [(i, j) for j in range(-cells, cells) for i in range(-cells, cells) if (i, j) not in centre]
        ij = centre + others
        pos = np.array([[(2 * i + 1) * h, (2 * j + 1) * h] for i, j in ij])
        groups = tuple((i + j) % 2 for i, j in ij)
        angles = np.array([-0.75 * math.pi if g == 0 else -0.25 * math.pi for g in groups])
        return cls(pos, angles, groups)

    @property
    def n(self) -> int:
        return self.positions.shape[0]

    @property
    def axes(self) -> np.ndarray:
        """(n, 2) unit axes e_i in W."""
        return np.stack([np.cos(self.axis_angles), np.sin(self.axis_angles)], axis=1)

    @property
    def laterals(self) -> np.ndarray:
        """(n, 2) unit lateral directions n_i = e_i rotated by +π/2, in W."""
        return _rot90(self.axes)

    def jacobians(self, q: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
        """(A, B), each (n, 3): actuator velocities v = A q̇ and lateral slips w = B q̇ [m/s]
        of the chip at pose q = (x, y, θ)."""
        r = self.positions - q[:2]
        e, nrm = self._e, self._n
        A, B = np.empty((e.shape[0], 3)), np.empty((e.shape[0], 3))
        A[:, :2], B[:, :2] = e, nrm
        # a · rot90(r) = a_y r_x − a_x r_y (the same floats as the sum of the products)
        A[:, 2] = e[:, 1] * r[:, 0] - e[:, 0] * r[:, 1]
        B[:, 2] = nrm[:, 1] * r[:, 0] - nrm[:, 0] * r[:, 1]
        return A, B


@dataclass
class ArrayTrajectory:
    """A simulated run, sampled at the log times.

    t: (T,) [s]; q: (T, 3) pose (x, y, θ) [m, m, rad]; qd: (T, 3) [m/s, m/s, rad/s];
    u: (T, n) actuator forces [N]; v: (T, n) actuator velocities [m/s]; w: (T, n) lateral
    slip velocities [m/s]; f: (T, n) lateral friction forces f_i [N] (the chip feels −f_i n_i);
    modes: (T, n) contact modes (0 stick, ±1 slip); work: (T,) actuator work [J];
    dissipation: (T,) friction dissipation ∫ f·w dt [J]; events: (time [s], contact, old mode,
    new mode) of every mode change.
    """

    t: np.ndarray
    q: np.ndarray
    qd: np.ndarray
    u: np.ndarray
    v: np.ndarray
    w: np.ndarray
    f: np.ndarray
    modes: np.ndarray
    work: np.ndarray
    dissipation: np.ndarray
    events: list = field(default_factory=list)


class ChipOnArray:
    """The chip on an :class:`ActuatorArray` (module docstring: the model).

    array: the actuators.
    mass: m [kg]; inertia: J about the centre of mass [kg m²].
    normal_forces: (n,) or scalar normal force N_i at each contact [N].
    friction: the scalar set-valued lateral law at every contact, or None (frictionless).
    """

    def __init__(
        self,
        array: ActuatorArray,
        mass: float,
        inertia: float,
        normal_forces,
        friction: ScalarFriction | None,
    ) -> None:
        if not isinstance(array, ActuatorArray):
            raise ConfigError(f"chip.array: expected an ActuatorArray, got {type(array).__name__}")
        if friction is not None and not isinstance(friction, ScalarFriction):
            raise ConfigError(f"chip.friction: expected a scalar friction law or None, got {type(friction).__name__}")
        self.array = array
        self.mass = positive(mass, "chip.mass")
        self.inertia = positive(inertia, "chip.inertia")
        N = as_vector(normal_forces, array.n, "chip.normal_forces")
        if np.any(N < 0.0):
            raise ConfigError(f"chip.normal_forces: expected non-negative forces [N], got {N.tolist()}")
        self.normal_forces = N
        self.friction = friction
        self.M = np.diag([self.mass, self.mass, self.inertia])
        self._Minv = np.diag(1.0 / np.diag(self.M))
        self._limits = (
            np.zeros(array.n) if friction is None else np.array([friction.static_limit(x) for x in N])
        )

    # -- dynamics in a mode ---------------------------------------------------------------
    def kinetic_energy(self, qd: np.ndarray) -> float:
        """½ q̇ᵀ M q̇ [J]."""
        qd = np.asarray(qd, dtype=float)
        return 0.5 * float(qd @ self.M @ qd)

    def static_limits(self) -> np.ndarray:
        """(n,) μ_s N_i [N]: the largest lateral force each sticking contact holds."""
        return self._limits.copy()

    def _sliding(self, i: int, w: float, s: int) -> float:
        if self.friction is None or self.normal_forces[i] == 0.0:
            return 0.0
        # on the branch s (w may have crossed 0 by rounding before the event is located)
        w_eval = w if w * s > 0.0 else s * 1e-300
        return self.friction.sliding(w_eval, self.normal_forces[i])

    def solve(self, q: np.ndarray, qd: np.ndarray, u: np.ndarray, modes: np.ndarray):
        """(q̈ (3,), f (n,), ẇ (n,)) in the given contact modes under actuator forces u (n,) [N].

        f_i is the lateral friction force: τ(w_i) on a slipping contact, the constraint
        multiplier λ_i on a sticking one (least-norm if the stick constraints are redundant).
        """
        A, B = self.array.jacobians(q)
        nrm = self.array.laterals
        bias = (nrm[:, 0] * qd[1] - nrm[:, 1] * qd[0]) * qd[2]  # Ḃ q̇
        f = np.zeros(self.array.n)
        for i in np.flatnonzero(modes != STICK):
            f[i] = self._sliding(int(i), float(B[i] @ qd), int(modes[i]))
        Q = A.T @ u - B.T @ f
        stick = np.flatnonzero(modes == STICK)
        if stick.size:
            Bs = B[stick]
            G = Bs @ self._Minv @ Bs.T
            rhs = Bs @ (self._Minv @ Q) + bias[stick]
            lam = np.linalg.lstsq(G, rhs, rcond=1e-12)[0]
            f[stick] = lam
            Q = Q - Bs.T @ lam
        qdd = self._Minv @ Q
        wdot = B @ qdd + bias
        return qdd, f, wdot

    def select_modes(self, q, qd, u, modes: np.ndarray, candidates) -> np.ndarray:
        """New modes for the contacts in ``candidates`` (all at w = 0), the others kept:
        the first consistent assignment, most sticking contacts first (module docstring)."""
        candidates = list(candidates)
        lim = self._limits
        best, best_violation = None, math.inf
        for k in range(len(candidates), -1, -1):
            for stuck in combinations(candidates, k):
                sliding = [i for i in candidates if i not in stuck]
                for signs in product((1, -1), repeat=len(sliding)):
                    trial = modes.copy()
                    trial[list(stuck)] = STICK
                    trial[sliding] = signs
                    _, f, wdot = self.solve(q, qd, u, trial)
                    over = [abs(f[i]) - lim[i] * (1.0 + 1e-9) - 1e-12 for i in stuck]
                    wrong = [-s * wdot[i] for i, s in zip(sliding, signs)]
                    violation = max([0.0] + over + [x + 1e-12 for x in wrong])
                    if violation == 0.0:
                        return trial
                    if violation < best_violation:
                        best, best_violation = trial, violation
        if best is None:  # pragma: no cover - the enumeration always tries at least one assignment
            raise ValueError("select_modes: no contact mode assignment was tried")
        return best

    def _project_to_stick(self, q, qd, modes) -> np.ndarray:
        stick = np.flatnonzero(modes == STICK)
        if stick.size == 0:
            return qd
        _, B = self.array.jacobians(q)
        Bs = B[stick]
        G = Bs @ self._Minv @ Bs.T
        return qd - self._Minv @ Bs.T @ np.linalg.lstsq(G, Bs @ qd, rcond=1e-12)[0]

    # -- simulation -----------------------------------------------------------------------
    def simulate(
        self,
        q0,
        qd0,
        duration: float,
        forces: Callable[[float, np.ndarray, np.ndarray], np.ndarray],
        *,
        sample_period: float | None = None,
        on_sample: Callable[[float, np.ndarray, np.ndarray], None] | None = None,
        log_period: float = 0.01,
        rtol: float = 1e-7,
        atol: float = 1e-9,
        max_events: int = 100_000,
    ) -> ArrayTrajectory:
        """Integrate from (q0, q̇0) for ``duration`` [s] under actuator forces
        ``forces(t, q, q̇) -> (n,)`` [N], which must be continuous between samples.

        sample_period [s]: ``on_sample(t_k, q, q̇)`` is called at t_k = k·sample_period
        (k ≥ 1), where a discrete controller may change its state (the forces may jump there).
        log_period [s]: spacing of the logged samples.
        """
        n = self.array.n
        q0 = as_vector(q0, 3, "q0")
        qd0 = as_vector(qd0, 3, "qd0")
        duration = positive(duration, "duration")
        log_period = positive(log_period, "log_period")
        n_log = int(round(duration / log_period)) + 1
        t_log = np.linspace(0.0, log_period * (n_log - 1), n_log)
        breaks = [duration]
        if sample_period is not None:
            T = positive(sample_period, "sample_period")
            ks = np.arange(1, int(math.floor(duration / T + 1e-9)) + 1)
            breaks = sorted(set([float(k * T) for k in ks if k * T < duration - 1e-12] + [duration]))

        modes = np.full(n, STICK, dtype=int)  # replaced by select_modes at t = 0
        events: list = []
        rows: list = []
        y = np.concatenate([q0, qd0, [0.0, 0.0]])
        t = 0.0
        log_i = 0

        def force_of(tt, yy):
            u = np.asarray(forces(tt, yy[:3], yy[3:6]), dtype=float)
            if u.shape != (n,) or not np.all(np.isfinite(u)):
                raise SimulationDiverged(tt, "actuator forces", f"expected {n} finite forces, got {u}")
            return u

        def reselect(tt, yy, extra=()):
            nonlocal modes
            cache["key"] = None
            _, B = self.array.jacobians(yy[:3])
            w = B @ yy[3:6]
            scale = 1e-9 * (1.0 + float(np.max(np.abs(yy[3:6]))))
            cand = sorted(set(np.flatnonzero(modes == STICK)) | set(np.flatnonzero(np.abs(w) <= scale)) | set(extra))
            if not cand:
                return yy
            new = self.select_modes(yy[:3], yy[3:6], force_of(tt, yy), modes, cand)
            for i in np.flatnonzero(new != modes):
                events.append((tt, int(i), int(modes[i]), int(new[i])))
            modes = new
            yy = yy.copy()
            yy[3:6] = self._project_to_stick(yy[:3], yy[3:6], modes)
            return yy

        cache: dict = {"key": None}

        def evaluate(tt, yy):
            """(u, q̈, f) at (t, y) in the current modes, computed once per state."""
            key = (tt, yy.tobytes())
            if cache["key"] != key:
                u = force_of(tt, yy)
                qdd, f, _ = self.solve(yy[:3], yy[3:6], u, modes)
                cache.update(key=key, value=(u, qdd, f))
            return cache["value"]

        def rhs(tt, yy):
            u, qdd, f = evaluate(tt, yy)
            A, B = self.array.jacobians(yy[:3])
            return np.concatenate([yy[3:6], qdd, [u @ (A @ yy[3:6]), f @ (B @ yy[3:6])]])

        def make_events():
            evs = []
            for i in range(n):
                if modes[i] == STICK:
                    if self.friction is None:
                        continue

                    def g(tt, yy, i=i):
                        # a hysteresis of 1e-6 · limit: a force pinned at the limit (Coulomb's
                        # marginal stick) does not fire the event at every step
                        return abs(evaluate(tt, yy)[2][i]) - self._limits[i] * (1.0 + 1e-6) - 1e-9

                    g.direction = 1.0
                else:
                    s = int(modes[i])

                    def g(tt, yy, i=i):
                        _, B = self.array.jacobians(yy[:3])
                        return float(B[i] @ yy[3:6])

                    g.direction = -1.0 if s > 0 else 1.0
                g.terminal = True
                g.contact = i
                evs.append(g)
            return evs

        def log_upto(ts, ys):
            nonlocal log_i
            for tt, yy in zip(ts, ys.T):
                u = force_of(tt, yy)
                _, f, _ = self.solve(yy[:3], yy[3:6], u, modes)
                A, B = self.array.jacobians(yy[:3])
                rows.append((tt, yy.copy(), u, A @ yy[3:6], B @ yy[3:6], f, modes.copy()))
                log_i += 1

        _, B0 = self.array.jacobians(q0)
        w0 = B0 @ qd0
        moving = np.abs(w0) > 1e-9 * (1.0 + float(np.max(np.abs(qd0))))
        modes = np.where(moving, np.sign(w0), STICK).astype(int)
        y = reselect(0.0, y)
        n_events = 0
        for t_break in breaks:
            while t < t_break - 1e-14:
                evs = make_events()
                sel = (t_log >= t - 1e-12) & (t_log <= t_break + 1e-12)
                sel[:log_i] = False
                t_eval = np.union1d(t_log[sel], [t_break])
                sol = solve_ivp(rhs, (t, t_break), y, method="RK45", t_eval=t_eval, events=evs, rtol=rtol, atol=atol)
                if sol.status == -1:
                    raise SimulationDiverged(t, "chip state", sol.message)
                st, sy = np.atleast_1d(np.asarray(sol.t, dtype=float)), np.asarray(sol.y, dtype=float).reshape(8, -1)
                is_log = np.isin(st, t_log[sel])
                log_upto(st[is_log], sy[:, is_log])
                hit = [k for k, te in enumerate(sol.t_events) if te.size]
                if sol.status == 1 and hit:
                    k = min(hit, key=lambda j: sol.t_events[j][0])
                    t = float(sol.t_events[k][0])
                    y = sol.y_events[k][0].copy()
                    n_events += 1
                    if n_events > max_events:
                        raise SimulationDiverged(t, "stick/slip events", f"more than {max_events} mode changes")
                    y = reselect(t, y, extra=[evs[k].contact])
                else:
                    t = t_break
                    y = sy[:, -1].copy()
            if not np.all(np.isfinite(y)):
                raise SimulationDiverged(t, "chip state", "non-finite pose or velocity")
            if on_sample is not None and t_break < duration - 1e-12:
                on_sample(t, y[:3].copy(), y[3:6].copy())
                y = reselect(t, y)

        ts = np.array([r[0] for r in rows])
        Y = np.array([r[1] for r in rows])
        return ArrayTrajectory(
            t=ts, q=Y[:, :3], qd=Y[:, 3:6], u=np.array([r[2] for r in rows]), v=np.array([r[3] for r in rows]),
            w=np.array([r[4] for r in rows]), f=np.array([r[5] for r in rows]), modes=np.array([r[6] for r in rows]),
            work=Y[:, 6], dissipation=Y[:, 7], events=events,
        )



# -- the chip carried by the lattice, time-stepped --------------------------------------------


#: arrays of at most this many supports get their normal forces in plain floats (the 2 x 2 array)
_FEW_SUPPORTS = 8


def support_weights(positions: np.ndarray, p: np.ndarray, half_pitch: float) -> np.ndarray:
    """(n,) share of the chip's weight carried by each support of a square lattice of pitch
    2h when the chip's centre of mass is at p (2,) [m] in W: the bilinear "hat" weights

        φ_i(p) = max(0, 1 − |x − x_i| / 2h) · max(0, 1 − |y − y_i| / 2h).

    Derivation: a rigid chip resting on the lattice is statically indeterminate (three
    equilibrium equations, Σ N_i = m g and Σ N_i (p_i − p) = 0, for as many unknowns as
    supports). Of the statically admissible distributions, the hat weights load only the
    four supports of the cell under the centre of mass and are the bilinear interpolation
    weights of p among them, so they satisfy the three equations exactly (bilinear
    interpolation reproduces 1, x and y), are non-negative, and are continuous in p: a
    support unloads smoothly as the centre leaves its cells. Inside the central cell,
    with supports (±h, ±h), φ_i = ¼ (1 + x_i x / h²)(1 + y_i y / h²).
    """
    d = np.abs(np.asarray(positions, dtype=float) - np.asarray(p, dtype=float)[None, :2]) / (2.0 * half_pitch)
    return np.prod(np.clip(1.0 - d, 0.0, None), axis=1)


def _chip_kernel():
    """The chip's compiled kernels (:mod:`._chip_kernel`), imported on first use (numba's
    import is paid only by a compiled run)."""
    return importlib.import_module("._chip_kernel", __package__)


def solve_box_friction(W: np.ndarray, w_free: np.ndarray, bound: np.ndarray, lam0: np.ndarray | None = None,
                       tol: float = 1e-12, max_iter: int = 500, compiled: bool | None = None) -> np.ndarray:
    """λ (k,) of the box-constrained linear complementarity problem of one implicit step with
    Coulomb friction at k contacts: with slips w = w_free − W λ (W symmetric positive
    semi-definite, positive diagonal) find |λ_i| ≤ b_i with

        |λ_i| < b_i ⇒ w_i = 0,    λ_i = b_i ⇒ w_i ≥ 0,    λ_i = −b_i ⇒ w_i ≤ 0,

    i.e. λ_i ∈ b_i Sign(w_i), the set-valued Coulomb law (Murphey 2006, Fig. 2(a)). These are
    the optimality conditions of min ½ λᵀWλ − λᵀ w_free over the box; solved by projected
    Gauss–Seidel from ``lam0`` (the previous step's λ), which converges for W ⪰ 0 with a
    positive diagonal. The slips w are unique even where λ is not (W singular: more
    contacts than degrees of freedom).

    compiled: the sweeps by the compiled kernel (:func:`._chip_kernel.box_friction`, the
    same operations in the same order, so the same λ bit for bit; None: when numba is
    installed, :mod:`forcecontrol.robots.compiled`), False: in plain Python floats."""
    k = w_free.size
    lam = np.zeros(k) if lam0 is None else np.clip(lam0, -bound, bound)
    wf = w_free.tolist()
    scale = tol * (1.0 + max(abs(x) for x in wf))
    if use_compiled(compiled):
        lam = np.array(lam, dtype=float)  # a contiguous copy, swept in place
        _chip_kernel().box_friction(np.ascontiguousarray(W, dtype=float), np.ascontiguousarray(w_free, dtype=float),
                                    np.ascontiguousarray(bound, dtype=float), lam, scale, max_iter)
        return lam
    Wl = W.tolist()
    b = bound.tolist()
    lm = lam.tolist()
    diag = [Wl[i][i] for i in range(k)]
    for _ in range(max_iter):
        change = 0.0
        for i in range(k):
            row = Wl[i]
            # Σ_j W_ij λ_j, left to right (an explicit loop, not sum(): Python 3.12's sum()
            # of floats is compensated, and the compiled sweep adds as this loop does)
            acc = 0.0
            for w_ij, lam_j in zip(row, lm):
                acc += w_ij * lam_j
            wi = wf[i] - acc
            new = lm[i] + wi / diag[i]
            new = b[i] if new > b[i] else (-b[i] if new < -b[i] else new)
            change = max(change, abs(new - lm[i]) * diag[i])
            lm[i] = new
        if change <= scale:
            break
    return np.array(lm)


class SupportedChip:
    """The chip on an :class:`ActuatorArray` (e.g. :meth:`ActuatorArray.alternating_lattice`)
    whose contacts carry its weight, simulated by implicit time stepping.

    Model (module docstring for the kinematics): support i carries N_i = m g φ_i(x, y)
    (:func:`support_weights`); only loaded actuators (N_i > 0) touch the chip. A loaded
    actuator i implements its velocity command v̄_i [m/s] by eq. 9, u_i = −K (v_i − v̄_i)
    [N] along e_i, and is a lateral frictional contact with the law τ(w_i; N_i)
    (Fig. 2: Coulomb level μ N_i, linear viscous part F_v w_i, static limit μ_s N_i).

    Time stepping (a Moreau–Jean scheme, first order): over a step h [s] from (q_k, q̇_k),
    with the actuator loop and the viscous term taken at the end-of-step velocity,

        M (q̇⁺ − q̇_k) = h [Aᵀ(−K (A q̇⁺ − v̄)) − Bᵀ(F_v B q̇⁺ + λ)],    λ_i ∈ c_i Sign(B_i q̇⁺),
        q_{k+1} = q_k + h q̇⁺,

    A, B the axial and lateral Jacobians at q_k restricted to the loaded contacts. The
    Coulomb part is solved exactly as a box LCP (:func:`solve_box_friction`): a contact
    sticks (w_i = 0) while its friction is inside the bound, and sticking needs no event
    detection and cannot chatter. Stiction (μ_s > μ): the bound is c_i = μ_s N_i for a
    contact that stuck in the previous step and μ N_i for one that slipped, the usual
    treatment of a static coefficient in time stepping. The friction law's viscous part must
    be linear (δ = 1).

    array: the actuators; mass m [kg]; inertia J [kg m²]; friction: the lateral law
    (:class:`~forcecontrol.environments.friction.SetValuedFriction`) or None;
    gravity: g [m/s²]; K: eq. 9's gain [N s/m]; half_pitch: h of the lattice [m];
    clamp_to_supports: see :meth:`normal_forces`;
    normal_force: None (the contacts carry the weight, as above), or a fixed normal force
    [N] at every contact of the array, whatever the pose (gravity then does not enter);
    load: the total normal load W [N] the supports share, N_i = W φ_i (default m g): a
    quasi-static chip (m, J → 0) pressed by the load of the paper's m = 1 kg chip;
    compiled: the friction LCP's sweeps by the compiled kernel (:func:`solve_box_friction`;
    None: when numba is installed; False: in plain Python floats), the same numbers.
    """

    def __init__(self, array: ActuatorArray, mass: float, inertia: float, friction, gravity: float = 9.81,
                 K: float = 10.0, half_pitch: float = 1.0, clamp_to_supports: bool = False,
                 normal_force: float | None = None, load: float | None = None, compiled: bool | None = None) -> None:
        from ..environments.friction import SetValuedFriction

        if not isinstance(array, ActuatorArray):
            raise ConfigError(f"chip.array: expected an ActuatorArray, got {type(array).__name__}")
        if friction is not None:
            if not isinstance(friction, SetValuedFriction):
                raise ConfigError(f"chip.friction: expected a SetValuedFriction or None, got {type(friction).__name__}")
            if friction.F_v != 0.0 and friction.delta != 1.0:
                raise ConfigError(f"chip.friction.delta: the time stepping needs a linear viscous part (δ = 1), got {friction.delta}")
        self.array = array
        self.mass = positive(mass, "chip.mass")
        self.inertia = positive(inertia, "chip.inertia")
        self.gravity = positive(gravity, "chip.gravity")
        self.K = positive(K, "chip.K")
        self.half_pitch = positive(half_pitch, "chip.half_pitch")
        self.friction = friction
        self.clamp_to_supports = bool(clamp_to_supports)
        self.normal_force = None if normal_force is None else positive(normal_force, "chip.normal_force")
        self.load = self.mass * self.gravity if load is None else positive(load, "chip.load")
        self._compiled = use_compiled(compiled, "chip.compiled")
        self.M = np.diag([self.mass, self.mass, self.inertia])
        self._box = (array.positions.min(axis=0), array.positions.max(axis=0))
        self._box_floats = (tuple(self._box[0].tolist()), tuple(self._box[1].tolist()))
        self._positions_floats = tuple(tuple(p) for p in array.positions.tolist())

    def normal_forces(self, q) -> np.ndarray:
        """(n,) N_i [N] at the chip pose q (x, y, θ): W φ_i(x, y) (W = ``load``, m g by default); with
        ``clamp_to_supports`` the weights are taken at (x, y) clamped into the bounding box
        of the supports (the 2 × 2 array: the central cell), so that the modelled contacts
        stay loaded, Σ N_i = W, when the centre of mass is outside it. With a fixed
        ``normal_force`` every contact carries it."""
        if self.normal_force is not None:
            return np.full(self.array.n, self.normal_force)
        p = np.asarray(q, dtype=float)[:2]
        if self.array.n <= _FEW_SUPPORTS:  # the same operations in plain floats (called every step)
            return np.array(self.normal_force_list(float(p[0]), float(p[1])))
        if self.clamp_to_supports:
            p = np.clip(p, self._box[0], self._box[1])
        return self.load * support_weights(self.array.positions, p, self.half_pitch)

    @property
    def has_float_normal_forces(self) -> bool:
        """Whether :meth:`normal_force_list` gives :meth:`normal_forces` (a fixed normal
        force, or at most ``_FEW_SUPPORTS`` supports, whose weights are taken in plain floats)."""
        return self.normal_force is not None or self.array.n <= _FEW_SUPPORTS

    def normal_force_list(self, x: float, y: float) -> list[float]:
        """:meth:`normal_forces` at a centre of mass (x, y) [m] as a list of floats [N], for
        the callers that step in plain floats (:class:`~.reduced_chip.ReducedChip`); the same
        operations, so the same numbers, where :attr:`has_float_normal_forces`."""
        if self.normal_force is not None:
            return [self.normal_force] * self.array.n
        if not self.has_float_normal_forces:
            return self.normal_forces((x, y, 0.0)).tolist()
        if self.clamp_to_supports:
            (x0, y0), (x1, y1) = self._box_floats
            x, y = min(max(x, x0), x1), min(max(y, y0), y1)
        two_h, load = 2.0 * self.half_pitch, self.load
        return [load * (max(1.0 - abs(px - x) / two_h, 0.0) * max(1.0 - abs(py - y) / two_h, 0.0))
                for px, py in self._positions_floats]

    def step(self, q: np.ndarray, qd: np.ndarray, v_bar: np.ndarray, h: float, stuck: np.ndarray, lam0: np.ndarray):
        """One step of the scheme (class docstring). Returns (q⁺, q̇⁺, u (n,), v (n,), f (n,),
        w (n,), λ (n,), loaded (n,) bool): actuator forces [N] and velocities v = A(q_k) q̇⁺
        [m/s], lateral friction forces f = F_v w + λ [N] (the chip feels −f_i n_i), lateral
        slips w = B(q_k) q̇⁺ [m/s]."""
        N = self.normal_forces(q)
        on = N > 0.0
        A_all, B_all = self.array.jacobians(q)
        A, B = A_all[on], B_all[on]
        K = self.K
        H = self.M + h * K * (A.T @ A)
        r = self.M @ qd + h * K * (A.T @ v_bar[on])
        lam = np.zeros(self.array.n)
        if self.friction is not None and self.friction.F_v:
            H = H + h * self.friction.F_v * (B.T @ B)
        if self.friction is not None:
            # H = M + h K AᵀA (+ h F_v BᵀB) is SPD: one Cholesky solve for H⁻¹Bᵀ and H⁻¹r
            X = spd_solve(H, np.column_stack([B.T, r]), "H = M + h K AᵀA")
            HB, qd_free = X[:, :-1], X[:, -1]
            bound = np.where(stuck[on], self.friction.mu_s, self.friction.mu) * N[on]
            lam_on = solve_box_friction(h * (B @ HB), B @ qd_free, bound, lam0[on], compiled=self._compiled)
            qd_new = qd_free - h * (HB @ lam_on)
            lam[on] = lam_on
        else:
            qd_new = np.linalg.solve(H, r)
        w = np.where(on, B_all @ qd_new, 0.0)
        v = A_all @ qd_new
        u = np.where(on, -K * (v - v_bar), 0.0)
        f = lam + (self.friction.F_v * w if self.friction is not None else 0.0)
        return q + h * qd_new, qd_new, u, v, f, w, lam, on

    def simulate(self, q0, qd0, duration: float, command: Callable[[float, np.ndarray, np.ndarray], np.ndarray],
                 *, dt: float = 1e-3, control_period: float = 0.01, log_every: int = 10,
                 slip_tol: float = 1e-9) -> ArrayTrajectory:
        """Time-step from (q0, q̇0) for ``duration`` [s]. ``command(t_k, q, q̇) -> v̄ (n,)``
        [m/s] is called every ``control_period`` [s] (a whole number of steps dt [s]) and
        held in between (zero-order hold). Logged every ``log_every`` steps; ``modes`` are
        0 where a loaded contact sticks (|w_i| ≤ slip_tol (1 + |q̇|∞) [m/s]), ±1 where it
        slips, and 2 where the support carries no load."""
        q = as_vector(q0, 3, "q0")
        qd = as_vector(qd0, 3, "qd0")
        duration, dt = positive(duration, "duration"), positive(dt, "dt")
        per = int(round(positive(control_period, "control_period") / dt))
        if per < 1 or abs(per * dt - control_period) > 1e-9 * control_period:
            raise ConfigError(f"control_period: expected a whole number of steps dt = {dt}, got {control_period}")
        steps = int(round(duration / dt))
        n = self.array.n
        stuck = np.ones(n, dtype=bool)
        lam = np.zeros(n)
        work = diss = 0.0
        rows: list = []
        events: list = []
        modes_prev = None
        v_bar = np.zeros(n)
        A0, B0 = self.array.jacobians(q)
        rows.append((0.0, q.copy(), qd.copy(), np.zeros(n), A0 @ qd, B0 @ qd, np.zeros(n), np.full(n, 2), 0.0, 0.0))
        for k in range(steps):
            t = k * dt
            if k % per == 0:
                v_bar = np.asarray(command(t, q.copy(), qd.copy()), dtype=float)
                if v_bar.shape != (n,) or not np.all(np.isfinite(v_bar)):
                    raise SimulationDiverged(t, "velocity commands", f"expected {n} finite commands, got {v_bar}")
            q, qd, u, v, f, w, lam, on = self.step(q, qd, v_bar, dt, stuck, lam)
            if not (np.all(np.isfinite(q)) and np.all(np.isfinite(qd))):
                raise SimulationDiverged(t + dt, "chip state", "non-finite pose or velocity")
            # stick is decided on the slip, which is unique (λ is not when contacts are redundant)
            stuck = on & (np.abs(w) <= slip_tol * (1.0 + float(np.max(np.abs(qd))))) if self.friction else np.zeros(n, bool)
            work += dt * float(u @ v)
            diss += dt * float(f @ w)
            modes = np.where(~on, 2, np.where(stuck, STICK, np.sign(w).astype(int)))
            if modes_prev is not None:
                for i in np.flatnonzero(modes != modes_prev):
                    events.append((t + dt, int(i), int(modes_prev[i]), int(modes[i])))
            modes_prev = modes
            if (k + 1) % log_every == 0:
                rows.append((t + dt, q.copy(), qd.copy(), u, v, w, f, modes, work, diss))
        return ArrayTrajectory(
            t=np.array([r[0] for r in rows]), q=np.array([r[1] for r in rows]), qd=np.array([r[2] for r in rows]),
            u=np.array([r[3] for r in rows]), v=np.array([r[4] for r in rows]), w=np.array([r[5] for r in rows]),
            f=np.array([r[6] for r in rows]), modes=np.array([r[7] for r in rows]),
            work=np.array([r[8] for r in rows]), dissipation=np.array([r[9] for r in rows]), events=events,
        )


def true_sigma(modes: np.ndarray) -> np.ndarray:
    """(T,) the contact state σ of Table I from the modes (T, 4) of :meth:`ActuatorArray.murphey_2x2`:
    σ = i + 1 when exactly contact i sticks and the other three slip, 0 otherwise (all slip,
    more than one contact sticks, or a contact is unloaded: mode 2 of :class:`SupportedChip`).
    For :meth:`ActuatorArray.alternating_lattice` pass the first four columns."""
    modes = np.asarray(modes)
    if modes.ndim != 2 or modes.shape[1] != 4:
        raise ShapeError(f"modes: expected a (T, 4) array of the 2 x 2 array's modes, got shape {modes.shape}")
    stuck = modes == STICK
    one = (stuck.sum(axis=1) == 1) & ((np.abs(modes) == 1).sum(axis=1) == 3)
    return np.where(one, np.argmax(stuck, axis=1) + 1, 0)


__all__ = ["ActuatorArray", "ChipOnArray", "SupportedChip", "ArrayTrajectory", "support_weights", "solve_box_friction", "true_sigma", "STICK"]
