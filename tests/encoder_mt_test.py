"""The encoder speed by the M/T method (``sensors.encoder.speed_method: mt``) against a hand count.

The bundled design (configs/paper.yaml, which uses M/T since issue 18): 1024 counts per motor turn (ENX 16 EASY)
on the 26:1 GPX22UP gearhead, so N = 26,624 pulses per wheel turn; wheel radius R_w = 25 mm; the 4 us Arduino
micros() timer; T_s = 5 ms.

Hand count at v = 0.35 m/s: one pitch is 2 pi R_w / N = 5.900 um of travel, a pulse every T_c = 5.900 um / 0.35 m/s
= 16.857 us. Both ends of a period are read off the 4 us timer (rounded down), so a read period is 4 or 5 ticks,
16 or 20 us, and eq 25 reads 5.900 um / 16 us = 0.3687 m/s or 5.900 um / 20 us = 0.2950 m/s: +5.3 % / -15.7 %, a
spread of 21 % (about +/-10 % around the mean), whatever the sample.

M/T: a 5 ms sample holds n >= floor(5 ms / 16.857 us) = 296 pulses, so the first-to-last span is at least
295 T_c = 4.973 ms; the two timer reads err by less than one tick together, so the reading is within
4 us / (4.973 ms - 4 us) = 8.05e-4 of v, i.e. 0.35 m/s +/- 0.28 mm/s.
"""

from __future__ import annotations

import math

import numpy as np
import pytest

from inpipe_design.config import load_config
from inpipe_design.control.observer import EncoderSpeed
from inpipe_design.errors import ConfigError
from inpipe_design.pipeline.motor import gearmotor
from inpipe_design.pipeline.simulate import pulses_per_wheel_turn

SPEED = 0.35  # [m/s] the paper's highest tracked velocity


@pytest.fixture(scope="module")
def bundled():
    config = load_config(None)
    enc = config.sensors.encoder
    return {"pulses": pulses_per_wheel_turn(enc, gearmotor(config).gear_ratio), "radius": config.robot.wheel_radius,
            "tick": enc.timer_resolution, "sample": config.control.sample_time, "method": enc.speed_method}


def _readings(design, method, speed, samples=400, start_phase=0.37):
    """Encoder readings [m/s] at every sample of a wheel turning at constant ``speed``, starting mid-pitch."""
    encoder = EncoderSpeed(design["pulses"], design["radius"], design["tick"], timeout=0.1, shape=(1,),
                           method=method)
    pitch = 2 * math.pi / design["pulses"]
    out = []
    for k in range(samples):
        t = k * design["sample"]
        angle = (start_phase * pitch + speed * t / design["radius"]) * np.ones(1)
        out.append(float(encoder.update(t, angle)[0]))
    return np.array(out)


def test_the_bundled_encoder_is_the_hand_counted_one(bundled):
    assert bundled["pulses"] == 1024 * 26 == 26_624
    assert bundled["radius"] == pytest.approx(0.025)
    assert bundled["tick"] == pytest.approx(4e-6)
    assert bundled["sample"] == pytest.approx(5e-3)
    # issue 18: the bundled design reads the speed by M/T (configs/paper.yaml); the paper's eq 25 is last_period,
    # still the schema's default (tests/hold_feedforward_test.py checks the key reaches the loop)
    assert bundled["method"] == "mt"


def test_last_period_reading_jumps_between_two_tick_counts(bundled):
    readings = _readings(bundled, "last_period", SPEED)[1:]  # the first sample only starts the count
    travel_per_pulse = 2 * math.pi * 0.025 / 26_624  # 5.900e-6 m
    assert travel_per_pulse / SPEED == pytest.approx(16.857e-6, rel=1e-4)
    four_ticks, five_ticks = travel_per_pulse / 16e-6, travel_per_pulse / 20e-6
    assert four_ticks == pytest.approx(0.3687, abs=1e-4) and five_ticks == pytest.approx(0.2950, abs=1e-4)
    on_four = np.isclose(readings, four_ticks, rtol=1e-9)
    on_five = np.isclose(readings, five_ticks, rtol=1e-9)
    assert np.all(on_four | on_five)
    assert 50 < on_four.sum() and 50 < on_five.sum()  # it alternates, it does not sit on one value
    assert (readings.max() - readings.min()) / SPEED == pytest.approx(0.21, abs=0.005)


def test_mt_reading_is_within_the_hand_derived_quantization_bound(bundled):
    readings = _readings(bundled, "mt", SPEED)[1:]
    period = 2 * math.pi * 0.025 / 26_624 / SPEED
    span = (math.floor(5e-3 / period) - 1) * period  # 295 periods, 4.973 ms
    bound = 4e-6 / (span - 4e-6)
    assert bound == pytest.approx(8.05e-4, rel=2e-3)
    assert np.max(np.abs(readings / SPEED - 1)) <= bound
    assert np.max(np.abs(readings / SPEED - 1)) > 0.1 * bound  # the timer's quantization still shows


def test_mt_reading_backwards(bundled):
    readings = _readings(bundled, "mt", -SPEED)[1:]
    assert np.all(np.abs(readings / -SPEED - 1) <= 8.05e-4)


def test_mt_falls_back_to_the_last_period_below_three_pulses_a_sample(bundled):
    # 0.002 m/s: 339 pulses/s, 1.7 per 5 ms sample: never 3, so M/T is eq 25 exactly.
    slow = 0.002
    assert slow * 26_624 / (2 * math.pi * 0.025) * 5e-3 < 2
    np.testing.assert_array_equal(_readings(bundled, "mt", slow), _readings(bundled, "last_period", slow))


def test_mt_reading_right_after_a_sample_without_pulses():
    # 3 pulses in the first interval, none in the next: the reading keeps the M/T speed (2 pitches over the span),
    # it must not fall to one pitch over that span (a third of it).
    encoder = EncoderSpeed(100, 1.0, 0.0, timeout=10.0, method="mt")
    pitch = 2 * math.pi / 100
    encoder.update(0.0, 0.5 * pitch)
    v1 = encoder.update(1.0, 3.5 * pitch)  # levels 1, 2, 3 crossed at t = 1/6, 1/2, 5/6 s
    v2 = encoder.update(2.0, 3.9 * pitch)  # no level crossed
    assert v1 == pytest.approx(2 * pitch / (5 / 6 - 1 / 6))
    assert v2 == pytest.approx(v1)


def test_unknown_method_is_refused():
    with pytest.raises(ValueError, match="speed method 'fast'"):
        EncoderSpeed(100, 1.0, 0.0, timeout=1.0, method="fast")


def test_config_key_is_read_and_checked():
    config = load_config(None, ["sensors.encoder.speed_method=mt"])
    assert config.sensors.encoder.speed_method == "mt"
    with pytest.raises(ConfigError, match="speed_method"):
        load_config(None, ["sensors.encoder.speed_method=average"])
