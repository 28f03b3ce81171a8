#!/usr/bin/env bash
# Whole-powertrain study (issue 26): transmission only / + motor / whole powertrain, FGT
# against 2GT against 3GT (SIZING_3GT=0: without the 3GT), for the Leaf and the Renault Zoe,
# on the CADC (the whole study ~15 min on the 2-core VM).
#   bash experiments/sizing_study.sh            # then: python experiments/make_results.py --section sizing
# Each run is a sized sweep (sizing=motor|powertrain) so that all three stages are costed
# and massed the same way (docs/models.md 1.5d):
#   transmission only: sizing=motor with the car's motor alone (scale 1) and battery;
#   + motor:           sizing=motor, motor scales 0.6..1.4, the car's battery;
#   whole powertrain:  sizing=powertrain, motor scales x usable capacities.
# The requirements (0-100 km/h, top speed) hold in every stage; the range target only in
# the whole-powertrain stage (with the car's own battery the range is what it is: reported).
# KEEP=1 keeps the runs that finished (a summary.json) and runs the others only.
# The 2GT (and 3GT) grids are swept every GEAR_STEP teeth (default 3) to keep the runs short
# on a 2-core machine; the FGT every tooth.
# Outputs: experiments/out/sizing/<car>/<transmission>_<stage>/
source "$(dirname "$0")/_common.sh"
S=$OUT/sizing
CYCLE=${SIZING_CYCLE:-cadc}
GEAR_STEP=${GEAR_STEP:-3}
MOTOR_GRID="sizing.motor_grid={min:0.6,max:1.4,count:${SIZING_MOTORS:-5}}"
TX=(fgt 2gt)
[[ "${SIZING_3GT:-1}" == 1 ]] && TX+=(3gt)

run() {  # run <car> <transmission> <stage> [overrides...]
  local car=$1 tx=$2 stage=$3; shift 3
  local d=$S/$car/${tx}_$stage
  local step=()
  [[ $tx == fgt ]] || step=(transmission.teeth_step=$GEAR_STEP)
  if [[ "${KEEP:-0}" == 1 && -f "$d/summary.json" ]]; then echo ">> $car $tx $stage: kept" >&2; return; fi
  rm -rf "$d"
  echo ">> $car $tx $stage" >&2
  $PY -m evtx_jax.sweep +vehicle=$car transmission=$tx cycle=$CYCLE "${step[@]}" "$@" \
      sweep.progress=false sweep.resume=false "hydra.run.dir=$d" \
    || echo "!! $car $tx $stage: exit $? (see its sweep.log)" >&2
}

# per car: the targets (range on the cycle, 0-100 km/h, top speed) and the capacity grid
declare -A RANGE=([leaf]="sizing.range_km=150" [zoe]="sizing.range_km=300")
declare -A TARGET=(
  [leaf]="sizing.max_accel_0_100_s=12 sizing.min_top_speed_kmh=140"
  [zoe]="sizing.max_accel_0_100_s=10 sizing.min_top_speed_kmh=140")
declare -A CAPS=(
  [leaf]="sizing.capacity_grid_kwh={min:16,max:40,count:${SIZING_CAPS:-5}}"
  [zoe]="sizing.capacity_grid_kwh={min:36,max:68,count:${SIZING_CAPS:-5}}")

for car in leaf zoe; do
  read -r -a tgt <<< "${TARGET[$car]}"
  for tx in "${TX[@]}"; do
    run "$car" "$tx" transmission sizing=motor "sizing.motor_scales=[1.0]" "${tgt[@]}" \
        sizing.range_km=null
    run "$car" "$tx" motor sizing=motor "$MOTOR_GRID" "${tgt[@]}" sizing.range_km=null
    run "$car" "$tx" powertrain sizing=powertrain "$MOTOR_GRID" "${CAPS[$car]}" "${tgt[@]}" \
        "${RANGE[$car]}"
  done
done

# the optimizer with continuous sizes (python -m evtx_jax.optimize sizing=powertrain) on the
# Leaf's whole-powertrain problem, compared with that grid's optimum (OPTIMIZER=0 skips)
if [[ "${OPTIMIZER:-1}" == 1 ]]; then
  read -r -a tgt <<< "${TARGET[leaf]}"
  for tx in fgt 2gt; do
    d=$S/leaf/${tx}_optimizer
    ref=$S/leaf/${tx}_powertrain/summary.json
    if [[ "${KEEP:-0}" == 1 && -f "$d/summary.json" ]]; then echo ">> leaf $tx optimizer: kept" >&2; continue; fi
    rm -rf "$d"
    echo ">> leaf $tx optimizer" >&2
    $PY -m evtx_jax.optimize +vehicle=leaf transmission=$tx cycle=$CYCLE sizing=powertrain \
        "$MOTOR_GRID" "${CAPS[leaf]}" "${tgt[@]}" "${RANGE[leaf]}" optimize.progress=false \
        "optimize.reference_summary=$ref" "hydra.run.dir=$d" \
      || echo "!! leaf $tx optimizer: exit $? (see its log)" >&2
  done
fi

