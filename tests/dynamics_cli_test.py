"""``inpipe derive``: JSON contract, exit codes for bad input, an uncontrollable design reported."""

from __future__ import annotations

import json
import math

import numpy as np
import pytest
from typer.testing import CliRunner

from inpipe_design.cli.main import app


@pytest.fixture(scope="module")
def run(tmp_path_factory):
    cache = tmp_path_factory.mktemp("derive-cache")
    runner = CliRunner()
    patch = pytest.MonkeyPatch()
    patch.setenv("INPIPE_CACHE_DIR", str(cache))

    def invoke(*args):
        return runner.invoke(app, ["derive", *args])

    yield invoke
    patch.undo()


#: The spring of the bundled design before issue 18 (42 kN/m, s0 = sqrt(a^2 + t^2), the 6 mm wire its sizing chose at
#: index 6): the eigenvalues below (docs/model.md) are that design's; the bundled 60 kN/m spring with s0 = 115 mm
#: has other ones.
PREVIOUS_SPRING = ("--set", "spring.stiffness=42 kN/m", "--set", f"spring.free_length={math.hypot(0.103, 0.036)} m",
                   "--set", "spring.design.wire_diameter=6 mm", "--set", "spring.design.spring_index=6")


def test_json_keys_and_paper_instability(run):
    result = run("--json", "--set", "dynamics.lateral_friction=true", *PREVIOUS_SPRING)  # paper.yaml has it off
    assert result.exit_code == 0, result.output
    doc = json.loads(result.stdout)
    for key in ("A2", "B2", "C2", "controllable", "controllability_rank", "observability_rank",
                "open_loop_eigenvalues", "state_names", "input_names", "margins", "steps"):
        assert key in doc
    assert np.asarray(doc["A2"]).shape == (4, 4) and np.asarray(doc["B2"]).shape == (4, 3)
    assert doc["C2"] == [[0, 1, 0, 0], [0, 0, 1, 0]]
    assert doc["state_names"] == ["phi", "phidot", "psi", "psidot"]
    assert doc["controllable"] is True and doc["controllability_rank"] == 4
    # Paper section IV: the design is unstable in its 14 in test pipe.
    assert max(re for re, _ in doc["open_loop_eigenvalues"]) > 0
    assert doc["tilt_stiffness_N_m_per_rad"] < 0
    # With the lateral wheel friction (default) A2 carries its damping: still unstable, but a creep (about
    # -k / c_f = 9.99 / 353 1/s) instead of the frictionless +26.4 1/s, which is reported next to it.
    assert doc["lateral_friction"] is True and doc["lateral_friction_coefficient"] == 0.8
    assert doc["unstable"] is True and 0.0 < doc["max_eigenvalue_real_1_per_s"] < 0.05
    assert doc["unstable_without_friction"] is True
    assert doc["max_eigenvalue_real_without_friction_1_per_s"] == pytest.approx(26.43, abs=0.01)
    np.testing.assert_allclose(np.asarray(doc["A2"])[[1, 3], [1, 3]],
                               np.asarray(doc["A2_without_friction"])[[1, 3], [1, 3]]
                               - np.diag(doc["friction_damping_matrix"])[1:] / doc["tilt_inertia_kg_m2"], rtol=1e-9)


def test_friction_off_reports_the_frictionless_A2(run):
    on = json.loads(run("--json").stdout)
    result = run("--json", "--set", "dynamics.lateral_friction=false")
    assert result.exit_code == 0, result.output
    off = json.loads(result.stdout)
    assert off["lateral_friction"] is False and off["lateral_friction_coefficient"] == 0.0
    assert off["A2"] == off["A2_without_friction"] == on["A2_without_friction"]
    assert off["open_loop_eigenvalues"] == off["open_loop_eigenvalues_without_friction"]
    assert np.all(np.asarray(off["friction_damping_matrix"]) == 0.0)


def test_text_and_latex_output(run):
    text = run("--set", "dynamics.lateral_friction=true", *PREVIOUS_SPRING)  # configs/paper.yaml has it off
    assert text.exit_code == 0 and "Lagrangian L = T - V" in text.stdout and "A2 =" in text.stdout
    assert "open-loop eigenvalues of A2 with the lateral wheel friction" in text.stdout
    assert "open-loop eigenvalues of A2 without the lateral friction" in text.stdout
    assert "upright pose UNSTABLE in open loop, largest real part 0.03" in text.stdout
    latex = run("--latex")
    assert latex.exit_code == 0 and "\\begin{bmatrix}" in latex.stdout


@pytest.mark.parametrize("override,key", [
    ("robot.inertia.body_transverse=0 kg*m^2", "robot.inertia.body_transverse"),
    ("robot.wheel_radius=0 mm", "robot.wheel_radius"),
    ("pipe.radius=400 mm", "pipe.radius"),
])
def test_bad_input_names_the_key_and_exits_2(run, override, key):
    result = run("--set", override)
    assert result.exit_code == 2
    assert key in result.stderr and "Traceback" not in result.stderr


def test_hinge_on_the_axis_is_reported_uncontrollable(run):
    """r_O = 0: every dtheta_i/dphi = r_O sin(gamma_i)/R_w vanishes, so B2 = 0 (rank 0), exit code 1."""
    result = run("--json", "--set", "robot.arm.hinge_radius=0 mm", "--set", "robot.arm.length=260 mm")
    doc = json.loads(result.stdout)
    assert result.exit_code == 1
    assert doc["controllable"] is False and doc["controllability_rank"] == 0
    assert [m["name"] for m in doc["margins"] if not m["passed"]] == ["dynamics.controllability_rank"]
