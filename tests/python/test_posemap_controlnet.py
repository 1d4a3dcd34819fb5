"""The app's pose maps (tests/fixtures/posemap, written by e2e/posemap.spec.ts: the player's pose-map view at
512x512, and PNG-frame exports at MimicMotion's 576x1024) against controlnet_aux's own draw_bodypose on the same
keypoints, drawn and resized as its OpenposeDetector does: the lit pixels and each limb's colour."""
import json
from pathlib import Path

import numpy as np
import pytest

cv2 = pytest.importorskip("cv2")
util = pytest.importorskip("controlnet_aux.open_pose.util")
from controlnet_aux.open_pose.body import Keypoint  # noqa: E402

GOLDENS = Path(__file__).resolve().parents[1] / "fixtures" / "posemap"
COLORS = [[255, 0, 0], [255, 85, 0], [255, 170, 0], [255, 255, 0], [170, 255, 0], [85, 255, 0], [0, 255, 0],
          [0, 255, 85], [0, 255, 170], [0, 255, 255], [0, 170, 255], [0, 85, 255], [0, 0, 255], [85, 0, 255],
          [170, 0, 255], [255, 0, 255], [255, 0, 170], [255, 0, 85]]
LIMB_COLORS = [[int(c * 0.6) for c in rgb] for rgb in COLORS[:17]]


SETS = {"view_512": GOLDENS, "export_576x1024": GOLDENS / "mimicmotion"}


def _golden(name: str):
    return json.loads((SETS[name] / "keypoints.json").read_text())


def _app_frame(name: str, file: str) -> np.ndarray:
    bgr = cv2.imread(str(SETS[name] / file), cv2.IMREAD_COLOR)
    assert bgr is not None, file
    return cv2.cvtColor(bgr, cv2.COLOR_BGR2RGB)


def _controlnet_frame(points, width: int, height: int) -> np.ndarray:
    """OpenposeDetector's drawing: draw_bodypose at 512 on the short side (util.resize_image's size), then
    cv2.resize to the output; keypoints normalised to the canvas, as it passes them."""
    k = 512 / min(width, height)
    dh, dw = int(np.round(height * k / 64.0)) * 64, int(np.round(width * k / 64.0)) * 64
    keypoints = [None if p is None else Keypoint(p[0] / width, p[1] / height) for p in points]
    canvas = util.draw_bodypose(np.zeros((dh, dw, 3), np.uint8), keypoints)
    return cv2.resize(canvas, (width, height), interpolation=cv2.INTER_LINEAR)


def _lit_iou(a: np.ndarray, b: np.ndarray) -> float:
    la, lb = a.max(-1) > 0, b.max(-1) > 0
    return float((la & lb).sum() / (la | lb).sum())


def _limb_ious(app: np.ndarray, ref: np.ndarray) -> list[float]:
    """IoU of the pixels in each limb's 60% colour, for every limb the reference shows."""
    out = []
    for color in LIMB_COLORS:
        ma, mr = (app == color).all(-1), (ref == color).all(-1)
        if mr.any():
            out.append(float((ma & mr).sum() / (ma | mr).sum()))
    return out


CASES = [(name, f) for name in SETS for f in _golden(name)["frames"]]


@pytest.mark.parametrize("name", SETS)
def test_goldens_are_real_poses(name):
    golden = _golden(name)
    assert len(golden["frames"]) >= 3
    for f in golden["frames"]:
        app = _app_frame(name, f["file"])
        assert app.shape == (golden["height"], golden["width"], 3)
        assert (app.max(-1) > 0).sum() > 2000
        assert sum(p is not None for p in f["points"]) >= 14


@pytest.mark.parametrize("name,frame", CASES, ids=[f"{n}-{f['file']}" for n, f in CASES])
def test_app_pose_map_matches_controlnet_aux(name, frame):
    golden = _golden(name)
    app = _app_frame(name, frame["file"])
    ref = _controlnet_frame(frame["points"], golden["width"], golden["height"])
    iou = _lit_iou(app, ref)
    limbs = _limb_ious(app, ref)
    print(f"{name}/{frame['file']}: lit IoU {iou:.4f}, limbs {len(limbs)}, min limb-colour IoU {min(limbs):.4f}, "
          f"identical pixels {(app == ref).all(-1).mean():.6f}, max difference {np.abs(app.astype(int) - ref).max()}")
    assert iou >= 0.95
    assert len(limbs) >= 12
    assert min(limbs) >= 0.9
    # Joint dots are drawn last at full colour: each present joint's centre pixel agrees (to 1 level after a resize).
    for j, p in enumerate(frame["points"]):
        if p is not None:
            x, y = int(p[0]), int(p[1])
            assert np.abs(app[y, x].astype(int) - ref[y, x]).max() <= 1, f"joint {j} at {(x, y)}"


def test_the_colour_check_catches_swapped_channels():
    frame = _golden("view_512")["frames"][0]
    app = _app_frame("view_512", frame["file"])
    ref = _controlnet_frame(frame["points"], 512, 512)
    swapped = app[..., ::-1]
    assert _lit_iou(swapped, ref) >= 0.95  # the shape alone cannot tell
    assert min(_limb_ious(swapped, ref)) < 0.5
