"""The compiled C kernels of the closed loop (``inpipe_design.dynamics.compiled``) against the numpy code.

The independent method is the numpy code generated from the same sympy expressions (``codegen``: the same pruned
lines and common subexpressions, printed by another printer and evaluated by numpy instead of C). Skipped without a
C compiler (CI's .ci/run installs gcc when it is missing, so CI runs them).
"""

from __future__ import annotations

import dataclasses

import numpy as np
import pytest

from inpipe_design.config import load_config
from inpipe_design.dynamics import compiled
from inpipe_design.dynamics.model import DynamicModel, load_model
from inpipe_design.pipeline.monte_carlo import design_setup
from inpipe_design.sim.closed_loop import RunBatch, simulate_batch

pytestmark = pytest.mark.skipif(compiled.find_compiler() is None, reason="no C compiler (cc, gcc, clang) on PATH")


@pytest.fixture(scope="module")
def setup():
    return design_setup(load_config())


@pytest.fixture(scope="module")
def model():
    return load_model()


def _states(params, n, seed):
    """Random states within +/-0.2 rad of tilt, their arm angles (numpy Newton) and axial forces."""
    rng = np.random.default_rng(seed)
    q = np.stack([rng.normal(0.0, 1.0, n), rng.uniform(-0.2, 0.2, n), rng.uniform(-0.2, 0.2, n)], -1)
    qd = rng.normal(0.0, 1.0, (n, 3))
    return q, qd, rng.normal(0.0, 5.0, n)


def _numpy(model, monkeypatch, call):
    with monkeypatch.context() as patch:
        patch.setenv("INPIPE_COMPILED", "0")
        assert model.compiled_kernels() is None
        return call()


def _design_batch(params, n, seed):
    """A batch of n designs: the geometry, spring and masses drawn around the bundled design's (per element)."""
    rng = np.random.default_rng(seed)
    scale = {name: getattr(params, name) * rng.uniform(0.97, 1.03, n)
             for name in ("mass", "body_transverse_inertia", "stiffness", "free_length", "arm_length", "pipe_radius",
                          "wheel_inertia_effective")}
    return params.with_(**scale)


def _relative(compiled_out, numpy_out, n):
    """Largest |compiled - numpy| over each entry's largest |numpy| (per entry), over the entries."""
    worst = 0.0
    for c, v in zip(compiled_out, numpy_out, strict=True):
        c, v = np.broadcast_to(c, (n,)), np.broadcast_to(np.asarray(v, float), (n,))
        scale = max(float(np.max(np.abs(v))), 1e-300)
        worst = max(worst, float(np.max(np.abs(c - v))) / scale)
    return worst


@pytest.mark.parametrize("per_element", [False, True], ids=["one design", "batch of designs"])
def test_compiled_kernels_equal_the_numpy_kernels(model, setup, monkeypatch, per_element):
    n = 64
    params = setup.mechanics.params
    if per_element:
        params = _design_batch(params, n, 3)
    p = params.values()
    q, qd, force = _states(params, n, 1)
    assert model.compiled_kernels() is not None
    beta_c = model.arm_angles_batch(q[:, 1], q[:, 2], p)
    beta_n = _numpy(model, monkeypatch, lambda: model.arm_angles_batch(q[:, 1], q[:, 2], p))
    assert np.all(np.isfinite(beta_n))
    np.testing.assert_allclose(beta_c, beta_n, rtol=1e-12, atol=0.0)
    # the wall residuals away from the contact too (perturbed angles), where g is not ~0
    b = beta_n + np.random.default_rng(2).uniform(-0.05, 0.05, beta_n.shape)
    wall_c = model.wall_batch(q[:, 1], q[:, 2], *b.T, p)
    wall_n = _numpy(model, monkeypatch, lambda: model.wall_batch(q[:, 1], q[:, 2], *b.T, p))
    assert all(np.shape(w) == (n,) for w in wall_c)
    assert _relative(wall_c, wall_n, n) < 1e-12
    for slip in (False, True):
        out_c = model.motion_batch(q, qd, beta_n, force, p, slip=slip)
        out_n = _numpy(model, monkeypatch, lambda slip=slip: model.motion_batch(q, qd, beta_n, force, p, slip=slip))
        assert len(out_c) == len(out_n) == (33 if slip else 24)
        assert all(np.shape(o) == (n,) for o in out_c)
        assert _relative(out_c, out_n, n) < 1e-12


def test_compiled_kernels_keep_the_batch_shape(model, setup):
    p = setup.mechanics.params.values()
    phi = np.full((2, 5), 0.03)
    beta = model.arm_angles_batch(phi, -phi, p)
    assert beta.shape == (2, 5, 3)
    q = np.stack([np.zeros((2, 5)), phi, -phi], -1)
    out = model.motion_batch(q, np.zeros((2, 5, 3)), beta, np.zeros((2, 5)), p)
    assert all(np.shape(o) == (2, 5) for o in out)
    wall = model.wall_batch(0.03, -0.03, *beta[0, 0], p)  # plain floats: shape ()
    assert all(np.shape(w) == () for w in wall)
    np.testing.assert_allclose(wall[:3], 0.0, atol=1e-12)


def test_numpy_code_when_disabled_or_without_a_compiler(monkeypatch, tmp_path):
    module = load_model()._m
    monkeypatch.setenv("INPIPE_COMPILED", "0")
    fresh = DynamicModel(module, root=tmp_path)
    assert fresh.compiled_kernels() is None
    monkeypatch.delenv("INPIPE_COMPILED")
    monkeypatch.setenv("PATH", str(tmp_path / "empty"))  # no cc, gcc or clang
    assert compiled.find_compiler() is None
    fresh = DynamicModel(module, root=tmp_path)
    assert fresh.compiled_kernels() is None
    assert not list(tmp_path.glob("*.so"))
    p = design_setup(load_config()).mechanics.params.values()
    beta = fresh.arm_angles_batch(np.array([0.02]), np.array([-0.01]), p)  # the numpy code runs
    assert np.all(np.isfinite(beta))


def test_numpy_code_when_the_cache_is_not_writable(tmp_path):
    """A cache folder that cannot be created (under a file; chmod does not stop root) or written."""
    blocker = tmp_path / "file"
    blocker.write_text("not a folder")
    assert DynamicModel(load_model()._m, root=blocker / "dynamics").compiled_kernels() is None


def test_the_library_is_reused_from_the_cache(monkeypatch, tmp_path):
    module = load_model()._m
    first = DynamicModel(module, root=tmp_path).compiled_kernels()
    assert first is not None and first.path.parent == tmp_path and first.path.is_file()
    assert first.path.name.startswith(f"model_{module.KEY}_")
    stamp = first.path.stat().st_mtime_ns
    monkeypatch.setattr(compiled, "_LOADED", {})  # a new process: nothing loaded yet

    def no_compile(*args, **kwargs):
        raise AssertionError("compiled again")

    monkeypatch.setattr(compiled, "_compile", no_compile)
    second = DynamicModel(module, root=tmp_path).compiled_kernels()
    assert second is not None and second is not first and second.path == first.path
    assert first.path.stat().st_mtime_ns == stamp
    # no temporary left behind; the library and the sha256 its compile recorded
    assert sorted(p.name for p in tmp_path.iterdir()) == [first.path.name, first.path.name + ".sha256"]


@pytest.mark.slow
def test_closed_loop_traces_equal_with_both_paths(setup, monkeypatch):
    """The bundled design's closed loop (fixed-step RK4) with the compiled kernels and with the numpy code: the
    kernels agree to round-off (the test above; the wall residuals' numpy code is grouped otherwise, so the arm
    angles differ in the last bits), and the stable loop does not grow it: measured on these three runs over 10 s,
    3.3e-16 rad on the tilts (2e-15 of their largest value) and 6e-17 m on x. The bound, 1e-11 of the largest value,
    leaves four orders for a libm whose sin/cos round otherwise than numpy's and for longer runs; a wrong term
    would show at 1e-6 or more."""
    runs = RunBatch.of(np.radians([-4.0, -9.0, 2.0]), np.radians([-3.0, -6.0, 5.0]), [0.1, 0.2, 0.35], 2.0,
                       seeds=[1, 2, 3], drag_enabled=[False, False, True])
    assert setup.mechanics.model.compiled_kernels() is not None
    fast = simulate_batch(dataclasses.replace(setup), runs)
    with monkeypatch.context() as patch:
        patch.setenv("INPIPE_COMPILED", "0")
        slow = simulate_batch(dataclasses.replace(setup), runs)
    assert fast.integrator["runs_lost"] == slow.integrator["runs_lost"] == 0
    tilt_fast, tilt_slow = fast.q[:, :, 1:3], slow.q[:, :, 1:3]
    scale = np.max(np.abs(tilt_slow))
    assert np.max(np.abs(tilt_fast - tilt_slow)) <= 1e-11 * scale
    np.testing.assert_allclose(fast.q[:, :, 0], slow.q[:, :, 0], rtol=0, atol=1e-11 * np.max(np.abs(slow.q[:, :, 0])))


def test_a_new_batch_of_designs_is_not_served_the_last_ones_parameters(model, setup, monkeypatch):
    # the kernels keep the (n_params, n) array of the last per-element tuple: another tuple, or the same
    # tuple at another shape, must be evaluated with its own numbers (the numpy code is the reference)
    n = 32
    q, qd, force = _states(setup.mechanics.params, n, 5)
    beta = model.arm_angles_batch(q[:, 1], q[:, 2], setup.mechanics.params.values())
    first = _design_batch(setup.mechanics.params, n, 11).values()
    second = _design_batch(setup.mechanics.params, n, 12).values()
    for p, rows in ((first, slice(None)), (first, slice(None)), (second, slice(None)), (first, slice(None)),
                    (first, slice(0, 7))):
        args = (q[rows], qd[rows], beta[rows], force[rows], tuple(np.asarray(v)[rows] if np.ndim(v) else v
                                                                   for v in p) if rows != slice(None) else p)
        got = model.motion_batch(*args)
        want = _numpy(model, monkeypatch, lambda args=args: model.motion_batch(*args))
        assert _relative(got, want, len(q[rows])) < 1e-12
