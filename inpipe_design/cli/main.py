"""The ``inpipe`` command line: thin Typer commands that parse, call the pipeline and render."""

from __future__ import annotations

import typer

from inpipe_design.cli import config_cmd
from inpipe_design.cli.battery_cmd import battery
from inpipe_design.cli.check_cmd import check
from inpipe_design.cli.cosim_cmd import cosim
from inpipe_design.cli.derive_cmd import derive
from inpipe_design.cli.design_cmd import design
from inpipe_design.cli.drag_cmd import drag
from inpipe_design.cli.export_cmd import export
from inpipe_design.cli.lqr_cmd import lqr
from inpipe_design.cli.motor_cmd import motor
from inpipe_design.cli.optimize_cmd import optimize
from inpipe_design.cli.pid_cmd import pid
from inpipe_design.cli.region_cmd import region
from inpipe_design.cli.simulate_cmd import simulate
from inpipe_design.cli.spring_cmd import spring
from inpipe_design.cli.sweep_cmd import sweep
from inpipe_design.version import __version__

app = typer.Typer(
    name="inpipe",
    help="Design calculations for a size-adaptable, wall-press, three-wheel in-pipe robot. "
         "Exit codes: 0 ok, 1 a design margin failed, 2 bad input.",
    no_args_is_help=True,
    add_completion=False,
    pretty_exceptions_enable=False,
)


def _version(value: bool) -> None:
    if value:
        print(f"inpipe-design {__version__}")
        raise typer.Exit(0)


@app.callback()
def _root(version: bool = typer.Option(False, "--version", callback=_version, is_eager=True,
                                       help="Print the version and exit.")) -> None:
    """inpipe-design."""


app.add_typer(config_cmd.app, name="config")
app.command("spring")(spring)
app.command("drag")(drag)
app.command("motor")(motor)
app.command("battery")(battery)
app.command("sweep")(sweep)
app.command("optimize")(optimize)
app.command("design")(design)
app.command("check")(check)
app.command("pid")(pid)
app.command("lqr")(lqr)
app.command("simulate")(simulate)
app.command("cosim")(cosim)
app.command("region")(region)
app.command("derive")(derive)
app.command("export")(export)


def main() -> None:
    app()


if __name__ == "__main__":
    main()
