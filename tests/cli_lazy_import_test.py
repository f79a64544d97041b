"""The CLI starts without its heavy dependencies (issue 14): checked on ``sys.modules`` of a fresh interpreter."""

from __future__ import annotations

import inspect
import json
import os
import subprocess
import sys
from pathlib import Path

import pytest
import typer

from inpipe_design.cli import main as cli_main

ROOT = Path(__file__).resolve().parents[1]
HEAVY = ("sympy", "matplotlib", "pandas", "scipy.signal", "dask")
#: Not needed to list the commands or to validate a design file either.
NOT_FOR_CONFIG = (*HEAVY, "scipy", "numpy", "pint")


def _loaded_after(code: str, tmp_path: Path) -> list[str]:
    """Top modules (and scipy.signal) in ``sys.modules`` after ``code`` ran in a fresh interpreter."""
    probe = (
        "import json, sys\n"
        f"{code}\n"
        "names = set(sys.modules)\n"
        "print('@@' + json.dumps(sorted(names)))\n"
    )
    env = {**os.environ, "PYTHONPATH": str(ROOT), "INPIPE_CACHE_DIR": str(tmp_path / "cache")}
    done = subprocess.run([sys.executable, "-c", probe], capture_output=True, text=True, timeout=120, env=env,
                          cwd=tmp_path)
    assert done.returncode == 0, done.stderr
    line = next(line for line in done.stdout.splitlines() if line.startswith("@@"))
    return json.loads(line[2:])


def _invoke(argv: list[str]) -> str:
    return ("import inpipe_design.cli.main as m\n"
            f"sys.argv = {['inpipe', *argv]!r}\n"
            "try:\n    m.main()\nexcept SystemExit as exc:\n    assert exc.code in (0, None), exc.code\n")


def test_importing_the_cli_loads_no_heavy_module(tmp_path):
    loaded = _loaded_after("import inpipe_design.cli.main", tmp_path)
    assert [name for name in HEAVY if name in loaded] == []


def test_help_loads_no_heavy_module_and_no_command_module(tmp_path):
    loaded = _loaded_after(_invoke(["--help"]), tmp_path)
    assert [name for name in NOT_FOR_CONFIG if name in loaded] == []
    assert [name for name in loaded if name.startswith("inpipe_design.cli.") and name.endswith("_cmd")] == []


def test_config_validate_loads_neither_numpy_nor_pint(tmp_path):
    # pint's facts come from the units cache after the first run; the first run of this one builds that cache.
    _loaded_after(_invoke(["config", "validate"]), tmp_path)
    loaded = _loaded_after(_invoke(["config", "validate"]), tmp_path)
    assert [name for name in NOT_FOR_CONFIG if name in loaded] == []


#: Command modules whose own import stays light, so that ``inpipe <command> --help`` is quick as well.
LIGHT_COMMANDS = ("spring", "drag", "motor", "battery", "pid", "lqr", "derive", "simulate", "design", "check",
                  "config", "network")


def test_command_modules_import_their_heavy_modules_when_they_run(tmp_path):
    imports = "\n".join(f"import inpipe_design.cli.{name}_cmd" for name in LIGHT_COMMANDS)
    loaded = _loaded_after(imports, tmp_path)
    assert [name for name in (*HEAVY, "scipy", "pint") if name in loaded] == []


def _first_paragraph(text: str) -> str:
    return " ".join(inspect.cleandoc(text).split("\n\n")[0].split())


@pytest.mark.parametrize("name", list(cli_main.COMMANDS))
def test_each_command_listed_with_its_docstring_and_loadable(name):
    target = cli_main.load_command(name)
    if isinstance(target, typer.Typer):
        doc = target.info.help
    else:
        doc = target.__doc__
    assert _first_paragraph(doc) == cli_main.COMMANDS[name][1]


def test_help_lists_every_command_and_runs_one(tmp_path):
    from typer.testing import CliRunner

    runner = CliRunner()
    listing = runner.invoke(cli_main.app, ["--help"], terminal_width=200)
    assert listing.exit_code == 0
    for name in cli_main.COMMANDS:
        assert f" {name} " in listing.output
    validated = runner.invoke(cli_main.app, ["config", "validate"])
    assert validated.exit_code == 0, validated.output
    assert "valid" in validated.output


def test_a_mistyped_command_suggests_the_right_one():
    from typer.testing import CliRunner

    result = CliRunner().invoke(cli_main.app, ["sprng"])
    assert result.exit_code == 2
    assert "spring" in result.output


#: What a sweep of the algebraic steps never needs: the simulation's, the controllers' and the statistics' libraries
#: (about 0.9 s of start-up, imported through the step registry before the registry deferred them).
NOT_FOR_ALGEBRAIC_SWEEPS = ("sympy", "matplotlib", "dask", "scipy.signal", "scipy.integrate", "scipy.linalg",
                            "scipy.stats", "scipy.optimize")


@pytest.mark.slow
def test_a_sweep_of_the_algebraic_steps_loads_no_simulation_or_control_library(tmp_path, paper_path):
    spec = tmp_path / "spec.yaml"
    spec.write_text(f"base: {paper_path}\nsteps: [motor]\ngrid:\n  robot.mass: {{values: ['1.6 kg', '2.4 kg']}}\n",
                    encoding="utf-8")
    def sweep(out: str) -> str:
        return ("import inpipe_design.cli.sweep_cmd\n"
                "from inpipe_design.sweep.runner import run_sweep\n"
                "from inpipe_design.sweep.spec import load_sweep_spec\n"
                f"outcome = run_sweep(load_sweep_spec({str(spec)!r}), {str(tmp_path / out)!r})\n"
                "assert outcome.frame['feasible'].all(), outcome.frame['error'].tolist()\n")

    _loaded_after(sweep("first"), tmp_path)  # builds the units cache (pint, which imports dask, runs only then)
    loaded = _loaded_after(sweep("second"), tmp_path)
    assert [name for name in NOT_FOR_ALGEBRAIC_SWEEPS if name in loaded] == []
