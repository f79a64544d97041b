"""``inpipe drag``: drag at the extreme flow condition and the traction per wheel (paper section III, Fig. 7)."""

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

__all__ = ["drag"]


def drag(config: ConfigArg = None, set_: SetOpt = None, as_json: JsonOpt = False, out: OutOpt = None,
         no_cache: NoCacheOpt = False, debug: DebugOpt = False) -> None:
    """Drag on the robot against the flow (or flow.drag_force from CFD) and the traction each wheel must give."""
    with guarded(debug):
        cfg = load(config, set_, out=out)
        done = run_chain(cfg, "spring", no_cache=no_cache, figures=("drag",) if out else ())
        result, spring = done["drag"], done["spring"].summary
        # The traction couples with the spring's real press (docs/spring.md): show the spring step's answer too.
        coupled = {key: spring[key] for key in ("rolling_resistance_N", "wheel_normal_force_N", "coupling_iterations",
                                                "sizing_pipe_radius_m")}
        coupled["sizing_traction_per_wheel_N"] = spring["traction_per_wheel_N"]
        document = {"design": cfg.name, **result.to_json(), **coupled}
        if "drag_curve.csv" in result.tables:
            document["drag_curve"] = result.tables["drag_curve.csv"].to_dict(orient="records")

        def text() -> str:
            s = result.summary
            if s["drag_force_N"] is None:
                return f"No flow section: traction per wheel fixed by robot.traction_per_wheel = " \
                       f"{s['traction_per_wheel_N']:.4g} N"
            lines = [f"Drag of '{cfg.name}' at H = {s['pipe_radius_m'] * 1e3:.1f} mm, v_rel = "
                     f"{s['relative_speed_m_per_s']:.3g} m/s ({s['flow_direction']})", "", steps_text(result.steps),
                     "", f"F_d = {s['drag_force_N']:.4g} N ({s['drag_source']}; paper CFD "
                     f"{s['paper_cfd_drag_force_N']:g} N); traction per wheel f_s = {s['traction_per_wheel_N']:.4g} N "
                     f"({s['traction_per_wheel_source']})"]
            if coupled["coupling_iterations"]:
                lines += ["", f"with the rolling resistance of the chosen spring's press: f_s = "
                          f"{coupled['sizing_traction_per_wheel_N']:.4g} N per wheel at H = "
                          f"{coupled['sizing_pipe_radius_m'] * 1e3:.1f} mm (press "
                          f"{coupled['wheel_normal_force_N']:.4g} N, "
                          f"rolling resistance {coupled['rolling_resistance_N']:.4g} N per wheel, "
                          f"{coupled['coupling_iterations']} iteration(s)); the motor and battery are sized for it"]
            if "drag_curve.csv" in result.tables:
                curve = result.tables["drag_curve.csv"]
                lines += ["", "v_rel [m/s]  F_d [N]  (unbounded [N])"]
                lines += [f"{r.relative_speed_m_per_s:10.3f}  {r.drag_force_N:7.3f}  ({r.drag_force_unbounded_N:.3f})"
                          for r in curve.iloc[::5].itertuples()]
            return "\n".join(lines)

        emit([result], document=document, as_json=as_json, out=out, json_name="drag.json",
             text=text, config=cfg)
