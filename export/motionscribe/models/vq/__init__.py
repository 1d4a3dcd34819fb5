"""Motion tokenizers (VQ-VAEs) over [B, T, 18, 2] motion."""
from .base import DOWNSAMPLE, MotionVQ, VQConfig
from .conv1d import Conv1dVQ
from .conv2d import Conv2dVQ
from .joint2d import Joint2dVQ
from .quantizer import EMAQuantizer

KINDS = {"conv1d": Conv1dVQ, "conv2d": Conv2dVQ, "joint2d": Joint2dVQ}


def build_tokenizer(config: VQConfig | dict) -> MotionVQ:
    if isinstance(config, dict):
        config = VQConfig.from_dict(config)
    return KINDS[config.kind](config)


__all__ = ["DOWNSAMPLE", "EMAQuantizer", "MotionVQ", "VQConfig", "Conv1dVQ", "Conv2dVQ", "Joint2dVQ",
           "KINDS", "build_tokenizer"]
