"""MotionGPT-style baseline tokenizer: the pose flattened to 36 numbers a frame, a 1D convolutional
encoder over time (x4 downsampling), one token per time step."""
from __future__ import annotations

import torch
import torch.nn.functional as F
from torch import nn

from ...skeleton import NUM_JOINTS
from .base import MotionVQ, VQConfig

FEATURES = NUM_JOINTS * 2


class ResBlock1d(nn.Module):
    def __init__(self, width: int, dilation: int):
        super().__init__()
        self.conv1 = nn.Conv1d(width, width, 3, padding=dilation, dilation=dilation)
        self.conv2 = nn.Conv1d(width, width, 1)

    def forward(self, x):
        return x + self.conv2(F.relu(self.conv1(F.relu(x))))


def _blocks(cfg: VQConfig, reverse: bool = False) -> list[nn.Module]:
    dilations = [cfg.dilations[i % len(cfg.dilations)] for i in range(cfg.depth)]
    if reverse:
        dilations = dilations[::-1]
    return [ResBlock1d(cfg.width, d) for d in dilations]


class Upsample1d(nn.Module):
    def forward(self, x):
        return F.interpolate(x, scale_factor=2.0, mode="nearest")


class Conv1dVQ(MotionVQ):
    columns = 1

    def __init__(self, config: VQConfig):
        super().__init__(config)
        w = config.width
        down = []
        for _ in range(2):
            down += [nn.Conv1d(w, w, 4, stride=2, padding=1), *_blocks(config)]
        self.encoder = nn.Sequential(nn.Conv1d(FEATURES, w, 3, padding=1), nn.ReLU(), *down,
                                     nn.Conv1d(w, config.code_dim, 3, padding=1))
        up = []
        for _ in range(2):
            up += [*_blocks(config, reverse=True), Upsample1d(), nn.Conv1d(w, w, 3, padding=1)]
        self.decoder = nn.Sequential(nn.Conv1d(config.code_dim, w, 3, padding=1), nn.ReLU(), *up,
                                     nn.Conv1d(w, w, 3, padding=1), nn.ReLU(), nn.Conv1d(w, FEATURES, 3, padding=1))

    def encode_latents(self, x):
        b, t = x.shape[:2]
        z = self.encoder(x.reshape(b, t, FEATURES).transpose(1, 2))      # [B, D, N]
        return z.transpose(1, 2).unsqueeze(2)                              # [B, N, 1, D]

    def decode_latents(self, z):
        b = z.shape[0]
        x = self.decoder(z.squeeze(2).transpose(1, 2))                     # [B, 36, T]
        return x.transpose(1, 2).reshape(b, -1, NUM_JOINTS, 2)
