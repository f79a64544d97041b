"""Margins of an inspection mission through a water network (the ``network`` step, docs/network.md)."""

from __future__ import annotations

import math
from typing import Any

from inpipe_design.verify.margins import Margin, at_least, at_most

__all__ = ["mission_margins"]


def mission_margins(config: Any, coverage: dict, route: Any, battery: Any, *, with_coverage: bool = True
                    ) -> list[Margin]:
    """``mission.route_exists``, ``mission.energy``, ``mission.duration`` and (with ``mission.min_coverage``)
    ``mission.coverage``.

    ``route`` is the planned route (``found``, ``departure_ok``, ``duration_s``, ``energy``, ``message``);
    ``battery`` the battery step's sizing (its ``target_duration`` [s]; None: no duration margin);
    ``with_coverage=False`` leaves the coverage margin out.
    """
    ok = bool(route.found and route.departure_ok)
    margins = [at_least("mission.route_exists", 1.0 if ok else 0.0, 1.0, "1",
                        source=f"shortest chain of inspectable pipes from {route.start} to {route.end}",
                        description="a route of inspectable pipes joins mission.from and mission.to and stays "
                                    "inspectable from the departure to the arrival",
                        cause=route.message)]
    if route.found:
        usable = route.energy.get("usable_energy_Wh", math.nan)
        margins.append(at_most("mission.energy", route.energy["energy_Wh"], usable, "W*h",
                               source=f"usable energy of {route.energy.get('pack', 'the pack')}: V_n C DoD f_T",
                               description="motors at each pipe's drag, driver bridges and electronics over the trip",
                               cause="the trip needs more energy than the pack can deliver: a larger battery "
                                     "(battery.model / battery.target_duration) or a shorter mission"))
        if battery is not None:
            margins.append(at_most("mission.duration", route.duration_s, battery.target_duration, "s",
                                   source="operation duration the battery is sized for (battery.target_duration or "
                                          "battery.mission_length / flow.robot_speed)",
                                   description="trip length / mission speed",
                                   cause="the trip takes longer than the operation duration the pack is sized for"))
    if with_coverage and config.mission is not None and config.mission.min_coverage is not None:
        margins.append(at_least("mission.coverage", coverage["inspectable_length_fraction"],
                                config.mission.min_coverage, "1", source="mission.min_coverage",
                                description="inspectable pipe length / total pipe length of the network",
                                cause=_coverage_cause(coverage)))
    return margins


def _coverage_cause(coverage: dict) -> str:
    reasons = sorted(coverage.get("reasons", {}).items(), key=lambda kv: -kv[1]["length_m"])
    if not reasons:
        return ""
    code, info = reasons[0]
    return f"most of the uninspectable length: {info['description']} ({info['length_m'] / 1e3:.3g} km)"
