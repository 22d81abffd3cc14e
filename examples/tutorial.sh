#!/usr/bin/env bash
# The README's five-minute tutorial, command by command: calibrate a nominal UR5e from 18
# joint readings and the TCP poses its pendant showed (../shared/data/real/ur5e-pendant/).
# Every number in the README's tutorial comes from this script.
#
#   bash examples/tutorial.sh [OUTPUT_FOLDER]     (default tutorial-output)
set -euo pipefail
cd "$(dirname "$0")/.."
KINECAL=${KINECAL:-.venv/bin/kinecal}
DATA=${DATA:-../shared/data/real/ur5e-pendant}
OUT=${1:-tutorial-output}
mkdir -p "$OUT"
run() { echo "\$ kinecal ${*}"; "$KINECAL" "$@"; echo; }

# 1. the nominal model against the pendant's readings
run show ur5e
run evaluate ur5e "$DATA/joint-eef-data.csv"
# 2. calibrate on 70% of the rows, check on the other 30%, write the model and a report
run calibrate "$DATA/joint-eef-data.csv" --robot ur5e --out "$OUT/ur5e-calibrated.yaml" \
    --holdout 0.3 --seed 1 --report "$OUT/ur5e-report.html"
# 3. every row held out once: 6-fold cross-validation
run calibrate "$DATA/joint-eef-data.csv" --robot ur5e --out "$OUT/ur5e-all-rows.yaml" --cv 6 --seed 1
# 4. the calibrated model, and the controller's own factory calibration for comparison
run evaluate "$OUT/ur5e-all-rows.yaml" "$DATA/joint-eef-data.csv"
run import-ur "$DATA/calibration.conf" --urcontrol "$DATA/urcontrol.conf" --out "$OUT/ur5e-factory.yaml"
run evaluate "$OUT/ur5e-factory.yaml" "$DATA/joint-eef-data.csv"
