import random

import numpy as np
import pytest

from controller.prediction import VelocityEstimator, predict_constant_velocity
from controller.types import HumanState


def test_constant_velocity_track_at_mocap_rate():
    est = VelocityEstimator(interval=0.05)
    for i in range(60):
        t = i / 120
        v = est.update(t, 0.2 + 0.5 * t, 2.5 - 1.1 * t)
    assert v == pytest.approx((0.5, -1.1), abs=1e-9)


def test_jitter_is_averaged_not_amplified():
    rng = random.Random(3)
    est = VelocityEstimator(interval=0.05)
    errors = []
    for i in range(600):
        t = i / 120
        vx, vy = est.update(t, rng.gauss(0, 0.002), -1.1 * t + rng.gauss(0, 0.002))
        if i > 10:
            errors.append(abs(vy + 1.1))
    # a two-point difference over 0.05 s with 2 mm noise errs by ~0.06 m/s; the fit does better
    assert sum(errors) / len(errors) < 0.05


def test_dropped_frames_keep_a_velocity_and_long_gaps_reset():
    est = VelocityEstimator(interval=0.05, max_gap=0.5)
    for t in (0.0, 1 / 120, 2 / 120):
        est.update(t, t, 0.0)
    vx, _ = est.update(0.2, 0.2, 0.0)  # many frames lost: the window reaches back
    assert vx == pytest.approx(1.0)
    assert est.update(1.0, 5.0, 0.0) == (0.0, 0.0)  # gap beyond max_gap: restarted track
    assert est.update(0.9, 0.0, 0.0) == (0.0, 0.0)  # out-of-order sample ignored


def test_bad_parameters():
    with pytest.raises(ValueError, match="interval"):
        VelocityEstimator(interval=0.0)
    with pytest.raises(ValueError, match="max_gap"):
        VelocityEstimator(interval=0.05, max_gap=0.01)


def test_cv_propagation_for_several_humans():
    humans = (HumanState("a", 0.0, 2.5, 0.0, 0.0, -1.0), HumanState("b", 1.0, 0.0, 0.0, 0.5, 0.0))
    pred = predict_constant_velocity(humans, horizon=10, dt=0.3)
    assert pred.shape == (2, 2, 10) and pred.dtype == np.float32
    assert pred[:, 0, -1].tolist() == pytest.approx([0.0, -0.5])
    assert pred[:, 1, 0].tolist() == pytest.approx([1.15, 0.0])
    assert pred[0].flags.c_contiguous and pred[1].flags.c_contiguous


def test_cv_propagation_without_humans():
    assert predict_constant_velocity((), horizon=10, dt=0.3).shape == (2, 0, 10)
