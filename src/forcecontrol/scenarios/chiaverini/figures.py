"""Figures of the Chiaverini & Sciavicco 1988 scenarios."""

from __future__ import annotations

import numpy as np

from ...sim.result import Result


def equilibrium_figures(sc, result: Result, companions: dict[str, Result]):
    """Stability of the parallel scheme and of hybrid control (same force gains) against
    the wall stiffness, 10² to 10⁶ N/m (analysis.parallel)."""
    from ...analysis.parallel import plot_stiffness_sweep, stiffness_sweep

    par = dict(M_d=sc.M_d, K_p=sc.K_p, K_v=sc.K_v, K_f=sc.K_f, K_i=sc.K_i)
    hyb = dict(M_d=sc.M_d, K_fh=sc.hybrid_K_f, K_ih=sc.K_i, K_vh=sc.K_v)
    return {"stiffness_stability": plot_stiffness_sweep(stiffness_sweep(np.logspace(2, 6, 81), parallel=par, hybrid=hyb))}
