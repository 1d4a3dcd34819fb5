#!/usr/bin/env bash
# Trains the generators over the trained tokenizers (export/checkpoints/vq_*/final.pt, else latest.pt):
# builds the frozen-MiniLM text caches and the token caches, then trains ar_conv2d, ar_conv1d,
# masked_joint2d_c6 and the length estimator in turn (configs' "train" blocks). Resumable: run it again
# after an interruption and each run continues from its checkpoint (finished ones just re-save final.pt).
# A generator whose tokenizer has no checkpoint yet is skipped (exit status 2 at the end).
# Extra arguments go to every training run (e.g. --max-minutes 25 --threads 2).
#   scripts/train-generators.sh [--data DIR] [train args...]
set -euo pipefail
cd "$(dirname "$0")/../export"
DATA=../data/bandai
if [ "${1:-}" = "--data" ]; then DATA=$2; shift 2; fi
train_args=("$@")
threads=()
for ((i = 0; i < ${#train_args[@]}; i++)); do
  if [ "${train_args[$i]}" = "--threads" ]; then threads=(--threads "${train_args[$((i + 1))]}"); fi
done
py() { uv run --frozen python -m "$@"; }
have() { [ -f "checkpoints/$1/final.pt" ] || [ -f "checkpoints/$1/latest.pt" ]; }

py motionscribe.train.textcache --data "$DATA" --splits train val test "${threads[@]}"
skipped=0
for job in ar:ar_conv2d:vq_conv2d ar:ar_conv1d:vq_conv1d masked:masked_joint2d_c6:vq_joint2d_c6 \
           length:length_estimator:vq_joint2d_c6; do
  IFS=: read -r trainer config tok <<<"$job"
  if ! have "$tok"; then
    echo "[train-generators] skipping $config: no checkpoint for $tok yet" >&2
    skipped=1
    continue
  fi
  [ -f "checkpoints/$tok/final.pt" ] || echo "[train-generators] $tok has no final.pt yet; using its latest.pt" >&2
  py motionscribe.train.tokens --tokenizer "$tok" --data "$DATA" "${threads[@]}"
  py "motionscribe.train.$trainer" --config "configs/$config.json" --data "$DATA" --tokenizer "$tok" "${train_args[@]}"
done
[ "$skipped" = 0 ] || exit 2
