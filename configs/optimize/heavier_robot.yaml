# A 3 kg variant of the paper robot fails the spring stiffness and rolling margins (K_required 68.8 kN/m > 60 kN/m),
# and a stiffer spring then fails the coil and pin stresses. Search the body anchor offset, free length, rate and
# the spring wire (a discrete choice: spring.design.wire_diameter) for the lowest peak spring force that passes
# every margin. Mixed problem: differential evolution (one batch per generation), then SLSQP on the continuous
# variables of the best wires. docs/optimize.md gives the result.
name: heavier-robot
description: A 3 kg paper robot that passes every margin, with the lowest peak spring force.
base: configs/paper.yaml
set: {robot.mass: "3 kg"}
variables:
  robot.arm.spring_anchor_body_offset: {low: "0 mm", high: "30 mm"}
  spring.free_length: {low: "95 mm", high: "125 mm"}
  spring.stiffness: {low: "2 kN/m", high: "60 kN/m"}
choices:
  spring.design.wire_diameter: ["3 mm", "4 mm", "5 mm", "6 mm"]
objective: {minimize: spring.peak_spring_force_N}
constraints:
  - all_margins
  # As in spring_anchor.yaml: a press for the tilted experiments' righting torque (checked by the verify run).
  - {output: spring.wheel_normal_force_N, min: "100 N"}
steps: [spring, motor, battery]
verify: design
method: auto
seed: 1
