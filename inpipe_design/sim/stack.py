"""One closed-loop setup for the runs of several design points: a batch integrated in one vectorized loop.

The generated dynamics are symbolic in the parameters, so designs that differ in mass, stiffness, friction,
geometry or controller gains differ only in numbers: :func:`stack_setups` repeats each design's numbers over
its runs and gives every run its own (per-run arrays with a leading run axis), and ``simulate_batch`` then
advances all of them in one state vector, as it does the runs of one design.

Per run (stacked): the mechanics' model parameters (every :class:`~inpipe_design.dynamics.parameters
.ModelParameters` field, ``weight_share`` as (B, 3)), the LQR gain K (B, 3, 4), the tilt feedforward's A2 (B, 4, 4)
and B2 (B, 4, 3), the PID gains' numbers, the motor electrics' numbers (R_a, L, k_t, n, eta), the drag law's
coefficient and flow speed, ``voltage_limit`` and the supply corners of ``voltage_limits``.

Shared (must be equal, else ``ValueError`` naming the field): every other field of the setup
(``SHARED_FIELDS``, so a field added later is shared too): the sampling (``sample_time``,
``computation_delay``), the sensors (``imu``, the encoder's ``pulses_per_wheel_turn``, ``timer_resolution``,
``encoder_timeout``), the observer (``mahony_kp``, ``mahony_ki``), ``inclination``, the integrator (``method``,
``rtol``, ``atol``, ``rate_atol``), ``drag_correlation_time``, the controller's structure (``speed_feedback``,
``tilt_time``, ``ramp_acceleration``); and within the stacked fields: whether A2/B2 are given, the PID's
``sample_time`` and ``anti_windup``, the motor model (``dynamic`` / ``quasi_static``), the supply corners'
names and the generated model itself.
"""

from __future__ import annotations

import dataclasses

import numpy as np

from inpipe_design.dynamics.parameters import ModelParameters
from inpipe_design.sim.closed_loop import SimSetup
from inpipe_design.sim.mechanics import DynamicsMechanics

__all__ = ["stack_setups", "PER_RUN_FIELDS", "SHARED_FIELDS"]

#: SimSetup fields stacked per run (their numbers; their structure, e.g. the motor model, is shared).
PER_RUN_FIELDS = ("mechanics", "motors", "drag", "K", "pid_gains", "voltage_limit", "A2", "B2", "voltage_limits")
#: SimSetup fields every stacked setup must have equal: all the others (a field added later is shared too).
SHARED_FIELDS = tuple(f.name for f in dataclasses.fields(SimSetup) if f.name not in PER_RUN_FIELDS)


def _equal(a, b) -> bool:
    if isinstance(a, np.ndarray) or isinstance(b, np.ndarray):
        return np.shape(a) == np.shape(b) and bool(np.all(np.asarray(a) == np.asarray(b)))
    return bool(a == b)


def _require_shared(name: str, values: list) -> None:
    for i, value in enumerate(values[1:], start=1):
        if not _equal(values[0], value):
            raise ValueError(f"stack_setups: {name} differs between the setups (setup 0: {values[0]!r}, "
                             f"setup {i}: {value!r}); it must be shared by every design of a stacked batch")


def _repeat(values: list, counts: list[int]) -> np.ndarray:
    """Each setup's value (scalar or array) repeated over its runs, along a new leading run axis."""
    return np.repeat(np.stack([np.asarray(v, float) for v in values]), counts, axis=0)


def _stack_dataclass(objects: list, counts: list[int], shared: tuple[str, ...], label: str):
    """A copy of the first of ``objects`` whose numeric fields are per-run arrays; the ``shared`` must be equal."""
    changes = {}
    for f in dataclasses.fields(objects[0]):
        values = [getattr(o, f.name) for o in objects]
        if f.name in shared:
            _require_shared(f"{label}.{f.name}", values)
        else:
            changes[f.name] = _repeat(values, counts)
    return dataclasses.replace(objects[0], **changes)


def _stack_mechanics(setups: list[SimSetup], counts: list[int]) -> DynamicsMechanics:
    mechs = [s.mechanics for s in setups]
    for i, mech in enumerate(mechs):
        if not isinstance(mech, DynamicsMechanics):
            raise TypeError(f"stack_setups: setup {i}'s mechanics is a {type(mech).__name__}; only "
                            "DynamicsMechanics (the generated model) can be stacked")
    _require_shared("mechanics.model.key", [m.model.key for m in mechs])
    params = [m.params for m in mechs]
    stacked = {f.name: _repeat([getattr(p, f.name) for p in params], counts)
               for f in dataclasses.fields(ModelParameters)}
    return DynamicsMechanics(mechs[0].model, ModelParameters(**stacked))


def _stack_optional(name: str, values: list, counts: list[int]):
    _require_shared(f"{name} given", [v is not None for v in values])
    return None if values[0] is None else _repeat(values, counts)


def stack_setups(setups: list[SimSetup], counts: list[int]) -> SimSetup:
    """One :class:`SimSetup` for ``sum(counts)`` runs: setup i's design for ``counts[i]`` consecutive runs.

    The runs are in the setups' order, setup i repeated ``counts[i]`` times; the per-run numbers are arrays with
    a leading run axis, the shared fields are those of the setups (module docstring).

    Parameters
    ----------
    setups : list of SimSetup
        The designs' setups (their mechanics on the generated model, ``sim.mechanics.DynamicsMechanics``).
    counts : list of int
        Runs of each setup (positive).

    Returns
    -------
    SimSetup
        The stacked setup; a :class:`~inpipe_design.sim.closed_loop.RunBatch` of ``sum(counts)`` runs goes with it.

    Raises
    ------
    ValueError
        When the lists are empty or of different lengths, a count is not positive, or a shared field differs.
    TypeError
        When a setup's mechanics is not on the generated model.
    """
    setups, counts = list(setups), [int(c) for c in counts]
    if not setups or len(setups) != len(counts):
        raise ValueError(f"stack_setups: {len(setups)} setups and {len(counts)} counts; give one count per setup "
                         "(at least one)")
    if any(c <= 0 for c in counts):
        raise ValueError(f"stack_setups: counts {counts}; every count must be a positive number of runs")
    for name in SHARED_FIELDS:
        _require_shared(name, [getattr(s, name) for s in setups])
    limits = [s.voltage_limits for s in setups]
    _require_shared("voltage_limits names", [None if v is None else sorted(v) for v in limits])
    voltage_limits = None if limits[0] is None else {
        key: _repeat([v[key] for v in limits], counts) for key in limits[0]}
    return dataclasses.replace(
        setups[0],
        mechanics=_stack_mechanics(setups, counts),
        motors=_stack_dataclass([s.motors for s in setups], counts, ("model",), "motors"),
        drag=_stack_dataclass([s.drag for s in setups], counts, (), "drag"),
        K=_repeat([s.K for s in setups], counts),
        pid_gains=_stack_dataclass([s.pid_gains for s in setups], counts, ("sample_time", "anti_windup"),
                                   "pid_gains"),
        voltage_limit=_repeat([s.voltage_limit for s in setups], counts),
        A2=_stack_optional("A2", [s.A2 for s in setups], counts),
        B2=_stack_optional("B2", [s.B2 for s in setups], counts),
        voltage_limits=voltage_limits)
