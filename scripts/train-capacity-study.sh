#!/usr/bin/env bash
# Issue 20 item 5, tokenizer capacity against decode cost: conv1d and conv2d at K = 512 beside the K = 128
# tokenizers (same encoders, decoders, steps and seeds; configs/vq_*_k512.json), the reconstruction table
# with all of them, the AR generators over the K = 512 tokens (configs/ar_*_k512.json, ar_conv1d's and
# ar_conv2d's schedules), ar_conv2d_k512's validation sweep, and their rows in the generation and free-text
# tables; then the narrower decoders trained alone over the shipped encoders (configs/vq_*_dec*.json: the
# same tokens, so the generators stay as trained) and their rows. The decoders' time is in the speed
# benchmark (`npm run bench:browser`, "decoder_study"). Resumable,
# like the scripts it calls; extra arguments go to every training run (e.g. --max-minutes 25 --threads 2).
#   scripts/train-capacity-study.sh [--data DIR] [train args...]
set -euo pipefail
cd "$(dirname "$0")/.."
DATA=../data/bandai
if [ "${1:-}" = "--data" ]; then DATA=$2; shift 2; fi
# a _dec tokenizer trains after the tokenizer whose encoder it freezes (its config's train.frozen_encoder)
EXTRA_TOKENIZERS="vq_conv1d_k512 vq_conv2d_k512 vq_conv2d_k512_dec48 vq_conv2d_k512_dec32 vq_joint2d_c6_dec48" \
  scripts/train-tokenizers.sh --data "$DATA" "$@"
cd export
threads=()
args=("$@")
for ((i = 0; i < ${#args[@]}; i++)); do
  if [ "${args[$i]}" = "--threads" ]; then threads=(--threads "${args[$((i + 1))]}"); fi
done
py() { uv run --frozen python -m "$@"; }
py motionscribe.train.textcache --data "$DATA" --splits train val test "${threads[@]}"
for pair in ar_conv1d_k512:vq_conv1d_k512 ar_conv2d_k512:vq_conv2d_k512; do
  IFS=: read -r config tok <<<"$pair"
  py motionscribe.train.tokens --tokenizer "$tok" --data "$DATA" "${threads[@]}"
  py motionscribe.train.ar --config "configs/$config.json" --data "$DATA" --tokenizer "$tok" "$@"
done
# the shipped ar_conv2d_k512 samples at its own validation pick (written into the test config and the bundle)
py motionscribe.eval.sweep --data "$DATA" --rows ar_conv2d_k512 --apply "${threads[@]}"
py motionscribe.eval.generation --data "$DATA" --merge "${threads[@]}" \
  --rows recon_conv1d_k512 recon_conv2d_k512 recon_conv2d_k512_dec48 recon_conv2d_k512_dec32 recon_joint2d_c6_dec48 \
  ar_conv1d_k512 ar_conv2d_k512 ar_conv2d_k512_int8 ar_conv2d_k512_dec96 ar_conv2d_k512_dec96_int8 ar_conv2d_k512_dec32 \
  masked_joint2d_c6 masked_joint2d_c6_int8 masked_joint2d_c6_it6
py motionscribe.eval.free_text --data "$DATA" --merge "${threads[@]}" \
  --rows ar_conv1d_k512 ar_conv2d_k512 ar_conv2d_k512_int8 masked_joint2d_c6 masked_joint2d_c6_int8
