"""Design-file loading: paper values, provenance, --set overrides, and every class of bad input."""

from __future__ import annotations

import json
import math

import pytest
import yaml

from inpipe_design.config import DesignConfig, config_hash, config_to_si_dict, load_config, parse_override
from inpipe_design.config.loader import default_config_path
from inpipe_design.errors import ConfigError

INCH = 0.0254


def test_paper_values_are_si(paper_config):
    cfg = paper_config
    assert cfg.robot.arm.spring_anchor_arm == pytest.approx(0.103)  # paper: a = 103 mm
    assert cfg.robot.arm.spring_anchor_body == pytest.approx(0.036)  # paper: t = 36 mm
    assert cfg.pipe.radius_min == pytest.approx(4.5 * INCH)
    assert cfg.pipe.radius_max == pytest.approx(11 * INCH)
    assert cfg.pipe.radius == pytest.approx(7 * INCH)
    assert cfg.pipe.friction_coefficient == pytest.approx(0.8)
    assert cfg.pins.diameter == pytest.approx(0.25 * INCH)  # 1/4 in (issue 18; the paper: 0.2 in)
    assert cfg.pins.length == pytest.approx(0.9 * INCH)


def test_every_value_has_provenance(paper_config, paper_path):
    """Each physical value of the spring-related sections cites the paper, a datasheet/book or 'assumed'."""
    raw = yaml.safe_load(paper_path.read_text())
    leaves = []

    def walk(node, prefix):
        for key, value in node.items():
            path = f"{prefix}.{key}" if prefix else key
            if isinstance(value, dict) and "value" not in value:
                walk(value, path)
            elif isinstance(value, dict) or (isinstance(value, str) and any(c.isdigit() for c in value)):
                leaves.append(path)

    walk({k: raw[k] for k in ("pipe", "robot", "spring", "pins")}, "")
    assert leaves
    missing = [p for p in leaves if p not in paper_config.sources]
    assert not missing
    assert paper_config.sources["robot.arm.spring_anchor_arm"].startswith("paper")
    assert paper_config.sources["robot.mass"].startswith("assumed")


def test_default_config_is_the_paper_design(paper_path):
    assert default_config_path().read_text() == paper_path.read_text()
    assert load_config().name == load_config(paper_path).name


def test_set_overrides_with_units(paper_path):
    cfg = load_config(paper_path, ["robot.mass=2.2 kg", "pipe.radius_min=5 in", "spring.design.spring_index=7",
                                   "robot.traction_per_wheel=6 N"])
    assert cfg.robot.mass == pytest.approx(2.2)
    assert cfg.robot.traction_per_wheel == pytest.approx(6.0)
    assert cfg.pipe.radius_min == pytest.approx(5 * INCH)
    assert cfg.spring.design.spring_index == 7
    assert cfg.sources["robot.mass"] == "override (--set)"


def test_parse_override_keeps_unit_strings():
    assert parse_override("robot.mass=2.2 kg") == ("robot.mass", "2.2 kg")
    assert parse_override("pipe.friction_coefficient=0.7") == ("pipe.friction_coefficient", 0.7)


def test_si_dict_revalidates_and_hash_is_stable(paper_config):
    data = config_to_si_dict(paper_config)
    again = DesignConfig.model_validate(data, context={"si": True})
    assert config_to_si_dict(again) == data
    assert json.loads(json.dumps(data)) == data
    assert config_hash(paper_config) == config_hash(load_config())


def _line_of(text: str, fragment: str) -> int:
    return next(i for i, line in enumerate(text.splitlines(), 1) if fragment in line)


def _variant(tmp_path, paper_path, old: str, new: str):
    text = paper_path.read_text()
    assert old in text
    changed = text.replace(old, new, 1)
    path = tmp_path / "variant.yaml"
    path.write_text(changed)
    return path, changed


@pytest.mark.parametrize(
    ("old", "new", "key", "fragments"),
    [
        ('  radius_max: {value: "11 in"', '  radius_maxx: {value: "11 in"', "pipe.radius_maxx",
         ["unknown key", "did you mean 'radius_max'"]),
        ('mass: {value: "2.0 kg"', 'mass: {value: "3 m"', "robot.mass", ["'3 m'", "mass [kg]"]),
        ('length: {value: "210 mm"', 'length: {value: "-210 mm"', "robot.arm.length", ["out of range", "(0, 2] m"]),
        ('friction_coefficient: {value: "0.8"', 'friction_coefficient: {value: "2.5"', "pipe.friction_coefficient",
         ["2.5", "(0, 2]"]),
        ('friction_coefficient: {value: "0.8"', 'friction_coefficient: {value: "0"', "pipe.friction_coefficient",
         ["(0, 2]"]),
    ],
)
def test_bad_values_name_key_value_range_and_line(tmp_path, paper_path, old, new, key, fragments):
    path, text = _variant(tmp_path, paper_path, old, new)
    with pytest.raises(ConfigError) as info:
        load_config(path)
    message = str(info.value)
    assert key in message
    for fragment in fragments:
        assert fragment in message
    assert f"{path}:{_line_of(text, new)}:" in message


def test_radius_order_error_points_at_the_pipe_section(tmp_path, paper_path):
    path, text = _variant(tmp_path, paper_path, 'radius_min: {value: "4.5 in"', 'radius_min: {value: "12 in"')
    with pytest.raises(ConfigError) as info:
        load_config(path)
    message = str(info.value)
    assert f"{path}:{_line_of(text, 'pipe:')}:" in message
    assert "pipe.radius_min" in message and "pipe.radius_max" in message


def test_missing_key_says_what_it_expects(tmp_path, paper_path):
    text = paper_path.read_text()
    path = tmp_path / "missing.yaml"
    path.write_text("\n".join(line for line in text.splitlines() if not line.startswith("  wheel_radius:")))
    with pytest.raises(ConfigError, match=r"missing key 'robot.wheel_radius': wheel radius"):
        load_config(path)


def test_malformed_yaml_gives_the_line(tmp_path):
    path = tmp_path / "bad.yaml"
    path.write_text("pipe:\n  radius: [1, 2\n")
    with pytest.raises(ConfigError, match=r"bad.yaml:\d+: not valid YAML"):
        load_config(path)


@pytest.mark.parametrize("content", ["", "- a\n- b\n"])
def test_empty_or_non_mapping_file(tmp_path, content):
    path = tmp_path / "odd.yaml"
    path.write_text(content)
    with pytest.raises(ConfigError, match="odd.yaml"):
        load_config(path)


def test_missing_file(tmp_path):
    with pytest.raises(ConfigError, match="no such design file"):
        load_config(tmp_path / "nothere.yaml")


@pytest.mark.parametrize(
    ("override", "fragment"),
    [
        ("robot.mas=2 kg", "did you mean 'mass'"),
        ("robt.mass=2 kg", "did you mean 'robot'"),
        ("robot.mass", "expected key.path=value"),
        ("=2 kg", "key path is empty"),
        ("robot.mass=2 m", "mass [kg]"),
        ("robot.mass=2", "no unit"),
    ],
)
def test_bad_set_overrides(paper_path, override, fragment):
    with pytest.raises(ConfigError) as info:
        load_config(paper_path, [override])
    assert fragment in str(info.value)
    assert "--set" in str(info.value)


def test_json_schema_describes_quantities():
    schema = DesignConfig.model_json_schema()
    assert {"pipe", "robot"} <= set(schema["required"])
    pipe = schema["$defs"]["Pipe"]["properties"]["radius_min"]
    assert pipe["x-quantity-kind"] == "length"
    assert pipe["x-si-unit"] == "m"


@pytest.mark.parametrize("old, new", [
    # Block mapping: the same key twice; YAML itself would silently keep the last one.
    ('  mass: {value: "2.0 kg"', '  mass: "3 kg"\n  mass: {value: "2.0 kg"'),
    # Flow mapping: the value given twice inside one provenance mapping.
    ('mass: {value: "2.0 kg"', 'mass: {value: "2.0 kg", value: "3 kg"'),
])
def test_duplicate_keys_are_errors(tmp_path, paper_path, old, new):
    bad = tmp_path / "dup.yaml"
    bad.write_text(paper_path.read_text().replace(old, new, 1))
    with pytest.raises(ConfigError, match=r"dup.yaml:\d+: duplicate key 'robot.mass"):
        load_config(bad)


def test_set_accepts_a_provenance_mapping(paper_path):
    cfg = load_config(paper_path, ['robot.mass={value: "2.2 kg", source: "scale reading"}'])
    assert cfg.robot.mass == pytest.approx(2.2)
    assert cfg.sources["robot.mass"] == "override (--set): scale reading"


def test_operating_pipe_outside_the_covered_range_is_an_error(paper_path):
    with pytest.raises(ConfigError, match=r"pipe.radius \(0.3 m\) must lie in the covered range"):
        load_config(paper_path, ["pipe.radius=0.3 m"])


def test_set_reaches_list_items_by_index(paper_path):
    cfg = load_config(paper_path, ["scenarios.0.phi0=2 deg"])
    assert cfg.scenarios[0].phi0 == pytest.approx(math.radians(2.0))
    assert cfg.sources["scenarios.0.phi0"] == "override (--set)"


def test_scenario_supply_defaults_to_nominal(paper_path):
    cfg = load_config(paper_path, ["scenarios.0.supply=end_of_discharge"])
    assert cfg.scenarios[0].supply == "end_of_discharge"
    assert cfg.scenarios[1].supply == "nominal"
    with pytest.raises(ConfigError, match="scenarios.0.supply"):
        load_config(paper_path, ["scenarios.0.supply=empty"])


@pytest.mark.parametrize(("override", "fragment"), [
    ("scenarios.99.phi0=1 deg", "the index must be in 0.."),
    ("scenarios.first.phi0=1 deg", "is a list; give an item index"),
    ("scenarios.0.phio=1 deg", "did you mean 'phi0'"),
    ("pipe.inclination=3 m", "an angle [rad] is expected"),
])
def test_bad_list_and_angle_overrides_name_the_key(paper_path, override, fragment):
    with pytest.raises(ConfigError) as info:
        load_config(paper_path, [override])
    assert override.split("=")[0] in str(info.value) and fragment in str(info.value)


def test_self_referencing_alias_is_an_error_not_a_crash(tmp_path):
    bad = tmp_path / "rec.yaml"
    bad.write_text("name: x\npipe: &a\n  radius: *a\n")
    with pytest.raises(ConfigError, match=r"rec.yaml:\d+: pipe.radius: a YAML alias refers to itself"):
        load_config(bad)


def test_a_shared_alias_is_fine(tmp_path, paper_path):
    # The same anchored value used twice is ordinary YAML, not a cycle.
    text = paper_path.read_text().replace('radius: {value: "7 in"', 'radius: &r {value: "7 in"', 1)
    text = text.replace('  radius_min: {value: "4.5 in", source: "paper section III.A: 4.5 in <= H <= 11 in"}',
                        "  radius_min: *r", 1)
    path = tmp_path / "alias.yaml"
    path.write_text(text)
    assert load_config(path).pipe.radius_min == pytest.approx(7 * 0.0254)


@pytest.mark.parametrize(("content", "fragment"), [
    (b"name: x\npipe: " + b"[" * 5000 + b"]" * 5000 + b"\n", "nested too deeply"),
    (b"\x9a\xff\x00binary", "not a UTF-8 text file"),
])
def test_pathological_files_are_clean_errors(tmp_path, content, fragment):
    bad = tmp_path / "bad.yaml"
    bad.write_bytes(content)
    with pytest.raises(ConfigError, match=fragment):
        load_config(bad)


def test_a_huge_bad_value_is_cut_in_the_message(tmp_path, paper_path):
    bad = tmp_path / "big.yaml"
    bad.write_text(paper_path.read_text().replace('mass: {value: "2.0 kg"', 'mass: {value: "' + "9" * 5000 + ' kg"', 1))
    with pytest.raises(ConfigError) as info:
        load_config(bad)
    assert "robot.mass" in str(info.value) and len(str(info.value)) < 300
