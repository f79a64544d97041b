"""Hardening of the outputs (issue: hardening): step-cache integrity, the report marker, paths that cannot be
written, stale partial folders."""

from __future__ import annotations

import os
import subprocess
import sys
import time
from pathlib import Path

import pytest

from inpipe_design.config import load_config
from inpipe_design.pipeline.cache import StepCache
from inpipe_design.pipeline.run import run_design
from inpipe_design.report.folder import REPORT_MARKER
from inpipe_design.report.output import BUILDING_MARKER, stale_partials, swapped_folder


def test_a_flipped_byte_in_a_step_cache_entry_is_a_rebuild_not_a_use(tmp_path):
    config = load_config()
    cache = StepCache(tmp_path / "steps")
    first = run_design(config, cache=cache, steps=["spring"], draw_figures=False)
    expected = first.results["spring"].summary["stiffness_required_N_per_m"]
    (entry,) = sorted((tmp_path / "steps").glob("spring-*.npz"))
    data = bytearray(entry.read_bytes())
    # Flip one byte inside the body (after the checksum line): a float's mantissa, say.
    position = data.index(b"\n") + len(data) // 2
    data[position] ^= 0x01
    entry.write_bytes(bytes(data))
    again = run_design(config, cache=cache, steps=["spring"], draw_figures=False)
    assert not again.records["spring"].cache_hit
    assert again.results["spring"].summary["stiffness_required_N_per_m"] == expected
    # The rebuilt entry is whole again and used by the next run.
    third = run_design(config, cache=cache, steps=["spring"], draw_figures=False)
    assert third.records["spring"].cache_hit


def _run(args, cwd, cache):
    env = {**os.environ, "INPIPE_CACHE_DIR": str(cache), "MPLBACKEND": "Agg"}
    return subprocess.run([sys.executable, "-m", "inpipe_design", *args], cwd=cwd, env=env, capture_output=True,
                          text=True, timeout=600)


def _one_line_error(proc):
    assert proc.returncode == 2, proc.stderr
    assert "Traceback" not in proc.stderr
    assert len(proc.stderr.strip().splitlines()) == 1, proc.stderr


def test_out_and_junit_paths_that_cannot_be_written_are_bad_input(tmp_path):
    cache = tmp_path / "cache"
    proc = _run(["spring", "--out", "/proc/x"], tmp_path, cache)
    _one_line_error(proc)
    assert "--out /proc/x" in proc.stderr
    proc = _run(["check", "--junit", "/proc/x/j.xml", "-q"], tmp_path, cache)
    _one_line_error(proc)
    assert "--junit /proc/x/j.xml" in proc.stderr


def test_the_report_writer_replaces_only_its_own_folders(tmp_path):
    from inpipe_design.errors import ConfigError
    from inpipe_design.report.folder import write_report_folder

    run = run_design(load_config(), steps=["drag"])
    foreign = tmp_path / "photos"
    foreign.mkdir()
    (foreign / "holiday.jpg").write_bytes(b"\xff\xd8")
    with pytest.raises(ConfigError, match="not an inpipe report"):
        write_report_folder(run, foreign, pdf=False)
    assert (foreign / "holiday.jpg").exists()
    ours = tmp_path / "report"
    write_report_folder(run, ours, pdf=False)
    assert (ours / REPORT_MARKER).is_file()
    write_report_folder(run, ours, pdf=False)  # an earlier report of ours is replaced


def test_out_dot_inside_a_report_folder_is_bad_input(tmp_path):
    cache = tmp_path / "cache"
    report = tmp_path / "report"
    report.mkdir()
    (report / REPORT_MARKER).write_text("marker\n")
    proc = _run(["design", "--out", ".", "-q"], report, cache)
    _one_line_error(proc)
    assert "--out ." in proc.stderr
    assert (report / REPORT_MARKER).exists()


def test_stale_partial_folders_of_killed_runs_are_cleaned_up(tmp_path):
    target = tmp_path / "report"
    stale = tmp_path / ".report.partial-k1lled00"
    stale.mkdir()
    (stale / "results.json").write_text("{}")
    (stale / BUILDING_MARKER).write_text("")
    old = time.time() - 3600
    os.utime(stale, (old, old))
    assert stale_partials(target) == [stale]
    with swapped_folder(target) as building:
        (building / "a.txt").write_text("new")
        # A partial of a running writer (this one) is not touched.
        assert building.exists()
    assert not stale.exists()
    assert sorted(p.name for p in tmp_path.iterdir()) == ["report"]
    assert Path(target / "a.txt").read_text() == "new"
