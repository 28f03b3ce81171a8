#!/usr/bin/env bash
# Drive cycle: the optimum on CADC, WLTC class 3b, NEDC and the CADC with the 150 km/h motorway.
#   bash experiments/study_cycles.sh [fgt] [2gt]
# FGT on the full teeth grid; 2GT on every third tooth count (teeth_step=3) to keep it to minutes.
source "$(dirname "$0")/_common.sh"
S=$OUT/studies
if wants fgt "$@"; then
  multirun $S/cycles_fgt transmission=fgt constraints=paper cycle=cadc,wltc3b,nedc,cadc_motorway150
fi
if wants 2gt "$@"; then
  multirun $S/cycles_2gt transmission=2gt transmission.teeth_step=3 constraints=paper \
      cycle=cadc,wltc3b,nedc,cadc_motorway150
fi
