#!/usr/bin/env bash
# Model choices, FGT on the full grid, CADC, constraints=paper (first value = our default):
#   shaft sizing (tau_allow | paper sigma_s), oil immersion, cycle discretisation, motor map scaling.
#   bash experiments/model_choices.sh [shaft_sizing] [immersion] [scheme] [map_scaling]
source "$(dirname "$0")/_common.sh"
M=$OUT/models
base=(transmission=fgt cycle=cadc constraints=paper)
if wants shaft_sizing "$@"; then
  # with the printed sigma_s no design follows the CADC (the sweep's second job stops with
  # "no design"), so the baseline design is also evaluated under both sizings: its mass
  multirun $M/shaft_sizing "${base[@]}" gearbox.layout.shaft_sizing=tau_allow,paper
  multirun_evaluate $M/shaft_sizing_baseline transmission=fgt cycle=cadc design=leaf_baseline \
      gearbox.layout.shaft_sizing=tau_allow,paper
fi
if wants immersion "$@"; then
  multirun $M/immersion "${base[@]}" gearbox.immersion=final_drive,all_gears,none
fi
if wants scheme "$@"; then
  multirun $M/scheme "${base[@]}" cycle.scheme=euler_forward,midpoint
fi
if wants map_scaling "$@"; then
  multirun $M/map_scaling "${base[@]}" motor.map_scaling=linear,none
fi
