"""Markdown tables from reconstruction results files (the 2CM-GPT paper's Tables 1-3), never typed by hand.

    uv run python -m motionscribe.eval.reconstruction_tables results/reconstruction.json \
        --ablation results/codebook_ablation.json --columns results/column_comparison.json \
        --out ../docs/results/reconstruction.md
"""
from __future__ import annotations

import argparse
import json
from pathlib import Path

from ..paths import repo_relative
from ..skeleton import JOINTS
from .tables import write_markdown


def _source_line(document: dict, path: Path) -> str:
    return (f"{document['split']} split, {document['clips']} clips (mirrors included), {document['windows']} "
            f"64-frame windows for FID/Diversity; code `{document['code_version']}`, {document['created']}. "
            f"Source: `{repo_relative(path)}`.")


def _steps(row: dict) -> str:
    return str(row["steps"]) if "steps" in row else "–"


def summary_table(document: dict) -> str:
    """Table 1 (left half): MPJPE, size and codebook use per tokenizer; FID/Diversity with its own encoder."""
    lines = ["| tokenizer | kind | columns | parameters | steps | MPJPE (units) ↓ | MPJPE (px @512) ↓ | "
             "FID (own encoder) ↓ | Diversity (own encoder) → | codebook perplexity | codes used |",
             "|" + "---|" * 11]
    for name, row in document["rows"].items():
        own = document["by_extractor"].get(name, {})
        fid = own.get(name, {}).get("fid")
        div, real_div = own.get(name, {}).get("diversity"), own.get("ground truth", {}).get("diversity")
        lines.append(
            f"| {name} | {row['kind']} | {row['columns']} | {row['parameters'] / 1e6:.2f} M | {_steps(row)} | "
            f"{row['mpjpe']:.4f} | {row['mpjpe_px']:.1f} | {'–' if fid is None else f'{fid:.3f}'} | "
            f"{'–' if div is None else f'{div:.3f} (real {real_div:.3f})'} | {row['codebook_perplexity']:.1f} "
            f"/ {row['codebook_size']} | {row['codebook_used'] * 100:.0f}% |")
    return "\n".join(lines)


def extractor_table(document: dict, metric: str) -> str:
    """Table 1 (right half): every reconstruction (rows) measured with every tokenizer's encoder (columns)."""
    extractors = list(document["by_extractor"])
    rows = ["ground truth", *document["rows"]]
    lines = [f"| reconstruction \\ {metric} with encoder of | " + " | ".join(extractors) + " |",
             "|" + "---|" * (len(extractors) + 1)]
    for row in rows:
        cells = []
        for ex in extractors:
            cell = document["by_extractor"][ex].get(row)
            cells.append("–" if cell is None else f"{cell[metric]:.3f} ± {cell[metric + '_ci']:.3f}")
        lines.append(f"| {row} | " + " | ".join(cells) + " |")
    return "\n".join(lines)


def per_joint_table(document: dict) -> str:
    """Table 2: MPJPE of each COCO-18 joint, in pixels of a 512-px frame."""
    names = list(document["rows"])
    scale = document["pixels_per_unit"]
    lines = ["| joint | " + " | ".join(names) + " |", "|" + "---|" * (len(names) + 1)]
    for joint in JOINTS:
        cells = [f"{document['rows'][n]['per_joint_mpjpe'][joint] * scale:.1f}" for n in names]
        lines.append(f"| {joint} | " + " | ".join(cells) + " |")
    return "\n".join(lines)


def _own_encoder_cells(document: dict, name: str, row: dict) -> str:
    """The cells every short-schedule table shares: reconstruction, FID with its own encoder, codebook use."""
    own = document["by_extractor"].get(name, {}).get(name)
    fid = "–" if own is None else f"{own['fid']:.3f}"
    return (f"{row['mpjpe']:.4f} | {row['mpjpe_px']:.1f} | {fid} | {row['codebook_perplexity']:.1f} | "
            f"{row['codebook_used'] * 100:.0f}% | {_steps(row)} |")


SHORT_HEADER = "MPJPE (units) ↓ | MPJPE (px @512) ↓ | FID (own encoder) ↓ | perplexity | codes used | steps |"


def ablation_table(document: dict) -> str:
    """Table 3: codebook size against reconstruction and codebook use, one schedule for every K."""
    lines = [f"| K | {SHORT_HEADER}", "|" + "---|" * 7]
    for name, row in sorted(document["rows"].items(), key=lambda item: item[1]["codebook_size"]):
        lines.append(f"| {row['codebook_size']} | " + _own_encoder_cells(document, name, row))
    return "\n".join(lines)


def short_schedule_table(document: dict) -> str:
    """A comparison on one short schedule (e.g. column counts): size, reconstruction, codebook use."""
    lines = [f"| tokenizer | columns | parameters | {SHORT_HEADER}", "|" + "---|" * 9]
    for name, row in document["rows"].items():
        lines.append(f"| {name} | {row['columns']} | {row['parameters'] / 1e6:.2f} M | "
                     + _own_encoder_cells(document, name, row))
    return "\n".join(lines)


def reconstruction_markdown(main: Path, ablation: Path | None = None, columns: Path | None = None) -> str:
    document = json.loads(main.read_text())
    sources = [main] + [p for p in (ablation, columns) if p]
    parts = [
        "<!-- Generated by `uv run python -m motionscribe.eval.reconstruction_tables` from "
        + ", ".join(f"`{repo_relative(p)}`" for p in sources) + "; do not edit by hand. -->",
        "",
        f"## {document['title']}",
        "",
        _source_line(document, main),
        "MPJPE: mean joint distance in motion units (the subject's body height) and in pixels of a 512-pixel "
        "frame where the body height spans 80% of it. FID/Diversity use a tokenizer's encoder (pre-quantisation "
        "latents, mean-pooled) as the feature extractor; 20 bootstrap repeats, ± 95% interval.",
        "",
        summary_table(document),
        "",
        "### FID with every encoder (the paper's Table 1)",
        "",
        extractor_table(document, "fid"),
        "",
        "### Diversity with every encoder",
        "",
        extractor_table(document, "diversity"),
        "",
        "### Per-joint MPJPE, pixels at 512 px (the paper's Table 2)",
        "",
        per_joint_table(document),
        "",
    ]
    if ablation:
        abl = json.loads(ablation.read_text())
        parts += [f"### {abl['title']} (the paper's Table 3)", "", _source_line(abl, ablation), "",
                  ablation_table(abl), ""]
    if columns:
        cols = json.loads(columns.read_text())
        parts += [f"### {cols['title']}", "", _source_line(cols, columns), "", short_schedule_table(cols), ""]
    return "\n".join(parts)


def main(argv: list[str] | None = None) -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("results", type=Path)
    parser.add_argument("--ablation", type=Path, default=None)
    parser.add_argument("--columns", type=Path, default=None, help="column-count comparison results")
    parser.add_argument("--out", type=Path, required=True)
    args = parser.parse_args(argv)
    write_markdown(args.out, reconstruction_markdown(args.results, args.ablation, args.columns))


if __name__ == "__main__":
    main()
