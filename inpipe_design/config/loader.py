"""Load a design file: YAML -> provenance split -> ``--set`` overrides -> validated :class:`DesignConfig`.

Errors come out as one :class:`~inpipe_design.errors.ConfigError` whose message names the key path,
the value, what is allowed, and the YAML line (or the ``--set`` option), e.g.::

    configs/x.yaml:12: robot.mass = '3 m': has unit 'm' but a mass [kg] is expected, e.g. '2.2 kg'
    --set control.lqr.Q: item 0 = '820 rad': a plain number is expected here (no unit)

Input is bounded before it is interpreted (docs/config.md, "Limits"): the file size, the length of any text
value, the number of values once YAML aliases are expanded (a "billion laughs" file fails at once), the
nesting depth, and numbers beyond float range.
"""

from __future__ import annotations

import copy
import difflib
import hashlib
import json
import math
import os
import re
from importlib import resources
from pathlib import Path
from typing import Any

import yaml
from pydantic import BaseModel, ValidationError

from inpipe_design.config.fields import shown_value
from inpipe_design.config.files import special_kind
from inpipe_design.config.schema import DesignConfig
from inpipe_design.errors import ConfigError

__all__ = [
    "load_config",
    "load_raw",
    "default_config_path",
    "apply_overrides",
    "parse_override",
    "config_from_raw",
    "config_to_si_dict",
    "config_hash",
    "plain_message",
    "plain_errors",
    "MAX_FILE_BYTES",
    "MAX_TEXT_LENGTH",
    "MAX_YAML_VALUES",
    "MAX_YAML_DEPTH",
    "UNITS_KEY",
]

# Keys of a provenance mapping: ``{value: "103 mm", source: "paper eq 17"}``.
_PROVENANCE_KEYS = {"value", "source"}

#: Largest design or sweep file read (bytes). The paper design is 12 kB.
MAX_FILE_BYTES = 1 << 20
#: Longest text value (characters), in a file or a ``--set`` value. Quantities have their own, shorter cap
#: (:data:`inpipe_design.config.units.MAX_QUANTITY_LENGTH`).
MAX_TEXT_LENGTH = 10_000
#: Most values (mapping keys, values and list items) a file may hold once YAML aliases are expanded.
MAX_YAML_VALUES = 100_000
#: Deepest nesting of mappings and lists (the paper design nests 4 deep).
MAX_YAML_DEPTH = 50
#: Most digits of a YAML integer: beyond about 309 digits no float holds it.
MAX_NUMBER_DIGITS = 310


def default_config_path() -> Path:
    """The bundled paper design, the default of every command.

    ``inpipe_design/data/paper.yaml`` of an installed package (the wheel copies the repository's
    ``configs/paper.yaml`` there), else the source tree's ``configs/paper.yaml``. ``inpipe config init`` writes an
    editable copy of it.
    """
    packaged = resources.files("inpipe_design").joinpath("data/paper.yaml")
    if packaged.is_file():
        return Path(str(packaged))
    # Running from a source tree (editable install or tests): the repo's configs/ folder.
    repo_copy = Path(__file__).resolve().parents[2] / "configs" / "paper.yaml"
    if repo_copy.is_file():
        return repo_copy
    raise ConfigError("the bundled paper design (paper.yaml) is missing from the installation")


class _Loader(getattr(yaml, "CSafeLoader", yaml.SafeLoader)):  # libyaml when present: fast and depth-capped
    """The safe YAML loader of design files (only plain data: mappings, lists, scalars)."""


class _LimitError(Exception):
    """A bounded-input check failed at ``line`` (1-based, or None) and key ``path``."""

    def __init__(self, line: int | None, path: tuple, text: str, shown: str | None = None):
        super().__init__(text)
        self.line, self.path, self.text, self.shown = line, path, text, shown

    def located(self, prefix: str) -> str:
        """``prefix: key = value: reason`` (key and value only when known)."""
        key = _dotted(self.path) if self.path else ""
        value = f" = {self.shown}" if self.shown else ""
        head = f"{key}{value}".strip()
        return f"{prefix}: {head}: {self.text}" if head else f"{prefix}: {self.text}"


def _printable(text: str) -> str:
    """``text`` with control and other unprintable characters escaped: a message stays one line."""
    return text if text.isprintable() else "".join(c if c.isprintable() else repr(c)[1:-1] for c in text)


def _dotted(path: tuple) -> str:
    return _printable(".".join(str(p) for p in path)) or "<top level>"


_CONSTRUCTOR = yaml.constructor.SafeConstructor()  # to try a typed scalar alone, with its line known
_TYPED = {"tag:yaml.org,2002:int": ("a whole number", _CONSTRUCTOR.construct_yaml_int),
          "tag:yaml.org,2002:float": ("a number", _CONSTRUCTOR.construct_yaml_float),
          "tag:yaml.org,2002:timestamp": ("a date", _CONSTRUCTOR.construct_yaml_timestamp)}


def _scalar_problem(node: yaml.ScalarNode) -> tuple[str, str] | None:
    """Why a typed scalar (int, float, date) cannot be read: too many digits, out of float range, malformed."""
    text = str(node.value)
    if node.tag not in _TYPED:
        return None
    if node.tag == "tag:yaml.org,2002:int":
        digits = sum(c.isdigit() for c in text)
        if digits > MAX_NUMBER_DIGITS:  # never handed to int(): Python refuses more than 4300 digits anyway
            return shown_value(text, 40), f"a number of {digits} digits is out of float range (at most about 1.8e308)"
    if node.tag in ("tag:yaml.org,2002:int", "tag:yaml.org,2002:float") and ":" in text:
        # YAML 1.1 reads 1:30 as 90 (base 60): never what a design value means
        return shown_value(text, 40), "a base-60 number (YAML 1.1 reads 1:30 as 90); write the value in decimal"
    what, construct = _TYPED[node.tag]
    try:
        value = construct(node)
    except (ValueError, TypeError, OverflowError, yaml.YAMLError):
        return shown_value(text, 40), f"not {what}"
    if node.tag == "tag:yaml.org,2002:float" and ":" not in text:
        plain = text.replace("_", "").lower()
        if math.isinf(value) and plain.lstrip("+-") != ".inf":
            return shown_value(text, 40), "out of float range (at most about 1.8e308)"
        if value == 0.0 and any(c in "123456789" for c in plain.split("e")[0]):
            return shown_value(text, 40), "out of float range (too close to zero, below 5e-324)"
    return None


def _check_tree(root: yaml.Node) -> None:
    """Bound a composed YAML graph before anything walks it as a tree.

    YAML aliases share nodes, so a short file can stand for an exponentially large tree ("billion laughs").
    This walk visits each node once (memoized) and computes the expanded count and depth arithmetically; it
    also finds an alias that contains itself, and checks each scalar's length and numeric range.
    Raises :class:`_LimitError`.
    """
    size: dict[int, int] = {}
    height: dict[int, int] = {}
    own_keys: dict[int, set[int]] = {}
    entered: set[int] = set()
    stack: list[tuple[yaml.Node, tuple, bool]] = [(root, (), False)]
    while stack:
        node, path, leaving = stack.pop()
        key = id(node)
        children = _children(node, path)
        if leaving:
            size[key] = min(1 + sum(size[id(c)] for c, _ in children), MAX_YAML_VALUES + 1)
            height[key] = 1 + max((height[id(c)] for c, _ in children), default=0)
            entered.discard(key)
            if height[key] > MAX_YAML_DEPTH:
                raise _LimitError(node.start_mark.line + 1, path, f"nested too deeply to be a design file "
                                  f"(more than {MAX_YAML_DEPTH} levels)")
            continue
        if key in size:
            continue
        if key in entered:
            raise _LimitError(node.start_mark.line + 1, path, "a YAML alias refers to itself")
        if isinstance(node, yaml.ScalarNode):
            text = str(node.value)
            if len(text) > MAX_TEXT_LENGTH:
                raise _LimitError(node.start_mark.line + 1, path, f"a text value of {len(text)} characters is too "
                                  f"long (at most {MAX_TEXT_LENGTH})")
            problem = _scalar_problem(node)
            if problem:
                raise _LimitError(node.start_mark.line + 1, path, problem[1], problem[0])
            size[key], height[key] = 1, 1
            continue
        if isinstance(node, yaml.MappingNode):
            _check_keys(node, path)
            own_keys[key] = {id(k) for k, _ in node.value}
        entered.add(key)
        stack.append((node, path, True))
        stack.extend((child, sub, False) for child, sub in reversed(children))
    # Without aliases the tree is the file itself (its size capped by MAX_FILE_BYTES): only an expansion is capped
    if size[id(root)] > MAX_YAML_VALUES and size[id(root)] > len(size):
        raise _LimitError(root.start_mark.line + 1, (), f"YAML aliases expand to more than {MAX_YAML_VALUES} values "
                          f"(a design file holds a few hundred); alias expansion is capped")
    root.inpipe_own_keys = own_keys  # type: ignore[attr-defined]  # merge keys: what each mapping itself gives


_KEY_KINDS = {"tag:yaml.org,2002:int": "a whole number", "tag:yaml.org,2002:float": "a number",
              "tag:yaml.org,2002:bool": "true or false", "tag:yaml.org,2002:null": "null (nothing)",
              "tag:yaml.org,2002:timestamp": "a date"}


def _check_keys(node: yaml.MappingNode, path: tuple) -> None:
    """Every key is a name: YAML reads an unquoted 1, yes or ~ as a number, a truth value or null."""
    for key_node, _ in node.value:
        line = key_node.start_mark.line + 1
        if not isinstance(key_node, yaml.ScalarNode):
            raise _LimitError(line, path, "a key is a list or a mapping; keys are names such as 'radius'")
        kind = _KEY_KINDS.get(key_node.tag)
        if kind is not None:
            text = shown_value(str(key_node.value), 40)
            raise _LimitError(line, path, f"the key {text} reads as {kind}; keys are names: quote it if it is "
                              f"one (\"{str(key_node.value)[:40]}\": ...)")


def _children(node: yaml.Node, path: tuple) -> list[tuple[yaml.Node, tuple]]:
    if isinstance(node, yaml.MappingNode):
        names = [str(k.value) if isinstance(k, yaml.ScalarNode) else "?" for k, _ in node.value]
        provenance = "value" in names and set(names) <= _PROVENANCE_KEYS  # {value, source}: the key is the parent's
        pairs = []
        for (key_node, value_node), name in zip(node.value, names, strict=True):
            pairs += [(key_node, path), (value_node, path if provenance and name == "value" else (*path, name))]
        return pairs
    if isinstance(node, yaml.SequenceNode):
        return [(item, (*path, index)) for index, item in enumerate(node.value)]
    return []


def _parse_yaml(text: str) -> tuple[Any, yaml.Node | None]:
    """Plain data and its composed node from YAML text, bounded (:func:`_check_tree`); one parse.

    Raises yaml.YAMLError for malformed text, :class:`_LimitError` for a bound.
    """
    loader = _Loader(text)
    try:
        node = loader.get_single_node()
        if node is None:
            return None, None
        _check_tree(node)
        return loader.construct_document(node), node
    finally:
        loader.dispose()


def _compose_lines(node: yaml.Node, prefix: tuple, lines: dict[tuple, int], origin: str = "<yaml>",
                   own_keys: dict[int, set[int]] | None = None) -> None:
    """Record the line of every key; a key given twice in one mapping is an error (YAML keeps the last silently).

    Runs after :func:`_check_tree`, so the expanded tree is bounded and has no cycle. ``own_keys`` (the key nodes
    each mapping itself holds, from :func:`_check_tree`) tells keys a ``<<: *anchor`` merge brought in: the
    mapping's own key overrides those (a scenario copied with another name), and only its own keys can clash.
    """
    if isinstance(node, yaml.MappingNode):
        seen: dict[str, tuple[int, bool]] = {}
        own = own_keys.get(id(node)) if own_keys is not None else None
        for key_node, value_node in node.value:
            key = (*prefix, str(key_node.value))
            line = key_node.start_mark.line + 1
            merged = own is not None and id(key_node) not in own
            if key[-1] in seen and not merged and not seen[key[-1]][1]:
                dotted = ".".join(str(p) for p in key)
                raise ConfigError(f"{origin}:{line}: duplicate key '{dotted}' (first given on line "
                                  f"{seen[key[-1]][0]}); give each key once")
            seen[key[-1]] = (line, merged)
            lines[key] = line
            _compose_lines(value_node, key, lines, origin, own_keys)
    elif isinstance(node, yaml.SequenceNode):
        for index, item in enumerate(node.value):
            _compose_lines(item, (*prefix, index), lines, origin, own_keys)


def _read_text(path: Path) -> str:
    """The file's text, at most :data:`MAX_FILE_BYTES`; ConfigError for what cannot be read."""
    try:
        # O_NONBLOCK: a FIFO opens at once (no writer needed) and is refused by its type below, never read
        fd = os.open(path, os.O_RDONLY | getattr(os, "O_NONBLOCK", 0))
        with os.fdopen(fd, "rb") as handle:
            kind = special_kind(os.fstat(fd).st_mode)
            if kind is not None:
                raise ConfigError(f"{path}: is {kind}, not a design file; give a regular file")
            data = handle.read(MAX_FILE_BYTES + 1)
    except FileNotFoundError:
        raise ConfigError(f"{path}: no such design file") from None
    except IsADirectoryError:
        raise ConfigError(f"{path}: is a folder, not a design file") from None
    except OSError as exc:
        raise ConfigError(f"{path}: cannot read ({exc.strerror or exc})") from None
    if len(data) > MAX_FILE_BYTES:
        raise ConfigError(f"{path}: larger than {MAX_FILE_BYTES} bytes (1 MiB); a design file is a few kB of YAML")
    try:
        return data.decode("utf-8")
    except UnicodeDecodeError as exc:
        raise ConfigError(f"{path}: not a UTF-8 text file (byte {exc.start}); a design file is YAML text") from None


def load_raw(path: str | Path) -> tuple[dict[str, Any], dict[tuple, int]]:
    """Read YAML into a plain dict plus a map key path -> line number."""
    path = Path(path)
    text = _read_text(path)
    try:
        data, node = _parse_yaml(text)
    except _LimitError as exc:
        raise ConfigError(exc.located(f"{path}:{exc.line}")) from None
    except RecursionError:
        raise ConfigError(f"{path}: nested too deeply to be a design file") from None
    except yaml.YAMLError as exc:
        mark = getattr(exc, "problem_mark", None)
        where = f":{mark.line + 1}" if mark else ""
        problem = getattr(exc, "problem", None) or str(exc).splitlines()[0]
        if "nesting depth" in problem:  # libyaml's own cap (1000 levels)
            raise ConfigError(f"{path}{where}: nested too deeply to be a design file") from None
        raise ConfigError(f"{path}{where}: not valid YAML ({problem})") from None
    except (ValueError, TypeError, OverflowError) as exc:  # a scalar the constructor cannot build (e.g. a date)
        raise ConfigError(f"{path}: a value cannot be read ({str(exc).splitlines()[0][:120]})") from None
    if data is None:
        raise ConfigError(f"{path}: the design file is empty")
    if not isinstance(data, dict):
        raise ConfigError(f"{path}: a design file must be a mapping of sections, got {type(data).__name__}")
    lines: dict[tuple, int] = {}
    if node is not None:
        try:
            _compose_lines(node, (), lines, str(path), getattr(node, "inpipe_own_keys", None))
        except RecursionError:
            raise ConfigError(f"{path}: nested too deeply to be a design file") from None
    return data, lines


def _is_provenance(value: Any) -> bool:
    return isinstance(value, dict) and "value" in value and set(value) <= _PROVENANCE_KEYS


def _split_provenance(tree: Any, prefix: str, sources: dict[str, str]) -> Any:
    """Replace ``{value, source}`` mappings by their value; collect the sources by key path."""
    if _is_provenance(tree):
        if "source" in tree:
            sources[prefix] = str(tree["source"])
        return tree["value"]
    if isinstance(tree, dict):
        return {k: _split_provenance(v, f"{prefix}.{k}" if prefix else str(k), sources) for k, v in tree.items()}
    return tree


def _field_names(model: type[BaseModel], path: tuple) -> list[str]:
    """Field names of the (sub)model at ``path`` of the schema (and the aliases a design file writes, such as
    ``mission.from``), for the ``--set`` look-ups and did-you-mean suggestions."""
    current: Any = model
    for part in path:
        fields = _fields_by_key(current)
        if not fields or part not in fields:
            return []
        annotation = fields[part].annotation
        candidates = [annotation, *getattr(annotation, "__args__", ())]
        current = next((c for c in candidates if isinstance(c, type) and issubclass(c, BaseModel)), None)
        if current is None:
            return []
    return list(_fields_by_key(current))


def _fields_by_key(model: Any) -> dict:
    """A model's fields by the key a design file uses: the field's alias when it has one, else its name."""
    fields = getattr(model, "model_fields", None) or {}
    return {(field.alias or name): field for name, field in fields.items()}


def _suggest(word: str, options: list[str]) -> str:
    match = difflib.get_close_matches(word, options, n=1, cutoff=0.6)
    return f" (did you mean '{match[0]}'?)" if match else ""


def _describe_missing(path: tuple) -> str:
    """What a missing field expects, from its schema entry."""
    current: Any = DesignConfig
    try:
        for part in path[:-1]:
            if isinstance(part, int):  # a list item: the item model is already current
                continue
            annotation = current.model_fields[part].annotation
            candidates = [annotation, *getattr(annotation, "__args__", ())]
            candidates += [a for c in candidates for a in getattr(c, "__args__", ())]  # list[Scenario] -> Scenario
            current = next(c for c in candidates if isinstance(c, type) and issubclass(c, BaseModel))
        field = current.model_fields[path[-1]]
    except (KeyError, StopIteration, AttributeError):
        return "required"
    for meta in field.metadata:
        schema = getattr(meta, "json_schema", None)
        if schema and "description" in schema:
            return schema["description"]
    return field.description or "required"


def _shown(value: Any, limit: int = 60) -> str:
    """repr of an offending value, cut to ``limit`` characters so a message stays one readable line."""
    return shown_value(value, limit)


def _shown_key(key: str, limit: int = 80) -> str:
    """A key path for a message: unprintable characters escaped, cut in the middle when absurdly long
    (``scenarios.111...111.phi0``)."""
    key = _printable(key)
    return key if len(key) <= limit else f"{key[:limit // 2]}...{key[-(limit // 2 - 3):]}"


#: Patterns of the schema's string fields, in words.
_PATTERN_WORDS = {r"^[A-Za-z0-9_.-]+$": "only letters, digits, '_', '.' and '-' are allowed"}


def plain_message(err: dict) -> str:
    """One pydantic error in plain words: what is allowed, without pydantic's internal type names."""
    kind = err.get("type", "")
    ctx = err.get("ctx") or {}
    value = err.get("input")
    msg = str(err.get("msg", ""))
    if kind in ("value_error", "assertion_error"):
        return msg.removeprefix("Value error, ").removeprefix("Assertion failed, ")
    if kind in ("float_parsing", "float_type", "finite_number"):
        if kind == "finite_number":
            return "not a finite number"
        unit = isinstance(value, str) and any(c.isalpha() for c in value)
        return f"a plain number is expected here{' (no unit)' if unit else ''}"
    if kind in ("int_parsing", "int_type", "int_from_float", "int_parsing_size"):
        return "a whole number is expected here"
    if kind in ("bool_parsing", "bool_type"):
        return "true or false is expected here"
    if kind in ("string_type", "string_unicode"):
        return "a text value is expected here"
    if kind == "string_pattern_mismatch":
        return _PATTERN_WORDS.get(str(ctx.get("pattern")), "this text does not have the allowed form")
    if kind == "string_too_short":
        return f"at least {ctx.get('min_length')} character(s) are needed"
    if kind == "string_too_long":
        return f"at most {ctx.get('max_length')} characters are allowed"
    if kind in ("literal_error", "enum"):
        return f"allowed: {ctx.get('expected')}"
    if kind in ("model_type", "model_attributes_type", "dict_type", "mapping_type"):
        return "a section (a mapping of keys) is expected here"
    if kind in ("list_type", "tuple_type", "set_type", "iterable_type"):
        return "a list is expected here"
    if kind == "too_short":
        return f"at least {ctx.get('min_length')} item(s) are needed"
    if kind == "too_long":
        return f"at most {ctx.get('max_length')} item(s) are allowed"
    bounds = {"greater_than": ">", "greater_than_equal": ">=", "less_than": "<", "less_than_equal": "<="}
    if kind in bounds:
        limit = next(iter(ctx.values()), "")
        return f"must be {bounds[kind]} {limit}"
    if kind == "none_required":
        return "no value is allowed here"
    return msg.removeprefix("Value error, ")


_TYPE_TAG = re.compile(r"\[|^(str|float|int|bool|list|dict|none)$|^[A-Z][a-z]+([A-Z][a-z]*)*$")


def _clean_loc(loc: tuple, data: Any = None) -> tuple:
    """The key path of an error without pydantic's union-member tags (``str``, ``list[float]``, ``GridAxis``).

    A part that is a key of the input at that place is always kept; a tag never is one.
    """
    kept: list = []
    node = data
    for part in loc:
        if isinstance(node, dict) and part in node:
            node = node[part]
        elif isinstance(node, list) and isinstance(part, int) and 0 <= part < len(node):
            node = node[part]
        elif isinstance(part, str) and _TYPE_TAG.search(part):
            continue
        else:
            node = None
        kept.append(part)
    return tuple(kept)


def plain_errors(errors: list[dict], data: Any = None) -> list[tuple[tuple, dict, str]]:
    """Pydantic errors as (key path, first error, plain message): union-member tags dropped, and the errors of
    one union (``str | float``) merged into one message ('a text value ...; or a plain number ...')."""
    merged: dict[tuple, tuple[dict, list[str]]] = {}
    for err in errors:
        loc = _clean_loc(tuple(err["loc"]), data)
        text = plain_message(err)
        if loc in merged:
            if err["type"] not in ("extra_forbidden", "missing") and text not in merged[loc][1]:
                merged[loc][1].append(text)
        else:
            merged[loc] = (err, [text])
    return [(loc, err, "; or ".join(texts)) for loc, (err, texts) in merged.items()]


def _overrides_of(key: str, overridden: set[str], section: bool) -> list[str]:
    """The ``--set`` key(s) an error comes from: the key itself or a section above it; for an error about a whole
    section (a cross-key check, a missing key), the ``--set`` keys inside it."""
    above = [k for k in overridden if key == k or key.startswith(f"{k}.")]
    if above:
        return [max(above, key=len)]
    if section:
        inside = sorted(k for k in overridden if key == "" or k.startswith(f"{key}."))[:3]
        if inside or "." not in key:
            return inside
        # a key missing from a section that a --set made (a disturbance given only its axis): the --set keys beside it
        parent = key.rsplit(".", 1)[0]
        return sorted(k for k in overridden if k.startswith(f"{parent}."))[:3]
    return []


def _format_errors(exc: ValidationError, origin: str, lines: dict[tuple, int], overridden: set[str],
                   data: Any = None) -> str:
    messages = []
    for loc, err, plain in plain_errors(exc.errors(), data):
        raw_key = ".".join(str(p) for p in loc)
        key = _shown_key(raw_key, 200) or "<top level>"
        kind = err["type"]
        value = err.get("input")
        if kind == "extra_forbidden":
            options = _field_names(DesignConfig, loc[:-1])
            text = f"unknown key '{key}'{_suggest(str(loc[-1]), options)}"
            if options:
                text += f"; allowed here: {', '.join(options)}"
        elif kind == "missing":
            text = f"missing key '{key}': {_describe_missing(loc)}"
        elif isinstance(value, dict | list):
            text = f"{key}: {plain}"
        else:
            text = f"{key} = {_shown(value)}: {plain}"
        overrides = _overrides_of(raw_key, overridden, section=isinstance(value, dict) or kind == "missing")
        if overrides == [raw_key]:  # '--set robot.mass = ...' rather than '--set robot.mass: robot.mass = ...'
            messages.append(f"--set {key}{text.removeprefix(key)}")
            continue
        if overrides:
            messages.append(f"--set {' and --set '.join(_shown_key(k) for k in overrides)}: {text}")
            continue
        line = lines.get(loc)
        if line is None:
            # Point at the closest enclosing key that has a line.
            for cut in range(len(loc) - 1, 0, -1):
                if loc[:cut] in lines:
                    line = lines[loc[:cut]]
                    break
        where = f"{origin}:{line}" if line else origin
        messages.append(f"{where}: {text}")
    return "\n".join(messages)


def parse_override(text: str) -> tuple[str, Any]:
    """Split ``key.path=value`` (value may carry a unit, e.g. ``robot.mass=2.2 kg``)."""
    if "=" not in text:
        raise ConfigError(f"--set {_shown(text)}: expected key.path=value, e.g. --set robot.mass='2.2 kg'")
    key, _, value_text = text.partition("=")
    key = key.strip()
    if not key:
        raise ConfigError(f"--set {_shown(text)}: the key path is empty")
    value_text = value_text.strip()
    if len(value_text) > MAX_TEXT_LENGTH:
        raise ConfigError(f"--set {_shown_key(key)}: the value has {len(value_text)} characters (at most "
                          f"{MAX_TEXT_LENGTH})")
    try:
        value = _parse_yaml(value_text)[0] if value_text else None
    except _LimitError as exc:  # '--set KEY = value: reason', or '--set KEY: inner.path = value: reason'
        if exc.path:
            raise ConfigError(exc.located(f"--set {_shown_key(key)}")) from None
        value = f" = {exc.shown}" if exc.shown else ""
        raise ConfigError(f"--set {_shown_key(key)}{value}: {exc.text}") from None
    except (yaml.YAMLError, ValueError, TypeError, OverflowError, RecursionError):
        value = value_text
    # A unit string like "2.2 kg" stays a string; a bare number stays a number.
    return key, value


def _list_index(key: str, walked: list[str], part: str, items: list) -> int:
    """The list index ``part`` of ``--set key`` (``scenarios.0``), or a ConfigError naming the allowed range."""
    where = _shown_key(".".join(walked[:-1]))
    shown = _shown_key(key)
    if not (part.isascii() and part.isdigit()):
        raise ConfigError(f"--set {shown}: '{where}' is a list; give an item index such as '{where}.0'")
    # Compare digit counts first: an absurd index ('scenarios.<5000 digits>') is never converted.
    if len(part.lstrip("0")) > len(str(len(items))) or int(part) >= len(items):
        allowed = f"the index must be in 0..{len(items) - 1}" if items else "it is empty"
        raise ConfigError(f"--set {shown}: '{where}' has {len(items)} item(s); {allowed} (to replace the list, "
                          f"give it whole: --set '{where}=[...]')")
    return int(part)


def apply_overrides(raw: dict, overrides: list[str] | list[tuple[str, Any]], sources: dict[str, str]) -> dict:
    """Return a copy of ``raw`` with ``--set`` overrides applied (unknown paths are errors)."""
    result = copy.deepcopy(raw)
    for item in overrides:
        key, value = parse_override(item) if isinstance(item, str) else item
        source = "override (--set)"
        if _is_provenance(value):  # --set 'robot.mass={value: "2.2 kg", source: datasheet}'
            source = f"override (--set): {value['source']}" if "source" in value else source
            value = value["value"]
        parts = key.split(".")
        node: Any = result
        walked: list[str] = []
        schema_path: list[str] = []  # the key path without list indices, for the schema look-ups
        for depth, part in enumerate(parts):
            walked.append(part)
            last = depth == len(parts) - 1
            if isinstance(node, list):  # a list item: scenarios.0.phi0
                index = _list_index(key, walked, part, node)
                if last:
                    node[index] = value
                else:
                    node = node[index]
                continue
            options = _field_names(DesignConfig, tuple(schema_path))
            if part not in options or not isinstance(node, dict):
                raise ConfigError(f"--set {_shown_key(key)}: unknown key '{_shown_key('.'.join(walked))}'"
                                  f"{_suggest(part, options)}")
            schema_path.append(part)
            if last:
                node[part] = value
            else:
                if not isinstance(node.get(part), dict | list):
                    node[part] = {}
                node = node[part]
        sources[key] = source
    return result


#: Top-level key of a design file whose bare numbers are SI values (``units: SI``, what ``inpipe config show``
#: prints). It is read by the loader only: it is not part of the design, so it changes no config hash.
UNITS_KEY = "units"


def _si_units(raw: dict, origin: str, lines: dict[tuple, int]) -> tuple[dict, bool]:
    """``raw`` without its ``units`` key, and whether that key declares bare numbers as SI values."""
    if UNITS_KEY not in raw:
        return raw, False
    value = raw[UNITS_KEY]
    value = value.get("value") if _is_provenance(value) else value
    if not (isinstance(value, str) and value.strip().upper() == "SI"):
        line = lines.get((UNITS_KEY,))
        where = f"{origin}:{line}" if line else origin
        raise ConfigError(f"{where}: units = {value!r}: the only choice is 'SI' (then a bare number is the SI "
                          f"value, e.g. robot.mass: 2.0 for 2 kg); leave the key out to give every value its unit")
    return {k: v for k, v in raw.items() if k != UNITS_KEY}, True


def config_from_raw(raw: dict, *, origin: str = "<config>", lines: dict[tuple, int] | None = None,
                    overrides: list | None = None) -> DesignConfig:
    """Validate a raw (YAML-shaped) dict, applying overrides, into a :class:`DesignConfig`.

    A top-level ``units: SI`` makes bare numbers SI values (m, kg, s, rad, ...); values with units are read as
    usual.
    """
    sources: dict[str, str] = {}
    raw, si = _si_units(raw, origin, lines or {})
    plain = _split_provenance(raw, "", sources)
    if overrides:
        plain = apply_overrides(plain, overrides, sources)
    try:
        config = DesignConfig.model_validate(plain, context={"si": True} if si else None)
    except ValidationError as exc:
        overridden = {k for k, v in sources.items() if v.startswith("override (--set)")}
        raise ConfigError(_format_errors(exc, origin, lines or {}, overridden, plain)) from None
    config._sources = sources
    config._origin = origin
    return config


def load_config(path: str | Path | None = None, overrides: list | None = None) -> DesignConfig:
    """Load and validate a design file (the bundled paper design when ``path`` is None)."""
    path = Path(path) if path is not None else default_config_path()
    raw, lines = load_raw(path)
    return config_from_raw(raw, origin=str(path), lines=lines, overrides=overrides)


def config_to_si_dict(config: DesignConfig) -> dict[str, Any]:
    """The resolved config as plain JSON-able data, SI floats, same key paths as the YAML."""
    return config.model_dump(mode="json")


def config_hash(config: DesignConfig) -> str:
    """A short stable hash of the resolved (SI) config, for caches and report covers."""
    text = json.dumps(config_to_si_dict(config), sort_keys=True)
    return hashlib.sha256(text.encode()).hexdigest()[:16]
