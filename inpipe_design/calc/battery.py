"""Battery sizing (paper section III.B, Fig. 10, eq 18): capacity, discharge time, the iterative selection.

* eq 18: C = n P h / V_n, the capacity for n motors of rated power P at nominal voltage V_n for h;
* discharge time at a current I (Peukert's law on the pack's rated-hour basis H, usable depth of discharge
  DoD, capacity fraction f_T at the battery temperature):  t = DoD f_T H (C / (I H))^k;
* the pack's terminal voltage under load (:func:`loaded_supply`): V = V_oc - R_int I(V), with the current of a
  PWM bridge I(V) = n (v_m + V_drop) i / V + I_const, solved by fixed-point iteration; at the nominal voltage
  (V_oc = V_pack) and at the end of discharge (V_oc = V_cutoff);
* the Fig. 10 loop (:func:`size_battery`): assume h, C from eq 18, select in this iteration the smallest pack
  that fits the case with C_pack >= C, compute its discharge time t at the current it draws, correct h and
  repeat until the discharge time agrees with the required duration; the answer is the last row of the
  iteration table (or, after a cycle between packs, a row of the cycle, with the reason) (docs/power.md).

SI inside: capacity [C] = [A*s], times [s], currents [A], voltages [V], temperatures [K].
"""

from __future__ import annotations

import math
from collections.abc import Callable, Sequence
from dataclasses import dataclass, field

import numpy as np

from inpipe_design.calc.steps import CalcStep
from inpipe_design.errors import InfeasibleDesignError

__all__ = [
    "pack_current",
    "SupplyPoint",
    "loaded_supply",
    "screen_packs",
    "PackScreening",
    "BatteryPack",
    "pack_from_cells",
    "eq18_capacity",
    "peukert_discharge_time",
    "temperature_capacity_fraction",
    "discharge_time",
    "capacity_for_duration",
    "fits_case",
    "Iteration",
    "BatterySizing",
    "size_battery",
    "PACKAGING_MASS_FRACTION",
    "PACK_WALL",
]

HOUR = 3600.0
#: Mass of wiring, protection board and wrap as a fraction of the cells' mass (assumed, docs/power.md).
PACKAGING_MASS_FRACTION = 0.15
#: Wall around the cell block [m] (assumed: shrink wrap, fish paper and protection board).
PACK_WALL = 0.002
_REFERENCE_TEMPERATURE = 298.15  # 25 degC: rated capacities are given there


@dataclass(frozen=True)
class BatteryPack:
    """One battery pack [SI]: voltage, capacity and its rated-hour basis, discharge characteristics, box.

    Parameters
    ----------
    name : str
        Catalog name of the pack.
    nominal_voltage : float
        Nominal pack voltage V_n [V].
    capacity : float
        Rated capacity C [A*s], delivered at the rated current C / H.
    rated_hours : float
        Peukert basis H, the discharge time at which ``capacity`` is rated [s].
    peukert_exponent : float
        Peukert exponent k [-] (1 is an ideal battery).
    max_continuous_current : float
        Largest continuous discharge current [A].
    usable_dod : float
        Usable depth of discharge DoD, the fraction of the capacity that may be drawn [-].
    cold_capacity_fraction_0C : float
        Fraction f_0 of the rated capacity available at 0 degC [-] (:func:`temperature_capacity_fraction`).
    mass : float
        Pack mass, packaging included [kg].
    length, width, height : float
        Outer dimensions of the pack's box [m].
    internal_resistance : float, optional
        Internal (DC) resistance R_int of the pack [ohm]; 0 for an ideal source.
    cutoff_voltage : float, optional
        Cut-off voltage V_cutoff of the pack, the open-circuit voltage at the end of discharge [V]; NaN if unknown.
    description : str, optional
        Free text, e.g. ``"3S3P pack"``.
    unconfirmed : tuple of str, optional
        Catalog fields not confirmed against a datasheet.
    """

    name: str
    nominal_voltage: float
    capacity: float                 # [A*s]
    rated_hours: float              # Peukert basis H [s]
    peukert_exponent: float
    max_continuous_current: float
    usable_dod: float
    cold_capacity_fraction_0C: float
    mass: float
    length: float
    width: float
    height: float
    internal_resistance: float = 0.0    # [ohm]
    cutoff_voltage: float = math.nan    # [V]
    description: str = ""
    unconfirmed: tuple[str, ...] = ()

    @property
    def capacity_Ah(self) -> float:
        """Rated capacity C [A*h]."""
        return self.capacity / HOUR

    @property
    def energy_Wh(self) -> float:
        """Nominal energy V_n C [W*h]."""
        return self.nominal_voltage * self.capacity / HOUR

    def to_dict(self) -> dict:
        """JSON-able summary of the pack, unit-suffixed keys (capacity in A*h, rated hours in h, the rest SI).

        Returns
        -------
        dict
            Key (e.g. ``capacity_Ah``, ``mass_kg``) -> value; ``unconfirmed`` as a list.
        """
        return {"name": self.name, "description": self.description, "nominal_voltage_V": self.nominal_voltage,
                "capacity_Ah": self.capacity_Ah, "energy_Wh": self.energy_Wh, "rated_hours_h": self.rated_hours / HOUR,
                "peukert_exponent": self.peukert_exponent, "max_continuous_current_A": self.max_continuous_current,
                "usable_dod": self.usable_dod, "cold_capacity_fraction_0C": self.cold_capacity_fraction_0C,
                "mass_kg": self.mass, "length_m": self.length, "width_m": self.width, "height_m": self.height,
                "internal_resistance_ohm": self.internal_resistance, "cutoff_voltage_V": self.cutoff_voltage,
                "unconfirmed": list(self.unconfirmed)}


def pack_from_cells(name: str, cell: dict, series: int, parallel: int, *, description: str = "",
                    unconfirmed: tuple[str, ...] = ()) -> BatteryPack:
    """A pack of ``series`` x ``parallel`` cylindrical cells (cell fields as in cells.yaml, SI).

    V = S V_cell, C = P C_cell, I_max = P I_cell, R_int = S R_cell / P, V_cutoff = S V_cutoff,cell,
    mass = S P m_cell (1 + packaging), box = cell height x P d x S d plus :data:`PACK_WALL` on every side.
    Interconnects and the protection board add resistance that is not modelled.

    Parameters
    ----------
    name : str
        Name of the pack.
    cell : dict
        One cell, SI: ``nominal_voltage`` [V], ``capacity`` [A*s], ``rated_hours`` [s], ``peukert_exponent`` [-],
        ``max_continuous_current`` [A], ``usable_dod`` [-], ``cold_capacity_fraction_0C`` [-], ``mass`` [kg],
        ``diameter`` and ``height`` [m]; optional ``internal_resistance`` [ohm] (default 0) and
        ``cutoff_voltage`` [V] (default NaN).
    series : int
        Number of cells in series S.
    parallel : int
        Number of parallel strings P.
    description : str, optional
        Free text; default ``"{S}S{P}P pack"``.
    unconfirmed : tuple of str, optional
        Catalog fields not confirmed against a datasheet.

    Returns
    -------
    BatteryPack
        The pack; mass includes :data:`PACKAGING_MASS_FRACTION`, the box :data:`PACK_WALL`.
    """
    d, h = cell["diameter"], cell["height"]
    return BatteryPack(
        name=name, nominal_voltage=series * cell["nominal_voltage"], capacity=parallel * cell["capacity"],
        rated_hours=cell["rated_hours"], peukert_exponent=cell["peukert_exponent"],
        max_continuous_current=parallel * cell["max_continuous_current"], usable_dod=cell["usable_dod"],
        cold_capacity_fraction_0C=cell["cold_capacity_fraction_0C"],
        mass=series * parallel * cell["mass"] * (1.0 + PACKAGING_MASS_FRACTION),
        length=h + 2 * PACK_WALL, width=parallel * d + 2 * PACK_WALL, height=series * d + 2 * PACK_WALL,
        internal_resistance=series * cell.get("internal_resistance", 0.0) / parallel,
        cutoff_voltage=series * cell.get("cutoff_voltage", math.nan),
        description=description or f"{series}S{parallel}P pack", unconfirmed=unconfirmed,
    )


def eq18_capacity(number_of_motors, rated_power, duration, nominal_voltage):
    """Minimum capacity C = n P h / V_n [A*s] (paper eq 18; P [W], h [s], V_n [V]).

    Parameters
    ----------
    number_of_motors : int
        Number of gear-motors n (3 in the paper).
    rated_power : float or array_like
        Rated electrical power P of one motor [W].
    duration : float or array_like
        Operation duration h [s].
    nominal_voltage : float or array_like
        Nominal motor voltage V_n [V].

    Returns
    -------
    float or numpy.ndarray
        Capacity C [A*s], broadcast over the inputs.

    References
    ----------
    Kazeminasab et al., eq 18 (C = 3 P h / V_n; the factor 3 is the number of motors).
    """
    return number_of_motors * np.asarray(rated_power) * duration / nominal_voltage


def peukert_discharge_time(capacity, rated_hours, current, exponent):
    """Peukert's law: time to empty t = H (C / (I H))^k [s] for capacity C [A*s] rated at H [s], current I [A].

    At the rated current I = C / H it gives H; k = 1 is the ideal C / I.

    Parameters
    ----------
    capacity : float
        Rated capacity C [A*s].
    rated_hours : float
        Rated-hour basis H, the discharge time at which C is rated [s].
    current : float or array_like
        Constant discharge current I [A].
    exponent : float
        Peukert exponent k [-].

    Returns
    -------
    float or numpy.ndarray
        Time to empty t [s], shaped like ``current``.

    References
    ----------
    Peukert's law on the pack's rated-hour basis (docs/power.md, section 4).
    """
    current = np.asarray(current, dtype=float)
    return rated_hours * (capacity / (current * rated_hours)) ** exponent


def temperature_capacity_fraction(temperature, fraction_at_0C):
    """Capacity fraction f_T [-] available at a battery temperature.

    1 at and above 25 degC, ``fraction_at_0C`` at 0 degC, linear in between
    and below (floored at 0): f_T = 1 - (1 - f_0) (25 degC - T) / 25 K.

    Parameters
    ----------
    temperature : float or array_like
        Battery temperature T [K].
    fraction_at_0C : float
        Capacity fraction f_0 at 0 degC [-].

    Returns
    -------
    float or numpy.ndarray
        Capacity fraction f_T in [0, 1] [-], shaped like ``temperature``.
    """
    drop = (1.0 - fraction_at_0C) * (_REFERENCE_TEMPERATURE - np.asarray(temperature, dtype=float)) / 25.0
    return np.minimum(np.maximum(1.0 - drop, 0.0), 1.0)  # = np.clip, without its dispatch overhead on scalars


def discharge_time(pack: BatteryPack, current, temperature, depth_of_discharge=None):
    """Usable discharge time t = DoD f_T H (C / (I H))^k [s] at a constant current I [A] (Peukert's law).

    H is the pack's rated-hour basis (C is delivered at I = C / H), k its Peukert exponent.

    Parameters
    ----------
    pack : BatteryPack
        The pack (capacity, rated hours, Peukert exponent, usable DoD, cold-capacity fraction).
    current : float or array_like
        Constant discharge current I [A].
    temperature : float or array_like
        Battery temperature [K] (:func:`temperature_capacity_fraction`).
    depth_of_discharge : float, optional
        Usable depth of discharge DoD [-]; default the pack's ``usable_dod``.

    Returns
    -------
    float or numpy.ndarray
        Usable discharge time t [s], broadcast over ``current`` and ``temperature``.

    References
    ----------
    Peukert's law on the pack's rated-hour basis (docs/power.md, section 4).
    """
    dod = pack.usable_dod if depth_of_discharge is None else depth_of_discharge
    f_t = temperature_capacity_fraction(temperature, pack.cold_capacity_fraction_0C)
    return dod * f_t * peukert_discharge_time(pack.capacity, pack.rated_hours, current, pack.peukert_exponent)


def capacity_for_duration(duration, current, rated_hours, peukert_exponent, usable_fraction):
    """Capacity [A*s] whose discharge time at I is ``duration``: C = I H (t / (DoD f_T H))^(1/k).

    The inverse of :func:`discharge_time`; ``usable_fraction`` = DoD f_T.

    Parameters
    ----------
    duration : float or array_like
        Required discharge time t [s].
    current : float or array_like
        Constant discharge current I [A].
    rated_hours : float
        Rated-hour basis H of the capacity [s].
    peukert_exponent : float
        Peukert exponent k [-].
    usable_fraction : float
        Usable fraction of the capacity, DoD f_T [-].

    Returns
    -------
    float or numpy.ndarray
        Rated capacity C [A*s].

    References
    ----------
    Peukert's law inverted (docs/power.md, section 4).
    """
    return current * rated_hours * (duration / (usable_fraction * rated_hours)) ** (1.0 / peukert_exponent)


def pack_current(pack_voltage, *, number_of_motors, bridge_input_voltage, motor_current, drivers_current,
                 electronics_current):
    """Current drawn from a pack of voltage V_pack [V] at the motors' operating point [A].

    PWM bridge power balance: the pack delivers the bridge's input power (v_m + V_drop) i per motor at its
    voltage, I = n (v_m + V_drop) i / V_pack + I_drivers + I_electronics. Broadcasts over pack voltages.

    Parameters
    ----------
    pack_voltage : float or array_like
        Nominal pack voltage V_pack [V].
    number_of_motors : int
        Motors n (one per wheel).
    bridge_input_voltage : float
        Voltage one motor's bridge needs, terminal voltage plus driver drop v_m + V_drop [V].
    motor_current : float
        Armature current i of one motor [A].
    drivers_current : float
        Quiescent and logic current of all driver chips [A].
    electronics_current : float
        Current of the other electronics [A].

    Returns
    -------
    float or numpy.ndarray
        Current drawn from the pack [A].

    References
    ----------
    Kazeminasab et al., eq 4 (operating point) and Fig. 10 (battery loop); docs/power.md.
    """
    motors = number_of_motors * bridge_input_voltage * motor_current / np.asarray(pack_voltage, dtype=float)
    return motors + drivers_current + electronics_current


@dataclass(frozen=True)
class SupplyPoint:
    """The pack's terminal voltage under the load and the current it delivers, by fixed-point iteration [SI].

    Parameters
    ----------
    open_circuit_voltage : float
        Open-circuit voltage V_oc the iteration starts from (the nominal or the cut-off voltage) [V].
    internal_resistance : float
        Internal resistance R_int [ohm].
    voltage : float
        Terminal voltage V = V_oc - R_int I at the fixed point [V]; 0 when the pack cannot hold the load.
    current : float
        Current I(V) drawn at that voltage [A]; ``inf`` when the pack cannot hold the load.
    iterations : tuple of (float, float)
        (terminal voltage [V], current [A]) after each iteration: I_k = I(V_{k-1}), V_k = V_oc - R_int I_k.
    converged : bool
        True when |V_k - V_{k-1}| fell below the tolerance; False when the voltage collapsed (the power asked
        exceeds (V_oc - R_int I_const)^2 / (4 R_int)) or the iterations ran out.
    """

    open_circuit_voltage: float
    internal_resistance: float
    voltage: float
    current: float
    iterations: tuple[tuple[float, float], ...]
    converged: bool

    @property
    def sag(self) -> float:
        """Voltage lost in the internal resistance, V_oc - V [V]."""
        return self.open_circuit_voltage - self.voltage

    def iteration_rows(self, corner: str) -> list[dict]:
        """The iterations as JSON rows ``{supply, iteration, terminal_voltage_V, current_A}``.

        Parameters
        ----------
        corner : str
            Name of the supply corner the rows belong to (``"nominal"``, ``"end_of_discharge"``).

        Returns
        -------
        list of dict
            One row per iteration, numbered from 1.
        """
        return [{"supply": corner, "iteration": k, "terminal_voltage_V": v, "current_A": i}
                for k, (v, i) in enumerate(self.iterations, 1)]


def loaded_supply(open_circuit_voltage, internal_resistance, *, number_of_motors, bridge_input_voltage,
                  motor_current, drivers_current, electronics_current, tolerance=1e-9,
                  max_iterations=100) -> SupplyPoint:
    """Terminal voltage of a pack under the load of the motors' PWM bridges: V = V_oc - R_int I(V).

    The current depends on the voltage it is delivered at (:func:`pack_current`: the bridges draw a power
    n (v_m + V_drop) i, the drivers and electronics a constant current), so the terminal voltage is the fixed point
    of V_k = V_oc - R_int I(V_{k-1}), started at V_0 = V_oc. The map contracts while R_int P / V^2 < 1 (a few
    iterations for a Li-ion pack); the exact root is the larger one of V^2 - (V_oc - R_int I_c) V + R_int P = 0.
    With V_oc = V_pack it gives the nominal supply, with V_oc = V_cutoff the end-of-discharge supply
    V_eod = V_cutoff - R_int I(V_eod).

    Parameters
    ----------
    open_circuit_voltage : float
        Open-circuit voltage V_oc of the pack [V] (nominal voltage or cut-off voltage).
    internal_resistance : float
        Internal resistance R_int of the pack [ohm].
    number_of_motors : int
        Motors n (one per wheel).
    bridge_input_voltage : float
        Voltage one motor's bridge needs, v_m + V_drop [V].
    motor_current : float
        Armature current i of one motor [A].
    drivers_current : float
        Quiescent and logic current of all driver chips [A].
    electronics_current : float
        Current of the other electronics [A].
    tolerance : float, optional
        Relative change of V (to V_oc) below which the iteration stops [-].
    max_iterations : int, optional
        Largest number of iterations.

    Returns
    -------
    SupplyPoint
        Terminal voltage, current, every iteration, and whether the iteration converged.

    References
    ----------
    Kazeminasab et al., section V.A (the gear-motors powered from the battery through the L298N); docs/power.md,
    section 5 (voltage budget).
    """
    v_oc = float(open_circuit_voltage)
    r = float(internal_resistance)

    def current(v: float) -> float:
        return float(pack_current(v, number_of_motors=number_of_motors, bridge_input_voltage=bridge_input_voltage,
                                  motor_current=motor_current, drivers_current=drivers_current,
                                  electronics_current=electronics_current))

    rows: list[tuple[float, float]] = []
    v = v_oc
    if not v_oc > 0:
        return SupplyPoint(v_oc, r, 0.0, math.inf, (), False)
    for _ in range(max_iterations):
        i = current(v)
        v_next = v_oc - r * i
        rows.append((v_next, i))
        if not v_next > 0:  # the voltage collapses: the pack cannot deliver the bridges' power
            return SupplyPoint(v_oc, r, 0.0, math.inf, tuple(rows), False)
        if abs(v_next - v) <= tolerance * v_oc:
            return SupplyPoint(v_oc, r, v_next, current(v_next), tuple(rows), True)
        v = v_next
    return SupplyPoint(v_oc, r, v, current(v), tuple(rows), False)


@dataclass(frozen=True)
class PackScreening:
    """The packs the Fig. 10 loop may choose from (:func:`screen_packs`) and why the others were left out.

    Parameters
    ----------
    candidates : list of BatteryPack
        The packs that fit the case and meet the voltage and current constraints; when none meets them, the one
        pack that comes closest (``constraints_met`` False).
    rejected : list of dict
        ``{battery, reason}`` for each pack left out.
    constraints_met : bool
        True when ``candidates`` meet the voltage and current constraints; False when none does and the closest
        pack is taken (its ``battery.voltage`` or ``battery.current`` margin then fails).
    shortfall : str, optional
        Why no pack meets the constraints (empty when they are met): the closest pack and its worst constraint.
    """

    candidates: list[BatteryPack]
    rejected: list[dict]
    constraints_met: bool
    shortfall: str = ""


def screen_packs(packs: Sequence[BatteryPack], *, case: Sequence[float], required_voltage: float,
                 current_for: Callable[[BatteryPack], float], voltage_detail: str = "",
                 voltage_for: Callable[[BatteryPack], float] | None = None,
                 corner: str = "under load") -> PackScreening:
    """The packs the Fig. 10 loop may choose from: the case is a filter, voltage and current are constraints.

    A pack that does not fit the case (length, width, height [m]) is left out. Of those that fit, the candidates
    are the ones whose terminal voltage ``voltage_for(pack)`` (default its nominal voltage) is at least
    ``required_voltage`` [V] (``voltage_detail`` says how it is made up) and whose current ``current_for(pack)``
    [A] is within its rating. When no pack meets both, the loop still gets one pack, the closest: the largest
    worst-constraint ratio min(V / V_required, I_max / I); its margins then fail (they are checked on the
    selected pack, so they can fail). Raises :class:`InfeasibleDesignError` only when no pack fits the case.

    Parameters
    ----------
    packs : sequence of BatteryPack
        Candidate packs.
    case : sequence of float
        Inside of the battery case, length, width, height [m].
    required_voltage : float
        Supply voltage the motors' bridges need, v_m + V_drop [V].
    current_for : callable
        Current a pack delivers at the operating point [A], ``current_for(pack)`` (at the constraint's corner,
        e.g. the end of discharge).
    voltage_detail : str, optional
        How ``required_voltage`` is made up, for the text.
    voltage_for : callable, optional
        Terminal voltage of a pack under the load [V], ``voltage_for(pack)``; default its nominal voltage.
    corner : str, optional
        Where ``voltage_for`` and ``current_for`` are evaluated, for the text (e.g. ``"at the end of discharge"``).

    Returns
    -------
    PackScreening
        The candidates, the packs left out with the reason, whether the constraints are met and why not.

    Raises
    ------
    InfeasibleDesignError
        When no pack fits the case.

    References
    ----------
    Kazeminasab et al., Fig. 10 (battery selection loop); docs/power.md, section 4.
    """
    def terminal(pack: BatteryPack) -> float:
        return pack.nominal_voltage if voltage_for is None else float(voltage_for(pack))

    def worst_ratio(pack: BatteryPack) -> float:
        current = float(current_for(pack))
        voltage_ratio = terminal(pack) / required_voltage if required_voltage > 0 else math.inf
        current_ratio = pack.max_continuous_current / current if current > 0 else math.inf
        ratio = min(voltage_ratio, current_ratio)
        return ratio if ratio == ratio else 0.0  # NaN (e.g. an unknown cut-off voltage) ranks last

    loaded = "" if voltage_for is None else f" {corner}"
    rejected: list[dict] = []
    accepted: list[BatteryPack] = []
    fitting: list[BatteryPack] = []
    for pack in packs:
        if not fits_case(pack, case):
            rejected.append({"battery": pack.name, "reason": f"box {pack.length * 1e3:.0f} x {pack.width * 1e3:.0f} x "
                             f"{pack.height * 1e3:.0f} mm does not fit the case"})
            continue
        fitting.append(pack)
        misses = _reasons(pack, terminal, current_for, required_voltage, loaded, voltage_detail)
        if misses:
            rejected.append({"battery": pack.name, "reason": "; ".join(misses)})
        else:
            accepted.append(pack)
    if accepted:
        return PackScreening(accepted, rejected, True)
    if not fitting:
        case_txt = f"{case[0] * 1e3:.0f} x {case[1] * 1e3:.0f} x {case[2] * 1e3:.0f} mm"
        smallest = min(packs, key=lambda p: p.length * p.width * p.height)
        raise InfeasibleDesignError(
            f"no candidate battery fits the case {case_txt}; the smallest is {smallest.name} "
            f"({smallest.length * 1e3:.0f} x {smallest.width * 1e3:.0f} x {smallest.height * 1e3:.0f} mm)",
            key="battery.case_length")
    closest = max(fitting, key=worst_ratio)  # the first of equals: the catalog order decides a tie
    rejected = [r for r in rejected if r["battery"] != closest.name]
    reason = "; ".join(_reasons(closest, terminal, current_for, required_voltage, loaded, voltage_detail))
    shortfall = (f"no candidate pack that fits the case meets the voltage and current constraints{loaded}; the "
                 f"closest, {closest.name}, is taken: {reason}")
    return PackScreening([closest], rejected, False, shortfall)


def _reasons(pack, terminal, current_for, required_voltage, loaded, voltage_detail) -> list[str]:
    """The constraints ``pack`` misses, as text (voltage first)."""
    reasons = []
    if not terminal(pack) >= required_voltage:
        reasons.append(f"{terminal(pack):.4g} V{loaded} is below the {required_voltage:.4g} V the motors "
                       f"need{voltage_detail}")
    if not current_for(pack) <= pack.max_continuous_current:
        reasons.append(f"{current_for(pack):.3g} A{loaded} exceeds its {pack.max_continuous_current:.3g} A rating")
    return reasons


def fits_case(pack: BatteryPack, case: Sequence[float]) -> bool:
    """Whether the pack's box fits the case box in some orientation (sorted sides compared).

    Parameters
    ----------
    pack : BatteryPack
        The pack; its ``length``, ``width`` and ``height`` [m] are compared.
    case : sequence of float
        The three inner dimensions of the battery case [m], in any order.

    Returns
    -------
    bool
        True when every sorted pack side is at most the matching sorted case side.
    """
    return all(p <= c for p, c in zip(sorted((pack.length, pack.width, pack.height)), sorted(case), strict=True))


@dataclass(frozen=True)
class Iteration:
    """One pass of the Fig. 10 loop [SI].

    Parameters
    ----------
    duration : float
        Assumed operation duration h [s].
    capacity : float
        Eq 18 capacity for h [A*s].
    battery : str
        Name of the pack selected in this pass.
    selected_capacity : float
        Rated capacity of the selected pack [A*s].
    current : float
        Current drawn from this pack at the extreme condition [A].
    discharge_time : float
        Discharge time of the selected pack at that current [s].
    capacity_limited : bool
        True when no pack in the case reaches the eq 18 capacity (the largest was taken).
    """

    duration: float            # assumed operation duration h [s]
    capacity: float            # eq 18 capacity for h [A*s]
    battery: str
    selected_capacity: float   # [A*s]
    current: float             # drawn from this pack at the extreme condition [A]
    discharge_time: float      # [s]
    capacity_limited: bool     # no pack in the case reaches the eq 18 capacity

    def to_dict(self) -> dict:
        """JSON-able record of the pass, unit-suffixed keys (times in h, capacities in A*h, current in A).

        Returns
        -------
        dict
            Key (e.g. ``duration_h``, ``capacity_Ah``) -> value.
        """
        return {"duration_h": self.duration / HOUR, "capacity_Ah": self.capacity / HOUR, "battery": self.battery,
                "selected_capacity_Ah": self.selected_capacity / HOUR, "current_A": self.current,
                "discharge_time_h": self.discharge_time / HOUR, "capacity_limited": self.capacity_limited}


@dataclass
class BatterySizing:
    """Result of :func:`size_battery`.

    Parameters
    ----------
    pack : BatteryPack
        The chosen pack: the pack of ``iterations[selected_iteration]``.
    current : float
        Current drawn from it at the extreme condition [A].
    discharge_time : float
        Its usable discharge time at that current [s].
    target_duration : float
        Required operation duration [s].
    converged : bool
        True when the loop ended on a pack that meets the target.
    reason : str
        Why the loop stopped and why this pack, one sentence.
    iterations : list of Iteration
        The passes of the Fig. 10 loop, in order.
    selected_iteration : int, optional
        Index (from 0) of the row of ``iterations`` that is the answer; -1 (the default) is the last row.
    steps : list of CalcStep, optional
        Calculation-sheet entries (filled by the pipeline step).
    supply_nominal : SupplyPoint or None, optional
        The chosen pack's terminal voltage and current at its nominal voltage (filled by the pipeline step).
    supply_end_of_discharge : SupplyPoint or None, optional
        The same at its cut-off voltage (filled by the pipeline step).
    """

    pack: BatteryPack
    current: float
    discharge_time: float
    target_duration: float
    converged: bool
    reason: str
    iterations: list[Iteration]
    selected_iteration: int = -1
    steps: list[CalcStep] = field(default_factory=list)
    supply_nominal: SupplyPoint | None = None
    supply_end_of_discharge: SupplyPoint | None = None


def size_battery(*, packs: Sequence[BatteryPack], current_for: Callable[[BatteryPack], float],
                 number_of_motors: int, rated_power: float, motor_nominal_voltage: float, target_duration: float,
                 temperature: float, depth_of_discharge: float | None = None, tolerance: float = 0.05,
                 max_iterations: int = 30) -> BatterySizing:
    """The Fig. 10 loop over candidate ``packs`` (screened by :func:`screen_packs`: case, voltage, current).

    Iteration k, every choice made inside the iteration: C_k = n P h_k / V_n (eq 18); pack_k = the smallest
    candidate (by capacity, then mass) with C >= C_k, the largest when none (``capacity_limited``);
    I_k = ``current_for(pack_k)``, the current this pack draws; t_k = its discharge time at I_k. Then:

    * target <= t_k <= (1 + tol) target: converged, the answer is this row (the last one);
    * pack_k was selected before, with another pack in between: a cycle. The catalog has no pack between the
      two sides of the target; the answer is, among the rows of the cycle, the pack of smallest capacity whose
      discharge time meets the target (the paper's minimum battery), or the longest-lasting one when none does;
    * t_k > (1 + tol) target and pack_k is the smallest candidate: nothing smaller exists; converged;
    * t_k < target and pack_k is the largest candidate: no pack reaches the target; the answer is this row,
      the best achievable (not converged);
    * otherwise h_{k+1} = h_k target / t_k (eq 18 corrected by the modelled current) and the loop goes on;
      after ``max_iterations`` passes the answer is the last row (not converged).

    Nothing is precomputed over the catalog: the answer is always a row of the iteration table.

    Parameters
    ----------
    packs : sequence of BatteryPack
        Candidate packs (:func:`screen_packs`: they fit the case and meet the voltage and current constraints,
        or are the one closest pack).
    current_for : callable
        ``current_for(pack) -> float``: the current [A] the motors draw from ``pack`` at the extreme condition.
    number_of_motors : int
        Number of gear-motors n of eq 18.
    rated_power : float
        Rated electrical power P of one motor [W].
    motor_nominal_voltage : float
        Nominal motor voltage V_n of eq 18 [V].
    target_duration : float
        Required operation duration [s].
    temperature : float
        Battery temperature [K].
    depth_of_discharge : float, optional
        Usable depth of discharge [-]; default each pack's ``usable_dod``.
    tolerance : float, optional
        Relative tolerance tol of the agreement target <= t_k <= (1 + tol) target [-].
    max_iterations : int, optional
        Largest number of passes.

    Returns
    -------
    BatterySizing
        The chosen pack (a row of the table), its current and discharge time, whether the loop converged and
        why it stopped, every pass and the index of the answer's row.

    Raises
    ------
    ValueError
        When ``packs`` is empty.

    References
    ----------
    Kazeminasab et al., Fig. 10 (recursive battery sizing) with eq 18; docs/power.md, section 4.
    """
    if not packs:
        raise ValueError("size_battery needs at least one candidate pack")
    ordered = sorted(packs, key=lambda p: (p.capacity, p.mass))
    by_name = {p.name: p for p in ordered}
    only = len(ordered) == 1
    iterations: list[Iteration] = []
    h = target_duration
    reason = f"stopped after max_iterations = {max_iterations}; the last iteration's pack is taken"
    converged = False
    selected = -1

    def meets(row: Iteration) -> bool:
        return row.discharge_time >= target_duration

    # The loop (docstring); ``selected`` is the index of the answer's row, -1 the last row.
    for _ in range(max_iterations):
        c_k = float(eq18_capacity(number_of_motors, rated_power, h, motor_nominal_voltage))
        bigger = [p for p in ordered if p.capacity >= c_k]
        pick = bigger[0] if bigger else ordered[-1]
        i_k = float(current_for(pick))
        t_k = float(discharge_time(pick, i_k, temperature, depth_of_discharge))
        row = Iteration(h, c_k, pick.name, pick.capacity, i_k, t_k, not bigger)
        earlier = [k for k, it in enumerate(iterations) if it.battery == pick.name]
        iterations.append(row)
        if target_duration <= t_k <= (1.0 + tolerance) * target_duration:
            converged, reason = True, f"discharge time within {tolerance:.3g} of the target duration"
            break
        if earlier and iterations[-2].battery != pick.name:
            cycle = list(range(earlier[-1], len(iterations)))
            names = list(dict.fromkeys(iterations[k].battery for k in cycle))
            meeting = [k for k in cycle if meets(iterations[k])]
            if meeting:
                best = min(meeting, key=lambda k: (by_name[iterations[k].battery].capacity,
                                                   by_name[iterations[k].battery].mass, -k))
                converged = True
                reason = (f"cycle between catalog packs {', '.join(names)}: no pack lasts within {tolerance:.3g} of "
                          f"the target; {iterations[best].battery} is taken, the smallest pack of the cycle whose "
                          f"discharge time meets the target")
            else:
                best = max(cycle, key=lambda k: (iterations[k].discharge_time, -k))
                reason = (f"cycle between catalog packs {', '.join(names)}: none meets the target; "
                          f"{iterations[best].battery} is taken, the longest-lasting pack of the cycle (best "
                          f"achievable shown)")
            selected = best
            break
        if t_k > (1.0 + tolerance) * target_duration and pick is ordered[0]:
            converged = True
            reason = ("the only candidate pack meets the target" if only else
                      "the smallest candidate pack already lasts longer than the target (catalog step)")
            break
        if t_k < target_duration and pick is ordered[-1]:
            reason = ("the only candidate pack falls short of the target duration" if only else
                      "no candidate pack within the case limits reaches the target duration") + \
                "; best achievable shown"
            break
        h = h * target_duration / t_k if t_k > 0 else h * 2.0
        if not math.isfinite(h) or h <= 0:
            reason = "assumed duration left the finite positive range; the last iteration's pack is taken"
            break
    answer = iterations[selected]
    pack = by_name[answer.battery]
    return BatterySizing(pack=pack, current=answer.current, discharge_time=answer.discharge_time,
                         target_duration=target_duration, converged=converged, reason=reason, iterations=iterations,
                         selected_iteration=selected % len(iterations))


def loaded_supplies(open_circuit_voltage, internal_resistance, *, number_of_motors, bridge_input_voltage,
                    motor_current, drivers_current, electronics_current, tolerance=1e-9,
                    max_iterations=100) -> list[SupplyPoint]:
    """:func:`loaded_supply` for M (pack, load) pairs at once: the fixed points iterated in lockstep.

    Every argument broadcasts to the M pairs; each pair stops on its own test, as :func:`loaded_supply` does,
    so each :class:`SupplyPoint` (voltage, current, every iteration, converged) is the scalar function's.

    Parameters
    ----------
    open_circuit_voltage : array_like
        Open-circuit voltage V_oc of each pair [V].
    internal_resistance : array_like
        Internal resistance R_int of each pair's pack [ohm].
    number_of_motors : int or array_like
        Motors n [-].
    bridge_input_voltage : float or array_like
        Voltage one motor's bridge needs, v_m + V_drop [V].
    motor_current : float or array_like
        Armature current i of one motor [A].
    drivers_current : float or array_like
        Quiescent and logic current of all driver chips [A].
    electronics_current : float or array_like
        Current of the other electronics [A].
    tolerance : float, optional
        Relative change of V (to V_oc) below which the iteration stops [-].
    max_iterations : int, optional
        Largest number of iterations.

    Returns
    -------
    list of SupplyPoint
        One per pair, equal to :func:`loaded_supply` on that pair.

    References
    ----------
    docs/power.md, section 5 (voltage budget).
    """
    v_oc, r, n, v_bridge, i_motor, i_drivers, i_el = (np.atleast_1d(np.asarray(a, dtype=float)) for a in
                                                       np.broadcast_arrays(open_circuit_voltage, internal_resistance,
                                                                           number_of_motors, bridge_input_voltage,
                                                                           motor_current, drivers_current,
                                                                           electronics_current))

    def current(v, rows):
        return pack_current(v, number_of_motors=n[rows], bridge_input_voltage=v_bridge[rows],
                            motor_current=i_motor[rows], drivers_current=i_drivers[rows],
                            electronics_current=i_el[rows])

    count = v_oc.size
    v = v_oc.copy()
    active = v_oc > 0
    status = np.zeros(count, dtype=np.int8)  # 0: ran out of iterations (or never started), 1: collapsed, 2: converged
    final_current = np.full(count, math.nan)
    steps_rows, steps_v, steps_i = [], [], []  # each iteration's active rows and their (V_k, I_k)
    for _ in range(max_iterations):
        rows = np.flatnonzero(active)
        if rows.size == 0:
            break
        i = current(v[rows], rows)
        v_next = v_oc[rows] - r[rows] * i
        collapsed = ~(v_next > 0)
        converged = ~collapsed & (np.abs(v_next - v[rows]) <= tolerance * v_oc[rows])
        final = current(np.where(converged, v_next, 1.0), rows)
        steps_rows.append(rows)
        steps_v.append(v_next)
        steps_i.append(i)
        status[rows[collapsed]] = 1
        status[rows[converged]] = 2
        final_current[rows[converged]] = final[converged]
        v[rows] = v_next
        active[rows[collapsed | converged]] = False
    left = np.flatnonzero(active)
    if left.size:
        final_current[left] = current(v[left], left)

    # Each pair's iterations in order: the iteration records sorted by pair (stable keeps the iteration order).
    histories: list[tuple] = [()] * count
    if steps_rows:
        all_rows = np.concatenate(steps_rows)
        order = np.argsort(all_rows, kind="stable")
        pairs = list(zip(np.concatenate(steps_v)[order].tolist(), np.concatenate(steps_i)[order].tolist(),
                         strict=True))
        counts = np.bincount(all_rows, minlength=count).tolist()
        start = 0
        for k, n_steps in enumerate(counts):
            if n_steps:
                histories[k] = tuple(pairs[start:start + n_steps])
                start += n_steps
    out: list[SupplyPoint] = []
    for k, (voc, resistance, state, voltage, amps, ran) in enumerate(zip(
            v_oc.tolist(), r.tolist(), status.tolist(), v.tolist(), final_current.tolist(),
            (v_oc > 0).tolist(), strict=True)):
        if not ran:  # no open-circuit voltage: no iteration
            out.append(SupplyPoint(voc, resistance, 0.0, math.inf, (), False))
        elif state == 1:
            out.append(SupplyPoint(voc, resistance, 0.0, math.inf, histories[k], False))
        else:
            out.append(SupplyPoint(voc, resistance, voltage, amps, histories[k], state == 2))
    return out


__all__.append("loaded_supplies")
