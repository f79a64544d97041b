"""Shared fixtures and the everyday tier's time budget.

Two tiers (docs/conventions.md, "Tests"): ``python -m pytest -m "not slow"`` is the everyday tier, the README's
``python -m pytest -q`` runs both. A test not marked ``slow`` must finish in :data:`TIME_BUDGET_S` seconds: the
hook below fails one that does not, naming the two ways out (the marker, or a shared fixture). Work done in a
session-, package- or module-scoped fixture is shared and does not count against the test that happens to set
it up first; a function-scoped fixture's work does.

Shared work:

* ``derived_model_cache`` (session, autouse): one folder for the symbolic model's generated code and compiled
  kernels (``INPIPE_DYNAMICS_CACHE_DIR``), derived at most once per session and kept apart from each test's step
  cache (``tmp_cache``). It lives in pytest's cache folder when there is one, so later sessions reuse it (the
  entry is keyed by the model sources and the sympy version: a changed model is derived again).
* ``contract_design`` (session): a small design for the command-line contracts (exit codes, folders, JUnit, JSON,
  the report's layout): the bundled design with ``region.in_design: false`` and three 2-second scenarios.
* ``paper_design_run`` (session, tests/design_support.py): one ``inpipe design`` of the bundled design into a
  report folder, for the tests that only read it.
"""

from __future__ import annotations

import os
import time
from pathlib import Path

import pytest
from typer.testing import CliRunner

from inpipe_design.cli.main import app
from inpipe_design.config import load_config

REPO = Path(__file__).resolve().parents[1]
PAPER_YAML = REPO / "configs" / "paper.yaml"

#: Seconds an everyday-tier test may take (its call and its own function-scoped fixtures).
TIME_BUDGET_S = float(os.environ.get("INPIPE_TEST_TIME_BUDGET_S", "5"))

class _TimeBudget:
    """The everyday tier's budget (module docstring), registered as a plugin so that it sees the setup of the
    session-scoped fixtures too (a conftest's own hooks are not called for them)."""

    def __init__(self):
        self.shared_setup_s = 0.0

    @pytest.hookimpl(hookwrapper=True)
    def pytest_fixture_setup(self, fixturedef, request):
        start = time.perf_counter()
        yield
        if fixturedef.scope != "function":
            self.shared_setup_s += time.perf_counter() - start

    @pytest.hookimpl(tryfirst=True)
    def pytest_runtest_setup(self, item):
        self.shared_setup_s = 0.0

    @pytest.hookimpl(hookwrapper=True)
    def pytest_runtest_makereport(self, item, call):
        outcome = yield
        report = outcome.get_result()
        if call.when == "setup":
            item.stash[_OWN_SETUP] = max(0.0, call.duration - self.shared_setup_s)
            return
        if call.when != "call" or not report.passed or item.get_closest_marker("slow") is not None:
            return
        spent = call.duration + item.stash.get(_OWN_SETUP, 0.0)
        if spent > TIME_BUDGET_S:
            report.outcome = "failed"
            report.longrepr = (f"{item.nodeid} took {spent:.1f} s, more than the everyday tier's {TIME_BUDGET_S:g} "
                               "s: mark it @pytest.mark.slow, or move its expensive work into a shared "
                               "(session-scoped) fixture (docs/conventions.md, 'Tests')")


_OWN_SETUP = pytest.StashKey[float]()


def pytest_configure(config):
    config.pluginmanager.register(_TimeBudget(), "inpipe-time-budget")


@pytest.fixture(scope="session", autouse=True)
def derived_model_cache(request, tmp_path_factory) -> Path:
    """The session's model cache folder (``INPIPE_DYNAMICS_CACHE_DIR``), with the model derived and compiled."""
    cache = getattr(request.config, "cache", None)
    folder = cache.mkdir("inpipe-dynamics-model") if cache is not None else tmp_path_factory.mktemp("dynamics")
    patch = pytest.MonkeyPatch()
    patch.setenv("INPIPE_DYNAMICS_CACHE_DIR", str(folder))
    from inpipe_design.dynamics import cache as model_cache

    if not model_cache.entry_path(model_cache.model_key()).is_file():
        # Derive now, once, rather than inside whichever test needs the model first.
        from inpipe_design.dynamics.model import load_model

        load_model().compiled_kernels()
    yield folder
    patch.undo()


@pytest.fixture
def paper_path() -> Path:
    """Path of configs/paper.yaml in this checkout."""
    return PAPER_YAML


@pytest.fixture
def paper_config():
    """configs/paper.yaml loaded and validated (a fresh object per test: tests may change it)."""
    return load_config(PAPER_YAML)


@pytest.fixture(scope="session")
def contract_design(tmp_path_factory) -> Path:
    """A small design for the command-line contracts (module docstring), written from configs/paper.yaml."""
    from design_support import write_contract_design

    return write_contract_design(tmp_path_factory.mktemp("contract") / "contract.yaml")


@pytest.fixture
def tmp_cache(tmp_path_factory, monkeypatch) -> Path:
    """Point INPIPE_CACHE_DIR at a private, empty temporary folder (outside ``tmp_path``) for the test.

    The step cache and the units cache start empty; the symbolic model comes from the session's
    ``derived_model_cache`` (``INPIPE_DYNAMICS_CACHE_DIR``)."""
    cache = tmp_path_factory.mktemp("cache")
    monkeypatch.setenv("INPIPE_CACHE_DIR", str(cache))
    return cache


@pytest.fixture
def cli(tmp_cache):
    """Run ``inpipe ARGS...`` in-process with a private cache; returns the click Result (stdout, stderr, exit_code)."""
    runner = CliRunner()

    def run(*args: str):
        return runner.invoke(app, [str(a) for a in args])

    return run


@pytest.fixture(scope="session")
def shared_step_cache(tmp_path_factory) -> Path:
    """One step-cache folder for the session's design, check and report tests (``shared_cache``)."""
    from design_support import shared_cache_folder

    return shared_cache_folder(tmp_path_factory)


@pytest.fixture
def shared_cache(shared_step_cache, monkeypatch) -> Path:
    """Point INPIPE_CACHE_DIR at the session's shared step cache: a chain computed once is read back by later
    tests (tests that count step runs use differences)."""
    monkeypatch.setenv("INPIPE_CACHE_DIR", str(shared_step_cache))
    return shared_step_cache


def _design_once(path: Path, cache: Path, out: Path, *args: str):
    """``inpipe design PATH --out OUT ARGS`` in-process with ``cache`` as INPIPE_CACHE_DIR."""
    from design_support import DesignRunRecord

    with pytest.MonkeyPatch.context() as patch:
        patch.setenv("INPIPE_CACHE_DIR", str(cache))
        result = CliRunner().invoke(app, ["design", str(path), "--out", str(out), *args])
    return DesignRunRecord(path, out, result, tuple(args))


@pytest.fixture(scope="session")
def contract_design_run(contract_design, shared_step_cache, tmp_path_factory):
    """One ``inpipe design`` of the contract design into a report folder (``DesignRunRecord``), read by many tests;
    its steps stay in the shared step cache."""
    return _design_once(contract_design, shared_step_cache, tmp_path_factory.mktemp("contract-run") / "report",
                        "--json")


#: The what-if run of ``contract_whatif_run``: a spring far too soft (10 kN/m against K_required ~55 kN/m).
WEAK_SPRING = "spring.stiffness=10 kN/m"


@pytest.fixture(scope="session")
def contract_whatif_run(contract_design, contract_design_run, shared_step_cache, tmp_path_factory):
    """One ``inpipe design --set spring.stiffness=10 kN/m`` of the contract design (a failing what-if run, exit 1),
    after ``contract_design_run`` so that the steps upstream of the spring come from the cache."""
    return _design_once(contract_design, shared_step_cache, tmp_path_factory.mktemp("whatif-run") / "weak",
                        "--set", WEAK_SPRING)


@pytest.fixture(scope="session")
def paper_design_run(shared_step_cache, tmp_path_factory):
    """One ``inpipe design`` of the bundled design (the whole chain, region map included) into a report folder,
    for the tests that only read it; its steps stay in the shared step cache."""
    return _design_once(PAPER_YAML, shared_step_cache, tmp_path_factory.mktemp("paper-run") / "report")


@pytest.fixture(scope="session")
def contract_steps(contract_design) -> dict:
    """Each step's own result for the contract design (``design_support.steps_alone``, the registry's
    ``run_until``: not the runner under test), computed once for the session."""
    from design_support import steps_alone

    return steps_alone(contract_design)


@pytest.fixture
def shared_cli(shared_cache):
    """``cli`` on the session's shared step cache (``shared_cache``) instead of a private empty one."""
    runner = CliRunner()

    def run(*args: str):
        return runner.invoke(app, [str(a) for a in args])

    return run


@pytest.fixture(scope="session")
def paper_upstream() -> dict:
    """The bundled design's steps up to the simulation (drag, spring, battery, motor, pid, dynamics, lqr), each
    result by name (the registry's ``run_until``), computed once for the session."""
    from inpipe_design.pipeline import design as registry

    return registry.run_until(load_config(PAPER_YAML), "simulate", include_last=False)
