"""inpipe-design: design calculations for a size-adaptable, wall-press, three-wheel in-pipe robot.

The engineering source is Kazeminasab et al., "Design, Characterization, and Control of a Size
Adaptable In-pipe Robot for Water Distribution Systems". Every physical value inside the package is
an SI float; units live only at the boundary (``inpipe_design.config``).

The Python API (``inpipe_design.api``) is re-exported here: ``load_config``, ``run_design``, ``run_step``,
``DesignResult``, ``to_control``; the physics functions are in ``inpipe_design.calc`` (flat, e.g. ``calc.arm_angle``).
Names load on first use, so ``import inpipe_design`` stays cheap.

Layers, low to high (a module imports only its own layer and the layers below it; packages on one line
share a layer; the package itself and ``__main__`` are the facade on top; tests/architecture_test.py reads this
list and checks every import, function-local ones too):

    layer 0: errors, version
    layer 1: config
    layer 2: calc, dynamics, control
    layer 3: sim
    layer 4: verify
    layer 5: plots
    layer 6: pipeline
    layer 7: report, cosim
    layer 8: sweep, optimize
    layer 9: api
    layer 10: cli
"""

from __future__ import annotations

from typing import Any

from inpipe_design.version import __version__

_API = ("load_config", "run_design", "run_step", "DesignResult", "step_names", "to_control", "ControlSystems")

__all__ = ["__version__", *_API]


def __getattr__(name: str) -> Any:
    if name in _API:
        from inpipe_design import api

        value = getattr(api, name)
        globals()[name] = value
        return value
    raise AttributeError(f"module 'inpipe_design' has no attribute {name!r}")


def __dir__() -> list[str]:
    return sorted(set(globals()) | set(_API))
