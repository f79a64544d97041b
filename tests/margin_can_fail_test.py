"""Every gated margin can fail (issue 12 item 2): one design change per margin that makes exactly it fail.

The margin names come from the bundled design (configs/paper.yaml), normalised: ``sim.<scenario>.<criterion>`` ->
``sim.*.<criterion>``, ``lqr.input<i>.<x>`` -> ``lqr.input*.<x>`` (the three wheel loops are symmetric, one change
fails all three). ``test_every_gated_margin_has_a_case`` fails when the design gains a margin without a case here,
so a new margin needs a new entry of :data:`CASES` (one line).

A case lists ``--set`` overrides and the exact set of normalised margins that then fail; every other margin of the
steps that ran must pass. A set of more than one name is a coupling of the physics (or of a shared limit key), and
the case says why. Non-simulation cases run every step but the simulation; simulation cases run the chain (without
the region map) with one short scenario (:data:`SCENARIO`) instead of the design's; the region case runs the map
alone. The step cache (``cache=True``: INPIPE_CACHE_DIR)
shares the unchanged upstream steps between cases. docs/control.md, "Every gated margin and what makes it
fail", is the same table in words.

Expected failures come from hand reasoning on the design (values in docs/control.md), not from the code's output:
e.g. a 50 kN/m spring is below the 52.7 kN/m the radius range needs with the bundled s0 = 115 mm (eq 16, by hand in
tests/spring_test.py), a 1.5 mm pin carries the 1.41 kN spring force at 400 MPa in double shear (> 0.577 x 585 MPa),
the TB6612FNG is rated 2 A repetitive peak per channel while recovering from exp-4's tilt draws more than 3 A.
Issue 18 changed the bundled spring (60 kN/m, s0 115 mm, fixed 6.5 mm wire, index 5.6), pins (1/4 in) and encoder
speed (M/T); the cases below were re-derived for it (hand values in their comments).
"""

from __future__ import annotations

import re
from dataclasses import dataclass
from pathlib import Path

import pytest

from inpipe_design.api import run_design
from inpipe_design.pipeline.design import STEP_ORDER

PAPER_YAML = Path(__file__).resolve().parents[1] / "configs" / "paper.yaml"
NON_SIM_STEPS = ("drag", "spring", "battery", "motor", "pid", "dynamics", "lqr")
#: The simulation cases run the chain without the region map: their criteria overrides (a 0.5 deg/s body rate, a
#: 0.3 s band entry) would fail the map's points too, and the map's own case below runs it alone.
SIM_STEPS = tuple(STEP_ORDER)

#: The one scenario of the simulation cases: exp-1's tilt (-4, -3) deg at 0.1 m/s, dry pipe, 3 s instead of 10 s
#: (band entry 0.5 s, velocity settled at 1.4 s, body rates judged after the 2 s transient).
SCENARIO = ('scenarios=[{name: case, drag: none, phi0: "-4 deg", psi0: "-3 deg", velocity: "0.1 m/s", '
            'duration: "3 s"}]')


@dataclass(frozen=True)
class Case:
    """Overrides that make ``fails`` (normalised names) fail and every other margin pass."""

    fails: frozenset[str]
    overrides: tuple[str, ...]
    why: str = ""           # required when more than one margin fails: the coupling
    sim: bool = False       # run the simulation with :data:`SCENARIO`
    steps: tuple[str, ...] | None = None  # run only these steps (and what they need): a design the later steps refuse


def case(fails: str | tuple[str, ...], *overrides: str, why: str = "", sim: bool = False,
         scenario: str = SCENARIO, steps: tuple[str, ...] | None = None) -> Case:
    names = frozenset((fails,) if isinstance(fails, str) else fails)
    return Case(names, tuple(overrides) + ((scenario,) if sim else ()), why, sim, steps)


_WIRE = ("the wire is fixed (spring.design.wire_diameter = 6.5 mm): body, hook-bending and hook-torsion stresses are "
         "the same force on the same wire with index factors that all grow with C, and so do the full-loop hooks, "
         "2 (C - 1) d: at C = 9 the free length 2 (C - 1) d + (N_b + 1) d is 117.5 mm > s0 = 115 mm")
_VOLTAGE = ("with the motors fed from the pack, battery.voltage (V_eod >= v_m + V_drop) and "
            "motor.voltage_end_of_discharge (v_m <= V_eod - V_drop) are one inequality")

CASES: dict[str, Case] = {
    # --- spring (eq 6, 16; Shigley ch. 10; pins) ---
    # 50 kN/m, not lower: with the fixed wire N_a = G d / (8 C^3 K) grows as K falls, and by hand (G 80.0 GPa,
    # E 193 GPa, Shigley Table 10-5) the free length 2 (C - 1) d + (N_a - G/E + 1) d is 111.7 mm at 50 kN/m
    # (fits s0 = 115 mm) but 143.8 mm at 30 kN/m
    "spring_too_soft": case(("spring.rolling_margin", "spring.stiffness"), "spring.stiffness=50 kN/m",
                            why="with K set, K >= K_required and min rolling margin >= 1 are the same condition "
                                "(K_required is the K at which the minimum rolling margin is 1)"),
    # a smaller index on the fixed wire: N_a = 6.17 (5.6 / 4.5)^3 = 11.89 coils, L0 = 2 x 3.5 x 6.5 mm + (11.89 -
    # 0.41 + 1) x 6.5 mm = 126.6 mm > 115 mm, while the stresses fall with C
    "spring_free_length": case("spring.design.free_length", "spring.design.spring_index=4.5"),
    # the fixed wire's body stress ratio 1.25 at 45 % of S_ut is 1.25 x 0.25 / 0.45 = 0.69 at 25 %; the hook
    # allowables (Table 10-7 end fractions) and the length do not change
    "spring_shear": case("spring.design.shear_stress", "spring.design.allowable_fraction=0.25"),
    "spring_hooks": case(("spring.design.shear_stress", "spring.design.hook_bending_stress",
                          "spring.design.hook_torsion_stress", "spring.design.free_length"),
                         "spring.design.spring_index=9", why=_WIRE),
    "spring_body_coils": case(("spring.design.shear_stress", "spring.design.hook_bending_stress",
                               "spring.design.hook_torsion_stress", "spring.design.body_coils",
                               "spring.design.free_length"), "spring.design.spring_index=11",
                              why="N_a = G d / (8 C^3 K) falls below one coil only at a large index C, where "
                                  + _WIRE),
    "pin_shear": case("spring.pins.shear_stress", "pins.diameter=1.5 mm", "pins.length=0.5 mm"),
    # sigma = 32 (F L / 4) / (pi d^3) with F = 1412 N, d = 1/4 in: 713 MPa at L = 2 in > 585 MPa (1.82 at 0.9 in)
    "pin_bending": case("spring.pins.bending_stress", "pins.length=2 in"),
    # --- battery (Fig. 10; the constraints are checked at the end of discharge) ---
    "battery_duration": case("battery.duration", "battery.target_duration=100 h"),
    "battery_voltage": case(("battery.voltage", "motor.voltage_end_of_discharge"),
                            "motor.driver=st_l298n", "battery.model=ncr18650b_3s3p", "battery.target_duration=2 h",
                            why=_VOLTAGE),
    "battery_current": case("battery.current", "battery.model=ncr18650b_3s1p", "battery.electronics_current=5 A",
                            "battery.target_duration=0.25 h"),
    # --- motor (eq 4 at the sizing condition) ---
    "motor_torque": case(("motor.torque", "spring.rolling_margin", "spring.stiffness"), "flow.drag_force=36 N",
                         "pipe.friction_coefficient=2", "battery.target_duration=1 h",
                         why="with s0 = 115 mm the spring is nearly slack in the 11 in pipe (1.65 mm), so a traction "
                             "that overloads the motor overloads the spring there too: by hand G(11 in) = [(f_s / mu "
                             "+ m g) l cos(beta) + f_s (H - r_O)] / (d (s - s0)) = 18.5 kN/m + 4.97 kN/m per N of f_s "
                             "at mu = 2 (the schema's highest), within 60 kN/m only up to f_s = 8.4 N, while the "
                             "motor's 14.9 mN m x 26 x 0.8 / 25 mm = 12.4 N per wheel, less the rolling resistance "
                             "(0.01 x about 146 N), is a traction of about 10.9 N"),
    "motor_gearhead_torque": case(("motor.torque", "motor.gearhead_torque", "spring.rolling_margin",
                                   "spring.stiffness", "motor.voltage_end_of_discharge", "battery.voltage"),
                                  "flow.drag_force=100 N", "pipe.friction_coefficient=2",
                                  "battery.target_duration=0.5 h",
                                  why="with these catalog parts the motor limits the wheel torque first (14.9 mN m x "
                                      "26 x 0.8 = 0.31 N m < the gearhead's 0.7 N m), and a traction of 28 N per "
                                      "wheel needs more press than the 60 kN/m spring gives even at mu = 2; the "
                                      "armature's R i at that torque lifts the voltage the motor needs above the "
                                      "end-of-discharge supply (" + _VOLTAGE + ")"),
    "motor_speed": case(("motor.speed", "motor.voltage_end_of_discharge", "battery.voltage"),
                        "flow.robot_speed=1.05 m/s", "flow.flow_speed=0.15 m/s", "battery.target_duration=1 h",
                        why="the 12 V winding's back EMF at the gearhead's 10000 rpm input limit (k_t w = 10 V) "
                            "exceeds every pack's end-of-discharge voltage; " + _VOLTAGE),
    "motor_voltage": case(("motor.voltage", "motor.voltage_end_of_discharge", "battery.voltage"),
                          "battery.model=ncr18650b_3s3p", "flow.robot_speed=1.0 m/s", "flow.flow_speed=0.2 m/s",
                          "battery.target_duration=1 h",
                          why="the end-of-discharge supply is below the nominal one, so a voltage short at nominal "
                              "is short at the end of discharge too; " + _VOLTAGE),
    # 23.5 N (f_s 7.83 N + rolling resistance per wheel) at mu = 2: by hand the spring needs G(11 in) = 18.5 kN/m
    # + 4.97 kN/m x 8.08 N = 58.7 kN/m (< 60), the motor about 1.215 A (> the TB6612FNG's 1.2 A continuous): 0.5 N
    # more drag than the 1.19 A of 23 N is 0.167 N per wheel, 0.167 N x 25 mm / (26 x 0.8) / 9.5 mN m/A = 0.021 A
    "motor_current": case("motor.current", "motor.driver=toshiba_tb6612fng", "flow.drag_force=23.5 N",
                          "pipe.friction_coefficient=2", "battery.target_duration=2 h"),
    "motor_driver_supply": case("motor.driver_supply", "motor.supply_voltage=30 V"),
    # --- wheel-speed PID (sampled loop, computation delay) ---
    "pid_phase_margin": case("pid.phase_margin", "control.pid.min_phase_margin=60 deg"),
    "pid_gain_margin_upper": case("pid.gain_margin_upper", "control.computation_delay=2"),
    # --- LQR (sampled loop) ---
    "lqr_decay_rate": case("lqr.stability_decay_rate", "control.lqr.Q=[0.1, 30, 0.1, 30]"),
    "lqr_spectral_radius": case(("lqr.sampled_spectral_radius", "lqr.input*.phase_margin",
                                 "lqr.input*.gain_margin_upper", "lqr.input*.gain_margin_lower",
                                 "pid.phase_margin", "pid.gain_margin_upper"),
                                "control.sample_time=20 ms", "sensors.imu.sample_rate=50 Hz",
                                why="an unstable sampled loop has no stable gain range at all (x1 .. x1, PM 0) on "
                                    "any input, and the same 20 ms also costs the PID loop its margins"),
    "lqr_phase_margin": case("lqr.input*.phase_margin", "control.lqr.min_phase_margin=65 deg"),
    "lqr_gain_margin_upper": case("lqr.input*.gain_margin_upper", "control.lqr.min_gain_margin=5"),
    "lqr_gain_margin_lower": case(("lqr.input*.gain_margin_upper", "lqr.input*.gain_margin_lower"),
                                  "control.lqr.min_gain_margin=8",
                                  why="one key sets both limits (x g and x 1/g); the loop's range x0.133 .. x4.86 "
                                      "(60 kN/m spring, issue 18; x0.175 .. x4.31 before) puts 1/g above 0.133 only "
                                      "for g > 7.5 > 4.86"),
    # --- closed-loop simulation (one scenario) ---
    "sim_band_entry_time": case("sim.*.band_entry_time", "criteria.max_band_entry_time=0.3 s", sim=True),
    "sim_body_rate": case("sim.*.body_rate", "criteria.max_body_rate=0.5 deg/s", sim=True),
    "sim_slip_ratio": case("sim.*.slip_ratio", "criteria.max_slip_ratio=0.1", sim=True),
    "sim_velocity_settling_time": case("sim.*.velocity_settling_time", "criteria.max_velocity_settling_time=1 s",
                                       sim=True),
    # with eq 25 (last_period): at 0.1 m/s a pulse every 59.0 us = 14.75 ticks reads as 14 ticks (a quarter of the
    # samples, 0.10536 m/s) or 15 (0.09833 m/s), a mean of 0.10009 m/s: the loop holds the reading, the true speed
    # is 9e-4 low, above 1e-4. The bundled M/T reading errs by less than 8.2e-4 per sample and averages out.
    "sim_velocity_error": case("sim.*.velocity_error", "criteria.max_velocity_error=0.0001",
                               "sensors.encoder.speed_method=last_period", sim=True),
    # the hinge on the axis: every dtheta_i/dphi = r_O sin(gamma_i) / R_w vanishes, B2 = 0 (docs/model.md); no LQR
    # exists for an uncontrollable pair, so the case stops at the dynamics step. The 300 mm arm (260 mm before issue
    # 18) keeps the spring extended in the 11 in pipe (beta 58.0 deg, s - s0 = 10.8 mm): by hand K_required is 47.1
    # kN/m at 4.5 in (1075 N over 22.8 mm) < 60 kN/m, and the peak force 1367 N is below the sized 1412 N
    "dynamics_uncontrollable": case("dynamics.controllability_rank", "robot.arm.hinge_radius=0 mm",
                                    "robot.arm.length=300 mm", steps=("dynamics",)),
    "sim_tilt_tracking_error": case("sim.*.tilt_tracking_error", "criteria.max_tilt_tracking_error=0.1 deg",
                                    sim=True),
    # exp-4's tilt (-9, -6) deg: the recovery's first swing draws well above the TB6612FNG's 2 A repetitive peak
    # (the L298N design draws 3.1-3.7 A there, configs/paper-as-published.yaml), while over 5 s the RMS stays
    # below its 1.2 A continuous rating (the swing lasts about 0.3 s)
    "sim_driver_current": case("sim.*.driver_current", "motor.driver=toshiba_tb6612fng",
                               scenario=('scenarios=[{name: case, drag: none, phi0: "-9 deg", psi0: "-6 deg", '
                                         'velocity: "0.1 m/s", duration: "5 s"}]'), sim=True),
    # a vertical climb at 0.2 m/s against a flow that steps to 0.9 m/s at 0.5 s: a steady load with no transient.
    # By hand per motor: the weight m g R_w / (3 n eta k_t) = 19.6 N x 0.025 m / (3 x 26 x 0.8 x 9.5 mN*m/A) = 0.83 A,
    # the drag c v_rel^2 with c = 18 N / (1.2 m/s)^2 (the sizing point) at 1.1 m/s, 15.1 N / 3 x R_w / (n eta k_t)
    # = 0.64 A, so about 1.5 A after the step: the RMS over the 4 s is above the 1.2 A continuous rating, while the
    # peak stays below the 2 A repetitive peak
    "sim_driver_current_rms": case("sim.*.driver_current_rms", "motor.driver=toshiba_tb6612fng",
                                   scenario=('scenarios=[{name: case, phi0: "0 deg", psi0: "0 deg", '
                                             'velocity: "0.2 m/s", duration: "4 s", inclination: "90 deg", '
                                             'disturbance: {kind: flow_step, speed: "0.9 m/s", start: "0.5 s"}}]'),
                                   sim=True),
    # --- region of attraction (issue 18) ---
    # the bundled design's map (docs/control.md): the nearest unrecovered grid point is at 19.53 deg; asking the
    # design to recover from 20 deg fails the gate and nothing else (the map runs alone: steps=("region",))
    "region_min_unrecovered_tilt": case("region.min_unrecovered_tilt", "criteria.min_recoverable_tilt=20 deg",
                                        steps=("region",)),
}

#: Gated margins for which no design change that fails them is known; each is an xfail with the reason, so the gap
#: shows in every test run (and disappears when a case is found or the check becomes information).
NO_CASE_KNOWN: dict[str, str] = {}


@pytest.fixture(autouse=True)
def _shared(shared_cache):
    """The cases share the session's step cache (the unperturbed steps are computed once)."""


def normalised(name: str) -> str:
    """``sim.exp-1.body_rate`` -> ``sim.*.body_rate``; ``lqr.input2.phase_margin`` -> ``lqr.input*.phase_margin``."""
    if name.startswith("sim."):
        return "sim.*." + name.rsplit(".", 1)[1]
    return re.sub(r"^lqr\.input\d+\.", "lqr.input*.", name)


def _failing(overrides: tuple[str, ...], steps) -> tuple[set[str], set[str]]:
    # cache=True: the step cache of INPIPE_CACHE_DIR, shared by the cases (and with the symbolic derivation)
    result = run_design(PAPER_YAML, steps=steps, cache=True, figures=False, overrides=list(overrides))
    names = {normalised(m.name) for m in result.run.margins}
    return {normalised(m.name) for m in result.run.margins if not m.passed}, names


@pytest.mark.slow
def test_every_gated_margin_has_a_case(paper_design_run):
    """Every margin of the bundled design's whole chain (the session's run, region map included) has a case."""
    document = paper_design_run.document
    names = {normalised(m["name"]) for m in document["margins"]}
    covered = set().union(*(c.fails for c in CASES.values())) | set(NO_CASE_KNOWN)
    assert names - covered == set(), "gated margins without a case in tests/margin_can_fail_test.py"
    assert covered - names == set(), "cases for margins the design no longer has"
    assert document["passed"]  # the cases perturb a passing design


def test_coupled_cases_say_why():
    assert [key for key, c in CASES.items() if len(c.fails) > 1 and not c.why] == []


@pytest.mark.parametrize("key", [pytest.param(key, marks=pytest.mark.slow) if CASES[key].steps == ("region",) else key
                                 for key in CASES])
def test_the_case_fails_exactly_its_margins(key):
    c = CASES[key]
    failing, names = _failing(c.overrides, c.steps or (SIM_STEPS if c.sim else NON_SIM_STEPS))
    assert c.fails <= names, f"{key}: margins not produced: {c.fails - names}"
    assert failing == c.fails, f"{key}: failed {sorted(failing)}, expected {sorted(c.fails)}"


@pytest.mark.parametrize("name", list(NO_CASE_KNOWN))
def test_margins_without_a_known_case(name):
    pytest.xfail(f"{name}: no design change known that fails it: {NO_CASE_KNOWN[name]}")
