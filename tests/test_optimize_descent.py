"""The gradient stage descends (issue 26, item 0): the held bearings' cell and its
projection (hand-derived torque limits), the monotone line-search steps on a tiny problem
(default tier), and FGT / 2GT / 3GT end to end (slow): every start ends at or below its
start and the continuous optimum rounds to within one tooth of the integer optimum."""

import csv
import math
from collections import defaultdict

import jax.numpy as jnp
import numpy as np
import pytest

from evtx_jax.config import build_problem, compose
from evtx_jax.codesign.optimize import (OptimizerSettings, _project, make_variables,
                                        run_starts)
from evtx_jax.codesign.relaxed import (RelaxSpec, bearing_rows, cell_log_limits,
                                       held_torque_limits, hold_bearings, static_penalty)
from evtx_jax.gearbox.layout import design_gearbox, shaft_radius, shaft_torque_limit
from test_sweep import short_cycle


def _problem(overrides):
    c = compose(["+vehicle=leaf"] + overrides, config_name="optimize")
    return build_problem(c)[0]


def test_shaft_torque_limit_inverts_the_shaft_sizing():
    p = _problem(["transmission=2gt", "cycle=cadc_urban"]).gearbox.layout
    # tau_allow = 40 MPa, d = 60 mm: T = pi tau (d/2)^3 / 2 = pi 40e6 0.03^3 / 2 = 1696.46 N m
    np.testing.assert_allclose(float(shaft_torque_limit(p, 0.060)),
                               math.pi * 40e6 * 0.03 ** 3 / 2, rtol=1e-12)
    np.testing.assert_allclose(1696.460033, math.pi * 40e6 * 0.03 ** 3 / 2, rtol=1e-9)
    # and the shaft of that torque has exactly the bore's diameter
    np.testing.assert_allclose(2.0 * float(shaft_radius(p, shaft_torque_limit(p, 0.060))),
                               0.060, rtol=1e-12)


def test_held_bearings_are_the_catalogue_choice_at_the_start_and_a_wall_beyond():
    prob = _problem(["transmission=2gt", "cycle=cadc_urban"])
    gb = prob.gearbox
    start = np.array([41.0, 23.0, 41.0])
    rows = bearing_rows(prob, start)
    held = hold_bearings(prob, rows)
    for x in (start, start + 0.3):   # same layout as the catalogue's own choice
        a = design_gearbox(gb.layout, jnp.asarray(x[:2] / 17), x[2] / 17, gb.max_motor_torque)
        b = design_gearbox(held.gearbox.layout, jnp.asarray(x[:2] / 17), x[2] / 17,
                           gb.max_motor_torque)
        np.testing.assert_array_equal(np.asarray(a.bearing_index), rows)
        np.testing.assert_allclose(float(a.mass_total), float(b.mass_total), rtol=1e-12)
    # 0.35 teeth further the output shaft (T_max gamma_1 gamma_fd) outgrows the 60 mm bore
    # of the held 6212: the catalogue takes a larger bearing, the held cell ends there
    x = start + 0.35
    a = design_gearbox(gb.layout, jnp.asarray(x[:2] / 17), x[2] / 17, gb.max_motor_torque)
    assert int(a.bearing_index[2]) > int(rows[2])
    lim = np.asarray(held_torque_limits(held))
    t3 = 287.0 * x[0] * x[2] / 17 ** 2
    t3_start = 287.0 * start[0] * start[2] / 17 ** 2
    assert t3_start < lim[2] < t3
    # the wall in log-teeth: log k_1 + log k_fd <= A_3 = log(T_lim / T_max) + 2 log N_t
    _, a3 = cell_log_limits(held, margin=0.0)
    np.testing.assert_allclose(float(a3), math.log(lim[2] / 287.0) + 2 * math.log(17),
                               rtol=1e-12)


def test_projection_keeps_inside_points_and_puts_outside_ones_on_the_wall():
    prob = _problem(["transmission=2gt", "cycle=cadc_urban"])
    held = hold_bearings(prob, bearing_rows(prob, np.array([41.0, 23.0, 41.0])))
    var = make_variables(2, 17, 85, {}, {})
    _, a3 = cell_log_limits(held)
    inside = jnp.asarray(var.to_u([41.2, 23.0, 41.2]))
    np.testing.assert_allclose(np.asarray(_project(held, var, inside, {})),
                               np.asarray(inside), rtol=0, atol=1e-15)
    out = _project(held, var, jnp.asarray(var.to_u([43.0, 25.0, 43.0])), {})
    x = np.asarray(var.to_x(out))
    # moved back along the wall's normal: k_1 = k_fd still, k_1 k_fd on the wall
    np.testing.assert_allclose(x[0], x[2], rtol=1e-12)
    np.testing.assert_allclose(math.log(x[0]) + math.log(x[2]), float(a3), rtol=1e-12)
    np.testing.assert_allclose(x[1], 25.0, rtol=1e-12)
    # the projected point satisfies the held bore (no static penalty), the point before not
    assert float(static_penalty(held, jnp.asarray(x), RelaxSpec())) == 0.0
    assert float(static_penalty(held, jnp.asarray([43.0, 25.0, 43.0]), RelaxSpec())) > 0.0


def test_monotone_steps_descend_on_a_tiny_problem(tmp_path):
    """FGT, fixed-efficiency gearbox, the first 240 s of the CADC urban part: from four
    starts every iterate's relaxed value is at or below the one before (the line search's
    acceptance rule) and every start ends below where it began."""
    cyc = short_cycle(tmp_path)
    prob = _problem(["transmission=fgt", f"cycle.name={cyc}", "gearbox=fixed_efficiency"])
    var = make_variables(1, 17, 85, {}, {})
    x0 = np.array([[40.0, 50.0], [60.0, 35.0], [50.0, 50.0], [45.0, 40.0]])
    s = OptimizerSettings("sgd", 8, 1.0, 1.0, line_search=(4.0, 1.0, 0.25, 0.0625),
                          step_tolerance=None)
    run = run_starts(prob, RelaxSpec(), var, x0, s, progress=False)
    by = defaultdict(list)
    for h in run["history"]:
        by[h["start"]].append(h["value_kwh"])
    for st, vals in by.items():
        vals = np.asarray(vals)
        assert np.all(np.diff(vals) <= 0.0), (st, vals)
        assert vals[-1] < vals[0], (st, vals)
    # per start and iteration 8 evaluations (4 trials along the update, 4 along the split,
    # no bearings to re-select), 9 iterations with the start's
    assert run["evaluations"] == 4 * 8 * 9


def test_the_search_stops_once_no_trial_moves(tmp_path):
    """``step_tolerance``: the search ends before its iterations once no trial of any start
    moves a variable by more than the tolerance (box fractions) in two iterations in a row,
    and what it cuts moves nothing: every start's best value and point equal those of the
    same search run to the end (the tiny problem above)."""
    cyc = short_cycle(tmp_path)
    prob = _problem(["transmission=fgt", f"cycle.name={cyc}", "gearbox=fixed_efficiency"])
    var = make_variables(1, 17, 85, {}, {})
    x0 = np.array([[40.0, 50.0], [60.0, 35.0], [50.0, 50.0], [45.0, 40.0]])
    runs = {}
    for tol in (None, 1e-4):
        s = OptimizerSettings("sgd", 40, 1.0, 1.0, line_search=(4.0, 1.0, 0.25, 0.0625),
                              step_tolerance=tol)
        runs[tol] = run_starts(prob, RelaxSpec(), var, x0, s, progress=False)
    full, cut = runs[None], runs[1e-4]
    assert not full["stopped_early"] and full["iterations_run"] == 40
    assert cut["stopped_early"] and cut["iterations_run"] < 40
    last = [h for h in cut["history"] if h["iteration"] >= cut["iterations_run"] - 1]
    assert len(last) == 2 * len(x0)
    assert all(h["max_move"] <= 1e-4 for h in last)
    # a box fraction of 1e-4 is 0.0068 teeth here: the best iterates agree to that
    np.testing.assert_allclose(cut["best_x"], full["best_x"], atol=68 * 1e-4 * 4)
    np.testing.assert_allclose(cut["best_value"], full["best_value"], rtol=1e-6)
    assert cut["evaluations"] < full["evaluations"]


def _history(path):
    by = defaultdict(list)
    with open(path) as fh:
        for r in csv.DictReader(fh):
            by[int(r["start"])].append(float(r["value_kwh"]))
    return by


@pytest.mark.slow   # ~2-4 min each on 2 cores: the relaxed gradient compiles
@pytest.mark.parametrize("trans", ["fgt", "2gt", "3gt"])
def test_optimizer_descends_on_every_start_and_rounds_to_the_integer_optimum(tmp_path, trans):
    from evtx_jax.studies.optimize import run_optimize

    cyc = short_cycle(tmp_path)
    oc = compose(["+vehicle=leaf", f"transmission={trans}", f"cycle.name={cyc}",
                  "optimize.starts=6", "optimize.compilation_cache=null",
                  "optimize.plots=false", "optimize.progress=false"], config_name="optimize")
    s = run_optimize(oc, tmp_path / "opt")
    for st, vals in _history(tmp_path / "opt" / "history.csv").items():
        assert vals[-1] <= vals[0], (st, vals[0], vals[-1])
        assert np.all(np.diff(vals) <= 0.0), st
    cont = np.asarray(s["continuous"]["teeth"])
    integer = np.asarray(s["integer"]["teeth"]["gears"] + [s["integer"]["teeth"]["final_drive"]])
    assert np.all(np.abs(cont - integer) <= 1.0), (cont, integer)
