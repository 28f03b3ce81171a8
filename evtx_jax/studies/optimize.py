"""Gradient-based co-design (``python -m evtx_jax.optimize``).

:func:`run_optimize` composes the problem of a config, starts from the best designs of a
coarse exhaustive sweep, runs the optax optimizer of ``optimizer`` on the relaxed E_ac
(:mod:`evtx_jax.codesign.relaxed`), rounds to integer teeth with an exact evaluation of
the integer neighbourhood (:func:`evtx_jax.codesign.optimize.integer_search`; the exact evaluations go through the
engine's chunk loop, :func:`evtx_jax.engine.chunks.design_energies`, passed in) and writes:

* ``summary.json``: the continuous optimum (teeth as reals, ratios, parameters, relaxed
  E_ac), the integer optimum (the sweep's ``best`` block: teeth, ratios, exact E_ac, ...),
  the design evaluations {coarse_sweep, optimizer, rounding, total} (a gradient evaluation
  counts as one), the optimizer settings, timing, device; with
  ``optimize.reference_summary`` (an exhaustive sweep's summary.json) also the gap to its
  optimum and the share of its evaluations used;
* ``history.csv``: one row per iteration and start (value, energy, feasibility, gradient
  norm, the variables);
* ``trajectory.png``: the value per iteration and the paths in the teeth plane.
"""

from __future__ import annotations

import csv
import dataclasses
import json
import sys
import time
from pathlib import Path

import jax.numpy as jnp
import numpy as np

from evtx_jax.codesign.designspace import teeth_bounds
from evtx_jax.codesign.optimize import (ExactCache, coarse_starts, integer_search,
                                        make_variables, run_starts)
from evtx_jax.codesign.relaxed import RelaxSpec, apply_parameters, current_parameter
from evtx_jax.config import (ConfigError, build_design_space, build_problem, load_settings,
                             set_precision)
from evtx_jax.engine.chunks import design_energies
from evtx_jax.engine.kernels import enable_compile_cache, performance_kernel, simulate_design
from evtx_jax.errors import ParameterError
from evtx_jax.report.objectives import with_objectives
from evtx_jax.report.outputs import best_block, device_description
from evtx_jax.report.summary import summary_header, write_summary
from evtx_jax.studies.common import prepare_out_dir
from evtx_jax.units import J_TO_KWH

__all__ = ["run_optimize"]


def _space_thresholds(problem, settings):
    """The static constraints' integer thresholds without enumerating the N-gear grid
    (millions of rows for 4 gears): they do not depend on N, so the one-gear space gives
    them."""
    space = build_design_space(problem, settings, n_gears=1, teeth_step=1)
    return dataclasses.replace(space, n_gears=problem.n_gears,
                               candidates=np.zeros((0, problem.n_gears + 1), np.int64))


def run_optimize(cfg, out_dir: str | Path) -> dict:
    """Gradient-based co-design of a composed config; writes the outputs to ``out_dir``."""
    t_start = time.perf_counter()
    settings = load_settings(cfg)
    o = settings.optimize
    if o is None:
        raise ConfigError("optimize", "null", "the optimize block is missing (compose "
                          "config_name='optimize')")
    set_precision(o.precision)
    # the same kernel cache as every command (the gradient's compilation is the slowest part
    # of a run: keep it); optimize.compilation_cache names another directory, false: off
    cache = o.compilation_cache
    enable_compile_cache(cache is not False, cache if isinstance(cache, str) else None)
    problem, c = build_problem(settings)
    sized = c.sizing.active
    if sized:                   # sizing=motor|powertrain: the sizes are free variables too
        problem, o = _sized_problem(problem, c, o)
    t = c.transmission
    n = problem.n_gears
    nt = problem.pinion_teeth
    rmin, rmax = t.ratio_min, t.ratio_max
    lo, hi, _ = teeth_bounds(nt, rmin, rmax)
    settings_opt = c.optimizer
    try:
        free = {k: tuple(v) for k, v in o.bounds.items() if k in o.free}
        missing = [k for k in o.free if k not in free]
        if missing:
            raise ConfigError(f"optimize.bounds.{missing[0]}", "null",
                              f"optimize.free={list(missing)} needs its box [lo, hi]")
        fixed = {k: float(v) for k, v in o.fixed.items() if v is not None and k not in free}
        var = make_variables(n, lo, hi, free, fixed)
        initial = {k: float(o.initial[k] if k in o.initial and o.initial[k] else current_parameter(problem, k))
                   for k in free}
    except ParameterError as e:
        raise ConfigError.from_core(e) from None
    space = _space_thresholds(problem, c)
    spec = RelaxSpec(grade_min_product=space.grade_min_product / nt ** 2,
                     top_speed_max_product=space.top_speed_max_product / nt ** 2,
                     penalty_j=float(o.penalty_j), static_penalty_j=float(o.static_penalty_j),
                     **(_sizing_targets(c, problem, o) if sized else {}))
    chunk = int(o.chunk_size)
    out = prepare_out_dir(out_dir)

    def exact(p, designs):          # the engine's chunk loop: E_ac [J] of integer designs
        return design_energies(p, designs, chunk_size=chunk)

    def exact_whole(p, designs):    # whole chunks: one compiled shape for every call
        if sized:
            return _energies_meeting_targets(p, c, designs, chunk)
        return design_energies(p, designs, chunk_size=chunk, whole_chunks=True)

    # ---- starts: the best designs of a coarse exhaustive sweep
    start_params = {**fixed, **initial}
    p_start = apply_parameters(problem, start_params)
    k_start = float(start_params.get("motor_scale", 1.0))
    step = int(o.start_teeth_step)
    n_starts = int(o.starts)
    t0 = time.perf_counter()
    try:
        starts, e_starts, n_coarse, n_cands = coarse_starts(p_start, space, step, rmin, rmax,
                                                            n_starts, k_start, exact)
    except ParameterError as e:
        raise ConfigError.from_core(e) from None
    t_coarse = time.perf_counter() - t0
    print(f"evtx-jax optimize: {t.name} on {problem.cycle.name} ({problem.cycle.n_steps} "
          f"steps), coarse sweep (teeth step {step}): {n_coarse} of {n_cands} designs "
          f"evaluated in {t_coarse:.1f} s, best {e_starts[0] * J_TO_KWH:.5f} kWh at "
          f"{starts[0].tolist()}; {len(starts)} starts, optimizer {settings_opt.name}, "
          f"free: {list(var.names)}", file=sys.stderr)
    x0 = np.concatenate([starts.astype(float),
                         np.tile([initial[k] for k in var.free_parameters], (len(starts), 1))],
                        axis=1)

    # ---- continuous optimisation
    t0 = time.perf_counter()
    try:
        run = run_starts(problem, spec, var, x0, settings_opt, progress=o.progress)
    except ParameterError as e:
        raise ConfigError.from_core(e) from None
    t_opt = time.perf_counter() - t0
    if spec.capacity_follows_range:
        # the relaxed value is that of the range-meeting capacity (below it the variable has
        # no effect): each start's best iterate gets that capacity, the exact fixed point
        # at its teeth and motor (clipped to the box)
        c_lo, c_hi = (float(b) for b in o.bounds["battery_kwh"])
        j_b = var.names.index("battery_kwh")
        for s_i in range(run["best_x"].shape[0]):
            t_s, p_s = var.split(run["best_x"][s_i])
            cap = _capacity_for_range(problem, np.asarray(t_s, float),
                                      {k: float(v) for k, v in p_s.items()}, c.sizing.range_km)
            run["best_x"][s_i, j_b] = float(np.clip(cap, c_lo, c_hi))
    # feasible starts first, each group by its best relaxed value
    order = [int(i) for i in np.lexsort((run["best_value"], ~run["best_feasible"]))]
    i_best = order[0]

    # ---- rounding: exact evaluation of the integer neighbourhood, per kept start
    t0 = time.perf_counter()
    caches: dict = {}
    rounded = []
    for s in order[: int(o.round_starts)]:
        teeth_c, params = var.split(run["best_x"][s])
        params = {k: float(v) for k, v in params.items()}
        key = tuple(sorted(params.items()))
        if key not in caches:
            caches[key] = ExactCache(apply_parameters(problem, params), space, lo, hi,
                                     params.get("motor_scale", 1.0), exact_whole)
        d, e, moves = integer_search(caches[key], teeth_c, radius=int(o.rounding_radius),
                                     polish=bool(o.polish))
        rounded.append({"start": int(s), "teeth": d, "energy": e, "moves": moves,
                        "params": params, "key": key})
    t_round = time.perf_counter() - t0
    # designs seen by the coarse sweep count as known (a start can be the optimum)
    for j, d in enumerate(starts):
        rounded.append({"start": -1, "teeth": d, "energy": float(e_starts[j]), "moves": 0,
                        "params": start_params, "key": tuple(sorted(start_params.items()))})
    if sized:       # the sizes made to meet the targets at the rounded teeth (_meet_targets)
        rounded = [_meet_targets(problem, c, o, r, exact) for r in rounded]
    rb = min(rounded, key=lambda r: r["energy"])
    if not np.isfinite(rb["energy"]):
        raise ConfigError("optimize.starts", o.starts, "the optimizer found no feasible "
                          "integer design" + (" that meets the sizing targets" if sized else "")
                          + "; try more starts or a finer optimize.start_teeth_step")
    p_best = apply_parameters(problem, rb["params"])
    res, ts = simulate_design(p_best, jnp.asarray(rb["teeth"], jnp.int32))
    n_round = sum(cc.evaluations for cc in caches.values())
    evals = {"coarse_sweep": n_coarse, "optimizer": int(run["evaluations"]),
             "rounding": int(n_round)}
    evals["total"] = sum(evals.values())

    teeth_c, params_c = var.split(run["best_x"][i_best])
    summary = {
        **summary_header(problem, c),
        "n_gears": n,
        "teeth_range": [lo, hi],
        "optimizer": {**dataclasses.asdict(settings_opt),
                      "iterations_run": int(run["iterations_run"]),
                      "stopped_early": bool(run["stopped_early"])},
        "free": list(var.names),
        "starts": {"teeth_step": step, "n": int(len(starts)),
                   "teeth": starts.tolist(), "energy_kwh": (e_starts * J_TO_KWH).tolist()},
        "continuous": {
            "start": int(i_best),
            "teeth": [float(x) for x in teeth_c],
            "ratios": [float(x) / nt for x in teeth_c],
            "parameters": {k: float(v) for k, v in params_c.items()},
            "value_kwh": float(run["best_value"][i_best]),
            "feasible": bool(run["best_feasible"][i_best]),
        },
        "integer": {**with_objectives(p_best, settings, best_block(p_best, np.asarray(rb["teeth"]),
                                                                   res)),
                    "parameters": rb["params"], "from_start": rb["start"],
                    "polish_moves": rb["moves"]},
        "rounded_per_start": [{"start": r["start"], "teeth": np.asarray(r["teeth"]).tolist(),
                               "energy_kwh": r["energy"] * J_TO_KWH}
                              for r in rounded if r["start"] >= 0],
        "evaluations": evals,
        "timing_s": {"coarse_sweep": t_coarse, "optimizer": t_opt, "rounding": t_round},
        "device": device_description(),
        "precision": o.precision,
    }
    if sized:
        summary["integer"]["sizing"] = _sized_result(problem, c, rb["teeth"], rb["params"], res)
    ref = o.reference_summary
    if ref:
        r = json.loads(Path(str(ref)).read_text())
        e_ref = float(r["best"]["energy_kwh"])
        n_ref = int(r.get("n_evaluated") or 0)
        summary["reference"] = {
            "summary": str(ref), "energy_kwh": e_ref, "teeth": r["best"]["teeth"],
            "n_evaluated": n_ref,
            "gap_pct": 100.0 * (summary["integer"]["energy_kwh"] / e_ref - 1.0),
            "evaluations_pct": 100.0 * evals["total"] / n_ref if n_ref else None,
        }
    _write_history(out / "history.csv", run["history"])
    figures = []
    if o.plots:
        from evtx_jax.report import figures as plots

        figures.append(plots.optimizer_trajectory_figure(
            out / "trajectory.png", run["history"], var.names, n, starts,
            np.asarray(rb["teeth"]), summary))
    summary["figures"] = [Path(f).name for f in figures]
    summary["timing_s"]["total"] = time.perf_counter() - t_start
    write_summary(out, summary)
    _print(summary, out)
    return summary


def _sized_problem(problem, settings, o):
    """The problem carrying the sizing grid and the optimize settings with the motor scale
    (and, for ``sizing=powertrain``, the usable capacity) free in the grid's box, starting
    at scale 1 (clipped into the box) and the largest capacity."""
    import equinox as eqx

    from evtx_jax.config.sizing import build_sizing_grid

    grid = build_sizing_grid(settings, problem)
    problem = eqx.tree_at(lambda p: p.sizing, problem, grid, is_leaf=lambda x: x is None)
    s = np.asarray(grid.motor_scales, float)
    caps = np.asarray(grid.capacities_kwh, float)
    free = [k for k in o.free if k not in ("motor_scale", "battery_kwh")]
    bounds = dict(o.bounds)
    initial = dict(o.initial)
    if s.max() > s.min():
        free.append("motor_scale")
        bounds["motor_scale"] = (float(s.min()), float(s.max()))
        initial.setdefault("motor_scale", float(np.clip(1.0, s.min(), s.max())))
    if settings.sizing.mode == "powertrain" and caps.max() > caps.min():
        free.append("battery_kwh")
        bounds["battery_kwh"] = (float(caps.min()), float(caps.max()))
        initial.setdefault("battery_kwh", float(caps.max()))
    return problem, dataclasses.replace(o, free=tuple(free), bounds=bounds, initial=initial)


def _energies_meeting_targets(p, settings, designs, chunk) -> np.ndarray:
    """E_ac [J] of integer designs on the closed sized problem ``p`` (whole chunks), +inf
    where a design misses the 0-100 km/h or top-speed target (its performance with its own
    gearbox mass): the rounding's integer search then never settles on a design that the
    targets reject (measured: FGT, the continuous optimum at 47.6/74.9 next to the top speed
    of 100 km/h, the rounded 48/75 at 99.0 km/h never reaches 100 km/h)."""
    from evtx_jax.codesign.requirements import (Requirements, performance_columns,
                                                requirement_mask)
    from evtx_jax.config import build_performance
    from evtx_jax.engine.chunks import evaluate_designs

    designs = np.asarray(designs)
    res = evaluate_designs(p, designs, chunk_size=chunk, whole_chunks=True)
    e = np.asarray(res.energy, float)
    s = settings.sizing
    req = Requirements(max_accel_0_100_s=s.max_accel_0_100_s,
                       min_top_speed_kmh=s.min_top_speed_kmh)
    if not req.active():
        return e
    perf = performance_columns(p, build_performance(settings, p), designs,
                               np.asarray(res.mass, float), block=chunk,
                               kernel=performance_kernel)
    return np.where(requirement_mask(perf, req), e, np.inf)


def _capacity_for_range(problem, teeth, params, range_km):
    """The usable capacity [kWh] that reaches ``range_km`` on the cycle with the mass it
    implies, for the integer ``teeth`` and the motor of ``params``: the exact fixed point
    :func:`evtx_jax.codesign.sizing.size_battery_for_range` with the sized problem's mass
    model (glider + payload + the motor's mass + k_b C); ``inf`` where the car cannot
    follow the cycle. The iteration approaches the fixed point from below (C_n < C*, the
    range of C_n is R C_n / C_(n+1) < R), so the last residual is added on top."""
    from evtx_jax.codesign.powertrain_sizing import motor_mass_kg
    from evtx_jax.codesign.sizing import MassModel, size_battery_for_range

    grid = problem.sizing
    p = apply_parameters(problem, params)
    mm = MassModel(glider_kg=grid.glider_kg + motor_mass_kg(p.motor, grid.motor_nm_per_kg),
                   payload_kg=grid.payload_kg, battery_kg_per_kwh=grid.battery_kg_per_kwh)
    r = size_battery_for_range(p, jnp.asarray(np.asarray(teeth)[None], p.vehicle.mass.dtype),
                               float(range_km), mm, iterations=12)
    cap, res = float(r["capacity_kwh"][0]), float(r["residual_kwh"][0])
    if not (bool(r["feasible"][0]) and np.isfinite(cap) and np.isfinite(res)):
        return float("inf")
    return cap + res + 1e-5 * cap


def _meet_targets(problem, settings, o, r, exact) -> dict:
    """A rounded candidate ``r`` made a design that meets the sizing targets, or dropped
    (energy +inf). The continuous sizes were optimal for the continuous teeth, with the
    range target a penalty: a continuous point may sit on its infeasible side by the
    penalty's tolerance, and the rounded teeth change E_batt, so the range of the rounded
    design at the continuous capacity may miss the target (measured: FGT, 79.9 km against
    80). With the capacity free, it is set to the exact fixed point of the range for the
    rounded teeth and motor (:func:`_capacity_for_range`, at least the box's low end;
    above its high end: dropped) and E_ac is evaluated again exactly; every candidate is
    then checked on all targets (:func:`_sized_result`) and one that misses a target is
    dropped: the optimizer never reports a design that misses a target."""
    if not np.isfinite(r["energy"]):
        return r
    params = dict(r["params"])
    teeth = np.asarray(r["teeth"], np.int64)
    rng = settings.sizing.range_km
    if rng and "battery_kwh" in o.free:
        lo, hi = (float(b) for b in o.bounds["battery_kwh"])
        cap = _capacity_for_range(problem, teeth, params, rng)
        if not cap <= hi:
            return {**r, "energy": float("inf")}
        params["battery_kwh"] = max(cap, lo)
        e = float(exact(apply_parameters(problem, params), teeth[None])[0])
        r = {**r, "params": params, "energy": e, "key": tuple(sorted(params.items()))}
        if not np.isfinite(e):
            return r
    p = apply_parameters(problem, params)
    res, _ = simulate_design(p, jnp.asarray(teeth, jnp.int32))
    if not _sized_result(problem, settings, teeth, params, res)["meets_all"]:
        return {**r, "energy": float("inf")}
    return r


def _sizing_targets(settings, problem, o) -> dict:
    """The :class:`RelaxSpec` fields of the sizing targets (0: off); a free usable capacity
    follows the range target (its box's high end the limit)."""
    from evtx_jax.config import build_performance

    s = settings.sizing
    follow = "battery_kwh" in o.free and bool(s.range_km)
    return {"capacity_follows_range": follow,
            "capacity_max_kwh": float(o.bounds["battery_kwh"][1]) if follow else float("inf"),
            "range_km": float(s.range_km or 0.0),
            "max_accel_0_100_s": float(s.max_accel_0_100_s or 0.0),
            "min_top_speed_kmh": float(s.min_top_speed_kmh or 0.0),
            "distance_km": float(problem.cycle.distance_m) / 1000.0,
            "performance": build_performance(settings, problem)}


def _sized_result(problem, settings, teeth, params, res) -> dict:
    """The ``integer.sizing`` block: the integer design at its continuous sizes, with the
    exact energy per km, range, masses, cost, 0-100 time and the targets met."""
    from evtx_jax.codesign.objectives import powertrain_cost
    from evtx_jax.codesign.powertrain_sizing import motor_mass_kg
    from evtx_jax.codesign.requirements import performance_columns
    from evtx_jax.config import build_performance
    from evtx_jax.config.build import build_cost_model

    grid = problem.sizing
    p = apply_parameters(problem, params)
    cap = float(params.get("battery_kwh", np.asarray(grid.capacities_kwh)[-1]))
    km = float(p.cycle.distance_m) / 1000.0
    wh = float(res.battery_energy) * J_TO_KWH * 1000.0 / km
    rng = 1000.0 * cap / wh if np.isfinite(wh) and wh > 0 else 0.0
    perf = performance_columns(p, build_performance(settings, p), np.asarray(teeth)[None],
                               np.asarray([float(res.mass)]), block=1,
                               kernel=performance_kernel)
    cost = powertrain_cost(build_cost_model(settings.objective.cost), float(p.motor.max_power),
                           cap, p.n_gears + 1, float(res.mass), wh)
    s = settings.sizing
    meets = {"range": s.range_km is None or rng >= s.range_km,
             "accel_0_100": s.max_accel_0_100_s is None
             or float(perf["accel_0_100_s"][0]) <= s.max_accel_0_100_s,
             "top_speed": s.min_top_speed_kmh is None
             or float(perf["top_speed_kmh"][0]) >= s.min_top_speed_kmh}
    m_m = float(motor_mass_kg(p.motor, grid.motor_nm_per_kg))
    return {"motor_scale": float(params.get("motor_scale", 1.0)), "battery_kwh": cap,
            "motor_torque_nm": float(p.motor.max_torque),
            "motor_power_kw": float(p.motor.max_power) / 1e3,
            "masses_kg": {"glider": float(grid.glider_kg), "payload": float(grid.payload_kg),
                          "motor": m_m, "battery": float(grid.battery_kg_per_kwh) * cap,
                          "gearbox": float(res.mass),
                          "total": float(p.vehicle.mass) + float(res.mass)},
            "energy_wh_per_km": wh, "range_km": rng,
            "accel_0_100_s": float(perf["accel_0_100_s"][0]),
            "top_speed_kmh": float(perf["top_speed_kmh"][0]),
            "cost_usd": float(cost["total_usd"]),
            "meets": meets, "meets_all": all(meets.values())}


def _write_history(path: Path, history: list[dict]):
    with open(path, "w", newline="") as fh:
        w = csv.DictWriter(fh, fieldnames=list(history[0]))
        w.writeheader()
        w.writerows(history)


def _print(s: dict, out: Path):
    i, cc, ev = s["integer"], s["continuous"], s["evaluations"]
    print(f"  continuous optimum: teeth {np.round(cc['teeth'], 3).tolist()} "
          f"{cc['parameters'] or ''} relaxed E_ac {cc['value_kwh']:.5f} kWh")
    print(f"  integer optimum: {i['teeth']['gears']}/{i['teeth']['pinion']}, fd "
          f"{i['teeth']['final_drive']}/{i['teeth']['pinion']}, E_ac {i['energy_kwh']:.5f} kWh"
          f" (exact), {i['n_shifts']} shifts, gearbox {i['gearbox_mass_kg']:.1f} kg")
    print(f"  design evaluations: {ev['total']} (coarse sweep {ev['coarse_sweep']}, optimizer "
          f"{ev['optimizer']}, rounding {ev['rounding']})")
    if "reference" in s:
        r = s["reference"]
        print(f"  vs exhaustive sweep: {r['energy_kwh']:.5f} kWh at {r['teeth']['gears']}, fd "
              f"{r['teeth']['final_drive']}: gap {r['gap_pct']:+.4f} %, evaluations "
              f"{r['evaluations_pct']:.2f} % of {r['n_evaluated']}")
    print(f"  time: {s['timing_s']['total']:.1f} s; outputs: {out}")
