"""``inpipe design``: the whole chain into one report folder; exit codes, atomic writing, step cache.

Expected values: the paper's design passes every margin (the paper built and ran it); a 10 kN/m
spring is far below the 42 kN/m of the paper's design range (K_required 54.6 kN/m with the bundled
s0 = 115 mm of issue 18) and must fail ``spring.stiffness`` (issue 6); the margins a report must hold are
the ones each step gives on its own (``run_until``, an independent path through the registry); which steps
a changed key must recompute follows from the steps' declared inputs (``config_keys``/``needs``).
"""

from __future__ import annotations

import dataclasses
import json
import math
import shutil
from pathlib import Path

import pytest
import yaml
from design_support import chain_steps, steps_alone
from pydantic import BaseModel

from inpipe_design.config import config_hash, load_config
from inpipe_design.config.resolved import resolved_rows
from inpipe_design.errors import InfeasibleDesignError
from inpipe_design.pipeline import codec
from inpipe_design.pipeline import design as registry
from inpipe_design.pipeline.cache import StepCache
from inpipe_design.pipeline.result import StepResult
from inpipe_design.pipeline.run import run_design

PAPER_YAML = Path(__file__).resolve().parents[1] / "configs" / "paper.yaml"
WEAK_SPRING = "spring.stiffness=10 kN/m"
MARGIN_KEYS = {"name", "value", "limit", "unit", "kind", "passed", "ratio", "source", "description", "step"}



def _results(folder: Path) -> dict:
    return json.loads((folder / "results.json").read_text(encoding="utf-8"))


def _snapshot(folder: Path) -> dict[str, bytes]:
    return {p.name: p.read_bytes() for p in sorted(folder.iterdir())}


def _counted_steps(monkeypatch) -> dict[str, int]:
    """Replace every registered step by one that counts its runs; return the counters."""
    counts = {spec.name: 0 for spec in registry.STEPS}

    def counting(spec):
        def run(config, **inputs):
            counts[spec.name] += 1
            return spec.run(config, **inputs)

        return dataclasses.replace(spec, run=run)

    monkeypatch.setattr(registry, "STEPS", [counting(spec) for spec in registry.STEPS])
    return counts


@pytest.mark.slow
def test_paper_design_passes(paper_path):
    failed = [m.name for alone in steps_alone(paper_path).values() for m in alone.margins if not m.passed]
    assert failed == []


@pytest.mark.slow
def test_the_published_choices_fail_for_the_documented_reasons(tmp_path):
    """configs/paper-as-published.yaml keeps the paper's L298N: issue 11's findings, each margin by name."""
    from inpipe_design.api import run_design

    published = Path(__file__).resolve().parents[1] / "configs" / "paper-as-published.yaml"
    result = run_design(published, cache=tmp_path / "steps", figures=False)
    failed = set(result.margins.loc[~result.margins["passed"], "name"])
    # The voltage at the end of discharge is a selection constraint (issue 12): no 3S pack gives the L298's
    # v_m + ~3.3 V at its 7.5 V cut-off, so the selection takes the 4S3P pack and the motor voltages pass.
    assert result.step("battery").pack.name == "ncr18650b_4s3p"
    assert "motor.voltage_end_of_discharge" not in failed
    assert {"sim.exp-3.driver_current", "sim.exp-4.driver_current"} <= failed
    assert {"sim.exp-3-eod.band_entry_time", "sim.exp-4-eod.band_entry_time"} <= failed
    # With the lateral friction on, the tilted experiments never enter the band (docs/model.md section 7b).
    assert "sim.exp-1.band_entry_time" in failed
    # Everything else of the published design passes: the driver and the friction are the whole difference.
    assert all(name.startswith(("motor.voltage_end", "sim.exp-")) for name in failed), failed
    assert not any(name.startswith("sim.sim-") for name in failed), failed


@pytest.mark.slow
def test_paper_design_passes_end_to_end(paper_design_run, paper_path):
    """The session's one ``inpipe design`` of the bundled design: the whole chain and its report folder."""
    result, out = paper_design_run.result, paper_design_run.folder
    assert result.exit_code in (0, 1), result.output
    for name in ("report.pdf", "results.json", "config.resolved.yaml", "overrides.yaml"):
        assert (out / name).is_file(), name
    document = _results(out)
    # the verdict follows the margins (whether the paper design passes is test_paper_design_passes)
    assert result.exit_code == (0 if document["passed"] else 1), result.output
    assert ("PASS" if document["passed"] else "FAIL") in result.stdout
    expected = [m.name for alone in steps_alone(paper_path).values() for m in alone.margins if not m.passed]
    assert document["failed_margins"] == expected
    assert document["design"] == "paper-robot"
    assert document["config_hash"] == config_hash(load_config(paper_path))
    # the default chain and the region map after it (region.in_design)
    assert document["step_order"] == chain_steps(paper_path) == [*registry.STEP_ORDER, "region"]
    # every table and figure of every step is in the folder, as each step names it
    for name, alone in steps_alone(paper_path).items():
        for file_name in [*alone.tables, *alone.figures]:
            assert (out / file_name).is_file() or (out / f"{name}_{file_name}").is_file(), file_name
    # progress: one line per step on stderr
    for name in document["step_order"]:
        assert name in result.stderr


def test_contract_design_report_holds_what_each_step_gives_alone(contract_design_run, contract_design, contract_steps):
    """The runner under test against each step run alone (``run_until``), on the session's contract design run."""
    result, out = contract_design_run.result, contract_design_run.folder
    document = _results(out)
    assert result.exit_code == (0 if document["passed"] else 1), result.output
    assert document["passed"], document["failed_margins"]  # the contract design passes by construction
    assert [m["name"] for m in document["margins"]] == [m.name for a in contract_steps.values() for m in a.margins]
    assert document["config_hash"] == config_hash(load_config(contract_design))
    assert document["step_order"] == chain_steps(contract_design) == list(registry.STEP_ORDER)  # no region map
    for name, alone in contract_steps.items():
        for file_name in [*alone.tables, *alone.figures]:
            assert (out / file_name).is_file() or (out / f"{name}_{file_name}").is_file(), file_name
    for name in ("report.pdf", "results.json", "config.resolved.yaml", "overrides.yaml"):
        assert (out / name).is_file(), name
    for name in document["step_order"]:
        assert name in result.stderr


@pytest.mark.slow
def test_default_folder_is_reports_design_name_and_quiet(cli, shared_cache, paper_design_run, tmp_path, monkeypatch):
    monkeypatch.chdir(tmp_path)
    result = cli("design", "--quiet")
    assert result.exit_code in (0, 1), result.output
    document = _results(tmp_path / "reports" / "paper-robot")
    verdict = "PASS" if document["passed"] else "FAIL"
    assert result.exit_code == (0 if document["passed"] else 1)
    assert (tmp_path / "reports" / "paper-robot" / "report.pdf").is_file()
    assert result.stdout.strip().splitlines() == [f"paper-robot: {verdict} -> {Path('reports/paper-robot/report.pdf')}"]
    # quiet: no progress lines; only the names of failed margins, if any
    assert result.stderr == ("" if document["passed"] else
                             f"FAIL: {len(document['failed_margins'])} margin(s) failed: "
                             f"{', '.join(document['failed_margins'])}\n")
    # no staging folders left next to the report
    assert sorted(p.name for p in (tmp_path / "reports").iterdir()) == ["paper-robot"]


def test_weak_spring_fails_with_exit_1_and_names_the_margin(contract_whatif_run):
    result, out = contract_whatif_run.result, contract_whatif_run.folder
    assert result.exit_code == 1, result.output
    assert "spring.stiffness" in result.stderr and "FAIL" in result.stderr
    document = _results(out)  # the report is still written
    assert document["passed"] is False
    assert "spring.stiffness" in document["failed_margins"]
    failing = {m["name"]: m for m in document["margins"] if not m["passed"]}
    assert failing["spring.stiffness"]["value"] == pytest.approx(10e3)
    assert yaml.safe_load((out / "overrides.yaml").read_text()) == {"spring.stiffness": "10 kN/m"}
    assert (out / "report.pdf").is_file()


def test_results_json_holds_every_margin_in_si(contract_design_run, contract_design, contract_steps):
    """``--json`` prints the folder's results.json; every margin in SI, in the order each step gives it alone."""
    result, out = contract_design_run.result, contract_design_run.folder
    printed = json.loads(result.stdout)
    document = _results(out)
    assert result.exit_code == (0 if document["passed"] else 1), result.output
    assert document["failed_margins"] == [m["name"] for m in document["margins"] if not m["passed"]]
    assert printed["margins"] == document["margins"]
    expected = [(name, m.name) for name, alone in contract_steps.items() for m in alone.margins]
    assert [(m["step"], m["name"]) for m in document["margins"]] == expected
    assert len(expected) >= 2
    for margin in document["margins"]:
        assert set(margin) == MARGIN_KEYS
        assert margin["step"] in chain_steps(contract_design)
    # SI: the spring step's radius range is the paper's 4.5 in .. 11 in in metres
    spring = document["results"]["spring"]
    assert spring["pipe_radius_min_m"] == pytest.approx(4.5 * 0.0254)
    assert spring["pipe_radius_max_m"] == pytest.approx(11 * 0.0254)
    assert {p["name"] for p in document["pipeline"]} == set(chain_steps(contract_design))
    assert sorted(document["files"]) == sorted(p.name for p in out.iterdir())


def test_resolved_config_reloads_to_the_same_design(contract_whatif_run, contract_design):
    out = contract_whatif_run.folder
    assert contract_whatif_run.result.exit_code == 1
    original = load_config(contract_design, [WEAK_SPRING])
    reloaded = load_config(out / "config.resolved.yaml")
    assert config_hash(reloaded) == config_hash(original)
    assert reloaded.spring.stiffness == pytest.approx(10e3)
    assert reloaded.sources["pipe.radius_min"].startswith("paper")
    assert reloaded.sources["spring.stiffness"] == "override (--set)"
    categories = {row.key: row.category for row in resolved_rows(original)}
    assert categories["pipe.friction_coefficient"] == "paper"
    assert categories["robot.mass"] == "assumed"


@pytest.mark.parametrize("override, key", [
    ("spring.stiffness=10 kg", "spring.stiffness"),
    ("spring.stifness=10 kN/m", "spring.stifness"),
])
def test_bad_input_exits_2_with_one_line_and_writes_nothing(cli, shared_cache, tmp_path, contract_design, override,
                                                            key):
    out = tmp_path / "bad"
    result = cli("design", contract_design, "--set", override, "--out", out)
    assert result.exit_code == 2
    lines = result.stderr.strip().splitlines()
    assert len(lines) == 1 and key in lines[0] and "Traceback" not in result.output
    assert not out.exists()


def test_out_folder_that_is_not_a_report_is_refused(cli, shared_cache, tmp_path, contract_design):
    out = tmp_path / "precious"
    out.mkdir()
    (out / "notes.txt").write_text("keep me")
    result = cli("design", contract_design, "--out", out)
    assert result.exit_code == 2
    assert "not an inpipe report" in result.stderr
    assert (out / "notes.txt").read_text() == "keep me"


def _bypass_cache_for(monkeypatch, name: str) -> None:
    """The step cache never answers for step ``name`` (so its patched ``run`` is called)."""
    original = StepCache.get
    monkeypatch.setattr(StepCache, "get", lambda self, step, key: None if step == name else original(self, step, key))


@pytest.fixture(scope="module")
def earlier_report(contract_design_run) -> Path:
    """A complete report (the session's contract design run); the atomicity tests start from a copy of it."""
    assert contract_design_run.result.exit_code in (0, 1), contract_design_run.result.output  # a report either way
    return contract_design_run.folder


def _good_report(earlier: Path, out: Path) -> dict[str, bytes]:
    shutil.copytree(earlier, out)
    return _snapshot(out)


def test_failure_in_a_step_midway_leaves_the_previous_report(cli, shared_cache, earlier_report, tmp_path,
                                                             contract_design, monkeypatch):
    out = tmp_path / "report"
    before = _good_report(earlier_report, out)
    middle = len(registry.STEPS) // 2
    broken_name = registry.STEPS[middle].name

    def explode(config, **inputs):
        raise RuntimeError(f"simulated crash in {broken_name}")

    steps = list(registry.STEPS)
    steps[middle] = dataclasses.replace(steps[middle], run=explode)
    monkeypatch.setattr(registry, "STEPS", steps)
    _bypass_cache_for(monkeypatch, broken_name)
    result = cli("design", contract_design, "--out", out, "--set", WEAK_SPRING)
    assert result.exit_code == 3
    assert "simulated crash" in result.stderr and "Traceback" not in result.output
    assert _snapshot(out) == before
    assert sorted(p.name for p in tmp_path.iterdir()) == ["report"]


def test_infeasible_step_exits_2_and_leaves_the_previous_report(cli, shared_cache, earlier_report, tmp_path,
                                                             contract_design, monkeypatch):
    out = tmp_path / "report"
    before = _good_report(earlier_report, out)
    last = registry.STEPS[-1]

    def infeasible(config, **inputs):
        raise InfeasibleDesignError("cannot be evaluated (simulated)", key="pipe.radius")

    monkeypatch.setattr(registry, "STEPS", [*registry.STEPS[:-1], dataclasses.replace(last, run=infeasible)])
    _bypass_cache_for(monkeypatch, last.name)
    result = cli("design", contract_design, "--out", out)
    assert result.exit_code == 2
    assert "pipe.radius" in result.stderr
    assert _snapshot(out) == before


@pytest.mark.slow
@pytest.mark.parametrize("failure", [RuntimeError, KeyboardInterrupt])
def test_interrupted_writing_leaves_the_previous_report(cli, shared_cache, earlier_report, tmp_path,
                                                             contract_design, monkeypatch, failure):
    import inpipe_design.report.pdf as pdf_module

    out = tmp_path / "report"
    before = _good_report(earlier_report, out)

    def half_written(run, path, **kwargs):
        Path(path).write_bytes(b"%PDF-1.4 cut short")  # half a new PDF in the staging folder ...
        raise failure("interrupted while writing")  # ... when the run dies

    monkeypatch.setattr(pdf_module, "write_report_pdf", half_written)
    result = cli("design", contract_design, "--out", out, "--set", WEAK_SPRING)
    assert result.exit_code == (130 if failure is KeyboardInterrupt else 3)
    assert _snapshot(out) == before
    assert sorted(p.name for p in tmp_path.iterdir()) == ["report"]


def _perturbations(config) -> list[tuple[str, str]]:
    """``--set`` texts that move one numeric leaf of the design by 1 %."""
    texts = []
    for row in resolved_rows(config):
        if isinstance(row.value, float) and row.value != 0.0 and row.unit is not None:
            value = row.value * 1.01
            texts.append((row.key, f"{row.key}={value!r}" + ("" if row.unit == "1" else f" {row.unit}")))
    return texts


def _most_reusing_override(design_path) -> tuple[str, set[str]]:
    """The one-key change after which the most steps keep their cache key (at least one must change if any can)."""
    base = load_config(design_path)
    base_keys = {name: registry.step_cache_key(base, name) for name in registry.STEP_ORDER}
    best = None
    for _key, text in _perturbations(base):
        try:
            changed_config = load_config(design_path, [text])
        except Exception:  # noqa: BLE001 - a 1 % change outside an allowed range: try another key
            continue
        unchanged = {n for n in registry.STEP_ORDER if registry.step_cache_key(changed_config, n) == base_keys[n]}
        changed = len(registry.STEP_ORDER) - len(unchanged)
        # best: some steps reused and some recomputed; else at least some reused
        # the change that recomputes the earliest (typically cheapest) step wins a tie
        first_changed = min((i for i, n in enumerate(registry.STEP_ORDER) if n not in unchanged), default=0)
        score = (bool(unchanged) and changed >= 1, bool(unchanged), len(unchanged), -first_changed)
        if best is None or score > best[0]:
            best = (score, text, unchanged)
    assert best is not None
    return best[1], best[2]


@pytest.mark.slow
def test_second_run_with_one_changed_key_reuses_the_cached_upstream_steps(cli, shared_cache, contract_design_run,
                                                                         tmp_path, contract_design, monkeypatch):
    """The first run is the session's contract design run (in the shared step cache); a run with one changed key
    recomputes exactly the steps that read it or follow one that does."""
    override, reusable = _most_reusing_override(contract_design)
    assert reusable, "no one-key change leaves any step's inputs unchanged"
    counts = _counted_steps(monkeypatch)
    after_first = dict(counts)
    result = cli("design", contract_design, "--set", override, "--out", tmp_path / "second", "--quiet")
    assert result.exit_code in (0, 1), result.output
    hits = {p["name"]: p["cache_hit"] for p in _results(tmp_path / "second")["pipeline"]}
    for name in registry.STEP_ORDER:
        reruns = counts[name] - after_first[name]
        if name in reusable:
            assert hits[name] and reruns == 0, (override, name)
        else:
            assert not hits[name] and reruns == 1, (override, name)
    # an unchanged third run is served from the cache entirely, figures included
    before_third = dict(counts)
    assert cli("design", contract_design, "--set", override, "--out", tmp_path / "third", "--quiet").exit_code \
        == result.exit_code
    assert counts == before_third
    assert all(p["cache_hit"] for p in _results(tmp_path / "third")["pipeline"])
    assert sorted(p.name for p in (tmp_path / "third").iterdir()) == \
        sorted(p.name for p in (tmp_path / "second").iterdir())
    assert (tmp_path / "third" / "report.pdf").stat().st_size > 0


@pytest.mark.slow
def test_q_r_change_reuses_the_cached_derivation(cli, shared_cache, contract_design_run, tmp_path, contract_design,
                                                 monkeypatch):
    """Changing only the LQR weights does not redo the symbolic work (the model step is a cache hit); the first run
    is the session's contract design run, in the shared step cache."""
    if "dynamics" not in registry.STEP_ORDER or "lqr" not in registry.STEP_ORDER:
        pytest.skip("needs the dynamics and lqr steps in the registry")
    q_weights = load_config(contract_design).control.lqr.Q
    doubled = [[2.0 * v for v in row] for row in q_weights] if isinstance(q_weights[0], list) \
        else [2.0 * v for v in q_weights]
    counts = _counted_steps(monkeypatch)
    after_first = dict(counts)
    result = cli("design", contract_design, "--set", f"control.lqr.Q={doubled}", "--out", tmp_path / "b", "--quiet")
    assert result.exit_code in (0, 1), result.output
    pipeline = {p["name"]: p for p in _results(tmp_path / "b")["pipeline"]}
    assert pipeline["dynamics"]["cache_hit"] and not pipeline["dynamics"]["rerun_for_payload"]
    assert counts["dynamics"] == after_first["dynamics"]
    assert not pipeline["lqr"]["cache_hit"] and counts["lqr"] == after_first["lqr"] + 1


def _synthetic_chain(monkeypatch) -> dict[str, int]:
    """Two cheap steps reading pipe and spring keys; returns their run counters."""
    calls = {"pipe_area": 0, "spring_rate": 0}

    def pipe_area(config):
        calls["pipe_area"] += 1
        area = math.pi * config.pipe.radius**2
        return StepResult("pipe_area", {"area_m2": area}, payload=area)

    def spring_rate(config, pipe_area):
        calls["spring_rate"] += 1
        return StepResult("spring_rate", {"stiffness_N_per_m": config.spring.stiffness, "area_m2": pipe_area})

    monkeypatch.setattr(registry, "STEPS", [
        registry.StepSpec("pipe_area", pipe_area, config_keys=("pipe",)),
        registry.StepSpec("spring_rate", spring_rate, needs=("pipe_area",), config_keys=("spring",)),
    ])
    monkeypatch.setattr(registry, "EXTRA_STEPS", [])  # the synthetic chain is the whole registry (no region map)
    return calls


def test_corrupt_cache_entries_are_rebuilt(tmp_path, paper_path, monkeypatch):
    calls = _synthetic_chain(monkeypatch)
    cache = StepCache(tmp_path / "steps")
    run_design(load_config(paper_path), cache=cache)
    entries = sorted((tmp_path / "steps").glob("*.npz"))
    assert len(entries) == 2
    entries[0].write_bytes(b"not an entry")
    entries[1].write_bytes(entries[1].read_bytes()[:20])  # truncated
    again = run_design(load_config(paper_path), cache=cache)
    assert calls == {"pipe_area": 2, "spring_rate": 2}
    assert not any(record.cache_hit for record in again.records.values())
    assert again.results["spring_rate"].summary["area_m2"] == pytest.approx(math.pi * (7 * 0.0254) ** 2)
    for entry in (tmp_path / "steps").glob("*.npz"):
        header, _, body = entry.read_bytes().partition(b"\n")  # checksum line, then the archive
        assert header.startswith(b"inpipe-step-cache")
        codec.loads(body)  # rebuilt, readable again
    third = run_design(load_config(paper_path), cache=cache)
    assert all(record.cache_hit for record in third.records.values())


@pytest.mark.slow
def test_no_cache_recomputes_everything(cli, tmp_cache, tmp_path, paper_path, monkeypatch):
    calls = _synthetic_chain(monkeypatch)
    for name in ("a", "b"):
        result = cli("design", paper_path, "--out", tmp_path / name, "--quiet", "--no-cache")
        assert result.exit_code == 0, result.output
    assert calls == {"pipe_area": 2, "spring_rate": 2}
    assert not (tmp_cache / "steps").exists()


def test_step_with_unencodable_payload_is_rerun_when_a_downstream_step_needs_it(tmp_path, paper_path,
                                                                               monkeypatch):
    """Synthetic two-step chain: the upstream payload holds a lock (not data: the cache does not store it)."""
    import threading

    calls = {"upstream": 0, "downstream": 0}

    def upstream(config):
        calls["upstream"] += 1
        return StepResult("upstream", {"radius_m": config.pipe.radius}, payload={"lock": threading.Lock(),
                                                                                 "radius_m": config.pipe.radius})

    def downstream(config, upstream):
        calls["downstream"] += 1
        radius = upstream["radius_m"]
        return StepResult("downstream", {"area_m2": math.pi * radius**2, "stiffness_N_per_m": config.spring.stiffness})

    monkeypatch.setattr(registry, "STEPS", [
        registry.StepSpec("upstream", upstream, config_keys=("pipe",)),
        registry.StepSpec("downstream", downstream, needs=("upstream",), config_keys=("spring",)),
    ])
    monkeypatch.setattr(registry, "EXTRA_STEPS", [])
    cache = StepCache(tmp_path / "steps")
    first = run_design(load_config(paper_path), cache=cache)
    assert not first.records["upstream"].payload_cached
    second = run_design(load_config(paper_path, ["spring.stiffness=50 kN/m"]), cache=cache)
    assert second.records["upstream"].cache_hit and second.records["upstream"].rerun_for_payload
    assert not second.records["downstream"].cache_hit
    assert calls == {"upstream": 2, "downstream": 2}
    radius = 7 * 0.0254  # the paper's 14 in test pipe
    assert second.results["downstream"].summary["area_m2"] == pytest.approx(math.pi * radius**2)
    third = run_design(load_config(paper_path, ["spring.stiffness=50 kN/m"]), cache=cache)
    assert all(record.cache_hit for record in third.records.values())
    assert calls == {"upstream": 2, "downstream": 2}


def _model_paths(node, path: str, paths: dict[int, str], classes: set[type]) -> None:
    """id of every sub-model of the config -> its key path; the model classes met on the way."""
    if isinstance(node, BaseModel):
        paths[id(node)] = path
        classes.add(type(node))
        for name in type(node).model_fields:
            _model_paths(object.__getattribute__(node, name), f"{path}.{name}" if path else name, paths, classes)
    elif isinstance(node, list | tuple):
        for index, value in enumerate(node):
            _model_paths(value, f"{path}.{index}", paths, classes)


@pytest.mark.slow
def test_every_step_declares_every_config_key_it_reads(shared_cache, paper_path, tmp_path):
    """A key a step reads but leaves out of its ``config_keys`` would serve a stale cached result (or figure)
    after the user changes it: record every config field each step and its figures read; check it is declared."""
    config = load_config(paper_path)
    short = config.scenarios[0].model_copy(update={"duration": 1.0})  # one short run reads the same keys
    config = config.model_copy(update={"scenarios": [short]})
    paths: dict[int, str] = {}
    classes: set[type] = set()
    _model_paths(config, "", paths, classes)
    reads: set[str] = set()

    def recording(self, name):
        value = object.__getattribute__(self, name)
        if name in type(self).model_fields and id(self) in paths:
            reads.add(f"{paths[id(self)]}.{name}" if paths[id(self)] else name)
        return value

    undeclared, done = {}, {}
    for spec in registry.STEPS:
        reads.clear()
        for cls in classes:
            cls.__getattribute__ = recording
        try:
            done[spec.name] = registry.run_step(spec, config, done)
            for file_name, draw in done[spec.name].figures.items():  # cached as PNG with the step
                draw(tmp_path / file_name)
        finally:
            for cls in classes:
                del cls.__getattribute__
        keys = spec.config_keys
        missing = sorted(p for p in reads if not any(p == k or p.startswith(k + ".") or k.startswith(p + ".")
                                                      for k in keys))
        if missing:
            undeclared[spec.name] = missing
    assert undeclared == {}


def test_previous_folder_left_aside_by_a_killed_swap_is_restored(tmp_path):
    """A run killed between the two renames of the fallback swap leaves only ``.<name>.old-*``: the next run,
    even one that fails, puts the previous report back first."""
    from inpipe_design.report.output import ASIDE_MARKER, swapped_folder

    aside = tmp_path / ".report.old-k1lled00"
    aside.mkdir()
    (aside / "results.json").write_text("previous")
    (aside / ASIDE_MARKER).write_text("")  # the swap marks the folder it moves aside
    with pytest.raises(RuntimeError), swapped_folder(tmp_path / "report"):
        raise RuntimeError("this run fails too")
    assert (tmp_path / "report" / "results.json").read_text() == "previous"
    assert sorted(p.name for p in tmp_path.iterdir()) == ["report"]
    assert sorted(p.name for p in (tmp_path / "report").iterdir()) == ["results.json"]


def test_every_declared_config_key_exists(paper_path):
    """A misspelt key in ``config_keys`` would hash as absent forever: the real key would never bust the cache."""
    from inpipe_design.config.loader import config_to_si_dict

    data = config_to_si_dict(load_config(paper_path))
    for spec in registry.STEPS:
        for path in spec.config_keys:
            node = data
            for part in path.split("."):
                assert isinstance(node, dict) and part in node, (spec.name, path)
                node = node[part]
