"""What every study shares: the settings and problem of a config, the run directory, the
design list, the phase timer (no study imports another; they all import this)."""

from __future__ import annotations

import importlib
import os
import threading
import time
from pathlib import Path

import numpy as np

from evtx_jax.codesign.prefilter import prefilter_lossless
from evtx_jax.codesign.problem import Problem
from evtx_jax.config import (ConfigError, Settings, build_design_space, build_problem,
                             load_settings, set_precision)
from evtx_jax.engine.kernels import enable_compile_cache, performance_kernel

__all__ = ["prepare_out_dir", "problem_and_settings", "design_list", "Phases", "preload_plots",
           "requirement_prefilter", "design_performance", "no_design_meets", "WarmUp"]


def prepare_out_dir(out_dir: str | Path) -> Path:
    """Create the run directory; one that cannot be written stops with a ConfigError."""
    out = Path(out_dir)
    try:
        out.mkdir(parents=True, exist_ok=True)
        probe = out / f".write_test.{os.getpid()}"
        probe.write_bytes(b"")
        probe.unlink()
    except OSError as e:
        why = ("is an existing file, not a directory" if out.exists() and not out.is_dir()
               else f"cannot be written ({e.strerror or e.__class__.__name__})")
        raise ConfigError("hydra.run.dir", out, why) from None
    return out


def problem_and_settings(cfg) -> tuple[Problem, Settings]:
    """The problem and settings of a config, JAX switched to the asked precision and the
    kernel cache (:func:`evtx_jax.engine.kernels.enable_compile_cache`) set up first."""
    settings = load_settings(cfg)
    run = settings.run
    set_precision(run.precision)
    enable_compile_cache(run.compile_cache, run.compile_cache_dir)
    problem, settings = build_problem(settings)
    return problem, settings


def design_list(problems: list[Problem], settings: Settings, phase=None):
    """The design list of a study (identical in every shard) and its counts: the candidates
    of the design space that pass the static constraints (top speed and gradeability at the
    extremes of the cycles: the highest top speed and peak acceleration) and the lossless
    prefilter on every cycle, cut to ``sweep.max_designs``. ``phase`` (a :class:`Phases`)
    times the problem building and the prefilter.

    Returns ``(space, designs (n, N+1) int32, counts)``."""
    phase = phase or (lambda name: None)
    p0 = problems[0]
    v_max = max(p.cycle.v_max for p in problems)
    a_max = max(p.cycle.a_max for p in problems)
    space = build_design_space(p0, settings, v_max=v_max, a_max=a_max)
    cands = space.candidates
    mask = space.static_mask()
    n_static = int(mask.sum())
    designs = cands[mask]
    phase("problem")
    if designs.shape[0] and settings.run.prefilter:
        ok = np.ones(designs.shape[0], bool)
        for p in problems:
            ok &= prefilter_lossless(p, designs)
        designs = designs[ok]
    # the performance requirements are the car's (the same bound on every cycle of a mission)
    n_req = requirement_prefilter(p0, settings, designs)
    if n_req is not None and settings.run.prefilter:
        designs = designs[n_req]
    phase("prefilter")
    n_pre = int(designs.shape[0])
    if settings.run.max_designs:
        designs = designs[: int(settings.run.max_designs)]
    if designs.shape[0] == 0:
        names = [p.cycle.name for p in problems]
        if settings.mission is not None:
            raise ConfigError(
                "mission.cycles", names,
                f"the constraints leave no design for mission {settings.mission.name!r}: "
                f"{cands.shape[0]} candidates, {n_static} pass top speed "
                f"{v_max * 3.6:.1f} km/h and gradeability (constraints.gradeability="
                f"{space.grade_rule!r}), {n_pre} can follow every cycle")
        raise ConfigError(
            "constraints.max_inclination_deg", settings.constraints.max_inclination_deg,
            f"the constraints leave no design: {cands.shape[0]} candidates, {n_static} pass "
            f"top speed and gradeability (constraints.gradeability={space.grade_rule}), "
            f"{n_pre} can follow cycle {p0.cycle.name!r}; widen transmission.ratio_min.."
            f"ratio_max or relax the constraints")
    counts = {"n_candidates": int(cands.shape[0]), "n_static_feasible": n_static,
              "n_prefiltered": n_pre, "n_evaluated": int(designs.shape[0])}
    return space, np.ascontiguousarray(designs, dtype=np.int32), counts


def requirement_prefilter(problem: Problem, settings: Settings, designs: np.ndarray):
    """The mask of the designs whose optimistic performance bound meets the performance
    requirements (``None`` when none is on); a requirement that no design meets even with a
    lossless, massless gearbox stops here, naming its field."""
    from evtx_jax.codesign.requirements import prefilter_requirements, unmet_requirement
    from evtx_jax.config import build_performance, build_requirements

    req = build_requirements(settings)
    if not req.active() or designs.shape[0] == 0:
        return None
    ok, cols = prefilter_requirements(problem, build_performance(settings, problem), req, designs,
                                      kernel=performance_kernel)
    bad = unmet_requirement(cols, req)
    if bad is not None:
        field, limit, best = bad
        reach = "never reaches it" if best is None else f"reaches at best {best:.4g}"
        raise ConfigError(f"constraints.{field}", limit,
                          f"no design meets it: of {designs.shape[0]} designs that pass the "
                          f"other constraints, the best {reach} even with a lossless, massless "
                          f"gearbox; relax it or widen transmission.ratio_min..ratio_max")
    if not ok.any():                    # each limit is met by some design, never all at once
        act = req.active()
        field = next(iter(act))
        raise ConfigError(f"constraints.{field}", act[field],
                          "no design meets the performance requirements together ("
                          + ", ".join(f"{k}={v:g}" for k, v in act.items()) + ") even with a "
                          "lossless, massless gearbox, though each alone is met by some design "
                          "(a single ratio cannot give both): relax one, or add a gear")
    return ok


def no_design_meets(req, n_feasible: int, what: str = "follow the cycle") -> ConfigError:
    """The error of a run whose ``n_feasible`` designs that can ``what`` all miss the
    performance requirements ``req`` (with their gearbox's mass and losses), naming the
    first active one."""
    act = req.active()
    field = next(iter(act))
    return ConfigError(f"constraints.{field}", act[field],
                       f"no design meets the performance requirements "
                       f"({', '.join(f'{k}={v:g}' for k, v in act.items())}): "
                       f"{n_feasible} designs {what}, none meets them all "
                       f"with the gearbox's mass and performance.drivetrain_efficiency")


def design_performance(problem: Problem, settings: Settings, teeth, res) -> dict:
    """The ``performance`` block of one design (its gearbox mass ``res.mass``)."""
    from evtx_jax.codesign.requirements import performance_columns
    from evtx_jax.config import build_performance
    from evtx_jax.report.outputs import performance_block

    cols = performance_columns(problem, build_performance(settings, problem),
                               np.asarray(teeth)[None], np.asarray([float(res.mass)]), block=1,
                               kernel=performance_kernel)
    return performance_block(cols)


def preload_plots() -> None:
    """Import the figure module (matplotlib: ~0.5 s) in a background thread while the sweep
    runs, so that the figures at its end do not wait for it (the import lock makes a later
    ``import`` wait for this one instead of starting again)."""
    def load():
        try:
            importlib.import_module("evtx_jax.report.figures")
        except Exception:       # the figures' own import reports it
            pass
    threading.Thread(target=load, name="evtx-preload-plots", daemon=True).start()


class WarmUp:
    """The kernels that the end of a run calls (the best design's time series and
    performance block, with ``explorer`` the explorer's panels; with ``figures`` the motor
    map and the gearbox map of the figures), loaded or compiled in two background threads
    by calling them once on the design ``teeth`` (any design of the run: the kernels depend
    on the shapes, not on the values), while the main thread compiles or loads the chunk
    kernels and runs the chunks.

    On a cold cache each of these is a separate XLA compilation of seconds that would
    otherwise run one after the other at the end of the run; warm, a load from the user
    cache. The calls are the run's own (the same functions, shapes and kernel keys), and
    :func:`evtx_jax.engine.kernels.cached_call` lets a kernel's first load and compilation
    happen once, a second thread waiting for it; nothing of the results is kept. A failure
    here is ignored: the run's own call raises it where it belongs.

    :meth:`stop` ends it: no further kernel is started (each thread checks between kernels,
    and also stops if JAX's precision has changed since :meth:`start`), and with ``wait``
    the threads are joined (a kernel being compiled is finished first). The threads are not
    daemons: an interpreter that ends while one compiles waits for it, since a daemon thread
    inside XLA at the interpreter's teardown aborts the process."""

    def __init__(self):
        self.threads: list[threading.Thread] = []
        self._stop = threading.Event()

    def start(self, problem: Problem, settings: Settings, teeth, figures: bool,
              explorer: bool) -> "WarmUp":
        import jax
        import jax.numpy as jnp

        from evtx_jax.engine.kernels import cached_call, simulate_design

        t = np.asarray(teeth)
        x64 = bool(jax.config.jax_enable_x64)

        def go() -> bool:
            return not self._stop.is_set() and bool(jax.config.jax_enable_x64) == x64

        def design():
            if go():
                res, _ = simulate_design(problem, jnp.asarray(t, jnp.int32))
                if go():
                    design_performance(problem, settings, t, res)
            if explorer and go():
                from evtx_jax.explore.detail import compute_detail

                compute_detail(problem, [("warm-up", t)])

        def maps():
            from evtx_jax.gearbox.maps import efficiency_map, supports
            from evtx_jax.report.figures import _motor_grid

            if supports(problem.gearbox) and go():
                efficiency_map(problem, t, 0, call=cached_call)
            if go():
                _motor_grid(problem.motor)

        def quiet(fn):
            def run():
                try:
                    fn()
                except Exception:       # noqa: BLE001: the run's own call reports it
                    pass
            return run

        for f in ([design, maps] if figures else [design]):
            th = threading.Thread(target=quiet(f), name=f"evtx-warm-{f.__name__}")
            th.start()
            self.threads.append(th)
        return self

    def join(self) -> None:
        """Wait until every kernel is loaded (or has failed)."""
        for th in self.threads:
            th.join()

    def stop(self, wait: bool = True) -> None:
        """Start no further kernel; with ``wait``, join the threads."""
        self._stop.set()
        if wait:
            self.join()


class Phases:
    """Wall time of the consecutive phases of a run [s] (``timing_s.phases``)."""

    def __init__(self, t0: float):
        self.t, self.times = t0, {}

    def __call__(self, name: str) -> None:
        now = time.perf_counter()
        self.times[name] = self.times.get(name, 0.0) + now - self.t
        self.t = now
