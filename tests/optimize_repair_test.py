"""The repair of an optimum that fails its verify run (optimize/repair.py): a batched walk back toward the start.

The probe problem: maximize the wheel press over K in 30-60 kN/m with only the rolling and stiffness margins
constrained, verify: [spring]. The press grows with K (F = K (s - s0) through the arm), so the static optimum is
K = 60 kN/m, the top of the range. There the spring's stress margins (which the search does not constrain) fail:
docs/optimize.md's 60 kN/m figures (shear 0.949, hooks 0.84, pins 0.75). The previous bundled 42 kN/m passes them. The
walk must end on the edge: its point passes through the scalar pipeline (not the sweep path the walk used), and
the next grid point toward the optimum fails a stress margin there.

The probe is about the repair, not the bundled numbers: its base is configs/paper.yaml with the spring and pins it
had before issue 18 (:func:`_previous_base`: wire chosen by the sizing, index 6, s0 = sqrt(a^2 + t^2), 0.2 in pins).
The bundled 60 kN/m spring (6.5 mm wire, index 5.6, s0 115 mm, 1/4 in pins) passes its stress margins at the top
of the range, so there it has nothing to repair.
"""

from __future__ import annotations

from pathlib import Path

import pytest
import yaml

from inpipe_design.optimize.repair import failed_scenarios, margin_step, repair_context_plan
from inpipe_design.optimize.spec import load_optimize_spec

REPO = Path(__file__).resolve().parents[1]
PAPER = REPO / "configs" / "paper.yaml"


def _previous_base(folder: Path) -> Path:
    """configs/paper.yaml with the spring and pins of the bundled design before issue 18."""
    path = folder / "previous-paper.yaml"
    if not path.is_file():
        data = yaml.safe_load(PAPER.read_text(encoding="utf-8"))
        spring = data["spring"]
        spring["stiffness"] = {"value": "42 kN/m", "source": "the bundled design before issue 18"}
        del spring["free_length"]  # the default sqrt(a^2 + t^2)
        del spring["design"]["wire_diameter"]  # the smallest preferred wire that passes
        spring["design"]["spring_index"] = {"value": "6", "source": "the bundled design before issue 18"}
        data["pins"]["diameter"] = {"value": "0.2 in", "source": "paper section III.A"}
        path.write_text(yaml.safe_dump(data, sort_keys=False), encoding="utf-8")
    return path


def _spec(tmp_path: Path, **changes) -> Path:
    body = {"name": "repair-probe", "base": str(_previous_base(tmp_path)),
            "variables": {"spring.stiffness": {"low": "30 kN/m", "high": "60 kN/m"}},
            "objective": {"maximize": "spring.wheel_normal_force_N"},
            "constraints": ["spring.rolling_margin", "spring.stiffness"],
            "steps": ["spring"], "verify": ["spring"], **changes}
    path = tmp_path / "probe.yaml"
    path.write_text(yaml.safe_dump(body, sort_keys=False), encoding="utf-8")
    return path


def _spring_margins(base: Path, stiffness: float) -> dict[str, bool]:
    from inpipe_design.config import load_config
    from inpipe_design.pipeline.cache import StepCache
    from inpipe_design.pipeline.run import run_design

    config = load_config(base, overrides=[("spring.stiffness", f"{stiffness} N/m")])
    run = run_design(config, cache=StepCache(), steps=("spring",))
    return {m.name: m.passed for m in run.margins}


def test_failed_scenarios_and_steps_of_margin_names():
    names = ["sim.sim-0.35.body_rate", "sim.psi-kick.band_entry_time", "sim.psi-kick.tilt_tracking_error",
             "spring.design.shear_stress", "lqr.sampled_spectral_radius"]
    assert failed_scenarios(names) == ["sim-0.35", "psi-kick"]  # a scenario name may hold a dot
    assert [margin_step(n) for n in names] == ["simulate", "simulate", "simulate", "spring", "lqr"]


def test_repair_plan_simulates_only_the_failed_scenarios(tmp_path):
    plan = load_optimize_spec(_spec(tmp_path))
    walk = repair_context_plan(plan, ["sim.psi-kick.band_entry_time", "spring.design.shear_stress"], {})
    assert walk.steps == ("spring", "simulate")
    assert [s["name"] for s in walk.base_si["scenarios"]] == ["psi-kick"]
    assert "sim.psi-kick.band_entry_time" in walk.margin_patterns
    assert len(plan.base_si["scenarios"]) > 1  # the plan itself keeps every scenario


@pytest.mark.slow
def test_repair_walks_back_to_the_edge_of_the_verify_margins(tmp_path):
    from inpipe_design.optimize.runner import run_optimize

    plan = load_optimize_spec(_spec(tmp_path))
    outcome = run_optimize(plan, tmp_path / "out", today="2026-12-22")
    repair = outcome.repair
    assert repair is not None
    assert repair.static_optimum.overrides["spring.stiffness"] == pytest.approx(60e3, rel=1e-6)
    first = repair.rounds[0]
    assert "spring.design.shear_stress" in first.failed_margins and first.scenarios == []
    assert outcome.passed and outcome.verify_passed
    stiffness = outcome.result.best.overrides["spring.stiffness"]
    assert 42e3 < stiffness < 60e3
    # independent of the walk's sweep path: the scalar pipeline passes every spring margin at the repaired K...
    assert all(_spring_margins(_previous_base(tmp_path), stiffness).values())
    # ...and the walk's nearest candidate toward the optimum fails one there: the point is on the edge, to the
    # walk's resolution
    walked = [e.row.overrides["spring.stiffness"] for e in outcome.result.history if e.phase == "repair"]
    nearer = min(k for k in walked if k > stiffness)
    assert nearer - stiffness < 0.1 * (60e3 - 42e3)
    assert not all(_spring_margins(_previous_base(tmp_path), nearer).values())
    # the written design file carries the repaired value and says how it was found
    written = yaml.safe_load((tmp_path / "out" / "optimized.yaml").read_text(encoding="utf-8"))
    assert "moved toward the start point" in written["spring"]["stiffness"]["source"]


@pytest.mark.slow
def test_repair_none_keeps_the_failed_verify(tmp_path):
    from inpipe_design.optimize.runner import run_optimize

    plan = load_optimize_spec(_spec(tmp_path, repair="none"))
    outcome = run_optimize(plan, tmp_path / "out", today="2026-12-22")
    assert outcome.repair is None
    assert outcome.verify_passed is False and not outcome.passed
    assert "spring.design.shear_stress" in outcome.verify_failed


def test_bad_repair_value_is_a_spec_error(tmp_path):
    from inpipe_design.errors import ConfigError

    with pytest.raises(ConfigError, match="repair"):
        load_optimize_spec(_spec(tmp_path, repair="bisect"))


def test_an_infinite_ratio_passes(tmp_path):
    # A band entry time of 0 (the body never left the band) is a ratio limit / 0 = inf: it passes, and must not
    # make the candidate infeasible (the walk of spring_anchor.yaml met it at every passing candidate).
    from inpipe_design.optimize.evaluate import _to_candidate, make_context
    from inpipe_design.verify.margins import margin_column

    plan = load_optimize_spec(_spec(tmp_path))
    context = make_context(plan)
    name = "spring.rolling_margin"
    row = {margin_column(name, "ratio"): None, margin_column(name, "passed"): True,
           margin_column("spring.stiffness", "ratio"): 1.5, margin_column("spring.stiffness", "passed"): True,
           "output.spring.wheel_normal_force_N": 150.0}
    candidate = _to_candidate(context, {}, row)
    assert candidate.ratios[name] == float("inf")
    assert candidate.feasible
    row[margin_column(name, "passed")] = False  # NaN and failed: no ratio at all, infeasible
    assert not _to_candidate(context, {}, row).feasible
