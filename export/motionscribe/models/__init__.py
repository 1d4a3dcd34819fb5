"""Networks: motion tokenizers (vq/), the autoregressive generator (ar/), the masked generator
(mask_transformer/), the length estimator and the tiny fixture text encoder."""

from pathlib import Path

from ..paths import CONFIG_DIR


def config_path(name: str) -> Path:
    """export/configs/<name>.json"""
    return CONFIG_DIR / f"{name}.json"
