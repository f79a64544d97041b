"""Config section of an inspection mission in a water network: which network, from where to where, how fast.

Key paths are public contracts: ``mission.network``, ``mission.from``, ``mission.to``, ``mission.speed``,
``mission.departure``, ``mission.min_coverage``. With the section, ``inpipe design`` and ``inpipe check`` run the
``network`` step (docs/network.md) and gate ``mission.route_exists``, ``mission.energy``, ``mission.duration`` and,
when ``min_coverage`` is set, ``mission.coverage``.
"""

from __future__ import annotations

from typing import Any

from pydantic import ConfigDict, Field, field_validator

from inpipe_design.config.fields import Qty, Section

__all__ = ["Mission"]


class Mission(Section):
    """An inspection trip through an EPANET network (docs/network.md).

    ``network`` is an EPANET ``.inp`` file (relative to the design file's folder, or to the working folder) or the
    name of a network of WNTR's library (``Net1``, ``Net3``, ``ky4`` ...).
    """

    model_config = ConfigDict(extra="forbid", populate_by_name=True)

    network: str = Field(min_length=1, description="EPANET .inp file or the name of a network in WNTR's library")
    from_node: str = Field(alias="from", min_length=1, description="node the trip starts at (EPANET id)")
    to: str = Field(min_length=1, description="node the trip ends at (EPANET id)")
    speed: Qty("speed", gt=0, le=5, doc="robot speed along the pipes; default flow.robot_speed") | None = None
    departure: Qty("time", ge=0, le=1e7, doc="departure time after the start of the EPANET simulation") = 0.0
    min_coverage: Qty("dimensionless", ge=0, le=1,
                      doc="smallest inspectable fraction of the network's pipe length") | None = None

    @field_validator("network", "from_node", "to", mode="before")
    @classmethod
    def _ids_are_text(cls, value: Any) -> Any:
        """EPANET ids are text; a YAML number (``from: 10``, ``--set mission.from=10``) is taken as its id."""
        if isinstance(value, int) and not isinstance(value, bool):
            return str(value)
        return value
