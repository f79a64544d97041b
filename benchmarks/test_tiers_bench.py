"""Benchmark of the two test tiers (docs/conventions.md, "Tests"): their test counts and wall times.

Run: ``python benchmarks/test_tiers_bench.py [--skip-whole] [--warm]``. Each tier runs in a fresh process from the
checkout, as a developer (everyday tier) and CI (whole suite) run it:

* the everyday tier, ``python -m pytest -m "not slow" -q`` (budget 180 s, at least 85 % of the tests);
* the whole suite, ``python -m pytest -q`` (the README's command, budget 720 s).

Each time is also given as a ratio against a baseline measured in the same run: collecting every test without
running one (``python -m pytest --collect-only -q``), the floor of any pytest run of this suite. Every run gets
its own empty ``INPIPE_CACHE_DIR`` and, unless ``--warm``, its own empty pytest cache folder, so the symbolic
model is derived once inside each tier as on a fresh CI clone (``--warm`` keeps the checkout's
``.pytest_cache``, as on a developer's machine after the first run).
"""

from __future__ import annotations

import argparse
import os
import re
import subprocess
import sys
import tempfile
import time
from pathlib import Path

ROOT = Path(__file__).resolve().parents[1]
_COLLECTED = re.compile(r"(\d+)(?:/(\d+))? tests? collected")
_SUMMARY = re.compile(r"=+ (.*) in [\d.]+s")


def _run(arguments: list[str], work: Path, warm: bool) -> tuple[float, subprocess.CompletedProcess]:
    cache = Path(tempfile.mkdtemp(dir=work))
    env = {**os.environ, "INPIPE_CACHE_DIR": str(cache / "inpipe"), "MPLBACKEND": "Agg"}
    extra = [] if warm else ["-o", f"cache_dir={cache / 'pytest'}"]
    start = time.perf_counter()
    done = subprocess.run([sys.executable, "-m", "pytest", *arguments, *extra], cwd=ROOT, env=env,
                          capture_output=True, text=True)
    return time.perf_counter() - start, done


def _count(text: str) -> tuple[int, int]:
    """(selected, collected) from ``pytest --collect-only -q`` output."""
    for line in reversed(text.splitlines()):
        found = _COLLECTED.search(line)
        if found:
            selected = int(found.group(1))
            return selected, int(found.group(2) or selected)
    raise SystemExit(f"no test count in:\n{text[-2000:]}")


def _summary(text: str) -> str:
    for line in reversed(text.splitlines()):
        found = _SUMMARY.search(line.strip())
        if found:
            return found.group(1)
    return text.strip().splitlines()[-1] if text.strip() else "(no output)"


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--skip-whole", action="store_true", help="time the everyday tier only")
    parser.add_argument("--warm", action="store_true", help="keep the checkout's pytest cache (derived model)")
    args = parser.parse_args()
    with tempfile.TemporaryDirectory() as folder:
        work = Path(folder)
        collect_s, collected = _run(["--collect-only", "-q"], work, True)
        _, everyday_count = _run(["--collect-only", "-q", "-m", "not slow"], work, True)
        total = _count(collected.stdout)[0]
        everyday = _count(everyday_count.stdout)[0]
        print(f"tests: {total}; everyday tier {everyday} ({everyday / total:.1%}, target >= 85 %), "
              f"slow {total - everyday}")
        print(f"baseline: collecting every test {collect_s:.1f} s")
        rows = [("everyday tier", ["-m", "not slow", "-q"], 180.0)]
        if not args.skip_whole:
            rows.append(("whole suite", ["-q"], 720.0))
        for name, arguments, budget in rows:
            seconds, done = _run(arguments, work, args.warm)
            print(f"{name}: {seconds:.1f} s ({seconds / collect_s:.1f}x the collection; budget {budget:.0f} s: "
                  f"{seconds / budget:.2f} of it), exit {done.returncode}: {_summary(done.stdout)}")


if __name__ == "__main__":
    main()
