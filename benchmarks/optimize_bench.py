"""``inpipe optimize`` on the spring-anchor example vs one cold ``inpipe spring``, as wall-time ratios.

Both run as fresh processes (``python -m inpipe_design ...``: imports included, as a user sees them) in this
run, on this machine. Measured: the search with its output folder (``verify: none``) and, with ``--verify``,
the whole example as shipped (``verify: design``: the optimum through every step, simulation included).
Target of issue 16: the example at most 30x one cold ``inpipe spring``. Run:
``python benchmarks/optimize_bench.py [--verify] [--repeat N]``.
"""

from __future__ import annotations

import argparse
import os
import subprocess
import sys
import tempfile
import time
from pathlib import Path

import yaml

REPO = Path(__file__).resolve().parents[1]
EXAMPLE = REPO / "configs" / "optimize" / "spring_anchor.yaml"
TARGET_RATIO = 30.0


_ENV: dict[str, str] = {}


def _fresh_step_cache(folder: Path) -> None:
    """Every run of this benchmark gets a step cache of its own, empty but for the symbolic derivation (and its
    compiled kernels) and the units: no step of the optimum can come from an earlier run."""
    import shutil

    from inpipe_design.config.paths import cache_root

    root = folder / "cache"
    root.mkdir()
    for part in ("dynamics", "units"):
        if (cache_root() / part).is_dir():
            shutil.copytree(cache_root() / part, root / part)
    _ENV["INPIPE_CACHE_DIR"] = str(root)


def _wall(args: list[str], expect: tuple[int, ...] = (0,)) -> float:
    started = time.perf_counter()
    done = subprocess.run([sys.executable, "-m", "inpipe_design", *args], capture_output=True, text=True,
                          env={**os.environ, "MPLBACKEND": "Agg", **_ENV}, cwd=REPO)
    seconds = time.perf_counter() - started
    if done.returncode not in expect:
        raise SystemExit(f"inpipe {' '.join(args)} exited {done.returncode}:\n{done.stdout}\n{done.stderr}")
    return seconds


def _spec(folder: Path, verify: str) -> Path:
    raw = yaml.safe_load(EXAMPLE.read_text(encoding="utf-8"))
    raw["base"] = str(REPO / raw["base"])
    raw["verify"] = verify
    path = folder / f"spring_anchor_{verify}.yaml"
    path.write_text(yaml.safe_dump(raw, sort_keys=False), encoding="utf-8")
    return path


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--verify", action="store_true", help="also time the example with its verify: design run")
    parser.add_argument("--repeat", type=int, default=3, help="cold inpipe spring runs (the median is used)")
    args = parser.parse_args()
    with tempfile.TemporaryDirectory() as tmp:
        folder = Path(tmp)
        _fresh_step_cache(folder)
        _wall(["spring", "--json"])  # the step cache and the OS file cache as for any later run
        springs = sorted(_wall(["spring", "--json"]) for _ in range(args.repeat))
        spring = springs[len(springs) // 2]
        print(f"cold inpipe spring (median of {args.repeat} fresh processes): {spring:.2f} s")
        search = _wall(["optimize", str(_spec(folder, "none")), "--out", str(folder / "search"), "--json"])
        ratio = search / spring
        print(f"inpipe optimize spring_anchor (verify: none): {search:.2f} s = {ratio:.1f}x cold inpipe spring "
              f"(target <= {TARGET_RATIO:g}x: {'met' if ratio <= TARGET_RATIO else 'NOT met'})")
        if args.verify:
            whole = _wall(["optimize", str(_spec(folder, "design")), "--out", str(folder / "whole"), "--json"])
            ratio = whole / spring
            print(f"inpipe optimize spring_anchor (verify: design, as shipped): {whole:.2f} s = {ratio:.1f}x cold "
                  f"inpipe spring (target <= {TARGET_RATIO:g}x: {'met' if ratio <= TARGET_RATIO else 'NOT met'})")


if __name__ == "__main__":
    main()
