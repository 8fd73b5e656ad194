"""Desired motion and wrench as functions of time, built from scalar profiles.

Each trajectory is frozen data: an origin plus a sum of terms ``direction · s(t)``, with s a
:mod:`forcecontrol.profiles` profile (hold, ramp, trapezoidal velocity, quintic, sine, step,
sampled). A straight line from a to b is ``origin = a`` and one term ``(b − a, Quintic(1, T))``.
"""

from __future__ import annotations

from dataclasses import dataclass
from typing import Sequence, Tuple

import numpy as np

from .._validation import as_vector
from ..control.signals import Reference
from ..errors import ConfigError
from ..profiles import Profile
from ..spatial import exp_so3

Term = Tuple[Tuple[float, ...], Profile]


def _check_terms(terms, size: int, field: str) -> tuple:
    out = []
    for i, term in enumerate(terms):
        try:
            direction, profile = term
        except (TypeError, ValueError):
            raise ConfigError(f"{field}[{i}]: expected (direction, profile), got {term!r}") from None
        if not isinstance(profile, Profile):
            raise ConfigError(f"{field}[{i}]: expected a Profile, got {type(profile).__name__}")
        out.append((as_vector(direction, size, f"{field}[{i}] direction"), profile))
    return tuple(out)


class _Sum:
    """x(t) = origin + Σ d_i s_i(t), with its first two derivatives."""

    def __init__(self, origin, terms, size: int, field: str) -> None:
        self.origin = as_vector(origin, size, f"{field}.origin")
        self.terms = _check_terms(terms, size, f"{field}.terms")
        self.size = size
        # the rows (x, ẋ, ẍ) at the start of each sum: the origin and zeros
        self._start = np.zeros((3, size))
        self._start[0] = self.origin
        # without terms the sum is constant: the same read-only rows at every t
        constant = self._start.copy()
        constant.flags.writeable = False
        self._constant = (constant[0], constant[1], constant[2])

    def __call__(self, t: float) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
        """(x, ẋ, ẍ) at t: rows of one (3, size) array, the origin and zeros with each term's
        ``d s``, ``d ṡ``, ``d s̈`` added in the order of the terms (without terms, the same
        read-only rows at every t)."""
        if not self.terms:
            return self._constant
        out: np.ndarray | None = None
        for d, prof in self.terms:
            step = np.array(prof(t), dtype=float).reshape(3, 1) * d  # rows d s, d ṡ, d s̈
            if out is None:
                out = step
                out += self._start  # start + step, the same floats as step + start
            else:
                out += step
        assert out is not None
        return out[0], out[1], out[2]

    def rows(self, times: Sequence[float]) -> tuple[Sequence[np.ndarray], Sequence[np.ndarray], Sequence[np.ndarray]]:
        """(x, ẋ, ẍ) at each of ``times``, each an (m, size) array whose row k is what
        ``self(times[k])`` gives, bit for bit: the same products and sums, for all m at once
        (without terms, the same read-only rows m times)."""
        if not self.terms:
            x, xd, xdd = self._constant
            m = len(times)
            return [x] * m, [xd] * m, [xdd] * m
        out: np.ndarray | None = None
        for d, prof in self.terms:
            samples = np.array([prof(t) for t in times], dtype=float)  # (m, 3): s, ṡ, s̈
            step = samples.T[:, :, None] * d  # (3, m, size): d s, d ṡ, d s̈
            if out is None:
                out = step
                out += self._start[:, None, :]
            else:
                out += step
        assert out is not None
        return out[0], out[1], out[2]


@dataclass(frozen=True)
class ReferencePlan:
    """The whole reference of a scenario, as data.

    position_origin, position_terms: p_d(t) = origin + Σ d_i s_i(t) [m], in W.
    R0: (3, 3) orientation at t = 0; orientation_terms: R_d(t) = exp(Σ a_i s_i(t)) R0, each a_i
        a (3,) axis in W and s_i an angle profile [rad].
    wrench_origin, wrench_terms: h_d(t) [N, N m] in W, likewise.
    joint_origin, joint_terms: q_d(t) [rad], or joint_origin None for an operational task.
    """

    position_origin: Sequence[float] = (0.0, 0.0, 0.0)
    position_terms: Tuple[Term, ...] = ()
    R0: Sequence[Sequence[float]] = ((1.0, 0.0, 0.0), (0.0, 1.0, 0.0), (0.0, 0.0, 1.0))
    orientation_terms: Tuple[Term, ...] = ()
    wrench_origin: Sequence[float] = (0.0,) * 6
    wrench_terms: Tuple[Term, ...] = ()
    joint_origin: Sequence[float] | None = None
    joint_terms: Tuple[Term, ...] = ()


class ReferenceGenerator:
    """Samples a :class:`ReferencePlan` into :class:`~forcecontrol.control.Reference`."""

    def __init__(self, plan: ReferencePlan) -> None:
        self.plan = plan
        self._p = _Sum(plan.position_origin, plan.position_terms, 3, "reference.position")
        self._w = _Sum(plan.wrench_origin, plan.wrench_terms, 6, "reference.wrench")
        self._rot = _Sum(np.zeros(3), plan.orientation_terms, 3, "reference.orientation")
        R0 = np.asarray(plan.R0, dtype=float)
        if R0.shape != (3, 3) or not np.allclose(R0 @ R0.T, np.eye(3), atol=1e-9) or np.linalg.det(R0) < 0:
            raise ConfigError(f"reference.R0: expected a (3, 3) rotation matrix, got {R0.tolist()}")
        self._R0 = R0
        if plan.joint_origin is None:
            if plan.joint_terms:
                raise ConfigError("reference.joint_terms: given without reference.joint_origin")
            self._q = None
        else:
            n = len(plan.joint_origin)
            self._q = _Sum(plan.joint_origin, plan.joint_terms, n, "reference.joint")
        # Orientation terms must share one axis for ω = a ṡ to be exact; check it.
        axes = [d / np.linalg.norm(d) for d, _ in self._rot.terms if np.linalg.norm(d) > 0]
        if any(abs(abs(a @ axes[0]) - 1.0) > 1e-12 for a in axes[1:]):
            raise ConfigError("reference.orientation_terms: all terms must rotate about one axis")

    def __call__(self, t: float) -> Reference:
        p, v, a = self._p(t)
        h, hd, _ = self._w(t)
        r, w, wd = self._rot(t)
        R = exp_so3(r) @ self._R0 if self._rot.terms else self._R0
        if self._q is None:
            return Reference(p_d=p, v_d=v, a_d=a, R_d=R, w_d=w, wd_d=wd, h_d=h, hd_d=hd)
        q, qd, qdd = self._q(t)
        return Reference(p_d=p, v_d=v, a_d=a, R_d=R, w_d=w, wd_d=wd, h_d=h, hd_d=hd, q_d=q, qd_d=qd, qdd_d=qdd)

    def samples(self, times: Sequence[float]) -> list[Reference]:
        """The references at each of ``times`` [s]: ``[self(t) for t in times]`` bit for bit,
        the sums' products and additions done for all of them at once (row k of each array
        is the reference at ``times[k]``)."""
        P, V, A = self._p.rows(times)
        H, HD, _ = self._w.rows(times)
        r, W, WD = self._rot.rows(times)
        m = len(times)
        Rs = [exp_so3(r[k]) @ self._R0 for k in range(m)] if self._rot.terms else [self._R0] * m
        if self._q is None:
            return [Reference(p_d=P[k], v_d=V[k], a_d=A[k], R_d=Rs[k], w_d=W[k], wd_d=WD[k], h_d=H[k], hd_d=HD[k])
                    for k in range(m)]
        Q, QD, QDD = self._q.rows(times)
        return [Reference(p_d=P[k], v_d=V[k], a_d=A[k], R_d=Rs[k], w_d=W[k], wd_d=WD[k], h_d=H[k], hd_d=HD[k],
                          q_d=Q[k], qd_d=QD[k], qdd_d=QDD[k]) for k in range(m)]

    def arrays(self, times: Sequence[float]) -> dict[str, np.ndarray]:
        """The references at each of ``times`` [s] as arrays of one row per time, by the
        :class:`~forcecontrol.control.Reference` field they fill: p_d, v_d, a_d, w_d, wd_d
        (m, 3), h_d, hd_d (m, 6), R_d (m, 3, 3), and q_d, qd_d, qdd_d (m, n) with a joint
        reference; row k is :meth:`samples`' reference at ``times[k]`` bit for bit, without
        its objects (for a compiled loop that reads them all)."""
        P, V, A = self._p.rows(times)
        H, HD, _ = self._w.rows(times)
        r, W, WD = self._rot.rows(times)
        m = len(times)
        R = (np.array([exp_so3(r[k]) @ self._R0 for k in range(m)]).reshape(m, 3, 3) if self._rot.terms
             else np.repeat(self._R0[None], m, axis=0))
        out = {"p_d": P, "v_d": V, "a_d": A, "R_d": R, "w_d": W, "wd_d": WD, "h_d": H, "hd_d": HD}
        if self._q is not None:
            out["q_d"], out["qd_d"], out["qdd_d"] = self._q.rows(times)
        return {name: np.asarray(x, dtype=float) for name, x in out.items()}
