"""Free-text check of the shipped generators (issue 18): both paraphrase sets, style from the prompt, and
broken skeletons, from one pass of generated motions per row:

    cd export && uv run python -m motionscribe.eval.free_text            # every row
    uv run python -m motionscribe.eval.free_text --rows masked_joint2d_c6 --merge   # one row, keep the others
        # -> results/free_text.json, ../docs/results/free_text.md and ../web/app/examplePrompts.json
        #    (motionscribe.eval.free_text_tables; `python -m motionscribe.eval.free_text_tables` redraws them)

Rows: the generator rows and the retrieval baseline of configs/generation_eval.json, with their sampling
settings, at automatic duration (as the app runs them).
- Paraphrase sets (configs/paraphrases.json, configs/paraphrases_free.json): the generation table's check
  (motionscribe.eval.paraphrase: 24-way content classification by the evaluator, top-1/top-3 over repeats),
  per set, per content.
- Style: a style classifier (motionscribe.eval.style) trained on the train split's motions, picked on val;
  measured on (a) the real test motions; (b) test clips whose first caption names their style (at most
  STYLE_CLIPS_PER_STYLE per style): the real motions, and each row's motion generated from that caption;
  (c) the free-text set's prompts that name a style.
- Conditioning means (issue 18), per generator row: the paraphrase sets as typed against the same prompts
  replaced by their nearest train caption (the retrieval baseline's caption, MiniLM sentence cosine): a
  generator that gains little from captions it was trained on is limited by itself, not by the text side.
- Style menu: the app's rule (motionscribe.understanding: a picked style makes the generator read the style
  caption of the understood content, understood with the bundle's own text encoder as in the app) for (b)'s
  clips prompted with their content's plain caption and their style picked, and for (c)'s prompts with
  their labelled style picked.
- Bones (motionscribe.eval.bones): broken frames per content of every motion generated above; the real test
  motions and their tokenizer round trips (the reconstruction rows) show what the check flags without any
  generator.
"""
from __future__ import annotations

import argparse
import datetime
import json
import time
from pathlib import Path

import numpy as np
import torch

from ..data.captions import load_bank
from ..paths import CONFIG_DIR, DOCS_RESULTS_DIR, RESULTS_DIR, repo_relative
from ..train.runtime import load_config
from ..version import code_version
from .bones import BoneCheck
from .data import DEFAULT_DATA_DIR, load_split
from .generation import text_features
from .generation_rows import MissingInput, build_row, describe, row_specs
from .generators import with_duration
from .paraphrase import ContentClassifier, ParaphraseSet, canonical_caption, summarise
from .protocol import join_rows, write_results
from .style import StyleClassifier, accuracy, train_and_pick
from .understanding import PARAPHRASE_SETS, names_style, style_words

DEFAULT_OUT = RESULTS_DIR / "free_text.json"
DEFAULT_TABLE = DOCS_RESULTS_DIR / "free_text.md"
REPEATS = 3
SEED = 1              # the generation table's paraphrase seed, so the 72-prompt set repeats its motions
STYLE_CLIPS_PER_STYLE = 12


def styled_test_clips(test, bank: dict) -> list:
    """Test clips whose first caption names the clip's style, at most STYLE_CLIPS_PER_STYLE per style."""
    chosen, count = [], {}
    for clip in test:
        style = clip.label.split("|")[1]
        if count.get(style, 0) < STYLE_CLIPS_PER_STYLE and names_style(clip.captions[0], style_words(bank["styles"][style])):
            chosen.append(clip)
            count[style] = count.get(style, 0) + 1
    return chosen


def conditioning_texts(sets: dict[str, ParaphraseSet], styled_prompts: list, styled_clips: list, bank: dict,
                       text, data) -> tuple[dict[str, list[str]], dict]:
    """Each set's prompts as their nearest train caption (the retrieval baseline's index), and the style menu's
    conditioning texts (the app's rule, with the bundle's own text encoder)."""
    from ..data.dataset import MotionDataset
    from ..paths import MODELS_DIR
    from .retrieval import NearestCaptionRetrieval, retrieval_index
    from .understanding import encoder

    index = retrieval_index(MotionDataset(data, "train"), text)
    retrieval = NearestCaptionRetrieval(index, text)
    nearest = {name: [index.captions[int(i)] for i in retrieval.nearest(p.texts)] for name, p in sets.items()}
    bundle, encode = encoder(MODELS_DIR / "bandai")
    understanding = bundle.understanding
    plain = [canonical_caption(c.label.split("|")[0], bank) for c in styled_clips]
    prompts = [p for p in styled_prompts if p is not None]
    menu = {"clips": [understanding.conditioning(t, understanding(t, e), c.label.split("|")[1])
                      for t, e, c in zip(plain, encode(plain), styled_clips)],
            "prompts": [understanding.conditioning(p["text"], understanding(p["text"], e), p["style"])
                        for p, e in zip(prompts, encode([p["text"] for p in prompts]))],
            "prompt_styles": [p["style"] for p in prompts]}
    return nearest, menu


def run_row(row, sets: dict[str, ParaphraseSet], styled_prompts: list[dict], styled_clips: list, classifier,
            style_clf: StyleClassifier, bones: BoneCheck, evaluator, nearest: dict[str, list[str]] | None = None,
            menu: dict | None = None) -> dict:
    """`nearest`: per set, each prompt's nearest train caption (generator rows); `menu`: the style menu's
    conditioning texts for the styled clips ("clips") and the styled free-text prompts ("prompts")."""
    out = {"paraphrase": {}, "bones": {}}
    styled_motions = []
    with with_duration(row.generate, "auto") as generate:
        if nearest is not None:
            out["paraphrase_nearest_caption"] = {}
            for name, prompts in sets.items():
                ranks = [classifier.motions(generate(nearest[name], None, np.random.default_rng([SEED, r])), prompts.labels)
                         for r in range(REPEATS)]
                out["paraphrase_nearest_caption"][name] = summarise(ranks, prompts.labels)
        if menu is not None:
            styles = [c.label.split("|")[1] for c in styled_clips]
            made = generate(menu["clips"], None, np.random.default_rng([SEED, 98]))
            x = StyleClassifier.describe_motions(style_clf.feature, made, evaluator)
            out["style_menu_test_clips"] = accuracy(style_clf.predict(x), styles)
            made = [m for r in range(REPEATS) for m in generate(menu["prompts"], None, np.random.default_rng([SEED, 97, r]))]
            x = StyleClassifier.describe_motions(style_clf.feature, made, evaluator)
            out["style_menu_free_text_prompts"] = accuracy(style_clf.predict(x), menu["prompt_styles"] * REPEATS)
        for name, prompts in sets.items():
            ranks, motions, labels, frames = [], [], [], []
            for r in range(REPEATS):
                made = generate(prompts.texts, None, np.random.default_rng([SEED, r]))
                ranks.append(classifier.motions(made, prompts.labels))
                motions += made
                labels += prompts.labels
                frames += [len(m) for m in made]
                if name == "free-text (216)":
                    styled_motions += [made[i] for i, p in enumerate(styled_prompts) if p is not None]
            out["paraphrase"][name] = {**summarise(ranks, prompts.labels), "mean_frames": float(np.mean(frames))}
            out["bones"][name] = bones.summary(motions, labels)
        captions = [c.captions[0] for c in styled_clips]
        made = generate(captions, None, np.random.default_rng([SEED, 99]))
    out["bones"]["styled test captions"] = bones.summary(made, [c.label.split("|")[0] for c in styled_clips])
    x = StyleClassifier.describe_motions(style_clf.feature, made, evaluator)
    out["style_test_captions"] = accuracy(style_clf.predict(x), [c.label.split("|")[1] for c in styled_clips])
    wanted = [p["style"] for p in styled_prompts if p is not None] * REPEATS
    x = StyleClassifier.describe_motions(style_clf.feature, styled_motions, evaluator)
    out["style_free_text_prompts"] = accuracy(style_clf.predict(x), wanted)
    return out


def merge_rows(rows: list[dict], previous: dict, order: list[str]) -> dict:
    """`rows` joined by the rows of `previous` (an earlier run's document) they do not replace, in config order
    (`order`); a row the config no longer names is dropped, as motionscribe.eval.generation's --merge drops it.
    Returns the document's "rows", "dropped_rows" and "merged_rows_from" (the earlier runs kept rows came from)."""
    joined, kept, dropped = join_rows(rows, previous["rows"], order)
    return {"rows": joined, "dropped_rows": dropped,
            "merged_rows_from": sorted({*previous.get("merged_rows_from", []), previous["created"]}) if kept else []}


def main(argv: list[str] | None = None) -> None:
    p = argparse.ArgumentParser(description=__doc__.split("\n")[0])
    p.add_argument("--config", type=Path, default=CONFIG_DIR / "generation_eval.json")
    p.add_argument("--data", type=Path, default=DEFAULT_DATA_DIR)
    p.add_argument("--out", type=Path, default=DEFAULT_OUT)
    p.add_argument("--table", type=Path, default=DEFAULT_TABLE)
    p.add_argument("--rows", nargs="*", default=None, help="row keys (default: every generator and retrieval row)")
    p.add_argument("--merge", action="store_true", help="keep the existing --out file's other rows")
    p.add_argument("--threads", type=int, default=2)
    args = p.parse_args(argv)
    torch.set_num_threads(args.threads)
    started = time.perf_counter()
    config = load_config(args.config, [])
    from .evaluator import DEFAULT_WEIGHTS, Evaluator

    evaluator = Evaluator(DEFAULT_WEIGHTS)
    train, val, test = (load_split(s, args.data) for s in ("train", "val", "test"))
    bank = load_bank()
    sets = {name: ParaphraseSet.load(path) for name, path in PARAPHRASE_SETS.items()}
    free_prompts = json.loads(PARAPHRASE_SETS["free-text (216)"].read_text())["prompts"]
    styled_prompts = [p if p.get("style") else None for p in free_prompts]
    classifier = ContentClassifier(evaluator, sets["hand-written (72)"].contents)
    style_clf, tried = train_and_pick(train, val, evaluator)
    styles_of = lambda clips: [c.label.split("|")[1] for c in clips]
    describe_real = lambda clips: StyleClassifier.describe_motions(style_clf.feature, [c.motion for c in clips], evaluator)
    styled_clips = styled_test_clips(test, bank)
    bones = BoneCheck.from_motions([c.motion for c in train])
    text = text_features(args.data)
    batch_size = int(config.get("batch_size", 64))
    nearest, menu = conditioning_texts(sets, styled_prompts, styled_clips, bank, text, args.data)

    rows = []
    for key, spec in row_specs(config).items():
        if spec["kind"] not in ("autoregressive", "masked", "retrieval") or (args.rows and key not in args.rows):
            continue
        try:
            row = build_row(key, spec, text=text, data=args.data, batch_size=batch_size)
        except MissingInput as missing:
            raise SystemExit(f"{key}: missing {missing}") from None
        t0 = time.perf_counter()
        print(f"[free_text] {key}: {describe(row)}")
        generator = spec["kind"] != "retrieval"
        entry = {"key": key, "name": spec.get("title", key), "description": describe(row),
                 **run_row(row, sets, styled_prompts, styled_clips, classifier, style_clf, bones, evaluator,
                           nearest if generator else None, menu if generator else None),
                 "seconds": time.perf_counter() - t0}
        print(f"[free_text] {key}: " + ", ".join(f"{n} top3 {v['top3']['mean']:.3f}" for n, v in entry["paraphrase"].items())
              + f", style (test captions) {entry['style_test_captions']['accuracy']:.3f} ({entry['seconds']:.0f} s)")
        rows.append(entry)

    round_trips = {}
    for key, spec in row_specs(config).items():
        if spec["kind"] == "reconstruction":
            row = build_row(key, spec, text=text, data=args.data, batch_size=batch_size)
            round_trips[spec.get("title", key)] = bones.summary([row.transform(c.motion) for c in test],
                                                                [c.label.split("|")[0] for c in test])
    real_style = accuracy(style_clf.predict(describe_real(test)), styles_of(test))
    document = {
        "title": "Free text: paraphrase sets, style and broken skeletons",
        "created": datetime.datetime.now(datetime.timezone.utc).isoformat(timespec="seconds"),
        "code_version": code_version(), "evaluator": evaluator.describe(), "config": repo_relative(args.config),
        "repeats": REPEATS, "seed": SEED, "duration": "auto",
        "paraphrase_sets": {name: {"file": repo_relative(path), "prompts": len(sets[name].texts),
                                   "paraphrase_text": {k: float((classifier.texts(sets[name].texts, sets[name].labels) < int(k[-1])).mean())
                                                       for k in ("top1", "top3")}}
                            for name, path in PARAPHRASE_SETS.items()},
        "style": {"classifier": {"feature": style_clf.feature, "l2": style_clf.l2, "tried_on_val": tried,
                                 "train_clips": len(train), "styles": style_clf.styles},
                  "real_test_motions": real_style,
                  "styled_test_clips": {"count": len(styled_clips), "per_style_cap": STYLE_CLIPS_PER_STYLE,
                                        "real": accuracy(style_clf.predict(describe_real(styled_clips)), styles_of(styled_clips))},
                  "free_text_styled_prompts": sum(p is not None for p in styled_prompts)},
        "conditioning": {"nearest_caption": "each prompt replaced by its nearest train caption (MiniLM sentence cosine, "
                                            "the retrieval baseline's index)",
                         "style_menu": "motionscribe.understanding's style caption of the understood content",
                         "style_menu_clip_prompts": "A person <the clip's content phrase>. with the clip's style picked"},
        "bones": {**bones.describe(), "real_test_motions": bones.summary([c.motion for c in test],
                                                                         [c.label.split("|")[0] for c in test]),
                  "tokenizer_round_trips": round_trips},
        "rows": rows, "wall_seconds": time.perf_counter() - started, "threads": args.threads,
    }
    if args.merge and args.out.exists():
        previous = json.loads(args.out.read_text())
        document.update(merge_rows(rows, previous, list(config["rows"])))
    write_results(document, args.out)
    from .free_text_tables import EXAMPLES_FILE, write_outputs

    write_outputs(args.out, args.table)
    print(f"wrote {args.out}, {args.table} and {EXAMPLES_FILE}")


if __name__ == "__main__":
    main()
