"""The reproduction's metrics on trajectories whose answer is known."""

import numpy as np
import pytest

from qdmp.metrics import count_reversals, deviation, excess_reversals, per_component_scale


def test_deviation_of_a_known_offset():
    a = np.zeros((100, 3))
    b = a.copy()
    b[:, 0] = 0.1
    b[50, 1] = 0.2
    d = deviation(a, b)
    assert np.isclose(d["max_dev_rad"], np.hypot(0.1, 0.2))
    assert np.isclose(d["rms_dev_rad"], np.sqrt((99 * 0.01 + 0.05) / 100))


def test_deviation_rejects_mismatched_shapes():
    with pytest.raises(ValueError, match="reference"):
        deviation(np.zeros((5, 3)), np.zeros((4, 3)))


def test_reversals_of_a_sine():
    t = np.linspace(0, 1, 1001)
    w = np.column_stack([np.sin(2 * np.pi * 3 * t), np.zeros_like(t), np.cos(2 * np.pi * t)])
    # 3 periods: 5 sign changes of sin inside (0, 1); cos changes sign twice.
    assert count_reversals(w, 0.05) == 5 + 2


def test_reversals_ignore_noise_below_the_threshold():
    rng = np.random.default_rng(1)
    w = 0.01 * rng.normal(size=(500, 3)) + np.array([1.0, 0.0, -1.0])
    assert count_reversals(w, 0.05) == 0


def test_excess_reversals_against_the_demo():
    t = np.linspace(0, 1, 1001)
    demo = np.column_stack([np.sin(np.pi * t)] * 3)
    run = demo + np.column_stack([0.5 * np.sin(2 * np.pi * 8 * t), np.zeros_like(t), np.zeros_like(t)])
    assert excess_reversals(demo, demo) == 0
    assert excess_reversals(run, demo) > 0


def test_per_component_scale():
    base = np.random.default_rng(2).normal(size=(50, 3))
    assert np.allclose(per_component_scale(base, base * [1.8, 0.5, 0.4]), [1.8, 0.5, 0.4])


def _reversals_by_hand(w, threshold):
    total = 0
    for c in range(w.shape[1]):
        sign = 0
        for value in w[:, c]:
            s = 1 if value > threshold else (-1 if value < -threshold else 0)
            if s != 0:
                if sign != 0 and s != sign:
                    total += 1
                sign = s
    return total


def test_reversals_match_a_sample_by_sample_count():
    rng = np.random.default_rng(3)
    for _ in range(50):
        w = np.cumsum(rng.normal(size=(rng.integers(1, 300), 3)), axis=0) * rng.uniform(0.01, 1.0)
        threshold = float(rng.uniform(0.0, 2.0))
        assert count_reversals(w, threshold) == _reversals_by_hand(w, threshold)
