"""Region of attraction (issue 18): the classification on hand-made traces, the smallest unrecovered tilt on a hand
grid, a small real map against single-run simulations of the same points, the gate, and bad region input."""

from __future__ import annotations

import json
import math

import numpy as np
import pytest
from typer.testing import CliRunner

from inpipe_design.cli.main import app
from inpipe_design.verify.margins import at_most
from inpipe_design.verify.region import (
    classify_point,
    min_unrecovered_tilt,
    region_margin,
    run_events,
)

T = np.arange(0.0, 1.0, 0.1)  # 10 samples
LIMIT = 10.0  # voltage limit [V]


def trace(*, normal=20.0, volts=3.0, phi=None, psi=None):
    """A hand-made run: constant normal forces and voltages, tilt decaying from (0.1, 0.05) rad unless given."""
    n = len(T)
    return {"normal_force": np.full((n, 3), normal, float), "voltage": np.full((n, 3), volts, float),
            "phi": 0.1 * np.exp(-5 * T) if phi is None else phi, "psi": 0.05 * np.exp(-5 * T) if psi is None else psi}


def events_of(tr, lost=math.nan):
    return run_events(T, tr["normal_force"], tr["voltage"], LIMIT, tr["phi"], tr["psi"], lost)


def passing_margins():
    return [at_most("sim.region.band_entry_time", 0.4, 2.0, "s"), at_most("sim.region.body_rate", 1.0, 4.0, "deg/s"),
            at_most("sim.region.slip_ratio", 0.5, 1.0, "1")]


def classify(events, *, entry=0.4, lost=math.nan, slip=0.5, margins=None):
    return classify_point(events, entry, lost, slip, 1.0, passing_margins() if margins is None else margins,
                          duration=1.0, band_deg=2.0)


def test_a_negative_normal_force_is_a_wheel_lift_off_at_its_first_sample():
    tr = trace()
    tr["normal_force"][3:5, 1] = [-2.0, -5.0]
    events = events_of(tr)
    assert events["lift_off_time_s"] == pytest.approx(0.3)
    assert events["lift_off_force_N"] == pytest.approx(-2.0)
    # even when the body then enters the band within every other criterion
    assert classify(events).name == "wheel_lift_off"


def test_samples_after_the_run_left_the_model_do_not_count():
    tr = trace(volts=LIMIT)
    tr["normal_force"][6:, 0] = -50.0  # after the loss at 0.55 s: the frozen state, not physics
    events = events_of(tr, lost=0.55)
    assert math.isnan(events["lift_off_time_s"])
    assert events["saturated"]
    cls = classify(events, entry=math.nan, lost=0.55, slip=math.inf)
    assert cls.name == "saturated_diverged" and "0.55" in cls.reason


def test_saturated_and_growing_without_leaving_is_saturated_diverged():
    grow = 0.1 * np.exp(2 * T)
    events = events_of(trace(volts=-LIMIT, phi=grow, psi=0 * T))
    assert events["final_tilt_rad"] > events["initial_tilt_rad"]
    assert classify(events, entry=math.nan).name == "saturated_diverged"


def test_other_reasons_are_left_the_model_with_the_reason():
    # left the model without saturating (e.g. no arm angle at the start pose)
    cls = classify(events_of(trace(), lost=0.1), entry=math.nan, lost=0.1)
    assert cls.name == "left_model" and "left the model at t = 0.1 s" in cls.reason
    # saturated but the tilt did not grow, never entered the band: not diverged
    flat = np.full(len(T), 0.2)
    cls = classify(events_of(trace(volts=LIMIT, phi=flat, psi=0 * T)), entry=math.nan)
    assert cls.name == "left_model" and "never entered" in cls.reason


def test_entered_with_too_much_slip_is_recovered_with_slip():
    margins = passing_margins()[:2] + [at_most("sim.region.slip_ratio", 2.3, 1.0, "1")]
    cls = classify(events_of(trace()), slip=2.3, margins=margins)
    assert cls.name == "recovered_with_slip" and "2.3" in cls.reason


def test_entered_meeting_every_criterion_is_recovered_and_a_missed_one_is_named():
    assert classify(events_of(trace())).name == "recovered"
    margins = [at_most("sim.region.band_entry_time", 2.5, 2.0, "s")] + passing_margins()[1:]
    cls = classify(events_of(trace()), entry=2.5, margins=margins)
    assert cls.name == "missed_criterion" and "band_entry_time 2.5 s" in cls.reason


def test_min_unrecovered_tilt_on_a_hand_grid():
    # (3, 4) is 5 deg from upright, (-6, 0) 6 deg, (1, 1) sqrt(2): the smallest unrecovered is 5
    phi = [0.0, 3.0, -6.0, 1.0, 10.0]
    psi = [0.0, 4.0, 0.0, 1.0, 10.0]
    classes = ["recovered", "wheel_lift_off", "recovered_with_slip", "recovered", "left_model"]
    assert min_unrecovered_tilt(phi, psi, classes) == pytest.approx(5.0)
    assert min_unrecovered_tilt(phi, psi, ["recovered"] * 5) == math.inf
    assert not region_margin(5.0, 25.0, 15.0).passed
    assert region_margin(16.0, 25.0, 15.0).passed
    # every point recovered: the grid's inscribed circle is the value (a lower bound), not an infinite pass
    bounded = region_margin(math.inf, 25.0, 15.0)
    assert bounded.passed and bounded.value == 25.0
    assert not region_margin(math.inf, 10.0, 15.0).passed


# --- a small real map -------------------------------------------------------------------------------------------

# 9 points (0, +/-20 deg)^2, standing still (V_d = 0: no velocity ramp to wait for) for 1.5 s, the body rates judged
# after 1 s: short enough for a unit test, long enough that the classes differ (the corners fall over, the centre
# recovers).
TINY = ["region.phi_range=20 deg", "region.psi_range=20 deg", "region.step=20 deg", "region.velocities=[\"0 m/s\"]",
        "region.duration=1.5 s", "criteria.transient_time=1 s"]


@pytest.fixture(scope="module")
def small_map():
    from inpipe_design.config import load_config
    from inpipe_design.pipeline.design import run_until

    config = load_config(None, TINY)
    done = run_until(config, "region")
    return config, done


def expected_class(entry) -> str:
    """The class of a single run from the simulate step's own result: an independent reading of the rules."""
    trace, metrics = entry.trace, entry.metrics
    forces = np.stack([trace[f"normal_force{i}_N"] for i in (1, 2, 3)], -1)
    if forces.size and np.nanmin(forces) < 0:
        return "wheel_lift_off"
    if math.isfinite(metrics.left_model_at_s) or not math.isfinite(metrics.band_entry_time_s):
        return "not_entered"
    if metrics.max_slip_ratio > 1.0:
        return "recovered_with_slip"
    return "recovered" if entry.passed else "missed_criterion"


@pytest.mark.slow
def test_small_map_matches_single_runs_of_the_same_points(small_map):
    from inpipe_design.config.schema_control import Scenario
    from inpipe_design.pipeline.simulate import build_setup, simulate_scenarios

    config, done = small_map
    result = done["region"].payload
    (rmap,) = result.maps
    assert len(rmap.points) == 9
    setup = build_setup(config, drag=done["drag"].payload, dynamics=done["dynamics"].payload,
                        lqr=done["lqr"].payload, pid=done["pid"].payload, battery=done["battery"].payload)
    # Single runs cost a batch each: four points, one of each kind of place (centre, an axis, the other axis, a
    # corner), are checked one by one; the map's own classes are all checked against its table below.
    picked = [p for p in rmap.points if (round(math.degrees(p.phi0)), round(math.degrees(p.psi0)))
              in {(0, 0), (20, 0), (0, -20), (-20, -20)}]
    assert len(picked) == 4
    scenarios = [Scenario.model_validate({"name": f"p{i}", "phi0": p.phi0, "psi0": p.psi0, "velocity": 0.0,
                                          "duration": 1.5}, context={"si": True}) for i, p in enumerate(picked)]
    singles = []
    for s in scenarios:  # one run per simulation, not a batch, and without the map's screening pass
        singles += simulate_scenarios(config, setup, [s])[0]
    seen = set(rmap.classes)
    for point, single in zip(picked, singles, strict=True):
        want = expected_class(single)
        got = point.point_class.name
        if want == "not_entered":
            assert got in ("saturated_diverged", "left_model"), (point.phi0, point.psi0, got)
        else:
            assert got == want, (math.degrees(point.phi0), math.degrees(point.psi0), got, want)
    assert len(seen) >= 2  # the grid reaches past the region: not a map of one class
    tilts = [math.hypot(p.phi0, p.psi0) for p in rmap.points if p.point_class.name != "recovered"]
    assert result.min_unrecovered_tilt == pytest.approx(min(tilts))
    summary = done["region"].summary
    assert summary["recovered_fraction"] == pytest.approx(rmap.classes.count("recovered") / 9)
    assert summary["min_unrecovered_tilt_deg"] == pytest.approx(math.degrees(min(tilts)))
    table = done["region"].tables["region_grid.csv"]
    assert len(table) == 9 and set(table["class"]) == seen


@pytest.mark.slow
def test_the_map_side_by_side_is_the_serial_map(small_map):
    """Two velocities in chunks of 4 runs: 3 batches a velocity and pass, side by side on two processes where this
    process may fork (sim/parallel.py), one after another with ``simulation.workers=1``: the same classes, events
    and metrics, number for number (each batch starts from upright whichever batch its process ran before:
    tests/sim_batch_independence_test.py)."""
    from inpipe_design.config import load_config
    from inpipe_design.pipeline.region import map_velocities, region_grid
    from inpipe_design.pipeline.simulate import build_setup
    from inpipe_design.sim import parallel

    _, done = small_map
    maps = {}
    for workers in (1, 2):
        config = load_config(None, [*TINY, "region.velocities=[\"0 m/s\", \"0.1 m/s\"]", "region.chunk=4",
                                    f"simulation.workers={workers}"])
        setup = build_setup(config, drag=done["drag"].payload, dynamics=done["dynamics"].payload,
                            lqr=done["lqr"].payload, pid=done["pid"].payload, battery=done["battery"].payload)
        calls = []
        original = parallel.integrate_batches

        def spy(*args, original=original, calls=calls, **kwargs):
            calls.append(kwargs["workers"])
            return original(*args, **kwargs)

        parallel.integrate_batches, saved = spy, parallel.integrate_batches
        try:
            maps[workers] = map_velocities(config, setup, config.region.velocities, *region_grid(config.region))
        finally:
            parallel.integrate_batches = saved
        assert calls == ([] if workers == 1 or not parallel.fork_allowed() else [2, 2])  # screen, full runs
    for (serial, _), (side, _) in zip(maps[1], maps[2], strict=True):
        assert [p.point_class.name for p in serial] == [p.point_class.name for p in side]
        for a, b in zip(serial, side, strict=True):
            assert (a.phi0, a.psi0) == (b.phi0, b.psi0)
            for mine, theirs in ((a.events, b.events), (a.metrics.__dict__, b.metrics.__dict__)):
                assert set(mine) == set(theirs)
                for key, value in mine.items():
                    if isinstance(value, (bool, str)) or value is None:
                        assert theirs[key] == value, key
                    else:
                        np.testing.assert_array_equal(np.asarray(theirs[key], float), np.asarray(value, float),
                                                      err_msg=key)


def run_cli(*args):
    return CliRunner().invoke(app, [str(a) for a in args])


def test_gate_fails_when_the_criterion_exceeds_the_computed_tilt(small_map):
    _, done = small_map
    value = done["region"].summary["min_unrecovered_tilt_deg"]
    assert value is not None and value > 0
    (margin,) = done["region"].margins
    assert margin.value == pytest.approx(value) and margin.passed == (value >= 15.0)
    options = [arg for override in TINY for arg in ("--set", override)]
    above = run_cli("region", "--json", *options, "--set", f"criteria.min_recoverable_tilt={value + 1:.6g} deg")
    assert above.exit_code == 1, above.output
    margin = {m["name"]: m for m in json.loads(above.stdout)["margins"]}["region.min_unrecovered_tilt"]
    assert not margin["passed"] and margin["value"] == pytest.approx(value)
    assert margin["limit"] == pytest.approx(value + 1)


@pytest.mark.parametrize("override, key", [("region.step=0 deg", "region.step"),
                                           ("region.velocities=[\"0.1 kg\"]", "region.velocities"),
                                           ("region.duration=5", "region.duration"),
                                           ("region.phi_range=25 deg", None),
                                           ("criteria.min_recoverable_tilt=15", "criteria.min_recoverable_tilt")])
def test_bad_region_config_exits_2_naming_the_key(cli, override, key):
    if key is None:  # a valid value, but with a second bad one: region.step 0.001 deg makes the grid too large
        result = cli("region", "--set", override, "--set", "region.step=0.01 deg")
        key = "region"
    else:
        result = cli("region", "--set", override)
    assert result.exit_code == 2, result.output
    assert key in result.stderr and "Traceback" not in result.output
    assert len(result.stderr.strip().splitlines()) == 1


def test_the_whole_chain_runs_the_map_after_simulate_unless_region_in_design_is_false():
    from inpipe_design.config import load_config
    from inpipe_design.pipeline.design import all_steps, step_spec

    config = load_config(None)
    assert config.region.in_design is True  # issue 18: "after simulate, in inpipe design"
    whole_chain = [spec.name for spec in all_steps() if spec.enabled(config)]
    assert whole_chain.index("region") == whole_chain.index("simulate") + 1
    switched_off = config.model_copy(update={"region": config.region.model_copy(update={"in_design": False})})
    assert not step_spec("region").enabled(switched_off)
    assert "region" not in [spec.name for spec in all_steps() if spec.enabled(switched_off)]
