"""``inpipe network`` against WNTR, EPANET and networkx called directly, and hand calculations.

The expected diameters, lengths and peak speeds come from WNTR's model and its own EpanetSimulator run; the
expected route length from networkx's shortest path over the inspectable pipes of WNTR's graph; the drag from the
drag law written out by hand; the trip energy from the gear-motor's steady state (eqs 4-5) by hand.
"""

from __future__ import annotations

import json
import math
import shutil
import sys
import tempfile
from pathlib import Path

import numpy as np
import pytest
from typer.testing import CliRunner

from inpipe_design.cli.main import app
from inpipe_design.config import load_config

wntr = pytest.importorskip("wntr")
nx = pytest.importorskip("networkx")

PAPER_YAML = Path(__file__).resolve().parents[1] / "configs" / "paper.yaml"
NET3_ROUTE = ("153", "181")          # joined by inspectable 10-16 in mains
NET3_BLOCKED = ("10", "121")         # the shortest way runs through 8 in pipes, below the robot's range
KY4_ROUTE = ("O-Pump-2", "T-3")


@pytest.fixture(scope="module")
def invoke(tmp_path_factory):
    """``inpipe ARGS`` in-process with a cache shared by this module's tests; returns (exit code, stdout, stderr)."""
    cache = tmp_path_factory.mktemp("network-cache")
    runner = CliRunner()
    with pytest.MonkeyPatch.context() as patch:
        patch.setenv("INPIPE_CACHE_DIR", str(cache))

        def run(*args):
            result = runner.invoke(app, ["network", *map(str, args)])
            return result.exit_code, result.stdout, result.stderr

        yield run


def _document(invoke, *args) -> dict:
    code, out, err = invoke(*args, "--json")
    assert code in (0, 1), err
    return json.loads(out)


@pytest.fixture(scope="module")
def paper():
    return load_config(PAPER_YAML)


def _epanet(name: str):
    """WNTR's model of a library network and its EpanetSimulator results, called directly."""
    model = wntr.network.WaterNetworkModel(wntr.library.model_library.get_filepath(name))
    folder = tempfile.mkdtemp(prefix="epanet-test-")
    try:
        results = wntr.sim.EpanetSimulator(model).run_sim(file_prefix=f"{folder}/run")
    finally:
        shutil.rmtree(folder, ignore_errors=True)
    return model, results


@pytest.fixture(scope="module")
def net3(invoke):
    model, results = _epanet("Net3")
    return model, results, _document(invoke, "Net3", "--from", *_route_args(NET3_ROUTE))


@pytest.fixture(scope="module")
def ky4(invoke):
    model, results = _epanet("ky4")
    return model, results, _document(invoke, "ky4", "--from", *_route_args(KY4_ROUTE))


def _route_args(route):
    return [route[0], "--to", route[1]]


def _check_pipes_against_epanet(model, results, document):
    pipes = {p["pipe"]: p for p in document["pipes"]}
    assert sorted(pipes) == sorted(model.pipe_name_list)  # every pipe, once
    velocity = results.link["velocity"]
    for name in model.pipe_name_list:
        link, row = model.get_link(name), pipes[name]
        assert row["diameter_m"] == pytest.approx(link.diameter, rel=1e-12)
        assert row["length_m"] == pytest.approx(link.length, rel=1e-12)
        assert (row["start_node"], row["end_node"]) == (link.start_node_name, link.end_node_name)
        peak = float(np.abs(velocity[name]).max())
        assert row["max_flow_speed_m_per_s"] == pytest.approx(peak, rel=0.01, abs=1e-9)


def test_net3_lists_every_pipe_with_wntr_dimensions_and_epanet_peak_speed(net3):
    _check_pipes_against_epanet(*net3)


def test_ky4_lists_every_pipe_with_wntr_dimensions_and_epanet_peak_speed(ky4):
    _check_pipes_against_epanet(*ky4)


@pytest.mark.parametrize("network", ["net3", "ky4"])
def test_no_pipe_outside_the_diameter_range_is_inspectable(network, request, paper):
    model, _, document = request.getfixturevalue(network)
    low, high = 2 * paper.pipe.radius_min, 2 * paper.pipe.radius_max
    outside = {name for name in model.pipe_name_list
               if not low * (1 - 1e-9) <= model.get_link(name).diameter <= high * (1 + 1e-9)}
    assert outside  # both networks have pipes outside 9-22 in
    for row in document["pipes"]:
        if row["pipe"] in outside:
            assert row["inspectable"] is False and row["inspectable_hours"] == []
            assert row["reason_code"].startswith("diameter") and "mm" in row["reason"]
        elif not row["inspectable"]:
            assert row["reason"] and "\n" not in row["reason"]


def test_coverage_adds_the_inspectable_pipe_lengths(net3):
    model, _, document = net3
    coverage = document["coverage"]
    inspectable = {p["pipe"] for p in document["pipes"] if p["inspectable"]}
    total = sum(model.get_link(n).length for n in model.pipe_name_list)
    ok = sum(model.get_link(n).length for n in inspectable)
    assert coverage["total_length_m"] == pytest.approx(total)
    assert coverage["inspectable_length_m"] == pytest.approx(ok)
    assert coverage["inspectable_length_fraction"] == pytest.approx(ok / total)
    assert sum(c["total_length_m"] for c in coverage["by_diameter"]) == pytest.approx(total)
    assert sum(c["inspectable_length_m"] for c in coverage["by_diameter"]) == pytest.approx(ok)
    not_ok = len(model.pipe_name_list) - len(inspectable)
    assert sum(r["pipes"] for r in coverage["reasons"].values()) == not_ok


def _inspectable_graph(model, document):
    """networkx's own graph of the inspectable pipes, from WNTR's graph of the model."""
    inspectable = {p["pipe"] for p in document["pipes"] if p["inspectable"]}
    graph = nx.Graph()
    for u, v, key in model.to_graph().edges(keys=True):
        if key in inspectable:
            length = model.get_link(key).length
            if not graph.has_edge(u, v) or graph[u][v]["length"] > length:
                graph.add_edge(u, v, length=length)
    return graph


@pytest.mark.parametrize("network, route", [("net3", NET3_ROUTE), ("ky4", KY4_ROUTE)])
def test_route_is_networkx_shortest_path_over_the_inspectable_pipes(network, route, request):
    model, _, document = request.getfixturevalue(network)
    expected = nx.shortest_path_length(_inspectable_graph(model, document), *route, weight="length")
    found = document["route"]
    assert found["found"] is True
    assert found["length_m"] == pytest.approx(expected, rel=1e-12)
    assert found["nodes"][0] == route[0] and found["nodes"][-1] == route[1]
    inspectable = {p["pipe"] for p in document["pipes"] if p["inspectable"]}
    for a, b, pipe in zip(found["nodes"][:-1], found["nodes"][1:], found["pipes"], strict=True):
        link = model.get_link(pipe)
        assert {link.start_node_name, link.end_node_name} == {a, b}  # travel order
        assert pipe in inspectable
    assert sum(model.get_link(p).length for p in found["pipes"]) == pytest.approx(expected)


def test_route_duration_and_energy_by_hand(net3, paper):
    _, _, document = net3
    route = document["route"]
    speed = paper.flow.robot_speed
    assert route["duration_h"] == pytest.approx(route["length_m"] / speed / 3600.0)
    # Gear-motor steady state by hand (Maxon DCX22S 12 V + GPX22 UP 26:1, catalog values): i = T_w / (n eta k_t) + I0,
    # v_m = R i + k_t n v / R_w, P = v_m i per motor, three motors.
    from inpipe_design.pipeline.motor import gearmotor

    gm = gearmotor(paper)
    r_w = paper.robot.wheel_radius
    motors_wh = 0.0
    for leg in route["legs"]:
        current = leg["traction_per_wheel_N"] * r_w / (gm.gear_ratio * gm.gear_efficiency) \
            / gm.torque_constant_N_m_per_A + gm.no_load_current_A
        volts = gm.terminal_resistance_ohm * current + gm.torque_constant_N_m_per_A * gm.gear_ratio * speed / r_w
        motors_wh += 3 * volts * current * (leg["leave_s"] - leg["enter_s"]) / 3600.0
    energy = route["energy"]
    assert energy["motors_Wh"] == pytest.approx(motors_wh, rel=1e-9)
    assert route["energy_Wh"] == pytest.approx(energy["motors_Wh"] + energy["driver_bridges_Wh"]
                                               + energy["electronics_and_drivers_Wh"])
    assert [m["name"] for m in document["margins"]] == ["mission.route_exists", "mission.energy"]


def test_drag_of_a_pipe_is_the_drag_law_at_its_radius_by_hand(net3, paper):
    """F_d = 1/2 rho C_d A (v_r + v_f)^2 / (1 - B)^2 with A and B at the pipe's own radius."""
    _, _, document = net3
    row = next(p for p in document["pipes"] if p["inspectable"] and p["diameter_m"] < 0.3)
    h = row["diameter_m"] / 2
    arm, d = paper.robot.arm, paper.drag
    beta = math.asin((h - arm.hinge_radius - paper.robot.wheel_radius) / arm.length)
    visible = arm.hinge_radius + arm.length * math.sin(beta) - max(arm.hinge_radius, d.body_diameter / 2)
    area = math.pi * d.body_diameter**2 / 4 + 3 * (d.arm_width * visible + d.wheel_width * 2 * paper.robot.wheel_radius)
    blockage = area / (math.pi * h**2)
    from inpipe_design.calc.water import water_density

    rho = float(water_density(paper.flow.temperature, paper.flow.pressure))
    v_rel = paper.flow.robot_speed + row["max_flow_speed_m_per_s"]
    expected = 0.5 * rho * 0.924 * area * v_rel**2 / (1 - blockage) ** 2
    assert row["drag_force_N"] == pytest.approx(expected, rel=1e-6)


def test_drag_of_a_pipe_equals_inpipe_drag_at_that_radius_and_flow(net3):
    _, _, document = net3
    row = max((p for p in document["pipes"] if p["drag_force_N"] is not None), key=lambda p: p["drag_force_N"])
    runner = CliRunner()
    result = runner.invoke(app, ["drag", "--json", "--no-cache",
                                 "--set", f"flow.pipe_radius={row['diameter_m'] / 2} m",
                                 "--set", f"flow.flow_speed={row['max_flow_speed_m_per_s']} m/s"])
    assert result.exit_code in (0, 1), result.stderr
    assert json.loads(result.stdout)["drag_force_N"] == pytest.approx(row["drag_force_N"], rel=1e-9)


def test_a_pipe_too_fast_at_its_peak_is_inspectable_at_its_slower_hours(net3):
    model, results, document = net3
    velocity = np.abs(results.link["velocity"])
    hours = velocity.index.to_numpy() / 3600.0
    partial = [p for p in document["pipes"] if not p["inspectable"] and p["inspectable_hours"]]
    assert partial, "Net3 has pipes inspectable at some hours only"
    for row in partial:
        speed = velocity[row["pipe"]].to_numpy()
        ok = np.isin(hours, row["inspectable_hours"])
        assert 0 < ok.sum() < len(hours)
        assert speed[ok].max() < speed[~ok].min()  # the slower hours are the inspectable ones


def test_hour_judges_the_flows_of_that_hour(net3, invoke):
    _, _, document = net3
    row = next(p for p in document["pipes"] if not p["inspectable"] and p["inspectable_hours"])
    hour = row["inspectable_hours"][0]
    at_hour = _document(invoke, "Net3", "--hour", hour)
    again = next(p for p in at_hour["pipes"] if p["pipe"] == row["pipe"])
    assert again["inspectable"] is True
    assert at_hour["verdict_hour_h"] == hour


def test_no_route_exits_1_naming_the_blocking_pipes(invoke):
    code, out, err = invoke("Net3", "--from", NET3_BLOCKED[0], "--to", NET3_BLOCKED[1], "--json")
    assert code == 1
    route = json.loads(out)["route"]
    assert route["found"] is False and route["blocking_pipes"]
    model = wntr.network.WaterNetworkModel(wntr.library.model_library.get_filepath("Net3"))
    every = nx.Graph()
    for u, v, key in model.to_graph().edges(keys=True):
        if key in model.pipe_name_list:
            every.add_edge(u, v, length=model.get_link(key).length, pipe=key)
    shortest = nx.shortest_path(every, *NET3_BLOCKED, weight="length")
    on_it = {every[a][b]["pipe"] for a, b in zip(shortest[:-1], shortest[1:], strict=True)}
    assert set(route["blocking_pipes"]) <= on_it
    code, out, err = invoke("Net3", "--from", NET3_BLOCKED[0], "--to", NET3_BLOCKED[1])
    assert code == 1 and route["blocking_pipes"][0] in out


def test_a_route_that_exists_exits_0(invoke):
    code, out, err = invoke("Net3", "--from", "153", "--to", "189")
    assert code == 0, err
    assert "route 153 -> 189" in out


@pytest.mark.parametrize("args, named", [
    (("Net3", "--from", "nowhere", "--to", "181"), "--from = 'nowhere'"),
    (("Net3", "--from", "153", "--to", "nowhere"), "--to = 'nowhere'"),
    (("Net3", "--from", "153"), "--from"),
    (("Net3", "--to", "153"), "--to"),
    (("Net3", "--hour", "-1"), "--hour = -1"),
    (("no/such/network.inp",), "no such .inp file"),
    (("NoSuchNet",), "WNTR's library"),
])
def test_bad_input_exits_2_with_one_line(invoke, args, named):
    code, out, err = invoke(*args)
    assert code == 2
    lines = err.strip().splitlines()
    assert len(lines) == 1 and named in lines[0] and "Traceback" not in err


def test_malformed_inp_exits_2_with_the_line_number(invoke, tmp_path):
    text = open(wntr.library.model_library.get_filepath("Net1")).read().splitlines()
    start = next(i for i, line in enumerate(text) if line.strip().upper() == "[RESERVOIRS]")
    text[start + 2] = " 9 NOT-A-HEAD"
    bad = tmp_path / "bad.inp"
    bad.write_text("\n".join(text) + "\n")
    code, out, err = invoke(bad)
    assert code == 2
    assert f"{bad}:{start + 3}" in err and len(err.strip().splitlines()) == 1


def test_a_network_without_pipes_exits_2(invoke, tmp_path):
    empty = tmp_path / "nopipes.inp"
    empty.write_text("[OPTIONS]\n Units LPS\n[JUNCTIONS]\n J1 10 1\n[RESERVOIRS]\n R1 100\n[END]\n")
    code, out, err = invoke(empty)
    assert code == 2 and "no pipes" in err


def test_without_wntr_the_command_exits_2_with_the_pip_line(monkeypatch):
    monkeypatch.setitem(sys.modules, "wntr", None)  # import wntr raises ImportError
    result = CliRunner().invoke(app, ["network", "Net3"])
    assert result.exit_code == 2
    assert "pip install 'inpipe-design[network]'" in result.stderr


def test_out_writes_the_pipe_table_and_the_figure_as_png_and_pdf(invoke, tmp_path):
    code, out, err = invoke("Net3", "--out", tmp_path / "net3")
    assert code == 0, err
    files = {p.name for p in (tmp_path / "net3").iterdir()}
    assert {"network.json", "network_pipes.csv", "network_coverage.png", "network_coverage.pdf"} <= files
    assert (tmp_path / "net3" / "network_coverage.pdf").read_bytes().startswith(b"%PDF")


def test_a_route_through_a_pipe_inspectable_at_some_hours_needs_a_departure_hour(invoke, net3):
    _, _, document = net3
    pipe = next(p for p in document["pipes"] if p["pipe"] == "201")  # 12 in, too fast at its peak only
    assert not pipe["inspectable"] and pipe["inspectable_hours"]
    ends = (pipe["start_node"], pipe["end_node"])
    at_peak = _document(invoke, "Net3", "--from", *_route_args(ends))
    assert at_peak["route"]["found"] is False and "some hours" in at_peak["route"]["message"]
    hour = pipe["inspectable_hours"][0]
    code, out, err = invoke("Net3", "--from", *_route_args(ends), "--hour", hour, "--json")
    assert code == 0, err
    route = json.loads(out)["route"]
    assert route["pipes"] == ["201"] and route["departure_ok"] is True
    # one pipe, left within the hour it is entered: the windows are that pipe's inspectable hours
    assert route["duration_s"] < 3600.0
    assert route["departure_windows"] == pipe["inspectable_hours"]


def test_rolling_margin_of_a_pipe_equals_inpipe_spring_at_that_radius_and_flow(net3, paper):
    """``inpipe spring`` with the sizing condition moved to the pipe (its radius, its peak flow) and the range starting
    at that radius: the first point of its curve is the pipe's radius, where its rolling margin is the network's."""
    _, _, document = net3
    row = next(p for p in document["pipes"] if p["inspectable"] and p["diameter_m"] / 2 < paper.pipe.radius)
    h = row["diameter_m"] / 2
    result = CliRunner().invoke(app, ["spring", "--json", "--no-cache", "--set", f"flow.pipe_radius={h} m",
                                      "--set", f"flow.flow_speed={row['max_flow_speed_m_per_s']} m/s",
                                      "--set", f"pipe.radius_min={h} m"])
    assert result.exit_code in (0, 1), result.stderr
    first = json.loads(result.stdout)["curve"][0]
    assert first["pipe_radius_m"] == pytest.approx(h, rel=1e-12)
    assert row["rolling_margin"] == pytest.approx(first["rolling_margin"], rel=1e-9)
