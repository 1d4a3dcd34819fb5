"""Shared pytest setup: import `motionscribe` from export/ and keep torch to one thread (shared machine)."""
import sys
from pathlib import Path

import pytest

REPO_ROOT = Path(__file__).resolve().parents[2]
EXPORT_DIR = REPO_ROOT / "export"
if str(EXPORT_DIR) not in sys.path:
    sys.path.insert(0, str(EXPORT_DIR))

try:
    import torch

    torch.set_num_threads(1)
except ImportError:  # pragma: no cover - torch is a project dependency
    pass


@pytest.fixture
def repo_root() -> Path:
    return REPO_ROOT
