#!/usr/bin/env bash
# The whole worked example: train -> export -> pool -> learned pre-conditions -> evaluate -> a scenario in
# which the supervisor picks by predicted success -> the arbitration benchmark. CPU only; about an hour on
# 2 cores (training 30 min). Step 1 uses train.py (PPO) with the [rl] extra, else clone.py (imitation only,
# scikit-learn + onnx); set SKIP_TRAIN=1 to use the committed policy.
set -euo pipefail
cd "$(dirname "$0")/../.."
OUT=${OUT:-runs/policy-balance-example}
export OMP_NUM_THREADS=1
mkdir -p "$OUT/models"
if [ "${SKIP_TRAIN:-0}" != 1 ]; then
  if python -c "import stable_baselines3, torch" 2>/dev/null; then
    python examples/policy-balance/train.py --minutes "${MINUTES:-30}" --out "$OUT/train"
  else  # no [rl] extra: the imitation stage alone (scikit-learn)
    python examples/policy-balance/clone.py --out "$OUT/train"
  fi
  echo "to put this policy in the pool in place of the committed one:"
  echo "  cp $OUT/train/balance2d.onnx src/stuntman/data/policies/balance2d.onnx"
fi
for c in balance policy-balance; do
  stuntman learn sample "$c" --character terminator2d --n 400 --seed 0 --out "$OUT/ds-$c"
  stuntman learn train "$OUT/ds-$c" --out "$OUT/models/$c-terminator2d.skops" --force
done
stuntman evaluate policy-balance --trials 40
stuntman evaluate policy-balance --vary --trials 40
stuntman evaluate balance --character terminator2d --trials 40
stuntman evaluate policy-balance --trials 40 --force-max 150 --offset-max 0.08
stuntman evaluate balance --character terminator2d --trials 40 --force-max 150 --offset-max 0.08
stuntman run stand-2d --pool +policy-balance --learned "$OUT/models" --arbitration success --out "$OUT/run"
stuntman explain "$OUT/run" --t 0
python benchmarks/policy_arbitration.py --learned "$OUT/models" --n 200 --seed 1000 --out "$OUT/arbitration.json"
