# Issue 18: the region gate (criteria.min_recoverable_tilt 15 deg) passes with both controller options on
# (sensors.encoder.speed_method: mt, control.trajectory.tilt_feedforward: nonlinear) and the bundled free length
# only from spring.stiffness 60 kN/m up (56 kN/m: 14.58 deg), and the bundled spring at 60 kN/m fails the coil,
# hook and pin stresses (shear 0.949, hook bending 0.837, hook torsion 0.845, pin bending 0.746). With the free
# length kept, no wire, index, material or pin passes (best smallest ratio 0.96: hook bending against the free
# length). A longer free length (less preload) does: the peak force falls, and the static hold at the gate's
# critical tilts improves too (the spring tension, not the stiffness, is what the hold torque works against).
# The optimum's region must be measured again (docs/control.md, "The two options on the default map").
name: region-spring
description: A 60 kN/m spring, hooks and pins with the bundled anchors that pass every spring, motor and battery margin.
base: configs/paper.yaml
set: {spring.stiffness: "60 kN/m"}
variables:
  spring.free_length: {low: "109.1 mm", high: "135 mm"}
  pins.diameter: {low: "4 mm", high: "8 mm"}
  spring.design.spring_index: {low: "4", high: "12"}
choices:
  spring.design.wire_diameter: ["5 mm", "5.5 mm", "6 mm", "6.5 mm"]
  spring.design.material: [music_wire, stainless_302]
objective: {maximize: min_margin_ratio}
constraints: all_margins
steps: [spring, motor, battery]
verify: none
method: auto
seed: 1
max_evaluations: 3000
