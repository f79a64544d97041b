"""``inpipe cosim``: the scenarios of ``inpipe simulate`` in the Lagrangian model and in MuJoCo, side by side."""

from __future__ import annotations

import math
from typing import Annotated

import typer

from inpipe_design.cli.common import ConfigArg, DebugOpt, JsonOpt, OutOpt, SetOpt, emit, err, guarded, load
from inpipe_design.cli.simulate_cmd import AngleOpt, DurationOpt, OpenLoopOpt, SpeedOpt, TraceOpt, adhoc_scenario

__all__ = ["cosim"]

EXIT_BAD_INPUT = 2

ScenarioOpt = Annotated[list[str] | None, typer.Option(
    "--scenario", help="Run only this configured scenario (repeatable), e.g. --scenario exp-1.", show_default=False)]
PivotOpt = Annotated[str, typer.Option(
    help="MuJoCo body joint: 'axis' (the Lagrangian's coordinates: the pivot slides along the pipe axis, the body "
         "pitches and yaws, no roll) or 'free' (the body floats on its arms, 6 DOF).")]


def cosim(config: ConfigArg = None, set_: SetOpt = None, as_json: JsonOpt = False, out: OutOpt = None,
          debug: DebugOpt = False, open_loop: OpenLoopOpt = False, phi0: AngleOpt = None, psi0: AngleOpt = None,
          velocity: SpeedOpt = None, duration: DurationOpt = "10 s", trace: TraceOpt = False,
          pivot: PivotOpt = "axis", scenario_names: ScenarioOpt = None) -> None:
    """Co-simulate in MuJoCo: the same controller, observer and sensors on a multibody model with real contacts.

    Runs the scenarios of ``inpipe simulate`` in both engines (the Lagrangian model and MuJoCo) and prints them
    side by side; the margins (exit 1 when one fails) are the MuJoCo engine's.
    """
    try:
        import mujoco  # noqa: F401
    except ImportError:
        err("inpipe cosim needs MuJoCo: pip install 'inpipe-design[cosim]' (or pip install mujoco)")
        raise typer.Exit(EXIT_BAD_INPUT) from None
    with guarded(debug):
        from inpipe_design.cosim.mjcf import CosimModelOptions
        from inpipe_design.cosim.run import mujoco_engine, run_cosim
        from inpipe_design.errors import ConfigError
        from inpipe_design.pipeline.design import run_until
        from inpipe_design.pipeline.result import StepResult

        if pivot not in ("axis", "free"):
            raise ConfigError(f"--pivot = {pivot!r}: allowed 'axis' or 'free'")
        cfg = load(config, set_, out=out)
        scenario = adhoc_scenario(phi0, psi0, velocity, duration)
        chosen = [scenario] if scenario else None
        if scenario_names:
            by_name = {s.name: s for s in cfg.scenarios}
            unknown = [n for n in scenario_names if n not in by_name]
            if unknown:
                raise ConfigError(f"--scenario = {unknown[0]!r}: not a scenario of the design; allowed: "
                                  f"{', '.join(by_name) or 'none'}")
            chosen = [*(chosen or []), *(by_name[n] for n in scenario_names)]
        done = run_until(cfg, "simulate", include_last=False)
        engine = mujoco_engine(cfg, done["dynamics"].payload, CosimModelOptions(pivot=pivot))
        run = run_cosim(cfg, done, scenarios=chosen, open_loop=open_loop,
                        with_trace=trace, engine=engine)
        document = {"design": cfg.name, **run.to_json()}
        lag, mj = run.lagrangian, run.mujoco
        pairs = [(a.scenario.name, a.trace, b.trace)
                 for a, b in zip(lag.payload.scenarios, mj.payload.scenarios, strict=True)]
        band = math.degrees(cfg.criteria.attitude_band)

        def overlay(path):
            from inpipe_design.plots.cosim import plot_engine_overlay

            plot_engine_overlay(pairs, band, path)

        files = StepResult(name="cosim", summary={}, margins=mj.margins, steps=[],
                           tables={**{f"lagrangian_{k}": v for k, v in lag.tables.items()},
                                   **{f"mujoco_{k}": v for k, v in mj.tables.items()}},
                           figures={"cosim_traces.png": overlay, "cosim_traces.pdf": overlay})

        def text() -> str:
            integ = mj.summary["integrator"]
            lines = [f"Co-simulation of '{cfg.name}': Lagrangian model vs MuJoCo {integ['mujoco_version']}"
                     + (" (OPEN LOOP, motors coasting)" if open_loop else ""),
                     f"MuJoCo: dt {integ['timestep_s']:.3g} s ({integ['steps_per_sample']} steps per control sample), "
                     f"{integ['integrator']}, {integ['wall_segments']} wall boxes, pivot {integ['pivot']}, wheel-wall "
                     f"friction {integ['friction_coefficient']:.3g} along the rolling direction, "
                     f"{integ['lateral_friction_coefficient']:.3g} across it",
                     f"Lagrangian: {lag.summary['integrator'].get('method')}, lateral wheel friction "
                     f"{'on' if done['dynamics'].payload.params.lateral_friction_coefficient else 'off'} "
                     "(dynamics.lateral_friction)", ""]

            def num(value, spec):
                return "   -  " if value is None else format(value, spec)

            lines.append(f"{'scenario':<13} {'entry L':>7} {'entry M':>7} {'|rate| L':>8} {'|rate| M':>8} "
                         f"{'v_set L':>7} {'v_set M':>7} {'I_pk L':>6} {'I_pk M':>6} {'lost L':>6} {'lost M':>6}")
            for row in run.comparison:
                cells = []
                for key, spec in (("band_entry_time_s", "7.2f"), ("body_rate_envelope_deg_per_s", "8.2f"),
                                  ("velocity_settling_time_s", "7.2f"), ("driver_current_peak_A", "6.2f"),
                                  ("left_model_at_s", "6.2f")):
                    cells += [num(row[key]["lagrangian"], spec), num(row[key]["mujoco"], spec)]
                lines.append(f"{row['name']:<13} " + " ".join(cells))
            lines.append("(L Lagrangian, M MuJoCo; entry: s into the attitude band for good; |rate|: deg/s after it; "
                         "v_set: velocity settling s; I_pk: A; lost: s when the run left the model; margins: MuJoCo)")
            lines += [f"not co-simulated: {x['name']} ({x['reason']})" for x in run.skipped]
            return "\n".join(lines)

        emit([files], document=document, as_json=as_json, out=out, json_name="cosim.json", text=text, config=cfg)
