"""The optimizer loop: the integer search against brute force, the optax optimizers on a
known function, and the CLI path end to end (slow)."""

import json
from itertools import product

import jax.numpy as jnp
import numpy as np
import pytest

from evtx_jax.errors import ParameterError

from evtx_jax.codesign.optimize import (OptimizerSettings, integer_search, make_optimizer,
                                        make_variables)


class _Counting:
    """A convex integer function with a known minimiser, counting its evaluations."""

    def __init__(self, centre, weights):
        self.c, self.w, self.evaluations = np.asarray(centre), np.asarray(weights), 0

    def __call__(self, d):
        d = np.asarray(d, float).reshape(-1, self.c.shape[0])
        self.evaluations += d.shape[0]
        return np.sum(self.w * (d - self.c) ** 2, axis=1)


def test_integer_search_finds_the_brute_force_minimum():
    f = _Counting([30.4, 22.6, 41.2], [1.0, 3.0, 0.5])
    grid = np.array(list(product(range(25, 36), range(17, 28), range(36, 47))))
    brute = grid[np.argmin(f(grid))]
    f.evaluations = 0
    # a start 3 teeth off: the floor/ceil box misses it, the +-1 polish walks there
    best, e, moves = integer_search(f, np.array([33.2, 19.7, 44.1]), radius=0, polish=True)
    np.testing.assert_array_equal(best, brute)
    assert moves >= 3 and e == pytest.approx(float(f(brute[None])[0]))
    # without polish: the best corner of the floor/ceil box (8 designs)
    f.evaluations = 0
    corner, _, m0 = integer_search(f, np.array([33.2, 19.7, 44.1]), polish=False)
    assert m0 == 0 and f.evaluations == 8
    np.testing.assert_array_equal(corner, [33, 20, 44])


def test_optax_optimizers_reach_a_known_minimum():
    """adam and lbfgs of the config, on (u - 0.3)^2 + 2 (v - 0.7)^2 in the unit box."""
    import jax
    import optax

    target = jnp.array([0.3, 0.7])
    f = lambda u: jnp.sum(jnp.array([1.0, 2.0]) * (u - target) ** 2)  # noqa: E731
    for s in (OptimizerSettings("adam", 200, 0.05), OptimizerSettings("lbfgs", 20)):
        opt = make_optimizer(s)

        @jax.jit
        def step(u, state):
            v, g = jax.value_and_grad(f)(u)
            upd, state = opt.update(g, state, u, value=v, grad=g, value_fn=f)
            return optax.projections.projection_box(optax.apply_updates(u, upd), 0.0, 1.0), state

        u = jnp.array([0.9, 0.1])
        state = opt.init(u)
        for _ in range(s.iterations):
            u, state = step(u, state)
        np.testing.assert_allclose(np.asarray(u), np.asarray(target), atol=2e-3)
    with pytest.raises(ValueError, match="optimizer.name"):
        make_optimizer(OptimizerSettings("no_such_optimizer"))
    with pytest.raises(ValueError, match="optimizer.step_tolerance"):
        OptimizerSettings("sgd", step_tolerance=-1e-4)


def test_variables_box_and_bad_names():
    var = make_variables(2, 17, 85, {"motor_scale": (0.6, 1.4)}, {"oil_level_m": 0.02})
    assert var.names == ("k_1", "k_2", "k_fd", "motor_scale")
    x = np.array([51.0, 26.0, 42.0, 1.0])
    np.testing.assert_allclose(np.asarray(var.to_x(var.to_u(x))), x)
    teeth, params = var.split(jnp.asarray(x))
    assert params == {"oil_level_m": 0.02, "motor_scale": 1.0}
    with pytest.raises(ParameterError, match="optimize.free=bogus: unknown parameter"):
        make_variables(1, 17, 85, {"bogus": (0, 1)}, {})


@pytest.mark.slow
def test_optimize_fgt_end_to_end_matches_the_sweep(tmp_path):
    """FGT on a short cycle: the optimizer's integer design is the exhaustive optimum
    (or within 0.05 %), with its exact energy, fewer evaluations than the sweep."""
    from evtx_jax.studies.optimize import run_optimize
    from evtx_jax.studies import run_sweep
    from test_sweep import cfg_for, short_cycle

    cyc = short_cycle(tmp_path)
    c = cfg_for(["transmission=fgt", f"cycle.name={cyc}"])
    c["sweep"].update(plots=False, checkpoint=False)
    ref = run_sweep(c, tmp_path / "sweep")
    from evtx_jax.config import compose

    oc = compose(["+vehicle=leaf", "transmission=fgt", f"cycle.name={cyc}", "optimize.starts=4",
                  "optimizer.iterations=30", "optimize.compilation_cache=null",
                  f"optimize.reference_summary={tmp_path / 'sweep' / 'summary.json'}"],
                 config_name="optimize")
    s = run_optimize(oc, tmp_path / "opt")
    assert s["reference"]["gap_pct"] <= 0.05
    assert s["evaluations"]["total"] < ref["n_evaluated"]
    on_disk = json.loads((tmp_path / "opt" / "summary.json").read_text())
    assert on_disk["integer"]["teeth"]["gears"] == s["integer"]["teeth"]["gears"]
    assert (tmp_path / "opt" / "history.csv").is_file()
    assert (tmp_path / "opt" / "trajectory.png").is_file()
