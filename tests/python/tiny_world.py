"""Pieces of the small synthetic worlds the studies' end-to-end tests run on: the hashed sentence encoder, swaying
synthetic clips and a tiny random evaluator (tiny sizes: they check the code, not the figures)."""
import math

import numpy as np
import torch

from motionscribe.eval.evaluator import Evaluator, EvaluatorConfig, EvaluatorModel, save_weights

from hashed_text import hashed_text


class HashedSentences:
    """An evaluator's sentence encoder: hashed_text's unit sentence embeddings."""

    def encode(self, texts):
        return hashed_text(list(texts))[2]


def swaying_clip(rng, c, frames):
    """[frames, 18, 2] float32: one random pose swaying at a frequency set by c."""
    t = np.arange(frames, dtype=np.float32)[:, None, None] / 20.0
    return (rng.normal(0, 0.3, (1, 18, 2)) + 0.1 * np.sin(2 * math.pi * (0.4 + 0.1 * c) * t)).astype(np.float32)


def tiny_evaluator(root):
    """A random one-layer evaluator (torch seed 0) saved under root and read back with HashedSentences."""
    torch.manual_seed(0)
    weights = root / "evaluator.safetensors"
    save_weights(EvaluatorModel(EvaluatorConfig(width=32, layers=1, heads=2, embed_dim=16, text_hidden=32)), weights)
    return Evaluator(weights, sentence_encoder=HashedSentences())
