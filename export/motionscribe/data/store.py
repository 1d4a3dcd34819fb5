"""The built dataset on disk: all frames concatenated plus one JSON index.

    <out>/motion.npy   float32 [N, 18, 2]  every source clip's frames, one after another (motion units)
    <out>/visible.npy  uint8   [N, 18]     1 where the joint is visible
    <out>/clips.json   format, fps, joints, normalisation, licence, and "clips": one entry per item,
                       {id, source_id, mirror, yaw, offset, length, content, style, dataset, captions, split}
Mirrored items point at their source's frames with "mirror": true; the loader mirrors them on read.
"""
from __future__ import annotations

import json
from pathlib import Path

import numpy as np

FORMAT = "motionscribe-motion2d"
VERSION = 1


def write_dataset(out: str | Path, entries: list[dict], motions: dict[str, np.ndarray],
                  visibles: dict[str, np.ndarray], meta: dict) -> dict:
    """``motions`` / ``visibles``: frames per block key; each entry names its block in ``block``."""
    out = Path(out)
    out.mkdir(parents=True, exist_ok=True)
    offsets, chunks, vis_chunks, n = {}, [], [], 0
    for key in sorted(motions):
        offsets[key] = n
        chunks.append(motions[key].astype(np.float32))
        vis_chunks.append(visibles[key].astype(np.uint8))
        n += motions[key].shape[0]
    motion = np.concatenate(chunks) if chunks else np.zeros((0, 18, 2), np.float32)
    visible = np.concatenate(vis_chunks) if vis_chunks else np.zeros((0, 18), np.uint8)
    clips = []
    for e in entries:
        e = dict(e)
        block = e.pop("block")
        e["offset"] = offsets[block]
        e["length"] = int(motions[block].shape[0])
        clips.append(e)
    index = {"format": FORMAT, "version": VERSION, **meta, "n_frames": int(n), "clips": clips}
    np.save(out / "motion.npy", motion)
    np.save(out / "visible.npy", visible)
    (out / "clips.json").write_text(json.dumps(index, indent=1, ensure_ascii=False) + "\n")
    return index


def paired_entries(item_id: str, block: str, content: str, captions: list[str], mirror: bool = True,
                   **fields) -> list[dict]:
    """Index entries for one clip and (``mirror``) its left-right mirror, which shares the clip's frames."""
    from .mirror import mirror_label, mirror_text

    base = {"source_id": fields.pop("source_id", item_id), "block": block, **fields}
    out = [{"id": item_id, "mirror": False, "content": content, "captions": list(captions), **base}]
    if mirror:
        out.append({"id": item_id + "_M", "mirror": True, "content": mirror_label(content),
                    "captions": [mirror_text(c) for c in captions], **base})
    return out


def read_index(path: str | Path) -> dict:
    index = json.loads((Path(path) / "clips.json").read_text())
    if index.get("format") != FORMAT:
        raise ValueError(f"{path}: not a {FORMAT} dataset")
    return index
