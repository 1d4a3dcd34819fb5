#!/usr/bin/env bash
# Codebook-size ablation for the conv2d tokenizer (the 2CM-GPT paper's Table 3): one short schedule, the
# same for every K, then reconstruction on the test split and the generated table. Resumable: run it again
# and each K continues from its checkpoint. Checkpoints stay under runs/ (not shipped, not committed).
#   scripts/train-codebook-ablation.sh [--steps N] [train args...]     (default 150 steps)
CKPT=../runs/ablation-checkpoints
source "$(dirname "$0")/lib/short-schedule.sh" "$@"
for K in 16 32 64 128 256 512 1024; do
  train_short "K$K" "vq_conv2d_k$K" vq_conv2d "codebook_size=$K"
done
reconstruct "Codebook-size ablation, conv2d, $STEPS steps each" results/codebook_ablation.json
