"""``inpipe optimize``: a known optimum, an infeasible spec, bad specs, seeded reproducibility, the fixed wire key,
and the optimized design file passing ``inpipe design``."""

from __future__ import annotations

import json
import math
from pathlib import Path

import pandas as pd
import pytest
import yaml

from inpipe_design.config import load_config

REPO = Path(__file__).resolve().parents[1]
PAPER = REPO / "configs" / "paper.yaml"


def _spec(tmp_path: Path, body: dict, name: str = "spec.yaml") -> Path:
    path = tmp_path / name
    path.write_text(yaml.safe_dump({"base": str(PAPER), **body}, sort_keys=False), encoding="utf-8")
    return path


def _json(result) -> dict:
    assert result.stdout.strip(), result.stderr
    return json.loads(result.stdout)


def _k_required_by_virtual_work() -> float:
    """K_required of configs/paper.yaml with f_s = 6 N, by hand: the top arm's balance about the hinge O with the
    spring's torque from virtual work, F_spring ds/dbeta (a central difference of the spring length), not from the
    model's moment arm d = a t sin(beta) / s.

    r_O = 50 mm, l = 210 mm, R_w = 25 mm, a = 103 mm, t = 36 mm, no anchor offsets, s0 = 115 mm (configs/paper.yaml
    since issue 18; the default sqrt(a^2 + t^2) before), m = 2 kg, mu_s = 0.8; beta = asin((H - r_O - R_w) / l);
    the top wheel must press N_req = f_s / mu_s + m g (paper eq 17, Fig. 8a), its lever l cos(beta), traction's lever
    H - r_O     (docs/spring.md section 6); K_required = max over 4.5-11 in of the torque / ((s - s0) |ds/dbeta|).
    """
    import numpy as np

    r_o, arm, r_w, a, t, mass, mu, f_s = 0.050, 0.210, 0.025, 0.103, 0.036, 2.0, 0.8, 6.0
    radius = np.linspace(4.5 * 0.0254, 11 * 0.0254, 200_001)
    beta = np.arcsin((radius - r_o - r_w) / arm)

    def length(b):
        return np.sqrt(a * a + t * t + 2 * a * t * np.cos(b))

    h = 1e-7
    ds_dbeta = np.abs((length(beta + h) - length(beta - h)) / (2 * h))
    n_req = f_s / mu + mass * 9.80665
    torque = n_req * arm * np.cos(beta) + f_s * (radius - r_o)
    return float(np.max(torque / ((length(beta) - 0.115) * ds_dbeta)))


def test_minimize_stiffness_lands_on_k_required(cli, tmp_path):
    # Minimizing K subject to the rolling margin alone: the optimum is the smallest K whose press makes the top
    # wheel roll at every radius, i.e. K_required = max_H G(H) (paper eq 16): 52.69 kN/m at 11 in by the hand
    # calculation below (virtual work; 40.57 kN/m at 4.5 in with the pre-issue-18 s0 = 109.1 mm), and the spring
    # step's own maximum of F_required / (s - s0), not a search.
    fixed = {"robot.traction_per_wheel": "6 N"}
    spec = _spec(tmp_path, {
        "set": fixed,
        "variables": {"spring.stiffness": {"low": "2 kN/m", "high": "80 kN/m"}},
        "objective": {"minimize": "spring.stiffness_chosen_N_per_m"},
        "constraints": ["spring.rolling_margin"],
        "steps": ["spring"], "verify": "none", "method": "slsqp",
    })
    result = cli("optimize", spec, "--out", tmp_path / "out", "--json")
    assert result.exit_code == 0, result.stdout + result.stderr
    document = _json(result)
    k_optimum = document["optimum"]["values_si"]["spring.stiffness"]
    spring = _json(cli("spring", "--json", "--set", "robot.traction_per_wheel=6 N"))
    k_required = spring["stiffness_required_N_per_m"]
    assert k_optimum == pytest.approx(k_required, rel=1e-3)
    assert k_optimum == pytest.approx(_k_required_by_virtual_work(), rel=1e-3)
    assert k_optimum >= k_required  # the optimum passes, so it cannot be below
    assert document["optimum"]["ratios"]["spring.rolling_margin"] == pytest.approx(1.0, abs=2e-3)
    assert document["constraints"] == ["spring.rolling_margin"]


@pytest.mark.slow
def test_outputs_and_optimized_design_file(cli, tmp_path):
    spec = _spec(tmp_path, {
        "set": {"robot.traction_per_wheel": "6 N"},
        "variables": {"spring.stiffness": {"low": "20 kN/m", "high": "60 kN/m"},
                      "spring.free_length": {"low": "100 mm", "high": "115 mm"}},
        "objective": {"minimize": "spring.peak_spring_force_N"},
        "steps": ["spring"], "verify": ["spring"],
    }, name="small.yaml")
    out = tmp_path / "out"
    result = cli("optimize", spec, "--out", out)
    assert result.exit_code == 0, result.stdout + result.stderr
    assert "verify (spring): PASS" in result.stdout
    for name in ("optimized.yaml", "history.parquet", "history.csv", "convergence.png", "comparison.txt",
                 "comparison.json", "comparison.pdf", "report/report.pdf", "report/results.json"):
        assert (out / name).is_file(), name
    history = pd.read_parquet(out / "history.parquet")
    assert {"input.spring.stiffness_N_per_m", "objective.spring.peak_spring_force_N",
            "margin.spring.rolling_margin.ratio", "feasible"} <= set(history.columns)
    assert len(history) == len(pd.read_csv(out / "history.csv"))
    # Each optimized value carries a source naming the command, the spec and the objective.
    raw = yaml.safe_load((out / "optimized.yaml").read_text())
    source = raw["spring"]["stiffness"]["source"]
    assert "inpipe optimize small.yaml on " in source and "minimize spring.peak_spring_force_N" in source
    config = load_config(out / "optimized.yaml")
    chosen = json.loads((out / "comparison.json").read_text())
    optimum = {row["name"]: row["optimum"] for row in chosen if row["kind"] == "variable"}
    assert config.spring.stiffness == pytest.approx(optimum["spring.stiffness"], rel=1e-5)
    assert config.robot.traction_per_wheel == pytest.approx(6.0)
    # The optimized design passes the spring step on its own.
    assert cli("spring", out / "optimized.yaml").exit_code == 0


def test_infeasible_spec_exits_1_naming_the_binding_constraint(cli, tmp_path):
    # A 3 kg robot needs K_required ~ 62 kN/m (by hand at 11 in with s0 = 115 mm: N_req = 7.5 N + 29.4 N, 1.78 +
    # 1.38 N m over d (s - s0) = 30.94 mm x 1.65 mm); allowing at most 30 kN/m
    # leaves the stiffness and rolling margins failing at every candidate.
    spec = _spec(tmp_path, {
        "set": {"robot.mass": "3 kg"},
        "variables": {"spring.stiffness": {"low": "2 kN/m", "high": "30 kN/m"}},
        "objective": {"minimize": "spring.peak_spring_force_N"},
        "steps": ["spring"], "verify": "none", "max_evaluations": 400,
    })
    result = cli("optimize", spec, "--out", tmp_path / "out")
    assert result.exit_code == 1, result.stdout + result.stderr
    assert "spring.stiffness binds at every candidate" in result.stdout
    assert "allow spring.stiffness above 30 kN/m" in result.stdout
    assert (tmp_path / "out" / "closest.yaml").is_file()
    assert not (tmp_path / "out" / "optimized.yaml").exists()


@pytest.mark.parametrize(("body", "words"), [
    ({"variables": {"robot.masss": {"low": "1 kg", "high": "2 kg"}}}, "unknown config key 'robot.masss'"),
    ({"variables": {"spring.stiffness": {"low": "60 kN/m", "high": "2 kN/m"}}}, "must be greater than low"),
    ({"variables": {"spring.stiffness": {"low": "2 kg", "high": "60 kN/m"}}}, "variables.spring.stiffness.low"),
    ({"variables": {"spring.design.material": {"low": 1, "high": 2}}}, "not a physical quantity"),
    ({"variables": {"spring.stiffness": {"low": "2 kN/m", "high": "60 kN/m"}},
      "objective": {"minimize": "simulate.x"}}, "objective.minimize"),
    ({"variables": {"spring.stiffness": {"low": "2 kN/m", "high": "60 kN/m"}},
      "objective": {"minimize": "spring.peak_force"}}, "did you mean 'spring.peak_spring_force_N'"),
    ({"variables": {"spring.stiffness": {"low": "2 kN/m", "high": "60 kN/m"}}, "method": "newton"}, "method"),
    ({"choices": {"spring.design.wire_diameter": ["3 mm", "four"]}}, "choices.spring.design.wire_diameter[1]"),
])
def test_bad_spec_exits_2_with_one_line(cli, tmp_path, body, words):
    full = {"objective": {"minimize": "spring.peak_spring_force_N"}, "steps": ["spring"], "verify": "none", **body}
    result = cli("optimize", _spec(tmp_path, full), "--out", tmp_path / "out")
    assert result.exit_code == 2, result.stdout + result.stderr
    assert words in result.stderr
    assert len(result.stderr.strip().splitlines()) == 1, result.stderr
    assert "Traceback" not in result.stderr


@pytest.mark.slow
def test_seeded_mixed_run_is_reproducible(cli, tmp_path):
    body = {
        "set": {"robot.traction_per_wheel": "6 N"},
        "variables": {"spring.stiffness": {"low": "20 kN/m", "high": "60 kN/m"}},
        "choices": {"spring.design.wire_diameter": ["4 mm", "5 mm", "6 mm"]},
        "objective": {"maximize": "min_margin_ratio"},
        "constraints": ["spring.*"],
        "steps": ["spring"], "verify": "none", "seed": 7, "max_evaluations": 300,
    }
    spec = _spec(tmp_path, body)
    runs = []
    for name in ("a", "b"):
        result = cli("optimize", spec, "--out", tmp_path / name, "--json")
        assert result.exit_code in (0, 1), result.stdout + result.stderr
        runs.append(pd.read_csv(tmp_path / name / "history.csv"))
        assert _json(result)["method"] == "differential_evolution"
    pd.testing.assert_frame_equal(runs[0], runs[1])
    other = cli("optimize", _spec(tmp_path, {**body, "seed": 8}, "other.yaml"), "--out", tmp_path / "c", "--json")
    assert other.exit_code in (0, 1)
    assert not runs[0].equals(pd.read_csv(tmp_path / "c" / "history.csv"))


def test_fixed_wire_diameter_is_checked(cli):
    thin = _json(cli("spring", "--json", "--set", "spring.design.wire_diameter=5 mm"))
    assert thin["spring_design"]["wire_diameter_m"] == pytest.approx(0.005)
    shear = next(m for m in thin["margins"] if m["name"] == "spring.design.shear_stress")
    # Hand check: tau = K_W 8 F D / (pi d^3), C = 5.6 (the bundled index since issue 18; 6 before), K_W = (4C - 1)/
    # (4C - 4) + 0.615/C = 1.2729.
    c, d, force = 5.6, 0.005, thin["peak_spring_force_N"]
    k_w = (4 * c - 1) / (4 * c - 4) + 0.615 / c
    assert k_w == pytest.approx(1.2729, abs=1e-4)
    assert shear["value"] == pytest.approx(k_w * 8 * force * c * d / (math.pi * d**3), rel=1e-9)
    assert not shear["passed"] and "spring.design.wire_diameter = 5 mm" in shear["cause"]
    result = cli("spring", "--set", "spring.design.wire_diameter=9 mm")
    assert result.exit_code == 2 and "spring.design.wire_diameter = 9 mm" in result.stderr


@pytest.mark.slow
def test_inpipe_design_passes_on_optimized_yaml(tmp_path, monkeypatch):
    """The optimum of a spring problem through the whole chain (simulation included): ``inpipe design`` exits 0.

    Runs with the environment's step cache (a private empty one would re-derive the symbolic model)."""
    from typer.testing import CliRunner

    from inpipe_design.cli.main import app

    runner = CliRunner()
    # The smallest anchor pin that passes: by hand the bending edge 32 (F L / 4) / (pi d^3) = S_y with the 60 kN/m
    # spring's F = 1411.7 N, L = 0.9 in, S_y = 585 MPa is d = 5.20 mm, between the paper's 0.2 in (5.08 mm, which
    # fails now) and the bundled 1/4 in. The optimum changes no input of the dynamics, so the steps after the
    # spring can come from the step cache.
    spec = _spec(tmp_path, {
        "variables": {"pins.diameter": {"low": "0.1 in", "high": "0.3 in"}},
        "objective": {"minimize": "spring.pins.diameter_m"},
        "steps": ["spring"], "verify": "none", "max_evaluations": 200,
    })
    monkeypatch.chdir(tmp_path)
    result = runner.invoke(app, ["optimize", str(spec), "--out", "out"])
    assert result.exit_code == 0, result.stdout + result.stderr
    pin = load_config(tmp_path / "out" / "optimized.yaml").pins.diameter
    edge = (8 * 1411.7 * 0.9 * 0.0254 / (math.pi * 585e6)) ** (1 / 3)
    assert edge == pytest.approx(5.20e-3, rel=2e-3)
    assert pin < 0.25 * 0.0254  # smaller than the bundled pin, whose bending margin (1.82) is not tight
    assert pin == pytest.approx(edge, rel=0.01)
    design = runner.invoke(app, ["design", "out/optimized.yaml", "--out", "design", "-q"])
    assert design.exit_code == 0, design.stdout + design.stderr


@pytest.mark.slow
def test_dask_executor_gives_the_serial_history(cli, tmp_path):
    spec = _spec(tmp_path, {
        "set": {"robot.traction_per_wheel": "6 N"},
        "variables": {"spring.stiffness": {"low": "20 kN/m", "high": "60 kN/m"}},
        "choices": {"spring.design.wire_diameter": ["5 mm", "6 mm"]},
        "objective": {"minimize": "spring.peak_spring_force_N"},
        "steps": ["spring"], "verify": "none", "max_evaluations": 40,
    })
    import os
    import subprocess
    import sys

    serial = cli("optimize", spec, "--out", tmp_path / "serial")
    # The dask run in a process of its own: a closed LocalCluster leaves threads behind in its parent (the nanny's
    # queue feeder and process watcher), and a process with threads may not fork the simulation side by side
    # (sim/parallel.py fork_allowed), which tests/sim_parallel_test.py checks later in this session.
    dask = subprocess.run([sys.executable, "-m", "inpipe_design", "optimize", str(spec),
                           "--out", str(tmp_path / "dask"), "--executor", "dask", "--workers", "1"],
                          capture_output=True, text=True, timeout=600, env={**os.environ, "MPLBACKEND": "Agg"})
    assert serial.exit_code == dask.returncode == 0, serial.stdout + dask.stdout + dask.stderr
    pd.testing.assert_frame_equal(pd.read_csv(tmp_path / "serial" / "history.csv"),
                                  pd.read_csv(tmp_path / "dask" / "history.csv"))


@pytest.mark.parametrize("name", ["spring_anchor", "heavier_robot", "robust_margin"])
def test_example_specs_load(name, monkeypatch):
    from inpipe_design.optimize.spec import load_optimize_spec

    monkeypatch.chdir(REPO)  # their base is configs/paper.yaml, relative to the repository as in the docs
    plan = load_optimize_spec(REPO / "configs" / "optimize" / f"{name}.yaml")
    assert plan.verify is not None and "simulate" in plan.verify
    assert plan.variables
