"""Sweep specs: grid ranges at the ends of the float range, repeated axis values and plot outputs that would draw
nothing are answered at load, before any point runs."""

from __future__ import annotations

import math
import textwrap

import pytest
from hypothesis import given, settings
from hypothesis import strategies as st

from inpipe_design.errors import ConfigError
from inpipe_design.sweep.spec import load_sweep_spec


def _plan(tmp_path, text: str):
    path = tmp_path / "spec.yaml"
    path.write_text(textwrap.dedent(text), encoding="utf-8")
    return load_sweep_spec(path)


_big = st.floats(-1.7e308, 1.7e308, allow_nan=False, allow_infinity=False)


@settings(max_examples=40, deadline=None)
@given(start=_big, stop=_big, num=st.integers(2, 7))
def test_a_range_records_finite_evenly_spaced_values_with_both_ends(tmp_path_factory, start, stop, num):
    from inpipe_design.sweep.spec import _spaced

    values = _spaced(start, stop, num)
    assert len(values) == num and values[0] == start and values[-1] == stop
    assert all(math.isfinite(v) for v in values)
    low, high = min(start, stop), max(start, stop)
    assert all(low <= v <= high for v in values)


def test_a_range_from_1e308_to_minus_1e308_is_finite(tmp_path):
    plan = _plan(tmp_path, """
        steps: [spring]
        grid:
          pipe.inclination: {range: {start: "1e308 rad", stop: "-1e308 rad", num: 3}}
        max_points: 10
        """)
    assert plan.grid[0].values == (1e308, 0.0, -1e308)


def test_a_value_twice_on_an_axis_is_bad_input(tmp_path):
    with pytest.raises(ConfigError, match=r"grid\.robot\.mass\.values: the value 2 kg comes twice \(items 0 and 2\)"):
        _plan(tmp_path, """
            steps: [spring]
            grid:
              robot.mass: {values: ["2 kg", "2.5 kg", "2000 g"]}
            """)
    with pytest.raises(ConfigError, match=r"grid\.robot\.mass\.range: the value 2 kg comes twice"):
        _plan(tmp_path, """
            steps: [spring]
            grid:
              robot.mass: {range: {start: "2 kg", stop: "2 kg", num: 3}}
            """)


@pytest.mark.parametrize(("extra", "words"), [
    ("plot_outputs: [battery.duration_h]", "the step 'battery' is not evaluated by this sweep"),
    ("plot_outputs: [spring]", "expected <step>.<summary key>"),
    ("record: {outputs: [spring.stiffness_required_N_per_m]}\nplot_outputs: [spring.peak_spring_force_N]",
     "not recorded"),
])
def test_a_plot_output_that_could_draw_nothing_is_bad_input(tmp_path, extra, words):
    with pytest.raises(ConfigError, match=words):
        _plan(tmp_path, "steps: [spring]\ngrid:\n  robot.mass: {values: [\"2 kg\", \"2.5 kg\"]}\n" + extra + "\n")
