#!/usr/bin/env bash
# Trains the compared tokenizers on the same schedule (configs' "train" blocks), then evaluates
# reconstruction on the test split and writes the generated tables. Resumable: run it again after an
# interruption and each run continues from its checkpoint. Extra arguments go to every training run
# (e.g. --max-minutes 25, --threads 2).
#   scripts/train-tokenizers.sh [--data DIR] [train args...]
set -euo pipefail
cd "$(dirname "$0")/../export"
DATA=../data/bandai
if [ "${1:-}" = "--data" ]; then DATA=$2; shift 2; fi
CONFIGS=(vq_conv1d vq_conv2d vq_joint2d_c6 ${EXTRA_TOKENIZERS:-})
for cfg in "${CONFIGS[@]}"; do
  uv run --frozen python -m motionscribe.train.vq --config configs/$cfg.json --data "$DATA" "$@"
done
args=()
for cfg in "${CONFIGS[@]}"; do
  ck=checkpoints/$cfg/final.pt; [ -f "$ck" ] || ck=checkpoints/$cfg/latest.pt
  args+=(--tokenizer "${cfg#vq_}=$ck")
done
uv run --frozen python -m motionscribe.eval.reconstruction "${args[@]}" --data "$DATA" --out results/reconstruction.json
extra=(); [ -f results/codebook_ablation.json ] && extra+=(--ablation results/codebook_ablation.json)
[ -f results/column_comparison.json ] && extra+=(--columns results/column_comparison.json)
uv run --frozen python -m motionscribe.eval.reconstruction_tables results/reconstruction.json "${extra[@]}" \
  --out ../docs/results/reconstruction.md
