"""EN 12767 passive-safety classification of a support-structure impact test (2007 edition).

EN 12767:2007 grades a support structure for road equipment (a lighting column, a sign post)
by two results of full-scale impact tests:

* the energy absorption category HE, LE or NE, from the vehicle's exit speed in the test at the
  speed class (50, 70 or 100 km/h): EN 12767:2007, Table 2;
* the occupant safety level 1, 2 or 3 (3 the safest), from ASI and THIV in that test, with the
  limits of the category: EN 12767:2007, Table 3. A structure for levels 1 to 3 must also pass
  a low-speed test at 35 km/h with ASI <= 1.0 and THIV <= 27 km/h (Table 3). Level 4 ("no
  occupant safety requirement") is no pass/fail level: a test beyond level 1's limits is
  reported as ``"none"``.

The 2019 edition renamed the levels (letters) and changed the classes; this module reports the
2007 classification only. The tables below are written from the 2007 edition as data in one
place (``ENERGY_ABSORPTION_KMH``, ``OCCUPANT_SAFETY_LIMITS``, ``LOW_SPEED_LIMITS``); check them
against your copy of the standard before a certification use. The impact speed tolerance
``IMPACT_SPEED_TOLERANCE`` is this tool's assumption (docs/severity.md).

Public API: ``nominal_test_speed_kmh``, ``energy_absorption``, ``occupant_safety_level``,
``en12767_report``. Speeds go in as m/s (SI) except where a name says ``_kmh``.
"""

from __future__ import annotations

import math
from typing import Any

from crash_pipeline.core.units import KMH_PER_MPS
from crash_pipeline.errors import CrashInputError

__all__ = [
    "ENERGY_ABSORPTION_KMH",
    "IMPACT_SPEED_TOLERANCE",
    "LOW_SPEED_KMH",
    "LOW_SPEED_LIMITS",
    "OCCUPANT_SAFETY_LIMITS",
    "SPEED_CLASSES_KMH",
    "en12767_report",
    "energy_absorption",
    "nominal_test_speed_kmh",
    "occupant_safety_level",
]

#: nominal speed of the mandatory low-speed test, km/h (EN 12767:2007)
LOW_SPEED_KMH = 35.0
#: nominal impact speeds of the speed-class tests, km/h (EN 12767:2007, Table 2)
SPEED_CLASSES_KMH = (50.0, 70.0, 100.0)
#: accepted impact speed around a nominal test speed, as fractions of it: (below, above).
#: This tool's assumption: the impact speed may exceed the nominal speed by up to 10 % and
#: fall short of it by up to 3 %.
IMPACT_SPEED_TOLERANCE = (0.03, 0.10)

#: EN 12767:2007, Table 2: energy absorption category by exit speed ve (km/h) for each
#: speed class, as (category, upper bound of ve) in order; a category holds
#: previous bound < ve <= its bound (the first from ve = 0 on). HE at 50 km/h is ve = 0.
ENERGY_ABSORPTION_KMH: dict[float, tuple[tuple[str, float], ...]] = {
    50.0: (("HE", 0.0), ("LE", 5.0), ("NE", 50.0)),
    70.0: (("HE", 5.0), ("LE", 30.0), ("NE", 70.0)),
    100.0: (("HE", 50.0), ("LE", 70.0), ("NE", 100.0)),
}

#: EN 12767:2007, Table 3: occupant safety limits of the speed-class test for each energy
#: absorption category, as (level, ASI max, THIV max km/h), the safest level first.
OCCUPANT_SAFETY_LIMITS: dict[str, tuple[tuple[int, float, float], ...]] = {
    "HE": ((3, 1.0, 27.0), (2, 1.2, 33.0), (1, 1.4, 44.0)),
    "LE": ((3, 1.0, 27.0), (2, 1.2, 33.0), (1, 1.4, 44.0)),
    "NE": ((3, 0.6, 11.0), (2, 1.0, 27.0), (1, 1.2, 33.0)),
}

#: EN 12767:2007, Table 3: limits of the low-speed test at 35 km/h, (ASI max, THIV max km/h),
#: the same for levels 1 to 3 of every category
LOW_SPEED_LIMITS = (1.0, 27.0)

# km/h: absorbs the float rounding of the m/s -> km/h conversion, so that a speed given exactly
# at a table bound counts as at it
_ROUNDING_KMH = 1e-9
# km/h: below this a 50 km/h test's exit speed may be integration drift of a stopped vehicle
_NEAR_STOP_KMH = 1.0
_WHERE = "en12767"


def _speed_range_kmh(nominal_kmh: float) -> tuple[float, float]:
    below, above = IMPACT_SPEED_TOLERANCE
    return nominal_kmh * (1.0 - below), nominal_kmh * (1.0 + above)


def nominal_test_speed_kmh(impact_speed_kmh: float) -> float | None:
    """The nominal EN 12767 test speed (km/h) whose tolerance holds ``impact_speed_kmh``.

    35 km/h (low-speed test) or a speed class of EN 12767:2007, Table 2 (50, 70, 100 km/h),
    each accepted from nominal − 3 % to nominal + 10 % (``IMPACT_SPEED_TOLERANCE``); None when
    the speed is no test speed.
    """
    v = float(impact_speed_kmh)
    for nominal in (LOW_SPEED_KMH, *SPEED_CLASSES_KMH):
        lo, hi = _speed_range_kmh(nominal)
        if lo - _ROUNDING_KMH <= v <= hi + _ROUNDING_KMH:
            return nominal
    return None


def energy_absorption(speed_class_kmh: float, exit_speed_kmh: float
                      ) -> tuple[str, tuple[float, float]]:
    """EN 12767:2007, Table 2: the category (HE, LE, NE) and its exit-speed band (km/h).

    The band is (lower, upper): lower < ve <= upper, for the first category 0 <= ve <= upper.
    An exit speed above NE's bound (the nominal speed; possible within the +10 % impact speed
    tolerance) counts as NE.
    """
    if speed_class_kmh not in ENERGY_ABSORPTION_KMH:
        raise CrashInputError(_WHERE, f"speed class {speed_class_kmh!r} km/h is not one of "
                                      f"{sorted(ENERGY_ABSORPTION_KMH)}")
    ve = float(exit_speed_kmh)
    lower = 0.0
    bands = ENERGY_ABSORPTION_KMH[speed_class_kmh]
    for category, upper in bands:
        if ve <= upper + _ROUNDING_KMH:
            return category, (lower, upper)
        lower = upper
    category, upper = bands[-1]
    return category, (bands[-2][1], upper)


def occupant_safety_level(category: str, asi_2010: float, thiv_kmh: float | None
                          ) -> tuple[int | str | None, tuple[int, float, float] | None]:
    """EN 12767:2007, Table 3: the best level whose ASI and THIV limits the test meets.

    Returns (level, (level, ASI max, THIV max) of the limits that decided it). The level is
    3, 2 or 1, or ``"none"`` when level 1's limits are exceeded (the decision then rests on
    level 1's limits). A limit met exactly passes. ``thiv_kmh`` None (no head impact within
    the record) gives (None, None) unless the ASI alone exceeds level 1's limit.
    """
    if category not in OCCUPANT_SAFETY_LIMITS:
        raise CrashInputError(_WHERE, f"energy absorption category {category!r} is not one of "
                                      f"{sorted(OCCUPANT_SAFETY_LIMITS)}")
    rows = OCCUPANT_SAFETY_LIMITS[category]
    lowest = rows[-1]
    if asi_2010 > lowest[1]:
        return "none", lowest
    if thiv_kmh is None:
        return None, None
    for row in rows:
        _, asi_max, thiv_max = row
        if asi_2010 <= asi_max and thiv_kmh <= thiv_max:
            return row[0], row
    return "none", lowest


def _check(x: float | None, name: str, *, allow_none: bool = False,
           nonnegative: bool = True) -> float | None:
    if x is None:
        if allow_none:
            return None
        raise CrashInputError(_WHERE, f"{name} is missing")
    v = float(x)
    if not math.isfinite(v) or (nonnegative and v < 0.0):
        raise CrashInputError(_WHERE, f"{name} must be a finite number"
                                      f"{' >= 0' if nonnegative else ''}, got {x!r}")
    return v


def en12767_report(impact_speed_mps: float, exit_speed_mps: float, asi_2010: float,
                   thiv_kmh: float | None) -> dict[str, Any]:
    """The report.json ``severity.en12767`` section of one test (EN 12767:2007).

    ``impact_speed_mps``: speed at contact, > 0. ``exit_speed_mps``: the vehicle's speed at the
    end of the event window along its direction of travel at contact; negative (moving
    backward, a rebound) is taken by its magnitude, with a note. ``asi_2010``: the EN 1317-1
    ASI; ``thiv_kmh``: the THIV, None when the head did not reach the flail-space boundary.

    Keys: ``impact_speed_kmh``, ``exit_speed_kmh``, ``test`` (``"low_speed_35"``,
    ``"speed_class_50"``, ``"speed_class_70"``, ``"speed_class_100"`` or None),
    ``energy_absorption`` (Table 2, speed-class tests only), ``occupant_safety_level``
    (Table 3: 3, 2, 1 or ``"none"``; speed-class tests only), ``low_speed_requirement_met``
    (35 km/h test only), ``limits`` (those that decided, or None) and ``notes``.
    """
    v0 = _check(impact_speed_mps, "impact_speed_mps")
    assert v0 is not None
    if v0 <= 0.0:
        raise CrashInputError(_WHERE, f"impact_speed_mps must be > 0, got {impact_speed_mps!r}")
    ve_signed = _check(exit_speed_mps, "exit_speed_mps", nonnegative=False)
    asi_value = _check(asi_2010, "asi_2010")
    thiv = _check(thiv_kmh, "thiv_kmh", allow_none=True)
    assert ve_signed is not None and asi_value is not None

    v0_kmh = v0 * KMH_PER_MPS
    ve_kmh = abs(ve_signed) * KMH_PER_MPS
    notes = ["exit speed: the vehicle speed at the end of the event window; EN 12767 measures "
             "it 12 m past the impact point, so the two differ when the vehicle is still "
             "slowing down at the end of the window or stops within 12 m"]
    if ve_signed < 0.0:
        notes.append(f"the vehicle moves backward at the end of the window (rebound): its "
                     f"speed magnitude {ve_kmh:.2f} km/h is taken as the exit speed")
    out: dict[str, Any] = {
        "impact_speed_kmh": round(v0_kmh, 3),
        "exit_speed_kmh": round(ve_kmh, 3),
        "test": None,
        "energy_absorption": None,
        "occupant_safety_level": None,
        "low_speed_requirement_met": None,
        "limits": None,
        "notes": notes,
    }
    nominal = nominal_test_speed_kmh(v0_kmh)
    if nominal is None:
        speeds = ", ".join(f"{s:g}" for s in (LOW_SPEED_KMH, *SPEED_CLASSES_KMH))
        below, above = IMPACT_SPEED_TOLERANCE
        notes.append(f"impact speed {v0_kmh:.2f} km/h is no EN 12767 test speed ({speeds} km/h, "
                     f"-{100 * below:g} % to +{100 * above:g} %): no classification")
        return out
    thiv_text = "undetermined" if thiv is None else f"{thiv:.2f} km/h"
    no_head = ("THIV undetermined (the head did not reach the flail-space boundary within the "
               "record)")

    if nominal == LOW_SPEED_KMH:
        out["test"] = "low_speed_35"
        asi_max, thiv_max = LOW_SPEED_LIMITS
        out["limits"] = {"asi_max": asi_max, "thiv_max_kmh": thiv_max}
        notes.append("35 km/h test: EN 12767 uses it for the low-speed requirement of levels "
                     "1 to 3 only, so no energy absorption category")
        if asi_value > asi_max:
            out["low_speed_requirement_met"] = False
        elif thiv is None:
            notes.append(f"{no_head}: the low-speed requirement cannot be decided "
                         f"(ASI {asi_value:.3f} <= {asi_max:g})")
        else:
            out["low_speed_requirement_met"] = bool(thiv <= thiv_max)
        if out["low_speed_requirement_met"] is not None:
            verdict = "met" if out["low_speed_requirement_met"] else "not met"
            notes.append(f"low-speed requirement {verdict}: ASI {asi_value:.3f} (limit "
                         f"{asi_max:g}), THIV {thiv_text} (limit {thiv_max:g} km/h)")
        return out

    out["test"] = f"speed_class_{nominal:g}"
    category, band = energy_absorption(nominal, ve_kmh)
    out["energy_absorption"] = category
    if ve_kmh > band[1] + _ROUNDING_KMH:
        notes.append(f"exit speed {ve_kmh:.2f} km/h is above the {nominal:g} km/h class's NE "
                     f"bound ({band[1]:g} km/h, the impact speed exceeds the nominal): taken as "
                     f"NE")
    if nominal == 50.0 and category == "LE" and ve_kmh < _NEAR_STOP_KMH:
        notes.append(f"HE at 50 km/h needs the vehicle to stop (ve = 0); an exit speed of "
                     f"{ve_kmh:.2f} km/h may be integration drift of a stopped vehicle")
    level, row = occupant_safety_level(category, asi_value, thiv)
    out["occupant_safety_level"] = level
    out["limits"] = {"exit_speed_band_kmh": [band[0], band[1]]}
    if row is not None:
        out["limits"].update({"level": row[0], "asi_max": row[1], "thiv_max_kmh": row[2]})
    if level is None:
        notes.append(f"{no_head}: the occupant safety level cannot be derived "
                     f"(ASI {asi_value:.3f})")
    elif level == "none" and row is not None:
        notes.append(f"level 1 limits of {category} exceeded (ASI {asi_value:.3f}, limit "
                     f"{row[1]:g}; THIV {thiv_text}, limit {row[2]:g} km/h): only level 4 "
                     f"(no occupant safety requirement) remains, which is no pass/fail level")
    notes.append("the low-speed test at 35 km/h, also required for levels 1 to 3, is a "
                 "separate test")
    return out
