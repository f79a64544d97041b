"""``inpipe motor``: gear-motor operating point at the extreme condition and its margins (paper eqs 4-5)."""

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

__all__ = ["motor"]


def motor(config: ConfigArg = None, set_: SetOpt = None, as_json: JsonOpt = False, out: OutOpt = None,
          no_cache: NoCacheOpt = False, debug: DebugOpt = False) -> None:
    """Torque, current, speed, voltage and power of each gear-motor at the extreme condition, with margins."""
    with guarded(debug):
        cfg = load(config, set_, out=out)
        results = run_chain(cfg, "motor", no_cache=no_cache, figures=("motor",) if out else ())
        result = results["motor"]
        document = {"design": cfg.name, "drag_force_N": results["drag"].summary["drag_force_N"], **result.to_json()}

        def text() -> str:
            s = result.summary
            lines = [f"Gear-motor {s['gearmotor']['name']} with {s['driver']['name']} of '{cfg.name}' at "
                     f"f_s = {s['traction_per_wheel_N']:.4g} N per wheel ({s['traction_per_wheel_source']})", "",
                     steps_text(result.steps), "",
                     f"supply: {s['supply_voltage_V']:.4g} V nominal ({s['supply_voltage_source']}), "
                     f"{s['supply_voltage_end_of_discharge_V']:.4g} V at end of discharge "
                     f"({s['supply_voltage_end_of_discharge_source']}); voltage headroom "
                     f"{s['voltage_headroom_V']:.4g} V nominal, {s['voltage_headroom_end_of_discharge_V']:.4g} V at "
                     f"end of discharge"]
            if s["voltage_budget_iterations"]:
                lines.append("voltage budget iterations: " + "; ".join(
                    f"{row['supply']} #{row['iteration']} {row['terminal_voltage_V']:.5g} V / {row['current_A']:.4g} A"
                    for row in s["voltage_budget_iterations"]))
            if s["unconfirmed_catalog_values"]:
                lines += ["", f"note: {len(s['unconfirmed_catalog_values'])} catalog values are not confirmed against "
                              "a datasheet (docs/power.md): " + ", ".join(s["unconfirmed_catalog_values"])]
            return "\n".join(lines)

        emit([result], document=document, as_json=as_json, out=out, json_name="motor.json",
             text=text, config=cfg)
