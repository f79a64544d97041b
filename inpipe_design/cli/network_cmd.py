"""``inpipe network``: which pipes of an EPANET network the design can inspect, the coverage, and a route."""

from __future__ import annotations

from typing import Annotated

import typer

from inpipe_design.cli.common import (
    ConfigArg,
    DebugOpt,
    JsonOpt,
    NoCacheOpt,
    OutOpt,
    SetOpt,
    emit,
    err,
    guarded,
    load,
    run_chain,
)

__all__ = ["network"]

EXIT_BAD_INPUT = 2

NetworkArg = Annotated[str, typer.Argument(
    help="EPANET .inp file, or the name of a network in WNTR's library (Net1, Net2, Net3, Net6, ky4, ky10 ...).",
    show_default=False)]
FromOpt = Annotated[str | None, typer.Option("--from", help="Plan a route from this node (EPANET id); needs --to.",
                                             show_default=False, metavar="NODE")]
ToOpt = Annotated[str | None, typer.Option("--to", help="End node of the route (EPANET id).", show_default=False,
                                           metavar="NODE")]
HourOpt = Annotated[float | None, typer.Option(
    "--hour", help="Judge the pipes under the flows of this hour of the EPANET run (default: each pipe's peak "
                   "flow); the route's departure hour.", show_default=False, metavar="H")]


def network(network: NetworkArg, config: ConfigArg = None, start: FromOpt = None, end: ToOpt = None,
            hour: HourOpt = None, set_: SetOpt = None, as_json: JsonOpt = False, out: OutOpt = None,
            no_cache: NoCacheOpt = False, debug: DebugOpt = False) -> None:
    """Which pipes of a water network the robot can inspect (EPANET flows via WNTR), the coverage, and a route.

    Each pipe is judged at its own radius: in the robot's diameter range, the spring's press giving the traction
    against the drag of its peak flow at the mission speed, the motor's operating point passing. With --from and
    --to, the shortest route over inspectable pipes, its duration, energy and departure windows (exit 1 when none).
    """
    try:
        import networkx  # noqa: F401
        import wntr  # noqa: F401
    except ImportError:
        err("inpipe network needs WNTR: pip install 'inpipe-design[network]' (or pip install wntr networkx six)")
        raise typer.Exit(EXIT_BAD_INPUT) from None
    with guarded(debug):
        from inpipe_design.errors import ConfigError
        from inpipe_design.pipeline.hydraulics import load_network
        from inpipe_design.pipeline.network import inspect_network, network_result, plan_route

        if hour is not None and not hour >= 0:
            raise ConfigError(f"--hour = {hour:g}: must be >= 0 (hours after the start of the EPANET run)")
        if (start is None) != (end is None):
            given, missing = ("--from", "--to") if start is not None else ("--to", "--from")
            raise ConfigError(f"{given} = {start if start is not None else end!r} given without {missing}: a route "
                              f"needs both ends")
        cfg = load(config, set_)
        if cfg.flow is None:
            raise ConfigError("flow: section missing; inpipe network needs flow.robot_speed, flow.temperature and "
                              "flow.pressure")
        speed = cfg.mission.speed if cfg.mission is not None and cfg.mission.speed is not None else \
            cfg.flow.robot_speed
        hydraulics = load_network(network, key="NETWORK")
        done = run_chain(cfg, "motor", no_cache=no_cache)
        payloads = {name: done[name].payload for name in ("drag", "spring", "battery", "motor")}
        inspection = inspect_network(cfg, hydraulics, robot_speed=speed, hour=hour, **payloads)
        route = None
        if start is not None:
            route = plan_route(cfg, inspection, start, end, motor=payloads["motor"], battery=payloads["battery"])
        result = network_result(cfg, inspection, route, payloads["battery"])
        if out is not None:
            result.figures["network_coverage.pdf"] = result.figures["network_coverage.png"]
        document = {"design": cfg.name, **result.to_json()}

        def text() -> str:
            s = result.summary
            cov = s["coverage"]
            when = "each pipe's peak flow" if hour is None else f"the flows of hour {hour:g}"
            lines = [f"Network {s['network']} ({s['network_source']}): {cov['pipes']} pipes, "
                     f"{cov['total_length_m'] / 1e3:.2f} km; robot '{cfg.name}' at {speed:.3g} m/s against {when}",
                     f"robot diameter range {2e3 * s['pipe_radius_min_m']:.1f}..{2e3 * s['pipe_radius_max_m']:.1f} mm; "
                     f"motor traction limit {s['motor_traction_limit_N'] or float('nan'):.4g} N per wheel "
                     f"({s['motor_traction_limited_by'] or 'none'} above it)", "",
                     f"inspectable: {_pipes(cov['inspectable_pipes'])}, {cov['inspectable_length_m'] / 1e3:.2f} km "
                     f"({100 * cov['inspectable_length_fraction']:.1f} % of the length)"]
            if cov["inspectable_some_hours_pipes"]:
                lines.append(f"inspectable at some hours only: {_pipes(cov['inspectable_some_hours_pipes'])}, "
                             f"{cov['inspectable_some_hours_length_m'] / 1e3:.2f} km (inspectable_hours in --json)")
            lines += ["", "diameter [mm]  pipes  inspectable  length [km]  inspectable [km]  fraction"]
            lines += [f"{1e3 * c['diameter_m']:13.1f}  {c['pipes']:5d}  {c['inspectable_pipes']:11d}  "
                      f"{c['total_length_m'] / 1e3:11.2f}  {c['inspectable_length_m'] / 1e3:16.2f}  "
                      f"{c['inspectable_length_fraction']:8.3f}" for c in cov["by_diameter"]]
            if cov["reasons"]:
                lines += ["", "not inspectable:"]
                lines += [f"  {code}: {_pipes(r['pipes'])}, {r['length_m'] / 1e3:.2f} km ({r['description']})"
                          for code, r in cov["reasons"].items()]
            r = s["route"]
            if r is not None:
                lines.append("")
                if r["found"]:
                    e = r["energy"]
                    lines += [f"route {r['from']} -> {r['to']}: {_pipes(len(r['pipes']))}, {r['length_m']:.1f} m, "
                              f"{r['duration_h']:.3g} h at {speed:.3g} m/s, {r['energy_Wh']:.4g} W*h"
                              + (f" of {e['usable_energy_Wh']:.4g} W*h usable ({e['pack']})"
                                 if "usable_energy_Wh" in e else ""),
                              "  nodes: " + " ".join(r["nodes"]),
                              "  pipes: " + " ".join(r["pipes"]),
                              f"  departure windows: {_hours_text(r['departure_windows'])}"]
                    turns = [t for t in r["turns"] if t["turn_angle_deg"] is not None]
                    if turns:
                        sharpest = max(turns, key=lambda t: t["turn_angle_deg"])
                        lines.append(f"  sharpest turn: {sharpest['turn_angle_deg']:.1f} deg at node "
                                     f"{sharpest['node']}")
                if r["message"]:
                    lines.append(("  " if r["found"] else "") + r["message"])
                    lines += [f"    {b['pipe']}: {b['reason']}" for b in r["blocking"][:10]]
            lines += ["", "per pipe: --json (pipes) or --out DIR (network_pipes.csv, network_coverage.png/.pdf)"]
            return "\n".join(lines)

        emit([result], document=document, as_json=as_json, out=out, json_name="network.json", text=text, config=cfg)


def _pipes(count: int) -> str:
    return f"{count} pipe" if count == 1 else f"{count} pipes"


def _hours_text(hours: list[float]) -> str:
    """``0-5, 9, 12-23 h`` for a list of whole report hours; ``none`` when empty."""
    if not hours:
        return "none"
    runs, first, last = [], hours[0], hours[0]
    for h in hours[1:]:
        if h - last <= 1.0 + 1e-9:
            last = h
            continue
        runs.append((first, last))
        first = last = h
    runs.append((first, last))
    return ", ".join(f"{a:g}" if a == b else f"{a:g}-{b:g}" for a, b in runs) + " h"
