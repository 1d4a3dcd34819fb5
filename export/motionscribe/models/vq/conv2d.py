"""2CM-GPT-style tokenizer: motion as a (time x joints) grid with x, y as channels, 2D residual
convolutions, x4 downsampling over time only, then the joint axis collapsed by a learned pooling
(a convolution spanning all joints) so one token per time step describes the whole pose. The decoder
mirrors it: a learned un-pooling back to 18 joints, nearest-neighbour upsampling over time."""
from __future__ import annotations

import torch
import torch.nn.functional as F
from torch import nn

from ...skeleton import NUM_JOINTS
from .base import MotionVQ, VQConfig


class ResBlock2d(nn.Module):
    def __init__(self, width: int):
        super().__init__()
        self.conv1 = nn.Conv2d(width, width, 3, padding=1)
        self.conv2 = nn.Conv2d(width, width, 3, padding=1)

    def forward(self, x):
        return x + self.conv2(F.relu(self.conv1(F.relu(x))))


class UpsampleTime(nn.Module):
    def forward(self, x):
        return F.interpolate(x, scale_factor=(2.0, 1.0), mode="nearest")


def time_downsample(width: int) -> nn.Module:
    return nn.Conv2d(width, width, (4, 3), stride=(2, 1), padding=(1, 1))


class Conv2dVQ(MotionVQ):
    columns = 1
    own_decoder_size = True

    def __init__(self, config: VQConfig):
        super().__init__(config)
        order = config.joint_order or list(range(NUM_JOINTS))
        if sorted(order) != list(range(NUM_JOINTS)):
            raise ValueError("joint_order must be a permutation of the 18 joints")
        self.register_buffer("order", torch.tensor(order), persistent=False)
        self.register_buffer("inverse_order", torch.argsort(torch.tensor(order)), persistent=False)
        w, d = config.width, config.depth
        down = []
        for _ in range(2):
            down += [time_downsample(w), *[ResBlock2d(w) for _ in range(d)]]
        self.encoder = nn.Sequential(nn.Conv2d(2, w, 3, padding=1), nn.ReLU(), *down, nn.ReLU(),
                                     nn.Conv2d(w, config.code_dim, (1, NUM_JOINTS)))  # pool the joints
        w, d = config.decoder_width or w, config.decoder_depth or d
        up = []
        for _ in range(2):
            up += [*[ResBlock2d(w) for _ in range(d)], UpsampleTime(), nn.Conv2d(w, w, 3, padding=1)]
        self.decoder = nn.Sequential(nn.ConvTranspose2d(config.code_dim, w, (1, NUM_JOINTS)), nn.ReLU(), *up,
                                     nn.ReLU(), nn.Conv2d(w, 2, 3, padding=1))

    def encode_latents(self, x):
        grid = x.index_select(2, self.order).permute(0, 3, 1, 2)    # [B, 2, T, 18]
        z = self.encoder(grid)                                        # [B, D, N, 1]
        return z.permute(0, 2, 3, 1)                                  # [B, N, 1, D]

    def decode_latents(self, z):
        grid = self.decoder(z.permute(0, 3, 1, 2))                    # [B, 2, T, 18]
        return grid.permute(0, 2, 3, 1).index_select(2, self.inverse_order)
