"""Export a few clips for the web app: public/data/clips.json, a list of
{id, caption, content, style, fps, frames: [[[x, y] * 18] * T]} in motion units, rounded.

    uv run python -m motionscribe.data.webclips --data ../data/bandai --out ../public/data/clips.json
"""
from __future__ import annotations

import argparse
import json
from pathlib import Path

import numpy as np

from .dataset import MotionDataset


def export_clips(ds: MotionDataset, indices: list[int], decimals: int = 3, max_frames: int | None = None) -> list[dict]:
    out = []
    for i in indices:
        meta = ds.meta(i)
        m = ds.motion(i)
        if max_frames:
            m = m[:max_frames]
        frames = np.round(m.astype(np.float64), decimals)
        frames[frames == 0] = 0.0  # no "-0.0" in the JSON
        out.append({
            "id": meta["id"], "caption": meta["captions"][0], "content": meta["content"],
            "style": meta["style"], "fps": ds.fps, "frames": frames.tolist(),
        })
    return out


def main(argv=None) -> None:
    ap = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    ap.add_argument("--data", required=True)
    ap.add_argument("--out", required=True)
    ap.add_argument("--split", default="test", help="take clips from this split where the content has one")
    ap.add_argument("--max-frames", type=int, default=200, help="cut clips longer than this (10 s at 20 fps)")
    ap.add_argument("--max-bytes", type=int, default=1_500_000)
    args = ap.parse_args(argv)
    ds = MotionDataset(args.data)
    # one clip per content: from the requested split and of style normal where the content has such a clip
    best: dict[str, tuple] = {}
    for i in range(len(ds)):
        c = ds.meta(i)
        if c["mirror"] or c.get("yaw", 0) != 0:
            continue
        key = (c["split"] != args.split, c["style"] != "normal", c["id"])
        if c["content"] not in best or key < best[c["content"]][0]:
            best[c["content"]] = (key, i)
    picks = [best[k][1] for k in sorted(best)]
    clips = export_clips(ds, picks, max_frames=args.max_frames)
    text = json.dumps(clips, separators=(",", ":"))
    if len(text) > args.max_bytes:
        raise SystemExit(f"{len(text)} bytes > --max-bytes {args.max_bytes}: lower --max-frames")
    Path(args.out).parent.mkdir(parents=True, exist_ok=True)
    Path(args.out).write_text(text + "\n")
    print(f"wrote {args.out}: {len(clips)} clips, {sum(len(c['frames']) for c in clips)} frames, {len(text)} bytes")


if __name__ == "__main__":
    main()
