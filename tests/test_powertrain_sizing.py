"""Whole-powertrain sizing (sizing=motor|powertrain): the config group, the mass closure of a
sized design, a tiny sized sweep (masses add up for every design, the best meets the range
target and its energy per km is an independent evaluation's) and the one-line errors of
infeasible targets."""

import csv
import json
import math
import subprocess
import sys

import equinox as eqx
import jax.numpy as jnp
import numpy as np
import pytest

from evtx_jax.codesign.powertrain_sizing import SizingGrid, sized_problem, sized_rows
from evtx_jax.codesign.problem import evaluate_design
from evtx_jax.config import ConfigError, build_problem, load_settings, set_precision
from evtx_jax.config.sizing import build_sizing_grid, grid_values, sizing_settings
from evtx_jax.studies import run_sweep
from test_sweep import cfg_for, short_cycle

LEAF_MOTOR_KG = 287.0 / (280.0 / 58.0)       # 287 N m at the EM57's 280 N m / 58 kg


def test_grid_forms_and_default():
    assert grid_values("x", [0.8, 1.0]) == (0.8, 1.0)
    assert grid_values("x", {"min": 10.0, "max": 40.0, "count": 4}) == (10.0, 20.0, 30.0, 40.0)
    s = sizing_settings({"mode": "powertrain", "motor_grid": {"min": 0.5, "max": 1.5, "count": 3},
                         "capacities_kwh": [20, 30], "capacity_grid_kwh": {"min": 1, "max": 2,
                                                                           "count": 2}})
    assert s.motor_scales == (0.5, 1.0, 1.5)
    assert s.capacities_kwh == (20.0, 30.0)           # the list wins over its grid
    assert not load_settings(cfg_for(["transmission=fgt"])).sizing.active   # default: none


@pytest.mark.parametrize("block, field, value", [
    ({"mode": "both"}, "sizing.mode", "both"),
    ({"mode": "powertrain", "motor_scales": [1.0, -0.5]}, "sizing.motor_scales", "-0.5"),
    ({"mode": "powertrain", "capacity_grid_kwh": {"min": 30, "max": 20, "count": 3}},
     "sizing.capacity_grid_kwh.max", "20"),
    ({"mode": "powertrain", "motor_grid": {"min": 0.5, "max": 1.5, "count": 0}},
     "sizing.motor_grid.count", "0"),
    ({"mode": "motor", "capacities_kwh": [20, 30]}, "sizing.capacities_kwh", "20"),
    ({"mode": "powertrain", "range_km": -5}, "sizing.range_km", "-5"),
    ({"mode": "powertrain", "range": 5}, "sizing.range", "5"),
])
def test_bad_sizing_values_name_field_and_value(block, field, value):
    with pytest.raises(ConfigError) as e:
        sizing_settings(block)
    msg = str(e.value)
    assert msg.startswith(f"{field}=") and value in msg.split(":")[0], msg


def test_bad_value_on_the_command_line_is_one_line_exit_2(tmp_path):
    r = subprocess.run([sys.executable, "-m", "evtx_jax.sweep", "+vehicle=leaf",
                        "transmission=fgt", "sizing=powertrain", "sizing.range_km=-3",
                        f"hydra.run.dir={tmp_path}"], capture_output=True, text=True,
                       timeout=120)
    assert r.returncode == 2
    lines = [x for x in r.stderr.splitlines() if x.strip()]
    assert lines == ["evtx-jax: error: sizing.range_km=-3: must be in (0, 100000]"], r.stderr


def test_mass_closure_of_a_sized_problem():
    set_precision("float64")
    prob, settings = build_problem(cfg_for(["transmission=fgt", "gearbox=fixed_efficiency",
                                            "sizing=powertrain"]))
    grid = build_sizing_grid(settings, prob)
    # the default glider: 1513 kg less the 21 kWh pack at 14 kg/kWh and the motor
    np.testing.assert_allclose(float(grid.glider_kg), 1513.0 - 14.0 * 21.0 - LEAF_MOTOR_KG,
                               rtol=1e-9)
    # unscaled motor, the car's own capacity: the car's mass back
    p1 = sized_problem(prob, 1.0, 21.0, grid)
    np.testing.assert_allclose(float(p1.vehicle.mass), 1513.0, rtol=1e-12)
    p2 = sized_problem(prob, 1.2, 30.0, grid)
    np.testing.assert_allclose(float(p2.vehicle.mass), float(grid.glider_kg)
                               + 1.2 * LEAF_MOTOR_KG + 14.0 * 30.0, rtol=1e-12)
    np.testing.assert_allclose(float(p2.motor.max_torque), 1.2 * 287.0, rtol=1e-12)
    np.testing.assert_allclose(float(p2.motor.max_power), 1.2 * 80e3, rtol=1e-12)
    rows = sized_rows(np.asarray([[50, 40], [55, 35]]), 3, 2)
    assert rows.shape == (12, 4) and rows[:6, :2].tolist() == [[50, 40]] * 6
    assert rows[:6, 2:].tolist() == [[0, 0], [0, 1], [1, 0], [1, 1], [2, 0], [2, 1]]


SMALL = ["transmission=fgt", "gearbox=fixed_efficiency", "gearbox.mass_kg=15.0",
         "transmission.teeth_step=10", "sizing=powertrain", "sizing.motor_scales=[0.7,1.0,1.3]",
         "sizing.capacities_kwh=[8,16]", "sweep.chunk_size=64", "sweep.plots=false",
         "sizing.min_top_speed_kmh=null"]


def _rows(path):
    with open(path) as fh:
        return list(csv.DictReader(fh))


@pytest.fixture(scope="module")
def cyc(tmp_path_factory):
    return short_cycle(tmp_path_factory.mktemp("cyc"))


@pytest.fixture(scope="module")
def sized_run(cyc, tmp_path_factory):
    out = tmp_path_factory.mktemp("sized")
    s = run_sweep(cfg_for(SMALL + [f"cycle.name={cyc}", "sizing.range_km=60",
                                   "sizing.max_accel_0_100_s=14"]), out)
    return s, _rows(out / "designs.csv")


def test_sized_sweep_masses_add_up_and_best_meets_range(sized_run, cyc):
    s, rows = sized_run
    glider, payload = s["sizing"]["glider_kg"], s["sizing"]["payload_kg"]
    assert len(rows) > 12 and s["n_evaluated"] == 6 * s["n_ratio_designs"]
    for r in rows:
        parts = (glider + payload + float(r["motor_mass_kg"]) + float(r["battery_mass_kg"])
                 + float(r["gearbox_mass_kg"]))
        assert abs(float(r["total_mass_kg"]) - parts) < 2e-3, r     # 4 decimals printed
        np.testing.assert_allclose(float(r["battery_mass_kg"]), 14.0 * float(r["battery_kwh"]),
                                   rtol=1e-6)
        np.testing.assert_allclose(float(r["motor_mass_kg"]),
                                   float(r["motor_scale"]) * LEAF_MOTOR_KG, rtol=1e-6)
        cost = float(r["cost_usd"])
        assert not math.isnan(cost) and (math.isinf(cost) == (r["meets_all"] == "0"))
        ok = (float(r["range_km"]) >= 60.0) == (r["meets_range"] == "1")
        assert ok and ((float(r["accel_0_100_s"]) <= 14.0) == (r["meets_accel_0_100"] == "1"))
    b = s["best"]["sizing"]
    m = b["masses_kg"]
    np.testing.assert_allclose(m["total"], m["glider"] + m["payload"] + m["motor"]
                               + m["battery"] + m["gearbox"], rtol=1e-6)
    assert b["range_km"] >= 60.0 and all(b["meets"].values())
    # the best is the lowest energy per km of the designs meeting every target
    feas = [float(r["battery_wh_per_km"]) for r in rows if r["meets_all"] == "1"]
    np.testing.assert_allclose(b["energy_wh_per_km"], min(feas), rtol=1e-5)
    # its energy per km is an independent evaluation's: the motor scaled, the mass closed
    prob, _ = build_problem(cfg_for(SMALL + [f"cycle.name={cyc}"]))
    t = s["best"]["teeth"]
    from evtx_jax.codesign.relaxed import apply_parameters

    p = apply_parameters(prob, {"motor_scale": b["motor_scale"]})
    p = eqx.tree_at(lambda q: q.vehicle.mass, p, jnp.asarray(m["total"] - m["gearbox"]))
    r = evaluate_design(p, jnp.asarray(t["gears"] + [t["final_drive"]]))
    wh = float(r.battery_energy) / 3600.0 / (float(prob.cycle.distance_m) / 1000.0)
    np.testing.assert_allclose(b["energy_wh_per_km"], wh, rtol=1e-9)
    np.testing.assert_allclose(b["range_km"], 1000.0 * b["battery_kwh"] / wh, rtol=1e-9)


def test_infeasible_range_names_it_and_the_best_reached(cyc, tmp_path):
    with pytest.raises(ConfigError) as e:
        run_sweep(cfg_for(SMALL + [f"cycle.name={cyc}", "sizing.range_km=5000"]), tmp_path)
    best = max(float(r["range_km"]) for r in _rows(tmp_path / "designs.csv"))
    msg = str(e.value)
    assert msg.startswith("sizing.range_km=5000: no design in the grid reaches it"), msg
    assert f"the best reaches {best:.1f} km" in msg, (msg, best)


def test_infeasible_acceleration_names_it_and_the_best_reached(cyc, tmp_path):
    with pytest.raises(ConfigError) as e:
        run_sweep(cfg_for(SMALL + [f"cycle.name={cyc}", "sizing.max_accel_0_100_s=2",
                                   "sizing.range_km=null"]),
                  tmp_path)
    best = min(float(r["accel_0_100_s"]) for r in _rows(tmp_path / "designs.csv"))
    msg = str(e.value)
    assert msg.startswith("sizing.max_accel_0_100_s=2: no motor in the grid meets it"), msg
    assert f"the best design reaches {best:.3f} s" in msg, (msg, best)


def test_sized_checkpoints_resume_identically_and_never_mix(cyc, tmp_path):
    """A second run reads every chunk from its checkpoints and writes the same designs file;
    another grid (same shapes) is another fingerprint: its directory is refused, not mixed."""
    over = SMALL + [f"cycle.name={cyc}", "sizing.range_km=60"]
    run_sweep(cfg_for(over), tmp_path)
    first = (tmp_path / "designs.csv").read_bytes()
    assert list((tmp_path / "checkpoints").glob("*"))
    run_sweep(cfg_for(over), tmp_path)
    assert (tmp_path / "designs.csv").read_bytes() == first
    other = [o if not o.startswith("sizing.capacities_kwh") else "sizing.capacities_kwh=[9,16]"
             for o in over]
    from evtx_jax.engine.checkpoints import CheckpointMismatch

    with pytest.raises((CheckpointMismatch, ConfigError)):
        run_sweep(cfg_for(other), tmp_path)


def test_sized_fronts_are_non_dominated_with_a_knee_on_them(sized_run):
    """The cost-energy and energy-acceleration fronts of the designs meeting every target:
    no such design dominates a front point, and the knee is one of them."""
    s, rows = sized_run
    ok = [r for r in rows if r["meets_all"] == "1"]
    for name, (xc, yc) in {"cost_energy": ("battery_wh_per_km", "cost_usd"),
                           "energy_accel": ("accel_0_100_s", "battery_wh_per_km")}.items():
        block = s["sizing"]["pareto"][name]
        assert block["n_designs"] >= 1
        pts = np.asarray([[float(r[xc]), float(r[yc])] for r in ok])
        knee = block["knee"]
        kx, ky = knee[xc], knee[yc]
        # nothing strictly better in both, nor better in one and equal in the other
        dom = ((pts[:, 0] <= kx * (1 + 1e-6)) & (pts[:, 1] <= ky * (1 + 1e-6))
               & ((pts[:, 0] < kx * (1 - 1e-6)) | (pts[:, 1] < ky * (1 - 1e-6))))
        assert not dom.any(), (name, knee)


@pytest.mark.explorer
def test_sized_sweep_writes_its_explorer_with_the_best_sizes_panels(cyc, tmp_path):
    """A sizing run writes explorer.html like every sweep; its precomputed panels are of the
    rows with the best design's motor and battery (the problem they are computed with), the
    optimum's loss split goes into the summary, the page is named last."""
    import numpy as np

    from evtx_jax.explore.detail import DETAIL_FILE, read_detail

    out = tmp_path / "sized"
    s = run_sweep(cfg_for(SMALL + [f"cycle.name={cyc}", "sizing.range_km=60",
                                   "sizing.max_accel_0_100_s=14"]), out)
    assert s["explorer"] == "explorer.html" and (out / "explorer.html").is_file()
    assert json.loads((out / "summary.json").read_text())["explorer"] == "explorer.html"
    loss = s["best"]["loss_energy_kwh"]
    assert loss and all(np.isfinite(v) and v >= 0.0 for v in loss.values())
    d = read_detail(out / DETAIL_FILE)
    best = s["best"]["teeth"]
    np.testing.assert_array_equal(np.asarray(d["teeth"])[0],
                                  list(best["gears"]) + [best["final_drive"]])
