"""Metrics: small pure functions of time series, and the standard set of a Result.

Every function takes plain arrays (time [s], signal in its own unit) so that it can be
tested on synthetic signals and reused on measured data.
"""

from __future__ import annotations

import math
from dataclasses import dataclass
from typing import TYPE_CHECKING, Any, Mapping

import numpy as np

from ..errors import ConfigError

if TYPE_CHECKING:  # pragma: no cover
    from ..sim.result import Result


def settling_time(t: np.ndarray, y: np.ndarray, target: float, band: float = 0.02, t_start: float | None = None) -> float:
    """Time [s] from ``t_start`` (default t[0]) after which y stays within ``band``·|target|
    of target; inf if it is outside the band at the last sample."""
    t = np.asarray(t, dtype=float)
    y = np.asarray(y, dtype=float)
    if target == 0.0:
        raise ConfigError("target: the settling band is relative; expected a non-zero target")
    t0 = t[0] if t_start is None else t_start
    sel = t >= t0
    tt, yy = t[sel], y[sel]
    if tt.size == 0:
        raise ConfigError(f"t_start: {t_start} is after the last sample {t[-1]}")
    outside = np.abs(yy - target) > band * abs(target)
    if not outside.any():
        return 0.0
    last = int(np.flatnonzero(outside)[-1])
    if last == tt.size - 1:
        return float("inf")
    return float(tt[last + 1] - t0)


def overshoot(y: np.ndarray, target: float, initial: float = 0.0) -> float:
    """Largest excursion beyond target, as a fraction of the step |target − initial| (0 if
    none)."""
    step = target - initial
    if step == 0.0:
        raise ConfigError("target: overshoot needs a step; target equals initial")
    beyond = (np.asarray(y, dtype=float) - target) * np.sign(step)
    return float(max(0.0, beyond.max()) / abs(step))


def steady_state_error(t: np.ndarray, y: np.ndarray, target: float, window: float = 0.1) -> float:
    """Mean of y − target over the last ``window`` seconds."""
    t = np.asarray(t, dtype=float)
    sel = t >= t[-1] - window
    return float(np.mean(np.asarray(y, dtype=float)[sel] - target))


def rms_error(y: np.ndarray, target: np.ndarray | float) -> float:
    """Root mean square of y − target."""
    d = np.asarray(y, dtype=float) - np.asarray(target, dtype=float)
    return float(np.sqrt(np.mean(d * d)))


def peak_abs(y: np.ndarray) -> float:
    """max |y|."""
    return float(np.max(np.abs(np.asarray(y, dtype=float))))


def unconstrained_position_error(p: np.ndarray, p_d: np.ndarray, normal: np.ndarray) -> np.ndarray:
    """(T,) norm of the position error along the directions orthogonal to ``normal`` [m]:
    ``|(I − n nᵀ)(p_d − p)|``."""
    n = np.asarray(normal, dtype=float)
    n = n / np.linalg.norm(n)
    e = np.asarray(p_d, dtype=float) - np.asarray(p, dtype=float)
    e_t = e - np.outer(e @ n, n)
    return np.linalg.norm(e_t, axis=1)


def normal_force(h: np.ndarray, normal: np.ndarray) -> np.ndarray:
    """(T,) force component along ``normal`` of (T, 6) wrenches [N]."""
    n = np.asarray(normal, dtype=float)
    return np.asarray(h, dtype=float)[:, :3] @ (n / np.linalg.norm(n))


#: a contact is "made" once the normal force exceeds this fraction of the desired force
#: (and at least :data:`CONTACT_FORCE_FLOOR_N`): the instant the practitioner calls first contact
CONTACT_FRACTION = 0.05
#: [N] the smallest force counted as contact, above a force sensor's noise floor
CONTACT_FORCE_FLOOR_N = 0.1


@dataclass(frozen=True)
class ForceChannel:
    """The force a run is judged by: the true force of one contact along one direction.

    contact: the contact's name (the Result's column ``h_true_<contact>``).
    normal: (3,) direction in W along which the force is measured (normalised here) [1].
    frame: the frame whose position is tracked along the free directions, or None.
    desired_force_N: the set point along ``normal`` [N]; None reads it from the reference's
        wrench (the column ``h_d``). An indirect scheme (impedance, compliance) has h_d = 0:
        give its target here.
    t_step: time [s] from which the metrics are counted (default 0: the metrics count from
        first contact anyway).
    """

    contact: str
    normal: tuple[float, float, float]
    frame: str | None = None
    desired_force_N: float | None = None
    t_step: float = 0.0

    def __post_init__(self) -> None:
        n = np.asarray(self.normal, dtype=float)
        if n.shape != (3,) or not np.all(np.isfinite(n)) or not np.linalg.norm(n) > 0.0:
            raise ConfigError(f"normal: expected a non-zero finite 3-vector, got {self.normal!r}")
        object.__setattr__(self, "normal", tuple(float(x) for x in n / np.linalg.norm(n)))
        if self.desired_force_N is not None and not math.isfinite(self.desired_force_N):
            raise ConfigError(f"desired_force_N: expected a finite force [N] or None, got {self.desired_force_N!r}")
        if not math.isfinite(self.t_step):
            raise ConfigError(f"t_step: expected a finite time [s], got {self.t_step!r}")

    @classmethod
    def of(cls, value: "ForceChannel | Mapping[str, Any]") -> "ForceChannel":
        """A channel from itself or from a mapping with the same keys (as scenarios write it
        in ``metadata["primary"]``)."""
        if isinstance(value, ForceChannel):
            return value
        known = {"contact", "normal", "frame", "desired_force_N", "t_step"}
        unknown = sorted(set(value) - known)
        if unknown or "contact" not in value or "normal" not in value:
            raise ConfigError(f"primary: expected keys contact, normal and optionally frame, desired_force_N, "
                              f"t_step; got {sorted(value)}")
        return cls(contact=str(value["contact"]), normal=tuple(value["normal"]), frame=value.get("frame"),
                   desired_force_N=value.get("desired_force_N"), t_step=float(value.get("t_step", 0.0)))


def default_channel(result: "Result") -> ForceChannel | None:
    """The channel of a run whose set-up names none: its only contact, along the direction
    of that contact's mean force while in contact (for a plane, its normal); the first logged
    frame. None when the run has no contact or several (then a channel must be given)."""
    contacts = [name[len("h_true_"):] for name in result.columns if name.startswith("h_true_")]
    if len(contacts) != 1:
        return None
    f = np.asarray(result[f"h_true_{contacts[0]}"], dtype=float)[:, :3]
    size = np.linalg.norm(f, axis=1)
    touching = size > CONTACT_FORCE_FLOOR_N
    if not touching.any():
        return None
    mean = f[touching].mean(axis=0)
    if not np.linalg.norm(mean) > 0.0:
        return None
    frames = [name[2:] for name in result.columns if name.startswith("p_") and name != "p_d"]
    return ForceChannel(contacts[0], tuple(mean / np.linalg.norm(mean)), frames[0] if frames else None)


def first_contact_time(t: np.ndarray, f: np.ndarray, desired: float | None = None) -> float | None:
    """The first time [s] at which the normal force f [N] exceeds the contact threshold
    max(:data:`CONTACT_FRACTION`·|desired|, :data:`CONTACT_FORCE_FLOOR_N`); None if never."""
    threshold = max(CONTACT_FRACTION * abs(desired or 0.0), CONTACT_FORCE_FLOOR_N)
    above = np.flatnonzero(np.asarray(f, dtype=float) > threshold)
    return None if above.size == 0 else float(np.asarray(t, dtype=float)[above[0]])


#: oscillations below this frequency are drift or the transient's tail, not chatter [Hz];
#: and never below 5 bins of the record (the flat-top window's main lobe spreads a trend's
#: residue over ±4 bins)
CHATTER_MIN_HZ = 5.0


def force_spectrum(t: np.ndarray, f: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    """One-sided amplitude spectrum of a uniformly sampled force, its linear trend removed:
    (frequencies [Hz], amplitudes [N]) with a flat-top window, scaled so that a sinusoid of
    amplitude A reads A to within 0.1 % wherever it falls between the bins (the window's
    price is a main lobe about 4 bins wide)."""
    from scipy.signal import detrend
    from scipy.signal.windows import flattop

    t = np.asarray(t, dtype=float)
    f = np.asarray(f, dtype=float)
    if t.size < 8 or f.shape != t.shape:
        raise ConfigError(f"t, f: expected two equal 1-D series of at least 8 samples, got {t.shape} and {f.shape}")
    dt = float(np.median(np.diff(t)))
    w = flattop(t.size, sym=False)
    spectrum = np.fft.rfft(detrend(f) * w)
    return np.fft.rfftfreq(t.size, dt), 2.0 * np.abs(spectrum) / w.sum()


def chatter(t: np.ndarray, f: np.ndarray, min_hz: float = CHATTER_MIN_HZ) -> tuple[float, float]:
    """(frequency [Hz], amplitude [N]) of the largest oscillation of a force record at or
    above ``min_hz`` and 5 bins (the largest bin of :func:`force_spectrum` there; (nan, 0) if the record
    is too short to resolve it): a force loop that chatters shows a large amplitude at a
    high frequency; a drift or a slow tail does not count."""
    freq, amp = force_spectrum(t, f)
    band = freq >= max(min_hz, 5.0 * freq[1])
    if not band.any():
        return float("nan"), 0.0
    k = int(np.flatnonzero(band)[np.argmax(amp[band])])
    return float(freq[k]), float(amp[k])


#: the tail of the in-contact record over which chatter is measured [s] (after the transient)
CHATTER_WINDOW_S = 0.5


def standard_metrics(result: "Result", channel: "ForceChannel | Mapping[str, Any] | None" = None) -> dict[str, Any]:
    """Force metrics of a run along its channel (``channel``; else the set-up's
    ``metadata["primary"]``; else :func:`default_channel`); {} when there is none.

    Timings and errors count from first contact (:func:`first_contact_time`), so that free
    motion before it does not enter them: ``first_contact_s``; ``force_settling_time_s``
    (2 % band, from first contact); ``force_overshoot`` (fraction of the desired force);
    ``force_rms_error_N`` (in regulation: from the first time the force enters the 2 % band
    of its target or passes it, so that the rise, which settling time and overshoot describe,
    does not dominate it; from first contact if it never does); ``force_steady_state_error_N`` (last 0.1 s);
    ``peak_force_N``; ``chatter_frequency_Hz`` and ``chatter_amplitude_N`` (the largest
    oscillation over the last :data:`CHATTER_WINDOW_S` of contact); and, with a frame, the
    position error along the free directions (in contact). The desired force comes from the
    channel, else from the reference's wrench h_d; without one the error metrics are left out.
    """
    if channel is None:
        prim = result.metadata.get("primary")
        chan = ForceChannel.of(prim) if prim else default_channel(result)
    else:
        chan = ForceChannel.of(channel)
    if chan is None:
        return {}
    n = np.asarray(chan.normal)
    t = result.t
    f = normal_force(result[f"h_true_{chan.contact}"], n)
    if chan.desired_force_N is not None:
        f_d = np.full_like(f, chan.desired_force_N)
    elif "h_d" in result:
        f_d = normal_force(result["h_d"], n)
    else:
        f_d = np.zeros_like(f)
    target = float(f_d[-1])
    counted = t >= chan.t_step
    out: dict[str, Any] = {"force_final_N": float(f[-1]), "peak_force_N": peak_abs(f[counted])}
    t_c = first_contact_time(t[counted], f[counted], target)
    out["first_contact_s"] = t_c
    if target != 0.0:
        out["force_desired_N"] = target
        out["force_steady_state_error_N"] = steady_state_error(t, f, target)
    if t_c is None:
        return out
    in_contact = t >= t_c
    if target != 0.0:
        err = f - target
        band = np.abs(err) <= 0.02 * abs(target)
        first = int(np.flatnonzero(in_contact)[0])
        # in regulation: from the first sample in the 2 % band or past the target (a fast rise
        # steps over the band between two samples: its first sample in the band would be the
        # overshoot's decay, and the metric would jump with the gains); a force that never
        # gets there: from first contact
        reached = np.flatnonzero(in_contact & (band | (err * err[first] <= 0.0)))
        start = int(reached[0]) if reached.size else first
        out["force_rms_error_N"] = rms_error(f[start:], f_d[start:])
        out["force_settling_time_s"] = settling_time(t, f, target, 0.02, t_c)
        out["force_overshoot"] = overshoot(f[in_contact], target, 0.0)
    tail = in_contact & (t >= max(t_c, t[-1] - CHATTER_WINDOW_S))
    if np.count_nonzero(tail) >= 8:
        out["chatter_frequency_Hz"], out["chatter_amplitude_N"] = chatter(t[tail], f[tail])
    if chan.frame and f"p_{chan.frame}" in result and "p_d" in result:
        e_t = unconstrained_position_error(result[f"p_{chan.frame}"][in_contact], result["p_d"][in_contact], n)
        out["position_error_unconstrained_rms_m"] = float(np.sqrt(np.mean(e_t**2)))
        out["position_error_unconstrained_max_m"] = float(np.max(e_t))
    return out
