"""The batched voltage budget equals the scalar one pair by pair: every iteration, the verdict, the final point.

``calc.battery.loaded_supplies`` iterates the fixed points V_k = V_oc - R_int I(V_{k-1}) of M (pack, load) pairs in
lockstep; the independent reference is :func:`calc.battery.loaded_supply` run on each pair alone. The draws cover the
three endings: converged (a light load), collapsed (a bridge power above (V_oc - R_int I_c)^2 / (4 R_int)), out of
iterations (a small ``max_iterations``), and a pack with no open-circuit voltage.
"""

from __future__ import annotations

import math

from hypothesis import given, settings
from hypothesis import strategies as st

from inpipe_design.calc.battery import loaded_supplies, loaded_supply

_PAIR = st.tuples(
    st.sampled_from([12.6, 11.1, 9.0, 7.4, 0.0, -1.0]),  # V_oc [V]: nominal, cut-off, none
    st.floats(0.0, 2.0),  # R_int [ohm]
    st.floats(0.5, 12.0),  # v_m + V_drop [V]
    st.floats(0.0, 8.0),  # armature current i [A]
    st.floats(0.0, 0.2),  # drivers [A]
    st.floats(0.0, 0.5),  # electronics [A]
)


@settings(max_examples=60, deadline=None)
@given(pairs=st.lists(_PAIR, min_size=1, max_size=30), max_iterations=st.sampled_from([1, 3, 100]))
def test_the_lockstep_fixed_points_equal_the_scalar_ones(pairs, max_iterations):
    columns = list(zip(*pairs, strict=True))
    batched = loaded_supplies(columns[0], columns[1], number_of_motors=3, bridge_input_voltage=columns[2],
                              motor_current=columns[3], drivers_current=columns[4], electronics_current=columns[5],
                              max_iterations=max_iterations)
    assert len(batched) == len(pairs)
    for (v_oc, r, v_bridge, i_motor, i_drivers, i_el), got in zip(pairs, batched, strict=True):
        expected = loaded_supply(v_oc, r, number_of_motors=3, bridge_input_voltage=v_bridge, motor_current=i_motor,
                                 drivers_current=i_drivers, electronics_current=i_el, max_iterations=max_iterations)
        assert got == expected
        assert all(type(x) is float for x in (got.voltage, got.current, *(v for step in got.iterations for v in step)))


def test_the_three_endings_are_drawn():
    light, heavy, slow = loaded_supplies([12.6, 12.6, 12.6], [0.0, 2.0, 0.9], number_of_motors=3,
                                         bridge_input_voltage=[6.0, 12.0, 6.0], motor_current=[0.3, 8.0, 1.0],
                                         drivers_current=0.0, electronics_current=0.1, max_iterations=3)
    assert light.converged and not heavy.converged and not slow.converged
    assert heavy.voltage == 0.0 and math.isinf(heavy.current)  # 3 x 12 V x 8 A = 288 W > 12.6^2 / 8 = 19.8 W
    assert len(slow.iterations) == 3 and slow.voltage > 0
