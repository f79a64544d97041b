"""calc.network on hand calculations: the drag and press traction at a radius, trip timing, departure windows,
turn angles and a pack's usable energy."""

from __future__ import annotations

import math

import numpy as np
import pytest

from inpipe_design.calc.battery import BatteryPack
from inpipe_design.calc.drag import DragGeometry
from inpipe_design.calc.geometry import ArmGeometry
from inpipe_design.calc.network import (
    departure_windows,
    pipe_drag,
    press_traction,
    trip_times,
    turn_angles,
    usable_pack_energy,
)

GEOMETRY = DragGeometry(body_diameter=0.1, arm_width=0.02, wheel_width=0.015, hinge_radius=0.05, arm_length=0.21,
                        wheel_radius=0.025)
ARM = ArmGeometry(hinge_radius=0.05, arm_length=0.21, wheel_radius=0.025, anchor_arm=0.103, anchor_body=0.036,
                  free_length=0.115)


def test_pipe_drag_is_the_drag_law_at_each_radius_and_flow():
    radius, flow = 0.15, 0.8
    beta = math.asin((radius - 0.05 - 0.025) / 0.21)
    area = math.pi * 0.1**2 / 4 + 3 * (0.02 * (0.05 + 0.21 * math.sin(beta) - 0.05) + 0.015 * 2 * 0.025)
    blockage = area / (math.pi * radius**2)
    expected = 0.5 * 1000.0 * 0.9 * area * (0.5 + flow) ** 2 / (1 - blockage) ** 2
    drag, b = pipe_drag(radius, flow, 0.5, density=1000.0, drag_coefficient=0.9, geometry=GEOMETRY)
    assert float(drag) == pytest.approx(expected, rel=1e-12)
    assert float(b) == pytest.approx(blockage, rel=1e-12)
    # hours x pipes: broadcasts, and the flow's sign does not matter (the robot always goes against it)
    drags, _ = pipe_drag(np.array([0.15, 0.2]), np.array([[0.8, 0.1], [-0.8, 0.0]]), 0.5, density=1000.0,
                         drag_coefficient=0.9, geometry=GEOMETRY)
    assert drags.shape == (2, 2) and drags[0, 0] == pytest.approx(expected) and drags[1, 0] == pytest.approx(expected)


def test_press_traction_without_rolling_resistance_is_the_papers_f_s_equal_to_F_d_over_3():
    traction, margin = press_traction(0.2, 18.0, stiffness=60e3, arm=ARM, mass=2.0, inclination=0.0,
                                      number_of_wheels=3, friction_coefficient=0.8, rolling_resistance_coefficient=0.0)
    assert float(traction) == pytest.approx(6.0)
    assert float(margin) > 1.0  # a 60 kN/m spring presses far more than 6 N / 0.8 + m g


def test_trip_times_follow_the_lengths_at_the_speed():
    enter, leave = trip_times([100.0, 50.0, 250.0], 0.5)
    assert list(enter) == [0.0, 200.0, 300.0]
    assert list(leave) == [200.0, 300.0, 800.0]


def test_departure_windows_by_hand():
    # Two pipes, four hourly steps; pipe 1 is too fast at step 2. The trip is 0.5 h in pipe 0 then 1 h in pipe 1,
    # so a departure at d finds pipe 1 at steps d and d + 1 (floor(0.5) = 0, floor(1.5) = 1).
    passes = np.array([[True, True], [True, True], [True, False], [True, True]])
    windows = departure_windows(passes, enter=[0.0, 1800.0], leave=[1800.0, 5400.0], step=3600.0, period_steps=4)
    assert list(windows) == [True, False, False, True]
    # a single snapshot: every time maps onto its one step
    assert list(departure_windows(np.array([[True]]), [0.0], [1e6], 3600.0, 1)) == [True]


def test_turn_angles_by_hand():
    angles = turn_angles([(0, 0), (1, 0), (1, 1), (0, 1), (0, 1)])
    assert angles[0] == pytest.approx(math.pi / 2) and angles[1] == pytest.approx(math.pi / 2)
    assert math.isnan(angles[2])  # no direction into a repeated point
    assert turn_angles([(0, 0), (1, 0), (2, 0)])[0] == pytest.approx(0.0)
    assert turn_angles([(0, 0), (1, 0), (0, 0)])[0] == pytest.approx(math.pi)


def test_usable_pack_energy_is_nominal_energy_times_dod_and_temperature_fraction():
    pack = BatteryPack(name="p", nominal_voltage=10.8, capacity=10.05 * 3600, rated_hours=5 * 3600,
                       peukert_exponent=1.05, max_continuous_current=10, usable_dod=0.8,
                       cold_capacity_fraction_0C=0.8, mass=0.5, length=0.1, width=0.05, height=0.05)
    assert usable_pack_energy(pack, 298.15) == pytest.approx(10.8 * 10.05 * 0.8)
    assert usable_pack_energy(pack, 298.15, 0.5) == pytest.approx(10.8 * 10.05 * 0.5)
    assert usable_pack_energy(pack, 273.15) == pytest.approx(10.8 * 10.05 * 0.8 * 0.8)  # f_T(0 degC) = f_0
