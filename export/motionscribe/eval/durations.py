"""Auto duration as the app runs it: how long the motions a generator times for itself are, beside the real
clips of the same content.

A generator's auto-duration motion under 1 s is a fault where no real clip of its content is that short
(a bow or a greeting takes seconds); contents with real clips under 1 s (a dash, a quick wave) may have
short motions. Each test motion's first caption is generated once, with automatic duration.
"""
from __future__ import annotations

from pathlib import Path
from typing import Sequence

import numpy as np

from .generators import with_duration

SHORT_SECONDS = 1.0


def dataset_shortest(data) -> tuple[dict[str, int], float]:
    """Frames of the shortest real clip of each content over every split, and the data's frame rate."""
    from ..data.dataset import MotionDataset

    lengths, contents, fps = [], [], 0.0
    for split in ("train", "val", "test"):
        ds = MotionDataset(data, split)
        fps = ds.fps
        lengths += [ds.length(i) for i in range(len(ds))]
        contents += [ds.labels(i)[0] for i in range(len(ds))]
    return shortest_by_content(lengths, contents), fps


def shortest_by_content(lengths: Sequence[int], contents: Sequence[str]) -> dict[str, int]:
    """Frames of the shortest real clip of each content."""
    shortest: dict[str, int] = {}
    for n, content in zip(lengths, contents):
        shortest[content] = min(int(n), shortest.get(content, int(n)))
    return shortest


def duration_summary(frames: Sequence[int], contents: Sequence[str], shortest: dict[str, int], fps: float) -> dict:
    """Shares of motions under SHORT_SECONDS: all of them, and those whose content has no real clip that short."""
    seconds = np.asarray(frames, np.float64) / fps
    contents = np.asarray(contents)
    short = seconds < SHORT_SECONDS
    never_short = np.array([shortest[c] / fps >= SHORT_SECONDS for c in contents])
    by_content = {}
    for c in sorted(set(contents.tolist())):
        pick = contents == c
        by_content[c] = {"motions": int(pick.sum()), "under_1s": float(short[pick].mean()),
                         "median_seconds": float(np.median(seconds[pick])), "min_seconds": float(seconds[pick].min()),
                         "shortest_real_seconds": shortest[c] / fps}
    return {
        "motions": int(len(seconds)),
        "under_1s": float(short.mean()),
        "under_1s_count": int(short.sum()),
        "under_1s_where_no_real_clip_is": float(short[never_short].mean()) if never_short.any() else 0.0,
        "under_1s_where_no_real_clip_is_count": int(short[never_short].sum()),
        "motions_where_no_real_clip_is": int(never_short.sum()),
        "median_seconds": float(np.median(seconds)),
        "min_seconds": float(seconds.min()),
        "by_content": by_content,
    }


def auto_duration_row(generate, captions: Sequence[str], contents: Sequence[str],
                      shortest: dict[str, int], fps: float, seed: int = 11) -> dict:
    """One auto-duration generation per caption, summarised by duration_summary."""
    with with_duration(generate, "auto"):
        motions = generate(list(captions), None, np.random.default_rng(seed))
    return {"seed": seed, **duration_summary([len(m) for m in motions], contents, shortest, fps)}


# --- the app's path: prompts through a shipped bundle (motionscribe.api) --------------------------------------

PROMPTS = ["an old man bows deeply to greet a guest", "a person bows politely",
           "a person jogs in place then sprints forward", "an elderly person waves with the right hand",
           "a person walks forward", "someone runs"]
SEEDS = [1, 2, 3, 4, 42]


def bundle_prompts(bundle_dir, prompts: Sequence[str] = PROMPTS, seeds: Sequence[int] = SEEDS) -> dict:
    """Auto-duration seconds of every generator of a bundle for prompts x seeds, as the app makes them; the
    AR generators also without their floor (min_length_quantile 0, the rule before the floor)."""
    from ..api import Bundle

    bundle = Bundle(bundle_dir)
    runs = []
    for gen in bundle.manifest["generators"]:
        variants = [("shipped", {})]
        if gen["kind"] == "autoregressive":
            variants.append(("no floor", {"min_length_quantile": 0.0}))
        for variant, overrides in variants:
            seconds = {p: [len(bundle.generate(p, generator=gen["id"], seed=s, **overrides).frames) /
                           float(bundle.manifest["motion"]["fps"]) for s in seeds] for p in prompts}
            flat = [v for row in seconds.values() for v in row]
            runs.append({"generator": gen["id"], "variant": variant, "seconds": seconds, "min_seconds": min(flat),
                         "under_1s": sum(v < SHORT_SECONDS for v in flat), "motions": len(flat)})
    from ..paths import repo_relative

    return {"bundle": repo_relative(bundle_dir), "seeds": list(seeds), "prompts": list(prompts), "runs": runs}


def prompts_markdown(document: dict) -> str:
    lines = ["| generator | rule | " + " | ".join(document["prompts"]) + " | under 1 s |",
             "|---|---|" + "---|" * (len(document["prompts"]) + 1)]
    for run in document["runs"]:
        cells = [" ".join(f"{v:.1f}" for v in run["seconds"][p]) for p in document["prompts"]]
        lines.append(f"| {run['generator']} | {run['variant']} | " + " | ".join(cells)
                     + f" | {run['under_1s']} of {run['motions']} |")
    return "\n".join(lines)


def main(argv: list[str] | None = None) -> None:
    import argparse
    import json

    from ..paths import DOCS_RESULTS_DIR, MODELS_DIR, RESULTS_DIR, repo_relative
    from .tables import write_markdown

    p = argparse.ArgumentParser(description="Auto-duration seconds of a shipped bundle's generators for prompts "
                                            "x seeds, through the Python API (the app's sampler)")
    p.add_argument("--bundle", default=str(MODELS_DIR / "bandai"))
    p.add_argument("--out", default=str(RESULTS_DIR / "auto_duration_prompts.json"))
    p.add_argument("--table", default=str(DOCS_RESULTS_DIR / "auto_duration_prompts.md"))
    args = p.parse_args(argv)
    document = bundle_prompts(args.bundle)
    Path(args.out).write_text(json.dumps(document, indent=1) + "\n")
    write_markdown(Path(args.table), "\n".join([
        f"<!-- Generated by `uv run python -m motionscribe.eval.durations` from `{repo_relative(args.out)}`; "
        "do not edit by hand. -->", "",
        f"## Auto duration in the app: seconds per seed ({', '.join(map(str, document['seeds']))})", "",
        f"Bundle `{document['bundle']}`, every generator with its shipped defaults (contracts/README.md, 'Auto "
        "duration'); the AR generator also without its floor, as it was before. Each cell: one motion per seed.",
        "", prompts_markdown(document), ""]))


if __name__ == "__main__":
    main()
