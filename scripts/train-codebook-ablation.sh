#!/usr/bin/env bash
# Codebook-size ablation for the conv2d tokenizer (the 2CM-GPT paper's Table 3): one short schedule, the
# same for every K, then reconstruction on the test split and the generated table. Resumable: run it again
# and each K continues from its checkpoint. Checkpoints stay under runs/ (not shipped, not committed).
#   scripts/train-codebook-ablation.sh [--steps N] [train args...]     (default 150 steps)
set -euo pipefail
cd "$(dirname "$0")/../export"
STEPS=150
if [ "${1:-}" = "--steps" ]; then STEPS=$2; shift 2; fi
CKPT=../runs/ablation-checkpoints
args=()
for K in 16 32 64 128 256 512 1024; do
  uv run --frozen python -m motionscribe.train.vq --config configs/vq_conv2d.json --name "vq_conv2d_k$K" \
    --checkpoints "$CKPT" --set "codebook_size=$K" "train.steps=$STEPS" "train.warmup=$((STEPS / 6))" \
    "train.val_every=$STEPS" "$@"
  args+=(--tokenizer "K$K=$CKPT/vq_conv2d_k$K/final.pt")
done
uv run --frozen python -m motionscribe.eval.reconstruction "${args[@]}" --own-extractor-only \
  --title "Codebook-size ablation, conv2d, $STEPS steps each" --out results/codebook_ablation.json
