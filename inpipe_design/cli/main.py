"""The ``inpipe`` command line: thin Typer commands that parse, call the pipeline and render.

Start-up is kept instant (issue 14): ``inpipe --help`` imports Typer and this module only, and a command imports
its own module, and through it pint, scipy, sympy, pandas or matplotlib, only when it runs.
``tests/cli_lazy_import_test.py`` checks that importing this module loads none of them.

Adding a command (the lazy-command pattern)
-------------------------------------------
1. Write ``inpipe_design/cli/<name>_cmd.py`` with a plain Typer command function (``def region(...)``), or a
   ``typer.Typer()`` sub-app for a command group (as ``config_cmd.app``). Put the imports of the pipeline,
   scipy, sympy, matplotlib ... inside the function body (or keep the module's top-level imports light), so that
   ``inpipe <name> --help`` stays quick too.
2. Add one row to :data:`COMMANDS` below: ``"name": ("inpipe_design.cli.<name>_cmd:function", "help line")``.
   The help line is what ``inpipe --help`` lists; it is the first paragraph of the function's docstring (or the
   sub-app's ``help``), and ``tests/cli_lazy_import_test.py`` checks that the two agree.
   The module is imported only when the command is invoked (or its own ``--help`` is asked for).

Do not import command modules at the top of this file: that would bring their dependencies back into every
start-up.
"""

from __future__ import annotations

import importlib
from difflib import get_close_matches
from typing import Any

import typer
from typer.core import TyperCommand, TyperGroup

from inpipe_design.version import __version__

#: Command name -> ("module:attribute", the help line ``inpipe --help`` shows), in the order of ``--help``.
#: The attribute is a Typer command function, or a ``typer.Typer`` sub-app (a command group).
COMMANDS: dict[str, tuple[str, str]] = {
    "spring": ("inpipe_design.cli.spring_cmd:spring",
               "Spring stiffness so the wheels roll without slip over the whole pipe-radius range (eqs 6-17)."),
    "drag": ("inpipe_design.cli.drag_cmd:drag",
             "Drag on the robot against the flow (or flow.drag_force from CFD) and the traction each wheel must "
             "give."),
    "motor": ("inpipe_design.cli.motor_cmd:motor",
              "Torque, current, speed, voltage and power of each gear-motor at the extreme condition, with "
              "margins."),
    "battery": ("inpipe_design.cli.battery_cmd:battery",
                "Battery for the target duration at the extreme condition: every iteration, margins, paper "
                "check."),
    "sweep": ("inpipe_design.cli.sweep_cmd:sweep",
              "Evaluate a grid and/or Monte Carlo sweep of design points; resumable, one row per point."),
    "optimize": ("inpipe_design.cli.optimize_cmd:optimize",
                 "Find the best design that passes every margin: optimized.yaml, history, convergence plot, comparison "
                 "table and the optimum's design report."),
    "design": ("inpipe_design.cli.design_cmd:design",
               "Run the whole design chain and write one checked report folder: report.pdf, figures, "
               "results.json, CSV."),
    "check": ("inpipe_design.cli.check_cmd:check",
              "Check the margins of design files (no PDF): PASS/FAIL table, optional JUnit XML."),
    "pid": ("inpipe_design.cli.pid_cmd:pid",
            "Design the wheel-speed PID by pole placement, discretize it, report step metrics and loop margins."),
    "lqr": ("inpipe_design.cli.lqr_cmd:lqr",
            "LQR gain K = R^-1 B2^T P from the Riccati equation, closed-loop eigenvalues and per-input loop "
            "margins."),
    "simulate": ("inpipe_design.cli.simulate_cmd:simulate",
                 "Simulate the nonlinear robot with sensors, observer and the discrete LQR-PID controller "
                 "(Fig. 12)."),
    "cosim": ("inpipe_design.cli.cosim_cmd:cosim",
              "Co-simulate in MuJoCo: the same controller, observer and sensors on a multibody model with real "
              "contacts."),
    "region": ("inpipe_design.cli.region_cmd:region",
               "Map the initial tilts (phi0, psi0) the closed loop recovers from, at each of region.velocities."),
    "network": ("inpipe_design.cli.network_cmd:network",
                "Which pipes of a water network the robot can inspect (EPANET flows via WNTR), the coverage, and a "
                "route."),
    "derive": ("inpipe_design.cli.derive_cmd:derive",
               "Derive the robot's Lagrangian model and the auxiliary matrices A2, B2 of the stabilizer (eqs 1-3, "
               "19-20)."),
    "export": ("inpipe_design.cli.export_cmd:export",
               "Export the controller: LQR K, A2/B2/C2 and their ZOH discretization, PID gains, sample time, "
               "encoder, Mahony and voltage constants, for the firmware (C header), MATLAB (.mat) or any tool "
               "(JSON)."),
    "config": ("inpipe_design.cli.config_cmd:app", "Show, validate, describe and copy design files."),
}


def load_command(name: str) -> Any:
    """Import the function (or sub-app) behind command ``name`` of :data:`COMMANDS`."""
    module_name, _, attribute = COMMANDS[name][0].partition(":")
    return getattr(importlib.import_module(module_name), attribute)


def _click_command(name: str, target: Any, group: TyperGroup):
    """The click command Typer builds for a command function or a sub-app, named ``name``."""
    if isinstance(target, typer.Typer):
        command = typer.main.get_group(target)
    else:
        single = typer.Typer(add_completion=False, pretty_exceptions_enable=False,
                             rich_markup_mode=getattr(group, "rich_markup_mode", "rich"))
        single.command(name)(target)
        command = typer.main.get_command(single)
    command.name = name
    return command


class LazyGroup(TyperGroup):
    """A Typer group whose commands (:data:`COMMANDS`) are imported when invoked, not at start-up.

    While the group's own help is formatted, each command is a stand-in carrying only its help line.
    """

    _listing = False

    def list_commands(self, ctx) -> list[str]:
        return [*super().list_commands(ctx), *(name for name in COMMANDS if name not in self.commands)]

    def get_command(self, ctx, cmd_name: str):
        if cmd_name in self.commands or cmd_name not in COMMANDS:
            return super().get_command(ctx, cmd_name)
        if self._listing:
            return TyperCommand(name=cmd_name, help=COMMANDS[cmd_name][1])
        command = _click_command(cmd_name, load_command(cmd_name), self)
        self.commands[cmd_name] = command
        return command

    def format_help(self, ctx, formatter) -> None:
        self._listing = True
        try:
            super().format_help(ctx, formatter)
        finally:
            self._listing = False

    def resolve_command(self, ctx, args):
        try:
            return super().resolve_command(ctx, args)
        except Exception as exc:  # click's UsageError "No such command": suggest among every command
            message = getattr(exc, "message", None)
            if isinstance(message, str) and args and "Did you mean" not in message:
                matches = get_close_matches(args[0], self.list_commands(ctx))
                if matches and getattr(self, "suggest_commands", True):
                    exc.message = f"{message.rstrip('.')}. Did you mean {', '.join(repr(m) for m in matches)}?"
            raise

app = typer.Typer(
    name="inpipe",
    cls=LazyGroup,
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


def main() -> None:
    app()


if __name__ == "__main__":
    main()
