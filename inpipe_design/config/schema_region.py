"""Config section of the region of attraction (issue 18): the grid of initial tilts and the velocities it runs at.

Key paths are public contracts: ``region.phi_range``, ``region.psi_range``, ``region.step``, ``region.velocities``,
``region.duration``, ``region.drag``, ``region.supply``, ``region.seed``, ``region.chunk``. The gate's threshold is
``criteria.min_recoverable_tilt`` (config/schema_control.py).
"""

from __future__ import annotations

import math
from typing import Literal

from pydantic import Field, model_validator

from inpipe_design.config.fields import Qty, Section

__all__ = ["Region", "MAX_REGION_POINTS"]

def _angle(degrees: float) -> float:
    """A default angle [rad] as the unit parser gives it (12 significant digits), so a resolved config that writes
    it out reloads to the same value and hash."""
    return float(f"{math.radians(degrees):.12g}")


#: Most grid points per velocity (a 2.5 deg grid over +/-25 deg is 441; 0.5 deg over +/-25 deg is 10201).
MAX_REGION_POINTS = 20_000


class Region(Section):
    """The map of initial tilts (phi0, psi0) the closed loop recovers from (docs/control.md, "Region of attraction").

    The grid is phi0 in [-phi_range, +phi_range] x psi0 in [-psi_range, +psi_range] in ``step`` increments (both
    ends included when the range is a whole number of steps), one batched simulation per velocity.
    """

    in_design: bool = Field(default=True, description="true (default): 'inpipe design' runs the map after "
                            "'simulate' and gates region.min_unrecovered_tilt; false: only 'inpipe region' and "
                            "steps=['region'] run it")
    phi_range: Qty("angle", gt=0, le=math.radians(60), doc="half-width of the phi0 grid: phi0 in +/- this") = (
        _angle(25))
    psi_range: Qty("angle", gt=0, le=math.radians(60), doc="half-width of the psi0 grid: psi0 in +/- this") = (
        _angle(25))
    step: Qty("angle", gt=0, le=math.radians(30), doc="grid spacing of phi0 and psi0") = _angle(2.5)
    velocities: list[Qty("speed", ge=0, le=5, doc="desired robot velocity V_d of one map")] = Field(
        default_factory=lambda: [0.1, 0.35], min_length=1, max_length=10,
        description="desired velocities, one map each (default the paper's 0.1 and 0.35 m/s, experiments 1 and 4)")
    duration: Qty("time", gt=0, le=600, doc="simulated time of each grid point") = 10.0
    drag: Literal["flow", "none"] = Field(default="flow", description="'flow': the drag of the design flow at the "
                                          "robot's speed (as a scenario's default); 'none': a dry pipe")
    supply: Literal["nominal", "end_of_discharge"] = Field(
        default="nominal", description="motor supply of every run (as a scenario's supply)")
    seed: int = Field(default=0, ge=0, le=2**63 - 1, description="seed of every run's sensor noise and biases")
    chunk: int = Field(default=441, ge=1, le=100_000, description="most runs per vectorized batch (memory bound)")

    @model_validator(mode="after")
    def _grid_size(self) -> Region:
        points = (2 * math.floor(self.phi_range / self.step + 1e-9) + 1) * (
            2 * math.floor(self.psi_range / self.step + 1e-9) + 1)
        if points > MAX_REGION_POINTS:
            # a step of 1e-300 deg makes a count of 600 digits: a count past a billion reads as a power of ten
            shown = f"{points:,}" if points < 10**9 else f"about 1e{len(str(points)) - 1}"
            raise ValueError(f"the grid has {shown} points per velocity (region.step "
                             f"{math.degrees(self.step):.4g} deg over +/-{math.degrees(self.phi_range):.4g} x "
                             f"+/-{math.degrees(self.psi_range):.4g} deg), more than {MAX_REGION_POINTS}: "
                             f"raise region.step or narrow the ranges")
        return self
