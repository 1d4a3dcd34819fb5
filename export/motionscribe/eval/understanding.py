"""Build a bundle's understanding file (motionscribe.understanding) and calibrate its out-of-domain threshold:

    cd export && uv run python -m motionscribe.eval.understanding
        # -> ../public/models/bandai/understanding.json (+ the manifest's `understanding` entry),
        #    results/understanding.json, ../docs/results/understanding.md,
        #    ../tests/fixtures/golden/understanding.json (embeddings -> results, for the app's parity test)

Exemplars (the "known captions"): every content phrase of the caption bank (configs/data_captions.json) as
"A person <present phrase>." and as its bare -ing phrase, plus up to EXEMPLARS_PER_PAIR distinct train
captions of every (content, style) pair in the train split, drawn with a fixed seed. A caption's style is
its clip's style when the caption names it (one of the bank's words for that style), else none. All are
encoded with the bundle's own text encoder, as the app encodes prompts.

Threshold: calibrated on configs/understanding_calibration.json alone (in-domain and out-of-domain prompts
written for it): the highest score that still lets at least PASS_SHARE of its in-domain prompts pass.
Reported: AUROC on the whole calibration set; held-out figures with the threshold picked on one half and
measured on the other (halves by alternate prompts); and, at the shipped threshold, the pass rate of both
paraphrase sets (test sets, never used to pick anything) and the content / style agreement of the nearest
caption with each set's labels.
"""
from __future__ import annotations

import argparse
import datetime
import json
import random
from pathlib import Path
from typing import Sequence

import numpy as np

from ..checksum import sha256_file
from ..data.captions import load_bank
from ..manifest import MANIFEST_NAME, write_manifest
from ..paths import CONFIG_DIR, DEFAULT_DATA_DIR, DOCS_RESULTS_DIR, MODELS_DIR, REPO_ROOT, RESULTS_DIR, repo_relative
from ..version import code_version
from ..understanding import FORMAT, Understanding, encode_matrix
from .protocol import write_results

CALIBRATION = CONFIG_DIR / "understanding_calibration.json"
PARAPHRASE_SETS = {"hand-written (72)": CONFIG_DIR / "paraphrases.json",
                   "free-text (216)": CONFIG_DIR / "paraphrases_free.json"}
GOLDEN = REPO_ROOT / "tests" / "fixtures" / "golden" / "understanding.json"
FILE_NAME = "understanding.json"
EXEMPLARS_PER_PAIR = 4
PASS_SHARE = 0.95
WEAK_BELOW_CLIPS = 5
SEED = 18

# Function words only, the commonest of each language (not words of the calibration prompts); words that are
# also English words are left out of the foreign list.
ENGLISH_WORDS = ("a an the and or with to of in on at up down his her their its is are was while then as it i "
                 "you my your he she they we from for by into back off this that".split())
FOREIGN_WORDS = sorted(set(
    # Spanish
    "el la los las un una unos unas y con por para del al hacia es está son muy pero sin sobre su sus mi "
    # French
    "le les une et avec pour dans sur est sont très mais sans du des au aux vers il elle ils nous vous "
    # German
    "der das ein eine einer und mit ist sind nicht sehr auf für von zu dem den zum zur nach sich "
    # Italian
    "il lo gli uno della delle nel nella con per sono che non molto ma verso "
    # Portuguese
    "um uma os com por para não muito mas sem pela pelo ao seu sua "
    # Dutch
    "het een en met op voor van naar niet zeer maar zijn".split()) - set(ENGLISH_WORDS))


def style_words(style: dict) -> list[str]:
    return [w.lower() for key in ("adj", "adv_pre", "adv_post", "nouns") for w in style.get(key, [])]


def names_style(caption: str, words: Sequence[str]) -> bool:
    text = f" {caption.lower().rstrip('.')} "
    return any(f" {w} " in text or f" {w}," in text for w in words)


def source_clip_counts(clips: list[dict], key: str) -> dict[str, int]:
    """Distinct recorded clips (mirrors and splits together) per content or style."""
    sources: dict[str, set] = {}
    for clip in clips:
        sources.setdefault(clip[key], set()).add(clip["source_id"])
    return {k: len(v) for k, v in sources.items()}


def exemplars(clips: list[dict], bank: dict, contents: list[str], styles: list[str],
              per_pair: int = EXEMPLARS_PER_PAIR) -> tuple[list[str], list[int], list[int]]:
    content_index = {c: i for i, c in enumerate(contents)}
    style_index = {s: i for i, s in enumerate(styles)}
    texts, content_of, style_of = [], [], []

    def add(text: str, content: str, style: int) -> None:
        if text not in seen:
            seen.add(text)
            texts.append(text)
            content_of.append(content_index[content])
            style_of.append(style)

    seen: set[str] = set()
    for content in contents:
        phrases = bank["contents"][content]
        for present in phrases["present"]:
            add(f"A person {present}.", content, -1)
        for ing in phrases["ing"]:
            add(ing[:1].upper() + ing[1:] + ".", content, -1)
    by_pair: dict[tuple[str, str], set[str]] = {}
    for clip in clips:
        if clip["split"] == "train":
            by_pair.setdefault((clip["content"], clip["style"]), set()).update(clip["captions"])
    rng = random.Random(SEED)
    for (content, style), captions in sorted(by_pair.items()):
        words = style_words(bank["styles"][style])
        for caption in rng.sample(sorted(captions), min(per_pair, len(captions))):
            add(caption, content, style_index[style] if names_style(caption, words) else -1)
    return texts, content_of, style_of


def encoder(bundle_dir: Path):
    from ..api import Bundle

    bundle = Bundle(bundle_dir)
    return bundle, lambda texts: np.concatenate([bundle.encode_text(t).sentence for t in texts]).astype(np.float32)


def auroc(inside: np.ndarray, outside: np.ndarray) -> float:
    """P(score of an in-domain prompt > score of an out-of-domain one), ties counting one half."""
    inside, outside = np.asarray(inside)[:, None], np.asarray(outside)[None, :]
    return float(((inside > outside).sum() + 0.5 * (inside == outside).sum()) / (inside.size * outside.size))


def pick_threshold(inside: np.ndarray, share: float = PASS_SHARE) -> float:
    """The highest threshold at which at least `share` of `inside` scores are >= it."""
    ordered = np.sort(np.asarray(inside))
    return float(ordered[int(np.floor((1 - share) * len(ordered)))])


def curve(inside: np.ndarray, outside: np.ndarray, points: int = 21) -> list[dict]:
    lo, hi = float(min(inside.min(), outside[outside > -1].min())), float(inside.max())
    return [{"threshold": float(t), "in_domain_pass": float((inside >= t).mean()),
             "out_of_domain_pass": float((outside >= t).mean())} for t in np.linspace(lo, hi, points)]


def split_halves(n: int) -> tuple[np.ndarray, np.ndarray]:
    return np.arange(0, n, 2), np.arange(1, n, 2)


def build_file(bundle_dir: Path, data: Path, per_pair: int = EXEMPLARS_PER_PAIR) -> tuple[dict, object, object]:
    bundle, encode = encoder(bundle_dir)
    clips = json.loads((data / "clips.json").read_text())["clips"]
    bank = load_bank()
    contents = sorted({c["content"] for c in clips})
    styles = sorted({c["style"] for c in clips})
    content_clips, style_clips = source_clip_counts(clips, "content"), source_clip_counts(clips, "style")
    texts, content_of, style_of = exemplars(clips, bank, contents, styles, per_pair)
    te = bundle.manifest["text_encoder"]
    return {
        "format": FORMAT, "version": 1,
        "description": ("How the app says a prompt was understood (motionscribe.understanding, "
                        "web/engine/understanding.ts): the nearest of these known captions by cosine of the "
                        "bundle's sentence embeddings gives content and style; below the threshold, or for a "
                        "prompt that does not look English, the prompt is out of domain. Written by "
                        "motionscribe.eval.understanding."),
        "encoder": {"name": te["name"], "file": te["onnx"]["file"], "sha256": te["onnx"]["sha256"]},
        "threshold": None,
        "threshold_rule": (f"highest score letting >= {PASS_SHARE:.0%} of the in-domain prompts of "
                           f"{repo_relative(CALIBRATION)} pass"),
        "weak_below_clips": WEAK_BELOW_CLIPS,
        "contents": [{"id": c, "label": bank["contents"][c]["ing"][0], "phrase": bank["contents"][c]["present"][0],
                      "clips": content_clips[c], "weak": content_clips[c] < WEAK_BELOW_CLIPS} for c in contents],
        "styles": [{"id": s, "label": s.replace("-", " "), "adverb": bank["styles"][s]["adv_post"][0],
                    "clips": style_clips[s]} for s in styles],
        "language": {"non_latin_above": 0x24F, "english": ENGLISH_WORDS, "foreign": FOREIGN_WORDS},
        "exemplars": {"texts": texts, "content": content_of, "style": style_of,
                      "embeddings": encode_matrix(encode(texts))},
    }, bundle, encode


def scores(understanding: Understanding, texts: Sequence[str], embeddings: np.ndarray) -> np.ndarray:
    return np.asarray([understanding.ood_score(t, e) for t, e in zip(texts, embeddings)])


def agreement(understanding: Understanding, prompts: list[dict], embeddings: np.ndarray) -> dict:
    got = [understanding(p["text"], e) for p, e in zip(prompts, embeddings)]
    styled = [(p, g) for p, g in zip(prompts, got) if p.get("style")]
    out = {"prompts": len(prompts),
           "in_domain_pass": float(np.mean([g.in_domain for g in got])),
           "content_top1": float(np.mean([g.content == p["content"] for p, g in zip(prompts, got)])),
           "styled_prompts": len(styled)}
    if styled:
        out["style_top1"] = float(np.mean([g.style == p["style"] for p, g in styled]))
    by_content: dict[str, list] = {}
    for p, g in zip(prompts, got):
        by_content.setdefault(p["content"], []).append((g.content == p["content"], g.in_domain))
    out["by_content"] = {c: {"content_top1": float(np.mean([a for a, _ in v])),
                             "in_domain_pass": float(np.mean([b for _, b in v]))} for c, v in sorted(by_content.items())}
    out["failed"] = [{"text": p["text"], "content": p["content"], "understood": g.content, "score": round(g.score, 4)}
                     for p, g in zip(prompts, got) if not g.in_domain]
    return out


def calibrate(file: dict, encode) -> tuple[dict, dict]:
    cal = json.loads(CALIBRATION.read_text())
    inside_texts = [p["text"] for p in cal["in_domain"]]
    outside_texts = list(cal["out_of_domain"])
    inside_emb, outside_emb = encode(inside_texts), encode(outside_texts)
    probe = Understanding({**file, "threshold": 0.0})
    inside, outside = scores(probe, inside_texts, inside_emb), scores(probe, outside_texts, outside_emb)
    threshold = pick_threshold(inside)
    file["threshold"] = round(threshold, 6)
    understanding = Understanding(file)
    held_out = []
    for pick, measure in ((0, 1), (1, 0)):
        ih, oh = split_halves(len(inside)), split_halves(len(outside))
        t = pick_threshold(inside[ih[pick]])
        held_out.append({"picked_on": f"half {pick}", "threshold": t, "auroc": auroc(inside[ih[measure]], outside[oh[measure]]),
                         "in_domain_pass": float((inside[ih[measure]] >= t).mean()),
                         "out_of_domain_rejected": float((outside[oh[measure]] < t).mean())})
    english = [understanding.english(t) for t in outside_texts]
    report = {
        "calibration": {"file": repo_relative(CALIBRATION), "in_domain": len(inside), "out_of_domain": len(outside),
                        "auroc": auroc(inside, outside), "threshold": threshold,
                        "in_domain_pass": float((inside >= threshold).mean()),
                        "out_of_domain_rejected": float((outside < threshold).mean()),
                        "out_of_domain_not_english": int(len(english) - sum(english)),
                        "in_domain_not_english": int(sum(not understanding.english(t) for t in inside_texts)),
                        "content_top1": agreement(understanding, cal["in_domain"], inside_emb)["content_top1"],
                        "curve": curve(inside, outside),
                        "passed_out_of_domain": [{"text": t, "score": round(float(s), 4),
                                                  "understood": understanding(t, e).content}
                                                 for t, s, e in zip(outside_texts, outside, outside_emb) if s >= threshold]},
        "held_out_halves": held_out,
    }
    return report, {"inside_texts": inside_texts, "outside_texts": outside_texts, "inside": inside_emb, "outside": outside_emb}


def paraphrase_sets(understanding: Understanding, encode) -> dict:
    out = {}
    for name, path in PARAPHRASE_SETS.items():
        prompts = json.loads(path.read_text())["prompts"]
        out[name] = {"file": repo_relative(path), **agreement(understanding, prompts, encode([p["text"] for p in prompts]))}
    return out


def write_bundle_file(bundle_dir: Path, file: dict) -> Path:
    """The understanding file beside the bundle and the manifest's `understanding` entry pointing at it."""
    path = bundle_dir / FILE_NAME
    text = json.dumps(file, ensure_ascii=False, separators=(",", ":")) + "\n"
    path.write_text(text, encoding="utf-8")
    manifest = json.loads((bundle_dir / MANIFEST_NAME).read_text(encoding="utf-8"))
    manifest["understanding"] = {"file": FILE_NAME, "sha256": sha256_file(path), "bytes": path.stat().st_size}
    write_manifest(bundle_dir, manifest)
    return path


def golden(understanding: Understanding, calibration: dict, count: int = 12) -> dict:
    """Prompts with their embeddings and this module's results, for web/engine/understanding.ts's parity test."""
    texts = calibration["inside_texts"][::max(1, len(calibration["inside_texts"]) // count)][:count] + \
        calibration["outside_texts"][::max(1, len(calibration["outside_texts"]) // count)][:count]
    emb = np.concatenate([calibration["inside"], calibration["outside"]])
    lookup = dict(zip(calibration["inside_texts"] + calibration["outside_texts"], emb))
    embeddings = np.stack([lookup[t] for t in texts])
    cases = []
    for i, (t, e) in enumerate(zip(texts, embeddings)):
        u = understanding(t, e)
        menu = understanding.style_ids[i % len(understanding.style_ids)]
        cases.append({"text": t, "content": u.content, "style": u.style, "score": u.score, "english": u.english,
                      "in_domain": u.in_domain, "weak": u.weak, "nearest": u.nearest, "suggestions": u.suggestions,
                      "line": u.line(), "menu_style": menu, "conditioning": understanding.conditioning(t, u, menu)})
    return {"description": "Prompts, their sentence embeddings (the bandai bundle's encoder) and what "
                           "motionscribe.understanding makes of them with public/models/bandai/understanding.json; "
                           "tests/web/understanding.test.ts runs web/engine/understanding.ts on the same embeddings.",
            "file": "public/models/bandai/understanding.json", "embeddings": encode_matrix(embeddings), "cases": cases}


def markdown(document: dict) -> str:
    cal = document["calibration"]
    lines = ["# Understood as: nearest known caption and the out-of-domain threshold", "",
             f"Generated by `cd export && uv run python -m motionscribe.eval.understanding` from "
             f"`export/results/understanding.json` (created {document['created']}, code_version "
             f"{document['code_version']}). {document['definition']}", "",
             "## Calibration", "",
             f"`{cal['file']}`: {cal['in_domain']} in-domain and {cal['out_of_domain']} out-of-domain prompts "
             f"({cal['out_of_domain_not_english']} of the latter fail the English check). Rule: {document['threshold_rule']}.", "",
             "| measured on | threshold | AUROC | in-domain pass | out-of-domain rejected |", "|---|---|---|---|---|",
             f"| whole calibration set (shipped threshold) | {cal['threshold']:.3f} | {cal['auroc']:.3f} | "
             f"{cal['in_domain_pass']:.3f} | {cal['out_of_domain_rejected']:.3f} |"]
    for h in document["held_out_halves"]:
        lines.append(f"| held-out half (threshold picked on {h['picked_on']}) | {h['threshold']:.3f} | {h['auroc']:.3f} | "
                     f"{h['in_domain_pass']:.3f} | {h['out_of_domain_rejected']:.3f} |")
    lines += ["", "Out-of-domain curve (whole calibration set):", "",
              "| threshold | in-domain pass | out-of-domain pass |", "|---|---|---|"]
    lines += [f"| {p['threshold']:.3f} | {p['in_domain_pass']:.3f} | {p['out_of_domain_pass']:.3f} |" for p in cal["curve"]]
    lines += ["", "Out-of-domain calibration prompts that pass the shipped threshold: " +
              ("; ".join(f"\"{p['text']}\" ({p['score']:.2f}, as {p['understood']})" for p in cal["passed_out_of_domain"]) or "none") + ".",
              "", "## Paraphrase sets at the shipped threshold (test sets: never used to pick anything)", "",
              "| set | prompts | in-domain pass | nearest caption's content = label | styled prompts | style = label |",
              "|---|---|---|---|---|---|"]
    for name, s in document["paraphrase_sets"].items():
        style = f"{s['style_top1']:.3f}" if "style_top1" in s else "–"
        lines.append(f"| {name} | {s['prompts']} | {s['in_domain_pass']:.3f} | {s['content_top1']:.3f} | "
                     f"{s['styled_prompts']} | {style} |")
    for name, s in document["paraphrase_sets"].items():
        lines += ["", f"Prompts of the {name} set below the threshold: " +
                  ("; ".join(f"\"{f['text']}\" ({f['score']:.2f})" for f in s["failed"]) or "none") + "."]
    lines += ["", "## Weakly supported contents", "",
              f"Contents with fewer than {document['weak_below_clips']} recorded clips (mirrors and splits counted once); "
              "the app's 'Understood as' line marks them:", "",
              "| content | recorded clips |", "|---|---|"]
    lines += [f"| {c['id']} | {c['clips']} |" for c in document["contents"] if c["weak"]]
    return "\n".join(lines) + "\n"


DEFINITION = ("Score: cosine of the prompt's sentence embedding (the bundle's int8 MiniLM, as the app computes "
              "it) to the nearest known caption of the understanding file; a prompt with a non-Latin letter, or "
              "more foreign than English function words, scores -1 (the encoder is English-only). AUROC: the "
              "chance an in-domain prompt outscores an out-of-domain one.")


def main(argv: list[str] | None = None) -> None:
    p = argparse.ArgumentParser(description=__doc__.split("\n")[0])
    p.add_argument("--bundle", type=Path, default=MODELS_DIR / "bandai")
    p.add_argument("--data", type=Path, default=DEFAULT_DATA_DIR)
    p.add_argument("--out", type=Path, default=RESULTS_DIR / "understanding.json")
    p.add_argument("--table", type=Path, default=DOCS_RESULTS_DIR / "understanding.md")
    p.add_argument("--golden", type=Path, default=GOLDEN)
    p.add_argument("--no-results", action="store_true", help="write the bundle's file only")
    args = p.parse_args(argv)
    file, bundle, encode = build_file(args.bundle, args.data)
    report, calibration = calibrate(file, encode)
    write_bundle_file(args.bundle, file)
    print(f"wrote {args.bundle / FILE_NAME}: {len(file['exemplars']['texts'])} exemplars, threshold {file['threshold']:.3f}, "
          f"calibration AUROC {report['calibration']['auroc']:.3f}")
    if args.no_results:
        return
    understanding = Understanding(file)
    document = {"title": "Understood as", "created": datetime.datetime.now(datetime.timezone.utc).isoformat(timespec="seconds"),
                "code_version": code_version(), "definition": DEFINITION, "threshold_rule": file["threshold_rule"],
                "bundle": repo_relative(args.bundle), "exemplars": len(file["exemplars"]["texts"]),
                "weak_below_clips": WEAK_BELOW_CLIPS, "contents": file["contents"], **report,
                "paraphrase_sets": paraphrase_sets(understanding, encode)}
    write_results(document, args.out)
    args.table.write_text(markdown(document))
    args.golden.write_text(json.dumps(golden(understanding, calibration), indent=1, ensure_ascii=False) + "\n")
    print(f"wrote {args.out}, {args.table}, {args.golden}")


if __name__ == "__main__":
    main()
