"""The one kernel cache: compiled kernels in memory, on disk, and traced kernels kept across processes.

Three levels, one module, one switch (:func:`enable_compile_cache`, ``sweep.compile_cache``;
the command line and the Python API both call it, in the same user cache directory
:func:`default_cache_dir`, ``$EVTX_JAX_CACHE_DIR`` first):

* :func:`jitted`: one ``equinox.filter_jit`` wrapper per function, so that its trace cache
  lives as long as the function;
* :func:`chunk_kernel`: the chunk evaluation of one drive cycle (the cycle a compile-time
  constant), a few cycles kept;
* :func:`cached_call`: the traced kernels as :mod:`jax.export` artifacts in the user cache
  (described below), whose compilations JAX's persistent cache keeps.

Traced kernels kept across processes
------------------------------------

JAX's persistent compilation cache (:func:`evtx_jax.engine.kernels.enable_compile_cache`) keeps
the *compiled* executables, but a new process still traces and lowers each kernel before it
can look the executable up: about a second for the sweep's chunk kernel and another for the
best design's time series on the development CPU, paid by every run. This module keeps the
lowered kernel too. :func:`cached_call` flattens the arguments, splits the arrays (traced)
from the other leaves (static: Python floats and strings of the parameter modules, as under
``equinox.filter_jit``), and looks up a serialized :class:`jax.export.Exported` under a key
made of

* the kernel's name and an extra key from the caller (the drive cycle's digest when it is a
  compile-time constant of the kernel),
* the digest of every source file of the installed ``evtx_jax`` package and the versions of
  jax, jaxlib and equinox, the x64 flag, the backend and the device count,
* the argument tree (its structure prints the static fields of every module), the value of
  every non-array leaf, and the shape and dtype of every array.

Anything that changes the traced program changes the key, so a stale kernel is never
called: a miss traces, exports and writes a new file (atomically), a hit deserializes it and
calls it through ``jax.jit`` (whose compilation is then found in the persistent cache). An
unreadable file is traced again and rewritten. Off (the plain ``filter_jit`` path) when
the compilation cache is off (``sweep.compile_cache=false``), on several devices (the chunk
is sharded there) or without the ``flatbuffers`` package jax's serialization needs.

Kernels given to :func:`cached_call` return built-in containers (dicts, tuples) of arrays,
so that the exported output tree needs no custom node; :func:`simulate_design` rebuilds the
result modules.
"""

from __future__ import annotations

import hashlib
import os
import threading
from typing import Callable, NamedTuple
import tempfile
from collections import OrderedDict
from importlib import metadata
from pathlib import Path

import equinox as eqx
import jax
import numpy as np

from jaxtyping import Array, Int

from evtx_jax.codesign.problem import Problem, point_costs_batch, result_fields, solve_point_costs

__all__ = ["set_export_dir", "export_dir", "cached_call", "simulate_design", "source_digest",
           "kernel_key", "jitted", "chunk_kernel", "cycle_key", "default_cache_dir",
           "enable_compile_cache", "design_losses", "performance_kernel"]

_DIR: list = [None]                 # the directory of the exported kernels (None: off)
_LOADED: "OrderedDict[str, object]" = OrderedDict()   # key -> jitted call (most recent last)
_MAX_LOADED = 24                    # a multirun in one process keeps the newest ones
_MEMO: dict = {}                    # name -> (memo object, last argument's signature, extra, key)
_SOURCE: list = [None]
_PRUNED: list = [None]
_STATIC_TYPES = (bool, int, float, complex, str, type(None))
_LOCK = threading.Lock()            # guards _LOADED and _KEY_LOCKS
_KEY_LOCKS: dict = {}               # key -> the lock its first load and call hold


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
    (:func:`cached_call`), so a repeated command does not trace them again either.
    Returns the directory, or ``None`` when switched off (both caches)."""
    if not enabled:
        set_export_dir(None)
        return None
    d = Path(cache_dir).expanduser() if cache_dir else default_cache_dir()
    d.mkdir(parents=True, exist_ok=True)
    set_export_dir(d / "exported")
    jax.config.update("jax_compilation_cache_dir", str(d))
    jax.config.update("jax_persistent_cache_min_compile_time_secs", 0.0)
    jax.config.update("jax_persistent_cache_min_entry_size_bytes", 0)
    return d


_KERNELS: "OrderedDict[tuple, object]" = OrderedDict()
_MAX_KERNELS = 8


_LAST_KEY: list = [None, None]      # (cycle object, its key): the chunk loop's one cycle


def cycle_key(cycle) -> tuple:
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


def chunk_kernel(cycle) -> _Kernel:
    """The chunk evaluation for one drive cycle (:class:`_Kernel`): the point costs
    (:func:`~evtx_jax.codesign.problem.point_costs_batch`) and the gear DP with the results
    (:func:`~evtx_jax.codesign.problem.solve_point_costs`) compiled as two kernels.

    Two kernels, not one: compiled as one program, XLA:CPU ran the 2GT chunk ~1.4x slower
    (interleaved A/B in one process, docs/performance.md), so the point costs are
    materialised between two calls. The cycle is a compile-time constant of both (everything
    else of the problem is traced): XLA then folds the design-independent parts of the
    backward model (road-load terms, the wheel-speed interpolation weights of the gearbox
    tables, the step -> point index of the DP) into constants, which made a 2GT chunk ~18 %
    faster than with the cycle traced (benchmarks/README.md). New vehicle, motor or gearbox
    values of the same structure reuse the kernels; a new cycle gets its own (a few are
    kept). The functions are the same objects for every chunk of a cycle, so the exported
    path's fallbacks (and their trace caches) are these ``filter_jit``s."""
    key = cycle_key(cycle)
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


def jitted(fn):
    """``eqx.filter_jit(fn)``, one wrapper per function, so that its trace cache lives as
    long as the function (also the fallback of :func:`cached_call`)."""
    if fn not in _JITTED:
        _JITTED[fn] = eqx.filter_jit(fn)
    return _JITTED[fn]


_JITTED: dict = {}


def set_export_dir(directory: str | Path | None) -> Path | None:
    """Keep exported kernels in ``directory`` (``None``: off). Set by
    :func:`evtx_jax.engine.kernels.enable_compile_cache` to ``<cache dir>/exported``."""
    if directory is None:
        _DIR[0] = None
        return None
    d = Path(directory).expanduser()
    d.mkdir(parents=True, exist_ok=True)
    _DIR[0] = d
    return d


def export_dir() -> Path | None:
    return _DIR[0]


def _serialization_available() -> bool:
    try:
        import flatbuffers  # noqa: F401  (jax.export's serialization format)
    except ImportError:
        return False
    return True


def source_digest() -> str:
    """SHA-256 of every ``.py`` file of the package (path and bytes) and of the versions
    that shape a traced program (computed once per process)."""
    if _SOURCE[0] is None:
        root = Path(__file__).resolve().parents[1]          # the evtx_jax package
        h = hashlib.sha256()
        for p in sorted(root.rglob("*.py")):
            h.update(str(p.relative_to(root)).encode())
            h.update(p.read_bytes())
        for dist in ("jax", "jaxlib", "equinox"):
            try:
                h.update(f"{dist}={metadata.version(dist)}".encode())
            except metadata.PackageNotFoundError:
                h.update(f"{dist}=?".encode())
        _SOURCE[0] = h.hexdigest()
    return _SOURCE[0]


def kernel_key(name: str, args: tuple, extra=()) -> tuple[str, list, list, object] | None:
    """``(key, is_array flags, static leaves, treedef)`` of a call, or ``None`` when a
    non-array leaf is not a plain value, or a static field prints an object's address (a
    function, say): neither could be keyed the same way in another process."""
    leaves, treedef = jax.tree_util.tree_flatten(args)
    is_arr = [eqx.is_array(x) for x in leaves]
    static = [None if a else x for x, a in zip(leaves, is_arr)]
    if any(not a and not isinstance(x, _STATIC_TYPES) for x, a in zip(leaves, is_arr)):
        return None
    tree = str(treedef)
    if " at 0x" in tree:
        return None
    avals = [_aval(x) if a else None for x, a in zip(leaves, is_arr)]
    h = hashlib.sha256()
    h.update(repr((name, source_digest(), bool(jax.config.jax_enable_x64),
                   jax.default_backend(), jax.device_count(), tree,
                   [repr(s) for s in static], avals, extra)).encode())
    return h.hexdigest(), is_arr, static, treedef


def _aval(x) -> tuple:
    """(shape, canonical dtype, weak type) of an array leaf, as a jit would trace it."""
    return (tuple(np.shape(x)), str(jax.dtypes.canonicalize_dtype(x.dtype)),
            bool(getattr(x, "weak_type", False)))


def _last_signature(x) -> tuple:
    """The tree of ``x`` with the aval of each array leaf and the value of each other leaf:
    what the memo of :func:`cached_call` compares (cheap for a handful of leaves)."""
    leaves, treedef = jax.tree_util.tree_flatten(x)
    return treedef, tuple(_aval(v) if eqx.is_array(v) else (type(v), v) for v in leaves)


def _flat_function(fn, is_arr, static, treedef):
    def flat(*arrays):
        it = iter(arrays)
        leaves = [next(it) if a else s for a, s in zip(is_arr, static)]
        return fn(*jax.tree_util.tree_unflatten(treedef, leaves))
    return flat


def _write_atomic(path: Path, data: bytes | bytearray) -> None:
    fd, tmp = tempfile.mkstemp(dir=path.parent, prefix=path.name, suffix=".tmp")
    try:
        with os.fdopen(fd, "wb") as fh:
            fh.write(data)
        os.replace(tmp, path)
    except BaseException:
        Path(tmp).unlink(missing_ok=True)
        raise


def _load_or_export(name, fn, key, is_arr, static, treedef, arrays):
    from jax import export

    tag = source_digest()[:12]
    path = _DIR[0] / f"{name}-{tag}-{key[:32]}.jaxexport"
    exp = None
    if path.is_file():
        try:
            exp = export.deserialize(bytearray(path.read_bytes()))
        except Exception:               # truncated or from another jax: trace again
            exp = None
    if exp is None:
        specs = [jax.ShapeDtypeStruct(shape, dtype, weak_type=weak)
                 for shape, dtype, weak in map(_aval, arrays)]      # as the key saw them
        exp = export.export(jax.jit(_flat_function(fn, is_arr, static, treedef)))(*specs)
        try:
            _write_atomic(path, exp.serialize())
            _prune(_DIR[0], tag)
        except OSError:
            pass                        # a read-only cache: this process keeps it in memory
    return jax.jit(exp.call)


def _prune(directory: Path, tag: str) -> None:
    """Remove the kernels exported by other versions of the package (another source
    digest: their keys can never match again), once per process."""
    if _PRUNED[0] == (directory, tag):
        return
    _PRUNED[0] = (directory, tag)
    for f in directory.glob("*.jaxexport"):
        parts = f.stem.rsplit("-", 2)
        if len(parts) == 3 and parts[1] != tag:
            f.unlink(missing_ok=True)


def cached_call(name: str, fn, *args, extra=(), memo=None, fallback=None):
    """``fn(*args)`` through an exported kernel kept across processes (module docstring).

    ``fn`` must be traceable with the arrays of ``args`` as its only traced inputs and
    return built-in containers of arrays. Falls back to ``fallback(*args)`` (default:
    :func:`evtx_jax.gearbox.maps.jitted`, one ``eqx.filter_jit(fn)`` per function) when
    the export cache is off, on several devices, or when the call cannot be keyed.

    ``memo``: an immutable object (an ``equinox.Module``) that every argument but the last
    is derived from, with ``extra``: repeated calls with the same object, the same tree of
    the last argument and the same shapes and dtypes of its arrays reuse the key (a chunk
    loop calls once per chunk; the key itself takes ~1 ms)."""
    plain = fallback if fallback is not None else jitted(fn)
    if _DIR[0] is None or jax.device_count() > 1 or not _serialization_available():
        return plain(*args)
    k = None
    if memo is not None:
        last = _last_signature(args[-1])
        hit = _MEMO.get(name)
        if hit is not None and hit[0] is memo and hit[1] == last and hit[2] == extra:
            k = hit[3]
    if k is None:
        k = kernel_key(name, args, extra)
        if k is None:
            return plain(*args)
        if memo is not None:
            _MEMO[name] = (memo, last, extra, k)
    key, is_arr, static, treedef = k
    leaves = jax.tree_util.tree_leaves(args)
    arrays = [x for x, a in zip(leaves, is_arr) if a]
    with _LOCK:
        call = _LOADED.get(key)
        if call is not None:
            _LOADED.move_to_end(key)
            first = None
        else:
            first = _KEY_LOCKS.setdefault(key, threading.Lock())
    if first is None:
        return call(*arrays)
    # the first call of a kernel in this process (its load or export, and its compilation at
    # the call) holds the kernel's own lock: a second thread asking for it (the background
    # warm-up of :class:`evtx_jax.studies.common.WarmUp` and the run itself) waits for
    # that one instead of tracing and compiling it again
    with first:
        with _LOCK:
            call = _LOADED.get(key)
        if call is not None:
            return call(*arrays)
        call = _load_or_export(name, fn, key, is_arr, static, treedef, arrays)
        out = call(*arrays)
        with _LOCK:
            _LOADED[key] = call
            while len(_LOADED) > _MAX_LOADED:
                _LOADED.popitem(last=False)
            _KEY_LOCKS.pop(key, None)
        return out


# ------------------------------------------------------------------ the best design
def _simulate_fields(problem, teeth):
    from evtx_jax.codesign.problem import simulate_design as simulate, result_fields

    res, ts = simulate(problem, teeth)
    series = {f: getattr(ts, f) for f in ts.__dataclass_fields__ if f != "op"}
    op = {f: getattr(ts.op, f) for f in ts.op.__dataclass_fields__}
    return {"result": result_fields(res), "series": series, "op": op}


def simulate_design(problem, teeth):
    """:func:`evtx_jax.codesign.problem.simulate_design` through the export cache: the same
    ``(DesignResult, TimeSeries)``, without tracing it again in every process."""
    from evtx_jax.codesign.problem import DesignResult, TimeSeries
    from evtx_jax.powertrain.backward import OperatingPoints

    out = cached_call("simulate_design", _simulate_fields, problem, teeth)
    return (DesignResult(**out["result"]),
            TimeSeries(**out["series"], op=OperatingPoints(**out["op"])))


def _design_detail(problem, teeth):
    from evtx_jax.codesign.detail import design_detail

    return design_detail(problem, teeth)


def design_losses(problem, teeth) -> dict:
    """:func:`evtx_jax.codesign.detail.design_detail` of one design through the export cache,
    its leaves as numpy arrays (the loss of every component per step and its energy)."""
    import jax.numpy as jnp

    out = cached_call("design_detail", _design_detail, problem, jnp.asarray(teeth, jnp.int32))
    return jax.tree_util.tree_map(np.asarray, out)


# ------------------------------------------------------------------ performance columns
def performance_kernel(fn, *args):
    """The ``kernel`` of :func:`evtx_jax.codesign.requirements.performance_columns`: its
    batch function ``fn`` through the export cache (traced once per package version and
    block shape, not in every process: ~0.5 s a shape on the development VM)."""
    return cached_call("performance_columns", fn, *args)
