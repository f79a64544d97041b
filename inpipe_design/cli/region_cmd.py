"""``inpipe region``: the region of attraction of the design (a grid of initial tilts, each run classified)."""

from __future__ import annotations

from inpipe_design.cli.common import ConfigArg, DebugOpt, JsonOpt, OutOpt, SetOpt, emit, guarded, load

__all__ = ["region"]


def region(config: ConfigArg = None, set_: SetOpt = None, as_json: JsonOpt = False, out: OutOpt = None,
           debug: DebugOpt = False) -> None:
    """Map the initial tilts (phi0, psi0) the closed loop recovers from, at each of region.velocities.

    Gate: the smallest tilt sqrt(phi0^2 + psi0^2) not recovered must be at least criteria.min_recoverable_tilt
    (exit 1 when it is not).
    """
    with guarded(debug):
        cfg = load(config, set_, out=out)
        # The pipeline (numpy, scipy, the generated model) loads here, not when the CLI starts.
        from inpipe_design.pipeline.design import run_until, step_spec

        done = run_until(cfg, "region", include_last=False)
        result = step_spec("region").run(cfg, **{need: done[need].payload for need in step_spec("region").needs})
        document = {"design": cfg.name, **result.to_json()}

        def text() -> str:
            s = result.summary
            g = s["grid"]
            lines = [f"Region of attraction of '{cfg.name}': {g['points_per_velocity']} initial tilts per velocity, "
                     f"phi0 +/-{g['phi_range_deg']:.3g} deg x psi0 +/-{g['psi_range_deg']:.3g} deg in "
                     f"{g['step_deg']:.3g} deg steps, {g['duration_s']:.3g} s each, drag {g['drag']}, "
                     f"supply {g['supply']} (voltage limit {g['voltage_limit_V']:.4g} V)", "",
                     f"{'V_d':>6}  {'recovered':>9}  {'min unrecovered':>15}  nearest unrecovered point"]
            for v in s["velocities"]:
                near = v["nearest_unrecovered"]
                shown = "-" if near is None else (f"({near['phi0_deg']:.3g}, {near['psi0_deg']:.3g}) deg: "
                                                   f"{near['class']}, {near['reason']}")
                tilt = v["min_unrecovered_tilt_deg"]
                lines.append(f"{v['velocity_m_per_s']:6.3g}  {v['recovered_fraction']:9.1%}  "
                             f"{'none' if tilt is None else format(tilt, '11.3g') + ' deg':>15}  {shown}")
                lines.append("        " + ", ".join(f"{name} {count}" for name, count in v["counts"].items()))
            tilt = s["min_unrecovered_tilt_deg"]
            lines += ["", f"smallest unrecovered tilt |(phi0, psi0)| = sqrt(phi0^2 + psi0^2): "
                          f"{'none on the grid' if tilt is None else f'{tilt:.3g} deg'}; recovered fraction "
                          f"{s['recovered_fraction']:.1%}",
                      "experiments: " + ", ".join(f"{e['name']} ({e['phi0_deg']:.3g}, {e['psi0_deg']:.3g}) deg = "
                                                  f"{e['tilt_deg']:.3g} deg" for e in s["experiments"])]
            return "\n".join(lines)

        emit([result], document=document, as_json=as_json, out=out, json_name="region.json", text=text, config=cfg)
