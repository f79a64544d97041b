"""Co-simulation speed: one 10 s closed-loop scenario in MuJoCo (``inpipe cosim``'s engine) against the same
scenario in the Lagrangian simulator (``inpipe simulate``), measured in the same run (target: at most 5x).

The scenario is the paper's experiment 1 (configs/paper.yaml: (-4, -3) deg, 0.1 m/s, dry pipe), the same
``SimSetup`` (controller, observer, sensors, seeds) for both; the upstream steps come from the step cache and are
not timed. Run: ``python benchmarks/cosim_bench.py [--scenario exp-1] [--duration 10] [--repeat 2]``.
"""

from __future__ import annotations

import argparse
import time

from inpipe_design.config import load_config
from inpipe_design.cosim.run import mujoco_engine
from inpipe_design.pipeline.design import run_until
from inpipe_design.pipeline.simulate import build_setup, scenario_batch
from inpipe_design.sim.closed_loop import simulate_batch


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--scenario", default="exp-1")
    parser.add_argument("--duration", type=float, default=10.0)
    parser.add_argument("--repeat", type=int, default=2)
    args = parser.parse_args()
    config = load_config(None)
    done = run_until(config, "simulate", include_last=False)
    setup = build_setup(config, drag=done["drag"].payload, dynamics=done["dynamics"].payload,
                        lqr=done["lqr"].payload, pid=done["pid"].payload, battery=done["battery"].payload)
    scenario = next(s for s in config.scenarios if s.name == args.scenario).model_copy(
        update={"duration": args.duration})
    batch = scenario_batch([scenario], setup)
    engine = mujoco_engine(config, done["dynamics"].payload)

    def best(run) -> float:
        times = []
        for _ in range(args.repeat):
            start = time.perf_counter()
            run()
            times.append(time.perf_counter() - start)
        return min(times)

    lagrangian = best(lambda: simulate_batch(setup, batch))
    mujoco = best(lambda: engine(setup, batch))
    print(f"scenario {scenario.name}, {args.duration:g} s, best of {args.repeat}")
    print(f"  inpipe simulate (Lagrangian, {setup.method}): {lagrangian:8.3f} s")
    print(f"  inpipe cosim    (MuJoCo engine):         {mujoco:8.3f} s")
    print(f"  ratio MuJoCo / Lagrangian: {mujoco / lagrangian:.2f} (target <= 5)")


if __name__ == "__main__":
    main()
