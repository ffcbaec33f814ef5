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

:data:`PHYSICS_VARIANTS` change the physics instead, past the suites' ranges (20-30 m/s,
15-25 deg, 900-1800 kg), with the case's effect as drawn: a tool tuned inside those ranges
must stay honest just outside them (a slow test yaws half as fast, a shallow one barely
crushes, a heavy one crushes deeper).

- ``slow_13mps``, ``fast_36mps``: the impact speed;
- ``shallow_11deg``, ``steep_32deg``: the impact angle;
- ``heavy_x1.6``: mass and yaw inertia (simulated and stated) 1.6 times the case's.
"""

from __future__ import annotations

import dataclasses
from collections.abc import Callable

import numpy as np

from .generate import generate
from .scenario import Scenario, SyntheticTest

__all__ = ["PHYSICS_VARIANTS", "VARIANTS", "mirrored"]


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


def _heavier(sc: Scenario, factor: float) -> Scenario:
    stated = dict(sc.stated_geometry)
    if "yaw_inertia_kgm2" in stated:
        stated["yaw_inertia_kgm2"] = round(stated["yaw_inertia_kgm2"] * factor, -1)
    return dataclasses.replace(sc, mass_kg=sc.mass_kg * factor,
                               yaw_inertia_kgm2=sc.yaw_inertia_kgm2 * factor,
                               stated_geometry=stated)


#: variant name -> the case with other physics, generated (module docstring)
PHYSICS_VARIANTS: dict[str, Callable[[Scenario], SyntheticTest]] = {
    "slow_13mps": lambda sc: generate(dataclasses.replace(sc, speed_mps=13.0)),
    "fast_36mps": lambda sc: generate(dataclasses.replace(sc, speed_mps=36.0)),
    "shallow_11deg": lambda sc: generate(dataclasses.replace(sc, angle_deg=11.0)),
    "steep_32deg": lambda sc: generate(dataclasses.replace(sc, angle_deg=32.0)),
    "heavy_x1.6": lambda sc: generate(_heavier(sc, 1.6)),
}
