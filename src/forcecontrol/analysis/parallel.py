"""Linear analysis of parallel force/position control on an elastic plane (Chiaverini &
Sciavicco 1988, eqs 15–19).

Along the plane's normal n, with y = nᵀx, f = k (y − y_o), e = y_d − y and scalar gains, the
closed loop of eq. 15, ``M_d ë + K_v ė + K_p e + K_f e_f + K_i ∫ e_f = 0`` with e_f = f_d − f,
is in the Laplace domain (y_d constant)

    (M_d s³ + K_v s² + (K_p + K_f k) s + K_i k) Y = (K_f s + K_i) F_d,

so ``F/F_d = k (K_f s + K_i) / (M_d s³ + K_v s² + (K_p + K_f k) s + K_i k)`` with unit DC
gain (f_∞ = f_d, eq. 21). Along the plane (N(K)) the force error has no component and the
position error obeys ``M_d s² + K_v s + K_p``. Routh–Hurwitz for the cubic: stable iff all
coefficients are positive and ``K_v (K_p + K_f k) > M_d K_i k``; for K_f > 0 that holds for
every k > 0 once ``K_v K_f ≥ M_d K_i`` (continuous time; sampling adds its own limit).
"""

from __future__ import annotations

from typing import TYPE_CHECKING

import numpy as np

from .._validation import positive

if TYPE_CHECKING:  # pragma: no cover - python-control is imported where a function needs it
    import control as ct


def parallel_force_transfer_function(*, M_d: float, K_p: float, K_v: float, K_f: float, K_i: float, k: float) -> ct.TransferFunction:
    """F/F_d along the normal of an elastic plane of stiffness k [N/m], as python-control
    transfer function (module docstring)."""
    import control as ct

    M_d, K_p, K_v, K_i, k = (positive(v, n) for v, n in ((M_d, "M_d"), (K_p, "K_p"), (K_v, "K_v"), (K_i, "K_i"), (k, "k")))
    K_f = positive(K_f, "K_f", allow_zero=True)
    return ct.tf([k * K_f, k * K_i], [M_d, K_v, K_p + K_f * k, K_i * k])


def _checked(M_d, K_p, K_v, K_f, K_i, k):
    return (*(positive(v, n) for v, n in ((M_d, "M_d"), (K_p, "K_p"), (K_v, "K_v"))),
            positive(K_f, "K_f", allow_zero=True), positive(K_i, "K_i"), positive(k, "k"))


def parallel_poles(*, M_d: float, K_p: float, K_v: float, K_f: float, K_i: float, k: float) -> dict[str, np.ndarray]:
    """The closed-loop poles [1/s]: "normal" (the cubic) and "tangential" (the quadratic)."""
    M_d, K_p, K_v, K_f, K_i, k = _checked(M_d, K_p, K_v, K_f, K_i, k)
    normal = np.roots([M_d, K_v, K_p + K_f * k, K_i * k])
    tangential = np.roots([M_d, K_v, K_p])
    return {"normal": np.sort_complex(normal), "tangential": np.sort_complex(tangential)}


def parallel_is_stable(*, M_d: float, K_p: float, K_v: float, K_f: float, K_i: float, k: float) -> bool:
    """Routh–Hurwitz for the normal cubic (module docstring)."""
    M_d, K_p, K_v, K_f, K_i, k = _checked(M_d, K_p, K_v, K_f, K_i, k)
    return M_d > 0 and K_v > 0 and K_p + K_f * k > 0 and K_i * k > 0 and K_v * (K_p + K_f * k) > M_d * K_i * k


def hybrid_force_transfer_function(*, M_d: float, K_fh: float, K_ih: float, K_vh: float, k: float) -> ct.TransferFunction:
    """F/F_d along the force-controlled axis of hybrid control on the same plane, after the
    switch: with the contact force compensated (M_d Λ⁻¹ f_e), ``M_d ẍ = K_fh e_f + K_ih ∫e_f
    − K_vh ẋ`` and f = k (y − y_o), so

        F/F_d = k (K_fh s + K_ih) / (M_d s³ + K_vh s² + K_fh k s + K_ih k),

    stable iff ``K_vh K_fh > M_d K_ih`` (Routh–Hurwitz), independently of k > 0."""
    import control as ct

    M_d, K_ih, K_vh, k = (positive(v, n) for v, n in ((M_d, "M_d"), (K_ih, "K_ih"), (K_vh, "K_vh"), (k, "k")))
    K_fh = positive(K_fh, "K_fh", allow_zero=True)
    return ct.tf([k * K_fh, k * K_ih], [M_d, K_vh, K_fh * k, K_ih * k])


def stiffness_sweep(stiffnesses, *, parallel: dict, hybrid: dict) -> dict[str, np.ndarray]:
    """The largest real part of the closed-loop poles [1/s] of both schemes over wall
    stiffnesses [N/m] (continuous time): negative means stable."""
    import control as ct

    k = np.asarray(stiffnesses, dtype=float)
    par = np.array([max(ct.poles(parallel_force_transfer_function(**parallel, k=ki)).real) for ki in k])
    hyb = np.array([max(ct.poles(hybrid_force_transfer_function(**hybrid, k=ki)).real) for ki in k])
    return {"stiffness": k, "parallel": par, "hybrid": hyb}


def plot_stiffness_sweep(sweep: dict[str, np.ndarray], path=None):
    """Figure: the largest real pole of each scheme against the wall stiffness (log scale)."""
    import matplotlib

    if path is not None:
        matplotlib.use("Agg", force=False)
    import matplotlib.pyplot as plt

    from .plots import save_figure, tight_layout

    fig, ax = plt.subplots(figsize=(7, 4))
    ax.semilogx(sweep["stiffness"], sweep["parallel"], label="parallel (eq. 13)")
    ax.semilogx(sweep["stiffness"], sweep["hybrid"], "--", label="hybrid, after the switch")
    ax.axhline(0.0, color="k", lw=0.8)
    ax.set_xlabel("wall stiffness k [N/m]")
    ax.set_ylabel("largest real part of the poles [1/s]")
    ax.set_title("stability against wall stiffness (negative: stable)")
    ax.grid(True, which="both", alpha=0.3)
    ax.legend()
    tight_layout(fig)
    if path is not None:
        save_figure(fig, path)
    return fig
