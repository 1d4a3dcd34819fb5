#!/usr/bin/env bash
# Column-count comparison for the joint-level tokenizer: 6 joint groups vs all 18 joints, one short schedule
# for both, then reconstruction on the test split. Checkpoints stay under runs/ (not shipped).
#   scripts/train-column-comparison.sh [--steps N] [train args...]     (default 150 steps)
CKPT=../runs/column-checkpoints
source "$(dirname "$0")/lib/short-schedule.sh" "$@"
for cfg in vq_joint2d_c6 vq_joint2d_c18; do
  train_short "${cfg#vq_}" "${cfg}_s$STEPS" "$cfg"
done
reconstruct "Joint-level tokenizer: 6 vs 18 columns, $STEPS steps each" results/column_comparison.json
