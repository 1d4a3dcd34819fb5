"""EMA vector quantizer for flattened latents [N, D].

The codebook is not trained by gradients: each training step moves every code towards the mean of the
latents assigned to it (exponential moving average of counts and sums, Laplace-smoothed counts). Codes
unused for `dead_after` steps are re-seeded with random latents of the batch. Gradients reach the encoder
through the straight-through estimator; the commitment loss keeps the encoder close to its codes.
Under torch.distributed the per-step counts, sums and re-seeding candidates are shared so all ranks keep
one codebook.
"""
from __future__ import annotations

import torch
import torch.distributed as dist
import torch.nn.functional as F
from torch import nn


def _distributed() -> bool:
    return dist.is_available() and dist.is_initialized() and dist.get_world_size() > 1


def _all_reduce(tensor: torch.Tensor) -> torch.Tensor:
    if _distributed():
        dist.all_reduce(tensor)
    return tensor


def _broadcast(tensor: torch.Tensor) -> torch.Tensor:
    if _distributed():
        dist.broadcast(tensor, 0)
    return tensor


class EMAQuantizer(nn.Module):
    def __init__(self, codebook_size: int, dim: int, decay: float = 0.99, eps: float = 1e-5,
                 dead_after: int = 50, init_from_data: bool = True):
        super().__init__()
        self.codebook_size = codebook_size
        self.dim = dim
        self.decay = decay
        self.eps = eps
        self.dead_after = dead_after
        codebook = torch.randn(codebook_size, dim) * (1.0 / dim) ** 0.5
        self.register_buffer("codebook", codebook)
        self.register_buffer("ema_count", torch.ones(codebook_size))
        self.register_buffer("ema_sum", codebook.clone())
        self.register_buffer("steps_unused", torch.zeros(codebook_size, dtype=torch.long))
        self.register_buffer("initialised", torch.tensor(not init_from_data))

    # --- lookup (also what the ONNX graphs contain) ---
    def quantize(self, latents: torch.Tensor) -> torch.Tensor:
        """Nearest code ids [N] (squared Euclidean; lowest id on ties)."""
        distances = (latents.pow(2).sum(-1, keepdim=True)
                     - 2.0 * latents @ self.codebook.t()
                     + self.codebook.pow(2).sum(-1)[None, :])
        return distances.argmin(-1)

    def dequantize(self, ids: torch.Tensor) -> torch.Tensor:
        return F.embedding(ids, self.codebook)

    # --- training ---
    def _random_rows(self, latents: torch.Tensor, count: int) -> torch.Tensor:
        """`count` distinct latents of the batch (repeats only when the batch is smaller), same on all ranks."""
        n = latents.shape[0]
        if n >= count:
            index = torch.randperm(n, device=latents.device)[:count]
        else:
            index = torch.randint(0, n, (count,), device=latents.device)
        return _broadcast(latents[index].contiguous())

    @torch.no_grad()
    def _init_from(self, latents: torch.Tensor) -> None:
        rows = self._random_rows(latents, self.codebook_size)
        self.codebook.copy_(rows)
        self.ema_sum.copy_(rows)
        self.ema_count.fill_(1.0)
        self.initialised.fill_(True)

    @torch.no_grad()
    def _ema_update(self, latents: torch.Tensor, ids: torch.Tensor) -> torch.Tensor:
        onehot = F.one_hot(ids, self.codebook_size).type(latents.dtype)
        counts = _all_reduce(onehot.sum(0))
        sums = _all_reduce(onehot.t() @ latents)
        self.ema_count.mul_(self.decay).add_(counts, alpha=1 - self.decay)
        self.ema_sum.mul_(self.decay).add_(sums, alpha=1 - self.decay)
        total = self.ema_count.sum()
        smoothed = (self.ema_count + self.eps) / (total + self.codebook_size * self.eps) * total
        self.codebook.copy_(self.ema_sum / smoothed[:, None])

        self.steps_unused.add_(1).masked_fill_(counts > 0, 0)
        dead = self.steps_unused >= self.dead_after
        n_dead = int(dead.sum())
        if n_dead:
            rows = self._random_rows(latents, n_dead)
            self.codebook[dead] = rows
            self.ema_sum[dead] = rows
            self.ema_count[dead] = 1.0
            self.steps_unused[dead] = 0
        return counts

    def forward(self, latents: torch.Tensor) -> dict:
        """latents [N, D] -> quantized (straight-through), ids, commit_loss, perplexity, usage."""
        if latents.dim() != 2 or latents.shape[1] != self.dim:
            raise ValueError(f"expected [N, {self.dim}] latents, got {tuple(latents.shape)}")
        flat = latents.detach().float()
        if self.training and not bool(self.initialised):
            self._init_from(flat)
        ids = self.quantize(flat)
        codes = self.dequantize(ids).to(latents.dtype)  # before the EMA step moves the codebook
        if self.training:
            counts = self._ema_update(flat, ids)
        else:
            counts = torch.bincount(ids, minlength=self.codebook_size).float()
        commit_loss = F.mse_loss(latents, codes.detach())
        quantized = latents + (codes - latents).detach()
        probs = counts / counts.sum().clamp_min(1.0)
        perplexity = torch.exp(-(probs * torch.log(probs.clamp_min(1e-10))).sum())
        usage = (counts > 0).float().mean()
        return {"quantized": quantized, "ids": ids, "commit_loss": commit_loss,
                "perplexity": perplexity, "usage": usage}
