# The most robust paper robot: maximize the smallest margin ratio of the spring, motor and battery steps over
# the spring's rate, free length and index and the anchor pin diameter (every margin still >= 1).
# min_margin_ratio is the minimum of several ratios, so not smooth where two cross: differential evolution.
# docs/optimize.md gives the result.
name: robust-margin
description: The paper robot with the largest smallest margin ratio of its spring, motor and battery steps.
base: configs/paper.yaml
variables:
  spring.stiffness: {low: "30 kN/m", high: "60 kN/m"}
  spring.free_length: {low: "100 mm", high: "120 mm"}
  spring.design.spring_index: {low: "5", high: "9"}
  pins.diameter: {low: "0.15 in", high: "0.3 in"}
objective: {maximize: min_margin_ratio}
constraints: all_margins
steps: [spring, motor, battery]
verify: design
method: differential_evolution
seed: 1
max_evaluations: 3000
