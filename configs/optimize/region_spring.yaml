# Issue 18: the region gate (criteria.min_recoverable_tilt 15 deg) passes with both controller options on
# (sensors.encoder.speed_method: mt, control.trajectory.tilt_feedforward: nonlinear) only from spring.stiffness
# 60 kN/m up (52 kN/m: 14.58 deg), and the bundled spring geometry at 60 kN/m fails the coil, hook and pin stresses
# (shear 0.949, hook bending 0.837, hook torsion 0.845, pin bending 0.746). With the anchors and the free length
# kept, no wire, index, material or pin passes (best min ratio 0.96: hook bending against the free length, a
# lower spring index needs more coils than s0 holds). Free anchors (a, t) and a longer free length do: this spec.
# The press at the largest pipe is kept at least the 60 kN/m bundled geometry's (249.9 N). The anchors change the
# dynamics, so the optimum's region must be measured again (docs/control.md, "What bounds the region").
name: region-spring
description: A 60 kN/m spring, hooks and pins that pass every spring, motor and battery margin.
base: configs/paper.yaml
set: {spring.stiffness: "60 kN/m"}
variables:
  robot.arm.spring_anchor_body: {low: "30 mm", high: "60 mm"}
  robot.arm.spring_anchor_arm: {low: "90 mm", high: "125 mm"}
  spring.free_length: {low: "95 mm", high: "150 mm"}
  robot.arm.spring_anchor_body_offset: {low: "0 mm", high: "30 mm"}
  pins.diameter: {low: "4 mm", high: "8 mm"}
  spring.design.spring_index: {low: "4", high: "12"}
choices:
  spring.design.wire_diameter: ["5 mm", "5.5 mm", "6 mm", "6.5 mm"]
  spring.design.material: [music_wire, stainless_302]
objective: {maximize: min_margin_ratio}
constraints:
  - all_margins
  - {output: spring.wheel_normal_force_N, min: "249.9 N"}
steps: [spring, motor, battery]
verify: none
method: auto
seed: 1
max_evaluations: 3000
