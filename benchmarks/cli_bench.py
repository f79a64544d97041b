"""Benchmark of the command line's start-up and of a cold design.

Run: ``python benchmarks/cli_bench.py [--rounds 7] [--skip-cold] [--cold-repeat 1]``. Every time is the wall
time of a fresh process; each ratio is against a baseline measured in the same run:

* ``inpipe --help`` / ``python -c "import typer"`` (target <= 3), best of ``--rounds`` alternating runs;
* ``inpipe config validate`` / the same baseline (target <= 3), with a warm units cache (what every run after
  the first one sees);
* a cold ``inpipe design`` / a cold ``inpipe derive`` (target <= 3): each in its own empty ``INPIPE_CACHE_DIR``
  (the symbolic derivation, every step and the report from scratch), with the design's per-step breakdown
  read from its progress lines (a step's time includes drawing its figures; the rest is the start-up and the
  report folder: PDF, PNG, CSV).

The CPU time of each process (user + system) is printed as well: on a shared machine it moves less than the
wall time. The package is byte-compiled first (its ``__pycache__`` folders, ignored by git), as ``pip install``
does: with ``PYTHONDONTWRITEBYTECODE`` set and no ``__pycache__``, every run would compile the package from source
while the baseline's Typer loads compiled.
"""

from __future__ import annotations

import argparse
import os
import re
import resource
import subprocess
import sys
import tempfile
import time
from pathlib import Path

ROOT = Path(__file__).resolve().parents[1]
_STEP_LINE = re.compile(r"^\[(\d+)/(\d+)\]\s+(\S+)\s+(computed|cached)\s+([\d.]+) s$")


def _inpipe() -> list[str]:
    script = Path(sys.executable).with_name("inpipe")
    return [str(script)] if script.is_file() else [sys.executable, "-m", "inpipe_design"]


def _env(cache: Path) -> dict[str, str]:
    path = os.environ.get("PYTHONPATH", "")
    return {**os.environ, "INPIPE_CACHE_DIR": str(cache), "MPLBACKEND": "Agg",
            "PYTHONPATH": f"{ROOT}{os.pathsep}{path}" if path else str(ROOT)}


def _compile_package() -> None:
    """Byte-compile the package once, as an installed one is (the baseline's Typer is)."""
    env = {key: value for key, value in os.environ.items() if key != "PYTHONDONTWRITEBYTECODE"}
    subprocess.run([sys.executable, "-m", "compileall", "-q", str(ROOT / "inpipe_design")], env=env, check=True)


def _run(argv: list[str], env: dict[str, str], cwd: Path) -> tuple[float, float, subprocess.CompletedProcess]:
    """(wall s, CPU s of the child, the finished process)."""
    before = resource.getrusage(resource.RUSAGE_CHILDREN)
    start = time.perf_counter()
    done = subprocess.run(argv, env=env, cwd=cwd, capture_output=True, text=True)
    wall = time.perf_counter() - start
    after = resource.getrusage(resource.RUSAGE_CHILDREN)
    cpu = (after.ru_utime - before.ru_utime) + (after.ru_stime - before.ru_stime)
    if done.returncode not in (0, 1):
        raise SystemExit(f"{' '.join(argv)} failed ({done.returncode}):\n{done.stderr}")
    return wall, cpu, done


# A Typer app whose `config validate` has the options of inpipe's and does nothing: what Typer itself costs to
# parse them (Typer >= 0.25 coerces every non-flag option through a pydantic TypeAdapter). Information only.
_TYPER_FLOOR = """
from pathlib import Path
from typing import Annotated
import typer
app, group = typer.Typer(add_completion=False), typer.Typer()
@app.callback()
def root(version: Annotated[bool, typer.Option("--version")] = False) -> None:
    "root"
@group.command("validate")
def validate(config: Annotated[Path | None, typer.Argument()] = None,
             set_: Annotated[list[str] | None, typer.Option("--set")] = None,
             debug: Annotated[bool, typer.Option("--debug")] = False) -> None:
    "validate"
app.add_typer(group, name="config")
app()
"""


def startup(rounds: int, work: Path) -> dict[str, tuple[float, float]]:
    """Best wall and CPU time of each start-up command over ``rounds`` alternating runs."""
    cache = work / "startup-cache"
    env = _env(cache)
    floor = work / "typer_floor.py"
    floor.write_text(_TYPER_FLOOR, encoding="utf-8")
    commands = {
        'python -c "import typer"': [sys.executable, "-c", "import typer"],
        "inpipe --help": [*_inpipe(), "--help"],
        "inpipe config validate": [*_inpipe(), "config", "validate"],
        "(a no-op Typer config validate)": [sys.executable, str(floor), "config", "validate"],
    }
    _run(commands["inpipe config validate"], env, work)  # builds the units cache, as any first run does
    best = {name: (float("inf"), float("inf")) for name in commands}
    for _ in range(rounds):
        for name, argv in commands.items():
            wall, cpu, _ = _run(argv, env, work)
            best[name] = (min(best[name][0], wall), min(best[name][1], cpu))
    return best


def cold(work: Path, index: int) -> dict:
    """One cold derive and one cold design, each in its own empty cache."""
    derive_cache, design_cache = work / f"cold-derive-{index}", work / f"cold-design-{index}"
    derive_wall, derive_cpu, _ = _run([*_inpipe(), "derive", "--json"], _env(derive_cache), work)
    design_wall, design_cpu, done = _run([*_inpipe(), "design", "--out", str(work / f"report-{index}")],
                                         _env(design_cache), work)
    steps = {}
    for line in done.stderr.splitlines():
        match = _STEP_LINE.match(line.strip())
        if match:
            steps[match.group(3)] = (match.group(4), float(match.group(5)))
    return {"derive": (derive_wall, derive_cpu), "design": (design_wall, design_cpu), "steps": steps}


# The design command's work in a fresh process with an empty cache, timed per step and for the report folder in
# CPU seconds (and wall): what each part costs whatever else the machine is running.
_BREAKDOWN = """
import json, sys, time
from pathlib import Path
cpu0, wall0 = time.process_time(), time.perf_counter()
from inpipe_design.config import load_config
from inpipe_design.pipeline.cache import StepCache
from inpipe_design.pipeline.run import run_design
from inpipe_design.report.folder import write_report_folder
parts = {"start-up (imports, design file)": None}
config = load_config()
parts["start-up (imports, design file)"] = (time.process_time() - cpu0, time.perf_counter() - wall0)

class Clock:
    def start(self, name, index, total):
        self.cpu, self.wall = time.process_time(), time.perf_counter()
    def finish(self, name, index, total, *, cached, seconds):
        parts[name] = (time.process_time() - self.cpu, time.perf_counter() - self.wall)

run = run_design(config, cache=StepCache(), progress=Clock())
cpu, wall = time.process_time(), time.perf_counter()
write_report_folder(run, Path(sys.argv[1]))
parts["report folder (PDF, PNG, CSV)"] = (time.process_time() - cpu, time.perf_counter() - wall)
print(json.dumps(parts))
"""


def breakdown(work: Path, index: int) -> dict[str, tuple[float, float]]:
    """CPU and wall seconds of each part of a cold design, in a fresh process."""
    import json

    _, _, done = _run([sys.executable, "-c", _BREAKDOWN, str(work / f"breakdown-report-{index}")],
                      _env(work / f"breakdown-cache-{index}"), work)
    return json.loads(done.stdout.strip().splitlines()[-1])


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--rounds", type=int, default=7, help="alternating runs of each start-up command")
    parser.add_argument("--skip-cold", action="store_true", help="skip the cold design / cold derive runs")
    parser.add_argument("--cold-repeat", type=int, default=1, help="cold derive + design pairs (best kept)")
    args = parser.parse_args()

    _compile_package()
    with tempfile.TemporaryDirectory(prefix="inpipe-cli-bench-") as folder:
        work = Path(folder)
        best = startup(args.rounds, work)
        base_wall, base_cpu = best['python -c "import typer"']
        print(f"start-up, best of {args.rounds} (wall / CPU):")
        for name, (wall, cpu) in best.items():
            target = "; target <= 3" if name.startswith("inpipe") else ""
            ratio = "" if name.startswith("python") else \
                f"   ratio {wall / base_wall:5.2f} (CPU {cpu / base_cpu:5.2f}{target})"
            print(f"  {name:<32} {wall:7.3f} s / {cpu:7.3f} s{ratio}")
        if args.skip_cold:
            return
        runs = [cold(work, i) for i in range(args.cold_repeat)]
        run = min(runs, key=lambda r: r["design"][0] / r["derive"][0])
        (derive_wall, derive_cpu), (design_wall, design_cpu) = run["derive"], run["design"]
        print()
        print(f"cold runs (empty INPIPE_CACHE_DIR), best ratio of {len(runs)} pair(s) (wall / CPU):")
        print(f"  inpipe derive --json         {derive_wall:7.2f} s / {derive_cpu:7.2f} s")
        print(f"  inpipe design                {design_wall:7.2f} s / {design_cpu:7.2f} s   ratio "
              f"{design_wall / derive_wall:5.2f} (CPU {design_cpu / derive_cpu:5.2f}; target <= 3)")
        print("  design breakdown (wall; a step includes drawing its figures):")
        for name, (how, seconds) in run["steps"].items():
            print(f"    {name:<12} {how:<8} {seconds:7.2f} s  {seconds / design_wall:6.1%}")
        rest = design_wall - sum(seconds for _, seconds in run["steps"].values())
        print(f"    {'start-up and report folder (PDF, PNG, CSV)':<42} {rest:7.2f} s  {rest / design_wall:6.1%}")
        parts = breakdown(work, 0)
        total_cpu = sum(cpu for cpu, _ in parts.values())
        print(f"  the same work in one process, CPU / wall (CPU total {total_cpu:.2f} s, "
              f"{total_cpu / derive_cpu:.2f}x the cold derive's CPU):")
        for name, (cpu, wall) in parts.items():
            print(f"    {name:<34} {cpu:7.2f} s / {wall:7.2f} s  {cpu / total_cpu:6.1%} of the CPU")


if __name__ == "__main__":
    main()
