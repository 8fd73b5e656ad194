"""What the compiled closed loops (:mod:`.axis_loop`, :mod:`.planar_loop`) share (private):
the refusal of a set-up they do not carry, the reference and the force sensor's noise
sampled as the reference loop samples them, and the Result with the reference loop's
metadata."""

from __future__ import annotations

from typing import TYPE_CHECKING, Any, Callable

import numpy as np

from .result import Column, Result

if TYPE_CHECKING:  # pragma: no cover
    from .simulate import SimulationSetup


class NotCarried(Exception):
    """The set-up lacks the compiled loop's structure (the message says what): the
    reference loop runs it."""


def need(ok: bool, what: str) -> None:
    """Refuse the set-up (:class:`NotCarried`, naming ``what`` it lacks) unless ``ok``."""
    if not ok:
        raise NotCarried(what)


def run_if_carried(plan: Callable[["SimulationSetup"], Any], run: Callable[["SimulationSetup", Any], Any],
                   setup: "SimulationSetup") -> Result | None:
    """``run(setup, plan(setup))`` when numba is installed and ``plan`` carries the set-up
    (it raises :class:`NotCarried` otherwise); None where it does not, or where the run
    leaves the loop's structure (``run`` returns None): the reference loop then runs it."""
    from ..robots.compiled import AVAILABLE

    if not AVAILABLE:
        return None
    try:
        parameters = plan(setup)
    except NotCarried:
        return None
    return run(setup, parameters)


def reason_not_carried(plan: Callable[["SimulationSetup"], Any], setup: "SimulationSetup") -> str | None:
    """What ``plan``'s loop lacks for ``setup`` (the :class:`NotCarried` message; None: it
    carries it)."""
    try:
        plan(setup)
    except NotCarried as exc:
        return str(exc)
    return None


def reference_rows(setup: "SimulationSetup", steps: int, dt: float) -> tuple[np.ndarray, ...] | None:
    """(p_d (T, 3), v_d (T, 3), a_d (T, 3), h_d (T, 6)) of the set-up's ReferenceGenerator at
    the control instants k dt, its own samples (bit for bit what the reference loop reads),
    or None when any entry of a reference is not finite (the reference loop refuses it by
    name)."""
    arrays = reference_arrays(setup, steps, dt)
    return None if arrays is None else (arrays["p_d"], arrays["v_d"], arrays["a_d"], arrays["h_d"])


def reference_arrays(setup: "SimulationSetup", steps: int, dt: float) -> dict[str, np.ndarray] | None:
    """The set-up's ReferenceGenerator at the control instants k dt as arrays of T rows
    (:meth:`ReferenceGenerator.arrays <forcecontrol.sim.trajectories.ReferenceGenerator.arrays>`:
    its own samples, bit for bit what the reference loop reads): p_d, v_d, a_d, w_d, wd_d
    (T, 3), h_d, hd_d (T, 6), R_d (T, 3, 3), and the joint reference where it has one; None
    when any entry of a reference is not finite (the reference loop refuses it by name)."""
    out = setup.reference.arrays([k * dt for k in range(steps)])  # type: ignore[attr-defined]
    if not all(np.isfinite(x).all() for x in out.values()):
        return None
    return out


def force_sensor_noise(setup: "SimulationSetup", sensor: Any, steps: int) -> np.ndarray:
    """(T, 6) the standard normals the run's first force sensor adds (scaled by its noise)
    at each control step: its own stream, spawned from the run's seed as
    :class:`~.sensor_bank.SensorBank` spawns it, drawn in the blocks
    :class:`~.sensors.ForceSensor` draws; (0, 6) for a noiseless sensor."""
    from .sensors import _NOISE_ROWS

    if not np.any(sensor.noise > 0):
        return np.zeros((0, 6))
    streams = 1 + len(setup.force_sensors) + len(setup.accelerometers)
    rng = np.random.default_rng(np.random.SeedSequence(setup.seed).spawn(streams)[1])
    blocks = [rng.normal(0.0, 1.0, (_NOISE_ROWS, 6)) for _ in range(-(-steps // _NOISE_ROWS))]
    return np.concatenate(blocks)[:steps]


def safety_columns(n: int, steps: int) -> dict[str, Column]:
    """The safety layer's internals of a run it never clipped nor rejected in (zeros)."""
    labels = tuple(str(i) for i in range(n))
    return {"ctrl.safety.clipped_effort": Column(np.zeros((steps, n)), "", labels),
            "ctrl.safety.clipped_rate": Column(np.zeros((steps, n)), "", labels),
            "ctrl.safety.rejected": Column(np.zeros((steps, 1)), "", ("0",))}


def finish(setup: "SimulationSetup", schedule: Any, integrator: str, cols: dict[str, Column], dt: float,
           simulator: str, clipped: tuple[np.ndarray, np.ndarray] | None = None) -> Result:
    """The Result of a complete compiled run: its columns ``cols`` and the metadata the
    reference loop gives (:func:`~.simulate._metadata`, the joint limits' and speeds'
    records, the safety layer's report of ``steps`` steps without a rejection and without a
    clip, or with the effort and rate clips per joint ``clipped``), with
    ``metadata["simulator"]`` naming the loop. The controller's ``internals`` hold the
    layer's counts, as after the reference loop (its law's own internals, and its private
    state, are what the compiled run left them: the next reset clears them)."""
    from .run_log import joint_speed_record
    from .simulate import _metadata

    plant, safety = setup.plant, setup.controller.safety
    steps = len(cols["q"].values)
    safety.reset()
    safety.steps = steps
    if clipped is not None:
        safety.clipped_effort[:], safety.clipped_rate[:] = clipped
    setup.controller.internals.update(safety.internals)  # its counts, as the reference loop's steps leave them
    meta = _metadata(setup, schedule, integrator)
    meta["joint_limits"] = plant.joint_limit_metadata(cols["q"].values)
    meta["joint_speeds"] = joint_speed_record(plant.robot.qd_limits, cols["qd"].values)
    meta["safety"] = safety.report()
    meta["simulator"] = simulator
    return Result(t=np.arange(steps) * dt, columns=cols, metadata=meta, stop=None)
