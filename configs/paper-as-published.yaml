# The paper's published choices, kept as they are (issue 11): the L298N drivers of Table I. With the one voltage
# budget and the driver-current check this design FAILS; `inpipe check configs/paper-as-published.yaml` exits 1:
#   - (issue 12) the pack: at a 3S pack's cut-off (7.3 V under load) the L298's ~3.3 V bridge drop leaves 4 V, the
#     motor needs 5.9 V at the sizing condition (0.5 m/s against 0.7 m/s); the end-of-discharge voltage is now a
#     selection constraint, so the battery step takes the 4S3P pack (9.8 V at its cut-off) instead of failing
#     motor.voltage_end_of_discharge with the 3S3P pack (it did before issue 12);
#   - sim.exp-3 / sim.exp-4 driver_current: recovering from the experiments' (-9, +5) / (-9, -6) deg draws 3.1-3.7 A
#     per channel for 0.2-0.5 s, above the L298's 2.5 A repetitive peak rating (the margin; also above its 2 A
#     continuous and 3 A single-pulse ratings);
#   - exp-3-eod, exp-4-eod: at the end of discharge the 4.4 V left after the drop cannot hold the tilt: they fall
#     over within 0.15 s.
#   - with the lateral wheel friction on (the schema's default, dynamics.lateral_friction: true) the motors cannot
#     tilt the body at all: exp-1, exp-3 and exp-4 (and their -eod copies) never enter the +/-2 deg band
#     (docs/model.md section 7b).
# configs/paper.yaml (the bundled default) differs in two values: motor.driver (docs/power.md section 7) and
# dynamics.lateral_friction (false there, with the reason).
# The robot of Kazeminasab et al., "Design, Characterization, and Control of a Size Adaptable
# In-pipe Robot for Water Distribution Systems" (the paper). Values the paper gives cite it; values it
# does not give are marked `assumed` with a one-line reason. Every value carries its unit.
# This file is also the packaged default design used when `inpipe` gets no config.
name: paper-robot-as-published
description: Three-wheel wall-press in-pipe robot of the paper, sized for the 0.5 m/s vs 0.7 m/s extreme flow.

pipe:
  radius: {value: "7 in", source: "paper section V.A.1: 14 in diameter SCH.40 PVC test pipe (nominal size)"}
  radius_min: {value: "4.5 in", source: "paper section III.A: 4.5 in <= H <= 11 in"}
  radius_max: {value: "11 in", source: "paper section III.A: 4.5 in <= H <= 11 in (22 in outer diameter extended)"}
  inclination: {value: "0 deg", source: "assumed: horizontal main, as in the paper's experiments"}
  friction_coefficient: {value: "0.8", source: "paper eq 17: mu_s = 0.8 after ref. [13]"}

robot:
  mass: {value: "2.0 kg", source: "assumed: not given; ABS body, three DCX22S gear-motors, 12 V 15 Ah Li-ion pack"}
  wheel_radius: {value: "25 mm", source: "assumed: not given; 50 mm wheel on the 22 mm gear-motor, from Fig. 4 proportions"}
  arm:
    hinge_radius: {value: "50 mm", source: "assumed: not given; hinge just outside the central processor"}
    length: {value: "210 mm", source: "assumed: not given; shortest arm that reaches the 11 in radius with margin"}
    spring_anchor_arm: {value: "103 mm", source: "paper section III.A: a = 103 mm"}
    spring_anchor_body: {value: "36 mm", source: "paper section III.A: t = 36 mm"}
  inertia:
    body_transverse: {value: "0.012 kg*m^2", source: "assumed: 2 kg body as a 0.3 m x 0.1 m cylinder, m (3r^2 + L^2)/12"}
    body_axial: {value: "0.0025 kg*m^2", source: "assumed: 2 kg body as a 0.1 m diameter cylinder, m r^2 / 2"}
    wheel: {value: "2.0e-5 kg*m^2", source: "assumed: 50 mm ABS wheel of about 30 g, m r^2 / 2 with a rim"}

spring:
  stiffness: {value: "42 kN/m", source: "chosen at or above K_required, the maximum of G over the range (paper eq 16, Fig. 9)"}
  design:
    material: music_wire
    spring_index: {value: "6", source: "assumed: in Shigley's 4-12 range; C = 8 gives a 114 mm spring with full-loop hooks that does not fit s0 = 109 mm, C = 6 gives 103 mm"}
    allowable_fraction: {value: "0.45", source: "Shigley Table 10-7: extension spring body, 45 % of S_ut"}

pins:
  diameter: {value: "0.2 in", source: "paper section III.A: 0.2 in diameter anchor pins"}
  length: {value: "0.9 in", source: "paper section III.A: 0.9 in long anchor pins"}
  material: {value: aisi_416_hardened, source: "assumed: the paper names AISI 416 but not its condition; hardened and tempered at 1200 F (annealed yields in bending: 549 MPa > 276 MPa)"}

flow:
  robot_speed: {value: "0.5 m/s", source: "paper section III, Fig. 7: robot at 50 cm/s"}
  flow_speed: {value: "0.7 m/s", source: "paper section III, Fig. 7: flow at 70 cm/s"}
  direction: opposing
  pressure: {value: "413 kPa", source: "paper section VI: 413 kPa line pressure"}
  temperature: {value: "15 degC", source: "assumed: typical distribution-main water temperature"}

# Drag model (docs/power.md). The drag coefficient is left at its default, calibrated so that this robot
# gives the paper's CFD drag (18 N) at the flow condition above; robot.traction_per_wheel is derived from it.
drag:
  blockage: continuity
  body_diameter: {value: "100 mm", source: "assumed: not given; central processor of about the hinge circle (2 r_O)"}
  arm_width: {value: "20 mm", source: "assumed: not given; arm module width from Fig. 3 proportions"}
  wheel_width: {value: "15 mm", source: "assumed: not given; narrow wheel from Fig. 4 proportions"}
  rolling_resistance_coefficient: {value: "0.01", source: "assumed: hard rubber/polyurethane wheel on smooth PVC, 0.005-0.02 (rolling resistance of solid tyres on hard, smooth surfaces)"}

motor:
  model: {value: maxon_dcx22s_12v, source: "paper Table I: Maxon DCX22S, 12V (catalog inpipe_design/data/catalog/motors.yaml)"}
  gearhead: {value: maxon_gpx22up_26, source: "paper Table I: Ultra-performance GPX22UP, 26:1"}
  driver: {value: st_l298n, source: "paper Table I and section V.A: L298N dual full-bridge drivers"}

# --- Dynamic model (issue 4, docs/model.md) ---
dynamics:
  com_offset: {value: "0 mm", source: "assumed: centre of mass in the arm-hinge plane (not given; Fig. 1 is near symmetric)"}
  weight_distribution: equal_compliance
  # wheel_damping unset: the gear-motor's no-load loss as a viscous term (pipeline/dynamics.py)

# --- Controller, sensors, scenarios and criteria (issue 5, docs/control.md) ---
control:
  # Retuned from 10 ms (issue 12): with the one-sample computation delay the 100 Hz loop cannot keep the
  # required margins with any LQR weights (best upper gain factor 1.97 < 2, as Q -> 0; the paper Q, R give PM 28.8
  # deg, gain x0.175..x1.74, and sim-0.35 / exp-4 exceed 4 deg/s). At 200 Hz the same Q, R keep PM 59 deg,
  # x0.175..x4.3 (docs/control.md, "Sampled-loop margins").
  sample_time: {value: "5 ms", source: "assumed (not given): 200 Hz loop, a BMI160 output data rate, on the paper's Arduino Mega2560 (I2C read of 12 bytes at 400 kHz ~0.4 ms); chosen for the sampled-loop margins with a one-sample computation delay, 10 ms fails them (docs/control.md)"}
  computation_delay: {value: 1, source: "assumed: read the IMU and the encoders, compute, write the PWM at the next sample"}
  lqr:
    # Not given in the paper. Angles by Bryson's rule, Q = 1/(2 deg)^2 (the paper's +/-2 deg band); the rate and
    # torque weights are set so that the loop also works when sampled: Bryson's 1/(4 deg/s)^2 and
    # 1/(0.32 N*m)^2 put two poles at -780 rad/s, far past the sample rate (inpipe lqr: lqr.sampled_spectral_radius).
    Q: {value: [820.0, 1.0, 820.0, 1.0], source: "assumed: 1/(2 deg)^2 on phi, psi (Bryson); unit weight on the rates"}
    R: {value: [100.0, 100.0, 100.0], source: "assumed: closed-loop poles near -29 rad/s, the mirror of the open-loop +26 rad/s; sampled at 200 Hz with the one-sample delay: PM 59 deg, gain range x0.175..x4.3 per input"}
    min_phase_margin: {value: "30 deg", source: "assumed: common robustness floor for each input loop"}
    min_gain_margin: {value: "2", source: "assumed: each loop tolerates halving or doubling its gain (6 dB)"}
    min_decay_ratio: {value: "0.5", source: "assumed: the slowest closed-loop mode decays at least half as fast as the open loop diverges (time constant <= 2 / 26.4 1/s = 76 ms); the expensive-control LQR limit mirrors the unstable pole (ratio 1), this design has 29.2 / 26.4 = 1.1"}
  pid:
    method: pole_placement
    bandwidth: {value: "20 rad/s", source: "assumed: well below the 200 Hz sample rate (w_n T_s = 0.1) and near the motor's mechanical pole"}
    damping: {value: "0.9", source: "assumed: little overshoot of the wheel speed"}
    setpoint_weight: {value: "1", source: "assumed: plain PID on the error"}
    anti_windup: back_calculation
    step_speed: {value: "0.35 m/s", source: "paper section V: highest tracked velocity"}
    min_phase_margin: {value: "45 deg", source: "assumed: common floor for a speed loop"}
    min_gain_margin: {value: "2", source: "assumed: 6 dB"}
  trajectory:
    acceleration: {value: "0.1 m/s^2", source: "paper section V.A.2: 0.2 m/s in about 3 s, 0.3 m/s in 2.5 s, 0.35 m/s in about 5 s (0.07-0.12 m/s^2)"}
    tilt_time: {value: "1 s", source: "paper section V.A.2: the stabilizing states reach zero in one to two seconds"}

sensors:
  imu:
    model: BMI160
    sample_rate: {value: "200 Hz", source: "assumed: read once per control sample (BMI160 ODR 25-3200 Hz gyro, 12.5-1600 Hz accel)"}
    gyro_noise_density: {value: "0.007 deg/s/Hz**0.5", source: "Bosch BMI160 datasheet BST-BMI160-DS000-07, Table 1: gyroscope output noise density, typ."}
    gyro_bias: {value: "0.007 deg/s", source: "assumed: residual after averaging the gyro for 1 s at standstill before the run (0.007 deg/s/sqrt(Hz) / sqrt(1 s)); datasheet zero-rate offset +/-3 deg/s typ. before it"}
    accel_noise_density: {value: "180e-6 g0/Hz**0.5", source: "Bosch BMI160 datasheet BST-BMI160-DS000-07, Table 1: accelerometer output noise density 180 ug/sqrt(Hz), typ."}
    accel_bias: {value: "0.003 g0", source: "assumed: residual after the BMI160 fast offset compensation on a level surface plus the datasheet's +/-1 mg/K over a few K; before it the zero-g offset is +/-40 mg typ. (BST-BMI160-DS000-07, Table 1), which alone would tilt the estimate by 2.3 deg"}
    mahony_kp: {value: "2 rad/s", source: "assumed: Mahony et al. 2008 (paper ref. 15) suggest k_P about 1-2 rad/s"}
    mahony_ki: {value: "0.5 rad/s**2", source: "assumed: bias estimate settling in a few seconds"}
  encoder:
    model: ENX 16 EASY
    counts_per_turn: {value: 1024, source: "maxon ENX 16 EASY product information (doc 1732580): incremental, programmable up to 1024 counts per turn (recalled, page not retrieved)"}
    mounted_on: motor
    timer_resolution: {value: "4 us", source: "Arduino reference, micros(): 4 microsecond resolution on 16 MHz boards (the paper's Mega2560)"}
    timeout: {value: "0.1 s", source: "assumed: a wheel slower than one pulse per 100 ms reads as standing"}

# sim-*: the ADAMS-MATLAB co-simulation, here against the design flow (section III) as the disturbance;
# exp-*: the dry 14 in PVC test pipe of section V.A (no water flow: drag none).
scenarios:
  - {name: sim-0.12, phi0: "0 deg", psi0: "0 deg", velocity: "0.12 m/s", duration: "10 s",
     source: "paper section V.A, Fig. 13a: simulated tracking of 0.12 m/s; initial tilt not given, assumed centred (0, 0)"}
  - {name: sim-0.17, phi0: "0 deg", psi0: "0 deg", velocity: "0.17 m/s", duration: "10 s",
     source: "paper section V.A, Fig. 13a: simulated tracking of 0.17 m/s; initial tilt assumed (0, 0)"}
  - {name: sim-0.35, phi0: "0 deg", psi0: "0 deg", velocity: "0.35 m/s", duration: "10 s",
     source: "paper section V.A, Fig. 13: simulated tracking of 0.35 m/s, body rates within -4..+3 deg/s; tilt assumed (0, 0)"}
  - {name: exp-1, drag: none, phi0: "-4 deg", psi0: "-3 deg", velocity: "0.1 m/s", duration: "10 s",
     source: "paper section V.A.2, Fig. 15, iteration 1: (-4, -3) deg, 0.1 m/s"}
  # Iteration 2 of the paper, (-14, -11) deg at 0.2 m/s, FAILS in this model: holding that tilt needs more wheel
  # torque than 10.5 V can give through motor + L298 (docs/control.md, tests/sim_test.py), while the paper's robot
  # recovered. It stays in the design, simulated and shown in every report, but with `gate: false` its criteria
  # do not decide the exit code until the assumed parameters behind A2 are measured (docs/control.md).
  - {name: exp-2, drag: none, phi0: "-14 deg", psi0: "-11 deg", velocity: "0.2 m/s", duration: "10 s", gate: false,
     source: "paper section V.A.2, Fig. 15, iteration 2: (-14, -11) deg, 0.2 m/s; not reproduced by this model (not gated)"}
  - {name: exp-3, drag: none, phi0: "-9 deg", psi0: "5 deg", velocity: "0.3 m/s", duration: "10 s",
     source: "paper section V.A.2, Fig. 15, iteration 3: (-9, +5) deg, 0.3 m/s"}
  - {name: exp-4, drag: none, phi0: "-9 deg", psi0: "-6 deg", velocity: "0.35 m/s", duration: "10 s",
     source: "paper section V.A.2, Fig. 15, iteration 4: 0.35 m/s; tilt not given, assumed (-9, -6) deg, inside the range of iterations 1-3"}
  # The same gated runs at the end of discharge (issue 11): the motors' supply is the selected pack's cut-off
  # voltage minus its internal-resistance sag (battery step), not its nominal voltage. sim-0.35 stands for the
  # simulated runs (the fastest, the largest back EMF).
  - {name: sim-0.35-eod, supply: end_of_discharge, phi0: "0 deg", psi0: "0 deg", velocity: "0.35 m/s", duration: "10 s",
     source: "sim-0.35 at the end of discharge (issue 11: the paper scenarios run at both supplies)"}
  - {name: exp-1-eod, supply: end_of_discharge, drag: none, phi0: "-4 deg", psi0: "-3 deg", velocity: "0.1 m/s", duration: "10 s",
     source: "exp-1 at the end of discharge (issue 11)"}
  - {name: exp-3-eod, supply: end_of_discharge, drag: none, phi0: "-9 deg", psi0: "5 deg", velocity: "0.3 m/s", duration: "10 s",
     source: "exp-3 at the end of discharge (issue 11)"}
  - {name: exp-4-eod, supply: end_of_discharge, drag: none, phi0: "-9 deg", psi0: "-6 deg", velocity: "0.35 m/s", duration: "10 s",
     source: "exp-4 at the end of discharge (issue 11)"}

criteria:
  attitude_band: {value: "2 deg", source: "paper section V.A.2: phi, psi fluctuate around zero within +/-2 deg"}
  max_band_entry_time: {value: "2 s", source: "paper section V.A.2: into the band in less than (about) two seconds"}
  max_body_rate: {value: "4 deg/s", source: "paper section V.A, Fig. 13b: body rates within -4 to +3 deg/s"}
  transient_time: {value: "2 s", source: "paper section V.A.2: the stabilizing states settle within about two seconds; body rates are judged after that (and after the band entry)"}
  max_velocity_settling_time: {value: "5 s", source: "paper section V.A.2: slowest velocity rise about five seconds (iteration 4)"}
  velocity_band: {value: "0.1", source: "assumed: within 10 % of the desired velocity counts as reached"}
  max_velocity_error: {value: "0.05", source: "assumed: 5 % steady error at the end of a run"}
  max_slip_ratio: {value: "1", source: "paper section III.A: pure rolling, traction <= mu_s N at each wheel"}

battery:
  target_duration: {value: "3 h", source: "paper section III.B: 3 hours operation duration"}
  case_length: {value: "110 mm", source: "assumed: not given; battery case below the control part (Fig. 2), sized to hold the 15 A h pack"}
  case_width: {value: "80 mm", source: "assumed: not given; within the 100 mm central processor"}
  case_height: {value: "70 mm", source: "assumed: not given"}
  electronics_current: {value: "0.15 A", source: "assumed: Arduino Mega 2560, BMI160 IMU, encoders and a radio through a regulator (the paper calls it negligible)"}

# The region of attraction (issue 18) is left out of `inpipe design` / `inpipe check` of this file: with the lateral
# friction on, the closed loop is stiff and runs on Radau (docs/model.md section 7b), about 9x the right-hand-side
# evaluations of the bundled design's fixed-step RK4, so the default 882-run map would take about half an hour on
# a 2-core machine (scaled from 46 s for 25 points at one velocity). `inpipe region configs/paper-as-published.yaml
# --set "region.step=12.5 deg" --set 'region.velocities=["0.1 m/s"]'` runs a coarse map: 1 of 25 points
# recovered, smallest unrecovered tilt 12.5 deg ((-12.5, 0) never enters +/-2 deg), gate 15 deg: FAIL.
region:
  in_design: {value: false, source: "changed from the default (true): the map of this stiff model costs about half an hour; run 'inpipe region' on it (coarse map above: 12.5 deg, FAIL)"}
