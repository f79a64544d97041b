"""``inpipe sweep SPEC --set KEY=VALUE`` (issue 15): the override applies to the base design of every point.

Expected values by hand (paper eqs 6 and 17): with the traction per wheel fixed at 6 N and the wall friction set
to 0.5 from the command line, every point needs F_N = f_s / mu_s = 12 N whatever its mass; the top wheel also
carries the weight, N = F_N + m g.
"""

from __future__ import annotations

import json
import textwrap

import pandas as pd
import pytest

G0 = 9.80665  # standard gravity [m/s^2], exact by definition

SPEC = """
    name: set-test
    steps: [spring]
    set:
      pipe.friction_coefficient: 0.8
    grid:
      robot.mass: {values: ["1.5 kg", "2.5 kg"]}
    """


def _spec(tmp_path):
    path = tmp_path / "spec.yaml"
    path.write_text(textwrap.dedent(SPEC), encoding="utf-8")
    return path


def test_set_applies_to_every_point(cli, tmp_path):
    out = tmp_path / "out"
    result = cli("sweep", _spec(tmp_path), "--set", "robot.traction_per_wheel=6 N",
                 "--set", "pipe.friction_coefficient=0.5", "--out", out, "--quiet", "--json")
    assert result.exit_code in (0, 1), result.output
    assert json.loads(result.stdout)["points"] == 2
    frame = pd.read_parquet(out / "results.parquet")
    assert not (out / "results.csv").exists()  # written only with --csv or the spec's outputs: [csv]
    assert frame["output.spring.normal_force_required_N"].to_numpy() == pytest.approx([12.0, 12.0])
    assert frame["output.spring.top_wheel_normal_force_required_N"].to_numpy() == pytest.approx(
        12.0 + frame["input.robot.mass_kg"].to_numpy() * G0)


def test_set_of_a_varied_key_is_bad_input(cli, tmp_path):
    result = cli("sweep", _spec(tmp_path), "--set", "robot.mass=2 kg", "--out", tmp_path / "out")
    assert result.exit_code == 2
    assert "--set robot.mass" in result.stderr and "grid" in result.stderr


def test_default_folder_of_a_sweep_with_set_is_its_own(cli, tmp_path, monkeypatch):
    monkeypatch.chdir(tmp_path)
    spec = _spec(tmp_path)
    assert cli("sweep", spec, "--quiet").exit_code in (0, 1)
    result = cli("sweep", spec, "--set", "robot.traction_per_wheel=6 N", "--quiet")
    assert result.exit_code in (0, 1), result.output
    folders = sorted(p.name for p in (tmp_path / "reports" / "sweeps").iterdir())
    assert folders[0] == "set-test" and folders[1].startswith("set-test--") and len(folders) == 2
    assert result.stdout.splitlines()[0].startswith("design file: ")
