"""Pydantic field types for physical quantities.

A quantity field accepts a string with a unit (``"103 mm"``), a bare number for dimensionless
kinds, and stores the SI float. Range limits are checked on the SI value and reported in SI units.
"""

from __future__ import annotations

import functools
import math
import re
from typing import Annotated, Any

from pydantic import BaseModel, BeforeValidator, ConfigDict, ValidationInfo, WithJsonSchema

from inpipe_design.config.units import _NON_FINITE, _NUMBER, DIMENSIONS, example_for, parse_quantity

__all__ = ["Qty", "Section", "describe_range", "SafeName", "plain_number", "MAX_NAME_LENGTH", "NAME_RULE",
           "shown_value"]

#: Longest design, scenario or sweep name (it becomes a file or folder name).
MAX_NAME_LENGTH = 100
#: What a name may hold, in words, for the messages and the docs.
NAME_RULE = (f"letters, digits, '_', '-' and '.' (not only dots), at most {MAX_NAME_LENGTH} characters; "
             f"it becomes a file or folder name")
_NAME = re.compile(r"[A-Za-z0-9_.-]+")
#: The hidden folders the output writers make next to a target (report/output.py): no design may be named so.
_WORKING_NAME = re.compile(r"\..+\.(partial|old)-.*|\.staging-.*")


class Section(BaseModel):
    """Base of every config section: unknown keys are errors, values are validated on assignment.

    An assigned value is read as the loaded config holds it (``cfg.robot.mass = 2.6``: an SI float) or as text
    with a unit (``cfg.robot.mass = "2.6 kg"``); one out of range, of the wrong unit or of the wrong type raises
    :class:`~inpipe_design.errors.ConfigError` naming the key, and the section keeps its value.
    """

    model_config = ConfigDict(extra="forbid")

    def __setattr__(self, name: str, value: Any) -> None:
        if name not in type(self).model_fields:
            super().__setattr__(name, value)  # private attributes (_sources, _origin) and pydantic's own
            return
        from pydantic import ValidationError

        from inpipe_design.errors import ConfigError

        try:
            checked = _field_adapter(type(self), name).validate_python(value, context={"si": True})
        except ValidationError as exc:
            error = exc.errors()[0]
            message = str(error.get("msg", "not allowed")).removeprefix("Value error, ")
            raise ConfigError(f"{type(self).__name__}.{name} = {shown_value(value)}: {message}") from None
        # the field's own checks only: a rule between fields (give target_duration or mission_length) may hold
        # again after the next assignment; the loader and every step check the whole section
        super().__setattr__(name, checked)


@functools.cache
def _field_adapter(model: type[BaseModel], name: str) -> Any:
    from pydantic import TypeAdapter

    field = model.model_fields[name]
    return TypeAdapter(Annotated[field.annotation, *field.metadata] if field.metadata else field.annotation)


def describe_range(kind: str, gt=None, ge=None, lt=None, le=None) -> str:
    """Human text for an allowed range, e.g. ``'> 0 m'`` or ``'in (0, 2]'``."""
    unit = DIMENSIONS[kind][1]
    unit_txt = "" if unit == "1" else f" {unit}"
    low = f"({gt:g}" if gt is not None else (f"[{ge:g}" if ge is not None else None)
    high = f"{lt:g})" if lt is not None else (f"{le:g}]" if le is not None else None)
    if low and high:
        return f"in {low}, {high}{unit_txt}"
    if low:
        return (f"> {gt:g}" if gt is not None else f">= {ge:g}") + unit_txt
    if high:
        return (f"< {lt:g}" if lt is not None else f"<= {le:g}") + unit_txt
    return f"any{unit_txt}"


def Qty(kind: str, *, gt: float | None = None, ge: float | None = None, lt: float | None = None,
        le: float | None = None, doc: str = "") -> Any:
    """Annotated float type for a quantity of ``kind`` with optional SI range limits."""
    allowed = describe_range(kind, gt, ge, lt, le)

    def _validate(value: Any, info: ValidationInfo) -> float:
        # Re-validating an already resolved config (context={"si": True}) takes SI floats as is.
        si_floats = bool(info.context and info.context.get("si"))
        if si_floats and isinstance(value, str) and _NUMBER.fullmatch(value.strip()):
            value = plain_number(value)  # YAML reads 2e0 (no dot) as text: in SI mode it is the number 2
        if si_floats and isinstance(value, int | float) and not isinstance(value, bool):
            try:
                number = float(value)
            except OverflowError:  # an int of hundreds of digits
                raise ValueError("out of float range (at most about 1.8e308)") from None
            if not math.isfinite(number):  # as for a value with a unit: a design quantity is a finite number
                raise ValueError(f"not a finite number; give a finite SI value in {DIMENSIONS[kind][1]}")
        else:
            number = parse_quantity(value, kind)
        bad = (
            (gt is not None and not number > gt)
            or (ge is not None and not number >= ge)
            or (lt is not None and not number < lt)
            or (le is not None and not number <= le)
        )
        if bad:
            unit = DIMENSIONS[kind][1]
            shown = f"{number:.6g}" if unit == "1" else f"{number:.6g} {unit}"
            raise ValueError(f"out of range: {shown} is not {allowed}")
        return number

    si = DIMENSIONS[kind][1]
    schema = {
        "anyOf": [
            {"type": "string", "description": f"quantity with unit, e.g. {example_for(kind)}"},
            {"type": "number"},
            {
                "type": "object",
                "properties": {"value": {"type": ["string", "number"]}, "source": {"type": "string"}},
                "required": ["value"],
                "additionalProperties": False,
            },
        ],
        "description": f"{doc} [{si}], allowed {allowed}".strip(),
        "x-quantity-kind": kind,
        "x-si-unit": si,
    }
    return Annotated[float, BeforeValidator(_validate), WithJsonSchema(schema)]



def _check_name(value: Any) -> str:
    """A name that is safe as one file-name component: no separators, not '.' or '..', no control characters."""
    if not isinstance(value, str):
        raise ValueError(f"a name is text: {NAME_RULE}")
    if not value:
        raise ValueError(f"the name is empty; use {NAME_RULE}")
    if len(value) > MAX_NAME_LENGTH:
        raise ValueError(f"the name has {len(value)} characters; use {NAME_RULE}")
    if not _NAME.fullmatch(value):
        bad = next(c for c in value if not _NAME.fullmatch(c))
        raise ValueError(f"the character {bad!r} is not allowed in a name; use {NAME_RULE}")
    if set(value) == {"."}:
        raise ValueError(f"'{value}' names a folder itself, not a new one; use {NAME_RULE}")
    if _WORKING_NAME.fullmatch(value):
        raise ValueError(f"'{value}' has the form of the writers' working folders (.<name>.partial-*, "
                         f".<name>.old-*, .staging-*); use another name")
    return value


#: A design, scenario or sweep name: one safe file-name component.
SafeName = Annotated[str, BeforeValidator(_check_name),
                     WithJsonSchema({"type": "string", "pattern": r"^(?!\.+$)[A-Za-z0-9_.-]{1,100}$",
                                     "description": f"name: {NAME_RULE}"})]


def plain_number(value: Any, what: str = "") -> float:
    """A plain (unit-less) finite number from YAML: an int, a float or number text such as ``'1e-3'``.

    Raises ValueError in plain words (``what`` names the item, e.g. ``item 0 = '820 rad'``).
    """
    prefix = f"{what}: " if what else ""
    if isinstance(value, bool) or value is None:
        raise ValueError(f"{prefix}a plain number is expected here")
    if isinstance(value, int | float):
        try:
            number = float(value)
        except OverflowError:  # an int of hundreds of digits
            raise ValueError(f"{prefix}out of float range (at most about 1.8e308)") from None
    elif isinstance(value, str):
        text = value.strip()
        if _NON_FINITE.fullmatch(text):
            raise ValueError(f"{prefix}not a finite number")
        if len(text) > 400 or not _NUMBER.fullmatch(text):
            unit = any(c.isalpha() for c in text)
            raise ValueError(f"{prefix}a plain number is expected here{' (no unit)' if unit else ''}")
        number = float(text)
        if math.isinf(number):
            raise ValueError(f"{prefix}out of float range (at most about 1.8e308)")
    else:
        raise ValueError(f"{prefix}a plain number is expected here")
    if not math.isfinite(number):
        raise ValueError(f"{prefix}not a finite number")
    return number


def shown_value(value: Any, limit: int = 60) -> str:
    """repr of an offending value, cut to ``limit`` characters so that a message stays one readable line."""
    if isinstance(value, int) and not isinstance(value, bool) and value.bit_length() > 200:
        return f"<a number of about {int(value.bit_length() * math.log10(2)) + 1} digits>"
    if isinstance(value, str) and len(value) > 4 * limit:
        value = value[: 2 * limit]  # repr of a huge string is never needed whole
    try:
        text = repr(value)
    except (ValueError, RecursionError):  # an int past Python's digit limit deep inside, a self-containing list
        text = f"<a {type(value).__name__}>"
    return text if len(text) <= limit else f"{text[:limit - 5]}...{text[-2:]}"
