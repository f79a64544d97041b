"""Strict angles and frequencies (issue: verification, item 4): pint treats rad as dimensionless, so an angle
needs its unit, Hz for an angular rate is converted with 2 pi and rad/s for a frequency with 1 / (2 pi)."""

from __future__ import annotations

import math

import pytest

from inpipe_design.config import load_config
from inpipe_design.config.schema import DesignConfig
from inpipe_design.config.units import UnitParseError, parse_quantity
from inpipe_design.errors import ConfigError


def _quantity_keys(schema: dict, defs: dict, path: str = "") -> dict[str, str]:
    """Every key path of the JSON schema whose field is a quantity, with its kind (x-quantity-kind)."""
    found: dict[str, str] = {}
    if "$ref" in schema:
        return _quantity_keys(defs[schema["$ref"].rsplit("/", 1)[1]], defs, path)
    if "x-quantity-kind" in schema:
        found[path] = schema["x-quantity-kind"]
        return found
    for option in schema.get("anyOf", []) + schema.get("allOf", []):
        found.update(_quantity_keys(option, defs, path))
    for name, sub in schema.get("properties", {}).items():
        found.update(_quantity_keys(sub, defs, f"{path}.{name}" if path else name))
    if "items" in schema:
        found.update(_quantity_keys(schema["items"], defs, f"{path}.0"))
    return found


SCHEMA = DesignConfig.model_json_schema()
KEYS = _quantity_keys(SCHEMA, SCHEMA.get("$defs", {}))
ANGLE_KEYS = sorted(k for k, kind in KEYS.items() if kind == "angle")
RATE_KEYS = sorted(k for k, kind in KEYS.items() if kind == "angular_speed")
FREQUENCY_KEYS = sorted(k for k, kind in KEYS.items() if kind == "frequency")


def _with_its_disturbance(key: str) -> str:
    """A scenario disturbance's key, moved to the first paper scenario whose disturbance kind takes it."""
    if ".disturbance." not in key:
        return key
    from inpipe_design.config.schema_control import DISTURBANCE_KEYS

    field = key.rsplit(".", 1)[1]
    for index, scenario in enumerate(load_config().scenarios):
        if scenario.disturbance is not None and field in DISTURBANCE_KEYS[scenario.disturbance.kind]:
            return f"scenarios.{index}.disturbance.{field}"
    raise AssertionError(f"no scenario of configs/paper.yaml has a disturbance with {field}")


def test_the_walk_finds_the_known_keys():
    assert {"pipe.inclination", "scenarios.0.phi0", "criteria.attitude_band"} <= set(ANGLE_KEYS)
    assert {"control.pid.bandwidth", "sensors.imu.mahony_kp"} <= set(RATE_KEYS)
    assert "sensors.imu.sample_rate" in FREQUENCY_KEYS


@pytest.mark.parametrize("key", ANGLE_KEYS)
def test_a_bare_number_for_an_angle_is_an_error(key):
    with pytest.raises(ConfigError, match="an angle needs a unit"):
        load_config(overrides=[f"{key}=0.01"])
    if key.startswith("scenarios"):
        return
    config = load_config(overrides=[f"{key}=0.5 deg"])
    node = config
    for part in key.split("."):
        node = node[int(part)] if part.isdigit() else getattr(node, part)
    assert node == pytest.approx(math.radians(0.5))


@pytest.mark.parametrize("key", RATE_KEYS)
def test_an_angular_rate_in_hz_is_converted_with_two_pi(key):
    config = load_config(overrides=[f"{key}=3 Hz"])
    node = config
    for part in key.split("."):
        node = getattr(node, part)
    assert node == pytest.approx(2 * math.pi * 3)  # 18.85 rad/s, not 3
    with pytest.raises(ConfigError, match="no angle unit"):
        load_config(overrides=[f"{key}=3 1/s"])


@pytest.mark.parametrize("key", FREQUENCY_KEYS)
def test_a_frequency_in_rad_per_s_is_converted_with_one_over_two_pi(key):
    key = _with_its_disturbance(key)
    config = load_config(overrides=[f"{key}=628.3185307 rad/s"])
    node = config
    for part in key.split("."):
        node = node[int(part)] if part.isdigit() else getattr(node, part)
    assert node == pytest.approx(100.0, rel=1e-9)


def test_the_issue_examples():
    assert parse_quantity("3 Hz", "angular_speed") == pytest.approx(18.849555921538759)
    assert parse_quantity("100 rad/s", "frequency") == pytest.approx(100 / (2 * math.pi))
    with pytest.raises(UnitParseError, match="an angle needs a unit"):
        parse_quantity(20, "angle")
    with pytest.raises(UnitParseError, match="is an angle, but a dimensionless number"):
        parse_quantity("30 deg", "dimensionless")


def test_set_phi0_bare_number_is_one_line_exit_2(cli):
    result = cli("simulate", "--set", "scenarios.0.phi0=20")
    assert result.exit_code == 2
    assert "scenarios.0.phi0" in result.stderr and "an angle needs a unit" in result.stderr
    result = cli("simulate", "--phi0", "20", "--psi0", "0 deg", "--velocity", "0.2 m/s")
    assert result.exit_code == 2 and "--phi0" in result.stderr
