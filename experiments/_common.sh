# Sourced by the experiment scripts: repository root, output root, python.
set -euo pipefail
cd "$(dirname "${BASH_SOURCE[0]}")/.."
PY=${PYTHON:-python}
OUT=${EXP_OUT:-experiments/out}
# RESUME=1 keeps the chunk checkpoints of an interrupted run (default: start clean, so a
# changed model never silently reuses old chunks).
RESUME=${RESUME:-0}
if [[ "$RESUME" == 1 ]]; then RES=true; else RES=false; fi
export JAX_PLATFORMS=${JAX_PLATFORMS:-cpu}

sweep() {  # sweep <run dir> [overrides...]
  local d=$1; shift
  [[ "$RESUME" == 1 ]] || rm -rf "$d"
  echo ">> $PY -m evtx_jax.sweep +vehicle=leaf $* hydra.run.dir=$d" >&2
  $PY -m evtx_jax.sweep +vehicle=leaf "$@" sweep.resume=$RES sweep.progress=false "hydra.run.dir=$d"
}

evaluate() {  # evaluate <run dir> [overrides...]
  local d=$1; shift
  rm -rf "$d"
  echo ">> $PY -m evtx_jax.evaluate +vehicle=leaf $* hydra.run.dir=$d" >&2
  $PY -m evtx_jax.evaluate +vehicle=leaf "$@" "hydra.run.dir=$d"
}

multirun() {  # multirun <sweep dir> [overrides...]; then aggregates the jobs
  # A job that leaves no design (exit 2) ends the multirun; the jobs done so far are still
  # aggregated and the failure is reported (the script goes on).
  local d=$1; shift
  [[ "$RESUME" == 1 ]] || rm -rf "$d"
  echo ">> $PY -m evtx_jax.sweep -m +vehicle=leaf $* hydra.sweep.dir=$d" >&2
  local rc=0
  $PY -m evtx_jax.sweep -m +vehicle=leaf "$@" sweep.resume=$RES sweep.progress=false \
      sweep.plots=false "hydra.sweep.dir=$d" || rc=$?
  [[ $rc == 0 ]] || echo "!! multirun $d: a job failed (exit $rc); aggregating the jobs that finished" >&2
  $PY -m evtx_jax.aggregate "$d" || true
}

multirun_evaluate() {  # multirun_evaluate <sweep dir> [overrides...]: one design, many settings
  local d=$1; shift
  rm -rf "$d"
  echo ">> $PY -m evtx_jax.evaluate -m +vehicle=leaf $* hydra.sweep.dir=$d" >&2
  local rc=0
  $PY -m evtx_jax.evaluate -m +vehicle=leaf "$@" sweep.plots=false "hydra.sweep.dir=$d" || rc=$?
  [[ $rc == 0 ]] || echo "!! multirun $d: a job failed (exit $rc)" >&2
  $PY -m evtx_jax.aggregate "$d" || true
}

# wants <part> <args...>: true when the part is selected (no args = every part)
wants() { local p=$1; shift; [[ $# -eq 0 ]] && return 0; local a; for a in "$@"; do [[ "$a" == "$p" ]] && return 0; done; return 1; }
