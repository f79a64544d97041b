"""The single pint unit registry of the package and the parser used at the config boundary.

Only ``inpipe_design.config`` knows about units: it turns strings such as ``"103 mm"`` or
``"4.5 in"`` into SI floats, and everything downstream works on plain floats (pint's advice:
one registry, strip units at the boundary).

Speed: building pint's registry costs about 0.7 s, more than the rest of a ``config validate``. It is built
on first use (``registry()``, or the module attribute ``ureg``), and what it says about each unit expression
(SI scale and offset, dimensionality, powers of radian and hertz) is kept in a small JSON file in the cache
folder (``<cache>/units/``, keyed by the pint version and this module's definitions), so a later run reads the
facts instead of importing pint. A file that does not parse or does not match is ignored and rebuilt.
"""

from __future__ import annotations

import contextlib
import hashlib
import json
import math
import os
import re
import tempfile
from dataclasses import asdict, dataclass
from functools import cache
from pathlib import Path
from typing import Any

__all__ = ["registry", "parse_quantity", "UnitParseError", "DIMENSIONS", "format_si", "MAX_QUANTITY_LENGTH",
           "ANGULAR_KINDS"]

#: Extra definitions of the package's registry; part of the unit-facts cache key.
_DEFINITIONS = ("percent_ = 0.01 = pct",)
_FACTS_FORMAT = 1
#: First line of the units cache file: the sha256 of the JSON below it follows (checked before any value is used).
_FACTS_HEADER = b"inpipe-units-cache sha256="


@cache
def registry():
    """The package's one pint registry (built on first use; offsets convert to base units)."""
    import pint

    reg = pint.UnitRegistry(autoconvert_offset_to_baseunit=True)
    for definition in _DEFINITIONS:
        reg.define(definition)
    return reg


def __getattr__(name: str) -> Any:
    if name == "ureg":  # the registry, built when first asked for
        return registry()
    raise AttributeError(f"module {__name__!r} has no attribute {name!r}")

# Name of each physical kind used in the schema -> (pint dimensionality string, SI unit label).
DIMENSIONS: dict[str, tuple[str, str]] = {
    "dimensionless": ("dimensionless", "1"),
    "length": ("[length]", "m"),
    "area": ("[length] ** 2", "m^2"),
    "mass": ("[mass]", "kg"),
    "time": ("[time]", "s"),
    "angle": ("dimensionless", "rad"),
    "speed": ("[length] / [time]", "m/s"),
    "force": ("[force]", "N"),
    "pressure": ("[pressure]", "Pa"),
    "temperature": ("[temperature]", "K"),
    "density": ("[mass] / [length] ** 3", "kg/m^3"),
    "voltage": ("[electric_potential]", "V"),
    "current": ("[current]", "A"),
    "charge": ("[charge]", "C"),
    "power": ("[power]", "W"),
    "energy": ("[energy]", "J"),
    "torque": ("[force] * [length]", "N*m"),
    "resistance": ("[electric_potential] / [current]", "ohm"),
    "inductance": ("[magnetic_flux] / [current]", "H"),
    "inertia": ("[mass] * [length] ** 2", "kg*m^2"),
    "stiffness": ("[force] / [length]", "N/m"),
    "angular_speed": ("1 / [time]", "rad/s"),
    "torque_constant": ("[force] * [length] / [current]", "N*m/A"),
    "speed_constant": ("1 / [time] / [electric_potential]", "rad/s/V"),
    "frequency": ("1 / [time]", "Hz"),
    "specific_energy": ("[energy] / [mass]", "J/kg"),
    "energy_density": ("[energy] / [length] ** 3", "J/m^3"),
    "rotational_damping": ("[force] * [length] * [time]", "N*m*s"),
    "noise_density_rate": ("1 / [time] ** 0.5", "rad/s/sqrt(Hz)"),
    "noise_density_accel": ("[length] / [time] ** 1.5", "m/s^2/sqrt(Hz)"),
    "acceleration": ("[length] / [time] ** 2", "m/s^2"),
    "angular_acceleration": ("1 / [time] ** 2", "rad/s^2"),
}

_EXAMPLES = {
    "length": "'103 mm'",
    "mass": "'2.2 kg'",
    "speed": "'0.5 m/s'",
    "force": "'6 N'",
    "pressure": "'413 kPa'",
    "temperature": "'10 degC'",
    "voltage": "'12 V'",
    "current": "'1.5 A'",
    "charge": "'15 A*h'",
    "time": "'3 h'",
    "angle": "'20 deg'",
    "angular_speed": "'20 rad/s'",
    "angular_acceleration": "'0.5 rad/s^2'",
    "noise_density_rate": "'0.007 deg/s/Hz^0.5'",
    "frequency": "'100 Hz'",
    "stiffness": "'800 N/m'",
    "torque": "'0.1 N*m'",
    "power": "'8 W'",
    "dimensionless": "'0.8'",
}


class UnitParseError(ValueError):
    """The text is not a quantity of the expected kind."""


#: Longest quantity text read (characters); longer text is an error before any parsing.
MAX_QUANTITY_LENGTH = 500
#: Largest magnitude of a unit exponent (``m^3``, ``Hz**0.5``) and deepest nesting of parentheses.
MAX_UNIT_EXPONENT = 10
MAX_UNIT_DEPTH = 4

# A number: optional sign, digits with an optional decimal point (or a leading point), optional exponent.
# No arithmetic: '9**9' or '2*3 m' are not numbers. Each sub-pattern is a plain run, so matching is linear.
_NUMBER = re.compile(r"[+-]?(?:[0-9]+(?:\.[0-9]*)?|\.[0-9]+)(?:[eE][+-]?[0-9]+)?")
_NON_FINITE = re.compile(r"[+-]?(?:inf|infinity|nan)\b", re.IGNORECASE)
# Unit expression tokens: names (letters first, then letters/digits/_; 'g0', 'degC'), '%', the operators,
# parentheses, exponent numbers and white space (an implicit product: 'N m').
_UNIT_HINT = "(a unit is names with *, /, ^ and parentheses, e.g. 'kN/m', 'N*m', 'm/s^2', '1/s')"
_TOKEN = re.compile(r"\s+|\*\*|[*/^()%]|[^\W\d_]\w*|[+-]?[0-9]+(?:\.[0-9]+)?")


def example_for(kind: str) -> str:
    """A short example string for a kind of quantity, used in error messages."""
    return _EXAMPLES.get(kind, f"a value in {DIMENSIONS[kind][1]}")


def _shown(text: str, limit: int = 60) -> str:
    """The offending text, cut so that a message stays one readable line."""
    return repr(text if len(text) <= limit else f"{text[:limit - 5]}...")


class _UnitGrammar:
    """Recursive-descent check of a unit expression; returns a canonical string for pint.

    ``expr := term (('*' | '/' | space) term)*``, ``term := atom (('^' | '**') exponent)?``,
    ``atom := name | '%' | '(' expr ')' | '1'`` (the '1' only in ``1/s``), ``exponent := [sign] number`` or
    ``'(' [sign] number ')'``, with ``|exponent| <= MAX_UNIT_EXPONENT``. A leading '/' means ``1/...``.
    """

    def __init__(self, text: str):
        self.text = text
        self.tokens: list[str] = []
        position = 0
        while position < len(text):
            match = _TOKEN.match(text, position)
            if match is None:
                raise UnitParseError(f"cannot read the unit {_shown(text)}: unexpected character "
                                     f"{text[position]!r} {_UNIT_HINT}")
            token = match.group()
            self.tokens.append(" " if token.isspace() else token)
            position = match.end()
        self.index = 0

    def _peek(self, skip_space: bool = True) -> str | None:
        index = self.index
        while skip_space and index < len(self.tokens) and self.tokens[index] == " ":
            index += 1
        return self.tokens[index] if index < len(self.tokens) else None

    def _take(self) -> str:
        while self.tokens[self.index] == " ":
            self.index += 1
        token = self.tokens[self.index]
        self.index += 1
        return token

    def _fail(self, what: str) -> UnitParseError:
        return UnitParseError(f"cannot read the unit {_shown(self.text)}: {what} {_UNIT_HINT}")

    def parse(self) -> str:
        if self._peek() == "/":
            self._take()
            result = "1 / " + self._expr(0)
        else:
            result = self._expr(0)
        if self._peek() is not None:
            raise self._fail(f"unexpected {self._peek()!r}")
        return result

    def _expr(self, depth: int) -> str:
        parts = [self._term(depth)]
        while True:
            token = self._peek()
            if token in ("*", "/"):
                self._take()
                parts.append(f" {token} ")
            elif token is not None and (token == "(" or token == "%" or token[0].isalpha()):
                parts.append(" * ")  # 'N m' is a product, as in pint
            else:
                return "".join(parts)
            parts.append(self._term(depth))

    def _term(self, depth: int) -> str:
        atom = self._atom(depth)
        if self._peek() in ("^", "**"):
            self._take()
            exponent = self._exponent()
            # pint cannot parse 'kg ** 0' (KeyError 'kilogram'); kg/kg is the same unit, 1, and names kg still
            atom = f"({atom} / {atom})" if exponent in ("(0)", "(-0)") else f"{atom} ** {exponent}"
        return atom

    def _atom(self, depth: int) -> str:
        token = self._peek()
        if token is None:
            raise self._fail("a unit name is missing at the end")
        self._take()
        if token == "(":
            if depth >= MAX_UNIT_DEPTH:
                raise self._fail(f"more than {MAX_UNIT_DEPTH} levels of parentheses")
            inner = self._expr(depth + 1)
            if self._peek() != ")":
                raise self._fail("a ')' is missing")
            self._take()
            return f"({inner})"
        if token == "%":
            return "percent"
        if token == "1" and self._peek() == "/":
            return "1"
        if token[0].isalpha():
            return token
        if token in ("*", "**", "^", "/") or token[0].isdigit() or token[0] in "+-":
            raise self._fail(f"arithmetic is not evaluated (got {token!r} where a unit name belongs); "
                             f"give one number then its unit")
        raise self._fail(f"expected a unit name, got {token!r}")

    def _exponent(self) -> str:
        token = self._peek()
        closing = token == "("
        if closing:
            self._take()
            token = self._peek()
        if token is None or not _NUMBER.fullmatch(token):
            raise self._fail("an exponent must be a number, e.g. 'm^2', 's^-1', 'Hz**0.5'")
        self._take()
        if closing:
            if self._peek() != ")":
                raise self._fail("a ')' is missing")
            self._take()
        value = float(token)
        if abs(value) > MAX_UNIT_EXPONENT:
            raise self._fail(f"the exponent {token} is outside -{MAX_UNIT_EXPONENT}..{MAX_UNIT_EXPONENT}")
        return f"({value:g})"


def _split_quantity(text: str) -> tuple[float, str]:
    """The number (as a float, never evaluated arithmetic) and the unit text of a quantity string."""
    if _NON_FINITE.match(text):
        raise UnitParseError("value is not finite")
    match = _NUMBER.match(text)
    if match is None:
        if text[:1].isalpha() or text[:1] in "%(":
            raise UnitParseError("cannot read this as a quantity: the number is missing; give a number then "
                                 "its unit, e.g. '2.2 kg'")
        raise UnitParseError(f"cannot read {_shown(text)} as a quantity: it must start with a number, "
                             f"e.g. '103 mm', '1.5e-3 m', '42 kN/m'")
    number_text = match.group()
    number = float(number_text)  # digits and an exponent only: no evaluation, linear in the length
    if math.isinf(number):
        raise UnitParseError("the number is out of float range (at most about 1.8e308)")
    if number == 0.0 and any(c in "123456789" for c in number_text.lower().split("e")[0]):
        raise UnitParseError("the number is out of float range (too close to zero, below 5e-324)")
    return number, text[match.end():].strip()


@dataclass(frozen=True)
class _UnitFacts:
    """What pint says about one unit expression: SI = scale * number + offset, and its dimensions."""

    scale: float
    offset: float
    dimensions: dict
    radians: float
    hertz: float
    label: str
    error: str = ""  # pint could not convert it to base units (e.g. degC in a product)


_FACTS: dict[str, _UnitFacts] = {}
_FACTS_LOADED = False


def _facts_path() -> Path | None:
    try:
        import importlib.metadata

        from inpipe_design.config.paths import cache_root

        version = importlib.metadata.version("pint")
    except Exception:  # noqa: BLE001 - no cache then, pint answers every time
        return None
    tag = f"{_FACTS_FORMAT}-{'|'.join(_DEFINITIONS)}"

    return cache_root() / "units" / f"pint-{version}-{hashlib.sha256(tag.encode()).hexdigest()[:8]}.json"


def _load_facts() -> None:
    global _FACTS_LOADED
    _FACTS_LOADED = True
    path = _facts_path()
    if path is None or not path.is_file():
        return
    try:
        header, _, body = path.read_bytes().partition(b"\n")
        if header != _FACTS_HEADER + hashlib.sha256(body).hexdigest().encode("ascii"):
            raise ValueError("checksum mismatch")  # damaged since it was written: pint answers, the file is redone
        data = json.loads(body.decode("utf-8"))
        for key, value in data.get("units", {}).items():
            _FACTS.setdefault(key, _UnitFacts(**value))
        _KIND_DIMENSIONS.update({k: v for k, v in data.get("kinds", {}).items() if k not in _KIND_DIMENSIONS})
    except (OSError, ValueError, TypeError):  # damaged or foreign: ignored, rebuilt from pint
        _FACTS.clear()
        with contextlib.suppress(OSError):
            path.unlink()


def _store_facts() -> None:
    path = _facts_path()
    if path is None:
        return
    data = {"units": {k: asdict(v) for k, v in _FACTS.items()}, "kinds": dict(_KIND_DIMENSIONS)}
    try:
        path.parent.mkdir(parents=True, exist_ok=True)
        handle, temporary = tempfile.mkstemp(prefix=".units-", dir=path.parent)
        body = json.dumps(data).encode("utf-8")
        with os.fdopen(handle, "wb") as out:
            out.write(_FACTS_HEADER + hashlib.sha256(body).hexdigest().encode("ascii") + b"\n" + body)
        os.replace(temporary, path)
    except OSError:  # a cache only saves time
        with contextlib.suppress(OSError, UnboundLocalError):
            os.unlink(temporary)


def _dimensions_of(container) -> dict:
    return {str(k): float(v) for k, v in dict(container).items()}


def _facts_from_pint(canonical: str, text: str) -> _UnitFacts:
    reg = registry()
    try:
        if "/" in canonical:  # 'foo / foo' (a zero power, from the grammar) cancels before pint looks the name up
            for name in set(re.findall(r"[A-Za-z_][A-Za-z0-9_]*", canonical)):
                reg.parse_units(name)
        units = reg.parse_units(canonical)
    except Exception as exc:  # pint: UndefinedUnitError and relatives for a name it does not know
        name = getattr(exc, "unit_names", None) or getattr(exc, "args", [""])[:1]
        shown = name[0] if isinstance(name, list | tuple) and name else name
        hint = f" (unknown unit {str(shown)!r})" if shown else ""
        raise UnitParseError(f"cannot read {_shown(text)} as a quantity{hint}") from None
    _, root = reg.get_root_units(units)
    common = {"dimensions": _dimensions_of(units.dimensionality),
              "radians": float(dict(root._units).get("radian", 0.0)),
              "hertz": float(sum(p for n, p in dict(units._units).items() if n.endswith("hertz"))),
              "label": f"{units:~}"}
    try:
        offset = float(reg.Quantity(0.0, units).to_base_units().magnitude)
        scale = float(reg.Quantity(1.0, units).to_base_units().magnitude) - offset
    except Exception:  # noqa: BLE001 - e.g. an offset unit in a product: pint cannot convert it
        return _UnitFacts(math.nan, math.nan, error="cannot convert", **common)
    if offset == 0.0:  # keep pint's own factor exactly (1 * factor), not a difference
        scale = float(reg.Quantity(1.0, units).to_base_units().magnitude)
    return _UnitFacts(scale, offset, **common)


def _unit_facts(canonical: str, text: str) -> _UnitFacts:
    """The facts of a canonical unit expression: memory, then the cache file, then pint (and remember them)."""
    if not _FACTS_LOADED:
        _load_facts()
    facts = _FACTS.get(canonical)
    if facts is None:
        facts = _facts_from_pint(canonical, text)
        _FACTS[canonical] = facts
        _store_facts()
    return facts


#: Kind -> its dimensions as pint counts them ({"[length]": 1.0, ...}); filled from pint, cached with the units.
_KIND_DIMENSIONS: dict[str, dict] = {}


def _kind_dimensions(kind: str) -> dict:
    if kind not in _KIND_DIMENSIONS:
        if not _FACTS_LOADED:
            _load_facts()
    if kind not in _KIND_DIMENSIONS:
        _KIND_DIMENSIONS[kind] = _dimensions_of(registry().get_dimensionality(DIMENSIONS[kind][0]))
        _store_facts()
    return _KIND_DIMENSIONS[kind]


_DIMENSIONLESS = _UnitFacts(1.0, 0.0, {}, 0.0, 0.0, "")


def _to_quantity(text: str) -> tuple[float, _UnitFacts]:
    number, unit_text = _split_quantity(text)
    if not unit_text:
        return number, _DIMENSIONLESS
    return number, _unit_facts(_UnitGrammar(unit_text).parse(), text)


#: Kinds whose SI unit holds one radian (pint treats rad as dimensionless, so the unit must say it explicitly).
ANGULAR_KINDS = frozenset({"angle", "angular_speed", "angular_acceleration", "noise_density_rate", "speed_constant"})
#: Angular rates that may also be given in cycles (Hz): converted with 2 pi.
_CYCLE_RATE_KINDS = frozenset({"angular_speed", "angular_acceleration"})
TWO_PI = 2.0 * math.pi


def _angular_conversion(facts: _UnitFacts, kind: str, text: str) -> float:
    """The factor that makes pint's magnitude right for an angle-bearing or frequency kind (or raise).

    The radian power counts the root units (1 for deg, rad/s, rpm; 0 for Hz, 1/s, %); hertz is cycles per second.
    """
    radians = facts.radians
    if kind == "frequency":
        if radians == 1.0:
            return 1.0 / TWO_PI  # rad/s given for a frequency: cycles are radians over 2 pi
        if radians == 0.0:
            return 1.0
    elif kind in ANGULAR_KINDS:
        if radians == 1.0:
            return 1.0
        if radians == 0.0 and kind == "angle":
            raise UnitParseError(f"an angle needs a unit, e.g. '20 deg' (got {_shown(text)})")
        if radians == 0.0 and kind in _CYCLE_RATE_KINDS and facts.hertz == 1.0:
            return TWO_PI  # Hz given for an angular rate: one cycle is 2 pi rad
        label = kind.replace("_", " ")
        article = "an" if label[0] in "aeiou" else "a"
        raise UnitParseError(f"{_shown(text)} has no angle unit; {article} {label} [{DIMENSIONS[kind][1]}] needs one, "
                             f"e.g. {example_for(kind)}"
                             + (" (or Hz, converted with 2 pi)" if kind in _CYCLE_RATE_KINDS else ""))
    elif DIMENSIONS[kind][0] == "dimensionless" and radians != 0.0:
        raise UnitParseError(f"{_shown(text)} is an angle, but a dimensionless number is expected here")
    else:
        return 1.0
    raise UnitParseError(f"cannot read {_shown(text)} as a {kind.replace('_', ' ')}")


def parse_quantity(value: object, kind: str) -> float:
    """Parse ``value`` (``"103 mm"``, ``"0.8"``, ``12``) as a quantity of ``kind`` and return SI.

    Bare numbers are accepted only for dimensionless kinds; an angle always needs its unit (``"20 deg"``; pint
    treats rad as dimensionless, so a bare ``20`` would silently be 20 rad). An angular rate given in Hz is
    converted with 2 pi, a frequency given in rad/s with 1 / (2 pi); any other unit without an angle for an
    angular kind is rejected. Text is read by a grammar, never evaluated: a number (sign, digits,
    decimal point, exponent) then an optional unit expression (names, ``*``, ``/``, ``^`` or ``**`` with a
    number, parentheses). Raises :class:`UnitParseError` with a short reason otherwise.
    """
    if kind not in DIMENSIONS:
        raise KeyError(f"unknown quantity kind {kind!r}")
    dim, si_label = DIMENSIONS[kind]
    if isinstance(value, bool) or value is None:
        raise UnitParseError(f"expected a {kind.replace('_', ' ')} such as {example_for(kind)}")
    if isinstance(value, int | float):
        if kind == "angle":
            raise UnitParseError(f"an angle needs a unit, e.g. '20 deg' (got the bare number {value!r})")
        if dim == "dimensionless":
            try:
                number = float(value)
            except OverflowError:  # an int of hundreds of digits
                raise UnitParseError("out of float range (at most about 1.8e308)") from None
            if not math.isfinite(number):
                raise UnitParseError("value is not finite")
            return number
        raise UnitParseError(
            f"a bare number has no unit; expected a {kind.replace('_', ' ')} such as {example_for(kind)}"
        )
    if not isinstance(value, str) or not value.strip():
        raise UnitParseError(f"expected a {kind.replace('_', ' ')} such as {example_for(kind)}")
    if len(value) > MAX_QUANTITY_LENGTH:
        raise UnitParseError(f"too long for a quantity ({len(value)} characters, at most {MAX_QUANTITY_LENGTH})")
    text = value.strip()
    try:
        number, facts = _to_quantity(text)
        if facts.error:  # e.g. degC in a product
            raise UnitParseError(f"cannot convert {_shown(text)} to {si_label}")
        si = _to_si(number, facts, kind)  # the dimension first: '3 m' for an angle says so
        factor = _angular_conversion(facts, kind, text)
        return si if factor == 1.0 else float(f"{si * factor:.12g}")
    except UnitParseError:
        raise
    except (ArithmeticError, ValueError, TypeError):
        raise UnitParseError(f"cannot convert {_shown(text)} to {si_label}") from None


def _to_si(number: float, facts: _UnitFacts, kind: str) -> float:
    """SI magnitude of ``number`` in the unit of ``facts`` for ``kind``, or UnitParseError (wrong dimension,
    beyond float range)."""
    dim, si_label = DIMENSIONS[kind]
    if dim == "dimensionless":
        if facts.dimensions:
            raise UnitParseError(
                f"has unit '{facts.label}' but {'an angle [rad]' if kind == 'angle' else 'a dimensionless number'}"
                f" is expected, e.g. {example_for(kind)}"
            )
    elif facts.dimensions != _kind_dimensions(kind):
        shown = facts.label or "no unit"
        raise UnitParseError(
            f"has unit '{shown}' but a {kind.replace('_', ' ')} [{si_label}] is expected, "
            f"e.g. {example_for(kind)}"
        )
    magnitude = number * facts.scale + facts.offset if facts.offset else number * facts.scale
    if not math.isfinite(magnitude):
        raise UnitParseError(f"out of float range once converted to {si_label} (at most about 1.8e308)")
    # Unit conversion leaves binary noise (0.103 -> 0.10300000000000001); 12 significant digits is far
    # below any input's precision and keeps resolved configs and their hashes clean.
    return float(f"{magnitude:.12g}")


def format_si(value: float, kind: str) -> str:
    """Format an SI float with its SI unit label, e.g. ``0.103 m``."""
    return f"{value:.6g} {DIMENSIONS[kind][1]}"
