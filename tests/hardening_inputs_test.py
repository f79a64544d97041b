"""Inputs that must fail fast with one line (exit 2): special files, outputs that cannot be written, a design file
given as its own export target, links to nothing."""

from __future__ import annotations

import os
import re
import signal
from contextlib import contextmanager
from pathlib import Path

import pytest
import yaml
from hypothesis import HealthCheck, given, settings
from hypothesis import strategies as st

REPO = Path(__file__).resolve().parents[1]
PAPER = REPO / "configs" / "paper.yaml"


@contextmanager
def no_hang(seconds: int = 5):
    """Turn a blocked call (opening a FIFO with no writer, say) into a test failure instead of a hung run."""
    def expired(signum, frame):
        raise TimeoutError(f"blocked for {seconds} s")

    previous = signal.signal(signal.SIGALRM, expired)
    signal.alarm(seconds)
    try:
        yield
    finally:
        signal.alarm(0)
        signal.signal(signal.SIGALRM, previous)


def _one_line(result, *words: str) -> None:
    assert result.exit_code == 2, (result.exit_code, result.stdout, result.stderr)
    lines = result.stderr.strip().splitlines()
    assert len(lines) == 1 and "Traceback" not in result.stderr, result.stderr
    for word in words:
        assert word in lines[0], lines[0]


@pytest.fixture
def fifo(tmp_path) -> Path:
    path = tmp_path / "pipe.yaml"
    os.mkfifo(path)
    return path


def test_a_fifo_as_design_file_is_refused_not_read(cli, fifo):
    with no_hang():
        _one_line(cli("config", "validate", fifo), str(fifo), "FIFO")


@pytest.mark.parametrize("command", ["sweep", "optimize"])
def test_a_fifo_as_spec_or_as_its_base_is_refused(cli, fifo, tmp_path, command):
    with no_hang():
        _one_line(cli(command, fifo, "--out", tmp_path / "out"), str(fifo), "FIFO")
    spec = tmp_path / "spec.yaml"
    body = {"base": str(fifo), "steps": ["spring"]}
    if command == "sweep":
        body["grid"] = {"robot.mass": {"values": ["2 kg", "2.5 kg"]}}
    else:
        body.update(variables={"spring.stiffness": {"low": "20 kN/m", "high": "80 kN/m"}},
                    objective={"minimize": "spring.stiffness_chosen_N_per_m"}, verify="none")
    spec.write_text(yaml.safe_dump(body), encoding="utf-8")
    with no_hang():
        _one_line(cli(command, spec, "--out", tmp_path / "out"), "FIFO")


def test_config_init_force_onto_a_fifo_is_refused(cli, fifo):
    with no_hang():
        _one_line(cli("config", "init", fifo, "--force"), str(fifo), "FIFO")


def test_export_out_a_fifo_is_refused_before_computing(cli, fifo, monkeypatch):
    monkeypatch.setattr("inpipe_design.cli.export_cmd.run_design", _not_computed)
    with no_hang():
        _one_line(cli("export", "--out", fifo, "--format", "json"), f"--out {fifo}", "FIFO")


def _not_computed(*args, **kwargs):
    raise AssertionError("computed before the output path was checked")


def test_export_onto_its_own_design_file_is_refused(cli, tmp_path, monkeypatch):
    design = tmp_path / "d.yaml"
    design.write_text(PAPER.read_text(encoding="utf-8"), encoding="utf-8")
    monkeypatch.setattr("inpipe_design.cli.export_cmd.run_design", _not_computed)
    _one_line(cli("export", design, "--out", design, "--format", "json"), f"--out {design}", "design file")
    link = tmp_path / "same.json"
    link.symlink_to(design)
    _one_line(cli("export", design, "--out", link, "--format", "json"), "design file")
    assert design.read_text(encoding="utf-8") == PAPER.read_text(encoding="utf-8")


def test_config_init_does_not_write_through_a_link_to_nothing(cli, tmp_path):
    elsewhere = tmp_path / "elsewhere" / "target.yaml"
    elsewhere.parent.mkdir()
    link = tmp_path / "d.yaml"
    link.symlink_to(elsewhere)
    _one_line(cli("config", "init", link), str(link))
    _one_line(cli("config", "init", link, "--force"), "link to nothing")
    assert not elsewhere.exists()


def test_config_init_force_replaces_a_link_instead_of_writing_through_it(cli, tmp_path):
    theirs = tmp_path / "theirs.yaml"
    theirs.write_text("someone else's file\n")
    link = tmp_path / "d.yaml"
    link.symlink_to(theirs)
    assert cli("config", "init", link, "--force").exit_code == 0
    assert theirs.read_text() == "someone else's file\n"
    assert not link.is_symlink() and "paper" in link.read_text()


@pytest.mark.parametrize("args", [("design", "--out", "/proc/inpipe-x", "-q"),
                                  ("design", "--out", "/proc/inpipe-x/report", "-q"),
                                  ("check", "--junit", "/proc/inpipe-x/j.xml", "-q")])
def test_output_paths_that_cannot_be_written_fail_before_computing(cli, monkeypatch, args):
    monkeypatch.setattr("inpipe_design.pipeline.run.run_design", _not_computed)
    monkeypatch.setattr("inpipe_design.cli.check_cmd.run_design", _not_computed, raising=False)
    _one_line(cli(*args), f"{args[1]} {args[2]}", "cannot write there")


def test_step_command_out_that_cannot_be_written_fails_before_computing(cli, monkeypatch):
    monkeypatch.setattr("inpipe_design.pipeline.run.run_design", _not_computed)
    monkeypatch.setattr("inpipe_design.pipeline.design.run_until", _not_computed)
    _one_line(cli("spring", "--out", "/proc/inpipe-x"), "--out /proc/inpipe-x", "cannot write there")


def test_config_init_of_a_name_too_long_for_the_file_system(cli, tmp_path):
    _one_line(cli("config", "init", tmp_path / ("d" * 300 + ".yaml")), "305 characters")


@pytest.mark.parametrize(("value", "words"), [("/tmp/" + "a/" * 2500, "5005 characters"),
                                              ("/tmp/" + "a" * 300, "300 characters")])
def test_a_cache_folder_the_file_system_cannot_hold_is_bad_input(cli, monkeypatch, value, words):
    monkeypatch.setenv("INPIPE_CACHE_DIR", value)
    _one_line(cli("drag"), "INPIPE_CACHE_DIR", words)


def test_two_scenarios_of_one_name_are_refused():
    from inpipe_design.config import load_config
    from inpipe_design.errors import ConfigError

    first = load_config().scenarios[0].name
    with pytest.raises(ConfigError, match=rf"scenarios: item 1 has the name '{first}' of item 0"):
        load_config(None, [f"scenarios.1.name={first}"])


@pytest.fixture(scope="module")
def si_text() -> str:
    """The bundled design as a ``units: SI`` file (what ``inpipe config show`` prints)."""
    from inpipe_design.config import load_config
    from inpipe_design.config.resolved import resolved_si_yaml

    return resolved_si_yaml(load_config())


def _si_with_stiffness(tmp_path: Path, si_text: str, value: str) -> Path:
    import re

    path = tmp_path / "si.yaml"
    text, count = re.subn(r"(?m)^  stiffness: [^#\n]*", f"  stiffness: {value} ", si_text, count=1)
    assert count == 1
    path.write_text(text, encoding="utf-8")
    return path



_never_a_design_number = st.one_of(
    st.integers(309, 2000).map(lambda digits: "9" * digits),  # past float range
    st.sampled_from([".inf", ".Inf", "+.inf", ".nan", ".NaN"]),  # spring.stiffness has only a lower bound
    st.tuples(st.integers(1, 59), st.integers(0, 59)).map(lambda t: f"{t[0]}:{t[1]:02d}"),  # YAML 1.1 base 60
)


@settings(max_examples=25, deadline=None, suppress_health_check=[HealthCheck.function_scoped_fixture])
@given(value=_never_a_design_number)
def test_an_si_value_that_is_no_finite_decimal_number_is_bad_input(tmp_path, si_text, value):
    from inpipe_design.config import load_config
    from inpipe_design.errors import ConfigError

    path = _si_with_stiffness(tmp_path, si_text, value)
    with pytest.raises(ConfigError, match=r"si\.yaml:\d+: spring\.stiffness = ") as caught:
        load_config(path)
    assert "\n" not in str(caught.value)


def test_an_si_number_yaml_reads_as_text_is_still_a_number(tmp_path, si_text):
    from inpipe_design.config import load_config

    assert load_config(_si_with_stiffness(tmp_path, si_text, "6e4")).spring.stiffness == 60000.0


def test_a_309_digit_int_on_the_command_line_is_bad_input(cli, tmp_path, si_text):
    _one_line(cli("config", "validate", _si_with_stiffness(tmp_path, si_text, "1" + "0" * 309)), "spring.stiffness",
              "out of float range")


@pytest.mark.parametrize("command", ["sweep", "optimize"])
@pytest.mark.parametrize("address", ["not a url", "tcp://", "http//x:1", "host:port"])
def test_a_scheduler_that_is_no_address_is_bad_input_before_anything_runs(cli, tmp_path, command, address):
    spec = REPO / "configs" / ("sweeps/spring_pipe_radius.yaml" if command == "sweep"
                               else "optimize/heavier_robot.yaml")
    _one_line(cli(command, spec, "--executor", "dask", "--scheduler", address, "--out", tmp_path / "out"),
              "--scheduler", "not a Dask scheduler address")
    assert not (tmp_path / "out").exists()


def test_a_scheduler_address_is_accepted_in_its_usual_forms():
    from inpipe_design.sweep.executors import check_scheduler_address

    for address in ("tcp://127.0.0.1:8786", "10.0.0.5:8786", "tls://sched.example.org:8786", "tcp://[::1]:8786",
                    "inproc://10.1.2.3/1234/1"):
        check_scheduler_address(address)


def _with(tmp_path: Path, si_text: str, old: str, new: str) -> Path:
    assert old in si_text
    path = tmp_path / "d.yaml"
    path.write_text(si_text.replace(old, new, 1), encoding="utf-8")
    return path


@pytest.mark.parametrize(("key", "words"), [("1", "a whole number"), ("yes", "true or false"), ("~", "null"),
                                            ("2.5", "a number")])
def test_a_key_yaml_reads_as_no_name_is_bad_input_with_its_line(tmp_path, si_text, key, words):
    from inpipe_design.config import load_config
    from inpipe_design.errors import ConfigError

    path = _with(tmp_path, si_text, "\npipe:\n", f"\npipe:\n  {key}: 3\n")
    line = path.read_text().splitlines().index(f"  {key}: 3") + 1
    with pytest.raises(ConfigError, match=rf"d\.yaml:{line}: pipe: the key '{re.escape(key)}' reads as {words}"):
        load_config(path)


def test_a_merge_key_copy_of_a_scenario_with_its_own_name_is_accepted(tmp_path, si_text):
    from inpipe_design.config import load_config
    from inpipe_design.errors import ConfigError

    first = load_config().scenarios[0].name
    path = _with(tmp_path, si_text, f"  - name: {first}\n", f"  - &first\n    name: {first}\n")
    text = path.read_text(encoding="utf-8")
    copy = "  - <<: *first\n    name: copy-of-first\n    velocity: 0.2\n"
    assert "\ncriteria:" in text  # the section after the scenarios
    path.write_text(text.replace("\ncriteria:", "\n" + copy.rstrip("\n") + "\ncriteria:", 1), encoding="utf-8")
    config = load_config(path)
    names = [s.name for s in config.scenarios]
    assert names[0] == first and names[-1] == "copy-of-first"
    assert config.scenarios[-1].velocity == 0.2 and config.scenarios[-1].phi0 == config.scenarios[0].phi0
    twice = path.read_text().replace("    velocity: 0.2\n", "    velocity: 0.2\n    velocity: 0.3\n")
    path.write_text(twice, encoding="utf-8")
    with pytest.raises(ConfigError, match="duplicate key 'scenarios.*velocity'"):
        load_config(path)  # the mapping's own keys still may not clash


@pytest.mark.slow
def test_a_large_file_without_aliases_is_not_an_alias_bomb(tmp_path, si_text):
    from inpipe_design.config.loader import MAX_YAML_VALUES, load_raw

    rows = "".join(f"  - {{name: s{i}, phi0: 0.0, psi0: 0.0, velocity: 0.1, duration: 1.0, a: 1, b: 2, c: 3, "
                   f"d: 4, e: 5, f: 6, g: 7}}\n" for i in range(4500))
    path = tmp_path / "many.yaml"
    path.write_text("scenarios:\n" + rows, encoding="utf-8")
    assert 4500 * (2 * 12 + 1) > MAX_YAML_VALUES  # every key, value and mapping counts
    raw, _ = load_raw(path)
    assert len(raw["scenarios"]) == 4500


def test_an_alias_bomb_is_still_refused(tmp_path):
    from inpipe_design.config.loader import load_raw
    from inpipe_design.errors import ConfigError

    lines = ["a0: [x, x, x, x, x, x, x, x, x, x]"] + [f"a{i}: &a{i} [" + ", ".join([f"*a{i - 1}"] * 10) + "]"
                                                     for i in range(1, 7)]
    lines[0] = "a0: &a0 [x, x, x, x, x, x, x, x, x, x]"
    path = tmp_path / "bomb.yaml"
    path.write_text("\n".join(lines) + "\n", encoding="utf-8")
    with pytest.raises(ConfigError, match="alias expansion is capped"):
        load_raw(path)


def test_a_region_step_of_1e_300_deg_gives_a_short_count():
    from inpipe_design.config import load_config
    from inpipe_design.errors import ConfigError

    with pytest.raises(ConfigError, match=r"the grid has about 1e603 points per velocity") as caught:
        load_config(None, ["region.step=1e-300 deg"])
    assert len(str(caught.value)) < 300


@pytest.mark.parametrize(("text", "words"), [("2 kg^0", "has unit 'no unit' but a mass"),
                                             ("2 kg**0", "has unit 'no unit' but a mass"),
                                             ("2 foo^0", "unknown unit 'foo'")])
def test_a_unit_to_the_power_zero_is_read_as_no_unit(text, words, monkeypatch, tmp_path):
    import inpipe_design.config.units as units
    from inpipe_design.config import load_config
    from inpipe_design.errors import ConfigError

    monkeypatch.setattr(units, "_FACTS", {})  # ask pint, not the facts an earlier test read
    monkeypatch.setenv("INPIPE_CACHE_DIR", str(tmp_path))
    with pytest.raises(ConfigError, match=words):
        load_config(None, [f"robot.mass={text}"])
    assert load_config(None, ["robot.mass=2 kg*m^0"]).robot.mass == 2.0
