"""The command-line entry points end to end (subprocesses: the float32 default path)."""

import csv
import json
import os
import subprocess
import sys
from pathlib import Path

import numpy as np
import pytest

from evtx_jax import reference
from evtx_jax.config import compose

ROOT = Path(__file__).resolve().parents[1]


def short_cycle(tmp_path):
    # 40 s: launch, cruise at 50 km/h, brake
    v = np.concatenate([np.linspace(0, 50, 11), np.full(20, 50.0), np.linspace(50, 0, 10)[1:]])
    p = tmp_path / "short.csv"
    p.write_text("time_s,speed_kmh\n" + "\n".join(f"{i},{x:.3f}" for i, x in enumerate(v)) + "\n")
    return p


def run(args, tmp_path, check=True):
    env = dict(os.environ, JAX_PLATFORMS="cpu")
    env.pop("JAX_ENABLE_X64", None)
    r = subprocess.run([sys.executable, "-m", *args], cwd=tmp_path, capture_output=True,
                       text=True, env=env, timeout=600)
    if check and r.returncode != 0:
        raise AssertionError(r.stdout + r.stderr)
    return r


def test_sweep_fgt_fixed_efficiency_writes_contract(tmp_path):
    cyc = short_cycle(tmp_path)
    out = tmp_path / "run"
    r = run(["evtx_jax.sweep", "+vehicle=leaf", "transmission=fgt", "gearbox=fixed_efficiency",
             f"cycle.name={cyc}", f"hydra.run.dir={out}", "sweep.chunk_size=512"], tmp_path)
    s = json.loads((out / "summary.json").read_text())
    # the default sweep writes the explorer (sweep.explorer=true) and names it in its last line
    assert s["explorer"] == "explorer.html" and (out / "explorer.html").stat().st_size > 1e6
    assert r.stdout.strip().splitlines()[-1].startswith(f"  explorer: {out / 'explorer.html'}")
    assert set(s["best"]["loss_energy_kwh"]) == {"fixed_efficiency", "motor", "inverter",
                                                 "battery"}
    for k in ("vehicle", "cycle", "transmission", "gearbox_model", "n_candidates", "n_feasible",
              "best", "timing_s", "device"):
        assert k in s
    assert s["transmission"] == "fgt" and s["gearbox_model"] == "fixed_efficiency"
    assert s["n_candidates"] == 69 * 69
    b = s["best"]
    for k in ("teeth", "ratios", "energy_kwh", "battery_energy_kwh", "battery_wh_per_km",
              "distance_km", "gearbox_mass_kg", "n_shifts"):
        assert k in b
    assert set(b["teeth"]) == {"pinion", "gears", "final_drive"}
    assert b["teeth"]["pinion"] == 17 and len(b["teeth"]["gears"]) == 1
    assert set(s["timing_s"]) == {"total", "compile", "evaluate", "cpu_use_evaluate", "phases"}
    assert 0 < s["timing_s"]["cpu_use_evaluate"] < (os.cpu_count() or 1) + 0.5
    ph = s["timing_s"]["phases"]
    assert set(ph) == {"problem", "prefilter", "compile", "evaluate", "best_design", "outputs",
                       "figures", "explorer"}
    assert all(v >= 0 for v in ph.values())
    assert sum(ph.values()) <= s["timing_s"]["total"] * (1 + 1e-9)
    assert 0 < b["energy_kwh"] < b["battery_energy_kwh"]
    rows = (out / "designs.csv").read_text().strip().splitlines()
    assert len(rows) - 1 == s["n_feasible"]
    assert (out / "design_space.png").stat().st_size > 10_000
    assert (out / "efficiency_maps.png").stat().st_size > 10_000
    # every design's energy, the feasible count and the optimum against the float64 reference
    # (one design at a time, its own loops; the CLI runs in float32)
    ref_cfg = compose(["+vehicle=leaf", "transmission=fgt", "gearbox=fixed_efficiency",
                       f"cycle.name={cyc}"])
    rp = reference.reference_problem(ref_cfg)
    ref = reference.reference_sweep(rp)
    assert s["n_feasible"] == int(ref["feasible"].sum()) > 100
    ref_e = {tuple(d): e for d, e in zip(ref["designs"].tolist(), ref["energy_j"])}
    table = list(csv.DictReader(rows))
    got = np.array([float(r["energy_kwh"]) for r in table])
    want = np.array([ref_e[(int(r["k_1"]), int(r["k_fd"]))] / 3.6e6 for r in table])
    np.testing.assert_allclose(got, want, rtol=2e-5)
    best_ref = ref["best_energy_j"] / 3.6e6
    assert b["energy_kwh"] == pytest.approx(best_ref, rel=2e-5)
    # short_cycle by hand: launch 0 -> 50 km/h in 10 s, 20 s at 50 km/h, brake to 0 in 9 s
    assert b["distance_km"] == pytest.approx((10 * 25 + 20 * 50 + 9 * 25) / 3600, rel=1e-6)  # float32


def test_evaluate_baseline_and_teeth_override(tmp_path):
    cyc = short_cycle(tmp_path)
    out = tmp_path / "ev"
    run(["evtx_jax.evaluate", "+vehicle=leaf", "transmission=fgt", "gearbox=fixed_efficiency",
         "design=leaf_baseline", f"cycle.name={cyc}", f"hydra.run.dir={out}"], tmp_path)
    s = json.loads((out / "summary.json").read_text())
    # a given design is the summary's "design" block, not a "best"
    assert "best" not in s
    assert s["design"]["teeth"] == {"pinion": 17, "gears": [31], "final_drive": 74}
    head = (out / "timeseries.csv").read_text().splitlines()[0].split(",")
    for col in ("time_s", "speed_kmh", "p_req_w", "motor_speed_rpm", "motor_torque_nm",
                "gearbox_loss_w", "p_ac_w"):
        assert col in head
    out2 = tmp_path / "ev2"
    run(["evtx_jax.evaluate", "+vehicle=leaf", "transmission=fgt", "gearbox=fixed_efficiency",
         "design.gear_teeth=[40]", "design.final_drive_teeth=50", "vehicle.mass_kg=1600",
         f"cycle.name={cyc}", f"hydra.run.dir={out2}"], tmp_path)
    s2 = json.loads((out2 / "summary.json").read_text())
    # the energies of both designs against the float64 reference, each with its own car
    base = ["+vehicle=leaf", "transmission=fgt", "gearbox=fixed_efficiency", f"cycle.name={cyc}"]
    for summary, teeth, extra in ((s, [31, 74], []), (s2, [40, 50], ["vehicle.mass_kg=1600"])):
        r = reference.reference_evaluate(compose(base + extra), teeth)
        assert summary["design"]["energy_kwh"] == pytest.approx(r["energy_j"] / 3.6e6, rel=2e-5)
    # the heavier car with the shorter overall ratio needs more energy on this launch
    assert s2["design"]["energy_kwh"] > s["design"]["energy_kwh"]


@pytest.mark.parametrize("args, words", [
    (["evtx_jax.sweep", "transmission=fgt", "gearbox=fixed_efficiency"], ["+vehicle=leaf"]),
    (["evtx_jax.sweep", "+vehicle=leaf", "vehicle.mass_kg=-3", "gearbox=fixed_efficiency"],
     ["vehicle.mass_kg", "-3"]),
    (["evtx_jax.sweep", "+vehicle=leaf", "gearbox=fixed_efficiency", "transmission.ratio_max=1.2",
      "constraints.max_inclination_deg=30"], ["no design"]),
    (["evtx_jax.sweep", "+vehicle=leaf", "gearbox=fixed_efficiency", "cycle.name=/nonexistent.csv"],
     ["/nonexistent.csv"]),
])
def test_bad_input_stops_with_clear_message(tmp_path, args, words):
    r = run(args + [f"hydra.run.dir={tmp_path / 'x'}"], tmp_path, check=False)
    assert r.returncode == 2, r.stdout + r.stderr
    for w in words:
        assert w in r.stderr
    assert "Traceback" not in r.stderr


def test_fast_exit_flushes_logs_and_streams(tmp_path):
    """``fast_exit`` leaves without the interpreter's teardown but after the log file and
    the standard streams are flushed; ``EVTX_JAX_FAST_EXIT=0`` keeps the normal exit."""
    import subprocess
    import sys

    log = tmp_path / "job.log"
    code = ("import logging, sys; from evtx_jax.cli.errors import fast_exit;"
            f"logging.basicConfig(filename={str(log)!r}, level=logging.INFO);"
            "logging.info('last line'); sys.stdout.write('unflushed'); fast_exit(3);"
            "print('after')")
    p = subprocess.run([sys.executable, "-c", code], capture_output=True, text=True)
    assert p.returncode == 3 and p.stdout == "unflushed"
    assert log.read_text().strip().endswith("last line")
    env = dict(__import__("os").environ, EVTX_JAX_FAST_EXIT="0")
    p = subprocess.run([sys.executable, "-c", code], capture_output=True, text=True, env=env)
    assert p.returncode == 0 and p.stdout == "unflushedafter\n"


def test_sweep_log_gets_the_run_lines_once(tmp_path):
    """<run dir>/sweep.log (Hydra's job log file, 0 bytes before) gets the settings line, the
    progress lines (a pipe: one every ~10 %), the result and the phases with their times; the
    console does not get them twice."""
    cyc = short_cycle(tmp_path)
    out = tmp_path / "run"
    r = run(["evtx_jax.sweep", "+vehicle=leaf", "transmission=fgt", "gearbox=fixed_efficiency",
             f"cycle.name={cyc}", f"hydra.run.dir={out}", "sweep.chunk_size=256",
             "sweep.plots=false", "sweep.explorer=false"], tmp_path)
    log = (out / "sweep.log").read_text()
    s = json.loads((out / "summary.json").read_text())
    g = s["best"]["teeth"]
    assert "evtx-jax sweep: fgt on short" in log               # the settings
    best = f"best: gears {g['gears'][0]}/{g['pinion']}, final drive {g['final_drive']}/"
    assert best in log and best in r.stdout                     # the result, as printed
    assert f"E_ac = {s['best']['energy_kwh']:.4f} kWh" in log
    ph = next(ln for ln in log.splitlines() if "phases: " in ln)
    for name in ("prefilter", "compile", "evaluate", "best_design", "outputs"):
        assert f"{name} " in ph
    assert f"evaluate {s['timing_s']['phases']['evaluate']:.3f} s" in ph
    # the CPU use is in cores, not seconds
    assert f"cpu_use_evaluate {s['timing_s']['cpu_use_evaluate']:.3f} cores" in ph
    assert "designs (100 %)" in log and "\r" not in log
    # the console: every line once (Hydra's console handler does not repeat them)
    console = r.stdout + r.stderr
    assert console.count(best) == 1 and "phases: " not in console
    assert console.count("evtx-jax sweep: fgt") == 1
