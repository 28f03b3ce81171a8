"""A mission run: every design of one design space on every cycle of a mission.

:func:`run_mission` (run by :func:`evtx_jax.studies.run_sweep` when the config has a
``mission`` block) builds one :class:`Problem` per cycle (each exactly as a single-cycle run
builds it), one design space for the mission (the top-speed and gradeability constraints use
the mission's extremes: the highest top speed and the highest peak acceleration of its cycles;
the lossless prefilter keeps the designs that can follow every cycle), evaluates every design
on every cycle (each with its own optimal shift sequence; one compiled kernel per cycle),
ranks the designs by the weighted energy per km (:mod:`evtx_jax.codesign.mission`) and writes
into ``out_dir``:

* ``summary.json``: as a sweep's, with ``mission`` (cycles, weights, distance shares), the
  ``best`` design by the mission objective (``energy_wh_per_km``, ``battery_wh_per_km``,
  ``range_km``, and ``per_cycle`` blocks), ``pareto`` (fronts and knees) and ``regret``;
  ``best.energy_kwh`` is the weighted objective times ``distance_km``, the energy over the
  sum of the cycles' distances driven in the mission's distance shares (for one cycle: that
  cycle's energy), not the cycles as driven once each: that is ``best.as_driven``
  (``energy_kwh``, ``battery_energy_kwh``, ``distance_km``: the sums of ``best.per_cycle``);
  ``ties`` the designs at exactly the lowest objective (:mod:`evtx_jax.report.ties`);
* ``designs.csv``: one row per design feasible on every cycle: the mission columns, then
  ``energy_kwh_<cycle>``, ``battery_energy_kwh_<cycle>`` and ``n_shifts_<cycle>``;
* ``pareto_mass.csv`` and ``pareto_<axis>.csv``: the exact fronts, ``pareto.png``;
* ``regret.csv`` and ``regret.md``.

A mission with a ``label`` block (``mission=epa_label``) also computes the EPA two-cycle label
of every design (:mod:`evtx_jax.codesign.label`): ``best.label`` (``label_city_kwh_per_100mi``,
``..._mpge``, ...), ``label_method`` and the ``label_*`` columns of designs.csv, and ranks the
designs (best, fronts) by ``label_combined_kwh_per_100mi``. ``evaluate ... mission=<name>``
runs the one design of ``design`` on the mission the same way (``one_design=True``).
"""

from __future__ import annotations

import sys
import time
from pathlib import Path
from types import SimpleNamespace

import numpy as np

from evtx_jax.report.ties import TieTracker, ties_block
from evtx_jax.codesign.label import LABEL_KEYS, LabelMethod, label
from evtx_jax.report.artifacts import PROOF_KEY, designs_proof
from evtx_jax.codesign.mission import distance_shares, mission_energy, range_m
from evtx_jax.codesign.pareto import knee_index, pareto_front
from evtx_jax.codesign.regret import regret_markdown, regret_table, write_regret_csv
from evtx_jax.codesign.requirements import performance_columns, requirement_mask
from evtx_jax.config import (ConfigError, build_design, build_design_space, build_mission,
                             build_performance, build_requirements, fingerprint, input_digests,
                             load_settings, mission_problems, pareto_settings, set_precision)
from evtx_jax.errors import ParameterError
from evtx_jax.codesign.problem import DesignResult
from evtx_jax.engine.checkpoints import CheckpointStore
from evtx_jax.engine.chunks import evaluate_with_checkpoints
from evtx_jax.engine.kernels import enable_compile_cache, performance_kernel
from evtx_jax.report.outputs import (best_block, design_table, device_description,
                                     performance_block, print_summary, write_table_csv)
from evtx_jax.report.summary import summary_header, write_summary
from evtx_jax.studies.common import design_list, no_design_meets, prepare_out_dir
from evtx_jax.units import J_TO_KWH

__all__ = ["run_mission", "combine", "evaluate_leg"]


def evaluate_leg(problem, settings, designs: np.ndarray, run_dir: Path, describe=None):
    """The designs on one cycle of the mission through the chunk loop, with the cycle's own
    checkpoints under ``run_dir/checkpoints`` (resume per cycle). Returns ``(result fields
    as numpy, t_compile, t_eval)``."""
    run = settings.run
    chunk = max(1, min(run.chunk_size, designs.shape[0]))
    fp = fingerprint(settings, designs, chunk, input_digests(settings))
    store = None
    if run.checkpoint or run.resume:
        store = CheckpointStore.open(run_dir, fp, designs, chunk, resume=run.resume,
                                     write=run.checkpoint,
                                     fields=tuple(DesignResult.__dataclass_fields__))
    return evaluate_with_checkpoints(problem, designs, chunk, store, resume=run.resume,
                                     progress=run.progress, describe=describe)


def combine(per_cycle: list[dict], distances_m: np.ndarray, shares: np.ndarray) -> dict:
    """The mission's result fields (numpy, over the designs) from the cycles' results:
    energies, battery energy and shift energy as ``e D`` with e the weighted per-distance
    value and D the cycles' total distance (:func:`mission_energy`); shifts summed;
    the speed ratio the worst (max) and the torque margin the worst (min) over the cycles."""
    def weighted(f):
        return mission_energy(np.stack([r[f] for r in per_cycle]), distances_m, shares)

    e = weighted("energy")
    return {
        "energy": e,
        "battery_energy": weighted("battery_energy"),
        "shift_energy": weighted("shift_energy"),
        "drive_energy": weighted("drive_energy"),
        "mass": per_cycle[0]["mass"],
        "n_shifts": np.sum([r["n_shifts"] for r in per_cycle], axis=0),
        "max_speed_ratio": np.max([r["max_speed_ratio"] for r in per_cycle], axis=0),
        "min_torque_margin": np.min([r["min_torque_margin"] for r in per_cycle], axis=0),
        "energy_per_m": e / float(np.sum(distances_m)),
    }


def label_method(settings, names: list[str]) -> LabelMethod | None:
    """The :class:`LabelMethod` of ``mission.label`` (``None`` without one); its city and
    highway cycles must be cycles of the mission."""
    block = settings.mission.label if settings.mission is not None else None
    if not block:
        return None
    try:
        m = LabelMethod.create(**dict(block))
    except ParameterError as e:
        raise ConfigError.from_core(e, "mission.label", dict(block)) from None
    except (TypeError, ValueError) as e:
        raise ConfigError("mission.label", dict(block), str(e)) from None
    for f in ("city", "highway"):
        if getattr(m, f) not in names:
            raise ConfigError(f"mission.label.{f}", getattr(m, f),
                              f"not a cycle of the mission {names}")
    return m


def _row(r: dict, i: int):
    return SimpleNamespace(**{k: np.asarray(v)[i] for k, v in r.items()})


def _front(cols: dict, x_col: str, sense: str, e_col: str = "energy_wh_per_km"):
    """Front of (x_col, energy) over the table rows, its knee and the row order."""
    x = np.asarray(cols[x_col][0], np.float64)
    xs = -x if sense == "max" else x
    y = np.asarray(cols[e_col][0], np.float64)
    on = pareto_front(xs, y)
    knee = knee_index(xs, y, on)
    return on, knee


def _knee_block(problem, cols, k, x_col):
    nt = problem.pinion_teeth
    gears = [int(cols[f"k_{j + 1}"][0][k]) for j in range(problem.n_gears)]
    fd = int(cols["k_fd"][0][k])
    return {"teeth": {"pinion": nt, "gears": gears, "final_drive": fd},
            "design": " x ".join(f"{g}/{nt}" for g in gears) + f", fd {fd}/{nt}",
            "energy_wh_per_km": float(cols["energy_wh_per_km"][0][k]),
            x_col: float(cols[x_col][0][k])}


def run_mission(cfg, out_dir: str | Path, one_design: bool = False) -> dict:
    """The mission run of a composed config; writes the outputs to ``out_dir``.
    ``one_design``: only the design of the ``design`` block (``evaluate ... mission=<name>``),
    not the design space."""
    t_start = time.perf_counter()
    settings = load_settings(cfg)
    if settings.run.shard is not None:
        raise ConfigError("sweep.shard", settings.resolved["sweep"]["shard"],
                          "a mission sweep cannot be sharded; drop sweep.shard")
    run = settings.run
    set_precision(run.precision)
    enable_compile_cache(run.compile_cache, run.compile_cache_dir)
    mission = build_mission(settings)
    legs = mission_problems(settings, mission)
    p0, c = legs[0]
    second_axis, second_sense = pareto_settings(c)
    usable = c.usable_battery_kwh
    names = [p.cycle.name for p, _ in legs]
    dist = np.array([p.cycle.distance_m for p, _ in legs])
    dur = np.array([p.cycle.duration_s for p, _ in legs])
    shares = distance_shares(mission.weights, mission.weighting, dist, dur)
    out = prepare_out_dir(out_dir)

    method = label_method(c, names)
    v_max = max(p.cycle.v_max for p, _ in legs)
    a_max = max(p.cycle.a_max for p, _ in legs)
    if one_design:
        space = build_design_space(p0, c, v_max=v_max, a_max=a_max)
        n_static = int(space.static_mask().sum())
        designs = np.asarray(build_design(c, p0), np.int32)[None]
        counts = {"n_candidates": int(space.candidates.shape[0]), "n_static_feasible": n_static,
                  "n_prefiltered": n_static, "n_evaluated": 1}
    else:
        space, designs, counts = design_list([p for p, _ in legs], c)
    print(f"evtx-jax mission {mission.name}: {c.transmission.name} on "
          f"{' + '.join(f'{n} ({100 * s:.1f} % of km)' for n, s in zip(names, shares))}, "
          f"gearbox {c.gearbox_model}, {designs.shape[0]} designs", file=sys.stderr)

    per_cycle, t_compile, t_eval = [], 0.0, 0.0
    for i, (p, ci) in enumerate(legs):
        r, tc, te = evaluate_leg(p, ci, designs, out / "cycles" / f"{i}_{p.cycle.name}",
                             lambda n_done, i=i, p=p: f"  cycle {i + 1}/{len(legs)}: {p.cycle.name} "
                             f"({p.cycle.n_steps} steps), {designs.shape[0]} designs ({n_done} "
                             "chunks from checkpoints)")
        per_cycle.append(r)
        t_compile += tc
        t_eval += te
    r = combine(per_cycle, dist, shares)
    feasible = np.isfinite(r["energy"])
    # the performance figures (a property of the car and the design, not of a cycle) and
    # the requirements on them
    perf = performance_columns(p0, build_performance(c, p0), designs, r["mass"],
                               kernel=performance_kernel)
    req = build_requirements(c)
    if feasible.any() and not (feasible & requirement_mask(perf, req)).any():
        raise no_design_meets(req, int(feasible.sum()), "follow every cycle of the mission")
    feasible &= requirement_mask(perf, req)
    r.update(perf)
    if not feasible.any():
        raise ConfigError("mission.cycles", names, f"no design can follow every cycle of "
                          f"mission {mission.name!r} ({designs.shape[0]} evaluated, none "
                          f"feasible on all of them)")
    e_pm = r.pop("energy_per_m")
    batt_pm = r["battery_energy"] / dist.sum()
    rng_km = range_m(usable * 3.6e6, batt_pm) / 1000.0 if usable else np.full(e_pm.shape, np.nan)
    extra = {"energy_wh_per_km": (e_pm * 1000.0 * J_TO_KWH * 1000.0, ".4f"),
             "range_km": (rng_km, ".2f")}
    objective, e_col = e_pm, "energy_wh_per_km"
    if method is not None:                     # the EPA label: ranked by its combined figure
        ic, ih = names.index(method.city), names.index(method.highway)
        lab = label(per_cycle[ic]["battery_energy"], dist[ic], per_cycle[ih]["battery_energy"],
                    dist[ih], method)
        extra.update({k: (lab[k], ".4f") for k in LABEL_KEYS})
        objective, e_col = lab["label_combined_kwh_per_100mi"], "label_combined_kwh_per_100mi"
    ib = int(np.argmin(np.where(feasible, objective, np.inf)))
    total_km = float(dist.sum()) / 1000.0

    # designs.csv: the mission columns, then the per-cycle energies
    cols = design_table(p0, designs, r, feasible, distance_km=total_km, extra=extra)
    idx = np.flatnonzero(feasible)
    for n, rc in zip(names, per_cycle):
        cols[f"energy_kwh_{n}"] = (rc["energy"][idx] * J_TO_KWH, ".6f")
        cols[f"battery_energy_kwh_{n}"] = (rc["battery_energy"][idx] * J_TO_KWH, ".6f")
        cols[f"n_shifts_{n}"] = (rc["n_shifts"][idx].astype(np.int64), None)
    write_table_csv(out / "designs.csv", cols)
    proof = designs_proof(out / "designs.csv")
    if second_axis not in cols:
        raise ConfigError("pareto.second_axis", second_axis, f"is not a designs.csv column; "
                          f"choose one of {[k for k in cols if k != 'pinion_teeth']}")

    # Pareto fronts (energy per km vs gearbox mass, vs the second axis) and their knees
    design_cols = [k for k in cols if k.startswith(("k_", "gamma_"))]
    pareto = {}
    fronts = []
    for x_col, sense, fname in (("gearbox_mass_kg", "min", "pareto_mass.csv"),
                                (second_axis, second_sense, f"pareto_{second_axis}.csv")):
        on, knee = _front(cols, x_col, sense, e_col)
        keep = {k: cols[k] for k in dict.fromkeys(design_cols + [
            "energy_wh_per_km", "battery_wh_per_km", "range_km", e_col, x_col])}
        keep["knee"] = (np.arange(idx.size) == knee, None)
        rows = sorted(np.flatnonzero(on), key=lambda i: (cols[x_col][0][i], cols[e_col][0][i]))
        write_table_csv(out / fname, keep, rows=rows)
        pareto[x_col] = {"sense": sense, "n_front": int(on.sum()), "file": fname,
                         "knee": _knee_block(p0, cols, knee, x_col)}
        fronts.append((x_col, sense, on, knee))

    # regret table
    reg = regret_table(np.stack([rc["energy"][idx] for rc in per_cycle]), e_pm[idx], names,
                       designs[idx], p0.pinion_teeth)
    write_regret_csv(out / "regret.csv", reg, names)
    (out / "regret.md").write_text(regret_markdown(reg, names))

    best_teeth = designs[ib]
    best = best_block(p0, best_teeth, _row(r, ib), distance_km=total_km)
    best["performance"] = performance_block(perf, ib)
    best["performance"] = performance_block(perf, ib)
    best.update(energy_wh_per_km=float(e_pm[ib]) * 1e6 * J_TO_KWH,
                range_km=float(rng_km[ib]) if usable else None,
                per_cycle={n: best_block(p, best_teeth, _row(rc, ib))
                           for n, (p, _), rc in zip(names, legs, per_cycle)})
    # the cycles as driven, once each (best.energy_kwh is the weighted Wh/km x distance_km)
    best["as_driven"] = {
        "energy_kwh": float(sum(b["energy_kwh"] for b in best["per_cycle"].values())),
        "battery_energy_kwh": float(sum(b["battery_energy_kwh"]
                                        for b in best["per_cycle"].values())),
        "distance_km": float(sum(b["distance_km"] for b in best["per_cycle"].values()))}
    ties = TieTracker()
    ties.update(designs, e_pm, feasible)
    if method is not None:
        best["label"] = {k: float(lab[k][ib]) for k in LABEL_KEYS}
    summary = {
        **summary_header(p0, c, cycle="+".join(names)),
        "mission": {"name": mission.name, "weighting": mission.weighting,
                    "usable_battery_kwh": usable, "distance_km": total_km,
                    "v_max_kmh": v_max * 3.6, "a_max_ms2": a_max,
                    "cycles": [{"name": n, "weight": w, "distance_share": float(s),
                                "distance_km": float(d) / 1000.0, "duration_s": float(t)}
                               for n, w, s, d, t in zip(names, mission.weights, shares, dist, dur)]},
        **counts,
        "n_feasible": int(feasible.sum()),
        "constraints": c.constraints_record,
        "best": best,
        "ties": ties_block(ties, "energy_wh_per_km", 1e6 * J_TO_KWH),
        "pareto": pareto,
        "regret": {"file": "regret.csv", "rows": reg},
        **({"label_method": method.as_dict()} if method is not None else {}),
        "timing_s": {"total": None, "compile": t_compile, "evaluate": t_eval},
        "designs_per_second": designs.shape[0] * len(legs) / t_eval if t_eval > 0 else None,
        "device": device_description(),
        "precision": run.precision,
    }
    figures = []
    if run.plots:
        from evtx_jax.report import figures as plots

        fig, cap = plots.pareto_figure(cols, fronts, mission.name, names,
                                       c.transmission.name, p0.pinion_teeth, e_col)
        figures = [plots.save(fig, out / "pareto.png", cap)]
    if one_design:                             # evaluate: the one design, no design space
        for k in ("n_candidates", "n_static_feasible", "n_prefiltered"):
            summary.pop(k)
        summary["feasible"] = bool(feasible[0])
    summary["figures"] = [str(Path(f).name) for f in figures]
    summary[PROOF_KEY] = proof
    summary["timing_s"]["total"] = time.perf_counter() - t_start
    write_summary(out, summary)
    print_summary(summary, out)
    print(f"  mission {mission.name}: {best['energy_wh_per_km']:.1f} Wh/km E_ac, battery "
          f"{best['battery_wh_per_km']:.1f} Wh/km"
          + (f", range {best['range_km']:.0f} km on {usable:g} kWh" if usable else "")
          + f"; knee (mass) {pareto['gearbox_mass_kg']['knee']['design']}", file=sys.stderr)
    if method is not None:
        lb = best["label"]
        print(f"  EPA label: city {lb['label_city_kwh_per_100mi']:.1f} / highway "
              f"{lb['label_highway_kwh_per_100mi']:.1f} / combined "
              f"{lb['label_combined_kwh_per_100mi']:.1f} kWh/100 mi = "
              f"{lb['label_city_mpge']:.0f} / {lb['label_highway_mpge']:.0f} / "
              f"{lb['label_combined_mpge']:.0f} MPGe", file=sys.stderr)
    if run.explorer and not one_design:    # explorer.html (evtx_jax.explore), named last
        from evtx_jax.explore.hook import finish_with_explorer

        summary = finish_with_explorer(out, p0, summary, per_cycle=names[0])
    return summary
