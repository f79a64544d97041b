"""The Python API: load a design, run the chain (or one step), read typed results, margins and reports.

Everything the ``inpipe`` commands do is reachable from a notebook without the command line::

    import inpipe_design as ip

    config = ip.load_config(overrides=["robot.mass=2.5 kg"])
    result = ip.run_design(config, steps=["spring", "battery"])
    result.passed, result.margins            # bool, pandas.DataFrame
    spring = result.step("spring")           # calc.spring.SpringCharacterization
    result.write_report("reports/heavier")   # the folder ``inpipe design`` writes
    systems = ip.to_control(ip.run_design(config, steps=["lqr", "pid"]))   # python-control StateSpace objects

Values are SI floats everywhere (units only at the boundary: the design file and ``overrides``).
docs/api.md walks through it.
"""

from __future__ import annotations

import json
from collections.abc import Iterable, Mapping
from dataclasses import dataclass
from pathlib import Path
from typing import TYPE_CHECKING, Any

from inpipe_design.config.loader import load_config as _load_config
from inpipe_design.config.schema import DesignConfig
from inpipe_design.errors import ConfigError

if TYPE_CHECKING:  # pandas and the pipeline load on first use, not on import
    import pandas as pd

    from inpipe_design.pipeline.result import StepResult
    from inpipe_design.pipeline.run import DesignRun

__all__ = ["load_config", "run_design", "run_step", "DesignResult", "step_names", "to_control", "ControlSystems"]


def load_config(path: str | Path | None = None, overrides: Iterable[str] | None = None) -> DesignConfig:
    """Load and validate a design file, with ``--set``-style overrides.

    Parameters
    ----------
    path : str or pathlib.Path, optional
        Design YAML file. Default: the bundled paper design.
    overrides : iterable of str or str or mapping, optional
        ``"key=value"`` texts with units, as ``--set`` takes them, e.g. ``"robot.mass=2.2 kg"`` (one text or a
        list), or a mapping of key to value: a text with its unit or an SI number, ``{"robot.mass": "2.2 kg"}``,
        ``{"robot.mass": 2.2}``.

    Returns
    -------
    DesignConfig
        The validated design, every quantity an SI float.

    Raises
    ------
    inpipe_design.errors.ConfigError
        A bad file, key, unit or value (the message names the key).
    """
    return _load_config(path, _override_list(overrides))


def _override_list(overrides: Any) -> list:
    """``--set`` texts from what Python users write: one text, a list of texts, or a mapping of key to value (a
    text with its unit, or an SI number: ``{"robot.mass": "2.6 kg"}``, ``{"robot.mass": 2.6}``)."""
    if overrides is None:
        return []
    if isinstance(overrides, str):
        return [overrides]
    if isinstance(overrides, Mapping):
        from inpipe_design.sweep.keys import resolve_leaf

        pairs = []
        for key, value in overrides.items():
            if not isinstance(key, str):
                raise ConfigError(f"overrides: key {key!r} is not a config key path such as 'robot.mass'")
            try:
                leaf = resolve_leaf(key)
            except ValueError as exc:
                raise ConfigError(f"overrides: {exc}") from None
            if leaf.numeric and isinstance(value, int | float) and not isinstance(value, bool):
                text = f"{float(value)!r} {leaf.si_unit}" if leaf.si_unit != "1" else repr(float(value))
            elif isinstance(value, str):
                text = value
            else:
                try:
                    text = json.dumps(value)  # JSON is YAML: null, true, [1, 2]
                except (TypeError, ValueError):
                    raise ConfigError(f"overrides: {key} = {value!r}: give a text with its unit, a number (SI) or "
                                      "a plain value") from None
            pairs.append(f"{key}={text}")
        return pairs
    texts = list(overrides)
    for text in texts:
        if not isinstance(text, str):
            raise ConfigError(f"overrides: {text!r} is not a 'key.path=value' text; give texts such as "
                              "'robot.mass=2.6 kg', or a mapping {'robot.mass': '2.6 kg'}")
    return texts


def step_names() -> list[str]:
    """The registered design steps in chain order.

    Returns
    -------
    list of str
        Step names (``drag``, ``spring``, ``motor``, ``battery``, ``pid``, ``dynamics``, ``lqr``, ``simulate``).
    """
    from inpipe_design.pipeline.design import STEP_ORDER

    return list(STEP_ORDER)


def _check_steps(steps: Iterable[str] | None) -> list[str] | None:
    if steps is None:
        return None
    from inpipe_design.pipeline.design import all_steps

    names = [steps] if isinstance(steps, str) else list(steps)
    known = [spec.name for spec in all_steps()]  # the chain and the steps outside it (region, network)
    if not names:
        raise ConfigError(f"steps = []: names no step, so nothing would run; give step names ({', '.join(known)}) "
                          "or None for the whole chain")
    unknown = [n for n in names if n not in known]
    if unknown:
        raise ConfigError(f"steps: unknown step '{unknown[0]}'; steps: {', '.join(known)}")
    return names


def _cache(cache):
    from inpipe_design.pipeline.cache import StepCache

    if cache is True:
        return StepCache()
    if cache is False or cache is None:
        return None
    if isinstance(cache, StepCache):
        return cache
    return StepCache(Path(cache))


@dataclass
class DesignResult:
    """The outcome of :func:`run_design`: every step's typed payload, its margins and the report writer.

    Parameters
    ----------
    run : inpipe_design.pipeline.run.DesignRun
        The run: config, step results, how each step was obtained, figures.
    """

    run: DesignRun

    @property
    def config(self) -> DesignConfig:
        """The design that was run."""
        return self.run.config

    @property
    def passed(self) -> bool:
        """True when every gated margin of the steps that ran passes."""
        return self.run.passed

    @property
    def steps(self) -> list[str]:
        """Names of the steps that ran, in chain order."""
        return list(self.run.results)

    @property
    def margins(self) -> pd.DataFrame:
        """Every margin as a table: step, name, value, limit, unit, kind, ratio (>= 1 passes), passed, source."""
        import pandas as pd

        by_step = self.run.margin_step()
        rows = [{"step": by_step[m.name], **m.to_dict()} for m in self.run.margins]
        columns = ["step", "name", "value", "limit", "unit", "kind", "ratio", "passed", "source", "description"]
        return pd.DataFrame(rows, columns=columns)

    def result(self, name: str) -> StepResult:
        """The full result of one step (summary, margins, calculation steps, tables and payload).

        Parameters
        ----------
        name : str
            A step that ran.

        Returns
        -------
        inpipe_design.pipeline.result.StepResult
            The step's result.

        Raises
        ------
        KeyError
            The step did not run.
        """
        try:
            return self.run.results[name]
        except KeyError:
            raise KeyError(f"step {name!r} did not run; ran: {', '.join(self.run.results)}") from None

    def step(self, name: str) -> Any:
        """The typed payload of one step, read by attribute.

        Parameters
        ----------
        name : str
            A step that ran.

        Returns
        -------
        object
            ``drag``: DragResult, ``spring``: SpringCharacterization, ``motor``: MotorSelection, ``battery``:
            BatterySizing, ``pid``: PidDesign, ``dynamics``: DynamicsResult, ``lqr``: LqrDesign, ``simulate``:
            SimulationResult.
        """
        return self.result(name).payload

    def to_json(self) -> dict[str, Any]:
        """The ``results.json`` document of this run (SI values, unit-suffixed keys).

        Returns
        -------
        dict
            Margins, every step's summary and how each step was obtained (cache or computed).
        """
        from inpipe_design.report.folder import design_document
        from inpipe_design.report.output import to_jsonable

        return to_jsonable(design_document(self.run))

    def write_report(self, out: str | Path, *, pdf: bool = True) -> list[str]:
        """Write the report folder ``inpipe design`` writes (atomically: built aside, swapped in).

        Parameters
        ----------
        out : str or pathlib.Path
            Folder: new, empty or an earlier inpipe report folder (it is replaced as a whole).
        pdf : bool, optional
            Also write the PDF calculation report (default True).

        Returns
        -------
        list of str
            The file names written.

        Raises
        ------
        inpipe_design.errors.ConfigError
            The folder cannot be replaced, or the run drew no figures.
        """
        from inpipe_design.report.folder import write_report_folder

        if not any(self.run.figures_png.values()) and any(r.figures for r in self.run.results.values()):
            raise ConfigError("write_report: this run drew no figures; run it with figures=True")
        return write_report_folder(self.run, Path(out), pdf=pdf)


def run_design(config: DesignConfig | str | Path | None = None, steps: Iterable[str] | None = None,
               cache: Any = True, *, figures: bool = True, overrides: Iterable[str] | None = None) -> DesignResult:
    """Run the design chain, or the named steps and what they need, with the step cache.

    Parameters
    ----------
    config : DesignConfig or str or pathlib.Path, optional
        A loaded design, or a design file to load. Default: the bundled paper design.
    steps : iterable of str, optional
        Steps to run (with their upstream steps). Default: every step, simulation included. An empty list is
        refused (it would run nothing and pass).
    cache : bool or str or pathlib.Path or StepCache, optional
        True: the user's step cache (the one ``inpipe design`` uses); False: compute everything; a folder:
        a step cache there.
    figures : bool, optional
        Render each step's figures (needed by :meth:`DesignResult.write_report`); default True.
    overrides : iterable of str or str or mapping, optional
        With a file or None for ``config``: ``--set``-style overrides, e.g. ``"spring.stiffness=50 kN/m"``, or a
        mapping as :func:`load_config` takes it.

    Returns
    -------
    DesignResult
        Typed payloads by step, margins, JSON and the report writer.

    Raises
    ------
    inpipe_design.errors.ConfigError
        A bad design or step name (exit code 2 on the command line).
    inpipe_design.errors.InfeasibleDesignError
        A design the physics cannot satisfy (e.g. an arm that cannot reach the wall).
    """
    from inpipe_design.pipeline.run import run_design as _run

    overrides = _override_list(overrides)
    if not isinstance(config, DesignConfig):
        config = load_config(config, overrides)
    elif overrides:
        raise ConfigError("run_design: overrides go with a design file; apply them with load_config(path, overrides)")
    names = _check_steps(steps)
    return DesignResult(_run(config, cache=_cache(cache), draw_figures=figures, steps=names,
                             overrides=list(overrides or [])))


def run_step(config: DesignConfig, name: str, cache: Any = False) -> StepResult:
    """Run one step and the steps it needs; return that step's result.

    Parameters
    ----------
    config : DesignConfig
        The design.
    name : str
        The step, e.g. ``"spring"``.
    cache : bool or str or pathlib.Path or StepCache, optional
        As in :func:`run_design`; default False (compute).

    Returns
    -------
    inpipe_design.pipeline.result.StepResult
        Its summary (the JSON of ``inpipe <step> --json``), margins, calculation steps and typed ``payload``.
    """
    _check_steps([name])
    return run_design(config, steps=[name], cache=cache, figures=False).result(name)


@dataclass(frozen=True)
class ControlSystems:
    """python-control models of a design's controller (:func:`to_control`).

    Parameters
    ----------
    plant : control.StateSpace
        The linearized stabilizing states (paper eq 19): inputs the wheel torques [N*m], states
        x2 = [phi, phidot, psi, psidot] [rad, rad/s], outputs the full state or C2's [phidot, psi].
    controller : control.StateSpace
        The LQR as a static gain -K (eq 24): input x2, output the wheel torques [N*m].
    closed_loop : control.StateSpace
        Plant and LQR in the loop, x2' = (A2 - B2 K) x2 + B2 w: input w a torque added at each wheel [N*m],
        outputs the full state x2.
    pid : control.StateSpace or None, optional
        The discrete wheel-speed PID C(z) (feedback path) at the sample time: input the speed error [rad/s],
        output the motor voltage [V]; None unless asked for.
    wheel_drive : control.StateSpace or None, optional
        The continuous gear-motor plant of the PID (paper eqs 4-5): input the voltage [V], output the wheel speed
        [rad/s]; None unless the PID was asked for.
    """

    plant: Any
    controller: Any
    closed_loop: Any
    pid: Any = None
    wheel_drive: Any = None


_STATES = ["phi", "phidot", "psi", "psidot"]
_TORQUES = ["tau1", "tau2", "tau3"]


def to_control(result: DesignResult, *, output: str = "state", pid: bool = False) -> ControlSystems:
    """python-control ``StateSpace`` objects of the design's plant, LQR controller and closed loop.

    Needs the optional dependency python-control (``pip install 'inpipe-design[control]'``).

    Parameters
    ----------
    result : DesignResult
        A run that includes the ``lqr`` step (and ``pid`` for ``pid=True``), e.g.
        ``run_design(config, steps=["lqr", "pid"])``.
    output : {"state", "C2"}, optional
        Outputs of the plant: the full state x2 (default) or the paper's measured outputs C2 x2 = [phidot, psi].
    pid : bool, optional
        Also return the discrete wheel-speed PID and its gear-motor plant.

    Returns
    -------
    ControlSystems
        ``plant``, ``controller`` (static gain -K), ``closed_loop``, and ``pid`` / ``wheel_drive`` when asked for.

    Raises
    ------
    inpipe_design.errors.ConfigError
        python-control is not installed, ``output`` is unknown, or the run lacks the steps it needs.
    """
    try:
        import control
    except ImportError:
        raise ConfigError("to_control needs python-control: pip install 'inpipe-design[control]' "
                          "(or pip install control)") from None
    import numpy as np

    if output not in ("state", "C2"):
        raise ConfigError(f"to_control: output = {output!r}: give 'state' (the full state x2) or 'C2' "
                          "(the measured [phidot, psi])")
    needed = ["lqr"] + (["dynamics"] if output == "C2" else []) + (["pid"] if pid else [])
    missing = [name for name in needed if name not in result.steps or result.step(name) is None]
    if missing:
        raise ConfigError(f"to_control: the run has no {', '.join(missing)} result; run "
                          f"run_design(config, steps=['lqr', 'pid'], cache=False)")
    lqr = result.step("lqr")
    A, B, K = (np.asarray(m, float) for m in (lqr.A, lqr.B, lqr.K))
    state = control.ss(A, B, np.eye(4), np.zeros((4, 3)), inputs=_TORQUES, states=_STATES, outputs=_STATES,
                       name="plant")
    if output == "C2":
        C2 = np.asarray(result.step("dynamics").C2, float)
        plant = control.ss(A, B, C2, np.zeros((C2.shape[0], 3)), inputs=_TORQUES, states=_STATES,
                           outputs=["phidot_meas", "psi_meas"], name="plant")
    else:
        plant = state
    controller = control.ss(np.zeros((0, 0)), np.zeros((0, 4)), np.zeros((3, 0)), -K, inputs=_STATES,
                            outputs=_TORQUES, name="lqr")
    closed = control.feedback(state, controller, sign=1)  # u = w + (-K) x2
    closed = control.ss(closed.A, closed.B, closed.C, closed.D, inputs=[f"w{i}" for i in (1, 2, 3)],
                        states=_STATES, outputs=_STATES, name="closed_loop")
    pid_system = drive_system = None
    if pid:
        design = result.step("pid")
        g = design.gains
        z = control.tf([1, 0], [1], g.sample_time)
        c = g.kp + g.ki * g.sample_time / (z - 1)
        if g.kd > 0.0:
            c = c + g.kd * (z - 1) / ((g.derivative_filter_time + g.sample_time) * z - g.derivative_filter_time)
        pid_system = control.ss(control.minreal(c, verbose=False), inputs=["speed_error"], outputs=["voltage"],
                                name="pid")
        Ad, Bd, Cd, Dd = design.drive.state_space()
        drive_system = control.ss(Ad, Bd, Cd, Dd, inputs=["voltage"], outputs=["wheel_speed"], name="wheel_drive")
    return ControlSystems(plant, controller, closed, pid_system, drive_system)
