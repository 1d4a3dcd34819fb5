"""What every model config dataclass shares: it is read from a JSON config file, where keys starting with
"_" are notes and the "train" block is the training schedule (read by the trainers, not the model). Any
other key must be a field: a misspelt one would otherwise be a silently ignored setting."""
from __future__ import annotations

import json
from dataclasses import asdict, fields
from pathlib import Path


class JsonConfig:
    @classmethod
    def from_dict(cls, raw: dict):
        known = {f.name for f in fields(cls)}
        for key in raw:
            if key not in known and not key.startswith("_") and key != "train":
                raise ValueError(f"{cls.__name__}: unknown key {key} (known: {', '.join(sorted(known))})")
        return cls(**{k: v for k, v in raw.items() if k in known})

    @classmethod
    def load(cls, path: str | Path):
        return cls.from_dict(json.loads(Path(path).read_text(encoding="utf-8")))

    def to_dict(self) -> dict:
        return asdict(self)
