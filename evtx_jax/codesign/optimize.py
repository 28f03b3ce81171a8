"""Gradient-based co-design: optax on the relaxed objective, then exact integer rounding.

The variables are the teeth ``k = [k_1..k_N, k_fd]`` (continuous, gamma = k / N_t) and,
optionally, continuous parameters of :data:`evtx_jax.codesign.relaxed.PARAMETERS`. Each
lives in a box [lo, hi] and is optimised as u = (x - lo) / (hi - lo) in [0, 1] (one
scale for all: a step of the optimizer is a fraction of each box), projected back onto
the box after every update. Several starts run at once (the step is vmapped over them);
the objective is :func:`evtx_jax.codesign.relaxed.relaxed_energy` in kWh.

**Monotone steps.** The relaxed E_ac is smooth only piecewise: the bearing catalogue
choice makes it jump (up to +0.36 % measured, :mod:`evtx_jax.codesign.relaxed`), and
Adam's first step is ~``learning_rate`` of the box in every coordinate whatever the
gradient's size (1.4 teeth: it crossed such a jump on every start, which then ended
above its start, the behaviour of the issue). Two measures, both on by default:

* each start holds the bearing rows of its start design
  (:func:`evtx_jax.codesign.relaxed.hold_bearings`): the catalogue steps become the walls
  of a cell, and the iterates are projected onto that cell (:func:`_project`, walls that
  are planes in log-teeth) as onto the box;
* an update d of the optax optimizer is not applied blindly: the trials
  P(u + f s d) for the factors f of ``line_search`` (default 4, 1, 1/4, 1/16) are
  evaluated at once (vmapped, value and gradient), the best is taken if it lowers the
  relaxed value, else u is kept; the step scale s becomes f s of the accepted trial
  (shrinks by the smallest factor on a rejection); one more trial is the current point
  with the bearing rows the catalogue picks there (a start that began with thicker
  shafts moves to the smaller bearings once it is past their wall). The relaxed value
  of every start therefore never rises (a batched backtracking line search along the optimizer's
  direction; the accepted trial's gradient is the next step's);
* the same factors are tried along the update's split component too: the direction that
  keeps every overall ratio gamma_j gamma_fd (log k_j + a for all gears, log k_fd - a).
  E_ac on the cycle depends on the overall ratios only, and it has kinks in them (with the
  midpoint scheme a V in k_1 k_fd: FGT, 240 s of the CADC urban part, at 55/17 x 56.6/17
  dE/dlog(k_1 k_fd) jumps from -5.1 to +5.5 Wh while dE/d(split) is a smooth -0.24 Wh):
  there the full step zigzags across the kink and the line search shrinks it to nothing
  (measured: the start stopped 5 teeth from the integer optimum), while the split, the
  gearbox's own mass and losses, still descends. A sized problem also tries the steps
  along the sizes alone. An iteration costs (2 or 3) len(line_search) (+ 1 with held
  bearings) evaluations per start.

After the continuous search the answer is made a real design: the integer teeth of the
box floor(k) .. ceil(k) (widened by ``radius``) around each kept start's best iterate are
evaluated exactly (by the evaluator the caller passes: :data:`Evaluator`, the application's
chunk loop :func:`evtx_jax.engine.chunks.design_energies`; default :func:`batch_energies`,
i.e. ``evaluate_batch``, with the catalogue's own bearing choice) and then improved by an
exact local search on the grid (move to the best of the 3^(N+1) - 1 neighbours at +-1 tooth
while that lowers E_ac). Continuous component / motor parameters are not rounded: they stay
at the continuous optimum of their start.

Design evaluations are counted: one per objective or gradient evaluation and start (a
value-and-gradient evaluation counts as one, as does each line-search trial),
plus every integer design evaluated exactly (the starts' coarse sweep included).
"""

from __future__ import annotations

import dataclasses
import functools
import sys
import time
from collections.abc import Callable
from itertools import product

import equinox as eqx
import jax
import jax.numpy as jnp
import numpy as np
import optax

from evtx_jax.codesign.designspace import DesignSpace, enumerate_designs, teeth_bounds
from evtx_jax.codesign.prefilter import prefilter_lossless
from evtx_jax.codesign.problem import Problem, evaluate_batch
from evtx_jax.codesign.relaxed import (PARAMETERS, RelaxSpec, apply_parameters, bearing_rows,
                                       cell_log_limits, hold_bearings, relaxed_energy,
                                       selected_rows)
from evtx_jax.units import J_TO_KWH
from evtx_jax.errors import ParameterError

__all__ = ["Variables", "OptimizerSettings", "make_optimizer", "run_starts",
           "exact_energies", "integer_search", "coarse_starts", "valid_mask", "Evaluator",
           "batch_energies"]

#: The exact evaluation of integer designs: ``evaluate(problem, designs (n, N+1)) -> E_ac
#: [J] (n,)`` (+inf where infeasible). The optimizer is given it; it never evaluates by
#: itself (the application passes its chunk loop).
Evaluator = Callable[[Problem, np.ndarray], np.ndarray]


def batch_energies(problem: Problem, designs: np.ndarray) -> np.ndarray:
    """The default :data:`Evaluator`: one :func:`~evtx_jax.codesign.problem.evaluate_batch`
    of all designs (no chunks; for small sets)."""
    return np.asarray(evaluate_batch(problem, jnp.asarray(designs, jnp.int32)).energy, float)


@dataclasses.dataclass(frozen=True)
class Variables:
    """The optimised variables: names, box bounds and the fixed parameters.

    ``names`` are ``k_1..k_N, k_fd`` followed by the free parameters; ``fixed`` holds
    parameters set to a value but not optimised."""

    n_gears: int
    names: tuple
    lo: np.ndarray
    hi: np.ndarray
    fixed: dict

    @property
    def n_teeth(self) -> int:
        return self.n_gears + 1

    @property
    def free_parameters(self) -> tuple:
        return self.names[self.n_teeth:]

    def to_u(self, x):
        return (np.asarray(x, float) - self.lo) / (self.hi - self.lo)

    def to_x(self, u):
        return self.lo + jnp.asarray(u) * (self.hi - self.lo)

    def split(self, x, fixed=None):
        """(teeth (N+1,), params dict incl. the fixed ones) of one physical vector x;
        ``fixed`` (traced values of the fixed parameters) overrides ``self.fixed``."""
        params = dict(self.fixed if fixed is None else fixed)
        params.update({n: x[self.n_teeth + i] for i, n in enumerate(self.free_parameters)})
        return x[: self.n_teeth], params


def make_variables(n_gears: int, teeth_lo: int, teeth_hi: int, free: dict,
                   fixed: dict) -> Variables:
    """``free``: {name: (lo, hi)} of optimised parameters; ``fixed``: {name: value}."""
    for name in list(free) + list(fixed):
        if name not in PARAMETERS:
            raise ParameterError("optimize.free", name, f"unknown parameter; choose one of {PARAMETERS}")
    names = tuple([f"k_{j + 1}" for j in range(n_gears)] + ["k_fd"] + list(free))
    lo = np.array([teeth_lo] * (n_gears + 1) + [float(b[0]) for b in free.values()], float)
    hi = np.array([teeth_hi] * (n_gears + 1) + [float(b[1]) for b in free.values()], float)
    if np.any(hi <= lo):
        bad = names[int(np.argmax(hi <= lo))]
        raise ParameterError(f"optimize.bounds.{bad}", [float(lo[names.index(bad)]), float(hi[names.index(bad)])],
                             "lower bound must be below the upper one")
    return Variables(n_gears, names, lo, hi, dict(fixed))


@dataclasses.dataclass(frozen=True)
class OptimizerSettings:
    """``name``: an optax optimizer (``adam``, ``adamw``, ``sgd``, ``lion``, ... any
    ``optax.<name>(learning_rate)``) or ``lbfgs``; ``learning_rate`` in box fractions
    per step, cosine-decayed to ``final_lr_fraction`` of itself over ``iterations``.
    ``clip_norm`` [kWh per box]: the gradient is clipped to this global norm first
    (``optax.clip_by_global_norm``): a step into an infeasible region meets the penalty's
    gradient (~1e3 there against ~1 inside), which would otherwise fill Adam's second
    moment and stall it for tens of iterations (observed); ``None``: no clipping.
    ``line_search``: the step factors tried at once per iteration (module docstring,
    "Monotone steps"; ``None``: the optax update applied as it is, which may climb);
    L-BFGS keeps its own zoom line search. ``step_tolerance`` (with ``line_search``): the
    search stops before ``iterations`` once, in two iterations in a row, no trial of any
    start moves any variable by more than this fraction of its box (1e-4: 0.007 teeth on a
    68-tooth box; the rejected steps shrink the scale by the smallest factor, so a start
    that can no longer descend reaches it in a few iterations); ``None``: every iteration
    runs."""

    name: str = "adam"
    iterations: int = 60
    learning_rate: float = 0.02
    final_lr_fraction: float = 0.05
    memory_size: int = 10
    clip_norm: float | None = 1.0
    line_search: tuple | None = (4.0, 1.0, 0.25, 0.0625)
    step_tolerance: float | None = 1e-4

    def __post_init__(self):
        tol = self.step_tolerance
        if tol is not None and not (float(tol) >= 0):
            raise ParameterError("optimizer.step_tolerance", tol, "must be >= 0 or null")
        ls = self.line_search
        if ls is not None:
            ls = tuple(float(f) for f in ls)
            if not ls or not all(f > 0 for f in ls):
                raise ValueError(f"optimizer.line_search must be positive factors, got {ls}")
            object.__setattr__(self, "line_search", ls)


@functools.lru_cache(maxsize=16)
def make_optimizer(s: OptimizerSettings) -> optax.GradientTransformation:
    if s.iterations < 1:
        raise ParameterError("optimizer.iterations", s.iterations, "must be >= 1")
    if s.name == "lbfgs":
        return optax.lbfgs(memory_size=int(s.memory_size))
    factory = getattr(optax, s.name, None)
    if factory is None or not callable(factory):
        raise ParameterError("optimizer.name", s.name, "not an optax optimizer")
    if not s.learning_rate > 0:
        raise ParameterError("optimizer.learning_rate", s.learning_rate, "must be > 0")
    sched = optax.cosine_decay_schedule(float(s.learning_rate), int(s.iterations),
                                        alpha=float(s.final_lr_fraction))
    opt = factory(learning_rate=sched)
    if s.clip_norm:
        opt = optax.chain(optax.clip_by_global_norm(float(s.clip_norm)), opt)
    return opt


def _objective(problem, spec, var: "Variables | _HashableVariables", u, fixed):
    """Relaxed E_ac [kWh] of one normalised vector u, with its aux."""
    teeth, params = var.split(var.to_x(u), fixed)
    val, aux = relaxed_energy(problem, teeth, params, spec)
    return val * J_TO_KWH, aux


@eqx.filter_jit
def _adam_step(problem, spec, var_static, opt, fixed, u, state, rows):
    var = var_static

    def one(u, state, rows_s):
        prob = hold_bearings(problem, rows_s)
        (v, aux), g = jax.value_and_grad(lambda x: _objective(prob, spec, var, x, fixed),
                                         has_aux=True)(u)
        upd, state = opt.update(g, state, u)
        un = _project(prob, var, optax.apply_updates(u, upd), fixed)
        return un, state, v, aux["energy"] * J_TO_KWH, aux["feasible"], jnp.linalg.norm(g), \
            jnp.ones((), jnp.int32)

    return jax.vmap(one)(u, state, rows)


@eqx.filter_jit
def _lbfgs_step(problem, spec, var_static, opt, fixed, u, state, rows):
    var = var_static

    def one(u, state, rows_s):
        prob = hold_bearings(problem, rows_s)
        f = lambda x: _objective(prob, spec, var, x, fixed)[0]  # noqa: E731
        v, g = optax.value_and_grad_from_state(f)(u, state=state)
        upd, state = opt.update(g, state, u, value=v, grad=g, value_fn=f)
        un = _project(prob, var, optax.apply_updates(u, upd), fixed)
        _, aux = _objective(prob, spec, var, u, fixed)
        n1 = optax.tree_utils.tree_get(state, "num_linesearch_steps")
        # the gradient at u (reused from the last line search after the first step), the
        # line-search trials (value and gradient each) and the aux evaluation at u
        return un, state, v, aux["energy"] * J_TO_KWH, aux["feasible"], jnp.linalg.norm(g), \
            jnp.asarray(n1, jnp.int32) + 2

    return jax.vmap(one)(u, state, rows)


def _project(problem, var, u, fixed):
    """u projected onto the box [0, 1] and onto the held bearings' cell (module docstring):
    in log-teeth the walls are log k_max <= A_2 and log k_max + log k_fd <= A_3; a point
    beyond A_3 moves back along the wall's normal (k_max and k_fd by the same factor), then
    k_max is capped at A_2 and at A_3 - log k_fd, and every k_j at that k_max. Inside the
    cell the point is unchanged."""
    lo = jnp.asarray(var.lo, u.dtype)
    hi = jnp.asarray(var.hi, u.dtype)
    u = jnp.clip(u, 0.0, 1.0)
    x = lo + u * (hi - lo)
    nk = var.n_teeth
    teeth, params = var.split(x, fixed)
    a2, a3 = cell_log_limits(apply_parameters(problem, params))
    la, lb = jnp.log(teeth[:-1]), jnp.log(teeth[-1])
    top = jnp.max(la)
    over = jnp.maximum(top + lb - a3, 0.0)
    top_n, lb_n = top - 0.5 * over, lb - 0.5 * over
    lb_n = jnp.clip(lb_n, jnp.log(lo[nk - 1]), jnp.log(hi[nk - 1]))
    top_n = jnp.minimum(jnp.minimum(top_n, a2), a3 - lb_n)
    moved = (over > 0) | (top > a2)
    k_new = jnp.exp(jnp.concatenate([jnp.minimum(la, top_n), lb_n[None]]))
    x = x.at[:nk].set(jnp.where(moved, k_new, teeth))
    return jnp.clip((x - lo) / (hi - lo), 0.0, 1.0)


@eqx.filter_jit
def _search_step(problem, spec, var_static, opt, fixed, rows, factors, init, u, v, g,
                 scale, state):
    """One monotone step of every start (vmapped): the optax update d = opt(g) from the
    accepted point u, the trials P(u + f scale d) for every factor f, and u itself with the
    bearing rows the catalogue picks there (smaller than the held ones where the start's
    shafts were thicker), all evaluated at once (value and gradient); the best trial is
    taken if it lowers the value, else u is kept and the scale shrunk by the smallest
    factor (module docstring). Returns the new (u, v, g, scale, state, rows) and, of the
    accepted point, E_ac [kWh], feasibility, acceptance, |g|, the evaluations and the
    largest move of any variable among the trials [box fractions]."""
    var = var_static

    def one(u, v, g, scale, state, rows_s):
        prob = hold_bearings(problem, rows_s)
        upd, new_state = opt.update(g, state, u)
        trials = jax.vmap(lambda f: _project(prob, var, u + f * scale * upd, fixed))(factors)
        k = factors.shape[0]
        n_dir = 1
        if getattr(problem, "sizing", None) is not None and var.free_parameters:
            # a sized problem: the same steps along the sizes alone too, so that a
            # start whose teeth are held by a wall still moves its sizes
            only = (jnp.arange(u.shape[0]) >= var.n_teeth).astype(u.dtype)
            trials = jnp.concatenate([trials, jax.vmap(
                lambda f: _project(prob, var, u + f * scale * upd * only, fixed))(factors)], 0)
            n_dir = 2
        # the same steps along the split alone: the update's component along the one
        # direction that keeps every overall ratio gamma_j gamma_fd (log k_j + a for every
        # gear, log k_fd - a; the sizes held). The cycle's operating points depend on the
        # overall ratios only, and E_ac has kinks in them (a V in k_1 k_fd on the CADC with
        # the midpoint scheme, dE/dlog(k_1 k_fd) -5.1 -> +5.5 Wh across 0.2 %), where the
        # full step zigzags and the line search shrinks it to nothing; along the split
        # (the gearbox's mass and losses) E_ac is smooth there
        x_u = var.to_x(u)
        kt = x_u[: var.n_teeth]
        span_t = jnp.asarray(var.hi - var.lo, u.dtype)[: var.n_teeth]
        dl = upd[: var.n_teeth] * span_t / kt                      # d log k of the update
        sgn = jnp.concatenate([jnp.ones((var.n_gears,), u.dtype), -jnp.ones((1,), u.dtype)])
        # its size is the update's projection, its sign the descent one of the gradient
        # (the box-normalised update weighs the log-teeth unequally)
        slope = jnp.sum(g[: var.n_teeth] * kt / span_t * sgn)      # dE / da
        a = -jnp.sign(slope) * jnp.abs(jnp.sum(dl * sgn)) / var.n_teeth
        d_split = jnp.zeros_like(u).at[: var.n_teeth].set(a * sgn * kt / span_t)
        trials = jnp.concatenate([trials, jax.vmap(
            lambda f: _project(prob, var, u + f * scale * d_split, fixed))(factors)], 0)
        n_dir += 1
        k_all = n_dir * k
        if rows_s is not None:
            teeth, params = var.split(var.to_x(u), fixed)
            sel = selected_rows(apply_parameters(problem, params), teeth)
            trials = jnp.concatenate([trials, u[None]], 0)
            trial_rows = jnp.concatenate([jnp.tile(rows_s[None], (k_all, 1)), sel[None]], 0)
        else:
            trial_rows = None

        def ev(x, r):
            return _objective(hold_bearings(problem, r), spec, var, x, fixed)

        (vk, aux), gk = jax.vmap(jax.value_and_grad(ev, has_aux=True))(trials, trial_rows)
        vk = jnp.where(jnp.isfinite(vk), vk, jnp.inf)
        j = jnp.argmin(vk)
        acc = vk[j] < v
        take = lambda a, b: jnp.where(acc, a, b)  # noqa: E731
        keep_state = acc & ~init & (j < k_all)
        state_n = jax.tree_util.tree_map(lambda a, b: jnp.where(keep_state, a, b),
                                         new_state, state)
        f_acc = jnp.where(j < k_all, factors[jnp.minimum(j, k_all - 1) % k], 1.0)
        scale_n = jnp.where(init, scale,
                            jnp.where(acc, jnp.clip(scale * f_acc, 1e-8, 1e2),
                                      jnp.maximum(scale * jnp.min(factors), 1e-8)))
        g_n = take(gk[j], g)
        rows_n = None if rows_s is None else take(trial_rows[j], rows_s)
        return (take(trials[j], u), take(vk[j], v), g_n, scale_n, state_n, rows_n,
                aux["energy"][j] * J_TO_KWH, aux["feasible"][j], acc, jnp.linalg.norm(g_n),
                jnp.asarray(trials.shape[0], jnp.int32), jnp.max(jnp.abs(trials - u[None])))

    return jax.vmap(one)(u, v, g, scale, state, rows)


def run_starts(problem: Problem, spec: RelaxSpec, var: Variables, x0: np.ndarray,
               settings: OptimizerSettings, progress=True, hold=True):
    """Optimise from every row of ``x0`` (S, n_vars) (physical units) at once.

    With ``settings.line_search`` (all optax optimizers but L-BFGS, which has its own) the
    steps are monotone (module docstring); ``hold``: each start holds the bearing rows of
    its start design (:func:`evtx_jax.codesign.relaxed.hold_bearings`) and its iterates
    are projected onto their cell.

    Returns a dict: ``history`` (list of per-iteration rows per start; iteration 0 is the
    start), ``best_x`` (S, n_vars) the best feasible (else lowest-valued) iterate of each
    start, ``best_value`` (S,) kWh, ``best_feasible`` (S,), ``rows`` (S, 3) the held
    bearing rows (or ``None``), ``evaluations`` (int)."""
    opt = make_optimizer(settings)
    dtype = problem.cycle.v.dtype
    u = jnp.asarray(np.clip(var.to_u(x0), 0.0, 1.0), dtype)
    state = jax.vmap(opt.init)(u)
    var_h = _HashableVariables.of(var)
    # the fixed parameters' values are traced (a new value does not recompile the step)
    fixed = {k: jnp.asarray(v, dtype) for k, v in var.fixed.items()}
    s_n = u.shape[0]
    rows = None
    if hold:
        per = [bearing_rows(apply_parameters(problem, var.split(np.asarray(x, float))[1]),
                            var.split(np.asarray(x, float))[0]) for x in np.asarray(x0)]
        rows = None if per[0] is None else jnp.asarray(np.stack(per), jnp.int32)
    best_v = np.full(s_n, np.inf)
    best_feas = np.zeros(s_n, bool)
    best_x = np.asarray(x0, float).copy()
    history = []
    evals = 0
    t0 = time.perf_counter()
    search = settings.name != "lbfgs" and settings.line_search is not None
    if search:
        factors = jnp.asarray(settings.line_search, dtype)
        v = jnp.full((s_n,), jnp.inf, dtype)
        g = jnp.zeros_like(u)
        scale = jnp.ones((s_n,), dtype)
    n_iter = int(settings.iterations)
    tol = settings.step_tolerance if search else None
    still, stopped = 0, None
    for it in range(n_iter + (1 if search else 0)):
        u_prev = np.asarray(u)
        if search:
            init = jnp.asarray(it == 0)
            u, v, g, scale, state, rows, e, feas, acc, gn, ne, move = _search_step(
                problem, spec, var_h, opt, fixed, rows, factors * (0.0 if it == 0 else 1.0),
                init, u, v, g, scale, state)
            vals, x_row = np.asarray(v), np.asarray(var.to_x(u))
            extra = {"accepted": np.asarray(acc), "step_scale": np.asarray(scale),
                     "max_move": np.asarray(move)}
        else:
            step = _lbfgs_step if settings.name == "lbfgs" else _adam_step
            u, state, vals, e, feas, gn, ne = step(problem, spec, var_h, opt, fixed, u, state,
                                                   rows)
            vals, x_row = np.asarray(vals), np.asarray(var.to_x(u_prev))
            extra = {}
        e, feas, gn = (np.asarray(a) for a in (e, feas, gn))
        evals += int(np.sum(ne))
        for s in range(s_n):
            history.append({"iteration": it, "start": s, "value_kwh": float(vals[s]),
                            "energy_kwh": float(e[s]), "feasible": bool(feas[s]),
                            "grad_norm": float(gn[s]),
                            **{k: float(a[s]) for k, a in extra.items()},
                            **{n: float(x_row[s, i]) for i, n in enumerate(var.names)}})
            better = (feas[s] and (not best_feas[s] or vals[s] < best_v[s])) or \
                (not best_feas[s] and not feas[s] and vals[s] < best_v[s])
            if better:
                best_v[s], best_feas[s], best_x[s] = vals[s], feas[s], x_row[s]
        if progress:
            i = int(np.argmin(np.where(best_feas, best_v, np.inf))) if best_feas.any() else \
                int(np.argmin(best_v))
            print(f"  iter {it:3d}/{n_iter}: value min {np.min(vals):.5f} "
                  f"mean {np.mean(vals):.5f} kWh, feasible {int(feas.sum())}/{s_n}, "
                  f"best {best_v[i]:.5f} kWh at {np.round(best_x[i], 3).tolist()}, "
                  f"|grad| {np.median(gn):.3g}, {evals} evaluations, "
                  f"{time.perf_counter() - t0:.1f} s", file=sys.stderr)
        if tol is not None and it > 0:
            still = still + 1 if float(np.max(extra["max_move"])) <= tol else 0
            if still >= 2 and it < n_iter:
                stopped = it
                if progress:
                    print(f"  stopped after iteration {it}: no trial of any start moved a "
                          f"variable by more than {tol:g} of its box in two iterations",
                          file=sys.stderr)
                break
    return {"history": history, "best_x": best_x, "best_value": best_v,
            "best_feasible": best_feas, "evaluations": evals,
            "rows": None if rows is None else np.asarray(rows),
            "iterations_run": it, "stopped_early": stopped is not None}


class _HashableVariables:
    """Variables with value-based hash/eq (numpy bounds as tuples), a static jit arg."""

    def __init__(self, var: Variables):
        self._var = var
        self._key = (var.n_gears, var.names, tuple(var.lo), tuple(var.hi),
                     tuple(sorted(var.fixed)))

    @classmethod
    def of(cls, var):
        return cls(var)

    def __hash__(self):
        return hash(self._key)

    def __eq__(self, other):
        return isinstance(other, _HashableVariables) and self._key == other._key

    def __getattr__(self, name):
        return getattr(self._var, name)


# ------------------------------------------------------------------ exact integer part
def valid_mask(designs: np.ndarray, space: DesignSpace, teeth_lo: int, teeth_hi: int,
               motor_scale: float = 1.0) -> np.ndarray:
    """Integer designs inside the grid's bounds, decreasing, and passing the static
    constraints (gradeability scaled by 1 / motor_scale: T_max' = k_m T_max)."""
    d = np.asarray(designs)
    n = space.n_gears
    ok = np.all((d >= teeth_lo) & (d <= teeth_hi), axis=1)
    if n > 1:
        ok &= np.all(d[:, : n - 1] > d[:, 1:n], axis=1)
    lowest = d[:, n - 1] * d[:, -1]
    first = d[:, 0] * d[:, -1]
    ok &= lowest <= space.top_speed_max_product
    ok &= first * motor_scale >= space.grade_min_product - 1e-9
    return ok


def exact_energies(problem: Problem, designs: np.ndarray,
                   evaluate: Evaluator = batch_energies) -> tuple[np.ndarray, int]:
    """E_ac [J] of integer designs by the sweep's exact evaluation (+inf if infeasible)
    and the number evaluated: the lossless prefilter drops (as +inf) designs that cannot
    follow the cycle, as in the sweep."""
    designs = np.asarray(designs, np.int64)
    out = np.full(designs.shape[0], np.inf)
    if designs.shape[0] == 0:
        return out, 0
    ok = prefilter_lossless(problem, designs)
    if ok.any():
        out[ok] = np.asarray(evaluate(problem, designs[ok]), float)
    return out, int(ok.sum())


class ExactCache:
    """Exact energies of integer designs, each evaluated once (and counted)."""

    def __init__(self, problem, space, teeth_lo, teeth_hi, motor_scale,
                 evaluate: Evaluator = batch_energies):
        self.problem, self.space = problem, space
        self.lo, self.hi, self.k = teeth_lo, teeth_hi, motor_scale
        self.evaluate = evaluate
        self.energy: dict = {}
        self.evaluations = 0

    def __call__(self, designs: np.ndarray) -> np.ndarray:
        designs = np.asarray(designs, np.int64).reshape(-1, self.space.n_gears + 1)
        new = [tuple(d) for d in designs if tuple(d) not in self.energy]
        new = np.array(sorted(set(new)), np.int64).reshape(-1, designs.shape[1])
        if new.shape[0]:
            ok = valid_mask(new, self.space, self.lo, self.hi, self.k)
            e = np.full(new.shape[0], np.inf)
            if ok.any():
                # no prefilter here: its table's shape varies; infeasible designs get
                # +inf anyway (the evaluator keeps one compiled shape for every call)
                todo = new[ok]
                e[ok] = np.asarray(self.evaluate(self.problem, todo), float)
                self.evaluations += int(todo.shape[0])
            self.energy.update({tuple(d): float(v) for d, v in zip(new, e)})
        return np.array([self.energy[tuple(d)] for d in designs])


def integer_search(cache: Callable[[np.ndarray], np.ndarray], teeth: np.ndarray, radius: int = 0,
                   polish: bool = True, max_moves: int = 50):
    """Exact integer design near continuous ``teeth``: the box floor - radius .. ceil +
    radius, then (``polish``) steepest descent over the +-1 neighbours.
    Returns (best integer teeth, its E_ac [J], number of polish moves)."""
    t = np.asarray(teeth, float)
    axes = [range(int(np.floor(x)) - radius, int(np.ceil(x)) + radius + 1) for x in t]
    box = np.array(list(product(*axes)), np.int64)
    e = cache(box)
    i = int(np.argmin(e))
    best, best_e = box[i], float(e[i])
    moves = 0
    if polish and np.isfinite(best_e):
        steps = np.array([s for s in product((-1, 0, 1), repeat=t.shape[0]) if any(s)],
                         np.int64)
        while moves < max_moves:
            nb = best[None] + steps
            en = cache(nb)
            j = int(np.argmin(en))
            if not en[j] < best_e:
                break
            best, best_e = nb[j], float(en[j])
            moves += 1
    return best, best_e, moves


def coarse_starts(problem: Problem, space: DesignSpace, teeth_step: int, ratio_min,
                  ratio_max, n_starts: int, motor_scale: float = 1.0,
                  evaluate: Evaluator = batch_energies):
    """The best ``n_starts`` designs of a coarse exhaustive sweep (teeth step
    ``teeth_step``) and the number of designs it evaluated."""
    nt = problem.pinion_teeth
    lo, hi, _ = teeth_bounds(nt, ratio_min, ratio_max)
    cands = enumerate_designs(space.n_gears, nt, ratio_min, ratio_max, teeth_step)
    cands = cands[valid_mask(cands, space, lo, hi, motor_scale)]
    e, n_eval = exact_energies(problem, cands, evaluate)
    order = np.argsort(e)
    keep = [i for i in order[:n_starts] if np.isfinite(e[i])]
    if not keep:
        raise ParameterError("optimize.start_teeth_step", teeth_step, "no feasible design on "
                             "the coarse grid to start from; use a finer step")
    return cands[keep], e[keep], n_eval, int(cands.shape[0])
