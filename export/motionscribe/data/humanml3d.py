"""HumanML3D importer: new_joints/*.npy (T x 22 x 3, SMPL joint order, 20 fps, Y up) and texts/*.txt
(lines ``caption#tokens#from#to``, times in seconds; 0/0 or NaN means the whole clip) into the same 2D
format as the Bandai build, with the same camera, normalisation, mirroring and checks.

    uv run python -m motionscribe.data.humanml3d --root ../../HumanML3D --out ../data/humanml3d

HumanML3D ships its own mirrored clips (ids starting with "M"); they are skipped by default because the
pipeline makes its own mirror of every clip (--keep-m-files keeps them as ordinary clips).
"""
from __future__ import annotations

import argparse
import json
import math
from pathlib import Path

import numpy as np
from tqdm import tqdm

from ..skeleton import JOINTS
from .checks import bone_lengths_constant, clip_2d_checks, feet_point_forward
from .convert import from_world
from .mirror import mirror_motion
from .project import project
from .rigmap import load_rig_map, resolve
from .splits import SPLITS, assign_splits
from .store import paired_entries, write_dataset
from .card import write_card

FPS = 20.0
SMPL22_PARENTS = np.array([-1, 0, 0, 0, 1, 2, 3, 4, 5, 6, 7, 8, 9, 9, 9, 12, 13, 14, 16, 17, 18, 19])


def parse_texts(text: str) -> list[tuple[str, float, float]]:
    """(caption, from_s, to_s) per non-empty line; NaN times become 0 (whole clip)."""
    out = []
    for line in text.splitlines():
        parts = line.strip().split("#")
        if not parts or not parts[0].strip():
            continue
        caption = parts[0].strip()
        t0 = float(parts[2]) if len(parts) > 2 and parts[2].strip() else 0.0
        t1 = float(parts[3]) if len(parts) > 3 and parts[3].strip() else 0.0
        t0, t1 = (0.0 if math.isnan(t0) else t0), (0.0 if math.isnan(t1) else t1)
        out.append((caption, t0, t1))
    return out


def segments(captions: list[tuple[str, float, float]], n_frames: int) -> dict[tuple[int, int], list[str]]:
    """Captions grouped by the frame range they describe ((0, T) for whole-clip captions)."""
    out: dict[tuple[int, int], list[str]] = {}
    for cap, t0, t1 in captions:
        if t0 == 0.0 and t1 == 0.0:
            key = (0, n_frames)
        else:
            key = (int(round(t0 * FPS)), min(n_frames, int(round(t1 * FPS))))
        out.setdefault(key, []).append(cap)
    return out


def convert_joints(joints: np.ndarray, rig=None):
    """SMPL-22 positions [T, 22, 3] (Y up) to 2D motion, plus a list of check problems."""
    rig = rig or load_rig_map("smpl22")
    if joints.ndim != 3 or joints.shape[1:] != (22, 3):
        return None, [f"expected [T, 22, 3] joints, got {list(joints.shape)}"]
    found, missing = resolve(rig, [str(i) for i in range(22)])
    problems = bone_lengths_constant(joints, SMPL22_PARENTS, 0.05)
    c3 = from_world(joints.astype(np.float64), None, found, rig, FPS)
    problems += feet_point_forward(c3.joints, c3.toes)
    m2 = project(c3, FPS)
    problems += clip_2d_checks(m2.motion, mirror_motion(m2.motion))
    return m2, problems


def build_humanml3d(root: str | Path, out: str | Path, split_fractions=None, seed: int = 0,
                    keep_m_files: bool = False, mirror: bool = True, min_frames: int = 8,
                    progress: bool = True) -> dict:
    root = Path(root)
    files = sorted((root / "new_joints").glob("*.npy"))
    if not keep_m_files:
        files = [f for f in files if not f.stem.startswith("M")]
    given = {}
    for s in SPLITS:
        p = root / f"{s}.txt"
        if p.exists():
            given.update({line.strip(): s for line in p.read_text().splitlines() if line.strip()})
    entries, motions, visibles, rejected = [], {}, {}, []
    rig = load_rig_map("smpl22")
    for f in tqdm(files, unit="clip", desc="humanml3d", disable=not progress):
        tp = root / "texts" / f"{f.stem}.txt"
        if not tp.exists():
            rejected.append({"id": f.stem, "path": str(f), "reason": "no texts/<id>.txt"})
            continue
        try:
            joints = np.load(f)
            m2, problems = convert_joints(joints, rig)
        except Exception as exc:
            m2, problems = None, [f"{type(exc).__name__}: {exc}"]
        if problems:
            rejected.append({"id": f.stem, "path": str(f), "reason": "; ".join(problems)})
            continue
        for (a, b), caps in sorted(segments(parse_texts(tp.read_text()), joints.shape[0]).items()):
            if b - a < min_frames:
                rejected.append({"id": f"{f.stem}[{a}:{b}]", "path": str(f), "reason": f"segment of {b - a} frames"})
                continue
            whole = (a, b) == (0, joints.shape[0])
            block = f.stem if whole else f"{f.stem}_{a}-{b}"
            seg = m2.motion[a:b].copy()
            if not whole:  # a segment is a motion of its own: origin at its first frame's mid-hip
                seg -= 0.5 * (seg[0, 8] + seg[0, 11])
            motions[block] = seg.astype(np.float32)
            visibles[block] = m2.visible[a:b]
            entries += paired_entries(block, block, "", caps, mirror, source_id=block, clip=f.stem, yaw=0,
                                      dataset="humanml3d", style="", src_frames=int(b - a), src_fps=FPS)
    sources = sorted({e["source_id"] for e in entries})
    clip_of = {e["source_id"]: e["clip"] for e in entries}
    if given:
        split_of = {s: given.get(clip_of[s], "train") for s in sources}
    else:  # split by HumanML3D clip so segments of one clip never straddle splits
        clips = sorted(set(clip_of.values()))
        by_clip = assign_splits([{"id": c, "content": "", "style": ""} for c in clips],
                                split_fractions or {"train": 0.8, "val": 0.05, "test": 0.15}, seed)
        split_of = {s: by_clip[clip_of[s]] for s in sources}
    for e in entries:
        e["split"] = split_of[e["source_id"]]
    meta = {
        "name": "HumanML3D, COCO-18 2D",
        "fps": FPS,
        "joints": list(JOINTS),
        "normalisation": {"origin": "mid-hip of the clip's first frame", "unit": "body height (see docs/dataset.md)",
                          "x": "image right", "y": "image down",
                          "camera": "orthographic, facing the subject's front in the first frame"},
        "licence": "HumanML3D's licence and AMASS's terms apply (non-commercial research use).",
        "citation": "Guo, C. et al. Generating Diverse and Natural 3D Human Motions from Text. CVPR 2022.",
        "source_url": "HumanML3D",
        "seed": seed,
        "split_fractions": split_fractions or {"train": 0.8, "val": 0.05, "test": 0.15},
        "rejected": rejected,
        "build": {"source": root.name, "clips_seen": len(files), "seconds": None},
    }
    index = write_dataset(out, entries, motions, visibles, meta)
    write_card(index, Path(out) / "CARD.md")
    return index


def main(argv=None) -> None:
    ap = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    ap.add_argument("--root", required=True, help="HumanML3D folder with new_joints/ and texts/")
    ap.add_argument("--out", required=True)
    ap.add_argument("--seed", type=int, default=0)
    ap.add_argument("--keep-m-files", action="store_true")
    args = ap.parse_args(argv)
    index = build_humanml3d(args.root, args.out, seed=args.seed, keep_m_files=args.keep_m_files)
    print(json.dumps({"items": len(index["clips"]), "frames": index["n_frames"], "rejected": len(index["rejected"])}))


if __name__ == "__main__":
    main()
