# Sourced by the tokenizer comparisons (train-codebook-ablation.sh, train-column-comparison.sh) with their
# arguments: [--steps N] (default 150) [train args...]. Every variant trains for the same short schedule,
# so the comparisons stay comparable; checkpoints go under $CKPT (set before sourcing; not shipped).
#   train_short LABEL NAME CONFIG [key=value...]   train export/configs/CONFIG.json as NAME, queue it as LABEL
#   reconstruct TITLE OUT                          reconstruction of the queued tokenizers on the test split
set -euo pipefail
cd "$(dirname "${BASH_SOURCE[0]}")/../../export"
STEPS=150
if [ "${1:-}" = "--steps" ]; then STEPS=$2; shift 2; fi
TRAIN_ARGS=("$@")
TOKENIZERS=()

train_short() {
  local label=$1 name=$2 config=$3
  shift 3
  uv run --frozen python -m motionscribe.train.vq --config "configs/$config.json" --name "$name" \
    --checkpoints "$CKPT" --set "$@" "train.steps=$STEPS" "train.warmup=$((STEPS / 6))" \
    "train.val_every=$STEPS" "${TRAIN_ARGS[@]}"
  TOKENIZERS+=(--tokenizer "$label=$CKPT/$name/final.pt")
}

reconstruct() {
  uv run --frozen python -m motionscribe.eval.reconstruction "${TOKENIZERS[@]}" --own-extractor-only \
    --title "$1" --out "$2"
}
