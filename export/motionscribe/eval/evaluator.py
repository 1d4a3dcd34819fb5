"""The contrastive text-motion evaluator: a motion encoder and a text head mapping into one 256-d space.

Motion side: per-frame features of a COCO-18 motion [T,18,2] (root-relative joints, root trajectory,
joint velocities; normalised by train-set statistics stored with the weights) -> 1D convolutions that
downsample time 4x -> a small transformer -> masked mean pool -> linear -> L2-normalised 256-d.
Text side: the frozen MiniLM sentence embedding (384-d) -> MLP -> L2-normalised 256-d.
Trained with a symmetric InfoNCE loss (motionscribe.eval.train_evaluator). The weights file's sha256 and the
config's version string identify the evaluator in every results file.
"""

from __future__ import annotations

import json
from dataclasses import asdict, dataclass
from pathlib import Path
from typing import Sequence

import numpy as np
import torch
from safetensors.torch import load_file, save_file
from torch import nn

from ..checksum import sha256_file
from ..models.config import JsonConfig
from ..paths import CHECKPOINTS_DIR, CONFIG_DIR
from ..skeleton import JOINTS, NUM_JOINTS

DEFAULT_CONFIG = CONFIG_DIR / "evaluator.json"
DEFAULT_WEIGHTS = CHECKPOINTS_DIR / "evaluator" / "evaluator.safetensors"
RIGHT_HIP, LEFT_HIP = JOINTS.index("right_hip"), JOINTS.index("left_hip")
FEATURES_PER_FRAME = NUM_JOINTS * 2 + 2 + NUM_JOINTS * 2


@dataclass(frozen=True)
class EvaluatorConfig(JsonConfig):
    version: str = "evaluator-v1"
    width: int = 128
    layers: int = 2
    heads: int = 4
    embed_dim: int = 256
    text_hidden: int = 512
    text_dim: int = 384
    dropout: float = 0.1
    max_frames: int = 256  # longer motions are centre-cropped

    @classmethod
    def from_json(cls, path: Path = DEFAULT_CONFIG) -> "EvaluatorConfig":
        return cls.from_dict(json.loads(Path(path).read_text())["model"])


def frame_features(motion: torch.Tensor) -> torch.Tensor:
    """[B,T,18,2] motion units -> [B,T,74]: joints relative to the mid-hip, mid-hip relative to frame 0,
    per-frame joint velocity (zero at frame 0). Root-relative poses separate what the body does from
    where it is; velocities separate speed and style."""
    root = (motion[:, :, RIGHT_HIP] + motion[:, :, LEFT_HIP]) / 2
    local = motion - root[:, :, None]
    trajectory = root - root[:, :1]
    velocity = torch.cat([torch.zeros_like(motion[:, :1]), motion[:, 1:] - motion[:, :-1]], dim=1)
    b, t = motion.shape[:2]
    return torch.cat([local.reshape(b, t, -1), trajectory, velocity.reshape(b, t, -1)], dim=-1)


class MotionEncoder(nn.Module):
    def __init__(self, cfg: EvaluatorConfig):
        super().__init__()
        self.register_buffer("feature_mean", torch.zeros(FEATURES_PER_FRAME))
        self.register_buffer("feature_std", torch.ones(FEATURES_PER_FRAME))
        w = cfg.width
        # Three convolutions, the last two halving time; padding is re-zeroed after each so a motion's
        # features do not depend on what it is batched with.
        self.convs = nn.ModuleList([
            nn.Conv1d(FEATURES_PER_FRAME, w, 3, padding=1),
            nn.Conv1d(w, w, 4, stride=2, padding=1),
            nn.Conv1d(w, w, 4, stride=2, padding=1),
        ])
        self.position = nn.Parameter(torch.zeros(cfg.max_frames // 4 + 1, w))
        layer = nn.TransformerEncoderLayer(w, cfg.heads, 2 * w, cfg.dropout, activation="gelu", batch_first=True,
                                           norm_first=True)
        self.transformer = nn.TransformerEncoder(layer, cfg.layers, enable_nested_tensor=False)
        self.norm = nn.LayerNorm(w)
        self.project = nn.Linear(w, cfg.embed_dim)

    def forward(self, motion: torch.Tensor, lengths: torch.Tensor) -> torch.Tensor:
        """motion [B,T,18,2] zero-padded after each length -> [B,embed_dim] unit vectors."""
        features = (frame_features(motion) - self.feature_mean) / self.feature_std
        features = nn.functional.pad(features, (0, 0, 0, (-motion.shape[1]) % 4))  # time to a multiple of 4
        x, steps = features.transpose(1, 2), lengths
        for conv in self.convs:
            x = x * (torch.arange(x.shape[2], device=x.device)[None, :] < steps[:, None])[:, None]
            x = nn.functional.gelu(conv(x))
            steps = (steps + conv.stride[0] - 1) // conv.stride[0]
        x = x.transpose(1, 2)
        valid = torch.arange(x.shape[1], device=x.device)[None, :] < steps[:, None]
        x = self.transformer(x + self.position[: x.shape[1]], src_key_padding_mask=~valid)
        x = self.norm(x) * valid[..., None]
        pooled = x.sum(1) / steps[:, None].clamp(min=1)
        return nn.functional.normalize(self.project(pooled), dim=-1)


class TextHead(nn.Module):
    def __init__(self, cfg: EvaluatorConfig):
        super().__init__()
        self.mlp = nn.Sequential(nn.Linear(cfg.text_dim, cfg.text_hidden), nn.GELU(), nn.Dropout(cfg.dropout),
                                 nn.Linear(cfg.text_hidden, cfg.embed_dim))

    def forward(self, sentence_embedding: torch.Tensor) -> torch.Tensor:
        return nn.functional.normalize(self.mlp(sentence_embedding), dim=-1)


class EvaluatorModel(nn.Module):
    def __init__(self, cfg: EvaluatorConfig):
        super().__init__()
        self.cfg = cfg
        self.motion = MotionEncoder(cfg)
        self.text = TextHead(cfg)


def pad_motions(motions: Sequence[np.ndarray], max_frames: int) -> tuple[torch.Tensor, torch.Tensor]:
    """Zero-padded [B,T,18,2] batch and lengths; motions longer than max_frames are centre-cropped."""
    cropped = []
    for m in motions:
        m = np.asarray(m, np.float32)
        if len(m) > max_frames:
            start = (len(m) - max_frames) // 2
            m = m[start:start + max_frames]
        cropped.append(m)
    lengths = torch.tensor([len(m) for m in cropped])
    batch = torch.zeros(len(cropped), int(lengths.max()), NUM_JOINTS, 2)
    for i, m in enumerate(cropped):
        batch[i, : len(m)] = torch.from_numpy(m)
    return batch, lengths


def save_weights(model: EvaluatorModel, path: Path) -> str:
    """Weights only (no optimiser state), with the config in the file's metadata; returns the sha256."""
    path.parent.mkdir(parents=True, exist_ok=True)
    state = {k: v.detach().contiguous() for k, v in model.state_dict().items()}
    save_file(state, str(path), metadata={"config": json.dumps(asdict(model.cfg))})
    return sha256_file(path)


class Evaluator:
    """The frozen evaluator: encode_motions / encode_texts -> float32 [N,256], plus version and sha256."""

    def __init__(self, weights: Path = DEFAULT_WEIGHTS, sentence_encoder=None, batch_size: int = 128):
        from safetensors import safe_open

        with safe_open(str(weights), "pt") as handle:
            self.cfg = EvaluatorConfig(**json.loads(handle.metadata()["config"]))
        self.model = EvaluatorModel(self.cfg)
        self.model.load_state_dict(load_file(str(weights)))
        self.model.eval().requires_grad_(False)
        self.sha256 = sha256_file(weights)
        self.version = self.cfg.version
        self.batch_size = batch_size
        self._sentence_encoder = sentence_encoder
        self._sentence_cache: dict[str, np.ndarray] = {}

    def describe(self) -> dict:
        return {"version": self.version, "sha256": self.sha256}

    @torch.no_grad()
    def encode_motions(self, motions: Sequence[np.ndarray]) -> np.ndarray:
        out = np.zeros((len(motions), self.cfg.embed_dim), np.float32)
        order = np.argsort([len(m) for m in motions])  # similar lengths together: less padding
        for start in range(0, len(order), self.batch_size):
            index = order[start:start + self.batch_size]
            batch, lengths = pad_motions([motions[i] for i in index], self.cfg.max_frames)
            out[index] = self.model.motion(batch, lengths).numpy()
        return out

    def sentence_embeddings(self, captions: Sequence[str]) -> np.ndarray:
        missing = list(dict.fromkeys(c for c in captions if c not in self._sentence_cache))
        if missing:
            if self._sentence_encoder is None:
                from motionscribe.text.minilm import SentenceEncoder

                self._sentence_encoder = SentenceEncoder()
            for caption, vector in zip(missing, self._sentence_encoder.encode(missing)):
                self._sentence_cache[caption] = vector
        return np.stack([self._sentence_cache[c] for c in captions])

    @torch.no_grad()
    def encode_texts(self, captions: Sequence[str]) -> np.ndarray:
        sentences = torch.from_numpy(self.sentence_embeddings(captions))
        return self.model.text(sentences).numpy()
