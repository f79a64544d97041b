"""Issue 13: hypothesis fuzz tests over quantity strings, ``--set`` paths and values, YAML files and store rows.

In process (fast): every example either succeeds or raises the project's own errors (UnitParseError for the
quantity parser, ConfigError/InpipeError above it), each message line names its origin (``--set`` or the file)
without pydantic's type names, and each example ends within a SIGALRM deadline (a hang fails, it never
blocks). A few examples run the real CLI in a subprocess with a timeout: exit code in {0, 1, 2}, one line on
stderr, no traceback, nothing written outside ``--out``.
"""

from __future__ import annotations

import json
import math
import os
from pathlib import Path

import pytest
import yaml
from hardening_config_test import PAPER, deadline, run_cli
from hypothesis import HealthCheck, given, settings
from hypothesis import strategies as st

from inpipe_design.config import config_to_si_dict, load_config
from inpipe_design.config.units import DIMENSIONS, UnitParseError, parse_quantity
from inpipe_design.errors import InpipeError
from inpipe_design.sweep.store import LEGACY_STORE_NAME, PointStore, row_checksum

#: Time one in-process example may take (they take milliseconds).
EXAMPLE_DEADLINE_S = 5
#: Words that would mean a raw pydantic message reached the user.
INTERNAL = ("Input should", "instance of", "list[", "function-after", "function-before", "Value error,")

#: INPIPE_FUZZ_SCALE=20 runs twenty times the examples (a longer hunt); the suite's default stays under a minute.
SCALE = max(1, int(os.environ.get("INPIPE_FUZZ_SCALE", "1")))
FAST = settings(max_examples=250 * SCALE, deadline=None, suppress_health_check=[HealthCheck.too_slow])
MEDIUM = settings(max_examples=120 * SCALE, deadline=None, suppress_health_check=[HealthCheck.too_slow])

# --- quantity strings ---------------------------------------------------------------------------------------------

# Hand factors to SI (1 in = 0.0254 m, 1 ft = 0.3048 m, 1 lb = 0.45359237 kg, all exact by definition).
LENGTHS = {"m": 1.0, "mm": 1e-3, "km": 1e3, "cm": 1e-2, "in": 0.0254, "ft": 0.3048}
MASSES = {"kg": 1.0, "g": 1e-3, "lb": 0.45359237}
UNIT_WORDS = ["m", "mm", "kg", "g", "s", "ms", "h", "N", "kN", "Pa", "kPa", "V", "A", "mA", "W", "J", "ohm", "rad",
              "deg", "degC", "K", "Hz", "rpm", "g0", "%", "in", "xyz", "e", "pi", "inf", "nan", "__class__", "µm"]
OPERATORS = ["*", "/", "^", "**", "(", ")", " ", "-", "+", ".", "e", "E", "1", "2", "0.5", ",", ";", "'", "\\"]

numbers = st.one_of(
    st.floats(allow_nan=True, allow_infinity=True).map(repr),
    st.integers(min_value=-10**12, max_value=10**12).map(str),
    st.text(alphabet="0123456789", min_size=1, max_size=700),                 # up to far beyond float range
    st.builds(lambda m, e: f"{m}e{e}", st.integers(-99, 99), st.integers(-999, 999)),
    st.sampled_from(["", ".", "-", "+.5", "1.", "1e", "9**9", "9**9**9", "1_000", "0x10", "½"]),
)
unit_texts = st.lists(st.sampled_from(UNIT_WORDS + OPERATORS), max_size=12).map("".join)
quantity_texts = st.one_of(
    st.builds(lambda n, sep, u: f"{n}{sep}{u}", numbers, st.sampled_from(["", " ", "  "]), unit_texts),
    st.text(max_size=80),
    st.text(alphabet="0123456789.eE+-*/^() kgmsN%", max_size=600),
)


@FAST
@given(text=quantity_texts, kind=st.sampled_from(sorted(DIMENSIONS)))
def test_fuzz_quantity_strings_parse_or_raise_unit_parse_error(text, kind):
    with deadline(EXAMPLE_DEADLINE_S):
        try:
            value = parse_quantity(text, kind)
        except UnitParseError as exc:
            assert "\n" not in str(exc) and len(str(exc)) < 400
            return
    assert isinstance(value, float) and math.isfinite(value)


@FAST
@given(number=st.floats(min_value=-1e12, max_value=1e12, allow_nan=False), unit=st.sampled_from(sorted(LENGTHS)),
       space=st.sampled_from(["", " ", "   "]))
def test_fuzz_lengths_convert_by_the_hand_factors(number, unit, space):
    assert parse_quantity(f"{number!r}{space}{unit}", "length") == pytest.approx(number * LENGTHS[unit], rel=1e-11,
                                                                                abs=1e-300)


@FAST
@given(number=st.floats(min_value=1e-6, max_value=1e6), unit=st.sampled_from(sorted(MASSES)),
       sign=st.sampled_from(["", "+"]), exponent=st.integers(-3, 3))
def test_fuzz_masses_with_exponents(number, unit, sign, exponent):
    text = f"{sign}{number!r}e{exponent} {unit}" if "e" not in repr(number) else f"{sign}{number!r} {unit}"
    expected = float(text.split()[0]) * MASSES[unit]
    assert parse_quantity(text, "mass") == pytest.approx(expected, rel=1e-11)


# --- --set paths and values ---------------------------------------------------------------------------------------

def _leaf_paths(node, prefix=""):
    if isinstance(node, dict):
        for key, value in node.items():
            yield from _leaf_paths(value, f"{prefix}.{key}" if prefix else str(key))
    elif isinstance(node, list) and node and all(isinstance(v, dict) for v in node):
        for index, value in enumerate(node):
            yield from _leaf_paths(value, f"{prefix}.{index}")
    else:
        yield prefix


KNOWN_PATHS = sorted(set(_leaf_paths(config_to_si_dict(load_config(PAPER)))))


def _mutate(path: str, where: int, part: str) -> str:
    parts = path.split(".")
    parts[where % len(parts)] = part
    return ".".join(parts)


set_paths = st.one_of(
    st.sampled_from(KNOWN_PATHS),
    st.builds(_mutate, st.sampled_from(KNOWN_PATHS), st.integers(0, 5),
              st.one_of(st.text(max_size=12), st.text(alphabet="0123456789", min_size=1, max_size=6000),
                        st.sampled_from(["", "0", "-1", "99", "١", "²", "Q", "R", "value", "source", "__dict__"]))),
    st.text(alphabet="abcdefghijklmnopqrstuvwxyz._0123456789", max_size=40),
)
scalars = st.one_of(st.none(), st.booleans(), st.integers(min_value=-10**400, max_value=10**400),
                    st.floats(allow_nan=True, allow_infinity=True), st.text(max_size=30), quantity_texts)
structures = st.recursive(scalars, lambda inner: st.one_of(st.lists(inner, max_size=5),
                                                            st.dictionaries(st.text(max_size=8), inner, max_size=4)),
                          max_leaves=12)


def _flow_yaml(value) -> str:
    try:
        return yaml.safe_dump(value, default_flow_style=True, width=10**6).strip().removesuffix("...").strip()
    except (yaml.YAMLError, ValueError, OverflowError):
        return "x"


set_values = st.one_of(
    quantity_texts,
    structures.map(_flow_yaml),
    st.text(alphabet="&*!|>{}[],:#'\"%@` abc01.-\n", max_size=60),
    st.sampled_from(["[&a [1,1,1], *a, *a]", "&a [*a]", "!!python/object:os.system x", "!!binary ===",
                     "2020-13-45", "1.0e+400", "[.nan, 1, 1, 1]", "{value: 2 kg, source: x}", "''", "~"]),
)


def _assert_plain_set_message(message: str) -> None:
    for line in message.splitlines():
        assert line.startswith("--set "), message
        assert not any(word in line for word in INTERNAL), message
        assert len(line) < 700, message


@pytest.mark.slow
@FAST
@given(path=set_paths, value=set_values)
def test_fuzz_set_overrides_load_or_give_a_plain_config_error(path, value):
    with deadline(EXAMPLE_DEADLINE_S):
        try:
            config = load_config(PAPER, [f"{path}={value}"])
        except InpipeError as exc:
            _assert_plain_set_message(str(exc))
            return
    assert config.name


# --- YAML structures ----------------------------------------------------------------------------------------------

PAPER_RAW = yaml.safe_load(PAPER.read_text(encoding="utf-8"))


def _replace_leaf(tree, path: list, value):
    node = tree
    for part in path[:-1]:
        node = node[part]
    node[path[-1]] = value
    return tree


def _raw_paths(node, prefix=()):
    if isinstance(node, dict):
        for key, value in node.items():
            yield (*prefix, key)
            yield from _raw_paths(value, (*prefix, key))
    elif isinstance(node, list):
        for index, value in enumerate(node):
            yield (*prefix, index)
            yield from _raw_paths(value, (*prefix, index))


RAW_PATHS = list(_raw_paths(PAPER_RAW))


@st.composite
def yaml_documents(draw) -> str:
    choice = draw(st.integers(0, 3))
    if choice == 0:  # the paper design with one value replaced
        tree = json.loads(json.dumps(PAPER_RAW))
        path = list(draw(st.sampled_from(RAW_PATHS)))
        return yaml.safe_dump(_replace_leaf(tree, path, draw(structures)), allow_unicode=True)
    if choice == 1:  # a random structure
        return yaml.safe_dump(draw(structures), allow_unicode=True)
    if choice == 2:  # anchors and aliases
        fanout, levels = draw(st.integers(1, 12)), draw(st.integers(1, 9))
        lines = [f"a0: &a0 [{', '.join(['x'] * fanout)}]"]
        lines += [f"a{i}: &a{i} [{', '.join([f'*a{i - 1}'] * fanout)}]" for i in range(1, levels)]
        return PAPER.read_text(encoding="utf-8") + "\nextra:\n" + "\n".join(f"  {line}" for line in lines) + "\n"
    return draw(st.text(alphabet="&*!|>{}[],:#'\"%@`- \nabc01.\t", max_size=200))  # YAML-ish noise


@pytest.mark.slow
@MEDIUM
@given(document=yaml_documents())
def test_fuzz_yaml_files_load_or_give_a_located_config_error(tmp_path_factory, document):
    path = tmp_path_factory.mktemp("yaml") / "design.yaml"
    path.write_text(document, encoding="utf-8", errors="surrogatepass")
    with deadline(EXAMPLE_DEADLINE_S):
        try:
            config = load_config(path)
        except InpipeError as exc:
            for line in str(exc).splitlines():
                assert line.startswith(str(path)), str(exc)
                assert not any(word in line for word in INTERNAL), str(exc)
            return
    assert config.name


# --- store rows ---------------------------------------------------------------------------------------------------

REQUIRED = {"point_id": st.text(max_size=8), "feasible": st.booleans(), "passed": st.booleans(),
            "failed_margins": st.text(max_size=8), "error": st.text(max_size=8)}
json_values = st.recursive(st.one_of(st.none(), st.booleans(), st.integers(), st.floats(allow_nan=False),
                                     st.text(max_size=10)),
                           lambda inner: st.one_of(st.lists(inner, max_size=3),
                                                   st.dictionaries(st.text(max_size=5), inner, max_size=3)
                                                   .filter(lambda d: set(d) != {"float"})),  # the store's NaN code
                           max_leaves=6)


@st.composite
def store_lines(draw) -> tuple[bytes, dict | None]:
    """One line of an earlier version's points.jsonl and, when it is a valid row, the row it must load as.

    Kinds: 0 a complete row with its checksum; 1 a row with a wrong checksum, perhaps with a bad byte; 2 a row
    with its checksum but perhaps without some of the verdict columns; 3 random bytes.
    """
    kind = draw(st.integers(0, 3))
    if kind == 3:
        return draw(st.binary(max_size=120)).replace(b"\n", b" ") + b"\n", None
    keep = {k: v for k, v in REQUIRED.items() if kind != 2 or draw(st.booleans())}
    row = draw(st.fixed_dictionaries(keep, optional={"input.x": st.floats(allow_nan=False), "output.y": json_values}))
    encoded = dict(row)
    encoded["checksum"] = row_checksum(encoded) if kind in (0, 2) else draw(st.text(max_size=32))
    line = json.dumps(encoded).encode() + b"\n"
    if kind == 1 and draw(st.booleans()):
        at = draw(st.integers(0, len(line) - 1))
        line = line[:at] + b"\xff" + line[at:]
    valid = kind in (0, 2) and set(REQUIRED) <= set(row)
    return line, row if valid else None


@MEDIUM
@given(lines=st.lists(store_lines(), max_size=8), cut=st.booleans())
def test_fuzz_store_rows_load_without_error_and_only_valid_rows_count(tmp_path_factory, lines, cut):
    folder = tmp_path_factory.mktemp("store")
    data = b"".join(line for line, _ in lines)
    (folder / LEGACY_STORE_NAME).write_bytes(data[:-1] if cut and data else data)  # a last line without its newline
    store = PointStore(folder)
    with deadline(EXAMPLE_DEADLINE_S):
        rows = store.load()
    expected = {row["point_id"]: row for _, row in lines if row is not None}  # the last valid row of an id wins
    assert rows == expected
    assert all(point in expected or point in store.rejected for point in
               {r.get("point_id") for r in (_json(line) for line, _ in lines) if isinstance(r, dict)}
               if isinstance(point, str))


@MEDIUM
@given(rows=st.lists(st.fixed_dictionaries(REQUIRED, optional={"input.x": st.floats(), "output.y": json_values,
                                                                "output.z": json_values}), min_size=1, max_size=6))
def test_fuzz_chunk_rows_round_trip_exactly(tmp_path_factory, rows):
    """Any rows (mixed-type and nested values included) come back from their chunk as they went in; a key a row
    lacked comes back as None when another row of the chunk has it."""
    folder = tmp_path_factory.mktemp("chunks")
    rows = [{**row, "point_id": f"p{i}"} for i, row in enumerate(rows)]
    with PointStore(folder) as store:
        store.append(rows)
    with deadline(EXAMPLE_DEADLINE_S):
        loaded = PointStore(folder).load()
    keys = list(dict.fromkeys(key for row in rows for key in row))
    for row in rows:
        back = loaded[row["point_id"]]
        assert list(back) == keys
        for key in keys:
            value, got = row.get(key), back[key]
            if isinstance(value, float) and math.isnan(value):
                assert isinstance(got, float) and math.isnan(got), key
            else:
                assert got == value and type(got) is type(value) or (value is None and got is None) or \
                    (isinstance(value, int) and not isinstance(value, bool) and got == value), (key, value, got)


def _json(line: bytes):
    try:
        return json.loads(line.decode("utf-8", errors="replace"))
    except ValueError:
        return None


# --- a few CLI examples in a subprocess ---------------------------------------------------------------------------

def _tree(root: Path) -> set[str]:
    return {str(p.relative_to(root)) for p in root.rglob("*")}


cli_values = st.one_of(
    st.sampled_from(["kg", "9**9**9 kg", "1" * 400 + " kg", "2.2 kg", "-1 kg", "2 m", "[1, 2]", "&a [*a]",
                     "1.0e+400", "2020-13-45"]),
    quantity_texts.filter(lambda t: "\n" not in t and "\x00" not in t),
)


@pytest.mark.slow
@settings(max_examples=4, deadline=None, suppress_health_check=[HealthCheck.too_slow,
                                                                 HealthCheck.function_scoped_fixture])
@given(value=cli_values, path=st.sampled_from(["robot.mass", "pipe.friction_coefficient", "spring.stiffness"]))
def test_fuzz_cli_spring_with_one_set(tmp_path_factory, value, path):
    work = tmp_path_factory.mktemp("cli")
    cache = tmp_path_factory.mktemp("cache")
    out = work / "out"
    before = _tree(work)
    proc = run_cli("spring", "--set", f"{path}={value}", "--out", out, cwd=work, cache=cache)
    assert "Traceback" not in proc.stderr + proc.stdout
    assert proc.returncode in (0, 1, 2), proc.stderr
    after = {p for p in _tree(work) if p != "out" and not p.startswith(f"out{os.sep}")}
    assert after == before  # nothing outside --out
    if proc.returncode == 2:
        lines = proc.stderr.strip().splitlines()
        assert len(lines) == 1 and lines[0].startswith(f"error: --set {path}"), proc.stderr
        assert not any(word in lines[0] for word in INTERNAL)
    else:
        assert out.is_dir()


@pytest.mark.slow
@settings(max_examples=3, deadline=None, suppress_health_check=[HealthCheck.too_slow,
                                                                 HealthCheck.function_scoped_fixture])
@given(path=st.sampled_from(RAW_PATHS), value=scalars)
def test_fuzz_cli_spring_with_a_design_file_one_value_replaced(tmp_path_factory, path, value):
    work = tmp_path_factory.mktemp("cli")
    cache = tmp_path_factory.mktemp("cache")
    design = work / "design.yaml"
    design.write_text(yaml.safe_dump(_replace_leaf(json.loads(json.dumps(PAPER_RAW)), list(path), value),
                                     allow_unicode=True), encoding="utf-8")
    out = work / "out"
    before = _tree(work)
    proc = run_cli("spring", design, "--out", out, cwd=work, cache=cache)
    assert "Traceback" not in proc.stderr + proc.stdout
    assert proc.returncode in (0, 1, 2), proc.stderr
    assert {p for p in _tree(work) if p != "out" and not p.startswith(f"out{os.sep}")} == before
    if proc.returncode == 2:
        lines = proc.stderr.strip().splitlines()
        # a value the file cannot hold names the file (and its line); a section set to nothing, which the file may
        # hold, is named by the step that needs it ("drag: section missing; give ...")
        assert len(lines) == 1, proc.stderr
        assert lines[0].startswith((f"error: {design}", f"error: {path[0]}: section missing")), proc.stderr
        assert not any(word in lines[0] for word in INTERNAL)
