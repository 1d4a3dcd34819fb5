"""Networks: motion tokenizers (vq/), the autoregressive generator (ar/), the masked generator
(mask_transformer/), the length estimator and the tiny fixture text encoder."""

from pathlib import Path

CONFIG_DIR = Path(__file__).resolve().parents[2] / "configs"


def config_path(name: str) -> Path:
    """export/configs/<name>.json"""
    return CONFIG_DIR / f"{name}.json"
