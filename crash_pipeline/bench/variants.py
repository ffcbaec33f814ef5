"""The same bench test written the way another test house (or generator) might write it.

A diagnosis that is right only on the bench's own defaults is not done: these variants keep
the physics of a case and change what a recording of it looks like. Each maps a
:class:`~crash_pipeline.bench.scenario.Scenario` to a generated
:class:`~crash_pipeline.bench.scenario.SyntheticTest`:

- ``rate_20khz``, ``rate_5khz``: the sample rate (the record keeps its duration);
- ``short_approach``: 4 ms of record before the stated contact;
- ``long_record``: 6 s of record;
- ``mirrored``: the mirror image in the vehicle's x-z plane, the barrier on the car's right
  (the oblique generator always puts it on the left): y -> -y for the accelerations and the
  sensor positions, the roll and yaw rates change sign (pseudo-vector), and so does the
  impact angle. Its truth is the original's (the exit angle is measured from the barrier
  face, whichever side it is on).
"""

from __future__ import annotations

import dataclasses
from collections.abc import Callable

import numpy as np

from .generate import generate
from .scenario import Scenario, SyntheticTest

__all__ = ["VARIANTS", "mirrored"]


def mirrored(test: SyntheticTest) -> SyntheticTest:
    """The mirror image of a generated test in the vehicle's x-z plane (module docstring)."""
    a1, a2 = np.array(test.accel1_mps2), np.array(test.accel2_mps2)
    a1[:, 1] *= -1.0
    a2[:, 1] *= -1.0
    gyro = np.array(test.gyro_radps).reshape(len(test.t_s), -1)
    if gyro.shape[1] != 3:
        raise ValueError(f"mirrored: expects gyro columns x, y, z, got {gyro.shape[1]}")
    gyro[:, [0, 2]] *= -1.0
    p = dict(test.params)
    p["impact_angle_deg"] = -float(p.get("impact_angle_deg", 0.0))
    for key in ("sensor1_position_m", "sensor2_position_m"):
        if key in p:
            x, y, z = p[key]
            p[key] = (x, -y, z)
    return dataclasses.replace(test, accel1_mps2=a1, accel2_mps2=a2,
                               gyro_radps=gyro.reshape(np.shape(test.gyro_radps)), params=p)


def _rescaled(sc: Scenario, rate_hz: float) -> Scenario:
    duration_s = sc.n_samples / sc.sample_rate_hz
    return dataclasses.replace(sc, sample_rate_hz=rate_hz,
                               n_samples=int(round(duration_s * rate_hz)))


#: variant name -> what it does to a scenario, generated
VARIANTS: dict[str, Callable[[Scenario], SyntheticTest]] = {
    "rate_20khz": lambda sc: generate(_rescaled(sc, 20_000.0)),
    "rate_5khz": lambda sc: generate(_rescaled(sc, 5_000.0)),
    "short_approach": lambda sc: generate(dataclasses.replace(sc, contact_time_s=0.004)),
    "long_record": lambda sc: generate(dataclasses.replace(
        sc, n_samples=int(round(6.0 * sc.sample_rate_hz)))),
    "mirrored": lambda sc: mirrored(generate(sc)),
}
