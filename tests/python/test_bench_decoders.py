"""The tokenizer study's decoders (motionscribe.bench.decoders): each study checkpoint's decoder exported at the
study's token count with its FLOPs, the torch module decoding the same shape, missing checkpoints skipped."""
import json

import onnxruntime as ort

from motionscribe.bench import decoders, flops, plan
from motionscribe.paths import CONFIG_DIR

from tiny_tokenizers import tokenizer_checkpoint


def test_exports_each_study_decoder_at_the_study_tokens_and_skips_missing(tmp_path):
    study = {"seconds": 2, "tokenizers": {"c1": str(tokenizer_checkpoint(tmp_path, "vq_conv1d_tiny")),
                                          "c6": str(tokenizer_checkpoint(tmp_path, "vq_joint2d_c6_tiny")),
                                          "gone": str(tmp_path / "missing.pt")}}
    entries = {e["name"]: e for e in decoders.export_graphs(study, fps=20, work=tmp_path)}
    assert entries["gone"]["skipped"] == "no such checkpoint" and "file" not in entries["gone"]
    c1, c6 = entries["c1"], entries["c6"]
    assert c1["feeds"]["tokens"]["dims"] == [1, 10]                     # 2 s at 20 fps, 4 frames a token
    assert c6["feeds"]["tokens"]["dims"] == [1, 10, 6]
    for e in (c1, c6):
        feeds = plan.make_feeds(e["feeds"])
        assert feeds["tokens"].max() < e["codebook_size"]
        assert e["flops"] == flops.count(tmp_path / e["file"], feeds)["flops"] > 0
        motion = ort.InferenceSession(str(tmp_path / e["file"])).run(None, feeds)[0]
        assert motion.shape[:2] == (1, 40)
        decoders.torch_decode(e)()                                     # the torch module takes the same shape


def test_the_budgets_config_names_the_study():
    study = json.loads((CONFIG_DIR / "browser_budgets.json").read_text())["decoder_study"]
    assert study["seconds"] > 0
    assert {"conv1d", "conv2d", "conv1d_k512", "conv2d_k512"} <= set(study["tokenizers"])
    for ref in study["tokenizers"].values():
        assert ref.startswith("checkpoints/") and ref.endswith(".pt")
