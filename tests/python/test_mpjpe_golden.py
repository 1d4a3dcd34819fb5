"""tests/fixtures/golden/mpjpe.json (checked by tests/web/reconstruct.test.ts) is what the evaluation computes now."""
import json

import numpy as np

from motionscribe import golden_io, goldens
from motionscribe.eval.mpjpe_golden import GOLDEN_NAME, build_mpjpe_golden
from motionscribe.eval.reconstruction import PIXELS_PER_UNIT


def test_committed_golden_is_current():
    committed = json.loads((goldens.GOLDEN_DIR / GOLDEN_NAME).read_text())
    fresh = build_mpjpe_golden()
    assert committed["pixels_per_unit"] == fresh["pixels_per_unit"] == PIXELS_PER_UNIT == 512 * 0.8
    assert committed["frames_used"] == fresh["frames_used"] == 8  # 10 frames trimmed to a multiple of 4
    for key in ("original", "reconstruction"):
        assert committed[key]["shape"] == fresh[key]["shape"]
        np.testing.assert_allclose(committed[key]["data"], fresh[key]["data"], rtol=1e-6, atol=1e-7)
    np.testing.assert_allclose([committed["mpjpe"], committed["mpjpe_px"]], [fresh["mpjpe"], fresh["mpjpe_px"]], rtol=1e-6)


def test_golden_mpjpe_is_the_mean_joint_distance():
    g = build_mpjpe_golden()
    used = golden_io.tensor_from_json(g["original"])[: g["frames_used"]]
    recon = golden_io.tensor_from_json(g["reconstruction"])
    by_hand = np.mean([[np.hypot(*(recon[t, j] - used[t, j])) for j in range(18)] for t in range(len(used))])
    assert abs(g["mpjpe"] - by_hand) < 1e-6
    assert abs(g["mpjpe_px"] - by_hand * 409.6) < 1e-3
