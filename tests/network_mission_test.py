"""A ``mission:`` section gates the design: the network step, its margins, each made to fail by a design input,
and its cache entry (keyed by the network file's contents).

The mission is the example of docs/network.md on the bundled design. Why each case fails, by hand (Net3 from node
153 to node 189, 4.97 km along inspectable 10-16 in mains, 0.5 m/s, departure 6 h, the pack sized for 3 h):

* ``mission.from = 10``: node 10 reaches the rest of Net3 only through 8 in pipes (below the 9 in the arms reach);
* ``flow.flow_speed = 0 m/s``: the battery is then sized for a dry pipe (the smallest pack), while the trip meets
  Net3's flows, so it needs more energy than that pack holds;
* ``mission.speed = 0.4 m/s``: 4.97 km at 0.4 m/s is 3.45 h, more than the 3 h of battery.target_duration;
* ``mission.min_coverage = 0.5``: less than half of Net3's 65.7 km lies in the 9-22 in diameter range at all.
"""

from __future__ import annotations

import json
import shutil
from pathlib import Path

import pytest
from typer.testing import CliRunner

from inpipe_design.cli.main import app
from inpipe_design.config import load_config
from inpipe_design.errors import ConfigError
from inpipe_design.pipeline.cache import StepCache
from inpipe_design.pipeline.design import step_cache_key, step_spec
from inpipe_design.pipeline.run import run_design

wntr = pytest.importorskip("wntr")

REPO = Path(__file__).resolve().parents[1]
PAPER_YAML = REPO / "configs" / "paper.yaml"
#: The example mission of docs/network.md, as a design file's section.
MISSION_SECTION = """
mission:
  network: Net3
  from: "153"
  to: "189"
  speed: "0.5 m/s"
  departure: "6 h"
  min_coverage: "0.4"
"""
MISSION_MARGINS = {"mission.route_exists", "mission.energy", "mission.duration", "mission.coverage"}


@pytest.fixture(scope="module")
def cache(tmp_path_factory):
    """A step cache shared by this module's runs (the upstream steps are computed once per variant)."""
    return StepCache(tmp_path_factory.mktemp("mission-cache") / "steps")


@pytest.fixture(scope="module")
def mission_yaml(tmp_path_factory) -> Path:
    """The bundled design with the example mission appended (what `inpipe config init` and an editor give)."""
    path = tmp_path_factory.mktemp("mission") / "mission-net3.yaml"
    path.write_text(PAPER_YAML.read_text().replace("name: paper-robot", "name: mission-net3", 1) + MISSION_SECTION)
    return path


def _network_run(path, overrides=(), cache=None):
    config = load_config(path, list(overrides))
    return run_design(config, steps=["network"], cache=cache, draw_figures=False)


def test_the_bundled_design_has_no_mission_and_runs_no_network_step():
    config = load_config(PAPER_YAML)
    assert config.mission is None
    assert not step_spec("network").enabled(config)


def test_a_mission_section_enables_the_network_step(mission_yaml):
    config = load_config(mission_yaml)
    assert config.mission.from_node == "153" and config.mission.to == "189"
    assert config.mission.departure == pytest.approx(6 * 3600.0)
    assert step_spec("network").enabled(config)


def test_the_example_mission_passes_every_gated_margin(mission_yaml, cache):
    run = _network_run(mission_yaml, cache=cache)
    names = {m.name for m in run.results["network"].margins}
    assert names == MISSION_MARGINS
    assert run.failed_margins == []
    route = run.results["network"].summary["route"]
    assert route["departure_h"] == pytest.approx(6.0) and 6.0 in route["departure_windows"]


@pytest.mark.parametrize("fails, overrides", [
    ("mission.route_exists", ["mission.from=10"]),
    ("mission.energy", ["flow.flow_speed=0 m/s"]),
    ("mission.duration", ["mission.speed=0.4 m/s"]),
    ("mission.coverage", ["mission.min_coverage=0.5"]),
])
def test_each_gated_margin_fails_through_a_design_input(fails, overrides, mission_yaml, cache):
    run = _network_run(mission_yaml, overrides, cache=cache)
    assert [m.name for m in run.failed_margins] == [fails]
    failed = run.failed_margins[0]
    assert failed.cause  # the margin says why


def test_the_network_step_is_cached_and_an_edited_network_file_is_a_new_entry(tmp_path):
    shutil.copy(wntr.library.model_library.get_filepath("Net3"), tmp_path / "net.inp")
    design = tmp_path / "mission.yaml"
    design.write_text(PAPER_YAML.read_text() + MISSION_SECTION.replace("network: Net3", "network: net.inp"))
    cache = StepCache(tmp_path / "cache")
    first = _network_run(design, cache=cache)
    assert not first.records["network"].cache_hit
    second = _network_run(design, cache=cache)
    assert second.records["network"].cache_hit
    key = step_cache_key(load_config(design), "network")
    text = (tmp_path / "net.inp").read_text()
    (tmp_path / "net.inp").write_text(text.replace("[TITLE]", "[TITLE]\nedited copy", 1))
    assert step_cache_key(load_config(design), "network") != key


def test_mission_keys_are_set_by_their_public_names():
    section = 'mission={network: Net3, from: "153", to: "189"}'
    config = load_config(PAPER_YAML, [section, "mission.from=10", "mission.to=121", "mission.departure=2 h"])
    assert (config.mission.from_node, config.mission.to) == ("10", "121")
    assert config.mission.departure == pytest.approx(7200.0)


def test_an_unknown_mission_node_is_bad_input(mission_yaml, cache):
    with pytest.raises(ConfigError, match=r"mission.to = 'nowhere': not a node"):
        _network_run(mission_yaml, ["mission.to=nowhere"], cache=cache)


@pytest.mark.slow
def test_inpipe_check_gates_the_mission(mission_yaml, shared_cache, paper_design_run):
    # the session's shared step cache holds the bundled design's chain: only the network step is computed here
    result = CliRunner().invoke(app, ["check", str(mission_yaml), "--set", "mission.min_coverage=0.5", "--json",
                                      "--quiet"])
    assert result.exit_code == 1, result.stderr
    document = json.loads(result.stdout)
    assert "mission-net3:mission.coverage" in document["failed_margins"]
