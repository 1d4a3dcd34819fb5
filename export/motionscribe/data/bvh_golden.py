"""The BVH import golden: synthetic BVH clips and their 2D motion as the dataset pipeline converts them, which
the browser's importer (web/import/bvh.ts) must reproduce (tests/web/bvh.test.ts).

    cd export && uv run python -m motionscribe.data.bvh_golden   # writes tests/fixtures/golden/bvh_import.json

The clips come from a tiny skeleton written here (no real capture data): one with CMU / cgspeed joint names
(with the extra hip, spine, neck and clavicle joints of that rig, ZXY rotations, 30 fps), one with Mixamo
names (mixamorig: prefix, XYZ rotations, position channels on every joint, 24 fps).
"""
from __future__ import annotations

import argparse
import json
from pathlib import Path

import numpy as np

from ..paths import REPO_ROOT
from .bvh import bvh_to_coco3d, parse_bvh
from .project import project

GOLDEN = REPO_ROOT / "tests" / "fixtures" / "golden" / "bvh_import.json"
OUT_FPS = 20.0

# (name in CMU terms, parent, offset in cm); Y up, facing +Z, the subject's right toward -X
SKELETON = [
    ("Hips", None, (0, 0, 0)),
    ("LHipJoint", "Hips", (0, 0, 0)), ("LeftUpLeg", "LHipJoint", (9, -5, 0)), ("LeftLeg", "LeftUpLeg", (0, -41, 1)),
    ("LeftFoot", "LeftLeg", (0, -40, -1)), ("LeftToeBase", "LeftFoot", (0, -4, 12)),
    ("RHipJoint", "Hips", (0, 0, 0)), ("RightUpLeg", "RHipJoint", (-9, -5, 0)), ("RightLeg", "RightUpLeg", (0, -41, 1)),
    ("RightFoot", "RightLeg", (0, -40, -1)), ("RightToeBase", "RightFoot", (0, -4, 12)),
    ("LowerBack", "Hips", (0, 2, 0)), ("Spine", "LowerBack", (0, 12, 0)), ("Spine1", "Spine", (0, 13, 0)),
    ("Neck", "Spine1", (0, 20, 0)), ("Neck1", "Neck", (0, 4, 0)), ("Head", "Neck1", (0, 5, 1)),
    ("LeftShoulder", "Spine1", (3, 17, 0)), ("LeftArm", "LeftShoulder", (14, 0, 0)),
    ("LeftForeArm", "LeftArm", (27, 0, 0)), ("LeftHand", "LeftForeArm", (24, 0, 0)),
    ("RightShoulder", "Spine1", (-3, 17, 0)), ("RightArm", "RightShoulder", (-14, 0, 0)),
    ("RightForeArm", "RightArm", (-27, 0, 0)), ("RightHand", "RightForeArm", (-24, 0, 0)),
]
ENDS = {"LeftToeBase": (0, 0, 4), "RightToeBase": (0, 0, 4), "Head": (0, 14, 0), "LeftHand": (8, 0, 0), "RightHand": (-8, 0, 0)}


def _angles(name: str, t: np.ndarray) -> np.ndarray:
    """Euler degrees (X, Y, Z) per frame: a walk with swinging legs and arms, a turning head, a waving hand."""
    phase = 2 * np.pi * t / 24.0
    z = np.zeros_like(t)
    swing = {"LeftUpLeg": (30 * np.sin(phase), z, z), "RightUpLeg": (-30 * np.sin(phase), z, z),
             "LeftLeg": (20 + 20 * np.sin(phase + 1), z, z), "RightLeg": (20 - 20 * np.sin(phase + 1), z, z),
             "LeftArm": (-20 * np.sin(phase), z, -70 + 5 * np.cos(phase)),
             "RightArm": (20 * np.sin(phase), z, 70 + 60 * t / t[-1]),
             "RightForeArm": (z, -40 * t / t[-1], 20 * np.sin(2 * phase)),
             "Head": (10 * np.sin(phase / 2), 35 * np.sin(phase / 3), z), "Spine1": (5 * np.sin(phase), 8 * np.sin(phase), z),
             "Hips": (z, 15 * t / t[-1], 3 * np.sin(phase))}
    return np.stack(swing.get(name, (z, z, z)), axis=-1)


def synthetic_bvh(frames: int, fps: float, order: str, prefix: str = "", positions_everywhere: bool = False) -> str:
    t = np.arange(frames, dtype=np.float64)
    root = np.stack([3 * np.sin(t / 7), 92 + 2 * np.cos(t / 3), 4.0 * t], axis=-1)  # walks toward +Z
    children: dict[str | None, list[str]] = {}
    for name, parent, _ in SKELETON:
        children.setdefault(parent, []).append(name)
    offsets = {n: o for n, _, o in SKELETON}
    lines, cols = ["HIERARCHY"], []
    rot = " ".join(f"{a}rotation" for a in order)

    def emit(name: str, depth: int) -> None:
        pad = "  " * depth
        lines.append(f"{pad}{'ROOT' if depth == 0 else 'JOINT'} {prefix}{name}")
        lines.append(pad + "{")
        o = offsets[name]
        lines.append(f"{pad}  OFFSET {o[0]:.4f} {o[1]:.4f} {o[2]:.4f}")
        if depth == 0 or positions_everywhere:
            lines.append(f"{pad}  CHANNELS 6 Xposition Yposition Zposition {rot}")
            cols.extend(root.T if depth == 0 else np.tile(np.asarray(o, float), (frames, 1)).T)
        else:
            lines.append(f"{pad}  CHANNELS 3 {rot}")
        ang = _angles(name, t)
        cols.extend(ang[:, "XYZ".index(a)] for a in order)
        for c in children.get(name, []):
            emit(c, depth + 1)
        if name in ENDS:
            e = ENDS[name]
            lines.extend([f"{pad}  End Site", f"{pad}  {{", f"{pad}    OFFSET {e[0]} {e[1]} {e[2]}", f"{pad}  }}"])
        lines.append(pad + "}")

    emit("Hips", 0)
    lines += ["MOTION", f"Frames: {frames}", f"Frame Time: {1 / fps:.7f}"]
    lines += [" ".join(f"{v:.5f}" for v in row) for row in np.stack(cols, axis=1)]
    return "\n".join(lines) + "\n"


CASES = [
    {"name": "cmu-like, ZXY, 30 fps", "frames": 36, "fps": 30.0, "order": "ZXY", "prefix": ""},
    {"name": "mixamo-like, XYZ, positions on every joint, 24 fps", "frames": 30, "fps": 24.0, "order": "XYZ",
     "prefix": "mixamorig:", "positions_everywhere": True},
]


def golden() -> dict:
    cases = []
    for case in CASES:
        text = synthetic_bvh(case["frames"], case["fps"], case["order"], case["prefix"], case.get("positions_everywhere", False))
        c3 = bvh_to_coco3d(parse_bvh(text))
        motion = project(c3, OUT_FPS, 0.0).motion
        cases.append({"name": case["name"], "rig": c3.rig, "source_fps": c3.fps, "fps": OUT_FPS, "bvh": text,
                      "frames": [[[float(f"{v:.9g}") for v in xy] for xy in joints] for joints in motion.tolist()]})
    return {"description": "Synthetic BVH clips and their 2D COCO-18 motion units (float32) from the Python pipeline "
                           "(bvh_to_coco3d, project at yaw 0); written by motionscribe.data.bvh_golden, reproduced by "
                           "web/import/bvh.ts in tests/web/bvh.test.ts.",
            "cases": cases}


def main(argv=None) -> None:
    ap = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    ap.add_argument("--out", default=str(GOLDEN))
    args = ap.parse_args(argv)
    Path(args.out).write_text(json.dumps(golden(), indent=1) + "\n")
    print(f"wrote {args.out}")


if __name__ == "__main__":
    main()
