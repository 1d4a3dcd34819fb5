"""What every model config dataclass shares: it is read from a JSON config file, where keys starting with
"_" are notes and the "train" block is the training schedule (read by the trainers, not the model)."""
from __future__ import annotations

import json
from dataclasses import asdict
from pathlib import Path


class JsonConfig:
    @classmethod
    def from_dict(cls, raw: dict):
        return cls(**{k: v for k, v in raw.items() if not k.startswith("_") and k != "train"})

    @classmethod
    def load(cls, path: str | Path):
        return cls.from_dict(json.loads(Path(path).read_text(encoding="utf-8")))

    def to_dict(self) -> dict:
        return asdict(self)
