"""The one chunk loop: fixed-size chunks of designs through one compiled kernel.

:func:`run_chunks` is the loop every study uses (the sweep, its shards, a mission's cycles,
the optimizer's exact evaluations): it pads the last chunk (one compilation for the whole
run), takes a chunk from its checkpoint when one is valid (``load``), otherwise evaluates
it, writes its checkpoint (``store``) and yields it. :func:`evaluate_designs` collects the
loop's chunks into one result (in memory); :func:`evaluate_with_checkpoints` is that with a
:class:`~evtx_jax.engine.checkpoints.CheckpointStore` and the compile timed apart (a
mission's cycles); :func:`design_energies` is the optimizer's evaluator. The sweep streams
the loop's chunks to disk instead (:mod:`evtx_jax.studies.sweep`). :func:`time_compile`
separates the compile time from the run time.

Several devices: when JAX sees more than one device (GPUs, or CPU devices forced with
``XLA_FLAGS=--xla_force_host_platform_device_count=N``) every chunk is laid out over a 1-D
:class:`jax.sharding.Mesh` of all devices along the design axis (``NamedSharding(mesh,
P("design"))``, the chunk padded to a multiple of the device count); the problem pytree is
replicated and ``jit`` partitions the batched evaluation, so each device evaluates its slice of
the chunk. Each design's computation is independent of the others, so the result is the one
device's.
"""

from __future__ import annotations

import os
import sys
import time

import equinox as eqx
import jax
import jax.numpy as jnp
import numpy as np
from jax.sharding import Mesh, NamedSharding, PartitionSpec
from jaxtyping import Array, Int

from evtx_jax.engine import kernels
from evtx_jax.engine.background import BackgroundWriter
from evtx_jax.engine.progress import Progress
from evtx_jax.codesign.problem import DesignResult, Problem, result_fields

__all__ = ["run_chunks", "evaluate_designs", "evaluate_with_checkpoints", "design_energies",
           "iter_chunks", "design_sharding", "time_compile", "cpu_seconds", "Progress"]


def _evaluate_chunk(problem: Problem, teeth: Int[Array | np.ndarray, "c N1"]) -> DesignResult:
    """``evaluate_batch(problem, teeth)`` through the cycle's two kernels: kept across
    processes by :func:`evtx_jax.engine.kernels.cached_call` when the compilation cache is on (one
    device), else (and for a problem that cannot be keyed) their in-process ``filter_jit``."""
    rest = _without_cycle(problem)
    k = kernels.chunk_kernel(problem.cycle)
    extra = kernels.cycle_key(problem.cycle)
    pc = kernels.cached_call("sweep_points", k.points, rest, teeth, extra=extra, memo=problem,
                              fallback=k.points_jit)
    out = kernels.cached_call("sweep_solve", k.solve, rest, pc, extra=extra, memo=problem,
                               fallback=k.solve_jit)
    return DesignResult(**out)


_REST: list = [None]                # (problem, problem without its cycle) of the last chunk


def _without_cycle(problem: Problem) -> Problem:
    """``problem`` with its cycle ``None`` (the kernels' traced part; the cycle is their
    constant), kept for the last problem: ``eqx.tree_at`` rebuilds the whole tree (~0.7 ms,
    once per chunk of a sweep before)."""
    hit = _REST[0]                  # one tuple, read once: safe beside other threads
    if hit is None or hit[0] is not problem:
        hit = (problem, eqx.tree_at(lambda p: p.cycle, problem, None))
        _REST[0] = hit
    return hit[1]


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


def _dispatch_chunk(problem: Problem, block: np.ndarray, chunk_size: int):
    """Start one chunk (``m <= chunk_size`` designs) on the compiled kernel without waiting
    for it (JAX's asynchronous dispatch): ``(device results, m)`` for :func:`_collect`."""
    m = block.shape[0]
    sharding = design_sharding()
    rows = chunk_size
    if sharding is not None:
        n_dev = sharding.mesh.size
        rows = -(-chunk_size // n_dev) * n_dev
    x = _pad_rows(block, rows)
    # one device: the numpy block goes to the compiled call as it is (jnp.asarray stages it
    # through an eager op, which waited ~0.8 ms behind the running chunks on the host)
    x = np.ascontiguousarray(x, jax.dtypes.canonicalize_dtype(x.dtype)) if sharding is None \
        else jax.device_put(x, sharding)
    return _evaluate_chunk(problem, x), m


def _collect(dispatched) -> dict:
    """Wait for a dispatched chunk: its numpy results, the pads dropped."""
    res, m = dispatched
    return {k: np.asarray(v)[:m] for k, v in result_fields(res).items()}


def _run_chunk(problem: Problem, block: np.ndarray, chunk_size: int) -> dict:
    """One chunk (``m <= chunk_size`` designs) through the compiled kernel, numpy results."""
    return _collect(_dispatch_chunk(problem, block, chunk_size))


def run_chunks(problem: Problem, teeth: np.ndarray, chunk_size: int, load=None, store=None):
    """The chunk loop: yield ``(index, n_chunks, numpy result dict, from_checkpoint)``.

    Chunk ``i`` holds the designs ``teeth[i*chunk_size:(i+1)*chunk_size]`` and is evaluated
    padded to ``chunk_size`` rows (one compiled shape). ``load``: optional ``index -> numpy
    dict or None`` (a checkpoint store's ``load``, or a resume dictionary's ``get``): a chunk
    it returns is read, not evaluated. ``store``: a checkpoint store whose ``save(i, res)``
    receives every chunk evaluated here.

    Pipelined: chunk ``i + 1`` is dispatched to the device before the host waits for chunk
    ``i``'s results, so the device is never idle while the host reads, checkpoints and
    writes; the checkpoints are saved in order on one background thread
    (:class:`~evtx_jax.engine.background.BackgroundWriter`; every one is on disk when the
    loop ends, a failed save is raised here). The chunks are yielded in order, with the
    same values as one at a time (each chunk is the same computation on the same inputs).
    """
    teeth = np.asarray(teeth, dtype=np.int32)
    n = teeth.shape[0]
    if n == 0:
        raise ValueError("no design to evaluate: the constraints leave an empty design space")
    chunk_size = max(1, int(chunk_size))   # not cut to n: a shard's chunks are the single run's
    n_chunks = -(-n // chunk_size)
    saver = BackgroundWriter() if store is not None else None
    pending = None                         # (index, dispatched chunk) in flight

    def finish(item):
        j, dispatched = item
        res = _collect(dispatched)
        if saver is not None:
            saver.submit(store.save, j, res)
        return j, n_chunks, res, False

    try:
        for i in range(n_chunks):
            res = load(i) if load is not None else None
            if res is not None:
                if pending is not None:
                    yield finish(pending)
                    pending = None
                yield i, n_chunks, res, True
                continue
            nxt = (i, _dispatch_chunk(problem, teeth[i * chunk_size:(i + 1) * chunk_size],
                                      chunk_size))
            if pending is not None:
                yield finish(pending)
            pending = nxt
        if pending is not None:
            item, pending = pending, None
            yield finish(item)
    finally:
        if saver is not None:
            saver.close()          # every checkpoint written (also on an interruption)


#: the loop's former name
iter_chunks = run_chunks


def evaluate_designs(problem: Problem, teeth: np.ndarray, chunk_size: int = 128,
                     on_chunk=None, done: dict | None = None, store=None,
                     whole_chunks: bool = False) -> DesignResult:
    """Evaluate a batch of designs in fixed-size chunks (the last one padded), in memory.

    Args:
        teeth: int array ``(n, N + 1)``.
        chunk_size: designs per compiled call; bounds memory to about
            ``chunk_size * n_steps * N * 100`` bytes. Cut to ``n`` unless ``whole_chunks``
            (then every call has the shape of ``chunk_size``: the optimizer's repeated small
            evaluations compile once).
        on_chunk: optional callback ``(index, n_chunks, numpy dict or None if it came from
            ``done``)`` (progress).
        done: optional ``{chunk_index: numpy dict}`` of chunks already evaluated (resume).
        store: optional checkpoint store that saves every chunk evaluated.

    Returns a :class:`DesignResult` of numpy arrays with leading axis ``n``.
    """
    parts = []
    chunk_size = max(1, int(chunk_size))
    if not whole_chunks:
        chunk_size = min(chunk_size, len(teeth))
    for i, n_chunks, res, cached in run_chunks(problem, teeth, chunk_size,
                                               done.get if done else None, store):
        parts.append(res)
        if on_chunk is not None:
            on_chunk(i, n_chunks, None if cached else res)
    merged = {k: np.concatenate([p[k] for p in parts]) for k in parts[0]}
    return DesignResult(**merged)


def design_energies(problem: Problem, teeth: np.ndarray, chunk_size: int = 64,
                    whole_chunks: bool = False) -> np.ndarray:
    """E_ac [J] of every design ``(n,)`` through the chunk loop (``+inf``: infeasible): the
    exact evaluator the optimizer is given (:mod:`evtx_jax.codesign.optimize`)."""
    res = evaluate_designs(problem, teeth, chunk_size=chunk_size, whole_chunks=whole_chunks)
    return np.asarray(res.energy, float)


def evaluate_with_checkpoints(problem: Problem, designs: np.ndarray, chunk: int, store=None,
                              resume: bool = True, progress: bool = True, describe=None):
    """Chunked evaluation of ``designs`` on ``problem`` held in memory, with one checkpoint
    per chunk in ``store`` (resume: its valid chunks are read), the compile timed apart.
    ``describe(n_chunks_done)`` gives the line printed before the evaluation. Returns
    ``(result fields as a numpy dict, t_compile, t_eval)``; a mission calls it once per
    cycle (a single-cycle sweep streams :func:`run_chunks` to disk instead)."""
    done = store.load_all() if store is not None and resume else {}
    if describe is not None:
        print(describe(len(done)), file=sys.stderr)
    # compile once, timed apart from the evaluation
    t_compile, _ = time_compile(problem, designs, chunk)
    prog = Progress(designs.shape[0], chunk, progress)
    t0 = time.perf_counter()
    res = evaluate_designs(problem, designs, chunk_size=chunk, on_chunk=prog, done=done,
                           store=store if store is not None and store.writable else None)
    t_eval = time.perf_counter() - t0
    return {k: np.asarray(v) for k, v in result_fields(res).items()}, t_compile, t_eval


def cpu_seconds() -> float:
    """CPU time of this process so far, user + system, every thread [s] (``os.times``);
    divided by a wall time it is the number of cores kept busy."""
    t = os.times()
    return t.user + t.system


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
