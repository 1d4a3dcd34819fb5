"""Sampling settings chosen on the validation split, never on test:

    cd export && uv run python -m motionscribe.eval.sweep --rows ar_conv2d      # -> results/sampling_sweep.json
    uv run python -m motionscribe.eval.sweep --table-only                       # docs/results/sampling_sweep.md
    uv run python -m motionscribe.eval.sweep --apply-only    # picks -> generation_eval.json, bundle_bandai.json

For each row named in configs/sampling_sweep.json, every setting of its grid (over the row's sampling in
configs/generation_eval.json) generates the val motions and gets the protocol's metrics at the sweep's
sizes. The pick is the best top-3 R-precision among the settings whose Diversity is within
`diversity_tolerance` of the real val motions' (a sampler that collapses onto a few typical motions can
raise R-precision while losing the variety the data has). Rows run apart (--rows) merge into one file.
A sweep row may stand for another checkpoint of a configured row ("row": the generation_eval.json row,
"overrides": keys of it to replace), which makes the same command an ablation on the validation split.
`--apply` (after a run) or `--apply-only` writes the picks into the test table's config and the shipped
bundle's defaults, for each swept row and the rows that `follow` it.
"""
from __future__ import annotations

import argparse
import itertools
import json
import time
from dataclasses import asdict, replace
from pathlib import Path

import torch

from ..paths import CONFIG_DIR, DOCS_RESULTS_DIR, RESULTS_DIR, repo_relative
from ..train.runtime import load_config
from .data import DEFAULT_DATA_DIR, load_split
from .generation import DEFAULT_CONFIG, protocol_config, text_features
from .generation_rows import build_row, row_specs
from .protocol import EvalSet, FeatureCache, evaluate_row, write_results

DEFAULT_SWEEP = CONFIG_DIR / "sampling_sweep.json"
DEFAULT_OUT = RESULTS_DIR / "sampling_sweep.json"
DEFAULT_TABLE = DOCS_RESULTS_DIR / "sampling_sweep.md"
DEFAULT_BUNDLE_CONFIG = CONFIG_DIR / "bundle_bandai.json"
KEPT_METRICS = ("r_precision_top1", "r_precision_top3", "fid", "mm_dist", "diversity", "multimodality")


def grid_settings(grid: dict[str, list]) -> list[dict]:
    keys = list(grid)
    return [dict(zip(keys, values)) for values in itertools.product(*(grid[k] for k in keys))]


def pick(settings: list[dict], real_diversity: float, tolerance: float) -> dict | None:
    """The best top-3 among settings with Diversity within tolerance of real (ties: the earlier setting)."""
    allowed = [s for s in settings if abs(s["metrics"]["diversity"] / real_diversity - 1) <= tolerance]
    return max(allowed, key=lambda s: s["metrics"]["r_precision_top3"], default=None)


def sweep_row(key: str, spec: dict, grid: dict, *, evalset: EvalSet, cache: FeatureCache, evaluator, protocol,
              text, data: Path, batch_size: int, log=print) -> list[dict]:
    out = []
    for setting in grid_settings(grid):
        row = build_row(key, {**spec, "sampling": {**spec.get("sampling", {}), **setting}}, text=text, data=data,
                        batch_size=batch_size)
        t0 = time.perf_counter()
        metrics = evaluate_row(evalset, evaluator, protocol, generate=row.generate, cache=cache)
        kept = {k: metrics[k]["mean"] for k in KEPT_METRICS if k in metrics}
        out.append({"setting": setting, "sampling": row.info["sampling"], "metrics": kept,
                    "seconds": time.perf_counter() - t0})
        log(f"[sweep] {key} {setting}: top3 {kept['r_precision_top3']:.3f} FID {kept['fid']:.3f} "
            f"diversity {kept['diversity']:.3f} ({out[-1]['seconds']:.0f} s)")
    return out


def run(sweep: dict, config: dict, *, data: Path, evaluator, out: Path, rows: list[str] | None = None,
        text_encoder=None, log=print) -> dict:
    protocol = replace(protocol_config(config), **sweep.get("protocol", {}))
    clips = load_split(sweep.get("split", "val"), data)
    evalset = EvalSet.from_clips(clips)
    cache = FeatureCache(evalset, evaluator)
    real = evaluate_row(evalset, evaluator, protocol, cache=cache)
    real_diversity = real["diversity"]["mean"]
    text = text_features(data, text_encoder)
    document = json.loads(out.read_text()) if out.exists() else {"rows": {}}
    header = {"evaluator": {"version": evaluator.version, "sha256": evaluator.sha256}, "protocol": asdict(protocol),
              "split": sweep.get("split", "val"), "count": len(clips)}
    if document["rows"] and any(document.get(k) != v for k, v in header.items()):
        document = {"rows": {}}            # another evaluator, protocol or split: earlier rows do not compare
    document.update(header, title=sweep.get("title", "Sampling settings chosen on the validation split"), rule=f"best val top-3 among settings with Diversity within "
                                 f"{sweep['diversity_tolerance']:.0%} of real", real={k: real[k]["mean"] for k in
                                                                                    KEPT_METRICS if k in real})
    for key, entry in sweep["rows"].items():
        if rows and key not in rows:
            continue
        spec = {**row_specs(config)[entry.get("row", key)], **entry.get("overrides", {})}
        results = sweep_row(key, spec, entry["grid"], evalset=evalset, cache=cache,
                            evaluator=evaluator, protocol=protocol, text=text, data=data,
                            batch_size=int(config.get("batch_size", 64)), log=log)
        best = pick(results, real_diversity, sweep["diversity_tolerance"])
        document["rows"][key] = {"settings": results, "picked": None if best is None else best["setting"],
                                 "threads": torch.get_num_threads()}
        log(f"[sweep] {key}: picked {document['rows'][key]['picked']}")
    write_results(document, out)
    return document


def apply_picks(document: dict, sweep: dict, eval_config: Path, bundle_config: Path) -> list[str]:
    """Writes each picked setting into the generation_eval.json row's sampling and the bundle generator's
    defaults of the same id (and of the rows in sweep["follow"] that take another row's pick). Sweep rows
    standing for another checkpoint ("row") are ablations and change nothing. Returns what changed."""
    if sweep.get("applies_picks", True) is False:
        raise SystemExit("this sweep config is an ablation (applies_picks: false): its picks set no defaults")
    targets = {key: key for key, entry in sweep["rows"].items() if "row" not in entry}
    targets.update({follower: leader for follower, leader in sweep.get("follow", {}).items()})
    evaluation, bundle = json.loads(eval_config.read_text()), json.loads(bundle_config.read_text())
    generators = {g["id"]: g for g in bundle["generators"]}
    changed = []
    for key, leader in targets.items():
        picked = document["rows"].get(leader, {}).get("picked")
        if not picked:
            raise SystemExit(f"{leader}: the sweep results have no pick (run it, or no setting kept Diversity)")
        places = [evaluation["rows"][key].setdefault("sampling", {})]
        if key in generators:
            places.append(generators[key]["defaults"])
        for place in places:
            for name, value in picked.items():
                if place.get(name) != value:
                    changed.append(f"{key}.{name}: {place.get(name)} -> {value}")
                place[name] = value
    if changed:                     # rewritten only then, so hand-kept formatting survives a no-op
        eval_config.write_text(json.dumps(evaluation, indent=1) + "\n")
        bundle_config.write_text(json.dumps(bundle, indent=1) + "\n")
    return changed


def markdown(document: dict, source: str = "export/results/sampling_sweep.json") -> str:
    real = document["real"]
    lines = [f"# {document.get('title', 'Sampling settings chosen on the validation split')}", "",
             f"Generated by `motionscribe.eval.sweep` from `{source}`. Split "
             f"`{document['split']}` ({document['count']} motions), evaluator {document['evaluator']['version']}, "
             f"{document['protocol']['repeats']} repeats. Rule: {document['rule']}. Real val motions: top-3 "
             f"{real['r_precision_top3']:.3f}, Diversity {real['diversity']:.3f}.", ""]
    for key, row in document["rows"].items():
        lines += [f"## {key}", "", f"Picked: `{json.dumps(row['picked'])}`", "",
                  "| setting | top-1 | top-3 | FID | MM-Dist | Diversity | MModality | picked |",
                  "| --- | --- | --- | --- | --- | --- | --- | --- |"]
        for s in row["settings"]:
            m = s["metrics"]
            mark = "**yes**" if s["setting"] == row["picked"] else ""
            lines.append(f"| {', '.join(f'{k} {v}' for k, v in s['setting'].items())} | {m['r_precision_top1']:.3f} | "
                         f"{m['r_precision_top3']:.3f} | {m['fid']:.3f} | {m['mm_dist']:.3f} | {m['diversity']:.3f} | "
                         f"{m.get('multimodality', float('nan')):.3f} | {mark} |")
        lines.append("")
    return "\n".join(lines)


def main(argv: list[str] | None = None) -> None:
    p = argparse.ArgumentParser(description=__doc__.split("\n")[0])
    p.add_argument("--sweep", type=Path, default=DEFAULT_SWEEP)
    p.add_argument("--config", type=Path, default=DEFAULT_CONFIG)
    p.add_argument("--data", type=Path, default=DEFAULT_DATA_DIR)
    p.add_argument("--out", type=Path, default=DEFAULT_OUT)
    p.add_argument("--table", type=Path, default=DEFAULT_TABLE)
    p.add_argument("--rows", nargs="*", default=None)
    p.add_argument("--threads", type=int, default=1)
    p.add_argument("--table-only", action="store_true", help="only rewrite the table from --out")
    p.add_argument("--apply", action="store_true", help="then write the picks into --config and --bundle-config")
    p.add_argument("--apply-only", action="store_true", help="only write the picks of --out (and the table)")
    p.add_argument("--bundle-config", type=Path, default=DEFAULT_BUNDLE_CONFIG)
    args = p.parse_args(argv)
    if not (args.table_only or args.apply_only):
        from .evaluator import DEFAULT_WEIGHTS, Evaluator

        torch.set_num_threads(args.threads)
        run(json.loads(args.sweep.read_text()), load_config(args.config, []), data=args.data,
            evaluator=Evaluator(DEFAULT_WEIGHTS), out=args.out, rows=args.rows)
    document = json.loads(args.out.read_text())
    args.table.write_text(markdown(document, repo_relative(args.out.resolve())) + "\n")
    print(f"wrote {repo_relative(args.out)} and {args.table}")
    if args.apply or args.apply_only:
        changed = apply_picks(document, json.loads(args.sweep.read_text()), args.config, args.bundle_config)
        print(f"picks applied to {repo_relative(args.config)} and {repo_relative(args.bundle_config)}: "
              + ("; ".join(changed) if changed else "unchanged"))


if __name__ == "__main__":
    main()
