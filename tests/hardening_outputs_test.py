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
