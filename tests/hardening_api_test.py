"""The Python API: values checked on assignment, overrides as Python users write them, no empty run."""

from __future__ import annotations

import pytest
from hypothesis import given, settings
from hypothesis import strategies as st

import inpipe_design as ip
from inpipe_design.errors import ConfigError


@pytest.fixture
def config():
    return ip.load_config()


def test_an_out_of_range_assignment_is_refused_and_the_value_kept(config):
    with pytest.raises(ConfigError, match=r"Robot\.mass = -5\.0: out of range"):
        config.robot.mass = -5.0
    assert config.robot.mass == 2.0


def test_an_assignment_with_a_unit_is_read_as_the_loader_reads_it(config):
    config.robot.mass = "3 kg"
    assert config.robot.mass == 3.0 and isinstance(config.robot.mass, float)
    config.robot.mass = 2.6  # SI, as the loaded config holds it
    assert config.robot.mass == 2.6
    with pytest.raises(ConfigError, match="has unit 'm' but a mass"):
        config.robot.mass = "3 m"
    config.pipe.radius = "7 in"
    assert config.pipe.radius == pytest.approx(7 * 0.0254, rel=1e-12)


@settings(max_examples=30, deadline=None)
@given(st.one_of(st.floats(max_value=0.0), st.floats(min_value=100.0001, allow_infinity=True),
                 st.just(float("nan")), st.text(max_size=6), st.none(), st.lists(st.integers(), max_size=2)))
def test_no_assignment_outside_the_allowed_values_gets_through(value):
    config = ip.load_config()
    try:
        config.robot.mass = value
    except ConfigError as exc:
        assert str(exc).startswith("Robot.mass = ") and "\n" not in str(exc)
        assert config.robot.mass == 2.0
    else:  # only text that reads as a mass in (0, 100] kg, e.g. '1 kg'
        assert 0.0 < config.robot.mass <= 100.0


def test_an_assigned_mass_in_text_reaches_the_drag_step(config):
    config.robot.mass = "3 kg"
    assert ip.run_step(config, "drag").summary  # no TypeError deep in drag.py


def test_run_design_with_no_steps_is_refused():
    with pytest.raises(ConfigError, match=r"steps = \[\]: names no step"):
        ip.run_design(steps=[])


@pytest.mark.parametrize("overrides", [{"robot.mass": "2.6 kg"}, {"robot.mass": 2.6}, "robot.mass=2.6 kg",
                                       ["robot.mass=2.6 kg"]])
def test_overrides_as_python_users_write_them(overrides):
    assert ip.load_config(overrides=overrides).robot.mass == pytest.approx(2.6)


def test_override_mappings_name_a_bad_key_or_value():
    with pytest.raises(ConfigError, match="unknown config key 'robot.masss'"):
        ip.load_config(overrides={"robot.masss": 2.6})
    with pytest.raises(ConfigError, match="robot.mass = '-1.0 kg': out of range"):
        ip.load_config(overrides={"robot.mass": -1.0})
    with pytest.raises(ConfigError, match="is not a 'key.path=value' text"):
        ip.load_config(overrides=[3])
