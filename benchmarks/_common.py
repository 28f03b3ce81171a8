"""Shared helpers of the benchmark scripts: config composition, timing statistics,
machine description and the JSON result records (benchmarks/results/*.jsonl)."""

from __future__ import annotations

import datetime as _dt
import json
import math
import os
import platform
import resource
import statistics
import sys
import time
from pathlib import Path

ROOT = Path(__file__).resolve().parent.parent
RESULTS = Path(__file__).resolve().parent / "results"


def compose(overrides: list[str]) -> dict:
    """The composed ``sweep`` config as a plain dict (``+vehicle=leaf`` added if absent;
    :func:`evtx_jax.config.compose` does the composing)."""
    from evtx_jax.config import compose as compose_config

    ov = list(overrides)
    if not any(o.lstrip("+").startswith("vehicle") for o in ov):
        ov = ["+vehicle=leaf"] + ov
    return compose_config(ov)


def arg_parser(doc: str, overrides_help: str = "config overrides", repeats: int = 3,
               repeats_help: str = "timed runs (median)", record: bool = False):
    """The benchmark scripts' common arguments: Hydra ``overrides``, ``--repeats`` and, for
    the scripts that record, ``--no-record``; the script adds its own."""
    import argparse

    ap = argparse.ArgumentParser(description=doc,
                                 formatter_class=argparse.RawDescriptionHelpFormatter)
    ap.add_argument("overrides", nargs="*", help=overrides_help)
    ap.add_argument("--repeats", type=int, default=repeats, help=repeats_help)
    if record:
        ap.add_argument("--no-record", action="store_true",
                        help="print only (a loaded machine: no record)")
    return ap


def stats(samples: list[float]) -> dict:
    return {"median": statistics.median(samples), "min": min(samples), "max": max(samples),
            "n": len(samples), "samples": list(samples)}


def fmt(s: dict, unit: str = "s") -> str:
    return f"median {s['median']:.4g} {unit} (min {s['min']:.4g}, max {s['max']:.4g}, n={s['n']})"


def timed(fn, *args, **kwargs):
    t0 = time.perf_counter()
    out = fn(*args, **kwargs)
    return out, time.perf_counter() - t0


def peak_rss_mib() -> float:
    """Peak resident set size of this process [MiB] (getrusage: KiB on Linux)."""
    r = resource.getrusage(resource.RUSAGE_SELF).ru_maxrss
    return r / 1024.0 if sys.platform != "darwin" else r / 2 ** 20


def _cpu_model() -> str:
    try:
        for line in Path("/proc/cpuinfo").read_text().splitlines():
            if line.startswith("model name"):
                return line.split(":", 1)[1].strip()
    except OSError:
        pass
    return platform.processor() or "unknown"


def machine() -> dict:
    import jax

    d = jax.devices()[0]
    try:
        load = os.getloadavg()
    except OSError:
        load = None
    return {
        "host": platform.node(), "platform": platform.platform(), "cpu": _cpu_model(),
        "cpu_count": os.cpu_count(),
        "affinity_cpus": len(os.sched_getaffinity(0)) if hasattr(os, "sched_getaffinity") else None,
        "load_avg_at_start": load, "python": platform.python_version(),
        "jax": jax.__version__, "backend": jax.default_backend(),
        "device": f"{d.platform}:{getattr(d, 'device_kind', d.platform)}",
        "n_devices": len(jax.devices()),
    }


def machine_line(m: dict) -> str:
    la = m.get("load_avg_at_start")
    la = f", load {la[0]:.1f}" if la else ""
    return (f"machine: {m['cpu']} x{m['cpu_count']} ({m['backend']} backend, {m['device']}, "
            f"jax {m['jax']}{la})")


def _clean(x):
    if isinstance(x, float) and not math.isfinite(x):
        return None
    if isinstance(x, dict):
        return {k: _clean(v) for k, v in x.items()}
    if isinstance(x, (list, tuple)):
        return [_clean(v) for v in x]
    if hasattr(x, "tolist"):
        return _clean(x.tolist())
    return x


def record(name: str, payload: dict) -> Path:
    """Append one JSON record to ``benchmarks/results/<name>.jsonl``."""
    RESULTS.mkdir(parents=True, exist_ok=True)
    rec = {"benchmark": name, "timestamp": _dt.datetime.now().isoformat(timespec="seconds"),
           "argv": sys.argv[1:], **payload}
    path = RESULTS / f"{name}.jsonl"
    with open(path, "a") as fh:
        fh.write(json.dumps(_clean(rec)) + "\n")
    return path
