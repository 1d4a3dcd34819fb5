"""The code version that results files and bundles record: the repository's short commit id."""
from __future__ import annotations

import subprocess

from .paths import REPO_ROOT


def code_version() -> str:
    try:
        return subprocess.run(["git", "-C", str(REPO_ROOT), "rev-parse", "--short", "HEAD"], capture_output=True,
                              text=True, check=True).stdout.strip()
    except (OSError, subprocess.CalledProcessError):
        return "unknown"
