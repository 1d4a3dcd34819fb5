"""docs/results/free_text.md from results/free_text.json (motionscribe.eval.free_text)."""
from __future__ import annotations

import json
from pathlib import Path

from ..paths import CONFIG_DIR, MODELS_DIR, REPO_ROOT
from .tables import mean_ci

SETS = ("hand-written (72)", "free-text (216)")


def weak_contents() -> set[str]:
    path = MODELS_DIR / "bandai" / "understanding.json"
    if not path.exists():
        return set()
    return {c["id"] for c in json.loads(path.read_text())["contents"] if c["weak"]}


def paraphrase_table(doc: dict) -> list[str]:
    lines = ["| row | " + " | ".join(f"{s} top-1 | {s} top-3" for s in SETS) + " |",
             "|---|" + "---|---|" * len(SETS)]
    text = doc["paraphrase_sets"]
    lines.append("| prompt text through the evaluator's text side | " +
                 " | ".join(f"{text[s]['paraphrase_text']['top1']:.3f} | {text[s]['paraphrase_text']['top3']:.3f}" for s in SETS) + " |")
    for row in doc["rows"]:
        lines.append(f"| {row['name']} | " + " | ".join(
            f"{mean_ci(row['paraphrase'][s]['top1'])} | {mean_ci(row['paraphrase'][s]['top3'])}" for s in SETS) + " |")
    return lines


def content_table(doc: dict, name: str, weak: set[str]) -> list[str]:
    rows = doc["rows"]
    lines = ["| content | " + " | ".join(r["name"] for r in rows) + " |", "|---|" + "---|" * len(rows)]
    contents = sorted(rows[0]["paraphrase"][name]["by_content"]) if rows else []
    for c in contents:
        mark = " (weak)" if c in weak else ""
        lines.append(f"| {c}{mark} | " + " | ".join(f"{r['paraphrase'][name]['by_content'][c]['top3']:.2f}" for r in rows) + " |")
    return lines


def conditioning_table(doc: dict) -> list[str]:
    """Top-3 as typed against the same prompts replaced by their nearest train caption, beside that caption's
    recorded motion (the retrieval baseline)."""
    rows = [r for r in doc["rows"] if "paraphrase_nearest_caption" in r]
    retrieval = next((r for r in doc["rows"] if "paraphrase_nearest_caption" not in r), None)   # the one non-generator row
    lines = ["| generator | " + " | ".join(f"{s}: as typed | {s}: nearest train caption" for s in SETS) + " |",
             "|---|" + "---|---|" * len(SETS)]
    for row in rows:
        lines.append(f"| {row['name']} | " + " | ".join(
            f"{mean_ci(row['paraphrase'][s]['top3'])} | {mean_ci(row['paraphrase_nearest_caption'][s]['top3'])}" for s in SETS) + " |")
    if retrieval:
        lines.append(f"| that caption's recorded motion ({retrieval['name']}) | " +
                     " | ".join(f"– | {mean_ci(retrieval['paraphrase'][s]['top3'])}" for s in SETS) + " |")
    return lines


def style_table(doc: dict) -> list[str]:
    style = doc["style"]
    real, styled = style["real_test_motions"], style["styled_test_clips"]
    lines = ["| motions | styled test captions: accuracy | balanced | style menu, plain content caption: accuracy | balanced "
             "| free-text prompts naming a style: accuracy | balanced | style menu, same prompts: accuracy | balanced |",
             "|---|---|---|---|---|---|---|---|---|",
             f"| real test motions (all {real['count']}: {real['accuracy']:.3f}, balanced {real['balanced_accuracy']:.3f}) | "
             f"{styled['real']['accuracy']:.3f} | {styled['real']['balanced_accuracy']:.3f} | – | – | – | – | – | – |"]

    def cells(result: dict | None) -> str:
        return f"{result['accuracy']:.3f} | {result['balanced_accuracy']:.3f}" if result else "– | –"

    for row in doc["rows"]:
        lines.append(f"| {row['name']} | {cells(row['style_test_captions'])} | {cells(row.get('style_menu_test_clips'))} | "
                     f"{cells(row['style_free_text_prompts'])} | {cells(row.get('style_menu_free_text_prompts'))} |")
    return lines


def bones_table(doc: dict, weak: set[str]) -> list[str]:
    """Per content: share of broken frames / share of motions with any broken frame (motions counted)."""
    rows = doc["rows"]
    references = {"real test motions": doc["bones"]["real_test_motions"], **doc["bones"]["tokenizer_round_trips"]}
    keys = list(rows[0]["bones"]) if rows else []

    def pooled(parts: list[dict]) -> str:
        parts = [p for p in parts if p and p["motions"]]
        n = sum(p["motions"] for p in parts)
        if not n:
            return "–"
        frames = sum(p["broken_frames"] * p["frames"] for p in parts) / max(1, sum(p["frames"] for p in parts))
        motions = sum(p["broken_motions"] * p["motions"] for p in parts) / n
        return f"{frames:.3f} / {motions:.2f} ({n})"

    names = list(references) + [r["name"] for r in rows]
    lines = ["| content | " + " | ".join(names) + " |", "|---|" + "---|" * len(names)]
    contents = sorted({c for r in rows for k in keys for c in r["bones"][k]["by_content"]})
    for c in [None] + contents:
        label = "all" if c is None else c + (" (weak)" if c in weak else "")
        cells = [pooled([ref if c is None else ref["by_content"].get(c)]) for ref in references.values()]
        cells += [pooled([row["bones"][k] if c is None else row["bones"][k]["by_content"].get(c) for k in keys]) for row in rows]
        lines.append(f"| {label} | " + " | ".join(cells) + " |")
    return lines


def markdown(doc: dict | str | Path) -> str:
    if not isinstance(doc, dict):
        doc = json.loads(Path(doc).read_text())
    weak = weak_contents()
    clf = doc["style"]["classifier"]
    bones = doc["bones"]
    out = ["# Free text: both paraphrase sets, style from the prompt, broken skeletons", "",
           f"Generated by `cd export && uv run python -m motionscribe.eval.free_text` from `export/results/free_text.json` "
           f"(created {doc['created']}, code_version {doc['code_version']}; {doc['threads']} torch threads, "
           f"{doc['wall_seconds'] / 60:.1f} min). Rows and sampling settings: `{doc['config']}`, at automatic duration; "
           f"{doc['repeats']} repeats per prompt set. Contents marked (weak) have fewer than 5 recorded clips "
           "(`public/models/bandai/understanding.json`).", "",
           "## Paraphrase sets", "",
           "24-way content classification of each motion by the evaluator (motionscribe.eval.paraphrase, as in "
           "[generation](generation.md)); mean ± 95% interval half-width over the repeats. Chance: 0.042 top-1, 0.125 top-3. "
           + ", ".join(f"`{v['file']}`: {v['prompts']} prompts" for v in doc["paraphrase_sets"].values()) + ".", ""]
    out += paraphrase_table(doc)
    for name in SETS:
        out += ["", f"Top-3 per content, {name} set:", ""] + content_table(doc, name, weak)
    if any("paraphrase_nearest_caption" in r for r in doc["rows"]):
        out += ["", "## Conditioning means: the prompt as typed, or its nearest train caption", "",
                "The same prompts, each replaced by the train caption nearest to it (MiniLM sentence cosine, the "
                "retrieval baseline's index) before the generator reads it, top-3 as above. The retrieval baseline "
                "returns that caption's recorded motion. Where a generator gains little from a caption it was trained "
                "on while the recorded motion scores far higher, what bounds free text is the generator, not the "
                "text side.", ""] + conditioning_table(doc)
    out += ["", "## Style", "",
            f"Style classifier: logistic regression over `{clf['feature']}` features (L2 {clf['l2']}), trained on the "
            f"{clf['train_clips']} train motions' {len(clf['styles'])} style labels, picked on the validation split "
            "(balanced accuracy: " + ", ".join(f"{t['feature']} L2 {t['l2']}: {t['val_balanced_accuracy']:.3f}" for t in clf["tried_on_val"])
            + "). 'Styled test captions': test clips whose first caption names their style "
            f"({doc['style']['styled_test_clips']['count']} clips, at most {doc['style']['styled_test_clips']['per_style_cap']} per style), "
            "the real motion against the motion each row makes from that caption. 'Style menu, plain content "
            "caption': the same clips prompted \"A person <content phrase>.\" with their style picked in the style menu "
            "(the generator reads the style caption of the understood content, as the app does). 'Free-text prompts': the "
            f"{doc['style']['free_text_styled_prompts']} prompts of the free-text set that name a style, every repeat; "
            "'style menu, same prompts': those prompts with their labelled style picked. "
            f"Chance is {1 / len(clf['styles']):.3f}.", ""]
    out += style_table(doc)
    out += ["", "## Broken skeletons", "",
            f"A frame is broken when a body bone is longer than {bones['stretch']} x the {bones['quantile'] * 100:.1f}th "
            f"percentile of that bone over the real train frames plus {bones['slack']} body heights "
            "(motionscribe.eval.bones). Cells: share of broken frames / share of motions "
            "with any broken frame (motions counted). Generator rows pool every motion of this page (both paraphrase "
            "sets, every repeat, and the styled test captions); the real test motions and their tokenizer round trips "
            "show what the check flags with no generator (contents without a test clip have none).", ""]
    out += bones_table(doc, weak)
    return "\n".join(out) + "\n"


# the rows of the generators the bandai bundle ships: a shipped generator's id is its generation_eval row key
SHIPPED = tuple(g["id"] for g in json.loads((CONFIG_DIR / "bundle_bandai.json").read_text())["generators"])
EXAMPLES = 4


def example_prompts(doc: dict) -> dict:
    """The app's example prompts: the canonical captions of the contents every shipped generator does best on
    the free-text set (highest lowest top-3 over the shipped rows, weak contents left out)."""
    from .paraphrase import canonical_caption

    rows = {r["key"]: r for r in doc["rows"]}
    missing = [k for k in SHIPPED if k not in rows]
    if missing:
        raise SystemExit(f"results lack the shipped rows {missing}: run motionscribe.eval.free_text for them")
    weak = weak_contents()
    by_content = {c: min(rows[k]["paraphrase"][SETS[1]]["by_content"][c]["top3"] for k in SHIPPED)
                  for c in rows[SHIPPED[0]]["paraphrase"][SETS[1]]["by_content"] if c not in weak}
    best = sorted(by_content, key=lambda c: (-by_content[c], c))[:EXAMPLES]
    return {"description": "Example prompts the app offers, picked by motionscribe.eval.free_text_tables from "
                           f"export/results/free_text.json (created {doc['created']}): the canonical captions of the "
                           f"{EXAMPLES} contents with the highest free-text top-3 for every shipped generator "
                           f"({', '.join(SHIPPED)}; weak contents left out).",
            "prompts": [{"text": canonical_caption(c), "content": c, "lowest_top3": by_content[c]} for c in best]}


EXAMPLES_FILE = REPO_ROOT / "web" / "app" / "examplePrompts.json"


def write_outputs(results: Path, table: Path, examples: Path = EXAMPLES_FILE) -> None:
    doc = json.loads(Path(results).read_text())
    table.write_text(markdown(doc))
    examples.write_text(json.dumps(example_prompts(doc), indent=1) + "\n")


def main(argv: list[str] | None = None) -> None:
    import argparse

    from ..paths import DOCS_RESULTS_DIR, RESULTS_DIR

    p = argparse.ArgumentParser(description="docs/results/free_text.md and web/app/examplePrompts.json from a results file")
    p.add_argument("results", type=Path, nargs="?", default=RESULTS_DIR / "free_text.json")
    p.add_argument("--out", type=Path, default=DOCS_RESULTS_DIR / "free_text.md")
    args = p.parse_args(argv)
    write_outputs(args.results, args.out)
    print(f"wrote {args.out} and {EXAMPLES_FILE}")


if __name__ == "__main__":
    main()
