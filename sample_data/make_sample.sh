#!/usr/bin/env bash
# Regenerate the sample data (byte-identical for the same cutpipe version).
# Run from the repository root:  bash sample_data/make_sample.sh
set -euo pipefail
CUTPIPE="${CUTPIPE:-cutpipe}"
OUT="${1:-sample_data}"
# Sizes: 0.75 resolution scale (960x540), JPEG quality 60; cameras at 10 Hz in the calibration
# (static poses) and 30 Hz in the demos (the hand tremor needs it); everything <= 28 MB.
"$CUTPIPE" synth calibration --out "$OUT/calibration" --seed 7 --format mcap \
    --poses 18 --camera-rate 10 --scale 0.75 --jpeg-quality 60
"$CUTPIPE" synth demos --out "$OUT/demos" --seed 7 --format mcap \
    --count 4 --camera-rate 30 --scale 0.75 --jpeg-quality 60
du -sh "$OUT/calibration" "$OUT/demos"
