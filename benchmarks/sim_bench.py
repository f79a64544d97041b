"""Closed-loop simulation throughput: batch mode vs a per-run solve_ivp loop vs python-control.

Workload: a Monte Carlo of the paper design (configs/paper.yaml) over initial tilts phi0, psi0 ~ U(+/-range),
desired velocity 0.2 m/s, 10 s each, dry pipe (experiment conditions).

* batch: every run in one vectorized closed loop (``inpipe_design.sim.batch.monte_carlo``), with the design's
  integrator (``simulation.method: auto``: the fixed-step RK4, one 5 ms step per sample) and, measured in the same
  run as the baseline, with the adaptive RK45 at rtol 1e-6 the batch used before (issue 14 item 3: target the RK4
  batch at most 1/3 of the RK45 batch);
* per-run loop: the same closed loop (sensors, observer, discrete controller) one run at a time, i.e. one
  ``solve_ivp`` per sample per run; timed on ``--loop-runs`` runs and scaled to the batch size;
* python-control: ``control.input_output_response`` of a ``control.nlsys`` of the same plant and controller,
  continuous-time (ideal sensors: python-control cannot mix a continuous plant with a sampled controller),
  timed on ``--loop-runs`` runs and scaled.

``--workers`` processes each run one vectorized batch (2 by default, the target machine's cores).

``--baseline-src DIR`` also times both batches with the package sources in DIR (e.g. ``git archive <commit>
inpipe_design configs | tar -x -C DIR``: the code before a change), each in a child process in the same run, so that the
fixed-step batch is compared with the RK45 batch of that code ("today's batch time" of issue 14) as well as with
the RK45 batch of this code, which a cheaper right-hand side speeds up too.

Prints wall times and the ratios (how many times faster the batch is). Run:
``python benchmarks/sim_bench.py [--runs 1000] [--loop-runs 5] [--duration 10]``.
"""

from __future__ import annotations

import argparse
import json
import math
import os
import subprocess
import sys
import time

import numpy as np

from inpipe_design.config import load_config
from inpipe_design.control.combined import ramp_reference
from inpipe_design.pipeline.monte_carlo import design_setup, monte_carlo_design
from inpipe_design.sim.closed_loop import RunBatch, resolve_method, simulate_batch


def python_control_run(setup, phi0: float, psi0: float, velocity: float, duration: float) -> float:
    """Wall time of one input_output_response of the continuous closed loop."""
    import control

    mech, motors, gains = setup.mechanics, setup.motors, setup.pid_gains
    K = setup.K

    def update(t, x, u, params):
        q, qd, integral = x[0:3][None], x[3:6][None], x[6:9]
        rates = mech.wheel_rates(q, qd, np.zeros(1))[0]
        w_ref = float(ramp_reference(t, velocity, setup.ramp_acceleration)) / mech.wheel_radius
        x2 = np.array([x[1], x[4], x[2], x[5]])
        dv = motors.resistance * (-K @ x2) / motors.torque_per_amp
        volts = np.clip(gains.kp * (gains.setpoint_weight * w_ref - rates) + integral + dv,
                        -gains.output_limit, gains.output_limit)
        tau = motors.torque_per_amp * motors.quasi_static_current(volts, rates)
        qdd = mech.accelerations(q, qd, tau[None], np.zeros(1))[0]
        return np.concatenate([x[3:6], qdd, gains.ki * (w_ref - rates)])

    system = control.nlsys(update, None, states=9, inputs=0, outputs=9, name="closed_loop")
    t = np.arange(0.0, duration + 1e-12, setup.sample_time)
    x0 = np.zeros(9)
    x0[1], x0[2] = phi0, psi0
    start = time.perf_counter()
    control.input_output_response(system, t, 0.0, x0, solve_ivp_method=resolve_method(setup),
                                  solve_ivp_kwargs={"rtol": setup.rtol, "atol": setup.atol})
    return time.perf_counter() - start


def _cpu_seconds() -> float:
    """User + system CPU time of this process and its finished children [s] (the machine may be shared)."""
    import resource

    own = resource.getrusage(resource.RUSAGE_SELF)
    children = resource.getrusage(resource.RUSAGE_CHILDREN)
    return own.ru_utime + own.ru_stime + children.ru_utime + children.ru_stime


def _child_batch(args, method: str) -> tuple[float, float, np.ndarray]:
    """(wall [s], CPU [s] of the batch and its workers, band entry times) of one batch run by this script in a
    child process with the package sources of ``--baseline-src``."""
    env = dict(os.environ, PYTHONPATH=os.path.abspath(args.baseline_src))
    command = [sys.executable, os.path.abspath(__file__), "--child", method, "--runs", str(args.runs),
               "--duration", str(args.duration), "--range-deg", str(args.range_deg), "--workers", str(args.workers)]
    done = subprocess.run(command, env=env, capture_output=True, text=True, check=True)
    out = json.loads(done.stdout.strip().splitlines()[-1])
    if not out["package"].startswith(os.path.abspath(args.baseline_src)):
        raise SystemExit(f"the child imported {out['package']}, not the sources in {args.baseline_src}")
    entry = np.array([math.nan if v is None else v for v in out["entry"]])
    return out["wall"], out["cpu"], entry


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--runs", type=int, default=1000)
    parser.add_argument("--loop-runs", type=int, default=5)
    parser.add_argument("--duration", type=float, default=10.0)
    parser.add_argument("--range-deg", type=float, default=10.0)
    parser.add_argument("--workers", type=int, default=2, help="processes for the batch (each one vectorized)")
    parser.add_argument("--skip-loop", action="store_true", help="skip the per-run loop and python-control")
    parser.add_argument("--baseline-src", default=None,
                        help="also time both batches with the inpipe_design sources in this folder (child processes)")
    parser.add_argument("--child", default=None, help=argparse.SUPPRESS)  # one batch with this method, JSON out
    args = parser.parse_args()

    if args.child:
        import inpipe_design

        config = load_config(None, [f"simulation.method={args.child}"])
        start = time.perf_counter()
        cpu_before = _cpu_seconds()
        result = monte_carlo_design(config, runs=args.runs, phi_range=math.radians(args.range_deg),
                                    psi_range=math.radians(args.range_deg), velocity=0.2, duration=args.duration,
                                    drag_enabled=False, workers=args.workers)
        print(json.dumps({"wall": time.perf_counter() - start, "cpu": _cpu_seconds() - cpu_before,
                          "package": inpipe_design.__file__,
                          "entry": [None if not math.isfinite(v) else v for v in result.column("band_entry_time_s")]}))
        return

    config = load_config()
    setup = design_setup(config)
    crit = config.criteria
    tilt = math.radians(args.range_deg)

    def batch(design):
        start = time.perf_counter()
        cpu_before = _cpu_seconds()
        result = monte_carlo_design(design, runs=args.runs, phi_range=tilt, psi_range=tilt, velocity=0.2,
                                    duration=args.duration, drag_enabled=False, workers=args.workers)
        return result, time.perf_counter() - start, _cpu_seconds() - cpu_before

    adaptive, adaptive_time, adaptive_cpu = batch(load_config(None, ["simulation.method=RK45"]))
    result, batch_time, batch_cpu = batch(config)
    entry = result.column("band_entry_time_s")
    adaptive_entry = adaptive.column("band_entry_time_s")
    both = np.isfinite(entry) & np.isfinite(adaptive_entry)
    print(f"closed loop, {args.duration:g} s per run, {args.runs} runs, tilts U(+/-{args.range_deg:g} deg), "
          f"electrics {setup.motors.model}, {args.workers} process(es), each one vectorized batch")
    print(f"  batch, adaptive RK45 rtol {setup.rtol:g} (baseline)  {adaptive_time:8.2f} s wall  "
          f"{adaptive_cpu:8.2f} s CPU")
    print(f"  batch, {resolve_method(setup)} {setup.fixed_step * 1e3:g} ms fixed step       {batch_time:8.2f} s wall  "
          f"{batch_cpu:8.2f} s CPU")
    print(f"  ratio fixed / adaptive: wall {batch_time / adaptive_time:.3f}, CPU {batch_cpu / adaptive_cpu:.3f} "
          f"(target <= 0.333); load average now {os.getloadavg()[0]:.1f}")
    print(f"  band entry, fixed vs adaptive: largest difference "
          f"{np.max(np.abs(entry[both] - adaptive_entry[both])) if both.any() else math.nan:.3g} s over "
          f"{both.sum()} runs; entering: {np.isfinite(entry).sum()} / {np.isfinite(adaptive_entry).sum()}")
    if args.baseline_src:
        old_rk45_wall, old_rk45_cpu, _ = _child_batch(args, "RK45")
        try:
            old_rk4_wall, old_rk4_cpu, old_entry = _child_batch(args, "RK4")
        except subprocess.CalledProcessError:  # sources from before the fixed-step integrator
            old_rk4_wall = old_rk4_cpu = old_entry = None
        print(f"  sources {args.baseline_src} (child processes, same run):")
        print(f"    batch, adaptive RK45 rtol {setup.rtol:g}  {old_rk45_wall:8.2f} s wall  {old_rk45_cpu:8.2f} s CPU")
        if old_rk4_wall is None:
            print("    batch, RK4 fixed step          (these sources have no fixed-step integrator)")
        else:
            print(f"    batch, RK4 fixed step          {old_rk4_wall:8.2f} s wall  {old_rk4_cpu:8.2f} s CPU")
        print(f"  this code's RK4 batch / those sources' RK45 batch: wall {batch_time / old_rk45_wall:.3f}, CPU "
              f"{batch_cpu / old_rk45_cpu:.3f} (target <= 0.333)")
        if old_entry is not None:
            print(f"  / their RK4 batch: wall {batch_time / old_rk4_wall:.3f}, CPU {batch_cpu / old_rk4_cpu:.3f}")
            same = np.isfinite(entry) & np.isfinite(old_entry)
            print(f"  band entry, this RK4 vs those sources' RK4: largest difference "
                  f"{np.max(np.abs(entry[same] - old_entry[same])) if same.any() else math.nan:.3g} s over "
                  f"{same.sum()} runs; entering: {np.isfinite(entry).sum()} / {np.isfinite(old_entry).sum()}")
    if args.skip_loop:
        return

    rng = np.random.default_rng(1)
    tilts = rng.uniform(-tilt, tilt, (args.loop_runs, 2))
    start = time.perf_counter()
    for phi0, psi0 in tilts:
        simulate_batch(setup, RunBatch.of([phi0], psi0, 0.2, args.duration, drag_enabled=False))
    loop_per_run = (time.perf_counter() - start) / args.loop_runs

    control_per_run = float(np.mean([python_control_run(setup, phi0, psi0, 0.2, args.duration)
                                     for phi0, psi0 in tilts]))

    loop_total = loop_per_run * args.runs
    control_total = control_per_run * args.runs
    print(f"  per-run loop            {loop_total:8.2f} s  (measured {loop_per_run:.3f} s per run on "
          f"{args.loop_runs} runs)   ratio loop / batch = {loop_total / batch_time:.1f}")
    print(f"  python-control          {control_total:8.2f} s  (measured {control_per_run:.3f} s per run, "
          f"continuous, ideal sensors)   ratio python-control / batch = {control_total / batch_time:.1f}")
    finite = np.isfinite(entry)
    print(f"  runs entering the +/-{math.degrees(crit.attitude_band):g} deg band: {finite.sum()} / {args.runs}; "
          f"entry time median {np.median(entry[finite]) if finite.any() else math.nan:.2f} s")


if __name__ == "__main__":
    main()
