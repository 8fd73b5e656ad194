"""Stability maps of a force loop: closed-loop stability over a grid of contact stiffness ×
a second parameter (a sensor delay, or a gain), with the boundary between the stable and the
unstable region, and their figure.

A map is built from a function that returns the open loop L (a SISO python-control system,
broken at the force error; its unity negative feedback closed loop ``control.feedback(L, 1)``
is the force loop) for a stiffness k [N/m] and the second parameter p. A grid point is stable
when every closed-loop pole is in the open left half plane (continuous L) or inside the unit
circle (discrete L): the criterion of
:func:`~forcecontrol.analysis.linear_models.loop_margins`' ``stable``, computed here from the
closed loop's poles alone (:func:`closed_loop_stable`: one eigenvalue problem, where the
margins solve several polynomial problems and check the closed loop at many gains) so that a
map of several hundred points stays cheap. The exact margins
(:func:`~forcecontrol.analysis.linear_models.loop_margins`) are computed at the operating
point.

Delay. The simulator delays a sensor reading by whole control periods
(:class:`~forcecontrol.sim.sensors.ForceSensorSpec` ``delay_samples``, a delay line clocked by
the controller) and the controller holds its command over the period. A delay of d periods
of T is therefore put into a continuous model as its zero-order-hold discretisation at T
times z⁻ᵈ (:func:`with_sensor_delay`): exact for a loop whose only dynamics between the
held command and the sampled force are the continuous plant (a static force gain), and the
sampled-data reading of the others (a controller's own continuous dynamics, such as an
integral, are then discretised with the plant). A Padé approximant of e^{−sdT} would leave the
sampling out and approximate the delay too; z⁻ᵈ is exact for whole periods.
"""

from __future__ import annotations

import math
import textwrap
from dataclasses import dataclass, field
from typing import TYPE_CHECKING, Callable, Sequence

import numpy as np

from .._validation import positive
from ..errors import ConfigError
from .linear_models import loop_margins

if TYPE_CHECKING:  # pragma: no cover - python-control is imported where a function needs it
    import control as ct

#: bisection steps on log k between a stable and an unstable grid point: the boundary to
#: 2⁻⁶ of a grid cell
BOUNDARY_BISECTIONS = 6


def _state_space(L: ct.LTI) -> tuple[np.ndarray, np.ndarray, np.ndarray, float]:
    """(A, B, C, D) of the SISO L as arrays; a transfer function in controllable canonical
    form (numerator and denominator normalised by the leading denominator coefficient)."""
    import control as ct

    if isinstance(L, ct.TransferFunction):
        num = np.atleast_1d(np.asarray(L.num[0][0], dtype=float))
        den = np.atleast_1d(np.asarray(L.den[0][0], dtype=float))
        den = den[np.flatnonzero(den)[0]:]  # (np.trim_zeros is slow on short arrays)
        num, den = num / den[0], den / den[0]
        n = den.size - 1
        nonzero = np.flatnonzero(num)
        if nonzero.size and num.size - nonzero[0] > n + 1:
            raise ConfigError(f"L: expected a proper transfer function, got numerator degree > {n}")
        num = np.concatenate([np.zeros(n + 1 - num.size), num]) if num.size < n + 1 else num[-(n + 1):]
        D = float(num[0])
        A = np.zeros((n, n))
        if n:
            A[0, :] = -den[1:]
            A[1:, :-1] = np.eye(n - 1)
        B = np.zeros((n, 1))
        if n:
            B[0, 0] = 1.0
        C = (num[1:] - D * den[1:]).reshape(1, n)
        return A, B, C, D
    return (np.asarray(L.A, dtype=float), np.asarray(L.B, dtype=float).reshape(-1, 1),
            np.asarray(L.C, dtype=float).reshape(1, -1), float(np.asarray(L.D, dtype=float).ravel()[0]))


def _zoh(A: np.ndarray, B: np.ndarray, dt: float) -> tuple[np.ndarray, np.ndarray]:
    """Zero-order-hold discretisation: Φ = e^{A T}, Γ = ∫₀ᵀ e^{A τ} dτ B (one matrix exponential)."""
    n = A.shape[0]
    M = np.zeros((n + 1, n + 1))
    M[:n, :n], M[:n, n:] = A * dt, B * dt
    E = _expm(M)
    return E[:n, :n], E[:n, n:]


def _expm(M: np.ndarray) -> np.ndarray:
    """e^M of a small matrix by scaling and squaring: M/2^j with ‖M/2^j‖₁ ≤ 1/4, its Taylor
    series to order 13 (truncation below 1e-19 relative), squared j times. (scipy's Padé
    ``expm`` costs ~100 times more on the 3×3 to 12×12 matrices of a map.)"""
    norm = float(np.abs(M).sum(axis=0).max()) if M.size else 0.0
    if not math.isfinite(norm):
        raise ConfigError(f"L: expected finite coefficients, got a state matrix of norm {norm}")
    j = max(0, math.ceil(math.log2(norm / 0.25))) if norm > 0.25 else 0
    X = M / 2.0 ** j
    E = term = np.eye(M.shape[0])
    for i in range(1, 14):
        term = term @ X / i
        E = E + term
    for _ in range(j):
        E = E @ E
    return E


def _closed_loop_matrix(A: np.ndarray, B: np.ndarray, C: np.ndarray, D: float, delay_samples: int) -> np.ndarray:
    """The state matrix of u = −y delayed by d samples around x⁺ = A x + B u, y = C x + D u
    (discrete), with the delay line's states w₁..w_d (w₁⁺ = y, wᵢ₊₁⁺ = wᵢ, u = −w_d); d = 0:
    A − B C / (1 + D)."""
    n, d = A.shape[0], delay_samples
    if d == 0:
        if 1.0 + D == 0.0:
            raise ConfigError("L: expected 1 + L(∞) ≠ 0 (an algebraic loop of unity feedback), got D = −1")
        return A - B @ C / (1.0 + D)
    M = np.zeros((n + d, n + d))
    M[:n, :n] = A
    M[:n, n + d - 1] = -B[:, 0]
    M[n, :n] = C[0]
    M[n, n + d - 1] = -D
    for i in range(1, d):
        M[n + i, n + i - 1] = 1.0
    return M


def closed_loop_stable(L: ct.LTI, delay_samples: int = 0, dt: float | None = None) -> bool:
    """Whether the unity negative feedback closed loop of L (times z⁻ᵈ) is stable: every pole
    in the open left half plane (continuous L, d = 0), or inside the unit circle.

    L: a SISO python-control system; delay_samples d [control periods] ≥ 0; dt [s] the
    period: the discretisation period of a continuous L with d > 0 (zero-order hold, see the
    module docstring), ignored for a discrete L (its own period)."""
    import control as ct

    if not isinstance(L, ct.LTI) or L.ninputs != 1 or L.noutputs != 1:
        raise ConfigError(f"L: expected a SISO python-control system, got {L!r}")
    d = _delay(delay_samples)
    A, B, C, D = _state_space(L)
    continuous = ct.isctime(L, strict=True)
    if continuous and d == 0:
        if 1.0 + D == 0.0:
            raise ConfigError("L: expected 1 + L(∞) ≠ 0 (an algebraic loop of unity feedback), got D = −1")
        poles = np.linalg.eigvals(A - B @ C / (1.0 + D)) if A.size else np.zeros(0)
        return bool(np.all(poles.real < 0.0))
    if continuous:
        if dt is None:
            raise ConfigError("dt: expected the control period [s] to discretise a continuous L with a delay, got None")
        A, B = _zoh(A, B, positive(dt, "dt"))
    M = _closed_loop_matrix(A, B, C, D, d)
    return bool(np.all(np.abs(np.linalg.eigvals(M)) < 1.0)) if M.size else True


def with_sensor_delay(L: ct.LTI, delay_samples: int, dt: float | None = None) -> ct.StateSpace:
    """L(z) z⁻ᵈ as a discrete state-space system: a discrete L delayed by d of its periods;
    a continuous L discretised with a zero-order hold at dt [s] first (the module docstring
    says why). Its unity-feedback closed loop is the one :func:`closed_loop_stable` judges."""
    import control as ct

    d = _delay(delay_samples)
    A, B, C, D = _state_space(L)
    if ct.isctime(L, strict=True):
        if dt is None:
            raise ConfigError("dt: expected the control period [s] to discretise a continuous L, got None")
        period = positive(dt, "dt")
        A, B = _zoh(A, B, period)
    else:
        period = float(L.dt)
    n = A.shape[0]
    if d == 0:
        return ct.ss(A, B, C, D, period)
    Ad = np.zeros((n + d, n + d))
    Ad[:n, :n] = A
    Ad[n, :n] = C[0]
    for i in range(1, d):
        Ad[n + i, n + i - 1] = 1.0
    Bd = np.zeros((n + d, 1))
    Bd[:n] = B
    Bd[n, 0] = D
    Cd = np.zeros((1, n + d))
    Cd[0, -1] = 1.0
    return ct.ss(Ad, Bd, Cd, np.zeros((1, 1)), period)


def _delay(d) -> int:
    if isinstance(d, bool) or not isinstance(d, (int, np.integer)) or d < 0:
        raise ConfigError(f"delay_samples: expected a whole number of control periods ≥ 0, got {d!r}")
    return int(d)


@dataclass(frozen=True)
class StabilityMap:
    """Closed-loop stability of a force loop over stiffness × a second parameter.

    stiffness (n,) [N/m], increasing; second (m,) the second parameter, increasing, in
    ``second_label``'s unit; stable (m, n) bool, ``stable[i, j]`` at (second[i],
    stiffness[j]); boundary (m,) [N/m]: for each second[i], the stiffness at which the loop
    turns unstable at the upper end of the row's first stable stretch (bisected on log k to
    :data:`BOUNDARY_BISECTIONS` halvings of a grid cell; nan where the row has none: stable to
    the grid's largest stiffness, or nowhere stable); lower_boundary (m,) [N/m]: the lower end
    of that stretch, where a conditionally stable loop (one with a gain reduction margin)
    becomes stable as the stiffness grows (nan: stable from the grid's smallest);
    operating_point (k [N/m], p) the scenario's, or None; operating_margins: the exact margins
    (:func:`~forcecontrol.analysis.linear_models.loop_margins`) of L there, or None;
    description: what is mapped (the model), for the figure."""

    stiffness: np.ndarray
    second: np.ndarray
    second_label: str
    stable: np.ndarray
    boundary: np.ndarray
    operating_point: tuple[float, float] | None = None
    operating_margins: object | None = None
    description: str = ""
    log_second: bool = True
    stable_at: Callable[[float, float], bool] | None = field(default=None, repr=False, compare=False)
    lower_boundary: np.ndarray | None = None

    def boundary_at(self, second: float) -> float:
        """The boundary stiffness [N/m] for one of the grid's ``second`` values (nan: none)."""
        i = int(np.argmin(np.abs(self.second - second)))
        if not math.isclose(float(self.second[i]), float(second), rel_tol=1e-9, abs_tol=1e-12):
            raise ConfigError(f"second: expected one of the map's values {self.second.tolist()}, got {second!r}")
        return float(self.boundary[i])


def stability_map(
    stable_at: Callable[[float, float], bool],
    stiffness: Sequence[float] | np.ndarray,
    second: Sequence[float] | np.ndarray,
    *,
    second_label: str,
    operating_point: tuple[float, float] | None = None,
    operating_loop: ct.LTI | None = None,
    description: str = "",
    log_second: bool = True,
) -> StabilityMap:
    """Evaluate ``stable_at(k, p)`` (the closed loop's stability at stiffness k [N/m] and p)
    over the grid stiffness × second, and the boundary along each row (see
    :class:`StabilityMap`). operating_loop: L at the operating point, whose exact margins are
    kept. :func:`gain_map`, :func:`delay_map` and :func:`proportional_map` build ``stable_at``
    from open loops."""
    k = np.asarray(stiffness, dtype=float)
    p = np.asarray(second, dtype=float)
    if k.ndim != 1 or k.size < 2 or np.any(~np.isfinite(k)) or np.any(k <= 0.0) or np.any(np.diff(k) <= 0.0):
        raise ConfigError(f"stiffness: expected at least two increasing positive stiffnesses [N/m], got {k.tolist()}")
    if p.ndim != 1 or p.size < 1 or np.any(~np.isfinite(p)) or np.any(np.diff(p) <= 0.0):
        raise ConfigError(f"second: expected increasing finite values, got {p.tolist()}")
    stable = np.array([[stable_at(float(kj), float(pi)) for kj in k] for pi in p], dtype=bool)
    boundary = np.full(p.size, np.nan)
    lower = np.full(p.size, np.nan)

    def bisect(good: float, bad: float, pi: float) -> float:
        good, bad = math.log(good), math.log(bad)
        for _ in range(BOUNDARY_BISECTIONS):
            mid = 0.5 * (good + bad)
            good, bad = (mid, bad) if stable_at(math.exp(mid), pi) else (good, mid)
        return math.exp(0.5 * (good + bad))

    for i, pi in enumerate(p):
        row = stable[i]
        if not np.any(row):
            continue
        first = int(np.flatnonzero(row)[0])  # the first stable stretch: from `first` to its end
        if first > 0:
            lower[i] = bisect(k[first], k[first - 1], float(pi))
        end = np.flatnonzero(~row[first:])
        if end.size:
            j = first + int(end[0])
            boundary[i] = bisect(k[j - 1], k[j], float(pi))
    margins = loop_margins(operating_loop) if operating_loop is not None else None
    return StabilityMap(k, p, second_label, stable, boundary, operating_point, margins, description, log_second,
                        stable_at, lower)


def gain_map(open_loop: Callable[[float, float], ct.LTI], stiffness: Sequence[float] | np.ndarray, gains: Sequence[float] | np.ndarray, *,
             second_label: str, operating_point: tuple[float, float] | None = None, description: str = "",
             delay_samples: int = 0, dt: float | None = None, log_second: bool = True) -> StabilityMap:
    """The map of ``open_loop(k, g)`` (L at stiffness k [N/m] and a parameter g, a gain or any
    parameter of the design) over stiffness × gains, optionally with a fixed sensor delay of
    ``delay_samples`` periods of dt [s]; log_second: g on a log axis in the figure."""
    d = _delay(delay_samples)
    op = open_loop(*operating_point) if operating_point is not None else None
    return stability_map(lambda k, g: closed_loop_stable(open_loop(k, g), d, dt), stiffness, gains,
                         second_label=second_label, operating_point=operating_point,
                         operating_loop=None if op is None else (with_sensor_delay(op, d, dt) if d else op),
                         description=description, log_second=log_second)


def delay_map(open_loop: Callable[[float], ct.LTI], stiffness: Sequence[float] | np.ndarray,
              delays: Sequence[int] | range, dt: float, *,
              operating_point: tuple[float, int] | None = None, description: str = "") -> StabilityMap:
    """The map of ``open_loop(k)`` (L at stiffness k [N/m], without delay) times z⁻ᵈ over
    stiffness × delays (whole control periods of dt [s]; a continuous L is discretised with a
    zero-order hold at dt, :func:`with_sensor_delay`). The discretisation is done once per
    stiffness."""
    import control as ct

    period = positive(dt, "dt")
    ds = [_delay(d) for d in delays]
    cache: dict[float, tuple[np.ndarray, np.ndarray, np.ndarray, float]] = {}

    def discrete(k: float) -> tuple[np.ndarray, np.ndarray, np.ndarray, float]:
        if k not in cache:
            L = open_loop(k)
            A, B, C, D = _state_space(L)
            if ct.isctime(L, strict=True):
                A, B = _zoh(A, B, period)
            cache[k] = (A, B, C, D)
        return cache[k]

    def stable_at(k: float, d: float) -> bool:
        A, B, C, D = discrete(k)
        M = _closed_loop_matrix(A, B, C, D, int(round(d)))
        return bool(np.all(np.abs(np.linalg.eigvals(M)) < 1.0)) if M.size else True

    op = None
    if operating_point is not None:
        op = with_sensor_delay(open_loop(operating_point[0]), _delay(operating_point[1]), period)
    return stability_map(stable_at, stiffness, [float(d) for d in ds],
                         second_label=f"sensor delay [control periods of {period * 1e3:g} ms]",
                         operating_point=None if operating_point is None else (float(operating_point[0]),
                                                                                float(operating_point[1])),
                         operating_loop=op, description=description, log_second=False)


def oscillation_growth(t: np.ndarray, signal: np.ndarray, start: float) -> float:
    """How a simulated force oscillation grows [1]: the largest sample-to-sample change of
    ``signal`` (T,) over the second half of [start, t[-1]] [s] divided by that over the first
    half. Below 1 the oscillation decays (a stable loop settling), above 1 it grows (an
    unstable loop); the first difference takes out a slow drift, so the ratio reads the
    oscillation's envelope."""
    t = np.asarray(t, dtype=float)
    x = np.asarray(signal, dtype=float)
    if t.ndim != 1 or x.shape != t.shape:
        raise ConfigError(f"signal: expected the shape of t {t.shape}, got {x.shape}")
    mid = 0.5 * (start + t[-1])
    dx = np.abs(np.diff(x))
    first, second = dx[(t[1:] >= start) & (t[1:] < mid)], dx[t[1:] >= mid]
    if first.size < 2 or second.size < 2:
        raise ConfigError(f"start: expected a window of several samples before t = {t[-1]:g} s, got start = {start!r}")
    return float(second.max() / first.max()) if first.max() > 0.0 else float("inf") if second.max() > 0.0 else 1.0


def proportional_map(reference_loop: Callable[[float], ct.LTI], k_ref: float, stiffness: Sequence[float] | np.ndarray,
                     second: Sequence[float] | np.ndarray, *, second_label: str,
                     operating_point: tuple[float, float] | None = None, description: str = "",
                     log_second: bool = True) -> StabilityMap:
    """The map of a loop in which the stiffness is a factor, ``L(k, p) = (k / k_ref) L_ref(p)``
    (a plant whose force is k times a displacement, and nothing else depending on k: the
    active observer's contact model, eq. 15's parallel loop), from ``reference_loop(p)`` =
    L_ref(p) at k_ref [N/m], built once per row; a grid point's closed loop is
    ``A − g B C / (1 + g D)`` with g = k / k_ref. The row's boundaries are then k_ref times
    the reference loop's gain margin and gain reduction margin."""
    import control as ct

    k0 = positive(k_ref, "k_ref")
    rows: dict[float, tuple[np.ndarray, np.ndarray, np.ndarray, float, bool]] = {}

    def row(p: float):
        if p not in rows:
            L = reference_loop(p)
            rows[p] = (*_state_space(L), bool(ct.isctime(L, strict=True)))
        return rows[p]

    def stable_at(k: float, p: float) -> bool:
        A, B, C, D, continuous = row(p)
        g = k / k0
        if 1.0 + g * D == 0.0:
            return False
        poles = np.linalg.eigvals(A - g * (B @ C) / (1.0 + g * D)) if A.size else np.zeros(0)
        return bool(np.all(poles.real < 0.0)) if continuous else bool(np.all(np.abs(poles) < 1.0))

    op = None
    if operating_point is not None:
        op = (operating_point[0] / k0) * reference_loop(operating_point[1])
    return stability_map(stable_at, stiffness, second, second_label=second_label, operating_point=operating_point,
                         operating_loop=op, description=description, log_second=log_second)


@dataclass(frozen=True)
class MapPoint:
    """A point of a map checked in simulation: stiffness k [N/m], the second parameter p, and
    ``simulated_stable`` (True: the simulation settled; False: it diverged or its oscillation
    grew; None: the point is checked by the test named in ``checked_by``, not in this figure)."""

    k: float
    p: float
    simulated_stable: bool | None = None
    checked_by: str = ""


@dataclass(frozen=True)
class MapPanel:
    """One map of a figure and what to draw on it: ``title``; ``analytic(second) → stiffness
    [N/m]``, a bound in closed form (dashed), with ``analytic_label``; ``points`` checked in
    simulation; ``operating_label`` for the operating point (the star)."""

    map: StabilityMap
    title: str
    analytic: Callable[[np.ndarray], np.ndarray] | None = None
    analytic_label: str = ""
    points: Sequence[MapPoint] = ()
    operating_label: str = "the scenario"


def plot_stability_map(m: StabilityMap, *, title: str, analytic: Callable[[np.ndarray], np.ndarray] | None = None,
                       analytic_label: str = "", points: Sequence[MapPoint] = (), caption: str = "",
                       operating_label: str = "the scenario"):
    """One map as a figure (:func:`plot_stability_maps` with one panel)."""
    return plot_stability_maps([MapPanel(m, title, analytic, analytic_label, tuple(points), operating_label)],
                               caption=caption)


def plot_stability_maps(panels: Sequence[MapPanel], *, caption: str = ""):
    """Maps as one figure, a panel each, stacked: the stable (green) and unstable (red) grid
    cells, the boundaries (black lines), the analytic bound if given (dashed), the operating
    point (star, with its exact gain margin) and the points checked in simulation (✓ stable,
    ✗ unstable in simulation; a circle (stable side) or a cross (unstable side) of the map
    where the check is a test's); under the axes each map's description and ``caption``; each
    legend beside its axes (a fixed place: matplotlib's "best" costs a tenth of a second per
    figure). Returns the matplotlib Figure."""
    import matplotlib

    matplotlib.use("Agg", force=False)
    import matplotlib.pyplot as plt
    from matplotlib.colors import ListedColormap
    from matplotlib.lines import Line2D
    from matplotlib.patches import Patch

    if not panels:
        raise ConfigError("panels: expected at least one map, got none")

    def edges(v: np.ndarray, log: bool) -> np.ndarray:
        x = np.log(v) if log else v
        if x.size == 1:
            e = np.array([x[0] - 0.5, x[0] + 0.5])
        else:
            mid = 0.5 * (x[1:] + x[:-1])
            e = np.concatenate([[2 * x[0] - mid[0]], mid, [2 * x[-1] - mid[-1]]])
        return np.exp(e) if log else e

    lines = [line for t in [p.map.description for p in panels] + [caption] if t for line in textwrap.wrap(t, 150)]
    height = 4.0 * len(panels) + 0.13 * len(lines)
    fig, axes = plt.subplots(len(panels), 1, figsize=(9.2, height), squeeze=False)
    for ax, panel in zip(axes[:, 0], panels):
        m = panel.map
        ax.pcolormesh(edges(m.stiffness, True), edges(m.second, m.log_second), m.stable.astype(float),
                      cmap=ListedColormap(["#f4b6b0", "#b9e4b4"]), vmin=0.0, vmax=1.0, shading="flat")
        handles: list = [Patch(color="#b9e4b4", label="stable"), Patch(color="#f4b6b0", label="unstable")]
        marker = "." if not m.log_second else None
        for bound in (m.boundary, m.lower_boundary):
            ok = np.isfinite(bound) if bound is not None else np.zeros(0, dtype=bool)
            if bound is not None and np.any(ok):
                ax.plot(bound[ok], m.second[ok], "k-", lw=1.6, marker=marker)
        if np.any(np.isfinite(m.boundary)):
            handles.append(Line2D([], [], color="k", lw=1.6, label="boundary (closed-loop poles)"))
        if panel.analytic is not None:
            pa = (np.geomspace(m.second[0], m.second[-1], 400) if m.log_second
                  else np.linspace(m.second[0], m.second[-1], 400))
            ka = np.asarray(panel.analytic(pa), dtype=float)
            inside = np.isfinite(ka) & (ka >= m.stiffness[0]) & (ka <= m.stiffness[-1])
            ax.plot(np.where(inside, ka, np.nan), pa, color="C0", ls="--", lw=1.6)
            handles.append(Line2D([], [], color="C0", ls="--", lw=1.6, label=panel.analytic_label or "analytic bound"))
        if m.operating_point is not None:
            gm = getattr(m.operating_margins, "gain_margin", float("nan"))
            label = panel.operating_label + (f"\n(gain margin {gm:.3g})" if np.isfinite(gm) else
                                             "\n(gain margin ∞)" if gm == float("inf") else "")
            ax.plot(*m.operating_point, marker="*", color="k", ms=14, mfc="gold", ls="none", zorder=5)
            handles.append(Line2D([], [], marker="*", color="k", mfc="gold", ms=12, ls="none", label=label))
        for pt in panel.points:
            if pt.simulated_stable is None:
                predicted = m.stable_at(pt.k, pt.p) if m.stable_at is not None else True
                ax.plot(pt.k, pt.p, marker="o" if predicted else "X", ms=9, mfc="none" if predicted else "k", mec="k",
                        ls="none", zorder=5)
            else:
                ax.text(pt.k, pt.p, "✓" if pt.simulated_stable else "✗", ha="center", va="center", fontsize=15,
                        color="darkgreen" if pt.simulated_stable else "darkred", fontweight="bold")
        if panel.points:
            if any(pt.simulated_stable is None for pt in panel.points):
                handles += [Line2D([], [], marker="o", mfc="none", mec="k", ls="none", ms=8,
                                   label="checked in simulation: settles"),
                            Line2D([], [], marker="X", mfc="k", mec="k", ls="none", ms=8,
                                   label="checked in simulation: grows")]
            else:
                handles += [Line2D([], [], marker="$✓$", color="darkgreen", ls="none", ms=10, label="simulated: stable"),
                            Line2D([], [], marker="$✗$", color="darkred", ls="none", ms=10, label="simulated: unstable")]
        ax.set_xscale("log")
        if m.log_second:
            ax.set_yscale("log")
        ex, ey = edges(m.stiffness, True), edges(m.second, m.log_second)
        ax.set_xlim(float(ex[0]), float(ex[-1]))
        ax.set_ylim(float(ey[0]), float(ey[-1]))
        ax.set_xlabel("contact stiffness [N/m]")
        ax.set_ylabel(m.second_label)
        ax.set_title(panel.title, fontsize=10)
        ax.legend(handles=handles, fontsize=7, loc="upper left", bbox_to_anchor=(1.01, 1.0), framealpha=0.85)
    # fixed margins (tight_layout would lay the text out once more before the save draws it)
    bottom = (0.55 + 0.13 * len(lines)) / height
    fig.subplots_adjust(left=0.08, right=0.64, top=1.0 - 0.35 / height, bottom=bottom,
                        hspace=0.85 / max(1.0, 4.0 - 0.85))
    if lines:
        fig.text(0.01, 0.05 / height, "\n".join(lines), fontsize=6.5, va="bottom", ha="left")
    return fig


__all__ = [
    "BOUNDARY_BISECTIONS",
    "MapPanel",
    "MapPoint",
    "StabilityMap",
    "closed_loop_stable",
    "delay_map",
    "gain_map",
    "oscillation_growth",
    "plot_stability_map",
    "plot_stability_maps",
    "proportional_map",
    "stability_map",
    "with_sensor_delay",
]
