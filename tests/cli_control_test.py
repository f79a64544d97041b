"""CLI contracts of the control commands: JSON keys, exit codes, one-line errors."""

from __future__ import annotations

import json
import math

import pytest


def test_pid_json_keys_and_exit_code(cli, paper_path):
    result = cli("pid", paper_path, "--json")
    assert result.exit_code == 0, result.output
    doc = json.loads(result.stdout)
    for key in ("gains", "rise_time_s", "overshoot_pct", "settling_time_s", "phase_margin_deg", "gain_margin",
                "margins", "steps", "closed_loop_poles"):
        assert key in doc
    assert {"kp_V_s_per_rad", "ki_V_per_rad", "kd_V_s2_per_rad", "sample_time_s"} <= set(doc["gains"])
    assert doc["passed"] is True
    # Dominant poles placed at the configured bandwidth and damping (20 rad/s, 0.9 in configs/paper.yaml).
    dominant = [complex(re, im) for re, im in doc["closed_loop_poles"] if im != 0]
    assert abs(dominant[0]) == pytest.approx(20.0, rel=1e-9)
    assert -dominant[0].real / abs(dominant[0]) == pytest.approx(0.9, rel=1e-9)


def test_pid_too_fast_bandwidth_is_bad_input(cli, paper_path):
    result = cli("pid", paper_path, "--set", "control.pid.bandwidth=500 rad/s")
    assert result.exit_code == 2
    assert "control.pid.bandwidth" in result.stderr and "Traceback" not in result.stderr


def test_pid_near_zero_bandwidth_is_bad_input_not_a_hang(cli, paper_path):
    # 10 / (zeta wn) = 1.1e10 s of step response at 10 ms would never finish.
    result = cli("pid", paper_path, "--set", "control.pid.bandwidth=1e-9 rad/s")
    assert result.exit_code == 2
    assert "control.pid.bandwidth" in result.stderr and "too low" in result.stderr


def test_pid_unmet_phase_margin_exits_1(cli, paper_path):
    result = cli("pid", paper_path, "--set", "control.pid.min_phase_margin=89 deg")
    assert result.exit_code == 1
    assert "pid.phase_margin" in result.stderr


def test_pid_bad_unit_names_key(cli, paper_path):
    result = cli("pid", paper_path, "--set", "control.sample_time=10 m")
    assert result.exit_code == 2
    assert "control.sample_time" in result.stderr


def test_pid_writes_figure_and_table(cli, paper_path, tmp_path):
    result = cli("pid", paper_path, "--out", tmp_path / "out")
    assert result.exit_code == 0
    assert (tmp_path / "out" / "pid_step.png").is_file()
    assert (tmp_path / "out" / "pid_step.csv").is_file()
    assert not math.isnan(json.loads((tmp_path / "out" / "pid.json").read_text())["rise_time_s"])


def test_lqr_json_keys(cli, paper_path):
    result = cli("lqr", paper_path, "--json")
    assert result.exit_code == 0, result.output
    doc = json.loads(result.stdout)
    for key in ("K", "P", "Q", "R", "closed_loop_eigenvalues", "margins"):
        assert key in doc
    assert len(doc["K"]) == 3 and len(doc["K"][0]) == 4
    assert all(re < 0 for re, _ in doc["closed_loop_eigenvalues"])


def test_lqr_bad_weights_are_bad_input(cli, paper_path):
    result = cli("lqr", paper_path, "--set", "control.lqr.R=[1, -1, 1]")
    assert result.exit_code == 2
    assert "control.lqr.R" in result.stderr


@pytest.mark.slow
def test_simulate_adhoc_json_with_trace(cli, paper_path):
    # frictionless model: with the lateral wheel friction this tilt only creeps back (docs/model.md, section 7b)
    result = cli("simulate", paper_path, "--phi0", "-4 deg", "--psi0", "-3 deg", "--velocity", "0.1 m/s",
                 "--duration", "3 s", "--json", "--trace", "--set", "dynamics.lateral_friction=false")
    assert result.exit_code == 0, result.output
    doc = json.loads(result.stdout)
    (scenario,) = doc["scenarios"]
    assert scenario["name"] == "adhoc" and scenario["passed"] is True
    assert {"band_entry_time_s", "max_slip_ratio", "peak_voltage_V"} <= set(scenario["metrics"])
    trace = scenario["trace"]
    for key in ("t_s", "phi_deg", "psi_deg", "velocity_m_per_s", "body_rate_x_deg_per_s", "voltage1_V",
                "current1_A"):
        assert len(trace[key]) == len(trace["t_s"])
    assert trace["phi_deg"][0] == pytest.approx(-4.0)
    assert doc["integrator"]["rtol"] > 0


def test_weak_design_fails_its_criteria_with_exit_1(cli, paper_path):
    # Tiny state weights and a 1 V supply. With the previous bundled spring (42 kN/m, s0 109.1 mm) the stabilizer
    # needed about 1.5 V to hold the initial tilt and the band entry failed; the issue-18 spring (s0 115 mm, less
    # preload, a smaller hold torque) holds it at 1 V. What 1 V cannot do is the speed, by hand: the DCX22S (k_t
    # 9.5 mN m/A, R 0.95 ohm, I_0 60 mA) on 26:1 at eta 0.8 with the rolling resistance 0.01 x 90 N per wheel at
    # the 7 in pipe (spring 60 kN/m x 20.6 mm on d = 13.4 mm, l cos(beta) = 183 mm) draws 0.17 A and turns at
    # (1 V - 0.17 A x 0.95 ohm) / k_t = 88 rad/s, 0.085 m/s at the wheel: 15 % below 0.1 m/s (criterion 5 %).
    result = cli("simulate", paper_path, "--set", "control.lqr.Q=[0.001, 0.001, 0.001, 0.001]",
                 "--set", "control.supply_voltage=1 V", "--phi0", "-4 deg", "--psi0", "-3 deg",
                 "--velocity", "0.1 m/s", "--duration", "2 s")
    assert result.exit_code == 1, result.output
    assert "sim.adhoc.velocity_error" in result.stderr


def test_open_loop_falls_over(cli, paper_path):
    result = cli("simulate", paper_path, "--open-loop", "--phi0", "1 deg", "--psi0", "0 deg",
                 "--velocity", "0 m/s", "--duration", "1 s", "--json")
    assert result.exit_code == 1
    doc = json.loads(result.stdout)
    assert doc["open_loop"] is True and doc["scenarios"][0]["passed"] is False


def test_simulate_bad_angle_unit_is_bad_input(cli, paper_path):
    result = cli("simulate", paper_path, "--phi0", "20 m", "--psi0", "0 deg", "--velocity", "0.1 m/s")
    assert result.exit_code == 2
    assert "--phi0" in result.stderr and "Traceback" not in result.stderr


def test_simulate_needs_all_three_adhoc_options(cli, paper_path):
    result = cli("simulate", paper_path, "--phi0", "20 deg")
    assert result.exit_code == 2
    assert "--psi0" in result.stderr
