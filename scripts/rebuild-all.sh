#!/usr/bin/env bash
# Everything from the motion-capture data to the shipped bundle, in order: dataset (unless data/bandai is
# there), tokenizers and their reconstruction table, generators, the K = 512 capacity study (the shipped AR
# generator and its tokenizers), the validation sweep (its picks written
# into the test config and the bundle defaults), the generation table, the bundle and its goldens.
# Each training step resumes from its checkpoint, so after an interruption run the same command again.
# Extra arguments go to every training run; --threads N also sets the evaluation's torch threads, and
# --device cuda trains on a GPU (several GPUs: run the training modules under torchrun, see README).
#   scripts/rebuild-all.sh [--source ARCHIVE_OR_FOLDER] [train args...]
set -euo pipefail
cd "$(dirname "$0")/.."
SOURCE=../shared/data/bandai-namco-motion.tar.xz
if [ "${1:-}" = "--source" ]; then SOURCE=$2; shift 2; fi
threads=(--threads 2)
args=("$@")
for ((i = 0; i < ${#args[@]}; i++)); do
  if [ "${args[$i]}" = "--threads" ]; then threads=(--threads "${args[$((i + 1))]}"); fi
done
py() { (cd export && uv run --frozen python -m "$@"); }

[ -f data/bandai/clips.json ] || py motionscribe.data.build --source "$(realpath "$SOURCE")" --out ../data/bandai
scripts/train-tokenizers.sh "$@"
scripts/train-generators.sh "$@"
scripts/train-capacity-study.sh "$@"   # the K = 512 tokenizers and the shipped AR generator over them
py motionscribe.eval.sweep "${threads[@]}" --apply
py motionscribe.eval.generation "${threads[@]}" --out results/generation.json
py motionscribe.bundle --config configs/bundle_bandai.json --out ../public/models/bandai
py motionscribe.goldens --bundle ../public/models/bandai --golden-name bandai_bundle.json
echo "[rebuild-all] done: public/models/bandai, export/results/*.json, docs/results/*.md"
