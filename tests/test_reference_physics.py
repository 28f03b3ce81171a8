"""The JAX component physics against the reference's independent NumPy versions, at a few hundred
random operating points and geometries (float64).

:mod:`evtx_jax.reference.mesh` and :mod:`evtx_jax.reference.bearings` are written from the
equations of docs/models.md (no import of :mod:`evtx_jax.physics`, no separable form, their own
quadrature), so an error in the JAX models' geometry, kinematics, load sharing, unit
conversions, exponents or factorisation shows here. The reference integrates with 32
Gauss-Legendre nodes per piece (converged: 32 against 128 nodes differ by <= 3e-11, 2e-8 in
the "paper" mode); the JAX model with ``n_quadrature`` (12 by default, 8 in conf/). Relative
tolerances per point, and the largest difference measured at the 300 points of each case:

* 12 nodes, ``mesh_power="integrated"`` (any load sharing, either rolling Q): 1e-7; measured
  sliding <= 2.4e-8, rolling <= 4e-10;
* ``mesh_power="paper"``: 5e-6; measured 1.0e-6 (mu W has an |s|^1.036 end-point singularity
  at the pitch point, where Gauss-Legendre converges slowly);
* 8 nodes (the shipped config): 1e-5; measured 1.2e-6 (sliding), 1.8e-8 (rolling);
* bearings: 1e-10 (closed form, only rounding differs).

The pairs keep >= 2 % of the pitch radius between the path's ends and the interference
points (the design space's 17-tooth pairs keep >= 2.4 %). Closer to interference R_n -> 0 at
the path's end and 12 nodes are no longer enough: 18-degree, 17-tooth pairs at 0.2 % margin
showed 1.2e-4 (found with this test; not a range the sweep reaches).
"""

import equinox as eqx
import jax.numpy as jnp
import numpy as np
import pytest

from evtx_jax.physics.bearings import BearingParams, bearing_loss, default_catalogue
from evtx_jax.physics.gears import GearPair, MeshParams, mesh_rolling_loss, mesh_sliding_loss
from evtx_jax.physics.oil import OIL_PRESETS, oil_state
from evtx_jax.reference.bearings import bearing_power
from evtx_jax.reference.mesh import MeshConstants, contact_ratio, interference_margin, mesh_losses

N_POINTS = 300


@pytest.fixture(autouse=True)
def _float64_at_the_start():
    """These are float64 comparisons (1e-10 for the bearings): x64 on when each test starts,
    not only after the one before (conftest). Twice in a default-tier run (pytest-xdist,
    never reproduced in one process) the bearing case started with x64 off and met float32
    rounding (8e-8); what left it off in that worker is not found."""
    import jax

    if not jax.config.jax_enable_x64:
        jax.config.update("jax_enable_x64", True)
        jax.clear_caches()
    yield


def _mesh_points(seed):
    """Random pairs (spur and helical, 2 % or more from interference), oil temperatures,
    torques and speeds (zeros included)."""
    rng = np.random.default_rng(seed)
    n = N_POINTS
    m = 3 * n
    z1 = rng.integers(17, 41, m).astype(float)
    m_n = rng.uniform(1.5e-3, 4e-3, m)
    beta = np.where(rng.uniform(size=m) < 0.5, 0.0, np.deg2rad(rng.uniform(5, 25, m)))
    alpha_n = np.deg2rad(rng.uniform(18.0, 22.0, m))
    u = rng.uniform(1.0, 5.0, m)
    r_p1 = m_n * z1 / (2 * np.cos(beta))
    # the design space's pairs (17-tooth pinions, 20 deg, ratios 1-5) keep a margin >= 2.4 %
    ok = np.flatnonzero(interference_margin(r_p1, z1, u, beta, alpha_n) > 0.02)[:n]
    assert ok.size == n
    z1, m_n, beta, alpha_n, u, r_p1 = (x[ok] for x in (z1, m_n, beta, alpha_n, u, r_p1))
    b = 16 * m_n * rng.uniform(0.7, 1.3, n)
    temp = rng.uniform(313.15, 393.15, n)
    torque = rng.uniform(-400, 400, n)
    omega = rng.uniform(-50, 1100, n)
    torque[:5] = 0.0
    omega[5:10] = 0.0
    return r_p1, z1, u, b, beta, alpha_n, temp, torque, omega


@eqx.filter_jit
def _jax_mesh(pair, fluid, params, torque, omega):
    return (mesh_sliding_loss(pair, fluid, params, torque, omega),
            mesh_rolling_loss(pair, fluid, params, torque, omega))


@pytest.mark.parametrize("options, rel", [
    (dict(), 1e-7),
    (dict(mesh_power="paper"), 5e-6),
    (dict(rolling_load="thermal"), 1e-7),
    (dict(load_sharing="spur"), 1e-7),
    (dict(load_sharing="helical"), 1e-7),
    (dict(n_quadrature=8), 1e-5),                 # conf/gearbox/analytic.yaml's node count
    (dict(n_quadrature=8, rolling_torque_floor=0.1), 1e-5),   # conf's rolling torque floor
])
def test_mesh_losses_match_independent_numpy(options, rel):
    r_p1, z1, u, b, beta, alpha_n, temp, torque, omega = _mesh_points(
        seed=len(str(options)))
    eps = contact_ratio(r_p1, z1, u, beta, alpha_n)
    assert 1.2 < eps.min() and eps.max() < 2.0            # spur sharing's validity range
    fluid = oil_state(OIL_PRESETS["ev_fluid_id3"], jnp.asarray(temp))
    params = MeshParams(**options)
    pair = GearPair(r_p1=jnp.asarray(r_p1), u=jnp.asarray(u), z1=jnp.asarray(z1),
                    b=jnp.asarray(b), beta=jnp.asarray(beta), alpha_n=jnp.asarray(alpha_n))
    p_sl, p_r = (np.asarray(x) for x in _jax_mesh(pair, fluid, params, jnp.asarray(torque),
                                                 jnp.asarray(omega)))
    ref_sl, ref_r = mesh_losses(r_p1, z1, u, b, beta, alpha_n,
                                np.asarray(fluid.dynamic_viscosity),
                                np.asarray(fluid.pressure_viscosity), np.asarray(fluid.beta_t),
                                torque, omega, MeshConstants.of(params))
    live = (torque != 0) & (omega != 0)
    # with a rolling torque floor T_0 > 0 the rolling loss stays on at T = 0 (continuous there)
    live_r = (omega != 0) if params.rolling_torque_floor > 0 else live
    assert np.all(ref_sl[~live] == 0) and np.all(p_sl[~live] == 0)
    assert np.all(ref_r[~live_r] == 0) and np.all(p_r[~live_r] == 0)
    assert live.sum() >= N_POINTS - 10
    if params.rolling_torque_floor > 0:
        assert np.all(ref_r[live_r & ~live] > 0)
    np.testing.assert_allclose(p_sl[live], ref_sl[live], rtol=rel, atol=0)
    np.testing.assert_allclose(p_r[live_r], ref_r[live_r], rtol=rel, atol=0)
    # real magnitudes: a few W to ~2 kW of sliding at these loads and speeds
    assert 0.5 < np.median(ref_sl[live]) < 2e3 and np.all(ref_r[live] > 0)


@eqx.filter_jit
def _jax_bearing(rows, params, nu, omega, fr, fa):
    return bearing_loss(rows, params, nu, omega, fr, fa)


@pytest.mark.parametrize("drag_exponent, sealed", [("physical", False), ("as_printed", False),
                                                    ("physical", True)])
def test_bearing_loss_matches_independent_numpy(drag_exponent, sealed):
    """``sealed``: conf's defaults beyond the paper, a random sealed share of the bearings
    (SKF RS1 seal moment) and the splash/jet drag above the bath."""
    rng = np.random.default_rng((7 if drag_exponent == "physical" else 8) + 10 * sealed)
    n = N_POINTS
    cat = default_catalogue()
    idx = rng.integers(0, len(cat.names), n)
    rows = cat.row(jnp.asarray(idx))
    d, D = np.asarray(rows.d), np.asarray(rows.D)
    dm = 0.5 * (d + D)
    nu = rng.uniform(5e-6, 40e-6, n)
    omega = rng.uniform(-50, 1100, n)
    omega[:5] = 0.0
    fr = rng.uniform(0, 8000, n)
    fa = np.where(rng.uniform(size=n) < 0.5, 0.0, rng.uniform(0, 1000, n))
    level = np.where(rng.uniform(size=n) < 0.5, 0.0, rng.uniform(0, 1.5, n) * dm)
    seal = rng.uniform(0, 1, n) if sealed else np.zeros(n)
    params = BearingParams(oil_level=jnp.asarray(level), drag_exponent=drag_exponent,
                           seal_fraction=jnp.asarray(seal), splash_drag=sealed)
    got = np.asarray(_jax_bearing(rows, params, jnp.asarray(nu), jnp.asarray(omega),
                                  jnp.asarray(fr), jnp.asarray(fa)))
    ref = bearing_power(d, D, np.asarray(rows.R1), np.asarray(rows.R2), np.asarray(rows.S1),
                        np.asarray(rows.S2), np.asarray(rows.C0), nu, omega, fr, fa, level,
                        drag_exponent=drag_exponent, seal_fraction=seal, splash_drag=sealed)
    assert np.all(ref[:5] == 0) and np.all(got[:5] == 0)
    np.testing.assert_allclose(got, ref, rtol=1e-10, atol=1e-12)
    # docs/models.md §6: a few to a few hundred W per bearing over this range
    assert 1.0 < np.median(ref[5:]) < 500.0
