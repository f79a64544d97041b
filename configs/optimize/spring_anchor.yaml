# Minimize the peak spring force of the paper robot (configs/paper.yaml) over the body anchor's radial offset,
# the free length and the rate of the arm springs, every margin of the spring, motor and battery steps >= 1
# and a wheel press the simulated experiments need (below).
# Continuous variables only: SLSQP from the paper design, gradients by forward differences in one batch.
# docs/optimize.md gives the result.
name: spring-anchor
description: Lowest peak spring force of the paper robot that passes every spring, motor and battery margin.
base: configs/paper.yaml
variables:
  robot.arm.spring_anchor_body_offset: {low: "0 mm", high: "30 mm"}
  spring.free_length: {low: "95 mm", high: "125 mm"}
  spring.stiffness: {low: "2 kN/m", high: "60 kN/m"}
objective: {minimize: spring.peak_spring_force_N}
constraints:
  - all_margins
  # The static rolling margin alone leaves no press for the tilted experiments' righting torque: the softest
  # spring that rolls statically slips in exp-3 / exp-4 of the verify run (slip ratio 1.30 at a 46 N press).
  # Ask for a press of at least 80 N at the sizing radius (the paper design has 167 N); the verify run checks it.
  - {output: spring.wheel_normal_force_N, min: "80 N"}
steps: [spring, motor, battery]
verify: design
method: auto
seed: 1
