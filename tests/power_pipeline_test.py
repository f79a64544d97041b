"""The power chain on the paper design: drag -> spring, motor -> battery; paper check; bad input."""

from __future__ import annotations

from pathlib import Path

import pytest

from inpipe_design.calc.battery import HOUR, discharge_time
from inpipe_design.config.catalog import catalog_entry
from inpipe_design.errors import ConfigError, InfeasibleDesignError
from inpipe_design.pipeline import design as registry
from inpipe_design.pipeline.battery import PAPER_BATTERY, battery_pack
from inpipe_design.pipeline.design import run_until, step_spec


def test_spring_does_not_need_the_battery_and_the_pack_gives_the_supply():
    # Issue 11 item 4 (one voltage budget): the selected pack's voltage feeds the motor point, the PID output
    # limit and the simulation, so the battery step now comes before them (before: motor, then battery).
    assert step_spec("spring").needs == ("drag",)
    assert registry.STEP_ORDER == ["drag", "spring", "battery", "motor", "pid", "dynamics", "lqr", "simulate"]
    assert [s.name for s in registry.EXTRA_STEPS] == ["region", "network"]
    assert set(step_spec("battery").needs) == {"drag", "spring"}
    assert set(step_spec("motor").needs) == {"drag", "spring", "battery"}
    assert set(step_spec("pid").needs) == {"battery"}
    assert set(step_spec("dynamics").needs) == {"spring", "motor"}
    assert set(step_spec("simulate").needs) == {"drag", "dynamics", "lqr", "pid", "battery"}


def test_paper_battery_meets_three_hours(paper_config):
    results = run_until(paper_config, "battery")
    s = results["battery"].summary
    assert s["target_duration_h"] == pytest.approx(3.0)
    assert s["converged"]
    assert s["duration_h"] >= 3.0
    assert s["inspection_range_m"] == pytest.approx(0.5 * s["duration_h"] * HOUR)
    assert all(m.passed for m in results["battery"].margins)
    # Budget adds up to the pack's rated energy.
    b = s["energy_budget"]
    assert b["motors_Wh"] + b["electronics_Wh"] + b["reserve_Wh"] == pytest.approx(b["rated_energy_Wh"])
    for key in ("duration_h", "capacity_Ah", "battery", "discharge_time_h"):
        assert key in s["iterations"][0]


def test_paper_check_states_the_implied_current(paper_config):
    s = run_until(paper_config, "battery")["battery"].summary["paper_check"]
    # 15 A h in 3 h implies 5 A drawn (paper section III.B), i.e. P = 15 A h * 12 V / (3 * 3 h) = 20 W per motor.
    assert s["paper_implied_current_A"] == pytest.approx(5.0)
    assert s["paper_implied_power_per_motor_W"] == pytest.approx(20.0)
    assert "5 A" in s["statement"]
    # The statement's duration is the catalog pack's Peukert time at the modelled current.
    pack = battery_pack(catalog_entry("batteries", PAPER_BATTERY["catalog_entry"], "test"))
    t = discharge_time(pack, s["modelled_current_A"], paper_config.flow.temperature) / HOUR
    assert s["paper_pack_discharge_time_at_modelled_current_h"] == pytest.approx(t)


def test_mission_length_sets_the_duration(paper_config):
    config = paper_config.model_copy(deep=True)
    config.battery.target_duration = None
    config.battery.mission_length = 2700.0  # 2.7 km at 0.5 m/s = 1.5 h
    s = run_until(config, "battery")["battery"].summary
    assert s["target_duration_h"] == pytest.approx(1.5)


def test_no_pack_fits_the_case_is_infeasible(paper_config):
    config = paper_config.model_copy(deep=True)
    config.battery.case_height = 0.01
    with pytest.raises(InfeasibleDesignError, match="battery.case_length.*no candidate battery fits"):
        run_until(config, "battery")


def test_battery_voltage_below_the_motors_need_fails_the_margin(paper_config):
    """The voltage is a selection constraint, not a pre-filter: the pack is still selected and its margin fails."""
    config = paper_config.model_copy(deep=True)
    config.battery.model = "ncr18650b_3s3p"   # 10.8 V nominal, 7.5 V at its 3 x 2.5 V cut-off
    config.flow.robot_speed = 1.0             # back-EMF + bridge drop about 11.6 V, above even 10.8 V
    result = run_until(config, "battery")["battery"]
    margins = {m.name: m for m in result.margins}
    assert not margins["battery.voltage"].passed
    # checked at the end of discharge: the cut-off voltage minus the sag, below 7.5 V
    assert margins["battery.voltage"].value == pytest.approx(result.summary["supply_voltage_end_of_discharge_V"])
    assert margins["battery.voltage"].value < 7.5
    assert "closest, ncr18650b_3s3p" in margins["battery.voltage"].cause
    assert result.summary["selection_constraints_met"] is False
    assert "falls short" in result.summary["convergence_reason"]


def test_selection_prefers_a_pack_that_meets_the_constraints(paper_config):
    """Hand check: at 0.5 m/s the bridges need v_m + V_drop; a 3S pack at its 7.5 V cut-off gives less once the drop
    is large (a 3.3 V drop, as the L298N's), the 4S3P pack (10 V cut-off) more, so the loop picks the 4S pack."""
    config = paper_config.model_copy(deep=True)
    config.motor.driver = "st_l298n"
    result = run_until(config, "battery")["battery"]
    need = result.summary["supply_voltage_required_V"]
    assert 7.5 < need < 10.0
    assert result.summary["battery"]["name"] == "ncr18650b_4s3p"
    assert result.summary["selection_constraints_met"] is True
    assert result.passed
    three_s = [r for r in result.summary["rejected_packs"] if r["battery"] == "ncr18650b_3s3p"]
    assert three_s and "at the end of discharge is below" in three_s[0]["reason"]


def test_battery_current_above_the_rating_fails_the_margin(paper_config):
    """A 3S1P NCR18650B pack is rated 4.87 A (one cell); 5 A of electronics alone exceed it."""
    config = paper_config.model_copy(deep=True)
    config.battery.model = "ncr18650b_3s1p"
    config.battery.electronics_current = 5.0
    config.battery.target_duration = 60.0
    result = run_until(config, "battery")["battery"]
    failed = [m.name for m in result.margins if not m.passed]
    assert failed == ["battery.current"]
    assert result.summary["current_end_of_discharge_A"] > 5.0


def test_unreachable_duration_fails_the_margin_and_terminates(paper_config):
    config = paper_config.model_copy(deep=True)
    config.battery.target_duration = 100 * HOUR
    result = run_until(config, "battery")["battery"]
    assert not result.summary["converged"]
    assert not result.passed
    assert [m.name for m in result.margins if not m.passed] == ["battery.duration"]


def test_unknown_battery_candidate_is_a_config_error(paper_config):
    config = paper_config.model_copy(deep=True)
    config.battery.candidates = ["no_such_pack"]
    with pytest.raises(ConfigError, match="battery.candidates.*no such entry"):
        run_until(config, "battery")


def test_docs_explain_the_models_with_sources():
    from pathlib import Path

    text = (Path(__file__).resolve().parents[1] / "docs" / "power.md").read_text(encoding="utf-8")
    for needle in ("Tanaka", "Metrologia", "Barlow, Rae and Pope", "calibrat", "Peukert", "eq 18", "Fig. 10",
                   "unconfirmed", "datasheet", "5 A", "mismatch"):
        assert needle.lower() in text.lower(), needle


def test_paper_pack_voltage_budget_by_hand():
    # Issue 11 item 4, on the published design (two L298N chips). The 3S3P NCR18650B pack: R_int = 3 x 45 mohm / 3
    # = 45 mohm, cut-off 3 x 2.5 V = 7.5 V. Load: 3 bridges at v_m + V_drop and i of the motor point (P = 3 (v_m +
    # V_drop) i), constant 2 x (50 + 24) mA (L298 quiescent + logic) + 0.15 A (electronics).
    # V = V_oc - R (P / V + I_c): the larger root of V^2 - (V_oc - R I_c) V + R P = 0.
    from inpipe_design.config import load_config

    # The pack is pinned: with the L298's drop no 3S pack meets the voltage at its cut-off, so the selection itself
    # now takes the 4S3P pack (test_selection_prefers_a_pack_that_meets_the_constraints); the hand check is on 3S3P.
    published = load_config(Path(__file__).resolve().parents[1] / "configs" / "paper-as-published.yaml",
                            ["battery.model=ncr18650b_3s3p"])
    results = run_until(published, "motor")
    battery, motor = results["battery"], results["motor"]
    s = battery.summary
    point = motor.payload.point
    p = 3 * point.supply_voltage_required_V * point.current_A
    i_c = 2 * (0.050 + 0.024) + 0.15

    def root(v_oc):
        b = v_oc - r * i_c
        return (b + (b * b - 4 * r * p) ** 0.5) / 2

    # The selected pack is 3S of NCR18650B cells, P in parallel: R_int = 3 x 45 mohm / P.
    name = s["battery"]["name"]
    assert name.startswith("ncr18650b_3s")
    parallel = int(name.rsplit("s", 1)[1].rstrip("p"))
    r = 3 * 0.045 / parallel
    assert s["battery"]["internal_resistance_ohm"] == pytest.approx(r)
    assert s["supply_voltage_V"] == pytest.approx(root(10.8), rel=1e-9)
    assert s["supply_voltage_end_of_discharge_V"] == pytest.approx(root(7.5), rel=1e-9)
    assert s["current_A"] == pytest.approx(p / root(10.8) + i_c, rel=1e-9)
    # V_eod = V_cutoff - R_int I at its own (larger) current
    assert s["supply_voltage_end_of_discharge_V"] == pytest.approx(7.5 - r * s["current_end_of_discharge_A"])
    rows = s["voltage_budget_iterations"]
    assert [row["supply"] for row in rows].count("nominal") == s["voltage_budget"]["nominal"]["iterations"]
    assert rows[0]["terminal_voltage_V"] == pytest.approx(10.8 - r * (p / 10.8 + i_c))  # first iteration from V_oc
    # The motor step checks the point at both supplies, from the same pack.
    m = {x.name: x for x in motor.margins}
    assert m["motor.voltage"].limit == pytest.approx(root(10.8) - point.driver_drop_V)
    assert m["motor.voltage_end_of_discharge"].limit == pytest.approx(root(7.5) - point.driver_drop_V)
    assert motor.summary["voltage_budget_iterations"] == rows
    # The loop's answer is the last row of its table (converged at the 3S3P pack).
    assert s["selected_iteration"] == len(s["iterations"]) and s["iterations"][-1]["battery"] == name


def test_sizing_traction_is_read_in_one_place(paper_config, monkeypatch):
    # The battery and motor steps take the sizing traction only from pipeline.traction.sizing_traction.
    from inpipe_design.pipeline import motor as motor_module

    results = run_until(paper_config, "motor")
    original = motor_module.sizing_traction
    monkeypatch.setattr(motor_module, "sizing_traction", lambda drag, spring=None: 2 * original(drag, spring))
    doubled = run_until(paper_config, "motor")
    for step in ("battery", "motor"):
        assert doubled[step].summary["motor"]["wheel_torque_N_m"] == pytest.approx(
            2 * results[step].summary["motor"]["wheel_torque_N_m"])
