"""The project's exceptions.

One root, :class:`ForceControlError`; each subclass also subclasses the builtin that a
caller would expect (``ConfigError`` is a ``ValueError``), so that ordinary ``except``
clauses keep working. Messages name the field, what was expected and what was given.
"""

from __future__ import annotations

from typing import TYPE_CHECKING

if TYPE_CHECKING:  # pragma: no cover
    from .sim.result import Result


class ForceControlError(Exception):
    """Root of every error raised on purpose by forcecontrol."""


class ConfigError(ForceControlError, ValueError):
    """A parameter, gain, scenario field or override has an invalid value."""


class ShapeError(ConfigError):
    """An array has the wrong shape."""


class UnknownNameError(ConfigError, KeyError):
    """A name (scenario, frame, override path) is not known."""

    def __str__(self) -> str:  # KeyError would quote the message
        return str(self.args[0]) if self.args else ""


class ModelError(ForceControlError, ValueError):
    """A robot description (URDF) cannot be loaded or is inconsistent."""


class SimulationDiverged(ForceControlError, RuntimeError):
    """A simulated quantity left its finite or plausible range.

    Attributes
    ----------
    time: simulation time [s] at which the divergence was detected.
    quantity: name of the quantity, e.g. ``"qd"`` or ``"contact force table"``.
    """

    #: set by :func:`~forcecontrol.sim.simulate.simulate` before it re-raises: the Result up
    #: to the event (absent otherwise; readers use ``getattr(exc, "partial", None)``)
    partial: Result

    def __init__(self, time: float, quantity: str, detail: str = "") -> None:
        self.time = float(time)
        self.quantity = quantity
        #: what diverged, without the time (a stop record's "cause", beside its "time")
        self.cause = quantity + (f" ({detail})" if detail else "")
        super().__init__(f"simulation diverged at t = {self.time:.6g} s: {self.cause}")


class ControllerError(ForceControlError, RuntimeError):
    """A controller could not produce a finite torque."""


class SafetyStop(ForceControlError, RuntimeError):
    """A safe stop: a command beyond a hard limit, a measured force beyond the force
    limit, or too many consecutive bad sensor samples.

    Attributes
    ----------
    time: time [s] at which the stop was decided.
    cause: one line naming the limit or the fault, e.g. ``"joint 4 torque 1.2e+09 N m
        beyond the hard limit 87 N m"``.
    """

    def __init__(self, time: float, cause: str) -> None:
        self.time = float(time)
        self.cause = cause
        super().__init__(f"safety stop at t = {self.time:.6g} s: {cause}")


class NonFiniteCommand(SafetyStop, ControllerError):
    """A control law produced a non-finite torque (NaN or ±inf): a safe stop, and the
    :class:`ControllerError` that ``Controller.step`` has always raised for it, so that
    ``except ControllerError`` and ``except SafetyStop`` both catch it."""
