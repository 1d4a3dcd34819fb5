"""The tokenizer study's decoders (issue 20 item 5), measured inside the speed benchmark's run so their times
compare with everything else in it: each compared tokenizer's decoder is exported to ONNX into the bench's
work folder, its FLOPs counted at the study's token count, and it is timed through native ONNX Runtime and
as the torch module (here) and in the browser (e2e/bench-generation.spec.ts reads the same files).

The study's tokenizers are data (export/configs/browser_budgets.json, "decoder_study"); they need not ship,
so the study can price a decoder before anything is retrained over it.
"""
from __future__ import annotations

from pathlib import Path

import torch

from .. import checkpoints
from ..api import token_count_for_seconds
from ..models.vq import DOWNSAMPLE
from ..onnx_export import export_decoder
from ..paths import EXPORT_DIR
from . import flops
from .plan import make_feeds


def export_graphs(study: dict, fps: float, work: Path) -> list[dict]:
    """One entry per study tokenizer that has a checkpoint: its decoder graph in `work`, the feed spec at
    `study["seconds"]` of motion, its FLOPs and weight bytes. Missing checkpoints are listed as skipped."""
    out = []
    for name, ref in study["tokenizers"].items():
        path = EXPORT_DIR / ref
        if not path.exists():
            out.append({"name": name, "checkpoint": ref, "skipped": "no such checkpoint"})
            continue
        vq, _ = checkpoints.load_tokenizer(path)
        decoder = work / f"study_{name}_decoder.onnx"
        tokens = token_count_for_seconds(study["seconds"], fps, DOWNSAMPLE, 10**6)
        dims = [1, tokens] if vq.columns == 1 else [1, tokens, vq.columns]
        feeds = {"tokens": {"dtype": "int64", "dims": dims, "fill": {"fill": "ids", "modulo": vq.config.codebook_size}}}
        arrays = make_feeds(feeds)
        export_decoder(vq, decoder, arrays["tokens"])
        counted = flops.count(decoder, arrays)
        out.append({"name": name, "checkpoint": ref, "kind": vq.config.kind, "codebook_size": vq.config.codebook_size,
                    "columns": vq.columns, "parameters": int(vq.parameter_count()),
                    "file": decoder.name, "feeds": feeds, **counted})
    return out


def torch_decode(entry: dict):
    """The torch module's decode of the tokens the ONNX graph is timed on, as a no-argument call for the bench's
    Runs."""
    vq, _ = checkpoints.load_tokenizer(EXPORT_DIR / entry["checkpoint"])
    vq.eval()
    codes = torch.from_numpy(make_feeds(entry["feeds"])["tokens"])

    def run():
        with torch.no_grad():
            vq.decode(codes)
    return run
