"""Kernels kept across processes (:mod:`evtx_jax.engine.kernels`): the exported chunk kernel
and the best design's simulation give the results of the plain ``filter_jit`` path bit for
bit; a new process loads them without tracing; the key follows everything that shapes the
traced program (static values, shapes, the cycle, the package's source), so a changed
problem or a changed package is never served an old kernel; a damaged file is traced again."""

import subprocess
import sys

import jax
import jax.numpy as jnp
import numpy as np
import pytest

from evtx_jax.engine import chunks, kernels as exported
from evtx_jax.config import build_problem, compose
from evtx_jax.codesign import problem as codesign

from test_sweep import short_cycle


def _cfg(cyc, extra=()):
    """The 2GT with the analytic gearbox on a short cycle (``extra``: more overrides)."""
    c = compose(["+vehicle=leaf", "transmission=2gt", f"cycle.name={cyc}", *extra])
    c["sweep"]["precision"] = "float64"
    return c


@pytest.fixture()
def export_dir(tmp_path, monkeypatch):
    """A private export directory, nothing loaded in memory before or after."""
    monkeypatch.setattr(exported, "_DIR", [None])
    monkeypatch.setattr(exported, "_LOADED", exported.OrderedDict())
    monkeypatch.setattr(exported, "_MEMO", {})
    return exported.set_export_dir(tmp_path / "exported")


@pytest.fixture(scope="module")
def cyc(tmp_path_factory):
    return short_cycle(tmp_path_factory.mktemp("cyc"), n=120)


TEETH = np.array([[48, 20, 44], [55, 30, 38], [31, 18, 74], [85, 17, 40]], np.int32)


def _plain(problem, teeth):
    """The in-process kernel (``filter_jit``, no export)."""
    import equinox as eqx

    rest = eqx.tree_at(lambda p: p.cycle, problem, None)
    k = chunks.kernels.chunk_kernel(problem.cycle)
    return k.solve_jit(rest, k.points_jit(rest, jnp.asarray(teeth)))


def test_exported_kernel_equals_plain_kernel_and_loads_without_tracing(cyc, export_dir,
                                                                       monkeypatch):
    problem, _ = build_problem(_cfg(cyc))
    want = _plain(problem, TEETH)
    got = codesign.result_fields(chunks._evaluate_chunk(problem, jnp.asarray(TEETH)))
    for k in want:
        np.testing.assert_array_equal(np.asarray(got[k]), np.asarray(want[k]), err_msg=k)
    files = sorted(export_dir.glob("sweep_*.jaxexport"))
    assert [f.name.split("-")[0] for f in files] == ["sweep_points", "sweep_solve"]
    # a "new process": nothing in memory, and tracing forbidden
    monkeypatch.setattr(exported, "_LOADED", exported.OrderedDict())
    monkeypatch.setattr(exported, "_MEMO", {})

    def no_trace(*a, **k):
        raise AssertionError("traced again")
    monkeypatch.setattr(chunks.kernels, "point_costs_batch", no_trace)
    monkeypatch.setattr(chunks.kernels, "solve_point_costs", no_trace)
    monkeypatch.setattr(jax.export, "export", no_trace)
    again = codesign.result_fields(chunks._evaluate_chunk(problem, jnp.asarray(TEETH)))
    for k in want:
        np.testing.assert_array_equal(np.asarray(again[k]), np.asarray(want[k]), err_msg=k)
    # a rebuilt problem of the same config hits the same file
    same, _ = build_problem(_cfg(cyc))
    chunks._evaluate_chunk(same, jnp.asarray(TEETH))
    assert sorted(export_dir.glob("*.jaxexport")) == files


FIXED = ["gearbox=fixed_efficiency"]         # quick to compile: the export mechanics only


def test_exported_simulation_equals_simulate_design(cyc, export_dir):
    problem, _ = build_problem(_cfg(cyc, FIXED))
    teeth = jnp.asarray(TEETH[0])
    r0, ts0 = codesign.simulate_design(problem, teeth)
    r1, ts1 = exported.simulate_design(problem, teeth)
    for a, b in zip(jax.tree_util.tree_leaves((r0, ts0)), jax.tree_util.tree_leaves((r1, ts1))):
        np.testing.assert_array_equal(np.asarray(a), np.asarray(b))
    assert isinstance(ts1.op.p_ac, jax.Array) and ts1.gear.shape == ts0.gear.shape


def test_key_follows_what_shapes_the_program(cyc, monkeypatch):
    import equinox as eqx

    problem, _ = build_problem(_cfg(cyc))
    t = jnp.asarray(TEETH)
    key = lambda p, tt=t, extra=(): exported.kernel_key("k", (p, tt), extra)[0]  # noqa: E731
    base = key(problem)
    rebuilt, _ = build_problem(_cfg(cyc))
    assert key(rebuilt) == base                                  # deterministic
    # a static (Python float) parameter of the mesh model
    mesh = problem.gearbox.mesh
    other = eqx.tree_at(lambda p: p.gearbox.mesh, problem, eqx.tree_at(lambda m: m.b1, mesh,
                                                                       mesh.b1 * 1.01))
    assert key(other) != base
    # a static field (structure), an array's value, an array's shape, the extra key
    assert key(build_problem(_cfg(cyc, ["gearbox.immersion=all_gears"]))[0]) != base
    heavier = eqx.tree_at(lambda p: p.vehicle.mass, problem, problem.vehicle.mass + 100.0)
    assert key(heavier) == base                                  # values are traced, not keyed
    assert key(problem, t[:2]) != base
    assert key(problem, extra=("another cycle",)) != base
    # another version of the package's source
    monkeypatch.setattr(exported, "_SOURCE", ["0" * 64])
    assert key(problem) != base


@pytest.mark.slow
def test_key_is_the_same_in_a_new_process(cyc):
    code = ("import sys; sys.path.insert(0, %r); import jax; jax.config.update('jax_enable_x64', True);"
            "import jax.numpy as jnp, numpy as np; from evtx_jax.engine import kernels as exported;"
            "from test_exported import _cfg, TEETH; from evtx_jax.config import build_problem;"
            "p, _ = build_problem(_cfg(%r)); print(exported.kernel_key('k', (p, jnp.asarray(TEETH)))[0])"
            % (str(__import__('pathlib').Path(__file__).parent), str(cyc)))
    keys = [subprocess.run([sys.executable, "-c", code], capture_output=True, text=True,
                           check=True).stdout.strip().splitlines()[-1] for _ in range(2)]
    problem, _ = build_problem(_cfg(cyc))
    assert keys[0] == keys[1] == exported.kernel_key("k", (problem, jnp.asarray(TEETH)))[0]


def test_damaged_file_is_traced_again(cyc, export_dir, monkeypatch):
    problem, _ = build_problem(_cfg(cyc, FIXED))
    want = _plain(problem, TEETH)
    chunks._evaluate_chunk(problem, jnp.asarray(TEETH))
    (f,) = export_dir.glob("sweep_solve-*.jaxexport")
    f.write_bytes(b"not an exported kernel")
    monkeypatch.setattr(exported, "_LOADED", exported.OrderedDict())
    got = codesign.result_fields(chunks._evaluate_chunk(problem, jnp.asarray(TEETH)))
    for k in want:
        np.testing.assert_array_equal(np.asarray(got[k]), np.asarray(want[k]), err_msg=k)
    assert f.stat().st_size > 1000                               # rewritten


def test_other_versions_are_pruned_and_cache_off_writes_nothing(cyc, export_dir, monkeypatch,
                                                                tmp_path):
    stale = export_dir / "sweep_points-000000000000-abc.jaxexport"
    stale.write_bytes(b"x")
    problem, _ = build_problem(_cfg(cyc, FIXED))
    chunks._evaluate_chunk(problem, jnp.asarray(TEETH))
    assert not stale.exists() and len(list(export_dir.glob("*.jaxexport"))) == 2
    # the compilation cache switched off: the plain path, no file
    exported.enable_compile_cache(False)
    assert exported.export_dir() is None
    monkeypatch.setattr(exported, "_LOADED", exported.OrderedDict())
    other, _ = build_problem(_cfg(cyc, FIXED + ["vehicle.mass_kg=1700"]))
    chunks._evaluate_chunk(other, jnp.asarray(TEETH))
    assert len(list(export_dir.glob("*.jaxexport"))) == 2


def test_unkeyable_calls_take_the_plain_path(export_dir):
    """A static field holding a function (its repr is an address) or a non-plain leaf cannot
    be keyed alike in another process: the plain ``filter_jit`` path, no file."""
    import equinox as eqx

    class Scaled(eqx.Module):
        fn: object = eqx.field(static=True)
        x: jax.Array

    m = Scaled(jnp.sin, jnp.arange(3.0))
    assert exported.kernel_key("k", (m,)) is None
    out = exported.cached_call("unkeyable", lambda s: {"y": s.fn(s.x)}, m)
    np.testing.assert_allclose(np.asarray(out["y"]), np.sin(np.arange(3.0)))
    assert not list(export_dir.glob("*.jaxexport"))


def test_concurrent_first_calls_of_a_kernel_trace_and_compile_it_once(export_dir):
    """Two threads asking at once for a kernel not yet loaded (the run and its background
    warm-up, studies.common.WarmUp): one traces, exports and compiles it, the other
    waits for it; both get the result."""
    import threading
    import time

    traced = []

    def fn(x):
        traced.append(1)
        time.sleep(0.3)              # widen the window in which the second thread arrives
        return {"y": 2.0 * x + 1.0}

    x = jnp.arange(4.0)
    out = [None, None]

    def call(i):
        out[i] = exported.cached_call("concurrent_test", fn, x)

    threads = [threading.Thread(target=call, args=(i,)) for i in range(2)]
    for th in threads:
        th.start()
    for th in threads:
        th.join()
    assert len(traced) == 1
    for o in out:
        np.testing.assert_array_equal(np.asarray(o["y"]), [1.0, 3.0, 5.0, 7.0])
    assert exported._KEY_LOCKS == {}
    assert len(list(export_dir.glob("concurrent_test-*.jaxexport"))) == 1


def test_warm_up_loads_every_kernel_the_end_of_a_run_calls(cyc, export_dir, monkeypatch):
    """After the warm-up of a run's end (on one design), the best design's time series and
    performance block, the figures' motor and gearbox maps (another gear) and the explorer's
    panels of other designs need no new kernel: the warm-up's calls have the run's keys."""
    from evtx_jax.explore.detail import compute_detail
    from evtx_jax.gearbox.maps import efficiency_map
    from evtx_jax.report.figures import _motor_grid
    from evtx_jax.studies.common import WarmUp, design_performance

    problem, settings = build_problem(_cfg(cyc))
    WarmUp().start(problem, settings, TEETH[0], figures=True, explorer=True).join()
    loaded = set(exported._LOADED)
    assert len(loaded) >= 6          # time series, performance, motor map, envelope, gearbox map, panels
    new = []
    real = exported._load_or_export
    monkeypatch.setattr(exported, "_load_or_export",
                        lambda name, *a: new.append(name) or real(name, *a))
    res, _ = exported.simulate_design(problem, jnp.asarray(TEETH[1], jnp.int32))
    block = design_performance(problem, settings, TEETH[1], res)
    assert block and all(np.isfinite(v) for v in block.values() if isinstance(v, float))
    _motor_grid(problem.motor)
    efficiency_map(problem, TEETH[1], 1, call=exported.cached_call)
    detail = compute_detail(problem, [(f"d{i}", t) for i, t in enumerate(TEETH)])
    assert detail["teeth"].shape == TEETH.shape
    assert new == []


def test_a_run_that_raises_leaves_no_warm_up_thread_behind(cyc, tmp_path, monkeypatch):
    """The warm-up of a run's end is stopped and joined on the way out of a run that raises
    (a process that goes on must not have it tracing under the next run's precision)."""
    import threading
    import time

    from evtx_jax.studies import sweep as study

    def boom(*a, **k):
        raise RuntimeError("after the evaluation")

    monkeypatch.setattr(study, "sweep_summary", boom)
    real = exported.simulate_design          # the warm-up's (the run imported its own)

    def slow(*a):
        time.sleep(2.0)                      # still warming up when the run raises
        return real(*a)

    monkeypatch.setattr(exported, "simulate_design", slow)
    c = _cfg(cyc, ["transmission=fgt", "sweep.max_designs=64", "sweep.progress=false",
                   "sweep.checkpoint=false", "sweep.resume=false"])
    c["sweep"]["precision"] = "float32"
    with pytest.raises(RuntimeError, match="after the evaluation"):
        study.run_sweep(c, tmp_path / "run")
    assert [t.name for t in threading.enumerate() if t.name.startswith("evtx-warm")] == []
