"""Output folders: nothing the tool did not write is deleted or overwritten, and output paths are checked
before any computing."""

from __future__ import annotations

import os
import time
from pathlib import Path

import pytest

from inpipe_design.config import load_config
from inpipe_design.errors import ConfigError
from inpipe_design.report.output import ASIDE_MARKER, BUILDING_MARKER, stale_partials, swapped_folder


def _aged(path: Path) -> Path:
    old = time.time() - 3600
    os.utime(path, (old, old))
    return path


def test_a_users_dot_old_folder_is_not_taken_for_an_orphan_of_the_swap(tmp_path):
    own = tmp_path / ".paper-robot.old-backup"
    own.mkdir()
    (own / "notes.txt").write_text("mine")
    lookalike = tmp_path / ".paper-robot.old-abcd1234"  # the swap's name pattern, but no marker
    lookalike.mkdir()
    (lookalike / "notes.txt").write_text("also mine")
    _aged(lookalike)
    with swapped_folder(tmp_path / "paper-robot") as building:
        (building / "results.json").write_text("{}")
    assert (own / "notes.txt").read_text() == "mine"
    assert (lookalike / "notes.txt").read_text() == "also mine"
    assert sorted(p.name for p in (tmp_path / "paper-robot").iterdir()) == ["results.json"]


def test_an_orphan_the_swap_left_aside_is_restored(tmp_path):
    orphan = tmp_path / ".report.old-x1y2z3w4"
    orphan.mkdir()
    (orphan / "results.json").write_text("previous")
    (orphan / ASIDE_MARKER).write_text("")
    from inpipe_design.report.output import _restore_orphaned

    _restore_orphaned(tmp_path / "report")
    assert (tmp_path / "report" / "results.json").read_text() == "previous"
    assert not (tmp_path / "report" / ASIDE_MARKER).exists()


def test_a_users_dot_partial_folder_is_not_a_stale_partial(tmp_path):
    target = tmp_path / "paper-robot"
    for name in (".paper-robot.partial-v2", ".paper-robot.partial-abcd1234"):
        folder = tmp_path / name
        folder.mkdir()
        (folder / "report.pdf").write_bytes(b"%PDF")
        _aged(folder)
    assert stale_partials(target) == []
    with swapped_folder(target) as building:
        (building / "a.txt").write_text("new")
    assert (tmp_path / ".paper-robot.partial-v2" / "report.pdf").exists()
    assert (tmp_path / ".paper-robot.partial-abcd1234" / "report.pdf").exists()
    assert not (target / BUILDING_MARKER).exists()


@pytest.mark.parametrize("name", [".paper-robot.partial-v2", ".x.old-1", ".staging-abc"])
def test_a_design_name_of_the_writers_working_folders_is_refused(name):
    with pytest.raises(ConfigError, match="working folders"):
        load_config(None, [f"name={name}"])


REPO = Path(__file__).resolve().parents[1]
PAPER = REPO / "configs" / "paper.yaml"


def _optimize_spec(tmp_path: Path, verify: object = ("spring",)) -> Path:
    import yaml

    path = tmp_path / "spec.yaml"
    path.write_text(yaml.safe_dump({
        "base": str(PAPER), "set": {"robot.traction_per_wheel": "6 N"},
        "variables": {"spring.stiffness": {"low": "20 kN/m", "high": "80 kN/m"}},
        "objective": {"minimize": "spring.stiffness_chosen_N_per_m"}, "constraints": ["spring.rolling_margin"],
        "steps": ["spring"], "verify": list(verify) if verify != "none" else "none", "method": "slsqp"},
        sort_keys=False), encoding="utf-8")
    return path


@pytest.fixture
def no_search(monkeypatch):
    """Fail the test if the optimizer's search starts (the output folder must be refused before it)."""
    def refuse(*args, **kwargs):
        raise AssertionError("the search ran before the output folder was checked")

    monkeypatch.setattr("inpipe_design.optimize.runner.run_optimizer", refuse)


def test_optimize_does_not_replace_a_users_files_in_its_out_folder(cli, tmp_path, no_search):
    out = tmp_path / "mine"
    out.mkdir()
    (out / "optimized.yaml").write_text("my own design\n")
    (out / "history.csv").write_text("my,own\n")
    result = cli("optimize", _optimize_spec(tmp_path), "--out", out)
    assert result.exit_code == 2, result.stdout + result.stderr
    assert f"--out {out}" in result.stderr and "not an inpipe optimize folder" in result.stderr
    assert (out / "optimized.yaml").read_text() == "my own design\n"
    assert (out / "history.csv").read_text() == "my,own\n"


@pytest.mark.parametrize("out", ["/proc/inpipe-x", "/proc/inpipe-x/y"])
def test_optimize_into_a_folder_that_cannot_be_written_fails_before_the_search(cli, tmp_path, no_search, out):
    result = cli("optimize", _optimize_spec(tmp_path), "--out", out)
    assert result.exit_code == 2, result.stdout + result.stderr
    assert result.stderr.strip().splitlines() == [result.stderr.strip()]
    assert f"--out {out}: cannot write there" in result.stderr


def test_optimize_killed_while_writing_leaves_the_previous_results_whole(cli, tmp_path, monkeypatch):
    out = tmp_path / "out"
    spec = _optimize_spec(tmp_path, verify="none")
    assert cli("optimize", spec, "--out", out).exit_code == 0
    with (out / "optimized.yaml").open("a") as stream:
        stream.write("# the previous run's optimum\n")
    before = {p.name: p.read_bytes() for p in out.iterdir() if p.is_file()}

    def killed(*args, **kwargs):
        raise KeyboardInterrupt  # stands for SIGKILL during the verify run: nothing after this point runs

    # the new optimum is written, then the run dies before the comparison: the folder is the previous one
    monkeypatch.setattr("inpipe_design.optimize.runner.comparison_rows", killed)
    assert cli("optimize", spec, "--out", out).exit_code == 130
    assert {p.name: p.read_bytes() for p in out.iterdir() if p.is_file()} == before
    assert sorted(p.name for p in tmp_path.iterdir() if p.name.startswith(".")) == []


def test_json_tells_an_infinite_value_from_a_missing_one():
    import json
    import math

    from inpipe_design.report.output import dumps_json

    document = json.loads(dumps_json({"upper": math.inf, "lower": -math.inf, "missing": math.nan,
                                      "listed": [1.0, math.inf]}))
    assert document == {"upper": "inf", "lower": "-inf", "missing": None, "listed": [1.0, "inf"]}


def test_the_pid_documents_infinite_gain_margin_is_inf_not_null(cli):
    import json

    data = json.loads(cli("pid", "--json").stdout)
    found = []

    def walk(node, path=""):
        if isinstance(node, dict):
            for key, value in node.items():
                walk(value, f"{path}.{key}")
        elif isinstance(node, list):
            for index, value in enumerate(node):
                walk(value, f"{path}[{index}]")
        elif "gain_margin" in path and node in ("inf", "-inf"):
            found.append(path)

    walk(data)
    assert found  # the PID loop's gain margin without a phase crossover reads as infinite


def test_out_as_a_link_to_a_report_elsewhere_replaces_that_report_and_keeps_the_link(tmp_path):
    elsewhere = tmp_path / "elsewhere" / "report"
    with swapped_folder(elsewhere) as building:
        (building / "a.txt").write_text("old")
    link = tmp_path / "here" / "link"
    link.parent.mkdir()
    link.symlink_to(elsewhere, target_is_directory=True)
    with swapped_folder(link) as building:
        (building / "a.txt").write_text("new")
    assert link.is_symlink() and (link / "a.txt").read_text() == "new"
    assert (elsewhere / "a.txt").read_text() == "new"
    assert sorted(p.name for p in link.parent.iterdir()) == ["link"]
    assert sorted(p.name for p in elsewhere.parent.iterdir()) == ["report"]


def test_a_step_command_does_not_write_into_a_folder_of_the_users_own_files(cli, tmp_path, monkeypatch):
    mine = tmp_path / "mine"
    mine.mkdir()
    (mine / "drag.json").write_text("my own notes\n")
    monkeypatch.setattr("inpipe_design.pipeline.design.run_until", _never)
    result = cli("drag", "--out", mine)
    assert result.exit_code == 2 and "holds files this toolkit did not write" in result.stderr
    assert (mine / "drag.json").read_text() == "my own notes\n"
    monkeypatch.undo()
    ours = tmp_path / "ours"
    assert cli("drag", "--out", ours).exit_code == 0
    assert cli("drag", "--out", ours).exit_code == 0  # a folder it wrote is written again
    assert (ours / ".inpipe-output").is_file() and (ours / "drag.json").is_file()


def _never(*args, **kwargs):
    raise AssertionError("computed before the output folder was checked")


@pytest.fixture
def immutable_folder(tmp_path):
    """A folder with the immutable attribute (chattr +i; root on ext4 and the like), removed again afterwards."""
    import shutil
    import subprocess

    folder = tmp_path / "immutable"
    folder.mkdir()
    (folder / ".inpipe-optimize").write_text("")  # an earlier results folder: only the attribute stops the run
    chattr = shutil.which("chattr")
    if chattr is None or subprocess.run([chattr, "+i", str(folder)], capture_output=True).returncode != 0:
        pytest.skip("chattr +i is not available here")
    try:
        yield folder
    finally:
        subprocess.run([chattr, "-i", str(folder)], capture_output=True)


def test_optimize_into_an_immutable_folder_fails_before_the_search(cli, tmp_path, no_search, immutable_folder):
    result = cli("optimize", _optimize_spec(tmp_path), "--out", immutable_folder)
    assert result.exit_code == 2, result.stdout + result.stderr
    assert f"--out {immutable_folder}: cannot write there" in result.stderr


def test_a_swap_leaves_no_marker_in_the_new_folder_and_the_old_one_is_gone(tmp_path):
    target = tmp_path / "report"
    for text in ("old", "new"):
        with swapped_folder(target) as building:
            (building / "a.txt").write_text(text)
    assert sorted(p.name for p in target.iterdir()) == ["a.txt"] and (target / "a.txt").read_text() == "new"
    assert sorted(p.name for p in tmp_path.iterdir()) == ["report"]
