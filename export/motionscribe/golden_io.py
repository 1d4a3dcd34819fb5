"""What every golden file shares (tests/fixtures/golden/, format in its README.md): where they live, the format
version, tensors as JSON, sampler settings as JSON, and the caption and seeded generation cases that both the
bundle goldens (goldens.py) and the editing goldens (editing_goldens.py) run."""
from __future__ import annotations

import json
from pathlib import Path

import numpy as np

from .paths import REPO_ROOT
from .sampling import SamplerSettings

GOLDEN_DIR = REPO_ROOT / "tests" / "fixtures" / "golden"
FORMAT_VERSION = 1


def tensor_json(array) -> dict:
    """{"dtype", "shape", "data"}: data flat, row-major; float32 values written as exact float64 decimals."""
    array = np.asarray(array)
    if array.dtype == np.float32 or array.dtype == np.float64:
        array = array.astype(np.float32)
        data = [float(v) for v in array.reshape(-1)]
        dtype = "float32"
    elif array.dtype.kind in "iub":
        data = [int(v) for v in array.reshape(-1)]
        dtype = "int64"
    else:
        raise TypeError(f"unsupported dtype {array.dtype}")
    return {"dtype": dtype, "shape": list(array.shape), "data": data}


def tensor_from_json(obj: dict) -> np.ndarray:
    dtype = np.float32 if obj["dtype"] == "float32" else np.int64
    return np.asarray(obj["data"], dtype=dtype).reshape(obj["shape"])


def settings_json(s: SamplerSettings, masked: bool = False) -> dict:
    out = {"temperature": s.temperature, "top_k": s.top_k, "top_p": s.top_p, "guidance_scale": s.guidance_scale}
    if masked:
        out["steps"] = s.steps
    return out


GOLDEN_CAPTION = "a person walks forward, then waves with the right hand"
# Seeded generations per generator kind: (seed, settings overrides, n_tokens or None), run for every
# generator of that kind in the bundle, in manifest order.
GENERATIONS = {
    "autoregressive": [
        (1234, {}, None),
        (99, {"temperature": 0.8, "top_k": 10, "top_p": 1.0, "guidance_scale": 1.0}, 12),
        (7, {"temperature": 0.0}, 6),
    ],
    "masked": [
        (4321, {}, 12),
        (8, {"temperature": 0.7, "top_k": 8, "top_p": 0.9, "guidance_scale": 3.0, "steps": 6}, 9),
    ],
}


def write_json(path: Path, obj: dict) -> Path:
    path.parent.mkdir(parents=True, exist_ok=True)
    path.write_text(json.dumps(obj, separators=(",", ":")) + "\n", encoding="utf-8")
    return path
