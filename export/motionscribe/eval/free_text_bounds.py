"""What bounds free text (issue 18), measured through a shipped bundle (its ONNX graphs and the contract sampler,
motionscribe.api, the app's path):

    cd export && uv run python -m motionscribe.eval.free_text_bounds
        # -> results/free_text_bounds.json and ../docs/results/free_text_bounds.md
    uv run python -m motionscribe.eval.free_text_bounds --table-only      # the table again from the results

Each prompt of both paraphrase sets retrieves a train clip: the nearest distinct train caption by the bundle's own
text encoder (sentence cosine, as the app's "Understood as" reads prompts), one of that caption's clips at random.
That clip is then
- the motion itself, whole and cut to the generators' longest motion (the manifest's max_frames), and that cut
  through each shipped generator's tokenizer (its encoder and decoder): what a generator writing exactly that
  clip's codes would score, the ceiling of anything drawn in that token space at that length;
- the seed of each shipped generator, which reads the prompt as typed at the clip's token count: a masked
  generator keeps every k-th time step of the clip's code map and inpaints the rest (the editing contract's
  kept / editable); an autoregressive one is given the first share of the clip's codes as its prefix (the
  contract's "Autoregressive prefix"). Seeding nothing is plain generation at the clip's length.
Every motion is scored as the free-text page scores it (motionscribe.eval.paraphrase: 24-way content
classification by the evaluator, top-1 / top-3 over REPEATS), and each seeded row reports the share of its codes
equal to the clip's (how much of the clip it copies). The clip choice and every seed are drawn per repeat, so all
rows of a repeat start from the same clips.
"""
from __future__ import annotations

import argparse
import datetime
import json
import time
from pathlib import Path
from typing import Sequence

import numpy as np

from ..paths import DOCS_RESULTS_DIR, MODELS_DIR, RESULTS_DIR, repo_relative
from ..sampling import SamplerSettings
from .data import DEFAULT_DATA_DIR, Clip, load_split
from .paraphrase import ContentClassifier, ParaphraseSet, summarise
from .protocol import write_results
from .understanding import PARAPHRASE_SETS

DEFAULT_OUT = RESULTS_DIR / "free_text_bounds.json"
DEFAULT_TABLE = DOCS_RESULTS_DIR / "free_text_bounds.md"
REPEATS = 2
SEED = 1
MASKED_KEEP_EVERY = (0, 4, 2)          # 0: nothing kept
AR_PREFIX_SHARES = (0.0, 0.25, 0.5)


class CaptionRetrieval:
    """Distinct captions of the clips with their sentence embeddings from the bundle's text encoder."""

    def __init__(self, bundle, clips: Sequence[Clip]):
        by_caption: dict[str, list[int]] = {}
        for i, clip in enumerate(clips):
            for caption in clip.captions:
                by_caption.setdefault(caption, []).append(i)
        self.captions = sorted(by_caption)
        self.clips_of = [by_caption[c] for c in self.captions]
        self.embeddings = np.concatenate([bundle.encode_text(c).sentence for c in self.captions])

    def nearest(self, sentences: np.ndarray) -> np.ndarray:
        return (sentences @ self.embeddings.T).argmax(1)


def seeded_codes(bundle, gen: dict, settings: SamplerSettings, text, clip_codes: np.ndarray, seeding: dict,
                 seed: int) -> np.ndarray:
    """The generator's codes for `text` at the clip's token count, seeded with the clip's codes."""
    n = len(clip_codes)
    if gen["kind"] == "masked":
        editable = np.ones(clip_codes.shape, bool)
        if seeding["keep_every"]:
            editable[:: seeding["keep_every"]] = False
        return bundle.tokens(gen, text, settings, seed, n, kept=clip_codes, editable=editable)
    prefix = clip_codes.reshape(-1)[: round(seeding["prefix_share"] * n)].tolist()
    return bundle.tokens(gen, text, settings, seed, max(n, len(prefix) + 1), prefix=prefix)


def seedings(kind: str) -> list[tuple[str, dict]]:
    if kind == "masked":
        return [("nothing kept" if k == 0 else f"every {k}{'nd' if k == 2 else 'th'} time step kept",
                 {"keep_every": k}) for k in MASKED_KEEP_EVERY]
    return [("no prefix" if s == 0 else f"first {s:.0%} of the codes as prefix", {"prefix_share": s})
            for s in AR_PREFIX_SHARES]


def run(bundle_dir: Path, data: Path, evaluator, *, repeats: int = REPEATS, prompts_per_set: int | None = None,
        log=print) -> dict:
    import onnxruntime as ort

    from ..api import Bundle
    from ..version import code_version

    started = time.perf_counter()
    bundle = Bundle(bundle_dir)
    max_frames = int(bundle.manifest["motion"]["max_frames"])
    train = load_split("train", data)
    sets = {name: ParaphraseSet.load(path) for name, path in PARAPHRASE_SETS.items()}
    classifier = ContentClassifier(evaluator, sets["hand-written (72)"].contents)
    log(f"[bounds] indexing the train captions of {len(train)} clips")
    retrieval = CaptionRetrieval(bundle, train)
    generators = bundle.manifest["generators"]
    rows: dict[str, dict] = {"whole": {"name": "retrieved clip, whole"},
                             "cut": {"name": f"retrieved clip, first {max_frames} frames"}}
    for gen in generators:
        rows[f"{gen['id']}:round_trip"] = {"name": f"first {max_frames} frames through {gen['tokenizer']}",
                                           "generator": gen["id"], "tokenizer": gen["tokenizer"]}
        for label, seeding in seedings(gen["kind"]):
            rows[f"{gen['id']}:{json.dumps(seeding, sort_keys=True)}"] = {
                "name": f"{gen['id']}, {label}", "generator": gen["id"], "seeding": seeding}
    ranks = {key: {name: [] for name in sets} for key in rows}
    copied = {key: {name: [] for name in sets} for key in rows if "seeding" in rows[key]}
    for name, prompts in sets.items():
        texts, labels = prompts.texts[:prompts_per_set], prompts.labels[:prompts_per_set]
        encoded = [bundle.encode_text(t) for t in texts]
        nearest = retrieval.nearest(np.concatenate([e.sentence for e in encoded]))
        for r in range(repeats):
            log(f"[bounds] {name}, repeat {r + 1} of {repeats}")
            rng = np.random.default_rng([SEED, r])
            clips = [train[retrieval.clips_of[int(b)][int(rng.integers(len(retrieval.clips_of[int(b)])))]] for b in nearest]
            seeds = rng.integers(0, 2**32, size=len(texts)).tolist()
            cuts = [c.motion[:max_frames] for c in clips]
            made = {"whole": [c.motion for c in clips], "cut": cuts}
            for gen in generators:
                settings = SamplerSettings.from_defaults(gen["defaults"])
                clip_codes = [bundle.encode(gen["tokenizer"], m) for m in cuts]
                made[f"{gen['id']}:round_trip"] = [bundle.decode(gen["tokenizer"], c)[: len(m)]
                                                   for c, m in zip(clip_codes, cuts)]
                for _, seeding in seedings(gen["kind"]):
                    key = f"{gen['id']}:{json.dumps(seeding, sort_keys=True)}"
                    codes = [seeded_codes(bundle, gen, settings, e, c, seeding, s)
                             for e, c, s in zip(encoded, clip_codes, seeds)]
                    made[key] = [bundle.decode(gen["tokenizer"], c)[: len(m)] for c, m in zip(codes, cuts)]
                    copied[key][name] += [float((c.reshape(-1) == k.reshape(-1)).mean()) for c, k in zip(codes, clip_codes)]
            for key, motions in made.items():
                ranks[key][name].append(classifier.motions(motions, labels))
    for key, row in rows.items():
        row["sets"] = {name: summarise(ranks[key][name], sets[name].labels[:prompts_per_set]) for name in sets}
        if key in copied:
            row["copied_share"] = {name: float(np.mean(v)) for name, v in copied[key].items()}
    return {
        "title": "What bounds free text: the retrieved clip, its codes, and generators seeded with them",
        "bundle": repo_relative(bundle_dir), "bundle_id": bundle.manifest["id"], "max_frames": max_frames,
        "evaluator": {"version": evaluator.version, "sha256": evaluator.sha256},
        "paraphrase_sets": {name: {"file": repo_relative(path), "prompts": len(sets[name].texts[:prompts_per_set])}
                            for name, path in PARAPHRASE_SETS.items()},
        "retrieval": {"split": "train", "clips": len(train), "captions": len(retrieval.captions)},
        "repeats": repeats, "seed": SEED,
        "generators": {g["id"]: {"kind": g["kind"], "tokenizer": g["tokenizer"], "defaults": g["defaults"]}
                       for g in generators},
        "rows": list(rows.values()),
        "run": {"wall_seconds": time.perf_counter() - started, "onnxruntime": ort.__version__,
                "created": datetime.datetime.now(datetime.timezone.utc).isoformat(timespec="seconds"),
                "code_version": code_version()},
    }


def _cell(summary: dict, k: str) -> str:
    return f"{summary[k]['mean']:.3f} ± {summary[k]['ci95']:.3f}"


def bounds_markdown(document: dict, source: str) -> str:
    names = list(document["paraphrase_sets"])
    head = ["row"] + [f"{n} top-{k}" for n in names for k in (1, 3)] + [f"{n}: codes copied" for n in names]
    lines = [
        "# What bounds free text: the retrieved clip, its codes, and generators seeded with them",
        "",
        f"Generated by `cd export && uv run python -m motionscribe.eval.free_text_bounds` from `{source}` "
        f"(created {document['run']['created']}, code_version {document['run']['code_version']}, "
        f"{document['run']['wall_seconds'] / 60:.1f} min). Bundle `{document['bundle_id']}` through its ONNX graphs "
        f"and the contract sampler (motionscribe.api), each generator at its manifest defaults; "
        f"{document['repeats']} repeat(s). Method: the module's docstring.",
        "",
        f"Each prompt retrieves the train clip of its nearest train caption ({document['retrieval']['captions']} "
        f"distinct captions of {document['retrieval']['clips']} clips, the bundle's text encoder). Rows 2 and 3 on: "
        f"the clip cut to the {document['max_frames']} frames a generator can make, and that cut through each "
        "generator's tokenizer, which is what a generator writing exactly the clip's codes would score. Seeded rows "
        "read the prompt as typed at the clip's token count; 'codes copied' is the share of their codes equal to "
        "the clip's. Content top-k as in [free text](free_text.md) (24-way, evaluator); mean ± 95% interval "
        "half-width over the repeats.",
        "",
        "| " + " | ".join(head) + " |",
        "|" + "---|" * len(head),
    ]
    for row in document["rows"]:
        cells = [_cell(row["sets"][n], f"top{k}") for n in names for k in (1, 3)]
        cells += [f"{row['copied_share'][n]:.2f}" if "copied_share" in row else "–" for n in names]
        lines.append("| " + " | ".join([row["name"]] + cells) + " |")
    for name in names:
        rows = document["rows"]
        lines += ["", f"Top-3 per content, {name} set (over repeats and that content's prompts):", "",
                  "| content | " + " | ".join(r["name"] for r in rows) + " |", "|" + "---|" * (len(rows) + 1)]
        for content in rows[0]["sets"][name]["by_content"]:
            lines.append(f"| {content} | " + " | ".join(f"{r['sets'][name]['by_content'][content]['top3']:.2f}"
                                                       for r in rows) + " |")
    return "\n".join(lines) + "\n"


def main(argv: list[str] | None = None) -> None:
    p = argparse.ArgumentParser(description=__doc__.split("\n")[0])
    p.add_argument("--bundle", type=Path, default=MODELS_DIR / "bandai")
    p.add_argument("--data", type=Path, default=DEFAULT_DATA_DIR)
    p.add_argument("--out", type=Path, default=DEFAULT_OUT)
    p.add_argument("--table", type=Path, default=DEFAULT_TABLE)
    p.add_argument("--repeats", type=int, default=REPEATS)
    p.add_argument("--table-only", action="store_true", help="redraw the table from --out")
    args = p.parse_args(argv)
    if not args.table_only:
        from .evaluator import DEFAULT_WEIGHTS, Evaluator

        write_results(run(args.bundle, args.data, Evaluator(DEFAULT_WEIGHTS), repeats=args.repeats), args.out)
    document = json.loads(args.out.read_text())
    args.table.write_text(bounds_markdown(document, repo_relative(args.out)))
    print(f"wrote {args.table}")


if __name__ == "__main__":
    main()
