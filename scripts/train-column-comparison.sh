#!/usr/bin/env bash
# Column-count comparison for the joint-level tokenizer: 6 joint groups vs all 18 joints, one short schedule
# for both, then reconstruction on the test split. Checkpoints stay under runs/ (not shipped).
#   scripts/train-column-comparison.sh [--steps N] [train args...]     (default 150 steps)
set -euo pipefail
cd "$(dirname "$0")/../export"
STEPS=150
if [ "${1:-}" = "--steps" ]; then STEPS=$2; shift 2; fi
CKPT=../runs/column-checkpoints
args=()
for cfg in vq_joint2d_c6 vq_joint2d_c18; do
  uv run --frozen python -m motionscribe.train.vq --config configs/$cfg.json --name "${cfg}_s$STEPS" \
    --checkpoints "$CKPT" --set "train.steps=$STEPS" "train.warmup=$((STEPS / 6))" "train.val_every=$STEPS" "$@"
  args+=(--tokenizer "${cfg#vq_}=$CKPT/${cfg}_s$STEPS/final.pt")
done
uv run --frozen python -m motionscribe.eval.reconstruction "${args[@]}" --own-extractor-only \
  --title "Joint-level tokenizer: 6 vs 18 columns, $STEPS steps each" --out results/column_comparison.json
