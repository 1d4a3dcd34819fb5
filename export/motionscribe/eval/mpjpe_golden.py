"""Golden MPJPE for the web app's reconstruction view (tests/fixtures/golden/mpjpe.json), computed with the
evaluation's own functions, so the TS twin (web/engine/reconstruct.ts) is checked against them.

    cd export && uv run python -m motionscribe.eval.mpjpe_golden
"""
from __future__ import annotations

import argparse
from pathlib import Path

import numpy as np

from .. import golden_io
from ..models.vq import DOWNSAMPLE
from ..synthetic import synthetic_motion
from .reconstruction import PIXELS_PER_UNIT, joint_errors, trim_to_downsample

GOLDEN_NAME = "mpjpe.json"


def build_mpjpe_golden(frames: int = 10, seed: int = 7) -> dict:
    """A clip whose length is not a multiple of 4 and a noisy 'reconstruction' of its trimmed frames."""
    original = synthetic_motion(frames, seed)[0]
    used = trim_to_downsample(original)
    rng = np.random.default_rng(seed)
    recon = (used + rng.normal(0, 0.03, used.shape)).astype(np.float32)
    errors = joint_errors(recon, used)
    mpjpe = float(errors.mean())
    return {"format": golden_io.FORMAT_VERSION, "downsample": DOWNSAMPLE, "pixels_per_unit": PIXELS_PER_UNIT,
            "original": golden_io.tensor_json(original), "frames_used": len(used),
            "reconstruction": golden_io.tensor_json(recon), "mpjpe": mpjpe, "mpjpe_px": mpjpe * PIXELS_PER_UNIT}


def main(argv=None) -> None:
    parser = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    parser.add_argument("--out", type=Path, default=golden_io.GOLDEN_DIR / GOLDEN_NAME)
    args = parser.parse_args(argv)
    print(f"wrote {golden_io.write_json(args.out, build_mpjpe_golden())}")


if __name__ == "__main__":
    main()
