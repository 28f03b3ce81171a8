"""The host loop of a sweep: fixed-size chunks of designs through one compiled kernel.

:func:`evaluate_designs` pads the last chunk (one compilation for the whole sweep), takes chunks
already done from a resume dictionary, and hands every new chunk to a callback (progress,
checkpoints). :func:`iter_chunks` is the same loop as a generator, for callers that stream
results to disk and keep none (big sweeps). :func:`time_compile` separates the compile time
from the run time.

Several devices: when JAX sees more than one device (GPUs, or CPU devices forced with
``XLA_FLAGS=--xla_force_host_platform_device_count=N``) every chunk is laid out over a 1-D
:class:`jax.sharding.Mesh` of all devices along the design axis (``NamedSharding(mesh,
P("design"))``, the chunk padded to a multiple of the device count); the problem pytree is
replicated and ``jit`` partitions the batched evaluation, so each device evaluates its slice of
the chunk. Each design's computation is independent of the others, so the result is the one
device's.
"""

from __future__ import annotations

import hashlib
import os
import sys
import time
from collections import OrderedDict
from pathlib import Path
from typing import Callable, NamedTuple

import equinox as eqx
import jax
import jax.numpy as jnp
import numpy as np
from jax.sharding import Mesh, NamedSharding, PartitionSpec
from jaxtyping import Array, Int

from evtx_jax.app import exported
from evtx_jax.codesign.problem import (DesignResult, Problem, point_costs_batch, result_fields,
                                      solve_point_costs)

__all__ = ["evaluate_designs", "iter_chunks", "design_sharding", "time_compile", "Progress",
           "enable_compile_cache", "default_cache_dir"]


def default_cache_dir() -> Path:
    """The user cache directory of the compiled kernels: ``$EVTX_JAX_CACHE_DIR``, else
    ``$XDG_CACHE_HOME/evtx-jax/jax`` (``~/.cache/evtx-jax/jax``)."""
    env = os.environ.get("EVTX_JAX_CACHE_DIR")
    if env:
        return Path(env).expanduser()
    base = os.environ.get("XDG_CACHE_HOME") or Path.home() / ".cache"
    return Path(base).expanduser() / "evtx-jax" / "jax"


def enable_compile_cache(enabled: bool = True, cache_dir: str | Path | None = None) -> Path | None:
    """Switch JAX's persistent compilation cache on (``sweep.compile_cache``, default on) in
    ``cache_dir`` (``sweep.compile_cache_dir``; default :func:`default_cache_dir`), so that a
    repeated command loads its compiled kernels instead of compiling them again. Every
    compilation is cached (no minimum compile time): the small eager ones of the problem
    building add up too. The traced kernels are kept beside it, in ``<dir>/exported``
    (:mod:`evtx_jax.app.exported`), so a repeated command does not trace them again either.
    Returns the directory, or ``None`` when switched off (both caches)."""
    if not enabled:
        exported.set_export_dir(None)
        return None
    d = Path(cache_dir).expanduser() if cache_dir else default_cache_dir()
    d.mkdir(parents=True, exist_ok=True)
    exported.set_export_dir(d / "exported")
    jax.config.update("jax_compilation_cache_dir", str(d))
    jax.config.update("jax_persistent_cache_min_compile_time_secs", 0.0)
    jax.config.update("jax_persistent_cache_min_entry_size_bytes", 0)
    return d


_KERNELS: "OrderedDict[tuple, object]" = OrderedDict()
_MAX_KERNELS = 8


_LAST_KEY: list = [None, None]      # (cycle object, its key): the chunk loop's one cycle


def _cycle_key(cycle) -> tuple:
    """A key that changes with anything of the cycle (name, step, every array's bytes).
    The digest is taken once per cycle object whose arrays are (immutable) jax arrays: the
    chunk loop asks for it every chunk."""
    if _LAST_KEY[0] is cycle:
        return _LAST_KEY[1]
    h = hashlib.sha1()
    leaves = jax.tree_util.tree_leaves(cycle)
    for leaf in leaves:
        a = np.asarray(leaf)
        h.update(str((a.dtype, a.shape)).encode())
        h.update(np.ascontiguousarray(a).tobytes())
    key = (cycle.name, cycle.dt, h.hexdigest())
    if all(isinstance(leaf, jax.Array) for leaf in leaves):   # numpy leaves could change
        _LAST_KEY[:] = [cycle, key]
    return key


class _Kernel(NamedTuple):
    """The chunk evaluation of one drive cycle as two stages, each a plain function and its
    ``filter_jit``: ``points(rest, teeth) -> point costs`` and ``solve(rest, point costs) ->
    result fields``."""

    points: Callable
    points_jit: Callable
    solve: Callable
    solve_jit: Callable


def _kernel(cycle) -> _Kernel:
    """The chunk evaluation for one drive cycle (:class:`_Kernel`): the point costs
    (:func:`~evtx_jax.codesign.problem.point_costs_batch`) and the gear DP with the results
    (:func:`~evtx_jax.codesign.problem.solve_point_costs`) compiled as two kernels.

    Two kernels, not one: compiled as one program, XLA:CPU ran the 2GT chunk ~1.4x slower
    (interleaved A/B in one process, docs/architecture.md), so the point costs are
    materialised between two calls. The cycle is a compile-time constant of both (everything
    else of the problem is traced): XLA then folds the design-independent parts of the
    backward model (road-load terms, the wheel-speed interpolation weights of the gearbox
    tables, the step -> point index of the DP) into constants, which made a 2GT chunk ~18 %
    faster than with the cycle traced (benchmarks/README.md). New vehicle, motor or gearbox
    values of the same structure reuse the kernels; a new cycle gets its own (a few are
    kept). The functions are the same objects for every chunk of a cycle, so the exported
    path's fallbacks (and their trace caches) are these ``filter_jit``s."""
    key = _cycle_key(cycle)
    fns = _KERNELS.get(key)
    if fns is None:
        def with_cycle(rest: Problem) -> Problem:
            return eqx.tree_at(lambda p: p.cycle, rest, cycle, is_leaf=lambda x: x is None)

        def points(rest: Problem, teeth: Int[Array, "c N1"]) -> dict:
            return point_costs_batch(with_cycle(rest), teeth)

        def solve(rest: Problem, pc: dict) -> dict:
            return result_fields(solve_point_costs(with_cycle(rest), pc))

        fns = _Kernel(points, eqx.filter_jit(points), solve, eqx.filter_jit(solve))
        _KERNELS[key] = fns
        while len(_KERNELS) > _MAX_KERNELS:
            _KERNELS.popitem(last=False)
    else:
        _KERNELS.move_to_end(key)
    return fns


def _evaluate_chunk(problem: Problem, teeth: Int[Array, "c N1"]) -> DesignResult:
    """``evaluate_batch(problem, teeth)`` through the cycle's two kernels: kept across
    processes by :mod:`evtx_jax.app.exported` when the compilation cache is on (one
    device), else (and for a problem that cannot be keyed) their in-process ``filter_jit``."""
    rest = eqx.tree_at(lambda p: p.cycle, problem, None)
    k = _kernel(problem.cycle)
    extra = _cycle_key(problem.cycle)
    pc = exported.cached_call("sweep_points", k.points, rest, teeth, extra=extra, memo=problem,
                              fallback=k.points_jit)
    out = exported.cached_call("sweep_solve", k.solve, rest, pc, extra=extra, memo=problem,
                               fallback=k.solve_jit)
    return DesignResult(**out)


def design_sharding() -> NamedSharding | None:
    """Sharding of a chunk over all devices along its design axis (None on one device)."""
    devices = jax.devices()
    if len(devices) == 1:
        return None
    return NamedSharding(Mesh(np.asarray(devices), ("design",)), PartitionSpec("design"))


def _pad_rows(block: np.ndarray, rows: int) -> np.ndarray:
    """Pad ``block`` to ``rows`` rows by repeating its last row (results of pads are dropped)."""
    m = block.shape[0]
    if m >= rows:
        return block
    return np.concatenate([block, np.repeat(block[-1:], rows - m, 0)], 0)


def _run_chunk(problem: Problem, block: np.ndarray, chunk_size: int) -> dict:
    """One chunk (``m <= chunk_size`` designs) through the compiled kernel, numpy results."""
    m = block.shape[0]
    sharding = design_sharding()
    rows = chunk_size
    if sharding is not None:
        n_dev = sharding.mesh.size
        rows = -(-chunk_size // n_dev) * n_dev
    x = _pad_rows(block, rows)
    x = jnp.asarray(x) if sharding is None else jax.device_put(x, sharding)
    res = _evaluate_chunk(problem, x)
    return {k: np.asarray(v)[:m] for k, v in result_fields(res).items()}


def iter_chunks(problem: Problem, teeth: np.ndarray, chunk_size: int = 256, load=None):
    """Yield ``(index, n_chunks, numpy result dict, from_checkpoint)`` chunk by chunk.

    ``load``: optional ``index -> numpy dict or None`` (a checkpoint store's ``load``); a
    chunk it returns is read, not evaluated.
    """
    teeth = np.asarray(teeth, dtype=np.int32)
    n = teeth.shape[0]
    if n == 0:
        raise ValueError("no design to evaluate: the constraints leave an empty design space")
    chunk_size = max(1, int(chunk_size))   # not cut to n: a shard's chunks are the single run's
    n_chunks = -(-n // chunk_size)
    for i in range(n_chunks):
        res = load(i) if load is not None else None
        if res is not None:
            yield i, n_chunks, res, True
            continue
        yield i, n_chunks, _run_chunk(problem, teeth[i * chunk_size:(i + 1) * chunk_size],
                                      chunk_size), False


def evaluate_designs(problem: Problem, teeth: np.ndarray, chunk_size: int = 256,
                     on_chunk=None, done: dict | None = None) -> DesignResult:
    """Evaluate a batch of designs in fixed-size chunks (the last one padded).

    Args:
        teeth: int array ``(n, N + 1)``.
        chunk_size: designs per compiled call; bounds memory to about
            ``chunk_size * n_steps * N * 100`` bytes.
        on_chunk: optional callback ``(index, n_chunks, DesignResult as numpy dict)``
            (progress, checkpoints).
        done: optional ``{chunk_index: numpy dict}`` of chunks already evaluated (resume).

    Returns a :class:`DesignResult` of numpy arrays with leading axis ``n``.
    """
    parts = []
    chunk_size = max(1, min(int(chunk_size), len(teeth)))
    for i, n_chunks, res, cached in iter_chunks(problem, teeth, chunk_size,
                                                done.get if done else None):
        parts.append(res)
        if on_chunk is not None:
            on_chunk(i, n_chunks, None if cached else res)
    merged = {k: np.concatenate([p[k] for p in parts]) for k in parts[0]}
    return DesignResult(**merged)


def time_compile(problem: Problem, teeth: np.ndarray, chunk_size: int) -> tuple[float, float]:
    """Compile the chunk evaluation and time it apart from a warm run.

    Returns ``(compile_s, warm_chunk_s)``: the first call on a chunk of ``teeth`` (padded
    to ``chunk_size``) minus a second, warm call of the same chunk.
    """
    first = np.asarray(teeth[:chunk_size], np.int32)
    t0 = time.perf_counter()
    _run_chunk(problem, first, chunk_size)
    t_first = time.perf_counter() - t0
    t0 = time.perf_counter()
    _run_chunk(problem, first, chunk_size)
    t_warm = time.perf_counter() - t0
    return max(0.0, t_first - t_warm), t_warm


class Progress:
    def __init__(self, total_designs, chunk, enabled):
        self.total, self.chunk, self.enabled = total_designs, chunk, enabled
        self.t0 = time.perf_counter()
        self.done = 0

    def __call__(self, i, n, res):
        self.done = min(self.total, (i + 1) * self.chunk)
        if not self.enabled:
            return
        el = time.perf_counter() - self.t0
        rate = self.done / el if el > 0 else 0.0
        eta = (self.total - self.done) / rate if rate > 0 else float("nan")
        w = 30
        fill = int(w * (i + 1) / n)
        tag = " (checkpoint)" if res is None else ""
        print(f"\r  chunk {i + 1}/{n} [{'#' * fill}{'.' * (w - fill)}] {self.done}/{self.total} "
              f"designs, {rate:,.0f}/s, ETA {eta:,.0f} s{tag}   ", end="", file=sys.stderr,
              flush=True)
        if i + 1 == n:
            print(file=sys.stderr)

