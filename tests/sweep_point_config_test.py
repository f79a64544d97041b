"""A sweep point's design: reusing the base's validated sections gives the design a whole-tree validation gives.

``sweep.evaluate.point_config`` validates only the sections a point's inputs touch and takes the others from the
base design, validated once. The independent reference here is pydantic's validation of the whole resolved tree
with the point's inputs set (what ``point_config`` did before): equal designs, equal errors, and no point sharing
a section the next point changes.
"""

from __future__ import annotations

import dataclasses
import textwrap

import pytest
from hypothesis import given, settings
from hypothesis import strategies as st
from pydantic import ValidationError

from inpipe_design.config.schema import DesignConfig
from inpipe_design.sweep.evaluate import _with_inputs, point_config
from inpipe_design.sweep.points import SweepPoint
from inpipe_design.sweep.runner import make_context
from inpipe_design.sweep.spec import load_sweep_spec

SPEC = """
    steps: [spring]
    grid:
      robot.mass: {values: ["1.6 kg", "2.4 kg"]}
    """

#: (key, a valid SI value range) of the inputs drawn: a top section, a nested one, a section with a cross-field
#: check (pipe.radius_min < pipe.radius_max), a list item (a scenario) and a scalar the base sets (the stiffness).
KEYS = {
    "robot.mass": (0.5, 5.0),
    "robot.arm.length": (0.03, 0.09),
    "pipe.friction_coefficient": (0.1, 1.5),
    "pipe.radius_min": (0.03, 0.06),
    "pipe.radius_max": (0.05, 0.4),
    "scenarios.3.phi0": (-0.3, 0.3),
    "spring.stiffness": (100.0, 2000.0),
}


@pytest.fixture(scope="module")
def context(tmp_path_factory):
    path = tmp_path_factory.mktemp("spec") / "spec.yaml"
    path.write_text(textwrap.dedent(SPEC), encoding="utf-8")
    return make_context(load_sweep_spec(path))


def _whole_tree(context, inputs: dict) -> DesignConfig:
    return DesignConfig.model_validate(_with_inputs(context.base_si, inputs), context={"si": True})


def _point(index: int, inputs: dict) -> SweepPoint:
    return SweepPoint(index=index, point_id=f"p{index}", inputs=inputs)


@settings(max_examples=40, deadline=None)
@given(data=st.data())
def test_a_point_equals_the_whole_tree_validation(context, data):
    keys = data.draw(st.lists(st.sampled_from(sorted(KEYS)), min_size=1, max_size=4, unique=True))
    inputs = {key: data.draw(st.floats(*KEYS[key], allow_nan=False)) for key in keys}
    try:
        expected = _whole_tree(context, inputs)
    except ValidationError as exc:  # e.g. radius_min drawn above the base's radius: the same error, word for word
        with pytest.raises(ValidationError) as raised:
            point_config(context, _point(0, inputs))
        assert raised.value.errors(include_context=False) == exc.errors(include_context=False)
        return
    got = point_config(context, _point(0, inputs))
    assert got.model_dump() == expected.model_dump()
    assert got.model_fields_set == expected.model_fields_set
    assert got.robot.model_fields_set == expected.robot.model_fields_set


def test_an_out_of_range_value_has_the_whole_tree_error(context):
    for inputs in ({"robot.mass": -1.0}, {"pipe.radius_min": 0.5}, {"scenarios.3.phi0": 2.0},
                   {"robot.arm.length": 0.05, "pipe.friction_coefficient": 9.0}):
        with pytest.raises(ValidationError) as expected:
            _whole_tree(context, inputs)
        with pytest.raises(ValidationError) as got:
            point_config(context, _point(1, inputs))
        assert got.value.errors(include_context=False) == expected.value.errors(include_context=False)


def test_a_section_the_base_leaves_out_is_validated_from_the_point_alone(context):
    # The bundled design has every section; without its pins, a point's pin diameter builds the section from
    # nothing, and the missing pin length is the whole-tree validation's error too.
    base_si = {key: value for key, value in context.base_si.items() if key != "pins"}
    without_pins = dataclasses.replace(context, base_si=base_si)
    assert point_config(without_pins, _point(0, {"robot.mass": 2.2})).pins is None
    inputs = {"pins.diameter": 0.005}
    with pytest.raises(ValidationError) as expected:
        DesignConfig.model_validate(_with_inputs(base_si, inputs), context={"si": True})
    with pytest.raises(ValidationError) as got:
        point_config(without_pins, _point(1, inputs))
    assert got.value.errors(include_context=False) == expected.value.errors(include_context=False)
    assert [e["loc"] for e in got.value.errors()] == [("pins", "length")]


def test_points_share_only_the_sections_they_leave_alone(context):
    light = point_config(context, _point(0, {"robot.mass": 1.6}))
    heavy = point_config(context, _point(1, {"robot.mass": 2.4}))
    assert (light.robot.mass, heavy.robot.mass) == (1.6, 2.4)
    assert light.robot is not heavy.robot
    assert light.robot.arm is heavy.robot.arm  # untouched below the changed section: the base's, validated once
    assert light.pipe is heavy.pipe and light.scenarios[0] is heavy.scenarios[0]
    tilted = point_config(context, _point(2, {"scenarios.3.phi0": 0.1}))
    assert tilted.scenarios[3].phi0 == 0.1 and light.scenarios[3].phi0 != 0.1
    assert tilted.scenarios[3] is not light.scenarios[3] and tilted.scenarios[2] is light.scenarios[2]
