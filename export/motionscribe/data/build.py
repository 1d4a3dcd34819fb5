"""Build the 2D COCO-18 dataset from the Bandai-Namco archive or folder.

    cd export && uv run python -m motionscribe.data.build \\
        --source ../../shared/data/bandai-namco-motion.tar.xz --out ../data/bandai
"""
from __future__ import annotations

import argparse
import json
import shutil
import sys
import time
from functools import partial
from multiprocessing import Pool
from pathlib import Path

from tqdm import tqdm

from ..paths import CONFIG_DIR, REPO_ROOT
from ..skeleton import JOINTS
from .captions import clip_captions
from .card import write_card
from .checks import mirrors
from .mirror import mirror_motion
from .pipeline import convert_bvh_text
from .rigmap import builtin_rig_maps, load_rig_map
from .source import dataset_of, iter_source, parse_name
from .splits import assign_splits, pair_splits
from .store import paired_entries, write_dataset

DEFAULT_CONFIG = CONFIG_DIR / "data_bandai.json"


def _work(item: tuple[str, str], cfg: dict, rig_map_paths: list[str]) -> dict:
    """Worker: one BVH text to 2D arrays, or a rejection reason. Never raises."""
    path, text = item
    stem = Path(path).stem
    label = parse_name(stem)
    result = {"id": stem, "path": path, "label": label}
    if label is None:
        return {**result, "reason": "file name is not dataset-N_{content}_{style}_{take}.bvh"}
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


def build(source: str, out: str, cfg: dict, workers: int = 2, limit: int | None = None,
          rig_maps: list[str] | None = None, progress: bool = True) -> dict:
    t0 = time.time()
    jsons: dict[str, str] = {}
    cfg_labels: dict[str, list[str]] = {}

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
                yield it.path, it.text

    work = partial(_work, cfg=cfg, rig_map_paths=list(rig_maps or []))
    results = []
    total = cfg.get("expected_clips") if limit is None else limit
    bar = tqdm(total=total, unit="clip", desc="converting", disable=not progress, file=sys.stderr)
    if workers > 1:
        with Pool(workers) as pool:
            for r in pool.imap_unordered(work, bvh_items(), chunksize=4):
                results.append(r)
                bar.update(1)
    else:
        for r in map(work, bvh_items()):
            results.append(r)
            bar.update(1)
    bar.close()
    results.sort(key=lambda r: r["path"])

    rejected, ok, seen = [], [], set()
    for r in results:
        reason = r["reason"] or _labels(cfg_labels, jsons, r)
        if reason is None and r["id"] in seen:
            reason = "duplicate clip id"
        if reason:
            rejected.append({"id": r["id"], "path": r["path"], "reason": reason})
        else:
            seen.add(r["id"])
            ok.append(r)

    clip_rows = [{"id": r["id"], "content": r["label"]["content"], "style": r["label"]["style"]} for r in ok]
    split_of = assign_splits(clip_rows, cfg["split_fractions"], cfg["seed"])
    entries, motions, visibles = [], {}, {}
    n_cap = cfg["captions_per_clip"]
    for r in ok:
        lab = r["label"]
        caps = clip_captions(r["id"], lab["content"], lab["style"], n_cap, cfg["seed"])
        for yaw, motion in r["motion"].items():
            block = r["id"] if yaw == 0 else f"{r['id']}@yaw{yaw:g}"
            motions[block], visibles[block] = motion, r["visible"][yaw]
            if cfg.get("mirror", True):
                problems = mirrors(motion, mirror_motion(motion))
                if problems:
                    raise RuntimeError(f"{block}: mirror check failed: {problems}")
            entries += paired_entries(
                block, block, lab["content"], caps, cfg.get("mirror", True), source_id=r["id"], yaw=yaw,
                dataset=lab["dataset"], style=lab["style"], rig=r["rig"], camera=r["camera"],
                src_frames=r["src_frames"], src_fps=r["src_fps"])
    pair_splits(entries, split_of)
    meta = {
        "name": cfg["name"],
        "fps": cfg["fps"],
        "joints": list(JOINTS),
        "normalisation": {
            "origin": "mid-hip of the clip's first frame",
            "unit": "body height: leg (hip-knee-ankle) + mid-hip-to-neck + neck-to-head joint, medians over the clip",
            "x": "image right", "y": "image down",
            "camera": "orthographic, horizontal, facing the subject's front in the first frame (right side on image left)",
        },
        "licence": cfg["licence"],
        "citation": cfg["citation"],
        "source_url": cfg["source_url"],
        "seed": cfg["seed"],
        "split_fractions": cfg["split_fractions"],
        "rejected": rejected,
        "build": {"source": Path(source).name, "clips_seen": len(results), "seconds": None},
    }
    index = write_dataset(out, entries, motions, visibles, meta)
    index["build"]["seconds"] = round(time.time() - t0, 1)
    (Path(out) / "clips.json").write_text(json.dumps(index, indent=1, ensure_ascii=False) + "\n")
    write_card(index, Path(out) / "CARD.md")
    return index


def main(argv=None) -> None:
    ap = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    ap.add_argument("--source", required=True, help="bandai-namco-motion.tar.xz, or a folder (clone of the repo)")
    ap.add_argument("--out", required=True, help="output folder (motion.npy, visible.npy, clips.json, CARD.md)")
    ap.add_argument("--config", default=str(DEFAULT_CONFIG))
    ap.add_argument("--workers", type=int, default=2)
    ap.add_argument("--limit", type=int, default=None, help="convert only the first N clips (quick look)")
    ap.add_argument("--rig-map", action="append", default=[], help="your own rig map JSON (repeatable)")
    ap.add_argument("--seed", type=int, default=None, help="override the config's seed")
    args = ap.parse_args(argv)
    cfg = json.loads(Path(args.config).read_text())
    if args.seed is not None:
        cfg["seed"] = args.seed
    t0 = time.time()
    index = build(args.source, args.out, cfg, args.workers, args.limit, args.rig_map)
    if args.limit is None and cfg.get("card_copy"):  # the committed copy describes full builds only
        dest = REPO_ROOT / cfg["card_copy"]
        dest.parent.mkdir(parents=True, exist_ok=True)
        shutil.copyfile(Path(args.out) / "CARD.md", dest)
    n_src = len({c["source_id"] for c in index["clips"]})
    print(f"{n_src} clips converted, {len(index['rejected'])} rejected, {len(index['clips'])} items "
          f"(with mirrors), {index['n_frames']} frames at {index['fps']} fps -> {args.out} "
          f"in {time.time() - t0:.1f} s")
    for r in index["rejected"]:
        print(f"  rejected {r['id']}: {r['reason']}")


if __name__ == "__main__":
    main()
