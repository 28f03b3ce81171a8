#!/usr/bin/env bash
# Gradeability: beta_max = 0, 5, 7.5, 10 deg with the launch rule (the one that binds).
#   bash experiments/study_inclination.sh [fgt] [2gt]
# FGT and 2GT on the full teeth grid (the 2GT: about a minute per job on 2 CPU cores).
source "$(dirname "$0")/_common.sh"
S=$OUT/studies
if wants fgt "$@"; then
  multirun $S/inclination_fgt transmission=fgt cycle=cadc constraints=launch_peak_accel \
      constraints.max_inclination_deg=0,5,7.5,10
fi
if wants 2gt "$@"; then
  multirun $S/inclination_2gt transmission=2gt cycle=cadc \
      constraints=launch_peak_accel constraints.max_inclination_deg=0,5,7.5,10
fi
