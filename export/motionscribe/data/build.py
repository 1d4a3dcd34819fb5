"""Build the 2D COCO-18 dataset from the Bandai-Namco archive or folder, or from your own BVH clips.

    cd export && uv run python -m motionscribe.data.build \\
        --source ../../shared/data/bandai-namco-motion.tar.xz --out ../data/bandai
    uv run python -m motionscribe.data.build --source my_clips/ --captions my_clips/captions.csv --out ../data/mine

Exit status: 0 every BVH converted; 1 some rejected (the rest built); 2 nothing converted, or bad arguments
(no such source, no BVH in it, a bad captions, phrase bank or rig map file).
"""
from __future__ import annotations

import argparse
import json
import sys
import time
from collections import defaultdict
from functools import partial
from multiprocessing import Pool
from pathlib import Path

from tqdm import tqdm

from ..paths import CONFIG_DIR, REPO_ROOT
from ..skeleton import JOINTS
from .captions import CaptionError, clip_captions, merge_bank
from .captions_file import CaptionsFileError, LabelLookup, read_captions_file
from .card import card_matches, write_card
from .checks import mirrors
from .mirror import mirror_motion
from .pipeline import convert_bvh_text
from .rigmap import builtin_rig_maps, load_rig_map
from .source import SourceError, count_bvh, dataset_of, iter_source, parse_name
from .splits import assign_splits, pair_splits
from .store import paired_entries, write_dataset

DEFAULT_CONFIG = CONFIG_DIR / "data_bandai.json"
EXIT_ALL_CONVERTED, EXIT_SOME_REJECTED, EXIT_NOTHING_CONVERTED = 0, 1, 2
NO_LABEL = ("no captions: the file name is not dataset-N_{content}_{style}_{take}.bvh (the Bandai naming) "
            "and no captions file row names it (--captions FILE)")
UNLABELLED = "unlabelled"  # content of clips given captions but no content label
NO_STYLE = "none"  # style of clips without one (their captions are style-free)
SHOWN_IDS = 3  # clip ids printed per rejection reason


class BuildError(ValueError):
    """Bad arguments or a source with nothing to build: the build stops before converting."""


def source_name(source: str | Path) -> str:
    """A source's name without archive or .bvh suffixes, for the dataset column of your own clips."""
    name = Path(source).name
    for suffix in (".xz", ".gz", ".bz2", ".tar", ".zip", ".bvh"):
        name = name[: -len(suffix)] if name.lower().endswith(suffix.lower()) and len(name) > len(suffix) else name
    return name or "clips"


def clip_label(path: str, lookup: LabelLookup | None, dataset: str) -> dict | None:
    """Content, style and given captions for one BVH: its captions file row, else its Bandai file name."""
    named = parse_name(Path(path).stem)
    row = lookup.find(path) if lookup else None
    if row is not None:
        return {"dataset": named["dataset"] if named else dataset, "content": row.content or UNLABELLED,
                "style": row.style, "take": named["take"] if named else None, "captions": list(row.captions),
                "from": "captions file"}
    if named is not None:
        return {**named, "from": "file name"}
    return None


def _work(item: tuple[str, str, dict | None], cfg: dict, rig_map_paths: list[str]) -> dict:
    """Worker: one BVH text to 2D arrays, or a rejection reason. Never raises."""
    path, text, label = item
    stem = Path(path).stem
    result = {"id": stem, "path": path, "label": label}
    if label is None:
        return {**result, "reason": NO_LABEL}
    cam = cfg["camera"]
    stage = cam["stage_front"] if (cam["front"] == "stage" or label["content"] in cam["stage_front_contents"]) else None
    maps = [load_rig_map(p) for p in rig_map_paths] or builtin_rig_maps()
    try:
        per_yaw, c3, problems = convert_bvh_text(text, cfg["camera_yaws_deg"], cfg["fps"], cfg["checks"], maps, stage)
    except Exception as exc:  # a broken file is a rejection with its reason, not a failed build
        return {**result, "reason": f"{type(exc).__name__}: {exc}"}
    if problems:
        return {**result, "reason": "; ".join(problems)}
    return {
        **result,
        "reason": None,
        "src_frames": int(c3.joints.shape[0]),
        "src_fps": float(c3.fps),
        "rig": c3.rig,
        "camera": "stage front" if stage is not None else "subject front",
        "motion": {y: m.motion for y, m in per_yaw.items()},
        "visible": {y: m.visible for y, m in per_yaw.items()},
    }


def _labels(items_cfg: dict[str, list[str]], jsons: dict[str, str], r: dict) -> str | None:
    """Cross-check the file name's labels with the clip's JSON and cfg label lists; reason or None."""
    if r["label"].get("from") != "file name":
        return None
    ds = r["label"]["dataset"]
    js = jsons.get(r["id"])
    if js is None:
        return None  # the JSON is optional: the file name carries the labels
    try:
        lab = json.loads(js)
        contents, styles = items_cfg.get(f"{ds}:content"), items_cfg.get(f"{ds}:style")
        if contents is None or styles is None:
            return None
        c, s = contents[lab["content"]], styles[lab["style"]]
    except (ValueError, KeyError, IndexError, TypeError) as exc:
        return f"label JSON unreadable: {exc}"
    want_c, want_s = f"{ds}_{r['label']['content']}", f"{ds}_{r['label']['style']}"
    if (c, s) != (want_c, want_s):
        return f"label JSON says {c}/{s}, file name says {want_c}/{want_s}"
    return None


def _captions(r: dict, n: int, seed: int, bank: dict | None) -> list[str]:
    """Given captions (deduplicated, in order), else made from the phrase banks; CaptionError if neither."""
    given = r["label"].get("captions")
    if given:
        return list(dict.fromkeys(given))
    return clip_captions(r["id"], r["label"]["content"], r["label"]["style"], n, seed, bank)


def rejection_summary(rejected: list[dict], shown: int = SHOWN_IDS) -> list[tuple[str, int, list[str]]]:
    """(reason, clip count, first clip ids) per distinct reason, most clips first."""
    by_reason: dict[str, list[str]] = defaultdict(list)
    for r in rejected:
        by_reason[r["reason"]].append(r["id"])
    return sorted(((reason, len(ids), ids[:shown]) for reason, ids in by_reason.items()), key=lambda x: (-x[1], x[0]))


def build(source: str, out: str, cfg: dict, workers: int = 2, limit: int | None = None,
          rig_maps: list[str] | None = None, progress: bool = True, captions: str | None = None,
          phrase_bank: str | None = None, info: dict | None = None) -> dict:
    """Convert every BVH in ``source`` and write the dataset and its card to ``out``.

    ``captions``: a captions file (captions_file.py) for clips not named the Bandai way; ``phrase_bank``:
    contents and styles added to configs/data_captions.json; ``info``: name, licence, citation, source_url
    of your own clips (the config's describe the Bandai release). Raises BuildError before converting
    anything when an argument is bad or the source holds no BVH."""
    t0 = time.time()
    for p in rig_maps or []:
        try:
            load_rig_map(p)
        except ValueError as exc:
            raise BuildError(str(exc)) from None
    try:
        lookup = LabelLookup(read_captions_file(captions)) if captions else None
        bank = merge_bank(phrase_bank) if phrase_bank else None
    except (CaptionsFileError, CaptionError) as exc:
        raise BuildError(str(exc)) from None
    if not Path(source).exists():
        raise BuildError(f"source {source} does not exist")
    jsons: dict[str, str] = {}
    cfg_labels: dict[str, list[str]] = {}
    own = source_name(source)

    def bvh_items():
        n = 0
        for it in iter_source(source):
            if it.kind == "json":
                jsons[it.stem] = it.text
            elif it.kind in ("content_label", "style_label"):
                ds = dataset_of(it.path) or "dataset-?"
                cfg_labels[f"{ds}:{it.kind.split('_')[0]}"] = [l.strip() for l in it.text.splitlines() if l.strip()]
            elif it.kind == "bvh":
                if limit is not None and n >= limit:
                    continue
                n += 1
                yield it.path, it.text, clip_label(it.path, lookup, own)

    work = partial(_work, cfg=cfg, rig_map_paths=list(rig_maps or []))
    results = []
    try:
        total = count_bvh(source)
    except (OSError, ValueError):
        total = None
    if total is not None and limit is not None:
        total = min(total, limit)
    bar = tqdm(total=total, unit="clip", desc="converting", disable=not progress, file=sys.stderr)
    try:
        if workers > 1:
            with Pool(workers) as pool:
                for r in pool.imap_unordered(work, bvh_items(), chunksize=4):
                    results.append(r)
                    bar.update(1)
        else:
            for r in map(work, bvh_items()):
                results.append(r)
                bar.update(1)
    except SourceError as exc:
        raise BuildError(str(exc)) from None
    bar.close()
    if not results:
        raise BuildError(f"no .bvh files in {source}")
    results.sort(key=lambda r: r["path"])

    rejected, ok, seen = [], [], {}
    caps_of: dict[str, list[str]] = {}
    n_cap = cfg["captions_per_clip"]
    for r in results:
        reason = r["reason"] or _labels(cfg_labels, jsons, r)
        if reason is None and r["id"] in seen:
            reason = f"duplicate clip id: {seen[r['id']]} has the same file name"
        if reason is None:
            try:
                caps_of[r["id"]] = _captions(r, n_cap, cfg["seed"], bank)
            except CaptionError as exc:
                reason = str(exc)
        if reason:
            rejected.append({"id": r["id"], "path": r["path"], "reason": reason})
        else:
            seen[r["id"]] = r["path"]
            ok.append(r)
    bandai = all(dataset_of(r["path"]) for r in results)
    about = _about(cfg, info, bandai, own)

    clip_rows = [{"id": r["id"], "content": r["label"]["content"], "style": r["label"]["style"] or NO_STYLE} for r in ok]
    split_of = assign_splits(clip_rows, cfg["split_fractions"], cfg["seed"])
    entries, motions, visibles = [], {}, {}
    for r in ok:
        lab = r["label"]
        caps = caps_of[r["id"]]
        for yaw, motion in r["motion"].items():
            block = r["id"] if yaw == 0 else f"{r['id']}@yaw{yaw:g}"
            motions[block], visibles[block] = motion, r["visible"][yaw]
            if cfg.get("mirror", True):
                problems = mirrors(motion, mirror_motion(motion))
                if problems:
                    raise RuntimeError(f"{block}: mirror check failed: {problems}")
            entries += paired_entries(
                block, block, lab["content"], caps, cfg.get("mirror", True), source_id=r["id"], yaw=yaw,
                dataset=lab["dataset"], style=lab["style"] or NO_STYLE, rig=r["rig"], camera=r["camera"],
                src_frames=r["src_frames"], src_fps=r["src_fps"])
    pair_splits(entries, split_of)
    meta = {
        "name": about["name"],
        "fps": cfg["fps"],
        "joints": list(JOINTS),
        "normalisation": {
            "origin": "mid-hip of the clip's first frame",
            "unit": "body height: leg (hip-knee-ankle) + mid-hip-to-neck + neck-to-head joint, medians over the clip",
            "x": "image right", "y": "image down",
            "camera": "orthographic, horizontal, facing the subject's front in the first frame (right side on image left)",
        },
        "licence": about["licence"],
        "citation": about["citation"],
        "source_url": about["source_url"],
        "seed": cfg["seed"],
        "split_fractions": cfg["split_fractions"],
        "rejected": rejected,
        "build": {"source": Path(source).name, "clips_seen": len(results), "seconds": None},
    }
    index = write_dataset(out, entries, motions, visibles, meta)
    index["build"]["seconds"] = round(time.time() - t0, 1)
    (Path(out) / "clips.json").write_text(json.dumps(index, indent=1, ensure_ascii=False) + "\n")
    write_card(index, Path(out) / "CARD.md")
    index["bandai_release"] = bandai  # not written to clips.json: decides whether docs/ gets the card
    if unused := (lookup.unused() if lookup else []):
        index["unused_captions_rows"] = unused
    return index


def _about(cfg: dict, info: dict | None, bandai: bool, own: str) -> dict:
    """Name, licence, citation and source address for the card: the config's for the Bandai release,
    otherwise what the user passed (the config's are Bandai's and would misdescribe other clips)."""
    info = {k: v for k, v in (info or {}).items() if v}
    if bandai:
        return {k: info.get(k, cfg[k]) for k in ("name", "licence", "citation", "source_url")}
    return {
        "name": info.get("name", f"{own}, COCO-18 2D"),
        "licence": info.get("licence", "not stated (pass --licence to record the clips' licence)"),
        "citation": info.get("citation", "none given (--citation)"),
        "source_url": info.get("source_url", "not given (--source-url)"),
    }


def copy_card(index: dict, out: str | Path, cfg: dict, limit: int | None) -> Path | None:
    """Copy CARD.md to the committed docs copy (cfg ``card_copy``) for a full build of the Bandai release,
    and only when it describes different data: a rebuild that changed nothing but the build time leaves
    the committed file alone. Returns the path written, or None."""
    if limit is not None or not cfg.get("card_copy") or not index.get("bandai_release"):
        return None
    dest = REPO_ROOT / cfg["card_copy"]
    card = (Path(out) / "CARD.md").read_text()
    if dest.exists() and card_matches(dest.read_text(), card):
        return None
    dest.parent.mkdir(parents=True, exist_ok=True)
    dest.write_text(card)
    return dest


def report(index: dict, out: str, seconds: float) -> str:
    n_src = len({c["source_id"] for c in index["clips"]})
    fps = index["fps"]
    lines = [f"{n_src} clips converted, {len(index['rejected'])} rejected, {len(index['clips'])} items "
             f"(with mirrors), {index['n_frames']} frames at {fps:g} fps -> {out} in {seconds:.1f} s"]
    groups = rejection_summary(index["rejected"])
    if groups:
        lines.append("rejected, by reason (every clip and reason: 'rejected' in clips.json and CARD.md):")
    for reason, count, ids in groups:
        more = f" and {count - len(ids)} more" if count > len(ids) else ""
        first, *rest = reason.splitlines() or [""]
        lines.append(f"  {count} clip(s), e.g. {', '.join(ids)}{more}: {first}")
        lines += [f"    {r.strip()}" for r in rest]
    if index.get("unused_captions_rows"):
        rows = index["unused_captions_rows"]
        lines.append(f"{len(rows)} captions file row(s) name no BVH in the source: {', '.join(rows[:5])}"
                     + (" ..." if len(rows) > 5 else ""))
    return "\n".join(lines)


def main(argv=None) -> None:
    """Runs the build; exits 0 (all converted), 1 (some rejected) or 2 (nothing converted, bad arguments)."""
    ap = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    ap.add_argument("--source", required=True,
                    help="bandai-namco-motion.tar.xz or a clone of its repo; or your own clips: a folder of BVH "
                         "files (any names, any case of .bvh), a .zip of them, or one .bvh file")
    ap.add_argument("--out", required=True, help="output folder (motion.npy, visible.npy, clips.json, CARD.md)")
    ap.add_argument("--captions", default=None,
                    help="CSV or JSON with file, captions, content, style per clip (see docs/dataset.md)")
    ap.add_argument("--phrase-bank", default=None,
                    help="JSON of contents and styles added to configs/data_captions.json, to make captions from labels")
    ap.add_argument("--config", default=str(DEFAULT_CONFIG))
    ap.add_argument("--workers", type=int, default=2)
    ap.add_argument("--limit", type=int, default=None, help="convert only the first N clips (quick look)")
    ap.add_argument("--rig-map", action="append", default=[],
                    help="your own rig map JSON, or a built-in name (cmu, mixamo, bandai); repeatable")
    ap.add_argument("--seed", type=int, default=None, help="override the config's seed")
    ap.add_argument("--name", default=None, help="your dataset's name, for the card")
    ap.add_argument("--licence", default=None, help="your clips' licence, for the card")
    ap.add_argument("--citation", default=None, help="how to cite your clips, for the card")
    ap.add_argument("--source-url", default=None, help="where your clips come from, for the card")
    args = ap.parse_args(argv)
    cfg = json.loads(Path(args.config).read_text())
    if args.seed is not None:
        cfg["seed"] = args.seed
    t0 = time.time()
    info = {"name": args.name, "licence": args.licence, "citation": args.citation, "source_url": args.source_url}
    try:
        index = build(args.source, args.out, cfg, args.workers, args.limit, args.rig_map,
                      captions=args.captions, phrase_bank=args.phrase_bank, info=info)
    except BuildError as exc:
        print(f"build: {exc}", file=sys.stderr)
        raise SystemExit(EXIT_NOTHING_CONVERTED) from None
    written = copy_card(index, args.out, cfg, args.limit)
    print(report(index, args.out, time.time() - t0))
    print(f"card: {Path(args.out) / 'CARD.md'}" + (f" (copied to {written})" if written else ""))
    if not index["clips"]:
        raise SystemExit(EXIT_NOTHING_CONVERTED)
    raise SystemExit(EXIT_SOME_REJECTED if index["rejected"] else EXIT_ALL_CONVERTED)


if __name__ == "__main__":
    main()
