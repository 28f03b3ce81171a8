"""The chunk loop pipelined against one chunk at a time, in one process, interleaved.

    python benchmarks/bench_pipeline.py                       # 2GT, cadc_urban, 3,072 designs
    python benchmarks/bench_pipeline.py --designs 1024 --repeats 2 transmission=fgt

``serial``: what the loop did before (issue 27 item 2): evaluate chunk i, wait for its results,
save its checkpoint, then chunk i + 1. ``pipelined``: :func:`evtx_jax.engine.chunks.run_chunks`
(chunk i + 1 dispatched before chunk i is read; checkpoints saved on a background thread).
Both with a fresh checkpoint directory per run, alternating (serial, pipelined, serial, ...)
after one untimed warm-up of each; measured: wall time and the process's CPU time / wall
(``os.times``: the cores kept busy). The results of both are checked to be identical (bit
for bit). Timings on a shared machine are comparable only within one run of this script.
"""

from __future__ import annotations

import sys
import tempfile
import time
from pathlib import Path

import numpy as np

sys.path.insert(0, str(Path(__file__).resolve().parent))

import _common as C  # noqa: E402


def main(argv=None):
    ap = C.arg_parser(__doc__)
    ap.add_argument("--designs", type=int, default=3072)
    ap.add_argument("--chunk", type=int, default=128)
    args = ap.parse_args(argv)

    from evtx_jax.codesign.problem import DesignResult
    from evtx_jax.engine import chunks
    from evtx_jax.engine.checkpoints import CheckpointStore
    from evtx_jax.studies.common import design_list, problem_and_settings

    cfg = C.compose(["+vehicle=leaf", "transmission=2gt", "cycle=cadc_urban", *args.overrides])
    problem, settings = problem_and_settings(cfg)
    _, designs, _ = design_list([problem], settings)
    designs = np.asarray(designs[:args.designs], np.int32)
    chunk = args.chunk
    fields = tuple(DesignResult.__dataclass_fields__)
    print(C.machine_line(C.machine()), flush=True)
    print(f"{cfg['transmission']['name']} on {problem.cycle.name}: {designs.shape[0]} designs, "
          f"chunks of {chunk}", flush=True)
    chunks.time_compile(problem, designs, chunk)
    work = Path(tempfile.mkdtemp(prefix="evtx_bench_pipeline_"))

    def serial(store):
        out = []
        n_chunks = -(-designs.shape[0] // chunk)
        for i in range(n_chunks):
            res = chunks._run_chunk(problem, designs[i * chunk:(i + 1) * chunk], chunk)
            store.save(i, res)
            out.append(res)
        return out

    def pipelined(store):
        return [res for _, _, res, _ in chunks.run_chunks(problem, designs, chunk, None, store)]

    def once(name, fn, k):
        store = CheckpointStore.open(work / f"{name}_{k}", "bench", designs, chunk,
                                     resume=False, write=True, fields=fields)
        t0, c0 = time.perf_counter(), chunks.cpu_seconds()
        out = fn(store)
        wall = time.perf_counter() - t0
        return out, wall, (chunks.cpu_seconds() - c0) / wall

    modes = {"serial": serial, "pipelined": pipelined}
    ref = {m: once(m, f, "warm")[0] for m, f in modes.items()}     # untimed warm-up
    for a, b in zip(ref["serial"], ref["pipelined"]):
        for key in a:
            assert np.array_equal(a[key], b[key], equal_nan=True), key
    print("results: identical (every field of every chunk)")
    walls = {m: [] for m in modes}
    cpus = {m: [] for m in modes}
    for k in range(args.repeats):
        for m, f in modes.items():
            _, w, c = once(m, f, k)
            walls[m].append(w)
            cpus[m].append(c)
            print(f"  {m:9s} run {k + 1}: {w:6.2f} s wall, CPU use {c:4.2f} cores "
                  f"({designs.shape[0] / w:,.0f} designs/s)", flush=True)
    for m in modes:
        print(f"{m:9s}: wall {C.fmt(C.stats(walls[m]))}, CPU use median "
              f"{float(np.median(cpus[m])):.2f}")
    print(f"speed-up (median wall): {np.median(walls['serial']) / np.median(walls['pipelined']):.3f}x")


if __name__ == "__main__":
    main()
