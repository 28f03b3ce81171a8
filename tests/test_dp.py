"""Tests of the gear DP (evtx_jax.control.dp) against the reference's NumPy DP and brute force
(evtx_jax.reference.dp)."""

import jax
import jax.numpy as jnp
import numpy as np
import pytest

from evtx_jax.control import dp
from evtx_jax.reference import dp as ref_dp

# Few distinct shapes keep the number of XLA compilations (the cost of this file) small:
# short problems are (SHORT[n], n), long ones (LONG, n); int initial gears go in as arrays.
SHORT = {2: 12, 3: 10}
LONG = 3143


def g(x):
    """Initial gear argument: None stays None, ints become traced int32 scalars."""
    return None if x is None else jnp.int32(x)


@jax.jit
def vsolve_fixed(stage, shift, g0):
    return jax.vmap(dp.solve, in_axes=(0, 0, None))(stage, shift, g0)


@jax.jit
def vsolve_free(stage, shift):
    return jax.vmap(lambda s, c: dp.solve(s, c, None))(stage, shift)


def vsolve(stage, shift, g0):
    return vsolve_free(stage, shift) if g0 is None else vsolve_fixed(stage, shift, g(g0))


def random_problem(rng, n_t, n, *, ties=False, shift_scale=1.0, p_inf=0.2, p_block=0.1,
                   max_step=1, keep_feasible=False):
    """Random (stage, shift) with +inf infeasible steps and some blocked transitions."""
    if ties:
        stage = rng.integers(0, 3, (n_t, n)).astype(float)
        per = rng.integers(0, 2, (n_t, n, n)).astype(float) * round(shift_scale)
    else:
        stage = rng.uniform(0.0, 10.0, (n_t, n))
        per = rng.uniform(0.0, 1.0, (n_t, n, n)) * shift_scale
    finite = stage.copy()
    stage[rng.uniform(size=(n_t, n)) < p_inf] = np.inf
    if keep_feasible:  # the middle (n=3) / first (n=2) gear is always feasible
        mid = (n - 1) // 2
        stage[:, mid] = finite[:, mid]
        stage[0] = finite[0]  # every initial gear feasible
    per[rng.uniform(size=(n_t, n, n)) < p_block] = np.inf
    shift = np.asarray(dp.build_shift_cost(per, max_step=max_step))
    return stage, shift


def slice_sol(sol, b):
    return jax.tree.map(lambda x: x[b], sol)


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


VARIANTS = [
    # (ties, shift_scale, seed): continuous / integer-valued (many exact ties),
    # small and large shift costs
    (False, 0.5, 0), (False, 1.0, 1), (False, 30.0, 2), (False, 30.0, 3),
    (True, 1.0, 4), (True, 1.0, 5), (True, 5.0, 6), (True, 5.0, 7),
]


def short_batch(n):
    probs = [random_problem(np.random.default_rng(100 * n + seed), SHORT[n], n,
                            ties=ties, shift_scale=scale)
             for ties, scale, seed in VARIANTS]
    return np.stack([p[0] for p in probs]), np.stack([p[1] for p in probs])


@pytest.mark.parametrize("n", [2, 3])
def test_vs_brute_force(n):
    stage, shift = short_batch(n)
    n_feasible = 0
    for g0 in (0, n - 1, None):
        vsol = vsolve(stage, shift, g0)
        for b in range(stage.shape[0]):
            bf = ref_dp.brute_force(stage[b], shift[b], g0)
            assert_same(slice_sol(vsol, b), bf)
            assert_same(slice_sol(vsol, b), ref_dp.solve_numpy(stage[b], shift[b], g0))
            if bf["feasible"]:
                n_feasible += 1
                assert ref_dp.trajectory_cost(stage[b], shift[b], bf["gears"]) == bf["cost"]
    assert n_feasible >= 8  # the random cases are not all trivially infeasible


def test_vmap_equals_loop():
    n = 3
    stage, shift = short_batch(n)
    g0s = jnp.arange(stage.shape[0], dtype=jnp.int32) % n
    vsol = jax.jit(jax.vmap(dp.solve))(stage, shift, g0s)  # batched initial gear too
    for b in range(stage.shape[0]):
        one = dp.solve(stage[b], shift[b], g0s[b])
        for field in ("cost", "gears", "n_shifts", "feasible"):
            np.testing.assert_array_equal(getattr(vsol, field)[b], getattr(one, field))


def ones_problem(n, per_shift=0.0):
    stage = np.ones((SHORT[n], n))
    shift = np.asarray(dp.build_shift_cost(np.full((n, n), per_shift), n_steps=SHORT[n]))
    return stage, shift


def test_tie_rule_prefers_stay_then_lower():
    n, n_t = 3, SHORT[3]
    # everything ties -> never shift; free start -> lowest gear
    stage, shift = ones_problem(n)
    np.testing.assert_array_equal(dp.solve(stage, shift, g(2)).gears, [2] * n_t)
    np.testing.assert_array_equal(dp.solve(stage, shift, None).gears, [0] * n_t)
    # from gear 1, gears 0 and 2 equally good, staying worse -> the lower gear 0
    stage[1:, 1] = 5.0
    sol = dp.solve(stage, shift, g(1))
    np.testing.assert_array_equal(sol.gears, [1] + [0] * (n_t - 1))
    assert float(sol.cost) == n_t and int(sol.n_shifts) == 1
    assert_same(sol, ref_dp.brute_force(stage, shift, 1))


def test_initial_gear_rules():
    n, n_t = 2, SHORT[2]
    # first gear expensive at t=0 only: fixed start pays it, free start avoids it
    stage, shift = ones_problem(n, per_shift=0.5)
    stage[0, 0] = 10.0
    fixed = dp.solve(stage, shift, g(0))
    free = dp.solve(stage, shift, None)
    np.testing.assert_array_equal(fixed.gears, [0] * n_t)
    assert float(fixed.cost) == 9.0 + n_t
    np.testing.assert_array_equal(free.gears, [1] * n_t)
    assert float(free.cost) == n_t
    # initial gear infeasible, the other feasible: fixed -> inf, free -> finite
    stage[0, 0] = np.inf
    fixed = dp.solve(stage, shift, g(0))
    assert not bool(fixed.feasible) and np.isposinf(float(fixed.cost))
    np.testing.assert_array_equal(fixed.gears, [0] * n_t)
    assert bool(dp.solve(stage, shift, None).feasible)


@pytest.mark.parametrize("n", [2, 3])
def test_all_infeasible(n):
    n_t = SHORT[n]
    all_inf = np.full((n_t, n), np.inf)
    one_bad_step = np.ones((n_t, n))
    one_bad_step[4] = np.inf  # one step infeasible in every gear
    for stage, per in ((all_inf, np.inf), (all_inf, 1.0), (one_bad_step, 1.0)):
        shift = np.asarray(dp.build_shift_cost(np.full((n, n), per), n_steps=n_t))
        for g0 in (0, n - 1, None):
            sol = dp.solve(stage, shift, g(g0))
            assert np.isposinf(float(sol.cost)) and not bool(sol.feasible)
            gears = np.asarray(sol.gears)
            assert gears.dtype == np.int32
            np.testing.assert_array_equal(gears, 0 if g0 is None else g0)
            assert int(sol.n_shifts) == 0
            assert_same(sol, ref_dp.brute_force(stage, shift, g0))
            assert_same(sol, ref_dp.solve_numpy(stage, shift, g0))


def test_blocked_transitions_and_nan_input():
    n, n_t = 2, SHORT[2]
    # gear 0 infeasible from t=3 on and shifting blocked -> only gear 1 throughout
    stage, shift = ones_problem(n, per_shift=np.inf)
    stage[3:, 0] = np.inf
    assert not bool(dp.solve(stage, shift, g(0)).feasible)
    sol = dp.solve(stage, shift, None)
    assert float(sol.cost) == n_t
    np.testing.assert_array_equal(sol.gears, [1] * n_t)
    stage_nan = stage.copy()
    stage_nan[3:, 0] = np.nan  # NaN is treated as +inf
    assert_same(dp.solve(stage_nan, shift, None), ref_dp.solve_numpy(stage, shift, None))


def test_single_step():
    stage = np.array([[3.0, 2.0]])
    shift = np.zeros((1, 2, 2))
    assert float(dp.solve(stage, shift, g(0)).cost) == 3.0
    sol = dp.solve(stage, shift, None)
    assert float(sol.cost) == 2.0 and list(np.asarray(sol.gears)) == [1]
    assert int(sol.n_shifts) == 0
    sol = dp.solve_associative(stage, shift, None)
    assert float(sol.cost) == 2.0 and list(np.asarray(sol.gears)) == [1]


# ------------------------------------------------------------------ long horizon


@pytest.mark.parametrize("n", [2, 3])
def test_long_horizon_vs_numpy(n):
    rng = np.random.default_rng(7 + n)
    stage, shift = random_problem(rng, LONG, n, shift_scale=3.0, p_inf=0.05, p_block=0.0,
                                  keep_feasible=True)
    for g0 in (0, None) if n == 2 else (0,):
        ref = ref_dp.solve_numpy(stage, shift, g0)
        sol = dp.solve(stage, shift, g(g0), return_value=True)
        assert_same(sol, ref)
        np.testing.assert_array_equal(np.asarray(sol.value), ref["value"])
        assert ref["feasible"] and ref["n_shifts"] > 10


def test_float32_input():
    rng = np.random.default_rng(11)
    stage, shift = random_problem(rng, LONG, 2, shift_scale=3.0, p_inf=0.05, p_block=0.0,
                                  keep_feasible=True)
    sol32 = dp.solve(stage.astype(np.float32), shift.astype(np.float32), g(0))
    assert sol32.cost.dtype == jnp.float32
    ref = ref_dp.solve_numpy(stage, shift, 0)
    np.testing.assert_allclose(float(sol32.cost), ref["cost"], rtol=1e-5)
    assert np.mean(np.asarray(sol32.gears) == ref["gears"]) > 0.95
    # the float32 trajectory is (near-)optimal in float64
    assert ref_dp.trajectory_cost(stage, shift, sol32.gears) <= ref["cost"] * (1 + 1e-6)
    # float32 normalises the carried value by default; the float64 normalised path gives
    # the same optimum (to rounding), values included, and survives all-infeasible input
    sol = dp.solve(stage, shift, g(0), return_value=True, normalize=True)
    np.testing.assert_allclose(float(sol.cost), ref["cost"], rtol=1e-13)
    np.testing.assert_array_equal(sol.gears, ref["gears"])
    np.testing.assert_allclose(sol.value, ref["value"], rtol=1e-12)
    sol = dp.solve(np.full_like(stage, np.inf), shift, g(0), return_value=True,
                   normalize=True)
    assert np.isposinf(float(sol.cost)) and not np.isnan(np.asarray(sol.value)).any()
    np.testing.assert_array_equal(sol.gears, 0)


# ------------------------------------------------------------------ associative scan


def test_associative_equals_solve():
    # LONG shapes and these initial-gear modes share the compilations of `solve` with
    # test_long_horizon_vs_numpy
    for n, g0 in ((2, None), (3, 0)):
        n_t = LONG
        rng = np.random.default_rng(n)
        # integer-valued data: every sum is exact, so all match bit for bit, ties included
        stage, shift = random_problem(rng, n_t, n, ties=True, shift_scale=2.0,
                                      keep_feasible=True, p_block=0.0)
        a = dp.solve_associative(stage, shift, g(g0), return_value=True)
        s = dp.solve(stage, shift, g(g0), return_value=True)
        assert bool(s.feasible)
        assert float(a.cost) == float(s.cost)
        np.testing.assert_array_equal(a.gears, s.gears)
        np.testing.assert_array_equal(a.value, s.value)
        # continuous data, same shapes: costs to rounding, trajectories equal
        stage, shift = random_problem(rng, n_t, n, shift_scale=3.0, keep_feasible=True,
                                      p_block=0.0)
        a = dp.solve_associative(stage, shift, g(g0), return_value=True)
        s = dp.solve(stage, shift, g(g0), return_value=True)
        np.testing.assert_allclose(float(a.cost), float(s.cost), rtol=1e-12)
        np.testing.assert_allclose(a.value, s.value, rtol=1e-12)
        np.testing.assert_array_equal(a.gears, s.gears)
        # all-infeasible: inf, valid constant trajectory, no NaN
        a = dp.solve_associative(np.full_like(stage, np.inf), shift, g(g0),
                                 return_value=True)
        assert np.isposinf(float(a.cost)) and not bool(a.feasible)
        np.testing.assert_array_equal(a.gears, 0 if g0 is None else g0)
        assert not np.isnan(np.asarray(a.value)).any()


def _neighbour_batch(rng, n, n_t, b, *, ties):
    """Random (stage, up, down) batches with +inf stages, blocked and NaN shifts, ties."""
    if ties:
        stage = rng.integers(0, 4, (b, n_t, n)).astype(float)
        up = rng.integers(0, 3, (b, n_t, n - 1)).astype(float)
        down = rng.integers(0, 3, (b, n_t, n - 1)).astype(float)
    else:
        stage = rng.uniform(0.0, 10.0, (b, n_t, n))
        up = rng.uniform(0.0, 2.0, (b, n_t, n - 1))
        down = rng.uniform(0.0, 2.0, (b, n_t, n - 1))
    stage[rng.uniform(size=stage.shape) < 0.2] = np.inf
    up[rng.uniform(size=up.shape) < 0.1] = np.inf
    down[rng.uniform(size=down.shape) < 0.05] = np.nan
    stage[-1] = np.inf                       # one design infeasible throughout
    return stage, up, down


def _neighbour_equals_generic(stage, up, down, shift):
    """The batched neighbour DP against the vmapped generic solver, bit for bit (cost, gears,
    shift counts), in float64 and float32 and for every initial-gear rule; yields
    ``(dtype, initial gear, solution)`` of each case for further checks."""
    n = stage.shape[-1]
    for dtype in (np.float64, np.float32):
        for g0 in (0, n - 1, None):
            nb = dp.solve_neighbour_batch(stage.astype(dtype), up.astype(dtype),
                                          down.astype(dtype), initial_gear=g0)
            ref = vsolve(stage.astype(dtype), shift.astype(dtype), g0)
            np.testing.assert_array_equal(np.asarray(nb.cost), np.asarray(ref.cost))
            np.testing.assert_array_equal(np.asarray(nb.gears), np.asarray(ref.gears))
            np.testing.assert_array_equal(np.asarray(nb.n_shifts), np.asarray(ref.n_shifts))
            yield dtype, g0, nb


@pytest.mark.parametrize("n", [2, 3])
def test_neighbour_batch_equals_solve_and_brute_force(n):
    """The batched neighbour DP is bit-identical to the vmapped generic solver on the
    same costs (ties, +inf, NaN, blocked shifts; every initial-gear rule; float64 and
    float32 with its normalisation), and equals brute force on short cycles."""
    rng = np.random.default_rng(7 + n)
    for ties in (False, True):
        stage, up, down = _neighbour_batch(rng, n, SHORT[n], 6, ties=ties)
        shift = np.asarray(jax.vmap(dp.neighbour_shift_cost)(up, down))
        for dtype, g0, nb in _neighbour_equals_generic(stage, up, down, shift):
            if dtype is np.float64:
                for b in range(stage.shape[0]):
                    assert_same(slice_sol(nb, b), ref_dp.brute_force(stage[b], shift[b], g0))
        assert not np.isfinite(float(nb.cost[-1])) and not bool(nb.feasible[-1])
        assert np.isfinite(np.asarray(nb.cost[:-1])).sum() >= 3


def test_neighbour_batch_long_cycle_vs_numpy():
    rng = np.random.default_rng(3)
    stage = rng.uniform(0.0, 1e4, (2, LONG, 2))
    stage[rng.uniform(size=stage.shape) < 0.05] = np.inf
    stage[:, 0, 0] = 1.0
    up = rng.uniform(0.0, 300.0, (2, LONG, 1))
    down = rng.uniform(0.0, 300.0, (2, LONG, 1))
    sol = dp.solve_neighbour_batch(stage, up, down, initial_gear=0)
    shift = np.asarray(jax.vmap(dp.neighbour_shift_cost)(up, down))
    for b in range(2):
        ref = ref_dp.solve_numpy(stage[b], shift[b], 0)
        assert float(sol.cost[b]) == ref["cost"]
        np.testing.assert_array_equal(np.asarray(sol.gears[b]), ref["gears"])


@pytest.mark.parametrize("n", [4, 6])
def test_neighbour_batch_packed_policy_more_gears(n):
    """The policy packed 2 bits per gear (uint8 for N = 4, uint32 for N = 6): bit-identical
    to the vmapped generic solver, ties and infeasible designs included."""
    rng = np.random.default_rng(11 + n)
    stage, up, down = _neighbour_batch(rng, n, 40, 5, ties=True)
    shift = np.asarray(jax.vmap(dp.neighbour_shift_cost)(up, down))
    cases = list(_neighbour_equals_generic(stage, up, down, shift))      # asserts each case
    nb = cases[-1][2]
    # the optimal sequences use every gear somewhere (the packing of the top gears is used)
    assert int(np.max(np.asarray(nb.gears))) == n - 1
