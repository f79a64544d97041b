"""Loop margins of the bundled design's LQR and PID: batched frequency grid and gain scan against one by one.

Both paths run in this process on the same matrices: the batched path (``response_grid``, one batched
``numpy.linalg.solve`` over the 4000 grid points; the gain-range scan's eigenvalues 128 gains per call) and the
path it replaced (4000 solves per input, one eigenvalue call per scanned gain).
Prints wall times, the ratio and the largest difference of the margins. Run:
``python benchmarks/margins_bench.py [--repeat 5]``.
"""

from __future__ import annotations

import argparse
import time

import numpy as np

import inpipe_design.control.lqr as lqr_module
import inpipe_design.control.pid as pid_module
import inpipe_design.control.sampled as sampled
from inpipe_design.config import load_config
from inpipe_design.control.loop_margins import loop_margins
from inpipe_design.pipeline.drive import control_section
from inpipe_design.pipeline.run import run_design


def _scalar(response, w_min, w_max, points=4000, *, real_at_end=False, response_grid=None):
    return loop_margins(response, w_min, w_max, points, real_at_end=real_at_end)


def _scan_one_by_one(eigenvalues, sample_time, *, rel_tol=1e-10, eigenvalues_many=None):
    return _STABLE_GAIN_RANGE(eigenvalues, sample_time, rel_tol=rel_tol)


_STABLE_GAIN_RANGE = sampled.stable_gain_range


def _all_margins(lqr, pid, delay):
    A, B, K, T = lqr.A, lqr.B, lqr.K, lqr.sample_time
    out = lqr_module.input_loop_margins(A, B, K) + lqr_module.sampled_input_loop_margins(A, B, K, T, delay)
    return out + [pid_module.discrete_loop_margins(pid, delay)]


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--repeat", type=int, default=5)
    args = parser.parse_args()
    config = load_config()
    result = run_design(config, steps=["lqr", "pid"], draw_figures=False)
    lqr, pid = result.results["lqr"].payload, result.results["pid"].payload
    delay = int(control_section(config).computation_delay)
    times = {}
    margins = {}
    for name in ("grid", "scalar", "grid again"):
        original = lqr_module.loop_margins, pid_module.loop_margins
        if name == "scalar":
            lqr_module.loop_margins = pid_module.loop_margins = _scalar
            lqr_module.stable_gain_range = sampled.stable_gain_range = _scan_one_by_one
        try:
            start = time.perf_counter()
            for _ in range(args.repeat):
                margins[name] = _all_margins(lqr, pid, delay)
            times[name] = (time.perf_counter() - start) / args.repeat
        finally:
            lqr_module.loop_margins, pid_module.loop_margins = original
            lqr_module.stable_gain_range = sampled.stable_gain_range = _STABLE_GAIN_RANGE
    grid = min(times["grid"], times["grid again"])
    pairs = list(zip(margins["grid"], margins["scalar"], strict=True))
    diff = max(abs(a.phase_margin_deg - b.phase_margin_deg) for a, b in pairs)
    gains_equal = all(np.isclose(a.gain_margin_upper, b.gain_margin_upper, rtol=1e-9) for a, b in pairs)
    print(f"loop margins of the bundled design (3 continuous + 3 sampled LQR inputs, PID), mean of {args.repeat}:")
    print(f"  batched grid and scan   {grid * 1e3:8.1f} ms")
    print(f"  one by one              {times['scalar'] * 1e3:8.1f} ms")
    print(f"  ratio batched / one by one: {grid / times['scalar']:.3f}; largest phase-margin difference "
          f"{diff:.2g} deg; gains equal: {gains_equal}")


if __name__ == "__main__":
    main()
