"""``inpipe config show|validate|schema``."""

from __future__ import annotations

import json

import pytest
import yaml

INCH = 0.0254


def test_show_json_is_si_with_sources(cli):
    result = cli("config", "show", "--json")
    assert result.exit_code == 0, result.stderr
    doc = json.loads(result.stdout)
    cfg = doc["config"]
    assert cfg["pipe"]["radius_min"] == pytest.approx(4.5 * INCH)
    assert cfg["robot"]["arm"]["spring_anchor_arm"] == pytest.approx(0.103)
    assert cfg["spring"]["stiffness"] == pytest.approx(60_000.0)  # configs/paper.yaml: "60 kN/m" (issue 18), in N/m
    assert doc["sources"]["pipe.friction_coefficient"].startswith("paper")
    assert doc["origin"].endswith("paper.yaml")
    assert len(doc["config_hash"]) == 16


def test_show_applies_overrides(cli):
    result = cli("config", "show", "--json", "--set", "robot.mass=2.2 kg", "--set", "pipe.inclination=30 deg")
    assert result.exit_code == 0, result.stderr
    doc = json.loads(result.stdout)
    assert doc["config"]["robot"]["mass"] == pytest.approx(2.2)
    assert doc["config"]["pipe"]["inclination"] == pytest.approx(0.5235987756, rel=1e-9)
    assert doc["sources"]["robot.mass"] == "override (--set)"


def test_show_text_is_yaml(cli):
    result = cli("config", "show")
    assert result.exit_code == 0
    data = yaml.safe_load(result.stdout)
    assert data["pipe"]["radius_max"] == pytest.approx(11 * INCH)


def test_validate_good_and_bad(cli, tmp_path, paper_path):
    good = cli("config", "validate", paper_path)
    assert good.exit_code == 0 and "valid" in good.stdout
    bad_file = tmp_path / "bad.yaml"
    bad_file.write_text(paper_path.read_text().replace('mass: {value: "2.0 kg"', 'mass: {value: "3 m"'))
    bad = cli("config", "validate", bad_file)
    assert bad.exit_code == 2
    assert "robot.mass" in bad.stderr and "Traceback" not in bad.stderr


def test_schema_is_json_schema(cli):
    result = cli("config", "schema")
    assert result.exit_code == 0
    schema = json.loads(result.stdout)
    assert schema["$schema"].startswith("https://json-schema.org/")
    assert {"pipe", "robot"} <= set(schema["properties"])
    assert schema["$defs"]["Robot"]["properties"]["mass"]["x-si-unit"] == "kg"


def test_schema_accepts_the_paper_design_and_rejects_a_typo(cli, paper_path):
    """An editor using the schema accepts configs/paper.yaml ({value, source} on any leaf) and flags typos."""
    jsonschema = pytest.importorskip("jsonschema")
    schema = json.loads(cli("config", "schema").stdout)
    validator = jsonschema.Draft202012Validator(schema)
    raw = yaml.safe_load(paper_path.read_text())
    assert [e.message for e in validator.iter_errors(raw)] == []
    raw["pipe"]["radius_maxx"] = raw["pipe"].pop("radius_max")
    assert list(validator.iter_errors(raw))


def test_piping_into_a_closed_reader_is_not_an_internal_error(tmp_cache):
    import subprocess
    import sys

    proc = subprocess.run(f"'{sys.executable}' -m inpipe_design config schema | head -c 10", shell=True,
                          capture_output=True, text=True, timeout=120)
    assert "internal error" not in proc.stderr and "Traceback" not in proc.stderr
