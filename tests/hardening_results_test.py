"""Margins judge only what was measured: a run that left the model early passes none of them."""

from __future__ import annotations

import math


def test_a_run_that_left_the_model_early_passes_no_margin():
    from inpipe_design.config import load_config
    from inpipe_design.sim.metrics import RunMetrics
    from inpipe_design.verify.simulate import scenario_margins

    # 5 ms in, a wheel lost the wall: what was measured until then (0 A, no slip) must not read as a pass
    metrics = RunMetrics(0.0, 0.0, 0.0, 0.0, 0.0, 0.0, 0.0, 0.0, 0.0, 0.1, 1.0, 0.0, 0.0, 0.0, 1.0,
                         left_model_at_s=0.005, driver_current_peak_A=0.0, driver_current_rms_A=0.0,
                         driver_current_peak_per_channel_A=(0.0, 0.0, 0.0),
                         driver_current_rms_per_channel_A=(0.0, 0.0, 0.0), tilt_tracking_error_deg=0.0)
    margins = {m.name: m for m in scenario_margins("mj", metrics, load_config().criteria, driver_current_limit=2.0)}
    assert not margins["sim.mj.driver_current"].passed and not margins["sim.mj.driver_current_rms"].passed
    assert all(not m.passed and "left the model at t = 0.005 s" in m.cause for m in margins.values())
    assert math.isnan(margins["sim.mj.driver_current"].value)
