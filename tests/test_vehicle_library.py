"""The vehicle library (conf/vehicle/, evtx_jax/data/vehicles/): every car composes with its
motor and its production ratio, its numbers are the cited files' numbers, and the performance
requirements act as constraints (issue 25, items 3-5)."""

import csv
import json
from pathlib import Path

import numpy as np
import pytest
import yaml

from evtx_jax.config import (build_design, build_performance, build_problem, compose,
                             to_container)
from evtx_jax.studies import run_evaluate, run_sweep
from evtx_jax.codesign.requirements import performance_columns

ROOT = Path(__file__).resolve().parents[1]
DATA = ROOT / "evtx_jax" / "data" / "vehicles"
CARS = ("leaf", "id3", "model3", "zoe")
# the production single-speed ratios the baselines stand for (conf/design/<car>_baseline.yaml):
# Leaf paper Table 3 (31/17 x 74/17), ID.3 11.53, Model 3 9.03 (Tesla owner's manual), Zoe 9.3
PRODUCTION_RATIO = {"leaf": 31 * 74 / 289, "id3": 11.53, "model3": 9.03, "zoe": 9.3}
FAST = ["gearbox=fixed_efficiency", "cycle=cadc_urban", "sweep.plots=false",
        "sweep.progress=false"]


def car_yaml(car):
    return yaml.safe_load((ROOT / "conf" / "vehicle" / f"{car}.yaml").read_text())


def test_the_library_is_the_four_cars():
    assert sorted(p.stem for p in (ROOT / "conf" / "vehicle").glob("*.yaml")) == sorted(CARS)


@pytest.mark.parametrize("car", CARS)
def test_every_car_composes_with_its_motor_and_its_baseline_ratio(car):
    c = compose([f"+vehicle={car}", f"design={car}_baseline"], "evaluate")
    problem, settings = build_problem(c)
    teeth = build_design(settings, problem)
    c = to_container(settings)
    ratio = teeth[0] * teeth[-1] / problem.pinion_teeth ** 2
    assert ratio == pytest.approx(PRODUCTION_RATIO[car], rel=2e-4)     # the stated residuals
    assert c["vehicle"]["name"] == car_yaml(car)["name"]
    if car != "leaf":     # the car's own motor (its defaults list): the scalable model, sized
        m = yaml.safe_load((ROOT / "conf" / "motor" / f"{car}.yaml").read_text())
        assert c["motor"]["name"] == "scalable"
        assert float(problem.motor.max_torque) == pytest.approx(m["rated_torque_nm"])
        assert float(problem.motor.max_power) == pytest.approx(m["rated_power_kw"] * 1e3)
        assert float(problem.motor.max_speed) == pytest.approx(m["max_speed_rpm"] * np.pi / 30)


def test_a_motor_on_the_command_line_wins_over_the_cars():
    c = compose(["+vehicle=id3", "motor=leaf2012"])
    assert c["motor"]["name"] == "leaf2012" and c["motor"]["max_torque_nm"] == 287
    assert compose(["+vehicle=id3"])["motor"]["rated_torque_nm"] == 310


@pytest.mark.parametrize("car, tum", [("id3", "tum_conf_vehicle_ID3.json"),
                                      ("model3", "tum_conf_vehicle_Tesla3.json")])
def test_tum_cars_carry_the_tum_numbers(car, tum):
    """The body and requirement data are the TUM files' (copied unchanged, Apache-2.0)."""
    j = json.loads((DATA / tum).read_text())
    v = car_yaml(car)
    m = yaml.safe_load((ROOT / "conf" / "motor" / f"{car}.yaml").read_text())
    assert v["mass_kg"] == j["mass_total"]
    assert v["drag_coefficient"] == j["cw_air"]
    assert v["frontal_area_m2"] == j["frontal_area"]
    assert v["rolling_resistance"] == j["tire_roll_resistance"]
    assert v["wheel_radius_m"] == j["tire_radius"]
    assert v["air_density_kgm3"] == j["air_density"]
    assert m["auxiliary_power_w"] == j["drain_auxiliaries"]
    assert v["published_top_speed_kmh"] == j["maximum_speed"]
    assert j["corner_speed_acc_cycle"] == 100
    assert v["published_accel_0_100_s"] == j["zero_to_corner_speed_in_s"]


def _fastsim(name):
    with open(DATA / name, newline="") as fh:
        rows = list(csv.reader(fh))
    return {r[1]: r[2] for r in rows if len(r) > 2}


@pytest.mark.parametrize("car, file, mass", [
    ("zoe", "fastsim_2022_Renault_Zoe_ZE50_R135.csv", True),
    ("id3", "fastsim_2021_Cupra_Born.csv", False),
    ("model3", "fastsim_2022_Tesla_Model_3_RWD.csv", False)])
def test_fastsim_numbers_are_the_fastsim_files(car, file, mass):
    f = _fastsim(file)
    v = car_yaml(car)
    assert v["cg_height_m"] == abs(float(f["vehCgM"]))
    assert v["driven_axle_load_share"] == float(f["driveAxleWeightFrac"])
    assert v["wheelbase_m"] == float(f["wheelBaseM"])
    assert v["driven_axle"] == ("rear" if float(f["vehCgM"]) < 0 else "front")  # FASTSim: < 0 = RWD
    # wheel inertia: FASTSim's J per wheel = k m_w r_w^2 (k = 1/2)
    r = v["wheel_radius_m"]
    j_fastsim = float(f["wheelInertiaKgM2"])
    assert 0.5 * v["wheel_mass_kg"] * r ** 2 == pytest.approx(j_fastsim, rel=2e-3)
    if mass:
        assert v["mass_kg"] == float(f["vehOverrideKg"])
        assert v["drag_coefficient"] == float(f["dragCoef"])
        assert v["frontal_area_m2"] == float(f["frontalAreaM2"])
        assert v["rolling_resistance"] == float(f["wheelRrCoef"])
        assert v["wheel_radius_m"] == float(f["wheelRadiusM"])


def test_provenance_and_licences_are_shipped():
    prov = (DATA / "PROVENANCE.md").read_text()
    for f in DATA.iterdir():
        if f.name != "PROVENANCE.md" and not f.name.startswith(("LICENSE", "NOTICE")):
            assert f"`{f.name}`" in prov, f.name
    assert "Apache License" in (DATA / "LICENSE-TUMFTM-Apache-2.0.txt").read_text()
    assert "Apache License" in (DATA / "LICENSE-FASTSim-Apache-2.0.txt").read_text()


@pytest.mark.slow
def test_baselines_accelerate_in_the_published_order_and_magnitude():
    """0-100 km/h of each baseline (with its gearbox mass 0, eta 0.97): the published order
    Model 3 (5.7 s) < ID.3 (7.3 s) < Zoe (9.5 s) < Leaf (11.9 s), each within 20 % of the
    published time (the per-car residuals and their causes: docs/results.md)."""
    times = {}
    for car in CARS:
        c = compose([f"+vehicle={car}", f"design={car}_baseline"] + FAST[:2], "evaluate")
        problem, settings = build_problem(c)
        teeth = build_design(settings, problem)
        c = to_container(settings)
        cols = performance_columns(problem, build_performance(settings, problem), teeth[None],
                                   block=1)
        times[car] = float(cols["accel_0_100_s"][0])
        pub = c["vehicle"]["published_accel_0_100_s"]
        assert abs(times[car] / pub - 1.0) < 0.20, (car, times[car], pub)
    assert times["model3"] < times["id3"] < times["zoe"] < times["leaf"]


def test_performance_columns_do_not_depend_on_a_designs_place_in_the_block():
    """The sweep computes the performance columns of several chunks in one padded block
    (``pad=True``): a design's values are bit for bit the same wherever it sits in the
    block and whatever the other rows are (a shard, a resumed run and the single run group
    their chunks differently)."""
    c = compose(["+vehicle=leaf", "transmission=2gt"] + FAST[:2])
    problem, settings = build_problem(c)
    ps = build_performance(settings, problem)
    rng = np.random.default_rng(3)
    k = rng.integers(20, 80, size=(150, 3))
    k[:, :2] = np.sort(k[:, :2], axis=1)[:, ::-1]
    mass = rng.uniform(15.0, 30.0, 150)
    full = performance_columns(problem, ps, k, mass, block=64, pad=True)
    perm = rng.permutation(150)
    moved = performance_columns(problem, ps, k[perm], mass[perm], block=64, pad=True)
    part = performance_columns(problem, ps, k[:10], mass[:10], block=64, pad=True)
    for name, v in full.items():
        assert np.array_equal(v[perm], moved[name], equal_nan=True), name
        assert np.array_equal(v[:10], part[name], equal_nan=True), name
    assert np.isfinite(full["accel_0_100_s"]).any()


def _rows(path):
    with open(path, newline="") as fh:
        return list(csv.DictReader(fh))


@pytest.mark.slow
def test_acceleration_constraint_binds_and_its_prefilter_is_lossless(tmp_path):
    """A stricter 0-100 limit removes designs, every remaining one meets it, the best changes
    to a faster one; the lossless bound before the evaluation drops no design the exact check
    after it would keep (same rows with sweep.prefilter=false)."""
    base = ["+vehicle=id3", "transmission=fgt", "transmission.teeth_step=3",
            "sweep.chunk_size=32"] + FAST
    free = run_sweep(compose(base), tmp_path / "free")
    rows = _rows(tmp_path / "free" / "designs.csv")
    t_free = np.array([float(r["accel_0_100_s"]) for r in rows])
    limit = float(np.round(np.median(t_free), 1))
    assert free["best"]["performance"]["accel_0_100_s"] > limit      # the constraint binds
    tight = run_sweep(compose(base + [f"constraints.max_accel_0_100_s={limit}"]),
                      tmp_path / "tight")
    rows_t = _rows(tmp_path / "tight" / "designs.csv")
    assert 0 < len(rows_t) < len(rows)
    assert all(float(r["accel_0_100_s"]) <= limit for r in rows_t)
    key = lambda r: (r["k_1"], r["k_fd"])  # noqa: E731
    assert {key(r) for r in rows_t} == {key(r) for r in rows if float(r["accel_0_100_s"]) <= limit}
    assert tight["best"]["performance"]["accel_0_100_s"] <= limit
    assert tight["best"]["energy_kwh"] >= free["best"]["energy_kwh"]
    assert tight["n_evaluated"] < free["n_evaluated"]                # dropped before evaluation
    noprefilter = run_sweep(compose(base + [f"constraints.max_accel_0_100_s={limit}",
                                            "sweep.prefilter=false"]), tmp_path / "nopre")
    assert {key(r) for r in _rows(tmp_path / "nopre" / "designs.csv")} == {key(r) for r in rows_t}
    assert noprefilter["best"]["teeth"] == tight["best"]["teeth"]


def test_evaluate_prints_the_cars_key_figures(tmp_path, capsys):
    s = run_evaluate(compose(["+vehicle=id3", "design=id3_baseline"] + FAST[:3], "evaluate"),
                     tmp_path)
    out = capsys.readouterr().out
    assert "car id3: 1976 kg, rear-wheel drive, motor 310 N m / 150 kW / 16000 rpm" in out
    assert "overall ratio 11.529" in out
    assert "published 7.3 s" in out and "0-100 km/h" in out and "gradeability" in out
    assert "a published top speed may be an electronic limit" in out
    p = s["design"]["performance"]      # evaluate's block is 'design' (a sweep's: 'best')
    assert 5.0 < p["accel_0_100_s"] < 10.0
    assert p["top_speed_kmh"] == pytest.approx(16000 * np.pi / 30 * 0.335 / (3332 / 289) * 3.6,
                                               rel=1e-3)    # limited by the motor's 16,000 rpm
    assert s["car"]["published"]["accel_0_100_s"] == 7.3
    saved = json.loads((tmp_path / "summary.json").read_text())
    assert saved["design"]["performance"]["accel_0_100_s"] == pytest.approx(p["accel_0_100_s"])
