"""The main command as a user runs it, end to end: ``python -m evtx_jax.sweep +vehicle=leaf``.

    python benchmarks/bench_main.py                         # 2GT main job, cold + warm, 3 each
    python benchmarks/bench_main.py transmission=fgt        # FGT main job
    python benchmarks/bench_main.py --repeats 1 cycle=cadc_urban sweep.max_designs=512

Each run is a fresh process (``python -m evtx_jax.sweep +vehicle=leaf [overrides]``) writing
into a temporary directory, timed by wall clock from the outside:

* **cold**: an empty JAX compilation cache (``EVTX_JAX_CACHE_DIR`` = a new directory);
* **warm**: the cache left by one untimed run first (what a user sees the second time).

Printed and recorded: the medians (min, max) of the wall time of each mode, the phase breakdown
of the median run (``startup`` = wall minus the run's own total: interpreter, imports, Hydra;
then the run's ``timing_s.phases``: problem, prefilter, compile, evaluate, best_design,
outputs, figures, explorer), the CPU use during the evaluation (``timing_s.cpu_use_evaluate``: the
process's CPU time / wall time while the chunks ran, in cores), the optimum, and the machine (CPU, cores, load average, backend).

Screening on against off (``--screening on,off``, the default): in each mode the runs
alternate ``sweep.screening=true`` / ``false`` (on, off, on, off, ...; the warm cache filled by
one untimed run of each), the medians and the ratio off / on are printed, the optimum and its
energy are checked to be the same, and the screening record of the run (measured error, bound,
designs confirmed) is printed. ``--screening on`` or ``off``: that one only.

Against an older commit (``--against e6baaba``): that commit is checked out into a temporary
git worktree and its main command (its own code, config and defaults, run from that tree) is
alternated with today's (today's default screening setting; old, new, old, new, ...; warm: one
untimed run of each first, each with its own cache), and the ratio of the median walls is
printed and recorded.

One JSON record is appended to ``benchmarks/results/bench_main.jsonl`` (``--no-record``: not).
Runs unchanged on a GPU (JAX's default backend decides; the record says which).
"""

from __future__ import annotations

import json
import os
import statistics
import subprocess
import sys
import tempfile
import time
from pathlib import Path

sys.path.insert(0, str(Path(__file__).resolve().parent))

import _common as C  # noqa: E402


def run_once(overrides: list[str], cache_dir: Path, work: Path, root: Path = C.ROOT) -> dict:
    """One main command of the code in ``root`` (this checkout, or an older worktree)."""
    out = Path(tempfile.mkdtemp(dir=work, prefix="run_"))
    env = dict(os.environ, EVTX_JAX_CACHE_DIR=str(cache_dir),
               PYTHONPATH=os.pathsep.join([str(root), os.environ.get("PYTHONPATH", "")]))
    cmd = [sys.executable, "-m", "evtx_jax.sweep", "+vehicle=leaf", *overrides,
           f"hydra.run.dir={out}", "sweep.progress=false", "sweep.resume=false"]
    t0 = time.perf_counter()
    p = subprocess.run(cmd, env=env, cwd=root if root != C.ROOT else work,
                       capture_output=True, text=True)
    wall = time.perf_counter() - t0
    if p.returncode != 0:
        raise SystemExit(f"bench_main: the command failed ({p.returncode}):\n{' '.join(cmd)}\n"
                         f"{p.stderr[-3000:]}")
    s = json.loads((out / "summary.json").read_text())
    t = s["timing_s"]
    phases = {"startup": wall - t["total"], **t.get("phases", {})}
    best = s.get("best", {})
    return {"wall_s": wall, "phases": phases, "best": best.get("teeth"),
            "energy_kwh": best.get("energy_kwh"), "n_feasible": s.get("n_feasible"),
            "n_evaluated": s.get("n_evaluated"), "device": s.get("device"),
            "screening": s.get("screening"),
            # the process's CPU time / wall time while the chunks ran (cores kept busy)
            "cpu_use_evaluate": t.get("cpu_use_evaluate")}


def summarise(runs: list[dict]) -> dict:
    walls = [r["wall_s"] for r in runs]
    med = sorted(runs, key=lambda r: r["wall_s"])[len(runs) // 2]
    cpu = [r["cpu_use_evaluate"] for r in runs if r.get("cpu_use_evaluate") is not None]
    return {"wall_s": C.stats(walls), "median_run_phases_s": med["phases"],
            "cpu_use_evaluate": C.stats(cpu) if cpu else None,
            "phase_medians_s": {k: statistics.median(r["phases"].get(k, 0.0) for r in runs)
                                for k in med["phases"]}}


def main(argv=None):
    ap = C.arg_parser(__doc__, "Hydra overrides of the main command",
                      repeats_help="timed runs per mode (median)", record=True)
    ap.add_argument("--modes", default="cold,warm", help="cold, warm or both")
    ap.add_argument("--screening", default="on,off",
                    help="sweep.screening settings, alternated: on, off or on,off")
    ap.add_argument("--against", metavar="REV",
                    help="alternate with the main command of this older commit (a worktree)")
    args = ap.parse_args(argv)
    mach = C.machine()
    print(C.machine_line(mach), flush=True)
    if args.against:
        return against(args, mach)
    modes = [m for m in args.modes.split(",") if m]
    flags = [f for f in args.screening.split(",") if f]
    over = {f: [*args.overrides, f"sweep.screening={'true' if f == 'on' else 'false'}"]
            for f in flags}
    work = Path(tempfile.mkdtemp(prefix="evtx_bench_main_"))
    results, last = {}, {}
    for mode in modes:
        runs = {f: [] for f in flags}
        warm_cache = work / "cache_warm"
        if mode == "warm":
            for f in flags:
                run_once(over[f], warm_cache, work)              # fills the cache, untimed
        for i in range(args.repeats):
            for f in flags:                                      # alternated: on, off, ...
                cache = warm_cache if mode == "warm" else work / f"cache_cold_{f}_{i}"
                r = run_once(over[f], cache, work)
                runs[f].append(r)
                cpu = r.get("cpu_use_evaluate")
                print(f"  {mode} screening {f:3s} run {i + 1}/{args.repeats}: {r['wall_s']:.2f} s "
                      f"wall, CPU use during evaluation "
                      f"{'n/a' if cpu is None else f'{cpu:.2f} cores'} "
                      f"({', '.join(f'{k} {v:.2f}' for k, v in r['phases'].items())})",
                      flush=True)
        for f in flags:
            key = mode if len(flags) == 1 else f"{mode}_screening_{f}"
            results[key] = res = summarise(runs[f])
            last[f] = runs[f][-1]
            print(f"{mode}, screening {f}: wall {C.fmt(res['wall_s'])}"
                  + (f"; CPU use during evaluation {C.fmt(res['cpu_use_evaluate'], 'cores')}"
                     if res["cpu_use_evaluate"] else ""))
            print(f"  phases of the median run [s]: "
                  + ", ".join(f"{k} {v:.2f}" for k, v in res["median_run_phases_s"].items()))
        if len(flags) == 2:
            on, off = (results[f"{mode}_screening_{f}"] for f in ("on", "off"))
            ev = {f: results[f"{mode}_screening_{f}"]["phase_medians_s"].get("evaluate")
                  for f in ("on", "off")}
            results[f"{mode}_screening_speedup"] = {
                "wall": off["wall_s"]["median"] / on["wall_s"]["median"],
                "evaluate": ev["off"] / ev["on"] if ev["on"] else None}
            print(f"  {mode}: screening off / on, median wall "
                  f"{results[f'{mode}_screening_speedup']['wall']:.2f}x, median evaluate phase "
                  f"{ev['off']:.2f} / {ev['on']:.2f} s")
    for f, r in last.items():
        print(f"optimum (screening {f}) {r['best']} E_ac {r['energy_kwh']:.6f} kWh, "
              f"{r['n_feasible']} feasible of {r['n_evaluated']} evaluated; device {r['device']}")
        if r.get("screening"):
            sc = r["screening"]
            print(f"  screening: {sc['evaluation']}, measured max error {sc['max_rel_error']:.2e} "
                  f"on {sc['sample_size']} designs ({sc['max_rel_error_confirmed']:.2e} on all "
                  f"{sc['n_confirmed']} confirmed), bound used {sc['bound']:.2e}")
    same = None
    if len(last) == 2:
        a, b = last["on"], last["off"]
        same = a["best"] == b["best"] and a["energy_kwh"] == b["energy_kwh"]
        print(f"  the same optimum and energy with screening on and off: {same}")
    if args.no_record:
        return
    ref = next(iter(last.values()))
    path = C.record("bench_main", {
        "machine": mach, "overrides": args.overrides, "repeats": args.repeats,
        "command": "python -m evtx_jax.sweep +vehicle=leaf " + " ".join(args.overrides),
        "screening": flags, "results": results, "optimum": ref["best"],
        "energy_kwh": ref["energy_kwh"], "same_optimum_on_off": same,
        "screening_record": {f: r.get("screening") for f, r in last.items()},
        "n_feasible": ref["n_feasible"], "n_evaluated": ref["n_evaluated"]})
    print(f"record appended to {path}")


def against(args, mach) -> None:
    """Today's main command alternated with that of the commit ``args.against``."""
    work = Path(tempfile.mkdtemp(prefix="evtx_bench_main_"))
    tree = work / "old"
    subprocess.run(["git", "-C", str(C.ROOT), "worktree", "add", "--detach", str(tree),
                    args.against], check=True, capture_output=True)
    rev = subprocess.run(["git", "-C", str(tree), "rev-parse", "--short", "HEAD"], check=True,
                         capture_output=True, text=True).stdout.strip()
    head = subprocess.run(["git", "-C", str(C.ROOT), "rev-parse", "--short", "HEAD"],
                          check=True, capture_output=True, text=True).stdout.strip()
    roots = {"new": C.ROOT, "old": tree}
    results = {}
    try:
        for mode in [m for m in args.modes.split(",") if m]:
            runs = {k: [] for k in roots}
            if mode == "warm":
                for k, root in roots.items():
                    run_once(args.overrides, work / f"cache_warm_{k}", work, root)
            for i in range(args.repeats):
                for k, root in (("old", tree), ("new", C.ROOT)):
                    cache = work / (f"cache_warm_{k}" if mode == "warm" else f"cache_{k}_{i}")
                    r = run_once(args.overrides, cache, work, root)
                    runs[k].append(r)
                    print(f"  {mode} {k} ({rev if k == 'old' else head}) run {i + 1}/"
                          f"{args.repeats}: {r['wall_s']:.2f} s wall; optimum {r['best']} "
                          f"{r['energy_kwh']} kWh", flush=True)
            res = {k: summarise(v) for k, v in runs.items()}
            ratio = res["old"]["wall_s"]["median"] / res["new"]["wall_s"]["median"]
            results[mode] = {**res, "speedup": ratio}
            print(f"{mode}: {rev} {C.fmt(res['old']['wall_s'])}; {head} "
                  f"{C.fmt(res['new']['wall_s'])}: {ratio:.2f}x")
            print("  phases of today's median run [s]: " + ", ".join(
                f"{k} {v:.2f}" for k, v in res["new"]["median_run_phases_s"].items()))
    finally:
        subprocess.run(["git", "-C", str(C.ROOT), "worktree", "remove", "--force", str(tree)],
                       capture_output=True)
    if args.no_record:
        return
    path = C.record("bench_main", {
        "machine": mach, "overrides": args.overrides, "repeats": args.repeats,
        "command": "python -m evtx_jax.sweep +vehicle=leaf " + " ".join(args.overrides),
        "against": {"old": rev, "new": head}, "results": results})
    print(f"record appended to {path}")


if __name__ == "__main__":
    main()
