"""Running sweeps: grid and Monte Carlo rows, hand-checked outputs, infeasible points, resumption, files."""

from __future__ import annotations

import json
import math
import textwrap

import pandas as pd
import pytest

import inpipe_design.sweep.evaluate as evaluate_module
from inpipe_design.config.loader import load_config
from inpipe_design.pipeline.design import STEP_ORDER, run_until
from inpipe_design.sweep.runner import run_sweep
from inpipe_design.sweep.spec import load_sweep_spec
from inpipe_design.sweep.store import STORE_NAME, chunk_paths
from inpipe_design.verify.stats import margin_drivers, wilson_interval, worst_cases

G0 = 9.80665  # standard gravity [m/s^2], exact by definition

GRID = """
    steps: [spring]
    grid:
      robot.traction_per_wheel: {values: ["6 N"]}
      robot.mass: {values: ["1.5 kg", "2.5 kg"]}
      pipe.friction_coefficient: {range: {start: 0.5, stop: 0.9, num: 3}}
    plot_outputs: [spring.stiffness_required_N_per_m]
    """


def _plan(tmp_path, text: str, name: str = "spec.yaml"):
    path = tmp_path / name
    path.write_text(textwrap.dedent(text), encoding="utf-8")
    return load_sweep_spec(path)


def test_grid_rows_match_hand_calculation(tmp_path):
    outcome = run_sweep(_plan(tmp_path, GRID), tmp_path / "out")
    frame = outcome.frame
    assert len(frame) == 6 and outcome.evaluated == 6
    assert frame["feasible"].all() and (frame["error"] == "").all()
    mu = frame["input.pipe.friction_coefficient"]
    mass = frame["input.robot.mass_kg"]
    assert sorted(set(mu)) == pytest.approx([0.5, 0.7, 0.9])
    # Paper eqs 6 and 17: F_N = f_s / mu_s; top wheel carries the whole weight: N_req = F_N + m g.
    assert frame["output.spring.normal_force_required_N"].to_numpy() == pytest.approx((6.0 / mu).to_numpy())
    assert frame["output.spring.top_wheel_normal_force_required_N"].to_numpy() == pytest.approx(
        (6.0 / mu + mass * G0).to_numpy())
    # Verdict columns agree with the margins.
    margin_passed = [c for c in frame.columns if c.startswith("margin.") and c.endswith(".passed")]
    assert (frame["passed"] == frame[margin_passed].all(axis=1)).all()


def test_rows_equal_the_single_design_route(tmp_path, paper_path):
    """A sweep row equals `inpipe spring --set ...` on the same values (parsed by pint, not by the sweep)."""
    frame = run_sweep(_plan(tmp_path, GRID), tmp_path / "out").frame
    row = frame.iloc[4]
    config = load_config(paper_path, overrides=[
        ("robot.traction_per_wheel", "6 N"),
        ("robot.mass", f"{float(row['input.robot.mass_kg'])!r} kg"),
        ("pipe.friction_coefficient", repr(float(row["input.pipe.friction_coefficient"]))),
    ])
    summary = run_until(config, "spring")["spring"].summary
    for key in ("stiffness_required_N_per_m", "worst_case_pipe_radius_m", "min_rolling_margin",
                "peak_spring_force_N"):
        assert row[f"output.spring.{key}"] == pytest.approx(summary[key], rel=1e-12)
    margins = {m.name: m for m in run_until(config, "spring")["spring"].margins}
    assert bool(row["margin.spring.rolling_margin.passed"]) == margins["spring.rolling_margin"].passed
    assert row["margin.spring.rolling_margin.ratio"] == pytest.approx(margins["spring.rolling_margin"].ratio)


def test_infeasible_point_is_recorded_and_the_rest_completes(tmp_path):
    # The paper arm reaches H < r_O + l + R_w = 50 + 210 + 25 mm = 285 mm = 11.22 in: 12 in is out of reach.
    # A negative mass is outside the schema's range. Both must be rows with their error, not a crash.
    plan = _plan(tmp_path, """
        steps: [spring]
        grid:
          robot.traction_per_wheel: {values: ["6 N"]}
          pipe.radius_max: {values: ["10 in", "12 in"]}
          robot.mass: {values: ["2 kg", "-1 kg"]}
        """)
    frame = run_sweep(plan, tmp_path / "out").frame

    def row(radius_in, mass_kg):
        match = frame[(frame["input.pipe.radius_max_m"] - radius_in * 0.0254).abs().lt(1e-9)
                      & frame["input.robot.mass_kg"].eq(mass_kg)]
        assert len(match) == 1
        return match.iloc[0]

    good = row(10, 2.0)
    assert good["feasible"] and good["error"] == "" and math.isfinite(good["output.spring.stiffness_required_N_per_m"])
    reach = row(12, 2.0)
    assert not reach["feasible"] and not reach["passed"]
    assert "outside the arm's reach" in reach["error"]
    assert reach["error"].split(":")[0] in STEP_ORDER  # the error names the step that refused the point
    negative = row(10, -1.0)
    assert not negative["feasible"] and "robot.mass" in negative["error"] and "out of range" in negative["error"]
    assert pd.isna(negative["output.spring.stiffness_required_N_per_m"])


@pytest.mark.slow
def test_montecarlo_sweep_rows_and_report(tmp_path, cli):
    spec = tmp_path / "mc.yaml"
    spec.write_text(textwrap.dedent("""
        name: mc-small
        steps: [spring]
        grid:
          robot.traction_per_wheel: {values: ["6 N"]}
        montecarlo:
          samples: 12
          seed: 4
          vary:
            pipe.friction_coefficient: {uniform: {low: 0.3, high: 0.9}}
            robot.mass: {normal: {mean: "2 kg", std: "0.3 kg"}}
        """), encoding="utf-8")
    out = tmp_path / "out"
    result = cli("sweep", spec, "--out", out, "--json", "--quiet", "--csv")
    assert result.exit_code in (0, 1), result.output
    document = json.loads(result.stdout)
    frame = pd.read_parquet(out / "results.parquet")
    assert len(frame) == 12 == document["points"]
    assert list(frame["sample"]) == list(range(12))
    assert document["passed_points"] == int(frame["passed"].sum())
    assert result.exit_code == (0 if document["failed_points"] == 0 else 1)
    low, high = wilson_interval(document["passed_points"], 12)
    assert document["pass_rate_ci_low"] == pytest.approx(low) and document["pass_rate_ci_high"] == pytest.approx(high)
    csv = pd.read_csv(out / "results.csv")
    assert list(csv.columns) == list(frame.columns)
    assert csv["output.spring.normal_force_required_N"].to_numpy() == pytest.approx(
        frame["output.spring.normal_force_required_N"].to_numpy(), rel=1e-12)
    for name in ("pass_rate.png", "robustness.png", "robustness.pdf"):
        assert (out / name).stat().st_size > 0
    from pypdf import PdfReader

    assert len(PdfReader(out / "robustness.pdf").pages) == 1
    assert "drivers" in document["robustness"] and "worst_cases" in document["robustness"]


@pytest.mark.slow
def test_grid_figures_written(tmp_path, cli):
    spec = tmp_path / "grid.yaml"
    spec.write_text(textwrap.dedent(GRID), encoding="utf-8")
    out = tmp_path / "out"
    result = cli("sweep", spec, "--out", out, "--quiet")
    assert result.exit_code in (0, 1), result.output
    assert (out / "margins_over_robot_mass.png").is_file()
    assert (out / "margins_over_pipe_friction_coefficient.png").is_file()
    assert (out / "heatmap_robot_mass__pipe_friction_coefficient.png").is_file()
    assert (out / "spring_stiffness_required_N_per_m_over_robot_mass.png").is_file()
    assert (out / "heatmap_robot_mass__pipe_friction_coefficient_spring_stiffness_required_N_per_m.png").is_file()
    assert "points" in result.stdout


class _Interrupt:
    """Stands in for evaluate_point: counts calls and raises KeyboardInterrupt at call ``stop_at``."""

    def __init__(self, real, stop_at: int | None = None):
        self.real, self.stop_at, self.calls = real, stop_at, 0

    def __call__(self, context, point):
        self.calls += 1
        if self.stop_at is not None and self.calls == self.stop_at:
            raise KeyboardInterrupt
        return self.real(context, point)


def test_interrupted_sweep_resumes_without_rerunning(tmp_path, monkeypatch):
    plan = _plan(tmp_path, GRID)
    out = tmp_path / "out"
    real = evaluate_module.evaluate_point
    interrupt = _Interrupt(real, stop_at=4)
    monkeypatch.setattr(evaluate_module, "evaluate_point", interrupt)
    with pytest.raises(KeyboardInterrupt):
        run_sweep(plan, out, chunk_size=1)
    chunks = chunk_paths(out)
    assert len(chunks) == 3  # the three points finished before the interrupt are kept, a chunk each
    # A chunk a killed process was still writing stays under its temporary name and must not break the resume.
    (out / STORE_NAME / ".chunk-cut.tmp").write_bytes(chunks[0].read_bytes()[:100])

    counter = _Interrupt(real)
    monkeypatch.setattr(evaluate_module, "evaluate_point", counter)
    outcome = run_sweep(plan, out, chunk_size=1)
    assert counter.calls == 6 - 3
    assert (outcome.evaluated, outcome.reused) == (3, 3)

    fresh = run_sweep(plan, tmp_path / "fresh")
    pd.testing.assert_frame_equal(outcome.frame, fresh.frame)

    again = _Interrupt(real)
    monkeypatch.setattr(evaluate_module, "evaluate_point", again)
    assert run_sweep(plan, out).evaluated == 0 and again.calls == 0


def test_wilson_interval_hand_values():
    # 8 of 10 at 95 %: (0.4902, 0.9433) (Wilson score; e.g. Newcombe 1998, method 3).
    low, high = wilson_interval(8, 10)
    assert (low, high) == pytest.approx((0.4902, 0.9433), abs=1e-4)
    # 0 of n: the upper bound is z^2 / (n + z^2) in closed form.
    z = 1.959963984540054
    assert wilson_interval(0, 20) == pytest.approx((0.0, z * z / (20 + z * z)))
    assert wilson_interval(20, 20)[1] == pytest.approx(1.0)


def test_margin_driver_is_the_monotone_input():
    # ratio rises strictly with a and ignores b (which is shuffled): rho(a) = +1 exactly, |rho(b)| < 1.
    a = [0.1, 0.2, 0.3, 0.4, 0.5, 0.6]
    b = [3.0, 1.0, 6.0, 2.0, 5.0, 4.0]
    ratio = [0.5, 0.7, 0.9, 1.1, 1.3, 1.6]
    frame = pd.DataFrame({
        "point_index": range(6), "input.a": a, "input.b_kg": b,
        "margin.m.ratio": ratio, "margin.m.passed": [r >= 1 for r in ratio],
        "feasible": [True] * 6, "passed": [r >= 1 for r in ratio], "failed_margins": "", "error": "",
    })
    (driver,) = margin_drivers(frame)
    assert driver.margin == "m" and driver.driver == "input.a" and driver.rho == pytest.approx(1.0)
    # rho(b) by hand: ranks of b (3, 1, 6, 2, 5, 4) against 1..6, sum d^2 = 22, rho = 1 - 6*22 / (6*35) = 13/35
    assert driver.failed_points == 3 and driver.correlations["input.b_kg"] == pytest.approx(13 / 35)
    worst = worst_cases(frame, 2)
    assert list(worst["point_index"]) == [0, 1] and list(worst["worst_margin"]) == ["m", "m"]


def test_mixed_type_columns_still_write_parquet(tmp_path):
    from inpipe_design.sweep.store import rows_to_frame, write_results

    base = {"grid_index": 0, "sample": -1, "failed_margins": "", "error": ""}
    rows = [
        {**base, "point_index": 0, "point_id": "a", "output.s.x": "text", "output.s.n": 1, "output.s.b": True,
         "feasible": True, "passed": True},
        {**base, "point_index": 1, "point_id": "b", "output.s.x": 2.5, "output.s.n": 2.5,
         "feasible": False, "passed": False, "error": "s: infeasible"},
    ]
    write_results(rows_to_frame(rows), tmp_path)
    frame = pd.read_parquet(tmp_path / "results.parquet")
    assert list(frame["output.s.x"]) == ["text", "2.5"]
    assert list(frame["output.s.n"]) == [1.0, 2.5]
    assert frame["output.s.b"].iloc[0] and pd.isna(frame["output.s.b"].iloc[1])


def test_record_keeps_only_the_chosen_outputs_and_margins(tmp_path):
    plan = _plan(tmp_path, GRID + """
    record:
      outputs: ["spring.stiffness_required_N_per_m", "drag.traction_per_wheel_N"]
      margins: ["spring.rolling_margin"]
    """)
    frame = run_sweep(plan, tmp_path / "out").frame
    outputs = [c for c in frame.columns if c.startswith("output.")]
    margins = {c.rsplit(".", 1)[0] for c in frame.columns if c.startswith("margin.")}
    assert sorted(outputs) == ["output.drag.traction_per_wheel_N", "output.spring.stiffness_required_N_per_m"]
    assert margins == {"margin.spring.rolling_margin"}
    # The verdict still uses every margin, recorded or not.
    full = run_sweep(_plan(tmp_path, GRID, "full.yaml"), tmp_path / "full").frame
    assert list(frame["passed"]) == list(full["passed"])


def test_flatten_summary_keeps_scalars_and_named_records():
    from inpipe_design.sweep.evaluate import flatten_summary

    out: dict = {}
    flatten_summary("simulate", {
        "k_N": 1.5, "ok": True, "label": "x", "motor": {"current_A": 0.7},
        "scenarios": [{"name": "exp-1", "passed": True, "metrics": {"peak_phi_deg": 2.0, "trace": [1, 2]},
                       "margins": [{"name": "sim.exp-1.body_rate", "value": 3.0}]},
                      {"name": "exp-2", "passed": False}],
        "curve": [{"x": 1.0}, {"x": 2.0}], "A2": [[0.0, 1.0], [2.0, 0.0]],
    }, out)
    assert out == {"simulate.k_N": 1.5, "simulate.ok": True, "simulate.label": "x", "simulate.motor.current_A": 0.7,
                   "simulate.scenarios.exp-1.passed": True, "simulate.scenarios.exp-1.metrics.peak_phi_deg": 2.0,
                   "simulate.scenarios.exp-2.passed": False}
