"""The design file schema: one pydantic model per YAML section, SI floats inside.

Every physical value in a design file is a string with a unit (``"103 mm"``), parsed by the one
pint registry in :mod:`inpipe_design.config.units`. A value may instead be a mapping
``{value: "103 mm", source: "paper, section III.A"}`` that records its provenance; the loader
strips the mapping and keeps the source in :attr:`DesignConfig.sources`.
"""

from __future__ import annotations

import math
from typing import Literal

from pydantic import Field, PrivateAttr, field_validator, model_validator

from inpipe_design.config.fields import Qty, SafeName, Section
from inpipe_design.config.schema_control import Control, Criteria, Scenario, Sensors, Simulation
from inpipe_design.config.schema_dynamics import Dynamics, Inertia
from inpipe_design.config.schema_mission import Mission
from inpipe_design.config.schema_power import Battery, Drag, Flow, Motor
from inpipe_design.config.schema_region import Region

__all__ = ["Pipe", "Arm", "Robot", "SpringDesign", "Spring", "Pins", "DesignConfig"]


class Pipe(Section):
    """The pipe: the operating pipe and the range of radii the robot must cover."""

    radius: Qty("length", gt=0, le=2.0, doc="inner radius of the operating pipe")
    radius_min: Qty("length", gt=0, le=2.0, doc="smallest inner radius the robot covers")
    radius_max: Qty("length", gt=0, le=2.0, doc="largest inner radius the robot covers")
    inclination: Qty("angle", ge=-math.pi / 2, le=math.pi / 2, doc="pipe slope from horizontal") = 0.0
    friction_coefficient: Qty("dimensionless", gt=0, le=2, doc="static wheel-wall friction mu_s")

    @model_validator(mode="after")
    def _radius_order(self) -> Pipe:
        if not self.radius_min < self.radius_max:
            raise ValueError(
                f"pipe.radius_min ({self.radius_min:.6g} m) must be smaller than "
                f"pipe.radius_max ({self.radius_max:.6g} m)"
            )
        if not self.radius_min <= self.radius <= self.radius_max:
            # The spring is only characterized over the range; an operating pipe outside it is unchecked.
            raise ValueError(
                f"pipe.radius ({self.radius:.6g} m) must lie in the covered range pipe.radius_min .. "
                f"pipe.radius_max ({self.radius_min:.6g} .. {self.radius_max:.6g} m)"
            )
        return self


class Arm(Section):
    """One arm module, in its meridian plane (docs/spring.md)."""

    hinge_radius: Qty("length", ge=0, le=2.0, doc="radial position r_O of the arm hinge O")
    length: Qty("length", gt=0, le=2.0, doc="hinge O to wheel axle W, l")
    spring_anchor_arm: Qty("length", gt=0, le=2.0, doc="hinge O to spring anchor A along the arm, a")
    spring_anchor_body: Qty("length", gt=0, le=2.0, doc="hinge O to spring anchor B on the body along the axis, t")
    spring_anchor_arm_offset: Qty("length", ge=-0.5, le=0.5,
                                  doc="offset e_A of anchor A perpendicular to the arm, positive away from the "
                                      "pipe axis") = 0.0
    spring_anchor_body_offset: Qty("length", ge=-0.5, le=0.5,
                                   doc="radial offset e_B of anchor B from the hinge, positive away from the "
                                       "pipe axis") = 0.0


class Robot(Section):
    """The robot's body, wheels and arms."""

    mass: Qty("mass", gt=0, le=100, doc="total robot mass m")
    wheel_radius: Qty("length", gt=0, le=0.5, doc="wheel radius R_w")
    number_of_wheels: Literal[3] = 3
    traction_per_wheel: Qty("force", gt=0, doc="traction each wheel must give, f_s; from the drag if unset") | None = (
        None
    )
    arm: Arm
    inertia: Inertia | None = None


class SpringDesign(Section):
    """How a real extension spring is sized for the required stiffness (beyond the paper)."""

    material: Literal["music_wire", "stainless_302"] = "music_wire"
    spring_index: Qty("dimensionless", ge=4, le=12, doc="mean coil diameter / wire diameter, C") = 8.0
    allowable_fraction: Qty("dimensionless", gt=0, le=1, doc="allowed shear stress / tensile strength") = 0.45
    wire_diameter: Qty("length", gt=0, le=0.05, doc="fixed wire diameter d; the smallest preferred wire that "
                       "meets the stresses if unset") | None = None


class Spring(Section):
    """The arm springs: the chosen spring and its free length."""

    stiffness: Qty("stiffness", gt=0, doc="chosen spring rate K; K_required is used if unset") | None = None
    free_length: Qty("length", gt=0, doc="free length s0; default sqrt(a^2 + t^2)") | None = None
    design: SpringDesign = Field(default_factory=SpringDesign)


class Pins(Section):
    """The spring anchor pins (paper section III.A: 0.2 in x 0.9 in AISI 416)."""

    diameter: Qty("length", gt=0, le=0.1, doc="pin diameter")
    length: Qty("length", gt=0, le=0.5, doc="pin length between supports")
    material: Literal["aisi_416_annealed", "aisi_416_hardened"] = "aisi_416_hardened"


class DesignConfig(Section):
    """A whole design file."""

    name: SafeName = Field(default="design", description="design name, for output folders")
    description: str = ""
    pipe: Pipe
    robot: Robot
    spring: Spring = Field(default_factory=Spring)
    pins: Pins | None = None
    flow: Flow | None = None
    drag: Drag | None = None
    motor: Motor = Field(default_factory=Motor)
    dynamics: Dynamics = Field(default_factory=Dynamics)
    battery: Battery | None = None
    control: Control | None = None
    sensors: Sensors | None = None
    scenarios: list[Scenario] = Field(default_factory=list)
    criteria: Criteria = Field(default_factory=Criteria)
    simulation: Simulation = Field(default_factory=Simulation)
    region: Region = Field(default_factory=Region)
    mission: Mission | None = None

    _sources: dict[str, str] = PrivateAttr(default_factory=dict)
    _origin: str = PrivateAttr(default="<defaults>")

    @field_validator("scenarios")
    @classmethod
    def _unique_scenario_names(cls, scenarios: list[Scenario]) -> list[Scenario]:
        # a scenario's name keys its margins (sim.<name>.<criterion>) and its trace file: two alike would merge
        first: dict[str, int] = {}
        for index, scenario in enumerate(scenarios):
            if scenario.name in first:
                raise ValueError(f"item {index} has the name '{scenario.name}' of item {first[scenario.name]}; "
                                 "each scenario needs its own name (it names its margins and its trace file)")
            first[scenario.name] = index
        return scenarios

    @property
    def sources(self) -> dict[str, str]:
        """Provenance of each parameter by key path (``paper ...``, ``datasheet ...``, ``assumed ...``)."""
        return self._sources

    @property
    def origin(self) -> str:
        """Where the config came from (file path, or ``<defaults>``)."""
        return self._origin
