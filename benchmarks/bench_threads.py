"""XLA:CPU's intra-op threads and the two-device layout, interleaved in one run.

    python benchmarks/bench_threads.py                       # 2GT, cadc_urban, 2,048 designs
    python benchmarks/bench_threads.py --designs 1024 --repeats 3 transmission=fgt

Each layout is a fresh process (``XLA_FLAGS`` is read when JAX starts) that evaluates the same
designs through the chunk loop (:func:`evtx_jax.engine.chunks.evaluate_designs`, the sweep's
kernel, compiled and warmed first) and reports the wall time and the CPU use (process CPU
time / wall) of the evaluation. The layouts, alternated (a, b, c, d, a, b, ...):

* ``default``: XLA's default (Eigen's thread pool for the intra-op parallelism, one device);
* ``one_thread``: ``--xla_cpu_multi_thread_eigen=false intra_op_parallelism_threads=1``;
* ``two_devices``: ``--xla_force_host_platform_device_count=2``: every chunk sharded over two
  CPU devices along the design axis (the engine's multi-device path);
* ``two_devices_one_thread``: both.

Printed: per run and the medians, the ratio to ``default``, the machine. The results of the
layouts are checked to be the same (max relative energy difference). Nothing is recorded:
timings on a shared machine are comparable only within one run of this script.
"""

from __future__ import annotations

import argparse
import json
import os
import statistics
import subprocess
import sys
import time
from pathlib import Path

sys.path.insert(0, str(Path(__file__).resolve().parent))

import _common as C  # noqa: E402

LAYOUTS = {
    "default": "",
    "one_thread": "--xla_cpu_multi_thread_eigen=false intra_op_parallelism_threads=1",
    "two_devices": "--xla_force_host_platform_device_count=2",
    "two_devices_one_thread": ("--xla_force_host_platform_device_count=2 "
                               "--xla_cpu_multi_thread_eigen=false "
                               "intra_op_parallelism_threads=1"),
}


def worker(args) -> None:
    import jax
    import numpy as np

    from evtx_jax.engine import chunks, kernels
    from evtx_jax.studies.common import design_list, problem_and_settings

    kernels.enable_compile_cache(True)     # the repeats load their compilations

    cfg = C.compose(["+vehicle=leaf", "transmission=2gt", "cycle=cadc_urban", *args.overrides])
    problem, settings = problem_and_settings(cfg)
    _, designs, _ = design_list([problem], settings)
    designs = np.asarray(designs[:args.designs], np.int32)
    chunks.time_compile(problem, designs, args.chunk)
    chunks.evaluate_designs(problem, designs[:2 * args.chunk], chunk_size=args.chunk)
    c0, t0 = chunks.cpu_seconds(), time.perf_counter()
    res = chunks.evaluate_designs(problem, designs, chunk_size=args.chunk)
    wall = time.perf_counter() - t0
    cpu = (chunks.cpu_seconds() - c0) / wall
    print(json.dumps({"wall_s": wall, "cpu_use": cpu, "n": int(designs.shape[0]),
                      "devices": jax.device_count(),
                      "energy": np.asarray(res.energy, float).tolist()}))


def main(argv=None):
    ap = C.arg_parser(__doc__)
    ap.add_argument("--designs", type=int, default=2048)
    ap.add_argument("--chunk", type=int, default=128)
    ap.add_argument("--layouts", default=",".join(LAYOUTS))
    ap.add_argument("--worker", action="store_true", help=argparse.SUPPRESS)
    args = ap.parse_args(argv)
    if args.worker:
        return worker(args)
    import numpy as np

    print(C.machine_line(C.machine()), flush=True)
    layouts = [x for x in args.layouts.split(",") if x]
    cmd = [sys.executable, __file__, "--worker", "--designs", str(args.designs),
           "--chunk", str(args.chunk), *args.overrides]
    out = {x: [] for x in layouts}
    energy = {}
    for k in range(args.repeats):
        for x in layouts:
            flags = " ".join(f for f in (os.environ.get("XLA_FLAGS", ""), LAYOUTS[x]) if f)
            env = dict(os.environ, XLA_FLAGS=flags,
                       PYTHONPATH=os.pathsep.join([str(C.ROOT), os.environ.get("PYTHONPATH", "")]))
            p = subprocess.run(cmd, env=env, capture_output=True, text=True)
            if p.returncode != 0:
                raise SystemExit(f"bench_threads: {x} failed:\n{p.stderr[-3000:]}")
            r = json.loads(p.stdout.strip().splitlines()[-1])
            energy[x] = np.asarray(r.pop("energy"), float)
            out[x].append(r)
            print(f"  run {k + 1} {x:24s}: {r['wall_s']:.3f} s, {r['n'] / r['wall_s']:,.0f} "
                  f"designs/s, CPU use {r['cpu_use']:.2f} cores ({r['devices']} device(s))",
                  flush=True)
    base = statistics.median(r["wall_s"] for r in out[layouts[0]])
    e0 = energy[layouts[0]]
    f0 = np.isfinite(e0)
    for x in layouts:
        w = statistics.median(r["wall_s"] for r in out[x])
        c = statistics.median(r["cpu_use"] for r in out[x])
        e = energy[x]
        same = bool(np.array_equal(np.isfinite(e), f0))
        err = float(np.max(np.abs(e[f0] - e0[f0]) / e0[f0])) if f0.any() else 0.0
        print(f"{x:24s}: median {w:.3f} s ({w / out[x][0]['n'] * 1e3:.3f} ms per design), "
              f"CPU use {c:.2f} cores, {base / w:.2f}x against {layouts[0]}; results: same "
              f"feasible set {same}, max relative energy difference {err:.1e}")


if __name__ == "__main__":
    main()
