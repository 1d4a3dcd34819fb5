"""The build end to end on a small generated dataset folder (and tar archive): rejections named, loader API,
windows, card, render and web export."""
import io
import json
import random
import tarfile

import numpy as np
import pytest

from motionscribe.data.build import DEFAULT_CONFIG, build
from motionscribe.data.dataset import MotionDataset
from motionscribe.data.render import gif, sheet
from motionscribe.skeleton import COLORS, JOINTS
from test_data_helpers import RIG_NAMES, humanoid_bvh, swing, walking_root

BANDAI = {k: v for k, v in RIG_NAMES["bandai"].items()}
J = JOINTS.index
CONTENTS = ["walk", "wave-right-hand", "raise-up-left-hand"]
STYLES = ["normal", "happy"]


def clip_text(content, take, T=45):
    rot = {}
    if content == "walk":
        rot = {"r_upleg": swing(T), "l_upleg": -swing(T)}
        root = walking_root(T)
    else:
        root = None
        z = np.zeros((T, 3))
        z[:, 2] = np.linspace(0, 150, T) * (-1 if "right" in content else 1)
        rot = {("r_arm" if "right" in content else "l_arm"): z}
    return humanoid_bvh(T + take, names=BANDAI, root_pos=None if root is None else np.vstack([root, root[-1:].repeat(take, 0)]),
                        rotations={k: np.vstack([v, v[-1:].repeat(take, 0)]) for k, v in rot.items()})


def files():
    base = "dataset/Bandai-Namco-Research-Motiondataset-2"
    out = {f"{base}/cfg/content_label.txt": "\n".join(f"dataset-2_{c}" for c in CONTENTS),
           f"{base}/cfg/style_label.txt": "\n".join(f"dataset-2_{s}" for s in STYLES)}
    for ci, c in enumerate(CONTENTS):
        for si, s in enumerate(STYLES):
            for take in range(1, 5):
                stem = f"{base}/data/dataset-2_{c}_{s}_{take:03d}"
                out[stem + ".bvh"] = clip_text(c, take)
                out[stem + ".json"] = json.dumps({"content": ci, "style": si})
    out[f"{base}/data/dataset-2_walk_normal_099.bvh"] = "HIERARCHY\nROOT Hips\n{\n"  # broken file
    out[f"{base}/data/dataset-2_walk_happy_098.bvh"] = clip_text("walk", 0)
    out[f"{base}/data/dataset-2_walk_happy_098.json"] = json.dumps({"content": 1, "style": 1})  # wrong label
    return out


@pytest.fixture(scope="module")
def built(tmp_path_factory):
    root = tmp_path_factory.mktemp("bandai")
    src = root / "src"
    for rel, text in files().items():
        (src / rel).parent.mkdir(parents=True, exist_ok=True)
        (src / rel).write_text(text)
    cfg = json.loads(DEFAULT_CONFIG.read_text())
    index = build(str(src), str(root / "out"), cfg, workers=2, progress=False)
    return root, index


def test_build_converts_and_names_rejections(built):
    root, index = built
    rejected = {r["id"]: r["reason"] for r in index["rejected"]}
    assert set(rejected) == {"dataset-2_walk_normal_099", "dataset-2_walk_happy_098"}
    assert "BvhError" in rejected["dataset-2_walk_normal_099"]
    assert "label JSON says" in rejected["dataset-2_walk_happy_098"]
    assert len(index["clips"]) == 2 * 24
    card = (root / "out" / "CARD.md").read_text()
    assert "dataset-2_walk_normal_099" in card and "CC BY-NC 4.0" in card and "2306.08861" in card
    assert "| source clips converted | 24 |" in card


def test_archive_gives_the_same_dataset(built, tmp_path):
    root, index = built
    tar_path = tmp_path / "src.tar.xz"
    with tarfile.open(tar_path, "w:xz") as tf:
        for rel, text in files().items():
            data = text.encode()
            info = tarfile.TarInfo(rel)
            info.size = len(data)
            tf.addfile(info, io.BytesIO(data))
    cfg = json.loads(DEFAULT_CONFIG.read_text())
    again = build(str(tar_path), str(tmp_path / "out"), cfg, workers=1, progress=False)
    assert [c["id"] for c in again["clips"]] == [c["id"] for c in index["clips"]]
    assert [c["split"] for c in again["clips"]] == [c["split"] for c in index["clips"]]
    np.testing.assert_array_equal(np.load(tmp_path / "out" / "motion.npy"), np.load(root / "out" / "motion.npy"))


def test_loader_api(built):
    root, _ = built
    ds = MotionDataset(root / "out")
    assert len(ds) == 48
    i = ds.index_of("dataset-2_wave-right-hand_normal_001")
    j = ds.index_of("dataset-2_wave-right-hand_normal_001_M")
    m, mm = ds.motion(i), ds.motion(j)
    assert m.dtype == np.float32 and m.shape[1:] == (18, 2) and ds.fps == 20
    assert not ds.is_mirror(i) and ds.is_mirror(j)
    assert ds.labels(i) == ("wave-right-hand", "normal") and ds.labels(j) == ("wave-left-hand", "normal")
    assert all("right" not in c.lower() for c in ds.captions(j))
    # the waving right hand ends up high on image left; in the mirror it is the left hand on image right
    assert m[-1, J("right_wrist"), 1] < m[-1, J("neck"), 1] and m[-1, J("right_wrist"), 0] < 0
    assert mm[-1, J("left_wrist"), 1] < mm[-1, J("neck"), 1] and mm[-1, J("left_wrist"), 0] > 0
    assert ds.meta(i)["split"] == ds.meta(j)["split"]
    assert ds.visible(i).shape == m.shape[:2]


def test_splits_and_windows(built):
    root, _ = built
    parts = {s: MotionDataset(root / "out", split=s) for s in ("train", "val", "test")}
    assert sum(len(p) for p in parts.values()) == 48
    assert not set(parts["train"].ids) & set(parts["test"].ids)
    ds = parts["train"]
    x, caps, idx = ds.random_windows(random.Random(0), batch=6, length=64)
    assert x.shape == (6, 64, 18, 2) and x.dtype == np.float32 and len(caps) == 6
    short = ds.window(0, length=200)  # longer than any clip: padded with the last frame
    np.testing.assert_array_equal(short[-1], ds.motion(0)[-1])
    w = ds.window(0, length=10, start=3)
    np.testing.assert_array_equal(w, ds.motion(0)[3:13])


def test_windows_give_each_item_its_share_of_the_frames(built):
    root, _ = built
    ds = MotionDataset(root / "out", split="train")
    lengths = np.array([c["length"] for c in ds.items])
    length = int(np.median(lengths))                 # the items below the median are shorter than the window
    short = lengths < length
    _, _, idx = ds.random_windows(random.Random(1), batch=4000, length=length)
    share = float(np.mean(short[idx]))
    expected = lengths[short].sum() / lengths.sum()
    assert abs(share - expected) < 0.03, (share, expected)


def test_render_and_web_export(built, tmp_path):
    root, _ = built
    ds = MotionDataset(root / "out")
    picks = ds.one_per_content()
    assert sorted(ds.meta(i)["content"] for i in picks) == sorted(CONTENTS)
    img = sheet([{"motion": ds.motion(i), "visible": ds.visible(i), "caption": ds.captions(i)[0],
                  "title": ds.meta(i)["content"]} for i in picks], 6)
    assert img.size[0] > 600 and img.size[1] > 3 * 150
    arr = np.asarray(img)
    assert (arr == COLORS[2]).all(-1).any()  # a right arm limb drawn in its OpenPose colour
    gif(ds.motion(picks[0]), ds.visible(picks[0]), tmp_path / "a.gif")
    assert (tmp_path / "a.gif").stat().st_size > 1000
    from motionscribe.data.webclips import main as web_main
    out = tmp_path / "clips.json"
    web_main(["--data", str(root / "out"), "--out", str(out)])
    clips = json.loads(out.read_text())
    assert len(clips) == 3 and {"id", "caption", "content", "style", "fps", "frames"} <= set(clips[0])
    assert np.asarray(clips[0]["frames"]).shape[1:] == (18, 2)
