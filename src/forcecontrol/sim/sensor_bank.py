"""The robot's sensors read together at one control instant: encoders, force/torque
sensors (each summing the contacts it feels, carried to its frame) and accelerometers."""

from __future__ import annotations

from typing import TYPE_CHECKING, Sequence

import numpy as np

from ..control.signals import Observation
from ..errors import ConfigError
from ..spatial import transport_wrench
from .sensors import (ZEROS6, Accelerometer, AccelerometerSpec, EncoderSpec, Encoders, ForceSensor, ForceSensorSpec,
                      wrench_from_reading)

if TYPE_CHECKING:  # pragma: no cover
    from .plant import PlantInterface, Terms


class SensorBank:
    """Every sensor of a run, seeded from one seed.

    The noise streams are spawned from ``seed`` in a fixed order (encoders, then each
    force sensor, then each accelerometer), so a run is reproduced by its seed whatever
    else it logs. A force sensor feels the contacts and rigid constraints it names (by
    default every one acting at its frame), their wrenches carried to its origin.

    Parameters
    ----------
    plant: the plant whose contacts and constraints the force sensors feel.
    encoders, force_sensors, accelerometers: the sensor specifications.
    dt: control period [s] (the sensors' delay lines and filters run at it).
    seed: the run's seed (a whole number ≥ 0).
    """

    def __init__(self, plant: "PlantInterface", encoders: EncoderSpec, force_sensors: Sequence[ForceSensorSpec],
                 accelerometers: Sequence[AccelerometerSpec], dt: float, seed: int) -> None:
        self.force_specs = tuple(force_sensors)
        self.acc_specs = tuple(accelerometers)
        names = [s.name for s in self.force_specs] + [s.name for s in self.acc_specs]
        if len(set(names)) != len(names):
            raise ConfigError("sensors: sensor names must be unique")
        seeds = np.random.SeedSequence(seed).spawn(1 + len(self.force_specs) + len(self.acc_specs))
        self.encoders = Encoders(encoders, np.random.default_rng(seeds[0]))
        self.force_sensors = [ForceSensor(s, dt, np.random.default_rng(seeds[1 + i]), plant.robot.gravity)
                              for i, s in enumerate(self.force_specs)]
        first_acc = 1 + len(self.force_specs)
        self.accelerometers = [Accelerometer(s, dt, np.random.default_rng(seeds[first_acc + i]))
                               for i, s in enumerate(self.acc_specs)]
        sources = {c.name: (c.frame, i, "contact") for i, c in enumerate(plant.contacts)}
        sources.update({c.name: (c.frame, i, "constraint") for i, c in enumerate(plant.constraints)})
        self._plant_reading = getattr(plant, "sensor_wrench", None)
        self._sources = []
        for s in self.force_specs:
            chosen = s.contacts if s.contacts is not None else tuple(k for k, v in sources.items() if v[0] == s.frame)
            for key in chosen:
                if key not in sources:
                    raise ConfigError(f"sensors.{s.name}.contacts: {key!r} is not a contact; have {sorted(sources)}")
            self._sources.append(tuple(sources[k] for k in chosen))
        # per force sensor, what measure() reads: its name and frame, the sensor, its
        # sources, and the index of its one contact where that is all it feels, at its frame
        self._plans = tuple(
            (spec.name, spec.frame, sensor, srcs,
             srcs[0][1] if len(srcs) == 1 and srcs[0][0] == spec.frame and srcs[0][2] == "contact" else None)
            for spec, sensor, srcs in zip(self.force_specs, self.force_sensors, self._sources))
        self._acc_plans = tuple((spec.name, spec.frame, acc) for spec, acc in zip(self.acc_specs, self.accelerometers))

    @property
    def frames(self) -> list[str]:
        """The frames the sensors are at (each once, in order)."""
        return list(dict.fromkeys([s.frame for s in self.force_specs] + [s.frame for s in self.acc_specs]))

    @property
    def needs_accelerations(self) -> bool:
        """Whether a reading needs q̈ (an accelerometer does)."""
        return bool(self.accelerometers)

    def measure(self, t: float, q: np.ndarray, qd: np.ndarray, terms: "Terms", constraint_wrenches: np.ndarray,
                qdd: np.ndarray | None) -> Observation:
        """Every sensor's reading at ``t`` of the true state (q [rad], q̇ [rad/s]), the
        plant's terms there (contact wrenches, frame kinematics), the constraint wrenches
        (m, 6) in W and, with accelerometers, q̈ [rad/s²]."""
        frames = terms.state.frames
        qm, qdm = self.encoders.measure(q, qd)
        wrenches = {}
        for (name, frame_S, sensor, srcs, only), spec in zip(self._plans, self.force_specs):
            fs = frames[frame_S]
            r_S = None if self._plant_reading is None else self._plant_reading(spec, terms)
            if r_S is not None:  # the plant's raw reading; ForceSensor adds the tool's weight back
                tool = np.zeros(6) if sensor.tool is None else sensor.tool.reading(fs.R, sensor.g_W)
                wrenches[name] = sensor.measure(wrench_from_reading(r_S - tool, fs.R), fs.R)
                continue
            if only is not None:  # one contact, at the sensor's frame: 0 + h, the sum below
                total = terms.wrenches[only] + ZEROS6
            else:  # 0 + h_1 + h_2 + …, the first sum formed as h_1 + 0 (the same floats, one array less)
                total = None
                for frame, i, kind in srcs:
                    w = terms.wrenches[i] if kind == "contact" else constraint_wrenches[i]
                    w = transport_wrench(w, frames[frame].p - fs.p) if frame != frame_S else w
                    if total is None:
                        total = w + ZEROS6
                    else:
                        total += w
                if total is None:  # it feels nothing
                    total = np.zeros(6)
            wrenches[name] = sensor.measure(total, fs.R)
        accels = {}
        if self._acc_plans:
            assert qdd is not None, "accelerometers need q̈"
            for name, frame, acc in self._acc_plans:
                fs = frames[frame]
                accels[name] = acc.measure(fs.J[:3] @ qdd + fs.Jdqd[:3])
        return Observation.of_readings(t, qm, qdm, wrenches, accels)


__all__ = ["SensorBank"]
