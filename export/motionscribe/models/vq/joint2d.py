"""MoGenTS-style tokenizer: joints grouped into C columns, one token per (time step, column).

Each column's joints are embedded by their own linear map, then 2D residual convolutions run over the
(time x column) grid, so the column order (from the config) decides which body parts are neighbours;
x4 downsampling over time, columns kept. One codebook is shared by all columns."""
from __future__ import annotations

import torch
import torch.nn.functional as F
from torch import nn

from ...skeleton import NUM_JOINTS
from .base import MotionVQ, VQConfig
from .conv2d import ResBlock2d, UpsampleTime, time_downsample


def check_groups(groups: list[list[int]]) -> None:
    flat = [j for g in groups for j in g]
    if sorted(flat) != list(range(NUM_JOINTS)):
        raise ValueError("joint_groups must cover every joint exactly once")


class GroupLinear(nn.Module):
    """One linear map per column: [B, T, C, I] -> [B, T, C, O] (inputs zero-padded to the largest group)."""

    def __init__(self, columns: int, d_in: int, d_out: int):
        super().__init__()
        self.weight = nn.Parameter(torch.randn(columns, d_in, d_out) * d_in ** -0.5)
        self.bias = nn.Parameter(torch.zeros(columns, d_out))

    def forward(self, x):
        return torch.einsum("btci,cio->btco", x, self.weight) + self.bias


class Joint2dVQ(MotionVQ):
    own_decoder_size = True
    decoder_parts = ("decoder", "unembed")

    def __init__(self, config: VQConfig):
        super().__init__(config)
        groups = config.joint_groups
        if not groups:
            raise ValueError("joint2d needs joint_groups")
        check_groups(groups)
        self.columns = len(groups)
        size = max(len(g) for g in groups)
        # gather index into the joints plus one zero "joint" (index 18) that pads the smaller groups
        index = torch.tensor([g + [NUM_JOINTS] * (size - len(g)) for g in groups])
        self.register_buffer("gather_index", index.reshape(-1), persistent=False)
        # for each joint, its flat (column, slot) position in the padded grid
        place = torch.empty(NUM_JOINTS, dtype=torch.long)
        for c, g in enumerate(groups):
            for slot, j in enumerate(g):
                place[j] = c * size + slot
        self.register_buffer("scatter_index", place, persistent=False)
        self.group_size = size
        w, d = config.width, config.depth
        self.embed = GroupLinear(self.columns, size * 2, w)
        down = []
        for _ in range(2):
            down += [time_downsample(w), *[ResBlock2d(w) for _ in range(d)]]
        self.encoder = nn.Sequential(*down, nn.ReLU(), nn.Conv2d(w, config.code_dim, 3, padding=1))
        w, d = config.decoder_width or w, config.decoder_depth or d
        up = []
        for _ in range(2):
            up += [*[ResBlock2d(w) for _ in range(d)], UpsampleTime(), nn.Conv2d(w, w, 3, padding=1)]
        self.decoder = nn.Sequential(nn.Conv2d(config.code_dim, w, 3, padding=1), nn.ReLU(), *up, nn.ReLU())
        self.unembed = GroupLinear(self.columns, w, size * 2)

    def encode_latents(self, x):
        b, t = x.shape[:2]
        padded = torch.cat([x, torch.zeros_like(x[:, :, :1])], 2)               # [B, T, 19, 2]
        cells = padded.index_select(2, self.gather_index).reshape(b, t, self.columns, -1)
        h = self.embed(cells).permute(0, 3, 1, 2)                                 # [B, W, T, C]
        return self.encoder(h).permute(0, 2, 3, 1)                                # [B, N, C, D]

    def decode_latents(self, z):
        h = self.decoder(z.permute(0, 3, 1, 2)).permute(0, 2, 3, 1)               # [B, T, C, W]
        cells = self.unembed(h)                                                   # [B, T, C, size*2]
        b, t = cells.shape[:2]
        return cells.reshape(b, t, -1, 2).index_select(2, self.scatter_index)
