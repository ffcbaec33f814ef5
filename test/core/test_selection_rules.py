"""The first choice of a diagnosis between a sensor effect and vehicle physics, on fits whose
figures are set by hand (the rules alone; their end-to-end effect is in test/bench)."""

from __future__ import annotations

from crash_pipeline.core.diagnosis.data import CandidateFit
from crash_pipeline.core.diagnosis.select import _first_choice

THRESHOLD = 5.0


def _fit(name: str, delta_ic: float, *, plausible: bool = True,
         explains_record: bool = True, rms_g: float = 1.0) -> CandidateFit:
    f = CandidateFit(effects=(name,), k_n_per_m=1e6, c_ns_per_m=1e4, params={name: {}},
                     chi2=1.0, chi2_eff=1.0, n_params=3, delta_ic=delta_ic,
                     plausible=plausible, explains_record=explains_record)
    f.rms_accel_g = rms_g
    return f


def _closer_than(rms_g: float):
    return lambda f: f.rms_accel_g <= rms_g


def test_a_clearly_better_sensor_effect_is_chosen() -> None:
    clock = _fit("time_offset", 58.0)
    assert _first_choice([clock, _fit("hysteresis", 30.0)], THRESHOLD) is clock


def test_car_physics_that_explains_as_much_keeps_the_sensor_from_blame() -> None:
    # its parameters not determined, or past a bound (not plausible): the record reads as
    # the car
    hysteresis = _fit("hysteresis", 80.0, plausible=False)
    assert _first_choice([hysteresis, _fit("time_offset", 58.0)], THRESHOLD) is None
    # within the threshold below the sensor effect counts as well
    hysteresis.delta_ic = 54.0
    assert _first_choice([_fit("time_offset", 58.0), hysteresis], THRESHOLD) is None


def test_car_physics_ruled_out_for_its_physics_does_not() -> None:
    # absent, or below the noise: the record does not read as it
    ruled_out = _fit("stiffness_hardening", 80.0, plausible=False, explains_record=False)
    clock = _fit("time_offset", 58.0)
    assert _first_choice([ruled_out, clock], THRESHOLD) is clock
    # and one that explains clearly less does not either
    weak = _fit("hysteresis", 40.0, plausible=False)
    assert _first_choice([clock, weak], THRESHOLD) is clock


def test_a_sensor_effect_that_fails_next_to_vehicle_physics_is_not_blamed() -> None:
    # shallow 7500/3: a 1.72 ms late clock (61) fitted with the hysteresis (18) falls to
    # 1.01 +- 0.37 ms, inside its 1 ms tolerance: the car goes first, not the clock
    clock, hysteresis = _fit("time_offset", 61.0), _fit("hysteresis", 18.0)

    def together(a: CandidateFit, b: CandidateFit, *, rejected: list[str]) -> CandidateFit:
        both = _fit("both", 65.0, plausible=False)
        both.effects, both.rejected = a.effects + b.effects, rejected
        return both

    def shrinks(a, b):
        return together(a, b, rejected=["time_offset"])

    def holds(a, b):
        return together(a, b, rejected=[])

    assert _first_choice([clock, hysteresis], THRESHOLD, together=shrinks) is hysteresis
    assert _first_choice([clock, hysteresis], THRESHOLD, together=holds) is clock
    # vehicle physics that is not significant is not fitted next to it
    weak = _fit("hysteresis", 4.0)
    assert _first_choice([clock, weak], THRESHOLD, together=shrinks) is clock


def test_a_single_that_fits_the_crash_worse_is_not_chosen_first() -> None:
    # oblique 7100/5: a hardening (203) fitted the event window worse than the baseline
    # (1.13 against 0.91 g), the whole selection was withdrawn at the end
    hardening = _fit("stiffness_hardening", 203.0, rms_g=1.13)
    damping = _fit("rate_damping", 160.0, rms_g=0.85)
    closer = _closer_than(0.91)
    assert _first_choice([hardening, damping], THRESHOLD) is hardening
    assert _first_choice([hardening, damping], THRESHOLD, closer=closer) is damping
    assert _first_choice([hardening], THRESHOLD, closer=closer) is None


def test_vehicle_physics_passed_over_still_keeps_the_sensor_from_blame() -> None:
    # physics that explains as much as the clock but fits the crash worse: nothing is said,
    # the clock is not named in its place
    clock = _fit("time_offset", 58.0, rms_g=0.8)
    hysteresis = _fit("hysteresis", 57.0, rms_g=1.2)
    assert _first_choice([clock, hysteresis], THRESHOLD, closer=_closer_than(1.0)) is None
    # and its look-alike, when it may not be chosen, leaves nothing either
    clock.params = {"time_offset": {"offset_s": 0.002}}       # late: a soft onset looks alike
    onset = _fit("soft_onset", 40.0, rms_g=1.2)
    assert _first_choice([clock, onset], THRESHOLD, closer=_closer_than(1.0)) is None
    assert _first_choice([clock, onset], THRESHOLD) is onset
