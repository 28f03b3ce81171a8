#!/usr/bin/env bash
# Pinion teeth N_t = 15, 17, 19 (ratio step 1/N_t, gear size) on the CADC.
#   bash experiments/study_pinion.sh [fgt] [2gt]
# FGT and 2GT on the full teeth grid (the 2GT: about a minute per job on 2 CPU cores).
source "$(dirname "$0")/_common.sh"
S=$OUT/studies
if wants fgt "$@"; then
  multirun $S/pinion_fgt transmission=fgt cycle=cadc constraints=paper \
      transmission.pinion_teeth=15,17,19
fi
if wants 2gt "$@"; then
  multirun $S/pinion_2gt transmission=2gt cycle=cadc constraints=paper \
      transmission.pinion_teeth=15,17,19
fi
