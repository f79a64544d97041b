"""What-if runs: ``inpipe design --set ...`` without ``--out`` gets a folder of its own.

Expected: the folder is ``reports/<name>--<short hash of the overrides>/`` (the same overrides give the same
folder, whatever their order; other overrides another one), it is printed, and the baseline ``reports/<name>/``
written before is left byte for byte as it was. The runs are of the contract design (tests/conftest.py); each writes
a whole report, so the module is in the slow tier.
"""

from __future__ import annotations

import json
import re
from pathlib import Path

import pytest
from typer.testing import CliRunner

from inpipe_design.cli.main import app

# Overrides that only the battery step reads: the other steps come from the session's shared step cache.
CURRENT = "battery.electronics_current=0.2 A"
CASE = "battery.case_height=75 mm"


pytestmark = pytest.mark.slow


@pytest.fixture
def shared(shared_cache, contract_design_run, monkeypatch, tmp_path):
    monkeypatch.chdir(tmp_path)
    return tmp_path


@pytest.fixture
def design(contract_design):
    return contract_design


def _run(*args):
    return CliRunner().invoke(app, [str(a) for a in args])


def _snapshot(folder: Path) -> dict[str, bytes]:
    return {p.name: p.read_bytes() for p in sorted(folder.iterdir())}


def test_what_if_runs_never_replace_the_baseline(shared, design):
    baseline = _run("design", design, "-q")
    assert baseline.exit_code in (0, 1), baseline.output
    base_folder = shared / "reports" / "contract-robot"
    before = _snapshot(base_folder)

    what_if = _run("design", design, "--set", CURRENT, "--set", CASE)
    assert what_if.exit_code in (0, 1), what_if.output
    folders = sorted(p.name for p in (shared / "reports").iterdir())
    assert len(folders) == 2 and "contract-robot" in folders
    other = next(name for name in folders if name != "contract-robot")
    assert re.fullmatch(r"contract-robot--[0-9a-f]{6,12}", other)
    assert f"reports/{other}" in what_if.stdout + what_if.stderr  # the folder is printed
    assert _snapshot(base_folder) == before  # the baseline is untouched
    document = json.loads((shared / "reports" / other / "results.json").read_text())
    assert document["overrides"] == {"battery.electronics_current": "0.2 A", "battery.case_height": "75 mm"}

    # the same overrides in another order: the same what-if folder (replaced), still not the baseline
    again = _run("design", design, "-q", "--set", CASE, "--set", CURRENT)
    assert again.stdout.strip().endswith(str(Path("reports") / other / "report.pdf"))
    assert sorted(p.name for p in (shared / "reports").iterdir()) == folders
    # other overrides: another folder
    third = _run("design", design, "-q", "--set", CURRENT)
    assert len(list((shared / "reports").iterdir())) == 3, third.output
    assert _snapshot(base_folder) == before


def test_out_still_chooses_the_folder(shared, design):
    result = _run("design", design, "-q", "--set", CURRENT, "--out", shared / "mine")
    assert result.exit_code in (0, 1), result.output
    assert (shared / "mine" / "report.pdf").is_file()
    assert not (shared / "reports").exists()
