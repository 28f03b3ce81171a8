"""Tests of the gear DP (evtx_jax.dp) against a NumPy reference and brute force."""

import jax
import jax.numpy as jnp
import numpy as np
import pytest

from evtx_jax import dp

solve_jit = jax.jit(dp.solve, static_argnames=("initial_gear", "return_value", "unroll"))
assoc_jit = jax.jit(dp.solve_associative, static_argnames=("initial_gear", "return_value"))


def random_problem(rng, n_t, n, *, ties=False, shift_scale=1.0, p_inf=0.2, p_block=0.1,
                   max_step=1):
    """Random (stage, shift) with +inf infeasible steps and some blocked transitions."""
    if ties:
        stage = rng.integers(0, 3, (n_t, n)).astype(float)
        per = rng.integers(0, 2, (n_t, n, n)).astype(float) * round(shift_scale)
    else:
        stage = rng.uniform(0.0, 10.0, (n_t, n))
        per = rng.uniform(0.0, 1.0, (n_t, n, n)) * shift_scale
    stage[rng.uniform(size=(n_t, n)) < p_inf] = np.inf
    per[rng.uniform(size=(n_t, n, n)) < p_block] = np.inf
    shift = np.asarray(dp.build_shift_cost(per, max_step=max_step))
    return stage, shift


def assert_same(sol, ref, exact=True):
    assert not np.isnan(float(sol.cost))
    if exact:
        assert float(sol.cost) == ref["cost"]
    else:
        np.testing.assert_allclose(float(sol.cost), ref["cost"], rtol=1e-12)
    np.testing.assert_array_equal(np.asarray(sol.gears), ref["gears"])
    assert int(sol.n_shifts) == ref["n_shifts"]
    assert bool(sol.feasible) == ref["feasible"]


# ------------------------------------------------------------------ helpers / building


def test_transition_mask():
    m = dp.transition_mask(3)
    np.testing.assert_array_equal(m, [[1, 1, 0], [1, 1, 1], [0, 1, 1]])
    assert dp.transition_mask(3, max_step=2).all()
    assert dp.transition_mask(2).all()


def test_build_and_neighbour_shift_cost():
    rng = np.random.default_rng(1)
    n_t, n = 5, 3
    up = rng.uniform(size=(n_t, n - 1))
    down = rng.uniform(size=(n_t, n - 1))
    c = np.asarray(dp.neighbour_shift_cost(up, down))
    assert c.shape == (n_t, n, n)
    np.testing.assert_array_equal(np.diagonal(c, axis1=1, axis2=2), 0.0)
    np.testing.assert_array_equal(c[:, 0, 1], up[:, 0])
    np.testing.assert_array_equal(c[:, 2, 1], down[:, 1])
    assert np.isinf(c[:, 0, 2]).all() and np.isinf(c[:, 2, 0]).all()
    per = np.full((n, n), 7.0)
    b = np.asarray(dp.build_shift_cost(per, n_steps=n_t))
    assert b.shape == (n_t, n, n)
    np.testing.assert_array_equal(b[:, 0, 1], 7.0)
    assert np.isinf(b[:, 0, 2]).all()
    np.testing.assert_array_equal(np.diagonal(b, axis1=1, axis2=2), 0.0)


# ------------------------------------------------------------------ brute force


CASES = [
    # (n_gears, n_steps, ties, shift_scale)
    (2, 14, False, 1.0),
    (2, 14, False, 30.0),
    (2, 12, True, 1.0),
    (2, 13, True, 5.0),
    (3, 10, False, 0.5),
    (3, 10, False, 20.0),
    (3, 11, True, 1.0),
    (3, 10, True, 4.0),
]


@pytest.mark.parametrize("n,n_t,ties,scale", CASES)
@pytest.mark.parametrize("seed", [0, 1])
def test_vs_brute_force(n, n_t, ties, scale, seed):
    rng = np.random.default_rng(1000 * seed + 10 * n + n_t)
    stage, shift = random_problem(rng, n_t, n, ties=ties, shift_scale=scale)
    for g0 in (0, n - 1, None):
        bf = dp.brute_force(stage, shift, g0)
        sol = solve_jit(stage, shift, initial_gear=g0)
        assert_same(sol, bf)
        assert_same(sol, dp.solve_numpy(stage, shift, g0))
        if bf["feasible"]:
            assert dp.trajectory_cost(stage, shift, bf["gears"]) == bf["cost"]


def test_tie_rule_prefers_stay_then_lower():
    # all costs zero: everything ties -> never shift; free start -> gear 0
    stage = np.zeros((6, 3))
    shift = np.asarray(dp.build_shift_cost(np.zeros((3, 3)), n_steps=6))
    sol = dp.solve(stage, shift, initial_gear=2)
    np.testing.assert_array_equal(sol.gears, [2] * 6)
    sol = dp.solve(stage, shift, initial_gear=None)
    np.testing.assert_array_equal(sol.gears, [0] * 6)
    # from gear 1, gears 0 and 2 equally good, staying worse -> lower gear 0
    stage = np.array([[0.0, 0.0, 0.0], [1.0, 5.0, 1.0], [1.0, 5.0, 1.0]])
    shift = np.asarray(dp.build_shift_cost(np.zeros((3, 3)), n_steps=3))
    sol = dp.solve(stage, shift, initial_gear=1)
    np.testing.assert_array_equal(sol.gears, [1, 0, 0])
    assert float(sol.cost) == 2.0 and int(sol.n_shifts) == 1


def test_initial_gear_rules():
    # first gear expensive at t=0 only: fixed start pays it, free start avoids it
    stage = np.array([[10.0, 1.0], [1.0, 1.0], [1.0, 1.0]])
    shift = np.asarray(dp.build_shift_cost(np.full((2, 2), 0.5), n_steps=3))
    fixed = dp.solve(stage, shift, initial_gear=0)
    free = dp.solve(stage, shift, initial_gear=None)
    np.testing.assert_array_equal(fixed.gears, [0, 0, 0])
    assert float(fixed.cost) == 12.0
    np.testing.assert_array_equal(free.gears, [1, 1, 1])
    assert float(free.cost) == 3.0
    # initial gear infeasible but the other is feasible: fixed -> inf, free -> finite
    stage[0, 0] = np.inf
    fixed = dp.solve(stage, shift, initial_gear=0)
    assert not bool(fixed.feasible) and np.isinf(float(fixed.cost))
    np.testing.assert_array_equal(fixed.gears, [0, 0, 0])
    assert bool(dp.solve(stage, shift, initial_gear=None).feasible)


@pytest.mark.parametrize("n", [2, 3])
def test_all_infeasible(n):
    n_t = 9
    all_inf = np.full((n_t, n), np.inf)
    one_bad_step = np.ones((n_t, n))
    one_bad_step[4] = np.inf  # one step infeasible in every gear
    for stage, per in ((all_inf, np.inf), (all_inf, 1.0), (one_bad_step, 1.0)):
        shift = np.asarray(dp.build_shift_cost(np.full((n, n), per), n_steps=n_t))
        for g0 in (0, n - 1, None):
            for fn in (dp.solve, dp.solve_associative):
                sol = fn(stage, shift, initial_gear=g0, return_value=True)
                assert np.isposinf(float(sol.cost)) and not bool(sol.feasible)
                g = np.asarray(sol.gears)
                assert g.dtype == np.int32 and ((g >= 0) & (g < n)).all()
                np.testing.assert_array_equal(g, 0 if g0 is None else g0)
                assert int(sol.n_shifts) == 0
                assert not np.isnan(np.asarray(sol.value)).any()
            assert_same(dp.solve(stage, shift, g0), dp.brute_force(stage, shift, g0))


def test_blocked_transitions_and_nan_input():
    # gear 0 infeasible after t=3 and shifting blocked -> must start in gear 1
    stage = np.zeros((6, 2))
    stage[3:, 0] = np.inf
    shift = np.asarray(dp.build_shift_cost(np.full((2, 2), np.inf), n_steps=6))
    assert not bool(dp.solve(stage, shift, 0).feasible)
    sol = dp.solve(stage, shift, None)
    assert float(sol.cost) == 0.0
    np.testing.assert_array_equal(sol.gears, [1] * 6)
    stage_nan = stage.copy()
    stage_nan[3:, 0] = np.nan  # NaN is treated as +inf
    assert_same(dp.solve(stage_nan, shift, None), dp.solve_numpy(stage, shift, None))


def test_single_step():
    stage = np.array([[3.0, 2.0]])
    shift = np.zeros((1, 2, 2))
    for fn in (dp.solve, dp.solve_associative):
        assert float(fn(stage, shift, 0).cost) == 3.0
        sol = fn(stage, shift, None)
        assert float(sol.cost) == 2.0 and list(np.asarray(sol.gears)) == [1]
        assert int(sol.n_shifts) == 0


# ------------------------------------------------------------------ long horizon, batching


@pytest.mark.parametrize("n", [2, 3])
def test_long_horizon_vs_numpy(n):
    rng = np.random.default_rng(7 + n)
    stage, shift = random_problem(rng, 3143, n, shift_scale=3.0, p_inf=0.05, p_block=0.02)
    for g0 in (0, None):
        ref = dp.solve_numpy(stage, shift, g0)
        sol = solve_jit(stage, shift, initial_gear=g0, return_value=True)
        assert_same(sol, ref)
        np.testing.assert_array_equal(np.asarray(sol.value), ref["value"])
        assert ref["feasible"] and ref["n_shifts"] > 10


@pytest.mark.parametrize("n", [2, 3])
def test_vmap_equals_loop(n):
    rng = np.random.default_rng(3)
    batch = [random_problem(rng, 50, n, shift_scale=2.0) for _ in range(5)]
    stage = np.stack([b[0] for b in batch])
    shift = np.stack([b[1] for b in batch])
    for g0 in (0, None):
        vsol = jax.jit(jax.vmap(lambda s, c: dp.solve(s, c, g0)))(stage, shift)
        for b in range(len(batch)):
            one = solve_jit(stage[b], shift[b], initial_gear=g0)
            assert float(vsol.cost[b]) == float(one.cost)
            np.testing.assert_array_equal(vsol.gears[b], one.gears)
            assert int(vsol.n_shifts[b]) == int(one.n_shifts)
            assert bool(vsol.feasible[b]) == bool(one.feasible)
    # traced initial gear, vmapped
    g0s = jnp.arange(5) % n
    vsol = jax.vmap(dp.solve)(stage, shift, g0s)
    for b in range(5):
        assert_same(jax.tree.map(lambda x: x[b], vsol),
                    dp.solve_numpy(stage[b], shift[b], int(g0s[b])))


def test_float32_input():
    rng = np.random.default_rng(11)
    stage, shift = random_problem(rng, 3143, 2, shift_scale=3.0, p_inf=0.05, p_block=0.0)
    sol32 = solve_jit(stage.astype(np.float32), shift.astype(np.float32), initial_gear=0)
    assert sol32.cost.dtype == jnp.float32
    ref = dp.solve_numpy(stage, shift, 0)
    np.testing.assert_allclose(float(sol32.cost), ref["cost"], rtol=1e-5)
    agree = np.mean(np.asarray(sol32.gears) == ref["gears"])
    assert agree > 0.95
    # the float32 trajectory is near-optimal in float64
    assert dp.trajectory_cost(stage, shift, sol32.gears) <= ref["cost"] * (1 + 1e-5)


# ------------------------------------------------------------------ associative scan


@pytest.mark.parametrize("n", [2, 3])
def test_associative_equals_solve(n):
    rng = np.random.default_rng(5 + n)
    # integer data: every sum is exact, so everything matches bit for bit, ties included
    stage, shift = random_problem(rng, 300, n, ties=True, shift_scale=2.0)
    for g0 in (0, None):
        a = assoc_jit(stage, shift, initial_gear=g0, return_value=True)
        s = solve_jit(stage, shift, initial_gear=g0, return_value=True)
        assert float(a.cost) == float(s.cost)
        np.testing.assert_array_equal(a.gears, s.gears)
        np.testing.assert_array_equal(a.value, s.value)
    # continuous data: costs to rounding, trajectories equal
    stage, shift = random_problem(rng, 300, n, shift_scale=3.0)
    for g0 in (0, None):
        a = assoc_jit(stage, shift, initial_gear=g0)
        s = solve_jit(stage, shift, initial_gear=g0)
        np.testing.assert_allclose(float(a.cost), float(s.cost), rtol=1e-12)
        np.testing.assert_array_equal(a.gears, s.gears)
