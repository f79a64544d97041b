"""The MuJoCo plant under the shared discrete controller: an engine for ``pipeline.simulate`` (docs/cosim.md).

:class:`MujocoEngine` has the signature of ``sim.closed_loop.simulate_batch`` and returns the same
:class:`~inpipe_design.sim.closed_loop.BatchTrace`, so the simulate step's scenarios, metrics and margins apply
unchanged. Each run has its own ``MjData``; all runs advance in lockstep, one control sample at a time, and the
sampled side (sensors, Mahony filter, encoders, LQR-PID with its computation delay, drag fluctuation) is the very
object the Lagrangian loop drives (``sim.closed_loop.SampledController``). Between samples MuJoCo steps
``T_s / dt`` times with the voltages held; the motor torque G u + b theta_dot is MuJoCo's affine actuator, its
G, b read off ``MotorElectrics`` (tau = n eta k_t i, i quasi-static). The drag F_x is applied to the body, held
over the sample. Coasting (open loop): the actuators' gain and bias are zero.

What is measured, in the Lagrangian's coordinates: x the body origin's axial position, (phi, psi) from the body's
rotation R = R_Y(phi) R_Z(psi) R_X(rho) (rho, the roll about the body axis, is free here and not in the Lagrangian),
the gyro sees MuJoCo's body angular velocity, the accelerometer the body origin's acceleration over the last
sample, the encoders the wheel joint angles; the wall press per wheel is the sum of its contacts' normal forces.
A run is lost when a wheel has had no contact for 20 ms or the tilt passes 60 deg.
"""

from __future__ import annotations

import math

import numpy as np

from inpipe_design.cosim.mjcf import CosimModelOptions, build_mjcf, rotation_pitch_yaw_matrix
from inpipe_design.dynamics.parameters import ModelParameters
from inpipe_design.sim import progress as sim_progress
from inpipe_design.sim.closed_loop import BatchTrace, RunBatch, SampledController, SimSetup
from inpipe_design.sim.plant import MotorElectrics

__all__ = ["MujocoEngine", "motor_actuator_gains", "pitch_yaw_roll", "wheel_presses"]

#: Tilt beyond which a run counts as fallen over [rad].
LOST_TILT = math.radians(60.0)
#: A wheel without wall contact this long [s] ends the run (the Lagrangian's "wheel off the wall").
LOST_CONTACT_TIME = 0.02
#: Time the robot is held at its initial pose before t = 0 while the arms settle [s].
HOLD_TIME = 0.05


def motor_actuator_gains(motors: MotorElectrics) -> tuple[float, float]:
    """(G, b): wheel torque = G u + b theta_dot [N*m/V, N*m*s/rad] of the quasi-static motor (linear in u, rate)."""
    gain = float(motors.torque_per_amp * motors.quasi_static_current(1.0, 0.0))
    velocity = float(motors.torque_per_amp * motors.quasi_static_current(0.0, 1.0))
    return gain, velocity


def pitch_yaw_roll(R: np.ndarray) -> tuple[float, float, float]:
    """(phi, psi, rho) [rad] of R = R_Y(phi) R_Z(psi) R_X(rho) (body -> world)."""
    psi = math.asin(max(-1.0, min(1.0, R[1, 0])))
    phi = math.atan2(-R[2, 0], R[0, 0])
    rho = math.atan2(-R[1, 2], R[1, 1])
    return phi, psi, rho


def wheel_presses(model, data, wheel_geoms: list[int]) -> np.ndarray:
    """Normal force (3,) [N] of each wheel on the wall: the sum over its contacts (``mj_contactForce``)."""
    import mujoco

    force = np.zeros(6)
    presses = np.zeros(3)
    for c in range(data.ncon):
        contact = data.contact[c]
        for i, geom in enumerate(wheel_geoms):
            if geom in (contact.geom1, contact.geom2):
                mujoco.mj_contactForce(model, data, c, force)
                presses[i] += force[0]
    return presses


class MujocoEngine:
    """``engine(setup, runs, open_loop=...) -> BatchTrace`` on the MJCF model of ``params`` (module docstring)."""

    def __init__(self, params: ModelParameters, *, wheel_inertia: float, friction: float,
                 lateral_friction: bool = True, options: CosimModelOptions = CosimModelOptions()):
        self.params, self.wheel_inertia, self.friction = params, wheel_inertia, friction
        self.lateral_friction, self.options = lateral_friction, options
        self.last_xml: str | None = None

    def xml(self, motors: MotorElectrics, length: float) -> str:
        gain, velocity = motor_actuator_gains(motors)
        return build_mjcf(self.params, wheel_inertia=self.wheel_inertia, friction=self.friction,
                          lateral_friction=self.lateral_friction, motor_gain=gain, motor_velocity_gain=velocity,
                          x_range=(-0.5, length + 0.5), options=self.options)

    def __call__(self, setup: SimSetup, runs: RunBatch, *, open_loop: bool = False) -> BatchTrace:
        import mujoco

        if setup.motors.model != "quasi_static":
            raise ValueError("inpipe cosim models the quasi-static motor electrics only (simulation.motor_electrics"
                             f" resolved to {setup.motors.model!r}; L / R_a is not below T_s / 50)")
        p, o = self.params, self.options
        B, ts = runs.size, setup.sample_time
        steps = int(round(runs.duration / ts))
        substeps = max(1, int(round(ts / o.timestep)))
        length = float(np.max(np.abs(runs.velocity))) * runs.duration * 1.5 + 0.5
        xml = self.xml(setup.motors, length)
        self.last_xml = xml
        model = mujoco.MjModel.from_xml_string(xml)
        model.opt.timestep = ts / substeps
        if open_loop:
            model.actuator_gainprm[:, 0] = 0.0
            model.actuator_biasprm[:, 2] = 0.0
        body = model.body("body").id
        # The body's own coordinates (free joint: 7 qpos, 6 dofs; axis pivot: x, phi, psi).
        free = o.pivot == "free"
        body_qpos = slice(0, 7 if free else 3)
        body_dofs = slice(0, 6 if free else 3)
        arm_q = [model.jnt_qposadr[model.joint(f"arm{i}").id] for i in range(3)]
        wheel_q = [model.jnt_qposadr[model.joint(f"wheel{i}").id] for i in range(3)]
        wheel_v = [model.jnt_dofadr[model.joint(f"wheel{i}").id] for i in range(3)]
        wheel_geoms = [model.geom(f"wheel{i}").id for i in range(3)]
        beta0 = math.asin((p.pipe_radius - p.hinge_radius - p.wheel_radius) / p.arm_length)
        beta = setup.mechanics.arm_angles(np.asarray(runs.phi0, float), np.asarray(runs.psi0, float))
        datas = []
        for b in range(B):
            data = mujoco.MjData(model)
            if free:
                quat = np.zeros(4)
                mujoco.mju_mat2Quat(quat, rotation_pitch_yaw_matrix(runs.phi0[b], runs.psi0[b]).ravel())
                data.qpos[3:7] = quat
            else:
                data.qpos[1:3] = runs.phi0[b], runs.psi0[b]
            for i in range(3):
                data.qpos[arm_q[i]] = beta[b, i] - beta0
            # Held at the initial pose while the arms settle onto the wall (contacts loaded, the press measured
            # from the first sample on): the body and the wheels are reset every step for HOLD_TIME.
            held = data.qpos[body_qpos].copy()
            for _ in range(int(round(HOLD_TIME / model.opt.timestep))):
                mujoco.mj_step(model, data)
                data.qpos[body_qpos] = held
                data.qvel[body_dofs] = 0.0
                data.qvel[wheel_v] = 0.0
                data.qpos[wheel_q] = 0.0
            data.time = 0.0
            mujoco.mj_forward(model, data)
            datas.append(data)

        loop = SampledController(setup, runs, steps, open_loop=open_loop)
        motors = setup.motors
        voltage = np.zeros((B, 3))
        previous_v = np.zeros((B, 3))
        alive = np.ones(B, bool)
        lost_time = np.full(B, np.nan)
        no_contact = np.zeros((B, 3))
        velocity = np.zeros(6)
        record = {k: [] for k in ("t", "q", "qd", "voltage", "current", "torque", "body_rate", "estimate",
                                  "velocity_estimate", "normal_force", "drag_force")}
        for k in range(steps + 1):
            t = k * ts
            q = np.zeros((B, 3))
            qd = np.zeros((B, 3))
            R = np.zeros((B, 3, 3))
            rate = np.zeros((B, 3))
            theta = np.zeros((B, 3))
            theta_dot = np.zeros((B, 3))
            press = np.zeros((B, 3))
            v_lin = np.zeros((B, 3))
            for b, data in enumerate(datas):
                R[b] = data.xmat[body].reshape(3, 3)
                phi, psi, _ = pitch_yaw_roll(R[b])
                mujoco.mj_objectVelocity(model, data, mujoco.mjtObj.mjOBJ_XBODY, body, velocity, 1)
                rate[b] = velocity[0:3]  # body axes
                mujoco.mj_objectVelocity(model, data, mujoco.mjtObj.mjOBJ_XBODY, body, velocity, 0)
                v_lin[b] = velocity[3:6]  # world axes, at the body's origin (the pivot)
                q[b] = (data.xpos[body][0], phi, psi)
                qd[b] = (v_lin[b, 0], rate[b, 0] * math.sin(psi) + rate[b, 1] * math.cos(psi), rate[b, 2])
                theta[b] = data.qpos[wheel_q]
                theta_dot[b] = data.qvel[wheel_v]
                press[b] = wheel_presses(model, data, wheel_geoms)
            accel = (v_lin - previous_v) / ts if k > 0 else np.zeros((B, 3))
            previous_v = v_lin
            x2_hat, wheel_speed = loop.sense(k, t, R, rate, accel, theta)
            if k > 0:
                no_contact = np.where(press > 0.0, 0.0, no_contact + ts)
                lost = alive & ((np.max(no_contact, axis=1) >= LOST_CONTACT_TIME)
                                | (np.max(np.abs(q[:, 1:3]), axis=1) > LOST_TILT))
                lost_time[lost] = t
                alive &= ~lost
            current = np.zeros((B, 3)) if open_loop else motors.quasi_static_current(voltage, theta_dot)
            record["t"].append(t)
            record["q"].append(np.where(alive[:, None], q, np.nan))
            record["qd"].append(np.where(alive[:, None], qd, np.nan))
            record["voltage"].append(voltage.copy())
            record["current"].append(current)
            record["torque"].append(motors.torque_per_amp * current)
            record["body_rate"].append(rate)
            record["estimate"].append(np.where(alive[:, None], x2_hat[:, [0, 2]], np.nan))
            record["velocity_estimate"].append(np.where(alive, wheel_speed.mean(axis=1) * p.wheel_radius, np.nan))
            record["normal_force"].append(press)
            record["drag_force"].append(setup.drag.force(qd[:, 0], loop.drag_factor))
            sim_progress.advance(t)
            if k == steps:
                break
            voltage = loop.command(k, t, x2_hat, wheel_speed)
            drag = setup.drag.force(qd[:, 0], loop.drag_factor)
            for b, data in enumerate(datas):
                if not alive[b]:
                    continue
                data.ctrl[:] = voltage[b]
                data.xfrc_applied[body, 0] = drag[b]  # world axes, at the body's centre of mass
                mujoco.mj_step(model, data, nstep=substeps)
        arrays = {key: np.asarray(value) for key, value in record.items()}
        integrator = {"engine": "mujoco", "mujoco_version": mujoco.__version__, "method": "mujoco",
                      "integrator": o.integrator, "timestep_s": model.opt.timestep, "steps_per_sample": substeps,
                      "sample_time_s": ts, "motor_electrics": motors.model, "batch_size": B,
                      "wall_segments": o.segments, "contact_solref": [o.contact_timeconst, 1.0],
                      "contact_solimp": o.contact_solimp, "friction_coefficient": self.friction,
                      "lateral_friction": self.lateral_friction,
                      "lateral_friction_coefficient": (self.friction if self.lateral_friction
                                                       else o.lateral_friction_off), "arm_mass_kg": o.arm_mass,
                      "wheel_mass_kg": o.wheel_mass, "pivot": o.pivot, "rtol": math.nan, "atol": math.nan,
                      "hold": "zero-order hold of the voltages over each sample",
                      "computation_delay_samples": int(setup.computation_delay), "runs_lost": int(np.sum(~alive))}
        return BatchTrace(integrator=integrator, lost_time=lost_time, **arrays)
