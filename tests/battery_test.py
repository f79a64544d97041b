"""Battery sizing: eq 18 and Peukert against hand arithmetic, the Fig. 10 loop's convergence and termination."""

from __future__ import annotations

import math

import pytest

from inpipe_design.calc.battery import (
    HOUR,
    BatteryPack,
    capacity_for_duration,
    discharge_time,
    eq18_capacity,
    fits_case,
    loaded_supply,
    pack_from_cells,
    peukert_discharge_time,
    size_battery,
    temperature_capacity_fraction,
)

T25 = 298.15


def _pack(name, capacity_ah, *, voltage=12.0, k=1.0, dod=1.0, cold=1.0, size=0.05, max_current=50.0):
    return BatteryPack(name=name, nominal_voltage=voltage, capacity=capacity_ah * HOUR, rated_hours=5 * HOUR,
                       peukert_exponent=k, max_continuous_current=max_current, usable_dod=dod,
                       cold_capacity_fraction_0C=cold, mass=0.05 * capacity_ah, length=size, width=size, height=size,
                       internal_resistance=0.0, cutoff_voltage=0.75 * voltage)


def test_eq18_paper_numbers_by_hand():
    # Paper eq 18: C = 3 P h / V_n; 3 motors x 20 W x 3 h / 12 V = 15 A h (the paper's 15 A h for 3 h).
    assert eq18_capacity(3, 20.0, 3 * HOUR, 12.0) / HOUR == pytest.approx(15.0)
    # 3 x 19.56 W x 3 h / 12 V = 14.67 A h
    assert eq18_capacity(3, 19.56, 3 * HOUR, 12.0) / HOUR == pytest.approx(14.67)


def test_peukert_closed_form():
    # t = H (C / (I H))^k: 10 A h rated over 5 h, k = 1.2, I = 4 A -> 5 h * 0.5^1.2 = 2.17638 h.
    t = peukert_discharge_time(10 * HOUR, 5 * HOUR, 4.0, 1.2) / HOUR
    assert t == pytest.approx(5.0 * math.exp(1.2 * math.log(0.5)))
    assert t == pytest.approx(2.176376, rel=1e-6)
    # At the rated current C / H the pack lasts exactly H, whatever k.
    assert peukert_discharge_time(10 * HOUR, 5 * HOUR, 2.0, 1.3) / HOUR == pytest.approx(5.0)
    # k = 1 is the ideal C / I.
    assert peukert_discharge_time(10 * HOUR, 5 * HOUR, 4.0, 1.0) / HOUR == pytest.approx(2.5)


def test_discharge_time_applies_dod_and_temperature():
    pack = _pack("p", 10, k=1.2, dod=0.8, cold=0.8)
    # At 0 degC the fraction is 0.8; t = 0.8 * 0.8 * 2.176376 h.
    assert discharge_time(pack, 4.0, 273.15) / HOUR == pytest.approx(0.64 * 2.176376, rel=1e-6)
    assert temperature_capacity_fraction(T25, 0.8) == pytest.approx(1.0)
    assert temperature_capacity_fraction(T25 + 15, 0.8) == pytest.approx(1.0)
    assert temperature_capacity_fraction(273.15 + 12.5, 0.8) == pytest.approx(0.9)


def test_capacity_for_duration_inverts_discharge_time():
    pack = _pack("p", 10, k=1.1, dod=0.8)
    t = discharge_time(pack, 3.0, T25)
    assert capacity_for_duration(t, 3.0, pack.rated_hours, 1.1, 0.8) == pytest.approx(pack.capacity)


def test_pack_from_cells_by_hand():
    cell = {"nominal_voltage": 3.6, "capacity": 3.0 * HOUR, "rated_hours": 5 * HOUR, "peukert_exponent": 1.05,
            "max_continuous_current": 5.0, "usable_dod": 0.8, "cold_capacity_fraction_0C": 0.85, "mass": 0.05,
            "diameter": 0.0186, "height": 0.0653, "internal_resistance": 0.05, "cutoff_voltage": 2.5}
    pack = pack_from_cells("3s4p", cell, 3, 4)
    assert pack.nominal_voltage == pytest.approx(10.8)
    # R_int = S R_cell / P = 3 x 0.05 / 4 = 0.0375 ohm; V_cutoff = S x 2.5 V = 7.5 V.
    assert pack.internal_resistance == pytest.approx(0.0375)
    assert pack.cutoff_voltage == pytest.approx(7.5)
    assert pack.capacity_Ah == pytest.approx(12.0)
    assert pack.max_continuous_current == pytest.approx(20.0)
    assert pack.mass == pytest.approx(12 * 0.05 * 1.15)
    assert (pack.length, pack.width, pack.height) == pytest.approx((0.0693, 4 * 0.0186 + 0.004, 3 * 0.0186 + 0.004))
    assert fits_case(pack, (0.1, 0.08, 0.07))
    assert not fits_case(pack, (0.1, 0.07, 0.05))


def _sizing(packs, target_h, current=2.0, **kw):
    return size_battery(packs=packs, current_for=lambda p: current, number_of_motors=3, rated_power=20.0,
                        motor_nominal_voltage=12.0, target_duration=target_h * HOUR, temperature=T25, **kw)


def test_loop_corrects_eq18_to_the_modelled_current():
    # Ideal packs (k = 1, DoD 1): t = C / 2 A. Eq 18 asks 15 A h for 3 h (the rated 5 A); the modelled 2 A
    # needs only 6 A h, so the loop moves down to the 6 A h pack: exactly 3 h.
    packs = [_pack(f"p{c}", c) for c in (4, 6, 8, 15, 20)]
    result = _sizing(packs, 3.0)
    assert result.converged
    assert result.pack.name == "p6"
    assert result.discharge_time / HOUR == pytest.approx(3.0)
    assert [it.battery for it in result.iterations] == ["p15", "p6"]
    assert result.iterations[0].capacity / HOUR == pytest.approx(15.0)


def test_loop_stops_at_catalog_granularity():
    # 7 A h is needed at 2 A for 3.5 h; packs of 6 and 10 A h: 10 A h is the smallest that meets it (5 h).
    result = _sizing([_pack("p6", 6), _pack("p10", 10)], 3.5)
    assert result.converged
    assert result.pack.name == "p10"
    assert "catalog" in result.reason or "cycle" in result.reason


def test_loop_terminates_when_no_pack_can_meet_the_target():
    # The largest pack lasts 10 h at 2 A; 100 h cannot be met: stop, say so, return the best achievable.
    packs = [_pack(f"p{c}", c) for c in (4, 6, 20)]
    result = _sizing(packs, 100.0, max_iterations=1000)
    assert not result.converged
    assert result.pack.name == "p20"
    assert result.discharge_time / HOUR == pytest.approx(10.0)
    assert len(result.iterations) < 10
    assert "best achievable" in result.reason


def test_single_fixed_pack_reports_plainly():
    result = _sizing([_pack("p6", 6)], 10.0)  # lasts 3 h at 2 A, 10 h asked
    assert not result.converged
    assert result.reason.startswith("the only candidate pack")
    assert len(result.iterations) == 1
    result = _sizing([_pack("p30", 30)], 10.0)  # lasts 15 h
    assert result.converged
    assert result.reason == "the only candidate pack meets the target"


# --- terminal voltage under load (the voltage budget, issue 11 item 4) -------------------------------------------

def _supply(v_oc, r, **kw):
    args = {"number_of_motors": 1, "bridge_input_voltage": 10.0, "motor_current": 1.0, "drivers_current": 0.0,
            "electronics_current": 0.0, **kw}
    return loaded_supply(v_oc, r, **args)


def test_loaded_supply_iterates_to_the_root_of_the_power_balance():
    # 12 V, 0.5 ohm, one bridge taking 10 V x 1 A = 10 W: V = 12 - 0.5 x 10 / V, V^2 - 12 V + 5 = 0,
    # V = (12 + sqrt(124)) / 2 = 11.56776 V, I = 10 / V = 0.864471 A.
    point = _supply(12.0, 0.5)
    assert point.converged
    assert point.voltage == pytest.approx((12 + math.sqrt(124)) / 2, rel=1e-9)
    assert point.voltage == pytest.approx(11.56776, rel=1e-6)
    assert point.current == pytest.approx(0.864471, rel=1e-5)
    assert point.sag == pytest.approx(0.5 * point.current, rel=1e-9)
    # By hand: I_1 = 10 / 12 = 0.833333 A, V_1 = 12 - 0.416667 = 11.583333 V; I_2 = 10 / 11.583333 = 0.863309 A,
    # V_2 = 11.568345 V.
    (v1, i1), (v2, i2) = point.iterations[:2]
    assert (v1, i1) == pytest.approx((11.583333, 0.833333), rel=1e-6)
    assert (v2, i2) == pytest.approx((11.568345, 0.863309), rel=1e-6)
    assert 3 <= len(point.iterations) <= 12
    rows = point.iteration_rows("nominal")
    assert rows[0] == {"supply": "nominal", "iteration": 1, "terminal_voltage_V": v1, "current_A": i1}


def test_loaded_supply_with_constant_currents_and_no_resistance():
    # R = 0: no sag, one iteration; I = n (v_m + V_drop) i / V + I_drivers + I_el = 3 x 8 x 1 / 12 + 0.1 + 0.2.
    point = _supply(12.0, 0.0, number_of_motors=3, bridge_input_voltage=8.0, drivers_current=0.1,
                    electronics_current=0.2)
    assert point.converged and point.voltage == pytest.approx(12.0)
    assert point.current == pytest.approx(2.3)
    # The constant currents sag too: V^2 - (12 - 0.1 x 0.3) V + 0.1 x 24 = 0.
    point = _supply(12.0, 0.1, number_of_motors=3, bridge_input_voltage=8.0, drivers_current=0.1,
                    electronics_current=0.2)
    b = 12.0 - 0.1 * 0.3
    assert point.voltage == pytest.approx((b + math.sqrt(b * b - 4 * 0.1 * 24.0)) / 2, rel=1e-9)


def test_end_of_discharge_voltage_is_the_cutoff_minus_the_sag_at_its_own_current():
    # 3S of 2.5 V cut-off = 7.5 V, 45 mohm, 21.75 W of bridges + 0.298 A: V_eod = 7.5 - 0.045 I(V_eod).
    p, i_c, r = 21.75, 0.298, 0.045
    eod = loaded_supply(7.5, r, number_of_motors=1, bridge_input_voltage=21.75, motor_current=1.0,
                        drivers_current=i_c, electronics_current=0.0)
    b = 7.5 - r * i_c
    v = (b + math.sqrt(b * b - 4 * r * p)) / 2
    assert eod.voltage == pytest.approx(v, rel=1e-9)
    assert eod.voltage == pytest.approx(7.5 - r * (p / v + i_c), rel=1e-9)
    assert eod.voltage == pytest.approx(7.3535, abs=1e-4)  # 7.5 - 0.045 x (21.75 / 7.3535 + 0.298) A


def test_loaded_supply_reports_a_collapse():
    # 12 V, 2 ohm, 20 W: 144 - 4 x 2 x 20 < 0, no operating point: the voltage collapses.
    point = _supply(12.0, 2.0, bridge_input_voltage=20.0)
    assert not point.converged
    assert point.voltage == 0.0 and math.isinf(point.current)


# --- the Fig. 10 loop decides inside each iteration (issue 11 item 6) ---------------------------------------------

def _sizing_ah(packs, target_h, current_for, **kw):
    """Eq 18 with n = 1, P = 12 W, V_n = 12 V: C_k [A h] = h_k [h], so the table reads by hand."""
    return size_battery(packs=packs, current_for=current_for, number_of_motors=1, rated_power=12.0,
                        motor_nominal_voltage=12.0, target_duration=target_h * HOUR, temperature=T25, **kw)


def test_each_iteration_selects_its_pack_at_its_own_current_and_a_cycle_picks_from_the_table():
    # Ideal packs (k = 1, DoD 1, 25 degC): t = C / I with I = 14.4 W / V_pack (the pack's own current).
    # A: 2.5 A h at 24 V (0.6 A, 4.17 h), B: 3 A h at 12 V (1.2 A, 2.5 h), C: 4 A h at 12 V (1.2 A, 3.33 h).
    packs = [_pack("A", 2.5, voltage=24.0), _pack("B", 3.0), _pack("C", 4.0)]
    result = _sizing_ah(packs, 3.0, lambda p: 14.4 / p.nominal_voltage)
    # h = 3 -> C = 3 A h -> B (2.5 h); h = 3 x 3 / 2.5 = 3.6 -> C (3.333 h); h = 3.6 x 0.9 = 3.24 -> C;
    # h = 3.24 x 0.9 = 2.916 -> B again after C: a cycle {B, C}; of its rows only C meets 3 h.
    rows = [(it.duration / HOUR, it.capacity / HOUR, it.battery, it.current, it.discharge_time / HOUR)
            for it in result.iterations]
    expected = [(3.0, 3.0, "B", 1.2, 2.5), (3.6, 3.6, "C", 1.2, 10 / 3), (3.24, 3.24, "C", 1.2, 10 / 3),
                (2.916, 2.916, "B", 1.2, 2.5)]
    assert len(rows) == len(expected)
    for got, want in zip(rows, expected, strict=True):
        assert got[2] == want[2]
        assert got[:2] + got[3:] == pytest.approx(want[:2] + want[3:], rel=1e-9)
    assert result.converged
    assert result.pack.name == "C" and result.selected_iteration == 2   # its latest row in the cycle
    assert result.discharge_time / HOUR == pytest.approx(10 / 3)
    assert "cycle" in result.reason and "C is taken" in result.reason
    # A (the smallest pack that would meet 3 h) never appears in the table, so it is not the answer.
    assert "A" not in {it.battery for it in result.iterations}


def test_answer_is_the_last_row_when_the_loop_converges():
    # Same packs, 2.4 h asked: h = 2.4 -> C = 2.4 A h -> A (2.5 A h at 24 V): 2.5 / 0.6 = 4.17 h, too long;
    # A is the smallest candidate, nothing smaller: stop on A (last row).
    packs = [_pack("A", 2.5, voltage=24.0), _pack("B", 3.0), _pack("C", 4.0)]
    result = _sizing_ah(packs, 2.4, lambda p: 14.4 / p.nominal_voltage)
    assert [it.battery for it in result.iterations] == ["A"]
    assert result.converged and result.pack.name == "A" and "catalog step" in result.reason
    # 3.2 h asked: h = 3.2 -> C (4 A h): 3.333 h, within 5 % of 3.2 h: converged on the first row.
    result = _sizing_ah(packs, 3.2, lambda p: 14.4 / p.nominal_voltage)
    assert [it.battery for it in result.iterations] == ["C"]
    assert result.selected_iteration == 0 and result.converged


def test_max_iterations_takes_the_last_row():
    # One pass only: h = 3 h -> eq 18 asks 3 x 20 W x 3 h / 12 V = 15 A h -> p15 (7.5 h at 2 A). The answer is
    # that row (before, the loop returned p6, a pack it never selected); not converged.
    packs = [_pack(f"p{c}", c) for c in (4, 6, 8, 15, 20)]
    result = _sizing(packs, 3.0, max_iterations=1)
    assert [it.battery for it in result.iterations] == ["p15"]
    assert result.pack.name == "p15" and result.discharge_time / HOUR == pytest.approx(7.5)
    assert not result.converged and "max_iterations" in result.reason


# --- pack screening: the case is a filter, voltage and current are constraints (issue 12) -------------------------

def test_screening_keeps_the_packs_that_meet_the_constraints():
    from inpipe_design.calc.battery import screen_packs

    packs = [_pack("low", 4, voltage=6.0), _pack("ok", 6), _pack("weak", 8, max_current=1.0),
             _pack("huge", 10, size=1.0)]
    screening = screen_packs(packs, case=(0.1, 0.1, 0.1), required_voltage=9.0, current_for=lambda p: 2.0,
                             voltage_for=lambda p: p.cutoff_voltage, corner="at the end of discharge")
    assert [p.name for p in screening.candidates] == ["ok"]   # 12 V x 0.75 = 9 V >= 9 V, 2 A <= 50 A
    assert screening.constraints_met and screening.shortfall == ""
    reasons = {r["battery"]: r["reason"] for r in screening.rejected}
    assert set(reasons) == {"low", "weak", "huge"}
    assert "4.5 V at the end of discharge is below the 9 V" in reasons["low"]
    assert "2 A at the end of discharge exceeds its 1 A rating" in reasons["weak"]
    assert "does not fit the case" in reasons["huge"]


def test_screening_takes_the_closest_pack_when_none_meets_the_constraints():
    from inpipe_design.calc.battery import screen_packs

    # worst ratio min(V_cutoff / 9 V, I_max / 2 A) by hand: a 4.5 / 9 = 0.5; b min(9 / 9, 1 / 2) = 0.5;
    # c 6.75 / 9 = 0.75: c is the closest
    packs = [_pack("a", 4, voltage=6.0), _pack("b", 6, max_current=1.0), _pack("c", 8, voltage=9.0)]
    screening = screen_packs(packs, case=(0.1, 0.1, 0.1), required_voltage=9.0, current_for=lambda p: 2.0,
                             voltage_for=lambda p: p.cutoff_voltage)
    assert [p.name for p in screening.candidates] == ["c"]
    assert not screening.constraints_met
    assert "the closest, c, is taken" in screening.shortfall and "6.75 V" in screening.shortfall
    assert {r["battery"] for r in screening.rejected} == {"a", "b"}


def test_screening_without_a_pack_in_the_case_is_infeasible():
    from inpipe_design.calc.battery import screen_packs
    from inpipe_design.errors import InfeasibleDesignError

    with pytest.raises(InfeasibleDesignError, match="no candidate battery fits the case"):
        screen_packs([_pack("huge", 10, size=1.0)], case=(0.1, 0.1, 0.1), required_voltage=1.0,
                     current_for=lambda p: 1.0)
