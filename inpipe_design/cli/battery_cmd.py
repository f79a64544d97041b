"""``inpipe battery``: minimum battery and operation duration by the Fig. 10 loop (paper eq 18)."""

from __future__ import annotations

from inpipe_design.cli.common import (
    ConfigArg,
    DebugOpt,
    JsonOpt,
    NoCacheOpt,
    OutOpt,
    SetOpt,
    emit,
    guarded,
    load,
    run_chain,
)
from inpipe_design.cli.render import steps_text

__all__ = ["battery"]


def battery(config: ConfigArg = None, set_: SetOpt = None, as_json: JsonOpt = False, out: OutOpt = None,
            no_cache: NoCacheOpt = False, debug: DebugOpt = False) -> None:
    """Battery for the target duration at the extreme condition: every iteration, margins, paper check."""
    with guarded(debug):
        cfg = load(config, set_, out=out)
        # The motor point against the selected pack's supply comes after it.
        results = run_chain(cfg, "motor", no_cache=no_cache, figures=("battery", "motor") if out else ())
        drag, result, motor = results["drag"], results["battery"], results["motor"]
        document = {"design": cfg.name, **result.to_json()}
        document["margins"] = [m.to_dict() for r in (result, motor) for m in r.margins]
        document["steps"] = [s.to_dict() for r in (drag, result) for s in r.steps]
        document["passed"] = motor.passed and result.passed

        def text() -> str:
            s = result.summary
            rows = ["  #  assumed h [h]  C eq 18 [A h]  battery                      C [A h]  V [V]   I [A]   t [h]"]
            for it in s["iterations"]:
                mark = "*" if it["selected"] else " "
                rows.append(f"{it['iteration']:3d}{mark} {it['duration_h']:12.3f}  {it['capacity_Ah']:13.3f}  "
                            f"{it['battery']:<27}  {it['selected_capacity_Ah']:7.2f}  {it['terminal_voltage_V']:6.3f}  "
                            f"{it['current_A']:5.3f}  {it['discharge_time_h']:6.3f}")
            b = s["energy_budget"]
            vb = s["voltage_budget"]
            budget = ["  supply            #  V [V]     I [A]"]
            for row in s["voltage_budget_iterations"]:
                budget.append(f"  {row['supply']:<16} {row['iteration']:2d}  {row['terminal_voltage_V']:8.5f}  "
                              f"{row['current_A']:7.5f}")
            lines = [
                f"Battery sizing of '{cfg.name}': target {s['target_duration_h']:.4g} h "
                f"({s['target_duration_source']}), F_d = {s['drag_force_N']:.4g} N, "
                f"f_s = {s['traction_per_wheel_N']:.4g} N ({s['traction_per_wheel_source']})", "",
                steps_text(result.steps), "",
                "Fig. 10 iterations (* the answer; V: the pack's terminal voltage under load):", *rows, "",
                f"{'converged' if s['converged'] else 'NOT converged'}: {s['convergence_reason']}",
                f"selected {s['battery']['name']} ({s['battery']['description']}): {s['capacity_Ah']:.4g} A h at "
                f"{s['battery']['nominal_voltage_V']:.3g} V, {s['battery']['mass_kg']:.3g} kg; lasts "
                f"{s['duration_h']:.3g} h at {s['current_A']:.3g} A; inspection range "
                f"{s['inspection_range_m'] / 1e3:.3g} km",
                f"voltage budget: R_int = {s['battery']['internal_resistance_ohm']:.4g} ohm; nominal "
                f"{vb['nominal']['open_circuit_voltage_V']:.4g} V -> {s['supply_voltage_V']:.4g} V under load "
                f"({vb['nominal']['iterations']} iterations); end of discharge "
                f"{vb['end_of_discharge']['open_circuit_voltage_V']:.4g} V -> "
                f"{s['supply_voltage_end_of_discharge_V']:.4g} V at {s['current_end_of_discharge_A']:.3g} A "
                f"({vb['end_of_discharge']['iterations']} iterations); the motors need "
                f"{s['supply_voltage_required_V']:.4g} V",
                *budget,
                f"energy over {b['duration_h']:.3g} h: motors {b['motors_Wh']:.3g} Wh ({b['motors_fraction']:.0%}), "
                f"electronics {b['electronics_Wh']:.3g} Wh ({b['electronics_fraction']:.0%}), reserve "
                f"{b['reserve_Wh']:.3g} Wh ({b['reserve_fraction']:.0%}) of {b['rated_energy_Wh']:.4g} Wh",
                "", "paper check: " + s["paper_check"]["statement"],
            ]
            return "\n".join(lines)

        emit([result, motor], document=document, as_json=as_json, out=out, json_name="battery.json",
             text=text, config=cfg)
