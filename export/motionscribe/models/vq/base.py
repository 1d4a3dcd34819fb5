"""What every motion tokenizer shares: config, per-joint normalisation inside the model, the quantizer,
the losses, and the encode/decode API used by training and by the ONNX graphs.

A subclass maps normalised motion [B, T, 18, 2] to a latent grid [B, N, C, D] (N = T / 4 time steps,
C token columns) and back; one token per grid cell.
"""
from __future__ import annotations

from dataclasses import dataclass, field

import torch
import torch.nn.functional as F
from torch import nn

from ...skeleton import NUM_JOINTS
from .quantizer import EMAQuantizer
from ..config import JsonConfig

DOWNSAMPLE = 4  # two stride-2 stages


@dataclass
class VQConfig(JsonConfig):
    kind: str                       # conv1d | conv2d | joint2d
    codebook_size: int = 512
    code_dim: int = 256
    width: int = 256
    depth: int = 2                  # residual blocks per resolution
    decoder_width: int | None = None  # conv2d, joint2d: the decoder's own width and depth (default: the encoder's),
    decoder_depth: int | None = None  # so a cheaper decoder can be trained over a frozen encoder
    dilations: list[int] = field(default_factory=lambda: [1, 3, 9])  # cycled over a level's blocks (conv1d)
    decay: float = 0.99
    eps: float = 1e-5
    dead_after: int = 50
    commitment: float = 0.02
    velocity: float = 0.5           # weight of the smooth-L1 loss on frame-to-frame differences
    joint_order: list[int] | None = None          # conv2d: joint order along the grid
    joint_groups: list[list[int]] | None = None   # joint2d: joints of each column, in column order
    group_names: list[str] | None = None
    name: str = ""


class MotionVQ(nn.Module):
    columns: int = 1
    own_decoder_size = False          # whether decoder_width / decoder_depth apply to this kind
    decoder_parts = ("decoder",)      # the modules that map latents back to motion (all a decoder-only run trains)
    # Set from its checkpoint (checkpoints.build): where only the decoder was trained, over another tokenizer
    # checkpoint's frozen encoder and codebook (train/vq.py's frozen_encoder), that checkpoint's sha256, the
    # tokens it encodes exactly as.
    same_tokens_as: str | None = None

    def __init__(self, config: VQConfig):
        super().__init__()
        if not self.own_decoder_size and (config.decoder_width or config.decoder_depth):
            raise ValueError(f"decoder_width and decoder_depth apply to conv2d and joint2d tokenizers, not {config.kind}")
        self.config = config
        self.register_buffer("mean", torch.zeros(NUM_JOINTS, 2))
        self.register_buffer("std", torch.ones(NUM_JOINTS, 2))
        self.quantizer = EMAQuantizer(config.codebook_size, config.code_dim, config.decay, config.eps,
                                      config.dead_after)

    # --- what subclasses provide ---
    def encode_latents(self, x: torch.Tensor) -> torch.Tensor:   # [B,T,18,2] -> [B,N,C,D]
        raise NotImplementedError

    def decode_latents(self, z: torch.Tensor) -> torch.Tensor:   # [B,N,C,D] -> [B,4N,18,2]
        raise NotImplementedError

    # --- shared ---
    @torch.no_grad()
    def set_normalisation(self, mean, std, min_std: float = 1e-3) -> None:
        self.mean.copy_(torch.as_tensor(mean, dtype=self.mean.dtype).reshape(NUM_JOINTS, 2))
        self.std.copy_(torch.as_tensor(std, dtype=self.std.dtype).reshape(NUM_JOINTS, 2).clamp_min(min_std))

    def normalise(self, motion: torch.Tensor) -> torch.Tensor:
        return (motion - self.mean) / self.std

    def denormalise(self, x: torch.Tensor) -> torch.Tensor:
        return x * self.std + self.mean

    def _check(self, motion: torch.Tensor) -> None:
        if motion.dim() != 4 or motion.shape[2:] != (NUM_JOINTS, 2):
            raise ValueError(f"expected motion [B, T, {NUM_JOINTS}, 2], got {tuple(motion.shape)}")
        if motion.shape[1] % DOWNSAMPLE:
            raise ValueError(f"T must be a multiple of {DOWNSAMPLE}, got {motion.shape[1]}")

    def _token_shape(self, ids: torch.Tensor) -> torch.Tensor:
        return ids[..., 0] if self.columns == 1 else ids

    def encode(self, motion: torch.Tensor) -> torch.Tensor:
        """Motion units [B,T,18,2] -> tokens [B,T/4] (one column) or [B,T/4,C]."""
        self._check(motion)
        z = self.encode_latents(self.normalise(motion))
        ids = self.quantizer.quantize(z.reshape(-1, z.shape[-1])).reshape(z.shape[:-1])
        return self._token_shape(ids)

    def latents_of(self, tokens: torch.Tensor) -> torch.Tensor:
        """Tokens [B,N] or [B,N,C] -> their codes [B,N,C,D], what decode_latents reads."""
        if self.columns == 1 and tokens.dim() == 2:
            tokens = tokens[..., None]
        return self.quantizer.dequantize(tokens)

    def decode(self, tokens: torch.Tensor) -> torch.Tensor:
        """Tokens [B,N] or [B,N,C] -> motion units [B,4N,18,2]."""
        return self.denormalise(self.decode_latents(self.latents_of(tokens)))

    def forward(self, motion: torch.Tensor, frame_mask: torch.Tensor | None = None) -> dict:
        """Training pass. frame_mask [B,T] (1 = real frame) excludes padding from the losses."""
        self._check(motion)
        target = self.normalise(motion)
        z = self.encode_latents(target)
        q = self.quantizer(z.reshape(-1, z.shape[-1]))
        recon = self.decode_latents(q["quantized"].reshape(z.shape))
        losses = self.reconstruction_losses(recon, target, frame_mask)
        loss = losses["loss"] + self.config.commitment * q["commit_loss"]
        return {**losses, "loss": loss, "commit_loss": q["commit_loss"], "perplexity": q["perplexity"],
                "usage": q["usage"], "recon": self.denormalise(recon),
                "tokens": self._token_shape(q["ids"].reshape(z.shape[:-1]))}

    def reconstruction_losses(self, recon: torch.Tensor, target: torch.Tensor,
                              frame_mask: torch.Tensor | None = None) -> dict:
        """The decoder's losses on normalised motion [B,T,18,2]: smooth-L1 on poses plus config.velocity
        times smooth-L1 on frame-to-frame differences, over the real frames of frame_mask."""
        weight = torch.ones(target.shape[:2], device=target.device) if frame_mask is None else frame_mask.float()
        per_frame = F.smooth_l1_loss(recon, target, reduction="none").mean((2, 3))
        recon_loss = (per_frame * weight).sum() / weight.sum().clamp_min(1.0)
        vel_weight = weight[:, 1:] * weight[:, :-1]
        per_step = F.smooth_l1_loss(recon.diff(dim=1), target.diff(dim=1), reduction="none").mean((2, 3))
        velocity_loss = (per_step * vel_weight).sum() / vel_weight.sum().clamp_min(1.0)
        return {"loss": recon_loss + self.config.velocity * velocity_loss, "recon_loss": recon_loss,
                "velocity_loss": velocity_loss}

    def parameter_count(self) -> int:
        """Trained numbers: weights plus the (EMA-learned) codebook."""
        return sum(p.numel() for p in self.parameters()) + self.quantizer.codebook.numel()
