"""The simulate step of the bundled design: its scenario batches one after another vs side by side.

Runs the step (22 scenarios, five batches) with ``simulation.workers: 1`` and ``auto`` in this process,
alternating, and prints wall times, CPU times (this process and its forked children) and the ratio; the traces
are compared as well (they must be equal). Run: ``python benchmarks/simulate_workers_bench.py [--repeat 2]``.
"""

from __future__ import annotations

import argparse
import os
import resource
import time
from pathlib import Path

import numpy as np

from inpipe_design.config import load_config
from inpipe_design.pipeline.run import run_design
from inpipe_design.pipeline.simulate import run_simulate
from inpipe_design.sim.parallel import available_cores

PAPER = Path(__file__).resolve().parents[1] / "configs" / "paper.yaml"


def _cpu() -> float:
    own, children = resource.getrusage(resource.RUSAGE_SELF), resource.getrusage(resource.RUSAGE_CHILDREN)
    return own.ru_utime + own.ru_stime + children.ru_utime + children.ru_stime


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--repeat", type=int, default=2)
    args = parser.parse_args()
    done = run_design(load_config(PAPER), steps=["drag", "battery", "pid", "dynamics", "lqr"], draw_figures=False)
    payloads = {name: done.results[name].payload for name in done.results}
    walls: dict[str, list[float]] = {"1": [], "auto": []}
    cpus: dict[str, list[float]] = {"1": [], "auto": []}
    traces = {}
    for _ in range(args.repeat):
        for workers in ("1", "auto"):
            config = load_config(PAPER, [f"simulation.workers={workers}"])
            start, cpu = time.perf_counter(), _cpu()
            result = run_simulate(config, payloads["drag"], payloads["dynamics"], payloads["lqr"], payloads["pid"],
                                  payloads["battery"], with_trace=True)
            walls[workers].append(time.perf_counter() - start)
            cpus[workers].append(_cpu() - cpu)
            traces[workers] = result.summary["scenarios"]
    equal = all(np.array_equal(np.asarray(a["trace"][k], float), np.asarray(b["trace"][k], float), equal_nan=True)
                for a, b in zip(traces["1"], traces["auto"], strict=True) for k in a["trace"])
    one, side = min(walls["1"]), min(walls["auto"])
    print(f"simulate step, bundled design ({len(traces['1'])} scenarios), best of {args.repeat}; "
          f"{available_cores()} cores; load average {os.getloadavg()[0]:.1f}")
    print(f"  one after another (workers 1)   {one:7.2f} s wall  {min(cpus['1']):7.2f} s CPU")
    print(f"  side by side (workers auto)     {side:7.2f} s wall  {min(cpus['auto']):7.2f} s CPU")
    print(f"  ratio side by side / one after another: {side / one:.3f}; traces equal: {equal}")


if __name__ == "__main__":
    main()
