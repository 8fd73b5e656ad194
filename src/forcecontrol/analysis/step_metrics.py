"""Metrics of a step between two non-zero levels.

:func:`forcecontrol.analysis.metrics.settling_time` measures the band relative to the target
(``band`` × |target|) from a start time to the end of the record; a step from one force to
another (5 → 15 N) is judged relative to the step size |f_after − f_before|, within a window
that ends where the next step begins.
"""

from __future__ import annotations

import numpy as np

from ..errors import ConfigError


def step_settling_time(t: np.ndarray, f: np.ndarray, t_step: float, f_before: float, f_after: float,
                       t_end: float | None = None, band: float = 0.02) -> float:
    """Settling time [s] of a step from ``f_before`` to ``f_after`` at ``t_step`` [s].

    The time after the step after which ``f`` stays within ``band`` × |f_after − f_before| of
    ``f_after``, looking at samples t_step ≤ t < ``t_end`` (default: to the end); inf if it
    is still outside at the last sample considered; 0 if it is never outside.

    Parameters
    ----------
    t: (T,) sample times [s], increasing.
    f: (T,) the signal (e.g. a contact force [N]).
    band: the band as a fraction of the step size (2 %: the usual settling criterion).
    """
    step = abs(f_after - f_before)
    if step == 0.0:
        raise ConfigError("f_after: a settling time needs a step; f_after equals f_before")
    if not band > 0.0:
        raise ConfigError(f"band: expected a fraction > 0 of the step, got {band!r}")
    t = np.asarray(t, dtype=float)
    f = np.asarray(f, dtype=float)
    sel = (t >= t_step) & (t < (np.inf if t_end is None else t_end))
    tt, ff = t[sel], f[sel]
    if tt.size == 0:
        raise ConfigError(f"t_step: no sample in [{t_step}, {t_end}) to measure the settling on")
    outside = np.flatnonzero(np.abs(ff - f_after) > band * step)
    if outside.size == 0:
        return 0.0
    if outside[-1] == tt.size - 1:
        return float("inf")
    return float(tt[outside[-1] + 1] - t_step)


__all__ = ["step_settling_time"]
