"""Sanity rows for the evaluator, one command:

    uv run python -m motionscribe.eval.sanity      # -> export/results/evaluator_sanity.json, docs/results/evaluator.md

Rows, all on the real test motions:
- ground truth: each motion with one of its own captions (the ceiling any generator is compared with);
- shuffled captions: the same motions scored against other motions' captions (R-precision falls to chance,
  about 1/32, 2/32, 3/32; FID and Diversity do not change, the motions being the same);
- frozen first frame: each motion replaced by its first pose held for its length (FID must rise,
  Diversity and R-precision fall);
- same-label retrieval: a callable generator that answers a caption with a random real test motion of the
  same content and style; exercises the generator path and MultiModality.
"""

from __future__ import annotations

import argparse
from pathlib import Path
from typing import Sequence

import numpy as np
import torch

from motionscribe.eval.data import load_split
from motionscribe.eval.evaluator import DEFAULT_WEIGHTS, Evaluator
from motionscribe.eval.protocol import (FeatureCache, Generator, ProtocolConfig, EvalSet, evaluate_row, results_document,
                                        write_results)
from motionscribe.eval.tables import results_markdown
from motionscribe.paths import CONFIG_DIR, DOCS_RESULTS_DIR, RESULTS_DIR

DEFAULT_PROTOCOL = CONFIG_DIR / "eval_protocol.json"
DEFAULT_OUT = RESULTS_DIR / "evaluator_sanity.json"
DEFAULT_TABLE = DOCS_RESULTS_DIR / "evaluator.md"


def frozen_first_frame(motion: np.ndarray) -> np.ndarray:
    return np.repeat(motion[:1], len(motion), axis=0)


def same_label_retrieval(clips) -> Generator:
    """caption -> a random real test motion whose clip has the same content+style label as the caption's clip."""
    label_of = {caption: clip.label for clip in clips for caption in clip.captions}
    by_label: dict[str, list[np.ndarray]] = {}
    for clip in clips:
        by_label.setdefault(clip.label, []).append(clip.motion)

    def generate(captions: Sequence[str], lengths: Sequence[int], rng: np.random.Generator) -> list[np.ndarray]:
        pools = [by_label[label_of[c]] for c in captions]
        return [pool[rng.integers(len(pool))] for pool in pools]

    return generate


def run(weights: Path, protocol_path: Path, data_dir: Path | None, out: Path, table: Path) -> dict:
    torch.set_num_threads(2)
    config = ProtocolConfig.from_json(protocol_path)
    evaluator = Evaluator(weights)
    clips = load_split("test", data_dir)
    test = EvalSet.from_clips(clips)
    cache = FeatureCache(test, evaluator)
    rows = [
        ("ground truth", "real test motions, each with one of its own captions", {}),
        ("shuffled captions", "real test motions scored against a random permutation of the captions",
         {"shuffle_captions": True}),
        ("frozen first frame", "each test motion's first pose held for the motion's length",
         {"transform": frozen_first_frame}),
        ("same-label retrieval", "generator returning a random real test motion with the caption's content and style",
         {"generate": same_label_retrieval(clips)}),
    ]
    results = []
    for name, description, options in rows:
        print(f"{name} ...", flush=True)
        results.append({"name": name, "description": description,
                        "metrics": evaluate_row(test, evaluator, config, cache=cache, **options)})
    document = results_document(
        "Evaluator sanity rows", evaluator, config, "test", len(clips), results,
        notes="Chance R-precision in a batch of 32 is 1/32 = 0.031 (top-1), 0.062 (top-2), 0.094 (top-3). "
              "Evaluator features are unit vectors, so MM-Dist and Diversity lie in [0, 2].")
    write_results(document, out)
    table.parent.mkdir(parents=True, exist_ok=True)
    table.write_text(results_markdown([out]))
    return document


def main() -> None:
    parser = argparse.ArgumentParser(description="Evaluator sanity rows")
    parser.add_argument("--weights", type=Path, default=DEFAULT_WEIGHTS)
    parser.add_argument("--protocol", type=Path, default=DEFAULT_PROTOCOL)
    parser.add_argument("--data-dir", type=Path, default=None)
    parser.add_argument("--out", type=Path, default=DEFAULT_OUT)
    parser.add_argument("--table", type=Path, default=DEFAULT_TABLE)
    args = parser.parse_args()
    document = run(args.weights, args.protocol, args.data_dir, args.out, args.table)
    for row in document["rows"]:
        m = row["metrics"]
        print(f"{row['name']:>22}: top1 {m['r_precision_top1']['mean']:.3f} top3 {m['r_precision_top3']['mean']:.3f} "
              f"FID {m['fid']['mean']:.3f} MM-Dist {m['mm_dist']['mean']:.3f} Div {m['diversity']['mean']:.3f}")
    print(f"wrote {args.out} and {args.table}")


if __name__ == "__main__":
    main()
