"""The optimizer against the exhaustive sweep of the same grid, as a user runs them.

    python benchmarks/bench_optimize.py                       # 2GT, CADC, warm, 3 each
    python benchmarks/bench_optimize.py transmission=fgt --repeats 2

Each run is a fresh process writing into a temporary directory, timed by wall clock from the
outside, with a warm compilation cache (one untimed run of each first):
``python -m evtx_jax.sweep +vehicle=leaf [overrides]`` and ``python -m evtx_jax.optimize
+vehicle=leaf [overrides]``, alternated (sweep, optimize, sweep, ...). Printed and recorded:
the medians (min, max) of both, the ratio optimize / sweep, the optimizer's phases (coarse
sweep of the starts, continuous search, rounding) and iterations run, both optima and
energies and the optimizer's gap to the sweep's optimum (issue #26: the optimizer's wall
time below the exhaustive sweep's on the 2GT).

One JSON record is appended to ``benchmarks/results/bench_optimize.jsonl`` (``--no-record``:
not).
"""

from __future__ import annotations

import json
import os
import subprocess
import sys
import tempfile
import time
from pathlib import Path

sys.path.insert(0, str(Path(__file__).resolve().parent))

import _common as C  # noqa: E402

_QUIET = {"sweep": ["sweep.progress=false", "sweep.resume=false"],
          "optimize": ["optimize.progress=false"]}


def run_once(module: str, overrides: list[str], cache_dir: Path, work: Path) -> dict:
    """One ``python -m evtx_jax.<module> +vehicle=leaf [overrides]`` in a fresh process."""
    out = Path(tempfile.mkdtemp(dir=work, prefix=f"{module}_"))
    env = dict(os.environ, EVTX_JAX_CACHE_DIR=str(cache_dir),
               PYTHONPATH=os.pathsep.join([str(C.ROOT), os.environ.get("PYTHONPATH", "")]))
    cmd = [sys.executable, "-m", f"evtx_jax.{module}", "+vehicle=leaf", *overrides,
           *_QUIET[module], f"hydra.run.dir={out}"]
    t0 = time.perf_counter()
    p = subprocess.run(cmd, env=env, cwd=work, capture_output=True, text=True)
    wall = time.perf_counter() - t0
    if p.returncode != 0:
        raise SystemExit(f"bench_optimize: the command failed ({p.returncode}):\n"
                         f"{' '.join(cmd)}\n{p.stderr[-3000:]}")
    s = json.loads((out / "summary.json").read_text())
    best = s["best"] if module == "sweep" else s["integer"]
    r = {"wall_s": wall, "teeth": best["teeth"], "energy_kwh": best["energy_kwh"],
         "timing_s": s["timing_s"]}
    if module == "optimize":
        r["iterations_run"] = s["optimizer"].get("iterations_run")
        r["evaluations"] = s["evaluations"]["total"]
    return r


def main(argv=None):
    ap = C.arg_parser(__doc__, "Hydra overrides of both commands",
                      repeats_help="timed runs of each (median)", record=True)
    args = ap.parse_args(argv)
    mach = C.machine()
    print(C.machine_line(mach), flush=True)
    work = Path(tempfile.mkdtemp(prefix="evtx_bench_optimize_"))
    cache = work / "cache"
    mods = ("sweep", "optimize")
    for m in mods:                                    # fills the cache, untimed
        run_once(m, args.overrides, cache, work)
    runs = {m: [] for m in mods}
    for i in range(args.repeats):
        for m in mods:
            r = run_once(m, args.overrides, cache, work)
            runs[m].append(r)
            extra = (f", {r['iterations_run']} iterations, {r['evaluations']} evaluations, "
                     + ", ".join(f"{k} {v:.1f}" for k, v in r["timing_s"].items()
                                 if k != "total")) if m == "optimize" else ""
            print(f"  run {i + 1}/{args.repeats} {m:8s}: {r['wall_s']:.2f} s wall; "
                  f"{r['teeth']} {r['energy_kwh']:.6f} kWh{extra}", flush=True)
    res = {m: C.stats([r["wall_s"] for r in runs[m]]) for m in mods}
    ratio = res["optimize"]["median"] / res["sweep"]["median"]
    e_s, e_o = runs["sweep"][-1]["energy_kwh"], runs["optimize"][-1]["energy_kwh"]
    gap = 100.0 * (e_o / e_s - 1.0)
    for m in mods:
        print(f"{m}: wall {C.fmt(res[m])}")
    print(f"optimize / sweep: {ratio:.2f}x of the sweep's wall time; optimum "
          f"{runs['optimize'][-1]['teeth']} {e_o:.6f} kWh against the sweep's "
          f"{runs['sweep'][-1]['teeth']} {e_s:.6f} kWh ({gap:+.4f} %)")
    if args.no_record:
        return
    path = C.record("bench_optimize", {
        "machine": mach, "overrides": args.overrides, "repeats": args.repeats,
        "wall_s": res, "ratio_optimize_over_sweep": ratio, "gap_pct": gap,
        "runs": runs})
    print(f"record appended to {path}")


if __name__ == "__main__":
    main()
