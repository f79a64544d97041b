"""Simulation traces and figures (issue 15): a run that left the model ends there and is marked; the y axis follows
the gated scenarios; every line style is in the legend.

Expected values come from the simulate step run on its own (``run_until``): the loss time is the metric the
simulator records (``left_model_at_s``, from the untrimmed run), the gated ranges are read from the traces; the
paper design's exp-2 ((-14, -11) deg, ``gate: false``) leaves the model (docs/control.md).
"""

from __future__ import annotations

import math
from pathlib import Path

import numpy as np
import pytest

from inpipe_design.config import load_config
from inpipe_design.pipeline.design import run_until
from inpipe_design.plots.sim import plot_scenarios, plotted_columns

PAPER = Path(__file__).resolve().parents[1] / "configs" / "paper.yaml"
KINDS = ("velocity", "phi", "psi", "body_rates", "voltages")


#: exp-2 tilted further, to (-20, -14) deg: it falls and leaves the model (with the bundled low-drop drivers the
#: paper's (-14, -11) deg recovers in this model, but its wheels slip, docs/control.md). These tests are about how
#: a lost run is cut and drawn, so they keep the bundled design of before issue 18, where that run is lost: its
#: spring (42 kN/m, s0 = sqrt(a^2 + t^2), the 6 mm wire its sizing chose at index 6), the eq-25 encoder speed and
#: the linear feedforward. The issue-18 design (60 kN/m, s0 115 mm, M/T, nonlinear) recovers from a larger region.
STEEPER_EXP_2 = ("scenarios.4.phi0=-20 deg", "scenarios.4.psi0=-14 deg",
                 "spring.stiffness=42 kN/m", f"spring.free_length={math.hypot(0.103, 0.036)} m",
                 "spring.design.wire_diameter=6 mm", "spring.design.spring_index=6", "pins.diameter=0.2 in",
                 "sensors.encoder.speed_method=last_period", "control.trajectory.tilt_feedforward=linear")


#: The scenarios these tests need: the lost exp-2 and radius-min, and two gated runs the axes follow.
KEPT = ("exp-1", "exp-2", "sim-0.35", "radius-min")


@pytest.fixture(scope="module")
def simulate():
    """The simulate step run on its own (``run_until``) on the design above, with the scenarios of :data:`KEPT`."""
    config = load_config(PAPER, list(STEEPER_EXP_2))
    config = config.model_copy(update={"scenarios": [s for s in config.scenarios if s.name in KEPT]})
    return run_until(config, "simulate")["simulate"]


@pytest.fixture(scope="module")
def scenarios(simulate):
    return simulate.payload.scenarios


def test_a_lost_run_ends_where_it_left_the_model(scenarios):
    sample_time = load_config(PAPER).control.sample_time
    lost = [r for r in scenarios if math.isfinite(r.metrics.left_model_at_s)]
    # radius-min (gate: false) falls too: the 7 in LQR is unstable in a 4.5 in pipe (docs/control.md)
    assert [r.scenario.name for r in lost] == ["exp-2", "radius-min"]
    for r in scenarios:
        t = np.asarray(r.trace["t_s"])
        assert all(len(values) == len(t) for values in r.trace.values())
        if r in lost:
            left = r.metrics.left_model_at_s
            assert left - sample_time - 1e-9 <= t[-1] < left  # the last sample inside the model
            assert np.all(np.isfinite(r.trace["phi_deg"])) and np.all(np.isfinite(r.trace["voltage1_V"]))
        else:
            assert t[-1] == pytest.approx(r.scenario.duration)


def test_the_trace_csv_of_a_lost_run_is_cut_too(scenarios, simulate):
    table = simulate.tables["trace_exp-2.csv"]
    lost = next(r for r in scenarios if r.scenario.name == "exp-2").metrics.left_model_at_s
    assert table["t_s"].max() < lost


@pytest.mark.parametrize("kind", KINDS)
def test_axes_follow_the_gated_runs_and_mark_the_loss(scenarios, kind, tmp_path):
    criteria = load_config(PAPER).criteria
    fig = plot_scenarios(scenarios, kind, criteria, tmp_path / f"sim_{kind}.png")
    assert (tmp_path / f"sim_{kind}.png").stat().st_size > 0
    ax = fig.axes[0]
    low, high = ax.get_ylim()
    columns = [c for c, _, _ in plotted_columns(kind)]
    gated = np.concatenate([np.asarray(r.trace[c], float) for r in scenarios if r.scenario.gate for c in columns])
    gated = gated[np.isfinite(gated)]
    span = max(gated.max(), *_criteria_lines(kind, criteria)) - min(gated.min(), *_criteria_lines(kind, criteria))
    assert low <= gated.min() and high >= gated.max()
    assert high - low <= 1.25 * span  # not stretched by the run that ran away
    lost = next(r for r in scenarios if r.scenario.name == "exp-2").metrics.left_model_at_s
    verticals = [line for line in ax.lines if np.allclose(line.get_xdata(), lost) and len(line.get_xdata()) == 2]
    assert verticals, "no mark at the time the run left the model"


def _criteria_lines(kind, criteria) -> list[float]:
    if kind in ("phi", "psi"):
        return [-math.degrees(criteria.attitude_band), math.degrees(criteria.attitude_band)]
    if kind == "body_rates":
        return [-math.degrees(criteria.max_body_rate), math.degrees(criteria.max_body_rate)]
    return [0.0]


@pytest.mark.parametrize("kind", KINDS)
def test_every_line_style_is_in_the_legend(scenarios, kind, tmp_path):
    fig = plot_scenarios(scenarios, kind, load_config(PAPER).criteria, tmp_path / f"{kind}.png")
    ax = fig.axes[0]
    curves = [line for line in ax.lines if len(line.get_xdata()) > 2]  # the data curves, not marks
    legend = ax.get_legend()
    assert legend is not None
    legend_styles = {_dashes(handle) for handle in legend.legend_handles}
    for line in curves:
        assert _dashes(line) in legend_styles, (kind, line.get_linestyle())
    texts = [t.get_text() for t in legend.get_texts()]
    for r in scenarios:
        assert any(text.startswith(r.scenario.name) for text in texts), r.scenario.name
    if kind == "voltages":
        assert {"motor 1", "motor 2", "motor 3"} <= set(texts)


def _dashes(line) -> tuple:
    offset, pattern = line._unscaled_dash_pattern  # (offset, on/off sequence); None for a solid line
    return (offset, tuple(pattern) if pattern else None)
