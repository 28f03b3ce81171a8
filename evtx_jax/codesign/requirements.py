"""Performance requirements of the designs: the figures per design, the constraints on them.

:func:`performance_columns` evaluates :func:`evtx_jax.powertrain.performance.performance`
for a batch of designs (``jax.vmap``, one compilation per batch shape), in the units of the
designs file: ``accel_0_100_s``, ``elasticity_80_120_s``, ``top_speed_kmh``,
``top_speed_grade_kmh``, ``gradeability_launch_percent``, ``gradeability_at_speed_percent``.

:class:`Requirements` are the limits (``constraints.max_accel_0_100_s``, ...; ``None`` = off).
They act twice:

* before the evaluation (:func:`prefilter_requirements`) on the optimistic bound
  (``bound=True``: eta = 1, no gearbox mass, no shift time; losses and mass only make a car
  slower), so a design dropped there fails with any gearbox: lossless, as
  :func:`evtx_jax.codesign.prefilter.prefilter_lossless`;
* after it (:func:`requirement_mask`) on the figures with the gearbox's mass and the full-load
  efficiency.

With every limit off (the default) neither changes a design list or a result.
"""

from __future__ import annotations

import math
from dataclasses import dataclass, fields

import equinox as eqx
import jax
import jax.numpy as jnp
import numpy as np

from evtx_jax.codesign.problem import Problem
from evtx_jax.powertrain.performance import Performance, PerformanceSettings, performance

__all__ = ["Requirements", "PERFORMANCE_COLUMNS", "performance_columns", "requirement_mask",
           "prefilter_requirements", "unmet_requirement", "performance_batch"]

#: The designs-file columns of the performance figures, in file order, with their CSV format.
PERFORMANCE_COLUMNS = {"accel_0_100_s": ".4f", "elasticity_80_120_s": ".4f",
                       "top_speed_kmh": ".4f", "top_speed_grade_kmh": ".4f",
                       "gradeability_launch_percent": ".4f",
                       "gradeability_at_speed_percent": ".4f"}


@dataclass(frozen=True)
class Requirements:
    """Limits on the performance figures (``None``: no limit). Field ``x`` is
    ``constraints.x`` of the config; ``max_*`` bounds a column from above, ``min_*`` from
    below; the column is the field's name without its ``max_``/``min_`` prefix."""

    max_accel_0_100_s: float | None = None
    max_elasticity_80_120_s: float | None = None
    min_top_speed_kmh: float | None = None
    min_top_speed_grade_kmh: float | None = None
    min_gradeability_launch_percent: float | None = None
    min_gradeability_at_speed_percent: float | None = None

    def active(self) -> dict[str, float]:
        """``{field: limit}`` of the limits that are on."""
        return {f.name: float(getattr(self, f.name)) for f in fields(self)
                if getattr(self, f.name) is not None}

    @staticmethod
    def column(field: str) -> str:
        return field[4:]


def _columns(perf: dict) -> dict[str, np.ndarray]:
    return {
        "accel_0_100_s": np.asarray(perf["accel_time"], np.float64),
        "elasticity_80_120_s": np.asarray(perf["elasticity_time"], np.float64),
        "top_speed_kmh": np.asarray(perf["top_speed"], np.float64) * 3.6,
        "top_speed_grade_kmh": np.asarray(perf["top_speed_grade"], np.float64) * 3.6,
        "gradeability_launch_percent": np.asarray(perf["gradeability_launch"], np.float64) * 100.0,
        "gradeability_at_speed_percent": np.asarray(perf["gradeability_speed"], np.float64) * 100.0,
    }


def performance_batch(vehicle, motor, gammas, settings, extra_mass, bound: bool) -> dict:
    """:func:`~evtx_jax.powertrain.performance.performance` of a batch: ``gammas`` (B, N)
    total ratios, ``extra_mass`` (B,) [kg]; the fields of
    :class:`~evtx_jax.powertrain.performance.Performance` as a dict of (B,) arrays
    (traceable; the ``kernel`` of :func:`performance_columns` calls it)."""
    perf = jax.vmap(lambda g, m: performance(vehicle, motor, g, settings, m, 0.0, bound))(
        gammas, extra_mass)
    return {f: getattr(perf, f) for f in Performance.__dataclass_fields__}


_batch = eqx.filter_jit(performance_batch)


def _jitted(fn, *args):
    return _batch(*args)


def performance_columns(problem: Problem, settings: PerformanceSettings, teeth: np.ndarray,
                        gearbox_mass=None, bound: bool = False,
                        block: int = 4096, pad: bool = False,
                        kernel=None) -> dict[str, np.ndarray]:
    """The performance columns of the designs ``teeth`` ``(B, N+1)`` (float64 arrays),
    with the gearbox masses ``gearbox_mass`` ``(B,)`` [kg] (``None``: 0); in blocks of
    ``block`` designs (the last padded, so one compilation serves a sweep; ``pad``: also
    when ``B < block``, so that calls with any ``B`` share it).

    ``kernel(fn, *args)`` calls :func:`performance_batch` (``fn``) on a block (default: one
    ``eqx.filter_jit``, traced once per process; the studies pass the exported-kernel cache,
    :func:`evtx_jax.engine.kernels.performance_kernel`, so that a run does not trace it
    again)."""
    teeth = np.asarray(teeth)
    b = teeth.shape[0]
    nt = problem.pinion_teeth
    dtype = problem.cycle.v.dtype
    gam = (teeth[:, :-1].astype(np.float64) * teeth[:, -1:]) / nt ** 2
    mass = np.zeros(b) if gearbox_mass is None else np.asarray(gearbox_mass, np.float64)
    mass = np.where(np.isfinite(mass), mass, 0.0)
    out = {k: np.empty(b) for k in PERFORMANCE_COLUMNS}
    step = max(1, block if pad else min(block, b))
    for s in range(0, b, step):
        g, m = gam[s:s + step], mass[s:s + step]
        n = g.shape[0]
        if n < step:                                   # pad: one shape per sweep
            g = np.concatenate([g, np.repeat(g[-1:], step - n, 0)])
            m = np.concatenate([m, np.repeat(m[-1:], step - n, 0)])
        perf = (kernel or _jitted)(performance_batch, problem.vehicle, problem.motor,
                                   jnp.asarray(g, dtype), settings, jnp.asarray(m, dtype),
                                   bool(bound))
        for k, v in _columns(perf).items():
            out[k][s:s + n] = v[:n]
    return out


def requirement_mask(cols: dict[str, np.ndarray], req: Requirements) -> np.ndarray:
    """Designs meeting every active limit of ``req`` (all True when none is on)."""
    n = len(next(iter(cols.values())))
    ok = np.ones(n, dtype=bool)
    for field, limit in req.active().items():
        x = cols[Requirements.column(field)]
        ok &= (x <= limit) if field.startswith("max_") else (x >= limit)
    return ok


def prefilter_requirements(problem: Problem, settings: PerformanceSettings, req: Requirements,
                           designs: np.ndarray,
                           kernel=None) -> tuple[np.ndarray, dict[str, np.ndarray]]:
    """(mask, bound columns): the designs whose optimistic bound meets ``req`` (lossless:
    a design dropped fails with any gearbox). All True when no limit is on."""
    if not req.active() or designs.shape[0] == 0:
        return np.ones(designs.shape[0], dtype=bool), {}
    cols = performance_columns(problem, settings, designs, bound=True, kernel=kernel)
    return requirement_mask(cols, req), cols


def unmet_requirement(cols: dict[str, np.ndarray], req: Requirements):
    """``(field, limit, best value)`` of the first active limit that no design meets alone
    (``None`` if each is met by some design)."""
    for field, limit in req.active().items():
        x = cols[Requirements.column(field)]
        if not x.size:
            continue
        best = float(np.min(x)) if field.startswith("max_") else float(np.max(x))
        if not (best <= limit if field.startswith("max_") else best >= limit):
            return field, limit, best if math.isfinite(best) else None
    return None
