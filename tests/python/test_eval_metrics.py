"""Metric functions on hand-computable cases."""

import numpy as np
import pytest
import torch
from scipy import linalg

from motionscribe.eval import metrics

torch.set_num_threads(1)


def test_pairwise_distances():
    a = np.array([[0.0, 0.0], [3.0, 4.0]])
    np.testing.assert_allclose(metrics.pairwise_distances(a, a), [[0, 5], [5, 0]], atol=1e-12)


def test_fid_of_identical_sets_is_zero():
    x = np.random.default_rng(0).normal(size=(500, 16))
    assert metrics.fid(x, x) == pytest.approx(0.0, abs=1e-8)


def test_frechet_matches_scipy_sqrtm_on_random_covariances():
    rng = np.random.default_rng(1)
    a, b = rng.normal(size=(8, 8)), rng.normal(size=(8, 8))
    s1, s2 = a @ a.T + 0.1 * np.eye(8), b @ b.T + 0.1 * np.eye(8)
    mu1, mu2 = rng.normal(size=8), rng.normal(size=8)
    expected = ((mu1 - mu2) ** 2).sum() + np.trace(s1 + s2 - 2 * linalg.sqrtm(s1 @ s2).real)
    assert metrics.frechet_distance(mu1, s1, mu2, s2) == pytest.approx(expected, rel=1e-8)


def test_fid_of_shifted_and_scaled_gaussians_is_the_closed_form():
    # N(0, I) vs N(m, s^2 I) in d dims: |m|^2 + d (1 - s)^2.
    rng = np.random.default_rng(2)
    d, n, shift, scale = 4, 200_000, np.array([1.0, -2.0, 0.5, 0.0]), 2.0
    x = rng.normal(size=(n, d))
    y = shift + scale * rng.normal(size=(n, d))
    assert metrics.fid(x, y) == pytest.approx((shift ** 2).sum() + d * (1 - scale) ** 2, rel=0.02)


def test_fid_is_finite_for_rank_deficient_features():
    rng = np.random.default_rng(3)
    x = np.zeros((100, 10))
    x[:, :3] = rng.normal(size=(100, 3))  # covariance of rank 3
    value = metrics.fid(x, x + 1.0)
    assert np.isfinite(value) and value == pytest.approx(10.0, rel=1e-6)


def test_r_precision_is_perfect_for_identity_embeddings():
    x = np.random.default_rng(4).normal(size=(96, 32))
    accuracy, distance = metrics.r_precision(x, x.copy())
    np.testing.assert_allclose(accuracy, [1.0, 1.0, 1.0])
    assert distance == pytest.approx(0.0, abs=1e-6)


def test_r_precision_is_chance_for_random_embeddings():
    rng = np.random.default_rng(5)
    motion, text = rng.normal(size=(32 * 400, 16)), rng.normal(size=(32 * 400, 16))
    accuracy, _ = metrics.r_precision(motion, text)
    np.testing.assert_allclose(accuracy, [1 / 32, 2 / 32, 3 / 32], atol=0.006)


def test_r_precision_counts_ranks_by_hand():
    # Batch of 3 on a line: motion i at i, texts at 0, 1, 5. Motion 2 is nearest text 1 (own text 2 is 2nd).
    motion = np.array([[0.0], [1.0], [2.0]])
    text = np.array([[0.0], [1.0], [5.0]])
    accuracy, distance = metrics.r_precision(motion, text, batch_size=3, top_k=3)
    np.testing.assert_allclose(accuracy, [2 / 3, 2 / 3, 1.0])
    assert distance == pytest.approx(1.0)


def test_r_precision_ties_do_not_score_and_partial_batch_is_dropped():
    same = np.ones((40, 4))
    accuracy, _ = metrics.r_precision(same, same, batch_size=32, top_k=3)
    np.testing.assert_allclose(accuracy, [0.0, 0.0, 0.0])
    with pytest.raises(ValueError):
        metrics.r_precision(same[:10], same[:10])


def test_mm_dist():
    assert metrics.mm_dist(np.array([[0.0, 0.0], [1.0, 1.0]]), np.array([[3.0, 4.0], [1.0, 1.0]])) == pytest.approx(2.5)


def test_diversity_of_two_points_is_their_distance():
    x = np.array([[0.0, 0.0], [6.0, 8.0]])
    assert metrics.diversity(x, 300, np.random.default_rng(0)) == pytest.approx(10.0)


def test_diversity_of_gaussian_is_sqrt_2d():
    x = np.random.default_rng(6).normal(size=(5000, 64))
    # E|x - y| for x, y ~ N(0, I_d) is about sqrt(2 d) for large d.
    assert metrics.diversity(x, 300, np.random.default_rng(1)) == pytest.approx(np.sqrt(128), rel=0.03)


def test_multimodality():
    rng = np.random.default_rng(7)
    identical = np.repeat(rng.normal(size=(5, 1, 8)), 30, axis=1)
    assert metrics.multimodality(identical, 10, rng) == pytest.approx(0.0, abs=1e-12)
    two = np.zeros((3, 2, 2))
    two[:, 1] = [3.0, 4.0]
    assert metrics.multimodality(two, 10, rng) == pytest.approx(5.0)


def test_mean_and_interval():
    mean, interval = metrics.mean_and_interval([1.0, 3.0] * 10)
    assert mean == pytest.approx(2.0) and interval == pytest.approx(1.96 * 1.0 / np.sqrt(20))
