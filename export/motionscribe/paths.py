"""Where the repository's shared folders are, computed once from this file's place in the tree."""
from __future__ import annotations

from pathlib import Path

REPO_ROOT = Path(__file__).resolve().parents[2]
EXPORT_DIR = REPO_ROOT / "export"
CONFIG_DIR = EXPORT_DIR / "configs"
CHECKPOINTS_DIR = EXPORT_DIR / "checkpoints"
RESULTS_DIR = EXPORT_DIR / "results"
CONTRACTS_DIR = REPO_ROOT / "contracts"
DEFAULT_DATA_DIR = REPO_ROOT / "data" / "bandai"
RUNS_DIR = REPO_ROOT / "runs"  # full checkpoints and logs (git-ignored)
MODELS_DIR = REPO_ROOT / "public" / "models"
DOCS_RESULTS_DIR = REPO_ROOT / "docs" / "results"


def repo_relative(path: str | Path) -> str:
    """`path` relative to the repository root, for results files and tables; as given when outside it."""
    try:
        return str(Path(path).resolve().relative_to(REPO_ROOT))
    except ValueError:
        return str(path)
