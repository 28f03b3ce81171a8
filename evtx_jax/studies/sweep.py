"""The exhaustive sweep of one drive cycle (``python -m evtx_jax.sweep``; the mission runs
of several cycles are :mod:`evtx_jax.studies.mission`).

:func:`run_sweep` enumerates the design space, applies the static constraints and the
lossless prefilter, evaluates every remaining design through the chunk loop
(:func:`evtx_jax.engine.chunks.run_chunks`, with checkpoints and resume), and writes the
output contract into ``out_dir``:

* ``summary.json``: vehicle, cycle, transmission, gearbox_model, n_candidates,
  n_feasible, best {teeth, ratios, energy_kwh, battery_energy_kwh, battery_wh_per_km,
  distance_km, gearbox_mass_kg, n_shifts}, timing_s {total, compile, evaluate,
  cpu_use_evaluate (the process's CPU time / wall time while the chunks ran: 2.0 = two
  cores busy), phases
  {problem, prefilter, compile, evaluate, best_design, outputs, figures, explorer}}, device;
  ``screening`` when the run screened (``sweep.screening``, from 25,000 designs, not a
  shard; :mod:`evtx_jax.engine.screening`): the evaluations, the sample, the measured error,
  the bound used, the designs confirmed;
* ``designs.csv`` (or ``designs.parquet`` from ``sweep.parquet_min_designs`` designs): one
  row per feasible design, written chunk by chunk (a screened run: once the confirmation has
  replaced the confirmed rows, with the column ``energy_exact``, 1 exact, 0 screened);
* figures (PNG).
"""

from __future__ import annotations

import json
import sys
import time
from pathlib import Path

import jax.numpy as jnp
import numpy as np

from evtx_jax.codesign.problem import DesignResult
from evtx_jax.codesign.requirements import performance_columns, requirement_mask
from evtx_jax.config import (ConfigError, build_performance, build_requirements, fingerprint,
                             input_digests)
from evtx_jax.engine.background import BackgroundWriter
from evtx_jax.engine.checkpoints import CheckpointStore
from evtx_jax.engine.chunks import Progress, cpu_seconds, run_chunks, time_compile
from evtx_jax.engine.kernels import performance_kernel, simulate_design
from evtx_jax.engine.screening import confirm_exactly
from evtx_jax.codesign import screening as screening_rules
from evtx_jax.engine.shards import SHARD_FILE, shard_rows, write_shard_file
from evtx_jax.report.outputs import (DesignsWriter, designs_filename, designs_format,
                                     device_description, json_safe, print_summary)
from evtx_jax.report.artifacts import PROOF_KEY, designs_proof
from evtx_jax.report.summary import finish_sweep, sweep_summary
from evtx_jax.report.ties import TieTracker
from evtx_jax.studies.common import (Phases, design_list, design_performance, no_design_meets,
                                     prepare_out_dir, preload_plots, problem_and_settings,
                                     WarmUp)

__all__ = ["run_sweep"]


#: chunks whose performance columns are computed in one call, always of PERF_GROUP x chunk
#: rows (padded: the values depend on the compiled shape, not on a design's place in it, so
#: shards, resumed runs and the single run agree bit for bit). One call per chunk of 128 cost
#: the 2GT main job ~2.3 s of host time beside the kernel (docs/performance.md).
PERF_GROUP = 8


def run_sweep(cfg, out_dir: str | Path) -> dict:
    """Exhaustive sweep of a composed config (:func:`_sweep`); the background warm-up of the
    run's end (:class:`~evtx_jax.studies.common.WarmUp`) is stopped and waited for on
    every way out but Ctrl-C (the command line then leaves at once, by ``os._exit``), so that
    no warm-up outlives its run in a process that goes on (another run, another precision)."""
    warm = WarmUp()
    interrupted = False
    try:
        return _sweep(cfg, out_dir, warm)
    except KeyboardInterrupt:
        interrupted = True
        raise
    finally:
        warm.stop(wait=not interrupted)


def _sweep(cfg, out_dir: str | Path, warm: "WarmUp") -> dict:
    """Exhaustive sweep of a composed config; writes the output contract to ``out_dir``.

    With ``sweep.shard=I/N`` only shard I's slice of the design list is evaluated (see
    :mod:`evtx_jax.engine.shards`); the shard writes its designs file, a summary of its own
    best, no figures, and ``shard.json`` for :func:`evtx_jax.studies.merge.merge_shards`.

    Results are streamed: each chunk goes to its checkpoint and to the designs file (CSV, or
    Parquet from ``sweep.parquet_min_designs`` designs), the best design is kept as the chunks
    come, so memory does not grow with the number of designs beyond the design list itself.
    """
    t_start = time.perf_counter()
    phase = Phases(t_start)
    problem, settings = problem_and_settings(cfg)
    run = settings.run
    if settings.mission is not None:
        raise ConfigError("mission", settings.mission.name, "a mission runs through "
                          "evtx_jax.studies.run_sweep (or evtx_jax.studies.mission.run_mission)")
    shard = run.shard
    out = prepare_out_dir(out_dir)
    (out / SHARD_FILE).unlink(missing_ok=True)     # a shard is complete once this is rewritten
    space, designs, counts = design_list([problem], settings, phase)
    n = designs.shape[0]
    chunk = max(1, min(run.chunk_size, n))
    inputs = input_digests(settings)
    # the configuration (what a merge checks): everything but the shard; the checkpoints'
    # fingerprint also covers the shard, so shards never read each other's chunks
    resolved = settings.resolved
    unsharded = {**resolved, "sweep": {k: v for k, v in resolved["sweep"].items()
                                       if k != "shard"}}
    cfg_fp = fingerprint(unsharded, designs, chunk, inputs)
    fmt = designs_format(run.designs_format, n, run.parquet_min_designs)
    r0, r1 = shard_rows(n, chunk, shard)
    mine = designs[r0:r1]
    resume, write_ck = run.resume, run.checkpoint
    store = None
    if write_ck or resume:
        store = CheckpointStore.open(out, fingerprint(settings, designs, chunk, inputs), mine,
                                     chunk, resume=resume, write=write_ck,
                                     fields=tuple(DesignResult.__dataclass_fields__))
    load = store.load if store is not None and resume else None
    n_found = sum(store.path(i).is_file() for i in range(store.n_chunks)) if load else 0
    where = "" if shard is None else (f", shard {shard[0]}/{shard[1]}: designs {r0}..{r1 - 1}"
                                      if r1 > r0 else f", shard {shard[0]}/{shard[1]}: no design")
    print(f"evtx-jax sweep: {settings.transmission.name} on {problem.cycle.name} "
          f"({problem.cycle.n_steps} steps), gearbox {settings.gearbox_model}, "
          f"{n} designs to evaluate{where} ({n_found} chunks from checkpoints)",
          file=sys.stderr)

    designs_file = out / designs_filename(fmt)
    writer = DesignsWriter(designs_file, fmt, run.parquet_row_group)
    best_e, best_row, best_file_row, n_feasible = np.inf, -1, -1, 0
    ties = TieTracker()                        # designs at exactly the lowest energy
    n_cycle_feasible = 0
    perf_settings, req = build_performance(settings, problem), build_requirements(settings)
    t_compile = t_eval = t_write = 0.0
    cpu_use = None
    # screening (sweep.screening): every design through the cheaper evaluation, then the
    # candidates exactly (engine.screening); not worth it when the sample is every design
    # and in a shard (the confirmation threshold is the whole run's, which a shard cannot
    # know; its merge must equal the single run's file)
    screen, screening_report = None, None
    if run.screening:
        if shard is not None:
            why = "a shard evaluates every design exactly"
        elif not screening_rules.applies(mine.shape[0]):
            why = (f"{mine.shape[0]} designs, fewer than {screening_rules.MIN_DESIGNS:,} "
                   "(where it pays) or than the sample: every design evaluated exactly")
        else:
            screen = screening_rules.screening_problem(problem)
            why = None if screen is not None else ("no cheaper evaluation of this gearbox "
                                                   "model: every design evaluated exactly")
        if screen is not None:
            screening_report = {"applied": True}
        else:               # nothing in summary.json: the run is an exact one
            print(f"  screening not applied: {why}", file=sys.stderr)
    kernel_problem = problem if screen is None else screen

    def take(i, res, req_ok, background):
        """One chunk's results (its performance columns included) into the best, the ties
        and the designs file (written in the background)."""
        nonlocal n_cycle_feasible, n_feasible, best_e, best_row, best_file_row, n_written, \
            t_write
        e = res["energy"]
        feas = np.isfinite(e)
        n_cycle_feasible += int(feas.sum())
        feas &= req_ok                             # the performance requirements (if any)
        rows = mine[i * chunk:(i + 1) * chunk]
        n_feasible += int(feas.sum())
        if feas.any():
            j = int(np.argmin(np.where(feas, e, np.inf)))
            if e[j] < best_e:                      # first minimum, as argmin over all rows
                best_e, best_row = float(e[j]), r0 + i * chunk + j
                # its row in the designs file (only the feasible designs are written)
                best_file_row = n_written + int(np.count_nonzero(feas[:j]))
        ties.update(rows, e, feas)
        n_written += int(feas.sum())
        tw = time.perf_counter()
        background.submit(writer.write, problem, rows, res, feas)
        t_write += time.perf_counter() - tw

    n_written = 0                      # rows of the designs file (written in the background)
    early_best = None                  # screening: (row, simulation) of the optimum
    if mine.shape[0]:
        # the kernels of the run's end (best design, figures, explorer) in the background,
        # beside the chunk kernels' compilation (common.WarmUp)
        warm.start(problem, settings, mine[0], figures=shard is None and run.plots,
                   explorer=shard is None and run.explorer)
        # compile once, timed apart from the evaluation
        t_compile, _ = time_compile(kernel_problem, mine, chunk)
        if screen is not None:                     # the exact kernel of the confirmation
            t_compile += time_compile(problem, mine, chunk)[0]
        phase("compile")
        if shard is None and run.plots:
            preload_plots()     # while the chunks run (the GIL is free while XLA computes)
        progress = Progress(mine.shape[0], chunk, run.progress)
        t2 = time.perf_counter()
        cpu0 = cpu_seconds()
        saver = store if store is not None and write_ck else None
        held = []                      # screening: the chunks, until the exact confirmation
        # the performance columns of PERF_GROUP chunks at once (one call per group instead
        # of per chunk: the per-call cost on the host, measured in docs/performance.md)
        group, perf_block = [], PERF_GROUP * chunk

        def flush(background):
            rows = np.concatenate([mine[i * chunk:(i + 1) * chunk] for i, _ in group])
            perf_all = performance_columns(problem, perf_settings, rows,
                                           np.concatenate([r["mass"] for _, r in group]),
                                           block=perf_block, pad=True,
                                           kernel=performance_kernel)
            at = 0
            for i, res in group:
                m = res["energy"].shape[0]
                perf = {k: v[at:at + m] for k, v in perf_all.items()}
                at += m
                req_ok = requirement_mask(perf, req)
                if screen is None:
                    take(i, {**res, **perf}, req_ok, background)
                else:
                    held.append((i, res, perf, req_ok))
            group.clear()

        with BackgroundWriter() as background:     # the designs file off the critical path
            for i, n_chunks, res, cached in run_chunks(kernel_problem, mine, chunk, load,
                                                       saver):
                group.append((i, res))
                if len(group) == PERF_GROUP:
                    flush(background)
                progress(i, n_chunks, None if cached else res)
            if group:
                flush(background)
            if screen is not None:
                fields = tuple(DesignResult.__dataclass_fields__)
                screened = {k: np.concatenate([h[1][k] for h in held]) for k in fields}
                eligible = np.concatenate([h[3] for h in held])
                exact, is_exact, rep = confirm_exactly(problem, screen, mine, screened, chunk,
                                                       eligible)
                screening_report.update(rep)
                ok_all = np.isfinite(exact["energy"]) & eligible
                if shard is None and ok_all.any():
                    # the optimum is known now: its time series is dispatched (computed by
                    # XLA's threads) while the designs file is written below
                    j = int(np.argmin(np.where(ok_all, exact["energy"], np.inf)))
                    early_best = (r0 + j, simulate_design(problem,
                                                          jnp.asarray(mine[j], jnp.int32)))
                for i, _, perf, req_ok in held:
                    sl = slice(i * chunk, i * chunk + req_ok.shape[0])
                    take(i, {**{k: exact[k][sl] for k in fields}, "energy_exact": is_exact[sl],
                             **perf}, req_ok, background)
                del held
            tw = time.perf_counter()
        t_write += time.perf_counter() - tw     # the designs file's last chunks
        t_loop = time.perf_counter() - t2
        cpu_use = (cpu_seconds() - cpu0) / t_loop if t_loop > 0 else None
        t_eval = t_loop - t_write               # the designs file's writing: "outputs"
    else:
        phase("compile")
        writer.write(problem, designs[:0],
                     {k: np.zeros(0) for k in DesignResult.__dataclass_fields__},
                     np.zeros(0, bool))
    # evaluation (with the checkpoints) and the designs file written as the chunks come
    phase("evaluate")
    phase.times["evaluate"] = max(0.0, phase.times["evaluate"] - t_write)
    phase.times["outputs"] = t_write
    writer.close()
    proof = designs_proof(designs_file)     # row count and digest: summary.json, shard.json
    phase("outputs")
    if best_row < 0 and shard is None and n_cycle_feasible > 0:
        raise no_design_meets(req, n_cycle_feasible)
    if best_row < 0 and shard is None:
        raise ConfigError("cycle.name", settings.cycle_name,
                          f"no design can follow the cycle with this gearbox and motor "
                          f"({n} evaluated, all infeasible)")
    timing = {"total": None, "compile": t_compile, "evaluate": t_eval,
              "cpu_use_evaluate": cpu_use, "phases": phase.times}
    if shard is None:
        best_teeth = designs[best_row]
        if early_best is not None and early_best[0] == best_row:
            best_res, ts = early_best[1]
        else:
            best_res, ts = simulate_design(problem, jnp.asarray(best_teeth, jnp.int32))
        phase("best_design")
        summary = sweep_summary(problem, settings, counts, n_feasible, best_teeth, best_res, timing,
                                ties=ties)
        summary["best"]["performance"] = design_performance(problem, settings, best_teeth,
                                                            best_res)
        if screening_report is not None:
            summary["screening"] = screening_report
        summary = finish_sweep(out, problem, settings, summary, designs_file, best_teeth, ts,
                               space, t_start, phase, proof)
        if run.explorer:                        # explorer.html (evtx_jax.explore), named last
            from evtx_jax.explore.hook import finish_with_explorer

            summary = finish_with_explorer(out, problem, summary)
        return summary
    # a shard: its own summary (no figures) and shard.json, written last
    shard_counts = {**counts, "n_evaluated": int(mine.shape[0])}
    summary = {"shard": {"index": shard[0], "count": shard[1], "rows": [r0, r1]}}
    if best_row >= 0:
        best_teeth = designs[best_row]
        best_res, _ = simulate_design(problem, jnp.asarray(best_teeth, jnp.int32))
        summary.update(sweep_summary(problem, settings, shard_counts, n_feasible, best_teeth,
                                     best_res, timing, ties=ties))
        summary["best"]["performance"] = design_performance(problem, settings, best_teeth,
                                                            best_res)
        summary["designs_per_second"] = mine.shape[0] / t_eval if t_eval > 0 else None
    else:
        summary.update({"best": None, "n_feasible": 0, **shard_counts})
    phase("best_design")
    phase.times["figures"] = 0.0               # a shard draws none (the merge does)
    summary["figures"] = []
    if screening_report is not None:
        summary["screening"] = screening_report
    summary[PROOF_KEY] = proof
    timing["total"] = time.perf_counter() - t_start
    summary["timing_s"] = timing
    (out / "summary.json").write_text(json.dumps(json_safe(summary), indent=2))
    write_shard_file(out, {
        "shard": list(shard), "config_fingerprint": cfg_fp, "chunk_size": chunk,
        "rows": [r0, r1], "n_designs": n, "format": fmt, "designs_file": designs_file.name,
        "n_rows": writer.n_rows, "n_feasible": n_feasible, PROOF_KEY: proof,
        "ties": ties.record(),
        "best": None if best_row < 0 else {"row": best_row, "file_row": best_file_row,
                                           "energy": best_e,
                                           "teeth": [int(k) for k in designs[best_row]]},
        "counts": counts, "timing_s": timing, "device": device_description(),
        "config": _plain(resolved)})
    if best_row >= 0:
        print_summary(summary, out)
    else:
        print(f"  shard {shard[0]}/{shard[1]}: no feasible design; outputs: {out}")
    return summary


def _plain(x):
    """A read-only record (mappings, tuples) as plain JSON containers."""
    if hasattr(x, "items"):
        return {k: _plain(v) for k, v in x.items()}
    if isinstance(x, tuple):
        return [_plain(v) for v in x]
    return x
