"""``inpipe drag``, ``inpipe motor``, ``inpipe battery``: JSON contract, files, exit codes for bad input."""

from __future__ import annotations

import json
from pathlib import Path

import pytest

JSON_KEYS = ("drag_force_N", "traction_per_wheel_N", "motor", "capacity_Ah", "duration_h", "converged",
             "iterations", "inspection_range_m", "margins")


def test_battery_json_keys(cli, tmp_cache):
    result = cli("battery", "--json")
    doc = json.loads(result.stdout)
    assert result.exit_code == (0 if doc["passed"] else 1), result.output  # the verdict follows the margins
    for key in JSON_KEYS:
        assert key in doc
    for key in ("supply_voltage_V", "supply_voltage_end_of_discharge_V", "voltage_budget", "voltage_budget_iterations",
                "selected_iteration"):
        assert key in doc
    assert {"supply", "iteration", "terminal_voltage_V", "current_A"} <= set(doc["voltage_budget_iterations"][0])
    assert doc["iterations"][doc["selected_iteration"] - 1]["selected"]
    for key in ("current_A", "terminal_voltage_V", "motor_torque_N_m", "motor_speed_rad_per_s"):
        assert key in doc["motor"]
    assert {"duration_h", "capacity_Ah", "battery", "discharge_time_h"} <= set(doc["iterations"][0])
    assert doc["drag_force_N"] == pytest.approx(18.0, rel=0.01)
    assert {m["name"] for m in doc["margins"]} >= {"motor.torque", "motor.speed", "motor.voltage", "motor.current",
                                                   "motor.voltage_end_of_discharge", "battery.duration"}


def test_battery_out_writes_the_figures(cli, tmp_path, tmp_cache):
    result = cli("battery", "--out", tmp_path / "out")
    doc = json.loads((tmp_path / "out" / "battery.json").read_text())
    assert result.exit_code == (0 if doc["passed"] else 1), result.output
    for name in ("battery.json", "battery_iterations.png", "discharge_curve.png", "battery_iterations.csv",
                 "voltage_budget_iterations.csv"):
        assert (tmp_path / "out" / name).is_file()


def test_drag_text_and_png(cli, tmp_path, tmp_cache):
    result = cli("drag", "--out", tmp_path / "d")
    assert result.exit_code == 0, result.output
    assert "F_d = 18" in result.stdout
    assert (tmp_path / "d" / "drag_curve.png").is_file()
    assert (tmp_path / "d" / "drag_curve.csv").is_file()


def test_motor_command(cli, tmp_cache):
    # The published design (configs/paper-as-published.yaml): the paper's two L298N chips.
    published = Path(__file__).resolve().parents[1] / "configs" / "paper-as-published.yaml"
    # The 3S3P pack pinned: with the L298's drop the selection alone takes the 4S3P pack (issue 12, the end-of-
    # discharge voltage is a selection constraint); the hand check below is on the 3S pack.
    pin = ("--set", "battery.model=ncr18650b_3s3p")
    result = cli("motor", published, *pin, "--json")
    doc = json.loads(result.stdout)
    assert result.exit_code == (0 if doc["passed"] else 1), result.output
    assert doc["motor"]["current_A"] > 0
    # The supply is the selected 3S pack under load (issue 11): V^2 - (V_pack - R I_c) V + R P = 0 with
    # V_pack = 10.8 V, R its internal resistance, I_c = 2 x (50 + 24) mA + 0.15 A, P = 3 (v_m + V_drop) i of the point.
    power = 3 * doc["motor"]["supply_voltage_required_V"] * doc["motor"]["current_A"]
    battery = json.loads(cli("battery", published, *pin, "--json").stdout)
    r = battery["voltage_budget"]["nominal"]["internal_resistance_ohm"]
    b = 10.8 - r * 0.298
    assert doc["supply_voltage_V"] == pytest.approx((b + (b * b - 4 * r * power) ** 0.5) / 2, rel=1e-4)
    pack = battery["battery"]["name"]
    assert doc["supply_voltage_source"] == f"battery: {pack}, nominal"
    assert doc["supply_voltage_end_of_discharge_source"] == f"battery: {pack}, end of discharge"
    assert doc["supply_voltage_end_of_discharge_V"] < 7.5  # 3 x 2.5 V cut-off minus the sag
    assert [row["supply"] for row in doc["voltage_budget_iterations"]][0] == "nominal"
    margins = {m["name"]: m for m in doc["margins"]}
    assert margins["motor.voltage"]["limit"] == pytest.approx(doc["supply_voltage_V"] - doc["motor"]["driver_drop_V"])
    assert margins["motor.voltage_end_of_discharge"]["limit"] == pytest.approx(
        doc["supply_voltage_end_of_discharge_V"] - doc["motor"]["driver_drop_V"])
    # The L298N from its datasheet (2 A per channel, 46 V), SI keys with unit suffixes.
    assert doc["driver"]["max_continuous_current_A"] == pytest.approx(2.0)
    assert doc["driver"]["max_supply_voltage_V"] == pytest.approx(46.0)
    assert {"drop_offset_V", "drop_resistance_ohm", "quiescent_current_A", "logic_current_A"} <= set(doc["driver"])


@pytest.mark.parametrize(("args", "code", "text"), [
    (("battery", "--set", "flow.flow_speed=0.7 m"), 2, "flow.flow_speed"),
    (("battery", "--set", "motor.model=dcx99"), 2, "motor.model"),
    (("battery", "--set", "battery.model=''"), 2, "battery.model is empty"),
    (("battery", "--set", "battery.case_height=10 mm"), 2, "no candidate battery fits"),
    (("battery", "--set", "battery.model=ncr18650b_3s3p", "--set", "flow.robot_speed=1 m/s"), 1,
     "battery.voltage"),
    (("battery", "--set", "battery.target_duration=100 h"), 1, "battery.duration"),
    (("drag", "--set", "flow.temperature=60 degC"), 2, "flow.temperature"),
])
def test_bad_input_exit_codes(cli, tmp_cache, args, code, text):
    result = cli(*args)
    assert result.exit_code == code, result.output
    assert text in result.output
    assert "Traceback" not in result.output


def test_motor_speed_above_rating_fails_a_margin(cli, tmp_cache):
    # 1.1 m/s on 25 mm wheels through 26:1: 26 * 44 rad/s = 1144 rad/s > 10000 rpm = 1047 rad/s. The battery step
    # now runs first: through the L298N no pack gives the back EMF + drop (about 14.5 V), so the low-drop TB6612FNG
    # with the 4S pack (13.9 V under load) lets the motor step run and fail its margins.
    result = cli("motor", "--set", "flow.robot_speed=1.1 m/s", "--set", "motor.driver=toshiba_tb6612fng")
    assert result.exit_code == 1, result.output
    assert "motor.speed" in result.output


def test_explicit_supply_overrides_the_pack(cli, tmp_cache):
    result = cli("motor", "--json", "--set", "motor.supply_voltage=12 V")
    doc = json.loads(result.stdout)
    assert doc["supply_voltage_V"] == pytest.approx(12.0)
    assert doc["supply_voltage_source"] == "override: motor.supply_voltage"
    # A fixed supply does not discharge: both corners are 12 V, and the source says so.
    assert doc["supply_voltage_end_of_discharge_V"] == pytest.approx(12.0)
    assert doc["supply_voltage_end_of_discharge_source"].startswith("override: motor.supply_voltage")
    assert doc["voltage_budget_iterations"] == []
