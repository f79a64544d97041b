"""``inpipe spring``: JSON contract (SI), output files, exit codes, clean one-line errors."""

from __future__ import annotations

import csv
import json
import os
import subprocess
import sys

import pytest

INCH = 0.0254


def _json(result):
    return json.loads(result.stdout)


def test_json_parses_and_is_si(cli, tmp_cache):
    """With the paper's 6 N per wheel (section III.A) and mu_s = 0.8: F_N = 7.5 N (eq 17)."""
    result = cli("spring", "--json", "--set", "robot.traction_per_wheel=6 N")
    assert result.exit_code == 0, result.stderr
    doc = _json(result)
    for key in ("normal_force_required_N", "top_wheel_normal_force_required_N", "traction_per_wheel_N",
                "stiffness_required_N_per_m", "worst_case_pipe_radius_m", "curve", "margins", "steps",
                "spring_design", "pins"):
        assert key in doc
    assert doc["normal_force_required_N"] == pytest.approx(7.5)
    assert doc["traction_per_wheel_N"] == pytest.approx(6.0)
    # metres, not inches or mm; the 11 in pipe with the bundled s0 = 115 mm (issue 18; by hand in
    # tests/spring_test.py::test_bundled_worst_case_is_the_largest_pipe)
    assert doc["worst_case_pipe_radius_m"] == pytest.approx(11 * INCH)
    radii = [row["pipe_radius_m"] for row in doc["curve"]]
    assert min(radii) == pytest.approx(4.5 * INCH) and max(radii) == pytest.approx(11 * INCH)
    assert {"pipe_radius_m", "arm_angle_deg", "spring_length_m", "spring_force_N", "stiffness_N_per_m"} <= set(
        doc["curve"][0])
    for margin in doc["margins"]:
        assert {"name", "value", "limit", "passed"} <= set(margin)
        assert margin["passed"] is True
    assert doc["spring_design"]["wire_diameter_m"] < 0.02  # a wire in metres
    assert doc["pins"]["diameter_m"] == pytest.approx(0.25 * INCH)  # the bundled 1/4 in pin (issue 18)


def test_out_writes_csv_png_json(cli, tmp_path):
    out = tmp_path / "run"
    result = cli("spring", "configs/paper.yaml", "--out", out)
    assert result.exit_code == 0, result.stderr
    assert "K_required" in result.stdout
    for name in ("spring.json", "spring_curve.csv", "spring_curve.png", "arm_geometry.png"):
        assert (out / name).is_file(), name
    assert (out / "spring_curve.png").read_bytes()[:8] == b"\x89PNG\r\n\x1a\n"
    with open(out / "spring_curve.csv", newline="") as handle:
        rows = list(csv.DictReader(handle))
    assert {"pipe_radius_m", "arm_angle_deg", "spring_length_m", "extension_m", "spring_force_N",
            "stiffness_N_per_m"} <= set(rows[0])
    saved = json.loads((out / "spring.json").read_text())
    assert saved["stiffness_required_N_per_m"] == pytest.approx(max(float(r["stiffness_N_per_m"]) for r in rows))
    assert not [p for p in out.iterdir() if p.name.startswith(".staging")]


def test_failed_margin_exits_1(cli):
    result = cli("spring", "--set", "spring.stiffness=30 kN/m")
    assert result.exit_code == 1
    assert "spring.stiffness" in result.stderr and "FAIL" in result.stderr


def test_no_wire_strong_enough_exits_1_not_a_crash(cli):
    result = cli("spring", "--json", "--set", "spring.design.allowable_fraction=0.2")
    assert result.exit_code == 1
    failed = [m["name"] for m in _json(result)["margins"] if not m["passed"]]
    assert "spring.design.shear_stress" in failed


def _write(tmp_path, paper_path, old, new):
    text = paper_path.read_text()
    assert old in text
    path = tmp_path / "bad.yaml"
    path.write_text(text.replace(old, new, 1))
    return path


BAD_FILES = [
    ('  radius_max: {value: "11 in"', '  radius_maxx: {value: "11 in"', "pipe.radius_maxx", "did you mean"),
    ('mass: {value: "2.0 kg"', 'mass: {value: "3 m"', "robot.mass", "mass [kg]"),
    ('length: {value: "210 mm"', 'length: {value: "-210 mm"', "robot.arm.length", "out of range"),
    ('friction_coefficient: {value: "0.8"', 'friction_coefficient: {value: "2.5"', "pipe.friction_coefficient",
     "(0, 2]"),
    ('radius_min: {value: "4.5 in"', 'radius_min: {value: "12 in"', "pipe.radius_min", "smaller than"),
    ('radius_max: {value: "11 in"', 'radius_max: {value: "20 in"', "pipe.radius_max", "reach"),
    ('free_length: {value: "115 mm"', 'free_length: {value: "150 mm"', "spring.free_length", "slack"),
    ('pipe:\n', 'pipe: [1, 2\n', "bad.yaml", "not valid YAML"),
]


@pytest.mark.parametrize(("old", "new", "key", "fragment"), BAD_FILES, ids=[b[2] + "-" + b[3] for b in BAD_FILES])
def test_bad_inputs_exit_2_with_one_clean_message(cli, tmp_path, paper_path, old, new, key, fragment):
    result = cli("spring", _write(tmp_path, paper_path, old, new))
    assert result.exit_code == 2
    assert key in result.stderr and fragment in result.stderr
    assert "Traceback" not in result.output + result.stderr
    assert result.stderr.startswith("error: ")
    assert len(result.stderr.strip().splitlines()) <= 2  # one line per problem (the unknown key adds 'missing')


@pytest.mark.parametrize(("args", "fragment"), [
    (["nothere.yaml"], "no such design file"),
    (["--set", "robot.mas=2 kg"], "did you mean 'mass'"),
    (["--set", "robot.mass"], "expected key.path=value"),
    (["--set", "robot.mass=3 m"], "robot.mass"),
])
def test_bad_command_line_exits_2(cli, args, fragment):
    result = cli("spring", *args)
    assert result.exit_code == 2
    assert fragment in result.stderr
    assert "Traceback" not in result.output + result.stderr


def test_debug_shows_the_traceback(cli):
    result = cli("spring", "--debug", "--set", "robot.mass=3 m")
    assert result.exit_code == 2
    assert "Traceback" in result.stderr


def test_help_lists_the_common_options(cli):
    result = cli("spring", "--help")
    assert result.exit_code == 0
    for option in ("--set", "--json", "--out", "--debug"):
        assert option in result.stdout


@pytest.mark.slow
def test_python_dash_m_runs_the_cli(tmp_cache):
    """The default design through the whole chain (traction from the drag step when the config has none)."""
    proc = subprocess.run([sys.executable, "-m", "inpipe_design", "spring", "--json"], capture_output=True,
                          text=True, timeout=300)
    assert proc.returncode == 0, proc.stderr
    doc = json.loads(proc.stdout)
    assert doc["normal_force_required_N"] == pytest.approx(doc["traction_at_worst_case_radius_N"] / 0.8, rel=1e-12)
    assert doc["passed"] is True


def test_out_that_cannot_be_written_exits_2(cli, tmp_path):
    a_file = tmp_path / "not_a_folder"
    a_file.write_text("x")
    result = cli("spring", "--out", a_file)
    assert result.exit_code == 2, result.output
    assert "--out" in result.stderr and "Traceback" not in result.stderr
    missing_parent = tmp_path / "ro" / "out"
    (tmp_path / "ro").mkdir(mode=0o500)
    result = cli("spring", "--out", missing_parent)
    assert result.exit_code == 2 or os.geteuid() == 0, result.output
    assert not missing_parent.exists() or os.geteuid() == 0
