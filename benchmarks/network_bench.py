"""Benchmark of ``inpipe network`` on WNTR's ky4 (1,156 pipes), hydraulics included.

Run: ``python benchmarks/network_bench.py [--rounds 3] [--network ky4]``. Every time is the wall time of a fresh
process, best of ``--rounds`` alternating runs; the ratios are against a baseline measured in the same run:
WNTR's own work on the network, ``import wntr`` plus reading the .inp file and one EpanetSimulator run, in a
fresh interpreter. Three runs of the command:

* cold: an empty ``INPIPE_CACHE_DIR`` (the drag, spring, battery and motor steps computed, then the network);
* warm: the step cache of the cold run (only the network and its hydraulics);
* warm with a route (``--from/--to`` across the network).

The issue's target is under 10 s for ky4 with the hydraulics; the ratio says how much of it is WNTR's own.
"""

from __future__ import annotations

import argparse
import os
import subprocess
import sys
import tempfile
import time
from pathlib import Path

ROOT = Path(__file__).resolve().parents[1]

BASELINE = """
import os, tempfile, wntr
model = wntr.network.WaterNetworkModel(wntr.library.model_library.get_filepath({network!r}))
with tempfile.TemporaryDirectory() as folder:
    wntr.sim.EpanetSimulator(model).run_sim(file_prefix=os.path.join(folder, "run"))
"""

ROUTES = {"ky4": ("O-Pump-2", "T-3"), "Net3": ("153", "181")}


def _env(cache: Path) -> dict[str, str]:
    path = os.environ.get("PYTHONPATH", "")
    return {**os.environ, "INPIPE_CACHE_DIR": str(cache), "MPLBACKEND": "Agg",
            "PYTHONPATH": f"{ROOT}{os.pathsep}{path}" if path else str(ROOT)}


def _wall(argv: list[str], env: dict[str, str], cwd: Path, ok=(0, 1)) -> float:
    start = time.perf_counter()
    done = subprocess.run(argv, env=env, cwd=cwd, capture_output=True, text=True)
    wall = time.perf_counter() - start
    if done.returncode not in ok:
        raise SystemExit(f"{' '.join(argv)} exited {done.returncode}: {done.stderr.strip()}")
    return wall


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--rounds", type=int, default=3)
    parser.add_argument("--network", default="ky4")
    args = parser.parse_args()
    command = [sys.executable, "-m", "inpipe_design", "network", args.network, "--json"]
    route = ROUTES.get(args.network)
    with tempfile.TemporaryDirectory(prefix="network-bench-") as folder:
        work = Path(folder)
        baseline, cold, warm, routed = [], [], [], []
        for index in range(args.rounds):
            env = _env(work / f"cache-{index}")
            baseline.append(_wall([sys.executable, "-c", BASELINE.format(network=args.network)], env, work))
            cold.append(_wall(command, env, work))
            warm.append(_wall(command, env, work))
            if route:
                routed.append(_wall([*command, "--from", route[0], "--to", route[1]], env, work))
    base = min(baseline)
    print(f"network {args.network}, best of {args.rounds} (wall time of a fresh process)")
    print(f"  baseline: import wntr + read + EpanetSimulator  {base:6.2f} s")
    for label, times in (("inpipe network, cold step cache", cold), ("inpipe network, warm step cache", warm),
                         ("inpipe network --from --to, warm", routed)):
        if times:
            best = min(times)
            print(f"  {label:<34} {best:6.2f} s   ratio {best / base:5.2f}   (target < 10 s: "
                  f"{'yes' if best < 10 else 'NO'})")


if __name__ == "__main__":
    main()
