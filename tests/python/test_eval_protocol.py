"""The protocol, results files and tables on synthetic features with known answers."""

import json

import numpy as np
import pytest
import torch

from motionscribe.eval.protocol import (FeatureCache, ProtocolConfig, EvalSet, evaluate_row, results_document,
                                        write_results)
from motionscribe.eval.sanity import frozen_first_frame, same_label_retrieval
from motionscribe.eval.tables import results_markdown

torch.set_num_threads(1)
N, D = 96, 8


class CodeEvaluator:
    """Features you can compute by hand: a motion's feature is its first frame's first 8 numbers plus its
    temporal std; caption 'clip i' maps to clip i's code."""

    version = "code-evaluator-test"
    sha256 = "0" * 64

    def __init__(self, codes):
        self.codes = codes

    def encode_motions(self, motions):
        return np.stack([np.concatenate([m[0].reshape(-1)[:D], [m.std(0).mean()]]) for m in motions])

    def encode_texts(self, captions):
        return np.stack([np.concatenate([self.codes[int(c.split()[1])], [0.5]]) for c in captions])


@pytest.fixture(scope="module")
def setup():
    rng = np.random.default_rng(0)
    codes = rng.normal(size=(N, D))
    motions = []
    for i in range(N):
        m = np.zeros((20 + i % 7, 18, 2))
        m[:, :4] = codes[i].reshape(4, 2)  # frame layout puts code i in the first 8 numbers of every frame
        m[1::2, 10:] += 1.0 + 0.1 * (i % 5)  # odd frames move: a motion energy that differs between clips
        motions.append(m)
    test = EvalSet(motions, [[f"clip {i}", f"clip {i} again"] for i in range(N)])
    evaluator = CodeEvaluator(codes)
    config = ProtocolConfig(repeats=4, mm_texts=10, mm_generations=6, mm_pairs=5)
    return test, evaluator, config, FeatureCache(test, evaluator)


def test_ground_truth_row_is_perfect_and_shuffled_is_chance(setup):
    test, evaluator, config, cache = setup
    truth = evaluate_row(test, evaluator, config, cache=cache)
    assert truth["r_precision_top1"]["mean"] == 1.0 and truth["fid"]["mean"] == pytest.approx(0.0, abs=1e-6)
    assert "multimodality" not in truth and len(truth["fid"]["values"]) == config.repeats
    shuffled = evaluate_row(test, evaluator, config, cache=cache, shuffle_captions=True)
    assert shuffled["r_precision_top1"]["mean"] < 0.15
    assert shuffled["mm_dist"]["mean"] > truth["mm_dist"]["mean"]
    # Same motions in the same order: FID and Diversity do not move.
    assert shuffled["diversity"] == truth["diversity"] and shuffled["fid"] == truth["fid"]


def test_frozen_motion_raises_fid(setup):
    test, evaluator, config, cache = setup
    frozen = evaluate_row(test, evaluator, config, cache=cache, transform=frozen_first_frame)
    # Only the motion-energy feature changes: it drops from its real value to 0 for every motion.
    energy = cache.real[:, -1]
    assert frozen["fid"]["mean"] == pytest.approx(energy.mean() ** 2 + energy.var(ddof=1), rel=1e-6)


def test_generator_row_and_multimodality(setup):
    test, evaluator, config, cache = setup
    sigma = 0.1

    def noisy(captions, lengths, rng):
        out = []
        for caption, length in zip(captions, lengths):
            m = test.motions[int(caption.split()[1])].copy()
            assert len(m) == length
            m[:, :4] += rng.normal(0, sigma, (4, 2))
            out.append(m)
        return out

    row = evaluate_row(test, evaluator, config, generate=noisy, cache=cache)
    assert row["r_precision_top1"]["mean"] > 0.9
    # Two generations differ by N(0, 2 sigma^2) in 8 dims: E|d| ~ sigma * sqrt(2 * 8).
    assert row["multimodality"]["mean"] == pytest.approx(sigma * np.sqrt(16), rel=0.15)


def test_rows_are_seeded(setup):
    test, evaluator, config, cache = setup
    a = evaluate_row(test, evaluator, config, cache=cache, shuffle_captions=True)
    b = evaluate_row(test, evaluator, config, cache=cache, shuffle_captions=True)
    assert a == b


def test_same_label_retrieval_returns_same_label_motions():
    class Clip:
        def __init__(self, label, captions, motion):
            self.label, self.captions, self.motion = label, captions, motion

    clips = [Clip("walk|happy", ["a", "b"], np.zeros((5, 18, 2))), Clip("run|sad", ["c"], np.ones((6, 18, 2)))]
    out = same_label_retrieval(clips)(["b", "c", "a"], [5, 6, 5], np.random.default_rng(0))
    assert [m[0, 0, 0] for m in out] == [0.0, 1.0, 0.0]


def test_results_file_and_table(setup, tmp_path):
    test, evaluator, config, cache = setup
    row = evaluate_row(test, evaluator, config, cache=cache)
    document = results_document("Synthetic", evaluator, config, "test", N, [{"name": "gt", "description": "d", "metrics": row}])
    path = write_results(document, tmp_path / "r.json")
    saved = json.loads(path.read_text())
    assert saved["evaluator"] == {"version": "code-evaluator-test", "sha256": "0" * 64}
    assert saved["protocol"]["repeats"] == 4
    table = results_markdown([path])
    top1 = saved["rows"][0]["metrics"]["r_precision_top1"]
    assert f"| gt | {top1['mean']:.3f} ± {top1['ci95']:.3f} |" in table and "code-evaluator-test" in table
    assert "Generated by" in table
