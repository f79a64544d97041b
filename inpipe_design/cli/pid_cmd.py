"""``inpipe pid``: wheel-speed PID loops from the gear-motor model (paper eqs 4-5, section IV.B)."""

from __future__ import annotations

import math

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

__all__ = ["pid"]


def pid(config: ConfigArg = None, set_: SetOpt = None, as_json: JsonOpt = False, out: OutOpt = None,
        no_cache: NoCacheOpt = False, debug: DebugOpt = False) -> None:
    """Design the wheel-speed PID by pole placement, discretize it, report step metrics and loop margins."""
    with guarded(debug):
        cfg = load(config, set_, out=out)
        result = run_chain(cfg, "pid", no_cache=no_cache, figures=("pid",) if out else ())["pid"]
        document = {"design": cfg.name, **result.to_json()}

        def text() -> str:
            s, g = result.summary, result.summary["gains"]
            gm = s["gain_margin"]
            gm_text = "inf" if math.isinf(gm) else f"{gm:.3g} ({s['gain_margin_dB']:.1f} dB)"
            lines = [
                f"Wheel-speed PID of '{cfg.name}' ({s['method']}: w_n = {s['bandwidth_rad_per_s']:.4g} rad/s, "
                f"zeta = {s['damping']:.3g}, T_s = {g['sample_time_s'] * 1e3:.4g} ms)",
                "",
                steps_text(result.steps),
                "",
                f"Kp = {g['kp_V_s_per_rad']:.5g} V*s/rad, Ki = {g['ki_V_per_rad']:.5g} V/rad, "
                f"Kd = {g['kd_V_s2_per_rad']:.5g} V*s^2/rad, anti-windup {g['anti_windup']}, "
                f"limit +/-{g['output_limit_V']:.4g} V (supply {s['supply_voltage_V']:.4g} V from "
                f"{s['supply_voltage_source']}, minus the driver's V_0)",
                f"step to {s['step_wheel_speed_rad_per_s']:.4g} rad/s ({s['step_robot_speed_m_per_s']:.3g} m/s): "
                f"rise {s['rise_time_s'] * 1e3:.1f} ms, overshoot {s['overshoot_pct']:.2f} %, "
                f"settling (2 %) {s['settling_time_s'] * 1e3:.1f} ms, peak {s['peak_voltage_V']:.3g} V",
                f"sampled loop (computation delay {s['loop_margins']['computation_delay_samples']} sample(s)): phase "
                f"margin {s['phase_margin_deg']:.1f} deg at {s['gain_crossover_rad_per_s']:.4g} rad/s, gain margin "
                f"{gm_text}",
            ]
            return "\n".join(lines)

        emit([result], document=document, as_json=as_json, out=out, json_name="pid.json",
             text=text, config=cfg)
