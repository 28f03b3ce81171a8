"""experiments/make_results.py's reading of a sized run's energy split (issue #26: what a
second gear is worth, with its causes): hand-derived values on a synthetic run directory."""

import importlib.util
import json
import math
import sys
from pathlib import Path

import numpy as np
import pytest

SCRIPT = Path(__file__).resolve().parents[1] / "experiments" / "make_results.py"


@pytest.fixture(scope="module")
def mr():
    spec = importlib.util.spec_from_file_location("make_results", SCRIPT)
    mod = importlib.util.module_from_spec(spec)
    sys.modules[spec.name] = mod
    spec.loader.exec_module(mod)
    return mod


def _run(tmp_path: Path, loss: dict | None, e_batt: float = 8.0) -> Path:
    d = tmp_path / "run"
    d.mkdir()
    best = {"battery_energy_kwh": e_batt}
    if loss is not None:
        best["loss_energy_kwh"] = loss
    (d / "summary.json").write_text(json.dumps({"best": best}))
    # row 0 is the optimum; row 1 another design that must not be read
    series = lambda a, b: np.array([a, b], np.float32)  # noqa: E731
    np.savez(d / "designs_detail.npz", time=np.arange(4.0),
             series_omega_m=series([100, 100, 100, 0], [1, 1, 1, 1]),
             series_torque_m=series([50, 100, -40, 0], [9, 9, 9, 9]),
             series_p_ac=series([6000, 12000, -3000, 0], [1, 1, 1, 1]))
    return d


def test_energy_causes_hand_derived(mr, tmp_path):
    loss = {"mesh_sliding": 0.05, "bearings": 0.03, "motor": 0.5, "inverter": 0.2,
            "battery": 0.1}
    d = _run(tmp_path, loss)
    c = mr.energy_causes(d, mr.load(d))
    assert c["losses_kwh"]["gearbox"] == pytest.approx(0.08)
    assert c["losses_kwh"]["motor"] == pytest.approx(0.5)
    # the rest closes the balance: battery energy = rest + every loss
    assert c["rest_kwh"] == pytest.approx(8.0 - 0.88)
    assert c["rest_kwh"] + sum(c["losses_kwh"].values()) == pytest.approx(c["battery_kwh"])
    # traction: (5,000 + 10,000) W mechanical out of (6,000 + 12,000) W at the terminals
    assert c["eta_traction"] == pytest.approx(15000 / 18000)
    # regeneration: 3,000 W returned of 4,000 W taken from the wheels
    assert c["eta_regen"] == pytest.approx(0.75)
    assert c["mean_rpm"] == pytest.approx(100 * 60 / (2 * math.pi), rel=1e-6)
    assert c["mean_nm"] == pytest.approx((5000 * 50 + 10000 * 100) / 15000, rel=1e-6)


def test_energy_causes_absent_without_a_loss_split(mr, tmp_path):
    d = _run(tmp_path, None)
    assert mr.energy_causes(d, mr.load(d)) is None
