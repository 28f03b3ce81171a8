#!/usr/bin/env bash
# Drive cycle: the optimum on CADC, WLTC class 3b, NEDC and the CADC with the 150 km/h motorway.
#   bash experiments/study_cycles.sh [fgt] [2gt]
# FGT and 2GT on the full teeth grid (the 2GT: about a minute per job on 2 CPU cores).
source "$(dirname "$0")/_common.sh"
S=$OUT/studies
if wants fgt "$@"; then
  multirun $S/cycles_fgt transmission=fgt constraints=paper cycle=cadc,wltc3b,nedc,cadc_motorway150
fi
if wants 2gt "$@"; then
  multirun $S/cycles_2gt transmission=2gt constraints=paper \
      cycle=cadc,wltc3b,nedc,cadc_motorway150
fi
