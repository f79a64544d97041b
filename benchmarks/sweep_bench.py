"""Sweep throughput: points per second, serial vs local processes vs a Dask LocalCluster, as ratios to serial.

Three workloads:

* ``batch``: a 10,000-point grid sweep of drag + spring + battery + motor, serial, on the batched
  steps, as a ratio to the wall time of ``python -c "import numpy, scipy, pandas"`` measured in the same run
  (target <= 10x), the batch vs scalar per-point speed-up (the scalar path on a sample of the points), and the
  output floor: what the start-up, the store and the results files of as many rows cost with no step computed;
* ``spring``: the spring step and its power upstream (drag) over a friction x mass x flow-speed grid;
  also extrapolates (or with ``--full`` runs) the 10,000-point sweep;
* ``design``: every registered step (with the simulation once it is registered), a small Monte Carlo
  on the initial tilt; skipped when no simulation step is registered yet;
* ``stacked`` (``--only-stacked``): a 64-point Monte Carlo of the full design including the
  simulation (friction, mass, spring stiffness and the initial tilt drawn, one 10 s scenario a point), serial, as a
  ratio to a 1-point sweep of the same spec in the same run (target <= 8x): the points' runs integrate together
  in stacked closed loops (``pipeline.simulate_points``); ``--stacked-scalar`` also times the 64 points one at a
  time (the scalar path) for the speed-up.

Wall times include starting the pool / cluster and warming the caches, as a user sees them. Run:
``python benchmarks/sweep_bench.py [--points N] [--workers W] [--full] [--batch-points N] [--only-batch]``.
"""

from __future__ import annotations

import argparse
import contextlib
import resource
import shutil
import subprocess
import sys
import tempfile
import textwrap
import time
from pathlib import Path

from inpipe_design.pipeline.design import STEP_ORDER
from inpipe_design.sweep.runner import run_sweep
from inpipe_design.sweep.spec import load_sweep_spec

SIMULATION_STEPS = ("simulate", "simulation", "sim")


def _spring_spec(points: int) -> str:
    side = max(2, round(points ** (1 / 3)))
    return textwrap.dedent(f"""
        name: bench-spring
        steps: [spring]
        grid:
          pipe.friction_coefficient: {{range: {{start: 0.5, stop: 0.9, num: {side}}}}}
          robot.mass: {{range: {{start: "1.6 kg", stop: "2.4 kg", num: {side}}}}}
          flow.flow_speed: {{range: {{start: "0 m/s", stop: "1 m/s", num: {max(1, points // (side * side))}}}}}
        """)


def _power_spec(points: int) -> str:
    """A grid of ``points`` (friction x mass x flow speed) over the four batched steps (``motor`` needs them all)."""
    sides = [max(1, round(points ** (1 / 3)))] * 2
    sides.append(max(1, round(points / (sides[0] * sides[1]))))
    if points == 10_000:
        sides = [25, 20, 20]
    return textwrap.dedent(f"""
        name: bench-batch
        steps: [motor]
        grid:
          pipe.friction_coefficient: {{range: {{start: 0.5, stop: 0.9, num: {sides[0]}}}}}
          robot.mass: {{range: {{start: "1.6 kg", stop: "2.4 kg", num: {sides[1]}}}}}
          flow.flow_speed: {{range: {{start: "0 m/s", stop: "1 m/s", num: {sides[2]}}}}}
        """)


def _import_baseline(repeats: int = 3) -> tuple[float, float]:
    """Best wall and CPU time [s] of ``python -c "import numpy, scipy, pandas"`` (a fresh interpreter each time)."""
    best_wall = best_cpu = float("inf")
    for _ in range(repeats):
        before = resource.getrusage(resource.RUSAGE_CHILDREN)
        start = time.perf_counter()
        subprocess.run([sys.executable, "-c", "import numpy, scipy, pandas"], check=True)
        wall = time.perf_counter() - start
        after = resource.getrusage(resource.RUSAGE_CHILDREN)
        cpu = (after.ru_utime - before.ru_utime) + (after.ru_stime - before.ru_stime)
        best_wall, best_cpu = min(best_wall, wall), min(best_cpu, cpu)
    return best_wall, best_cpu


def _timed_sweep(plan, **kwargs) -> tuple[float, float, int]:
    """Wall and CPU time [s] of a serial sweep in this process, and the points it evaluated."""
    folder = Path(tempfile.mkdtemp(prefix="sweep-bench-batch-"))
    try:
        cpu, start = time.process_time(), time.perf_counter()
        outcome = run_sweep(plan, folder, executor="serial", **kwargs)
        return time.perf_counter() - start, time.process_time() - cpu, outcome.evaluated
    finally:
        shutil.rmtree(folder, ignore_errors=True)


@contextlib.contextmanager
def _counting_fallbacks():
    """Count the batched steps' scalar fallbacks (step name -> point-steps) inside the block.

    A fallback keeps the results equal while the batch does nothing, so it is invisible in the results: a design
    change once sent every point of the bundled design's spring step to the scalar path (docs/sweeps.md).
    """
    from inpipe_design.pipeline import batch, battery_batch

    counts: dict[str, int] = {}
    original = battery_batch.scalar_step

    def counted(name, config, done):
        counts[name] = counts.get(name, 0) + 1
        return original(name, config, done)

    batch._scalar = battery_batch.scalar_step = counted
    try:
        yield counts
    finally:
        batch._scalar = battery_batch.scalar_step = original


def _output_floor(points: int, sample: int = 250) -> dict[str, float]:
    """What the sweep's output alone costs for ``points`` rows, with no step computed: the package's start-up in a
    fresh interpreter, then (in this process) storing the rows (Arrow chunks of 250 rows named by their checksum, as
    the runner writes them), making the DataFrame and writing results.parquet (the CSV, written only on request, is
    timed beside it). The rows are those of a real ``sample``-point sweep of the same spec (about 300 columns),
    repeated with new point ids."""
    from inpipe_design.sweep.store import PointStore, rows_to_frame, write_results

    start = time.perf_counter()
    subprocess.run([sys.executable, "-c", "import inpipe_design.sweep.runner, inpipe_design.sweep.spec"], check=True)
    startup = time.perf_counter() - start
    folder = Path(tempfile.mkdtemp(prefix="sweep-bench-floor-"))
    try:
        real = run_sweep(_plan(_power_spec(sample)), folder / "sample").frame.to_dict("records")
        rows = [{**real[k % len(real)], "point_id": f"floor-{k}", "point_index": k} for k in range(points)]
        times = {"start-up (fresh interpreter, imports)": startup}
        start = time.perf_counter()
        with PointStore(folder / "store") as store:
            for first in range(0, points, 250):
                store.append(rows[first:first + 250])
        times["store (Arrow chunks)"] = time.perf_counter() - start
        start = time.perf_counter()
        frame = rows_to_frame(rows)
        times["rows -> DataFrame"] = time.perf_counter() - start
        start = time.perf_counter()
        write_results(frame, folder / "store")
        times["results.parquet"] = time.perf_counter() - start
        start = time.perf_counter()
        frame.to_csv(folder / "results.csv", index=False)
        times["columns"] = frame.shape[1]
        times["(not counted) results.csv with --csv"] = time.perf_counter() - start
        return times
    finally:
        shutil.rmtree(folder, ignore_errors=True)


def _batch_bench(points: int, scalar_points: int) -> dict[str, float]:
    """The batched grid sweep (serial) against the import baseline and the scalar path, measured in this run.

    Wall times are the target's measure; CPU times (this process for the sweep, the child for the import) are
    printed beside them because on a machine shared with other jobs the wall ratio mostly measures the load.
    """
    _timed_sweep(_plan(_power_spec(8)))  # first-use imports (pyarrow) out of the timing
    base_wall, base_cpu = _import_baseline()
    with _counting_fallbacks() as fallbacks:
        wall, cpu, evaluated = _timed_sweep(_plan(_power_spec(points)))
    fallback_text = ", ".join(f"{k} {v}" for k, v in sorted(fallbacks.items())) or "none"
    after_wall, after_cpu = _import_baseline()  # the load may change during the sweep: both ends
    base_wall, base_cpu = min(base_wall, after_wall), min(base_cpu, after_cpu)
    s_wall, s_cpu, s_points = _timed_sweep(_plan(_power_spec(scalar_points)), chunk_size=1)  # the scalar path
    floor = _output_floor(evaluated)
    print(f"\nbatched steps (drag -> spring -> battery -> motor), {evaluated} grid points, serial")
    print(f"  import baseline (python -c 'import numpy, scipy, pandas'): wall {base_wall:.3f} s, cpu {base_cpu:.3f} s")
    print(f"  batched sweep: wall {wall:.2f} s = {wall / base_wall:.1f}x the baseline (target <= 10x); "
          f"cpu {cpu:.2f} s = {cpu / base_cpu:.1f}x")
    print(f"  scalar fallbacks of the batched steps (point-steps): {fallback_text}")
    print(f"  per point (cpu): batched {cpu / evaluated * 1e3:.3f} ms, scalar path {s_cpu / s_points * 1e3:.3f} ms "
          f"({s_points} points) -> speed-up {(s_cpu / s_points) / (cpu / evaluated):.1f}x "
          f"(wall: {wall / evaluated * 1e3:.3f} ms vs {s_wall / s_points * 1e3:.3f} ms, "
          f"{(s_wall / s_points) / (wall / evaluated):.1f}x)")
    columns = floor.pop("columns")
    total = sum(seconds for name, seconds in floor.items() if not name.startswith("(not counted)"))
    print(f"  the output alone, no step computed ({evaluated} rows x {columns} columns): {total:.2f} s = "
          f"{total / base_wall:.1f}x the baseline ({total / wall:.0%} of the sweep)")
    for name, seconds in floor.items():
        print(f"    {name:<40} {seconds:6.2f} s  {seconds / base_wall:5.1f}x")
    return {"baseline_wall_s": base_wall, "baseline_cpu_s": base_cpu, "sweep_wall_s": wall, "sweep_cpu_s": cpu,
            "ratio_wall": wall / base_wall, "ratio_cpu": cpu / base_cpu,
            "speedup_cpu": (s_cpu / s_points) / (cpu / evaluated)}


def _design_spec(points: int) -> str:
    return textwrap.dedent(f"""
        name: bench-design
        steps: [design]
        set:
          scenarios:
            - {{name: bench, phi0: "0 deg", psi0: "0 deg", velocity: "0.3 m/s", duration: "10 s"}}
        montecarlo:
          samples: {points}
          seed: 1
          vary:
            scenarios.0.phi0: {{uniform: {{low: "-25 deg", high: "25 deg"}}}}
            scenarios.0.psi0: {{uniform: {{low: "-25 deg", high: "25 deg"}}}}
        """)


def _stacked_spec(points: int) -> str:
    return textwrap.dedent(f"""
        name: bench-stacked
        steps: [design]
        set:
          scenarios:
            - {{name: bench, drag: none, phi0: "0 deg", psi0: "0 deg", velocity: "0.2 m/s", duration: "10 s"}}
        montecarlo:
          samples: {points}
          seed: 3
          method: latin_hypercube
          vary:
            pipe.friction_coefficient: {{uniform: {{low: 0.6, high: 0.9}}}}
            robot.mass: {{uniform: {{low: "1.8 kg", high: "2.2 kg"}}}}
            spring.stiffness: {{uniform: {{low: "42 kN/m", high: "50 kN/m"}}}}
            scenarios.0.phi0: {{uniform: {{low: "-8 deg", high: "8 deg"}}}}
            scenarios.0.psi0: {{uniform: {{low: "-8 deg", high: "8 deg"}}}}
        """)


def _stacked_bench(points: int, scalar: bool) -> dict[str, float]:
    """The N-point Monte Carlo of the full design (stacked simulation) against its 1-point sweep, same run."""
    _timed_sweep(_plan(_stacked_spec(1)))  # the symbolic model and first-use imports out of the timing
    one_wall, one_cpu, _ = _timed_sweep(_plan(_stacked_spec(1)))
    wall, cpu, evaluated = _timed_sweep(_plan(_stacked_spec(points)))
    print(f"\nfull design incl. the simulation, {evaluated}-point Monte Carlo (one 10 s scenario a point), serial")
    print(f"  1-point sweep: wall {one_wall:.2f} s, cpu {one_cpu:.2f} s")
    print(f"  {evaluated}-point sweep (stacked simulation): wall {wall:.2f} s = {wall / one_wall:.2f}x the 1-point "
          f"sweep (target <= 8x); cpu {cpu:.2f} s = {cpu / one_cpu:.2f}x")
    out = {"one_wall_s": one_wall, "one_cpu_s": one_cpu, "wall_s": wall, "cpu_s": cpu,
           "ratio_wall": wall / one_wall, "ratio_cpu": cpu / one_cpu}
    if scalar:
        s_wall, s_cpu, _ = _timed_sweep(_plan(_stacked_spec(points)), chunk_size=1)
        print(f"  the same {evaluated} points one at a time (scalar path): wall {s_wall:.2f} s, cpu {s_cpu:.2f} s "
              f"-> stacked speed-up {s_cpu / cpu:.2f}x (cpu)")
        out["scalar_cpu_s"] = s_cpu
    return out


def _time(plan, executor: str, workers: int) -> tuple[float, int]:
    folder = Path(tempfile.mkdtemp(prefix=f"sweep-bench-{executor}-"))
    try:
        start = time.perf_counter()
        outcome = run_sweep(plan, folder, executor=executor, workers=workers)
        return time.perf_counter() - start, outcome.evaluated
    finally:
        shutil.rmtree(folder, ignore_errors=True)


def _plan(spec_text: str):
    with tempfile.TemporaryDirectory() as tmp:
        path = Path(tmp) / "spec.yaml"
        path.write_text(spec_text, encoding="utf-8")
        return load_sweep_spec(path)


def _bench(title: str, make_spec, points: int, workers: int) -> dict[str, float]:
    """Wall rate for ``points``, and the marginal rate against a tiny run of the same executor.

    The marginal rate, (n - n0) / (t - t0), cancels the fixed start-up (pool or cluster start, worker
    imports, cache warm-up) and is the throughput a long sweep approaches. On a machine shared with
    other jobs both numbers are noisy: run it twice.
    """
    tiny, full = _plan(make_spec(2 * workers)), _plan(make_spec(points))
    _time(tiny, "serial", workers)  # first-use imports (pyarrow, matplotlib) out of the timing
    wall: dict[str, float] = {}
    marginal: dict[str, float] = {}
    print(f"\n{title}")
    for executor in ("serial", "processes", "dask"):
        t0, n0 = _time(tiny, executor, workers)
        t1, n1 = _time(full, executor, workers)
        wall[executor] = n1 / t1
        marginal[executor] = (n1 - n0) / (t1 - t0) if t1 > t0 and n1 > n0 else float("nan")
        print(f"  {executor:<9} {n1:5d} points in {t1:6.2f} s = {wall[executor]:7.1f} points/s "
              f"(ratio to serial {wall[executor] / wall['serial']:.2f}x) | without start-up "
              f"({t0 - n0 / marginal[executor]:.1f} s): {marginal[executor]:7.1f} points/s "
              f"(ratio {marginal[executor] / marginal['serial']:.2f}x)")
    return marginal


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--points", type=int, default=600, help="points of the spring sweep (default 600)")
    parser.add_argument("--design-points", type=int, default=8, help="points of the full-design sweep")
    parser.add_argument("--workers", type=int, default=2, help="processes / Dask workers (default 2)")
    parser.add_argument("--full", action="store_true", help="also run the 10,000-point spring sweep")
    parser.add_argument("--batch-points", type=int, default=10_000,
                        help="points of the batched power-chain sweep (default 10,000)")
    parser.add_argument("--scalar-points", type=int, default=200,
                        help="points of the scalar-path sample the batch is compared with (default 200)")
    parser.add_argument("--only-batch", action="store_true", help="run only the batched power-chain sweep")
    parser.add_argument("--stacked-points", type=int, default=64, help="points of the stacked-simulation sweep")
    parser.add_argument("--only-stacked", action="store_true", help="run only the stacked-simulation sweep")
    parser.add_argument("--stacked-scalar", action="store_true",
                        help="also time the stacked sweep's points one at a time")
    args = parser.parse_args()

    if args.only_stacked:
        _stacked_bench(args.stacked_points, args.stacked_scalar)
        return

    _batch_bench(args.batch_points, args.scalar_points)
    if args.only_batch:
        return

    rates = _bench(f"spring + power steps ({' -> '.join(s for s in STEP_ORDER if s in ('drag', 'spring'))}), "
                   f"{args.workers} workers", _spring_spec, args.points, args.workers)
    best = max(rates, key=rates.get)
    print(f"  10,000 points at the best marginal rate ({best}): {10_000 / rates[best]:.0f} s + start-up (extrapolated)")
    if args.full:
        for executor in ("serial", "processes"):
            seconds, points = _time(_plan(_spring_spec(10_000)), executor, args.workers)
            print(f"  10,000-point sweep, {executor}: {points} points in {seconds:.1f} s")

    simulation = [s for s in STEP_ORDER if s in SIMULATION_STEPS]
    if simulation:
        design = _bench(f"full design incl. {simulation[0]}, {args.design_points} Monte Carlo points",
                        _design_spec, args.design_points, args.workers)
        target = design["processes"] / design["serial"]
        print(f"  processes speed-up {target:.2f}x (target >= 1.7x on 2 cores)")
    else:
        print(f"\nfull design with simulation: skipped, no simulation step registered (steps: {', '.join(STEP_ORDER)})")


if __name__ == "__main__":
    main()
