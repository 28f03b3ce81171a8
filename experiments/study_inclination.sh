#!/usr/bin/env bash
# Gradeability: beta_max = 0, 5, 7.5, 10 deg with the launch rule (the one that binds).
#   bash experiments/study_inclination.sh [fgt] [2gt]
# FGT on the full teeth grid; 2GT on every third tooth count (teeth_step=3) to keep it to minutes.
source "$(dirname "$0")/_common.sh"
S=$OUT/studies
if wants fgt "$@"; then
  multirun $S/inclination_fgt transmission=fgt cycle=cadc constraints=launch_peak_accel \
      constraints.max_inclination_deg=0,5,7.5,10
fi
if wants 2gt "$@"; then
  multirun $S/inclination_2gt transmission=2gt transmission.teeth_step=3 cycle=cadc \
      constraints=launch_peak_accel constraints.max_inclination_deg=0,5,7.5,10
fi
