"""The whole analytic gearbox (``gearbox_analytic.AnalyticGearbox``), float64.

* Leaf baseline FGT (31/17 gear, 74/17 final drive) efficiency map over the motor envelope
  and the two-stage mesh efficiencies (loss-models.md 3.5: 99.0-99.6 % per stage);
* a hand assembly of the component functions (mesh sliding + rolling, spin losses of every
  member at its own speed, 2 bearings per shaft, clutch windage, synchronizer drag of the idle
  2GT gear) against ``loss`` in ``evaluation="direct"``, to 1e-10;
* ``evaluation="tables"`` against ``"direct"``: the loss on the envelope and the CADC cycle
  energy E_ac of a few designs (target 0.1 %);
* the backward fixed point (0 / 1 / 3 iterations) on the CADC E_ac;
* limits (zero speed, sign, monotonicity), no NaN over the whole FGT design space (69 x 69
  teeth) and a 2GT sample, finite gradients w.r.t. continuous ratios, and the paper's printed
  options. Numbers measured with this file are in docs/models.md.
"""

from __future__ import annotations

import copy
from pathlib import Path

import equinox as eqx
import jax
import jax.numpy as jnp
import numpy as np
import pytest
from omegaconf import OmegaConf

from evtx_jax import bearings as B
from evtx_jax import churning as C
from evtx_jax import gears as G
from evtx_jax.gearbox_analytic import build_analytic_gearbox
from evtx_jax.motor import load_leaf_motor
from evtx_jax.oil import air_state, oil_state
from evtx_jax.synchronizer import synchronizer_loss

CONF = Path(__file__).resolve().parent.parent / "conf"
BASE_CFG = OmegaConf.to_container(OmegaConf.load(CONF / "gearbox" / "analytic.yaml"), resolve=True)
T_MAX = 287.0
W_MAX = 1047.2
NT = 17
LEAF = (jnp.array([31 / NT]), 74 / NT)
TWO_GT = (jnp.array([45 / NT, 25 / NT]), 60 / NT)

PRINTED = {"layout": {"shaft_sizing": "paper", "pinion_rule": "as_printed",
                      "output_shaft_rule": "table"},
           "mesh": {"mesh_power": "paper"},
           "churning": {"face_prefactor": "theta_oil_as_printed"},
           "bearing": {"drag_exponent": "as_printed"},
           "clutch": {"formula": "as_printed"},
           "synchronizer": {"power_form": "as_printed"}}


def _merge(base: dict, over: dict) -> dict:
    out = copy.deepcopy(base)
    for k, v in over.items():
        if isinstance(v, dict) and isinstance(out.get(k), dict):
            out[k] = _merge(out[k], v)
        else:
            out[k] = v
    return out


def make_gb(n_gears=1, **over):
    return build_analytic_gearbox(_merge(BASE_CFG, over), n_gears=n_gears,
                                  max_motor_torque=T_MAX, pinion_teeth=NT,
                                  max_input_speed=W_MAX)


@eqx.filter_jit
def prep_loss(gb, ratios, fd, gear, w, t):
    """prepare + loss in one compiled call (any shapes of w, t)."""
    return gb.loss(gb.prepare(ratios, fd), gear, w, t)


def envelope_grid(n_w=36, n_f=25, signed=True):
    """(omega, torque) on the motor envelope: n_w speeds in [0, omega_max], torque fractions of
    T_env(omega) in [-1, 1] (or (0, 1])."""
    motor = load_leaf_motor()
    w = np.linspace(0.0, W_MAX, n_w)
    f = np.linspace(-1.0, 1.0, n_f) if signed else np.linspace(0.0, 1.0, n_f + 1)[1:]
    W, F = np.meshgrid(w, f, indexing="ij")
    T = F * np.asarray(motor.envelope(jnp.asarray(W)))
    return jnp.asarray(W), jnp.asarray(T)


# ----------------------------------------------------------------------------- fixtures
@pytest.fixture(scope="module")
def leaf_map():
    """Baseline FGT losses (tables and direct) on a driving envelope grid."""
    motor = load_leaf_motor()
    w = np.linspace(0.0, W_MAX, 49)[1:]
    t = np.linspace(0.0, T_MAX, 59)[1:]
    W, T = np.meshgrid(w, t, indexing="ij")
    inside = T <= np.asarray(motor.envelope(jnp.asarray(W)))
    out = {"W": W, "T": T, "inside": inside}
    for ev in ("tables", "direct"):
        out[ev] = np.asarray(prep_loss(make_gb(evaluation=ev), *LEAF, 0, jnp.asarray(W),
                                       jnp.asarray(T)))
    return out


@pytest.fixture(scope="module")
def cadc_energy():
    """E_ac [J] on the CADC of a few FGT designs: tables (backward iterations 0, 1, 3) and
    direct (1 iteration), through codesign.simulate_design and config.build_problem."""
    from hydra import compose, initialize_config_dir

    from evtx_jax.codesign import simulate_design
    from evtx_jax.config import build_problem

    designs = [[31, 74], [40, 60], [25, 85]]
    runs = {"tables": [], "direct": ["gearbox.evaluation=direct"],
            "tables_it0": ["gearbox.backward_iterations=0"],
            "tables_it3": ["gearbox.backward_iterations=3"]}
    out = {}
    with initialize_config_dir(str(CONF.resolve()), version_base="1.3"):
        for name, ov in runs.items():
            cfg = compose("sweep", overrides=["+vehicle=leaf", "transmission=fgt", *ov])
            problem, _ = build_problem(cfg)
            out[name] = np.array([float(simulate_design(problem, jnp.asarray(d))[0].energy)
                                  for d in designs])
    return out


# ----------------------------------------------------------------------------- efficiency map
def test_leaf_efficiency_map(leaf_map):
    W, T, inside = leaf_map["W"], leaf_map["T"], leaf_map["inside"]
    eta = 1.0 - leaf_map["tables"] / (W * T)
    # measured: 100 % of the envelope points with T >= 10 N m are above 95 % (min 97.4 %,
    # max 98.5 %); every point of the grid (T >= 4.9 N m) is above 96.7 %
    for t_min, frac in ((25.0, 0.95), (10.0, 0.95)):
        sel = inside & (T >= t_min)
        assert np.mean(eta[sel] > 0.95) >= frac
    sel = inside & (W * T >= 8e3)  # >= 10 % of P_max
    assert np.mean(eta[sel] > 0.95) >= 0.95
    assert np.all(eta[inside] < 0.99)  # two stages of ~99.3-99.5 % plus spin and bearings
    # near zero torque the load-independent losses take over
    gb = make_gb()
    w = jnp.array([300.0, 600.0, 1000.0])
    lo = np.asarray(prep_loss(gb, *LEAF, 0, w, jnp.full(3, 0.5)))
    mid = np.asarray(prep_loss(gb, *LEAF, 0, w, jnp.full(3, 50.0)))
    eta_lo, eta_mid = 1 - lo / (np.asarray(w) * 0.5), 1 - mid / (np.asarray(w) * 50.0)
    assert np.all(eta_lo < 0.95) and np.all(eta_lo < eta_mid - 0.05)
    assert np.all(lo > 0)  # spin losses at zero load


def test_stage_mesh_efficiency_magnitudes():
    gb = make_gb(evaluation="direct")
    lay = gb.layout_of(*LEAF)
    oil = oil_state(gb.oil, gb.temperature_k)
    pairs = gb._pairs(lay)
    row = lambda j: jax.tree_util.tree_map(lambda x: x[j], pairs)  # noqa: E731
    w = jnp.linspace(100.0, W_MAX, 8)[:, None]
    t = jnp.linspace(20.0, T_MAX, 8)[None, :]
    g = lay.ratios[0]
    eta1 = np.asarray(G.mesh_efficiency(row(0), oil, gb.mesh, t, w))
    eta_fd = np.asarray(G.mesh_efficiency(row(1), oil, gb.mesh, t * g, w / g))
    # loss-models.md 3.5: 99.0-99.6 % per stage at medium/high load (measured 99.26-99.40 %
    # for the 31/17 pair, 99.44-99.54 % for the 74/17 final drive)
    for eta in (eta1, eta_fd):
        assert np.all((eta > 0.985) & (eta < 0.996))
    assert np.all(eta_fd > eta1)  # the bigger final-drive gears have the better efficiency


# ----------------------------------------------------------------------------- hand assembly
def _pair(lay, j):
    return G.make_gear_pair(lay.r_p1[j], lay.z1[j], lay.ratio[j],
                            jnp.minimum(lay.b1[j], lay.b2[j]),
                            jnp.rad2deg(lay.helix_angle), jnp.rad2deg(lay.pressure_angle_n))


def hand_loss(gb, ratios, fd, e, w, t):
    """Sum of the component functions for gear e at input speed w and mesh torque t."""
    lay = gb.layout_of(ratios, fd)
    n = gb.n_gears
    oil, air = oil_state(gb.oil, gb.temperature_k), air_state(gb.temperature_k)
    t = abs(t)
    g = [float(x) for x in ratios]
    ge = g[e]
    # mesh: engaged pair e at (t, w), final drive at (t ge, w / ge)
    p = 0.0
    for pair, tt, ww in ((_pair(lay, e), t, w), (_pair(lay, n), t * ge, w / ge)):
        p += G.mesh_sliding_loss(pair, oil, gb.mesh, tt, ww)
        p += G.mesh_rolling_loss(pair, oil, gb.mesh, tt, ww)
    # spin: every member at its own speed; only the final-drive gear dips (default rule)
    members = []
    for j in range(n):   # pinions on shaft 1 at w, (loose) gears j at w / g_j
        members.append((lay.b1[j], lay.r_a1[j], lay.r_f1[j], lay.z1[j], w, 0.0))
        members.append((lay.b2[j], lay.r_a2[j], lay.r_f2[j], lay.z2[j], w / g[j], 0.0))
    w2, w3 = w / ge, w / ge / float(fd)
    members.append((lay.b1[n], lay.r_a1[n], lay.r_f1[n], lay.z1[n], w2, 0.0))
    members.append((lay.b2[n], lay.r_a2[n], lay.r_f2[n], lay.z2[n], w3, float(gb.oil_level)))
    for b, ra, rf, z, ww, depth in members:
        p += C.gear_spin_loss(oil, air, b, ra, rf, z, ww, depth, gb.churning)
    # shafts (none dips: churning 0) and 2 bearings per shaft, loads from the layout
    for k, ww in enumerate((w, w2, w3)):
        p += C.shaft_churning_loss(oil, lay.shaft_radius[k], lay.shaft_length[k], ww, 0.0)
        brg = jax.tree_util.tree_map(lambda x: x[k], lay.bearing)
        f_r = lay.bearing_load_coef[e, k] * t
        p += 2 * B.bearing_loss(brg, gb.layout.bearing, oil.kinematic_viscosity, ww, f_r)
    if n > 1:  # dry clutch windage; synchronizer drag of every idle gear (hub at shaft-2 speed)
        p += C.disc_windage_loss(air, lay.clutch_width, lay.clutch_r_o, w, gb.churning)
        for j in range(n):
            if j != e:
                p += synchronizer_loss(gb.layout.synchronizer, oil.kinematic_viscosity,
                                       oil.density, w2, w / g[j], diameter=lay.syn_diameter[0])
    return float(p)


@pytest.mark.parametrize("n_gears,e", [(1, 0), (2, 0), (2, 1)])
def test_hand_assembled_loss(n_gears, e):
    ratios, fd = LEAF if n_gears == 1 else TWO_GT
    gb0 = make_gb(n_gears, evaluation="direct", backward_iterations=0)
    gb1 = make_gb(n_gears, evaluation="direct", backward_iterations=1)
    for w, t in ((620.0, 95.0), (150.0, -230.0)):
        ref = hand_loss(gb0, ratios, fd, e, w, t)
        got = float(prep_loss(gb0, ratios, fd, e, w, t))
        assert got == pytest.approx(ref, rel=1e-10)
        # one backward step: the meshes carry t + P(t) / w
        ref1 = hand_loss(gb1, ratios, fd, e, w, t + ref / w)
        assert float(prep_loss(gb1, ratios, fd, e, w, t)) == pytest.approx(ref1, rel=1e-10)


# ----------------------------------------------------------------------------- tables vs direct
def test_tables_vs_direct_loss(leaf_map):
    lt, ld, W, T = leaf_map["tables"], leaf_map["direct"], leaf_map["W"], leaf_map["T"]
    rel = np.abs(lt - ld) / ld
    inside = leaf_map["inside"]
    # measured on this grid (omega >= 21.8 rad/s, T >= 4.9 N m): max 0.12 %, 99th percentile
    # ~0.03 %; the error sits at the lowest speeds and torques (uniform speed nodes,
    # sqrt-spaced torque nodes)
    assert rel[inside].max() < 3e-3
    assert np.percentile(rel[inside], 99) < 1e-3
    assert rel[inside & (W >= 100.0) & (T >= 20.0)].max() < 1e-3
    assert np.abs(lt - ld)[inside].max() < 0.2  # [W]
    # braking side and the 2GT (both gears), envelope grid incl. zero speed
    W2, T2 = envelope_grid(24, 17)
    for n_gears, (ratios, fd), gears in ((1, LEAF, (0,)), (2, TWO_GT, (0, 1))):
        gt, gd = make_gb(n_gears), make_gb(n_gears, evaluation="direct")
        for e in gears:
            a = np.asarray(prep_loss(gt, ratios, fd, e, W2, T2))
            b = np.asarray(prep_loss(gd, ratios, fd, e, W2, T2))
            big = (np.asarray(W2) >= 40.0) & (np.abs(np.asarray(T2)) >= 10.0)
            assert np.all((a == 0) == (b == 0))
            assert (np.abs(a - b) / np.where(b > 0, b, 1.0))[big].max() < 3e-3
            assert np.abs(a - b).max() < 0.5


def test_tables_vs_direct_cycle_energy(cadc_energy):
    t, d = cadc_energy["tables"], cadc_energy["direct"]
    assert np.all(np.isfinite(d))
    # target 0.1 %; measured ~4e-6 (31/17 x 74/17: 7.703015 vs 7.702983 kWh)
    assert np.all(np.abs(t - d) / d < 1e-3)
    assert np.all(np.abs(t - d) / d < 2e-5)


def test_backward_fixed_point_cycle_energy(cadc_energy):
    e0, e1, e3 = cadc_energy["tables_it0"], cadc_energy["tables"], cadc_energy["tables_it3"]
    d01 = (e1 - e0) / e1
    d13 = (e3 - e1) / e1
    # measured (baseline): 0 -> 1 iteration +2.4e-4 of E_ac (the mesh carries the loss too),
    # 1 -> 3 iterations +5e-6 (the step left by the default single iteration)
    assert np.all(d01 > 0) and np.all(d01 < 1e-3)
    assert np.all(np.abs(d13) < 2e-5)
    assert np.all(np.abs(d13) < 0.1 * d01)


# ----------------------------------------------------------------------------- limits
@pytest.mark.parametrize("evaluation", ["tables", "direct"])
def test_limits_zero_speed_sign_monotone(evaluation):
    for n_gears, (ratios, fd) in ((1, LEAF), (2, TWO_GT)):
        gb = make_gb(n_gears, evaluation=evaluation)
        gb0 = make_gb(n_gears, evaluation=evaluation, backward_iterations=0)
        w = jnp.linspace(0.0, W_MAX, 40)
        t = jnp.linspace(-T_MAX, T_MAX, 41)
        W, T = jnp.meshgrid(w, t, indexing="ij")
        for e in range(n_gears):
            p = np.asarray(prep_loss(gb, ratios, fd, e, W, T))
            assert np.all(np.isfinite(p)) and np.all(p >= 0)
            assert np.all(p[0] == 0.0)                       # zero speed -> zero loss
            assert np.all(p[1:] > 0)                         # spin losses whenever it turns
            assert np.all(np.diff(p, axis=0) > 0)            # monotone in speed
            pos, neg = p[:, 20:], p[:, 20::-1]               # |T| increasing from 0
            assert np.all(np.diff(pos[1:], axis=1) > 0)
            assert np.all(np.diff(neg[1:], axis=1) > 0)
            assert np.all(pos[1:] >= neg[1:])                # driving carries T + loss/omega
            # without the backward step the loss depends on |T| only
            p0 = np.asarray(prep_loss(gb0, ratios, fd, e, W, T))
            np.testing.assert_allclose(p0[:, 20:], p0[:, 20::-1], rtol=1e-12)
            assert np.all(p0[:, 20:] <= pos)


def _fgt_design_space():
    k = np.arange(17, 86)
    K1, KF = np.meshgrid(k, k, indexing="ij")
    return jnp.asarray(K1.ravel() / NT), jnp.asarray(KF.ravel() / NT)


def test_no_nan_whole_fgt_design_space():
    """All 69 x 69 teeth pairs (17..85), the full signed envelope, tables evaluation."""
    gb = make_gb()
    W, T = envelope_grid(20, 13)
    g1, gf = _fgt_design_space()

    @jax.jit
    def one(x):
        p = prep_loss(gb, x[0][None], x[1], 0, W, T)
        return jnp.stack([jnp.all(jnp.isfinite(p)), jnp.all(p >= 0), jnp.all(p[0] == 0),
                          jnp.all(p[1:] > 0)])

    flags = np.asarray(jax.lax.map(one, jnp.stack([g1, gf], -1), batch_size=512))
    assert flags.shape == (69 * 69, 4) and flags.all()
    # direct evaluation: the corners of the space and the feasible band k1 kfd <= 2703
    gd = make_gb(evaluation="direct")
    for k1, kf in ((17, 17), (17, 85), (85, 17), (85, 85), (31, 74), (51, 53)):
        p = np.asarray(prep_loss(gd, jnp.array([k1 / NT]), kf / NT, 0, W, T))
        assert np.all(np.isfinite(p)) and np.all(p >= 0) and np.all(p[0] == 0)


def test_no_nan_2gt_sample():
    rng = np.random.default_rng(0)
    k = rng.integers(17, 86, size=(48, 3))
    k[:, :2] = np.sort(k[:, :2], axis=1)[:, ::-1]   # gamma_1 >= gamma_2
    k = np.concatenate([k, [[85, 17, 85], [85, 84, 17], [18, 17, 17]]])
    gb = make_gb(2)
    W, T = envelope_grid(16, 11)

    @jax.jit
    def one(x):
        p = jnp.stack([prep_loss(gb, x[:2], x[2], e, W, T) for e in range(2)])
        return jnp.stack([jnp.all(jnp.isfinite(p)), jnp.all(p >= 0), jnp.all(p[:, 0] == 0)])

    flags = np.asarray(jax.lax.map(one, jnp.asarray(k / NT)))
    assert flags.all()
    gd = make_gb(2, evaluation="direct")
    for row in k[-4:]:
        for e in range(2):
            p = np.asarray(prep_loss(gd, jnp.asarray(row[:2] / NT), row[2] / NT, e, W, T))
            assert np.all(np.isfinite(p)) and np.all(p >= 0)


@pytest.mark.parametrize("evaluation", ["tables", "direct"])
def test_gradient_wrt_ratios_finite(evaluation):
    w = jnp.array([0.0, 30.0, 300.0, 900.0])
    t = jnp.array([50.0, -120.0, 200.0, 40.0])
    for n_gears, (ratios, fd) in ((1, LEAF), (2, TWO_GT)):
        gb = make_gb(n_gears, evaluation=evaluation)

        def total(r, f):
            return sum(jnp.sum(prep_loss(gb, r, f, e, w, t)) for e in range(n_gears))

        gr, gf = jax.grad(total, argnums=(0, 1))(ratios, jnp.asarray(fd))
        assert np.all(np.isfinite(np.asarray(gr))) and np.isfinite(float(gf))
        assert np.any(np.asarray(gr) != 0) and float(gf) != 0


def test_cycle_energy_gradient_finite():
    """d E_ac / d (continuous teeth) of the baseline on the CADC (tables) is finite."""
    from evtx_jax.codesign import evaluate_design
    from evtx_jax.config import build_problem
    from hydra import compose, initialize_config_dir

    with initialize_config_dir(str(CONF.resolve()), version_base="1.3"):
        cfg = compose("sweep", overrides=["+vehicle=leaf", "transmission=fgt"])
    problem, _ = build_problem(cfg)
    grad = eqx.filter_jit(jax.grad(lambda x: evaluate_design(problem, x).energy))
    g = np.asarray(grad(jnp.array([31.0, 74.0])))
    assert np.all(np.isfinite(g)) and np.any(g != 0)


# ----------------------------------------------------------------------------- printed options
@pytest.mark.parametrize("n_gears", [1, 2])
def test_paper_printed_options_run(n_gears):
    """Every printed form at once (plus a bearing oil level so the printed drag exponent acts)."""
    ratios, fd = LEAF if n_gears == 1 else TWO_GT
    over = _merge(PRINTED, {"bearing": {"oil_level": 0.01}})
    W, T = envelope_grid(20, 13)
    for ev in ("tables", "direct"):
        gb = make_gb(n_gears, evaluation=ev, **over)
        st = gb.prepare(ratios, fd)
        assert np.isfinite(float(st.mass_kg)) and float(st.mass_kg) > 500  # as-printed shafts
        for e in range(n_gears):
            p = np.asarray(prep_loss(gb, ratios, fd, e, W, T))
            assert np.all(np.isfinite(p)) and np.all(p >= 0) and np.all(p[0] == 0)
    # the printed forms load the gearbox more than the defaults
    p_def = np.asarray(prep_loss(make_gb(n_gears), ratios, fd, 0, W, T))
    assert np.all(p[1:] > p_def[1:])
