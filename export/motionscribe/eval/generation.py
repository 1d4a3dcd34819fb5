"""Generation evaluation of the text-to-motion generators, one command:

    cd export && uv run python -m motionscribe.eval.generation --out results/generation.json
        # -> results/generation.json and docs/results/generation.md (motionscribe.eval.generation_tables)
    uv run python -m motionscribe.eval.generation --estimate     # time one batch per row, predict the run

Rows (configs/generation_eval.json): the real test motions; AR over conv1d tokens; AR over conv2d tokens;
masked over joint2d tokens; the nearest-caption retrieval baseline. Each gets the protocol's metrics
(R-precision top-1/2/3, FID, MM-Dist, Diversity, MultiModality; motionscribe.eval.protocol) with a
per-content top-k R-precision breakdown, the measured generation time per sample (batch size and torch
threads recorded), and the paraphrase generalisation check (motionscribe.eval.paraphrase). The results
file records the exact sizes run (repeats, MultiModality counts, paraphrase repeats) and every setting.
"""
from __future__ import annotations

import argparse
import json
import os
import platform
import statistics
import time
from pathlib import Path
from typing import Callable

import numpy as np
import torch

from ..paths import CONFIG_DIR, REPO_ROOT, RESULTS_DIR
from ..train.runtime import load_config
from ..train.textcache import TextCache, cache_dir
from ..train.tokens import MAX_FRAMES
from .data import DEFAULT_DATA_DIR, load_split
from .durations import SHORT_SECONDS, auto_duration_row, dataset_shortest, duration_summary
from .generation_rows import MissingInput, Row, build_row, describe, relative, resolve, row_specs
from .generators import frames_to_tokens, with_duration
from .paraphrase import ContentClassifier, ParaphraseSet, accuracy, summarise
from .protocol import EvalSet, FeatureCache, ProtocolConfig, evaluate_row, join_rows, results_document, write_results
from .text_features import TextFeatures

DEFAULT_CONFIG = CONFIG_DIR / "generation_eval.json"
DEFAULT_PROTOCOL = CONFIG_DIR / "eval_protocol.json"
DEFAULT_OUT = RESULTS_DIR / "generation.json"
DEFAULT_TABLE = REPO_ROOT / "docs" / "results" / "generation.md"
TEXT_SPLITS = ("train", "val", "test")

PARAPHRASE_DEFINITION = (
    "24-way content classification in the evaluator's space: each motion's feature is compared (Euclidean "
    "distance) with the evaluator text features of one canonical caption per content ('A person <the "
    "content's first phrase in configs/data_captions.json>.'); top-k accuracy is the share of prompts whose "
    "intended content is among the k nearest (other contents at the same distance rank first), mean and 95% "
    "interval over the paraphrase repeats. Generators run with automatic duration (contracts/README.md, "
    "'Auto duration'); retrieval returns the whole nearest-caption train motion. Ceiling: the real test "
    "motions classified against their own content labels; 'paraphrase text': the evaluator's text features "
    "of the paraphrases themselves, classified the same way.")

AUTO_DURATION_DEFINITION = (
    "Each test motion's first caption, generated once with automatic duration as the app runs it "
    "(contracts/README.md, 'Auto duration'; seed 11). 'under 1 s' is the share of those motions shorter than "
    "1 s; 'where no real clip is' counts only motions whose content has no real clip (any split) under 1 s, "
    "so a short motion there is a fault (goal: none). Real row: the test motions themselves.")


def protocol_config(config: dict, base: Path = DEFAULT_PROTOCOL) -> ProtocolConfig:
    defaults = json.loads(Path(base).read_text()).get("protocol", {})
    return ProtocolConfig(**{**defaults, **config.get("protocol", {})})


def planned_generations(protocol: ProtocolConfig, test_motions: int, paraphrase: dict, prompts: int) -> int:
    """Motions one generator row makes: every repeat's test set and MultiModality set, then the paraphrases."""
    per_repeat = test_motions + protocol.mm_texts * protocol.mm_generations
    return protocol.repeats * per_repeat + int(paraphrase.get("repeats", 3)) * prompts


def paraphrase_row(row: Row, prompts: ParaphraseSet, classifier: ContentClassifier, settings: dict) -> dict:
    ranks, frames = [], []
    with with_duration(row.generate, settings.get("duration", "auto")) as generate:
        for r in range(settings.get("repeats", 3)):
            motions = generate(prompts.texts, None, np.random.default_rng([settings.get("seed", 1), r]))
            frames += [len(m) for m in motions]
            ranks.append(classifier.motions(motions, prompts.labels))
    return {**summarise(ranks, prompts.labels), "mean_frames": float(np.mean(frames))}


def single_prompt_latency(row: Row, caption: str, frames: int, runs: int) -> dict:
    """Seconds for one prompt at batch size 1 (what one browser request asks), `runs` times."""
    seconds = []
    for r in range(runs):
        start = time.perf_counter()
        row.generate([caption], [frames], np.random.default_rng([7, r]))
        seconds.append(time.perf_counter() - start)
    return {"runs": runs, "frames": int(frames), "median_seconds": statistics.median(seconds), "seconds": seconds}


def cpu_name() -> str:
    try:
        for line in Path("/proc/cpuinfo").read_text().splitlines():
            if line.startswith("model name"):
                return line.split(":", 1)[1].strip()
    except OSError:
        pass
    return platform.processor() or platform.machine()


def text_features(data: Path, encoder=None) -> TextFeatures:
    """The training text caches that exist (built by scripts/train-generators.sh); other captions are encoded
    on first use."""
    caches = [TextCache(cache_dir(data) / s) for s in TEXT_SPLITS if (cache_dir(data) / f"{s}.json").exists()]
    return TextFeatures(caches, encoder)


def dataset_notes(test: EvalSet, train_captions: set[str], max_frames: int, batch: int, classes: int) -> str:
    longer = int((test.lengths > max_frames).sum())
    captions = test.unique_captions()
    shared = sum(c in train_captions for c in captions)
    return (f"{longer} of {len(test.motions)} test motions are longer than {max_frames} frames; generators make "
            f"them {max_frames} frames (the longest the models know), the real and retrieval rows keep their "
            f"length. {shared} of the {len(captions)} distinct test captions are also train captions (the "
            f"captions are templated), which the retrieval baseline exploits. Chance R-precision in a batch "
            f"of {batch} is {1 / batch:.3f} / {2 / batch:.3f} / {3 / batch:.3f}; chance for the {classes}-way "
            f"paraphrase check is {1 / classes:.3f} (top-1) and {3 / classes:.3f} (top-3). Evaluator features are unit vectors: MM-Dist and Diversity lie in [0, 2].")


def merge_rows(document: dict, previous: dict, order: list[str]) -> dict:
    """The rows of `previous` (an earlier run's results) that `document` did not run, joined in config order;
    a row the config no longer names is dropped (document["run"]["dropped"]), so the table is the config's.

    Refused unless both used the same evaluator, protocol and split, so one table never mixes measurements;
    document["run"]["merged"] lists the earlier runs the kept rows came from."""
    for key in ("evaluator", "protocol", "split", "count"):
        if previous.get(key) != document[key]:
            raise SystemExit(f"--merge: the existing results differ in {key} ({previous.get(key)} against "
                             f"{document[key]}); run all rows again instead")
    ran = {r["key"] for r in document["rows"]}
    document["rows"], kept, document["run"]["dropped"] = join_rows(document["rows"], previous["rows"], order)
    earlier = previous.get("run", {})
    merged = list(earlier.get("merged", []))
    if kept:
        merged.append({**{k: v for k, v in earlier.items() if k not in ("skipped", "merged")},
                       "created": previous.get("created"), "rows": [r["key"] for r in kept]})
    document["run"]["merged"] = [m for m in merged if set(m["rows"]) - ran]
    return document


def run(config: dict, *, data: Path, evaluator, out: Path, table: Path | None, rows: list[str] | None = None,
        text_encoder=None, allow_missing: bool = False, check_sha: bool = True, config_file: str = "",
        merge: bool = False, log: Callable[[str], None] = print) -> dict:
    started = time.perf_counter()
    protocol = protocol_config(config)
    batch_size = int(config.get("batch_size", 64))
    clips = load_split("test", data)
    test = EvalSet.from_clips(clips)
    contents = [clip.label.split("|")[0] for clip in clips]
    text = text_features(data, text_encoder)
    cache = FeatureCache(test, evaluator)
    para = config.get("paraphrase", {})
    prompts = ParaphraseSet.load(resolve(para.get("file", "configs/paraphrases.json")))
    classifier = ContentClassifier(evaluator, prompts.contents)
    ceiling_ranks = classifier.ranks(cache.real, contents)
    text_ranks = classifier.texts(prompts.texts, prompts.labels)
    single_runs = int(config.get("timing", {}).get("single_prompt_runs", 0))
    median_frames = int(np.median(test.lengths))
    shortest, fps = dataset_shortest(data)
    first_captions = [captions[0] for captions in test.captions]

    results, skipped = [], {}
    for key, spec in row_specs(config).items():
        if rows and key not in rows:
            continue
        try:
            row = build_row(key, spec, text=text, data=data, batch_size=batch_size, check_sha=check_sha)
        except MissingInput as missing:
            if not allow_missing:
                raise SystemExit(f"{key}: missing {missing} (train it first, or pass --allow-missing)") from None
            skipped[key] = f"missing {missing}"
            log(f"[generation] skipping {key}: missing {missing}")
            continue
        log(f"[generation] {key}: {describe(row)}")
        t0 = time.perf_counter()
        metrics = evaluate_row(test, evaluator, protocol, generate=row.generate, transform=row.transform,
                               cache=cache, groups=contents)
        entry = {"name": spec.get("title", key), "key": key, "description": describe(row), "metrics": metrics,
                 "generator": row.info, "seconds": time.perf_counter() - t0}
        if row.generate is not None:
            timing = {"protocol": row.timer.summary(), "batch_size": batch_size, "threads": torch.get_num_threads()}
            row.timer.__init__()
            entry["paraphrase"] = paraphrase_row(row, prompts, classifier, para)
            timing["paraphrase"] = row.timer.summary()
            if single_runs:
                timing["single_prompt"] = single_prompt_latency(row, test.captions[0][0], median_frames, single_runs)
            entry["timing"] = timing
            entry["auto_duration"] = auto_duration_row(row.generate, first_captions, contents, shortest, fps)
        elif row.transform is None:
            entry["auto_duration"] = duration_summary(test.lengths, contents, shortest, fps)
        results.append(entry)
        m = metrics
        log(f"[generation] {key}: top1 {m['r_precision_top1']['mean']:.3f} top3 {m['r_precision_top3']['mean']:.3f} "
            f"FID {m['fid']['mean']:.3f} ({entry['seconds']:.0f} s)")

    from ..data.dataset import MotionDataset

    train_captions = {c for item in MotionDataset(data, "train").items for c in item["captions"]}
    document = results_document("Text-to-motion generation", evaluator, protocol, "test", len(clips), results,
                                notes=dataset_notes(test, train_captions, MAX_FRAMES, protocol.batch_size,
                                                    len(prompts.contents)))
    document["run"] = {
        "config": config_file, "threads": torch.get_num_threads(), "batch_size": batch_size,
        "torch": torch.__version__, "cpu": cpu_name(), "cpu_count": os.cpu_count(),
        "wall_seconds": time.perf_counter() - started, "skipped": skipped,
        "generations_per_generator": planned_generations(protocol, len(test.motions), para, len(prompts.texts)),
        "rows": [r["key"] for r in results],
    }
    document["auto_duration"] = {"definition": AUTO_DURATION_DEFINITION, "short_seconds": SHORT_SECONDS, "fps": fps,
                                  "shortest_real_seconds": {c: n / fps for c, n in sorted(shortest.items())}}
    document["paraphrase"] = {
        "definition": PARAPHRASE_DEFINITION, "file": relative(resolve(para.get("file", "configs/paraphrases.json"))),
        "prompts": len(prompts.texts), "repeats": para.get("repeats", 3), "duration": para.get("duration", "auto"),
        "contents": prompts.contents, "canonical_captions": dict(zip(prompts.contents, classifier.captions)),
        "real_test_motions": {**accuracy(ceiling_ranks), "count": len(ceiling_ranks),
                              "by_content": {c: accuracy(ceiling_ranks[np.asarray(contents) == c])
                                             for c in sorted(set(contents))}},
        "paraphrase_text": {**accuracy(text_ranks), "count": len(text_ranks)},
    }
    if merge and out.exists():
        document = merge_rows(document, json.loads(out.read_text()), list(config["rows"]))
    write_results(document, out)
    if table is not None:
        from .generation_tables import generation_markdown

        table.parent.mkdir(parents=True, exist_ok=True)
        table.write_text(generation_markdown(out))
    return document


# --- estimate ---------------------------------------------------------------------------------------------

def estimate(config: dict, *, data: Path, rows: list[str] | None, random_init: bool, text_encoder=None,
             log: Callable[[str], None] = print) -> dict:
    """Time one batch of real test captions per generator row and predict the run. The run sorts prompts by
    length, so a batch costs about its longest member: the timed batch is at the mean, over the test set's
    length-sorted batches, of each batch's longest token count."""
    protocol = protocol_config(config)
    batch_size = int(config.get("batch_size", 64))
    clips = load_split("test", data)
    max_tokens = MAX_FRAMES // 4
    ordered = sorted(frames_to_tokens(len(c.motion), max_tokens) for c in clips)
    batches = [ordered[s:s + batch_size] for s in range(0, len(ordered), batch_size)]
    tokens = round(sum(max(b) * len(b) for b in batches) / len(ordered))
    pick = np.random.default_rng(0).permutation(len(clips))[:batch_size]
    captions = [clips[i].captions[0] for i in pick]
    lengths = [4 * tokens] * len(captions)
    text = text_features(data, text_encoder)
    text.sentence(captions)                                      # encode outside the timing
    para = config.get("paraphrase", {})
    prompts = len(ParaphraseSet.load(resolve(para.get("file", "configs/paraphrases.json"))).texts)
    planned = planned_generations(protocol, len(clips), para, prompts)
    report = {"threads": torch.get_num_threads(), "batch_size": batch_size, "cpu": cpu_name(),
              "tokens_per_motion": tokens,
              "planned_generations_per_generator": planned, "rows": {}}
    for key, spec in row_specs(config).items():
        if (rows and key not in rows) or spec["kind"] in ("real", "retrieval", "reconstruction"):
            continue
        row = build_row(key, spec, text=text, data=data, batch_size=batch_size, random_init=random_init)
        row.generate(captions[:2], lengths[:2], np.random.default_rng(1))     # warm-up
        start = time.perf_counter()
        row.generate(captions, lengths, np.random.default_rng(2))
        seconds = time.perf_counter() - start
        per_sample = seconds / len(captions)
        report["rows"][key] = {"seconds_per_batch": seconds, "ms_per_sample": 1000 * per_sample,
                               "parameters": row.info["parameters"], "predicted_minutes": per_sample * planned / 60}
        log(f"[estimate] {key}: {seconds:.2f} s per batch of {len(captions)} ({1000 * per_sample:.1f} ms/sample, "
            f"{row.info['parameters'] / 1e6:.2f} M params) -> ~{per_sample * planned / 60:.1f} min for {planned} "
            f"generations")
    total = sum(r["predicted_minutes"] for r in report["rows"].values())
    report["predicted_minutes_total"] = total
    log(f"[estimate] generators together: ~{total:.1f} min with {report['threads']} thread(s) "
        f"(plus evaluator features and loading)")
    return report


def main(argv: list[str] | None = None) -> None:
    p = argparse.ArgumentParser(description=__doc__.split("\n")[0])
    p.add_argument("--config", type=Path, default=DEFAULT_CONFIG)
    p.add_argument("--set", nargs="*", default=[], metavar="KEY=VALUE",
                   help="config overrides, e.g. protocol.repeats=20 rows.ar_conv2d.sampling.guidance_scale=3")
    p.add_argument("--data", type=Path, default=DEFAULT_DATA_DIR)
    p.add_argument("--weights", type=Path, default=None, help="evaluator weights (default: the committed ones)")
    p.add_argument("--out", type=Path, default=DEFAULT_OUT)
    p.add_argument("--table", type=Path, default=DEFAULT_TABLE)
    p.add_argument("--rows", nargs="*", default=None, help="row keys to run (default: all)")
    p.add_argument("--merge", action="store_true",
                   help="keep the rows of the existing --out file that this run does not run (same evaluator, "
                        "protocol and split), so rows can run as separate processes")
    p.add_argument("--threads", type=int, default=None, help="torch threads (default: the config's)")
    p.add_argument("--allow-missing", action="store_true", help="skip rows whose checkpoints do not exist yet")
    p.add_argument("--allow-tokenizer-mismatch", action="store_true")
    p.add_argument("--estimate", action="store_true", help="time one batch per generator and predict the run")
    p.add_argument("--random-init", action="store_true", help="with --estimate: networks from their configs")
    args = p.parse_args(argv)
    config = load_config(args.config, args.set)
    torch.set_num_threads(args.threads or int(config.get("threads", 1)))
    if args.estimate:
        print(json.dumps(estimate(config, data=args.data, rows=args.rows, random_init=args.random_init), indent=1))
        return
    from .evaluator import DEFAULT_WEIGHTS, Evaluator

    evaluator = Evaluator(args.weights or DEFAULT_WEIGHTS)
    run(config, data=args.data, evaluator=evaluator, out=args.out, table=args.table, rows=args.rows,
        allow_missing=args.allow_missing, check_sha=not args.allow_tokenizer_mismatch,
        config_file=relative(args.config), merge=args.merge)
    print(f"wrote {args.out} and {args.table}")


if __name__ == "__main__":
    main()
