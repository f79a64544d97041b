"""Benchmark of the region of attraction (issue 18): the default map through the batched simulation against the
same points run one scenario at a time, measured in the same run.

Run: ``python benchmarks/region_bench.py [--singles N] [--velocities 0.1,0.35]``. The map is the design's default
(``region``: 441 points per velocity x 2 velocities x 10 s) through ``pipeline.region.map_velocity`` (the screening
pass, then one batch of the survivors per velocity). The baseline is one ``simulate_scenarios`` call per point (a
batch of one: what a user would get by looping ``inpipe simulate --phi0 --psi0``). 441 x 2 single 10 s runs take
the better part of an hour on a laptop, so ``--singles N`` (default 24) times N points spread evenly over the grid
at each velocity and scales the sum by points / N (printed as "scaled"); ``--singles 0`` runs every point.
"""

from __future__ import annotations

import argparse
import time

import numpy as np


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--singles", type=int, default=24, help="single runs timed per velocity (0: every point)")
    parser.add_argument("--velocities", default="", help="comma-separated m/s (default: the design's)")
    parser.add_argument("--no-screen", action="store_true", help="map without the screening pass")
    args = parser.parse_args()

    from inpipe_design.config import load_config
    from inpipe_design.config.schema_control import Scenario
    from inpipe_design.pipeline.design import run_until
    from inpipe_design.pipeline.region import RegionMap, map_velocity, region_grid
    from inpipe_design.pipeline.simulate import build_setup, simulate_scenarios

    overrides = [f"region.velocities=[{', '.join(repr(v + ' m/s') for v in args.velocities.split(','))}]"] \
        if args.velocities else []
    config = load_config(None, overrides)
    done = run_until(config, "region", include_last=False)
    setup = build_setup(config, drag=done["drag"].payload, dynamics=done["dynamics"].payload,
                        lqr=done["lqr"].payload, pid=done["pid"].payload, battery=done["battery"].payload)
    region = config.region
    phi0, psi0 = region_grid(region)
    n = len(phi0)
    print(f"grid {n} points x {len(region.velocities)} velocities x {region.duration:g} s, "
          f"chunk {region.chunk}, screening {'off' if args.no_screen else 'on'}")

    batched = 0.0
    single_scaled = 0.0
    for velocity in region.velocities:
        start = time.perf_counter()
        points, _ = map_velocity(config, setup, velocity, phi0, psi0, screen=not args.no_screen)
        seconds = time.perf_counter() - start
        batched += seconds
        counts = {c: sum(p.point_class.name == c for p in points) for c in sorted({p.point_class.name for p in points})}
        rmap = RegionMap(velocity, points)
        print(f"  {velocity:g} m/s batched map: {seconds:8.1f} s  {counts}; smallest unrecovered "
              f"{np.degrees(rmap.min_unrecovered_tilt):.4g} deg, recovered {rmap.recovered_fraction:.3f}")

        picks = np.arange(n) if args.singles <= 0 or args.singles >= n else \
            np.unique(np.linspace(0, n - 1, args.singles).round().astype(int))
        start = time.perf_counter()
        for i in picks:
            scenario = Scenario.model_validate(
                {"name": f"p{i}", "phi0": float(phi0[i]), "psi0": float(psi0[i]), "velocity": velocity,
                 "duration": region.duration, "drag": region.drag, "supply": region.supply, "seed": region.seed},
                context={"si": True})
            simulate_scenarios(config, setup, [scenario])
        seconds = time.perf_counter() - start
        scaled = seconds * n / len(picks)
        single_scaled += scaled
        print(f"  {velocity:g} m/s single runs: {len(picks)} timed in {seconds:8.1f} s, scaled to {n}: "
              f"{scaled:8.1f} s")

    print(f"batched map total            : {batched:8.1f} s")
    print(f"single runs total (scaled)   : {single_scaled:8.1f} s")
    print(f"ratio single / batched       : {single_scaled / batched:8.2f}")


if __name__ == "__main__":
    main()
