"""Batched algebraic steps (issue #14 item 2): per-point results equal to the scalar path.

The scalar path (``pipeline.design.run_step``, one design at a time, scipy's bounded Brent for the radius
searches) is the independent reference here: the batched path computes every point at once with numpy
broadcasting and its own lockstep Brent (``calc.search``). Every numeric field of each step's JSON (summary,
margins, calculation steps) and every margin must agree to 1e-9 relative; errors must be the same words.
"""

from __future__ import annotations

import copy
import math

import numpy as np
import pytest
from scipy.optimize import minimize_scalar

from inpipe_design.calc.search import minimize_bounded
from inpipe_design.config.loader import config_to_si_dict, load_config
from inpipe_design.config.schema import DesignConfig
from inpipe_design.pipeline.batch import BATCH_STEPS, run_steps_batch
from inpipe_design.pipeline.design import run_step, step_spec, steps_with_needs
from inpipe_design.sweep.evaluate import SweepContext, evaluate_batch, evaluate_point
from inpipe_design.sweep.keys import ConfigLeaf
from inpipe_design.sweep.points import SweepPoint

RTOL = 1e-9


@pytest.fixture(scope="module")
def base_si() -> dict:
    return config_to_si_dict(load_config("configs/paper.yaml"))


def _random_design(base: dict, rng: np.random.Generator) -> dict:
    data = copy.deepcopy(base)
    data["robot"]["mass"] = float(rng.uniform(1.2, 3.5))
    data["pipe"]["friction_coefficient"] = float(rng.uniform(0.35, 0.95))
    data["pipe"]["inclination"] = float(rng.uniform(-0.3, 0.5))
    data["pipe"]["radius_min"] = float(rng.uniform(0.10, 0.125))
    data["pipe"]["radius_max"] = float(rng.uniform(0.2, 0.29))
    data["flow"]["flow_speed"] = float(rng.uniform(0.0, 2.0))
    data["flow"]["robot_speed"] = float(rng.uniform(0.1, 0.5))
    data["flow"]["direction"] = str(rng.choice(["opposing", "aiding"], p=[0.8, 0.2]))
    data["drag"]["rolling_resistance_coefficient"] = float(rng.uniform(0.0, 0.05))
    data["drag"]["blockage"] = str(rng.choice(["continuity", "none"], p=[0.8, 0.2]))
    if rng.uniform() < 0.2:
        data["flow"]["drag_force"] = float(rng.uniform(5.0, 40.0))
    data["spring"]["stiffness"] = None if rng.uniform() < 0.5 else float(rng.uniform(1e4, 8e4))
    if rng.uniform() < 0.5:
        data["robot"]["arm"]["spring_anchor_body_offset"] = float(rng.uniform(-0.004, 0.004))
    if rng.uniform() < 0.3:
        data["robot"]["arm"]["spring_anchor_arm_offset"] = float(rng.uniform(-0.003, 0.003))
    if rng.uniform() < 0.15:
        data["robot"]["traction_per_wheel"] = float(rng.uniform(2.0, 10.0))
    data["spring"]["design"]["spring_index"] = float(rng.uniform(5.0, 10.0))
    return data


def _config(data: dict) -> DesignConfig:
    return DesignConfig.model_validate(data, context={"si": True})


def _designs(base: dict, count: int, seed: int) -> list[DesignConfig]:
    rng = np.random.default_rng(seed)
    configs = [_config(_random_design(base, rng)) for _ in range(count)]
    # Points the scalar path refuses, each for another reason, and one shared-arm pair.
    out_of_reach = copy.deepcopy(base)
    out_of_reach["pipe"]["radius_max"] = 0.5
    slippery = copy.deepcopy(base)
    slippery["drag"]["rolling_resistance_coefficient"] = 0.5
    slippery["pipe"]["friction_coefficient"] = 0.4
    configs += [_config(out_of_reach), _config(slippery), _config(base), _config(base)]
    return configs


def _compare(scalar, batch, path: str) -> None:
    """Every numeric leaf equal to RTOL relative; every other leaf equal."""
    if isinstance(scalar, dict):
        assert isinstance(batch, dict) and set(scalar) == set(batch), path
        for key in scalar:
            _compare(scalar[key], batch[key], f"{path}.{key}")
    elif isinstance(scalar, list | tuple):
        assert isinstance(batch, list | tuple) and len(scalar) == len(batch), path
        for k, (a, b) in enumerate(zip(scalar, batch, strict=True)):
            _compare(a, b, f"{path}[{k}]")
    elif isinstance(scalar, bool) or scalar is None or isinstance(scalar, str):
        assert scalar == batch, (path, scalar, batch)
    else:
        a, b = float(scalar), float(batch)
        if math.isnan(a):
            assert math.isnan(b), path
        else:
            assert b == pytest.approx(a, rel=RTOL, abs=0.0), path


def _scalar_chain(config: DesignConfig, steps: list[str]):
    done, error = {}, None
    for name in steps_with_needs(steps):
        try:
            done[name] = run_step(step_spec(name), config, done)
        except Exception as exc:  # the error is part of what is compared
            error = (name, exc)
            break
    return done, error


def test_batched_steps_equal_the_scalar_path_on_random_designs(base_si):
    configs = _designs(base_si, 24, seed=14)
    batch = run_steps_batch(configs, ["motor"])
    errors = 0
    for i, (config, point) in enumerate(zip(configs, batch, strict=True)):
        done, error = _scalar_chain(config, ["motor"])
        assert list(point.results) == list(done), i
        if error is None:
            assert point.ok, (i, point.failed_step, point.error)
        else:
            errors += 1
            assert (point.failed_step, type(point.error), str(point.error)) == (error[0], type(error[1]),
                                                                                   str(error[1])), i
        for name, result in done.items():
            other = point.results[name]
            assert type(other.payload) is type(result.payload), (i, name)
            _compare(result.to_json(), other.to_json(), f"point {i} {name}")
            assert [m.name for m in other.margins] == [m.name for m in result.margins]
            for m, n in zip(result.margins, other.margins, strict=True):
                assert n.passed == m.passed, (i, m.name)
                _compare([m.value, m.limit, m.ratio], [n.value, n.limit, n.ratio], f"point {i} margin {m.name}")
    assert errors >= 2  # the two refused designs at least
    assert sum(p.ok for p in batch) >= len(configs) // 2  # most random designs are feasible


def test_typed_payloads_match_field_by_field(base_si):
    configs = _designs(base_si, 6, seed=3)[:6]
    batch = run_steps_batch(configs, ["spring"])
    for config, point in zip(configs, batch, strict=True):
        done, error = _scalar_chain(config, ["spring"])
        if error is not None:
            continue
        scalar, batched = done["spring"].payload, point.results["spring"].payload
        for name in ("stiffness_required_N_per_m", "worst_case_pipe_radius_m", "min_rolling_margin",
                     "min_rolling_margin_pipe_radius_m", "peak_spring_force_N", "traction_per_wheel_N"):
            assert getattr(batched, name) == pytest.approx(getattr(scalar, name), rel=RTOL, abs=0.0), name
        for name in ("pipe_radius_m", "stiffness_N_per_m", "rolling_margin", "wheel_normal_force_N"):
            np.testing.assert_allclose(getattr(batched.curve, name), getattr(scalar.curve, name), rtol=RTOL)


def test_sweep_rows_of_a_batch_equal_the_point_by_point_rows(base_si):
    rng = np.random.default_rng(5)
    leaves = (ConfigLeaf("robot.mass", "mass"), ConfigLeaf("flow.flow_speed", "speed"),
              ConfigLeaf("pipe.radius_max", "length"))
    context = SweepContext(base_si=base_si, base_origin="configs/paper.yaml", steps=("motor",), inputs=leaves)
    points = [SweepPoint(k, f"p{k}", {"robot.mass": float(rng.uniform(1.0, 4.0)),
                                      "flow.flow_speed": float(rng.uniform(0.0, 2.0)),
                                      "pipe.radius_max": float(rng.uniform(0.2, 0.5))}) for k in range(10)]
    points.append(SweepPoint(10, "bad", {"robot.mass": -1.0, "flow.flow_speed": 0.5, "pipe.radius_max": 0.25}))
    rows = evaluate_batch(context, points)
    for point, row in zip(points, rows, strict=True):
        expected = evaluate_point(context, point)
        assert set(row) == set(expected), point.point_id
        for key, value in expected.items():
            if isinstance(value, float) and not isinstance(value, bool):
                other = row[key]
                assert (math.isnan(value) and math.isnan(other)) or other == pytest.approx(value, rel=RTOL,
                                                                                             abs=0.0), key
            else:
                assert row[key] == value, (point.point_id, key)
    assert not rows[-1]["feasible"] and rows[-1]["error"].startswith("config:")
    assert any(not r["feasible"] and r["error"].startswith("drag:") for r in rows)  # radius beyond the reach


def test_non_algebraic_steps_run_point_by_point(base_si):
    configs = [_config(base_si)] * 2
    batch = run_steps_batch(configs, ["pid"])
    assert set(BATCH_STEPS) < {"drag", "spring", "battery", "motor", "pid"} | set(BATCH_STEPS)
    for point in batch:
        assert point.ok and list(point.results) == ["drag", "spring", "battery", "pid"]
        done, _ = _scalar_chain(configs[0], ["pid"])
        _compare(done["pid"].to_json(), point.results["pid"].to_json(), "pid")


def test_lockstep_brent_equals_scipy_bounded_minimization():
    # Independent reference: scipy.optimize.minimize_scalar(method="bounded") point by point.
    rng = np.random.default_rng(7)
    count = 64
    centre, wave = rng.uniform(-1.0, 3.0, count), rng.uniform(0.5, 5.0, count)
    lower = rng.uniform(-2.0, 0.0, count)
    upper = lower + rng.uniform(0.01, 4.0, count)

    def f(x, c=centre, w=wave):
        return np.cos(w * x) + 0.3 * (x - c) ** 2 + 0.1 * x**3

    res = minimize_bounded(f, lower, upper, 1e-5 * (upper - lower))
    for i in range(count):
        ref = minimize_scalar(lambda x, i=i: float(np.cos(wave[i] * x) + 0.3 * (x - centre[i]) ** 2 + 0.1 * x**3),
                              bounds=(lower[i], upper[i]), method="bounded",
                              options={"xatol": 1e-5 * (upper[i] - lower[i])})
        assert res.x[i] == pytest.approx(ref.x, rel=1e-9, abs=1e-12)
        assert res.fun[i] == pytest.approx(ref.fun, rel=1e-9, abs=1e-12)
        assert res.evaluations[i] == ref.nfev and bool(res.success[i]) == ref.success


def test_a_batched_sweep_writes_the_rows_of_the_point_by_point_sweep(tmp_path, monkeypatch):
    import textwrap

    from inpipe_design.sweep import evaluate
    from inpipe_design.sweep.executors import BATCH_CHUNK, default_chunk_size
    from inpipe_design.sweep.runner import run_sweep
    from inpipe_design.sweep.spec import load_sweep_spec

    spec = tmp_path / "spec.yaml"
    spec.write_text(textwrap.dedent("""
        name: batched
        steps: [motor]
        grid:
          robot.mass: {range: {start: "1.5 kg", stop: "3 kg", num: 4}}
          pipe.radius_max: {values: ["0.25 m", "0.6 m"]}
          flow.flow_speed: {values: ["0 m/s", "1.5 m/s"]}
        """), encoding="utf-8")
    plan = load_sweep_spec(spec)
    batches = []
    real = evaluate.evaluate_batch
    monkeypatch.setattr(evaluate, "evaluate_batch", lambda context, points: batches.append(len(points)) or
                        real(context, points))
    batched = run_sweep(plan, tmp_path / "batched").frame  # serial: one chunk of 16 points, one batch
    assert batches == [16]
    single = run_sweep(plan, tmp_path / "single", chunk_size=1).frame  # one point per chunk: the scalar path
    assert default_chunk_size(10_000, 1, batched=True) == BATCH_CHUNK
    assert default_chunk_size(10_000, 2, batched=True) == BATCH_CHUNK
    assert default_chunk_size(100, 2, batched=True) == 12
    assert list(batched.columns) == list(single.columns) and len(batched) == 16
    assert (~batched["feasible"]).sum() == 8  # 0.6 m is beyond the arm's reach
    for column in batched.columns:
        a, b = batched[column], single[column]
        if a.dtype.kind == "f":
            np.testing.assert_allclose(a.to_numpy(), b.to_numpy(), rtol=RTOL, equal_nan=True, err_msg=column)
        else:
            assert a.tolist() == b.tolist(), column


def test_the_batched_steps_run_without_falling_back(base_si, monkeypatch):
    """A feasible point must not reach the scalar fallback of any batched step (a silent fallback keeps the results
    equal while the batched path does nothing). The bundled design fixes its spring wire
    (spring.design.wire_diameter), which the batched spring step once left to the scalar path for every point."""
    from inpipe_design.pipeline import batch, battery_batch

    def refuse(name, config, done):
        raise AssertionError(f"the batched {name} step fell back to the scalar path")

    def one_supply(self, pack, open_circuit_voltage):
        raise AssertionError(f"the supply of {pack.name} at {open_circuit_voltage} V was not computed for the batch")

    monkeypatch.setattr(battery_batch, "scalar_step", refuse)
    monkeypatch.setattr(batch, "_scalar", refuse)
    # Every candidate pack's supply, nominal and at the end of discharge, comes from the batch's lockstep fixed point
    monkeypatch.setattr(battery_batch._BatchLoad, "supply", one_supply)
    fixed_wire = _config(base_si)
    assert fixed_wire.spring.design.wire_diameter is not None
    free = copy.deepcopy(base_si)
    free["spring"]["design"]["wire_diameter"] = None
    configs = [fixed_wire, fixed_wire, _config(free)]
    for point in run_steps_batch(configs, ["motor"]):
        assert point.ok, (point.failed_step, point.error)
        assert list(point.results) == ["drag", "spring", "battery", "motor"]


def test_a_fixed_wire_outside_the_material_data_fails_with_the_scalar_message(base_si):
    """The batched fixed-wire sizing hands a wire the strength data does not cover (music wire: 0.10-6.5 mm, Shigley
    Table 10-4) to the scalar path, so the point fails with its words; the other points of the batch finish."""
    thick = copy.deepcopy(base_si)
    thick["spring"]["design"]["wire_diameter"] = 0.007
    configs = [_config(base_si), _config(thick)]
    good, bad = run_steps_batch(configs, ["spring"])
    assert good.ok
    _, error = _scalar_chain(configs[1], ["spring"])
    assert error is not None and error[0] == "spring"
    assert (bad.failed_step, type(bad.error), str(bad.error)) == ("spring", type(error[1]), str(error[1]))
    assert "spring.design.wire_diameter = 7 mm" in str(bad.error)
